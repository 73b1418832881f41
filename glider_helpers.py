"""Point-mass glider model of the 2017 MathMod report, written once in sympy.

The report (Chapter 2, equations 2.1-2.4) models a glider as a point mass in a vertical
plane: speed ``V`` [m/s], flight-path angle ``theta`` [rad] (the angle of the velocity above
the horizon), horizontal position ``x`` and height ``y`` [m], time in s.  Its parameters are
the table :data:`PARAMETERS` (symbol, name, unit, accepted range, default).  Everything
numeric -- the right-hand side the integrators use, the equilibrium, the Jacobian and its
eigenvalues -- is derived from the sympy expressions in :data:`MODEL`.  Import it as
``import glider_helpers as gh``.

Read top to bottom: 1. the model; 2. the glider; 3. the two steps and the loop of one flight;
4. ``simulate`` and ``reference``; 5. equilibrium, Jacobian, eigenvalues -- the core.  Then
the machinery: 6. batches, limits and messages; 7. analysis; 8. refinement (Chapter 6);
9. the reproduction ledger; 10. plots; 11. the input checks.

Every public function checks its input: a bad value raises a ``ValueError`` that names the
parameter and the accepted range; a flight that leaves the model (its speed would reach zero,
or its state stops being finite) ends with a status and a message, never NaN, inf or a warning.
"""

from __future__ import annotations

import array
import dataclasses
import functools
import inspect
import json
import math
import numbers
import os
import re
import types
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any, NamedTuple

import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.pycode import PythonCodePrinter

__all__ = [
    "BUILD", "HOW_TO_READ", "MODEL", "PARAMETERS", "PRECISION_RULE", "RHO_SEA_LEVEL", "SOURCES",
    "VERDICTS", "Claim", "DragPolar", "Flight", "Glider", "Ledger", "Parameter", "Sailplane",
    "agreement", "amplification_factor", "check", "damping_ratio", "derive_model",
    "describe_figure",
    "eigenvalues", "equilibrium", "euler_step", "explore", "fit_damped_oscillation",
    "frozen_equation", "glider_class", "halve_until", "jacobian", "lumped",
    "mark_vertical_exaggeration", "max_errors", "observed_order", "oscillation_period",
    "phugoid_period", "plot_direction_field", "plot_phase", "plot_stability_region",
    "plot_time_series", "plot_trajectory", "printed", "reference", "report_rates", "rhs",
    "rk4_step", "save_figure", "simulate", "slope", "stability_limit", "stall_speed",
    "touchdown", "use_style", "velocity_peaks", "wrap_angle",
]


# 1. The model.
class Parameter(NamedTuple):
    """One parameter of the model: its sympy ``symbol`` name, its ``field`` name on a
    :class:`Glider`, ``unit``, accepted range ``[low, high]`` and ``default``."""

    symbol: str
    field: str
    unit: str
    low: float
    high: float
    default: float


#: The report's parameters, written once; Glider's fields, checks and value order follow.
#: Within these ranges nothing the model derives overflows.  Defaults: the report's Cirrus.
PARAMETERS = (
    Parameter("m", "m", "kg", 1e-12, 1e12, 390.0),  # mass, Table 2.1
    Parameter("g", "g", "m/s**2", 1e-12, 1e12, 9.81),  # gravitational acceleration
    Parameter("C_D", "CD", "kg/m", 0.0, 1e12, 0.04),  # lumped drag: drag = C_D V**2
    Parameter("C_L", "CL", "kg/m", 1e-12, 1e12, 1.48),  # lumped lift: lift = C_L V**2
)


def report_rates(V: sp.Expr, theta: sp.Expr, m: sp.Expr, g: sp.Expr, C_D: sp.Expr,
                 C_L: sp.Expr) -> tuple[sp.Expr, ...]:
    """Equations 2.1-2.4 of the report: ``(dV/dt, dtheta/dt, dx/dt, dy/dt)``."""
    return ((-C_D * V**2 - m * g * sp.sin(theta)) / m,  # 2.1: m dV/dt = -D - m g sin(theta)
            (C_L * V**2 - m * g * sp.cos(theta)) / (m * V),  # 2.2: m V dtheta/dt = L - ...
            V * sp.cos(theta),  # 2.3
            V * sp.sin(theta))  # 2.4


@dataclasses.dataclass(frozen=True)
class SymbolicModel:
    """Equations of motion and what sympy derives from them: the ``state`` symbols
    ``(V, theta, x, y)``, the ``parameters`` (of ``table``), ``rhs``, the steady glide
    ``theta_eq``, ``V_eq``, and the ``jacobian`` of (dV/dt, dtheta/dt) in (V, theta), also at
    the steady glide (``jacobian_eq``).  ``MODEL.V``, ``MODEL.C_L``: a symbol by its name.
    """

    table: tuple[Parameter, ...]
    state: tuple[sp.Symbol, ...]
    parameters: tuple[sp.Symbol, ...]
    rhs: sp.ImmutableMatrix
    theta_eq: sp.Expr
    V_eq: sp.Expr
    jacobian: sp.ImmutableMatrix
    jacobian_eq: sp.ImmutableMatrix

    def __getattr__(self, name: str) -> sp.Symbol:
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


def derive_model(rates: Callable[..., tuple] = report_rates,
                 table: tuple[Parameter, ...] = PARAMETERS) -> SymbolicModel:
    """The model of ``rates`` (a function of V, theta and the ``table``'s symbols by name,
    returning the four rates) with its steady glide and Jacobian, derived by sympy."""
    # Checked here without the checks of section 11: MODEL is derived at import, before them.
    if not callable(rates):
        raise ValueError(f"rates must be a function of V, theta and the parameters; got {rates!r}")
    if not (isinstance(table, tuple) and table and all(isinstance(p, Parameter) for p in table)):
        raise ValueError(f"table must be a non-empty tuple of gh.Parameter; got {table!r}")
    V = sp.Symbol("V", positive=True)
    theta, x, y = sp.symbols("theta x y", real=True)
    parameters = {p.symbol: sp.Symbol(p.symbol, positive=True) for p in table}
    try:
        rhs = sp.ImmutableMatrix(rates(V, theta, **parameters))
    except TypeError as error:
        raise ValueError(f"rates must take V, theta and the table's symbols "
                         f"{sorted(parameters)} by name: {error}") from None
    if rhs.shape != (4, 1):
        raise ValueError(f"rates must return the four rates (V, theta, x, y); got {rhs.shape[0]}")
    defaults = {parameters[p.symbol]: p.default for p in table}
    V_eq, theta_eq = _steady_glide(rhs, V, theta, defaults)
    jacobian = sp.ImmutableMatrix(rhs[:2, 0].jacobian([V, theta]))
    jacobian_eq = sp.ImmutableMatrix(sp.simplify(jacobian.subs({V: V_eq, theta: theta_eq})))
    return SymbolicModel(table, (V, theta, x, y), tuple(parameters.values()), rhs, theta_eq,
                         V_eq, jacobian, jacobian_eq)


def _steady_glide(rhs: sp.Matrix, V: sp.Symbol, theta: sp.Symbol,
                  defaults: dict) -> tuple[sp.Expr, sp.Expr]:
    """Where dV/dt = dtheta/dt = 0, by elimination rather than a recipe for these equations:
    with w = V**2, s = sin(theta), c = cos(theta) and s**2 + c**2 = 1 the rates' numerators
    are polynomials; of their roots, the one that glides forward (w > 0, c > 0) at the
    ``defaults`` is the steady glide."""
    w = sp.Symbol("w", positive=True)
    s, c = sp.symbols("s c", real=True)
    polynomials = [sp.expand(sp.numer(sp.together(rate)).subs(
        {sp.sin(theta): s, sp.cos(theta): c}).subs(V, sp.sqrt(w))) for rate in rhs[:2]]
    roots = sp.solve([*polynomials, s**2 + c**2 - 1], [w, s, c], dict=True)
    for root in roots:
        w_value, c_value = (complex(root[u].subs(defaults)) for u in (w, c))
        if abs(w_value.imag) < 1e-12 < w_value.real and c_value.real > 0:
            return sp.simplify(sp.sqrt(root[w])), sp.simplify(sp.atan2(root[s], root[c]))
    raise ValueError(f"rates must have a steady glide (V > 0, forward); sympy found {roots}")


#: The report's model and its sympy derivations (built once at import).
MODEL = derive_model()


class _SquarePrinter(PythonCodePrinter):
    """Prints ``V**2`` as ``V*V``: correctly rounded for floats and arrays alike, so one
    flight and a batch run the same source and get the same bits."""

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        if expr.exp == 2:
            base = self.parenthesize(expr.base, PRECEDENCE["Mul"])
            return f"{base}*{base}"
        return super()._print_Pow(expr, rational=rational)


@cache
def _compiled(model: SymbolicModel, what: str, module: str = "math") -> Callable[..., Any]:
    """``model`` lambdified once: ``"rhs"`` as ``f(V, theta, x, y, <parameters>)``,
    ``"rhs V"``/``"rhs theta"`` (only that variable moves), ``"equilibrium"``
    (``f(<parameters>)``), ``"jacobian"`` (``f(V, theta, <parameters>)``) or ``"jacobian at the
    steady glide"`` (``f(<parameters>)``), for ``module``
    "math" (floats) or "numpy" (arrays)."""
    state, parameters = model.state, model.parameters
    if what == "equilibrium":
        return sp.lambdify(parameters, (model.V_eq, model.theta_eq), module)
    if what == "jacobian":
        return sp.lambdify((*state[:2], *parameters), model.jacobian.tolist(), module)
    if what == "jacobian at the steady glide":
        return sp.lambdify(parameters, model.jacobian_eq.tolist(), module)
    rows = list(model.rhs)
    if what != "rhs":
        moving = 0 if what == "rhs V" else 1
        rows = [row if k == moving else sp.S.Zero for k, row in enumerate(rows)]
    printer = _SquarePrinter({"fully_qualified_modules": False, "inline": True,
                              "allow_unknown_functions": True, "user_functions": {}})
    return sp.lambdify((*state, *parameters), tuple(rows), module, cse=True, printer=printer)


# The round-off probe (tests/notebook_tools.py probe) sets this: g is then scaled by
# 1 + 2**-48, which moves only the last bits of every result, so that a stored output
# printing round-off shows up as a changed number.
_G_SCALE = 1.0 + 2.0**-48 if os.environ.get("GLIDER_ROUNDOFF_PROBE", "") not in ("", "0") else 1.0


# 2. The glider.
class _GliderBehaviour:
    """What every glider class of :func:`glider_class` does besides holding its fields."""

    model: SymbolicModel

    def __post_init__(self) -> None:
        for p in self.model.table:
            value = _real(p.field, getattr(self, p.field), p.unit, at_least=p.low, at_most=p.high)
            object.__setattr__(self, p.field, value)

    @property
    def arguments(self) -> dict[str, float]:
        """The parameters by their symbols' names, as the lambdified model takes them."""
        return {p.symbol: getattr(self, p.field) * (_G_SCALE if p.symbol == "g" else 1.0)
                for p in self.model.table}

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


def glider_class(model: SymbolicModel, name: str = "Glider") -> type:
    """A frozen dataclass with one field per parameter of ``model.table`` (its default, its
    range checked on creation), the parameters bound for the model's functions."""
    if not isinstance(model, SymbolicModel):  # plain checks: Glider is built at import
        raise ValueError(f"model must be a model from gh.derive_model; got {model!r}")
    if not (isinstance(name, str) and name.isidentifier()):
        raise ValueError(f"name must be a Python name, such as 'Glider'; got {name!r}")
    fields = [(p.field, float, dataclasses.field(default=p.default)) for p in model.table]
    cls = dataclasses.make_dataclass(name, fields, bases=(_GliderBehaviour,), frozen=True,
                                     namespace={"model": model, "__module__": __name__})
    rows = "\n".join(f"    {p.field}: {p.symbol} [{p.unit}] in [{p.low:g}, {p.high:g}], default "
                     f"{p.default:g}" for p in model.table)
    cls.__doc__ = f"One glider of the model: its parameters, checked on creation.\n\n{rows}\n"
    return cls


#: The report's glider: ``Glider(m=390.0, g=9.81, CD=0.04, CL=1.48)`` (the defaults).
Glider = glider_class(MODEL)


def slope(glider: Any, module: str = "math", moving: str | None = None) -> Callable[..., Any]:
    """The right-hand side of ``glider``'s model as ``f(V, theta, x, y)`` -> the four rates,
    for floats (``module="math"``) or arrays ("numpy"); ``moving`` ("V" or "theta") holds the
    other variables still (the report's §3.1)."""
    glider = _kind("glider", glider, _GliderBehaviour, "a gh.Glider")
    _kind("module", module, ("math", "numpy"))
    if moving is not None:
        _kind("moving", moving, ("V", "theta"))
    function = _compiled(glider.model, "rhs" if moving is None else f"rhs {moving}", module)
    return _bind(function, glider.arguments)


def _bind(function: Callable[..., Any], arguments: dict[str, float]) -> Callable[..., Any]:
    """``function(V, theta, x, y, **arguments)`` as ``f(V, theta, x, y)``: the arguments become
    the defaults of a copy of the function.  Measured on the §4.4 flight (128 000 Euler steps):
    0.065 s this way, 0.072 s through a closure, 0.102 s through functools.partial; the closure
    would take the Euler floor (4x the report's loop) from 4.5x to about 4.1x."""
    names = function.__code__.co_varnames[4:function.__code__.co_argcount]
    return types.FunctionType(function.__code__, function.__globals__, "slope",
                              tuple(arguments[name] for name in names))


# 3. The two steps, and the loop of one flight.
def euler_step(f: Callable[..., Any], state: tuple, dt: float) -> tuple:
    """One explicit Euler step, as the report's Appendix C takes it: X + dt f(X).

    Every variable moves by ``dt`` [s] times its slope at the old state.  ``f`` returns the
    four slopes at ``state = (V [m/s], theta [rad], x [m], y [m])``, floats or arrays; the
    result is the state ``dt`` later.  No checks: the loop checks every state it accepts.
    """
    V, theta, x, y = state
    dV, dtheta, dx, dy = f(V, theta, x, y)
    return V + dt * dV, theta + dt * dtheta, x + dt * dx, y + dt * dy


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


STEPS = {"euler": euler_step, "rk4": rk4_step}
#: Status of a flight: it reached its end, the next step (or an RK4 stage) would take the
#: speed to V <= 0 where the model is singular, or the state stopped being finite.
STATUSES = ("ok", "zero_speed", "diverged")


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
    def checked(V: float, theta: float, x: float, y: float) -> Any:
        _inside(V, theta)
        return f(V, theta, x, y)

    return checked


class _Stop(NamedTuple):
    """How a flight ended: ``steps`` taken, status ``code`` (index into STATUSES), and the
    speed ``V`` [m/s] that left the model (arrays for a batch)."""

    steps: Any
    code: Any
    V: Any


def _fly(step: Callable[..., tuple], f: Callable[..., Any], state: tuple, dt: float, n: int,
         every: int) -> tuple[np.ndarray, np.ndarray, _Stop]:
    """Up to ``n`` steps of one flight from ``state``: take a step, check it, keep it.

    Keeps every ``every``-th state and the last; a step that leaves the model ends the flight
    at the last valid state.  Returns the kept step numbers, the kept states ((kept, 4)) and
    the :class:`_Stop`.
    """
    kept = array.array("d", state)  # raw doubles: a quarter of the memory of a tuple per step
    stop = _Stop(n, 0, 0.0)
    for i in range(1, n + 1):
        try:
            new = step(f, state, dt)
            _inside(new[0], new[1])
        except _LeftModel as left:
            stop = _Stop(i - 1, left.code, left.V)
            break
        state = new
        if i % every == 0:
            kept.extend(state)
    steps = np.arange(len(kept) // 4) * every
    if steps[-1] != stop.steps:
        steps = np.append(steps, stop.steps)
        kept.extend(state)
    return steps, np.frombuffer(kept).reshape(-1, 4), stop


# 4. simulate and reference.
def simulate(glider: Any, V0: Any, theta0: Any, t_end: float, dt: float, method: str = "euler",
             x0: Any = 0.0, y0: Any = 0.0, *, sample_every: int | None = 1) -> Flight:
    """Fly the glider with a fixed step, Euler (:func:`euler_step`) or RK4 (:func:`rk4_step`).

    Euler is the report's Appendix C (``n = round(t_end/dt)`` steps).  A flight whose next step
    or an RK4 stage would take V to <= 0 stops at its last valid step with status
    ``"zero_speed"``; a non-finite state with ``"diverged"``; theta is never wrapped.  The
    start -- ``V0`` [m/s, > 0], ``theta0`` [rad], ``x0``, ``y0`` [m] -- may be 1-D arrays: a
    batch, each member bit for bit as it would fly alone.  ``t_end`` [s] in (0, 1e9], ``dt``
    [s] in (0, t_end]; ``sample_every=k`` keeps every k-th step and the last (None: start and
    end).  Returns a :class:`Flight` sampled at ``t = i*dt``.
    """
    glider = _kind("glider", glider, _GliderBehaviour, "a gh.Glider")
    method = _kind("method", method, METHODS)
    start = _starts(V0, theta0, x0, y0)
    if np.ndim(start[0]) == 1:
        return _simulate_batch(glider, start, t_end, dt, method, sample_every)
    # Measured with tracemalloc: a kept state costs ~59 bytes at the peak (four doubles, the
    # buffer growing, the arrays).
    t_end, dt, n, every = _plan(t_end, dt, 1, 64, 0, sample_every, method)
    f = slope(glider) if method == "euler" else _guarded(slope(glider))
    bar = _progress(method, n, 1)
    if bar is None:
        steps, rows, stop = _fly(STEPS[method], f, start, dt, n, every)
    else:
        steps, rows, stop = _fly_in_parts(STEPS[method], f, start, dt, n, every, bar)
    return _flight(glider, method, start, t_end, dt, sample_every, steps * dt, rows.T, stop)


def reference(glider: Any, V0: float, theta0: float, t_end: float, *, x0: float = 0.0,
              y0: float = 0.0, rtol: float = 1e-12, atol: float = 1e-12,
              dt: float | None = None) -> Flight:
    """The converged flight: scipy's DOP853 at rtol = atol = 1e-12, with dense output.

    The independent solution every reproduced number is compared against; status
    ``"zero_speed"`` (a terminal event) only if the speed really reaches zero.  Arguments as
    :func:`simulate` (one flight); ``rtol``, ``atol`` in [1e-13, 1e-2]; ``dt`` [s] samples it
    at ``t = k*dt`` as simulate would, instead of at the solver's steps.
    """
    glider = _kind("glider", glider, _GliderBehaviour, "a gh.Glider")
    start = (_real("V0", V0, "m/s", above=0.0), _real("theta0", theta0, "rad"),
             _real("x0", x0, "m"), _real("y0", y0, "m"))
    rtol, atol = (_real(name, v, "", at_least=1e-13, at_most=1e-2)
                  for name, v in (("rtol", rtol), ("atol", atol)))
    t_end = _real("t_end", t_end, "s", above=0.0)
    t_eval = None
    if dt is not None:
        _, dt, n, _ = _plan(t_end, dt, sample_bytes=5 * 8)
        t_eval = np.arange(n + 1) * dt
    t_final = t_end if t_eval is None else float(t_eval[-1])
    try:
        sol = _solve(slope(glider), list(start), t_final, t_eval, rtol, atol)
    except _LeftModel as left:
        return _flight(glider, "dop853", start, t_end, None, None, np.zeros(1),
                       np.array(start)[:, None], _Stop(0, left.code, 0.0), evaluations=0,
                       message=(f"the solver asked for a state outside the model "
                                f"({STATUSES[left.code]}); the arrays hold the start only"))
    return _solved_flight(glider, start, t_end, t_final, dt, sol)


# 5. The steady glide, the Jacobian and its eigenvalues.
def equilibrium(glider: Any) -> tuple[float, float]:
    """The steady glide, equations 4.1-4.2 as sympy derives them:
    ``(V_eq [m/s], theta_eq [rad])`` = ``(sqrt(m g) / (CD**2 + CL**2)**(1/4), -atan(CD/CL))``.
    """
    glider = _kind("glider", glider, _GliderBehaviour, "a gh.Glider")
    V_eq, theta_eq = _compiled(glider.model, "equilibrium")(**glider.arguments)
    return float(V_eq), float(theta_eq)


def jacobian(glider: Any, V: float | None = None, theta: float | None = None) -> np.ndarray:
    """The 2x2 Jacobian of (dV/dt, dtheta/dt) in (V, theta) at ``V`` [m/s], ``theta`` [rad]
    (the steady glide when omitted: sympy's Jacobian there, exact at every accepted glider):
    ``[[1/s, m/s**2/rad], [rad/m, 1/s]]``.
    """
    V_eq, theta_eq = equilibrium(glider)
    at_glide = V is None and theta is None
    V = V_eq if V is None else _real("V", V, "m/s", above=0.0)
    theta = theta_eq if theta is None else _real("theta", theta, "rad")
    try:
        if at_glide:
            rows = _compiled(glider.model, "jacobian at the steady glide")(**glider.arguments)
        else:
            rows = _compiled(glider.model, "jacobian")(V, theta, **glider.arguments)
        matrix = np.asarray(rows, dtype=float)
    except (OverflowError, ZeroDivisionError):
        matrix = np.full((2, 2), np.inf)
    if not np.isfinite(matrix).all():
        raise ValueError(f"V = {V:g} m/s is outside the range where this glider's Jacobian is "
                         "finite")
    return matrix


def eigenvalues(glider: Any) -> np.ndarray:
    """Eigenvalues [1/s] of the Jacobian at the steady glide, positive imaginary part first
    (a complex pair, a stable spiral, for the report's gliders).
    """
    lam = np.linalg.eigvals(jacobian(glider)).astype(complex)
    return np.array(sorted(lam, key=lambda z: (-z.imag, -z.real)))


# 6. The machinery: batches, limits, messages, the Flight.
METHODS = ("euler", "rk4")
METHOD_NAMES = {"euler": "Euler", "rk4": "RK4", "dop853": "DOP853"}
#: Right-hand-side evaluations per fixed step of each method.
EVALUATIONS_PER_STEP = {"euler": 1, "rk4": 4}
#: Largest memory [bytes] that one flight computation may need.
MAX_MEMORY_BYTES = 1 << 30
#: Largest work of one call [flight-steps, i.e. steps x flights]: minutes of computing.
MAX_FLIGHT_STEPS = 200_000_000
#: Seconds per step and per flight-step of simulate, (single flight, batch), measured on the
#: README's 2-core machine: the estimate behind the progress bars and the work cap's message.
_COST = {"euler": ((5e-7, 0.0), (1.5e-5, 1.5e-8)), "rk4": ((2.2e-6, 0.0), (6e-5, 8e-8))}
#: A simulate call estimated to take longer [s] shows a progress bar (never in unattended
#: runs, GLIDER_BATCH, whose stored outputs must not change).
PROGRESS_AFTER = 5.0
_PART_STEPS = 500_000  # steps between two moves of a single flight's bar (about 0.25 s)
#: Largest number of right-hand-side evaluations of one converged solution.
MAX_REFERENCE_EVALUATIONS = 5_000_000


class _Watch:
    """A batch's slope (numpy), watching the states it is asked for (RK4's stages, when
    ``stages``) and each new state: member by member, the first state of a step that leaves
    the model, in the order a single flight meets them."""

    def __init__(self, f: Callable[..., Any], width: int, stages: bool) -> None:
        self.f, self.stages = f, stages
        self.alive = np.ones(width, dtype=bool)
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
        bad = self.alive & (self.code == 0) & ~(finite & (V > 0.0))
        self.code[bad] = np.where(finite[bad], 1, 2)
        self.V[bad] = np.where(finite[bad], V[bad], 0.0)
        self.seen = self.seen or bool(bad.any())

    def settle(self, i: int, old: tuple, new: tuple, stop: _Stop) -> tuple:
        """Check step ``i``'s new state; a member that left the model stops at ``old`` (its
        last valid state) and stays there."""
        self.note(new[0], new[1])
        if self.seen:
            newly = self.code > 0
            stop.steps[newly], stop.code[newly], stop.V[newly] = i - 1, self.code[newly], \
                self.V[newly]
            self.alive &= ~newly
            self.code[:], self.seen = 0, False
        if self.alive.all():
            return new
        return tuple(np.where(self.alive, a, b) for a, b in zip(new, old, strict=True))


def _fly_batch(step: Callable[..., tuple], watch: _Watch, state: tuple, dt: float, n: int,
               every: int, bar: Any = None) -> tuple[np.ndarray, np.ndarray, _Stop]:
    """The loop of :func:`_fly` for a batch: every member as it would fly alone.  The kept
    states are written into one preallocated (kept, 4, flights) array; ``bar`` (a progress
    bar, or None) moves every 1024 steps."""
    width = state[0].size
    steps = np.arange(0, n + 1, every)
    if steps[-1] != n:
        steps = np.append(steps, n)
    kept = np.empty((steps.size, 4, width))
    kept[0] = state
    stop = _Stop(np.full(width, n), np.zeros(width, dtype=np.int8), np.zeros(width))
    row = 1
    try:
        with np.errstate(all="ignore"):
            for i in range(1, n + 1):
                state = watch.settle(i, state, step(watch, state, dt), stop)
                if i % every == 0 or i == n:
                    block = kept[row]
                    block[0], block[1], block[2], block[3] = state  # faster than np.stack(out=)
                    row += 1
                if bar is not None and i % 1024 == 0:
                    bar.update(1024)
        if bar is not None:
            bar.update(n % 1024)  # the steps since its last move: it ends at 100 %
    finally:
        if bar is not None:
            bar.close()
    return steps, kept, stop


def _simulate_batch(glider: Any, start: tuple, t_end: float, dt: float, method: str,
                    sample_every: int | None) -> Flight:
    """:func:`simulate` for starts given as arrays; after a member stops its arrays are
    masked (its last valid state beneath)."""
    width = start[0].size
    # Measured with tracemalloc: a kept state costs 32 bytes per flight (preallocated) and one
    # for the mask; an RK4 step works with ~400 bytes per flight.
    t_end, dt, n, every = _plan(t_end, dt, width, 33 * width, 400 * width, sample_every, method)
    watch = _Watch(slope(glider, "numpy"), width, stages=method == "rk4")
    steps, kept, stop = _fly_batch(STEPS[method], watch, start, dt, n, every,
                                   _progress(method, n, width))
    mask = steps[:, None] > stop.steps[None, :] if stop.code.any() else np.ma.nomask
    states = [np.ma.MaskedArray(kept[:, k], mask=mask) for k in range(4)]
    return _flight(glider, method, start, t_end, dt, sample_every, steps * dt, states, stop,
                   evaluations=n * EVALUATIONS_PER_STEP[method])


def _estimate(method: str, steps: float, width: int) -> float:
    """Seconds [s] that ``steps`` steps of ``width`` flights take, at the measured rates."""
    per_step, per_flight = _COST[method][width > 1]
    return steps * (per_step + per_flight * width)


def _progress(method: str, steps: int, width: int) -> Any:
    """A progress bar (tqdm.auto: a widget in a notebook, a line on a terminal) over
    ``steps`` steps when they are estimated to take more than PROGRESS_AFTER; else None."""
    if _estimate(method, steps, width) < PROGRESS_AFTER or _unattended():
        return None
    from tqdm.auto import tqdm

    return tqdm(total=steps, unit="step", unit_scale=True, leave=True,
                desc=f"{METHOD_NAMES[method]}, {width} flight{'s' if width > 1 else ''}")


def _fly_in_parts(step: Callable[..., tuple], f: Callable[..., Any], state: tuple, dt: float,
                  n: int, every: int, bar: Any) -> tuple[np.ndarray, np.ndarray, _Stop]:
    """:func:`_fly` in parts of whole samples, the bar moving after each: the same states."""
    part = every * max(1, _PART_STEPS // every)
    steps, rows, done = [np.zeros(1, dtype=int)], [np.array([state])], 0
    try:
        while True:
            count = min(part, n - done)
            part_steps, part_rows, stop = _fly(step, f, state, dt, count, every)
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


def _plan(t_end: Any, dt: Any, width: int = 1, sample_bytes: int = 0, working: int = 0,
          sample_every: Any = 1, method: str = "euler") -> tuple[float, float, int, int]:
    """Check t_end, dt and sample_every; refuse work or memory (bytes per kept step, working
    bytes) over the limits.  Returns ``(t_end, dt, n = round(t_end / dt), every)``."""
    t_end = _real("t_end", t_end, "s", above=0.0, at_most=1e9)
    dt = _real("dt", dt, "s", above=0.0)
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
    every = max(n, 1) if sample_every is None else int(_real(
        "sample_every", sample_every, "steps", at_least=1, at_most=MAX_FLIGHT_STEPS, whole=True))
    needed = (n // every + 2) * sample_bytes + working
    if needed > MAX_MEMORY_BYTES:
        raise ValueError(
            f"t_end/dt = {n} steps for {width} flight(s) would need {needed / 2**30:.3g} GiB "
            f"(limit {MAX_MEMORY_BYTES / 2**30:.0f} GiB): use a larger dt, fewer flights, or "
            "sample_every=k to keep every k-th step (None: the final state only)")
    return t_end, dt, n, every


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
           rtol: float, atol: float, caller: str = "reference") -> Any:
    """solve_ivp with DOP853, dense output and a terminal event where V reaches zero;
    ``caller`` names the function whose arguments the work limit's advice may name."""
    from scipy.integrate import solve_ivp  # here: importing scipy.integrate costs ~0.3 s
    evaluations = [0]

    def fun(_t: float, u: np.ndarray) -> Any:
        evaluations[0] += 1
        if evaluations[0] > MAX_REFERENCE_EVALUATIONS:
            raise ValueError(
                f"t_end = {t_final:g} s needs more than {MAX_REFERENCE_EVALUATIONS:.3g} "
                "right-hand-side evaluations at these tolerances: use a shorter t_end"
                + (" or looser rtol/atol" if caller == "reference" else ""))
        V, theta, x, y = (float(c) for c in u)
        _inside(V, theta, solver=True)
        return f(V, theta, x, y)

    def speed(_t: float, u: np.ndarray) -> float:
        return float(u[0])

    speed.terminal, speed.direction = True, -1
    with np.errstate(all="ignore"):
        return solve_ivp(fun, (0.0, t_final), start, method="DOP853", rtol=rtol, atol=atol,
                         dense_output=True, events=speed, t_eval=t_eval)


def _solved_flight(glider: Any, start: tuple, t_end: float, t_final: float, dt: float | None,
                   sol: Any) -> Flight:
    """The :class:`Flight` of a finished :func:`_solve`."""
    t, states = np.asarray(sol.t, dtype=float), np.asarray(sol.y, dtype=float).reshape(4, -1)
    if sol.status == -1 and t.size == 0:  # failed before the first sample of t_eval
        t, states = np.zeros(1), np.array(start)[:, None]
    code, message = 0, _stop_message(0, "dop853", t_final, dt or t_end, 0.0, t_end)
    if sol.status == 1:
        code, t_zero = 1, float(sol.t_events[0][0])
        if t_zero > t[-1]:
            t, states = np.append(t, t_zero), np.column_stack([states, sol.y_events[0][0]])
        states[0, -1] = max(states[0, -1], 0.0)  # the event's root, within round-off of zero
        message = (f"speed reaches zero at t = {t_zero:.6g} s, where the model is singular "
                   "(dtheta/dt divides by V)")
    elif sol.status != 0:
        code, message = 2, f"solve_ivp failed: {sol.message}"
    return _flight(glider, "dop853", start, t_end, None, None, t, states,
                   _Stop(len(sol.t) - 1, code, 0.0), message=message,
                   evaluations=int(sol.nfev), dense=sol.sol)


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
        _kind("glider", self.glider, _GliderBehaviour, "a gh.Glider")
        _kind("method", self.method, (*METHODS, "dop853"))
        if self.dt is not None:
            _real("dt", self.dt, "s", above=0.0)
        shapes = {np.shape(getattr(self, q)) for q in ("V", "theta", "x", "y")}
        if len(shapes) != 1 or np.ndim(self.t) != 1 or next(iter(shapes))[:1] != np.shape(self.t):
            raise ValueError(f"t, V, theta, x and y must have matching shapes; got t "
                             f"{np.shape(self.t)} and {sorted(shapes)}")
        for name in () if _checked else ("t", "V", "theta", "x", "y"):
            _reals(name, np.ma.getdata(getattr(self, name)))
        if not _checked and (np.any(np.diff(self.t) <= 0) or np.any(np.ma.getdata(self.V) < 0)):
            raise ValueError("t must increase from sample to sample and V be >= 0 m/s; got t = "
                             f"{_describe(self.t)}, V = {_describe(self.V)}")
        if not set(np.atleast_1d(self.status)) <= set(STATUSES):
            raise ValueError(f"status must be one of {STATUSES}; got {_describe(self.status)}")

    @property
    def is_batch(self) -> bool:
        """True when the flight holds several flights (2-D arrays)."""
        return np.ndim(self.V) == 2

    @property
    def ok(self) -> bool:
        """True when every flight reached ``t_end``."""
        return bool(np.all(np.asarray(self.status) == "ok"))

    def member(self, index: int) -> Flight:
        """Flight ``index`` of a batch, bit for bit as a separate run returns it."""
        if not self.is_batch:
            raise ValueError("member() needs a batch flight (V0 and theta0 given as arrays)")
        width = np.shape(self.V)[1]
        index = int(_real("index", index, "", at_least=-width, at_most=width - 1, whole=True))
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


def frozen_equation(glider: Any, variable: str, initial: float, frozen: float, t_end: float,
                    dt: float | None = None) -> FrozenSolution:
    """Equation 2.1 (``variable="V"``) or 2.2 (``"theta"``) alone, the other variable held
    at ``frozen`` [rad or m/s], from ``initial`` [m/s or rad] to ``t_end`` [s]: the report's
    §3.1.  Flown by the same loop (Euler, step ``dt`` [s]) or, for ``dt=None``, by DOP853
    sampled every second.
    """
    glider = _kind("glider", glider, _GliderBehaviour, "a gh.Glider")
    variable = _kind("variable", variable, ("V", "theta"))
    if variable == "theta":
        V = _real("frozen", frozen, "m/s (the speed held)", above=0.0)
        theta = _real("initial", initial, "rad")
    else:
        V = _real("initial", initial, "m/s", above=0.0)
        theta = _real("frozen", frozen, "rad (the angle held)")
    row, f = (0 if variable == "V" else 1), slope(glider, moving=variable)
    if dt is None:
        return _frozen_solved(f, V, theta, row, _real("t_end", t_end, "s", above=0.0, at_most=1e7))
    t_end, dt, n, _ = _plan(t_end, dt, sample_bytes=5 * 16)
    steps, rows, stop = _fly(STEPS["euler"], f, (V, theta, 0.0, 0.0), dt, n, 1)
    message = _stop_message(stop.code, "euler", stop.steps * dt, dt, stop.V, t_end)
    if stop.code == 1:  # the angle is held: the full model's reason (dtheta/dt / V) does not apply
        message = (f"speed reaches zero after t = {stop.steps * dt:.6g} s: the next Euler step "
                   f"(dt = {dt:.6g} s) would take it to V = {stop.V:.3g} m/s <= 0. {_FROZEN_STOP}")
    return FrozenSolution(steps * dt, rows[:, row].copy(), STATUSES[stop.code], message)


def _frozen_solved(f: Callable[..., Any], V: float, theta: float, row: int,
                   t_end: float) -> FrozenSolution:
    """:func:`frozen_equation` by DOP853, sampled every second and at ``t_end``."""
    seconds = np.arange(math.floor(t_end) + 1.0)
    if seconds[-1] < t_end:  # "reached t_end" means a sample at t_end
        seconds = np.append(seconds, t_end)
    try:
        sol = _solve(f, [V, theta, 0.0, 0.0], t_end, seconds, 1e-12, 1e-12, "frozen_equation")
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
            t, states = np.zeros(1), np.array([[V], [theta], [0.0], [0.0]])
        return FrozenSolution(t, states[row], "diverged", f"the solver stopped after "
                              f"t = {t[-1]:.6g} s: {sol.message}")
    return FrozenSolution(sol.t, sol.y[row], "ok", f"reached t_end = {t_end:.6g} s")


# 7. Analysis: slopes, the phugoid, stability, peaks, periods, errors.
def rhs(glider: Any, V: Any, theta: Any) -> tuple[Any, Any, Any, Any]:
    """The slopes of equations 2.1-2.4 at speed ``V`` [m/s, > 0] and angle ``theta`` [rad]
    (numbers or arrays): ``(dV/dt [m/s**2], dtheta/dt [rad/s], dx/dt, dy/dt [m/s])``.
    """
    glider = _kind("glider", glider, _GliderBehaviour, "a gh.Glider")
    V = _reals("V", V, "m/s", positive=True)
    theta = _reals("theta", theta, "rad")
    try:
        shape = np.broadcast_shapes(np.shape(V), np.shape(theta))
    except ValueError:
        raise ValueError(f"V and theta must be numbers or arrays of one shape; got shapes "
                         f"{np.shape(V)} and {np.shape(theta)}") from None
    with np.errstate(all="ignore"):
        slopes = slope(glider, "numpy")(np.asarray(V), np.asarray(theta), 0.0, 0.0)
    slopes = tuple(np.broadcast_to(s, shape)[()] * 1.0 for s in slopes)
    if not all(np.isfinite(s).all() for s in slopes):
        overflowing = ~np.atleast_1d(np.isfinite(sum(np.abs(s) for s in slopes)))
        bad = float(np.atleast_1d(np.broadcast_to(V, shape))[overflowing][0])
        raise ValueError(f"V = {bad:g} m/s is too {'small' if bad < 1 else 'large'} for this "
                         "glider: its slopes overflow (dtheta/dt holds g/V, dV/dt C_D V**2/m)")
    return slopes


def phugoid_period(glider: Any) -> float:
    """Period 2 pi / Im(lambda) [s] of the linearised oscillation (the phugoid); a
    ValueError when the eigenvalues are real and nothing oscillates.
    """
    omega = eigenvalues(glider)[0].imag
    if not (omega > 0 and math.isfinite(2 * math.pi / omega)):
        raise ValueError(f"this glider (CD = {glider.CD:g}, CL = {glider.CL:g} kg/m) does not "
                         "oscillate: its eigenvalues are real, so it has no phugoid period")
    return 2 * math.pi / omega


def damping_ratio(glider: Any) -> float:
    """Damping ratio -Re(lambda) / abs(lambda) [-] of the linearised oscillation."""
    lam = eigenvalues(glider)[0]
    return float(-lam.real / abs(lam))


def amplification_factor(method: str, z: Any) -> Any:
    """What one step of ``method`` ("euler" or "rk4") multiplies u by on du/dt = lambda u,
    for ``z = dt * lambda`` (complex, number or array) [-]: the step itself, applied to
    that equation (Euler: 1 + z; RK4: 1 + z + z**2/2 + z**3/6 + z**4/24).

    A step is stable on the linearised phugoid when ``abs(amplification_factor(method,
    dt * lambda)) <= 1``: a small disturbance then does not grow from step to step.
    """
    step = STEPS[_kind("method", method, METHODS)]
    try:
        values = None if isinstance(z, str) else np.asarray(z, dtype=complex)
    except (TypeError, ValueError):
        values = None
    if values is None or values.size == 0 or not (np.abs(values) <= 1e60).all():
        raise ValueError(f"z must be a finite complex number, or a non-empty array of them, with "
                         f"|z| <= 1e60; got {_describe(z)}")
    z = values[()]

    def linear(V: Any, theta: Any, x: Any, y: Any) -> tuple:
        return z * V, 0.0, 0.0, 0.0

    return step(linear, (1.0 + 0j, 0.0, 0.0, 0.0), 1.0)[0]


def stability_limit(method: str, lam: complex) -> float:
    """The largest step [s] for which ``method`` is stable on du/dt = lambda u: every step up
    to it keeps ``abs(amplification_factor(method, dt * lambda)) <= 1``.

    ``lam`` [1/s] must have a negative real part (a decaying mode).  Euler's limit is
    ``-2 Re(lambda) / abs(lambda)**2``; RK4's is found on the ray dt * lambda, dt > 0.
    """
    lam = complex(_kind("lam", lam, numbers.Complex, "a complex eigenvalue [1/s]"))
    if not (lam.real < 0 and 1e-100 <= abs(lam) <= 1e100):
        raise ValueError(f"lam must have a negative real part (a decaying mode) and |lam| in "
                         f"[1e-100, 1e100] 1/s; got {_describe(lam)}")
    method = _kind("method", method, METHODS)
    if method == "euler":
        return -2.0 * lam.real / abs(lam) ** 2
    from scipy.optimize import brentq

    def growth(dt: float) -> float:
        return abs(amplification_factor(method, dt * lam)) - 1.0

    # RK4's region lies within |z| < 3: the first step beyond its boundary is below 3/|lambda|.
    steps = np.linspace(0.0, 3.0 / abs(lam), 3001)[1:]
    beyond = int(np.argmax(np.abs(amplification_factor(method, steps * lam)) > 1.0))
    return float(brentq(growth, steps[beyond - 1], steps[beyond], xtol=1e-14, rtol=1e-14))


class DampedOscillation(NamedTuple):
    """``c + exp(s (t - t0)) (a cos(omega t) + b sin(omega t))`` fitted to samples: the
    ``centre`` c [unit of the samples], the decay ``rate`` s [1/s], the angular frequency
    ``omega`` [rad/s] and the ``rms`` of the residuals [unit of the samples]."""

    centre: float
    rate: float
    omega: float
    rms: float


def fit_damped_oscillation(t: Any, values: Any, guess: complex) -> DampedOscillation:
    """The damped oscillation that fits ``values`` at times ``t`` [s] best (least squares).

    The centre of a decaying swing is its fitted ``c``, not the mean of a window: the mean
    is pulled towards the larger, earlier half-swings.  ``guess`` [1/s] starts the search
    for ``s + i omega`` (the Jacobian's eigenvalue, :func:`eigenvalues`); for each trial the
    centre and the two amplitudes follow by linear least squares.
    """
    t, values = (np.asarray(_reals(name, v, unit), dtype=float)
                 for name, v, unit in (("t", t, "s"), ("values", values, "")))
    if t.ndim != 1 or t.shape != values.shape or t.size < 6:
        raise ValueError(f"t and values must be 1-D of equal length >= 6; got shapes {t.shape} "
                         f"and {values.shape}")
    guess = complex(_kind("guess", guess, numbers.Complex, "a complex number [1/s]"))
    if not (guess.imag > 0 and math.isfinite(guess.real) and math.isfinite(guess.imag)):
        raise ValueError(f"guess must have a finite, positive imaginary part [1/s]; got {guess!r}")
    from scipy.optimize import least_squares

    def basis(rate_omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rate, omega = rate_omega
        decay = np.exp(rate * (t - t[0]))
        columns = np.column_stack([np.ones_like(t), decay * np.cos(omega * t),
                                   decay * np.sin(omega * t)])
        return columns, np.linalg.lstsq(columns, values, rcond=None)[0]

    def residual(rate_omega: np.ndarray) -> np.ndarray:
        columns, coefficients = basis(rate_omega)
        return columns @ coefficients - values

    scale = [max(abs(guess.real), 1e-3 * guess.imag), guess.imag]
    solution = least_squares(residual, [guess.real, guess.imag], x_scale=scale, xtol=1e-14,
                             ftol=1e-14, gtol=1e-14)
    _, (centre, _, _) = basis(solution.x)
    rms = float(np.sqrt(np.mean(residual(solution.x) ** 2)))
    return DampedOscillation(float(centre), float(solution.x[0]), float(solution.x[1]), rms)


def _single(name: str, flight: Any) -> Flight:
    return _kind(name, flight, Flight, f"a single gh.Flight (for a batch use {name}.member(i))",
                 test=lambda f: not f.is_batch)


class Peaks(NamedTuple):
    """Local maxima of the speed: times [s] and speeds [m/s]."""
    t: np.ndarray
    V: np.ndarray


def velocity_peaks(flight: Flight, refine: bool = True) -> Peaks:
    """Local maxima of V(t) of a single flight: :class:`Peaks` (t [s], V [m/s]).

    A peak is larger than the sample before and not smaller than the one after (a flat
    top counts once).  ``refine`` moves it to the vertex of the parabola through it and
    its neighbours (spaced evenly or not), or, for the reference, to the root of dV/dt on
    its dense output.
    """
    flight = _single("flight", flight)
    _kind("refine", refine, bool, "True or False")
    V, t = np.asarray(flight.V), np.asarray(flight.t)
    i = np.flatnonzero((V[1:-1] > V[:-2]) & (V[1:-1] >= V[2:])) + 1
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


def oscillation_period(flight: Flight, refine: bool = True) -> float:
    """Mean time between successive speed peaks of a single flight [s] (at least two peaks)."""
    peaks = velocity_peaks(flight, refine=refine)
    if peaks.t.size < 2:
        raise ValueError(
            f"flight must have at least two speed peaks to time a period; it has "
            f"{peaks.t.size} (fly longer, or start away from the equilibrium)")
    return float((peaks.t[-1] - peaks.t[0]) / (peaks.t.size - 1))


def observed_order(coarse: float, medium: float, fine: float, ratio: float = 2.0) -> float:
    """Observed order of convergence of one quantity computed with steps h, h/ratio, h/ratio**2.

    ``log(|coarse - medium| / |medium - fine|) / log(ratio)``; a ValueError when
    two values are equal, i.e. the differences have reached round-off.
    """
    coarse, medium, fine = (_real(name, value) for name, value in
                            (("coarse", coarse), ("medium", medium), ("fine", fine)))
    ratio = _real("ratio", ratio, "", above=1.0)
    first, second = abs(coarse - medium), abs(medium - fine)
    if not (first > 0 and second > 0) or not math.isfinite(first / second):
        raise ValueError(f"coarse, medium and fine must differ ({coarse!r}, {medium!r}, "
                         f"{fine!r}): the differences are at round-off, so no order is defined")
    return math.log(first / second) / math.log(ratio)


def wrap_angle(theta: Any) -> Any:
    """Angles ``theta`` [rad], |theta| <= 1e9 (beyond, a double holds an angle to worse than
    1e-7 rad once wrapped), wrapped into (-pi, pi], for plots."""
    theta = _reals("theta", theta, "rad", limit=1e9)
    return np.pi - np.mod(np.pi - np.asarray(theta), 2 * np.pi)


def halve_until(error: Callable[[float], float], target: float, dt: float,
                smallest: float = 2.0**-14) -> tuple[float, float]:
    """The largest step of dt, dt/2, ... [s] whose ``error(step)`` is at most ``target``.

    ``error`` returns a number >= 0 (``math.inf`` for "fails"); returns ``(step, its error)``,
    or a ValueError when no step down to ``smallest`` [s] meets the target.
    """
    _kind("error", error, Callable, "a function of the step")
    target = _real("target", target, "", at_least=0.0)
    dt = _real("dt", dt, "s", above=0.0)
    smallest = _real("smallest", smallest, "s", above=0.0, at_most=dt)
    while dt >= smallest:
        value = error(dt)
        if not (isinstance(value, numbers.Real) and value >= 0):
            raise ValueError(f"error({dt:g}) must return a number >= 0, or an infinite one for "
                             f"'fails'; got {_describe(value)}")
        if value <= target:
            return dt, float(value)
        dt /= 2
    raise ValueError(f"target {target:g} is met by no step down to smallest = {smallest:g} s")


def max_errors(flight: Flight, ref: Flight) -> dict[str, float]:
    """Largest deviation of a single fixed-step flight from ``ref`` over its samples.

    ``ref`` is the :func:`reference` of the same glider and start, over at least
    the same span.  Returns ``{"V": m/s, "theta": rad, "x": m, "y": m}``.
    """
    flight, ref = _single("flight", flight), _single("ref", ref)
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


# 8. Refinement (the report's Chapter 6): dimensionless coefficients, a drag polar, a
#    trimmed sailplane and touchdown.
#: Sea-level air density of the International Standard Atmosphere [kg/m**3].
RHO_SEA_LEVEL = 1.225


def lumped(coefficient: Any, rho: float = RHO_SEA_LEVEL, wing_area: float = 10.0) -> Any:
    """A dimensionless lift or drag coefficient c [-, |c| <= 1e3] as the report's lumped one,
    ``1/2 rho S c`` [kg/m], for air density ``rho`` [kg/m**3, in [1e-6, 1e3]] and wing area S
    [m**2, in [1e-6, 1e6]].
    """
    coefficient = _reals("coefficient", coefficient, "(dimensionless)", limit=1e3)
    rho = _real("rho", rho, "kg/m**3", at_least=1e-6, at_most=1e3)
    wing_area = _real("wing_area", wing_area, "m**2", at_least=1e-6, at_most=1e6)
    return 0.5 * rho * wing_area * np.asarray(coefficient, dtype=float)[()]


def stall_speed(m: float, CL_max: float, g: float = 9.81, rho: float = RHO_SEA_LEVEL,
                wing_area: float = 10.0) -> float:
    """The minimum flying speed [m/s]: where the lift at the highest lift coefficient
    ``CL_max`` [-] just carries the weight, ``sqrt(2 m g / (rho S CL_max))`` (level flight).

    Mass ``m`` [kg], gravity ``g`` [m/s**2] as :class:`Glider`; ``CL_max`` in [1e-6, 100];
    air density ``rho`` [kg/m**3] and wing area S [m**2] as :func:`lumped`.  Slower, no trim
    holds the glider up: a real one is stalled or falling.
    """
    glider = Glider(m=m, g=g)  # m and g within the glider's ranges
    CL_max = _real("CL_max", CL_max, "(dimensionless)", at_least=1e-6, at_most=100.0)
    rho = _real("rho", rho, "kg/m**3", at_least=1e-6, at_most=1e3)
    wing_area = _real("wing_area", wing_area, "m**2", at_least=1e-6, at_most=1e6)
    return math.sqrt(2 * glider.m * glider.g / (rho * wing_area * CL_max))


@dataclasses.dataclass(frozen=True)
class DragPolar:
    """Parabolic drag polar ``c_D = c_D0 + c_L**2 / (pi e AR)`` (dimensionless).

    Parameters: ``CD0`` [-] in [1e-9, 10], the zero-lift drag; ``e`` [-] in [1e-3, 1], the
    Oswald factor; ``AR`` [-] in [1e-3, 1e3], the aspect ratio (Table 2.1: 22.5).
    """

    CD0: float
    e: float
    AR: float

    def __post_init__(self) -> None:
        for name, low, high in (("CD0", 1e-9, 10.0), ("e", 1e-3, 1.0), ("AR", 1e-3, 1e3)):
            object.__setattr__(self, name, _real(name, getattr(self, name), "", at_least=low,
                                                 at_most=high))

    @classmethod
    def with_best_glide(cls, best_glide: float, e: float, AR: float) -> DragPolar:
        """The polar with maximum L/D ``best_glide`` [-]: ``c_D0 = pi e AR / (4 best_glide**2)``."""
        best_glide = _real("best_glide", best_glide, "", at_least=1.0, at_most=1e3)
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

    def CD(self, CL: Any) -> Any:
        """Drag coefficient [-] at lift coefficient ``CL`` [-] (number or array)."""
        CL = np.asarray(_reals("CL", CL, "(dimensionless)", limit=100.0))
        return (self.CD0 + self.induced_factor * CL**2)[()]

    def lift_to_drag(self, CL: Any) -> Any:
        """Lift-to-drag ratio ``CL / CD`` [-] at lift coefficient ``CL`` [-, |CL| <= 100]."""
        return (np.asarray(_reals("CL", CL, "(dimensionless)", limit=100.0)) / self.CD(CL))[()]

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

    def __post_init__(self) -> None:
        _kind("polar", self.polar, DragPolar, "a gh.DragPolar")
        checked = Glider(m=self.m, g=self.g)  # m and g within the glider's ranges
        for name, value in (("m", checked.m), ("g", checked.g),
                            ("rho", _real("rho", self.rho, "kg/m**3", at_least=1e-6,
                                          at_most=1e3)),
                            ("wing_area", _real("wing_area", self.wing_area, "m**2",
                                                at_least=1e-6, at_most=1e6))):
            object.__setattr__(self, name, value)

    def glider(self, CL: float) -> Any:
        """The report's glider at trim ``CL`` [-]: lumped CL and CD(CL) [kg/m]."""
        CL = _real("CL", CL, "(dimensionless)", above=0.0, at_most=100.0)
        return Glider(m=self.m, g=self.g,
                      CD=float(lumped(self.polar.CD(CL), self.rho, self.wing_area)),
                      CL=float(lumped(CL, self.rho, self.wing_area)))

    def speed_polar(self, CL: Any) -> SpeedPolar:
        """Steady glides trim by trim (``CL`` [-], numbers): each is the model's
        :func:`equilibrium`, with sink rate ``-V_eq sin(theta_eq)``.
        """
        trims = np.atleast_1d(_reals("CL", CL, "(dimensionless)", positive=True))
        gliders = [self.glider(float(c)) for c in trims]
        glides = [equilibrium(glider) for glider in gliders]  # (V_eq, theta_eq) of each trim
        return SpeedPolar(np.array([V for V, _ in glides]),
                          np.array([-V * math.sin(theta) for V, theta in glides]),
                          np.array([glider.lift_to_drag for glider in gliders]))

    def trim_for_speed(self, V: float) -> float:
        """The trim c_L [-] whose steady glide flies at airspeed ``V`` [m/s] (root finding)."""
        V = _real("V", V, "m/s", above=0.0)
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


def touchdown(flight: Flight, ground: float = 0.0) -> Touchdown:
    """The first crossing of the height ``ground`` [m] from above, interpolated (never the
    last sample): the root of y(t) on the reference's dense output, or linear between
    the two samples around it (exact for a straight glide).
    """
    flight = _single("flight", flight)
    ground = _real("ground", ground, "m")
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


# 9. The reproduction ledger: claims against our numbers, with computed verdicts.
#: Where notebooks write what they make (figures, ledgers): the folder named by the
#: environment variable GLIDER_BUILD (make sets it: build/report's own folder for
#: make report, build/runs/... for runs), else build/lab/ beside this module, so that
#: an interactive session never writes over the report's files.
BUILD = Path(os.environ.get("GLIDER_BUILD") or Path(__file__).resolve().parent / "build" / "lab")
#: A verdict, given twice per claim: for ours by the report's method, and for the model
#: (the converged solution).  "differs — explained" needs a computation that reproduces
#: the printed value and says why; "differs — unexplained" lists what was ruled out.
VERDICTS = ("reproduced", "differs — explained", "differs — unexplained", "report inconsistent",
            "n/a")
#: Where a claim's printed value comes from: the report itself, or published data on the real
#: glider that the refined model (05) is compared with -- never a finding about the report.
SOURCES = ("report", "published")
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
#: Shown above every reproduction table: the verdict words and the precision rule, with the
#: link to the conclusions (the book rewrites it to its own index page).
HOW_TO_READ = (
    "> **How to read this table.** Each row holds a printed value (*report*) and two of ours: "
    "*ours* computes the claimed quantity the report's way (its method and step, where it has "
    "one); *converged* computes it from the model solved to a tolerance of 1e-12 (\"-\": "
    "nothing to compute). Each of the two gets a verdict: *reproduced* (it agrees); *differs — "
    "explained* (it does not, and the cause says why: a computation in this notebook that "
    "reproduces the printed value, ending \"gives\" that value, or an artefact of the report's "
    "method, which gives it); *differs — unexplained* (the note says "
    "what was ruled out); *report inconsistent* (the report contradicts itself, so no value can "
    "agree); *n/a* (nothing to compare: not the report's parameters, an input of ours, or "
    "nothing printed). The signed number after \"differs\" is ours minus the printed value "
    "(or beyond its range); \"open:\" marks a question the report leaves open.<br>\n"
    "> **Agrees** means within half a unit of the last printed digit (50.83: ± 0.005; at most "
    "15 significant digits, all a double holds); \"about N\" within half a unit of N's last "
    "significant digit (about 900: ± 50); a bound or a range as stated.<br>\n"
    "> Every finding of the study, sorted by where its printed value comes from: the "
    "[conclusions](../build/report/index.html#conclusions) (`make report` writes them).")
#: The display bundle's machine-readable rows (a vendor type: JupyterLab's JSON viewer
#: would otherwise take the place of the table).
LEDGER_MIME = "application/vnd.glider.ledger+json"
_NUMBER = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"


class Agreement(NamedTuple):
    """What a printed value asks of ours: ``low <= ours <= high`` [unit], the rule in words,
    the printed value (None for a bound or range) and the decimals ours is shown with."""

    low: float
    high: float
    rule: str
    centre: float | None
    decimals: int

    def shown(self, value: float | None) -> str:
        """``value`` to the printed decimals (three digits against a bound)."""
        if value is None:
            return "-"
        return f"{value:.3g}" if self.low == -math.inf else f"{value:.{self.decimals}f}"


def agreement(report: str) -> Agreement:
    """The precision rule (:data:`PRECISION_RULE`) applied to a value as the report prints it:
    ``"50.83"``, ``"about 900"``, ``"<= 0.1"`` or ``"36–38.5"``.
    """
    _kind("report", report, str, "the printed value as a string, e.g. '50.83'")
    match = re.fullmatch(rf"(about |<= )?({_NUMBER})(?:–({_NUMBER}))?", report)
    if match is None or (match[3] and match[1]):
        raise ValueError(f"report must be a number as printed ('50.83'), 'about N', '<= N' or a "
                         f"range 'A–B'; got {report!r}")
    kind, number, upper = match.groups()
    if not all(math.isfinite(float(v)) for v in (number, upper) if v):
        raise ValueError(f"report must print a number within a float's range; got {report!r}")
    mantissa, _, exponent = number.lower().partition("e")
    power = int(exponent or 0) - len(mantissa.partition(".")[2])  # of the last printed digit
    significant = mantissa.lstrip("+-").replace(".", "").lstrip("0")
    power += max(len(significant) - MAX_DIGITS, 0)  # digits a double cannot hold: not compared
    decimals = max(-power, 0, *(len(upper.partition(".")[2]) for _ in [upper] if upper))
    # Shown: at most SHOWN_DIGITS significant digits, so that round-off is never printed.
    leading = math.floor(math.log10(abs(float(number)))) if float(number) else 0
    decimals = min(decimals, max(SHOWN_DIGITS - 1 - leading, 0))
    if upper or kind == "<= ":
        low = float(number) if upper else -math.inf
        return Agreement(low, float(upper or number), f"{'range' if upper else 'bound'} {report}",
                         None, decimals)
    digits = mantissa.lstrip("+-").partition(".")[0]
    if kind and power >= 0 and digits.rstrip("0"):  # the trailing zeros of "about 900"
        power += len(digits) - len(digits.rstrip("0"))
    half = 0.5 * 10.0**power
    slack = half * 1e-9  # keeps a difference of exactly half a unit inside
    return Agreement(float(number) - half - slack, float(number) + half + slack,
                     f"{kind or ''}± {half:g}", float(number), decimals)


@dataclasses.dataclass
class Claim:
    """One claim and its two verdicts: ``id``, ``section``, ``claim``, ``unit``, the printed
    ``report`` value, the ``rule`` it is held to, ``method`` (ours by the report's method) and
    ``converged`` [unit], ``method_verdict`` and ``model_verdict`` (from :data:`VERDICTS`),
    their ``cause``, a ``question`` the report leaves open, a ``note``, and the ``source`` of
    the printed value (one of :data:`SOURCES`).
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

    def __post_init__(self) -> None:
        _kind("method_verdict", self.method_verdict, VERDICTS)
        _kind("model_verdict", self.model_verdict, VERDICTS)
        _kind("source", self.source, SOURCES)

    def shown(self, value: float | None) -> str:
        """``value`` [unit] to the digits the report prints ("-" when there is none)."""
        if self.report:
            return agreement(self.report).shown(value)
        return "-" if value is None else f"{value:.6f}"

    def verdict_text(self, which: str) -> str:
        """The ``which`` ("method" or "model") verdict with how far off ours is, e.g.
        ``"differs — explained (+165 m)"``: from the printed value, or beyond a bound or range."""
        verdict, value = ((self.method_verdict, self.method) if which == "method"
                          else (self.model_verdict, self.converged))
        if not verdict.startswith("differs") or value is None or self.report is None:
            return verdict
        limits = agreement(self.report)
        off = value - (limits.centre if limits.centre is not None
                       else min(max(value, limits.low), limits.high))
        return f"{verdict} ({off:+.3g} {self.unit})".replace(" -)", ")").replace(" )", ")")

    def remarks(self) -> str:
        """The cause, the open question and the note, as the tables show them."""
        return "; ".join(filter(None, (self.cause, self.question and f"open: {self.question}",
                                       self.note)))


#: The columns of every reproduction table, once: heading, and the cell of a claim.
COLUMNS: tuple[tuple[str, Callable[[Claim], str]], ...] = (
    ("id", lambda r: r.id), ("§", lambda r: r.section), ("claim", lambda r: r.claim),
    ("unit", lambda r: r.unit), ("report", lambda r: r.report or "n/a"),
    ("ours (report's method)", lambda r: r.shown(r.method)),
    ("converged", lambda r: r.shown(r.converged)),
    ("report's method", lambda r: r.verdict_text("method")),
    ("model", lambda r: r.verdict_text("model")), ("cause and note", Claim.remarks),
)


class Ledger:
    """The reproduction table of one notebook, shown and saved (``<BUILD>/ledger/<notebook>.json``).

    ``parameters`` (the notebook's parameters cell, by name) are compared once with
    ``report_parameters`` (the values the report used): when they differ, the report's
    printed values do not apply and every claim gets "n/a".  ``method`` names the report's
    method in the causes ("Euler at dt = 1/64 s").  Every verdict follows one rule,
    :data:`PRECISION_RULE`.  Displayed, it is a table (markdown), a text and its rows as data
    (:data:`LEDGER_MIME`).
    """

    def __init__(self, notebook: str, parameters: dict | None = None,
                 report_parameters: dict | None = None,
                 method: str = "the report's method") -> None:
        self.notebook = _kind("notebook", notebook, _FILE_NAME, "a file name of letters, digits, "
                              "'_', '-' and '.' (no '/' or leading '.')")
        for name, values in (("parameters", parameters), ("report_parameters", report_parameters)):
            _kind(name, values, dict | type(None), "a dict of values by parameter name")
            for key, value in (values or {}).items():
                _real(f"{name}[{key!r}]", value)
        if (parameters is None) != (report_parameters is None) or (
                parameters is not None and set(parameters) != set(report_parameters)):
            raise ValueError(f"parameters and report_parameters must name the same values; got "
                             f"{sorted(parameters or {})} and {sorted(report_parameters or {})}")
        self.report_case = parameters == report_parameters
        self.method = _kind("method", method, str, "a string")
        self.rows: list[Claim] = []

    def add(self, id: str, section: str, claim: str, unit: str, report: str | None,
            method: float | None, converged: float | None = None, *,
            explained: tuple[float, str] | None = None,
            model_explained: tuple[float, str] | None = None, ruled_out: str = "",
            inconsistent: str = "", about_method: bool = False, given: str = "",
            question: str = "", note: str = "", applies: bool | None = None,
            source: str = "report") -> None:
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
        a claim that rests on fewer parameters.  ``source``: :data:`SOURCES`.
        """
        texts = dict(id=id, section=section, claim=claim, unit=unit, note=note, given=given,
                     ruled_out=ruled_out, inconsistent=inconsistent, question=question)
        for name, text in (*texts.items(), ("source", source)):
            _kind(name, text, SOURCES if name == "source" else str, "a string")
        limits = None if report is None else agreement(report)
        method, converged = (None if v is None else _real(name, v) for name, v in
                             (("method", method), ("converged", converged)))
        explained, model_explained = (_explanation(name, pair) for name, pair in
                                      (("explained", explained),
                                       ("model_explained", model_explained)))
        _kind("about_method", about_method, bool, "True or False")
        applies = self.report_case if applies is None else _kind(
            "applies", applies, bool, "True, False or None")
        verdicts, causes = _verdicts(limits, method, converged, applies, given, inconsistent,
                                     about_method, explained, model_explained, ruled_out,
                                     unit, self.method)
        self.rows = [r for r in self.rows if r.id != id] + [Claim(
            id, section, claim, unit, report if applies else None,
            limits.rule if limits and applies else "", method, converged, *verdicts, causes,
            question, note, source)]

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
        """The rows as shown, by column heading, with the bare verdicts and the source."""
        return [{**{heading: cell(r) for heading, cell in COLUMNS}, "method_verdict":
                 r.method_verdict, "model_verdict": r.model_verdict, "source": r.source}
                for r in self.rows]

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
        lines = [HOW_TO_READ, "", "| " + " | ".join(h for h, _ in COLUMNS) + " |",
                 "|" + "---|" * len(COLUMNS)]
        for row in self.table():
            cells = [row[heading] for heading, _ in COLUMNS]
            cells[7:9] = [v if v.startswith(("reproduced", "n/a")) else f"**{v}**"
                          for v in cells[7:9]]
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        return {"text/plain": repr(self), "text/markdown": "\n".join(lines),
                LEDGER_MIME: self.table()}


def _verdicts(limits: Agreement | None, method: float | None, converged: float | None,
              applies: bool, given: str, inconsistent: str, about_method: bool,
              explained: tuple | None, model_explained: tuple | None, ruled_out: str,
              unit: str, method_name: str) -> tuple[list[str], str]:
    """The two verdicts of a claim and their causes, by :data:`PRECISION_RULE`."""
    if not applies:
        return ["n/a", "n/a"], "the run does not use the report's parameters"
    if limits is None or given:
        return ["n/a", "n/a"], given or "nothing printed to compare with"
    if inconsistent:
        return ["report inconsistent"] * 2, inconsistent
    method_agrees = method is not None and limits.low <= method <= limits.high
    verdicts, causes = [], []
    for value, is_model in ((method, False), (converged, True)):
        reason = model_explained if is_model and model_explained else explained
        if is_model and about_method:
            verdict, cause = "n/a", "model: n/a, a claim about the method (its step)"
        elif value is None:
            verdict, cause = "n/a", ""
        elif limits.low <= value <= limits.high:
            verdict, cause = "reproduced", ""
        elif is_model and method_agrees and not model_explained:  # the method's own artefact
            verdict, cause = "differs — explained", (f"an artefact of {method_name}: that method "
                                                     "gives the printed value, the converged "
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
    _kind(name, pair, tuple, "a pair (value, cause)", test=lambda p: len(p) == 2)
    return (_real(name, pair[0], "its value"),
            _kind(name, pair[1], str, "(value, cause as a string)"))


# 10. Plots, figures and explorers: plot helpers take ax=None and return the Axes.
#: Set (to anything but "" or "0") by the Makefile when notebooks run unattended.
BATCH_ENV = "GLIDER_BATCH"


def _unattended() -> bool:
    """True in unattended runs (BATCH_ENV set): no widgets, no progress bars."""
    return os.environ.get(BATCH_ENV, "") not in ("", "0")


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
        names = ", ".join(controls)
        print(f"Explorer (sliders for {names}): run this cell in JupyterLab to use it.")
        return
    import ipywidgets

    ipywidgets.interact(function, **controls)


def check(exercise: str, answer: Any, expected: float, unit: str = "", *, rel: float = 0.01,
          hint: str = "") -> None:
    """Say whether a reader's ``answer`` to ``exercise`` is right: within ``rel`` (relative)
    of ``expected`` [unit], which the notebook computes from the model, never types in.

    ``None`` is "not answered yet".  A wrong answer gets a hint: for the usual slips (the
    sign, a factor of 2, degrees for radians) which one, else ``hint``.  ``rel`` in (0, 0.2]
    keeps every slip outside the tolerance; ``expected`` must not be 0 (nothing is relative
    to 0).
    """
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


def printed(value: float, spec: str, below: float, unit: str = "") -> str:
    """``value`` formatted with ``spec``, or ``"< below unit"`` when it is below ``below``.

    Round-off differs between CPUs and stored outputs are compared as text: a
    quantity that is zero up to rounding is printed as a bound, never as digits.
    """
    value = _real("value", value)
    spec = _kind("spec", spec, str, "a format spec for a number, such as '.2f'")
    unit = _kind("unit", unit, str, "a string")
    below = _real("below", below, unit, above=0.0)
    try:
        text = f"< {below:g}" if abs(value) < below else format(value, spec)
    except ValueError:
        raise ValueError(f"spec must be a format spec for a number, such as '.2f'; got "
                         f"{spec!r}") from None
    return f"{text} {unit}".rstrip()


def save_figure(fig: plt.Figure, name: str) -> None:
    """Save ``fig`` as ``<BUILD>/figures/<name>.png``."""
    _kind("fig", fig, plt.Figure, "a matplotlib Figure")
    name = _kind("name", name, _FILE_NAME, "a file name of letters, digits, '_', '-' and '.' "
                 "(no '/' or leading '.')")
    path = BUILD / "figures" / f"{name}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)


#: Axis label (quantity and unit) of every state variable and of time.
LABELS = {"t": "time t (s)", "V": "speed V (m/s)", "theta": "flight-path angle θ (rad)",
          "x": "horizontal distance x (m)", "y": "height y (m)"}


def describe_figure(fig: plt.Figure) -> str:
    """What a figure shows, in words: its titles (numbers included), else its axis labels.

    A notebook shows this as the figure's plain text and the report as its alt text.
    """
    _kind("fig", fig, plt.Figure, "a matplotlib Figure")
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    if not titles:
        titles = [f"{ax.get_ylabel()} against {ax.get_xlabel()}" for ax in fig.axes
                  if ax.get_xlabel() and ax.get_ylabel()]
    return "; ".join(dict.fromkeys(filter(None, (fig.get_suptitle(), *titles)))) or "a figure"


def use_style() -> None:
    """The figure style of every notebook (one place for rcParams) and how results display.

    Figures are drawn at twice the pixel density (sharp on high-density screens, the same
    size on the page) with :func:`describe_figure` as their plain text; sympy results as
    LaTeX (typeset by MathJax) beside a readable plain-text form.
    """
    sp.init_printing(use_unicode=True, use_latex="mathjax")
    plt.rcParams.update({"figure.figsize": (7.0, 4.0), "figure.dpi": 100, "axes.grid": True,
                         "grid.alpha": 0.3, "legend.frameon": False, "savefig.bbox": "tight"})
    from IPython import get_ipython

    shell = get_ipython()
    if shell is not None:
        from matplotlib_inline.backend_inline import set_matplotlib_formats

        set_matplotlib_formats("retina")
        shell.display_formatter.formatters["text/plain"].for_type(
            plt.Figure, lambda fig, printer, cycle: printer.text(describe_figure(fig)))


def _plot(ax: plt.Axes | None, *data: Any, **style: Any) -> plt.Axes:
    """``ax.plot`` on ``ax`` (a new figure when None), matplotlib's complaints about a style
    keyword as a ValueError."""
    ax = plt.subplots()[1] if ax is None else _kind("ax", ax, plt.Axes, "a matplotlib Axes")
    try:
        ax.plot(*data, **style)
    except (AttributeError, TypeError, ValueError) as error:
        raise ValueError(f"style {sorted(style)} is not accepted by Axes.plot: {error}") from None
    return ax


def plot_time_series(flight: Flight, quantity: str = "V", ax: plt.Axes | None = None,
                     **style: Any) -> plt.Axes:
    """Plot ``quantity`` ("V", "theta", "x" or "y") of a flight or batch against time
    on ``ax`` (a new figure when None); ``style`` goes to ``Axes.plot``.  Returns the Axes.
    """
    _kind("flight", flight, Flight, "a gh.Flight")
    quantity = _kind("quantity", quantity, ("V", "theta", "x", "y"))
    ax = _plot(ax, flight.t, getattr(flight, quantity), **style)
    ax.set(xlabel=LABELS["t"], ylabel=LABELS[quantity])
    return ax


def plot_trajectory(flight: Flight, ax: plt.Axes | None = None, **style: Any) -> plt.Axes:
    """Plot height y [m] against distance x [m] of a flight or batch; as
    :func:`plot_time_series`."""
    _kind("flight", flight, Flight, "a gh.Flight")
    ax = _plot(ax, flight.x, flight.y, **style)
    ax.set(xlabel=LABELS["x"], ylabel=LABELS["y"])
    return ax


def mark_vertical_exaggeration(ax: plt.Axes) -> float:
    """Write on a trajectory plot how much its vertical scale is stretched against the
    horizontal one (metres per inch across over metres per inch up), and return it [-].
    Call it once the limits are final.
    """
    ax = _kind("ax", ax, plt.Axes, "a matplotlib Axes")
    width, height = ax.figure.get_size_inches() * ax.get_position().size
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    factor = (abs(x1 - x0) / width) / (abs(y1 - y0) / height)
    ax.text(0.01, 0.02, f"vertical scale exaggerated {factor:.2g}:1", transform=ax.transAxes,
            fontsize="small", color="0.3")
    return factor


def plot_phase(flight: Flight, ax: plt.Axes | None = None, wrap: bool = True,
               **style: Any) -> plt.Axes:
    """Plot theta [rad] against V [m/s]; ``wrap`` folds theta into (-pi, pi], breaking the
    line where it jumps.  As :func:`plot_time_series`.
    """
    _kind("flight", flight, Flight, "a gh.Flight")
    _kind("wrap", wrap, bool, "True or False")
    theta, V = np.ma.asarray(flight.theta), np.ma.asarray(flight.V)
    if wrap:
        wrapped = np.ma.MaskedArray(np.pi - np.mod(np.pi - np.ma.getdata(theta), 2 * np.pi),
                                    mask=np.ma.getmask(theta))
        jump = np.zeros(wrapped.shape, dtype=bool)
        jump[1:] = np.abs(np.diff(np.ma.getdata(wrapped), axis=0)) > np.pi
        theta, V = np.ma.masked_where(jump, wrapped), np.ma.masked_where(jump, V)
    ax = _plot(ax, V, theta, **style)
    ax.set(xlabel=LABELS["V"], ylabel=LABELS["theta"])
    return ax


def plot_direction_field(glider: Any, V_range: tuple[float, float] = (10.0, 40.0),
                         theta_range: tuple[float, float] = (-math.pi / 4, math.pi / 4),
                         ax: plt.Axes | None = None, resolution: int = 200) -> plt.Axes:
    """Signs of dV/dt and dtheta/dt over ``V_range`` [m/s] x ``theta_range`` [rad]: shading
    for the four sign pairs, dV/dt = 0 solid, dtheta/dt = 0 dashed, arrows for the
    direction (not to scale), a star at the steady glide.  Returns the Axes.
    """
    _kind("glider", glider, _GliderBehaviour, "a gh.Glider")
    V_range = _reals("V_range", V_range, "m/s", positive=True, pair=True)
    theta_range = _reals("theta_range", theta_range, "rad", pair=True)
    resolution = int(_real("resolution", resolution, "points", at_least=2, at_most=2000))
    ax = plt.subplots()[1] if ax is None else _kind("ax", ax, plt.Axes, "a matplotlib Axes")
    VV, TT = np.meshgrid(np.linspace(*V_range, resolution), np.linspace(*theta_range, resolution))
    dV, dtheta, _, _ = rhs(glider, VV, TT)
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
    V_eq, theta_eq = equilibrium(glider)
    if V_range[0] <= V_eq <= V_range[1] and theta_range[0] <= theta_eq <= theta_range[1]:
        ax.plot([V_eq], [theta_eq], "k*", markersize=12)
    labels = ["V falls, θ falls", "V falls, θ rises", "V rises, θ falls", "V rises, θ rises"]
    ax.legend([plt.Rectangle((0, 0), 1, 1, color=c) for c in colours], labels, loc="upper right",
              fontsize="small", framealpha=0.8, frameon=True)
    ax.set(xlabel=LABELS["V"], ylabel=LABELS["theta"], xlim=V_range, ylim=theta_range)
    return ax


def plot_stability_region(method: str, ax: plt.Axes | None = None,
                          re_range: tuple[float, float] = (-3.2, 1.0),
                          im_range: tuple[float, float] = (-3.2, 3.2), **style: Any) -> plt.Axes:
    """Shade the stability region of ``method`` ("euler" or "rk4") in the complex plane of
    ``z = dt * lambda`` [-], where ``abs(amplification_factor) <= 1``, over ``re_range`` x
    ``im_range``, its boundary drawn; ``style`` goes to the shading (``contourf``).
    Returns the Axes.
    """
    method = _kind("method", method, METHODS)
    re_range = _reals("re_range", re_range, "(dimensionless)", pair=True)
    im_range = _reals("im_range", im_range, "(dimensionless)", pair=True)
    ax = plt.subplots()[1] if ax is None else _kind("ax", ax, plt.Axes, "a matplotlib Axes")
    re, im = np.meshgrid(np.linspace(*re_range, 400), np.linspace(*im_range, 400))
    size = np.abs(amplification_factor(method, re + 1j * im))
    ax.contourf(re, im, size, levels=[0.0, 1.0], **{"colors": ["#cfe2f3"], **style})
    ax.contour(re, im, size, levels=[1.0], colors="k", linewidths=1.0)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.axvline(0.0, color="0.5", lw=0.6)
    ax.set(xlabel="Re(dt λ) (-)", ylabel="Im(dt λ) (-)", xlim=re_range, ylim=im_range)
    return ax


# 11. The input checks: every bad value a ValueError naming the parameter and its range.
_FILE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")  # a file stem that stays put


def _describe(value: Any) -> str:
    text = repr(value)
    return f"{text[:60]}{'...' if len(text) > 60 else ''} (a {type(value).__name__})"


def _real(name: str, value: Any, unit: str = "", *, above: float | None = None,
          at_least: float | None = None, at_most: float | None = None,
          whole: bool = False) -> float:
    """``value`` as a finite float, within an open (``above``) or closed lower bound and a
    closed upper one (and a whole number if ``whole``); else a ValueError naming ``name``."""
    low, open_low = (above, True) if above is not None else (at_least, False)
    if low is not None and at_most is not None:
        rule = f"in {'(' if open_low else '['}{low:g}, {at_most:g}]"
    elif low is not None or at_most is not None:
        rule = f"{'>' if open_low else '>='} {low:g}" if low is not None else f"<= {at_most:g}"
    else:
        rule = "in" if unit else ""
    rule = f"{rule} {unit}".strip()
    if isinstance(value, str):
        hint = (f"; pass the number itself (e.g. {name}={value}) -- with papermill use -p "
                f"{name} {value}, not -r") if re.fullmatch(_NUMBER, value.strip()) else ""
        raise ValueError(f"{name} must be a number{f' ({rule})' if rule else ''}, not the "
                         f"string {value!r}{hint}")
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a number{f' ({rule})' if rule else ''}; got "
                         f"{_describe(value)}")
    try:
        number = float(value)
    except OverflowError:  # an int or Fraction beyond a float's range
        raise ValueError(f"{name} must be a number{f' ({rule})' if rule else ''} within a "
                         f"float's range (|x| < 1.8e308); got {_describe(value)}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number{f' ({rule})' if rule else ''}; "
                         f"got {number!r}")
    if ((above is not None and not number > above) or (at_least is not None and number < at_least)
            or (at_most is not None and number > at_most)):
        raise ValueError(f"{name} must be {rule}; got {number:g}")
    if whole and number != round(number):
        raise ValueError(f"{name} must be a whole number{f' ({rule})' if rule else ''}; "
                         f"got {value!r}")
    return number


def _reals(name: str, value: Any, unit: str = "", *, positive: bool = False,
           pair: bool = False, limit: float = math.inf) -> Any:
    """A number, or an array of numbers, all finite (and > 0 when ``positive``), none larger
    than ``limit`` in size; with ``pair``, a (low, high) pair of numbers with low < high."""
    if pair:
        if not isinstance(value, tuple | list) or len(value) != 2:
            raise ValueError(f"{name} must be a pair (low, high) in {unit}; got {_describe(value)}")
        low, high = (_reals(f"{name}[{k}]", v, unit, positive=positive, limit=limit)
                     for k, v in enumerate(value))
        if not (np.ndim(low) == np.ndim(high) == 0 and low < high):
            raise ValueError(f"{name} must be (low, high) with low < high; got {value!r}")
        return float(low), float(high)
    rule = f"> 0 {unit}".strip() if positive else (f"in {unit}" if unit else "")
    bounded = limit < math.inf
    if bounded:
        rule = f"{f'in (0, {limit:g}]' if positive else f'in [{-limit:g}, {limit:g}]'} {unit}"
    if not isinstance(value, np.ndarray | list | tuple):
        low = {"above": 0.0} if positive else {"at_least": -limit} if bounded else {}
        return _real(name, value, unit, **low, at_most=limit if bounded else None)
    try:
        array = np.asarray(value)
    except ValueError:
        raise ValueError(f"{name} must be a number or an array of numbers; "
                         f"got {_describe(value)}") from None
    if array.size == 0 or array.dtype.kind not in "iuf":
        raise ValueError(f"{name} must hold numbers ({rule}); got {_describe(value)}")
    if array.dtype.kind != "f":
        array = array.astype(float)
    bad = ~np.isfinite(array) | (np.abs(array) > limit)
    if positive:
        bad |= array <= 0
    if bad.any():
        index = tuple(int(i[0]) for i in np.nonzero(bad))
        raise ValueError(f"{name}{list(index)} must be a finite number ({rule}); "
                         f"got {array[index]:g}")
    return array


def _kind(name: str, value: Any, kind: Any, what: str = "", *,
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
        raise ValueError(f"{name} must be {what}; got {_describe(value)}")
    return value


def _checked_step(step: Callable[..., tuple]) -> Callable[..., tuple]:
    """The public ``euler_step``/``rk4_step``: arguments checked, then the step of section 3
    (the flights call those through ``STEPS``, unchecked)."""
    @functools.wraps(step)
    def checked(f: Callable[..., Any], state: tuple, dt: float) -> tuple:
        _kind("f", f, Callable, "the slope function f(V, theta, x, y)")
        _kind("state", state, tuple | list, "(V, theta, x, y)", test=lambda s: len(s) == 4)
        state = tuple(_real(f"state[{k}]", v, unit, above=0.0 if k == 0 else None)
                      for k, (v, unit) in enumerate(zip(state, ("m/s", "rad", "m", "m"),
                                                        strict=True)))
        return step(f, state, _real("dt", dt, "s", above=0.0))
    return checked


euler_step, rk4_step = _checked_step(euler_step), _checked_step(rk4_step)


def _starts(V0: Any, theta0: Any, x0: Any, y0: Any) -> tuple:
    """The start of :func:`simulate`: four floats, or four float arrays of one length."""
    starts = [np.asarray(_reals(name, value, unit, positive=name == "V0"), dtype=float) for
              name, value, unit in (("V0", V0, "m/s"), ("theta0", theta0, "rad"),
                                    ("x0", x0, "m"), ("y0", y0, "m"))]
    for name, start in zip(("V0", "theta0", "x0", "y0"), starts, strict=True):
        if start.ndim > 1:
            raise ValueError(f"{name} must be a number or a 1-D array; got shape {start.shape}")
    try:
        starts = np.broadcast_arrays(*starts)
    except ValueError:
        raise ValueError("V0, theta0, x0 and y0 must be numbers or 1-D arrays of equal length; "
                         f"got lengths {[np.size(a) for a in starts]}") from None
    if starts[0].ndim == 1:
        return tuple(a.copy() for a in starts)
    return tuple(float(a) for a in starts)
