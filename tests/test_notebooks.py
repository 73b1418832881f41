"""The stored notebooks: structure that keeps nbval and papermill stable, and the nbval guard."""

import ast
import contextlib
import io
import json
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from unittest import mock

import nbcheck
import nbformat
import pytest
from book import run as nbrun
from book.run import EXPECTED_VERDICTS

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def code_cells(path):
    return [c for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]


def tags(cell):
    return set(cell.metadata.get("tags", []))


@pytest.fixture(params=NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def notebook(request):
    return request.param


def test_there_are_the_chapter_notebooks():
    names = [p.stem for p in NOTEBOOKS]
    assert names[:5] == ["01_data", "02_step_size", "03_simulation", "04_validation",
                         "05_refinement"]


def test_one_parameters_cell_of_literals_with_units(notebook):
    cells = [c for c in code_cells(notebook) if "parameters" in tags(c)]
    assert len(cells) == 1
    tree = ast.parse(cells[0].source)
    for statement in tree.body:
        assert isinstance(statement, ast.Assign)
        assert isinstance(statement.value, ast.Constant | ast.UnaryOp)
    lines = [ln for ln in cells[0].source.splitlines() if ln.strip()]
    assert all("#" in ln and "(" in ln.split("#", 1)[1] for ln in lines), "unit comment missing"


def test_outputs_come_from_one_clean_run(notebook):
    counts = [c.execution_count for c in code_cells(notebook) if c.source.strip()]
    assert counts == list(range(1, len(counts) + 1))


def test_no_errors_warnings_or_fragile_reprs(notebook):
    for cell in code_cells(notebook):
        for output in cell.outputs:
            assert output.output_type != "error"
            assert output.get("name") != "stderr", cell.source[:80]
            text = output.get("text", "") + output.get("data", {}).get("text/plain", "")
            assert not re.search(r"np\.float64\(| at 0x[0-9a-f]+|PosixPath\(", text), text[:200]


def test_explorers_are_tagged_and_use_gh_explore(notebook):
    explorers = [c for c in code_cells(notebook) if "explore" in tags(c)]
    assert explorers, "every chapter has an explorer"
    for cell in explorers:
        assert "nbval-ignore-output" in tags(cell)
        assert "course.explore(" in cell.source
    for cell in code_cells(notebook):
        if "nbval-ignore-output" in tags(cell):
            assert "explore" in tags(cell), "only explorers may skip the output comparison"


def test_figures_are_saved_and_shown(notebook):
    for cell in code_cells(notebook):
        if "rp.save_figure(" in cell.source:
            assert cell.source.rstrip().endswith("plt.show()")
            assert any("image/png" in o.get("data", {}) for o in cell.outputs)


def test_a_reproduction_table_is_saved_and_shown(notebook):
    last = code_cells(notebook)[-1]
    assert "ledger.save()" in last.source
    assert "Reproduction table" in last.outputs[0]["data"]["text/plain"]


def test_nbval_fails_where_numbers_change(tmp_path):
    """Change C_D in a copy, keep the stored outputs: nbval must fail on the number cells.
    The copy is 01 up to its first printed number, and its explorer."""
    source = ROOT / "notebooks" / "01_data.ipynb"
    nb = nbformat.read(source, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    first_number = next(k for k, c in enumerate(code) if 'print(f"steady glide' in c.source)
    nb.cells = cells = code[:first_number + 1] + [c for c in code if "explore" in tags(c)]
    (parameters,) = [c for c in cells if "parameters" in tags(c)]
    assert "CD = 0.04" in parameters.source
    parameters.source = parameters.source.replace("CD = 0.04", "CD = 0.05")
    copy = tmp_path / "01_data.ipynb"
    nbformat.write(nb, copy)
    env = {**os.environ, "GLIDER_BATCH": "1", "GLIDER_BUILD": str(tmp_path / "build"),
           "PYTHONPATH": str(ROOT)}
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "--nbval", "--nbval-current-env", "-p", "no:cacheprovider",
         "-q", "-rf", "-c", os.devnull, str(copy)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300, check=False,
    )
    assert result.returncode == 1, result.stdout[-2000:]
    failed = {int(n) for n in re.findall(r"FAILED \S*::Cell (\d+)", result.stdout)}
    index = {k: c for k, c in enumerate(cells)}
    number_cell = first_number
    imports_cell = next(k for k, c in index.items() if "import glider_helpers" in c.source)
    assert number_cell in failed
    assert imports_cell not in failed
    assert not any("explore" in tags(index[k]) for k in failed)


def test_the_round_off_probe_fails_a_notebook_that_prints_round_off(tmp_path):
    """Store the outputs of a small notebook, then nbval it plainly and under the probe."""
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(source) for source in (
        "import math\nimport glider_helpers as gh",
        ("glider = gh.Glider()\nV_eq, theta_eq = gh.equilibrium(glider)\n"
        "print(f'V_eq = {V_eq:.6f} m/s')"),
        ("glide = gh.simulate(glider, V_eq, theta_eq, 100.0, 0.5, 'rk4')\n"
        "print(f'x - V_eq cos(theta_eq) t = "
        "{glide.x[-1] - 100 * V_eq * math.cos(theta_eq):.3e} m')"),
    )])
    path = tmp_path / "roundoff.ipynb"
    namespace: dict = {}  # what each cell prints, run here (the plain nbval run checks it)
    for count, cell in enumerate(nb.cells, 1):
        with contextlib.redirect_stdout(io.StringIO()) as printed:
            exec(cell.source, namespace)  # noqa: S102 -- the three cells above
        cell.execution_count = count
        cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text=printed.getvalue())
                        ] if printed.getvalue() else []
    nbformat.write(nb, path)
    flags = ["-q", "-rf", "-c", os.devnull]
    with ThreadPoolExecutor(2) as pool:  # two subprocesses: run them side by side
        plain, probed = pool.map(lambda probe: nbcheck.nbval(
            [str(path)], probe=probe, extra=flags, cwd=tmp_path), (False, True))
    assert plain.returncode == 0
    assert probed.returncode == 1


REVIEWED = json.loads(EXPECTED_VERDICTS.read_text(encoding="utf-8"))


def test_every_notebook_has_reviewed_verdicts():
    assert sorted(k for k in REVIEWED if not k.startswith("_")) == [p.stem for p in NOTEBOOKS]


def test_stored_verdicts_are_the_reviewed_ones(notebook):
    """A physics change whose outputs were regenerated shows here as moved verdicts."""
    assert nbcheck.stored_verdicts(notebook) == REVIEWED[notebook.stem]


def test_a_moved_verdict_is_reported(tmp_path):
    ledgers = tmp_path / "ledger"
    ledgers.mkdir()
    for name, rows in REVIEWED.items():
        if not name.startswith("_"):
            pairs = [v.split(" / ") for v in rows.values()]
            moved = [("reproduced", "n/a") if claim == "S9" else pair
                     for claim, pair in zip(rows, pairs, strict=True)]
            (ledgers / f"{name}.json").write_text(json.dumps(
                [{"id": claim, "method_verdict": method, "model_verdict": model}
                 for claim, (method, model) in zip(rows, moved, strict=True)]))
    found = nbcheck.ledger_verdicts(ledgers)
    assert nbcheck.verdict_changes(found) == [
        f"02_step_size S9: reviewed {REVIEWED['02_step_size']['S9']!r}, now 'reproduced / n/a'"]
    del found["05_refinement"]
    assert len(nbcheck.verdict_changes(found)) == 1 + len(REVIEWED["05_refinement"])


# --- the book's targets and sources -----------------------------------------------------------
#: The claims a cell labels, on a line of their own (the book makes each a MyST target, which
#: the ledger page links each claim id to; JupyterLab shows none of it).
CLAIM_LABELS = re.compile(r"<!-- claims: ([a-z0-9]+(?: [a-z0-9]+)*) -->")
BIBLIOGRAPHY = ROOT / "notebooks" / "references.bib"
CITE = re.compile(r"\{cite:[pt]\}`([^`]+)`")


def markdown_sources(path):
    return [c.source for c in nbformat.read(path, as_version=4).cells
            if c.cell_type == "markdown"]


def test_every_claim_has_one_label_before_the_section_or_paragraph_that_computes_it(notebook):
    labels = []
    for source in markdown_sources(notebook):
        lines = source.split("\n")
        for k, line in enumerate(lines):
            assert "(claim-" not in line, line  # a MyST target would show in JupyterLab
            if "claims:" not in line:
                continue
            match = CLAIM_LABELS.fullmatch(line)
            assert match, line  # first (and only) thing on its line
            labels += match[1].split()
            following = lines[k + 1] if k + 1 < len(lines) else ""
            assert following.strip(), line  # then the heading or paragraph it labels
    # Exactly one label for each claim of the chapter's ledger, and none for anything else.
    assert sorted(labels) == sorted(claim.lower() for claim in REVIEWED[notebook.stem])


def test_claim_ids_name_one_claim_each_across_the_book():
    ids = [claim.lower() for name, rows in REVIEWED.items() if not name.startswith("_")
           for claim in rows]
    assert len(ids) == len(set(ids))  # a label is one target of the whole book


def test_every_chapter_cites_the_report_and_only_sources_of_the_bibliography(notebook):
    keys = set(re.findall(r"^@\w+\{([^,\s]+),", BIBLIOGRAPHY.read_text(encoding="utf-8"),
                          re.MULTILINE))
    text = "\n".join(markdown_sources(notebook))
    cited = {key.strip() for keys_ in CITE.findall(text) for key in keys_.split(",")}
    assert "kutuwo2017" in cited and cited <= keys
    assert "{bibliography}" not in text  # the one bibliography is the book's References page


def test_every_source_of_the_bibliography_is_cited_and_listed_on_the_references_page():
    text = BIBLIOGRAPHY.read_text(encoding="utf-8")
    keys = re.findall(r"^@\w+\{([^,\s]+),", text, re.MULTILINE)
    assert len(keys) >= 4 and len(keys) == len(set(keys)) == text.count("\n@")
    cited = {key.strip() for path in NOTEBOOKS for source in markdown_sources(path)
             for keys_ in CITE.findall(source) for key in keys_.split(",")}
    assert set(keys) == cited
    page = (ROOT / "notebooks" / "book" / "references.md").read_text(encoding="utf-8")
    assert page.startswith("# References\n") and "\n```{bibliography}\n```" in page


# --- notebook_tools ---------------------------------------------------------------------------
@pytest.mark.parametrize(("text", "value"), [("3", 3), ("0.155", 0.155), ("True", True),
                                             ("None", None), ("abc", "abc"), ("1e-3", 1e-3)])
def test_parameter_values_are_read_as_papermill_reads_them(text, value):
    assert nbrun.parse_value(text) == value


def test_parameters_and_run_names():
    parameters = nbrun.parse_parameters(["-p", "CD", "0.155", "-p", "CL", "5.746"])
    assert parameters == {"CD": 0.155, "CL": 5.746}
    assert (nbrun.run_name("03_simulation", parameters)
            == "03_simulation__CD=0.155_CL=5.746")
    with pytest.raises(SystemExit, match="-p NAME VALUE"):
        nbrun.parse_parameters(["-p", "CD"])
    long = nbrun.run_name("01_data", {"CD": "1" * 300})  # a file name holds 255 bytes
    assert len(long) == len("01_data__") + nbrun.RUN_NAME_LENGTH
    assert long.startswith("01_data__CD=1")
    assert long != nbrun.run_name("01_data", {"CD": "1" * 299})


def test_a_stopped_run_says_why_with_the_helpers_own_message():
    from papermill.exceptions import PapermillExecutionError

    error = PapermillExecutionError(7, 5, "glider = gh.Glider(CD=CD)\nmore", "ValueError",
                                    "CD must be in [0, 1e+12] kg/m; got -0.1", [])
    assert nbrun.why_it_stopped(error) == ("cell 7 (`glider = gh.Glider(CD=CD)`) raised "
                                           "ValueError: CD must be in [0, 1e+12] kg/m; got -0.1")
    assert nbrun.why_it_stopped(OSError("disk full")) == "OSError: disk full"


def test_unknown_parameters_are_refused():
    with pytest.raises(SystemExit, match=r"unknown parameter.*CDD"):
        nbrun.check_parameters(ROOT / "notebooks" / "03_simulation.ipynb", {"CDD": 1.0})


def test_normalize_merges_consecutive_streams(tmp_path):
    chunks = [nbformat.v4.new_output("stream", name="stdout", text=t) for t in ("a\n", "b\n")]
    picture = nbformat.v4.new_output("display_data", data={"text/plain": "x"})
    late = nbformat.v4.new_output("stream", name="stdout", text="c\n")
    cell = nbformat.v4.new_code_cell("1")
    cell.outputs = [*chunks, picture, late]
    path = tmp_path / "nb.ipynb"
    nbformat.write(nbformat.v4.new_notebook(cells=[cell]), path)
    nbrun.normalize(path)
    merged = nbformat.read(path, as_version=4).cells[0].outputs
    assert [o.get("text") for o in merged] == ["a\nb\n", None, "c\n"]


def test_normalize_drops_run_metadata_and_is_idempotent(tmp_path):
    path = tmp_path / "nb.ipynb"
    cells = [nbformat.v4.new_code_cell("1"), nbformat.v4.new_markdown_cell("text")]
    nb = nbformat.v4.new_notebook(cells=cells, metadata={"summary": "what it does"})
    nb.metadata["papermill"] = {"duration": 1.0}
    for cell in nb.cells:
        cell.metadata.update(papermill={"status": "completed"}, tags=["parameters"])
    nb.cells[0].metadata["execution"] = {"iopub.status.idle": "2026-12-12T11:00:00Z"}
    nbformat.write(nb, path)
    nbrun.normalize(path)
    once = path.read_text()
    nbrun.normalize(path)
    assert path.read_text() == once
    assert "papermill" not in once and "iopub" not in once
    kept = nbformat.read(path, as_version=4)
    assert kept.metadata["summary"] == "what it does"
    assert all(cell.metadata == {"tags": ["parameters"]} for cell in kept.cells)


def test_the_cases_cover_every_chapter_that_takes_CD_and_CL_at_each_of_table_4_1():
    import papermill

    takes = {path.stem for path in NOTEBOOKS
             if {"CD", "CL"} <= set(papermill.inspect_notebook(str(path)))}
    plan = nbrun.cases_plan()
    assert takes and {name for name, _ in plan} == takes
    assert len(plan) == 4 * len(takes)
    for name in takes:
        cases = {(p["CD"], p["CL"]) for n, p in plan if n == name}
        assert cases == set(nbrun.TABLE_4_1_CASES)
    sweep = nbrun.sweep_plan()
    assert set(map(repr, plan)) <= set(map(repr, sweep))
    assert {name for name, p in sweep if not p} == {path.stem for path in NOTEBOOKS}


def test_an_explorer_in_a_sweep_draws_at_every_slider_end(monkeypatch, capsys):
    import course

    drawn = []
    monkeypatch.setenv("GLIDER_BATCH", "1")
    monkeypatch.setenv(course.ENDS_ENV, "1")
    course.explore(lambda a=1.0, b=2: drawn.append((a, b)), a=(0.5, 3.0, 0.5), b=(1, 8))
    assert drawn == [(1.0, 2), (0.5, 2), (3.0, 2), (1.0, 1), (1.0, 8)]
    monkeypatch.setenv(course.ENDS_ENV, "")
    drawn.clear()
    course.explore(lambda a=1.0: drawn.append(a), a=(0.5, 3.0))
    assert drawn == [1.0]
    assert "Explorer at the end a = 0.5" in capsys.readouterr().out


def test_a_check_without_an_answer_for_this_case_says_so(capsys):
    import course

    course.check("3.2", 700.0, None, "m", undefined="this flight's height has 0 crest(s)")
    out = capsys.readouterr().out
    assert "not defined for this run -- this flight's height has 0 crest(s)" in out
    assert "right" not in out and "not yet" not in out
    with pytest.raises(ValueError, match="expected must be a number"):  # no reason given
        course.check("3.2", 700.0, None, "m")


def test_explorers_get_sliders_only_in_a_kernel_a_jupyter_server_started(monkeypatch):
    """Papermill started without GLIDER_BATCH must not wait for ever at an explorer
    (nbclient deadlocks on widget messages): outside a server's kernel it draws once."""
    import course

    monkeypatch.delenv("GLIDER_BATCH", raising=False)
    monkeypatch.delenv(course.SERVER_SESSION_ENV, raising=False)
    assert not course.sliders_shown()
    drawn = []
    course.explore(lambda a=1.0: drawn.append(a), a=(0.5, 3.0))
    assert drawn == [1.0]
    monkeypatch.setenv(course.SERVER_SESSION_ENV, "notebooks/03_simulation.ipynb")
    assert course.sliders_shown()
    monkeypatch.setenv("GLIDER_BATCH", "1")
    assert not course.sliders_shown()


def test_a_plain_papermill_run_passes_every_explorer(tmp_path):
    """An explorer run by papermill as a user would, with no GLIDER_BATCH, draws once (a
    chapter's explorer with sliders waited for ever for a widget frontend)."""
    import papermill

    env = {k: v for k, v in os.environ.items() if k not in ("GLIDER_BATCH", "JPY_SESSION_NAME")}
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(
        "import course\ncourse.explore(lambda a=1.0: print('drawn', a), a=(0.5, 3.0))")])
    source = tmp_path / "explorer.ipynb"
    nbformat.write(notebook, source)
    with mock.patch.dict(os.environ, env, clear=True):
        papermill.execute_notebook(str(source), str(tmp_path / "out.ipynb"), kernel_name="glider",
                                   cwd=str(ROOT / "notebooks"), progress_bar=False,
                                   execution_timeout=60)
    out = nbformat.read(tmp_path / "out.ipynb", as_version=4)
    assert any("drawn 1.0" in output.get("text", "") for output in out.cells[0].outputs)


def test_no_ledger_id_or_build_machinery_in_what_a_student_reads():
    """The chapters' prose names claims by what they say, not by the reproduction table's ids,
    and says nothing of how the project tests itself (HTML comments, cross-reference roles and
    code spans, which a student does not read as prose, are left out)."""
    expected = json.loads(EXPECTED_VERDICTS.read_text(encoding="utf-8"))
    ids = {claim for chapter in expected.values() if isinstance(chapter, dict)
           for claim in chapter}
    machinery = re.compile(r"\b(make test|nbval|pytest|round-off probe|expected_verdicts|CI)\b")
    found = []
    for path in NOTEBOOKS:
        for k, cell in enumerate(nbformat.read(path, as_version=4).cells):
            if cell.cell_type != "markdown":
                continue
            text = re.sub(r"<!--.*?-->", "", cell.source, flags=re.DOTALL)
            text = re.sub(r"\{[a-z:]+\}`[^`]*`|`[^`]*`", "", text)
            named = set(re.findall(r"\b[A-Z]{1,2}\d+[a-z]?\b", text)) & ids
            found += [f"{path.stem} cell {k}: {word}" for word in sorted(named)]
            found += [f"{path.stem} cell {k}: {m.group(0)}" for m in machinery.finditer(text)]
    assert not found


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_no_code_cell_is_over_40_lines(notebook):
    """Little code in notebooks: a cell does one thing a reader can take in at once."""
    long = [(k, len(cell.source.splitlines()))
            for k, cell in enumerate(nbformat.read(notebook, as_version=4).cells)
            if cell.cell_type == "code" and len(cell.source.splitlines()) > 40]
    assert not long
