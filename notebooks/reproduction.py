"""The reproduction: the report's claims against our numbers, with computed verdicts.

What this module holds is about the *report*, not the glider (that is ``glider_helpers``):
the ledger of claims each chapter ends with (:class:`Ledger`, :class:`Claim`), the verdict
words (:data:`VERDICTS`), the one precision rule every verdict follows (:data:`PRECISION_RULE`,
:func:`agreement`), how numbers are printed so that stored outputs are the same on every CPU
(:func:`printed`), how a chapter shows and saves its figures (:func:`use_style`,
:func:`describe_figure`, :func:`save_figure`, :data:`BUILD`), and how it shows a table
(:class:`Table`) and an equation with the report's number (:class:`Equation`); and 05's data
(XCSoar's published polar, :data:`XCSOAR_POINTS`).  The range of gliders each chapter's story
holds for is ``story_range``'s.  The chapters import it as ``import reproduction as rp``; the
pipeline in ``tests/`` reads the ledgers it writes, and takes from here where make writes
(:func:`build_folder`) and the one rendering of a ledger table (:func:`table_markdown`), which
the book's index shows as well.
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


# Chapter 05's data: XCSoar's published polar and the chapter's fixed choices.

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
