"""The course: what makes a chapter something a student works through.

Exercise checks (:func:`check`: right or wrong against a value the chapter computes from the
model, with a hint for the usual slips) and explorers (:func:`explore`: sliders in
JupyterLab, one plain call in an unattended run).  Nothing here is about the glider itself
(that is ``glider_helpers``); the chapters import it as ``import course``.
"""

from __future__ import annotations

import inspect
import math
import numbers
import os
from collections.abc import Callable
from typing import Any

from glider_helpers import checked_kind, checked_real, describe_value, unattended

__all__ = ["DIGITS", "PRECISION_RULE", "UNIT_SLIPS", "USUAL_SLIPS", "check", "explore",
           "factor_slips", "figures", "last_figure", "sliders_shown"]

#: Set (to anything but "" or "0") by ``make sweep``: an unattended explorer then also draws
#: at each slider's two ends (the other sliders at their defaults), so that a slider range
#: the chapter cannot draw fails the sweep instead of a reader's session.
ENDS_ENV = "GLIDER_EXPLORE_ENDS"
#: Set by ``make report``: an unanswered check also prints the model's answer, which the book
#: shows inside the exercise's collapsed "Show the answer" (the stored notebooks never do).
ANSWERS_ENV = "GLIDER_SHOW_ANSWERS"
#: How that line begins, for the book to find it.
MODEL_ANSWER = "The model's answer:"

#: Set by a Jupyter server (JupyterLab, Notebook) in the kernels it starts; papermill, nbclient
#: and nbval start theirs without one.
SERVER_SESSION_ENV = "JPY_SESSION_NAME"


def sliders_shown() -> bool:
    """Whether an explorer gets sliders: in a kernel a Jupyter server started, unless the run
    is unattended.  Elsewhere -- papermill, nbclient, nbval, even without ``GLIDER_BATCH`` --
    it draws once: nbclient can deadlock on widget messages (jupyter/nbclient#312), and a
    plain ``papermill`` run of a chapter would wait for ever at its first explorer."""
    return not unattended() and os.environ.get(SERVER_SESSION_ENV, "") != ""


def explore(function: Callable[..., None], **controls: Any) -> None:
    """An ``ipywidgets.interact`` explorer in JupyterLab; elsewhere (:func:`sliders_shown`)
    one call of ``function`` with its defaults.  ``controls`` go to ``interact``.
    """
    checked_kind("function", function, Callable, "a function that draws")
    for name, control in controls.items():
        checked_kind(name, control, tuple, "a slider (low, high) or (low, high, step)",
                     test=lambda c: (len(c) in (2, 3) and c[0] < c[1]
                                     and all(isinstance(v, numbers.Real) for v in c)))
    try:
        inspect.signature(function).bind()
    except TypeError:
        raise ValueError("function must give every argument a default (the figure drawn before "
                         "the sliders move)") from None
    if not sliders_shown():
        function()
        if os.environ.get(ENDS_ENV, "") not in ("", "0"):
            for name, (low, high, *_) in controls.items():
                for end in (low, high):
                    print(f"Explorer at the end {name} = {end:g}:")
                    function(**{name: end})
        names = ", ".join(controls)
        print(f"Explorer (sliders for {names}): run this cell in JupyterLab to use it.")
        return
    import ipywidgets

    ipywidgets.interact(function, **controls)


#: The usual slips every check names, as factors of the right answer.
USUAL_SLIPS = {"the sign": -1.0, "a factor of 2": 2.0, "a factor of 1/2": 0.5}
#: The unit slip an answer in each unit invites: what the check says, and the factor that
#: turns the right answer into the slipped one (the answer given in the other unit).
UNIT_SLIPS = {
    "m/s": ("the unit: that is km/h, the answer is in m/s", 3.6),
    "km/h": ("the unit: that is m/s, the answer is in km/h", 1 / 3.6),
    "m": ("the unit: that is km, the answer is in m", 1e-3),
    "s": ("the unit: that is minutes, the answer is in seconds", 1 / 60),
    "rad": ("the unit: that is degrees, the answer is in radians", 180 / math.pi),
    "min": ("the unit: that is seconds, the answer is in minutes", 60.0),
}


#: The course's one precision rule, which the README and each chapter's first exercise state.
PRECISION_RULE = (
    "Give each answer to 3 significant figures, unless the question asks for another "
    "precision; an answer within one unit of its last figure is right, since rounding a "
    "step on the way can move the last figure by one.")
#: The significant figures a question asks for unless it says otherwise.
DIGITS = 3


def _digits(digits: Any, most: int = 6) -> int:
    """Significant figures asked for: a whole number in [1, most] (a question asks for at
    most 6; a double holds 17)."""
    if isinstance(digits, bool) or not isinstance(digits, numbers.Integral) or not (
            1 <= digits <= most):
        raise ValueError(f"digits must be an integer in [1, {most}] (significant figures); "
                         f"got {describe_value(digits)}")
    return int(digits)


def figures(value: float, digits: int) -> str:
    """``value`` to ``digits`` (1 to 17) significant figures, in plain decimals (no exponent)
    for the sizes an answer has: 1170 for 1170.4 at 3, 0.000381 for 0.000381398."""
    value = checked_real("value", value, "")
    digits = _digits(digits, most=17)
    if value == 0:
        return "0"
    exponent = math.floor(math.log10(abs(value)))
    if not -6 <= exponent < 9:
        return f"{value:.{digits}g}"
    rounded = round(value, digits - 1 - exponent)
    return f"{rounded:.{max(0, digits - 1 - exponent)}f}"


def last_figure(expected: float, digits: int) -> float:
    """One unit of the ``digits``-th (1 to 6) significant figure of ``expected`` (not 0): the
    tolerance of an answer asked to that precision [the answer's unit]."""
    expected, digits = checked_real("expected", expected, ""), _digits(digits)
    if expected == 0:
        raise ValueError("expected must not be 0 (it has no significant figures)")
    return 10.0 ** (math.floor(math.log10(abs(expected))) - digits + 1)


def _figures_given(value: float) -> range:
    """The significant figures a typed answer can be read with: 2 for 8.6 or 0.21, 3 for
    45.1; a whole number's trailing zeros may hold the place or count (1400: 2 to 4, 20: 1
    or 2); an answer computed in code has all of a float's (17)."""
    if value == int(value) and 1 <= abs(value) < 1e16:
        written = str(int(abs(value)))
        return range(len(written.rstrip("0")), len(written) + 1)
    for n in range(1, 17):
        if float(f"{value:.{n}g}") == value:
            return range(n, n + 1)
    return range(17, 18)


def check(exercise: str, answer: Any, expected: float | None, unit: str = "", *,
          digits: int = DIGITS, hint: str = "", undefined: str = "",
          slips: dict[str, float] | None = None, why: str = "") -> None:
    """Say whether a reader's ``answer`` to ``exercise`` is right: to ``digits`` significant
    figures of ``expected`` [unit] (within one unit of the last, :data:`PRECISION_RULE`),
    which the notebook computes from the model, never types in.

    ``None`` is "not answered yet".  The answers that are not right are told, in this order:
    a right answer given to fewer figures than asked (8.6 for 8.58), that it is right to so
    many and how many to give; a known slip, which one: the sign, a factor of 2 or 1/2
    (:data:`USUAL_SLIPS`), the other unit (:data:`UNIT_SLIPS`) and the exercise's own
    ``slips`` (what went wrong: the wrong answer it gives [unit], computed by the chapter);
    an answer right to one figure fewer than asked, to keep the figures through the steps;
    any other, ``hint``, which points at the step, never at the answer's formula.  A right
    answer is shown with the model's value and ``why``, the one line the exercise was for;
    one typed with fewer figures but within the tolerance (-0.66 for -0.661: a float keeps no
    trailing zero, so it may have been -0.660) is right, and told how it was read.
    ``digits`` in 1..6; ``expected`` must not be 0 (the figures of 0 are undefined).
    ``undefined``: why this run's case has no answer (a flight with no crests to measure,
    say); the check then says so, and ``expected`` is not read.
    """
    if checked_kind("undefined", undefined, str, "a string (why there is no answer here)"):
        print(f"Exercise {exercise}: not defined for this run -- {undefined}. With the "
              "chapter's default parameters it is.")
        return
    expected, digits = checked_real("expected", expected, unit), _digits(digits)
    checked_kind("why", why, str, "a string (what the exercise shows)")
    if expected == 0:
        raise ValueError(f"exercise {exercise}: expected must not be 0 (it has no significant "
                         "figures)")
    tolerance = last_figure(expected, digits)
    known = _known_slips(expected, unit, slips)
    def shown(number: float, n: int) -> str:
        return f"{figures(number, n)} {unit}".rstrip()

    why = f" {why}" if why else ""

    if answer is None:
        print(f"Exercise {exercise}: not answered yet -- write your answer above, then run both "
              "cells.")
        if os.environ.get(ANSWERS_ENV, "") not in ("", "0"):
            print(f"{MODEL_ANSWER} {shown(expected, digits)}, to the {digits} significant "
                  f"figures asked (within {shown(tolerance, 1)} is right).{why}")
        return
    try:
        value = checked_real("answer", answer, unit)
    except ValueError:  # a reader's slip, answered like any other
        print(f"Exercise {exercise}: not yet -- the answer must be a finite number, without "
              f"quotes; got {describe_value(answer)}.")
        return
    off = abs(value - expected)
    readable = _figures_given(value)
    if off <= tolerance * (1 + 1e-9):  # the margin: a typed 8.58 against 8.575 + round-off
        # A float keeps no trailing zero: -0.66 may have been typed -0.660, so it is right,
        # and the check says how it read it.
        model = f"the model's value is {shown(expected, digits + 2)}"
        if readable.start < digits and f"{value:.6g}" != figures(value, digits):
            print(f"Exercise {exercise}: right, read as {shown(value, digits)}, the {digits} "
                  f"figures asked (a Python number keeps no trailing zero: {value:.6g} may "
                  f"have been {figures(value, digits)}); {model}.{why}")
        else:
            print(f"Exercise {exercise}: right ({f'{value:.6g} {unit}'.rstrip()}; {model}).{why}")
        return
    slip, slip_value = _nearest_slip(value, expected, known, tolerance / abs(expected))
    # Right to fewer figures than asked: the most it can be read with (20 for 20.19: two).
    given = max((n for n in readable if n < digits
                 and off <= last_figure(expected, n) * (1 + 1e-9)), default=None)
    if given and (slip is None or off <= abs(value - slip_value)):
        plural = "s" if given > 1 else ""
        # A float keeps no trailing zero: the answer may have been typed with the figures asked.
        padded = figures(value, digits)
        typed = (f" (if you typed {padded}, which a Python number keeps as {value:.6g}, its "
                 "last figure is off: carry every figure through the steps)"
                 if padded != f"{value:.6g}" else "")
        print(f"Exercise {exercise}: right to {given} significant figure{plural} -- give "
              f"{digits}, as the question asks{typed}.")
    elif slip:
        print(f"Exercise {exercise}: not yet -- check {slip}.")
    elif digits > 2 and off <= last_figure(expected, digits - 1):
        print(f"Exercise {exercise}: not yet -- right to {digits - 1} significant figures but "
              f"not to {digits}: carry every figure through the steps and round only the "
              "answer.")
    else:
        print(f"Exercise {exercise}: not yet -- {hint or 'go through the steps above again.'}")


def factor_slips(unit: str) -> dict[str, float]:
    """The slips every answer in ``unit`` invites, each a factor of the right answer: the
    usual ones and the unit's own (make exercises builds its wrong answers from these too)."""
    name, factor = UNIT_SLIPS.get(checked_kind("unit", unit, str, "a unit as a string, e.g. 'm/s'"),
                                  (None, None))
    return {**USUAL_SLIPS, **({name: factor} if name else {})}


def _known_slips(expected: float, unit: str, slips: Any) -> dict[str, float]:
    """Every slip a check names, with the wrong answer it gives [unit]: the factor slips of
    ``unit`` and the exercise's own ``slips``."""
    checked_kind("slips", slips, dict | type(None), "a dict of wrong answers by what went wrong")
    known = {name: factor * expected for name, factor in factor_slips(unit).items()}
    for name, wrong in (slips or {}).items():
        known[checked_kind("slips", name, str, "what went wrong, as a string")] = checked_real(
            f"slips[{name!r}]", wrong, unit)
    return known


#: How far a rounded slip may lie from its exact value and still be named (relative), where
#: the exercise's own tolerance is tighter: a student rounds a slip as they round an answer.
SLIP_ROUNDING = 0.01


def _nearest_slip(value: float, expected: float, known: dict[str, float],
                  rel: float) -> tuple[str | None, float]:
    """The known slip ``value`` is and its wrong answer, or (None, nan): the nearest one
    within its window, ``rel`` or :data:`SLIP_ROUNDING` wide but never reaching halfway to
    the right answer."""
    matches = []
    for name, wrong in known.items():
        if wrong == 0:
            continue
        distance = abs(value - wrong) / abs(wrong)
        window = max(rel, min(SLIP_ROUNDING, 0.5 * abs(wrong - expected) / abs(wrong)))
        if distance <= window:
            matches.append((distance, name, wrong))
    return min(matches)[1:] if matches else (None, math.nan)
