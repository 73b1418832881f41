"""Point-mass glider model of the 2017 MathMod report, written once in sympy.

The report (Chapter 2, equations 2.1-2.4) models a glider as a point mass in a
vertical plane::

    m dV/dt     = -C_D V**2 - m g sin(theta)          (2.1)
    m V dtheta/dt = C_L V**2 - m g cos(theta)         (2.2)
    dx/dt = V cos(theta)                              (2.3)
    dy/dt = V sin(theta)                              (2.4)

with speed ``V`` [m/s], flight-path angle ``theta`` [rad] (positive nose up),
horizontal position ``x`` [m] and height ``y`` [m].  ``C_D`` and ``C_L`` are the
report's *lumped* coefficients in kg/m (a force is ``C * V**2``), ``m`` is the
mass [kg] and ``g`` the gravitational acceleration [m/s**2].  Time is in s.

Everything numeric in this module -- the right-hand side used by the
integrators, the equilibrium, the Jacobian and its eigenvalues -- is derived
from the sympy expressions in :data:`MODEL`, so the model is changed in one
place.  Import it as ``import glider_helpers as gh``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
from array import array
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any, NamedTuple

import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.pycode import PythonCodePrinter

__all__ = [
    "BUILD",
    "MODEL",
    "RHO_SEA_LEVEL",
    "Claim",
    "DragPolar",
    "Flight",
    "FrozenSolution",
    "Glider",
    "Ledger",
    "Peaks",
    "Sailplane",
    "SpeedPolar",
    "SymbolicModel",
    "Touchdown",
    "damping_ratio",
    "eigenvalues",
    "equilibrium",
    "explore",
    "frozen_equation",
    "halve_until",
    "jacobian",
    "lumped",
    "max_errors",
    "observed_order",
    "oscillation_period",
    "phugoid_period",
    "plot_direction_field",
    "plot_phase",
    "plot_time_series",
    "plot_trajectory",
    "reference",
    "rhs",
    "save_figure",
    "simulate",
    "touchdown",
    "use_style",
    "velocity_peaks",
    "wrap_angle",
]

#: Largest memory [bytes] that the stored arrays of one simulation may need.
MAX_STORAGE_BYTES = 1 << 30

METHODS = ("euler", "rk4")
#: Right-hand-side evaluations per fixed step of each method.
EVALUATIONS_PER_STEP = {"euler": 1, "rk4": 4}
STATUSES = ("ok", "stalled", "diverged")


# --------------------------------------------------------------------------
# The model, symbolically
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SymbolicModel:
    """The report's equations 2.1-2.4 and what sympy derives from them.

    Attributes
    ----------
    V, theta, x, y : sympy.Symbol
        State: speed [m/s], flight-path angle [rad], horizontal position [m],
        height [m].
    m, g, C_D, C_L : sympy.Symbol
        Parameters: mass [kg], gravity [m/s**2], lumped drag and lift
        coefficients [kg/m].
    rhs : sympy.Matrix
        ``(dV/dt, dtheta/dt, dx/dt, dy/dt)`` as functions of the state.
    V_squared_on_theta_nullcline : sympy.Expr
        ``V**2`` solved from ``dtheta/dt = 0`` [m**2/s**2].
    theta_eq, V_eq : sympy.Expr
        The equilibrium (steady glide) solved from ``dV/dt = dtheta/dt = 0``.
    jacobian : sympy.Matrix
        2x2 Jacobian of ``(dV/dt, dtheta/dt)`` with respect to ``(V, theta)``.
    jacobian_eq : sympy.Matrix
        The Jacobian at the equilibrium, in the parameters only.
    """

    V: sp.Symbol
    theta: sp.Symbol
    x: sp.Symbol
    y: sp.Symbol
    m: sp.Symbol
    g: sp.Symbol
    C_D: sp.Symbol
    C_L: sp.Symbol
    rhs: sp.Matrix
    V_squared_on_theta_nullcline: sp.Expr
    theta_eq: sp.Expr
    V_eq: sp.Expr
    jacobian: sp.Matrix
    jacobian_eq: sp.Matrix

    @property
    def state(self) -> tuple[sp.Symbol, ...]:
        """The state symbols ``(V, theta, x, y)``."""
        return (self.V, self.theta, self.x, self.y)

    @property
    def parameters(self) -> tuple[sp.Symbol, ...]:
        """The parameter symbols ``(m, g, C_D, C_L)``."""
        return (self.m, self.g, self.C_D, self.C_L)

    def equations(self) -> list[sp.Eq]:
        """Equations 2.1-2.4 as ``sympy.Eq`` objects, for display.

        Returns
        -------
        list of sympy.Eq
            ``m dV/dt = ...``, ``m V dtheta/dt = ...``, ``dx/dt = ...``,
            ``dy/dt = ...`` written as in the report.
        """
        t = sp.Symbol("t")
        d = {s: sp.Derivative(sp.Function(s.name)(t), t) for s in self.state}
        return [
            sp.Eq(self.m * d[self.V], sp.expand(self.m * self.rhs[0])),
            sp.Eq(self.m * self.V * d[self.theta], sp.expand(self.m * self.V * self.rhs[1])),
            sp.Eq(d[self.x], self.rhs[2]),
            sp.Eq(d[self.y], self.rhs[3]),
        ]


def _derive_model() -> SymbolicModel:
    """Write equations 2.1-2.4 and let sympy derive the equilibrium and Jacobian."""
    V = sp.Symbol("V", positive=True)
    theta, x, y = sp.symbols("theta x y", real=True)
    m, g, C_D, C_L = sp.symbols("m g C_D C_L", positive=True)

    # The model is these four lines; everything below is derived from them.
    dV = (-C_D * V**2 - m * g * sp.sin(theta)) / m
    dtheta = (C_L * V**2 - m * g * sp.cos(theta)) / (m * V)
    dx = V * sp.cos(theta)
    dy = V * sp.sin(theta)

    # dtheta/dt = 0 fixes V**2 as a function of theta ...
    (V2,) = sp.solve(sp.numer(sp.together(dtheta)), V**2)
    # ... and dV/dt = 0 on that curve fixes theta.  Dividing by cos(theta) is
    # allowed because V**2 > 0 needs cos(theta) > 0 on the theta nullcline.
    on_nullcline = sp.numer(sp.together(dV)).subs(V**2, V2)
    (theta_eq,) = sp.solve(sp.simplify(on_nullcline / sp.cos(theta)), theta)
    V_eq = sp.simplify(sp.sqrt(V2.subs(theta, theta_eq)))

    jac = sp.Matrix([dV, dtheta]).jacobian([V, theta])
    jac_eq = sp.simplify(jac.subs({V: V_eq, theta: theta_eq}))
    return SymbolicModel(
        V=V, theta=theta, x=x, y=y, m=m, g=g, C_D=C_D, C_L=C_L,
        rhs=sp.Matrix([dV, dtheta, dx, dy]),
        V_squared_on_theta_nullcline=V2,
        theta_eq=theta_eq, V_eq=V_eq, jacobian=jac, jacobian_eq=jac_eq,
    )


#: The report's model and its sympy derivations (built once at import).
MODEL = _derive_model()


# --------------------------------------------------------------------------
# Input checking
# --------------------------------------------------------------------------
def _describe(value: Any) -> str:
    return f"{value!r} (a {type(value).__name__})"


def _check_real(name: str, value: Any, rule: str) -> float:
    """Return ``value`` as a float or raise a ValueError naming ``name``."""
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            hint = ""
        else:
            hint = (
                f"; pass the number itself (e.g. {name}={value}) -- with papermill "
                f"use -p {name} {value}, not -r"
            )
        raise ValueError(f"{name} must be a number {rule}, not the string {value!r}{hint}")
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a number {rule}; got {_describe(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number {rule}; got {number!r}")
    return number


def _check_range(
    name: str,
    value: Any,
    unit: str,
    *,
    above: float | None = None,
    at_least: float | None = None,
) -> float:
    """Check a scalar parameter against an open or closed lower bound."""
    if above is not None:
        rule = f"> {above:g} {unit}".rstrip()
    elif at_least is not None:
        rule = f">= {at_least:g} {unit}".rstrip()
    else:
        rule = f"in {unit}".rstrip() if unit else ""
    rule = f"({rule})" if rule else ""
    number = _check_real(name, value, rule)
    if (above is not None and not number > above) or (
        at_least is not None and not number >= at_least
    ):
        raise ValueError(f"{name} must be {rule[1:-1]}; got {number:g}")
    return number


def _check_initial(name: str, value: Any, unit: str, *, positive: bool) -> np.ndarray:
    """Check an initial value: a number or a 1-D array of numbers."""
    rule = f"> 0 {unit}" if positive else f"in {unit}"
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if isinstance(value, np.ndarray | list | tuple):
        array = np.asarray(value)
        if array.ndim != 1 or array.size == 0:
            raise ValueError(
                f"{name} must be a number or a non-empty 1-D array; got shape {array.shape}"
            )
        if array.dtype.kind not in "iuf":
            raise ValueError(f"{name} must hold numbers ({rule}); got dtype {array.dtype}")
        array = array.astype(float)
        if not np.isfinite(array).all():
            bad = int(np.flatnonzero(~np.isfinite(array))[0])
            raise ValueError(f"{name}[{bad}] must be a finite number ({rule}); got {array[bad]!r}")
        if positive and not (array > 0).all():
            bad = int(np.flatnonzero(~(array > 0))[0])
            raise ValueError(f"{name}[{bad}] must be {rule}; got {array[bad]:g}")
        return array
    if positive:
        return np.asarray(_check_range(name, value, unit, above=0.0))
    return np.asarray(_check_real(name, value, f"({rule})"))


# --------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Glider:
    """Mass, gravity and the lumped coefficients of one glider.

    Parameters
    ----------
    m : float
        Mass [kg], > 0.  The report's Cirrus weighs 390 kg.
    g : float
        Gravitational acceleration [m/s**2], > 0.
    CD : float
        Lumped drag coefficient [kg/m], >= 0 (drag force = CD * V**2 [N]).
    CL : float
        Lumped lift coefficient [kg/m], > 0 (lift force = CL * V**2 [N]).

    Raises
    ------
    ValueError
        If any value is not a finite real number in its range; the message
        names the parameter and the range.
    """

    m: float = 390.0
    g: float = 9.81
    CD: float = 0.04
    CL: float = 1.48

    def __post_init__(self) -> None:
        checked = {
            "m": _check_range("m", self.m, "kg", above=0.0),
            "g": _check_range("g", self.g, "m/s**2", above=0.0),
            "CD": _check_range("CD", self.CD, "kg/m", at_least=0.0),
            "CL": _check_range("CL", self.CL, "kg/m", above=0.0),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @property
    def values(self) -> tuple[float, float, float, float]:
        """``(m, g, CD, CL)`` in the order of :attr:`SymbolicModel.parameters`."""
        return (self.m, self.g, self.CD, self.CL)

    @property
    def lift_to_drag(self) -> float:
        """The lift-to-drag ratio CL/CD [-] (inf for a drag-free glider)."""
        return self.CL / self.CD if self.CD > 0 else math.inf


# --------------------------------------------------------------------------
# Numeric functions generated from the symbolic model
# --------------------------------------------------------------------------
def _stage_lines(V: str, theta: str, out: str) -> list[str]:
    """Python source setting ``d{out}_V`` ... ``d{out}_y`` at the state (V, theta).

    The right-hand side is printed by sympy with ``sin(theta)`` and
    ``cos(theta)`` replaced by names computed once; nothing else is
    rearranged, so scalar and array code do the same arithmetic in the same
    order and give the same bits.
    """
    # The names sort after m, so sympy prints g*m*theta_cos = (g*m)*cos, as
    # the report's m*g*np.cos(theta) rounds.
    V_s, theta_s, sin_s, cos_s = sp.symbols(f"{V} {theta} theta_sin theta_cos")
    subs = {sp.sin(MODEL.theta): sin_s, sp.cos(MODEL.theta): cos_s}
    lines = [f"theta_sin = sin({theta})", f"theta_cos = cos({theta})"]
    printer = _SourcePrinter()
    for name, expr in zip(("V", "theta", "x", "y"), MODEL.rhs, strict=True):
        printed = printer.doprint(expr.subs(subs).subs({MODEL.V: V_s, MODEL.theta: theta_s}))
        lines.append(f"d{out}_{name} = {printed}")
    return lines


class _SourcePrinter(PythonCodePrinter):
    """Python printer that writes a square as a product.

    ``V*V`` is correctly rounded like ``V**2`` (numpy squares that way too)
    but is several times faster on Python floats.
    """

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        if expr.exp == 2:
            base = self.parenthesize(expr.base, PRECEDENCE["Mul"])
            return f"({base}*{base})"
        return super()._print_Pow(expr, rational=rational)


_SCALAR_TEMPLATE = """
def stepper(V, theta, x, y, dt, n, every, m, g, C_D, C_L):
    sin = math.sin
    cos = math.cos
    INF = math.inf
    steps = [0]
    Vs = array("d", [V])
    thetas = array("d", [theta])
    xs = array("d", [x])
    ys = array("d", [y])
    keep_step = steps.append
    keep_V = Vs.append
    keep_theta = thetas.append
    keep_x = xs.append
    keep_y = ys.append
    status = 0
    V_new = V
    i = done = 0
    try:
        for i in range(1, n + 1):
{body}
            if not (0.0 < V_new < INF) or theta_new - theta_new != 0.0:
                status = 2 if V_new != V_new or V_new > 0.0 else 1
                break
            V = V_new
            theta = theta_new
            x = x_new
            y = y_new
{store}
        else:
            done = n
    except OverflowError:
        status = 2
        V_new = INF
    if status:
        done = i - 1
    if every == 1:
        steps = None
    elif steps[-1] != done:
        keep_step(done)
        keep_V(V)
        keep_theta(theta)
        keep_x(x)
        keep_y(y)
    return steps, Vs, thetas, xs, ys, status, V_new
"""

_STORE_EVERY_STEP = """
keep_V(V)
keep_theta(theta)
keep_x(x)
keep_y(y)
"""

_STORE_EVERY_K = """
if i % every == 0:
    keep_step(i)
    keep_V(V)
    keep_theta(theta)
    keep_x(x)
    keep_y(y)
"""

_BATCH_TEMPLATE = """
def stepper(V, theta, x, y, dt, n, every, m, g, C_D, C_L, V_hold, theta_hold, store):
    sin = np.sin
    cos = np.cos
    alive = np.ones(V.shape, dtype=bool)
    stop_step = np.full(V.shape, n)
    stop_status = np.zeros(V.shape, dtype=np.int8)
    V_bad = np.zeros(V.shape)
    final = [V.copy(), theta.copy(), x.copy(), y.copy()]
    store(0, V, theta, x, y)
    for i in range(1, n + 1):
        stage_ok = True
{body}
        ok = stage_ok & (V_new > 0.0) & (V_new < np.inf) & (theta_new - theta_new == 0.0)
        if not ok.all():
            newly = alive & ~ok
            if newly.any():
                stop_step[newly] = i - 1
                stalled = (V_new <= 0.0) | ~(stage_ok & newly)
                stop_status[newly] = np.where(stalled[newly], 1, 2)
{bad}
                V_bad[newly] = V_reported[newly]
                for keep, now in zip(final, (V, theta, x, y)):
                    keep[newly] = now[newly]
                alive &= ~newly
            # A stopped flight is parked at the steady glide, a fixed point,
            # so it causes no floating-point trouble while the others fly on.
            V_new = np.where(ok, V_new, V_hold)
            theta_new = np.where(ok, theta_new, theta_hold)
        V = V_new
        theta = theta_new
        x = x_new
        y = y_new
        if i % every == 0 or i == n:
            store(i, V, theta, x, y)
    for keep, now in zip(final, (V, theta, x, y)):
        keep[alive] = now[alive]
    return stop_step, stop_status, V_bad, final
"""


def _update_lines(method: str, batch: bool) -> list[str]:
    """Source for one Euler or RK4 step from (V, theta, x, y) to ``*_new``."""
    lines = _stage_lines("V", "theta", "1")
    if method == "euler":
        return lines + [f"{q}_new = {q} + dt*d1_{q}" for q in ("V", "theta", "x", "y")]
    for stage, (prev, frac) in enumerate((("1", "0.5*dt"), ("2", "0.5*dt"), ("3", "dt")), 2):
        V_k, theta_k = f"V_{stage}", f"theta_{stage}"
        lines += [f"{V_k} = V + {frac}*d{prev}_V", f"{theta_k} = theta + {frac}*d{prev}_theta"]
        # A stage at V <= 0 is outside the model (theta' divides by V): a stall.
        if batch:
            lines.append(f"stage_ok = stage_ok & ({V_k} > 0.0)")
        else:
            lines.append(f"if not {V_k} > 0.0: V_new = {V_k}; status = 1; break")
        lines += _stage_lines(V_k, theta_k, str(stage))
    return lines + [
        f"{q}_new = {q} + dt/6*(d1_{q} + 2*d2_{q} + 2*d3_{q} + d4_{q})"
        for q in ("V", "theta", "x", "y")
    ]


def _indent(lines: str | list[str], width: int) -> str:
    if isinstance(lines, str):
        lines = lines.strip("\n").splitlines()
    return "\n".join(" " * width + line for line in lines)


@cache
def _stepper(method: str, batch: bool, every_step: bool = True) -> Callable[..., Any]:
    """Compile the fixed-step loop for ``method`` from the sympy right-hand side.

    The scalar loop works on Python floats (numpy scalars are several times
    slower); the batch loop applies the same printed expressions to arrays.
    ``every_step`` drops the sampling test from the scalar loop when every
    step is stored.
    """
    if batch:
        # The speed a stop message reports: the first stage that left V > 0.
        bad = "V_reported = V_new"
        if method == "rk4":
            bad = "V_reported = " + "".join(
                f"np.where(V_{k} <= 0.0, V_{k}, " for k in (2, 3, 4)) + "V_new)))"
        source = _BATCH_TEMPLATE.format(
            body=_indent(_update_lines(method, batch), 8), bad=_indent(bad, 16)
        )
    else:
        store = _STORE_EVERY_STEP if every_step else _STORE_EVERY_K
        source = _SCALAR_TEMPLATE.format(
            body=_indent(_update_lines(method, batch), 12), store=_indent(store, 12)
        )
    namespace: dict[str, Any] = {"math": math, "np": np, "array": array}
    name = f"<glider_helpers {method} {'batch' if batch else 'scalar'} stepper>"
    # The source is generated here from the sympy model, never from input.
    exec(compile(source, name, "exec"), namespace)  # noqa: S102
    return namespace["stepper"]


@cache
def _rhs_numpy() -> Callable[..., Any]:
    return sp.lambdify((*MODEL.state[:2], *MODEL.parameters), list(MODEL.rhs), "numpy")


@cache
def _rhs_math() -> Callable[..., Any]:
    return sp.lambdify((*MODEL.state[:2], *MODEL.parameters), list(MODEL.rhs), "math")


@cache
def _equilibrium_numeric() -> Callable[..., Any]:
    return sp.lambdify(MODEL.parameters, (MODEL.V_eq, MODEL.theta_eq), "math")


@cache
def _jacobian_numeric() -> Callable[..., Any]:
    return sp.lambdify((*MODEL.state[:2], *MODEL.parameters), MODEL.jacobian, "numpy")


def rhs(glider: Glider, V: Any, theta: Any) -> tuple[Any, Any, Any, Any]:
    """Evaluate the right-hand side of equations 2.1-2.4.

    Parameters
    ----------
    glider : Glider
        Parameters.
    V : float or numpy.ndarray
        Speed [m/s], > 0.
    theta : float or numpy.ndarray
        Flight-path angle [rad].

    Returns
    -------
    tuple
        ``(dV/dt [m/s**2], dtheta/dt [rad/s], dx/dt [m/s], dy/dt [m/s])``.
    """
    return tuple(_rhs_numpy()(V, theta, *glider.values))


def equilibrium(glider: Glider) -> tuple[float, float]:
    """The steady glide: equations 4.1 and 4.2 as derived by sympy.

    Parameters
    ----------
    glider : Glider
        Parameters.

    Returns
    -------
    V_eq : float
        Equilibrium speed [m/s], ``sqrt(m g) / (CD**2 + CL**2)**(1/4)``.
    theta_eq : float
        Equilibrium flight-path angle [rad], ``-atan(CD/CL)``.
    """
    V_eq, theta_eq = _equilibrium_numeric()(*glider.values)
    return float(V_eq), float(theta_eq)


def jacobian(glider: Glider, V: float | None = None, theta: float | None = None) -> np.ndarray:
    """The 2x2 Jacobian of (dV/dt, dtheta/dt) in (V, theta), by default at the equilibrium.

    Parameters
    ----------
    glider : Glider
        Parameters.
    V, theta : float, optional
        The state [m/s, rad] to evaluate it at; the equilibrium when omitted.

    Returns
    -------
    numpy.ndarray
        ``[[dV'/dV [1/s], dV'/dtheta [m/s**2/rad]],
        [dtheta'/dV [rad/m], dtheta'/dtheta [1/s]]]``.
    """
    V_eq, theta_eq = equilibrium(glider)
    V = V_eq if V is None else V
    theta = theta_eq if theta is None else theta
    return np.asarray(_jacobian_numeric()(V, theta, *glider.values), dtype=float)


def eigenvalues(glider: Glider) -> np.ndarray:
    """Eigenvalues of :func:`jacobian` [1/s], positive imaginary part first.

    Parameters
    ----------
    glider : Glider
        Parameters.

    Returns
    -------
    numpy.ndarray
        Two complex numbers.  For the report's gliders they are a complex pair
        (a stable spiral); a real pair comes back sorted by decreasing value.
    """
    lam = np.linalg.eigvals(jacobian(glider)).astype(complex)
    return np.array(sorted(lam, key=lambda z: (-z.imag, -z.real)))


def phugoid_period(glider: Glider) -> float:
    """Period 2 pi / Im(lambda) [s] of the linearised oscillation (the phugoid).

    Parameters
    ----------
    glider : Glider
        Parameters.

    Returns
    -------
    float
        The period [s]; ``inf`` when the eigenvalues are real (no oscillation).
    """
    omega = eigenvalues(glider)[0].imag
    return 2 * math.pi / omega if omega > 0 else math.inf


def damping_ratio(glider: Glider) -> float:
    """Damping ratio -Re(lambda)/|lambda| [-] of the linearised oscillation.

    Parameters
    ----------
    glider : Glider
        Parameters.

    Returns
    -------
    float
        Between 0 (undamped) and 1 (critically damped) for a complex pair.
    """
    lam = eigenvalues(glider)[0]
    return float(-lam.real / abs(lam))


# --------------------------------------------------------------------------
# Flights
# --------------------------------------------------------------------------
@dataclasses.dataclass
class Flight:
    """One flight, or a batch of flights advanced together.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times [s], shape ``(n_samples,)``.
    V, theta, x, y : numpy.ndarray
        Speed [m/s], flight-path angle [rad, never wrapped], horizontal
        position [m], height [m].  Shape ``(n_samples,)`` for one flight; for a
        batch ``(n_samples, batch)`` masked arrays, masked after a flight
        stopped (the data underneath holds its last valid state).
    status : str or numpy.ndarray of str
        ``"ok"``, ``"stalled"`` (the next step would take V to <= 0) or
        ``"diverged"`` (a non-finite state); one per flight in a batch.
    message : str or list of str
        What happened, in words, with a hint when the flight stopped early.
    glider : Glider
        The parameters it ran with.
    V0, theta0, x0, y0 : float or numpy.ndarray
        Initial state [m/s, rad, m, m].
    t_end : float
        Requested end time [s].
    dt : float or None
        Fixed step [s]; None for the adaptive reference.
    method : str
        ``"euler"``, ``"rk4"`` or ``"dop853"`` (the reference).
    sample_every : int or None
        Every how many steps a sample was stored (None: start and end only).
    steps : int or numpy.ndarray
        Steps taken (per flight in a batch).
    rhs_evaluations : int
        Right-hand-side evaluations the flight cost (per flight).
    dense : callable or None
        For the reference: ``dense(t)`` returns the state at any t [s].
    final : numpy.ndarray
        Last valid state ``(V, theta, x, y)``, shape (4,) or (4, batch).
    """

    t: np.ndarray
    V: np.ndarray
    theta: np.ndarray
    x: np.ndarray
    y: np.ndarray
    status: Any
    message: Any
    glider: Glider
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

    @property
    def is_batch(self) -> bool:
        """True when the flight holds several flights (2-D arrays)."""
        return np.ndim(self.V) == 2

    @property
    def ok(self) -> bool:
        """True when every flight reached ``t_end``."""
        return bool(np.all(np.asarray(self.status) == "ok"))

    @property
    def t_stop(self) -> Any:
        """Time of the last valid state [s] (per flight in a batch)."""
        if self.dt is None:
            return float(self.t[-1])
        return self.steps * self.dt

    def member(self, index: int) -> Flight:
        """Flight ``index`` of a batch, as a separate run would have returned it.

        Parameters
        ----------
        index : int
            Position in the batch.

        Returns
        -------
        Flight
            Plain 1-D arrays ending at that flight's last valid state.
        """
        if not self.is_batch:
            raise ValueError("member() needs a batch flight (V0 and theta0 given as arrays)")
        steps = int(self.steps[index])
        every = self.sample_every
        stored_steps = np.rint(self.t / self.dt).astype(int)
        on_grid = stored_steps <= steps
        arrays = [np.ma.getdata(a)[on_grid, index] for a in (self.V, self.theta, self.x, self.y)]
        t = self.t[on_grid]
        if stored_steps[on_grid][-1] != steps:
            t = np.append(t, steps * self.dt)
            arrays = [np.append(a, f) for a, f in zip(arrays, self.final[:, index], strict=True)]
        return Flight(
            t, *arrays, status=str(self.status[index]), message=self.message[index],
            glider=self.glider, V0=float(self.V0[index]), theta0=float(self.theta0[index]),
            t_end=self.t_end, dt=self.dt, method=self.method, x0=float(self.x0[index]),
            y0=float(self.y0[index]), sample_every=every, steps=steps,
            rhs_evaluations=steps * EVALUATIONS_PER_STEP[self.method],
            final=self.final[:, index].copy(),
        )


def _stop_message(code: int, method: str, t_stop: float, dt: float, V_bad: float) -> str:
    if code == 0:
        return "ok: reached t_end"
    if code == 1:
        return (
            f"stalled at t = {t_stop:.6g} s: the next {method} step (dt = {dt:.6g} s) would "
            f"take the speed to V = {V_bad:.3g} m/s <= 0, where the model is singular "
            "(dtheta/dt divides by V). The arrays end at the last valid step. Near zero speed "
            "the exact path turns over very fast: use a smaller dt, or gh.reference(), whose "
            "adaptive step follows the turn."
        )
    return (
        f"diverged at t = {t_stop:.6g} s: the next {method} step (dt = {dt:.6g} s) gives a "
        "non-finite state. The arrays end at the last valid step; use a smaller dt."
    )


def _check_time(t_end: Any, dt: Any) -> tuple[float, float, int]:
    t_end = _check_range("t_end", t_end, "s", above=0.0)
    dt = _check_range("dt", dt, "s", above=0.0)
    if dt > t_end:
        raise ValueError(f"dt must be in (0, t_end] = (0, {t_end:g}] s; got {dt:g}")
    return t_end, dt, round(t_end / dt)


def simulate(
    glider: Glider,
    V0: Any,
    theta0: Any,
    t_end: float,
    dt: float,
    method: str = "euler",
    x0: Any = 0.0,
    y0: Any = 0.0,
    *,
    sample_every: int | None = 1,
) -> Flight:
    """Fly the glider with a fixed-step integrator.

    ``method="euler"`` is explicit Euler exactly as in the report's Appendix C
    (all four derivatives from the old state, then ``X + dt*dXdt``, with
    ``n = round(t_end/dt)`` steps); ``method="rk4"`` is classical fourth-order
    Runge-Kutta.  A flight whose next step would leave ``V <= 0`` stops at the
    last valid step with status ``"stalled"``; a non-finite state stops it with
    ``"diverged"``.  Nothing is wrapped: a loop takes theta past pi.

    Parameters
    ----------
    glider : Glider
        Parameters.
    V0 : float or array_like
        Initial speed [m/s], > 0.  A 1-D array flies a batch.
    theta0 : float or array_like
        Initial flight-path angle [rad]; broadcast against ``V0``.
    t_end : float
        End time [s], > 0.
    dt : float
        Step [s], in (0, t_end].
    method : {"euler", "rk4"}
        Integrator.
    x0, y0 : float or array_like
        Initial position [m].
    sample_every : int or None, optional
        Store every k-th step (and the last); None stores only the initial and
        final states.  Use it to keep big batches within memory.

    Returns
    -------
    Flight
        Times [s] ``t = i*dt`` and the state at the stored steps.

    Raises
    ------
    ValueError
        For a bad parameter (named, with its accepted range), or when the
        stored arrays would need more than about 1 GiB.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")
    t_end, dt, n = _check_time(t_end, dt)
    if sample_every is None:
        every = max(n, 1)
    else:
        every = int(_check_range("sample_every", sample_every, "steps", at_least=1))
        if every != sample_every:
            raise ValueError(f"sample_every must be a whole number of steps; got {sample_every!r}")
    V0_a = _check_initial("V0", V0, "m/s", positive=True)
    theta0_a = _check_initial("theta0", theta0, "rad", positive=False)
    x0_a = _check_initial("x0", x0, "m", positive=False)
    y0_a = _check_initial("y0", y0, "m", positive=False)
    try:
        V0_a, theta0_a, x0_a, y0_a = np.broadcast_arrays(V0_a, theta0_a, x0_a, y0_a)
    except ValueError:
        raise ValueError(
            f"V0, theta0, x0 and y0 must be numbers or 1-D arrays of equal length; "
            f"got lengths {[np.size(a) for a in (V0, theta0, x0, y0)]}"
        ) from None
    batch = V0_a.ndim == 1
    n_samples = n // every + 1 + (n % every != 0)
    width = V0_a.shape[0] if batch else 1
    needed = n_samples * (4 * width + 1) * 8
    if needed > MAX_STORAGE_BYTES:
        raise ValueError(
            f"t_end/dt = {n} steps for {width} flight(s) would need {needed / 2**30:.3g} GiB "
            f"of stored arrays (limit {MAX_STORAGE_BYTES / 2**30:.0f} GiB): use a larger dt, "
            "fewer flights, or sample_every=k to keep every k-th step (None: the final state only)"
        )
    evals_per_step = EVALUATIONS_PER_STEP[method]
    common = dict(glider=glider, t_end=t_end, dt=dt, method=method,
                  sample_every=sample_every)
    if not batch:
        steps, Vs, thetas, xs, ys, code, V_bad = _stepper(method, False, every == 1)(
            float(V0_a), float(theta0_a), float(x0_a), float(y0_a), dt, n, every, *glider.values
        )
        arrays = [np.frombuffer(a, dtype=float) for a in (Vs, thetas, xs, ys)]
        steps = np.arange(arrays[0].size) if steps is None else np.asarray(steps)
        done = int(steps[-1])
        return Flight(
            steps * dt, *arrays, status=STATUSES[code],
            message=_stop_message(code, method, done * dt, dt, V_bad),
            V0=float(V0_a), theta0=float(theta0_a), x0=float(x0_a), y0=float(y0_a),
            steps=done, rhs_evaluations=done * evals_per_step,
            final=np.array([a[-1] for a in arrays]), **common,
        )

    stored_steps = np.unique(np.r_[np.arange(0, n + 1, every), n])
    store_arrays = np.empty((4, stored_steps.size, width))
    row_of = {int(s): r for r, s in enumerate(stored_steps)}

    def store(i: int, *state: np.ndarray) -> None:
        r = row_of[i]
        for k, values in enumerate(state):
            store_arrays[k, r] = values

    with np.errstate(all="ignore"):
        stop_step, stop_code, V_bad, final = _stepper(method, True)(
            V0_a.copy(), theta0_a.copy(), x0_a.copy(), y0_a.copy(), dt, n, every,
            *glider.values, *equilibrium(glider), store,
        )
    mask = np.ma.nomask
    if (stop_code != 0).any():
        mask = stored_steps[:, None] > stop_step[None, :]
        for k in range(4):
            store_arrays[k] = np.where(mask, final[k][None, :], store_arrays[k])
    arrays = [np.ma.MaskedArray(store_arrays[k], mask=mask) for k in range(4)]
    messages = [
        _stop_message(int(c), method, int(s) * dt, dt, float(vb))
        for c, s, vb in zip(stop_code, stop_step, V_bad, strict=True)
    ]
    return Flight(
        stored_steps * dt, *arrays, status=np.asarray(STATUSES)[stop_code], message=messages,
        V0=V0_a.copy(), theta0=theta0_a.copy(), x0=x0_a.copy(), y0=y0_a.copy(),
        steps=stop_step, rhs_evaluations=int(n * evals_per_step), final=np.array(final),
        **common,
    )


class _ZeroSpeed(Exception):
    """Raised by the reference right-hand side when asked to evaluate V == 0."""


def reference(
    glider: Glider,
    V0: float,
    theta0: float,
    t_end: float,
    *,
    x0: float = 0.0,
    y0: float = 0.0,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    dt: float | None = None,
) -> Flight:
    """The converged flight: scipy's DOP853 at tight tolerance, with dense output.

    This is the independent solution every reproduced number is compared
    against.  It stops with status ``"stalled"`` (a terminal solve_ivp event)
    only if the speed really reaches zero.

    Parameters
    ----------
    glider : Glider
        Parameters.
    V0 : float
        Initial speed [m/s], > 0.
    theta0 : float
        Initial flight-path angle [rad].
    t_end : float
        End time [s], > 0.
    x0, y0 : float, optional
        Initial position [m].
    rtol, atol : float, optional
        solve_ivp's relative and absolute tolerances.
    dt : float, optional
        Sample the result every ``dt`` seconds (from the dense output) instead
        of at the solver's own steps.

    Returns
    -------
    Flight
        With ``method="dop853"``, ``dt=None`` and ``dense(t)`` giving the state
        ``(V, theta, x, y)`` at any time in the flight.
    """
    t_end = _check_range("t_end", t_end, "s", above=0.0)
    V0 = float(_check_initial("V0", V0, "m/s", positive=True))
    theta0 = float(_check_initial("theta0", theta0, "rad", positive=False))
    x0 = float(_check_initial("x0", x0, "m", positive=False))
    y0 = float(_check_initial("y0", y0, "m", positive=False))
    rtol = _check_range("rtol", rtol, "", above=0.0)
    atol = _check_range("atol", atol, "", above=0.0)
    if dt is not None:
        _check_time(t_end, dt)
    f = _rhs_math()
    params = glider.values

    def fun(_t: float, state: np.ndarray) -> list[float]:
        V, theta = state[0], state[1]
        if V == 0.0:
            raise _ZeroSpeed
        return f(float(V), float(theta), *params)

    def speed(_t: float, state: np.ndarray) -> float:
        return float(state[0])

    speed.terminal = True
    speed.direction = -1
    t_eval = None if dt is None else np.arange(round(t_end / dt) + 1) * dt
    common = dict(glider=glider, V0=V0, theta0=theta0, x0=x0, y0=y0, t_end=t_end,
                  dt=None, method="dop853", sample_every=None)
    try:
        sol = solve_ivp(fun, (0.0, t_end), [V0, theta0, x0, y0], method="DOP853",
                        rtol=rtol, atol=atol, dense_output=True, events=speed, t_eval=t_eval)
    except _ZeroSpeed:
        return Flight(np.zeros(1), *np.array([[V0], [theta0], [x0], [y0]]), status="stalled",
                      message="stalled: the solver evaluated the model at V = 0 exactly",
                      **common)
    t, states = sol.t, sol.y
    if sol.status == 1:
        status = "stalled"
        t_stall = float(sol.t_events[0][0])
        t, states = np.append(t, t_stall), np.column_stack([states, sol.y_events[0][0]])
        message = (f"stalled at t = {t_stall:.6g} s: the speed reaches zero, where the "
                   "model is singular (dtheta/dt divides by V)")
    elif sol.status == 0:
        status, message = "ok", "ok: reached t_end"
    else:
        status, message = "diverged", f"diverged: solve_ivp failed ({sol.message})"
    return Flight(t, *states, status=status, message=message, steps=int(sol.t.size - 1),
                  rhs_evaluations=int(sol.nfev), dense=sol.sol, final=states[:, -1].copy(),
                  **common)


class FrozenSolution(NamedTuple):
    """Solution of one equation with the other variable frozen.

    Attributes
    ----------
    t : numpy.ndarray
        Times [s].
    values : numpy.ndarray
        The evolving variable [m/s or rad].
    status : str
        ``"ok"``, or ``"stalled"`` when the speed reached zero (the arrays end
        at the last valid step).
    message : str
        What happened, in words.
    """

    t: np.ndarray
    values: np.ndarray
    status: str
    message: str


@cache
def _frozen_rhs(variable: str) -> Callable[..., float]:
    """Equation 2.1 (``"V"``) or 2.2 (``"theta"``) as f(evolving, held, m, g, C_D, C_L)."""
    evolving = getattr(MODEL, variable)
    held = MODEL.theta if variable == "V" else MODEL.V
    row = 0 if variable == "V" else 1
    return sp.lambdify((evolving, held, *MODEL.parameters), MODEL.rhs[row], "math")


def frozen_equation(
    glider: Glider,
    variable: str,
    initial: float,
    frozen: float,
    t_end: float,
    dt: float | None = None,
) -> FrozenSolution:
    """Solve one of equations 2.1/2.2 alone, the other variable held fixed.

    This is the report's step-size experiment (Section 3.1, Appendices A and
    B): ``variable="theta"`` integrates equation 2.2 at constant V,
    ``variable="V"`` equation 2.1 at constant theta.  The single equation is
    taken from :data:`MODEL` by substituting the frozen value.

    Parameters
    ----------
    glider : Glider
        Parameters.
    variable : {"V", "theta"}
        The variable that evolves.
    initial : float
        Its initial value [m/s or rad].
    frozen : float
        The value of the other variable [rad or m/s].
    t_end : float
        End time [s].
    dt : float, optional
        Explicit Euler with this step [s] (the report's update, with
        ``round(t_end/dt)`` steps); None for the converged DOP853 solution
        sampled every second.

    Returns
    -------
    FrozenSolution
        ``(t [s], values, status, message)``; a speed that reaches zero ends
        the solution with status ``"stalled"``.
    """
    if variable not in ("V", "theta"):
        raise ValueError(f"variable must be 'V' or 'theta'; got {variable!r}")
    t_end = _check_range("t_end", t_end, "s", above=0.0)
    if variable == "theta":
        initial = float(_check_initial("theta0", initial, "rad", positive=False))
        frozen = float(_check_initial("V", frozen, "m/s", positive=True))
    else:
        initial = float(_check_initial("V0", initial, "m/s", positive=True))
        frozen = float(_check_initial("theta", frozen, "rad", positive=False))
    f = _frozen_rhs(variable)
    params = (frozen, *glider.values)
    # Only the speed can leave the model (theta is unbounded, V must stay > 0).
    lowest = 0.0 if variable == "V" else -math.inf
    if dt is None:
        def speed(_t: float, u: np.ndarray) -> float:
            return float(u[0]) if variable == "V" else 1.0

        speed.terminal = True
        sol = solve_ivp(lambda _t, u: [f(float(u[0]), *params)], (0.0, t_end), [initial],
                        method="DOP853", rtol=1e-12, atol=1e-12, events=speed,
                        t_eval=np.arange(math.floor(t_end) + 1.0))
        if sol.status == 1:
            t_zero = float(sol.t_events[0][0])
            return FrozenSolution(np.append(sol.t, t_zero), np.append(sol.y[0], 0.0), "stalled",
                                  f"stalled: the speed reaches zero at t = {t_zero:.6g} s")
        return FrozenSolution(sol.t, sol.y[0], "ok", "ok: reached t_end")
    _, dt, n = _check_time(t_end, dt)
    values = np.empty(n + 1)
    values[0] = u = initial
    for i in range(1, n + 1):
        u_new = u + dt * f(u, *params)
        if not u_new > lowest:
            return FrozenSolution(
                np.arange(i) * dt, values[:i], "stalled",
                f"stalled at t = {(i - 1) * dt:.6g} s: the next Euler step (dt = {dt:.6g} s) "
                f"would take the speed to {u_new:.3g} m/s <= 0",
            )
        values[i] = u = u_new
    return FrozenSolution(np.arange(n + 1) * dt, values, "ok", "ok: reached t_end")


# --------------------------------------------------------------------------
# Physical coefficients and a drag polar (the report's Chapter 6 refinement)
# --------------------------------------------------------------------------
#: Sea-level air density of the ISA [kg/m**3].
RHO_SEA_LEVEL = 1.225


def lumped(coefficient: Any, rho: float = RHO_SEA_LEVEL, wing_area: float = 10.0) -> Any:
    """A dimensionless lift or drag coefficient as the report's lumped one [kg/m].

    The report writes a force as ``C V**2``; aerodynamics as ``1/2 rho S c V**2``,
    so ``C = 1/2 rho S c``.

    Parameters
    ----------
    coefficient : float or numpy.ndarray
        Dimensionless coefficient c [-].
    rho : float, optional
        Air density [kg/m**3].
    wing_area : float, optional
        Wing area S [m**2] (Table 2.1: 10 m**2).

    Returns
    -------
    float or numpy.ndarray
        ``1/2 rho S c`` [kg/m].
    """
    rho = _check_range("rho", rho, "kg/m**3", above=0.0)
    wing_area = _check_range("wing_area", wing_area, "m**2", above=0.0)
    return 0.5 * rho * wing_area * np.asarray(coefficient, dtype=float)[()]


@dataclasses.dataclass(frozen=True)
class DragPolar:
    """Parabolic drag polar ``c_D = c_D0 + c_L**2 / (pi e AR)`` (dimensionless).

    Parameters
    ----------
    CD0 : float
        Zero-lift drag coefficient [-], > 0.
    e : float
        Oswald efficiency factor [-], in (0, 1].
    AR : float
        Aspect ratio [-], > 0 (Table 2.1: 22.5).
    """

    CD0: float
    e: float
    AR: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "CD0", _check_range("CD0", self.CD0, "", above=0.0))
        e = _check_range("e", self.e, "", above=0.0)
        if e > 1.0:
            raise ValueError(f"e must be in (0, 1]; got {e:g}")
        object.__setattr__(self, "e", e)
        object.__setattr__(self, "AR", _check_range("AR", self.AR, "", above=0.0))

    @classmethod
    def with_best_glide(cls, best_glide: float, e: float, AR: float) -> DragPolar:
        """The polar whose maximum lift-to-drag ratio is ``best_glide``.

        Parameters
        ----------
        best_glide : float
            Maximum L/D [-], > 0.
        e, AR : float
            Oswald factor and aspect ratio [-].

        Returns
        -------
        DragPolar
            With ``c_D0 = pi e AR / (4 best_glide**2)``.
        """
        best_glide = _check_range("best_glide", best_glide, "", above=0.0)
        return cls(math.pi * e * AR / (4 * best_glide**2), e, AR)

    @property
    def induced_factor(self) -> float:
        """``k = 1 / (pi e AR)`` [-]."""
        return 1.0 / (math.pi * self.e * self.AR)

    def CD(self, CL: Any) -> Any:
        """Drag coefficient [-] at lift coefficient ``CL`` [-]."""
        return self.CD0 + self.induced_factor * np.asarray(CL, dtype=float) ** 2

    def lift_to_drag(self, CL: Any) -> Any:
        """Lift-to-drag ratio ``CL / CD`` [-]."""
        return np.asarray(CL, dtype=float) / self.CD(CL)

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
    """A glider described physically: drag polar, mass, gravity, air, wing area.

    Holding a trim (a fixed c_L) turns it into the report's model with lumped
    coefficients ``C = 1/2 rho S c`` (:meth:`glider`).

    Parameters
    ----------
    polar : DragPolar
        Dimensionless drag polar.
    m : float
        Mass [kg], > 0.
    g : float
        Gravitational acceleration [m/s**2], > 0.
    rho : float
        Air density [kg/m**3], > 0.
    wing_area : float
        Wing area S [m**2], > 0 (Table 2.1: 10 m**2).
    """

    polar: DragPolar
    m: float = 390.0
    g: float = 9.81
    rho: float = RHO_SEA_LEVEL
    wing_area: float = 10.0

    def __post_init__(self) -> None:
        if not isinstance(self.polar, DragPolar):
            raise ValueError(f"polar must be a DragPolar; got {_describe(self.polar)}")
        for name, unit in (("m", "kg"), ("g", "m/s**2"), ("rho", "kg/m**3"), ("wing_area", "m**2")):
            object.__setattr__(self, name, _check_range(name, getattr(self, name), unit, above=0.0))

    def glider(self, CL: float) -> Glider:
        """The report's glider at trim ``CL``.

        Parameters
        ----------
        CL : float
            Trimmed (dimensionless) lift coefficient [-], > 0.

        Returns
        -------
        Glider
            With ``CL = 1/2 rho S c_L`` and ``CD = 1/2 rho S c_D(c_L)`` [kg/m].
        """
        CL = _check_range("CL", CL, "(dimensionless)", above=0.0)
        return Glider(m=self.m, g=self.g,
                      CD=float(lumped(self.polar.CD(CL), self.rho, self.wing_area)),
                      CL=float(lumped(CL, self.rho, self.wing_area)))

    def speed_polar(self, CL: Any) -> SpeedPolar:
        """Sink rate against airspeed of the steady glide, trim by trim.

        Each trim is the model's equilibrium (:func:`equilibrium`, from sympy);
        the sink rate is ``-V_eq sin(theta_eq)``.

        Parameters
        ----------
        CL : array_like
            Trimmed lift coefficients [-].

        Returns
        -------
        SpeedPolar
        """
        V, sink, ratio = [], [], []
        for c in np.atleast_1d(np.asarray(CL, dtype=float)):
            glider = self.glider(float(c))
            V_eq, theta_eq = equilibrium(glider)
            V.append(V_eq)
            sink.append(-V_eq * math.sin(theta_eq))
            ratio.append(glider.lift_to_drag)
        return SpeedPolar(np.array(V), np.array(sink), np.array(ratio))

    def trim_for_speed(self, V: float) -> float:
        """The trimmed lift coefficient whose steady glide flies at airspeed ``V``.

        Parameters
        ----------
        V : float
            Airspeed [m/s], > 0.

        Returns
        -------
        float
            c_L [-], found by root finding on the model's equilibrium speed.
        """
        V = _check_range("V", V, "m/s", above=0.0)

        def excess(c: float) -> float:
            return self.speed_polar([c]).V[0] - V

        low, high = 1e-4, 10.0
        if not excess(low) > 0 > excess(high):
            raise ValueError(
                f"V must be a steady-glide speed for c_L in [{low:g}, {high:g}]; got {V:g}"
            )
        return float(brentq(excess, low, high, xtol=1e-14))


class Touchdown(NamedTuple):
    """Where a flight meets the ground y = 0: time [s], range [m], speed [m/s]."""

    t: float
    x: float
    V: float


def touchdown(flight: Flight, ground: float = 0.0) -> Touchdown:
    """The first crossing of the height ``ground`` from above, interpolated.

    For the reference the crossing is the root of y(t) of its dense output;
    for a fixed-step flight, linear interpolation between the two samples
    around it (exact for a straight glide).

    Parameters
    ----------
    flight : Flight
        A single flight that starts above ``ground``.
    ground : float, optional
        Height of the ground [m].

    Returns
    -------
    Touchdown

    Raises
    ------
    ValueError
        If the flight does not reach the ground.
    """
    if flight.is_batch:
        raise ValueError("touchdown needs a single flight; use flight.member(i)")
    y = np.asarray(flight.y) - ground
    below = np.flatnonzero(y <= 0)
    if y[0] <= 0:
        raise ValueError(f"the flight starts at y = {flight.y[0]:g} m, not above the ground")
    if below.size == 0:
        raise ValueError(
            f"the flight ends at y = {flight.y[-1]:.4g} m, above the ground at {ground:g} m: "
            "fly longer (t_end)"
        )
    k = int(below[0])
    t0, t1 = float(flight.t[k - 1]), float(flight.t[k])
    if flight.dense is not None:
        dense = flight.dense
        t_hit = t1 if y[k] == 0 else brentq(lambda t: dense(t)[3] - ground, t0, t1, xtol=1e-12)
        V_hit, _, x_hit, _ = dense(t_hit)
        return Touchdown(float(t_hit), float(x_hit), float(V_hit))
    fraction = y[k - 1] / (y[k - 1] - y[k])
    def between(a: np.ndarray) -> float:
        return float(a[k - 1] + fraction * (a[k] - a[k - 1]))
    return Touchdown(t0 + fraction * (t1 - t0), between(np.asarray(flight.x)),
                     between(np.asarray(flight.V)))


# --------------------------------------------------------------------------
# Analysis
# --------------------------------------------------------------------------
class Peaks(NamedTuple):
    """Local maxima of the speed: times [s] and speeds [m/s]."""

    t: np.ndarray
    V: np.ndarray


def velocity_peaks(flight: Flight, refine: bool = True) -> Peaks:
    """Local maxima of V(t), on the step grid or refined below the step.

    A sample is a peak when it is larger than the one before and not smaller
    than the one after.  Refinement: for a fixed-step flight, the vertex of
    the parabola through the peak sample and its two neighbours; for the
    reference, the root of dV/dt of its dense output between the neighbours.

    Parameters
    ----------
    flight : Flight
        A single flight.
    refine : bool, optional
        False returns the grid samples themselves (what the report printed).

    Returns
    -------
    Peaks
        ``(t [s], V [m/s])`` of every interior maximum, in time order.
    """
    if flight.is_batch:
        raise ValueError("velocity_peaks needs a single flight; use flight.member(i)")
    V = np.asarray(flight.V)
    t = np.asarray(flight.t)
    i = np.flatnonzero((V[1:-1] > V[:-2]) & (V[1:-1] >= V[2:])) + 1
    if not refine or i.size == 0:
        return Peaks(t[i], V[i])
    if flight.dense is not None:
        f = _rhs_math()
        dense = flight.dense

        def dV(time: float) -> float:
            state = dense(time)
            return f(float(state[0]), float(state[1]), *flight.glider.values)[0]

        t_peak = np.array([brentq(dV, t[k - 1], t[k + 1], xtol=1e-12) if dV(t[k - 1]) > 0 >
                           dV(t[k + 1]) else t[k] for k in i])
        return Peaks(t_peak, np.array([dense(tp)[0] for tp in t_peak]))
    left, mid, right = V[i - 1], V[i], V[i + 1]
    curvature = left - 2 * mid + right
    offset = np.where(curvature < 0, 0.5 * (left - right) / np.where(curvature < 0, curvature, 1),
                      0.0)
    h = t[i] - t[i - 1]
    return Peaks(t[i] + offset * h, mid - 0.25 * (left - right) * offset)


def oscillation_period(flight: Flight, refine: bool = True) -> float:
    """Mean time between successive speed peaks [s].

    Parameters
    ----------
    flight : Flight
        A single flight with at least two speed peaks.
    refine : bool, optional
        Use refined peak times (True) or grid samples (False).

    Returns
    -------
    float
        ``(t_last_peak - t_first_peak) / (number of peaks - 1)`` [s].
    """
    peaks = velocity_peaks(flight, refine=refine)
    if peaks.t.size < 2:
        raise ValueError(
            f"oscillation_period needs at least two speed peaks; the flight has "
            f"{peaks.t.size} (fly longer, or start away from the equilibrium)"
        )
    return float((peaks.t[-1] - peaks.t[0]) / (peaks.t.size - 1))


def observed_order(coarse: float, medium: float, fine: float, ratio: float = 2.0) -> float:
    """Observed order of convergence from three nested step sizes.

    Parameters
    ----------
    coarse, medium, fine : float
        One quantity (in one unit) computed with steps ``h``, ``h/ratio`` and
        ``h/ratio**2``.
    ratio : float, optional
        Refinement ratio between the steps.

    Returns
    -------
    float
        ``log(|coarse - medium| / |medium - fine|) / log(ratio)``.
    """
    return math.log(abs(coarse - medium) / abs(medium - fine)) / math.log(ratio)


def wrap_angle(theta: Any) -> Any:
    """Wrap angles into (-pi, pi] [rad], for plots.

    Parameters
    ----------
    theta : float or numpy.ndarray
        Angle [rad].

    Returns
    -------
    float or numpy.ndarray
        The same angle in (-pi, pi].
    """
    return np.pi - np.mod(np.pi - np.asarray(theta), 2 * np.pi)


def halve_until(
    error: Callable[[float], float], target: float, dt: float, smallest: float = 2.0**-14
) -> tuple[float, float]:
    """Halve a step until an error measure meets a target.

    Parameters
    ----------
    error : callable
        ``error(dt)`` returns the error [any unit] obtained with step ``dt`` [s].
    target : float
        The error to meet [same unit].
    dt : float
        First step to try [s].
    smallest : float, optional
        Give up below this step [s].

    Returns
    -------
    dt : float
        The largest step of the sequence ``dt, dt/2, ...`` whose error is at
        most ``target`` [s].
    error : float
        Its error.
    """
    while dt >= smallest:
        value = error(dt)
        if value <= target:
            return dt, value
        dt /= 2
    raise ValueError(f"no step down to {smallest:g} s meets the target {target:g}")


def max_errors(flight: Flight, ref: Flight) -> dict[str, float]:
    """Largest deviation of a fixed-step flight from the reference, per variable.

    Parameters
    ----------
    flight : Flight
        A single flight.
    ref : Flight
        The converged flight (from :func:`reference`) over at least the same
        time span.

    Returns
    -------
    dict
        ``{"V": [m/s], "theta": [rad], "x": [m], "y": [m]}``: the maximum
        absolute difference over the flight's samples.
    """
    if ref.dense is None:
        raise ValueError("ref must come from gh.reference (it needs dense output)")
    exact = ref.dense(np.asarray(flight.t))
    return {name: float(np.max(np.abs(np.asarray(getattr(flight, name)) - exact[k])))
            for k, name in enumerate(("V", "theta", "x", "y"))}


# --------------------------------------------------------------------------
# Reproduction ledger
# --------------------------------------------------------------------------
#: Where notebooks write what they make (figures, ledgers): ``build/`` beside
#: this module, or the folder named by the environment variable GLIDER_BUILD
#: (parameterised runs use it so that they do not overwrite the report's files).
BUILD = Path(os.environ.get("GLIDER_BUILD") or Path(__file__).resolve().parent / "build")

VERDICTS = ("reproduced", "differs", "report inconsistent", "n/a")


def _printed_tolerance(printed: str) -> float:
    """Half a unit in the last digit of a printed number, e.g. "50.83" -> 0.005."""
    mantissa = printed.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(printed.lower().split("e")[1]) if "e" in printed.lower() else 0
    return 0.5 * 10.0 ** (exponent - decimals)


@dataclasses.dataclass
class Claim:
    """One numeric claim of the report and what we computed for it.

    Attributes
    ----------
    id, section, claim, unit : str
        Identification and the claim in words.
    report : str or None
        The value as the report prints it; None when the report has no value
        for the parameters this run used.
    reproduced : float or None
        Our value computed the report's way (its method and step).
    reference : float or None
        The converged value (:func:`reference`), where one applies.
    verdict : str
        One of :data:`VERDICTS`, computed from the values.
    difference : float or None
        ``reproduced - report`` [unit].
    tolerance : float or None
        The agreement asked for [unit]: by default half a unit in the last
        printed digit.
    note : str
        One line on what the comparison shows.
    """

    id: str
    section: str
    claim: str
    unit: str
    report: str | None
    reproduced: float | None
    reference: float | None
    verdict: str
    difference: float | None
    tolerance: float | None
    note: str

    @property
    def verdict_text(self) -> str:
        """The verdict with the size of a difference, e.g. ``"differs (+165 m)"``."""
        if self.verdict == "differs" and self.difference is not None:
            return f"differs ({self.difference:+.3g} {self.unit})".replace(" )", ")")
        return self.verdict


class Ledger:
    """The reproduction table of one notebook, shown and saved as computed.

    Parameters
    ----------
    notebook : str
        Notebook name; the rows are written to ``build/ledger/<notebook>.json``.
    """

    def __init__(self, notebook: str) -> None:
        self.notebook = notebook
        self.rows: list[Claim] = []

    def add(
        self,
        id: str,
        section: str,
        claim: str,
        unit: str,
        report: str | None,
        reproduced: float | None,
        reference: float | None = None,
        *,
        tol: float | None = None,
        bound: bool = False,
        consistent: bool = True,
        note: str = "",
    ) -> Claim:
        """Add a claim; the verdict is computed here.

        Parameters
        ----------
        id, section, claim, unit : str
            Identification; the claim in words.
        report : str or None
            The printed value, as a string so its precision is known; None
            (verdict ``"n/a"``) when the report has no value for this run.
        reproduced : float or None
            Our value by the report's method.
        reference : float, optional
            The converged value.
        tol : float, optional
            Agreement asked for [unit]; default half a unit in the last digit
            of ``report``.  Give it for the report's "about" values.
        bound : bool, optional
            The report's value is an upper bound ("within 0.1 m/s"): the claim
            is reproduced when ``reproduced <= report``.
        consistent : bool, optional
            False when the report contradicts itself on this claim (checked by
            the caller): the verdict is then ``"report inconsistent"``.
        note : str, optional
            One line of explanation; the converged value's deviation from the
            report is appended.

        Returns
        -------
        Claim
        """
        difference = tolerance = None
        if report is None:
            verdict = "n/a"
        else:
            value = float(report)
            tolerance = _printed_tolerance(report) if tol is None else float(tol)
            if reproduced is not None:
                difference = float(reproduced) - value
            if not consistent:
                verdict = "report inconsistent"
            elif difference is None:
                verdict = "n/a"
            elif bound:
                verdict = "reproduced" if float(reproduced) <= value else "differs"
            elif abs(difference) <= tolerance * (1 + 1e-9):
                verdict = "reproduced"
            else:
                verdict = "differs"
            if reference is not None and not bound:
                off = float(reference) - value
                within = "within" if abs(off) <= tolerance * (1 + 1e-9) else "outside"
                note = f"{note}; converged - report = {off:+.4g} {unit} ({within} ±{tolerance:.2g})"
        row = Claim(id, section, claim, unit, report,
                    None if reproduced is None else float(reproduced),
                    None if reference is None else float(reference),
                    verdict, difference, tolerance, note.lstrip("; "))
        self.rows = [r for r in self.rows if r.id != id] + [row]
        return row

    def counts(self) -> dict[str, int]:
        """Number of rows per verdict."""
        return {v: sum(r.verdict == v for r in self.rows) for v in VERDICTS}

    def save(self) -> Path:
        """Write the rows to ``build/ledger/<notebook>.json`` and return the path."""
        import json

        path = BUILD / "ledger" / f"{self.notebook}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        rows = [dataclasses.asdict(r) for r in self.rows]
        path.write_text(json.dumps(rows, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
        return path

    def _cells(self) -> list[list[str]]:
        def number(x: float | None, like: str | None) -> str:
            if x is None:
                return "-"
            if like is not None and "e" not in like.lower():
                decimals = len(like.split(".")[1]) if "." in like else 0
                return f"{x:.{decimals + 2}f}"
            return f"{x:.6g}"

        cells = []
        for r in self.rows:
            cells.append([r.id, r.section, r.claim, r.unit, r.report or "n/a",
                          number(r.reproduced, r.report), number(r.reference, r.report),
                          r.verdict_text, r.note])
        return cells

    HEADER = ("id", "§", "claim", "unit", "report", "ours (report's method)",
              "converged", "verdict", "note")

    def __repr__(self) -> str:
        counts = ", ".join(f"{n} {v}" for v, n in self.counts().items() if n)
        lines = [f"Reproduction table {self.notebook}: {len(self.rows)} claims ({counts})"]
        for row in self._cells():
            lines.append(" | ".join(row[:8]))
            if row[8]:
                lines.append("    " + row[8])
        return "\n".join(lines)

    def _repr_markdown_(self) -> str:
        def esc(text: str) -> str:
            return text.replace("|", "\\|")

        lines = ["| " + " | ".join(self.HEADER) + " |", "|" + "---|" * len(self.HEADER)]
        for row in self._cells():
            if not row[7].startswith("reproduced"):
                row[7] = f"**{row[7]}**"
            lines.append("| " + " | ".join(esc(c) for c in row) + " |")
        return "\n".join(lines)


#: Set (to anything but "" or "0") by the Makefile when notebooks run unattended.
BATCH_ENV = "GLIDER_BATCH"


def explore(function: Callable[..., None], **controls: Any) -> None:
    """Show an ``ipywidgets.interact`` explorer, or draw its default once in batch runs.

    nbclient (papermill, ``make report``) can deadlock on widget messages from
    ``interact`` (jupyter/nbclient#312), so when the environment variable
    ``GLIDER_BATCH`` is set the explorer calls ``function`` once with its own
    default arguments -- drawing what the sliders start from, so the code is
    still run and checked -- and says how to get the sliders.

    Parameters
    ----------
    function : callable
        Draws the figure; every argument needs a default.
    **controls
        Passed to ``ipywidgets.interact`` (widgets or abbreviations).
    """
    if os.environ.get(BATCH_ENV, "") not in ("", "0"):
        function()
        names = ", ".join(controls)
        print(f"Explorer (sliders for {names}): run this cell in JupyterLab to use it.")
        return
    import ipywidgets

    ipywidgets.interact(function, **controls)


def save_figure(fig: plt.Figure, name: str) -> None:
    """Save a figure as ``build/figures/<name>.png``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    name : str
        File stem, e.g. ``"fig_3_6"``.
    """
    path = BUILD / "figures" / f"{name}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)


# --------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------
#: Axis label (quantity and unit) of every state variable and of time.
LABELS = {
    "t": "time t (s)",
    "V": "speed V (m/s)",
    "theta": "flight-path angle θ (rad)",
    "x": "horizontal distance x (m)",
    "y": "height y (m)",
}


def use_style() -> None:
    """Set the figure and printing style of every notebook (one place for rcParams).

    Also turns on sympy's pretty printing, so that a displayed expression has a
    readable plain-text form (unicode) beside its LaTeX, for offline HTML.
    """
    sp.init_printing(use_unicode=True)
    plt.rcParams.update({
        "figure.figsize": (7.0, 4.0),
        "figure.dpi": 100,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "legend.frameon": False,
        "savefig.bbox": "tight",
    })


def _axes(ax: plt.Axes | None) -> plt.Axes:
    return plt.subplots()[1] if ax is None else ax


def plot_time_series(
    flight: Flight, quantity: str = "V", ax: plt.Axes | None = None, **style: Any
) -> plt.Axes:
    """Plot one state variable against time.

    Parameters
    ----------
    flight : Flight
        A single flight or a batch (one line per flight).
    quantity : {"V", "theta", "x", "y"}
        What to plot.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when None.
    **style
        Passed to ``Axes.plot`` (label, color, ...).

    Returns
    -------
    matplotlib.axes.Axes
    """
    if quantity not in ("V", "theta", "x", "y"):
        raise ValueError(f"quantity must be one of 'V', 'theta', 'x', 'y'; got {quantity!r}")
    ax = _axes(ax)
    ax.plot(flight.t, getattr(flight, quantity), **style)
    ax.set_xlabel(LABELS["t"])
    ax.set_ylabel(LABELS[quantity])
    return ax


def plot_trajectory(flight: Flight, ax: plt.Axes | None = None, **style: Any) -> plt.Axes:
    """Plot the flight path, height y [m] against horizontal distance x [m].

    Parameters
    ----------
    flight : Flight
        A single flight or a batch.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when None.
    **style
        Passed to ``Axes.plot``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    ax.plot(flight.x, flight.y, **style)
    ax.set_xlabel(LABELS["x"])
    ax.set_ylabel(LABELS["y"])
    return ax


def plot_phase(
    flight: Flight, ax: plt.Axes | None = None, wrap: bool = True, **style: Any
) -> plt.Axes:
    """Plot the phase plane, theta [rad] against V [m/s].

    Parameters
    ----------
    flight : Flight
        A single flight or a batch.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when None.
    wrap : bool, optional
        Wrap theta into (-pi, pi]; the line is broken where it jumps.
    **style
        Passed to ``Axes.plot``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    theta = np.ma.asarray(flight.theta)
    V = np.ma.asarray(flight.V)
    if wrap:
        wrapped = np.ma.MaskedArray(wrap_angle(np.ma.getdata(theta)), mask=np.ma.getmask(theta))
        jump = np.zeros(wrapped.shape, dtype=bool)
        jump[1:] = np.abs(np.diff(np.ma.getdata(wrapped), axis=0)) > np.pi
        theta = np.ma.masked_where(jump, wrapped)
        V = np.ma.masked_where(jump, V)
    ax.plot(V, theta, **style)
    ax.set_xlabel(LABELS["V"])
    ax.set_ylabel(LABELS["theta"])
    return ax


def plot_direction_field(
    glider: Glider,
    V_range: tuple[float, float] = (10.0, 40.0),
    theta_range: tuple[float, float] = (-math.pi / 4, math.pi / 4),
    ax: plt.Axes | None = None,
    resolution: int = 200,
) -> plt.Axes:
    """Signs of dV/dt and dtheta/dt over the (V, theta) plane, with nullclines.

    Shading marks the four sign combinations; the solid line is the V
    nullcline (dV/dt = 0), the dashed line the theta nullcline
    (dtheta/dt = 0); arrows show the direction field (not to scale); the
    equilibrium is marked when it lies inside the window.

    Parameters
    ----------
    glider : Glider
        Parameters.
    V_range : (float, float)
        Speeds [m/s] to show.
    theta_range : (float, float)
        Flight-path angles [rad] to show.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when None.
    resolution : int, optional
        Grid points per axis.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    V = np.linspace(*V_range, resolution)
    theta = np.linspace(*theta_range, resolution)
    VV, TT = np.meshgrid(V, theta)
    dV, dtheta, _, _ = rhs(glider, VV, TT)
    quadrant = 2 * (dV > 0) + (dtheta > 0)
    colours = ["#f4cccc", "#fce5cd", "#cfe2f3", "#d9ead3"]
    ax.contourf(VV, TT, quadrant, levels=[-0.5, 0.5, 1.5, 2.5, 3.5], colors=colours)
    ax.contour(VV, TT, dV, levels=[0.0], colors="k", linewidths=1.5)
    ax.contour(VV, TT, dtheta, levels=[0.0], colors="k", linewidths=1.5, linestyles="--")
    step = max(resolution // 15, 1)
    scale = np.hypot(dV / np.ptp(V_range), dtheta / np.ptp(theta_range))
    scale[scale == 0] = 1.0
    ax.quiver(VV[::step, ::step], TT[::step, ::step],
              (dV / np.ptp(V_range) / scale)[::step, ::step],
              (dtheta / np.ptp(theta_range) / scale)[::step, ::step],
              angles="xy", color="0.3", width=0.003)
    V_eq, theta_eq = equilibrium(glider)
    if V_range[0] <= V_eq <= V_range[1] and theta_range[0] <= theta_eq <= theta_range[1]:
        ax.plot([V_eq], [theta_eq], "k*", markersize=12)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colours]
    labels = ["V falls, θ falls", "V falls, θ rises", "V rises, θ falls", "V rises, θ rises"]
    ax.legend(handles, labels, loc="upper right", fontsize="small", framealpha=0.8, frameon=True)
    ax.set_xlabel(LABELS["V"])
    ax.set_ylabel(LABELS["theta"])
    ax.set_xlim(V_range)
    ax.set_ylim(theta_range)
    return ax
