"""Stability of the two steps on the linearised phugoid, and the centre of a decaying swing."""

import math

import numpy as np
import pytest

import glider_helpers as gh


@pytest.mark.parametrize("z", [0.1 + 0.2j, -0.5 + 1.5j, -2.0 + 0.0j, 0.0 + 2.8j])
def test_the_amplification_factor_is_the_step_applied_to_a_linear_equation(z):
    assert gh.amplification_factor("euler", z) == pytest.approx(1 + z, abs=1e-15)
    assert gh.amplification_factor("rk4", z) == pytest.approx(
        1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24, abs=1e-14)


def test_euler_is_stable_on_the_phugoid_only_below_its_limit(glider):
    lam = gh.eigenvalues(glider)[0]
    limit = gh.stability_limit("euler", lam)
    # |1 + h lam| = 1 solved by hand: h = -2 Re(lam) / |lam|^2, here 0.210 s.
    assert limit == pytest.approx(-2 * lam.real / (lam.real**2 + lam.imag**2), rel=1e-12)
    assert limit == pytest.approx(0.2100, abs=5e-5)
    assert abs(1 + 0.99 * limit * lam) < 1 < abs(1 + 1.01 * limit * lam)
    assert 2.0**-6 < limit < 2.0**-2  # the report's step inside, the step search's 1/4 s beyond


def test_the_rk4_limit_lies_on_the_boundary_of_its_region(glider):
    lam = gh.eigenvalues(glider)[0]
    limit = gh.stability_limit("rk4", lam)

    def size(h):
        z = h * lam
        return abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)

    assert size(limit) == pytest.approx(1.0, abs=1e-12)
    assert size(0.999 * limit) < 1 < size(1.001 * limit)
    assert all(size(h) < 1 for h in np.linspace(1e-3, 0.999 * limit, 500))
    assert 10.0 < limit < 11.0  # about 2.8 / |lam|: far above every step the study uses


def test_beyond_euler_s_limit_a_small_disturbance_grows(glider):
    V_eq, theta_eq = gh.equilibrium(glider)
    lam = gh.eigenvalues(glider)[0]
    limit = gh.stability_limit("euler", lam)
    swings = {}
    for dt in (limit / 1.2, limit * 1.2):
        flight = gh.simulate(glider, 1.001 * V_eq, theta_eq, 1000.0, dt)
        late = np.asarray(flight.V)[flight.t > 900.0]
        swings[dt > limit] = np.ptp(late)
    assert swings[False] < 2e-3 * V_eq < swings[True]


def test_a_growing_mode_has_no_stability_limit():
    with pytest.raises(ValueError, match=r"lam must have a real part <= 0"):
        gh.stability_limit("euler", 0.01 + 0.3j)


def test_a_neutral_mode_euler_never_holds_and_rk4_holds_to_2_sqrt_2():
    """A glider without drag: its phugoid neither decays nor grows (Re lambda = 0)."""
    lam = gh.eigenvalues(gh.Glider(CD=0.0))[0]
    assert lam.real == 0.0
    assert gh.stability_limit("euler", lam) == 0.0
    assert abs(gh.amplification_factor("euler", 1e-6 * lam)) > 1.0  # any step grows it
    limit = gh.stability_limit("rk4", lam)
    assert limit * abs(lam) == pytest.approx(2 * math.sqrt(2), rel=1e-12)
    assert abs(gh.amplification_factor("rk4", 0.999 * limit * lam)) < 1.0
    assert abs(gh.amplification_factor("rk4", 1.001 * limit * lam)) > 1.0


def test_the_fit_finds_the_centre_of_a_decaying_swing_where_the_mean_does_not():
    t = np.linspace(500.0, 570.0, 281)
    centre, rate, omega = -0.02702, -0.0078, 0.2728
    swing = 0.01 * np.cos(omega * t) + 0.004 * np.sin(omega * t)
    values = centre + np.exp(rate * (t - t[0])) * swing
    fit = gh.fit_damped_oscillation(t, values, complex(-0.007, 0.27))
    assert fit.centre == pytest.approx(centre, abs=1e-10)
    assert (fit.rate, fit.omega) == (pytest.approx(rate, rel=1e-6), pytest.approx(omega, rel=1e-8))
    assert abs(values.mean() - centre) > 1e-5  # the plain mean of the window is biased


def test_the_fit_of_the_report_flight_centres_on_the_equilibrium(glider):
    _, theta_eq = gh.equilibrium(glider)
    flight = gh.reference(glider, 30.0, -0.1, 600.0, dt=0.25)
    window = flight.t >= 600.0 - 3 * gh.phugoid_period(glider)
    fit = gh.fit_damped_oscillation(flight.t[window], flight.theta[window],
                                    gh.eigenvalues(glider)[0])
    assert fit.centre == pytest.approx(theta_eq, abs=2e-6)
    assert fit.rate == pytest.approx(gh.eigenvalues(glider)[0].real, rel=1e-2)


def test_the_stall_speed_is_where_the_highest_lift_carries_the_weight():
    V = gh.stall_speed(390.0, 1.4)
    assert 0.5 * 1.225 * 10.0 * 1.4 * V**2 == pytest.approx(390.0 * 9.81, rel=1e-12)
    assert 3.6 * V == pytest.approx(76.04, abs=0.01)
    with pytest.raises(ValueError, match="CL_max must be"):
        gh.stall_speed(390.0, 0.0)


def test_a_frozen_angle_run_stops_at_zero_speed_for_the_right_reason():
    glider = gh.Glider(CD=1.15)
    climb = 0.02702
    # Equation 2.1 alone: dV/dt = -(C_D V^2 + m g sin(theta)) / m; it stops at
    # sqrt(m / (C_D g s)) atan(V0 sqrt(C_D / (m g s))), s = sin(theta).
    s = math.sin(climb)
    exact = (math.sqrt(390 / (1.15 * 9.81 * s))
             * math.atan(25.8 * math.sqrt(1.15 / (390 * 9.81 * s))))
    for dt in (None, 0.25):
        solution = gh.frozen_equation(glider, "V", 25.8, climb, 200.0, dt)
        assert solution.status == "zero_speed"
        assert "divides by V" not in solution.message and "angle held" in solution.message
    converged = gh.frozen_equation(glider, "V", 25.8, climb, 200.0)
    assert converged.t[-1] == pytest.approx(exact, abs=1e-6)
