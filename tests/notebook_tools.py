"""Notebook pipeline: executes, normalises, checks and renders the notebooks (run by the Makefile).

Sub-commands (pytest does not collect this file)::

    normalize NB.ipynb ...   strip run-specific metadata, merge streams, stable widget ids
    nbval [--probe] NB ...   pytest --nbval over stored notebooks (--probe: the round-off probe)
    run                      one parameterised run into build/runs/ (NB and P from the environment)
    sweep                    the parameter sweeps into build/sweep/
    report                   execute every notebook and render build/report/ and build/ledger.csv

``normalize`` removes what papermill and nbclient record about one particular run
(timestamps, durations), merges consecutive stream outputs (the kernel may split one
print into several chunks) and renames the random ids of widget models, so that
re-executing an unchanged notebook leaves ``git diff`` empty. Outputs are kept.

The round-off probe re-executes the notebooks with g scaled by 1 + 2**-48 in the
helper (GLIDER_ROUNDOFF_PROBE) and numpy's dispatched SIMD code paths switched off
(NPY_DISABLE_CPU_FEATURES), and requires every stored output to come out the same:
a printed number that moves is round-off, and would differ on another CPU.
"""

from __future__ import annotations

import csv
import html
import json
import math
import os
import platform
import re
import shlex
import shutil
import subprocess
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import nbformat

import glider_helpers as gh

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
KERNEL = "glider"
EXPECTED_VERDICTS = ROOT / "tests" / "expected_verdicts.json"
#: Where make writes: build/ beside the project, or the folder named by GLIDER_BUILD.
BUILD = Path(os.environ.get("GLIDER_BUILD") or ROOT / "build")

VOLATILE_CELL_KEYS = ("papermill", "execution", "ExecuteTime")


def normalize(path: Path) -> None:
    """Strip run-specific metadata from one notebook and merge its streams, in place.

    Parameters
    ----------
    path : pathlib.Path
        The notebook file.
    """
    nb = nbformat.read(path, as_version=4)
    nb.metadata.pop("papermill", None)
    for cell in nb.cells:
        for key in VOLATILE_CELL_KEYS:
            cell.metadata.pop(key, None)
        if cell.cell_type == "code":
            cell.outputs = merge_streams(cell.outputs)
    nb = _rename_widget_ids(nb)
    nbformat.write(nb, path)


def merge_streams(outputs: list) -> list:
    """Join consecutive stream outputs of the same name (stdout, stderr) into one."""
    merged: list = []
    for output in outputs:
        previous = merged[-1] if merged else None
        if (output.get("output_type") == "stream" and previous is not None
                and previous.get("output_type") == "stream"
                and previous.get("name") == output.get("name")):
            previous["text"] = previous["text"] + output["text"]
        else:
            merged.append(output)
    return merged


WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
UUID = re.compile(r"(?<![0-9a-f])[0-9a-f]{32}(?![0-9a-f])")


def _rename_widget_ids(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Give widget models ids that depend on their content, not on chance.

    The kernel names each widget model with a random uuid4 and reports the
    models in no fixed order. Here the models are visited depth first from
    the views shown in cell outputs (in cell order), children in the order
    their parent names them, and numbered in that order; the saved state is
    written in the same order.
    """
    holder = nb.metadata.get("widgets", {}).get(WIDGET_STATE)
    if not holder:
        return nb
    state = holder["state"]
    order: list[str] = []

    def visit(model_id: str) -> None:
        if model_id in order or model_id not in state:
            return
        order.append(model_id)
        for child in UUID.findall(json.dumps(state[model_id]["state"])):
            visit(child)

    for cell in nb.cells:
        for output in cell.get("outputs", []):
            view = output.get("data", {}).get(WIDGET_VIEW)
            if view:
                visit(view["model_id"])
    # Models no output shows (rare): after the others, by content.
    rest = sorted(set(state) - set(order),
                  key=lambda k: UUID.sub("", json.dumps(state[k], sort_keys=True)))
    for model_id in rest:
        visit(model_id)
    new_id = {old: f"{k + 1:032x}" for k, old in enumerate(order)}
    holder["state"] = {old: state[old] for old in order}
    text = UUID.sub(lambda m: new_id.get(m.group(0), m.group(0)), json.dumps(nb))
    return nbformat.from_dict(json.loads(text))


# --------------------------------------------------------------------------
# nbval, and the round-off probe
# --------------------------------------------------------------------------
def simd_features_to_disable() -> str:
    """numpy's dispatched SIMD targets that this CPU has (so that disabling them is allowed)."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    return " ".join(f for f in __cpu_dispatch__ if __cpu_features__.get(f))


def probe_environment() -> dict[str, str]:
    """The environment of the round-off probe: last bits of the arithmetic moved."""
    return {"GLIDER_ROUNDOFF_PROBE": "1", "NPY_DISABLE_CPU_FEATURES": simd_features_to_disable()}


def nbval_build(probe: bool) -> Path:
    """Where an nbval run's notebooks write their ledgers and figures."""
    return BUILD / ("probe" if probe else "nbval")


def nbval(paths: list[str], probe: bool = False, extra: list[str] | None = None,
          cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """Run pytest --nbval over stored notebooks (strict: every output compared)."""
    env = {**os.environ, "GLIDER_BATCH": "1", **(probe_environment() if probe else {}),
           "GLIDER_BUILD": str(nbval_build(probe))}
    # One worker per core; loadscope keeps the cells of a notebook together, in order. A
    # single notebook runs in this process's pytest (starting a worker costs seconds).
    workers = (["-n", str(min(len(paths), os.cpu_count() or 1)), "--dist", "loadscope"]
               if len(paths) > 1 else ["-p", "no:xdist"])
    command = [sys.executable, "-m", "pytest", "--nbval", "--nbval-current-env",
               "-p", "no:cacheprovider", "--nbval-sanitize-with",
               str(ROOT / "tests" / "nbval_sanitize.cfg"), *workers, *(extra or []), *paths]
    return subprocess.run(command, cwd=cwd, env=env, check=False)


def command_nbval(words: list[str]) -> int:
    """nbval over the notebooks, then their freshly written ledgers against the reviewed verdicts."""
    probe = "--probe" in words
    paths = [w for w in words if w != "--probe"]
    if probe:
        print(f"round-off probe: {shlex.join(f'{k}={v}' for k, v in probe_environment().items())}")
    build = nbval_build(probe)
    shutil.rmtree(build / "ledger", ignore_errors=True)
    if nbval(paths, probe=probe).returncode:
        return 1
    changes = verdict_changes(ledger_verdicts(build / "ledger"), only=[Path(p).stem for p in paths])
    for change in changes:
        print(f"verdict moved: {change} (edit tests/expected_verdicts.json, with the reason in "
              "the commit message)", file=sys.stderr)
    return 1 if changes else 0


# --------------------------------------------------------------------------
# Executing notebooks: runs, sweeps
# --------------------------------------------------------------------------
def parse_value(text: str) -> object:
    """Read a -p value as papermill does: int, float, True/False/None, else a string."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return {"True": True, "False": False, "None": None}.get(text, text)


def parse_parameters(words: list[str]) -> dict[str, object]:
    """``["-p", "CD", "0.155", ...]`` -> ``{"CD": 0.155, ...}``."""
    parameters: dict[str, object] = {}
    k = 0
    while k < len(words):
        if words[k] not in ("-p", "--parameters") or k + 2 >= len(words):
            raise SystemExit(f"parameters must be given as -p NAME VALUE; got {words[k:]}")
        parameters[words[k + 1]] = parse_value(words[k + 2])
        k += 3
    return parameters


def check_parameters(notebook: Path, parameters: dict[str, object]) -> None:
    """Refuse names the notebook's parameters cell does not define."""
    import papermill

    known = papermill.inspect_notebook(str(notebook))
    unknown = sorted(set(parameters) - set(known))
    if unknown:
        raise SystemExit(
            f"{notebook.name}: unknown parameter(s) {', '.join(unknown)}; "
            f"its parameters cell defines: {', '.join(known)}"
        )


def run_name(notebook: str, parameters: dict[str, object]) -> str:
    """A file-safe name for a run: ``03_simulation__CD=0.155_CL=5.746``."""
    if not parameters:
        return notebook
    text = "_".join(f"{k}={v}" for k, v in parameters.items())
    return f"{notebook}__{re.sub(r'[^A-Za-z0-9=._+-]', '-', text)}"


def execute(notebook: Path, output: Path, parameters: dict[str, object], build: Path,
            progress: bool = True) -> None:
    """Execute one notebook with papermill (cwd notebooks/), its files going to ``build``.

    The executed notebook is written as ``<name>.partial.ipynb`` and renamed when
    the run finishes; a failed or interrupted run leaves ``<name>.FAILED.ipynb``.
    """
    import papermill

    output.parent.mkdir(parents=True, exist_ok=True)
    partial = output.with_suffix(".partial.ipynb")
    failed = output.with_suffix(".FAILED.ipynb")
    for stale in (output, partial, failed):
        stale.unlink(missing_ok=True)
    os.environ["GLIDER_BUILD"] = str(build)
    os.environ["GLIDER_BATCH"] = "1"
    try:
        papermill.execute_notebook(
            str(notebook), str(partial), parameters=parameters, cwd=str(NOTEBOOKS),
            kernel_name=KERNEL, progress_bar=progress, execution_timeout=900,
        )
    except BaseException:
        if partial.exists():
            partial.rename(failed)
        raise
    normalize(partial)
    partial.rename(output)


def command_run(_words: list[str]) -> int:
    """``make run NB=... P="..."``: NB and P come through the environment, never a shell."""
    name = Path(os.environ.get("NB", "")).stem
    if not name:
        raise SystemExit('usage: make run NB=03_simulation P="-p CD 0.155 -p CL 5.746"')
    notebook = NOTEBOOKS / f"{name}.ipynb"
    if not re.fullmatch(r"[A-Za-z0-9_]+", name) or not notebook.exists():
        raise SystemExit(f"NB must name a notebook in notebooks/ "
                         f"({', '.join(p.stem for p in sorted(NOTEBOOKS.glob('*.ipynb')))}); "
                         f"got {os.environ.get('NB')!r}")
    try:
        words = shlex.split(os.environ.get("P", ""))
    except ValueError as error:
        raise SystemExit(f"P could not be read as parameters ({error})") from None
    parameters = parse_parameters(words)
    check_parameters(notebook, parameters)
    label = run_name(name, parameters)
    folder = BUILD / "runs" / label
    try:
        execute(notebook, folder / f"{label}.ipynb", parameters, folder)
    except Exception as error:  # noqa: BLE001 -- said in one line; the failed notebook is kept
        failed = folder / f"{label}.FAILED.ipynb"
        print(f"make run: {name} failed ({type(error).__name__}); the executed notebook is "
              f"{failed.relative_to(ROOT) if failed.is_relative_to(ROOT) else failed}",
              file=sys.stderr)
        return 1
    print(f"wrote {(folder / f'{label}.ipynb')} and its ledger and figures")
    return 0


TABLE_4_1_CASES = ((0.155, 5.746), (0.04, 1.48), (0.009, 0.1), (1.15, 1.74))
SWEEP_V0 = (10.0, 20.0, 30.0, 40.0)  # m/s, the report's initial range
SWEEP_THETA0 = tuple(round(k * math.pi / 8, 6) for k in range(-2, 3))  # rad, -pi/4 ... pi/4


def sweep_plan() -> list[tuple[str, dict[str, object]]]:
    """The runs of ``make sweep``: Table 4.1's cases, and a grid of starts."""
    plan: list[tuple[str, dict[str, object]]] = [
        ("04_validation", {"CD": cd, "CL": cl}) for cd, cl in TABLE_4_1_CASES
    ]
    plan += [("03_simulation", {"V0": v, "theta0": th}) for v in SWEEP_V0 for th in SWEEP_THETA0]
    return plan


def command_sweep(_words: list[str]) -> int:
    plan = sweep_plan()
    rows = []
    for number, (name, parameters) in enumerate(plan, 1):
        label = run_name(name, parameters)
        folder = BUILD / "sweep" / label
        start = time.perf_counter()
        error = ""
        try:
            execute(NOTEBOOKS / f"{name}.ipynb", folder / f"{label}.ipynb", parameters, folder,
                    progress=False)
            status = "ok"
        except Exception as exc:  # noqa: BLE001 -- a failed run is listed; the sweep goes on
            status, error = "failed", " ".join(str(exc).split())[:300]
        print(f"[{number}/{len(plan)}] {label}: {status} ({time.perf_counter() - start:.1f} s)",
              flush=True)
        row: dict[str, object] = {"run": label, "notebook": name, "status": status,
                                  "error": error, **{f"param {k}": v for k, v in parameters.items()}}
        ledger = folder / "ledger" / f"{name}.json"
        if status == "ok" and ledger.exists():
            for claim in json.loads(ledger.read_text(encoding="utf-8")):
                row[f"{claim['id']} {claim['claim']} ({claim['unit']})"] = claim["method"]
        rows.append(row)
    columns: list[str] = []
    for row in rows:
        columns += [c for c in row if c not in columns]
    summary = BUILD / "sweep" / "summary.csv"
    with summary.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    failed = sum(row["status"] != "ok" for row in rows)
    print(f"wrote {summary}: {len(rows)} runs, {failed} failed")
    return 1 if failed else 0


# --------------------------------------------------------------------------
# Verdicts under review
# --------------------------------------------------------------------------
def _pair(method: str, model: str) -> str:
    """The two verdicts of a claim as one reviewed string, "report's method / model"."""
    return f"{method} / {model}"


def stored_verdicts(notebook: Path) -> dict[str, str]:
    """Claim id -> "method / model" verdicts, from the reproduction table stored in a
    notebook's last cell."""
    cells = [c for c in nbformat.read(notebook, as_version=4).cells if c.cell_type == "code"]
    text = "".join(o.get("data", {}).get("text/plain", "") for o in cells[-1].outputs)
    verdicts = {}
    for line in text.splitlines()[2:]:
        if line.startswith("    "):
            continue  # a row's cause and note
        fields = line.split(" | ")
        verdicts[fields[0]] = _pair(*(f.split(" (")[0] for f in fields[7:9]))
    return verdicts


def ledger_verdicts(ledgers: Path) -> dict[str, dict[str, str]]:
    """Notebook -> claim id -> "method / model" verdicts, from the JSON ledgers a run wrote."""
    return {path.stem: {row["id"]: _pair(row["method_verdict"], row["model_verdict"])
                        for row in json.loads(path.read_text(encoding="utf-8"))}
            for path in sorted(ledgers.glob("*.json"))}


def verdict_changes(found: dict[str, dict[str, str]], only: list[str] | None = None) -> list[str]:
    """What differs from the reviewed verdicts in tests/expected_verdicts.json, line by line.

    ``only`` restricts the comparison to those notebooks (a partial run).
    """
    expected = {name: rows for name, rows in
                json.loads(EXPECTED_VERDICTS.read_text(encoding="utf-8")).items()
                if not name.startswith("_") and (only is None or name in only)}
    changes = []
    for name in sorted(set(expected) | set(found)):
        want, got = expected.get(name, {}), found.get(name, {})
        for claim in sorted(set(want) | set(got)):
            if want.get(claim) != got.get(claim):
                changes.append(f"{name} {claim}: reviewed {want.get(claim, '(none)')!r}, "
                               f"now {got.get(claim, '(none)')!r}")
    return changes


# --------------------------------------------------------------------------
# The report index
# --------------------------------------------------------------------------
SUMMARY = (
    "The 2017 MathMod (TU Delft) report <em>Investigation of Gliders Trajectory</em> models a "
    "glider as a point mass in a vertical plane (its equations 2.1&ndash;2.4), sizes Euler's "
    "step, flies the glider, and validates the model against its equilibrium, the eigenvalues "
    "of its Jacobian and the phugoid period. Each chapter below re-executes that study: every "
    "number the report prints is recomputed with the report's own method and step, and against "
    "an independent converged solution (scipy's DOP853 at rtol = 1e-12), and gets a computed "
    "verdict."
)
CITATION = (
    "Anil Kutuwo and Vu Le, <em>Mathematical Modelling: Investigation of Gliders Trajectory</em>, "
    "project report for the MathMod MOOC (Mathematical Modelling Basics), TU Delft, 27 June 2017."
)
CSS = """
.citation { font-style: italic; }
.tally { color: #555; font-size: 0.9em; }
body { font-family: system-ui, sans-serif; max-width: 75em; margin: 2em auto; padding: 0 1em; }
table { border-collapse: collapse; width: 100%; font-size: 0.9em; margin-bottom: 1.5em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #eee; }
td.differs-unexplained, td.report-inconsistent { background: #fde2e2; }
td.differs-explained { background: #fff4d6; }
td.n-a { color: #777; }
.rule { font-style: italic; }
.counts span { margin-right: 1.5em; font-weight: bold; }
code { background: #f4f4f4; padding: 0 0.2em; }
"""


def _heading(notebook: Path) -> str:
    for cell in nbformat.read(notebook, as_version=4).cells:
        if cell.cell_type == "markdown" and cell.source.startswith("# "):
            return cell.source.splitlines()[0][2:].strip()
    return notebook.stem


def chapter_title(notebook: Path) -> str:
    """The chapter's name as a reader sees it: "2 · Step size" (its heading, before " — ")."""
    return _heading(notebook).split(" — ")[0].strip()


def chapter_summary(notebook: Path) -> str:
    """One line on what the chapter does: its notebook's ``summary`` metadata."""
    summary = nbformat.read(notebook, as_version=4).metadata.get("summary", "")
    if not summary:
        raise ValueError(f"{notebook.name} has no 'summary' in its notebook metadata")
    return summary


DEFAULT_ALT = "No description has been provided for this image"
#: MathJax 2.7 from the pinned jupyter-server-mathjax package, copied beside the pages.
MATHJAX_URL = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
BOOK_CSS = "notebook.css"
TEMPLATES = ROOT / "tests" / "templates"
CHAPTER_LINK = re.compile(r'href="(\d\d_[A-Za-z0-9_]+)\.ipynb(#[^"]*)?"')


def _exporter(template: str | None = None) -> object:
    from nbconvert import HTMLExporter
    from traitlets.config import Config

    config = Config()
    config.HTMLExporter.mathjax_url = MATHJAX_URL
    if template:
        config.HTMLExporter.extra_template_paths = [str(TEMPLATES)]
        config.HTMLExporter.template_file = template
        # The highlighting CSS goes into the shared file with the rest (write_book_assets).
        config.CSSHTMLHeaderPreprocessor.enabled = False
    config.TemplateExporter.exclude_input_prompt = True
    config.TemplateExporter.exclude_output_prompt = True
    config.TagRemovePreprocessor.enabled = True
    config.TagRemovePreprocessor.remove_cell_tags = {"code-only"}
    # sympy results display as LaTeX (typeset by MathJax), figures as their PNG.
    config.NbConvertBase.display_data_priority = [
        "text/html", "text/markdown", "text/latex", "image/png", "text/plain"]
    return HTMLExporter(config=config)


def render(notebook: Path, report: Path, previous: Path | None = None,
           following: Path | None = None) -> Path:
    """The HTML page of one executed notebook: code hidden except the parameters cell, the
    explorers' default figures, a header and a footer linking the index and the neighbours,
    links between chapters pointing at their pages."""
    nb = nbformat.read(notebook, as_version=4)
    title = chapter_title(notebook)
    nb.metadata["title"] = title
    nb.metadata.pop("widgets", None)  # explorers draw their default here; no widget scripts
    for cell in nb.cells:
        if cell.cell_type == "code" and "parameters" not in cell.metadata.get("tags", []):
            cell.metadata["transient"] = {"remove_source": True}
    neighbour = {name: {"href": f"{path.stem}.html", "title": chapter_title(path)}
                 for name, path in (("previous", previous), ("next", following)) if path}
    resources = {"book": {"css": BOOK_CSS, "title": title, **neighbour}}
    body, _ = _exporter("book.html.j2").from_notebook_node(nb, resources=resources)
    report.mkdir(parents=True, exist_ok=True)
    page = report / f"{notebook.stem}.html"
    # The reproduction tables link the conclusions as JupyterLab sees them (from notebooks/).
    body = body.replace('href="../build/report/index.html', 'href="index.html')
    page.write_text(CHAPTER_LINK.sub(r'href="\1.html\2"', body), encoding="utf-8")
    return page


def write_book_assets(report: Path) -> None:
    """What every page shares: the CSS of nbconvert's lab page (once, not in every page), the
    index's style, and MathJax, so that nothing is fetched from the network."""
    import jupyter_server_mathjax
    from bs4 import BeautifulSoup

    empty = nbformat.v4.new_notebook(metadata={"language_info": {"name": "python"}})
    page, _ = _exporter().from_notebook_node(empty)
    soup = BeautifulSoup(page, features="html.parser")
    css = "\n".join(style.get_text() for style in soup.head.find_all("style"))
    report.mkdir(parents=True, exist_ok=True)
    (report / BOOK_CSS).write_text(css + BOOK_EXTRA_CSS, encoding="utf-8")
    source = Path(jupyter_server_mathjax.__file__).parent / "static"
    shutil.rmtree(report / "mathjax", ignore_errors=True)
    # Translations are left out: MathJax has English built in and loads no others unasked.
    shutil.copytree(source, report / "mathjax", ignore=shutil.ignore_patterns("localization"))


EXTERNAL = re.compile(r"^(?:[a-z][a-z0-9+.-]*:)?//", re.IGNORECASE)
HEADINGS = ("h1", "h2", "h3", "h4", "h5", "h6")
CONTENT = ("p", "li", "table", "pre", "img", "blockquote", "dl", "figure")


def _empty_headings(soup: object) -> list[str]:
    """Headings with nothing under them before the next heading of the same or a higher level."""
    marks = []  # (level or 0 for content, text) in document order
    for tag in soup.body.find_all(True):
        if tag.name in HEADINGS:
            marks.append((int(tag.name[1]), tag.get_text(" ", strip=True).rstrip("¶ ")))
        elif tag.name == "img" or ((tag.name in CONTENT or "jp-OutputArea-output" in
                                    tag.get("class", [])) and tag.get_text(strip=True)):
            marks.append((0, ""))
    empty = []
    for k, (level, text) in enumerate(marks):
        if level:
            following = next((lv for lv, _ in marks[k + 1:] if lv == 0 or lv <= level), None)
            if following != 0:
                empty.append(text)
    return empty


def check_pages(report: Path) -> list[str]:
    """What keeps ``report`` from reading as a book; empty when nothing does.

    Every page: nothing fetched from outside (scripts, styles, images, links in the head or
    the CSS), a title that is not a file name, no heading with nothing under it, every image
    with alt text; every chapter a link to the index and to its neighbours; the index a
    link to every chapter."""
    from bs4 import BeautifulSoup

    chapters = sorted(NOTEBOOKS.glob("*.ipynb"))
    pages = [report / "index.html"] + [report / f"{nb.stem}.html" for nb in chapters]
    problems = [f"{page.name}: missing" for page in pages if not page.exists()]
    for css in report.glob("*.css"):
        if re.search(r"(?:url\(\s*['\"]?|@import\s+['\"])(?:https?:)?//", css.read_text()):
            problems.append(f"{css.name}: loads something from the network")
    for page in (p for p in pages if p.exists()):
        soup = BeautifulSoup(page.read_text(encoding="utf-8"), features="html.parser")
        name = page.name
        for tag in soup.find_all(["script", "link", "img", "iframe", "source"]):
            address = tag.get("src") or tag.get("href") or ""
            if EXTERNAL.match(address):
                problems.append(f"{name}: <{tag.name}> loads {address}")
        title = soup.title.get_text(strip=True) if soup.title else ""
        if not title or re.fullmatch(r"[\w-]*[_.][\w.-]*", title):  # "02_step_size", "a.ipynb"
            problems.append(f"{name}: title {title!r} is a file name or empty")
        problems += [f"{name}: heading {text!r} has nothing under it"
                     for text in _empty_headings(soup)]
        problems += [f"{name}: an image has no alt text" for img in soup.find_all("img")
                     if not img.get("alt", "").strip() or img["alt"] == DEFAULT_ALT]
        links = {a.get("href", "").split("#")[0] for a in soup.find_all("a")}
        if page.name == "index.html":
            wanted = {f"{nb.stem}.html" for nb in chapters}
        else:
            index = [p.name for p in pages].index(page.name)
            wanted = {"index.html", *(pages[j].name for j in (index - 1, index + 1)
                                      if 0 < j < len(pages))}
        problems += [f"{name}: no link to {target}" for target in sorted(wanted - links)]
    return problems


BOOK_EXTRA_CSS = """
.book-nav { font-family: system-ui, sans-serif; font-size: 0.95em; padding: 0.6em 0;
            margin: 0 0 1em 0; border-bottom: 1px solid #ddd; }
.book-nav-bottom { border-bottom: none; border-top: 1px solid #ddd; margin: 2em 0 0 0; }
.book-nav a { text-decoration: none; }
"""


def pins() -> list[tuple[str, str]]:
    """(package, version) as pinned in environment.txt."""
    lines = (ROOT / "environment.txt").read_text(encoding="utf-8").splitlines()
    return [tuple(line.split("==", 1)) for line in lines if "==" in line and
            not line.startswith("#")]


#: The conclusions' sections: (title, the source of the printed values it holds, meaning).
FINDINGS = (
    ("The report is right", "report",
     "our computation (the converged solution, where there is one) supports the printed value"),
    ("The report is wrong, and why", "report", "the model does not give the printed value; the cause"),
    ("An artefact of Euler at 1/64 s", "report",
     "the report's method gives the printed value, the converged solution does not"),
    ("The report contradicts itself", "report", "two places of the report give different values"),
    ("Questions the report leaves open", "report", "what the report does not define or decide"),
    ("Published data against our refinement", "published",
     ("not findings about the report: the refined model of 5 · Refinement (a drag polar fitted "
      "to Table 2.1's L/D = 37) against the manufacturer's and XCSoar's figures for the real "
      "Standard Cirrus, with the relative difference and what is left to explain it")),
)


def finding(row: dict) -> str | None:
    """Which of FINDINGS a ledger row belongs to: by its source first, then (report's
    claims) by its verdicts; a row with an open question goes to the questions."""
    method, model = row["method_verdict"], row["model_verdict"]
    if method == model == "n/a" and not row.get("question"):
        return None
    if row.get("source", "report") == "published":
        return FINDINGS[5][0]
    if row.get("question"):
        return FINDINGS[4][0]
    if model == "report inconsistent":
        return FINDINGS[3][0]
    if model == "reproduced" or (model == "n/a" and method == "reproduced"):
        return FINDINGS[0][0]
    if model.startswith("differs") and method == "reproduced" and "an artefact of" in row["cause"]:
        return FINDINGS[2][0]
    return FINDINGS[1][0]


def relative_difference(row: dict) -> str:
    """How far the model's value (else ours) lies from a published value or range, in per cent."""
    value = row["converged"] if row["converged"] is not None else row["method"]
    if value is None or not row.get("report"):
        return ""
    limits = gh.agreement(row["report"])
    if limits.centre is None and limits.low <= value <= limits.high:
        return f"within {row['report']}"
    reference = (limits.centre if limits.centre is not None
                 else min(max(value, limits.low), limits.high))
    return f"{value / reference - 1:+.1%} from {row['report']} {row['unit']}"


def _verdict_cell(claim: gh.Claim, which: str) -> str:
    verdict = getattr(claim, f"{which}_verdict")
    css = verdict.replace(" — ", "-").replace(" ", "-").replace("/", "-")
    return f'<td class="{css}">{html.escape(claim.verdict_text(which))}</td>'


def write_index(build: Path) -> None:
    """``build/report/index.html`` and ``build/ledger.csv`` from the ledgers under ``build``."""
    ledgers = sorted((build / "ledger").glob("*.json"))
    chapters = [(path.stem, json.loads(path.read_text(encoding="utf-8"))) for path in ledgers]
    all_rows = [(name, row) for name, rows in chapters for row in rows]
    counts = {which: {v: sum(row[f"{which}_verdict"] == v for _, row in all_rows)
                      for v in gh.VERDICTS} for which in ("method", "model")}
    out = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        "<title>The glider-trajectory report, executable</title>", f"<style>{CSS}</style>",
        "</head><body>", "<h1>The glider-trajectory report, executable</h1>",
        f'<p class="citation">{CITATION}</p>', f"<p>{SUMMARY}</p>", "<h2>Chapters</h2>", "<ol>",
    ]
    for notebook in sorted(NOTEBOOKS.glob("*.ipynb")):
        rows = dict(chapters).get(notebook.stem, [])
        tally = "; ".join(
            f"{label}: " + ", ".join(f"{n} {v}" for v, n in Counter(
                row[f"{which}_verdict"] for row in rows).most_common())
            for which, label in (("method", "report's method"), ("model", "model")))
        out.append(f'<li><a href="{notebook.stem}.html">{html.escape(chapter_title(notebook))}'
                   f"</a> — {html.escape(chapter_summary(notebook))}"
                   f'<br><span class="tally">{len(rows)} claims. {html.escape(tally)}</span></li>')
    out += ["</ol>", ('<p>The <a href="#conclusions">conclusions</a> sort every finding; the '
                      '<a href="#ledger">reproduction ledger</a> lists every claim.</p>')]
    out.append('<h2 id="conclusions">Conclusions: every finding, sorted by where its printed '
               'value comes from</h2>')
    for title, source, meaning in FINDINGS:
        rows = [(name, row) for name, row in all_rows if finding(row) == title]
        out += [f'<h3 data-source="{source}">{html.escape(title)} ({len(rows)})</h3>',
                f"<p>{html.escape(meaning)}.</p>", "<ul>"]
        for name, row in rows:
            why = row["question"] or row["cause"] or row["note"]
            if source == "published":
                why = "; ".join(filter(None, (relative_difference(row), row["cause"], row["note"])))
            out.append(f'<li data-source="{html.escape(row.get("source", "report"))}">'
                       f'<a href="#{name}-{row["id"]}">{html.escape(row["id"])}</a> '
                       f"({html.escape(name)}, §{html.escape(row['section'])}) "
                       f"{html.escape(row['claim'])}" + (f": {html.escape(why)}" if why else "")
                       + "</li>")
        out.append("</ul>")
    out += ['<h2 id="ledger">Reproduction ledger</h2>',
            f'<p class="rule">Precision rule: {html.escape(gh.PRECISION_RULE)}</p>']
    for which, label in (("method", "report's method"), ("model", "model (converged)")):
        out += [f'<p class="counts"><span>{html.escape(label)}:</span>']
        out += [f"<span>{n} {html.escape(v)}</span>" for v, n in counts[which].items()]
        out += [f"<span>{len(all_rows)} claims</span></p>"]
    header = ("id", "§", "claim", "unit", "report", "ours (report's method)", "converged",
              "report's method", "model", "cause and note")
    for name, rows in chapters:
        title = chapter_title(NOTEBOOKS / f"{name}.ipynb")
        out += [f'<h3><a href="{name}.html">{html.escape(title)}</a></h3>', "<table><tr>"]
        out += [f"<th>{html.escape(h)}</th>" for h in header] + ["</tr>"]
        for row in rows:
            claim = gh.Claim(**row)
            text = "; ".join(filter(None, (claim.cause, claim.question and
                                           f"open: {claim.question}", claim.note)))
            cells = [claim.id, claim.section, claim.claim, claim.unit, claim.report or "n/a",
                     claim.shown(claim.method), claim.shown(claim.converged)]
            out.append(f'<tr id="{name}-{claim.id}">'
                       + "".join(f"<td>{html.escape(str(c))}</td>" for c in cells)
                       + _verdict_cell(claim, "method") + _verdict_cell(claim, "model")
                       + f"<td>{html.escape(text)}</td></tr>")
        out.append("</table>")
    packages = pins()
    out += ["<h2>Environment</h2>",
            (f"<p>Python {html.escape(platform.python_version())}; packages as pinned in "
             "<code>environment.txt</code>:</p>"), "<p>"]
    out.append(", ".join(f"{html.escape(n)}&nbsp;{html.escape(v)}" for n, v in packages))
    out += ["</p>", "<h2>Rebuild</h2>",
            ("<p><code>make report</code> re-executes every notebook into "
             "<code>build/notebooks/</code> and writes this page; <code>make test</code> checks "
             "the stored notebook outputs; <code>make sweep</code> runs the parameter sweeps.</p>"),
            "</body></html>"]
    report = build / "report"
    report.mkdir(parents=True, exist_ok=True)
    (report / "index.html").write_text("\n".join(out) + "\n", encoding="utf-8")
    with (build / "ledger.csv").open("w", newline="", encoding="utf-8") as handle:
        fields = ["notebook", "id", "section", "claim", "unit", "report", "rule", "method",
                  "converged", "method_verdict", "model_verdict", "cause", "question", "note",
                  "source"]
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for name, row in all_rows:
            writer.writerow({"notebook": name, **{k: row.get(k) for k in fields[1:]}})
    for which, label in (("method", "report's method"), ("model", "model")):
        print(f"ledger, {label}: " + ", ".join(f"{n} {v}" for v, n in counts[which].items()) +
              f" ({len(all_rows)} claims)")



REPORT_OUTPUTS = ("notebooks", "report", "ledger", "figures", "ledger.csv")


def execute_and_render(notebook: Path, build: Path, previous: Path | None,
                       following: Path | None) -> None:
    """One notebook of ``make report``: executed into ``build/notebooks``, then its page."""
    executed = build / "notebooks" / notebook.name
    execute(notebook, executed, {}, build, progress=False)
    render(executed, build / "report", previous, following)


def command_report(_words: list[str]) -> int:
    """Execute every notebook, render the pages and the index, and check the verdicts.

    Everything is made in ``<build>/.report-partial`` and moved into place only when
    all of it succeeded; the previous report is removed first, so a failed or
    interrupted run leaves nothing stale that looks finished.
    """
    build = BUILD
    staging = build / ".report-partial"
    for name in REPORT_OUTPUTS:
        target = build / name
        shutil.rmtree(target) if target.is_dir() else target.unlink(missing_ok=True)
    shutil.rmtree(staging, ignore_errors=True)
    notebooks = sorted(NOTEBOOKS.glob("*.ipynb"))
    try:
        # The notebooks are independent: one process per core executes them.
        with ProcessPoolExecutor(max_workers=min(len(notebooks), os.cpu_count() or 1)) as pool:
            neighbours = zip([None, *notebooks[:-1]], [*notebooks[1:], None], strict=True)
            runs = {pool.submit(execute_and_render, notebook, staging, *around): notebook
                    for notebook, around in zip(notebooks, neighbours, strict=True)}
            failed = []
            for run in as_completed(runs):
                notebook = runs[run]
                if run.exception() is None:
                    print(f"== {notebook.stem}: executed", flush=True)
                    continue
                print(f"make report: notebook {notebook.stem} failed: {run.exception()}",
                      file=sys.stderr)
                failed.append(notebook)
        if failed:
            (build / "failed").mkdir(parents=True, exist_ok=True)
            for notebook in failed:
                shutil.move(staging / "notebooks" / f"{notebook.stem}.FAILED.ipynb",
                            build / "failed" / notebook.name)
            print(f"make report: the executed notebooks are in {build / 'failed'}; no report "
                  "was written", file=sys.stderr)
            return 1
        write_index(staging)
        write_book_assets(staging / "report")
        problems = check_pages(staging / "report")
        if problems:
            print("make report: the pages do not read as a book:\n  " + "\n  ".join(problems),
                  file=sys.stderr)
            return 1
        changes = verdict_changes(ledger_verdicts(staging / "ledger"))
        if changes:
            print("make report: verdicts differ from the reviewed tests/expected_verdicts.json "
                  "(edit that file, with the reason in the commit message):\n  "
                  + "\n  ".join(changes), file=sys.stderr)
            return 1
        for name in REPORT_OUTPUTS:
            if (staging / name).exists():
                shutil.move(staging / name, build / name)
    except KeyboardInterrupt:
        print("\nmake report: interrupted; no report was written", file=sys.stderr)
        return 130
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    print(f"open {build / 'report' / 'index.html'}")
    return 0

COMMANDS = {"nbval": command_nbval, "run": command_run, "sweep": command_sweep,
            "report": command_report}


def main(argv: list[str]) -> int:
    if argv and argv[0] == "normalize" and len(argv) > 1:
        for name in argv[1:]:
            normalize(Path(name))
        return 0
    if argv and argv[0] in COMMANDS:
        return COMMANDS[argv[0]](argv[1:])
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
