"""The reproduction: the report's claims against our numbers, with computed verdicts.

What this module holds is about the *report*, not the glider (that is ``glider_helpers``):
the ledger of claims each chapter ends with (:class:`Ledger`, :class:`Claim`), the verdict
words (:data:`VERDICTS`), the one precision rule every verdict follows (:data:`PRECISION_RULE`,
:func:`agreement`), how numbers are printed so that stored outputs are the same on every CPU
(:func:`printed`), how a chapter shows and saves its figures (:func:`use_style`,
:func:`describe_figure`, :func:`save_figure`, :data:`BUILD`), and how it shows a table
(:class:`Table`) and an equation with the report's number (:class:`Equation`).  The chapters
import it as ``import reproduction as rp``; the pipeline in ``tests/`` reads the ledgers it
writes, and takes from here where make writes (:func:`build_folder`) and the one rendering of a
ledger table (:func:`table_markdown`), which the book's index shows as well.
"""

from __future__ import annotations

import binascii
import dataclasses
import decimal
import json
import math
import os
import re
import textwrap
import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import matplotlib.pyplot as plt
import sympy as sp

import glider_helpers as gh
from glider_helpers import NUMBER_TEXT, checked_kind, checked_real

__all__ = [
    "BUILD", "COLUMNS", "HOW_TO_READ", "KINDS", "LEDGER_MIME", "PRECISION_RULE", "REPORT_GLIDER",
    "SOURCES", "TABLE_KEY", "TABLE_KEY_LAB", "VERDICTS", "Claim", "Equation", "Ledger", "Table",
    "agreement", "describe_figure", "printed", "save_figure", "use_style",
]

#: The environment variable that names where notebooks write (make sets it).
BUILD_ENV = "GLIDER_BUILD"
#: The project's build folder: everything make writes goes below it.
PROJECT_BUILD = Path(__file__).resolve().parent.parent / "build"


def build_folder(default: Path = PROJECT_BUILD) -> Path:
    """Where make writes: the folder named by :data:`BUILD_ENV`, else ``default``."""
    return Path(os.environ.get(BUILD_ENV) or default)


#: Where notebooks write what they make (figures, ledgers): the folder named by
#: :data:`BUILD_ENV` (make sets it: build/report's own folder for make report,
#: build/runs/... for runs), else build/lab/, so that an interactive session never writes
#: over the report's files.
BUILD = build_folder(PROJECT_BUILD / "lab")
#: A file stem that stays put (no '/', no leading '.').
_FILE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")


#: The glider the report flies (its chosen case 2): the helper's defaults, which are Table
#: 2.1's mass and the report's C_D and C_L.
REPORT_GLIDER = gh.Glider()
#: A verdict, given twice per claim: for ours by the report's method, and for the model
#: (the converged solution).  "differs — explained" needs a computation that reproduces
#: the printed value and says why; "differs — unexplained" lists what was ruled out.
VERDICTS = ("reproduced", "differs — explained", "differs — unexplained", "report inconsistent",
            "n/a")
#: Where a claim's printed value comes from: the report itself, or published data on the real
#: glider that the refined model (05) is compared with -- never a finding about the report.
SOURCES = ("report", "published")
#: What a finding is, where its two verdicts alone do not say it (the book's conclusions sort
#: by it): a "slip" of the report's own (a unit or a conversion: the printed value follows
#: from the slip), a claim about the method that "fails" on the coupled system, or a value
#: right to its "printed digits" whose last digits come from how the report computed it.
KINDS = ("slip", "fails", "printed digits")
#: The most significant digits of a printed value that a verdict compares: a double holds
#: 15 to 17, so the 16th and later printed digits (MathCAD prints 20) cannot be reproduced.
MAX_DIGITS = 15
#: The most significant digits a table shows of ours: our last bits are round-off.
SHOWN_DIGITS = 12
#: The one precision rule of every verdict, printed above every reproduction table.
PRECISION_RULE = (
    "A printed value agrees when ours is within half a unit of its last printed digit "
    "(50.83: ± 0.005), at most the 15th significant digit (all a double holds); an 'about N' "
    "within half a unit of the last significant digit of N (about 900: ± 50); a bound "
    "('<= 0.1') or a range ('36–38.5') as stated. Ours is shown to the digits the report "
    "prints, at most 12 significant (our last bits are round-off).")
#: The key to every reproduction table, shown once, on the book's index (its id
#: "how-to-read"): what the columns hold, the verdict words and the agreement rule.
HOW_TO_READ = (
    "**How to read the reproduction tables.** Each row holds a printed value (*report*) and two "
    "of ours. *Ours* (the report's method) follows the report's own procedure as the report "
    "describes it -- its count, its MathCAD sheet, its step -- never a choice of ours; each row "
    "names that procedure (\"the report's procedure:\", with the section and the report's "
    "words), and where the procedure is too coarse to fail, the note says how coarse. Where "
    "ours is not the claimed quantity, the row's note says what it is (\"ours:\"). "
    "*Converged* computes it from the model solved to a tolerance of 1e-12 (\"-\": nothing to "
    "compute). Each of the two gets a verdict: *reproduced* (it agrees); *differs — explained* "
    "(it does not, and the cause says why: a computation that reproduces the printed value from "
    "something other than that value, ending \"gives\" the value it gets; or, where the "
    "report's method gives the printed digits and the model does not, \"the printed digits are "
    "those of Euler\", its error included); *differs — unexplained* (the "
    "note says what was ruled out); *report inconsistent* (the report contradicts itself, so "
    "no value can agree); *n/a* "
    "(nothing to compare: not the report's parameters, an input, nothing printed, or - in the "
    "model column - a claim about the method, such as a step size, which the model does not "
    "have). The signed number after \"differs\" is ours minus the printed value (or beyond its "
    "range); \"open:\" marks a question the report leaves open; \"weak test\" marks a printed "
    "value so loose (\"about 100\") that its rule admits 10 % or more either way, so that "
    "agreeing says little.\n\n"
    f"**When a value agrees.** {PRECISION_RULE}")
#: Above every chapter's table in JupyterLab, where the book's pages are not served: the key
#: itself, folded (JupyterLab renders <details>; the markdown inside needs the blank lines).
TABLE_KEY_LAB = (
    "<details><summary>The key to this table (what <i>ours</i> is, the verdict words, when a "
    f"value agrees)</summary>\n\n{HOW_TO_READ}\n\n</details>")
#: The same line in the book (make report puts it in place of the folded key): where the key
#: and the sorted findings are.
TABLE_KEY = (
    "> The key to this table (what *ours* is, the verdict words, when a value agrees) is on "
    "the book's [ledger page](ledger.md#ledger-key); every finding, sorted by what it is, in "
    "its [conclusions](conclusions.md) (`make report` writes both).")
#: A printed value whose rule admits at least this fraction of it either way is a weak test.
WEAK_TEST = 0.1
#: The display bundle's machine-readable rows (a vendor type: JupyterLab's JSON viewer
#: would otherwise take the place of the table).
LEDGER_MIME = "application/vnd.glider.ledger+json"



class Agreement(NamedTuple):
    """What a printed value asks of ours: ``low <= ours <= high`` [unit], the rule in words,
    the printed value (None for a bound or range) and the decimals ours is shown with."""

    low: float
    high: float
    rule: str
    centre: float | None
    decimals: int

    @gh.accepts(value=gh.optional(gh.number()))
    def shown(self, value: float | None) -> str:
        """``value`` to the printed decimals (three digits against a bound)."""
        if value is None:
            return "-"
        return f"{value:.3g}" if self.low == -math.inf else f"{value:.{self.decimals}f}"


def agreement(report: str) -> Agreement:
    """The precision rule (:data:`PRECISION_RULE`) applied to a value as the report prints it:
    ``"50.83"``, ``"about 900"``, ``"<= 0.1"`` or ``"36–38.5"``.
    """
    checked_kind("report", report, str, "the printed value as a string, e.g. '50.83'")
    match = re.fullmatch(rf"(about |<= )?({NUMBER_TEXT})(?:–({NUMBER_TEXT}))?", report)
    if match is None or (match[3] and match[1]):
        raise ValueError(f"report must be a number as printed ('50.83'), 'about N', '<= N' or a "
                         f"range 'A–B'; got {report!r}")
    kind, number, upper = match.groups()
    if not all(math.isfinite(float(v)) for v in (number, upper) if v):
        raise ValueError(f"report must print a number within a float's range; got {report!r}")
    if upper and not float(number) < float(upper):
        raise ValueError(f"report's range must run from low to high ('36–38.5'); got {report!r}")
    printed = decimal.Decimal(number)
    _, digits, power = printed.as_tuple()  # power: that of the last printed digit
    significant = len(digits) if printed else 0  # Decimal keeps no leading zeros
    power += max(significant - MAX_DIGITS, 0)  # digits a double cannot hold: not compared
    decimals = max(-power, 0, -decimal.Decimal(upper or "0").as_tuple().exponent)
    # Shown: at most SHOWN_DIGITS significant digits, so that round-off is never printed.
    decimals = min(decimals, max(SHOWN_DIGITS - 1 - (printed.adjusted() if printed else 0), 0))
    if upper or kind == "<= ":
        low = float(number) if upper else -math.inf
        return Agreement(low, float(upper or number), f"{'range' if upper else 'bound'} {report}",
                         None, decimals)
    trailing = len(digits) - len(("".join(map(str, digits))).rstrip("0"))
    if kind and power >= 0 and trailing < len(digits):  # the trailing zeros of "about 900"
        power += trailing
    half = 0.5 * 10.0**power
    slack = half * 1e-9  # keeps a difference of exactly half a unit inside
    return Agreement(float(number) - half - slack, float(number) + half + slack,
                     f"{kind or ''}± {half:g}", float(number), decimals)


@dataclasses.dataclass
class Claim:
    """One claim and its two verdicts: ``id``, ``section``, ``claim``, ``unit``, the printed
    ``report`` value, the ``rule`` it is held to, ``method`` (ours by the report's method) and
    ``converged`` [unit], ``method_verdict`` and ``model_verdict`` (from :data:`VERDICTS`),
    their ``cause``, a ``question`` the report leaves open, a ``note``, the ``source`` of
    the printed value (one of :data:`SOURCES`), where the verdicts alone do not say what
    the finding is, its ``kind`` (one of :data:`KINDS`), ``ours``: what our numbers are
    when they are not the claimed quantity computed the report's way, and the ``procedure``
    of the report that the method column follows (its section and words).
    """

    id: str
    section: str
    claim: str
    unit: str
    report: str | None
    rule: str
    method: float | None
    converged: float | None
    method_verdict: str
    model_verdict: str
    cause: str = ""
    question: str = ""
    note: str = ""
    source: str = "report"
    kind: str = ""
    ours: str = ""
    procedure: str = ""

    def __post_init__(self) -> None:
        checked_kind("kind", self.kind, ("", *KINDS))
        checked_kind("method_verdict", self.method_verdict, VERDICTS)
        checked_kind("model_verdict", self.model_verdict, VERDICTS)
        checked_kind("source", self.source, SOURCES)
        if self.report is not None:
            checked_kind("report", self.report, str, "the printed value as a string, or None")
        for name in ("method", "converged"):  # a number within a float's range, or None
            self.__dict__[name] = gh.optional(gh.number())(name, getattr(self, name))

    @gh.accepts(value=gh.optional(gh.number()))
    def shown(self, value: float | None) -> str:
        """``value`` [unit] to the digits the report prints ("-" when there is none)."""
        if self.report:
            return agreement(self.report).shown(value)
        return "-" if value is None else f"{value:.6g}"

    @gh.accepts(which=gh.one_of("method", "model"))
    def offset(self, which: str) -> str:
        """How far ours (``which``: "method" or "model") lies from the printed value, or beyond
        its bound or range, as the tables show it ("+165 m"); "" unless that verdict differs."""
        verdict, value = ((self.method_verdict, self.method) if which == "method"
                          else (self.model_verdict, self.converged))
        if not verdict.startswith("differs") or value is None or self.report is None:
            return ""
        limits = agreement(self.report)
        off = value - (limits.centre if limits.centre is not None
                       else min(max(value, limits.low), limits.high))
        return f"{off:+.3g} {self.unit}".removesuffix(" -").rstrip()

    @gh.accepts(which=gh.one_of("method", "model"))
    def verdict_text(self, which: str) -> str:
        """The ``which`` ("method" or "model") verdict with how far off ours is, e.g.
        ``"differs — explained (+165 m)"``: from the printed value, or beyond a bound or range."""
        verdict = self.method_verdict if which == "method" else self.model_verdict
        off = self.offset(which)
        return f"{verdict} ({off})" if off else verdict

    def weak(self) -> str:
        """"weak test: ..." when the printed value's rule admits :data:`WEAK_TEST` of it or
        more either way ("about 100": ± 50) and ours agrees with it, else ""."""
        limits = agreement(self.report) if self.report else None
        if (limits is None or not limits.centre
                or "reproduced" not in (self.method_verdict, self.model_verdict)):
            return ""
        spread = (limits.high - limits.low) / 2 / abs(limits.centre)
        return (f"weak test: {limits.rule} admits {spread:.0%} either way"
                if spread >= WEAK_TEST else "")

    def remarks(self) -> str:
        """What ours is (when not the report's way), the cause, the open question, the note and
        whether the test is weak, as the tables show them."""
        return "; ".join(filter(None, (self.procedure and
                                       f"the report's procedure: {self.procedure}",
                                       self.ours and f"ours: {self.ours}", self.cause,
                                       self.question and f"open: {self.question}", self.note,
                                       self.weak())))


#: The columns of every reproduction table, once: heading, and the cell of a claim.
COLUMNS: tuple[tuple[str, Callable[[Claim], str]], ...] = (
    ("id", lambda r: r.id), ("§", lambda r: r.section), ("claim", lambda r: r.claim),
    ("unit", lambda r: r.unit), ("report", lambda r: r.report or "n/a"),
    ("ours (report's method)", lambda r: r.shown(r.method)),
    ("converged", lambda r: r.shown(r.converged)),
    ("report's method", lambda r: r.verdict_text("method")),
    ("model", lambda r: r.verdict_text("model")), ("cause and note", Claim.remarks),
)


def run_differences(parameters: dict, report_parameters: dict, *,
                    glider: Any = None) -> list[str]:
    """What makes a run other than the report's case, one phrase each ("C_D = 0.155 kg/m, the
    report's 0.04"): a ``glider`` of another model or other values than :data:`REPORT_GLIDER`,
    and each of ``parameters`` (by name) that differs from ``report_parameters``."""
    gh.optional(gh.GLIDER)("glider", glider)
    found = []
    if glider is not None and type(glider) is not type(REPORT_GLIDER):
        found.append(f"the model {type(glider).__name__}, not the report's")
    elif glider is not None:
        found += [f"{p.field} = {getattr(glider, p.field):g} {p.unit}, the report's "
                  f"{getattr(REPORT_GLIDER, p.field):g}" for p in glider.model.table
                  if getattr(glider, p.field) != getattr(REPORT_GLIDER, p.field)]
    found += [f"{name} = {value:g}, the report's {report_parameters[name]:g}"
              for name, value in parameters.items() if value != report_parameters.get(name)]
    return found


def this_run(parameters: dict, report_parameters: dict, *, glider: Any = None) -> str:
    """Which case a chapter's run flies, in one line for its first output: the report's, or
    which values differ and what that means for the prose (written for the report's case)."""
    differences = run_differences(parameters, report_parameters, glider=glider)
    if not differences:
        return "This run is the report's case: the prose and the reproduction table are about it."
    # Wrapped to the width of a page's output (no sideways scrolling in the book).
    return textwrap.fill(
        "This run is NOT the report's case: " + "; ".join(differences) + ". The prose was "
        "written for the report's case: where it gives a number, the cells print this run's, "
        "and the reproduction table's verdicts are n/a where a claim depends on what this run "
        "changes.", width=88)


class Ledger:
    """The reproduction table of one notebook, shown and saved (``<BUILD>/ledger/<notebook>.json``).

    Whether the report's printed values apply is decided once, from what the chapter ran:
    its ``glider`` must be the report's (:data:`REPORT_GLIDER`: the same class, so the same
    model and parameter set, and the same values), and its other ``parameters`` (the
    notebook's parameters cell, by name, without the glider's) must equal
    ``report_parameters`` (the values the report used).  Otherwise every claim gets "n/a":
    a glider with one more parameter, or another value of any, is not the report's case.
    ``method`` names the report's
    method in the causes ("Euler at dt = 1/64 s").  Every verdict follows one rule,
    :data:`PRECISION_RULE`.  Displayed, it is a table (markdown), a text and its rows as data
    (:data:`LEDGER_MIME`).
    """

    def __init__(self, notebook: str, parameters: dict | None = None,
                 report_parameters: dict | None = None, *, glider: Any = None,
                 method: str = "the report's method") -> None:
        self.notebook = checked_kind("notebook", notebook, _FILE_NAME, "a file name of letters, "
                                     "digits, '_', '-' and '.' (no '/' or leading '.')")
        for name, values in (("parameters", parameters), ("report_parameters", report_parameters)):
            checked_kind(name, values, dict | type(None), "a dict of values by parameter name")
            for key, value in (values or {}).items():
                checked_real(f"{name}[{key!r}]", value)
        if (parameters is None) != (report_parameters is None) or (
                parameters is not None and set(parameters) != set(report_parameters)):
            raise ValueError(f"parameters and report_parameters must name the same values; got "
                             f"{sorted(parameters or {})} and {sorted(report_parameters or {})}")
        self.report_case = not run_differences(parameters or {}, report_parameters or {},
                                               glider=glider)
        self.method = checked_kind("method", method, str, "a string")
        self.rows: list[Claim] = []

    def add(self, id: str, section: str, claim: str, unit: str, report: str | None,
            method: float | None, converged: float | None = None, *,
            explained: tuple[float, str] | None = None,
            model_explained: tuple[float, str] | None = None, ruled_out: str = "",
            inconsistent: str = "", about_method: bool = False, given: str = "",
            question: str = "", note: str = "", applies: bool | None = None,
            source: str = "report", kind: str = "", ours: str = "",
            procedure: str = "") -> None:
        """Add a claim; both verdicts are computed here by :data:`PRECISION_RULE`.

        ``report``: the value as printed ("50.83", "about 900", "<= 0.1", "36–38.5"), None
        when nothing is printed.  ``method``: ours by the report's method; ``converged``: the
        model's converged value [unit].  ``explained=(value, cause)``: a computation that
        reproduces the printed value and what it did differently; a difference it reproduces
        is "differs — explained".  ``model_explained``: the same for the model's verdict, when
        its cause is another.  ``ruled_out``: what was tried when it stays unexplained.
        ``inconsistent``: where the report contradicts itself.  ``about_method``: a claim
        about the method (a step size): the model verdict is "n/a".  ``given``: why the value
        is an input of ours (both "n/a").  ``applies`` overrides the parameter comparison for
        a claim that rests on fewer parameters.  ``source``: :data:`SOURCES`; ``kind``: what
        the finding is when its verdicts do not say (:data:`KINDS`); ``ours``: what ours is
        when it is not the claimed quantity computed the report's way; ``procedure``: the
        report's own procedure the method column follows, with its section and words (every
        row names one).
        """
        texts = dict(id=id, section=section, claim=claim, unit=unit, note=note, given=given,
                     ruled_out=ruled_out, inconsistent=inconsistent, question=question, ours=ours,
                     procedure=procedure)
        for name, text in (*texts.items(), ("source", source)):
            checked_kind(name, text, SOURCES if name == "source" else str, "a string")
        limits = None if report is None else agreement(report)
        method, converged = (None if v is None else checked_real(name, v) for name, v in
                             (("method", method), ("converged", converged)))
        explained, model_explained = (_explanation(name, pair) for name, pair in
                                      (("explained", explained),
                                       ("model_explained", model_explained)))
        checked_kind("about_method", about_method, bool, "True or False")
        applies = self.report_case if applies is None else checked_kind(
            "applies", applies, bool, "True, False or None")
        verdicts, causes = _verdicts(limits, method, converged, applies, given, inconsistent,
                                     about_method, explained, model_explained, ruled_out,
                                     unit, self.method)
        self.rows = [r for r in self.rows if r.id != id] + [Claim(
            id, section, claim, unit, report if applies else None,
            limits.rule if limits and applies else "", method, converged, *verdicts, causes,
            question, note, source, kind, ours, procedure)]

    def counts(self) -> dict[str, dict[str, int]]:
        """Number of rows per verdict, for each of the two verdicts."""
        return {which: {v: sum(getattr(r, f"{which}_verdict") == v for r in self.rows)
                        for v in VERDICTS} for which in ("method", "model")}

    def save(self) -> Path:
        """Write the rows to ``build/ledger/<notebook>.json`` (strict JSON) and return the path."""
        path = BUILD / "ledger" / f"{self.notebook}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps([dataclasses.asdict(r) for r in self.rows], indent=1,
                          ensure_ascii=False, allow_nan=False)
        path.write_text(text + "\n", encoding="utf-8")
        return path

    def table(self) -> list[dict[str, str]]:
        """The rows as shown, by column heading, with the bare verdicts, the source, the kind
        and the question (what sorts a row into the book's conclusions)."""
        return [{**{heading: cell(r) for heading, cell in COLUMNS}, "method_verdict":
                 r.method_verdict, "model_verdict": r.model_verdict, "source": r.source,
                 "kind": r.kind, "question": r.question} for r in self.rows]

    def __repr__(self) -> str:
        summary = "; ".join(f"{label}: " + ", ".join(f"{n} {v}" for v, n in counts.items() if n)
                            for label, counts in zip(("report's method", "model"),
                                                     self.counts().values(), strict=True))
        lines = [f"Reproduction table {self.notebook}: {len(self.rows)} claims ({summary})",
                 f"Precision rule: {PRECISION_RULE}"]
        for row in self.table():
            cells = [row[heading] for heading, _ in COLUMNS]
            lines += [" | ".join(cells[:-1])] + (["    " + cells[-1]] if cells[-1] else [])
        return "\n".join(lines)

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> dict[str, Any]:
        return {"text/plain": repr(self),
                "text/markdown": f"{TABLE_KEY_LAB}\n\n{table_markdown(self.rows)}",
                LEDGER_MIME: self.table()}


def table_markdown(claims: list[Claim]) -> str:
    """The reproduction table of ``claims`` as markdown, a verdict other than "reproduced" or
    "n/a" in bold: the one rendering of a ledger, in each chapter and on the book's index."""
    lines = ["| " + " | ".join(h for h, _ in COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for claim in claims:
        cells = [cell(claim) for _, cell in COLUMNS]
        cells[7:9] = [v if v.startswith(("reproduced", "n/a")) else f"**{v}**"
                      for v in cells[7:9]]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines)


def _verdicts(limits: Agreement | None, method: float | None, converged: float | None,
              applies: bool, given: str, inconsistent: str, about_method: bool,
              explained: tuple | None, model_explained: tuple | None, ruled_out: str,
              unit: str, method_name: str) -> tuple[list[str], str]:
    """The two verdicts of a claim and their causes, by :data:`PRECISION_RULE`."""
    if not applies:
        return ["n/a", "n/a"], "the run does not use the report's parameters"
    if inconsistent and not given:  # a contradiction needs no one printed value to be one
        return ["report inconsistent"] * 2, inconsistent
    if limits is None or given:
        return ["n/a", "n/a"], given or "nothing printed to compare with"
    method_agrees = method is not None and limits.low <= method <= limits.high
    verdicts, causes = [], []
    for value, is_model in ((method, False), (converged, True)):
        reason = model_explained if is_model and model_explained else explained
        if is_model and about_method:
            verdict, cause = "n/a", ""  # the key says why: the model has no step
        elif value is None:
            verdict, cause = "n/a", ""
        elif limits.low <= value <= limits.high:
            verdict, cause = "reproduced", ""
        elif is_model and method_agrees and not model_explained:  # the method's own artefact
            verdict, cause = "differs — explained", (f"the printed digits are those of "
                                                     f"{method_name}: that method gives them, "
                                                     "its error included, and the converged "
                                                     "solution does not")
        elif reason is not None and limits.low <= reason[0] <= limits.high:
            verdict = "differs — explained"
            cause = f"{reason[1]}: gives {limits.shown(reason[0])} {unit}"
        else:
            tried = ("" if reason is None
                     else f"tried {reason[1]} ({limits.shown(reason[0])} {unit}); ")
            verdict, cause = "differs — unexplained", (f"unexplained; {tried}ruled out: "
                                                       f"{ruled_out or 'nothing yet'}")
        cause = f"model: {cause}" if is_model and model_explained and cause else cause
        verdicts.append(verdict)
        causes += [cause] if cause and cause not in causes else []
    return verdicts, "; ".join(causes)


def _explanation(name: str, pair: Any) -> tuple[float, str] | None:
    """None, or a (value, cause) pair: a number and a string."""
    if pair is None:
        return None
    checked_kind(name, pair, tuple, "a pair (value, cause)", test=lambda p: len(p) == 2)
    return (checked_real(name, pair[0], "its value"),
            checked_kind(name, pair[1], str, "(value, cause as a string)"))


# How a chapter prints numbers and shows and saves its figures.
def printed(value: float, spec: str, below: float, unit: str = "") -> str:
    """``value`` formatted with ``spec``, or ``"< below unit"`` when it is below ``below``.

    Round-off differs between CPUs and stored outputs are compared as text: a
    quantity that is zero up to rounding is printed as a bound, never as digits.
    """
    value = checked_real("value", value)
    spec = checked_kind("spec", spec, str, "a format spec for a number, such as '.2f'")
    unit = checked_kind("unit", unit, str, "a string")
    below = checked_real("below", below, unit, above=0.0)
    try:
        text = f"< {below:g}" if abs(value) < below else format(value, spec)
    except ValueError:
        raise ValueError(f"spec must be a format spec for a number, such as '.2f'; got "
                         f"{spec!r}") from None
    return f"{text} {unit}".rstrip()


#: Figures :func:`save_figure` has named, and the file each goes to: written when the
#: notebook shows the figure, from the very PNG it shows (weak keys: a figure closed unshown
#: is forgotten).
_NAMED_FIGURES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def save_figure(fig: plt.Figure, name: str) -> None:
    """Save ``fig`` as ``<BUILD>/figures/<name>.png``.

    In a notebook styled by :func:`use_style` with the inline backend, the file is written
    when the notebook shows the figure (at the end of its cell, or at ``plt.show()``), and it
    is the PNG the notebook shows, at twice the figure's dpi: the figure is drawn once for
    both, not twice.  Anywhere else (a script, another backend) it is drawn now, at 100 dpi.
    """
    checked_kind("fig", fig, plt.Figure, "a matplotlib Figure")
    name = checked_kind("name", name, _FILE_NAME, "a file name of letters, digits, '_', '-' and "
                        "'.' (no '/' or leading '.')")
    path = BUILD / "figures" / f"{name}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    if _shown_figures_are_saved():
        _NAMED_FIGURES[fig] = path
    else:
        fig.savefig(path, dpi=100)


def _shown_figures_are_saved() -> bool:
    """Whether a figure shown now goes through :func:`use_style`'s PNG formatter (which
    writes the files :func:`save_figure` named): an IPython shell with the inline backend."""
    from IPython import get_ipython

    shell = get_ipython()
    if shell is None or "inline" not in plt.get_backend():
        return False
    png = shell.display_formatter.formatters["image/png"]
    return getattr(png.lookup_by_type(plt.Figure), "saves_named_figures", False)


def _png_that_saves(draw: Callable[[plt.Figure], Any]) -> Callable[[plt.Figure], Any]:
    """The inline backend's PNG formatter ``draw`` (it returns ``(base64 text, metadata)`` or
    None), which also writes the PNG to the file :func:`save_figure` named for the figure."""
    def png(fig: plt.Figure) -> Any:
        shown = draw(fig)
        path = _NAMED_FIGURES.pop(fig, None)
        if path is not None and shown:
            path.write_bytes(binascii.a2b_base64(shown[0]))
        return shown

    png.saves_named_figures = True
    return png


def describe_figure(fig: plt.Figure) -> str:
    """What a figure shows, in words: its titles, else its axis labels.

    A notebook shows this as the figure's plain text and the report as its alt text.
    """
    checked_kind("fig", fig, plt.Figure, "a matplotlib Figure")
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    if not titles:
        titles = [f"{ax.get_ylabel()} against {ax.get_xlabel()}" for ax in fig.axes
                  if ax.get_xlabel() and ax.get_ylabel()]
    return "; ".join(dict.fromkeys(filter(None, (fig.get_suptitle(), *titles)))) or "a figure"


def use_style() -> None:
    """The figure style of every notebook (one place for rcParams) and how results display.

    Figures are drawn at twice the pixel density (sharp on high-density screens, the same
    size on the page) with :func:`describe_figure` as their plain text, and the PNG shown is
    the file :func:`save_figure` named, if it named one; sympy results as LaTeX (typeset by
    MathJax) beside a readable plain-text form.
    """
    sp.init_printing(use_unicode=True, use_latex="mathjax")
    plt.rcParams.update({"figure.figsize": (7.0, 4.0), "figure.dpi": 100, "axes.grid": True,
                         "grid.alpha": 0.3, "legend.frameon": False, "savefig.bbox": "tight"})
    from IPython import get_ipython

    shell = get_ipython()
    if shell is not None:
        from matplotlib_inline.backend_inline import set_matplotlib_formats

        set_matplotlib_formats("retina")
        formatters = shell.display_formatter.formatters
        formatters["image/png"].for_type(
            plt.Figure, _png_that_saves(formatters["image/png"].lookup_by_type(plt.Figure)))
        formatters["text/plain"].for_type(
            plt.Figure, lambda fig, printer, cycle: printer.text(describe_figure(fig)))


# How a chapter shows its tables and its numbered equations.
#: What a markdown renderer could read as markup in a line of text (emphasis, code, maths,
#: links, raw HTML, strikethrough, a table's column): each is shown as itself.
_MARKUP = re.compile(r"([\\`*_$<>\[\]|~])")
#: What would begin a block (a heading, a quote, a list, a rule) at the start of a paragraph.
_BLOCK_START = re.compile(r"([#>+=-]|\d+(?=[.)]))")
#: A label the book refers to: lower-case letters, digits and '-', such as "eq-2-1".
_LABEL = re.compile(r"[a-z][a-z0-9-]{0,99}")
#: A cell that holds one number (right-aligned in the markdown table).
_NUMBER_CELL = re.compile(rf"{NUMBER_TEXT}%?|1/\d+")


def _markdown_text(text: str) -> str:
    """``text`` escaped for markdown: it renders as it reads."""
    return _MARKUP.sub(r"\\\1", text)


def _paragraph(text: str) -> str:
    """A line of text as a markdown paragraph of its own."""
    text = _markdown_text(text.strip())
    match = _BLOCK_START.match(text)
    if match is None:
        return text
    if match[1][0].isdigit():  # "1." or "1)" would begin a numbered list
        return f"{match[1]}\\{text[match.end():]}"
    return "\\" + text


class Table:
    """A table a chapter shows: a table in the book and in JupyterLab (markdown), and in plain
    text exactly the lines it prints (what nbval compares).

    ``headers`` and each row of ``rows`` are the cells as the plain text shows them, each
    number already formatted with an explicit spec and padded to its column; the plain text
    joins them with ``sep``, the markdown table strips the padding (a cell is one table cell,
    so a value never breaks across two).  ``title``: a line shown above the table; ``notes``:
    lines shown below it, each a paragraph in markdown.  ``plain_header=False`` leaves the
    header line out of the plain text (a markdown table must have one).
    """

    def __init__(self, headers: list[str] | tuple[str, ...],
                 rows: list[list[str]] | list[tuple[str, ...]], *, title: str = "",
                 notes: list[str] | tuple[str, ...] = (), sep: str = " | ",
                 plain_header: bool = True) -> None:
        def cells(name: str, value: Any, width: int | None = None) -> tuple[str, ...]:
            count = "cells" if width is None else f"one cell per header ({width})"
            return tuple(checked_kind(name, value, list | tuple, f"a list of {count}, each a "
                                      "string without a line break", test=lambda v: (
                                   (width is None or len(v) == width) and all(
                                       isinstance(c, str) and "\n" not in c for c in v))))

        self.headers = cells("headers", headers)
        if not self.headers:
            raise ValueError("headers must be a list of cells, at least one; got []")
        self.rows = tuple(cells(f"rows[{k}]", row, len(self.headers)) for k, row in
                          enumerate(checked_kind("rows", rows, list | tuple, "a list of rows")))
        self.title = checked_kind("title", title, str, "a string")
        self.notes = tuple(checked_kind("notes", notes, list | tuple, "a list of strings",
                                        test=lambda v: all(isinstance(n, str) for n in v)))
        self.sep = checked_kind("sep", sep, str, "a string")
        self.plain_header = checked_kind("plain_header", plain_header, bool, "True or False")

    def __repr__(self) -> str:
        lines = ([self.title] if self.title else []) + (
            [self.sep.join(self.headers)] if self.plain_header else [])
        return "\n".join(lines + [self.sep.join(row) for row in self.rows] + list(self.notes))

    def _repr_markdown_(self) -> str:
        def line(cells: tuple[str, ...]) -> str:
            return "| " + " | ".join(_markdown_text(c.strip()) for c in cells) + " |"

        right = [bool(self.rows) and all(_NUMBER_CELL.fullmatch(row[k].strip())
                                         for row in self.rows)
                 for k in range(len(self.headers))]
        table = [line(self.headers), "|" + "|".join("---:" if r else "---" for r in right) + "|"]
        table += [line(row) for row in self.rows]
        blocks = [_paragraph(self.title)] if self.title.strip() else []
        blocks += ["\n".join(table)] + [_paragraph(n) for n in self.notes if n.strip()]
        return "\n\n".join(blocks)


class Equation:
    """A sympy equation shown with the number the book gives it: MyST display maths labelled
    ``label`` (``$$ ... $$ (eq-2-1)``: the prose refers to it as ``{eq}`eq-2-1```), beside
    sympy's own plain text and LaTeX, which are what a notebook shows without the book."""

    def __init__(self, equation: sp.Equality, label: str) -> None:
        self.equation = checked_kind("equation", equation, sp.Equality, "a sympy equation (sp.Eq)")
        self.label = checked_kind("label", label, _LABEL, "a label of lower-case letters, digits "
                                  "and '-', such as 'eq-2-1'")

    def __repr__(self) -> str:
        return sp.pretty(self.equation)

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:
        printer.pretty(self.equation)  # as the notebook's sympy printing shows the equation

    def _repr_latex_(self) -> str:
        return self.equation._repr_latex_()

    def _repr_markdown_(self) -> str:
        return f"$$\n{sp.latex(self.equation)}\n$$ ({self.label})"


# The range of gliders each chapter's story holds for.
#
# The helper accepts any glider in its table's ranges (a modeller's API), but a chapter tells
# one story: it flies fixed flights (600-2000 s) at fixed steps (1/64 s), counts swings and
# reads peaks in fixed windows.  The model scales: speeds go as sqrt(m g / C_L), times as
# sqrt(m / (g C_L)), and the damping ratio depends on C_D / C_L alone.  So what a story needs
# is stated as conditions on the glider's phugoid (and, in 02, on its single-equation studies),
# and the range of each parameter follows from them by root finding.

#: The swings a chapter counts (02's and 04's first three speed peaks, 03's centre of swing
#: over three periods) and how far they may decay over them: to 1e-6 of their start, six
#: decades above the converged solution's tolerance (1e-12), so that each peak is the model's.
SWINGS_COUNTED = 3
SWING_FLOOR = 1e-6

#: Right-hand-side evaluations of the converged solution (DOP853 at rtol = atol = 1e-13, the
#: tightest a chapter asks for) per period of a swing that does not decay: 1 640, measured on
#: the report's Section 4.4 flight without drag (142 232 evaluations for 2000 s, 86.8 periods),
#: the costliest swing (a damped one costs less once it has decayed).
EVALUATIONS_PER_SWING = 1640

#: How much Euler may amplify the phugoid over a chapter's flight at its step: at most one
#: decade.  A glider without drag (C_D = 0, a neutral phugoid) is amplified at every step
#: (Euler's limit is 0) and its chapters say so; a larger growth would leave the model's swing
#: behind the method's in every figure.
EULER_GROWTH = 10.0


def _the_phugoid(glider: Any) -> complex:
    """The eigenvalue [1/s] with the larger imaginary part (the phugoid's, when it is a pair);
    for real eigenvalues, the one that decays more slowly."""
    lam = gh.eigenvalues(glider)
    return complex(lam[0] if lam[0].imag > 0 else max(lam, key=lambda z: z.real))


def _period(glider: Any) -> float:
    """The phugoid period [s]; inf when the eigenvalues are real (nothing oscillates)."""
    omega = _the_phugoid(glider).imag
    return 2 * math.pi / omega if omega > 0 else math.inf


def _damping(glider: Any) -> float:
    """The damping ratio [-]: 1 and above when nothing oscillates (-Re / |lambda| of the
    slower real eigenvalue is then 1)."""
    lam = _the_phugoid(glider)
    return -lam.real / abs(lam)


def _euler_growth(dt: float, t_flight: float) -> Callable[[Any], float]:
    """The factor [-] by which Euler at step ``dt`` [s] amplifies the linearised phugoid over
    ``t_flight`` [s] (1 when it damps it)."""
    def growth(glider: Any) -> float:
        rate = max(math.log(abs(1 + dt * lam)) / dt for lam in gh.eigenvalues(glider))
        return math.exp(min(max(rate, 0.0) * t_flight, 700.0))
    return growth


#: How the converged solution's cost of a period falls as the swing decays, as
#: exp(-WORK_DECAY sigma t) for a swing decaying as exp(-sigma t): DOP853's steps lengthen as
#: the swing shrinks.  Measured on the 2000 s flight from (5 m/s, -0.2 rad) at rtol = atol =
#: 1e-13 for C_D in {0, 0.005, 0.04, 0.2} x C_L in {1.48, 6.5, 20} kg/m, 0.24 is the largest
#: value that never underestimates; 0.2 keeps a margin, and its estimates are 1.0-2.0 times
#: the evaluations counted (charging full periods until the swing had decayed to 1e-6 gave up
#: to 4.7 times, and refused C_L = 6.6 kg/m, which costs 28% of the budget).
WORK_DECAY = 0.2


def _reference_work(t_flight: float) -> Callable[[Any], float]:
    """An estimate of the right-hand-side evaluations [-] of a converged flight of
    ``t_flight`` [s]: :data:`EVALUATIONS_PER_SWING` a period, each period's cost falling as
    the swing decays (:data:`WORK_DECAY`)."""
    def work(glider: Any) -> float:
        lam = _the_phugoid(glider)
        if lam.imag <= 0:
            return 0.0
        rate = WORK_DECAY * max(-lam.real, 0.0)  # 1/s
        lasting = t_flight if rate * t_flight < 1e-9 else -math.expm1(-rate * t_flight) / rate
        return EVALUATIONS_PER_SWING * lasting / _period(glider)
    return work


class Condition(NamedTuple):
    """One condition of a chapter's story: ``low <= quantity(glider) <= high`` (None: no bound),
    with the ``quantity``'s name and ``unit`` and the reason (``why``), said in the chapter's
    terms."""

    name: str
    unit: str
    low: float | None
    high: float | None
    quantity: Callable[[Any], float]
    why: str

    def holds(self, glider: Any) -> bool:
        try:
            value = self.quantity(glider)
        except (ValueError, ArithmeticError):  # the quantity does not exist for this glider
            return False
        return ((self.low is None or value >= self.low)
                and (self.high is None or value <= self.high) and not math.isnan(value))

    def needs(self) -> str:
        """The bounds in words: "2.5-100 s", "at most 10", "at least 1.2 1/s"."""
        unit = f" {self.unit}" if self.unit else ""
        if self.low is not None and self.high is not None:
            return f"{self.low:.3g}-{self.high:.3g}{unit}"
        if self.high is not None:
            return f"at most {self.high:.3g}{unit}"
        return f"at least {self.low:.3g}{unit}"


#: How far below Lanchester's looping speed a chapter's start must be [-]: at the looping
#: speed itself the path is the separatrix, whose first swing never completes (03 at that end
#: found no trough of the height in 600 s).
LOOP_MARGIN = 0.9


def _looping(V0: float, theta0: float) -> Callable[[Any], float]:
    """The start's speed ``V0`` [m/s] over the speed above which a glider started at
    ``theta0`` [rad] loops instead of swinging [-].  Lanchester's phugoid (no drag, speeds
    v = V / V_eq) keeps cos(theta) = v**2 / 3 + C / v along a path; C < 0 is a loop, so a
    start loops when v0**2 > 3 cos(theta0).  Drag only damps it."""
    def ratio(glider: Any) -> float:
        V_eq = gh.equilibrium(glider)[0]
        return V0 / (V_eq * math.sqrt(3 * max(math.cos(theta0), 1e-300)))
    return ratio


def _phugoid_conditions(t_longest: float, dt: float, t_window: float, swings: float,
                        window: str, start: tuple[float, float]) -> list[Condition]:
    """The conditions every flying chapter shares: a phugoid that oscillates and stays
    measurable over the swings it counts, a period of which ``swings`` fit in its shortest
    window (``t_window`` [s], ``window`` in words), Euler at its step ``dt`` [s] not
    amplifying it more than :data:`EULER_GROWTH` over its longest flight (``t_longest`` [s]),
    and a converged solution of that flight within the helper's evaluation budget."""
    # The swing falls by exp(-2 pi zeta / sqrt(1 - zeta^2)) per period.
    V0, theta0 = start
    x = math.log(1 / SWING_FLOOR) / (2 * math.pi * SWINGS_COUNTED)
    zeta_max = x / math.sqrt(1 + x * x)
    return [
        Condition("the damping ratio", "", None, zeta_max, _damping,
                  f"the chapter counts {SWINGS_COUNTED} swings of the phugoid, which must "
                  f"oscillate and stay above {SWING_FLOOR:g} of their start over them"),
        Condition("the phugoid period", "s", None, t_window / swings, _period,
                  f"{swings:g} periods must fit in {window}"),
        Condition(f"Euler's growth of the phugoid over {t_longest:g} s at dt = {dt:g} s", "",
                  None, EULER_GROWTH, _euler_growth(dt, t_longest),
                  "beyond it the method's swing, not the model's, fills the figures"),
        Condition(f"the estimated work of the converged {t_longest:g} s flight (right-hand-side "
                  "evaluations)", "",
                  None, gh.MAX_REFERENCE_EVALUATIONS, _reference_work(t_longest),
                  "the helper's budget for one converged solution "
                  "(gh.MAX_REFERENCE_EVALUATIONS)"),
        Condition("the start speed over the looping speed", "", None, LOOP_MARGIN,
                  _looping(V0, theta0),
                  f"the flight from V0 = {V0:g} m/s, theta0 = {theta0:g} rad must swing, not "
                  "loop: Lanchester's phugoid loops from V0 > V_eq sqrt(3 cos theta0), and at "
                  "that speed itself its first swing never completes"),
    ]


def _angle_study_rate(values: dict) -> Callable[[Any], float]:
    """02's angle study (equation 2.2 alone, V frozen at ``V_frozen`` with C_L = ``CL_max``):
    the rate [1/s] at which it settles, |d(dtheta/dt)/dtheta| at its steady angle
    theta* = -acos(C_L V^2 / (m g)); 0 when the lift at V_frozen holds the weight (no steady
    angle: the path loops)."""
    def rate(glider: Any) -> float:
        lifted = dataclasses.replace(glider, CL=values["CL_max"])
        ratio = lifted.CL * values["V_frozen"] ** 2 / (lifted.m * lifted.g)
        if ratio >= 1:
            return 0.0
        return abs(gh.jacobian(lifted, values["V_frozen"], -math.acos(ratio))[1, 1])
    return rate


def _speed_study_rate(values: dict) -> Callable[[Any], float]:
    """02's speed study (equation 2.1 alone, theta frozen, C_D = ``CD_max``): the rate [1/s]
    |d(dV/dt)/dV| at its start, V_start."""
    def rate(glider: Any) -> float:
        dragged = dataclasses.replace(glider, CD=values["CD_max"])
        return abs(gh.jacobian(dragged, values["V_start"], values["theta_start"])[0, 0])
    return rate


# Chapter 05's story, on the sailplane it builds from its own parameters (a drag polar fitted
# to best_glide with oswald and aspect_ratio; m, g, rho, wing_area) rather than on a Glider.
# Its speeds go as sqrt(m g / (rho S)) at each trim c_L, its trims at given speeds as
# m g / (rho S), its phugoid's damping on the trim's L/D alone: the conditions below say
# which of its sections need what, and its ranges follow by root finding as for 01-04.

class RunParameter(NamedTuple):
    """One of a chapter's own parameters that its story's range is given for: ``field`` (as in
    the parameters cell), ``unit``, the range ``[low, high]`` the helper accepts for it and the
    report's value (``default``)."""

    field: str
    unit: str
    low: float
    high: float
    default: float


def _helper_range(field: str) -> tuple[float, float]:
    parameter = next(p for p in gh.PARAMETERS if p.field == field)
    return parameter.low, parameter.high


#: 05's parameters its figures and claims depend on most, with the ranges the helper accepts:
#: m and g a Glider's, rho and wing_area gh.RHO's and gh.WING_AREA's, aspect_ratio and oswald
#: gh.DragPolar's, best_glide gh.DragPolar.with_best_glide's, CL_max gh.TRIM's (above 0).
REFINED_PARAMETERS = (
    RunParameter("m", "kg", *_helper_range("m"), 390.0),
    RunParameter("g", "m/s**2", *_helper_range("g"), 9.81),
    RunParameter("rho", "kg/m**3", 1e-6, 1e3, 1.225),
    RunParameter("wing_area", "m**2", 1e-6, 1e6, 10.0),
    RunParameter("aspect_ratio", "", 1e-3, 1e3, 22.5),
    RunParameter("best_glide", "", 1.0, 1e3, 37.0),
    RunParameter("oswald", "", 1e-3, 1.0, 0.9),
    RunParameter("CL_max", "", 0.0, 100.0, 1.4),
)

#: XCSoar's "Std Cirrus" polar, the published data 05 compares with: reference mass [kg],
#: wing area [m**2], and its three points (airspeed [km/h], sink rate [m/s]) as printed.
XCSOAR_MASS = 337.0
XCSOAR_WING_AREA = 10.04
XCSOAR_POINTS = (("93.23", "0.74"), ("149.17", "1.71"), ("205.1", "4.2"))

#: The box 05 searches for the parabolic polar closest to XCSoar's points: c_D0 [-] and the
#: Oswald factor e [-] of sailplane wings.  The search starts at the chapter's own polar,
#: which must lie in it.
POLAR_FIT_BOUNDS = ([1e-4, 0.3], [0.1, 1.0])

#: 05's flight at its typical speed [s] (started 20 % fast, on the glide path), and how much
#: longer than the steady glide's time to the ground its glides to the ground are flown [-].
TYPICAL_FLIGHT = 300.0
GLIDE_MARGIN = 1.5

#: The trims gh.Sailplane.trim_for_speed searches [-], and the largest dimensionless
#: coefficient gh.lumped and gh.DragPolar.CD take [-].
TRIM_SEARCH = (1e-4, 10.0)
LARGEST_CD = 1e3
LARGEST_CL = 100.0

#: The RK4 steps 05's glide to the ground may take at the best-glide trim [-]: its figure
#: draws every step, and each step costs four right-hand-side evaluations (20 550 steps at the
#: report's values).
GLIDE_STEPS = 1_000_000


class _Refined(NamedTuple):
    """What 05 builds from its parameters: the polar, the sailplane at m and its flyable trims
    (the fast end at V_never_exceed, the slow one at CL_max)."""

    polar: Any
    plane: Any
    CL_fast: float


def _speed(values: dict, polar: Any, CL: float) -> float:
    """The steady-glide airspeed [m/s] at trim ``CL`` [-] of 05's sailplane, the model's
    equilibrium in closed form: V**2 = 2 m g cos(theta) / (rho S c_L), cot(-theta) = L/D."""
    ratio = CL / (polar.CD0 + polar.induced_factor * CL**2)
    return math.sqrt(2 * values["m"] * values["g"] * ratio / math.sqrt(1 + ratio**2)
                     / (values["rho"] * values["wing_area"] * CL))


def _trim(values: dict, polar: Any, V: float) -> float:
    """The trim c_L [-] whose steady glide flies at ``V`` [m/s], in closed form: :func:`_speed`
    is V**2 = 2 m g / (rho S sqrt(c_L**2 + c_D**2)), so with K = 2 m g / (rho S V**2) and
    c_D = c_D0 + k c_L**2, u = c_L**2 solves k**2 u**2 + (1 + 2 k c_D0) u = K**2 - c_D0**2.
    0 where V is faster than the vertical dive (K <= c_D0), inf beyond a trim of 1e15."""
    K = 2 * values["m"] * values["g"] / (values["rho"] * values["wing_area"] * V**2)
    CD0, k = polar.CD0, polar.induced_factor
    excess = (K - CD0) * (K + CD0)
    if excess <= 0:
        return 0.0
    b = 1 + 2 * k * CD0
    u = 2 * excess / (b + math.sqrt(b * b + 4 * k * k * excess))  # the root without cancelling
    return math.sqrt(u) if u < 1e30 else math.inf


_REFINED_CACHE: dict[tuple, _Refined] = {}


def _refined(values: dict) -> _Refined:
    """05's polar and sailplane from ``values`` (a ValueError where the helper refuses them),
    kept for the next condition."""
    key = tuple(values[k] for k in ("best_glide", "oswald", "aspect_ratio", "m", "g", "rho",
                                    "wing_area", "V_never_exceed"))
    if key not in _REFINED_CACHE:
        if len(_REFINED_CACHE) > 10_000:
            _REFINED_CACHE.clear()
        polar = gh.DragPolar.with_best_glide(values["best_glide"], e=values["oswald"],
                                             AR=values["aspect_ratio"])
        plane = gh.Sailplane(polar, m=values["m"], g=values["g"], rho=values["rho"],
                             wing_area=values["wing_area"])
        _REFINED_CACHE[key] = _Refined(polar, plane,
                                       _trim(values, polar, values["V_never_exceed"] / 3.6))
    return _REFINED_CACHE[key]


def refined_sailplane(values: dict) -> Any:
    """05's gh.Sailplane at ``values`` (its parameters), as the chapter builds it."""
    return _refined(values).plane


def _flyable(values: dict) -> tuple[float, float]:
    """05's flyable trims [-]: from V_never_exceed's to CL_max (a ValueError when there is no
    such trim in the helper's range)."""
    refined = _refined(values)
    if refined.CL_fast == 0:  # as c_L -> 0 the glide steepens to a dive at a finite speed
        dive = math.sqrt(2 * values["m"] * values["g"]
                         / (values["rho"] * values["wing_area"] * refined.polar.CD0))
        raise ValueError(f"V_never_exceed = {values['V_never_exceed']:g} km/h is faster than "
                         f"the vertical dive, {3.6 * dive:.3g} km/h: no trim flies it")
    if not refined.CL_fast <= LARGEST_CL:
        raise ValueError(f"V_never_exceed has no trim c_L in (0, {LARGEST_CL:g}]")
    return refined.CL_fast, values["CL_max"]


def _at_trims(values: dict, what: Callable[[Any], float], pick: Callable = max) -> float:
    """``what`` of 05's sailplane's glider [the quantity's unit], the ``pick`` over its flyable
    trims' ends and its best glide (each quantity below is monotonic on either side of it)."""
    refined = _refined(values)
    trims = (*_flyable(values), refined.polar.CL_best_glide)
    return pick(what(refined.plane.glider(c)) for c in trims
                if _flyable(values)[0] <= c <= values["CL_max"])


def _glide_time(values: dict, glider: Any) -> float:
    """How long 05 flies a glide from h_start to the ground [s] (GLIDE_MARGIN times the steady
    glide's)."""
    V, theta = gh.equilibrium(glider)
    return GLIDE_MARGIN * values["h_start"] / (-V * math.sin(theta))


def _xcsoar_best_glide() -> float:
    """The best L/D [-] of XCSoar's sink parabola through its three points, to one decimal as
    05 fits a polar to it: w(v) = a v**2 + b v + c is tangent to w = v / L/D at
    v = sqrt(c / a)."""
    import numpy as np

    v = np.array([float(V) for V, _ in XCSOAR_POINTS]) / 3.6
    a, b, c = np.polyfit(v, np.array([float(w) for _, w in XCSOAR_POINTS]), 2)
    best = math.sqrt(c / a)
    sink = float(np.polyval([a, b, c], best))
    return round(math.sqrt(best**2 - sink**2) / sink, 1)


def _refinement_conditions(values: dict) -> list[Condition]:
    """What 05's story needs of its sailplane, from its parameters ``values`` (each
    condition's quantity takes these values, a dict, not a glider): every trim it flies
    (V_never_exceed's, the best glide, the typical speed's, XCSoar's three points) one the
    helper can trim and flyable between the stall at CL_max and V_never_exceed; its polar
    inside the box its fit to XCSoar searches; its phugoid, at every flyable trim,
    oscillating, RK4-stable at dt and affordable to converge over its typical flight and its
    glides from h_start to the ground."""
    def polar(v: dict) -> Any:
        return _refined(v).polar

    def typical_glider(v: dict) -> Any:
        return _refined(v).plane.glider(_trim(v, polar(v), v["typical_speed"] / 3.6))

    def point_trims(v: dict) -> list[float]:
        # The trims of XCSoar's points: the same at every mass (speed and sink scale by
        # sqrt(m / XCSOAR_MASS)); on Table 2.1's wing area and on XCSoar's, for the chapter's
        # polar and the variants it compares (fitted to XCSoar's L/D, e = 0.85 and 0.95).
        polars = [polar(v), *(gh.DragPolar.with_best_glide(ratio, e=e, AR=v["aspect_ratio"])
                              for ratio, e in ((_xcsoar_best_glide(), v["oswald"]),
                                               (v["best_glide"], 0.85),
                                               (v["best_glide"], 0.95)))]
        return [_trim({**v, "m": XCSOAR_MASS, "wing_area": area}, each, float(V) / 3.6)
                for V, _ in XCSOAR_POINTS for area in (v["wing_area"], XCSOAR_WING_AREA)
                for each in polars]

    def oscillating(glider: Any) -> float:
        if not math.isfinite(_period(glider)):
            raise ValueError(f"the eigenvalues at C_L = {glider.CL:.3g} kg/m are real: "
                             "nothing oscillates")
        return _damping(glider)

    def glide_periods(glider: Any) -> float:
        return _glide_time(values, glider) / GLIDE_MARGIN / _period(glider)

    x = math.log(1 / SWING_FLOOR) / (2 * math.pi * SWINGS_COUNTED)
    zeta_max = x / math.sqrt(1 + x * x)
    typical = f"the flight at typical_speed = {values['typical_speed']:g} km/h"
    return [
        Condition("c_L,max", "", None, TRIM_SEARCH[1], (lambda v: v["CL_max"]),
                  "gh.Sailplane.trim_for_speed trims in [1e-4, 10], and the typical speed's "
                  "trim, at most c_L,max, must be one it finds"),
        Condition("the trim c_L at V_never_exceed", "", TRIM_SEARCH[0], None,
                  (lambda v: _flyable(v)[0]),
                  "the chapter trims for V_never_exceed, the fast end of its flyable speeds, "
                  "with gh.Sailplane.trim_for_speed"),
        Condition("the trim c_L at V_never_exceed over c_L,max", "", None, 1.0,
                  (lambda v: _flyable(v)[0] / v["CL_max"]),
                  "the flyable speeds run from the stall at c_L,max up to V_never_exceed"),
        Condition("the best-glide c_L over c_L,max", "", None, 1.0,
                  (lambda v: polar(v).CL_best_glide / v["CL_max"]),
                  "the best glide must be flyable (the table of best glide and minimum sink, "
                  "the longest glide of the range figure); the minimum sink is flown at "
                  "min(its c_L, c_L,max), flyable whenever the best glide is"),
        Condition("the best-glide c_L over the trim c_L at V_never_exceed", "", 1.0, None,
                  (lambda v: polar(v).CL_best_glide / _flyable(v)[0]),
                  "the best glide must be slower than V_never_exceed"),
        Condition("the typical speed's trim c_L over c_L,max", "", None, 1.0,
                  (lambda v: _trim(v, polar(v), v["typical_speed"] / 3.6) / v["CL_max"]),
                  f"{typical} must be faster than the stall"),
        Condition("typical_speed over V_never_exceed", "", None, 1.0,
                  (lambda v: v["typical_speed"] / v["V_never_exceed"]),
                  f"{typical} must be flyable"),
        Condition("the largest trim c_L of XCSoar's points", "", None, TRIM_SEARCH[1],
                  (lambda v: max(point_trims(v))),
                  "the chapter trims its sailplane for each of XCSoar's three speeds with "
                  "gh.Sailplane.trim_for_speed, which trims in [1e-4, 10]"),
        Condition("the smallest trim c_L of XCSoar's points", "", TRIM_SEARCH[0], None,
                  (lambda v: min(point_trims(v))),
                  "the chapter trims its sailplane for each of XCSoar's three speeds with "
                  "gh.Sailplane.trim_for_speed, which trims in [1e-4, 10]"),
        Condition("the polar's c_D at c_L = 10", "", None, LARGEST_CD,
                  (lambda v: float(polar(v).CD(TRIM_SEARCH[1]))),
                  "gh.Sailplane.trim_for_speed evaluates the glider at c_L = 10, and gh.lumped "
                  "takes coefficients up to 1000"),
        Condition("the report's C_L = 1.48 kg/m as a trim c_L", "", None, LARGEST_CL,
                  (lambda v: 1.48 / (0.5 * v["rho"] * v["wing_area"])),
                  "the chapter reads the polar at the report's trim, and gh.DragPolar takes "
                  "c_L up to 100"),
        Condition("the polar's c_D0", "", POLAR_FIT_BOUNDS[0][0], POLAR_FIT_BOUNDS[1][0],
                  (lambda v: polar(v).CD0),
                  "the search for the polar closest to XCSoar's points starts at the chapter's "
                  "and keeps c_D0 in the box of sailplane values (rp.POLAR_FIT_BOUNDS)"),
        Condition("oswald", "", POLAR_FIT_BOUNDS[0][1], None, (lambda v: v["oswald"]),
                  "the search for the polar closest to XCSoar's points starts at the chapter's "
                  "and keeps e in the box of sailplane wings (rp.POLAR_FIT_BOUNDS)"),
        Condition("the largest damping ratio over the flyable trims", "", None, 1.0,
                  (lambda v: _at_trims(v, oscillating)),
                  "the phugoid figure reads a period at every flyable trim: the phugoid must "
                  "oscillate there"),
        Condition("dt over RK4's stability limit at the flyable trims", "", None, 1.0,
                  (lambda v: max(v["dt"] / gh.stability_limit("rk4", _the_phugoid(
                      _refined(v).plane.glider(c))) for c in _flyable(v))),
                  "the chapter flies RK4 at dt and says it is inside RK4's stability limit at "
                  "every flyable trim"),
        Condition("the damping ratio at the typical speed", "", None, zeta_max,
                  (lambda v: _damping(typical_glider(v))),
                  f"{typical} reads its period from the swings of its converged solution, "
                  f"which must oscillate and stay above {SWING_FLOOR:g} of their start over "
                  f"{SWINGS_COUNTED} periods"),
        Condition("the phugoid period at the typical speed", "s", None,
                  TYPICAL_FLIGHT / SWINGS_COUNTED, (lambda v: _period(typical_glider(v))),
                  f"{typical} ({TYPICAL_FLIGHT:g} s) reads the period from "
                  f"{SWINGS_COUNTED} of its swings"),
        Condition(f"the estimated work of the converged {TYPICAL_FLIGHT:g} s flight at the "
                  "typical speed (right-hand-side evaluations)", "", None,
                  gh.MAX_REFERENCE_EVALUATIONS,
                  (lambda v: _reference_work(TYPICAL_FLIGHT)(typical_glider(v))),
                  "the helper's budget for one converged solution "
                  "(gh.MAX_REFERENCE_EVALUATIONS)"),
        Condition("the shortest steady glide from h_start to the ground over the flyable "
                  "trims, in phugoid periods", "", 1.0, None,
                  (lambda v: _at_trims(v, glide_periods, min)),
                  "each glide starts level and settles through the phugoid on its way down, "
                  f"and its flight of {GLIDE_MARGIN:g} times the steady glide's time must reach "
                  "the ground: measured, it does from a third of a period; a whole one keeps a "
                  "threefold margin"),
        Condition("the estimated work of a converged glide to the ground (right-hand-side "
                  "evaluations)", "", None, gh.MAX_REFERENCE_EVALUATIONS,
                  (lambda v: _at_trims(v, lambda glider: _reference_work(
                      _glide_time(v, glider))(glider))),
                  f"the chapter flies each flyable trim from h_start = {values['h_start']:g} m "
                  "to the ground, converged, within the helper's budget "
                  "(gh.MAX_REFERENCE_EVALUATIONS)"),
        Condition("the RK4 steps of the best-glide glide to the ground", "", None, GLIDE_STEPS,
                  (lambda v: _glide_time(v, _refined(v).plane.glider(
                      polar(v).CL_best_glide)) / v["dt"]),
                  f"the glide from h_start = {values['h_start']:g} m at dt = "
                  f"{values['dt']:g} s is drawn step by step (rp.GLIDE_STEPS)"),
    ]


def story_conditions(chapter: str, values: dict) -> list[Condition]:
    """The conditions a ``chapter``'s story ("01_data" ... "05_refinement") puts on its glider,
    from the chapter's own parameters ``values`` (its flights' lengths [s] and steps [s]).

    01 flies nothing: its story (signs, nullclines, coefficients) holds for every glider the
    helper accepts.  02, 03 and 04 fly the phugoid (:func:`_phugoid_conditions`); 02 also
    steps each equation alone, which must settle, and be stable at the report's coarse steps.
    05 builds a sailplane from its own parameters: its conditions take those ``values``
    instead of a glider (:func:`_refinement_conditions`).
    """
    if chapter == "01_data":
        return []
    if chapter == "02_step_size":
        return [
            *_phugoid_conditions(values["t_flight"], values["dt_report"], values["t_early"], 2,
                                 f"the first {values['t_early']:g} s, where the chapter "
                                 "compares Euler's and the converged peak intervals",
                                 (values["V0"], values["theta0"])),

            Condition("the settling rate of the angle study", "1/s",
                      5 / values["t_study"], 1 / values["dt_angle"],
                      _angle_study_rate(values),
                      f"equation 2.2 alone at V = {values['V_frozen']:g} m/s and C_L = "
                      f"{values['CL_max']:g} kg/m must have a steady angle (the weight exceeds "
                      f"that lift: the nose drops) and settle within its {values['t_study']:g} "
                      f"s (five e-foldings), its coarse step {values['dt_angle']:g} s not "
                      "overshooting it"),
            Condition("the rate of the speed study at its start", "1/s", None,
                      1 / values["dt_speed"], _speed_study_rate(values),
                      f"equation 2.1 alone with C_D = {values['CD_max']:g} kg/m from "
                      f"{values['V_start']:g} m/s: its coarse step {values['dt_speed']:g} s "
                      "must approach the terminal speed without overshooting it"),
        ]
    if chapter == "03_simulation":
        return _phugoid_conditions(values["t_end"], values["dt"], values["t_end"], 6,
                                   f"the {values['t_end']:g} s flight: three for its first "
                                   "swings, three more for the centre-of-swing fit over its last "
                                   "three periods (where the swing has died out by then, the fit "
                                   "says so: 'no swing is left')",
                                   (values["V0"], values["theta0"]))
    if chapter == "04_validation":
        return _phugoid_conditions(values["t_flight"], values["dt"], values["t_phase"], 1.5,
                                   f"the {values['t_phase']:g} s phase-plane flights (a turn "
                                   "and a half of the spiral)",
                                   (values["V0"], values["theta0"]))
    if chapter == "05_refinement":
        return _refinement_conditions(values)
    raise ValueError(f"chapter must be one of 01_data, 02_step_size, 03_simulation, "
                     f"04_validation, 05_refinement; got {chapter!r}")


#: Points per decade of the search for a range where the run's own value is refused (then
#: bisected to :data:`_RANGE_RTOL`); where it is accepted, the search steps out from it a
#: decade at a time instead (a few evaluations, not a scan of 24 decades).
_GRID_PER_DECADE = 8
#: How close a range's end is found [-, relative]: a tenth of the 1e-6 that make ends steps
#: beyond each end, and far below the 3 figures a chapter prints.
_RANGE_RTOL = 1e-7


def _holds(glider: Any, conditions: list[Condition]) -> bool:
    return all(c.holds(glider) for c in conditions)


def _edge(accepted: float, refused: float, inside: Callable[[float], bool]) -> float:
    """Bisection in log space (linear across 0) between an ``accepted`` and a ``refused``
    value: the accepted end of the last bracket."""
    while abs(refused - accepted) > _RANGE_RTOL * max(abs(accepted), abs(refused)):
        middle = (math.sqrt(accepted * refused) if accepted > 0 and refused > 0
                  else 0.5 * (accepted + refused))
        if middle in (accepted, refused):
            break
        accepted, refused = (middle, refused) if inside(middle) else (accepted, middle)
    return accepted


def _end_from(own: float, bound: float, inside: Callable[[float], bool]) -> float:
    """The end of the accepted interval that holds ``own`` towards ``bound`` (the helper's
    own end of the range): ``bound`` itself if accepted, else a decade at a time from
    ``own`` until refused, then :func:`_edge`."""
    if inside(bound):
        return bound
    last, factor = own, 10.0 if bound > own else 0.1
    tiny = abs(own) * 1e-24  # towards a bound of 0: its own decades end somewhere
    while True:
        step = last * factor if last > 0 else (bound if bound > own else tiny)
        if bound < own and step < tiny:  # every value down to 1e-24 of own is accepted
            return last
        if step >= bound if bound > own else step <= bound:
            return _edge(last, bound, inside)
        if not inside(step):
            return _edge(last, step, inside)
        last = step


def _range_of(own: float, low: float, high: float, inside: Callable[[float], bool]
              ) -> tuple[float, float] | None:
    """The range ``(low, high)`` of one parameter, whose own value is ``own`` and whose accepted
    values are ``[low, high]``, within which ``inside(value)`` holds; None when no value does.
    The accepted set is taken as one interval (each condition is monotonic in each parameter
    for the chapters' models): the one holding ``own``, else the nearest one."""
    if inside(own):
        return _end_from(own, low, inside), _end_from(own, high, inside)
    low_positive = low if low > 0 else high * 1e-24
    decades = math.log10(high / low_positive)
    grid = [low] if low == 0 else []
    n = max(2, round(decades * _GRID_PER_DECADE) + 1)
    grid += [low_positive * (high / low_positive) ** (k / (n - 1)) for k in range(n)]
    grid[-1] = high
    ok = [inside(v) for v in grid]
    if not any(ok):
        return None

    def distance(i: int) -> float:  # from the own value, in log space
        a, b = grid[i], own
        return abs(math.log(a / b)) if a > 0 and b > 0 else (0.0 if a == b else math.inf)

    k = min((i for i in range(len(grid)) if ok[i]), key=distance)
    lo = hi = k
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(grid) - 1 and ok[hi + 1]:
        hi += 1
    return (grid[lo] if lo == 0 else _edge(grid[lo], grid[lo - 1], inside),
            grid[hi] if hi == len(grid) - 1 else _edge(grid[hi], grid[hi + 1], inside))


def parameter_range(glider: Any, field: str, conditions: list[Condition]
                    ) -> tuple[float, float] | None:
    """The range ``(low, high)`` [the parameter's unit] of the glider's parameter ``field``
    within which every condition holds, the other parameters as ``glider`` has them; None
    when no value in the helper's range does (:func:`_range_of`)."""
    parameter = next(p for p in glider.model.table if p.field == field)

    def inside(value: float) -> bool:
        return _holds(dataclasses.replace(glider, **{field: value}), conditions)

    return _range_of(getattr(glider, field), parameter.low, parameter.high, inside)


def run_value_range(values: dict, parameter: RunParameter, conditions: list[Condition]
                    ) -> tuple[float, float] | None:
    """The range ``(low, high)`` [``parameter.unit``] of one of a chapter's own parameters
    (``values[parameter.field]``) within which every condition on ``values`` holds, the others
    as ``values`` has them; None when no value the helper accepts does (:func:`_range_of`)."""
    def inside(value: float) -> bool:
        return _holds({**values, parameter.field: value}, conditions)

    return _range_of(values[parameter.field], parameter.low, parameter.high, inside)


#: The chapters whose story is on their own parameters rather than on a Glider's, and the
#: parameters their ranges are given for.
RUN_VALUE_CHAPTERS = {"05_refinement": REFINED_PARAMETERS}


def story_parameters(glider: Any, chapter: str) -> tuple:
    """The parameters ``chapter``'s ranges are given for: its own (:data:`RUN_VALUE_CHAPTERS`)
    or the glider's table."""
    return RUN_VALUE_CHAPTERS.get(chapter) or glider.model.table


def _subject(glider: Any, chapter: str, values: dict) -> Any:
    """What ``chapter``'s conditions take: the glider (01-04), or the chapter's own parameters
    ``values`` after checking that ``glider``, its gh.Sailplane, is built from them."""
    if chapter not in RUN_VALUE_CHAPTERS:
        return gh.GLIDER("glider", glider)
    if not isinstance(glider, gh.Sailplane):
        raise ValueError(f"glider must be {chapter}'s gh.Sailplane; got {type(glider).__name__}")
    built = {"m": glider.m, "g": glider.g, "rho": glider.rho, "wing_area": glider.wing_area,
             "oswald": glider.polar.e, "aspect_ratio": glider.polar.AR}
    differs = [k for k, v in built.items() if v != values[k]]
    if differs:
        raise ValueError(f"glider must be built from the chapter's values; its "
                         f"{', '.join(differs)} differ")
    return values


def story_range(glider: Any, chapter: str, values: dict) -> dict[str, tuple[float, float] | None]:
    """For each parameter of the glider (m [kg], g [m/s**2], CD, CL [kg/m] for the report's
    model), or of 05's own (:data:`REFINED_PARAMETERS`, with ``glider`` its gh.Sailplane), the
    range ``(low, high)`` in its unit within which ``chapter``'s story holds
    (:func:`story_conditions`, from the chapter's parameters ``values``), the other
    parameters as given; None where no value does.  Computed by root finding on the helper's
    quantities (eigenvalues, Jacobian, steady glides), never typed in."""
    subject = _subject(glider, chapter, values)
    conditions = story_conditions(chapter, values)
    if chapter in RUN_VALUE_CHAPTERS:
        return {p.field: run_value_range(subject, p, conditions)
                for p in RUN_VALUE_CHAPTERS[chapter]}
    return {p.field: parameter_range(glider, p.field, conditions) for p in glider.model.table}


def _inward(value: float, up: bool, digits: int = 3) -> str:
    """A range end to ``digits`` significant figures, rounded into the range (``up`` for a
    low end).  An end within 1e-6 of a round number is that number: the search finds an end
    to :data:`_RANGE_RTOL`, just inside it (0.30000001 for a bound of 0.3)."""
    if value == 0 or not math.isfinite(value):
        return f"{value:g}"
    exponent = math.floor(math.log10(abs(value))) - (digits - 1)
    scaled = value / 10.0**exponent
    rounded = (math.ceil(scaled * (1 - 1e-6)) if up else math.floor(scaled * (1 + 1e-6)))
    return f"{rounded * 10.0**exponent:.{digits}g}"


def ranges_text(parameters: tuple, ranges: dict[str, tuple[float, float] | None],
                own: dict[str, float] | None = None) -> str:
    """The ranges of :func:`story_range` for ``parameters`` (:func:`story_parameters`) in
    words, one parameter after another, each end to 3 significant figures rounded inwards,
    or to as many more as the run's ``own`` values need to be seen inside (rho 1.224, not
    1.23, for a run at 1.225)."""
    parts = []
    for p in parameters:
        r = ranges[p.field]
        if r is None:
            parts.append(f"no value of {p.field}")
            continue
        value = (own or {}).get(p.field)
        for digits in range(3, 8):
            low, high = _inward(r[0], True, digits), _inward(r[1], False, digits)
            if value is None or float(low) <= value <= float(high):
                break
        parts.append(f"{p.field} {low} to {high}" + (f" {p.unit}" if p.unit else ""))
    return ", ".join(parts)


def check_story(glider: Any, chapter: str, values: dict) -> str:
    """Check that ``chapter``'s story holds for ``glider`` and return, for the chapter to
    print, the range of each of its parameters (m [kg], g [m/s**2], CD, CL [kg/m]; 05's own,
    :data:`REFINED_PARAMETERS`, with ``glider`` its gh.Sailplane) that the story holds for,
    the others as this run has them (:func:`story_range`).

    Raises a ValueError when a condition fails (:func:`story_conditions`), naming the
    parameters that differ from the report's, their values, the condition with its computed
    quantity and bounds, and the range of each parameter that would satisfy every condition
    with the others as given.
    """
    conditions = story_conditions(chapter, values)
    subject = _subject(glider, chapter, values)
    parameters = story_parameters(glider, chapter)
    ranges = story_range(glider, chapter, values)
    failed = [c for c in conditions if not c.holds(subject)]
    own = {p.field: (subject[p.field] if chapter in RUN_VALUE_CHAPTERS
                     else getattr(glider, p.field)) for p in parameters}
    if not failed:
        where = ("every glider the helper accepts: this chapter flies nothing" if not conditions
                 else "each with the other parameters as in this run; outside, the chapter "
                 "stops at this cell and says why")
        return textwrap.fill(f"This chapter's story holds for "
                             f"{ranges_text(parameters, ranges, own)} "
                             f"({where}).", width=88)
    def value_of(p: Any) -> float:
        return subject[p.field] if chapter in RUN_VALUE_CHAPTERS else getattr(glider, p.field)

    moved = [p for p in parameters if value_of(p) != (
        p.default if chapter in RUN_VALUE_CHAPTERS
        else getattr(REPORT_GLIDER, p.field, p.default))]
    named = ", ".join(f"{p.field} = {value_of(p):g}" + (f" {p.unit}" if p.unit else "")
                      for p in moved or parameters)
    broken = []
    for c in failed:
        try:
            value = c.quantity(subject)
            bounds = [b for b in (c.low, c.high) if b is not None]
            digits = 3 if all(f"{value:.3g}" != f"{b:.3g}" for b in bounds) else 7
            shown = f"is {value:.{digits}g}{' ' + c.unit if c.unit else ''}"
        except (ValueError, ArithmeticError) as why:
            shown = f"does not exist ({why})"
        if c.name == "the phugoid period" and shown.startswith("is inf"):
            shown = "does not exist (the eigenvalues are real: nothing oscillates)"
        broken.append(f"{c.name} {shown}; this chapter's story needs {c.needs()} ({c.why})")
    raise ValueError(f"{chapter}'s story does not hold for this glider ({named}): "
                     + "; ".join(broken) + ". With the other parameters as given it holds for "
                     + ranges_text(parameters, ranges) + ".")
