"""make report re-executes a chapter only when what it runs changed (the Makefile's rules and
tests/nbcache.py), and puts the book together from the current notebooks.

The make tests run the project's real Makefile on a copy of the project, with the two
commands that execute and assemble replaced by a stub that records what make asked for: the
rules and the digest are the real ones, nothing is executed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import nbcache
import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
CHAPTERS = sorted(path.stem for path in (ROOT / "notebooks").glob("*.ipynb"))
STUB = '''
import os, sys
from pathlib import Path
build = Path(os.environ["GLIDER_BUILD"])
with open(build.parent / "asked", "a") as log:
    log.write(" ".join([sys.argv[1], Path(sys.argv[2]).stem if sys.argv[1] == "cache" else ""])
              + "\\n")
if sys.argv[1] == "cache":
    Path(sys.argv[3]).write_text("executed")
else:  # what make report writes
    for chapter in sorted(Path("notebooks").glob("*.ipynb")):
        for path in (f"report/{chapter.stem}.html", f"notebooks/{chapter.name}",
                     f"ledger/{chapter.stem}.json"):
            (build / path).parent.mkdir(parents=True, exist_ok=True)
            (build / path).write_text("a page")
    (build / "report" / "index.html").write_text("the book")
    (build / "ledger.csv").write_text("the ledger")
'''


def copy_project(folder: Path) -> Path:
    """A copy of the project in ``folder``, its venv a stub with the real interpreter, whose
    stamp is newer than environment.txt (so make does not rebuild it)."""
    copy = folder / "project"
    copy.mkdir(parents=True)
    for name in ("Makefile", "glider_helpers.py", "environment.txt"):
        shutil.copy2(ROOT / name, copy / name)
    shutil.copytree(ROOT / "notebooks", copy / "notebooks",
                    ignore=shutil.ignore_patterns("__pycache__", ".ipynb_checkpoints", "build"))
    shutil.copytree(ROOT / "tests", copy / "tests",
                    ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "stub.py").write_text(STUB)
    venv = folder / "venv"
    (venv / "bin").mkdir(parents=True)
    (venv / "bin" / "python").symlink_to(sys.executable)
    (venv / ".installed").touch()
    return copy


@pytest.fixture
def fresh(tmp_path):
    """A copy of the project that make has not built."""
    return copy_project(tmp_path)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """A copy of the project, built once (each test gets its own copy of it)."""
    folder = tmp_path_factory.mktemp("built")
    make(copy_project(folder))
    return folder


@pytest.fixture
def project(built, tmp_path):
    """A copy of the built project, file times and all (copy2), so make sees what it left."""
    shutil.copytree(built, tmp_path, dirs_exist_ok=True, symlinks=True)
    return tmp_path / "project"


def make(project: Path, *arguments: str) -> tuple[list[str], str]:
    """``make report`` (or ``arguments``) in ``project``; returns what it asked the stub to do
    (``cache <chapter>``, ``report``) and what it printed."""
    build = project.parent / "build"
    asked = project.parent / "asked"
    asked.unlink(missing_ok=True)
    time.sleep(0.02)  # file times have a resolution of a few milliseconds
    result = subprocess.run(
        ["make", "--no-print-directory", *(arguments or ["report"]),
         f"VENV={project.parent / 'venv'}", f"TOOLS={sys.executable} stub.py"],
        cwd=project, capture_output=True, text=True, timeout=120, check=False,
        env={**os.environ, "GLIDER_BUILD": str(build), "MAKEFLAGS": ""})
    assert result.returncode == 0, result.stderr
    lines = asked.read_text().split("\n") if asked.exists() else []
    return sorted(line.strip() for line in lines if line.strip()), result.stdout


def edit(path: Path, change) -> None:
    """Change one notebook (a parsed .ipynb) in place, as an editor saves it."""
    notebook = json.loads(path.read_text(encoding="utf-8"))
    change(notebook)
    time.sleep(0.02)
    path.write_text(json.dumps(notebook, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")


def first(notebook: dict, kind: str) -> dict:
    return next(cell for cell in notebook["cells"] if cell["cell_type"] == kind)


def touch(path: Path) -> None:
    time.sleep(0.02)
    os.utime(path)


EVERY_CHAPTER = sorted([*(f"cache {name}" for name in CHAPTERS), "report"])


def test_the_first_build_executes_every_chapter_and_the_second_nothing(fresh):
    assert make(fresh)[0] == EVERY_CHAPTER
    asked, printed = make(fresh)
    assert asked == []
    assert "nothing changed since the last build" in printed


def test_editing_prose_re_executes_nothing_but_puts_the_book_together_again(project):
    edit(project / "notebooks" / "03_simulation.ipynb",
         lambda nb: first(nb, "markdown")["source"].append("\nOne more sentence."))
    assert make(project)[0] == ["report"]
    assert make(project)[0] == []


def test_a_chapter_summary_is_prose(project):
    edit(project / "notebooks" / "02_step_size.ipynb",
         lambda nb: nb["metadata"].update(summary="Another summary."))
    assert make(project)[0] == ["report"]


def test_editing_a_code_cell_re_executes_that_chapter_only(project):
    edit(project / "notebooks" / "03_simulation.ipynb",
         lambda nb: first(nb, "code")["source"].append("\n# a comment is code"))
    assert make(project)[0] == ["cache 03_simulation", "report"]


def test_the_helper_a_module_beside_the_chapters_or_the_executor_re_executes_every_chapter(
        project):
    for changed in ("glider_helpers.py", "notebooks/course.py", "notebooks/reproduction.py",
                    "tests/nbrun.py"):
        touch(project / changed)
        assert make(project)[0] == EVERY_CHAPTER, changed


def test_the_lock_re_executes_every_chapter(project):
    touch(project / "environment.txt")
    # -n: the lock would also rebuild the venv, which this copy's stub venv cannot do.
    _, printed = make(project, "-n", str(project.parent / "build" / "report" / "index.html"))
    executed = sorted(line.split()[3] for line in printed.splitlines()
                      if "stub.py cache " in line)
    assert executed == [f"notebooks/{name}.ipynb" for name in CHAPTERS]


def test_the_book_s_own_code_puts_it_together_again_without_executing(project):
    # The digest's code too: the digests are computed again, and are the same.
    for changed in ("tests/book.py", "tests/nbcache.py"):
        touch(project / changed)
        assert make(project)[0] == ["report"], changed


@pytest.mark.parametrize("removed", ["report/index.html", "ledger.csv",
                                     "report/03_simulation.html", "ledger/02_step_size.json"])
def test_a_removed_output_is_put_together_again_from_the_cache(project, removed):
    (project.parent / "build" / removed).unlink()
    assert make(project)[0] == ["report"]


STORED = ROOT / "notebooks" / "03_simulation.ipynb"


def test_the_digest_is_of_the_code_alone():
    notebook = nbcache.read(STORED)
    digest = nbcache.code_digest(notebook)
    prose = json.loads(json.dumps(notebook))
    first(prose, "markdown")["source"] = "Other words."
    prose["metadata"]["summary"] = "Another summary."
    for cell in prose["cells"]:
        if cell["cell_type"] == "code":
            cell["outputs"], cell["execution_count"] = [], None
    assert nbcache.code_digest(prose) == digest
    for change in (lambda cell: cell["source"].append("\n# more"),
                   lambda cell: cell["metadata"].update(tags=["parameters"]),
                   lambda cell: cell.update(id="another-id")):
        code = json.loads(json.dumps(notebook))
        change(next(c for c in code["cells"] if c["cell_type"] == "code"
                    and "parameters" not in c["metadata"].get("tags", [])))
        assert nbcache.code_digest(code) != digest


def test_the_digest_is_rewritten_only_when_it_changes(tmp_path):
    target = tmp_path / "03_simulation.code"
    assert nbcache.write_digest(STORED, target)
    written = target.stat().st_mtime_ns
    time.sleep(0.02)
    assert not nbcache.write_digest(STORED, target)
    assert target.stat().st_mtime_ns == written


def test_a_merge_takes_the_prose_of_the_notebook_and_the_outputs_of_the_execution(tmp_path):
    executed = nbcache.read(STORED)
    source = json.loads(json.dumps(executed))
    first(source, "markdown")["source"] = "The current words."
    for cell in source["cells"]:
        if cell["cell_type"] == "code":
            cell["outputs"] = []
    merged = nbcache.merge(source, executed)
    assert first(merged, "markdown")["source"] == "The current words."
    assert ([c["outputs"] for c in merged["cells"] if c["cell_type"] == "code"]
            == [c["outputs"] for c in executed["cells"] if c["cell_type"] == "code"])
    # Unchanged prose: the very notebook the execution wrote, byte for byte.
    nbformat.write(nbformat.from_dict(nbcache.merge(executed, executed)), tmp_path / "m.ipynb")
    assert (tmp_path / "m.ipynb").read_bytes() == STORED.read_bytes()


def test_a_stale_execution_is_never_merged():
    executed = nbcache.read(STORED)
    source = json.loads(json.dumps(executed))
    first(source, "code")["source"] = "x = 1"
    with pytest.raises(ValueError, match="does not run this notebook's code"):
        nbcache.merge(source, executed)
