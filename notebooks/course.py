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

from glider_helpers import _describe, _kind, _real, _unattended

__all__ = ["check", "explore"]

#: Set (to anything but "" or "0") by ``make sweep``: an unattended explorer then also draws
#: at each slider's two ends (the other sliders at their defaults), so that a slider range
#: the chapter cannot draw fails the sweep instead of a reader's session.
ENDS_ENV = "GLIDER_EXPLORE_ENDS"

def explore(function: Callable[..., None], **controls: Any) -> None:
    """An ``ipywidgets.interact`` explorer, or, in unattended runs (``GLIDER_BATCH``
    set), one call of ``function`` with its defaults: nbclient can deadlock on
    widget messages (jupyter/nbclient#312).  ``controls`` go to ``interact``.
    """
    _kind("function", function, Callable, "a function that draws")
    for name, control in controls.items():
        _kind(name, control, tuple, "a slider (low, high) or (low, high, step)", test=lambda c: (
            len(c) in (2, 3) and all(isinstance(v, numbers.Real) for v in c) and c[0] < c[1]))
    try:
        inspect.signature(function).bind()
    except TypeError:
        raise ValueError("function must give every argument a default (the figure drawn before "
                         "the sliders move)") from None
    if _unattended():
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


def check(exercise: str, answer: Any, expected: float | None, unit: str = "", *,
          rel: float = 0.01, hint: str = "", undefined: str = "") -> None:
    """Say whether a reader's ``answer`` to ``exercise`` is right: within ``rel`` (relative)
    of ``expected`` [unit], which the notebook computes from the model, never types in.

    ``None`` is "not answered yet".  A wrong answer gets a hint: for the usual slips (the
    sign, a factor of 2, degrees for radians) which one, else ``hint``.  ``rel`` in (0, 0.2]
    keeps every slip outside the tolerance; ``expected`` must not be 0 (nothing is relative
    to 0).  ``undefined``: why this run's case has no answer (a flight with no crests to
    measure, say); the check then says so, and ``expected`` is not read.
    """
    if _kind("undefined", undefined, str, "a string (why there is no answer here)"):
        print(f"Exercise {exercise}: not defined for this run -- {undefined}. With the "
              "chapter's default parameters it is.")
        return
    expected = _real("expected", expected, unit)
    rel = _real("rel", rel, "", above=0.0, at_most=0.2)
    slips = {"the sign": -expected, "a factor of 2": 2 * expected, "a factor of 1/2": expected / 2}
    if unit == "rad":
        slips["the unit: that is degrees, the answer is in radians"] = math.degrees(expected)

    def near(value: float) -> bool:
        return abs(value - expected) <= rel * abs(expected)

    if expected == 0:
        raise ValueError(f"exercise {exercise}: expected must not be 0 (rel is relative to it)")
    if answer is None:
        print(f"Exercise {exercise}: not answered yet -- write your answer above, then run both "
              "cells.")
        return
    try:
        value = _real("answer", answer, unit)
    except ValueError:  # a reader's slip, answered like any other
        print(f"Exercise {exercise}: not yet -- the answer must be a finite number, without "
              f"quotes; got {_describe(answer)}.")
        return
    slip = next((name for name, wrong in slips.items()
                 if abs(value - wrong) <= rel * abs(wrong)), None)
    if near(value):
        print(f"Exercise {exercise}: right ({f'{value:.4g} {unit}'.rstrip()}, within "
              f"{100 * rel:g} % of the model).")
    elif slip:
        print(f"Exercise {exercise}: not yet -- check {slip}.")
    else:
        print(f"Exercise {exercise}: not yet -- {hint or 'go through the steps above again.'}")
