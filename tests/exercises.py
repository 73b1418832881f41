"""``make exercises``: the chapters as a student who answers everything (run by the Makefile
through notebook_tools.py; pytest does not collect this file).

Every notebook runs once with ``answers = True``, each check cell followed by copies of
itself given the model answer with a usual slip (the sign, a factor of 2, degrees for an
answer in radians).  Every check must say "right" for the model answer and name the slip
for each copy.
"""

from __future__ import annotations

import ast
import shutil
import sys
from pathlib import Path

import nbformat
from nbrun import BUILD, NOTEBOOKS, run_all

#: A usual slip: what the check names, and the wrong answer made from the right one.
SLIPS = {"the sign": "-({})", "a factor of 2": "2 * ({})", "a factor of 1/2": "({}) / 2",
         "the unit": "math.degrees({})"}


def check_call(source: str) -> ast.Call:
    """The course.check call of a check cell."""
    return next(node for node in ast.walk(ast.parse(source))
                if isinstance(node, ast.Call) and ast.unparse(node.func) == "course.check")


def with_slips(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """``nb`` with, after each check cell, one copy per slip that checks the slipped answer."""
    cells = []
    for cell in nb.cells:
        cells.append(cell)
        if "check" not in cell.metadata.get("tags", []):
            continue
        call = check_call(cell.source)
        answer = ast.unparse(call.args[1])
        in_radians = len(call.args) > 3 and ast.literal_eval(call.args[3]) == "rad"
        for slip, wrong in SLIPS.items():
            if slip == "the unit" and not in_radians:
                continue
            segment = ast.get_source_segment(cell.source, call.args[1])
            # The slipped answer replaces the answer in the check call only.
            start = cell.source.index(segment, cell.source.index("course.check("))
            source = (cell.source[:start] + wrong.format(answer)
                      + cell.source[start + len(segment):])
            cells.append(nbformat.v4.new_code_cell(f"# slip: {slip}\n{source}",
                                                   metadata={"tags": ["slip"]}))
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
    for notebook in sorted(NOTEBOOKS.glob("*.ipynb")):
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
