"""The Chapter 6 refinement: physical coefficients, drag polar, trim, touchdown."""

import math

import numpy as np
import pytest

import glider_helpers as gh

POLAR = gh.DragPolar.with_best_glide(37.0, e=0.9, AR=22.5)
CIRRUS = gh.Sailplane(POLAR, m=390.0)


def test_lumped_is_half_rho_S_c():
    assert gh.lumped(1.74) == pytest.approx(0.5 * 1.225 * 10.0 * 1.74)
    assert gh.lumped(np.array([0.1, 0.2]), rho=1.0, wing_area=2.0) == pytest.approx([0.1, 0.2])


def test_best_glide_is_37_by_construction():
    assert POLAR.best_glide == pytest.approx(37.0, rel=1e-12)
    cL = np.linspace(0.05, 2.0, 4001)
    assert POLAR.lift_to_drag(cL).max() == pytest.approx(37.0, rel=1e-6)
    assert cL[np.argmax(POLAR.lift_to_drag(cL))] == pytest.approx(POLAR.CL_best_glide, abs=1e-3)


def test_best_glide_at_the_computed_speed():
    glide = CIRRUS.speed_polar([POLAR.CL_best_glide])
    assert glide.V[0] / glide.sink[0] == pytest.approx(37.0 * math.sqrt(1 + 1 / 37.0**2), rel=1e-9)
    speeds = CIRRUS.speed_polar(np.linspace(0.3, 1.6, 2001))
    best = np.argmax(speeds.V / speeds.sink)
    assert speeds.V[best] == pytest.approx(glide.V[0], rel=1e-3)


def test_min_sink_is_the_smallest_sink():
    speeds = CIRRUS.speed_polar(np.linspace(0.5, 2.5, 4001))
    assert speeds.sink.min() == pytest.approx(CIRRUS.speed_polar([POLAR.CL_min_sink]).sink[0],
                                              rel=1e-6)


def test_steady_glide_at_trim_is_a_fixed_point_of_the_refined_model():
    glider = CIRRUS.glider(0.8)
    V_eq, theta_eq = gh.equilibrium(glider)
    dV, dtheta, _, _ = gh.rhs(glider, V_eq, theta_eq)
    assert abs(dV) < 1e-10
    assert abs(dtheta) < 1e-10
    flight = gh.simulate(glider, V_eq, theta_eq, 60.0, 0.5, "rk4")
    assert np.ptp(flight.V) < 1e-9


def test_trim_for_speed_inverts_the_speed_polar():
    cL = CIRRUS.trim_for_speed(93 / 3.6)
    assert CIRRUS.speed_polar([cL]).V[0] == pytest.approx(93 / 3.6, rel=1e-12)
    with pytest.raises(ValueError, match="steady-glide speed"):
        CIRRUS.trim_for_speed(1e4)


def test_polar_rejects_bad_values():
    with pytest.raises(ValueError, match=r"e must be in \[0.001, 1\]"):
        gh.DragPolar(0.01, 1.5, 22.5)
    with pytest.raises(ValueError, match=r"CD0 must be in \[1e-09, 10\]"):
        gh.DragPolar(0.0, 0.9, 22.5)
    with pytest.raises(ValueError, match=r"CL must be in \(0, 100\]"):
        CIRRUS.glider(-0.1)
    with pytest.raises(ValueError, match=r"rho must be in \[1e-06, 1000\]"):
        gh.Sailplane(POLAR, rho=0.0)
    with pytest.raises(ValueError, match=r"polar must be a gh\.DragPolar"):
        gh.Sailplane(0.9)


@pytest.mark.parametrize("dt", [0.3, 1.0, 2.5])  # s; RK4 is unstable for dt > 2.8/omega
def test_touchdown_is_exact_for_a_straight_glide(dt):
    glider = CIRRUS.glider(POLAR.CL_best_glide)
    V_eq, theta_eq = gh.equilibrium(glider)
    flight = gh.simulate(glider, V_eq, theta_eq, 2000.0, dt, "rk4", y0=1000.0)
    hit = gh.touchdown(flight)
    assert hit.t == pytest.approx(1000.0 / (-V_eq * math.sin(theta_eq)), rel=1e-12)
    assert hit.x == pytest.approx(1000.0 * glider.lift_to_drag, rel=1e-12)
    assert hit.V == pytest.approx(V_eq, rel=1e-12)


def test_touchdown_of_the_reference_uses_its_dense_output():
    glider = CIRRUS.glider(0.6)
    flight = gh.reference(glider, 30.0, 0.0, 2000.0, y0=1000.0)
    hit = gh.touchdown(flight)
    assert flight.dense(hit.t)[3] == pytest.approx(0.0, abs=1e-8)
    assert flight.t[0] < hit.t < flight.t[-1]


def test_a_reference_flown_to_the_ground_stops_there_with_its_touchdown():
    glider = CIRRUS.glider(0.6)
    whole = gh.reference(glider, 30.0, 0.0, 2000.0, y0=1000.0)
    landed = gh.reference(glider, 30.0, 0.0, 2000.0, y0=1000.0, ground=-50.0)
    hit = gh.touchdown(landed, ground=-50.0)
    assert landed.status == "ok" and "reached the ground, y = -50 m" in landed.message
    assert landed.t[-1] == hit.t and landed.y[-1] == -50.0  # the event is the last sample
    assert landed.rhs_evaluations < whole.rhs_evaluations  # it stopped there
    expected = gh.touchdown(whole, ground=-50.0)
    assert hit.t == pytest.approx(expected.t, rel=1e-12)
    assert hit.x == pytest.approx(expected.x, rel=1e-12)
    with pytest.raises(ValueError, match="ground must be below y0 = 1000 m"):
        gh.reference(glider, 30.0, 0.0, 2000.0, y0=1000.0, ground=1000.0)


def test_touchdown_needs_a_landing():
    glider = CIRRUS.glider(0.6)
    with pytest.raises(ValueError, match="fly longer"):
        gh.touchdown(gh.simulate(glider, 30.0, 0.0, 10.0, 0.5, y0=1000.0))
