"""The book's own pages, written as MyST markdown for the engine: the index (what the book is,
its chapters, how to run it, the key findings), the conclusions (every finding sorted by
what it is) and the ledger (every claim, with the key to its tables), from the ledgers the
chapters wrote. Every claim id links to the place in its chapter that computes it (the
chapter's ``<!-- claims: <id> -->`` comment, a ``(claim-<id>)=`` target on its page).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import platform
import re
from collections import Counter
from pathlib import Path

import nbformat

import reproduction as rp
from book.run import ROOT

BOOK_TITLE = "The glider-trajectory report, executable"
SUMMARY = (
    "The 2017 MathMod (TU Delft) report *Investigation of Gliders Trajectory* "
    "{cite:p}`kutuwo2017` models a glider as a point mass in a vertical plane (its equations "
    "2.1–2.4), sizes Euler's step, flies the glider, and validates the model against its "
    "equilibrium, the eigenvalues of its Jacobian and the phugoid period. Each chapter of this "
    "book re-executes that study: every number the report prints is recomputed with the "
    "report's own method and step, and against an independent converged solution (scipy's "
    "DOP853 at rtol = 1e-12), and gets a computed verdict.")
#: The label of the key to the reproduction tables, on the ledger page.
KEY_LABEL = "ledger-key"
#: The claims a chapter's markdown labels, on a line of their own before the section or
#: paragraph that computes them: ``<!-- claims: s6 s6c -->``, an HTML comment that JupyterLab
#: does not show; the book's page makes each a MyST target, ``(claim-s6c)=`` (book_labels).
CLAIM_LABELS = re.compile(r"^<!-- claims: ([a-z0-9]+(?: [a-z0-9]+)*) -->$", re.MULTILINE)


def book_labels(source: str) -> str:
    """A markdown cell's claim comment as the MyST targets the book's links point to."""
    return CLAIM_LABELS.sub(lambda m: "\n".join(f"(claim-{c})=" for c in m[1].split()), source)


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


def claim_labels(notebook: Path) -> set[str]:
    """The claim ids (lower case) that ``notebook``'s markdown labels."""
    cells = nbformat.read(notebook, as_version=4).cells
    return {label for cell in cells if cell.cell_type == "markdown"
            for labels in CLAIM_LABELS.findall(cell.source) for label in labels.split()}


def exercises_of(notebook: Path) -> int:
    """How many exercises the chapter sets (its cells tagged ``exercise``)."""
    return sum("exercise" in cell.metadata.get("tags", [])
               for cell in nbformat.read(notebook, as_version=4).cells)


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
     ("the model gives the printed value to about 10 of its 20 digits; the rest come from "
      "how the report computed it (MathCAD's sheet: sqrt(m g) typed as a 7-digit literal, fed "
      "into its unsimplified Jacobian): that sheet redone exactly gives back 15-17 of the 20 "
      "digits, and beyond about 16 MathCAD's digits are the noise of its own double "
      "arithmetic")),
    ("The report's own slips", "report",
     ("a unit, a conversion or a copied result slipped: redone with the slip (or with the run "
      "the result was copied from) the printed value comes back, or the printed value "
      "contradicts the report's own data; ours is the value without the slip")),
    ("A claim about the method that fails", "report",
     ("a step the report chose does not do what the report says it does (on the coupled "
      "system, or across the C_L it uses); the computation shows why")),
    ("The report differs from the model, and why", "report",
     "the model does not give the printed value; the cause"),
    ("Euler's digits, printed as the model's", "report",
     ("the report's method gives the printed value to every digit, the converged solution does "
      "not: the report prints digits of Euler's error (false precision), not a wrong number")),
    ("The report contradicts itself", "report", "two places of the report give different values"),
    ("Questions the report leaves open", "report", "what the report does not define or decide"),
    ("Published data against our refinement", "published",
     ("not findings about the report: the refined model of 5 · Refinement (a drag polar fitted "
      "to Table 2.1's L/D = 37) against XCSoar's published polar of the real "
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
    if row.get("kind") and (_differs(method) or _differs(model)):  # what kind of finding
        return KIND_SECTIONS[row["kind"]]
    if "report inconsistent" in (method, model):
        return FINDINGS[6][0]
    if row.get("question"):
        return FINDINGS[7][0]
    if method == model == "n/a":
        return FINDINGS[9][0]
    if method == "reproduced" and model in ("reproduced", "n/a"):
        return FINDINGS[0][0]
    if model.startswith("differs") and method == "reproduced" and "digits are" in row["cause"]:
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
    (("S9", "S10"), "method", lambda S9, S10: (
        f"The step fails on the coupled flight: the report's 1/64 s misses its own targets "
        f"({_shown(S9)} and {_shown(S10)} against 0.1 m/s and 0.001 rad).")),
    (("P1V", "P2V", "P3V"), "model", lambda *peaks: (
        "§4.5 prints Euler's velocity peaks to 7 decimals, and Euler at 1/64 s gives every "
        "printed digit; the converged flight's peaks are lower by "
        f"{_off(peaks[0], 'converged').lstrip('-')} to {_off(peaks[-1], 'converged').lstrip('-')}"
        ": the report's digits carry Euler's error, false precision rather than a wrong "
        "number.")),
    (("S3b",), "method", lambda S3b: (
        "§3.1.1 sizes the step on a false premise: the largest C_L does not give the largest "
        f"angle error, the smallest does ({_shown(S3b)}, above the 0.001 rad target), so its "
        "own procedure would not pick 1/64 s.")),
)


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


def _escape(text: str) -> str:
    """``text`` safe in a cell of a MyST pipe table."""
    return str(text).replace("|", "\\|").replace("\n", " ")


class Links:
    """Where each claim id links: its chapter's label, where the chapter has one."""

    def __init__(self, chapters: list[Path]) -> None:
        self.labelled = {label for notebook in chapters for label in claim_labels(notebook)}
        self.count = 0

    def __call__(self, claim_id: str) -> str:
        label = claim_id.lower()
        if label not in self.labelled:
            return claim_id
        self.count += 1
        return f"{{ref}}`{claim_id} <claim-{label}>`"


def verdict_span(verdict: str) -> str:
    """A verdict as the ledger shows it ("differs — explained (+0.3 m)"), classed for its
    colour by the verdict's words (``differs-explained``, ``n-a``...)."""
    words = next(v for v in sorted(rp.VERDICTS, key=len, reverse=True) if verdict.startswith(v))
    css = re.sub(r"[^a-z]+", "-", words.lower()).strip("-")
    return f"[{_escape(verdict)}]{{.verdict .{css}}}"


def ledger_table(claims: list[rp.Claim], link: Links) -> str:
    """A chapter's ledger on the ledger page: the chapter's own columns (rp.COLUMNS), each id
    linked to its place in the chapter, each verdict classed; the last column, the cause and
    note, as a list under the table (in a column it would take the page)."""
    columns = rp.COLUMNS[:-1]
    lines = ["```{container} full-width ledger-table", "",
             "| " + " | ".join(h for h, _ in columns) + " |", "|" + "---|" * len(columns)]
    notes = []
    for claim in claims:
        cells = [_escape(cell(claim)) for _, cell in columns]
        cells[0] = link(claim.id)
        cells[7] = verdict_span(claim.verdict_text("method"))
        cells[8] = verdict_span(claim.verdict_text("model"))
        lines.append("| " + " | ".join(cells) + " |")
        remarks = rp.COLUMNS[-1][1](claim)
        if remarks:
            notes.append(f"- **{claim.id}**: {remarks}")
    return "\n".join([*lines, "```", "", *notes])


def key_findings(all_rows: list[tuple[str, dict]], link: Links) -> list[str]:
    """The index's key findings (:data:`KEY_FINDINGS`) as list items, each linked to its rows;
    a finding whose rows are missing or no longer differ is left out."""
    by_id = {row["id"]: row for _, row in all_rows}
    items = []
    for ids, column, sentence in KEY_FINDINGS:
        if not all(i in by_id and _differs(by_id[i][f"{column}_verdict"]) for i in ids):
            continue
        links = ", ".join(link(i) for i in ids)
        items.append(f"- {sentence(*(by_id[i] for i in ids))} ({links})")
    return items


def read_ledgers(ledgers: Path) -> list[tuple[str, list[dict]]]:
    """(chapter, its rows) for every ledger ``<chapter>.json`` in ``ledgers``, in order."""
    return [(path.stem, json.loads(path.read_text(encoding="utf-8")))
            for path in sorted(ledgers.glob("*.json"))]


def counts_of(all_rows: list[tuple[str, dict]]) -> dict[str, dict[str, int]]:
    """The count of each verdict, of the report's method and of the model."""
    return {which: {v: sum(row[f"{which}_verdict"] == v for _, row in all_rows)
                    for v in rp.VERDICTS} for which in ("method", "model")}


def _tally(rows: list[dict]) -> str:
    return "; ".join(
        f"{label}: " + ", ".join(f"{n} {v}" for v, n in Counter(
            row[f"{which}_verdict"] for row in rows).most_common())
        for which, label in (("method", "report's method"), ("model", "model")))


def index_page(chapters: list[Path], ledgers: list[tuple[str, list[dict]]], link: Links,
               pdf: str | None) -> str:
    """The book's first page."""
    all_rows = [(name, row) for name, rows in ledgers for row in rows]
    rows_of = dict(ledgers)
    out = [f"# {BOOK_TITLE}", "", SUMMARY, "",
           "## The chapters", ""]
    for notebook in chapters:
        rows = rows_of.get(notebook.stem, [])
        n = exercises_of(notebook)
        out.append(f"1. [{chapter_title(notebook)}]({notebook.name}) — "
                   f"{chapter_summary(notebook)} *{n} exercise{'s' * (n != 1)}; "
                   f"{len(rows)} claims ({_tally(rows)}).*")
    findings = key_findings(all_rows, link)
    if findings:
        out += ["", "## What the report gets wrong, in brief", "", *findings]
    out += ["", "Every finding, sorted by what it is, is in {doc}`the conclusions <conclusions>`; "
            "every claim, with the key to the tables, in {doc}`the ledger <ledger>`. Every claim "
            "as a table: "
            "{download}`ledger.csv <ledger.csv>`"
            + (f"; the whole book, to print: {{download}}`{pdf} <{pdf}>`." if pdf else
               "; `make pdf` prints the whole book."),
            "", "## How to run it", "",
            "```text",
            "make lab      # JupyterLab on the chapters: run, change, explore",
            "make report   # execute what changed, then this book: build/report/index.html",
            "make pdf      # the book printed: build/report/glider-report.pdf",
            "make test     # the unit tests, and every stored output checked by nbval",
            "make run NB=03_simulation P=\"-p CD 0.155\"   # one chapter, other parameters",
            "```", "",
            ("Each chapter page offers its executed notebook (the download button at its top). "
             "`make report` re-executes a chapter only when what decides its outputs changed: its "
            "code, the helper, the modules beside the chapters, the lock, the executor or an "
            "environment variable that changes an output."), "",
            "```{toctree}", ":hidden:", ":caption: Chapters", "",
            *[f"{chapter_title(notebook)} <{notebook.stem}>" for notebook in chapters], "```", "",
            "```{toctree}", ":hidden:", ":caption: The verdicts", "", "conclusions", "ledger",
            "references", "```", ""]
    return "\n".join(out)


def conclusions_page(ledgers: list[tuple[str, list[dict]]], link: Links) -> str:
    """Every finding, in the section of its kind (:data:`FINDINGS`)."""
    all_rows = [(name, row) for name, rows in ledgers for row in rows]
    out = ["# Conclusions: every finding, sorted by what it is", "",
           (f"Each of the {len(all_rows)} claims of {{doc}}`the ledger <ledger>`, in the section "
            "of its "
            "kind: a section per kind of finding, none for what fits no kind."), ""]
    sections = {title: [(name, row) for name, row in all_rows if finding(row) == title]
                for title, _, _ in FINDINGS}
    for title, source, meaning in FINDINGS:
        rows = sections[title]
        if not rows:  # a kind of finding this build does not have
            continue
        out += [f"## {title} ({len(rows)})", "", f"{meaning[0].upper()}{meaning[1:]}.", ""]
        for name, row in rows:
            why = "; ".join(filter(None, (row["question"] or row["cause"] or row["note"],
                                          rp.Claim(**row).weak())))
            if source == "published":
                why = "; ".join(filter(None, (relative_difference(row), row["cause"],
                                              row["note"])))
            out.append(f"- {link(row['id'])} ({name}, §{row['section']}) {row['claim']}"
                       + (f": {why}" if why else ""))
        out.append("")
    return "\n".join(out)


def ledger_page(chapters: list[Path], ledgers: list[tuple[str, list[dict]]],
                link: Links) -> str:
    """Every claim: the key, the counts, each chapter's table, the environment."""
    all_rows = [(name, row) for name, rows in ledgers for row in rows]
    counts = counts_of(all_rows)
    # The tables need the page's width: no contents column beside them.
    out = ["---", "html_theme.sidebar_secondary.remove: true", "---", "",
           "# The reproduction ledger", "", f"({KEY_LABEL})=", "## The key", "",
           rp.HOW_TO_READ, "", "## The counts", ""]
    for which, label in (("method", "report's method"), ("model", "model (converged)")):
        out.append(f"- **{label}:** " + ", ".join(f"{n} {v}" for v, n in counts[which].items())
                   + f" ({len(all_rows)} claims)")
    titles = {notebook.stem: chapter_title(notebook) for notebook in chapters}
    for name, rows in ledgers:
        out += ["", f"## [{titles.get(name, name)}]({name}.ipynb)", "",
                ledger_table([rp.Claim(**row) for row in rows], link)]
    out += ["", "## The environment", "",
            f"Python {platform.python_version()}; packages as pinned in `environment.txt`: "
            + ", ".join(f"{n} {v}" for n, v in pins()) + ".", ""]
    return "\n".join(out)


def write_ledger_csv(ledgers: list[tuple[str, list[dict]]], path: Path) -> None:
    """Every claim as one CSV table."""
    with path.open("w", newline="", encoding="utf-8") as handle:
        fields = ["notebook", *(field.name for field in dataclasses.fields(rp.Claim))]
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for name, rows in ledgers:
            for row in rows:
                writer.writerow({"notebook": name, **{k: row.get(k) for k in fields[1:]}})
