"""The book: Sphinx renders the stored chapters as a book that reads offline; make report trusts
the content of its cache, never file times; one build at a time; nothing complete is deleted.

The render test builds the stored notebooks once (as make report would from executions
that printed what they store; nbval holds the two equal). The fault tests run the real
build with the executor replaced by a stub that "executes" a chapter by copying its stored
notebook, and Sphinx by a stub that writes a page per chapter: what they test is which
chapters execute and which files are written again.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import subprocess
import threading
import time
from pathlib import Path

import nbformat
import pytest
from book import build, cache, check, pages
from bs4 import BeautifulSoup
from docutils import nodes

import reproduction as rp

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
STEMS = [path.stem for path in NOTEBOOKS]


def stored_ledger(notebook: Path) -> list[dict]:
    """The rows the stored notebook's reproduction table published, as the ledger's claims
    (what a run saves), as far as the table shows them."""
    code = [c for c in nbformat.read(notebook, as_version=4).cells if c.cell_type == "code"]
    table = next(o["data"][rp.LEDGER_MIME] for o in code[-1].outputs
                 if rp.LEDGER_MIME in o.get("data", {}))

    def number(text: str) -> float | None:
        try:
            return float(text)
        except ValueError:
            return None

    return [dataclasses.asdict(rp.Claim(
        id=row["id"], section=row["§"], claim=row["claim"], unit=row["unit"],
        report=None if row["report"] == "n/a" else row["report"], rule="",
        method=number(row["ours (report's method)"]), converged=number(row["converged"]),
        method_verdict=row["method_verdict"], model_verdict=row["model_verdict"],
        cause=row["cause and note"], source=row["source"], kind=row.get("kind", ""),
        question=row.get("question", ""))) for row in table]


def fake_execute(notebook: Path, output: Path, _parameters: dict, folder: Path,
                 _position: int = 0) -> None:
    """What executing a chapter leaves: its executed notebook, its ledger, a figure."""
    output.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(notebook, output)
    (folder / "ledger").mkdir(parents=True, exist_ok=True)
    (folder / "ledger" / f"{notebook.stem}.json").write_text(
        json.dumps(stored_ledger(notebook)), encoding="utf-8")
    (folder / "figures").mkdir(exist_ok=True)
    (folder / "figures" / f"{notebook.stem}.png").write_bytes(b"\x89PNG a figure")
    with (folder.parent.parent / "executed.log").open("a") as log:
        log.write(notebook.stem + "\n")


@pytest.fixture
def stubbed(tmp_path, monkeypatch):
    """The build, in ``tmp_path/build``, with stub execution and rendering."""
    folder = tmp_path / "build"
    for name, value in (("BUILD", folder), ("CACHE", folder / "cache"),
                        ("REPORT", folder / "report"), ("PDF", folder / build.PDF_NAME)):
        monkeypatch.setattr(build, name, value)
    monkeypatch.setattr(build, "execute", fake_execute)

    def fake_sphinx(source: Path, output: Path, builder: str = "html") -> None:
        output.mkdir(parents=True)
        for page in source.glob("*.*"):
            if page.suffix in (".md", ".ipynb"):
                (output / f"{page.stem}.html").write_text(page.read_text(encoding="utf-8"))

    monkeypatch.setattr(build, "sphinx", fake_sphinx)
    def fake_finish(source: Path, site: Path) -> None:
        shutil.copytree(source / "_files", site, dirs_exist_ok=True)
        shutil.copyfile(source / "ledger.csv", site / "ledger.csv")

    monkeypatch.setattr(build, "finish_site", fake_finish)
    monkeypatch.setattr(check, "check_site", lambda site, chapters: [])
    for variable in ("GLIDER_EXPLORE_ENDS", "GLIDER_SHOW_ANSWERS"):
        monkeypatch.delenv(variable, raising=False)
    return folder


def executed(folder: Path) -> list[str]:
    """The chapters executed since the last call."""
    log = folder / "executed.log"
    names = log.read_text().split() if log.exists() else []
    log.unlink(missing_ok=True)
    return sorted(names)


def test_a_build_executes_once_then_trusts_its_cache_by_content(stubbed, capsys):
    assert build.report() == 0
    assert executed(stubbed) == STEMS
    index = (stubbed / "report" / "index.html").read_text()
    assert build.report() == 0
    assert executed(stubbed) == []
    assert "nothing changed since the last build" in capsys.readouterr().out
    # A hand-edited cached output never reaches a page: the chapter is executed again.
    entry = stubbed / "cache" / "03_simulation" / cache.EXECUTED
    entry.write_text(entry.read_text().replace("50.8", "99.9"))
    assert build.report() == 0
    assert executed(stubbed) == ["03_simulation"]
    assert "99.9" not in (stubbed / "cache" / "03_simulation" / cache.EXECUTED).read_text()
    # A truncated entry heals on the next build.
    manifest = stubbed / "cache" / "02_step_size" / cache.MANIFEST
    manifest.write_text(manifest.read_text()[:40])
    assert build.report() == 0
    assert executed(stubbed) == ["02_step_size"]
    # A missing ledger is executed again, with no word of the reviewed verdicts.
    (stubbed / "cache" / "04_validation" / "ledger" / "04_validation.json").unlink()
    assert build.report() == 0
    assert executed(stubbed) == ["04_validation"]
    assert "expected_verdicts" not in capsys.readouterr().err
    assert (stubbed / "report" / "index.html").read_text() == index


def test_every_file_of_the_report_is_written_again_when_it_is_missing(stubbed, capsys):
    assert build.report() == 0
    executed(stubbed)
    figure = stubbed / "report" / "figures" / "05_refinement.png"
    figure.unlink()
    assert build.report() == 0
    assert figure.exists() and executed(stubbed) == []  # rendered again, nothing executed
    assert "figures/05_refinement.png in its report is missing" in capsys.readouterr().out
    (stubbed / "report" / "ledger.csv").write_text("edited")
    assert build.report() == 0
    assert (stubbed / "report" / "ledger.csv").read_text().startswith("notebook,id,")


def test_an_environment_variable_that_changes_outputs_leaves_no_trace(stubbed, monkeypatch):
    assert build.report() == 0
    executed(stubbed)
    monkeypatch.setenv("GLIDER_EXPLORE_ENDS", "1")
    assert build.report() == 0
    assert executed(stubbed) == STEMS
    monkeypatch.delenv("GLIDER_EXPLORE_ENDS")
    assert build.report() == 0
    assert executed(stubbed) == STEMS  # the plain build does not serve the other's outputs
    monkeypatch.setenv("GLIDER_BUILD", "/elsewhere")  # where files go changes no output
    assert cache.chapter_key(NOTEBOOKS[0], build.RUN_INPUTS, build.run_environment()) == \
        build.keys(build.run_environment())["01_data"]


def test_a_failed_render_leaves_the_previous_report_as_it_was(stubbed, monkeypatch, capsys):
    assert build.report() == 0
    before = {p: p.read_bytes() for p in (stubbed / "report").rglob("*") if p.is_file()}
    source = build.CHAPTERS[2]
    edited = source.read_text(encoding="utf-8")  # a prose edit, then a render that fails
    monkeypatch.setattr(build, "CHAPTERS", [*build.CHAPTERS])
    monkeypatch.setattr(check, "check_site", lambda site, chapters: ["a page is broken"])
    monkeypatch.setattr(build, "book_key", lambda current: "another book")
    assert build.report() == 1
    assert "a page is broken" in capsys.readouterr().err
    after = {p: p.read_bytes() for p in (stubbed / "report").rglob("*") if p.is_file()}
    assert after == before and source.read_text(encoding="utf-8") == edited
    assert not list(stubbed.glob(".report-partial-*"))


def test_a_failed_chapter_is_kept_and_the_previous_report_stays(stubbed, monkeypatch, capsys):
    assert build.report() == 0
    index = (stubbed / "report" / "index.html").read_bytes()

    def failing(notebook, output, parameters, folder, position=0):
        output.parent.mkdir(parents=True, exist_ok=True)
        output.with_suffix(".FAILED.ipynb").write_text("{}")
        raise RuntimeError("CD must be in [0, 1e+12] kg/m; got -0.1")

    monkeypatch.setattr(build, "execute", failing)
    (stubbed / "cache" / "01_data" / cache.MANIFEST).unlink()
    assert build.report() == 1
    err = capsys.readouterr().err
    assert "01_data failed" in err and "CD must be in [0, 1e+12]" in err
    assert (stubbed / "failed" / "01_data.ipynb").exists()
    assert (stubbed / "report" / "index.html").read_bytes() == index


def test_one_build_at_a_time(tmp_path, capsys):
    """A second build waits for the first, saying who holds the build folder (flock: two
    opens of the lock conflict even within one process, as two builds' do)."""
    held, release = threading.Event(), threading.Event()

    def first_build() -> None:
        with build.one_build_at_a_time(tmp_path, "make report"):
            held.set()
            release.wait(10)

    holder = threading.Thread(target=first_build)
    holder.start()
    held.wait(10)
    threading.Timer(0.5, release.set).start()
    start = time.perf_counter()
    with build.one_build_at_a_time(tmp_path, "make pdf"):
        waited = time.perf_counter() - start
    holder.join(10)
    assert waited > 0.3
    assert f"make pdf: waiting for make report (process {os.getpid()})" in capsys.readouterr().out


def test_the_swap_never_leaves_half_a_report(tmp_path):
    old, new = tmp_path / "report", tmp_path / "new"
    old.mkdir()
    (old / "index.html").write_text("old")
    new.mkdir()
    (new / "index.html").write_text("new")
    build.swap_in(new, old)
    assert (old / "index.html").read_text() == "new" and not new.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def test_the_cache_key_follows_what_decides_the_outputs(tmp_path):
    notebook = tmp_path / "01_data.ipynb"
    shutil.copyfile(NOTEBOOKS[0], notebook)
    helper = tmp_path / "glider_helpers.py"
    helper.write_text("x = 1\n")
    key = cache.chapter_key(notebook, [helper], {})
    nb = nbformat.read(notebook, as_version=4)
    prose = next(c for c in nb.cells if c.cell_type == "markdown")
    prose.source += "\nOne more sentence."
    nbformat.write(nb, notebook)
    assert cache.chapter_key(notebook, [helper], {}) == key  # prose decides no output
    assert cache.chapter_key(notebook, [helper], {"GLIDER_BUILD": "x", "HOME": "y"}) == key
    for changed in ({"GLIDER_SHOW_ANSWERS": "1"}, {"GLIDER_BATCH": "1"},
                    {"NPY_DISABLE_CPU_FEATURES": "AVX2"}):
        assert cache.chapter_key(notebook, [helper], changed) != key
    assert cache.chapter_key(notebook, [helper], {}, {"CD": 0.1}) != key
    helper.write_text("x = 2\n")
    assert cache.chapter_key(notebook, [helper], {}) != key
    code = next(c for c in nb.cells if c.cell_type == "code")
    code.source += "\n1"
    nbformat.write(nb, notebook)
    helper.write_text("x = 1\n")
    assert cache.chapter_key(notebook, [helper], {}) != key


def test_an_entry_is_valid_only_as_it_was_sealed(tmp_path):
    entry = tmp_path / "entry"
    (entry / "ledger").mkdir(parents=True)
    (entry / "ledger" / "a.json").write_text("[]")
    (entry / cache.EXECUTED).write_text("{}")
    assert cache.why_invalid(entry, "k") == "nothing cached"
    cache.seal(entry, "k")
    assert cache.why_invalid(entry, "k") is None
    assert cache.why_invalid(entry, "other") == "what it runs changed"
    (entry / "ledger" / "a.json").write_text("[1]")
    assert cache.why_invalid(entry, "k") == "ledger/a.json in its cache entry was changed"
    (entry / "ledger" / "a.json").unlink()
    assert cache.why_invalid(entry, "k") == "ledger/a.json in its cache entry is missing"
    cache.seal(entry, "k")
    (entry / "stray.png").write_text("x")
    assert cache.why_invalid(entry, "k") == (
        "its cache entry holds stray.png, which was not written with it")
    (entry / cache.MANIFEST).write_text('{"key": ')
    assert cache.why_invalid(entry, "k") == "its cache entry could not be read"


def test_the_merge_keeps_the_notebooks_prose_and_the_executions_outputs():
    executed = cache.read(NOTEBOOKS[2])
    source = json.loads(json.dumps(executed))
    prose = next(c for c in source["cells"] if c["cell_type"] == "markdown")
    prose["source"] = ["A new sentence."]
    source["metadata"]["summary"] = "new summary"
    merged = cache.merge(source, executed)
    assert "A new sentence." in json.dumps(merged) and merged["metadata"]["summary"] == \
        "new summary"
    assert [c.get("outputs") for c in merged["cells"] if c["cell_type"] == "code"] == \
        [c.get("outputs") for c in executed["cells"] if c["cell_type"] == "code"]
    code = next(c for c in source["cells"] if c["cell_type"] == "code")
    code["source"] = ["1 + 1"]
    with pytest.raises(ValueError, match="does not run this notebook's code"):
        cache.merge(source, executed)


def test_the_report_pdf_and_notebooks_recipes_run_nothing_from_tests():
    result = subprocess.run(["make", "-n", "-W", "environment.txt", "report", "pdf",
                             "notebooks", "VENV=.venv-none"], cwd=ROOT, capture_output=True,
                            text=True, check=True)
    recipes = [line for line in result.stdout.splitlines()
               if "-m book" in line or "tests/" in line]
    assert recipes and not [line for line in recipes if "tests/" in line]


# ---- The rendered book (Sphinx, once for the module) ----------------------------------


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The stored chapters rendered by the engine as make report renders them."""
    folder = tmp_path_factory.mktemp("book")
    saved = build.CACHE
    build.CACHE = folder / "cache"
    try:
        current = {}
        for notebook in NOTEBOOKS:
            entry = build.CACHE / notebook.stem
            fake_execute(notebook, entry / cache.EXECUTED, {}, entry)
            current[notebook.stem] = "stored"
        build.write_source(folder / "source", current)
        build.sphinx(folder / "source", folder / "report")
        build.finish_site(folder / "source", folder / "report")
    finally:
        build.CACHE = saved
    return folder / "report"


def test_the_stored_chapters_render_as_a_book_that_reads_offline(site):
    assert check.check_site(site, STEMS) == []
    assert (site / "_static" / "mathjax" / "MathJax.js").exists()
    page = (site / "01_data.html").read_text(encoding="utf-8")
    assert 'src="_static/mathjax/MathJax.js' in page
    # MathJax 2 typesets the maths and the outputs' TeX, which myst-nb marks for MathJax 3 only.
    config = BeautifulSoup(page, "html.parser").find("script", type="text/x-mathjax-config")
    assert "output_area" in config.string and "mathjax_ignore" in config.string
    search = (site / "searchindex.js").read_text(encoding="utf-8")
    assert '"phugoid"' in search
    index = BeautifulSoup((site / "index.html").read_text(encoding="utf-8"), "html.parser")
    assert index.find("meta", attrs={"name": "viewport"})
    assert [a.get_text() for a in index.select("nav.bd-links a")][:5] == [
        pages.chapter_title(path) for path in NOTEBOOKS]
    figures = BeautifulSoup((site / "03_simulation.html").read_text(encoding="utf-8"),
                            "html.parser").find_all("img")
    assert any(img["alt"].startswith("V and θ, V(0) = 30 m/s") for img in figures)
    for stem in STEMS:
        executed = nbformat.read(site / "_sources" / f"{stem}.ipynb", as_version=4)
        assert any(c.get("outputs") for c in executed.cells)  # the notebook, not the page


def test_every_claim_links_to_its_place_in_its_chapter(site):
    ledger = (site / "ledger.html").read_text(encoding="utf-8")
    ids = {row["id"] for nb in NOTEBOOKS for row in stored_ledger(nb)}
    links = [(page, label, text) for page, label, text in re.findall(
        r'<a class="reference internal" href="(\d\d_\w+)\.html#claim-(\w+)">'
        r'<span class="std std-ref">([^<]+)</span></a>', ledger) if text in ids]
    labelled = set().union(*(pages.claim_labels(nb) for nb in NOTEBOOKS))
    assert {label for _, label, _ in links} == labelled
    assert all(label == text.lower() for _, label, text in links)


def test_the_page_check_finds_what_keeps_a_report_from_reading_offline(tmp_path):
    page = ('<html><head><title>{title}</title><script src="{script}"></script></head><body>'
            '<a href="{link}">x</a><img src="a.png" alt="{alt}"></body></html>')
    (tmp_path / "_sources").mkdir()
    (tmp_path / "_sources" / "01_data.ipynb").write_text("{}")
    (tmp_path / "_static").mkdir()
    (tmp_path / "_static" / "a.js").write_text("")
    (tmp_path / "a.png").write_bytes(b"")
    good = dict(title="1 · Data", script="_static/a.js", link="_sources/01_data.ipynb",
                alt="a figure")
    for name in ("index", "ledger", "conclusions", "01_data"):
        (tmp_path / f"{name}.html").write_text(page.format(**good))
    assert check.check_site(tmp_path, ["01_data"]) == []
    (tmp_path / "01_data.html").write_text(page.format(
        title="01_data", script="https://cdn.example.org/MathJax.js", link="../notes.html",
        alt="a.png"))
    (tmp_path / "ledger.html").write_text(page.format(**{**good, "link": "index.html#nowhere"}))
    (tmp_path / "a.png").unlink()
    for name in ("index", "conclusions"):
        (tmp_path / f"{name}.html").write_text(page.format(**{**good, "alt": "x"}).replace(
            '<img src="a.png" alt="x">', ""))
    (tmp_path / "ledger.html").write_text((tmp_path / "ledger.html").read_text().replace(
        '<img src="a.png" alt="a figure">', ""))
    (tmp_path / "theme.css").write_text("@import 'https://fonts.example.org/a.css';")
    problems = check.check_site(tmp_path, ["01_data"])
    assert problems == [
        "theme.css: loads something from the network",
        "01_data.html: <script> loads https://cdn.example.org/MathJax.js",
        "01_data.html: <img> loads a.png, which is not there",
        "01_data.html: title '01_data' is a file name or empty",
        "01_data.html: an image has no alt text",
        "01_data.html: the link ../notes.html leaves the report",
        "01_data.html: does not offer its notebook (_sources/01_data.ipynb)",
        "ledger.html: the link index.html#nowhere leads to no #nowhere on index.html"]


def test_the_conclusions_hold_each_source_in_its_own_sections():
    """Published data compared with our refinement is never a finding about the report."""
    ledger = rp.Ledger("05_refinement", method="Euler")
    for source in rp.SOURCES:
        ledger.add(f"{source}-right", "1", "agrees", "m", "1.0", 1.0, 1.0, source=source)
        ledger.add(f"{source}-wrong", "1", "differs", "m", "1.0", 2.0, 2.0, source=source)
        ledger.add(f"{source}-euler", "1", "artefact", "m", "1.0", 1.0, 2.0, source=source)
        ledger.add(f"{source}-open", "1", "open", "m", "1.0", 1.0, 1.0, question="?",
                   source=source)
        ledger.add(f"{source}-input", "1", "an input", "m", "1.0", 1.0, 1.0, given="fitted",
                   source=source)
        ledger.add(f"{source}-contradicts", "1", "two values", "m", "1.0", 2.0,
                   inconsistent="text vs code", source=source)
    for kind in rp.KINDS:  # a kind sorts a difference; on a row that agrees it changes nothing
        ledger.add(f"report-{kind}", "1", kind, "m", "1.0", 2.0, explained=(1.0, "why"),
                   kind=kind)
        ledger.add(f"report-{kind}-agrees", "1", kind, "m", "1.0", 1.0, kind=kind)
        ledger.add(f"report-{kind}-contradicts", "1", kind, "m", "1.0", 2.0, kind=kind,
                   inconsistent="the report's own data say otherwise")
    rows = [dataclasses.asdict(row) for row in ledger.rows]
    text = pages.conclusions_page([("05_refinement", rows)], pages.Links([]))
    listed, section = {}, None
    for line in text.splitlines():
        if line.startswith("## "):
            section = line[3:].split(" (")[0]
        elif line.startswith("- "):
            listed[line[2:].split(" (")[0]] = section
    assert listed == {
        "report-right": "The report is right",
        "report-wrong": "The report differs from the model, and why",
        "report-euler": "Euler's digits, printed as the model's",
        "report-contradicts": "The report contradicts itself",
        "report-open": "Questions the report leaves open",
        "report-input": "Not findings: our inputs, and claims with nothing printed",
        "report-slip": "The report's own slips",
        "report-fails": "A claim about the method that fails",
        "report-printed digits": "Right but for the last digits, which are MathCAD's literal",
        **{f"report-{kind}-agrees": "The report is right" for kind in rp.KINDS},
        **{f"report-{kind}-contradicts": pages.KIND_SECTIONS[kind] for kind in rp.KINDS},
        **{f"published-{kind}": "Published data against our refinement"
           for kind in ("right", "wrong", "euler", "open", "input", "contradicts")},
    }


def test_the_key_findings_quote_their_rows_and_go_when_a_row_stops_differing():
    def rows(premise_difference):
        ledger = rp.Ledger("02_step_size")
        ledger.add("S3b", "3.1.1", "premise", "rad", "<= 0.001", 0.001 + premise_difference,
                   about_method=True, explained=(0.00076, "sized at the largest C_L"))
        return [("02_step_size", dataclasses.asdict(row)) for row in ledger.rows]

    link = pages.Links([])
    link.labelled = {"s3b"}
    (item,) = pages.key_findings(rows(7e-5), link)
    assert "(0.00107 rad, above the 0.001 rad target)" in item
    assert item.endswith("({ref}`S3b <claim-s3b>`)")
    assert pages.key_findings(rows(-1e-4), link) == []  # it agrees now: not shown


def test_a_row_that_fits_no_section_of_the_conclusions_fails_the_build():
    row = {"id": "Z1", "method_verdict": "differs — explained", "model_verdict": "reproduced",
           "cause": "", "question": "", "source": "report", "kind": ""}
    with pytest.raises(ValueError, match=r"Z1 .* fits no section of the conclusions"):
        pages.finding(row)
    assert pages.finding({**row, "kind": "fails"}) == "A claim about the method that fails"


def test_a_page_notebook_hides_code_but_the_parameters_and_collapses_each_answer():
    merged = cache.read(NOTEBOOKS[0])
    page = build.page_notebook(merged)
    tags = [set(c.metadata.get("tags", [])) for c in page.cells]
    assert not any(t & build.LAB_ONLY for t in tags)
    for cell, cell_tags in zip(page.cells, tags, strict=True):
        if cell.cell_type == "code":
            assert ("remove-input" in cell_tags) != bool(cell_tags & build.SHOWN_CODE)
        assert rp.LEDGER_MIME not in json.dumps(cell.get("outputs", []))
    # The folded key JupyterLab shows becomes the link to the book's key page.
    tables = [o["data"]["text/markdown"] for c in page.cells for o in c.get("outputs", [])
              if "| claim | unit | report |" in o.get("data", {}).get("text/markdown", "")]
    assert tables and all(t.startswith(f"{rp.TABLE_KEY}\n\n") for t in tables)
    stored = ["".join(o.get("data", {}).get("text/markdown", "")) for c in merged["cells"]
              for o in c.get("outputs", [])]
    assert any(text.startswith(rp.TABLE_KEY_LAB) for text in stored)  # what JupyterLab shows
    answers = [c for c in page.cells if "solution" in c.metadata.get("tags", [])]
    assert answers and all(":class: dropdown" in c.source and "if answers:" not in c.source
                           for c in answers)
    assert build.page_notebook(merged) == page  # ids kept: two builds are the same


def test_the_lock_is_released_when_its_holder_fails(tmp_path):
    with pytest.raises(RuntimeError), build.one_build_at_a_time(tmp_path, "a"):
        raise RuntimeError("a build failed")
    start = time.perf_counter()
    with build.one_build_at_a_time(tmp_path, "b"):
        assert time.perf_counter() - start < 0.5


def test_the_book_numbers_its_figures_cites_its_sources_and_links_its_terms(site):
    soups = {stem: BeautifulSoup((site / f"{stem}.html").read_text(encoding="utf-8"),
                                 "html.parser") for stem in STEMS}
    captions = [c.get_text(" ", strip=True) for soup in soups.values()
                for c in soup.select("figure figcaption")]
    numbered = [c for c in captions if re.match(r"Figure [0-9A-Z]+\.[0-9A-Za-z]+ ", c)]
    assert len(numbered) >= 20 and len(numbered) == len(captions)
    assert any(c.startswith("Figure 3.3 ") for c in numbered)  # the report's number kept
    references = BeautifulSoup((site / "references.html").read_text(encoding="utf-8"),
                               "html.parser")
    assert len(references.select("div.citation, dl.citation > dt")) >= 4
    for stem, soup in soups.items():
        assert soup.select('a[href^="references.html#"]'), f"{stem} cites nothing"
    terms = soups["01_data"].select("dl.glossary > dt")
    assert len(terms) >= 25
    term_links = [a for soup in soups.values() for a in soup.select("a.reference")
                  if a.find(class_="std-term")]
    assert len(term_links) >= 40
    into_chapters = [a for page in ("index.html", "ledger.html") for a in BeautifulSoup(
        (site / page).read_text(encoding="utf-8"), "html.parser").find_all("a", href=True)
        if re.match(r"\d\d_\w+\.html#claim-", a["href"])]
    assert len(into_chapters) >= 60


def test_a_build_killed_between_the_swaps_renames_gets_its_report_back(stubbed):
    assert build.report() == 0
    index = (stubbed / "report" / "index.html").read_bytes()
    (stubbed / "report").rename(stubbed / ".report.old-12345")  # the first rename only
    (stubbed / "cache" / ".01_data.partial-12345").mkdir()
    build.discard_leftovers()
    assert (stubbed / "report" / "index.html").read_bytes() == index
    assert not list((stubbed / "cache").glob(".*partial*"))


def test_a_looking_closer_section_is_folded_under_its_heading_and_no_other():
    from book import conf
    from docutils.core import publish_doctree

    doctree = publish_doctree(
        "Chapter\n=======\n\nTaught.\n\n.. _claim-m2:\n\nLooking closer: MathCAD's digits\n"
        "--------------------------------\n\nForensic.\n\nMore forensic.\n\n"
        "The next step\n-------------\n\nTaught again.\n",
        settings_overrides={"report_level": 5})
    conf.collapse_looking_closer(None, doctree)
    closer, after = [s for s in doctree.findall(nodes.section)
                     if s.next_node(nodes.title).astext() != "Chapter"]
    assert [type(c).__name__ for c in closer.children] == ["title", "container"]
    folded = closer.children[1]
    assert folded["classes"] == ["toggle", "looking-closer"]
    assert folded.astext() == "Forensic.\n\nMore forensic."
    assert "claim-m2" in closer["ids"]  # the label still lands on the section
    assert not list(after.findall(nodes.container)) and "Taught again." in after.astext()
