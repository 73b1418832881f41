"""A student's work is theirs: own copies that no make target writes to, newer chapters taken
in with the answers kept, and a make notebooks that never throws away an edit."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from book import lab, run

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def answer_cells(path: Path) -> list[dict]:
    return [c for c in json.loads(path.read_text(encoding="utf-8"))["cells"]
            if lab.ANSWER_TAG in c.get("metadata", {}).get("tags", [])]


def test_the_copies_are_made_once_and_then_left_alone(tmp_path):
    copies = tmp_path / "copies"
    assert lab.prepare(copies) == [nb.stem for nb in NOTEBOOKS]
    mine = copies / NOTEBOOKS[2].name
    mine.write_text(mine.read_text(encoding="utf-8").replace("= None", "= 42.0", 1),
                    encoding="utf-8")
    before = mine.read_bytes()
    assert lab.prepare(copies) == []
    assert mine.read_bytes() == before


def test_an_update_takes_the_newer_chapter_and_keeps_the_answers(tmp_path, monkeypatch):
    stored, copies = tmp_path / "stored", tmp_path / "copies"
    stored.mkdir()
    shutil.copyfile(NOTEBOOKS[2], stored / NOTEBOOKS[2].name)
    monkeypatch.setattr(lab, "NOTEBOOKS", stored)
    lab.prepare(copies)
    mine = copies / NOTEBOOKS[2].name
    notebook = json.loads(mine.read_text(encoding="utf-8"))
    answered = [c for c in notebook["cells"] if lab.ANSWER_TAG in c["metadata"].get("tags", [])]
    answered[0]["source"] = ["my_answer = 1146.0  # your answer: metres\n"]
    mine.write_text(json.dumps(notebook), encoding="utf-8")
    newer = json.loads((stored / NOTEBOOKS[2].name).read_text(encoding="utf-8"))
    prose = next(c for c in newer["cells"] if c["cell_type"] == "markdown")
    prose["source"] = ["# A newer heading\n"]
    (stored / NOTEBOOKS[2].name).write_text(json.dumps(newer), encoding="utf-8")
    [(chapter, kept, lost)] = lab.update(copies)
    assert (chapter, kept, lost) == (NOTEBOOKS[2].stem, len(answered), [])
    updated = json.loads(mine.read_text(encoding="utf-8"))
    assert updated["cells"][0]["source"] == ["# A newer heading\n"]
    assert answer_cells(mine)[0]["source"] == ["my_answer = 1146.0  # your answer: metres\n"]


def test_make_lab_serves_the_copies_and_writes_to_build_lab():
    result = subprocess.run(["make", "-n", "lab", "VENV=.venv-none"], cwd=ROOT,
                            capture_output=True, text=True, check=True)
    assert "--notebook-dir=notebooks/my_copies" in result.stdout
    assert f"GLIDER_BUILD={ROOT}/build/lab" in result.stdout
    ignored = subprocess.run(["git", "check-ignore", "notebooks/my_copies/01_data.ipynb"],
                             cwd=ROOT, capture_output=True, text=True, check=False)
    assert ignored.returncode == 0  # never committed, never judged by make test


def test_make_notebooks_refuses_when_a_notebook_was_saved_while_it_ran(tmp_path, monkeypatch,
                                                                        capsys):
    stored = tmp_path / "notebooks"
    stored.mkdir()
    for notebook in NOTEBOOKS[:2]:
        shutil.copyfile(notebook, stored / notebook.name)
    monkeypatch.setattr(run, "NOTEBOOKS", stored)
    monkeypatch.setattr(run, "BUILD", tmp_path / "build")
    student = stored / NOTEBOOKS[1].name

    def executed_while_a_student_saves(notebooks, folder, parameters=None):
        (folder / "notebooks").mkdir(parents=True)
        for notebook in notebooks:
            (folder / "notebooks" / notebook.name).write_text("{}")
        student.write_text(student.read_text(encoding="utf-8").replace("= None", "= 7.0", 1),
                           encoding="utf-8")
        return []

    monkeypatch.setattr(run, "run_all", executed_while_a_student_saves)
    assert run.command_notebooks([]) == 1
    saved = student.read_text(encoding="utf-8")
    assert "= 7.0" in saved
    assert f"{NOTEBOOKS[1].name} changed while it ran" in capsys.readouterr().err
    assert (stored / NOTEBOOKS[0].name).read_bytes() == NOTEBOOKS[0].read_bytes()


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=[nb.stem for nb in NOTEBOOKS])
def test_every_chapter_has_answer_cells_for_the_update_to_keep(notebook):
    assert answer_cells(notebook)


@pytest.mark.parametrize("chapter", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_every_link_in_a_chapter_works_inside_jupyterlab(chapter):
    # JupyterLab serves the copies, which sit beside one another as the chapters do: a link in
    # the prose or in a stored output must name a chapter (the book's own pages are not there).
    nb = json.loads(chapter.read_text(encoding="utf-8"))
    texts = ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown"]
    texts += ["".join(o.get("data", {}).get("text/markdown", "")) for c in nb["cells"]
              for o in c.get("outputs", [])]
    targets = {m.group(1).split("#")[0] for text in texts
               for m in re.finditer(r"\]\(([^)\s]+)\)", text)}
    local = {t for t in targets if t and not re.match(r"[a-z]+:", t)}
    assert local and all((chapter.parent / t).is_file() for t in local), sorted(local)
