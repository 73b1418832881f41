"""The chapters as a student works through them: checked exercises, "Try this" under every
explorer, science cells without bookkeeping, the glossary linked where a term is first used."""

import ast
import json
import math
import re
from pathlib import Path

import exercises
import glossary
import nbformat
import pytest
from book import build

import course

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
EXERCISE = re.compile(r"^\*\*Exercise (\d+\.\d+) — [^*]+\.\*\* \S")
ANSWER = re.compile(r"^(my_\w+) = None  # your answer: \S")


@pytest.fixture(params=NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def notebook(request):
    return request.param


def tags(cell):
    return set(cell.metadata.get("tags", []))


def chapter_exercises(path):
    """(number, question, answer cell, model answer cell, check cell) of each exercise."""
    cells = nbformat.read(path, as_version=4).cells
    return [(EXERCISE.match(cell.source).group(1), cell, *cells[i + 1:i + 4])
            for i, cell in enumerate(cells) if "exercise" in tags(cell)]


# course.check: what a reader sees for an answer.
def checked(capsys, *args, **kwargs):
    course.check(*args, **kwargs)
    return capsys.readouterr().out


def test_a_right_answer_is_right(capsys):
    assert "Exercise 9.1: right" in checked(capsys, "9.1", 25.81, 25.8, "m/s")


def test_no_answer_is_not_answered_yet(capsys):
    assert "Exercise 9.1: not answered yet" in checked(capsys, "9.1", None, 25.8, "m/s")


@pytest.mark.parametrize(("answer", "slip"), [
    (-25.8, "the sign"), (51.6, "a factor of 2"), (12.9, "a factor of 1/2")])
def test_the_usual_slips_are_named(capsys, answer, slip):
    out = checked(capsys, "9.1", answer, 25.8, "m/s")
    assert "not yet" in out and slip in out


def test_degrees_for_radians_is_named(capsys):
    out = checked(capsys, "9.2", math.degrees(-0.027), -0.027, "rad")
    assert "not yet" in out and "degrees" in out


def test_another_wrong_answer_gets_the_hint(capsys):
    out = checked(capsys, "9.3", 33.0, 25.8, "m/s", hint="V grows like sqrt(m).")
    assert "not yet" in out and "V grows like sqrt(m)." in out


def test_an_exercise_checked_against_zero_or_too_loosely_is_refused():
    with pytest.raises(ValueError, match="expected must not be 0"):
        course.check("9.4", None, 0.0, "")
    with pytest.raises(ValueError, match=r"digits must be an integer in \[1, 6\]"):
        course.check("9.4", None, 1.0, "", digits=0)


@pytest.mark.parametrize(("answer", "expected", "digits", "said"), [
    (8.6, 8.575, 3, "right to 2 significant figures -- give 3, as the question asks"),
    (21, 20.6, 3, "right to 2 significant figures -- give 3, as the question asks"),
    (0.7, 0.6512, 3, "right to 1 significant figure -- give 3, as the question asks"),
    # A whole number's trailing zeros may hold the place or count: told the most figures it
    # is right to (1400: 2, 20 for 20.19: 2, 100 for 104.2: 2, 30 for 25.8: 1).
    (1400, 1373.4, 3, "right to 2 significant figures -- give 3, as the question asks"),
    (20, 20.19, 3, "right to 2 significant figures -- give 3, as the question asks"),
    (100, 104.2, 3, "right to 2 significant figures -- give 3, as the question asks"),
    (30, 25.8, 3, "right to 1 significant figure -- give 3, as the question asks"),
    (1200, 1373.4, 3, "not yet -- rethink the method."),
    (45.1, 45.1304, 5, "right to 3 significant figures -- give 5, as the question asks"),
    (8.58, 8.575, 3, "right (8.58 m; the model's value is 8.5750 m)."),
    (8.57, 8.575, 3, "right (8.57 m; the model's value is 8.5750 m)."),  # a unit: a step rounded
    # A float keeps no trailing zero: 0.21 may have been typed 0.210, and is right, said so.
    (0.21, 0.21043, 3, ("right, read as 0.210 m, the 3 figures asked (a Python number keeps no "
                        "trailing zero: 0.21 may have been 0.210); the model's value is "
                        "0.21043 m.")),
    (310, 309.2, 3, "right (310 m; the model's value is 309.20 m)."),  # it may be 3 figures
    (21.2, 21.39, 3, ("not yet -- right to 2 significant figures but not to 3: carry every "
                      "figure through the steps and round only the answer.")),
    (21.21, 21.39, 3, "not yet -- right to 2 significant figures but not to 3"),
])
def test_precision_is_answered_as_precision_never_as_a_method(capsys, answer, expected, digits,
                                                               said):
    assert said in checked(capsys, "9.6", answer, expected, "m", digits=digits,
                           hint="rethink the method.")


def test_a_named_slip_typed_exactly_beats_the_precision_message(capsys):
    # 3.3's "rounded to whole swings": 13 has 2 figures and is within a unit of 12.8, but it
    # is the slip itself; a 2-figure answer nearer the right one than the slip is precision.
    slips = {"whole swings: give the decimal number": 13.0, "the other case": 0.0633}
    assert "check whole swings" in checked(capsys, "9.7", 13, 12.8, "", slips=slips)
    assert "right to 2 significant figures" in checked(capsys, "9.7", 0.064, 0.06412, "",
                                                       slips=slips)


@pytest.mark.parametrize("answer", ["25.8", float("nan"), [25.8]])
def test_an_answer_that_is_not_a_number_is_not_yet(capsys, answer):
    out = checked(capsys, "9.5", answer, 25.8, "m/s")
    assert "Exercise 9.5: not yet -- the answer must be a finite number, without quotes" in out


# The exercises in the chapters.
def test_every_chapter_has_three_to_five_checked_exercises(notebook):
    found = chapter_exercises(notebook)
    assert 3 <= len(found) <= 5
    chapter = int(notebook.stem[:2])
    assert [number for number, *_ in found] == [f"{chapter}.{k}" for k in
                                                range(1, len(found) + 1)]


def test_each_exercise_is_a_question_an_answer_cell_a_hidden_model_answer_and_a_check(notebook):
    for number, question, answer, model, check in chapter_exercises(notebook):
        assert question.cell_type == "markdown"
        assert tags(answer) == {"your-answer"} and ANSWER.match(answer.source), number
        variable = ANSWER.match(answer.source).group(1)
        assert tags(model) == {"solution"}, number
        assert model.metadata["jupyter"]["source_hidden"], number  # collapsed in JupyterLab
        body = model.source.split("if answers:\n", 1)[1]
        assert re.search(rf"^    {variable} = ", body, re.MULTILINE), number
        assert tags(check) == {"check"}, number
        call = exercises.check_call(check.source)
        exercise, given, expected = call.args[:3]
        assert ast.literal_eval(exercise) == number
        assert ast.unparse(given) == variable
        # The expected value is computed, never typed in.
        assert not isinstance(expected, ast.Constant), number


def test_stored_outputs_show_every_exercise_unanswered(notebook):
    for number, _, answer, model, check in chapter_exercises(notebook):
        assert not answer.outputs and not model.outputs, number
        text = "".join(o.get("text", "") for o in check.outputs)
        assert text == (f"Exercise {number}: not answered yet -- write your answer above, then "
                        "run both cells.\n")


def test_answers_is_a_parameter_off_by_default(notebook):
    cells = nbformat.read(notebook, as_version=4).cells
    parameters = next(c for c in cells if "parameters" in tags(c))
    assert re.search(r"^answers = False  # .*\(True/False\)$", parameters.source, re.MULTILINE)


def test_the_book_shows_each_exercise_with_its_answer_collapsed():
    path = NOTEBOOKS[4]
    page = build.page_notebook(json.loads(path.read_text(encoding="utf-8")))
    answers = [c.source for c in page.cells if "solution" in tags(c)]
    assert len(answers) == len(chapter_exercises(path))
    assert all(a.startswith("```{admonition} A hint\n:class: dropdown hint\n\n") for a in answers)
    assert all("````{admonition} The answer\n:class: dropdown answer" in a for a in answers)
    text = json.dumps([c.source for c in page.cells])
    assert "not answered yet" not in text and "if answers:" not in text
    assert any("my_best_glide_speed_450_kg = glide_figures(cirrus)[0]" in a for a in answers)


def test_the_book_shows_the_model_answer_the_check_printed_under_make_report(capsys,
                                                                             monkeypatch):
    monkeypatch.setenv(course.ANSWERS_ENV, "1")
    course.check("9.4", None, 104.217, "km/h", why="Heavier is faster.")
    printed = capsys.readouterr().out
    model = ("The model's answer: 104 km/h, to the 3 significant figures asked (within 1 km/h "
             "is right). Heavier is faster.")
    assert printed.endswith(f"{model}\n")
    solution = nbformat.v4.new_code_cell("if answers:\n    my_speed = 97.0 * 1.07")
    check = nbformat.v4.new_code_cell(
        'course.check("9.4", my_speed, v, "km/h",\n             hint="how does the speed "\n'
        '                  "scale with m?")', outputs=[
            nbformat.v4.new_output("stream", name="stdout", text=printed)])
    details = build.answer_cell(solution, check).source
    assert details.startswith("```{admonition} A hint\n:class: dropdown hint\n\nHow does the "
                              "speed scale with m?\n```\n\n````{admonition} The answer")
    assert "my_speed = 97.0 * 1.07" in details and model in details
    monkeypatch.delenv(course.ANSWERS_ENV)
    course.check("9.4", None, 104.217, "km/h")  # the stored notebooks: no answer printed
    assert "model's answer" not in capsys.readouterr().out


# "Try this" under every explorer; its claims are tested in test_try_this.py.
def test_a_try_this_block_follows_every_explorer(notebook):
    cells = nbformat.read(notebook, as_version=4).cells
    explorers = [i for i, c in enumerate(cells) if "explore" in tags(c)]
    assert explorers
    for i in explorers:
        block = cells[i + 1]
        assert tags(block) == {"try-this"}
        prompts = re.findall(r"^- ", block.source, re.MULTILINE)
        assert block.source.startswith("**Try this**") and 2 <= len(prompts) <= 3


def test_every_try_this_prompt_has_a_test():
    tested = (ROOT / "tests" / "test_try_this.py").read_text(encoding="utf-8")
    for path in NOTEBOOKS:
        cells = nbformat.read(path, as_version=4).cells
        prompts = sum(len(re.findall(r"^- ", c.source, re.MULTILINE)) for c in cells
                      if "try-this" in tags(c))
        assert len(re.findall(rf"^def test_{path.stem[:2]}_", tested, re.MULTILINE)) >= prompts


# Bookkeeping stays out of the science.
def test_no_globals_in_a_notebook(notebook):
    for cell in nbformat.read(notebook, as_version=4).cells:
        assert "globals()" not in cell.source


def test_the_reproduction_table_is_built_in_the_final_cells(notebook):
    cells = nbformat.read(notebook, as_version=4).cells
    code = [i for i, c in enumerate(cells) if c.cell_type == "code"]
    ledger = [i for i in code if "ledger" in cells[i].source]
    table = next(i for i, c in enumerate(cells) if c.source.startswith("## Reproduction table"))
    assert ledger and min(ledger) > table
    explorers = [i for i, c in enumerate(cells) if "explore" in tags(c)]
    assert min(ledger) > max(explorers)


# The glossary.
GLOSSARY_TERMS = ("explicit (forward) euler", "rk4", "global and local error", "stability region",
                  "equilibrium", "jacobian", "eigenvalue", "stable spiral", "damping ratio",
                  "phase plane", "lift-to-drag ratio l/d, glide ratio", "sink rate, speed polar",
                  "drag polar", "best glide", "minimum sink", "stall", "angle of attack",
                  "vertical exaggeration")


def glossary_text():
    cells = nbformat.read(NOTEBOOKS[0], as_version=4).cells
    return next(c.source for c in cells if c.source.startswith(glossary.GLOSSARY_HEADING))


def markdown_of(notebook):
    return [c.source for c in nbformat.read(notebook, as_version=4).cells
            if c.cell_type == "markdown"]


def test_the_glossary_is_a_sphinx_glossary_of_the_terms_a_student_meets():
    text = glossary_text()
    assert text.count("```{glossary}") == 1 and "<a id=" not in text
    assert not re.search(r"^- \*\*", text, re.MULTILINE)  # no entry left outside it
    entries = glossary.entries(text)
    terms = [term for names, _ in entries for term in names]
    assert len(terms) >= 25 and len({t.lower() for t in terms}) == len(terms)
    for names, definition in entries:  # each term on its line, the definition indented by 2
        assert names and definition, names
        assert all(t.strip() == t and t for t in names), names
        assert all(line.startswith("  ") and line[2] != " " for line in definition), names
    names = [", ".join(names).lower() for names, _ in entries]
    assert names == sorted(names)  # alphabetical, to look a term up
    for term in GLOSSARY_TERMS:
        assert any(term in name for name in names), term
    for term in glossary.TERMS:  # every term the chapters link has its entry
        assert any(term.lower().split(",")[0] in name for name in names), term


def test_every_term_role_names_a_term_of_the_glossary(notebook):
    defined = {t.lower() for names, _ in glossary.entries(glossary_text()) for t in names}
    text = "\n".join(markdown_of(notebook))
    named = [target for _, target in glossary.roles(text)]
    assert named and {t.lower() for t in named} <= defined
    assert text.count("{term}") == len(named)  # every role is one the finder reads
    assert "#glossary-" not in text  # no link of the old, HTML-anchored glossary is left


def test_the_book_links_at_least_40_first_uses_of_its_terms():
    roles = [r for path in NOTEBOOKS for text in markdown_of(path) for r in glossary.roles(text)]
    assert len(roles) >= 40


def test_every_chapter_links_a_term_where_it_first_uses_it(notebook):
    nb = nbformat.read(notebook, as_version=4)
    _, sources, links = glossary.chapter_sources(nb, glossary_text())
    unlinked = [term for term, use in glossary.first_uses(sources, links).items() if not use[3]]
    assert not unlinked


def test_the_first_use_finder_sees_past_headings_code_maths_links_and_role_targets():
    links = glossary.term_links(glossary_text())
    assert links["explicit (forward) Euler"] == {"explicit (forward) euler"}
    assert links["stall"] == {"angle of attack", "stall", "c_l,max"}  # one entry, three terms
    euler = "{term}`Euler <Explicit (forward) Euler>`"
    sources = ["# Euler's method", "`Euler` and $Euler$ and [Euler](02_step_size.ipynb)",
               f"(claim-euler)=\nthen Euler, then {euler}"]
    assert glossary.first_uses(sources, links)["explicit (forward) Euler"] == (2, 20, 25, False)
    sources[2] = f"then {euler}, then Euler"
    assert glossary.first_uses(sources, links)["explicit (forward) Euler"] == (2, 12, 17, True)
    sources[2] = "then {term}`Euler <RK4 (the classical Runge–Kutta method)>`"  # another entry's
    assert glossary.first_uses(sources, links)["explicit (forward) Euler"][3] is False
    sources[2] = "{term}`the method <Explicit (forward) Euler>`, then Euler"  # a target is no use
    assert glossary.first_uses(sources, links)["explicit (forward) Euler"] == (2, 52, 57, False)
    sources[2] = "the {term}`Stall` and a {term}`stall <Angle of attack>`"  # either of its terms
    assert glossary.first_uses(sources, links)["stall"] == (2, 11, 16, True)


def test_make_exercises_checks_each_answer_with_its_usual_slips():
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(
        'glider = gh.Glider(m=m, g=g)\ncourse.check("9.1", my_angle, gh.equilibrium(glider)[1], '
        '"rad")', metadata={"tags": ["check"]})])
    copies = [c.source for c in exercises.with_slips(nb).cells[1:]]
    assert [c.split("\n")[0] for c in copies] == [
        "# slip: the sign", "# slip: a factor of 2", "# slip: a factor of 1/2",
        "# slip: the unit: that is degrees, the answer is in radians", exercises.ROUNDED]
    assert "course.check(\"9.1\", (float(format(my_angle, '.2g'))), gh." in copies[4]
    assert f'course.check("9.1", ({180 / math.pi!r} * (my_angle)), gh.equilibrium(' in copies[3]
    assert all(c.count("glider = gh.Glider(m=m, g=g)") == 1 for c in copies)


def test_make_exercises_gives_each_check_its_own_slips_and_its_units():
    source = ('course.check("9.2", my_speed, V, "m/s", slips={"the start speed": V0, '
              '"the other case": case_1_speed(), "log10 for ln": math.log10(V)})')
    assert exercises.slips_of(source) == {
        "the sign": "-1.0 * (my_speed)", "a factor of 2": "2.0 * (my_speed)",
        "a factor of 1/2": "0.5 * (my_speed)",
        "the unit: that is km/h, the answer is in m/s": "3.6 * (my_speed)",
        "the start speed": "V0", "the other case": "case_1_speed()",
        "log10 for ln": "math.log10(V)"}


def test_a_named_slip_is_told_and_a_right_answer_shows_the_model_and_why(capsys):
    slips = {"the start speed, not the steady glide's": 30.0}
    assert "not yet -- check the start speed, not the steady glide's." in checked(
        capsys, "9.3", 30.1, 50.83, "m/s", slips=slips)
    assert "not yet -- check the unit: that is km/h, the answer is in m/s." in checked(
        capsys, "9.3", 183.0, 50.83, "m/s", slips=slips)
    assert checked(capsys, "9.3", 50.8, 50.83, "m/s", slips=slips, why="It is V_eq.") == (
        "Exercise 9.3: right (50.8 m/s; the model's value is 50.830 m/s). It is V_eq.\n")


def test_every_check_knows_four_slips_beyond_the_sign_and_the_factors_of_two(notebook):
    nb = nbformat.read(notebook, as_version=4)
    for cell in nb.cells:
        if "check" in cell.metadata.get("tags", []):
            own = set(exercises.slips_of(cell.source)) - set(course.USUAL_SLIPS)
            assert len(own) >= 4, (notebook.stem, cell.source[:60], own)


def test_make_exercises_reports_a_wrong_model_answer_and_an_unnamed_slip(tmp_path, capsys):
    def cell(tag, source, printed):
        return nbformat.v4.new_code_cell(source, metadata={"tags": [tag]}, outputs=[
            nbformat.v4.new_output("stream", name="stdout", text=printed)])

    check = 'course.check("9.1", my_speed, 25.8, "m/s")'
    nb = nbformat.v4.new_notebook(cells=[
        cell("check", check, "Exercise 9.1: not yet -- check a factor of 2.\n"),
        cell("slip", f"# slip: the sign\n{check}", "Exercise 9.1: right (25.8 m/s).\n")])
    nbformat.write(nb, tmp_path / "09_fake.ipynb")
    problems = exercises.verify(tmp_path / "09_fake.ipynb")
    assert problems == ["09_fake exercise 9.1: Exercise 9.1: not yet -- check a factor of 2.",
                        ("09_fake exercise 9.1: the slip 'the sign' gives "
                         "'Exercise 9.1: right (25.8 m/s).'")]


def test_the_euler_loop_in_02_is_plain_and_reproduces_the_first_peak_of_section_4_5():
    cells = nbformat.read(NOTEBOOKS[1], as_version=4).cells
    loop = next(c for c in cells if "show-code" in tags(c))
    assert "gh." not in loop.source and "for _ in range(" in loop.source
    assert 10 <= len(loop.source.splitlines()) <= 15
    printed = "".join(o.get("text", "") for o in loop.outputs)
    assert printed == "first speed peak: 82.9064880 m/s at t = 11.546875 s\n"  # §4.5's values
    follow = cells[cells.index(loop) + 2]
    assert "gh.simulate" in follow.source
    assert "".join(o.get("text", "") for o in follow.outputs).endswith(": < 1e-09\n")
    page = build.page_notebook(json.loads(NOTEBOOKS[1].read_text(encoding="utf-8")))
    shown = [c.source for c in page.cells if c.cell_type == "code"
             and "remove-input" not in tags(c)]
    assert any("for _ in range(round(t_peaks / dt_report)):" in c for c in shown)  # the loop


def test_a_slip_rounded_as_a_student_rounds_is_still_named(capsys):
    # At 5 figures the tolerance is 0.001 m/s, but the answer in km/h rounded to 92.9 is still
    # the unit slip, and the nearest slip wins where two windows meet.
    slips = {"the case": 50.834, "cos(theta)": 25.8038}
    assert "check the unit: that is km/h" in checked(capsys, "9.5", 92.9, 25.7991, "m/s",
                                                     digits=5, slips=slips)
    assert "check the case." in checked(capsys, "9.5", 50.8, 25.7991, "m/s", digits=5,
                                        slips=slips)
    assert "check cos(theta)." in checked(capsys, "9.5", 25.804, 25.7991, "m/s", digits=5,
                                          slips=slips)


def test_the_course_rule_is_stated_in_the_readme_and_at_each_chapters_first_exercise():
    def words(text):
        return " ".join(text.split()).lower()

    assert words(course.PRECISION_RULE) in words((ROOT / "README.md").read_text(encoding="utf-8"))
    for path in NOTEBOOKS:
        questions = [question.source for _, question, *_ in chapter_exercises(path)]
        assert f"{course.DIGITS} significant figures" in words(questions[0]), path.stem


def test_each_question_says_the_precision_its_check_asks_for(notebook):
    for number, question, _, _, check in chapter_exercises(notebook):
        digits = exercises.digits_of(check.source)
        named = f"{digits} significant figure{'s' if digits > 1 else ''}"
        assert named in " ".join(question.source.split()), (number, named)


def looking_closer(cell):
    """Whether a cell heads a "Looking closer: ..." section (its labels may come first)."""
    heading = next((line for line in cell.source.split("\n") if line.startswith("#")), "")
    return cell.cell_type == "markdown" and re.match(r"#+ Looking closer: \S", heading)


def test_the_forensic_sections_open_folded_in_jupyterlab_and_keep_it_through_a_run(tmp_path):
    sections = [(path.stem, cell) for path in NOTEBOOKS
                for cell in nbformat.read(path, as_version=4).cells if looking_closer(cell)]
    assert len({stem for stem, _ in sections}) >= 3  # the chapters with forensic work
    assert all(cell.metadata.get("jp-MarkdownHeadingCollapsed") is True
               for _, cell in sections), [stem for stem, c in sections
                                          if not c.metadata.get("jp-MarkdownHeadingCollapsed")]
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(
        "## Looking closer: a test", metadata={"jp-MarkdownHeadingCollapsed": True,
                                               "papermill": {"duration": 1}})])
    nbformat.write(nb, tmp_path / "n.ipynb")
    from book import run
    run.normalize(tmp_path / "n.ipynb")  # what make notebooks does to every stored chapter
    assert nbformat.read(tmp_path / "n.ipynb", as_version=4).cells[0].metadata == {
        "jp-MarkdownHeadingCollapsed": True}


def test_a_float_cannot_tell_a_typed_zero_so_the_check_says_both_readings(capsys):
    # -0.660 typed for -0.6625 is wrong at 3 figures, but the float is -0.66, right to 2.
    said = checked(capsys, "9.8", -0.660, -0.6625, "rad")
    assert said == ("Exercise 9.8: right to 2 significant figures -- give 3, as the question "
                    "asks (if you typed -0.660, which a Python number keeps as -0.66, its last "
                    "figure is off: carry every figure through the steps).\n")
