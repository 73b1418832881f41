"""Point-mass glider model of the 2017 MathMod report, written once in sympy.

The report (Chapter 2, equations 2.1-2.4) models a glider as a point mass in a vertical
plane: speed ``V`` [m/s], flight-path angle ``theta`` [rad] (the angle of the velocity above
the horizon), horizontal position ``x`` and height ``y`` [m], time in s.  Its parameters are
the table :data:`PARAMETERS` (symbol, name, unit, accepted range, default).  Everything
numeric -- the right-hand side the integrators use, the equilibrium, the Jacobian and its
eigenvalues -- is derived from the sympy expressions in :data:`MODEL`.  Import it as
``import glider_helpers as gh``.

Read top to bottom, the physics first: 1. the model; 2. how a function declares what it
accepts; 3. the glider; 4. the two steps and the loop of one flight; 5. ``simulate`` and
``reference``; 6. the steady glide, the Jacobian and its eigenvalues.  Then the machinery:
7. the derivation (sympy, a root finder where sympy cannot solve, the cache); 8. batches,
limits and messages, the ``Flight``; 9. analysis; 10. refinement (Chapter 6); 11. plots;
12. the input checks.  What is about the report (the reproduction ledger) and about the
course (exercise checks, explorers) lives beside the chapters, in ``notebooks/``.

Every public function declares what it accepts with ``@accepts`` above its definition: a bad
value raises a ``ValueError`` that names the argument and the accepted range; a flight that
leaves the model (its speed would reach zero, or its state stops being finite) ends with a
status and a message, never NaN, inf or a warning.
"""

from __future__ import annotations

import array
import contextlib
import dataclasses
import functools
import inspect
import itertools
import keyword
import math
import numbers
import os
import re
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any, ClassVar, NamedTuple

import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.pycode import PythonCodePrinter

__all__ = [
    "LABELS", "MODEL", "NUMBER_TEXT", "PARAMETERS", "RHO_SEA_LEVEL", "DragPolar", "Flight",
    "Glider", "Parameter", "Sailplane", "amplification_factor", "centre_of_swing", "checked_kind",
    "checked_real", "damping_ratio", "derive_model", "describe_glide", "describe_value",
    "eigenvalues", "equilibrium", "euler_step", "first_intervals", "first_swing",
    "fit_damped_oscillation", "frozen_equation", "glider_class", "growth_rate", "halve_until",
    "height_about_descent", "jacobian", "lumped", "mark_vertical_exaggeration", "max_errors",
    "observed_order", "oscillation_period", "phugoid_period", "plot_direction_field", "plot_phase",
    "plot_stability_region", "plot_time_series", "plot_trajectory", "reference", "report_rates",
    "rhs", "rk4_step", "simulate", "slope", "stability_limit", "stall_speed", "step_difference",
    "touchdown", "turning_points", "unattended", "velocity_peaks", "wrap_angle",
]


# 1. The model: its parameters and equations 2.1-2.4, written once in sympy.
class Parameter(NamedTuple):
    """One parameter of the model: its sympy ``symbol`` name, its ``field`` name on a
    :class:`Glider`, ``unit``, accepted range ``[low, high]``, ``default`` and what it is
    (``meaning``)."""

    symbol: str
    field: str
    unit: str
    low: float
    high: float
    default: float
    meaning: str = ""


#: The report's parameters, written once: Glider's fields, their checks, value order and
#: documentation follow.  Within these ranges nothing the model derives overflows.  Defaults:
#: the report's Cirrus.
PARAMETERS = (
    Parameter("m", "m", "kg", 1e-12, 1e12, 390.0, "mass, Table 2.1"),
    Parameter("g", "g", "m/s**2", 1e-12, 1e12, 9.81, "gravitational acceleration"),
    Parameter("C_D", "CD", "kg/m", 0.0, 1e12, 0.04, "lumped drag: drag = C_D V**2"),
    Parameter("C_L", "CL", "kg/m", 1e-12, 1e12, 1.48, "lumped lift: lift = C_L V**2"),
)


def report_rates(V: sp.Expr, theta: sp.Expr, m: sp.Expr, g: sp.Expr, C_D: sp.Expr,
                 C_L: sp.Expr) -> tuple[sp.Expr, ...]:
    """Equations 2.1-2.4 of the report: ``(dV/dt, dtheta/dt, dx/dt, dy/dt)``."""
    return ((-C_D * V**2 - m * g * sp.sin(theta)) / m,  # 2.1: m dV/dt = -D - m g sin(theta)
            (C_L * V**2 - m * g * sp.cos(theta)) / (m * V),  # 2.2: m V dtheta/dt = L - ...
            V * sp.cos(theta),  # 2.3
            V * sp.sin(theta))  # 2.4


# 2. How each function declares what it accepts (the checks themselves are section 12).
def accepts(**declared: Callable[[str, Any], Any]) -> Callable[[Callable], Callable]:
    """Declare, above a function, what each of its arguments accepts.

    ``declared`` maps an argument's name to its check: ``check(name, value)`` returns the
    value as the function uses it (a float, a checked array) or raises a ValueError that
    names the argument and its accepted range.  Only the arguments the caller passes are
    checked; a default is the function's own.  The function's source, ``inspect.getsource``,
    shows the declaration and the body: together they are the code that runs.
    """
    def decorate(function: Callable) -> Callable:
        signature = inspect.signature(function)
        unknown = set(declared) - set(signature.parameters)
        if unknown:
            raise TypeError(f"{function.__name__} has no argument {sorted(unknown)}")
        plans: list = []  # the call plan, made at the first call (:class:`_CallPlan`, section 12)

        @functools.wraps(function)
        def with_its_checks(*args: Any, **kwargs: Any) -> Any:
            if not plans and "_CallPlan" in globals():  # not yet while the module loads
                plans.append(_CallPlan.of(signature, declared))
            plan = plans[0] if plans else None
            if plan is not None and plan.fits(args, kwargs):
                args, kwargs = plan.checked(args, kwargs)
                return function(*args, **kwargs)
            bound = signature.bind(*args, **kwargs)  # what is wrong with a call that fits not
            for name, value in bound.arguments.items():
                if name in declared:
                    bound.arguments[name] = declared[name](name, value)
            return function(*bound.args, **bound.kwargs)

        return with_its_checks

    return decorate


def number(unit: str = "", **bounds: Any) -> Callable[[str, Any], float]:
    """A finite number [unit] as a float; ``bounds``: ``above``, ``at_least``, ``at_most``,
    ``whole`` (see :func:`checked_real`)."""
    return lambda name, value: checked_real(name, value, unit, **bounds)


def numbers_or_array(unit: str = "", **options: Any) -> Callable[[str, Any], Any]:
    """A finite number or a non-empty array of them [unit]; ``options``: ``positive``,
    ``pair``, ``limit`` (see :func:`_reals`)."""
    return lambda name, value: _reals(name, value, unit, **options)


def one_of(*choices: str) -> Callable[[str, Any], str]:
    """One of the strings ``choices``."""
    return lambda name, value: checked_kind(name, value, choices)


def instance(kind: Any, what: str, test: Callable[[Any], bool] | None = None
             ) -> Callable[[str, Any], Any]:
    """An instance of ``kind`` (described as ``what``) that passes ``test``."""
    return lambda name, value: checked_kind(name, value, kind, what, test=test)


def optional(check: Callable[[str, Any], Any]) -> Callable[[str, Any], Any]:
    """None, or what ``check`` accepts."""
    return lambda name, value: None if value is None else check(name, value)


# 3. The glider: one frozen dataclass per model, its fields the table's parameters.
class _GliderBehaviour:
    """What every glider class of :func:`glider_class` does besides holding its fields."""

    model: SymbolicModel

    def __post_init__(self) -> None:
        for p in self.model.table:  # each field's range, as PARAMETERS declares it
            value = checked_real(p.field, getattr(self, p.field), p.unit, at_least=p.low,
                                 at_most=p.high)
            object.__setattr__(self, p.field, value)

    @property
    def arguments(self) -> dict[str, float]:
        """The parameters by their symbols' names, as the lambdified model takes them."""
        return {p.symbol: getattr(self, p.field) for p in self.model.table}

    @property
    def substitutions(self) -> dict[sp.Symbol, float]:
        """The parameters by their sympy symbols, for ``expression.subs``."""
        return dict(zip(self.model.parameters, self.arguments.values(), strict=True))

    @property
    def lift_to_drag(self) -> float:
        """The lift-to-drag ratio CL/CD [-]; a ValueError for a drag-free glider."""
        if self.CD == 0:
            raise ValueError("CD = 0: a drag-free glider has no finite lift-to-drag ratio")
        return self.CL / self.CD


def _fields_doc(table: tuple[Parameter, ...], indent: str = "") -> str:
    """The numpydoc "Parameters" section of a glider class: each field, unit, range, default
    (``indent``: that of the docstring it ends)."""
    rows = ["Parameters", "----------"] + [
        f"{p.field} : float, default {p.default:g}\n{indent}    {p.meaning or p.symbol} "
        f"[{p.unit}], in [{p.low:g}, {p.high:g}]" for p in table]
    return "\n\n" + "\n".join(f"{indent}{row}" for row in rows) + "\n"


def _glider_dataclass(table: tuple[Parameter, ...], model: SymbolicModel | None,
                      name: str) -> type:
    """The class :func:`glider_class` makes; ``model`` None for :class:`Glider`, whose model
    is derived further down (section 7) and attached there."""
    fields = [(p.field, float, dataclasses.field(default=p.default)) for p in table]
    cls = dataclasses.make_dataclass(name, fields, bases=(_GliderBehaviour,), frozen=True,
                                     namespace={"model": model, "__module__": __name__})
    cls.__doc__ = "One glider of the model: its parameters, checked on creation." + \
        _fields_doc(table)
    return cls


# Its fields are the table's; its model, :data:`MODEL`, is attached once it is derived
# (section 7), before any glider is made.
class Glider(_glider_dataclass(PARAMETERS, None, "_ReportGlider")):
    """The report's glider: ``Glider(m=390.0, g=9.81, CD=0.04, CL=1.48)`` by default.

    A frozen dataclass with one field per row of :data:`PARAMETERS` (the fields, their units
    and accepted ranges are listed below); a value outside its range is a ValueError naming
    the field.  ``dataclasses.replace(glider, CD=0.155)`` is the same glider with another
    drag.  For another model, :func:`glider_class` makes the class of its gliders.
    """


Glider.__doc__ = Glider.__doc__.rstrip() + _fields_doc(PARAMETERS, "    ")


GLIDER = instance(_GliderBehaviour, "a gh.Glider")


@accepts(glider=GLIDER, module=one_of("math", "numpy"), moving=optional(one_of("V", "theta")))
def slope(glider: Any, module: str = "math", moving: str | None = None) -> Callable[..., Any]:
    """The right-hand side of ``glider``'s model as ``f(V, theta, x, y)`` -> the four rates,
    for floats (``module="math"``) or arrays ("numpy"); ``moving`` ("V" or "theta") holds the
    other variables still (the report's §3.1)."""
    function = _compiled(glider.model, "rhs" if moving is None else f"rhs {moving}", module)
    return functools.partial(function, *glider.arguments.values())


# 4. The two steps, and the loop of one flight.
def _a_state(state: Any) -> bool:
    return isinstance(state, tuple | list) and len(state) == 4


def _state(name: str, state: Any) -> tuple:
    """``(V [m/s, > 0], theta [rad], x [m], y [m])``: numbers, or arrays of numbers."""
    checked_kind(name, state, tuple | list, "(V, theta, x, y)", test=_a_state)
    return tuple(_reals(f"{name}[{k}]", v, unit, positive=k == 0)
                 for k, (v, unit) in enumerate(zip(state, ("m/s", "rad", "m", "m"), strict=True)))


SLOPE_FUNCTION = instance(Callable, "the slope function f(V, theta, x, y)")


@accepts(f=SLOPE_FUNCTION, state=_state, dt=number("s", above=0.0))
def euler_step(f: Callable[..., Any], state: tuple, dt: float) -> tuple:
    """One explicit Euler step, as the report's Appendix C takes it: X + dt f(X).

    Every variable moves by ``dt`` [s] times its slope at the old state.  ``f`` returns the
    four slopes at ``state = (V [m/s], theta [rad], x [m], y [m])``, floats or arrays; the
    result is the state ``dt`` later.
    """
    V, theta, x, y = state
    dV, dtheta, dx, dy = f(V, theta, x, y)
    return V + dt * dV, theta + dt * dtheta, x + dt * dx, y + dt * dy


@accepts(f=SLOPE_FUNCTION, state=_state, dt=number("s", above=0.0))
def rk4_step(f: Callable[..., Any], state: tuple, dt: float) -> tuple:
    """One classical fourth-order Runge-Kutta step (arguments as :func:`euler_step`).

    Four slopes: k1 at the start, k2 at the midpoint reached with k1, k3 at the midpoint
    reached with k2, k4 at the end reached with k3; the step moves by dt times their weighted
    mean ``(k1 + 2 k2 + 2 k3 + k4) / 6``.
    """
    V, theta, x, y = state
    h = dt / 2
    k1V, k1theta, k1x, k1y = f(V, theta, x, y)
    k2V, k2theta, k2x, k2y = f(V + h * k1V, theta + h * k1theta, x + h * k1x, y + h * k1y)
    k3V, k3theta, k3x, k3y = f(V + h * k2V, theta + h * k2theta, x + h * k2x, y + h * k2y)
    k4V, k4theta, k4x, k4y = f(V + dt * k3V, theta + dt * k3theta, x + dt * k3x, y + dt * k3y)
    w = dt / 6
    return (V + w * (k1V + 2 * k2V + 2 * k3V + k4V),
            theta + w * (k1theta + 2 * k2theta + 2 * k3theta + k4theta),
            x + w * (k1x + 2 * k2x + 2 * k3x + k4x),
            y + w * (k1y + 2 * k2y + 2 * k3y + k4y))


#: The steps the flights take: the bodies above (the loop checks every state it accepts, so
#: the flights skip the argument checks of a call from outside).
STEPS = {"euler": euler_step.__wrapped__, "rk4": rk4_step.__wrapped__}

METHODS = tuple(STEPS)

#: Status of a flight: it reached its end, the next step (or an RK4 stage) would take the
#: speed to V <= 0 where the model is singular, or the state stopped being finite.
STATUSES = ("ok", "zero_speed", "diverged")

#: Largest work of one call [flight-steps, i.e. steps x flights]: minutes of computing.
MAX_FLIGHT_STEPS = 200_000_000


class _LeftModel(Exception):
    """A state outside the model: ``code`` 1 (zero speed: finite, V <= 0) or 2 (diverged)."""

    def __init__(self, V: float, theta: float) -> None:
        super().__init__(V)
        finite = math.isfinite(V) and math.isfinite(theta)
        self.code, self.V = (1, V) if finite else (2, 0.0)


def _inside(V: float, theta: float, solver: bool = False) -> None:
    """Raise :class:`_LeftModel` unless ``0 < V < inf`` and theta is finite; for the adaptive
    ``solver``, V < 0 is let through (it rejects such a step, and its event finds V = 0).
    (x and y need no test: while V and theta are finite and t_end <= 1e9 s, they cannot
    overflow.)"""
    if not ((0.0 < V < math.inf or (solver and -math.inf < V < 0.0)) and math.isfinite(theta)):
        raise _LeftModel(V, theta)


def _guarded(f: Callable[..., Any]) -> Callable[..., Any]:
    """``f`` that first checks the state it is asked for (RK4's stages may leave the model)."""
    def guarded(V: float, theta: float, x: float, y: float) -> Any:
        _inside(V, theta)
        return f(V, theta, x, y)

    return guarded


class _Stop(NamedTuple):
    """How a flight ended: ``steps`` taken, status ``code`` (index into STATUSES; 3, within
    :func:`simulate` only, for a flight that came down to its ground), and the speed ``V``
    [m/s] that left the model (arrays for a batch)."""

    steps: Any
    code: Any
    V: Any


def _fly(step: Callable[..., tuple], f: Callable[..., Any], state: tuple, dt: float, n: int,
         every: int, ground: float = -math.inf) -> tuple[np.ndarray, np.ndarray, _Stop]:
    """Up to ``n`` steps of one flight from ``state``: take a step, check it, keep it.

    Keeps every ``every``-th state and the last; a step that leaves the model ends the flight
    at the last valid state; a step that comes down to ``ground`` [m] ends it where it
    touches (linear within the step: Euler's own path between its steps), status code 3.
    Returns the kept step numbers (the touchdown's a fraction of a step), the kept states
    ((kept, 4)) and the :class:`_Stop`.
    """
    kept = array.array("d", state)  # raw doubles: a quarter of the memory of a tuple per step
    keep, inf, isfinite = kept.extend, math.inf, math.isfinite  # looked up once, not per step
    stop, end = _Stop(n, 0, 0.0), float(n)
    for i in range(1, n + 1):
        try:
            new = step(f, state, dt)
            # _inside, written out: its call would cost a tenth of an Euler step.
            if not (0.0 < new[0] < inf and isfinite(new[1])):
                raise _LeftModel(new[0], new[1])
        except _LeftModel as left:
            stop, end = _Stop(i - 1, left.code, left.V), i - 1.0
            break
        if new[3] <= ground:
            share = (state[3] - ground) / (state[3] - new[3])  # of the step, in (0, 1]
            state = (*(a + share * (b - a) for a, b in zip(state[:3], new[:3], strict=True)),
                     ground)
            stop, end = _Stop(i, 3, 0.0), i - 1 + share
            break
        state = new
        if i % every == 0:
            keep(state)
    steps = np.arange(len(kept) // 4) * every
    if steps[-1] != end:
        steps = np.append(steps, end)
        kept.extend(state)
    return steps, np.frombuffer(kept).reshape(-1, 4), stop


# 5. simulate and reference.
T_END = number("s", above=0.0, at_most=1e9)


#: The largest start angle [rad] a flight accepts, as wrap_angle: beyond it sin and cos of a
#: double have no digits left (1e9 rad is known to about 1e-7 rad).
ANGLE_LIMIT = 1e9


@accepts(glider=GLIDER, V0=numbers_or_array("m/s", positive=True),
         theta0=numbers_or_array("rad", limit=ANGLE_LIMIT), t_end=T_END, dt=number("s", above=0.0),
         method=one_of(*METHODS), x0=numbers_or_array("m"), y0=numbers_or_array("m"),
         sample_every=optional(number("steps", at_least=1, at_most=MAX_FLIGHT_STEPS,
                                      whole=True)), ground=optional(number("m")))
def simulate(glider: Any, V0: Any, theta0: Any, t_end: float, dt: float, method: str = "euler",
             x0: Any = 0.0, y0: Any = 0.0, *, sample_every: int | None = 1,
             ground: float | None = None) -> Flight:
    """Fly the glider with a fixed step, Euler (:func:`euler_step`) or RK4 (:func:`rk4_step`).

    Euler is the report's Appendix C (``n = round(t_end/dt)`` steps).  A flight whose next step
    or an RK4 stage would take V to <= 0 stops at its last valid step with status
    ``"zero_speed"``; a non-finite state with ``"diverged"``; theta is never wrapped.  The
    start -- ``V0`` [m/s, > 0], ``theta0`` [rad], ``x0``, ``y0`` [m] -- may be 1-D arrays: a
    batch, each member bit for bit as it would fly alone (where numpy's functions give
    math's bits, as sin and cos do for the report's model; numpy's tanh, for one, differs
    from math's in the last bit).  ``t_end`` [s] in (0, 1e9], ``dt``
    [s] in (0, t_end]; ``sample_every=k`` keeps every k-th step and the last (None: start and
    end).  ``ground`` [m], below ``y0``, ends a single flight where it comes down to that
    height, as :func:`reference` does (status ``"ok"``, the last sample the touchdown, linear
    within the step that crossed it: Euler's own path between its steps, RK4's to O(dt**2)).
    Returns a :class:`Flight` sampled at ``t = i*dt``.
    """
    width = _batch_width(V0, theta0, x0, y0)  # before any copy: a refused batch costs nothing
    if ground is not None and width:
        raise ValueError("ground ends a single flight; for a batch, fly it without ground and "
                         "take gh.touchdown(flight.member(i), ground) of each member")
    if ground is not None and not ground < y0:
        raise ValueError(f"ground must be below y0 = {y0:g} m; got {ground:g}")
    if width:
        return _simulate_batch(glider, (V0, theta0, x0, y0), width, t_end, dt, method,
                               sample_every)
    # Measured with tracemalloc: a kept state costs ~59 bytes at the peak (four doubles, the
    # buffer growing, the arrays).
    n, every = _plan(t_end, dt, 1, 64, 0, sample_every, method)
    start = (V0, theta0, x0, y0)
    f = slope(glider) if method == "euler" else _guarded(slope(glider))
    bar, floor = _progress(method, n, 1), -math.inf if ground is None else ground
    if bar is None:
        steps, rows, stop = _fly(STEPS[method], f, start, dt, n, every, floor)
    else:
        steps, rows, stop = _fly_in_parts(STEPS[method], f, start, dt, n, every, bar, floor)
    message = None
    if stop.code == 3:  # came down to the ground: an ordinary end, as reference's
        message = f"reached the ground, y = {ground:g} m, at t = {steps[-1] * dt:.6g} s"
        stop = stop._replace(code=0)
    flight = _flight(glider, method, start, t_end, dt, sample_every, steps * dt, rows.T, stop,
                     message=message)
    flight.message += _beyond_limit(glider, method, dt)
    return flight


#: The largest start angle [rad] of a converged flight: the solver bounds theta's error by
#: rtol |theta|, which at 1e9 rad would allow 0.1 rad at rtol = 1e-10.
REFERENCE_ANGLE_LIMIT = 1e3


@accepts(glider=GLIDER, V0=number("m/s", above=0.0),
         theta0=number("rad", at_least=-REFERENCE_ANGLE_LIMIT, at_most=REFERENCE_ANGLE_LIMIT),
         t_end=T_END,
         x0=number("m"), y0=number("m"), rtol=number("", at_least=1e-13, at_most=1e-2),
         atol=number("", at_least=1e-13, at_most=1e-2), dt=optional(number("s", above=0.0)),
         ground=optional(number("m")))
def reference(glider: Any, V0: float, theta0: float, t_end: float, *, x0: float = 0.0,
              y0: float = 0.0, rtol: float = 1e-12, atol: float = 1e-12,
              dt: float | None = None, ground: float | None = None) -> Flight:
    """The converged flight: scipy's DOP853 at rtol = atol = 1e-12, with dense output.

    The independent solution every reproduced number is compared against; status
    ``"zero_speed"`` (a terminal event) only if the speed really reaches zero.  Arguments as
    :func:`simulate` (one flight; ``theta0`` within +-1000 rad, since the solver bounds its
    error relative to |theta|); ``rtol``, ``atol`` in [1e-13, 1e-2]; ``dt`` [s] samples it
    at ``t = k*dt`` as simulate would, instead of at the solver's steps; ``ground`` [m], below
    ``y0``, ends the flight where it first comes down to that height (a terminal event; status
    ``"ok"``, the last sample the touchdown, :func:`touchdown`).
    """
    if ground is not None and not ground < y0:
        raise ValueError(f"ground must be below y0 = {y0:g} m; got {ground:g}")
    start = (float(V0), float(theta0), float(x0), float(y0))
    t_eval = None if dt is None else np.arange(_plan(t_end, dt, sample_bytes=5 * 8)[0] + 1) * dt
    t_final = t_end if t_eval is None else float(t_eval[-1])
    try:
        sol = _solve(slope(glider), list(start), t_final, t_eval, rtol, atol, ground=ground)
    except _LeftModel as left:
        return _flight(glider, "dop853", start, t_end, None, None, np.zeros(1),
                       np.array(start)[:, None], _Stop(0, left.code, 0.0), evaluations=0,
                       message=(f"the solver asked for a state outside the model "
                                f"({STATUSES[left.code]}); the arrays hold the start only"))
    return _solved_flight(glider, start, t_end, t_final, dt, sol, ground)


# 6. The steady glide, the Jacobian and its eigenvalues, at a height y (the model's own
#    when its rates use y; the report's do not), and the rates at any state.
@accepts(glider=GLIDER, y=number("m"))
def equilibrium(glider: Any, y: float = 0.0) -> tuple[float, float]:
    """The steady glide at height ``y`` [m], equations 4.1-4.2 as sympy derives them:
    ``(V_eq [m/s], theta_eq [rad])`` = ``(sqrt(m g) / (CD**2 + CL**2)**(1/4), -atan(CD/CL))``
    for the report's model; a ValueError naming the parameters when there is none.
    """
    steady = _at_height(glider, "equilibrium", y)
    V_eq, theta_eq = (float(v) for v in steady)
    return V_eq, theta_eq


@accepts(glider=GLIDER, V=optional(number("m/s", above=0.0)), theta=optional(number("rad")),
         y=number("m"))
def jacobian(glider: Any, V: float | None = None, theta: float | None = None,
             y: float = 0.0) -> np.ndarray:
    """The 2x2 Jacobian of (dV/dt, dtheta/dt) in (V, theta) at ``V`` [m/s], ``theta`` [rad]
    and height ``y`` [m] (the steady glide when V and theta are omitted: sympy's Jacobian
    there, exact at every accepted glider): ``[[1/s, m/s**2/rad], [rad/m, 1/s]]``.
    """
    V_eq, theta_eq = equilibrium(glider, y)
    if V is None and theta is None:
        return np.asarray(_at_height(glider, "jacobian at the steady glide", y), dtype=float)
    V = V_eq if V is None else V
    theta = theta_eq if theta is None else theta
    try:
        matrix = np.asarray(_compiled(glider.model, "jacobian")(
            V, theta, 0.0, y, **glider.arguments), dtype=float)
    except (OverflowError, ZeroDivisionError):
        matrix = np.full((2, 2), np.inf)
    if not np.isfinite(matrix).all():
        raise ValueError(f"V = {V:g} m/s is outside the range where this glider's Jacobian is "
                         "finite")
    return matrix


@accepts(glider=GLIDER, y=number("m"))
def eigenvalues(glider: Any, y: float = 0.0) -> np.ndarray:
    """Eigenvalues [1/s] of the Jacobian at the steady glide at height ``y`` [m], positive
    imaginary part first (a complex pair, a stable spiral, for the report's gliders).  For
    rates that depend on y it is the (V, theta) Jacobian at that height held fixed: the
    linearisation of a glide steady only while y changes slowly (dy/dt's coupling is left out).
    """
    lam = np.linalg.eigvals(jacobian(glider, y=y)).astype(complex)
    return np.array(sorted(lam, key=lambda z: (-z.imag, -z.real)))


@accepts(glider=GLIDER, V=numbers_or_array("m/s", positive=True),
         theta=numbers_or_array("rad"), y=number("m"))
def rhs(glider: Any, V: Any, theta: Any, y: float = 0.0) -> tuple[Any, Any, Any, Any]:
    """The slopes of equations 2.1-2.4 at speed ``V`` [m/s, > 0] and angle ``theta`` [rad]
    (numbers or arrays), at height ``y`` [m]: ``(dV/dt [m/s**2], dtheta/dt [rad/s], dx/dt,
    dy/dt [m/s])``.
    """
    try:
        shape = np.broadcast_shapes(np.shape(V), np.shape(theta))
    except ValueError:
        raise ValueError(f"V and theta must be numbers or arrays of one shape; got shapes "
                         f"{np.shape(V)} and {np.shape(theta)}") from None
    with np.errstate(all="ignore"):
        slopes = slope(glider, "numpy")(np.asarray(V), np.asarray(theta), 0.0, y)
    slopes = tuple(np.broadcast_to(s, shape)[()] * 1.0 for s in slopes)
    if not all(np.isfinite(s).all() for s in slopes):
        overflowing = ~np.atleast_1d(np.isfinite(sum(np.abs(s) for s in slopes)))
        bad = float(np.atleast_1d(np.broadcast_to(V, shape))[overflowing][0])
        raise ValueError(f"V = {bad:g} m/s is too {'small' if bad < 1 else 'large'} for this "
                         "glider: its slopes overflow (dtheta/dt holds g/V, dV/dt C_D V**2/m)")
    return slopes


# 7. The derivation: what sympy derives from the rates (and a root finder, where sympy
#    cannot solve them), cached, and compiled to numbers.
@dataclasses.dataclass(frozen=True)
class SymbolicModel:
    """Equations of motion and what sympy derives from them: the ``state`` symbols
    ``(V, theta, x, y)``, the ``parameters`` (of ``table``), ``rhs``, the steady glide
    ``theta_eq``, ``V_eq`` (functions of the height y when the rates use it), and the
    ``jacobian`` of (dV/dt, dtheta/dt) in (V, theta), also at the steady glide
    (``jacobian_eq``).  ``MODEL.V``, ``MODEL.C_L``: a symbol by its name.  A model whose
    steady glide sympy cannot solve is ``numerical``: its ``V_eq`` and ``theta_eq`` are
    unknown functions of the parameters (a root finder finds their values for each glider, by
    the rule of :func:`derive_model` with ``near``), its ``jacobian_eq`` the Jacobian there.
    """

    table: tuple[Parameter, ...]
    state: tuple[sp.Symbol, ...]
    parameters: tuple[sp.Symbol, ...]
    rhs: sp.ImmutableMatrix
    theta_eq: sp.Expr
    V_eq: sp.Expr
    jacobian: sp.ImmutableMatrix
    jacobian_eq: sp.ImmutableMatrix
    numerical: bool = False
    near: tuple[float, float] | None = None

    def __getattr__(self, name: str) -> sp.Symbol:
        if name.startswith("_") or "state" not in vars(self):  # pickle's probes, unpickling
            raise AttributeError(name)
        for symbol in (*self.state, *self.parameters):
            if symbol.name == name:
                return symbol
        raise AttributeError(name)

    def equations(self) -> list[sp.Eq]:
        """Equations 2.1-2.4 as ``sympy.Eq`` objects, written as in the report, for display."""
        t = sp.Symbol("t")
        d = {s: sp.Derivative(sp.Function(s.name)(t), t) for s in self.state}
        return [
            sp.Eq(self.m * d[self.V], sp.expand(self.m * self.rhs[0])),
            sp.Eq(self.m * self.V * d[self.theta], sp.expand(self.m * self.V * self.rhs[1])),
            sp.Eq(d[self.x], self.rhs[2]),
            sp.Eq(d[self.y], self.rhs[3]),
        ]


#: Attributes every glider class has besides its fields: no parameter may be named so.
RESERVED_FIELDS = frozenset({"model", "arguments", "substitutions", "lift_to_drag"})


def _assumptions(parameter: Parameter) -> dict[str, bool]:
    """What sympy may assume of ``parameter``: positive where its range is above 0,
    nonnegative where it starts at 0, real otherwise."""
    if parameter.low > 0:
        return {"positive": True}
    return {"nonnegative": True} if parameter.low == 0 else {"real": True}


def _a_table(table: Any) -> bool:
    return isinstance(table, tuple) and bool(table) and all(isinstance(p, Parameter)
                                                            for p in table)


@accepts(rates=instance(Callable, "a function of V, theta (x, y if it uses them) and the "
                        "table's symbols by name, returning the four rates"),
         table=instance(tuple, "a non-empty tuple of gh.Parameter", test=_a_table),
         near=optional(instance(tuple, "(V [m/s], theta [rad]) near the steady glide wanted",
                                test=lambda n: len(n) == 2 and all(
                                    isinstance(v, numbers.Real) and math.isfinite(v) for v in n)
                                and n[0] > 0)))
def derive_model(rates: Callable[..., tuple] = report_rates,
                 table: tuple[Parameter, ...] = PARAMETERS,
                 near: tuple[float, float] | None = None) -> SymbolicModel:
    """The model of ``rates`` with its steady glide and Jacobian, derived by sympy.

    ``rates(V, theta, ..., <the table's symbols by name>)`` returns the four rates (dV/dt,
    dtheta/dt, dx/dt, dy/dt); it is handed ``x`` and ``y`` as well when it names them (air
    that thins with height: ``def rates(V, theta, y, m, g, C_D, C_L, H): ...``), but rates
    that use ``x`` are refused: what is derived is a function of the height alone.  Write
    the rates with sympy's functions (``sp.exp``, ``sp.sin``; branches as ``sp.Piecewise``,
    ``sp.Heaviside``, ``sp.Max``, which a batch evaluates element by element, a step's
    DiracDelta taken as 0 in the Jacobian); a function numbers cannot evaluate (an undefined
    ``sp.Function``, ``sp.besselj``) is refused by name.  sympy assumes of each
    parameter what its range declares (positive above 0, nonnegative from 0, else real);
    a field may not be named as a glider's own attribute (:data:`RESERVED_FIELDS`).  The steady
    glide is a root that glides forward at the table's defaults and y = 0 and where the rates
    vanish (checked in numbers): the only one; where there are several (induced drag, D =
    C_D V**2 + K/V**2, has a slow steep dive and the glide), the only stable one (every
    eigenvalue of its Jacobian with a negative real part), or the one nearest ``near`` =
    (V [m/s], theta [rad]); several and not one stable, or none: a ValueError naming them.

    Rates whose steady glide sympy cannot solve -- its solve finds no root that glides (drag
    C_D V**2.5: it returns []), raises, or has not finished in :data:`SYMPY_SECONDS` -- give a
    ``numerical`` model, whose ``V_eq`` and ``theta_eq`` are unknown functions of the
    parameters that a root finder evaluates: scipy's ``root``, in ln V and theta with sympy's
    Jacobian, from each of :data:`GLIDE_STARTS` (V three to a decade from 1e-3 to 1e6 m/s,
    theta at five angles across (-pi/2, pi/2)).  A root counts where each rate is smaller
    than moving V by 1e-9 of itself, or theta by 1e-9 rad, would make it; roots closer than
    1e-6 (of V relatively, of theta in rad) are one; of the forward ones (V > 0, |theta| <
    pi/2) the rule above chooses.  Such a root holds for one set of values only: ``equilibrium``,
    ``jacobian``, ``eigenvalues`` and what uses them solve again at each glider's own parameters
    and height (0.1 to 0.2 s, then kept) and choose there by the same rule (several and no
    choice: a ValueError naming them; none: the message of a glider without a steady glide);
    the Jacobian stays sympy's, evaluated at that root.  None at the defaults: the ValueError
    above.  A numerical model is kept in the cache like any other.
    """
    key = _derivation_key(rates, table, near)
    model = _cached_model(key)
    if model is None:
        model = _derive(rates, table, near)
        _keep_model(key, model)
    return model


def _derive(rates: Callable[..., tuple], table: tuple[Parameter, ...],
            near: tuple[float, float] | None) -> SymbolicModel:
    """:func:`derive_model`'s derivation itself (sympy's solve and simplify: seconds)."""
    V = sp.Symbol("V", positive=True)
    theta, x, y = sp.symbols("theta x y", real=True)
    reserved = sorted({p.field for p in table} & RESERVED_FIELDS)
    if reserved:
        raise ValueError(f"table: the field name(s) {', '.join(reserved)} are the Glider "
                         f"class's own (reserved: {', '.join(sorted(RESERVED_FIELDS))}); "
                         "name the parameter another way")
    unnamable = sorted(p.symbol for p in table
                       if not p.symbol.isidentifier() or keyword.iskeyword(p.symbol)
                       or p.symbol in ("V", "theta", "x", "y"))
    if unnamable:
        raise ValueError(f"table: the symbol(s) {', '.join(unnamable)} cannot name a parameter "
                         "of the rates: a symbol must be a Python name that is no keyword "
                         "(lam, not lambda) and not a state variable (V, theta, x, y)")
    # What sympy may assume of a parameter is what its declared range says.
    parameters = {p.symbol: sp.Symbol(p.symbol, **_assumptions(p)) for p in table}
    asked = inspect.signature(rates).parameters
    position = {name: symbol for name, symbol in (("x", x), ("y", y)) if name in asked}
    try:
        inspect.signature(rates).bind(V, theta, **position, **parameters)
    except TypeError as error:
        raise ValueError(f"rates must take V, theta (x, y if it uses them) and the table's "
                         f"symbols {sorted(parameters)} by name: {error}") from None
    try:
        rhs = sp.ImmutableMatrix(rates(V, theta, **position, **parameters))
    except (TypeError, AttributeError) as error:  # np.exp(symbol), math.sin(symbol), ...
        raise ValueError(f"rates must be written with sympy, which derives the steady glide "
                         f"and the Jacobian from them: sp.exp, sp.sin, sp.sqrt, not numpy's or "
                         f"math's functions, which take numbers only ({error})") from None
    if rhs.shape != (4, 1):
        raise ValueError(f"rates must return the four rates (V, theta, x, y); got {rhs.shape[0]}")
    if x in rhs.free_symbols:
        raise ValueError("rates must not depend on x: the steady glide, the Jacobian and the "
                         "eigenvalues are functions of the height y alone (air, wind or terrain "
                         "that changes along the track is not a model of this kind)")
    at_defaults = {parameters[p.symbol]: p.default for p in table} | {x: 0, y: 0}
    # A step (sp.Heaviside) differentiates to DiracDelta, which is 0 wherever numbers can
    # ask (off the jump, as the Piecewise's own derivative is): the Jacobian holds it so.
    jacobian = sp.ImmutableMatrix(rhs[:2, 0].jacobian([V, theta]).replace(
        sp.DiracDelta, lambda *_: sp.S.Zero))
    _refuse_unevaluable((rhs, jacobian), (V, theta, x, y), tuple(parameters.values()), table)
    symbols = (table, (V, theta, x, y), tuple(parameters.values()), rhs)
    try:
        with _time_limit(SYMPY_SECONDS):
            V_eq, theta_eq = _steady_glide(rhs, jacobian, V, theta, at_defaults, near)
            jacobian_eq = sp.simplify(jacobian.subs({V: V_eq, theta: theta_eq}))
    except (_NoGlide, _TooLong) as why:  # sympy cannot say: a root finder, glider by glider
        # The steady glide is a function of the parameters (and height) that only numbers give.
        V_eq, theta_eq = (sp.Function(name)(*symbols[2], *([y] if y in rhs.free_symbols else []))
                          for name in ("V_eq", "theta_eq"))
        model = SymbolicModel(*symbols, theta_eq, V_eq, jacobian, sp.ImmutableMatrix(
            jacobian.subs({V: V_eq, theta: theta_eq})), numerical=True, near=near)
        if math.isnan(_numerical_glide(model, 0.0, 0.0, tuple(p.default for p in table))[0]):
            raise ValueError(f"rates must have a steady glide (V > 0, forward, the rates zero) "
                             f"at the table's defaults; {why}, and a root finder none from "
                             f"{GLIDE_STARTS[0].size * GLIDE_STARTS[1].size} starts (V in "
                             f"[{GLIDE_STARTS[0][0]:g}, {GLIDE_STARTS[0][-1]:g}] m/s, theta in "
                             "(-pi/2, pi/2))") from None
        return model
    return SymbolicModel(*symbols, theta_eq, V_eq, jacobian, sp.ImmutableMatrix(jacobian_eq),
                         near=near)


def _refuse_unevaluable(expressions: tuple[sp.ImmutableMatrix, ...], state: tuple,
                       parameters: tuple, table: tuple[Parameter, ...]) -> None:
    """A ValueError unless the rates and their Jacobian (``expressions``) evaluate in numbers:
    for one flight (math) and a batch's arrays (numpy), at V = 10 m/s, theta = -0.1 rad and
    the table's defaults.  It names what cannot be: an undefined ``sp.Function``, or a
    function such as ``sp.besselj`` that neither math nor numpy has."""
    undefined = sorted({str(f) for e in expressions
                        for f in e.atoms(sp.core.function.AppliedUndef)})
    if undefined:
        raise ValueError(f"rates use {', '.join(undefined)}, a function sympy knows nothing of "
                         "(an sp.Function with no formula): write its formula in the rates")
    values = [p.default for p in table]
    one, batch = (10.0, -0.1, 0.0, 0.0), tuple(np.full(2, v) for v in (10.0, -0.1, 0.0, 0.0))
    for module, at in (("math", one), ("numpy", batch)):
        for expression in expressions:
            function = sp.lambdify((*state, *parameters), expression.tolist(), module)
            # A parameter named as a function the code calls (sin) or a constant it reads
            # (pi, e) would stand in for it.
            source = inspect.getsource(function).split(":", 1)[1]
            hidden = sorted(str(p) for p in parameters
                            if re.search(rf"\b{re.escape(str(p))}\s*\(", source)
                            or (str(p), True) in (("pi", expression.has(sp.pi)),
                                                  ("e", expression.has(sp.E))))
            if hidden:
                raise ValueError(f"table: the symbol(s) {', '.join(hidden)} name a function "
                                 "the rates use; name the parameter another way")
            try:
                function(*at, *values)
            except (NameError, NotImplementedError, TypeError) as error:
                used = sorted({type(f).__name__ for f in expression.atoms(sp.Function)})
                what = getattr(error, "name", None) or (
                    f"one of {', '.join(used)} ({str(error).splitlines()[0]})")
                where = "one flight's numbers (math)" if module == "math" else (
                    "a batch's arrays (numpy)")
                raise ValueError(f"rates use {what}, which {where} cannot evaluate: write "
                                 "the rates with sympy's elementary functions (sp.exp, sp.sin, "
                                 "sp.sqrt, sp.tanh), sp.Piecewise or sp.Heaviside") from None
            except (ArithmeticError, ValueError):
                pass  # singular at this one test state: a flight asks elsewhere


#: Seconds sympy may take to solve and simplify the steady glide before a root finder does it
#: instead (the slowest model the tests derive, induced drag, takes 9 s; a quartic drag hangs).
SYMPY_SECONDS = 30.0


#: How often [s] the alarm of a time limit is raised again once it has expired.
TIME_LIMIT_REPEAT = 0.1


class _TooLong(BaseException):
    """sympy did not finish in time (a BaseException: sympy's ``except Exception`` lets it by)."""


class _NoGlide(Exception):
    """sympy's roots hold no steady glide (the message says what it found)."""


class _Unchosen(ValueError):
    """Several steady glides and no rule to choose one (the message names them)."""


@contextlib.contextmanager
def _time_limit(seconds: float) -> Any:
    """Stop the block with _TooLong after ``seconds`` [s] (SIGALRM): in the main thread of a
    system that has it and when no other timer is set; otherwise the block has no limit."""
    import signal
    import threading

    if (not hasattr(signal, "setitimer") or signal.getitimer(signal.ITIMER_REAL)[0]
            or threading.current_thread() is not threading.main_thread()):
        yield
        return

    limiting = [True]

    def expire(*_: Any) -> None:
        if limiting[0]:
            raise _TooLong(f"sympy's elimination did not finish in {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    # The alarm repeats: Python ignores what a handler raises inside a finaliser or a weakref
    # callback that the garbage collector happens to be running ("Exception ignored in ..."),
    # and a single alarm lost so let sympy run on without limit (a CI run hung 40 min).
    signal.setitimer(signal.ITIMER_REAL, seconds, TIME_LIMIT_REPEAT)
    try:
        yield
    finally:
        while limiting[0]:
            with contextlib.suppress(_TooLong):  # an alarm before the flag falls is spent
                limiting[0] = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


#: Where derived models are kept (a pickle each, named by its key): the cache folder make
#: sets (build/.cache), else the project's build/.cache.
MODEL_CACHE_FOLDER = "glider-models"


def _model_cache() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path(__file__).resolve().parent / "build"
                / ".cache") / MODEL_CACHE_FOLDER


def _described(value: Any, depth: int = 0) -> str:
    """What a name the rates use stands for, as far as it can change the derivation: a
    function by its source (and what it uses in turn), a module by its name, a value by repr."""
    if inspect.ismodule(value):
        return f"module {value.__name__}"
    if inspect.isfunction(value) and depth < 3:
        code = value.__code__
        used = {name: _described(value.__globals__[name], depth + 1)
                for name in code.co_names if name in value.__globals__}
        cells = [_described(c.cell_contents, depth + 1) for c in value.__closure__ or ()]
        return repr((code.co_code, code.co_consts, code.co_names, used, cells))
    return repr(value)


def _derivation_key(rates: Callable[..., tuple], table: tuple[Parameter, ...],
                    near: tuple[float, float] | None) -> str:
    """The derivation's key: the rates (their code, and what each name they use stands for),
    the table, ``near``, :data:`SYMPY_SECONDS`, this module's own source and sympy's version."""
    import hashlib  # only here: the key is made once per derivation

    digest = hashlib.sha256()
    for part in (_described(rates), repr(table), repr(near), repr(SYMPY_SECONDS), sp.__version__,
                 Path(__file__).read_bytes()):
        digest.update(part if isinstance(part, bytes) else part.encode())
    return digest.hexdigest()


def _cached_model(key: str) -> SymbolicModel | None:
    """The model kept under ``key``, or None: none kept, or unreadable, or another key's."""
    import pickle

    try:
        kept_key, model = pickle.loads((_model_cache() / f"{key}.pickle").read_bytes())
    except Exception:  # noqa: BLE001 -- any unreadable entry is derived again
        return None
    return model if kept_key == key and isinstance(model, SymbolicModel) else None


def _keep_model(key: str, model: SymbolicModel) -> None:
    """Keep ``model`` under ``key`` (written whole, then renamed: readers never see a part);
    a folder that cannot be written keeps nothing."""
    import pickle

    folder = _model_cache()
    partial = folder / f".{key}.{os.getpid()}.partial"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        partial.write_bytes(pickle.dumps((key, model), protocol=pickle.HIGHEST_PROTOCOL))
        partial.replace(folder / f"{key}.pickle")
    except OSError:
        with contextlib.suppress(OSError):  # no folder to hold it, or none left behind
            partial.unlink(missing_ok=True)


def _steady_glide(rhs: sp.Matrix, jacobian: sp.Matrix, V: sp.Symbol, theta: sp.Symbol,
                  at_defaults: dict,
                  near: tuple[float, float] | None = None) -> tuple[sp.Expr, sp.Expr]:
    """Where dV/dt = dtheta/dt = 0, by elimination rather than a recipe for these equations:
    with w = V**2, s = sin(theta), c = cos(theta) and s**2 + c**2 = 1 the rates' numerators
    are polynomials.  Of their roots, those that glide forward (w > 0, c > 0) at the defaults
    (``at_defaults``, height 0) and where the rates vanish there (checked in numbers) are the
    steady glides; one is taken: the only one, or the one nearest ``near`` = (V [m/s], theta
    [rad]), or else the only stable one (every eigenvalue of its Jacobian with a negative real
    part).  Several and not one stable: a ValueError naming them; none: _NoGlide."""
    w = sp.Symbol("w", positive=True)
    s, c = sp.symbols("s c", real=True)
    polynomials = [sp.expand(sp.numer(sp.together(rate)).subs(
        {sp.sin(theta): s, sp.cos(theta): c}).subs(V, sp.sqrt(w))) for rate in rhs[:2]]
    try:
        roots = sp.solve([*polynomials, s**2 + c**2 - 1], [w, s, c], dict=True)
    except NotImplementedError:
        roots = []
    rates = sp.lambdify((V, theta), [rate.subs(at_defaults) for rate in rhs[:2]], "mpmath")
    at_glide = sp.lambdify((V, theta), jacobian.subs(at_defaults), "mpmath")
    glides = []  # (V, theta, eigenvalues, root) at the defaults
    for root in roots:
        try:
            w_value, s_value, c_value = (complex(root[u].subs(at_defaults)) for u in (w, s, c))
        except (KeyError, TypeError):  # a root with a free variable, or no number at the defaults
            continue
        if not (abs(w_value.imag) < 1e-12 < w_value.real and c_value.real > 0):
            continue
        V_value, theta_value = math.sqrt(w_value.real), math.atan2(s_value.real, c_value.real)
        # A root of the numerators that is no zero of the rates (a pole cancelled) is no glide.
        residual = max(abs(complex(r)) for r in rates(V_value, theta_value))
        if residual > 1e-9 * (1 + max(abs(complex(v)) for v in at_defaults.values())):
            continue
        if any(abs(V_value - g[0]) <= 1e-9 * V_value and abs(theta_value - g[1]) <= 1e-9
               for g in glides):
            continue  # the same glide written another way
        matrix = np.array(at_glide(V_value, theta_value).tolist(), dtype=complex)
        glides.append((V_value, theta_value, np.linalg.eigvals(matrix), root))
    if not glides:
        raise _NoGlide(f"sympy's elimination found {len(roots)} root(s), none of them a "
                       "forward glide where the rates vanish")
    root = _chosen(glides, near, "at the table's defaults")[3]
    return sp.simplify(sp.sqrt(root[w])), sp.simplify(sp.atan2(root[s], root[c]))


def _chosen(glides: list[tuple], near: tuple[float, float] | None, where: str) -> tuple:
    """Of ``glides`` (V [m/s], theta [rad], eigenvalues [1/s], ...), the one nearest ``near``,
    else the only one, else the only stable one; else an _Unchosen naming them (``where``)."""
    def named(glide: tuple) -> str:
        eigen = ", ".join(f"{z.real:.3g}{z.imag:+.3g}i" for z in glide[2])
        kind = "stable" if all(z.real < 0 for z in glide[2]) else "unstable"
        return f"V = {glide[0]:.6g} m/s, theta = {glide[1]:.6g} rad ({kind}: eigenvalues {eigen})"

    if near is not None:
        return min(glides, key=lambda g: math.hypot((g[0] - near[0]) / max(near[0], 1e-300),
                                                     g[1] - near[1]))
    if len(glides) == 1:
        return glides[0]
    stable = [g for g in glides if all(z.real < 0 for z in g[2])]
    if len(stable) != 1:
        raise _Unchosen(f"rates have {len(glides)} steady glides {where}, {len(stable)} of them "
                        "stable: " + "; ".join(map(named, glides))
                        + ". Choose one with derive_model(..., near=(V, theta))")
    return stable[0]


#: Where the root finder of a numerical model starts: V [m/s] three to a decade from 1e-3 to
#: 1e6, theta [rad] at five angles across (-pi/2, pi/2): 140 starts.
GLIDE_STARTS = (np.geomspace(1e-3, 1e6, 28), np.linspace(-1.4, 1.4, 5))


@functools.lru_cache(maxsize=1024)
def _numerical_glide(model: SymbolicModel, x: float, y: float,
                     values: tuple[float, ...]) -> tuple[float, float]:
    """The steady glide (V [m/s], theta [rad]) of a numerical ``model`` at (``x``, ``y``) [m]
    with the parameters ``values`` (the table's order): of :func:`_numerical_glides`, the one
    derive_model's rule chooses (an _Unchosen naming them when it cannot); (nan, nan) for none."""
    glides = _numerical_glides(model, x, y, values)
    if not glides:
        return math.nan, math.nan
    moved = [f"{p.field} = {v:g} {p.unit}" for p, v in zip(model.table, values, strict=True)
             if v != p.default] + [f"y = {y:g} m"] * (y != 0)
    where = f"at {', '.join(moved)}" if moved else "at the table's defaults"
    return _chosen(glides, model.near, where)[:2]


def _numerical_glides(model: SymbolicModel, x: float, y: float,
                      values: tuple[float, ...]) -> list[tuple]:
    """Every forward steady glide (V [m/s], theta [rad], eigenvalues [1/s]) scipy's root finds
    from :data:`GLIDE_STARTS` (arguments as :func:`_numerical_glide`), as derive_model says."""
    from scipy.optimize import root  # here: importing scipy.optimize costs ~0.2 s

    rates, at = _compiled(model, "rhs"), _compiled(model, "jacobian")

    def scaled(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # In (ln V, theta): V stays positive, and both rates (dV/dt / V, dtheta/dt) are in 1/s.
        V, theta = math.exp(z[0]), float(z[1])  # Python floats: overflow is inf, not a warning
        dV, dtheta = rates(*values, V, theta, x, y)[:2]
        (a, b), (c, d) = at(V, theta, x, y, *values)
        return np.array([dV / V, dtheta]), np.array([[a - dV / V, b / V], [V * c, d]])

    glides: list[tuple] = []
    for start in itertools.product(np.log(GLIDE_STARTS[0]), GLIDE_STARTS[1]):
        try:
            z = root(scaled, start, jac=True, options={"xtol": 1e-13}).x
            if abs(z[1]) > math.pi:  # it went round by whole turns: solved again within one
                z = root(scaled, [z[0], math.remainder(z[1], math.tau)], jac=True,
                         options={"xtol": 1e-13}).x
            residual, slopes = scaled(z)
        except (ArithmeticError, ValueError, TypeError):  # overflow, a pole, a complex power
            continue
        V, theta = math.exp(z[0]), float(z[1])
        # A root: each rate smaller than moving V by 1e-9 of itself, or theta by 1e-9 rad, makes it.
        if not (abs(theta) < math.pi / 2 and np.isfinite(slopes).all()
                and (np.abs(residual) <= 1e-9 * np.abs(slopes).sum(axis=1)).all()):
            continue
        if not any(abs(V - g[0]) <= 1e-6 * V and abs(theta - g[1]) <= 1e-6 for g in glides):
            glides.append((V, theta, np.linalg.eigvals(np.array(at(V, theta, x, y, *values),
                                                                dtype=float))))
    return sorted(glides, key=lambda g: g[0])


class _Squares:
    """Prints ``V**2`` as ``(V*V)``: correctly rounded for floats and arrays alike, so one
    flight and a batch run the same source and get the same bits.  The parentheses keep it
    one factor wherever it stands: ``K/V**2`` is ``K/(V*V)``, not ``K/V*V``."""

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        if expr.exp == 2:
            base = self.parenthesize(expr.base, PRECEDENCE["Mul"])
            return f"({base}*{base})"
        return super()._print_Pow(expr, rational=rational)


class _SquarePrinter(_Squares, PythonCodePrinter):
    """The flights' printer: Python's, with :class:`_Squares`."""


class _NumPySquarePrinter(_Squares, NumPyPrinter):
    """The printer of a batch's arrays where the rates choose between branches
    (:data:`_BRANCHING`): Python's ``a if c else b``, ``max`` and ``min`` take one number,
    numpy's ``select`` and ``amax`` an array of them."""


#: What Python's printer writes as a choice between numbers (an ``if``, ``max``, ``min``,
#: ``copysign``), which a batch's arrays need written as numpy's.
_BRANCHING = (sp.Piecewise, sp.Max, sp.Min, sp.Heaviside, sp.sign, sp.core.relational.Relational)


@cache
def _compiled(model: SymbolicModel, what: str, module: str = "math") -> Callable[..., Any]:
    """``model`` lambdified once: ``"rhs"`` as ``f(<parameters>, V, theta, x, y)``,
    ``"rhs V"``/``"rhs theta"`` (only that variable moves), ``"equilibrium"``
    (``f(x, y, <parameters>)``), ``"jacobian"`` (``f(V, theta, x, y, <parameters>)``) or
    ``"jacobian at the steady glide"`` (``f(x, y, <parameters>)``), for ``module``
    "math" (floats) or "numpy" (arrays).  A numerical model's steady glide is its root
    finder's, for floats, at the values it is given."""
    state, parameters = model.state, model.parameters
    position = state[2:]
    if model.numerical and what in ("equilibrium", "jacobian at the steady glide"):
        def at_glide(x: float, y: float, **arguments: float) -> Any:  # solved for these values
            values = tuple(float(arguments[p.name]) for p in parameters)
            glide = _numerical_glide(model, float(x), float(y), values)
            if what == "equilibrium":
                return glide
            return _compiled(model, "jacobian")(*glide, x, y, *values)

        return at_glide
    if what == "equilibrium":
        return sp.lambdify((*position, *parameters), (model.V_eq, model.theta_eq), module)
    if what == "jacobian":
        return sp.lambdify((*state, *parameters), model.jacobian.tolist(), module)
    if what == "jacobian at the steady glide":
        return sp.lambdify((*position, *parameters), model.jacobian_eq.tolist(), module)
    rows = list(model.rhs)
    if what != "rhs":
        moving = 0 if what == "rhs V" else 1
        rows = [row if k == moving else sp.S.Zero for k, row in enumerate(rows)]
    kind = (_NumPySquarePrinter if module == "numpy"
            and any(row.has(*_BRANCHING) for row in rows) else _SquarePrinter)
    printer = kind({"fully_qualified_modules": False, "inline": True,
                    "allow_unknown_functions": True, "user_functions": {}})
    # The parameters first: functools.partial binds them positionally, which costs a flight
    # nothing (binding by keyword made the Euler loop 1.4x slower).
    return sp.lambdify((*parameters, *state), tuple(rows), module, cse=True, printer=printer)


@accepts(model=instance(SymbolicModel, "a model from gh.derive_model"),
         name=instance(str, "a Python name, such as 'Glider'", test=str.isidentifier))
def glider_class(model: SymbolicModel, name: str = "Glider") -> type:
    """A frozen dataclass with one field per parameter of ``model.table`` (its default, its
    range checked on creation), the parameters bound for the model's functions."""
    return _glider_dataclass(model.table, model, name)


#: The report's model and its sympy derivations (built once at import, or read from the cache).
MODEL = derive_model()
Glider.model = MODEL


# 8. The machinery of flights: batches, limits, progress, messages, the Flight.
@functools.lru_cache(maxsize=256)
def _stability_limit_of(glider: Any, method: str) -> float | None:
    """The method's stability limit [s] on the glider's phugoid at its steady glide at y = 0
    (gliders are frozen, so hashable); None where there is none to give (no steady glide,
    or a mode that grows or does not oscillate)."""
    try:
        lam = eigenvalues(glider)[0]
        return stability_limit(method, lam) if lam.imag > 0 else None
    except ValueError:
        return None


def _beyond_limit(glider: Any, method: str, dt: float) -> str:
    """What a flight's message adds when its step is beyond the method's stability limit."""
    limit = _stability_limit_of(glider, method)
    if limit is None or dt <= limit:
        return ""
    return (f"; dt = {dt:.6g} s is beyond {METHOD_NAMES[method]}'s stability limit on this "
            f"glider's phugoid, {limit:.3g} s: each step amplifies the swing, so the flight is "
            "the method's, not the model's")


def _at_height(glider: Any, what: str, y: float) -> Any:
    """The lambdified steady glide (``what``: "equilibrium" or "jacobian at the steady
    glide") at x = 0 and height ``y``; a ValueError naming the parameters when it has no
    finite real value."""
    try:
        values = _compiled(glider.model, what)(0.0, y, **glider.arguments)
        finite = all(math.isfinite(v) for v in np.ravel(np.asarray(values, dtype=float)))
    except _Unchosen:  # a numerical model's several glides here: they are named
        raise
    except (ValueError, ZeroDivisionError, OverflowError, TypeError):
        finite = False
    if not finite:
        raise ValueError(_no_steady_glide(glider, y))
    return values


def _no_steady_glide(glider: Any, y: float) -> str:
    """Why the steady glide has no value: the parameters away from their defaults, by name."""
    moved = [f"{p.field} = {getattr(glider, p.field):g} {p.unit} (default {p.default:g})"
             for p in glider.model.table if getattr(glider, p.field) != p.default]
    moved += [f"y = {y:g} m"] if y else []
    why = ("a root finder found none from its starts (gh.GLIDE_STARTS)" if glider.model.numerical
           else "its steady-glide expression has no finite real value there")
    return ("this glider has no steady glide (V > 0, forward) with "
            f"{', '.join(moved) or 'its default parameters'}: {why}; move those back towards "
            "their defaults")


METHOD_NAMES = {"euler": "Euler", "rk4": "RK4", "dop853": "DOP853"}

#: Right-hand-side evaluations per fixed step of each method.
EVALUATIONS_PER_STEP = {"euler": 1, "rk4": 4}

#: Largest memory [bytes] that one flight computation may need.
MAX_MEMORY_BYTES = 1 << 30

#: Seconds per step and per flight-step of simulate, (single flight, batch), measured on the
#: README's 2-core machine: the estimate behind the progress bars and the work cap's message.
_COST = {"euler": ((5e-7, 0.0), (1.5e-5, 1.5e-8)), "rk4": ((2.2e-6, 0.0), (6e-5, 8e-8))}

#: A simulate call estimated to take longer [s] shows a progress bar (never in unattended
#: runs, GLIDER_BATCH, whose stored outputs must not change).
PROGRESS_AFTER = 5.0

_PART_STEPS = 500_000  # steps between two moves of a single flight's bar (about 0.25 s)

#: Largest number of right-hand-side evaluations of one converged solution.
MAX_REFERENCE_EVALUATIONS = 300_000

#: Set (to anything but "" or "0") by the Makefile when notebooks run unattended.
BATCH_ENV = "GLIDER_BATCH"


def unattended() -> bool:
    """True in unattended runs (BATCH_ENV set): no progress bars, no widgets."""
    return os.environ.get(BATCH_ENV, "") not in ("", "0")


class _Watch:
    """A batch's slope (numpy), watching the states it is asked for (RK4's stages, when
    ``stages``) and each new state: member by member, the first state of a step that leaves
    the model, in the order a single flight meets them.  It works on the members still
    flying (``flying``, their places in the batch): one that stops is dropped, so that the
    others fly on without it (a stopped member would otherwise be stepped, checked and put
    back at every step until the end)."""

    def __init__(self, f: Callable[..., Any], width: int, stages: bool) -> None:
        self.f, self.stages = f, stages
        self.flying = np.arange(width)
        self._clear(width)

    def _clear(self, width: int) -> None:
        self.code = np.zeros(width, dtype=np.int8)  # this step's first bad state: 1 or 2
        self.V = np.zeros(width)
        self.seen = False

    def __call__(self, V: np.ndarray, theta: np.ndarray, x: Any, y: Any) -> Any:
        if self.stages:
            self.note(V, theta)
        return self.f(V, theta, x, y)

    def note(self, V: np.ndarray, theta: np.ndarray) -> None:
        # Almost always every member is inside (a sum holding a NaN or an inf is not finite).
        if V.min() > 0.0 and np.isfinite(V + theta).all():
            return
        finite = np.isfinite(V) & np.isfinite(theta)
        bad = (self.code == 0) & ~(finite & (V > 0.0))
        self.code[bad] = np.where(finite[bad], 1, 2)
        self.V[bad] = np.where(finite[bad], V[bad], 0.0)
        self.seen = self.seen or bool(bad.any())

    def settle(self, i: int, old: tuple, new: tuple, stop: _Stop, last: tuple) -> tuple:
        """Check step ``i``'s new state; a member that left the model stops at ``old`` (its
        last valid state, written into ``last``, every member's at full width) and is
        dropped.  Returns the state of the members that fly on."""
        self.note(new[0], new[1])
        if not self.seen:
            return new
        left = self.code > 0
        places = self.flying[left]
        stop.steps[places], stop.code[places], stop.V[places] = i - 1, self.code[left], \
            self.V[left]
        for whole, part in zip(last, old, strict=True):
            whole[places] = part[left]
        on = ~left
        self.flying = self.flying[on]
        self._clear(self.flying.size)
        return tuple(part[on] for part in new)


def _fly_batch(step: Callable[..., tuple], watch: _Watch, state: tuple, dt: float, n: int,
               every: int, bar: Any = None) -> tuple[np.ndarray, np.ndarray, _Stop]:
    """The loop of :func:`_fly` for a batch: every member as it would fly alone.  The kept
    states are written into one preallocated (kept, 4, flights) array, a stopped member's
    last valid state in every row after it stopped; ``bar`` (a progress bar, or None) moves
    every 1024 steps."""
    width = state[0].size
    steps = np.arange(0, n + 1, every)
    if steps[-1] != n:
        steps = np.append(steps, n)
    kept = np.empty((steps.size, 4, width))
    kept[0] = state
    last = tuple(part.copy() for part in state)  # each member's latest valid state
    stop = _Stop(np.full(width, n), np.zeros(width, dtype=np.int8), np.zeros(width))
    row, moved = 1, 0
    try:
        with np.errstate(all="ignore"):
            for i in range(1, n + 1):
                state = watch.settle(i, state, step(watch, state, dt), stop, last)
                if not watch.flying.size:  # every member has stopped: the rest is their end
                    kept[row:] = np.array(last)
                    break
                if i % every == 0 or i == n:
                    if watch.flying.size < width:  # the stopped members' rows: their last state
                        for whole, part in zip(last, state, strict=True):
                            whole[watch.flying] = part
                        state_row = last
                    else:
                        state_row = state
                    block = kept[row]
                    block[0], block[1], block[2], block[3] = state_row  # faster than np.stack
                    row += 1
                if bar is not None and i % 1024 == 0:
                    bar.update(1024)
                    moved += 1024
        if bar is not None:
            bar.update(n - moved)  # the steps since its last move: it ends at 100 %
    finally:
        if bar is not None:
            bar.close()
    return steps, kept, stop


def _batch_width(V0: Any, theta0: Any, x0: Any, y0: Any) -> int:
    """How many flights the starts hold: 0 for four numbers, else the common length of the
    1-D arrays among them (numbers go with every flight)."""
    shapes = {name: np.shape(v) for name, v in (("V0", V0), ("theta0", theta0), ("x0", x0),
                                                   ("y0", y0))}
    for name, shape in shapes.items():
        if len(shape) > 1:
            raise ValueError(f"{name} must be a number or a 1-D array; got shape {shape}")
    lengths = {shape[0] for shape in shapes.values() if shape}
    if len(lengths) > 1:
        raise ValueError("V0, theta0, x0 and y0 must be numbers or 1-D arrays of equal length; "
                         f"got lengths {[s[0] if s else 1 for s in shapes.values()]}")
    return lengths.pop() if lengths else 0


def _simulate_batch(glider: Any, starts: tuple, width: int, t_end: float, dt: float,
                    method: str, sample_every: int | None) -> Flight:
    """:func:`simulate` for starts given as arrays; after a member stops its arrays are
    masked (its last valid state beneath)."""
    # Measured with tracemalloc: a kept state costs 32 bytes per flight (preallocated) and one
    # for the mask; an RK4 step works with ~400 bytes per flight.
    n, every = _plan(t_end, dt, width, 33 * width, 400 * width, sample_every, method)
    start = tuple(np.array(np.broadcast_to(v, (width,)), dtype=float) for v in starts)
    watch = _Watch(slope(glider, "numpy"), width, stages=method == "rk4")
    steps, kept, stop = _fly_batch(STEPS[method], watch, start, dt, n, every,
                                   _progress(method, n, width))
    mask = steps[:, None] > stop.steps[None, :] if stop.code.any() else np.ma.nomask
    states = [np.ma.MaskedArray(kept[:, k], mask=mask) for k in range(4)]
    flight = _flight(glider, method, start, t_end, dt, sample_every, steps * dt, states, stop,
                     evaluations=n * EVALUATIONS_PER_STEP[method])
    note = _beyond_limit(glider, method, dt)
    flight.message = [message + note for message in flight.message] if note else flight.message
    return flight


def _estimate(method: str, steps: float, width: int) -> float:
    """Seconds [s] that ``steps`` steps of ``width`` flights take, at the measured rates."""
    per_step, per_flight = _COST[method][width > 1]
    return steps * (per_step + per_flight * width)


def _progress(method: str, steps: int, width: int) -> Any:
    """A progress bar (tqdm.auto: a widget in a notebook, a line on a terminal) over
    ``steps`` steps when they are estimated to take more than PROGRESS_AFTER; else None."""
    if _estimate(method, steps, width) < PROGRESS_AFTER or unattended():
        return None
    from tqdm.auto import tqdm

    return tqdm(total=steps, unit="step", unit_scale=True, leave=True,
                desc=f"{METHOD_NAMES[method]}, {width} flight{'s' if width > 1 else ''}")


def _fly_in_parts(step: Callable[..., tuple], f: Callable[..., Any], state: tuple, dt: float,
                  n: int, every: int, bar: Any, ground: float = -math.inf
                  ) -> tuple[np.ndarray, np.ndarray, _Stop]:
    """:func:`_fly` in parts of whole samples, the bar moving after each: the same states."""
    part = every * max(1, _PART_STEPS // every)
    steps, rows, done = [np.zeros(1, dtype=int)], [np.array([state])], 0
    try:
        while True:
            count = min(part, n - done)
            part_steps, part_rows, stop = _fly(step, f, state, dt, count, every, ground)
            steps.append(part_steps[1:] + done)
            rows.append(part_rows[1:])
            bar.update(stop.steps)
            if stop.code or done + count == n:
                return (np.concatenate(steps), np.concatenate(rows),
                        _Stop(done + stop.steps, stop.code, stop.V))
            done += count
            state = tuple(float(v) for v in part_rows[-1])
    finally:
        bar.close()


def _plan(t_end: float, dt: float, width: int = 1, sample_bytes: int = 0, working: int = 0,
          sample_every: int | None = 1, method: str = "euler") -> tuple[int, int]:
    """Refuse a step longer than the flight, and work or memory (bytes per kept step, working
    bytes) over the limits (each argument checked by its caller's declaration).  Returns
    ``(n = round(t_end / dt), every)``."""
    if dt > t_end:
        raise ValueError(f"dt must be in (0, t_end] = (0, {t_end:g}] s; got {dt:g}")
    if not t_end / MAX_FLIGHT_STEPS * width <= dt:  # t_end / dt * width steps, without overflow
        steps = t_end / dt * width
        amount = f"{steps:.3g}" if math.isfinite(steps) else "more than 1e308"
        raise ValueError(
            f"dt = {dt:g} s is too small for t_end = {t_end:g} s and {width} flight(s): "
            f"{amount} flight-steps, beyond the limit of {MAX_FLIGHT_STEPS:.3g}, which alone "
            f"would take about {_estimate(method, MAX_FLIGHT_STEPS / width, width) / 60:.0f} "
            "minutes: use a larger dt, a shorter t_end or fewer flights")
    n = round(t_end / dt)
    every = max(n, 1) if sample_every is None else int(sample_every)
    needed = (n // every + 2) * sample_bytes + working
    if needed > MAX_MEMORY_BYTES:
        raise ValueError(
            f"t_end/dt = {n} steps for {width} flight(s) would need {needed / 2**30:.3g} GiB "
            f"(limit {MAX_MEMORY_BYTES / 2**30:.0f} GiB): use a larger dt, fewer flights, or "
            "sample_every=k to keep every k-th step (None: the final state only)")
    return n, every


def _stop_message(code: int, method: str, t_stop: float, dt: float, V_bad: float,
                  t_end: float) -> str:
    if code == 0:
        if abs(t_stop - t_end) <= 1e-9 * t_end:
            return f"reached t_end = {t_end:.6g} s"
        return (f"reached t = {t_stop:.9g} s: t_end = {t_end:.9g} s is not a whole number of "
                f"steps dt = {dt:.6g} s, so round(t_end/dt) = {round(t_stop / dt)} steps were "
                "taken")
    step = f"t = {t_stop:.6g} s: the next {METHOD_NAMES[method]} step (dt = {dt:.6g} s)"
    if code == 1:
        return (f"speed reaches zero after {step} would take it to V = {V_bad:.3g} m/s <= 0, where "
                "the model is singular (dtheta/dt divides by V). The arrays end at the last "
                "valid step. Near zero speed the exact path turns over very fast: use a smaller "
                "dt, or gh.reference(), whose adaptive step follows the turn.")
    return (f"diverged at {step} gives a non-finite state. The arrays end at the last valid "
            "step; use a smaller dt.")


def _solve(f: Callable[..., Any], start: list[float], t_final: float, t_eval: np.ndarray | None,
           rtol: float, atol: float, caller: str = "reference", ground: float | None = None
           ) -> Any:
    """solve_ivp with DOP853, dense output and terminal events where V reaches zero and
    (``ground`` not None) where y comes down to ``ground``; ``caller`` names the function
    whose arguments the work limit's advice may name."""
    from scipy.integrate import solve_ivp  # here: importing scipy.integrate costs ~0.3 s
    evaluations = [0]

    def fun(_t: float, u: np.ndarray) -> Any:
        evaluations[0] += 1
        if evaluations[0] > MAX_REFERENCE_EVALUATIONS:
            raise ValueError(
                f"t_end = {t_final:g} s needs more than {MAX_REFERENCE_EVALUATIONS:.3g} "
                "right-hand-side evaluations at these tolerances: use a shorter t_end"
                + (" or looser rtol/atol" if caller == "reference" else ""))
        V, theta, x, y = u.tolist()  # floats, as the slope takes them (math's functions)
        _inside(V, theta, solver=True)
        return f(V, theta, x, y)

    def speed(_t: float, u: np.ndarray) -> float:
        return float(u[0])

    def height(_t: float, u: np.ndarray) -> float:
        return float(u[3]) - ground

    speed.terminal, speed.direction = True, -1
    height.terminal, height.direction = True, -1
    events = [speed] if ground is None else [speed, height]
    with np.errstate(all="ignore"):
        return solve_ivp(fun, (0.0, t_final), start, method="DOP853", rtol=rtol, atol=atol,
                         dense_output=True, events=events, t_eval=t_eval)


def _solved_flight(glider: Any, start: tuple, t_end: float, t_final: float, dt: float | None,
                   sol: Any, ground: float | None = None) -> Flight:
    """The :class:`Flight` of a finished :func:`_solve`."""
    t, states = np.asarray(sol.t, dtype=float), np.asarray(sol.y, dtype=float).reshape(4, -1)
    if sol.status == -1 and t.size == 0:  # failed before the first sample of t_eval
        t, states = np.zeros(1), np.array(start)[:, None]
    code, message = 0, _stop_message(0, "dop853", t_final, dt or t_end, 0.0, t_end)
    if sol.status == 1:  # a terminal event: 0, the speed reaches zero; 1, the ground
        event = 0 if sol.t_events[0].size else 1
        t_event = float(sol.t_events[event][0])
        if t_event > t[-1]:
            t, states = np.append(t, t_event), np.column_stack([states, sol.y_events[event][0]])
        if event == 1:
            states[3, -1] = ground  # the event's root, within round-off of the ground
            message = f"reached the ground, y = {ground:g} m, at t = {t_event:.6g} s"
        else:
            code = 1
            states[0, -1] = max(states[0, -1], 0.0)  # the root, within round-off of zero
            message = (f"speed reaches zero at t = {t_event:.6g} s, where the model is "
                       "singular (dtheta/dt divides by V)")
    elif sol.status != 0:
        code, message = 2, f"solve_ivp failed: {sol.message}"
    return _flight(glider, "dop853", start, t_end, None, None, t, states,
                   _Stop(len(sol.t) - 1, code, 0.0), message=message,
                   evaluations=int(sol.nfev), dense=_DenseOutput(sol.sol))


class _DenseOutput:
    """A reference's dense output, ``dense(t)`` -> the state at ``t`` [s] (shape (4,), or (4,
    n) for n times): scipy's ``OdeSolution``, with many times evaluated at once.

    scipy evaluates an array of times segment by segment, a Python loop over the solver's
    steps and over the times (0.08 s for the 2000 s flight on the 1/64 s grid); here each
    DOP853 segment's polynomial is evaluated for all the times at once, by the same
    operations in the same order as scipy's ``Dop853DenseOutput``, so the values are the
    same to the last bit (tests/test_integrators.py).
    """

    def __init__(self, solution: Any) -> None:
        self.solution = solution
        self._tables: tuple | None = None

    def __call__(self, t: Any) -> np.ndarray:
        t = np.asarray(t)
        if t.ndim != 1 or not self._dop853():
            return self.solution(t)
        sol = self.solution
        # Each time's segment, as OdeSolution finds it (a time on a step boundary belongs to
        # the step before it; times outside are extrapolated from the first or last step).
        segment = np.clip(np.searchsorted(sol.ts_sorted, t, side=sol.side) - 1, 0,
                          sol.n_segments - 1)
        if not sol.ascending:
            segment = sol.n_segments - 1 - segment
        t_old, h, y_old, F = self._table()
        x = ((t - t_old[segment]) / h[segment])[:, None]
        y = np.zeros((t.size, y_old.shape[1]))
        for i in range(F.shape[1]):  # Dop853DenseOutput._call_impl, for every time at once
            y += F[segment, F.shape[1] - 1 - i]
            if i % 2 == 0:
                y *= x
            else:
                y *= 1 - x
        y += y_old[segment]
        return y.T

    def _dop853(self) -> bool:
        from scipy.integrate._ivp.rk import Dop853DenseOutput

        return all(type(piece) is Dop853DenseOutput for piece in self.solution.interpolants)

    def _table(self) -> tuple:
        """Each segment's start, length, start state and polynomial coefficients."""
        if self._tables is None:
            pieces = self.solution.interpolants
            self._tables = (np.array([p.t_old for p in pieces]), np.array([p.h for p in pieces]),
                            np.array([p.y_old for p in pieces]),
                            np.array([p.F for p in pieces]))
        return self._tables


@dataclasses.dataclass
class Flight:
    """One flight, or a batch advanced together, as :func:`simulate` and :func:`reference`
    return it: ``t`` [s]; ``V`` [m/s], ``theta`` [rad, never wrapped], ``x``, ``y`` [m],
    shaped (samples,) or (samples, flights) and masked after a member stopped (its last valid
    state beneath); ``status`` (:data:`STATUSES`) and ``message`` per flight; the start ``V0``,
    ``theta0``, ``x0``, ``y0``; ``t_end``, ``dt`` [s] (None for the reference); ``method``;
    ``sample_every``; ``steps``; ``rhs_evaluations``; ``dense(t)`` (reference only);
    ``final``, the last valid state.
    """

    t: np.ndarray
    V: np.ndarray
    theta: np.ndarray
    x: np.ndarray
    y: np.ndarray
    status: Any
    message: Any
    glider: Any
    V0: Any
    theta0: Any
    t_end: float
    dt: float | None
    method: str
    x0: Any = 0.0
    y0: Any = 0.0
    sample_every: int | None = 1
    steps: Any = 0
    rhs_evaluations: int = 0
    dense: Callable[[Any], np.ndarray] | None = None
    final: np.ndarray | None = None
    #: Set by the helper for the flights it builds, whose every state it has checked: a batch
    #: keeping every step would otherwise spend a third of its time re-checking them.
    _checked: dataclasses.InitVar[bool] = False

    def __post_init__(self, _checked: bool) -> None:
        checked_kind("glider", self.glider, _GliderBehaviour, "a gh.Glider")
        checked_kind("method", self.method, (*METHODS, "dop853"))
        if self.dt is not None:
            checked_real("dt", self.dt, "s", above=0.0)
        shapes = {np.shape(getattr(self, q)) for q in ("V", "theta", "x", "y")}
        if len(shapes) != 1 or np.ndim(self.t) != 1 or next(iter(shapes))[:1] != np.shape(self.t):
            raise ValueError(f"t, V, theta, x and y must have matching shapes; got t "
                             f"{np.shape(self.t)} and {sorted(shapes)}")
        for name in () if _checked else ("t", "V", "theta", "x", "y"):
            _reals(name, np.ma.getdata(getattr(self, name)))
        if not _checked and (np.any(np.diff(self.t) <= 0) or np.any(np.ma.getdata(self.V) < 0)):
            raise ValueError("t must increase from sample to sample and V be >= 0 m/s; got t = "
                             f"{describe_value(self.t)}, V = {describe_value(self.V)}")
        if not set(np.atleast_1d(self.status)) <= set(STATUSES):
            raise ValueError(f"status must be one of {STATUSES}; got {describe_value(self.status)}")

    @property
    def is_batch(self) -> bool:
        """True when the flight holds several flights (2-D arrays)."""
        return np.ndim(self.V) == 2

    @property
    def ok(self) -> bool:
        """True when every flight reached ``t_end`` (a reference with ``ground``: the ground)."""
        return bool(np.all(np.asarray(self.status) == "ok"))

    def member(self, index: int) -> Flight:
        """Flight ``index`` of a batch, bit for bit as a separate run returns it."""
        if not self.is_batch:
            raise ValueError("member() needs a batch flight (V0 and theta0 given as arrays)")
        width = np.shape(self.V)[1]
        index = int(checked_real("index", index, "", at_least=-width, at_most=width - 1,
                                 whole=True))
        steps = int(self.steps[index])
        stored = np.rint(self.t / self.dt).astype(int)
        on_grid = stored <= steps
        states = [np.ma.getdata(q)[on_grid, index] for q in (self.V, self.theta, self.x, self.y)]
        t = self.t[on_grid]
        if stored[on_grid][-1] != steps:
            t = np.append(t, steps * self.dt)
            states = [np.append(a, f) for a, f in zip(states, self.final[:, index], strict=True)]
        start = tuple(float(getattr(self, q)[index]) for q in ("V0", "theta0", "x0", "y0"))
        stop = _Stop(steps, STATUSES.index(str(self.status[index])), 0.0)
        return _flight(self.glider, self.method, start, self.t_end, self.dt, self.sample_every,
                       t, states, stop, message=self.message[index])


def _flight(glider: Any, method: str, start: tuple, t_end: float, dt: float | None,
            sample_every: int | None, t: np.ndarray, states: Any, stop: _Stop, *,
            message: Any = None, evaluations: int | None = None, dense: Any = None) -> Flight:
    """The one place a :class:`Flight` is built (single flight or batch, by ``stop``)."""
    batch = np.ndim(stop.code) == 1
    if message is None:
        stops = zip(np.atleast_1d(stop.code), np.atleast_1d(stop.steps), np.atleast_1d(stop.V),
                    strict=True)
        message = [_stop_message(int(c), method, int(s) * dt, dt, float(v), t_end)
                   for c, s, v in stops]
        message = message if batch else message[0]
    final = np.array([np.ma.getdata(q)[-1] for q in states])
    return Flight(
        t=t, V=states[0], theta=states[1], x=states[2], y=states[3],
        status=np.asarray(STATUSES)[stop.code] if batch else STATUSES[stop.code],
        message=message, glider=glider, V0=_copy(start[0]), theta0=_copy(start[1]),
        t_end=t_end, dt=dt, method=method, x0=_copy(start[2]), y0=_copy(start[3]),
        sample_every=sample_every, steps=stop.steps, dense=dense, final=final, _checked=True,
        rhs_evaluations=stop.steps * EVALUATIONS_PER_STEP[method] if evaluations is None
        else evaluations)


def _copy(value: Any) -> Any:
    return np.array(value) if np.ndim(value) else float(value)


class FrozenSolution(NamedTuple):
    """The evolving variable [m/s or rad] at times ``t`` [s], a status and a message."""
    t: np.ndarray
    values: np.ndarray
    status: str
    message: str


# Why a frozen-angle run ends at V = 0 although equation 2.1 alone has no singularity there.
_FROZEN_STOP = ("With the angle held, equation 2.1 alone goes on through V = 0, but the glider "
                "has stopped and would slide back along its path, which a glider model with "
                "V > 0 does not describe: the run ends at the last valid state.")


@accepts(glider=GLIDER, variable=one_of("V", "theta"), t_end=T_END,
         dt=optional(number("s", above=0.0)), y=number("m"))
def frozen_equation(glider: Any, variable: str, initial: float, frozen: float, t_end: float,
                    dt: float | None = None, y: float = 0.0) -> FrozenSolution:
    """Equation 2.1 (``variable="V"``) or 2.2 (``"theta"``) alone, the other variable held
    at ``frozen`` [rad or m/s], from ``initial`` [m/s or rad] to ``t_end`` [s], at height
    ``y`` [m]: the report's §3.1.  Flown by the same loop (Euler, step ``dt`` [s]) or, for
    ``dt=None``, by DOP853 sampled every second (then t_end <= 1e7 s).
    """
    # Which of initial and frozen is the speed depends on variable: checked here, not declared.
    speed, angle = (frozen, initial) if variable == "theta" else (initial, frozen)
    held = " (the speed held)" if variable == "theta" else ""
    V = checked_real("frozen" if variable == "theta" else "initial", speed, f"m/s{held}", above=0.0)
    theta = checked_real("initial" if variable == "theta" else "frozen", angle,
                         "rad" if variable == "theta" else "rad (the angle held)")
    row, f = (0 if variable == "V" else 1), slope(glider, moving=variable)
    if dt is None:
        if t_end > 1e7:
            raise ValueError(f"t_end must be in (0, 1e+07] s for dt=None; got {t_end:g}")
        return _frozen_solved(f, V, theta, y, row, t_end)
    n, _ = _plan(t_end, dt, sample_bytes=5 * 16)
    steps, rows, stop = _fly(STEPS["euler"], f, (V, theta, 0.0, y), dt, n, 1)
    message = _stop_message(stop.code, "euler", stop.steps * dt, dt, stop.V, t_end)
    if stop.code == 1:  # the angle is held: the full model's reason (dtheta/dt / V) does not apply
        message = (f"speed reaches zero after t = {stop.steps * dt:.6g} s: the next Euler step "
                   f"(dt = {dt:.6g} s) would take it to V = {stop.V:.3g} m/s <= 0. {_FROZEN_STOP}")
    return FrozenSolution(steps * dt, rows[:, row].copy(), STATUSES[stop.code], message)


def _frozen_solved(f: Callable[..., Any], V: float, theta: float, y: float, row: int,
                   t_end: float) -> FrozenSolution:
    """:func:`frozen_equation` by DOP853, sampled every second and at ``t_end``."""
    seconds = np.arange(math.floor(t_end) + 1.0)
    if seconds[-1] < t_end:  # "reached t_end" means a sample at t_end
        seconds = np.append(seconds, t_end)
    try:
        sol = _solve(f, [V, theta, 0.0, y], t_end, seconds, 1e-12, 1e-12, "frozen_equation")
    except _LeftModel as left:
        return FrozenSolution(np.zeros(1), np.array([(V, theta)[row]]), STATUSES[left.code],
                              "the solver asked for a state outside the model; the arrays "
                              "hold the start only")
    if sol.status == 1:
        t_zero = float(sol.t_events[0][0])
        return FrozenSolution(np.append(sol.t, t_zero), np.append(sol.y[0], 0.0), "zero_speed",
                              f"speed reaches zero at t = {t_zero:.6g} s. {_FROZEN_STOP}")
    if sol.status != 0:  # the solver gave up (a step too small for the state's rates)
        t, states = np.asarray(sol.t, dtype=float), np.asarray(sol.y).reshape(4, -1)
        if t.size == 0:
            t, states = np.zeros(1), np.array([[V], [theta], [0.0], [y]])
        return FrozenSolution(t, states[row], "diverged", f"the solver stopped after "
                              f"t = {t[-1]:.6g} s: {sol.message}")
    return FrozenSolution(sol.t, sol.y[row], "ok", f"reached t_end = {t_end:.6g} s")


# 9. Analysis: the phugoid, stability, peaks, periods, swings, errors.
@accepts(glider=GLIDER, y=number("m"))
def phugoid_period(glider: Any, y: float = 0.0) -> float:
    """Period 2 pi / Im(lambda) [s] of the linearised oscillation (the phugoid) at height
    ``y`` [m]; a ValueError when the eigenvalues are real and nothing oscillates.
    """
    omega = eigenvalues(glider, y)[0].imag
    if not (omega > 0 and math.isfinite(2 * math.pi / omega)):
        raise ValueError(f"this glider (CD = {glider.CD:g}, CL = {glider.CL:g} kg/m) does not "
                         "oscillate: its eigenvalues are real, so it has no phugoid period")
    return 2 * math.pi / omega


@accepts(glider=GLIDER, y=number("m"))
def damping_ratio(glider: Any, y: float = 0.0) -> float:
    """Damping ratio -Re(lambda) / abs(lambda) [-] of the linearised oscillation at height
    ``y`` [m]."""
    lam = eigenvalues(glider, y)[0]
    return float(-lam.real / abs(lam))


def _shown(value: float, decimals: int = 1) -> str:
    """A speed or a time for a title: ``decimals`` from 10 up, three significant figures
    below (a tiny glider's 0.0031 m/s is not "0.0")."""
    return f"{value:.{decimals}f}" if abs(value) >= 10 else f"{value:.3g}"


@accepts(glider=GLIDER, y=number("m"))
def describe_glide(glider: Any, y: float = 0.0) -> str:
    """The glider's steady glide and phugoid at height ``y`` [m] in words, as an explorer's
    title shows them: V_eq [m/s and km/h], theta_eq [rad], and the phugoid's period [s] and
    damping ratio [-] (or that it does not oscillate)."""
    V_eq, theta_eq = equilibrium(glider, y)
    text = (f"steady glide {_shown(V_eq)} m/s ({_shown(3.6 * V_eq, 0)} km/h) at "
            f"{theta_eq + 0.0:.3g} rad")
    if eigenvalues(glider, y)[0].imag > 0:
        return (f"{text}; phugoid period {_shown(phugoid_period(glider, y))} s, damping ratio "
                f"{damping_ratio(glider, y):.2g}")
    return f"{text}; no phugoid (real eigenvalues)"


@accepts(method=one_of(*METHODS), z=lambda name, value: _complex_numbers(name, value, 1e60))
def amplification_factor(method: str, z: Any) -> Any:
    """What one step of ``method`` ("euler" or "rk4") multiplies u by on du/dt = lambda u,
    for ``z = dt * lambda`` (complex, number or array) [-]: the step itself, applied to
    that equation (Euler: 1 + z; RK4: 1 + z + z**2/2 + z**3/6 + z**4/24).

    A step is stable on the linearised phugoid when ``abs(amplification_factor(method,
    dt * lambda)) <= 1``: a small disturbance then does not grow from step to step.
    """
    step = STEPS[method]

    def linear(V: Any, theta: Any, x: Any, y: Any) -> tuple:
        return z * V, 0.0, 0.0, 0.0

    return step(linear, (1.0 + 0j, 0.0, 0.0, 0.0), 1.0)[0]


def _decaying(name: str, value: Any) -> complex:
    """A complex eigenvalue [1/s] of a mode that does not grow: Re <= 0, |lam| in
    [1e-100, 1e100]."""
    lam = _complex_numbers(name, value, math.inf, "a complex eigenvalue [1/s]")
    if not (np.ndim(lam) == 0 and lam.real <= 0 and 1e-100 <= abs(lam) <= 1e100):
        raise ValueError(f"{name} must have a real part <= 0 (a decaying or neutral mode) and "
                         f"|{name}| in [1e-100, 1e100] 1/s; got {describe_value(value)}")
    return complex(lam)


@accepts(method=one_of(*METHODS), lam=_decaying)
def stability_limit(method: str, lam: complex) -> float:
    """The largest step [s] for which ``method`` is stable on du/dt = lambda u: every step up
    to it keeps ``abs(amplification_factor(method, dt * lambda)) <= 1``.

    ``lam`` [1/s] must have a real part <= 0 (a decaying mode, or a neutral one: a glider
    without drag).  Euler's limit is ``-2 Re(lambda) / abs(lambda)**2`` -- 0 for a neutral
    mode, which Euler amplifies at every step; RK4's is found on the ray dt * lambda, dt > 0
    (for a neutral mode, 2 sqrt(2) / abs(lambda)).
    """
    if method == "euler":
        return max(0.0, -2.0 * lam.real / abs(lam) ** 2)  # 0.0, not -0.0, for a neutral mode
    from scipy.optimize import brentq

    # Found on the ray z = r u, u = lam / |lam|, in the plane of z = dt lam (so the search's
    # accuracy does not depend on |lam|); RK4's region lies within |z| < 3.
    direction = lam / abs(lam)

    def growth(r: float) -> float:
        return abs(amplification_factor(method, r * direction)) - 1.0

    radii = np.linspace(0.0, 3.0, 3001)[1:]
    beyond = int(np.argmax(np.abs(amplification_factor(method, radii * direction)) > 1.0))
    edge = brentq(growth, radii[beyond - 1], radii[beyond], xtol=1e-15, rtol=1e-15)
    return float(edge / abs(lam))


class DampedOscillation(NamedTuple):
    """``c + exp(s (t - t0)) (a cos(omega t) + b sin(omega t))`` fitted to samples: the
    ``centre`` c [unit of the samples], the decay ``rate`` s [1/s], the angular frequency
    ``omega`` [rad/s] and the ``rms`` of the residuals [unit of the samples]."""

    centre: float
    rate: float
    omega: float
    rms: float


def _oscillating(name: str, value: Any) -> complex:
    """A complex number [1/s] with a finite, positive imaginary part."""
    guess = _complex_numbers(name, value, 1e100, "a complex number [1/s]")
    if not (np.ndim(guess) == 0 and guess.imag > 0):
        raise ValueError(f"{name} must have a finite, positive imaginary part [1/s]; got "
                         f"{describe_value(value)}")
    return complex(guess)


@accepts(t=numbers_or_array("s"), values=numbers_or_array(""), guess=_oscillating)
def fit_damped_oscillation(t: Any, values: Any, guess: complex) -> DampedOscillation:
    """The damped oscillation that fits ``values`` at times ``t`` [s] best (least squares).

    The centre of a decaying swing is its fitted ``c``, not the mean of a window: the mean
    is pulled towards the larger, earlier half-swings.  ``guess`` [1/s] starts the search
    for ``s + i omega`` (the Jacobian's eigenvalue, :func:`eigenvalues`); for each trial the
    centre and the two amplitudes follow by linear least squares.  A search that does not
    converge, or ends on a curve that does not follow the samples, is a ValueError.
    """
    t, values = np.asarray(t, dtype=float), np.asarray(values, dtype=float)
    if t.ndim != 1 or t.shape != values.shape or t.size < 6 or not np.all(np.diff(t) > 0):
        raise ValueError(f"t and values must be 1-D of equal length >= 6, t increasing; got "
                         f"shapes {t.shape} and {values.shape}")
    spread = float(np.std(values))
    if not spread > 0:
        raise ValueError("values must swing: all the samples are equal, so nothing oscillates")
    from scipy.optimize import least_squares

    def basis(rate_omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rate, omega = rate_omega
        decay = np.exp(rate * (t - t[0]))
        columns = np.column_stack([np.ones_like(t), decay * np.cos(omega * t),
                                   decay * np.sin(omega * t)])
        return columns, np.linalg.lstsq(columns, values, rcond=None)[0]

    def residual(rate_omega: np.ndarray) -> np.ndarray:
        columns, coefficients = basis(rate_omega)
        return (columns @ coefficients - values) / spread  # the search sees no units or scale

    scale = [max(abs(guess.real), 1e-3 * guess.imag), guess.imag]
    solution = least_squares(residual, [guess.real, guess.imag], x_scale=scale, xtol=1e-14,
                             ftol=1e-14, gtol=1e-14)
    _, (centre, _, _) = basis(solution.x)
    rms = float(np.sqrt(np.mean(residual(solution.x) ** 2))) * spread
    # A fit that explains under three quarters of the swing's variance has not found it.
    if solution.status <= 0 or not rms <= 0.5 * spread:
        raise ValueError(f"guess = {guess:.3g} 1/s did not lead to a damped oscillation through "
                         f"these samples (rms of the residuals {rms:.3g}, of the samples "
                         f"{spread:.3g}; {solution.message}): start the search "
                         "nearer (the Jacobian's eigenvalue) or fit a window that swings")
    return DampedOscillation(float(centre), float(solution.x[0]), float(solution.x[1]), rms)


def _single(name: str, flight: Any) -> Flight:
    return checked_kind(name, flight, Flight,
                        f"a single gh.Flight (for a batch use {name}.member(i))",
                        test=lambda f: not f.is_batch)


class Peaks(NamedTuple):
    """Local maxima of the speed: times [s] and speeds [m/s]."""
    t: np.ndarray
    V: np.ndarray


TRUE_OR_FALSE = instance(bool, "True or False")


@accepts(flight=_single, refine=TRUE_OR_FALSE)
def velocity_peaks(flight: Flight, refine: bool = True) -> Peaks:
    """Local maxima of V(t) of a single flight: :class:`Peaks` (t [s], V [m/s]).

    A peak is a sample larger than its neighbours (``scipy.signal.find_peaks``; a flat top
    counts once, at its middle).  ``refine`` moves it to the vertex of the parabola through it and
    its neighbours (spaced evenly or not), or, for the reference, to the root of dV/dt on
    its dense output.
    """
    from scipy.signal import find_peaks  # here: importing scipy.signal costs ~0.2 s

    V, t = np.asarray(flight.V), np.asarray(flight.t)
    i = find_peaks(V)[0]
    if not refine or i.size == 0:
        return Peaks(t[i], V[i])
    if flight.dense is not None:
        from scipy.optimize import brentq  # here: importing scipy.optimize costs ~0.2 s

        dense, rates = flight.dense, slope(flight.glider)

        def dV(time: float) -> float:
            return rates(*(float(u) for u in dense(time)))[0]

        t_peak = np.array([brentq(dV, t[k - 1], t[k + 1], xtol=1e-12)
                           if dV(t[k - 1]) > 0 > dV(t[k + 1]) else t[k] for k in i])
        return Peaks(t_peak, np.array([dense(tp)[0] for tp in t_peak]))
    # The parabola through (t[k-1], V[k-1]), (t[k], V[k]), (t[k+1], V[k+1]), about t[k]:
    # V = V[k] + b (t - t[k]) + c (t - t[k])**2, from the two divided differences.
    before, after = t[i - 1] - t[i], t[i + 1] - t[i]
    slope_before, slope_after = (V[i - 1] - V[i]) / before, (V[i + 1] - V[i]) / after
    c = (slope_after - slope_before) / (after - before)
    b = slope_before - c * before
    offset = np.where(c < 0, -b / (2 * np.where(c < 0, c, -1.0)), 0.0)
    return Peaks(t[i] + offset, V[i] + b * offset + c * offset**2)


@accepts(flight=_single, refine=TRUE_OR_FALSE)
def oscillation_period(flight: Flight, refine: bool = True) -> float:
    """Mean time between successive speed peaks of a single flight [s] (at least two peaks)."""
    peaks = velocity_peaks(flight, refine=refine)
    if peaks.t.size < 2:
        raise ValueError(
            f"flight must have at least two speed peaks to time a period; it has "
            f"{peaks.t.size} (fly longer, or start away from the equilibrium)")
    return float((peaks.t[-1] - peaks.t[0]) / (peaks.t.size - 1))


def turning_points(values: Any) -> tuple[np.ndarray, np.ndarray]:
    """The indices of the successive maxima, and of the minima, of a sampled curve ``values``
    (1-D): the samples where its slope changes sign, from rising to falling (a maximum) or from
    falling to rising (a minimum).  The curve's ends are neither."""
    values = _reals("values", values)
    slope = np.sign(np.diff(np.atleast_1d(values)))
    turns = np.flatnonzero(slope[1:] != slope[:-1]) + 1
    return turns[slope[turns - 1] > 0], turns[slope[turns - 1] < 0]


@accepts(flight=_single, t=optional(numbers_or_array("s")))
def height_about_descent(flight: Flight, t: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """The vertical swing of a single flight with the glide taken out: times [s] and the
    height [m] relative to the steady descent from the start, ``y - V_eq sin(theta_eq) t``
    (:func:`equilibrium` of the flight's glider).

    Read on the flight's own samples, or at the times ``t`` [s] on a converged flight's dense
    output (:func:`reference`), so that two flights can be read on one grid.
    """
    V_eq, theta_eq = equilibrium(flight.glider)
    if t is None:
        times, y = np.asarray(flight.t), np.asarray(flight.y)
    elif flight.dense is None:
        raise ValueError("t needs a flight with dense output (gh.reference); a fixed-step "
                         "flight is read on its own samples (t=None)")
    else:
        times = np.atleast_1d(np.asarray(t, dtype=float))
        y = flight.dense(times)[3]
    return times, y - V_eq * np.sin(theta_eq) * times


@accepts(flight=_single, t=optional(numbers_or_array("s")))
def first_swing(flight: Flight, t: Any = None) -> float | None:
    """Half the first peak-to-trough swing [m] of the height about the steady descent
    (:func:`height_about_descent`): from its first maximum to the first minimum after it.

    One reading of the "amplitude of the vertical oscillation" (the report does not say how it
    measures it).  ``t`` [s] reads a converged flight on those times.  None when the height
    has no maximum followed by a minimum (a flight started on the steady glide).
    """
    _, relative = height_about_descent(flight, t)
    maxima, minima = turning_points(relative)
    troughs = minima[minima > maxima[0]] if maxima.size else minima[:0]
    if not troughs.size:
        return None
    return float(0.5 * (relative[maxima[0]] - relative[troughs[0]]))


class SwingCentre(NamedTuple):
    """The centre of a swing: the ``fit`` (:class:`DampedOscillation`; None when there is none,
    and ``why`` says why) and the window's plain ``mean`` [unit of the samples]."""

    fit: DampedOscillation | None
    mean: float
    why: str = ""


@accepts(t=numbers_or_array("s"), values=numbers_or_array(""), glider=GLIDER,
         periods=number("periods", above=0.0, at_most=1e6))
def centre_of_swing(t: Any, values: Any, glider: Any, periods: float = 3.0) -> SwingCentre:
    """The value a decaying swing centres on, over its last ``periods`` phugoid periods.

    A damped oscillation (:func:`fit_damped_oscillation`, started from the glider's phugoid
    eigenvalue) is fitted to the samples ``values`` at times ``t`` [s] with
    ``t >= t[-1] - periods * phugoid_period(glider)``; the window's plain mean is returned
    beside it, pulled towards the larger earlier half-swings.  No fit (None, with the reason)
    when the samples span less than the window, or when the window no longer swings (its
    spread is round-off, below 1e-9 of its value).
    """
    t, values = np.atleast_1d(t), np.atleast_1d(values)
    span = periods * phugoid_period(glider)  # s
    window = t >= t[-1] - span
    mean = float(values[window].mean())
    if t[-1] - t[0] < span:
        return SwingCentre(None, mean, f"the samples span {t[-1] - t[0]:.3g} s, less than "
                           f"{periods:g} phugoid periods ({span:.3g} s)")
    if np.ptp(values[window]) <= 1e-9 * max(1.0, abs(mean)):
        return SwingCentre(None, mean, "no swing is left in the window: its spread is below "
                           "1e-9 of its value")
    return SwingCentre(fit_damped_oscillation(t[window], values[window],
                                              eigenvalues(glider)[0]), mean)


@accepts(coarse=number(), medium=number(), fine=number(), ratio=number("", above=1.0))
def observed_order(coarse: float, medium: float, fine: float, ratio: float = 2.0) -> float:
    """Observed order of convergence of one quantity computed with steps h, h/ratio, h/ratio**2.

    ``log(|coarse - medium| / |medium - fine|) / log(ratio)``; a ValueError when
    two values are equal, i.e. the differences have reached round-off.
    """
    first, second = abs(coarse - medium), abs(medium - fine)
    if not (first > 0 and second > 0):
        raise ValueError(f"coarse, medium and fine must differ ({coarse!r}, {medium!r}, "
                         f"{fine!r}): the differences are at round-off, so no order is defined")
    if math.isinf(first) or math.isinf(second):  # beyond a double: halve both sides first
        first, second = abs(coarse / 2 - medium / 2), abs(medium / 2 - fine / 2)
    return (math.log(first) - math.log(second)) / math.log(ratio)


@accepts(theta=numbers_or_array("rad", limit=ANGLE_LIMIT))
def wrap_angle(theta: Any) -> Any:
    """Angles ``theta`` [rad], |theta| <= 1e9 (beyond, a double holds an angle to worse than
    1e-7 rad once wrapped), wrapped into (-pi, pi], for plots."""
    return _wrapped(theta)


def _wrapped(theta: Any) -> Any:
    """:func:`wrap_angle` without the checks (masked arrays keep their mask)."""
    return np.pi - np.mod(np.pi - theta, 2 * np.pi)


@accepts(error=instance(Callable, "a function of the step"), target=number("", at_least=0.0),
         dt=number("s", above=0.0), smallest=number("s", above=0.0))
def halve_until(error: Callable[[float], float], target: float, dt: float,
                smallest: float = 2.0**-14) -> tuple[float, float]:
    """The largest step of dt, dt/2, ... [s] whose ``error(step)`` is at most ``target``.

    ``error`` returns a number >= 0 (``math.inf`` for "fails"); returns ``(step, its error)``,
    or a ValueError when no step down to ``smallest`` [s] meets the target.
    """
    if smallest > dt:
        raise ValueError(f"smallest must be in (0, dt] = (0, {dt:g}] s; got {smallest:g}")
    while dt >= smallest:
        value = error(dt)
        if not (isinstance(value, numbers.Real) and value >= 0):
            raise ValueError(f"error({dt:g}) must return a number >= 0, or an infinite one for "
                             f"'fails'; got {describe_value(value)}")
        if value <= target:
            return dt, float(value)
        dt /= 2
    raise ValueError(f"target {target:g} is met by no step down to smallest = {smallest:g} s")


@accepts(flight=_single, ref=_single)
def max_errors(flight: Flight, ref: Flight) -> dict[str, float]:
    """Largest deviation of a single fixed-step flight from ``ref`` over its samples.

    ``ref`` is the :func:`reference` of the same glider and start, over at least
    the same span.  Returns ``{"V": m/s, "theta": rad, "x": m, "y": m}``.
    """
    if ref.dense is None:
        raise ValueError("ref must come from gh.reference (it needs dense output)")
    starts = [(flight.V0, ref.V0), (flight.theta0, ref.theta0), (flight.x0, ref.x0),
              (flight.y0, ref.y0)]
    if ref.glider != flight.glider or any(a != b for a, b in starts):
        raise ValueError("ref must be the reference of the same glider and start as flight")
    if flight.t[-1] > ref.t[-1] * (1 + 1e-12):
        raise ValueError(f"ref must cover the flight: it ends at t = {ref.t[-1]:g} s, the flight "
                         f"at {flight.t[-1]:g} s")
    exact = ref.dense(np.asarray(flight.t))
    return {name: float(np.max(np.abs(np.asarray(getattr(flight, name)) - exact[k])))
            for k, name in enumerate(("V", "theta", "x", "y"))}


@accepts(flight=_single, centre=number("m/s", above=0.0),
         window=numbers_or_array("s", pair=True))
def growth_rate(flight: Flight, centre: float, window: tuple[float, float] = (200.0, 1500.0)
                ) -> float:
    """Growth rate [1/s] of a single flight's speed swing: the slope of the least-squares
    line through ln(V_peak - ``centre``) against the times of the speed peaks inside
    ``window`` [s] (< 0: the swing decays; for the linearised phugoid, Re(lambda)).

    ``centre`` [m/s] is the speed the swing is about, the steady glide's V_eq.  A peak no
    more than round-off (1e-8 of ``centre``) above it is noise, not the swing: a ValueError
    says so when fewer than two peaks in the window rise above it.
    """
    peaks = velocity_peaks(flight)
    inside = (peaks.t > window[0]) & (peaks.t < window[1]) & (peaks.V - centre > 1e-8 * centre)
    if inside.sum() < 2:
        raise ValueError(f"flight: {inside.sum()} speed peak(s) in {window[0]:g}-{window[1]:g} s "
                         f"rise above centre = {centre:g} m/s by more than round-off, fewer than "
                         "the two a rate needs: the swing has died out (or is elsewhere)")
    return float(np.polyfit(peaks.t[inside], np.log(peaks.V[inside] - centre), 1)[0])


@accepts(flight=_single, count=number("intervals", at_least=1, whole=True))
def first_intervals(flight: Flight, count: int = 2) -> float:
    """Mean of the first ``count`` intervals between a single flight's speed peaks [s]: the
    period as the report's §4.5 reads it off the first peaks (of the intervals there are,
    when the flight has fewer than ``count + 1`` peaks; a ValueError with fewer than two).

    Early on a large swing is slower than the linearised phugoid: this is the period of
    the swing the flight starts with (:func:`oscillation_period` averages over all peaks).
    """
    peaks = velocity_peaks(flight).t
    if peaks.size < 2:
        raise ValueError(f"flight must have at least two speed peaks to time an interval; it "
                         f"has {peaks.size} (fly longer, or start away from the equilibrium)")
    return float(np.mean(np.diff(peaks[:int(count) + 1])))


class StepDifference(NamedTuple):
    """The report's step study of one equation alone: the ``coarse`` and ``fine`` runs
    (:class:`FrozenSolution`, steps dt and dt/2), the whole ``seconds`` [s] both reach, and
    the ``difference`` fine minus coarse there [m/s or rad]."""

    coarse: FrozenSolution
    fine: FrozenSolution
    seconds: np.ndarray
    difference: np.ndarray


@accepts(glider=GLIDER, variable=one_of("V", "theta"), t_end=T_END, dt=number("s", above=0.0))
def step_difference(glider: Any, variable: str, initial: float, frozen: float, t_end: float,
                    dt: float) -> StepDifference:
    """The report's error measure for a step ``dt`` [s] (its Appendices A, B): equation 2.1
    (``variable="V"``) or 2.2 (``"theta"``) alone, the other variable held at ``frozen``,
    flown from ``initial`` to ``t_end`` [s] by Euler at dt and at dt/2 (as
    :func:`frozen_equation`), and the fine run minus the coarse one at every whole second
    both reach.
    """
    coarse = frozen_equation(glider, variable, initial, frozen, t_end, dt)
    fine = frozen_equation(glider, variable, initial, frozen, t_end, dt / 2)
    seconds = np.arange(0, int(min(coarse.t[-1], fine.t[-1])) + 1)
    difference = (fine.values[(seconds / (dt / 2)).round().astype(int)]
                  - coarse.values[(seconds / dt).round().astype(int)])
    return StepDifference(coarse, fine, seconds, difference)


# 10. Refinement (the report's Chapter 6): dimensionless coefficients, a drag polar, a
#    trimmed sailplane and touchdown.
#: Sea-level air density of the International Standard Atmosphere [kg/m**3].
RHO_SEA_LEVEL = 1.225

#: What the refinement accepts for air density, wing area and a lift coefficient.
RHO = number("kg/m**3", at_least=1e-6, at_most=1e3)

WING_AREA = number("m**2", at_least=1e-6, at_most=1e6)

TRIM = number("(dimensionless)", above=0.0, at_most=100.0)


@accepts(coefficient=numbers_or_array("(dimensionless)", limit=1e3), rho=RHO,
         wing_area=WING_AREA)
def lumped(coefficient: Any, rho: float = RHO_SEA_LEVEL, wing_area: float = 10.0) -> Any:
    """A dimensionless lift or drag coefficient c [-, |c| <= 1e3] as the report's lumped one,
    ``1/2 rho S c`` [kg/m], for air density ``rho`` [kg/m**3, in [1e-6, 1e3]] and wing area S
    [m**2, in [1e-6, 1e6]].
    """
    return 0.5 * rho * wing_area * np.asarray(coefficient, dtype=float)[()]


@accepts(m=lambda name, m: Glider(m=m).m, g=lambda name, g: Glider(g=g).g,
         CL_max=number("(dimensionless)", at_least=1e-6, at_most=100.0), rho=RHO,
         wing_area=WING_AREA)
def stall_speed(m: float, CL_max: float, g: float = 9.81, rho: float = RHO_SEA_LEVEL,
                wing_area: float = 10.0) -> float:
    """The minimum flying speed [m/s]: where the lift at the highest lift coefficient
    ``CL_max`` [-] just carries the weight, ``sqrt(2 m g / (rho S CL_max))`` (level flight).

    Mass ``m`` [kg], gravity ``g`` [m/s**2] as :class:`Glider`; ``CL_max`` in [1e-6, 100];
    air density ``rho`` [kg/m**3] and wing area S [m**2] as :func:`lumped`.  Slower, no trim
    holds the glider up: a real one is stalled or falling.
    """
    return math.sqrt(2 * m * g / (rho * wing_area * CL_max))


@dataclasses.dataclass(frozen=True)
class DragPolar:
    """Parabolic drag polar ``c_D = c_D0 + c_L**2 / (pi e AR)`` (dimensionless).

    Parameters: ``CD0`` [-] in [1e-9, 10], the zero-lift drag; ``e`` [-] in [1e-3, 1], the
    Oswald factor; ``AR`` [-] in [1e-3, 1e3], the aspect ratio (Table 2.1: 22.5).
    """

    CD0: float
    e: float
    AR: float
    _accepts: ClassVar[dict] = dict(CD0=number("", at_least=1e-9, at_most=10.0),
                                    e=number("", at_least=1e-3, at_most=1.0),
                                    AR=number("", at_least=1e-3, at_most=1e3))

    def __post_init__(self) -> None:
        _check_fields(self)

    @classmethod
    @accepts(best_glide=number("", at_least=1.0, at_most=1e3))
    def with_best_glide(cls, best_glide: float, e: float, AR: float) -> DragPolar:
        """The polar with maximum L/D ``best_glide`` [-]: ``c_D0 = pi e AR / (4 best_glide**2)``."""
        shape = cls(1.0, e, AR)  # e and AR checked
        CD0 = math.pi * shape.e * shape.AR / (4 * best_glide**2)
        if not 1e-9 <= CD0 <= 10.0:
            raise ValueError(f"best_glide = {best_glide:g} with e = {shape.e:g}, AR = {shape.AR:g} "
                             f"needs c_D0 = {CD0:.3g}, outside [1e-9, 10]: best_glide must be in "
                             f"[{max(1.0, math.sqrt(math.pi * shape.e * shape.AR / 40)):.4g}, "
                             f"{min(1e3, math.sqrt(math.pi * shape.e * shape.AR / 4e-9)):.4g}]")
        return cls(CD0, shape.e, shape.AR)

    @property
    def induced_factor(self) -> float:
        """``k = 1 / (pi e AR)`` [-]."""
        return 1.0 / (math.pi * self.e * self.AR)

    @accepts(CL=numbers_or_array("(dimensionless)", limit=100.0))
    def CD(self, CL: Any) -> Any:
        """Drag coefficient [-] at lift coefficient ``CL`` [-, |CL| <= 100] (number or array)."""
        return (self.CD0 + self.induced_factor * np.asarray(CL)**2)[()]

    @accepts(CL=numbers_or_array("(dimensionless)", limit=100.0))
    def lift_to_drag(self, CL: Any) -> Any:
        """Lift-to-drag ratio ``CL / CD`` [-] at lift coefficient ``CL`` [-, |CL| <= 100]."""
        return (np.asarray(CL) / self.CD(CL))[()]

    @property
    def CL_best_glide(self) -> float:
        """Lift coefficient of the best glide, ``sqrt(c_D0 / k)`` [-]."""
        return math.sqrt(self.CD0 / self.induced_factor)

    @property
    def CL_min_sink(self) -> float:
        """Lift coefficient of the minimum sink rate, ``sqrt(3 c_D0 / k)`` [-]."""
        return math.sqrt(3 * self.CD0 / self.induced_factor)

    @property
    def best_glide(self) -> float:
        """Maximum lift-to-drag ratio [-]."""
        return float(self.lift_to_drag(self.CL_best_glide))


class SpeedPolar(NamedTuple):
    """Steady glides: airspeed [m/s], sink rate [m/s, positive down], and L/D [-]."""
    V: np.ndarray
    sink: np.ndarray
    lift_to_drag: np.ndarray


@dataclasses.dataclass(frozen=True)
class Sailplane:
    """A glider described physically: a drag polar, mass [kg], gravity [m/s**2], air density
    ``rho`` [kg/m**3] and wing area [m**2].  At a trim -- a fixed c_L, so constant during a
    flight -- it is the report's model with C = 1/2 rho S c (:meth:`glider`).
    """

    polar: DragPolar
    m: float = 390.0
    g: float = 9.81
    rho: float = RHO_SEA_LEVEL
    wing_area: float = 10.0
    _accepts: ClassVar[dict] = dict(polar=instance(DragPolar, "a gh.DragPolar"),
                                    m=lambda name, m: Glider(m=m).m,  # the glider's ranges
                                    g=lambda name, g: Glider(g=g).g, rho=RHO,
                                    wing_area=WING_AREA)

    def __post_init__(self) -> None:
        _check_fields(self)

    @accepts(CL=TRIM)
    def glider(self, CL: float) -> Any:
        """The report's glider at trim ``CL`` [-]: lumped CL and CD(CL) [kg/m]."""
        return Glider(m=self.m, g=self.g,
                      CD=float(lumped(self.polar.CD(CL), self.rho, self.wing_area)),
                      CL=float(lumped(CL, self.rho, self.wing_area)))

    @accepts(CL=numbers_or_array("(dimensionless)", positive=True))
    def speed_polar(self, CL: Any) -> SpeedPolar:
        """Steady glides trim by trim (``CL`` [-], numbers): each is the model's
        :func:`equilibrium`, with sink rate ``-V_eq sin(theta_eq)``.
        """
        trims = np.atleast_1d(CL)
        gliders = [self.glider(float(c)) for c in trims]
        glides = [equilibrium(glider) for glider in gliders]  # (V_eq, theta_eq) of each trim
        return SpeedPolar(np.array([V for V, _ in glides]),
                          np.array([-V * math.sin(theta) for V, theta in glides]),
                          np.array([glider.lift_to_drag for glider in gliders]))

    @accepts(V=number("m/s", above=0.0))
    def trim_for_speed(self, V: float) -> float:
        """The trim c_L [-] whose steady glide flies at airspeed ``V`` [m/s] (root finding)."""
        low, high = 1e-4, 10.0
        fastest, slowest = self.speed_polar([low]).V[0], self.speed_polar([high]).V[0]
        if not slowest < V < fastest:
            raise ValueError(f"V must be a steady-glide speed for c_L in [{low:g}, {high:g}], "
                             f"i.e. in ({slowest:.4g}, {fastest:.4g}) m/s; got {V:g}")
        from scipy.optimize import brentq

        return float(brentq(lambda c: self.speed_polar([c]).V[0] - V, low, high, xtol=1e-14))


class Touchdown(NamedTuple):
    """Where a flight meets the ground: time [s], range x [m], speed [m/s]."""
    t: float
    x: float
    V: float


@accepts(flight=_single, ground=number("m"))
def touchdown(flight: Flight, ground: float = 0.0) -> Touchdown:
    """The first crossing of the height ``ground`` [m] from above, interpolated (never the
    last sample): for a reference flown with ``ground``, its terminal event (its last
    sample); else the root of y(t) on the reference's dense output, or linear between the
    two samples around it (exact for a straight glide).
    """
    y = np.asarray(flight.y) - ground
    below = np.flatnonzero(y <= 0)
    if y[0] <= 0:
        raise ValueError(f"flight must start above the ground; it starts at y = "
                         f"{flight.y[0]:g} m, ground = {ground:g} m")
    if below.size == 0:
        raise ValueError(f"flight must reach the ground at {ground:g} m; it ends at y = "
                         f"{flight.y[-1]:.4g} m: fly longer (t_end)")
    k = int(below[0])
    t0, t1 = float(flight.t[k - 1]), float(flight.t[k])
    if flight.dense is not None:
        from scipy.optimize import brentq

        dense = flight.dense
        t_hit = t1 if y[k] == 0 else brentq(lambda t: dense(t)[3] - ground, t0, t1, xtol=1e-12)
        V_hit, _, x_hit, _ = dense(t_hit)
        return Touchdown(float(t_hit), float(x_hit), float(V_hit))
    fraction = y[k - 1] / (y[k - 1] - y[k])

    def between(a: np.ndarray) -> float:
        return float(a[k - 1] + fraction * (a[k] - a[k - 1]))

    return Touchdown(t0 + fraction * (t1 - t0), between(np.asarray(flight.x)),
                     between(np.asarray(flight.V)))


# 11. Plots: plot helpers take ax=None and return the Axes.
#: Axis label (quantity and unit) of every state variable and of time.
LABELS = {"t": "time t (s)", "V": "speed V (m/s)", "theta": "flight-path angle θ (rad)",
          "x": "horizontal distance x (m)", "y": "height y (m)"}


FLIGHT = instance(Flight, "a gh.Flight")

AXES = optional(instance(plt.Axes, "a matplotlib Axes"))


def _plot(ax: plt.Axes | None, *data: Any, **style: Any) -> plt.Axes:
    """``ax.plot`` on ``ax`` (a new figure when None), matplotlib's complaints about a style
    keyword as a ValueError."""
    ax = plt.subplots()[1] if ax is None else ax
    try:
        ax.plot(*data, **style)
    except (AttributeError, TypeError, ValueError) as error:
        raise ValueError(f"style {sorted(style)} is not accepted by Axes.plot: {error}") from None
    return ax


@accepts(flight=FLIGHT, quantity=one_of("V", "theta", "x", "y"), ax=AXES)
def plot_time_series(flight: Flight, quantity: str = "V", ax: plt.Axes | None = None,
                     **style: Any) -> plt.Axes:
    """Plot ``quantity`` ("V", "theta", "x" or "y") of a flight or batch against time
    on ``ax`` (a new figure when None); ``style`` goes to ``Axes.plot``.  Returns the Axes.
    """
    ax = _plot(ax, flight.t, getattr(flight, quantity), **style)
    ax.set(xlabel=LABELS["t"], ylabel=LABELS[quantity])
    return ax


@accepts(flight=FLIGHT, ax=AXES)
def plot_trajectory(flight: Flight, ax: plt.Axes | None = None, **style: Any) -> plt.Axes:
    """Plot height y [m] against distance x [m] of a flight or batch; as
    :func:`plot_time_series`."""
    ax = _plot(ax, flight.x, flight.y, **style)
    ax.set(xlabel=LABELS["x"], ylabel=LABELS["y"])
    return ax


@accepts(ax=instance(plt.Axes, "a matplotlib Axes"))
def mark_vertical_exaggeration(ax: plt.Axes) -> float:
    """Write on a trajectory plot how much its vertical scale is stretched against the
    horizontal one (metres per inch across over metres per inch up), and return it [-].
    Call it once the limits are final.
    """
    width, height = ax.figure.get_size_inches() * ax.get_position().size
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    factor = (abs(x1 - x0) / width) / (abs(y1 - y0) / height)
    ax.text(0.01, 0.02, f"vertical scale exaggerated {factor:.2g}:1", transform=ax.transAxes,
            fontsize="small", color="0.3")
    return factor


@accepts(flight=FLIGHT, ax=AXES, wrap=TRUE_OR_FALSE)
def plot_phase(flight: Flight, ax: plt.Axes | None = None, wrap: bool = True,
               **style: Any) -> plt.Axes:
    """Plot theta [rad] against V [m/s]; ``wrap`` folds theta into (-pi, pi], breaking the
    line where it jumps.  As :func:`plot_time_series`.
    """
    theta, V = np.ma.asarray(flight.theta), np.ma.asarray(flight.V)
    if wrap:
        wrapped = np.ma.MaskedArray(_wrapped(np.ma.getdata(theta)), mask=np.ma.getmask(theta))
        jump = np.zeros(wrapped.shape, dtype=bool)
        jump[1:] = np.abs(np.diff(np.ma.getdata(wrapped), axis=0)) > np.pi
        theta, V = np.ma.masked_where(jump, wrapped), np.ma.masked_where(jump, V)
    ax = _plot(ax, V, theta, **style)
    ax.set(xlabel=LABELS["V"], ylabel=LABELS["theta"])
    return ax


@accepts(glider=GLIDER, V_range=numbers_or_array("m/s", positive=True, pair=True, limit=1e12),
         theta_range=numbers_or_array("rad", pair=True, limit=1e9), ax=AXES,
         resolution=number("points", at_least=2, at_most=2000, whole=True), y=number("m"))
def plot_direction_field(glider: Any, V_range: tuple[float, float] = (10.0, 40.0),
                         theta_range: tuple[float, float] = (-math.pi / 4, math.pi / 4),
                         ax: plt.Axes | None = None, resolution: int = 200,
                         y: float = 0.0) -> plt.Axes:
    """Signs of dV/dt and dtheta/dt over ``V_range`` [m/s, within (0, 1e12]] x ``theta_range``
    [rad] at height ``y`` [m]: shading for the four sign pairs, dV/dt = 0 solid,
    dtheta/dt = 0 dashed, arrows for the direction (not to scale), a star at the steady
    glide (none for a glider without one).  Returns the Axes.
    """
    ax, resolution = plt.subplots()[1] if ax is None else ax, int(resolution)
    VV, TT = np.meshgrid(np.linspace(*V_range, resolution), np.linspace(*theta_range, resolution))
    try:
        dV, dtheta, _, _ = rhs(glider, VV, TT, y)
    except ValueError as error:  # named by the caller's argument, not the grid's
        raise ValueError(f"V_range = {V_range} m/s: {error}") from None
    colours = ["#f4cccc", "#fce5cd", "#cfe2f3", "#d9ead3"]
    ax.contourf(VV, TT, 2 * (dV > 0) + (dtheta > 0), levels=[-0.5, 0.5, 1.5, 2.5, 3.5],
                colors=colours)
    ax.contour(VV, TT, dV, levels=[0.0], colors="k", linewidths=1.5)
    ax.contour(VV, TT, dtheta, levels=[0.0], colors="k", linewidths=1.5, linestyles="--")
    step, span = max(resolution // 15, 1), (np.ptp(V_range), np.ptp(theta_range))
    scale = np.hypot(dV / span[0], dtheta / span[1])
    scale[scale == 0] = 1.0
    every = (slice(None, None, step),) * 2
    ax.quiver(VV[every], TT[every], (dV / span[0] / scale)[every],
              (dtheta / span[1] / scale)[every], angles="xy", color="0.3", width=0.003)
    try:  # the star only marks the steady glide: a glider without one still has a field
        V_eq, theta_eq = equilibrium(glider, y)
    except ValueError:
        V_eq = theta_eq = math.nan
    if V_range[0] <= V_eq <= V_range[1] and theta_range[0] <= theta_eq <= theta_range[1]:
        ax.plot([V_eq], [theta_eq], "k*", markersize=12)
    labels = ["V falls, θ falls", "V falls, θ rises", "V rises, θ falls", "V rises, θ rises"]
    ax.legend([plt.Rectangle((0, 0), 1, 1, color=c) for c in colours], labels, loc="upper right",
              fontsize="small", framealpha=0.8, frameon=True)
    ax.set(xlabel=LABELS["V"], ylabel=LABELS["theta"], xlim=V_range, ylim=theta_range)
    return ax


@accepts(method=one_of(*METHODS), ax=AXES,
         re_range=numbers_or_array("(dimensionless)", pair=True, limit=1e60),
         im_range=numbers_or_array("(dimensionless)", pair=True, limit=1e60))
def plot_stability_region(method: str, ax: plt.Axes | None = None,
                          re_range: tuple[float, float] = (-3.2, 1.0),
                          im_range: tuple[float, float] = (-3.2, 3.2), **style: Any) -> plt.Axes:
    """Shade the stability region of ``method`` ("euler" or "rk4") in the complex plane of
    ``z = dt * lambda`` [-], where ``abs(amplification_factor) <= 1``, over ``re_range`` x
    ``im_range``, its boundary drawn; ``style`` goes to the shading (``contourf``).
    Returns the Axes.
    """
    ax = plt.subplots()[1] if ax is None else ax
    re, im = np.meshgrid(np.linspace(*re_range, 400), np.linspace(*im_range, 400))
    size = np.abs(amplification_factor(method, re + 1j * im))
    ax.contourf(re, im, size, levels=[0.0, 1.0], **{"colors": ["#cfe2f3"], **style})
    ax.contour(re, im, size, levels=[1.0], colors="k", linewidths=1.0)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.axvline(0.0, color="0.5", lw=0.6)
    ax.set(xlabel="Re(dt λ) (-)", ylabel="Im(dt λ) (-)", xlim=re_range, ylim=im_range)
    return ax


# 12. The input checks: every bad value a ValueError naming the parameter and its range.
NUMBER_TEXT = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"  # a number as a caller might type it


def describe_value(value: Any) -> str:
    """How a refused value is shown in a message: its repr, cut at 60 characters, and its
    type ("'3' (a str)")."""
    text = repr(value)
    return f"{text[:60]}{'...' if len(text) > 60 else ''} (a {type(value).__name__})"


def checked_real(name: str, value: Any, unit: str = "", *, above: float | None = None,
                 at_least: float | None = None, at_most: float | None = None,
                 whole: bool = False) -> float:
    """``value`` as a finite float, within an open (``above``) or closed lower bound and a
    closed upper one (and a whole number if ``whole``); else a ValueError naming ``name``."""
    if isinstance(value, str):
        raise ValueError(_not_a_real(name, value, unit, above, at_least, at_most, string=True))
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise ValueError(_not_a_real(name, value, unit, above, at_least, at_most))
    try:
        number = float(value)
    except OverflowError:  # an int or Fraction beyond a float's range
        rule = _rule(unit, above, at_least, at_most)
        raise ValueError(f"{name} must be a number{f' ({rule})' if rule else ''} within a "
                         f"float's range (|x| < 1.8e308); got {describe_value(value)}") from None
    if not math.isfinite(number):
        rule = _rule(unit, above, at_least, at_most)
        raise ValueError(f"{name} must be a finite number{f' ({rule})' if rule else ''}; "
                         f"got {number!r}")
    if ((above is not None and not number > above) or (at_least is not None and number < at_least)
            or (at_most is not None and number > at_most)):
        raise ValueError(f"{name} must be {_rule(unit, above, at_least, at_most)}; got {number:g}")
    if whole and number != round(number):
        rule = _rule(unit, above, at_least, at_most)
        raise ValueError(f"{name} must be a whole number{f' ({rule})' if rule else ''}; "
                         f"got {value!r}")
    return number


def _rule(unit: str, above: float | None, at_least: float | None, at_most: float | None) -> str:
    """The range :func:`checked_real` accepts, in words ("in (0, 1e+09] s", ">= 1", "in m")
    (written only for a message: a value that passes costs no formatting)."""
    low, open_low = (above, True) if above is not None else (at_least, False)
    if low is not None and at_most is not None:
        rule = f"in {'(' if open_low else '['}{low:g}, {at_most:g}]"
    elif low is not None or at_most is not None:
        rule = f"{'>' if open_low else '>='} {low:g}" if low is not None else f"<= {at_most:g}"
    else:
        rule = "in" if unit else ""
    return f"{rule} {unit}".strip()


def _not_a_real(name: str, value: Any, unit: str, above: float | None, at_least: float | None,
                at_most: float | None, string: bool = False) -> str:
    """Why ``value`` is no number: a ``string`` (with the papermill hint when it reads as
    one), a bool or another kind of object."""
    rule = _rule(unit, above, at_least, at_most)
    if string:
        hint = (f"; pass the number itself (e.g. {name}={value}) -- with papermill use -p "
                f"{name} {value}, not -r") if re.fullmatch(NUMBER_TEXT, value.strip()) else ""
        return (f"{name} must be a number{f' ({rule})' if rule else ''}, not the string "
                f"{value!r}{hint}")
    return f"{name} must be a number{f' ({rule})' if rule else ''}; got {describe_value(value)}"


def _reals(name: str, value: Any, unit: str = "", *, positive: bool = False,
           pair: bool = False, limit: float = math.inf) -> Any:
    """A number, or an array of numbers, all finite (and > 0 when ``positive``), none larger
    than ``limit`` in size; with ``pair``, a (low, high) pair of numbers with low < high."""
    if pair:
        if not isinstance(value, tuple | list) or len(value) != 2:
            raise ValueError(f"{name} must be a pair (low, high) in {unit}; got "
                             f"{describe_value(value)}")
        low, high = (_reals(f"{name}[{k}]", v, unit, positive=positive, limit=limit)
                     for k, v in enumerate(value))
        if not (np.ndim(low) == np.ndim(high) == 0 and low < high):
            raise ValueError(f"{name} must be (low, high) with low < high; got {value!r}")
        return float(low), float(high)
    bounded = limit < math.inf

    def rule() -> str:  # the accepted range in words, written only for a message
        if bounded:
            return f"{f'in (0, {limit:g}]' if positive else f'in [{-limit:g}, {limit:g}]'} {unit}"
        return f"> 0 {unit}".strip() if positive else (f"in {unit}" if unit else "")

    if isinstance(value, np.ndarray) and value.ndim == 0:  # a 0-d array is a number
        value = value[()]
    if not isinstance(value, np.ndarray | list | tuple):
        low = {"above": 0.0} if positive else {"at_least": -limit} if bounded else {}
        return checked_real(name, value, unit, **low, at_most=limit if bounded else None)
    try:
        array = np.asarray(value)
    except ValueError:
        raise ValueError(f"{name} must be a number or an array of numbers; "
                         f"got {describe_value(value)}") from None
    if array.size == 0 or array.dtype.kind not in "iuf":
        raise ValueError(f"{name} must hold numbers ({rule()}); got {describe_value(value)}")
    if array.dtype.kind != "f":
        array = array.astype(float)
    bad = ~np.isfinite(array) | (np.abs(array) > limit)
    if positive:
        bad |= array <= 0
    if bad.any():
        index = tuple(int(i[0]) for i in np.nonzero(bad))
        raise ValueError(f"{name}{list(index)} must be a finite number ({rule()}); "
                         f"got {array[index]:g}")
    return array


def checked_kind(name: str, value: Any, kind: Any, what: str = "", *,
                 test: Callable[[Any], bool] | None = None) -> Any:
    """``value`` if it is one of ``kind`` (a tuple of strings: the choices), matches it (a
    compiled pattern) or is an instance of it (a type) -- and passes ``test``; else a
    ValueError naming ``name`` and what it must be."""
    if isinstance(kind, tuple):
        ok, what = isinstance(value, str) and value in kind, f"one of {kind}"
    elif isinstance(kind, re.Pattern):
        ok = isinstance(value, str) and kind.fullmatch(value) is not None
    else:
        ok = isinstance(value, kind)
    if not ok or (test is not None and not test(value)):
        raise ValueError(f"{name} must be {what}; got {describe_value(value)}")
    return value


def _complex_numbers(name: str, value: Any, limit: float, what: str = "") -> Any:
    """A finite complex number (any kind of number), or a non-empty array of them, none
    larger than ``limit`` in size."""
    values = None
    if isinstance(value, numbers.Number) and not isinstance(value, bool | np.bool_):
        try:
            values = np.asarray(complex(value))
        except (OverflowError, TypeError, ValueError):  # beyond a double, or not a number
            values = None
    elif isinstance(value, np.ndarray | list | tuple):
        try:
            values = np.asarray(value, dtype=complex)
        except (OverflowError, TypeError, ValueError):
            values = None
    if values is None or values.size == 0 or not (np.abs(values) <= limit).all():
        bound = f" with |{name}| <= {limit:g}" if math.isfinite(limit) else ""
        what = what or "a finite complex number, or a non-empty array of them"
        raise ValueError(f"{name} must be {what}{bound}; got {describe_value(value)}")
    return values[()]


def _check_fields(obj: Any) -> None:
    """Each field of a frozen dataclass through the check its class declares (``_accepts``)."""
    for name, check in obj._accepts.items():
        object.__setattr__(obj, name, check(name, getattr(obj, name)))


class _CallPlan(NamedTuple):
    """Where each argument of a function is found in a call, so that a call that binds as it
    reads is checked without ``Signature.bind`` (about ten microseconds a call: most of the
    time of a short helper called in a loop, such as a trim's steady glide in a root search).
    The checks run in the same order, on the same values."""

    positional: tuple  # the names a caller may pass by position, in order
    names: frozenset  # every name a caller may pass by keyword
    required: tuple  # (position or None, name) of each argument without a default
    checks: tuple  # (position or None, name, check) of each declared argument, in order

    @classmethod
    def of(cls, signature: inspect.Signature, declared: dict) -> _CallPlan | None:
        """The plan of a function's signature; None for one with ``*args``, ``**kwargs`` or
        positional-only arguments (its calls are bound by ``Signature.bind``)."""
        kinds = {p.kind for p in signature.parameters.values()}
        if not kinds <= {inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY}:
            return None
        positional = tuple(name for name, p in signature.parameters.items()
                           if p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD)

        def position(name: str) -> int | None:
            return positional.index(name) if name in positional else None

        return cls(positional, frozenset(signature.parameters),
                   tuple((position(name), name) for name, p in signature.parameters.items()
                         if p.default is inspect.Parameter.empty),
                   tuple((position(name), name, declared[name])
                         for name in signature.parameters if name in declared))

    def fits(self, args: tuple, kwargs: dict) -> bool:
        """True when the call binds as it reads: no argument too many, unknown, given twice
        or missing (any other call is bound by ``Signature.bind``, which says what is wrong)."""
        if len(args) > len(self.positional) or not kwargs.keys() <= self.names:
            return False
        if kwargs and any(name in kwargs for name in self.positional[:len(args)]):
            return False
        return all((at is not None and at < len(args)) or name in kwargs
                   for at, name in self.required)

    def checked(self, args: tuple, kwargs: dict) -> tuple[list, dict]:
        """The arguments after their checks, checked in the order of the signature (the
        order of ``BoundArguments.arguments``)."""
        args = list(args)
        for at, name, check in self.checks:
            if at is not None and at < len(args):
                args[at] = check(name, args[at])
            elif name in kwargs:
                kwargs[name] = check(name, kwargs[name])
        return args, kwargs
