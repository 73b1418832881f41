"""``make exercises``: the chapters as a student who answers everything (``make exercises``; pytest
does not collect this file).

Every notebook runs once with ``answers = True``, each check cell followed by copies of
itself given each wrong answer it knows (:func:`slips_of`: the sign, a factor of 2 or 1/2,
the other unit, and the exercise's own slips).  Every check must say "right" for the model
answer and name the slip for each copy.
"""

from __future__ import annotations

import ast
import shutil
import sys
from pathlib import Path

import nbformat
from book.run import BUILD, chosen_chapters, run_all

import course


def check_call(source: str) -> ast.Call:
    """The course.check call of a check cell."""
    return next(node for node in ast.walk(ast.parse(source))
                if isinstance(node, ast.Call) and ast.unparse(node.func) == "course.check")


def slips_of(source: str) -> dict[str, str]:
    """The slips a check cell names, as ``{what the check says: the wrong answer's code}``:
    the usual ones and its unit's (course.factor_slips) and the exercise's own
    ``slips={...}`` (string keys, each value the code of the wrong answer)."""
    call = check_call(source)
    answer = ast.unparse(call.args[1])
    unit = ast.literal_eval(call.args[3]) if len(call.args) > 3 else ""
    found = {name: f"{factor!r} * ({answer})" for name, factor in course.factor_slips(unit).items()}
    own = next((k.value for k in call.keywords if k.arg == "slips"), None)
    if own is not None:
        if not isinstance(own, ast.Dict):
            raise ValueError("a check's slips must be a dict display {'what went wrong': value}")
        for key, value in zip(own.keys, own.values, strict=True):
            found[ast.literal_eval(key)] = ast.get_source_segment(source, value)
    return found


def digits_of(source: str) -> int:
    """The significant figures a check cell asks for (its ``digits=``, or the course's)."""
    given = next((k.value for k in check_call(source).keywords if k.arg == "digits"), None)
    return course.DIGITS if given is None else ast.literal_eval(given)


#: The first line of the copy of a check given the model answer to one figure fewer.
ROUNDED = "# rounded: to one significant figure fewer than asked"


def with_slips(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """``nb`` with, after each check cell, one copy per slip that checks the slipped answer,
    then one that checks the model answer rounded to one figure fewer than asked."""
    cells = []
    for cell in nb.cells:
        cells.append(cell)
        if "check" not in cell.metadata.get("tags", []):
            continue
        call = check_call(cell.source)
        segment = ast.get_source_segment(cell.source, call.args[1])
        start = cell.source.index(segment, cell.source.index("course.check("))
        # The wrong answer replaces the answer in the check call only.
        before, after = cell.source[:start], cell.source[start + len(segment):]

        def replaced(wrong: str, before: str = before, after: str = after) -> str:
            return f"{before}({wrong}){after}"

        for slip, wrong in slips_of(cell.source).items():
            cells.append(nbformat.v4.new_code_cell(f"# slip: {slip}\n{replaced(wrong)}",
                                                   metadata={"tags": ["slip"]}))
        fewer = digits_of(cell.source) - 1
        if fewer >= 2:  # one figure is no answer to round: 1000 for 1170 reads as four
            rounded = "float(format(" + segment + ", '." + str(fewer) + "g'))"  # as typed
            cells.append(nbformat.v4.new_code_cell(f"{ROUNDED}\n{replaced(rounded)}",
                                                   metadata={"tags": ["rounded"]}))
    nb.cells = cells
    return nb


def _printed(cell: nbformat.NotebookNode) -> str:
    return "".join(output.get("text", "") for output in cell.get("outputs", []))


def verify(executed: Path) -> list[str]:
    """What is wrong with the answered run of one chapter: a check that does not say right,
    a slip not named. Prints one line per exercise."""
    problems = []
    cells = nbformat.read(executed, as_version=4).cells
    for k, cell in enumerate(cells):
        if "check" not in cell.metadata.get("tags", []):
            continue
        verdict = _printed(cell).strip()
        number = check_call(cell.source).args[0].value
        if ": right (" not in verdict:
            problems.append(f"{executed.stem} exercise {number}: {verdict or '(nothing printed)'}")
        rejected = []
        for copy in cells[k + 1:]:
            if "rounded" in copy.metadata.get("tags", []):
                fewer = digits_of(cell.source) - 1
                said = _printed(copy)
                # Rounded to one figure fewer, the answer is either still within one unit of
                # the asked figure (0.21 for 0.2104: right) or told it is right to fewer (20
                # for 20.19 is read as one figure: a whole number's zero may hold the place).
                if not any(f": right{way}" in said for way in (" (", ", read as ", " to ")):
                    problems.append(f"{executed.stem} exercise {number}: its answer to {fewer} "
                                    f"significant figures gives {said.strip()!r}")
                rejected.append(f"to {fewer} figures: {said.split(': ', 1)[-1].strip()}")
                continue
            if "slip" not in copy.metadata.get("tags", []):
                break
            slip = copy.source.split("\n", 1)[0].removeprefix("# slip: ")
            if f"not yet -- check {slip}" not in _printed(copy):
                problems.append(f"{executed.stem} exercise {number}: the slip '{slip}' gives "
                                f"{_printed(copy).strip()!r}")
            rejected.append(slip)
        print(f"{verdict} | rejects {', '.join(rejected)}")
    return problems


def command_exercises(_words: list[str]) -> int:
    """``make exercises``: every chapter with its model answers and their slips."""
    folder = BUILD / "exercises"
    shutil.rmtree(folder, ignore_errors=True)
    sources = folder / "sources"
    sources.mkdir(parents=True)
    chapters = []
    for notebook in chosen_chapters():
        nbformat.write(with_slips(nbformat.read(notebook, as_version=4)), sources / notebook.name)
        chapters.append(sources / notebook.name)
    failed = run_all(chapters, folder, parameters={"answers": True})
    problems = [f"{n.stem}: the run failed" for n in failed]
    for chapter in chapters:
        if chapter not in failed:
            problems += verify(folder / "notebooks" / chapter.name)
    for problem in problems:
        print(problem, file=sys.stderr)
    print(f"make exercises: {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(command_exercises(sys.argv[1:]))
