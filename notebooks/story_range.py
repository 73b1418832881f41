"""The range of gliders each chapter's story holds for, and the check each chapter runs first.

The helper accepts any glider in its table's ranges (a modeller's API), but a chapter tells
one story: it flies fixed flights (600-2000 s) at fixed steps (1/64 s), counts swings and
reads peaks in fixed windows.  The model scales: speeds go as sqrt(m g / C_L), times as
sqrt(m / (g C_L)), and the damping ratio depends on C_D / C_L alone.  So what a story needs
is stated as conditions (:class:`Condition`) on the glider's phugoid (and, in 02, on its
single-equation studies; in 05, on the sailplane it builds from its own parameters), one list
per chapter (:func:`story_conditions`), and the range of each parameter follows from them by
root finding (:func:`story_range`).  Each chapter calls :func:`check_story` once it has built
its glider: the call returns the ranges for the chapter to print, or stops the run with a
ValueError that names the condition that failed.  ``make ends`` runs every chapter at both
ends of its ranges and just beyond them.  The chapters import it as
``import story_range as sr``.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap
from collections.abc import Callable
from typing import Any, NamedTuple

import glider_helpers as gh
import reproduction as rp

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
    """How long 05 flies a glide from h_start to the ground [s] (rp.GLIDE_MARGIN times the steady
    glide's)."""
    V, theta = gh.equilibrium(glider)
    return rp.GLIDE_MARGIN * values["h_start"] / (-V * math.sin(theta))


def _xcsoar_best_glide() -> float:
    """The best L/D [-] of XCSoar's sink parabola through its three points, to one decimal as
    05 fits a polar to it: w(v) = a v**2 + b v + c is tangent to w = v / L/D at
    v = sqrt(c / a)."""
    import numpy as np

    v = np.array([float(V) for V, _ in rp.XCSOAR_POINTS]) / 3.6
    a, b, c = np.polyfit(v, np.array([float(w) for _, w in rp.XCSOAR_POINTS]), 2)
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
        # sqrt(m / rp.XCSOAR_MASS)); on Table 2.1's wing area and on XCSoar's, for the chapter's
        # polar and the variants it compares (fitted to XCSoar's L/D, e = 0.85 and 0.95).
        polars = [polar(v), *(gh.DragPolar.with_best_glide(ratio, e=e, AR=v["aspect_ratio"])
                              for ratio, e in ((_xcsoar_best_glide(), v["oswald"]),
                                               (v["best_glide"], 0.85),
                                               (v["best_glide"], 0.95)))]
        return [_trim({**v, "m": rp.XCSOAR_MASS, "wing_area": area}, each, float(V) / 3.6)
                for V, _ in rp.XCSOAR_POINTS for area in (v["wing_area"], rp.XCSOAR_WING_AREA)
                for each in polars]

    def oscillating(glider: Any) -> float:
        if not math.isfinite(_period(glider)):
            raise ValueError(f"the eigenvalues at C_L = {glider.CL:.3g} kg/m are real: "
                             "nothing oscillates")
        return _damping(glider)

    def glide_periods(glider: Any) -> float:
        return _glide_time(values, glider) / rp.GLIDE_MARGIN / _period(glider)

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
        Condition("the polar's c_D0", "", rp.POLAR_FIT_BOUNDS[0][0], rp.POLAR_FIT_BOUNDS[1][0],
                  (lambda v: polar(v).CD0),
                  "the search for the polar closest to XCSoar's points starts at the chapter's "
                  "and keeps c_D0 in the box of sailplane values (rp.POLAR_FIT_BOUNDS)"),
        Condition("oswald", "", rp.POLAR_FIT_BOUNDS[0][1], None, (lambda v: v["oswald"]),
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
                  rp.TYPICAL_FLIGHT / SWINGS_COUNTED, (lambda v: _period(typical_glider(v))),
                  f"{typical} ({rp.TYPICAL_FLIGHT:g} s) reads the period from "
                  f"{SWINGS_COUNTED} of its swings"),
        Condition(f"the estimated work of the converged {rp.TYPICAL_FLIGHT:g} s flight at the "
                  "typical speed (right-hand-side evaluations)", "", None,
                  gh.MAX_REFERENCE_EVALUATIONS,
                  (lambda v: _reference_work(rp.TYPICAL_FLIGHT)(typical_glider(v))),
                  "the helper's budget for one converged solution "
                  "(gh.MAX_REFERENCE_EVALUATIONS)"),
        Condition("the shortest steady glide from h_start to the ground over the flyable "
                  "trims, in phugoid periods", "", 1.0, None,
                  (lambda v: _at_trims(v, glide_periods, min)),
                  "each glide starts level and settles through the phugoid on its way down, "
                  f"and its flight of {rp.GLIDE_MARGIN:g} times the steady glide's time must reach "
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
                  f"{values['dt']:g} s is drawn step by step (sr.GLIDE_STEPS)"),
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
        else getattr(rp.REPORT_GLIDER, p.field, p.default))]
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
