"""The report as a book (run by the Makefile through notebook_tools.py; pytest does not
collect this file): every notebook executed and rendered as a chapter page
(``templates/book.html.j2``), the index with the conclusions and the ledger, the shared
assets (CSS, MathJax), and a check that the pages read as a book.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import html
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import textwrap
import unicodedata
from collections import Counter
from pathlib import Path

import nbcache
import nbformat
from nbcheck import ledger_verdicts, verdict_changes
from nbrun import BUILD, NOTEBOOKS, ROOT, execute

import course
import reproduction as rp

BOOK_TITLE = "The glider-trajectory report, executable"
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
.key { border-left: 3px solid #999; padding: 0 1em; background: #f6f6f6; }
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
    # An exercise shows its question and its collapsed answer; the cell the reader fills in
    # and the check only do something in JupyterLab.
    config.TagRemovePreprocessor.remove_cell_tags = {"code-only", "your-answer", "check"}
    # sympy results display as LaTeX (typeset by MathJax), figures as their PNG.
    config.NbConvertBase.display_data_priority = [
        "text/html", "text/markdown", "text/latex", "image/png", "text/plain"]
    return HTMLExporter(config=config)


#: The code cells whose source a page shows: the parameters and the loops a reader should read.
SHOWN_CODE = {"parameters", "show-code"}


def answer_cell(solution: nbformat.NotebookNode,
                check: nbformat.NotebookNode | None = None) -> nbformat.NotebookNode:
    """The model answer of an exercise for a page: a collapsed ``<details>`` holding its code,
    without the ``if answers:`` that keeps it from running in the stored notebook, and the
    model's answer that ``check`` (the exercise's check cell, run by make report) printed."""
    lines = solution.source.split("\n")
    start = lines.index("if answers:") + 1
    code = textwrap.dedent("\n".join(lines[start:]))
    printed = "".join(o.get("text", "") for o in (check or {}).get("outputs", []))
    result = next((line for line in printed.splitlines()
                   if line.startswith(course.MODEL_ANSWER)), "")
    cell = nbformat.v4.new_markdown_cell(
        '<details class="answer"><summary>Show the answer</summary>\n\n'
        f"```python\n{code}\n```\n\n" + (f"{html.escape(result)}\n\n" if result else "")
        + "</details>", metadata={"tags": ["solution"]})
    cell.id = solution.get("id", "answer")  # it takes the solution's place: builds stay identical
    return cell


def render(notebook: Path, report: Path, previous: Path | None = None,
           following: Path | None = None) -> Path:
    """The HTML page of one executed notebook: code hidden except the parameters cell, the
    explorers' default figures, a header and a footer linking the index and the neighbours,
    links between chapters pointing at their pages."""
    nb = nbformat.read(notebook, as_version=4)
    title = chapter_title(notebook)
    nb.metadata["title"] = title
    nb.metadata.pop("widgets", None)  # explorers draw their default here; no widget scripts
    for index, cell in enumerate(nb.cells):
        tags = cell.metadata.get("tags", [])
        if "solution" in tags:
            after = nb.cells[index + 1] if index + 1 < len(nb.cells) else None
            nb.cells[index] = answer_cell(cell, after if after is not None and "check" in
                                          after.metadata.get("tags", []) else None)
        elif cell.cell_type == "code" and not SHOWN_CODE.intersection(tags):
            cell.metadata["transient"] = {"remove_source": True}
    neighbour = {name: {"href": f"{path.stem}.html", "title": chapter_title(path)}
                 for name, path in (("previous", previous), ("next", following)) if path}
    # The executed notebook the page is rendered from, beside the report (make report).
    resources = {"book": {"css": BOOK_CSS, "title": title, **neighbour,
                          "notebook": f"../notebooks/{notebook.stem}.ipynb"}}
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
    with alt text, every link to a file of the build leading to one; every chapter a link to
    the index and to its neighbours; the index a link to every chapter."""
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
        problems += [f"{name}: the link {target} leads nowhere" for target in sorted(links)
                     if target and not EXTERNAL.match(target) and not target.startswith("mailto:")
                     and not (page.parent / target).exists()]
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
details.answer { margin: 0.3em 0 1em 0; padding: 0.3em 0.8em; border-left: 3px solid #4a90d9;
                 background: #f5f8fc; }
details.answer summary { cursor: pointer; font-weight: 600; }
"""


def pins() -> list[tuple[str, str]]:
    """(package, version) as pinned in environment.txt."""
    lines = (ROOT / "environment.txt").read_text(encoding="utf-8").splitlines()
    return [tuple(line.split("==", 1)) for line in lines if "==" in line and
            not line.startswith("#")]


#: The conclusions' sections: (title, the source of the printed values it holds, meaning),
#: each holding one kind of finding (:func:`finding`); there is no fallback.
FINDINGS = (
    ("The report is right", "report",
     "our computation (the converged solution, where there is one) supports the printed value"),
    ("Right but for the last digits, which are MathCAD's literal", "report",
     ("the model gives the printed value except in its last digits, which come from how the "
      "report computed it (MathCAD typed sqrt(m g) as a 7-digit literal): redone with that "
      "literal, the printed value comes back to all its digits")),
    ("The report's own slips", "report",
     ("a unit or a conversion slipped: redone with the slip the printed value comes back, or "
      "the printed value contradicts the report's own data; ours is the value without the "
      "slip")),
    ("A claim about the method that fails", "report",
     ("a step the report chose does not do what the report says it does (on the coupled "
      "system, or across the C_L it uses); the computation shows why")),
    ("The report differs from the model, and why", "report",
     "the model does not give the printed value; the cause"),
    ("An artefact of Euler at 1/64 s", "report",
     "the report's method gives the printed value, the converged solution does not"),
    ("The report contradicts itself", "report", "two places of the report give different values"),
    ("Questions the report leaves open", "report", "what the report does not define or decide"),
    ("Published data against our refinement", "published",
     ("not findings about the report: the refined model of 5 · Refinement (a drag polar fitted "
      "to Table 2.1's L/D = 37) against the manufacturer's and XCSoar's figures for the real "
      "Standard Cirrus, with the relative difference and what is left to explain it")),
    ("Not findings: our inputs, and claims with nothing printed", "report",
     "claims with no verdict to sort: an input of ours, or nothing the report prints"),
)
#: The section of each kind a claim may be given (rp.KINDS).
KIND_SECTIONS = {"printed digits": FINDINGS[1][0], "slip": FINDINGS[2][0],
                 "fails": FINDINGS[3][0]}


def finding(row: dict) -> str:
    """Which of FINDINGS a ledger row belongs to: by its source, its kind, then its verdicts.
    A row that fits none is an error: a new kind of finding needs its own section."""
    method, model = row["method_verdict"], row["model_verdict"]
    if row.get("source", "report") == "published":
        return FINDINGS[8][0]
    if row.get("kind") and _differs(method):  # what kind of finding it is
        return KIND_SECTIONS[row["kind"]]
    if "report inconsistent" in (method, model):
        return FINDINGS[6][0]
    if row.get("question"):
        return FINDINGS[7][0]
    if method == model == "n/a":
        return FINDINGS[9][0]
    if method == "reproduced" and model in ("reproduced", "n/a"):
        return FINDINGS[0][0]
    if model.startswith("differs") and method == "reproduced" and "an artefact of" in row["cause"]:
        return FINDINGS[5][0]
    if model.startswith("differs"):
        return FINDINGS[4][0]
    raise ValueError(f"ledger row {row['id']} ({method} / {model}, kind {row.get('kind')!r}) "
                     "fits no section of the conclusions: give it a kind (rp.KINDS) or the "
                     "conclusions a section")


def _differs(verdict: str) -> bool:
    """Whether a verdict is a finding: neither agreement nor nothing to compare."""
    return verdict not in ("reproduced", "n/a")


def _off(row: dict, column: str = "method") -> str:
    """How far ours (``column``: "method" or "converged") lies from the printed value, as the
    tables show it ("+165 m")."""
    return rp.Claim(**row).offset("method" if column == "method" else "model")


def _shown(row: dict, column: str = "method") -> str:
    """Ours (``column``) to the printed digits, with the unit."""
    return f"{rp.Claim(**row).shown(row[column])} {row['unit']}".rstrip(" -")


#: What a reader of the index alone should take away: (the ids of the rows a finding rests
#: on, the verdict column that carries it, the sentence from those rows' own numbers). A
#: sentence is shown only while every row it rests on still differs in that column.
KEY_FINDINGS = (
    (("F42", "F43"), "method", lambda F42, F43: (
        "§4.4 prints the end state of another flight: its x and y at 2000 s are not those of "
        f"the start it states (ours minus printed: {_off(F42)} in x, {_off(F43)} in y) but of "
        f"the phase-plane start of Table 4.2 — {F42['cause'].split(': gives')[0]}.")),
    (("S0", "D5"), "method", lambda S0, D5: (
        f"Two slips of units: 0.001 rad is {_shown(S0)}, not {S0['report']}°; and the "
        f"'maximum' C_L of {D5['report'].removeprefix('about ')} kg/m is a dimensionless "
        f"c_L,max quoted as kg/m (times 1/2 rho S it is {_shown(D5)}), which the report's own "
        "typical speed contradicts.")),
    (("S6c", "S9", "S10", "S11"), "method", lambda S6c, S9, S10, S11: (
        f"The steps fail on the coupled flight: the speed study's 1/4 s is beyond Euler's "
        f"stability limit on the phugoid (its V error {_shown(S6c)}, against 0.1 m/s), and the "
        f"report's 1/64 s misses its own targets ({_shown(S9)} and {_shown(S10)} against 0.1 "
        f"m/s and 0.001 rad); Euler needs 1/{1 / S11['method']:.0f} s.")),
    (("P1V", "P2V", "P3V"), "model", lambda *peaks: (
        "§4.5's velocity peaks are Euler's: Euler at 1/64 s gives the printed digits, the "
        "converged flight's peaks are lower by "
        f"{_off(peaks[0], 'converged').lstrip('-')} to {_off(peaks[-1], 'converged').lstrip('-')}"
        " — artefacts of the method, not the model.")),
    (("S3b",), "method", lambda S3b: (
        "§3.1.1 sizes the step on a false premise: the largest C_L does not give the largest "
        f"angle error, the smallest does ({_shown(S3b)}, above the 0.001 rad target), so its "
        "own procedure would not pick 1/64 s.")),
)


def key_findings(all_rows: list[tuple[str, dict]]) -> list[str]:
    """The index's key findings (:data:`KEY_FINDINGS`) as HTML list items, each linked to its
    rows; a finding whose rows are missing or no longer differ is left out."""
    by_id = {row["id"]: (name, row) for name, row in all_rows}
    items = []
    for ids, column, sentence in KEY_FINDINGS:
        if not all(i in by_id and _differs(by_id[i][1][f"{column}_verdict"]) for i in ids):
            continue
        links = ", ".join(f'<a href="#{by_id[i][0]}-{i}">{i}</a>' for i in ids)
        items.append(f"<li>{html.escape(sentence(*(by_id[i][1] for i in ids)))} ({links})</li>")
    return items


def relative_difference(row: dict) -> str:
    """How far the model's value (else ours) lies from a published value or range, in per cent."""
    value = row["converged"] if row["converged"] is not None else row["method"]
    if value is None or not row.get("report"):
        return ""
    limits = rp.agreement(row["report"])
    if limits.centre is None and limits.low <= value <= limits.high:
        return f"within {row['report']}"
    reference = (limits.centre if limits.centre is not None
                 else min(max(value, limits.low), limits.high))
    return f"{value / reference - 1:+.1%} from {row['report']} {row['unit']}"


def ledger_html(name: str, claims: list[rp.Claim]) -> str:
    """A chapter's ledger on the index: the chapter's own table (rp.table_markdown) as HTML,
    each row anchored for the conclusions' links and each verdict cell classed for its colour."""
    from bs4 import BeautifulSoup
    from nbconvert.filters import markdown2html

    soup = BeautifulSoup(markdown2html(rp.table_markdown(claims)), features="html.parser")
    verdict_columns = [k for k, (heading, _) in enumerate(rp.COLUMNS)
                       if heading in ("report's method", "model")]
    for row, claim in zip(soup.find("tbody").find_all("tr"), claims, strict=True):
        row["id"] = f"{name}-{claim.id}"
        cells = row.find_all("td")
        for k, which in zip(verdict_columns, ("method", "model"), strict=True):
            verdict = getattr(claim, f"{which}_verdict")
            cells[k]["class"] = verdict.replace(" — ", "-").replace(" ", "-").replace("/", "-")
    return str(soup)


def write_index(build: Path) -> dict[str, dict[str, int]]:
    """``build/report/index.html`` and ``build/ledger.csv`` from the ledgers under ``build``;
    returns the count of each verdict, of the report's method and of the model."""
    ledgers = sorted((build / "ledger").glob("*.json"))
    chapters = [(path.stem, json.loads(path.read_text(encoding="utf-8"))) for path in ledgers]
    all_rows = [(name, row) for name, rows in chapters for row in rows]
    counts = {which: {v: sum(row[f"{which}_verdict"] == v for _, row in all_rows)
                      for v in rp.VERDICTS} for which in ("method", "model")}
    out = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{BOOK_TITLE}</title>", f"<style>{CSS}</style>",
        "</head><body>", f"<h1>{BOOK_TITLE}</h1>",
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
                      '<a href="#ledger">reproduction ledger</a> lists every claim; '
                      '<a href="#how-to-read">how to read</a> its tables. Every claim as a '
                      'table: <a href="../ledger.csv" download>ledger.csv</a>; each chapter '
                      "page links its executed notebook; " + (
                          f'the whole book, to print: <a href="{PDF_NAME}" download>{PDF_NAME}'
                          "</a>.</p>" if (build / "report" / PDF_NAME).exists() else
                          "<code>make pdf</code> prints the whole book.</p>"))]
    findings = key_findings(all_rows)
    if findings:
        out += ['<h2 id="key-findings">What the report gets wrong, in brief</h2>', "<ul>",
                *findings, "</ul>"]
    out += ['<h2 id="conclusions">Conclusions: every finding, sorted by what it is</h2>',
            (f"<p>Each of the {len(all_rows)} claims of the ledger below, in the section of its "
             "kind: a section per kind of finding, none for what fits no kind.</p>")]
    sections = {title: [(name, row) for name, row in all_rows if finding(row) == title]
                for title, _, _ in FINDINGS}
    for title, source, meaning in FINDINGS:
        rows = sections[title]
        if not rows:  # a kind of finding this build does not have
            continue
        out += [f'<h3 data-source="{source}">{html.escape(title)} ({len(rows)})</h3>',
                f"<p>{html.escape(meaning)}.</p>", "<ul>"]
        for name, row in rows:
            why = "; ".join(filter(None, (row["question"] or row["cause"] or row["note"],
                                          rp.Claim(**row).weak())))
            if source == "published":
                why = "; ".join(filter(None, (relative_difference(row), row["cause"], row["note"])))
            out.append(f'<li data-source="{html.escape(row.get("source", "report"))}">'
                       f'<a href="#{name}-{row["id"]}">{html.escape(row["id"])}</a> '
                       f"({html.escape(name)}, §{html.escape(row['section'])}) "
                       f"{html.escape(row['claim'])}" + (f": {html.escape(why)}" if why else "")
                       + "</li>")
        out.append("</ul>")
    from nbconvert.filters import markdown2html

    out += ['<h2 id="ledger">Reproduction ledger</h2>',
            f'<div id="how-to-read" class="key">{markdown2html(rp.HOW_TO_READ)}</div>']
    for which, label in (("method", "report's method"), ("model", "model (converged)")):
        out += [f'<p class="counts"><span>{html.escape(label)}:</span>']
        out += [f"<span>{n} {html.escape(v)}</span>" for v, n in counts[which].items()]
        out += [f"<span>{len(all_rows)} claims</span></p>"]
    for name, rows in chapters:
        title = chapter_title(NOTEBOOKS / f"{name}.ipynb")
        out += [f'<h3><a href="{name}.html">{html.escape(title)}</a></h3>',
                ledger_html(name, [rp.Claim(**row) for row in rows])]
    packages = pins()
    out += ["<h2>Environment</h2>",
            (f"<p>Python {html.escape(platform.python_version())}; packages as pinned in "
             "<code>environment.txt</code>:</p>"), "<p>"]
    out.append(", ".join(f"{html.escape(n)}&nbsp;{html.escape(v)}" for n, v in packages))
    out += ["</p>", "<h2>Rebuild</h2>",
            ("<p><code>make report</code> re-executes a notebook only when its code, the "
             "helper, the modules beside the chapters, the lock or the executor changed (the "
             "executions are kept in the build folder's <code>cache/</code>), then writes the "
             "pages and the executed notebooks; <code>make pdf</code> prints the book; "
             "<code>make test</code> checks the stored notebook outputs; <code>make sweep</code> "
             "runs the parameter sweeps.</p>"),
            "</body></html>"]
    report = build / "report"
    report.mkdir(parents=True, exist_ok=True)
    (report / "index.html").write_text("\n".join(out) + "\n", encoding="utf-8")
    with (build / "ledger.csv").open("w", newline="", encoding="utf-8") as handle:
        fields = ["notebook", *(field.name for field in dataclasses.fields(rp.Claim))]
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for name, row in all_rows:
            writer.writerow({"notebook": name, **{k: row.get(k) for k in fields[1:]}})
    return counts



#: The printed book (make pdf): A4, each chapter on a new page, no navigation, figures and
#: displayed maths never split across pages, the page number at the foot of every page.
PRINT_CSS = """
@page { size: A4; margin: 18mm 14mm;
        @bottom-center { content: counter(page) " / " counter(pages); font: 9pt sans-serif; }
        @top-center { font: 9pt sans-serif; color: #555; } }
section.chapter { break-before: page; }
.book-nav, a.anchor-link { display: none !important; }
img, .MathJax_Display, .jp-OutputArea-output, tr { break-inside: avoid; }
h1, h2, h3, h4, h5 { break-after: avoid; }
.jp-OutputArea-output, .jp-RenderedHTMLCommon pre { overflow: visible !important; }
table { table-layout: fixed; width: 100%; font-size: 7pt; }
td, th { overflow-wrap: anywhere; }
""" + "".join(  # every table is a ledger: its ten columns in widths that fit A4
    f"th:nth-child({k}) {{ width: {w}%; }}\n"
    for k, w in enumerate((5, 6, 15, 5, 9, 9, 9, 9, 9, 24), 1)) + """
body { max-width: none; }
"""
#: Where the printed book goes, beside the pages.
PDF_NAME = "glider-report.pdf"
#: What printed maths must never show: TeX source that MathJax did not typeset, or its errors.
RAW_MATHS = re.compile(r"\\frac|\\operatorname|\$\$|Math input error|Math Processing Error")


PAGE_LINK = re.compile(r"(\d\d_[A-Za-z0-9_]+)\.html(?:#(.*))?|index\.html(?:#(.*))?|#(.*)")


def _link_within(main: object, stems: list[str]) -> None:
    """The printed book's links lead within it: chapter k's ids become ``c<k>-<id>`` (each
    chapter has its own "Overview"), a link to a page or an id on it goes to that place in
    the book, and a link to a file beside the pages (a notebook, the CSV) is left as text."""
    for k, section in enumerate(main.find_all("section", recursive=False)):
        for tag in section.find_all(id=True) if k else []:  # the contents keep theirs
            tag["id"] = f"c{k}-{tag['id']}"
        for link in section.find_all("a", href=True):
            if EXTERNAL.match(link["href"]):
                continue
            match = PAGE_LINK.fullmatch(link["href"])
            if match is None:
                link.unwrap()
                continue
            page, on_page, on_index, here = match.groups()
            if page is not None:
                j = stems.index(page) + 1
                link["href"] = f"#c{j}-{on_page}" if on_page else f"#c{j}"
            elif here is None:  # the index: the contents section
                link["href"] = f"#{on_index}" if on_index else "#contents"
            else:
                link["href"] = f"#c{k}-{here}" if k else f"#{here}"


def write_print_page(report: Path) -> Path:
    """``report/print.html``: the index (with the conclusions) and the five chapters in order,
    one page, each chapter a section that starts a new printed page, every exercise's answer
    open, the navigation left out."""
    from bs4 import BeautifulSoup

    notebooks = sorted(NOTEBOOKS.glob("*.ipynb"))
    chapters = [report / f"{nb.stem}.html" for nb in notebooks]
    book = BeautifulSoup(chapters[0].read_text(encoding="utf-8"), features="html.parser")
    index = BeautifulSoup((report / "index.html").read_text(encoding="utf-8"),
                          features="html.parser")
    book.head.title.string = BOOK_TITLE
    for style in index.head.find_all("style"):
        book.head.append(style)
    printed = book.new_tag("style")
    # Each chapter's title at the head of its pages: a named page per chapter (CSS Paged
    # Media, which Chromium prints), the book's title on the contents' pages.
    printed.string = PRINT_CSS + "".join(
        f"@page {name} {{ @top-center {{ content: {json.dumps(title, ensure_ascii=False)}; }} }}\n"
        f"section.{name} {{ page: {name}; }}\n"
        for name, title in [("contents", BOOK_TITLE)]
        + [(f"chapter-{k}", chapter_title(nb)) for k, nb in enumerate(notebooks, 1)])
    book.head.append(printed)
    main = book.body.main
    main.clear()
    contents = book.new_tag("section", attrs={"class": "contents", "id": "contents"})
    contents.extend(list(index.body.children))
    main.append(contents)
    for k, page in enumerate(chapters, 1):
        chapter = book.new_tag("section", attrs={"class": f"chapter chapter-{k}", "id": f"c{k}"})
        chapter.extend(list(BeautifulSoup(page.read_text(encoding="utf-8"),
                                          features="html.parser").body.main.children))
        main.append(chapter)
    for nav in main.find_all("nav"):
        nav.decompose()
    for details in main.find_all("details"):
        details["open"] = ""
        if details.summary is not None:
            details.summary.string = "Answer"  # no button on paper
    _link_within(main, [nb.stem for nb in notebooks])
    path = report / "print.html"
    path.write_text(str(book), encoding="utf-8")
    return path


def _margins(page: str, number: int) -> tuple[str, bool, str]:
    """A printed page's text split into its running head (the first line), whether its foot
    gives ``number`` ("12 / 61"), and the rest."""
    lines = page.strip().split("\n")
    numbered = [k for k, line in enumerate(lines) if re.fullmatch(rf"{number} / \d+", line)]
    body = [line for k, line in enumerate(lines[1:], 1) if k not in numbered[:1]]
    return lines[0], bool(numbered), "\n".join(body)


def check_pdf(pages: list[str], unembedded: list[str], titles: list[str],
              book_title: str) -> list[str]:
    """What is wrong with a printed book: ``pages`` (each page's text), the fonts it uses but
    does not embed, and the chapter ``titles`` it must hold, each beginning a page. Every
    page is numbered, and its head names its chapter (``book_title`` before the first)."""
    problems = [f"{len(pages)} pages: fewer than one per chapter and the contents"
                ] if len(pages) < len(titles) + 1 else []
    running, begun = book_title, set()
    for k, page in enumerate(pages, 1):
        head, numbered, body = _margins(page, k)
        # A chapter begins with its heading, "<title> — report ..." (the contents' ledger
        # has a heading of the title alone for each chapter).
        running = next((t for t in titles if body.startswith(f"{t} — ")), running)
        begun.add(running)
        problems += [f"page {k}: no page number at its foot"] if not numbered else []
        problems += [f"page {k}: its head reads {head!r}, not {running!r}"
                     ] if head != running else []
        problems += [f"page {k}: raw or broken maths ({match.group()!r})"
                     for match in [RAW_MATHS.search(body)] if match]
    problems += [f"no page begins chapter {title!r}" for title in titles if title not in begun]
    problems += [f"font {name} is not embedded" for name in unembedded]
    return problems


def _pdf_contents(pdf: Path) -> tuple[list[str], list[str]]:
    """Each page's text, and the fonts the PDF uses without embedding them (pypdf)."""
    from pypdf import PdfReader

    reader = PdfReader(pdf)
    unembedded = set()
    for page in reader.pages:
        fonts = (page.get("/Resources") or {}).get("/Font") or {}
        for font in (f.get_object() for f in fonts.values()):
            descriptors = [font.get("/FontDescriptor")] + [
                d.get_object().get("/FontDescriptor") for d in font.get("/DescendantFonts", [])]
            embedded = font.get("/Subtype") == "/Type3" or any(
                d is not None and any(k in d.get_object() for k in
                                      ("/FontFile", "/FontFile2", "/FontFile3"))
                for d in descriptors)
            if not embedded:
                unembedded.add(str(font.get("/BaseFont")))
    # NFKC: the printed ligatures (the "fi" of "Refinement") read as their letters.
    texts = [unicodedata.normalize("NFKC", page.extract_text() or "") for page in reader.pages]
    return texts, sorted(unembedded)


def command_pdf(_words: list[str]) -> int:
    """``make pdf``: the report's pages printed by the system Chromium into one PDF, checked."""
    report = BUILD / "report"
    if not (report / "index.html").exists():
        print("make pdf: there is no report to print: run make report first", file=sys.stderr)
        return 1
    browser = next(filter(None, map(shutil.which, ("chromium", "chromium-browser",
                                                    "google-chrome"))), None)
    if browser is None:
        print("make pdf: needs Chromium, which prints the pages with their maths typeset; on "
              "Debian or Ubuntu: sudo apt-get install chromium", file=sys.stderr)
        return 1
    page = write_print_page(report)
    pdf = report / PDF_NAME
    printed = pdf.with_suffix(".partial.pdf")  # the PDF only once it is checked
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                        "--disable-background-networking", f"--user-data-dir={profile}",
                        "--no-pdf-header-footer", "--virtual-time-budget=120000",
                        f"--print-to-pdf={printed}", page.as_uri()],
                       check=True, capture_output=True, timeout=900)
    texts, unembedded = _pdf_contents(printed)
    titles = [chapter_title(nb) for nb in sorted(NOTEBOOKS.glob("*.ipynb"))]
    problems = check_pdf(texts, unembedded, titles, BOOK_TITLE)
    if problems:
        print(f"make pdf: the printed book ({printed}) is wrong:\n  " + "\n  ".join(problems),
              file=sys.stderr)
        return 1
    printed.replace(pdf)
    page.unlink()  # the page printed is the book's pages again, joined
    write_index(BUILD)  # the index now links the PDF
    problems = check_pages(report)
    if problems:
        print("make pdf: the index with its link to the PDF does not read as a book:\n  "
              + "\n  ".join(problems), file=sys.stderr)
        return 1
    print(f"wrote {pdf} ({len(texts)} pages, the index links it)")
    return 0


REPORT_OUTPUTS = ("notebooks", "report", "ledger", "figures", "ledger.csv")
#: Each chapter's execution, kept between builds (tests/nbcache.py; the Makefile's rules).
CACHE = BUILD / "cache"


def discard_report(build: Path) -> None:
    """Remove what ``make report`` put together, so that nothing stale looks finished."""
    if (build / "report" / PDF_NAME).exists():
        print(f"make report: the old {PDF_NAME} goes with the old report; make pdf prints the "
              "new one", flush=True)
    for name in REPORT_OUTPUTS:
        target = build / name
        # Two chapters executing side by side may both be removing it.
        shutil.rmtree(target, ignore_errors=True) if target.is_dir() else target.unlink(
            missing_ok=True)


def _changed(path: Path) -> str:
    """What a changed prerequisite of a cached execution (make's ``$?``) means to a reader."""
    return "its code changed" if path.suffix == ".code" else f"{path.name} changed"


def command_cache(words: list[str]) -> int:
    """``make report``'s rule for one chapter: ``NOTEBOOK TARGET [CHANGED ...]`` executes the
    notebook into ``TARGET`` (``<build>/cache/<chapter>.ipynb``), its ledger and figures into
    ``<build>/cache/<chapter>/``; ``CHANGED`` (make's ``$?``) says why it runs.

    The assembled report is removed first: it is out of date, and a failed or interrupted
    run must not leave it looking finished. A failed run leaves its executed notebook in
    ``<build>/failed/``; an interrupted one leaves nothing.
    """
    notebook, target, *changed = words
    notebook, target = Path(notebook).resolve(), Path(target).resolve()
    kept = BUILD / "failed" / notebook.name
    why = (", ".join(dict.fromkeys(_changed(Path(p)) for p in changed)) if target.exists()
           else "its last run failed" if kept.exists() else "nothing cached")
    print(f"== {notebook.stem}: executing ({why})", flush=True)
    discard_report(BUILD)
    files = target.with_suffix("")
    shutil.rmtree(files, ignore_errors=True)
    os.environ[course.ANSWERS_ENV] = "1"  # the book shows each model answer, collapsed
    chapters = sorted(NOTEBOOKS.glob("*.ipynb"))
    failed = target.with_suffix(".FAILED.ipynb")
    kept.unlink(missing_ok=True)  # an earlier failure of this chapter
    with contextlib.suppress(OSError):
        kept.parent.rmdir()  # gone when no chapter's failure is left in it
    try:
        execute(notebook, target, {}, files, chapters.index(notebook) % (os.cpu_count() or 1))
    except KeyboardInterrupt:
        failed.unlink(missing_ok=True)
        print(f"\nmake report: interrupted while executing {notebook.stem}; the previous "
              "report was removed", file=sys.stderr)
        return 130
    except Exception as error:  # noqa: BLE001 -- any failure: its notebook is kept, make stops
        kept.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(failed, kept)
        print(f"{notebook.stem} failed:\n{str(error).strip()}\nmake report: the executed "
              f"notebook is {kept}; the previous report was removed", file=sys.stderr)
        return 1
    print(f"== {notebook.stem}: executed", flush=True)
    return 0


def assemble_chapter(notebook: Path, staging: Path, chapters: list[Path]) -> None:
    """One chapter of the book in ``staging``: the current notebook merged with its cached
    execution (:func:`nbcache.merge`), its ledger and figures, and its page."""
    executed = staging / "notebooks" / notebook.name
    executed.parent.mkdir(parents=True, exist_ok=True)
    merged = nbcache.merge(nbcache.read(notebook), nbcache.read(CACHE / notebook.name))
    nbformat.write(nbformat.from_dict(merged), executed)
    # Copied as new files: make compares the report's files with what they are made from.
    shutil.copytree(CACHE / notebook.stem, staging, dirs_exist_ok=True, copy_function=shutil.copy)
    k = chapters.index(notebook)
    render(executed, staging / "report", chapters[k - 1] if k else None,
           chapters[k + 1] if k + 1 < len(chapters) else None)


def command_report(_words: list[str]) -> int:
    """Put the book together from the cached executions (the Makefile re-executed what
    changed), render the pages and the index, and check the pages and the verdicts.

    Everything is made in ``<build>/.report-partial`` and moved into place only when all
    of it succeeded; the previous report is removed first, so a failed or interrupted run
    leaves nothing stale that looks finished.
    """
    build = BUILD
    staging = build / ".report-partial"
    discard_report(build)
    shutil.rmtree(staging, ignore_errors=True)
    chapters = sorted(NOTEBOOKS.glob("*.ipynb"))
    print(f"== the book: the {len(chapters)} chapters' current notebooks, each with the outputs "
          f"of its last execution ({CACHE})", flush=True)
    try:
        for notebook in chapters:
            try:
                assemble_chapter(notebook, staging, chapters)
            except (OSError, ValueError) as error:
                print(f"make report: {notebook.stem}: {error} ({CACHE}); run make report, which "
                      "executes what changed", file=sys.stderr)
                return 1
        counts = write_index(staging)
        for which, label in (("method", "report's method"), ("model", "model")):
            print(f"ledger, {label}: " + ", ".join(f"{n} {v}" for v, n in counts[which].items())
                  + f" ({sum(counts[which].values())} claims)")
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
        # The pages last: make report reads the index's time to say whether it rebuilt.
        for name in sorted(REPORT_OUTPUTS, key=lambda name: name == "report"):
            if (staging / name).exists():
                shutil.move(staging / name, build / name)
    except KeyboardInterrupt:
        print("\nmake report: interrupted; no report was written", file=sys.stderr)
        return 130
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    print(f"open {build / 'report' / 'index.html'}")
    return 0
