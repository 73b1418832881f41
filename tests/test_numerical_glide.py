"""Rates whose steady glide sympy cannot solve: derive_model's root finder takes over."""

import dataclasses
import math
import time

import numpy as np
import pytest
import scipy.optimize
import sympy as sp

import glider_helpers as gh


def power_drag_rates(V, theta, m, g, C_D, C_L):
    """The report's equations with drag C_D V**2.5 [N]: sympy's solve finds no root."""
    return ((-C_D * V**2.5 - m * g * sp.sin(theta)) / m,
            (C_L * V**2 - m * g * sp.cos(theta)) / (m * V), V * sp.cos(theta), V * sp.sin(theta))


def independent_glide(glider):
    """(V [m/s], theta [rad]) of the V**2.5 drag by another road: lift and drag balance the
    weight, (C_L V**2)**2 + (C_D V**2.5)**2 = (m g)**2, one equation in V for brentq."""
    def excess(V):
        return math.hypot(glider.CL * V**2, glider.CD * V**2.5) - glider.m * glider.g

    V = scipy.optimize.brentq(excess, 1e-6, 1e6, xtol=1e-14, rtol=1e-15)
    return V, -math.atan2(glider.CD * V**2.5, glider.CL * V**2)


@pytest.fixture(scope="module")
def power_drag():
    return gh.glider_class(gh.derive_model(power_drag_rates), "PowerDrag")


def test_drag_like_V_to_the_2_5_gets_a_numerical_steady_glide(power_drag):
    glider = power_drag()
    assert glider.model.numerical
    V_eq, theta_eq = gh.equilibrium(glider)
    assert max(abs(r) for r in gh.rhs(glider, V_eq, theta_eq)[:2]) < 1e-12  # a fixed point
    assert (V_eq, theta_eq) == pytest.approx(independent_glide(glider), rel=1e-12)


def test_a_numerical_glide_has_sympys_jacobian_there(power_drag):
    glider = power_drag()
    V_eq, theta_eq = gh.equilibrium(glider)
    numeric = np.empty((2, 2))
    for col, h in enumerate((1e-5 * V_eq, 1e-6)):
        shift = np.eye(2)[col] * h
        plus = np.array(gh.rhs(glider, V_eq + shift[0], theta_eq + shift[1])[:2])
        minus = np.array(gh.rhs(glider, V_eq - shift[0], theta_eq - shift[1])[:2])
        numeric[:, col] = (plus - minus) / (2 * h)
    assert gh.jacobian(glider) == pytest.approx(numeric, rel=1e-6, abs=1e-9)
    assert gh.describe_glide(glider).startswith("steady glide 50.4 m/s (181 km/h) at -0.19 rad")


@pytest.mark.parametrize("changed", [{"m": 500.0}, {"CD": 0.2}, {"CL": 3.0, "g": 3.7}])
def test_a_numerical_glide_is_solved_at_the_gliders_own_parameters(power_drag, changed):
    glider = dataclasses.replace(power_drag(), **changed)
    glide = gh.equilibrium(glider)
    assert glide == pytest.approx(independent_glide(glider), rel=1e-12)
    assert glide[0] != pytest.approx(gh.equilibrium(power_drag())[0], rel=1e-3)  # it moved


THRUST = gh.Parameter("T", "T", "N", 0.0, 1e12, 0.0, "thrust along the path")


def thrust_power_drag_rates(V, theta, m, g, C_D, C_L, T):
    dV, dtheta, dx, dy = power_drag_rates(V, theta, m, g, C_D, C_L)
    return dV + T / m, dtheta, dx, dy


def test_a_numerical_glider_without_a_steady_glide_is_told_by_name():
    thrust = gh.glider_class(gh.derive_model(thrust_power_drag_rates, (*gh.PARAMETERS, THRUST)))
    assert gh.equilibrium(thrust(T=1000.0))[1] > 0  # a climb: the thrust exceeds the drag
    for derived in (gh.equilibrium, gh.jacobian, gh.phugoid_period, gh.describe_glide):
        with pytest.raises(ValueError, match=r"no steady glide .*T = 5000 N \(default 0\): a "
                           "root finder found none"):
            derived(thrust(T=5000.0))  # more thrust than weight: no glide holds the path


def test_rates_without_any_steady_glide_keep_their_message():
    def lift_beyond_the_weight(V, theta, m, g, C_D, C_L):
        dV, _, dx, dy = power_drag_rates(V, theta, m, g, C_D, C_L)
        return dV, (C_L * V**2 + m * g) / (m * V), dx, dy

    with pytest.raises(ValueError, match=r"^rates must have a steady glide \(V > 0, forward, "
                       r"the rates zero\) at the table's defaults; sympy's elimination found 0 "
                       r"root\(s\), none of them a forward glide where the rates vanish, and a "
                       r"root finder none from 140 starts"):
        gh.derive_model(lift_beyond_the_weight)


def stalling_lift_rates(V, theta, m, g, C_D, C_L):
    """V**2.5 drag and a lift that sags near 58 m/s: three steady glides, two of them stable."""
    lift = C_L * V**2 * (1 - 0.3 * sp.exp(-((V - 58) / 4)**2))
    return ((-C_D * V**2.5 - m * g * sp.sin(theta)) / m, (lift - m * g * sp.cos(theta)) / (m * V),
            V * sp.cos(theta), V * sp.sin(theta))


@pytest.fixture(scope="module")
def short_sympy():
    with pytest.MonkeyPatch.context() as patch:  # sympy spends its 30 s on this exp: cut short
        patch.setattr(gh, "SYMPY_SECONDS", 1.0)
        yield


def test_two_stable_numerical_glides_are_refused_naming_them(short_sympy):
    with pytest.raises(ValueError, match=r"3 steady glides at the table's defaults, 2 of them "
                       r"stable: V = 50\.6304 m/s.*\(stable.*V = 54\.9473 m/s.*\(unstable.*"
                       r"V = 58\.915 m/s, theta = -0\.282275 rad \(stable.*near="):
        gh.derive_model(stalling_lift_rates)


@pytest.mark.parametrize(("near", "glide"), [((50.0, -0.2), (50.6304, -0.191877)),
                                             ((60.0, -0.3), (58.915, -0.282275))])
def test_near_chooses_a_numerical_glide(short_sympy, near, glide):
    chosen = gh.glider_class(gh.derive_model(stalling_lift_rates, near=near), "Chosen")()
    assert gh.equilibrium(chosen) == pytest.approx(glide, rel=1e-5)
    assert (gh.eigenvalues(chosen).real < 0).all()


def test_a_numerical_model_is_kept_and_used_again(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    derived = []
    original = gh._derive
    monkeypatch.setattr(gh, "_derive", lambda *a: derived.append(a) or original(*a))
    first = gh.derive_model(power_drag_rates)
    assert first.numerical and len(list(gh._model_cache().glob("*.pickle"))) == 1
    assert gh.derive_model(power_drag_rates) == first and len(derived) == 1  # kept: not derived
    gh._numerical_glide.cache_clear()  # solved anew, from the model the pickle holds
    kept = gh.glider_class(gh._cached_model(gh._derivation_key(power_drag_rates, gh.PARAMETERS,
                                                               None)))()
    assert gh.equilibrium(kept) == pytest.approx(independent_glide(kept), rel=1e-12)


def quartic_drag_rates(V, theta, m, g, C_D, C_L, K):
    """Drag C_D V**2 + K V**4: sympy's solve and simplify run for minutes."""
    return ((-(C_D * V**2 + K * V**4) - m * g * sp.sin(theta)) / m,
            (C_L * V**2 - m * g * sp.cos(theta)) / (m * V), V * sp.cos(theta), V * sp.sin(theta))


def test_sympy_that_does_not_finish_in_time_hands_over_to_the_root_finder(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))  # derived here, not taken from a cache
    monkeypatch.setattr(gh, "SYMPY_SECONDS", 1.0)
    table = (*gh.PARAMETERS, gh.Parameter("K", "K", "kg s**2/m**3", 0.0, 1e12, 1e-5))
    start = time.perf_counter()
    model = gh.derive_model(quartic_drag_rates, table)
    assert time.perf_counter() - start < 15.0 and model.numerical
    glider = gh.glider_class(model, "Quartic")()
    V_eq, theta_eq = gh.equilibrium(glider)
    assert max(abs(r) for r in gh.rhs(glider, V_eq, theta_eq)[:2]) < 1e-12
    weight = glider.m * glider.g  # lift and drag balance it
    assert math.hypot(glider.CL * V_eq**2, glider.CD * V_eq**2 + glider.K * V_eq**4) == \
        pytest.approx(weight, rel=1e-12)


def test_a_time_limit_whose_first_alarm_is_swallowed_stops_the_block_all_the_same():
    # Python ignores what a signal handler raises inside a finaliser the garbage collector
    # runs; the limit must not depend on its first alarm (one lost so hung a CI run).
    import signal

    deadline = time.monotonic() + 5.0
    with pytest.raises(gh._TooLong), gh._time_limit(0.05):
        try:
            while time.monotonic() < deadline:
                pass
        except gh._TooLong:
            pass  # the first alarm, lost as a finaliser loses it
        while time.monotonic() < deadline:
            pass
    assert time.monotonic() < deadline  # stopped by a later alarm, not by the deadline
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)  # and no alarm left behind
    with gh._time_limit(5.0):
        pass  # a block that ends in time: nothing raised, later or now
    time.sleep(0.2)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
