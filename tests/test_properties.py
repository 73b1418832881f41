"""Invariants of the integrators, checked on many flights (Hypothesis, derandomized)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import glider_helpers as gh

G = gh.Glider()
speeds = st.floats(min_value=0.5, max_value=80.0)
angles = st.floats(min_value=-math.pi, max_value=math.pi)
methods = st.sampled_from(["euler", "rk4"])


@given(starts=st.lists(st.tuples(speeds, angles), min_size=1, max_size=5), method=methods,
       sample_every=st.sampled_from([1, 3, None]),
       dt=st.sampled_from([1 / 64, 1 / 8, 0.3, 0.5]))
def test_every_batch_member_is_bit_for_bit_its_separate_run(starts, method, sample_every, dt):
    V0, theta0 = (np.array(column) for column in zip(*starts, strict=True))
    batch = gh.simulate(G, V0, theta0, 6.0, dt, method, sample_every=sample_every)
    for index, (V_start, theta_start) in enumerate(starts):
        alone = gh.simulate(G, V_start, theta_start, 6.0, dt, method, sample_every=sample_every)
        member = batch.member(index)
        assert (member.status, member.message, member.steps) == (alone.status, alone.message,
                                                                 alone.steps)
        for name in ("t", "V", "theta", "x", "y"):
            assert np.array_equal(getattr(member, name), getattr(alone, name)), name


def energy_drift(method, V0, theta0, dt):
    """max |E(t) - E(0)| / E(0) over a drag-free flight, E = V**2/2 + g y [J/kg]."""
    glider = gh.Glider(CD=0.0)
    flight = gh.simulate(glider, V0, theta0, 20.0, dt, method)
    energy = 0.5 * np.asarray(flight.V) ** 2 + glider.g * np.asarray(flight.y)
    return np.max(np.abs(energy - energy[0])) / energy[0]


@pytest.mark.parametrize(("method", "dt", "order"), [("euler", 0.01, 1), ("rk4", 0.1, 4)])
@given(V0=st.floats(min_value=20.0, max_value=70.0), theta0=st.floats(min_value=-0.4,
                                                                         max_value=0.4))
def test_energy_drift_without_drag_falls_with_the_order_of_the_method(method, dt, order, V0,
                                                                      theta0):
    ratio = energy_drift(method, V0, theta0, dt) / energy_drift(method, V0, theta0, dt / 2)
    assert math.log2(ratio) == pytest.approx(order, abs=0.2)


@given(t_end=st.floats(min_value=0.01, max_value=50.0),
       dt=st.floats(min_value=0.001, max_value=1.0), every=st.sampled_from([1, 2, 7]),
       method=methods)
def test_sample_times_are_exactly_whole_steps(t_end, dt, every, method):
    dt = min(dt, t_end)
    flight = gh.simulate(G, 40.0, -0.05, t_end, dt, method, sample_every=every)
    steps = np.arange(flight.t.size) * every
    steps[-1] = flight.steps
    assert np.array_equal(flight.t, steps * dt)
    assert flight.steps == round(t_end / dt)


def stages_V(method, state, dt):
    """The speeds at which one step evaluates the model, and the new speed (an independent RK4)."""
    f = gh.slope(G)
    if method == "euler":
        return [state[0] + dt * f(*state)[0]]
    k1 = f(*state)
    s2 = [u + dt / 2 * k for u, k in zip(state, k1, strict=True)]
    if s2[0] <= 0:
        return [s2[0]]
    k2 = f(*s2)
    s3 = [u + dt / 2 * k for u, k in zip(state, k2, strict=True)]
    if s3[0] <= 0:
        return [s2[0], s3[0]]
    k3 = f(*s3)
    s4 = [u + dt * k for u, k in zip(state, k3, strict=True)]
    if s4[0] <= 0:
        return [s2[0], s3[0], s4[0]]
    k4 = f(*s4)
    new = state[0] + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    return [s2[0], s3[0], s4[0], new]


@given(V0=st.floats(min_value=0.2, max_value=8.0),
       theta0=st.floats(min_value=0.3, max_value=math.pi / 2 + 0.3),
       dt=st.sampled_from([1 / 64, 1 / 16, 1 / 4]), method=methods)
def test_zero_speed_only_where_the_next_step_or_a_stage_reaches_V_0(V0, theta0, dt, method):
    flight = gh.simulate(G, V0, theta0, 10.0, dt, method)
    assert (np.asarray(flight.V) > 0).all()
    if flight.status == "zero_speed":
        assert min(stages_V(method, tuple(flight.final), dt)) <= 0.0
        assert flight.steps < round(10.0 / dt)
    else:
        assert flight.status == "ok"
        assert flight.steps == round(10.0 / dt)
