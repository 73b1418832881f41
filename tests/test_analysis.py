"""Peaks, periods, angle wrapping and plot helpers."""

import dataclasses
import math

import matplotlib.pyplot as plt
import numpy as np
import pytest

import glider_helpers as gh
import reproduction as rp


def test_parabola_refinement_finds_the_vertex_of_a_parabola():
    t = np.arange(0.0, 10.0, 0.5)
    V = 50.0 - (t - 3.3) ** 2
    flight = gh.Flight(t, V, 0 * t, 0 * t, 0 * t, "ok", "", gh.Glider(), 50.0, 0.0, 10.0, 0.5,
                       "euler")
    peaks = gh.velocity_peaks(flight)
    assert peaks.t == pytest.approx([3.3], rel=1e-12)
    assert peaks.V == pytest.approx([50.0], rel=1e-12)
    assert gh.velocity_peaks(flight, refine=False).t == pytest.approx([3.5])


def test_refined_peaks_converge_to_the_reference(glider):
    ref = gh.velocity_peaks(gh.reference(glider, 5.0, -0.2, 70.0))
    euler = gh.velocity_peaks(gh.simulate(glider, 5.0, -0.2, 70.0, 1 / 1024))
    rk4 = gh.velocity_peaks(gh.simulate(glider, 5.0, -0.2, 70.0, 1 / 16, "rk4"))
    assert rk4.t[:3] == pytest.approx(ref.t[:3], abs=1e-4)
    assert rk4.V[:3] == pytest.approx(ref.V[:3], abs=1e-4)
    assert euler.t[:3] == pytest.approx(ref.t[:3], abs=0.05)


def test_reference_peak_is_where_dV_dt_vanishes(glider):
    flight = gh.reference(glider, 5.0, -0.2, 70.0)
    for t_peak in gh.velocity_peaks(flight).t:
        V, theta = flight.dense(t_peak)[:2]
        assert gh.rhs(glider, V, theta)[0] == pytest.approx(0.0, abs=1e-9)


def test_period_of_a_small_disturbance_is_the_phugoid_period(glider):
    V_eq, theta_eq = gh.equilibrium(glider)
    flight = gh.reference(glider, V_eq * 1.001, theta_eq, 200.0)
    assert gh.oscillation_period(flight) == pytest.approx(gh.phugoid_period(glider), rel=1e-4)


def test_period_needs_two_peaks(glider):
    V_eq, theta_eq = gh.equilibrium(glider)
    with pytest.raises(ValueError, match="at least two speed peaks"):
        gh.oscillation_period(gh.simulate(glider, V_eq, theta_eq, 10.0, 0.5))


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [(0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi / 2, -math.pi / 2),
     (-7.0, -7.0 + 2 * math.pi), (2 * math.pi, 0.0)],
)
def test_wrap_angle(angle, wrapped):
    assert gh.wrap_angle(angle) == pytest.approx(wrapped, abs=1e-12)


def test_plot_helpers_label_axes_and_return_them(glider):
    flight = gh.simulate(glider, 30.0, -0.1, 50.0, 0.25)
    for draw in (gh.plot_trajectory, gh.plot_phase, gh.plot_time_series):
        fig, ax = plt.subplots()
        assert draw(flight, ax=ax) is ax
        assert "(m" in ax.get_xlabel() or "(s)" in ax.get_xlabel()
        assert "(" in ax.get_ylabel()
        plt.close(fig)
    ax = gh.plot_time_series(flight, "theta")
    assert ax.get_ylabel() == "flight-path angle θ (rad)"
    plt.close(ax.figure)


def test_max_errors_is_the_largest_deviation_not_the_last(glider):
    ref = gh.reference(glider, 30.0, -0.1, 10.0)
    t = np.linspace(0.0, 10.0, 41)
    exact = ref.dense(t)
    bump = 0.37 * np.exp(-(((t - 4.0) / 0.5) ** 2))  # largest (0.37) at t = 4 s, ~0 at the end
    flight = gh.Flight(t, exact[0] + bump, exact[1] - 0.5 * bump, exact[2] + 2 * bump,
                       exact[3], "ok", "", glider, 30.0, -0.1, 10.0, 0.25, "euler")
    errors = gh.max_errors(flight, ref)
    assert errors["V"] == pytest.approx(0.37, rel=1e-9)
    assert errors["theta"] == pytest.approx(0.185, rel=1e-9)
    assert errors["x"] == pytest.approx(0.74, rel=1e-9)
    assert errors["y"] < 1e-9


def test_max_errors_of_the_report_step_on_the_section_4_4_flight(glider, flight_4_4_reference):
    # The central finding of 02_step_size: Euler at 1/64 s misses 0.1 m/s and 0.001 rad.
    euler = gh.simulate(glider, 5.0, -0.2, 2000.0, 1 / 64)
    errors = gh.max_errors(euler, flight_4_4_reference)
    assert errors["V"] == pytest.approx(1.136, abs=5e-4)
    assert errors["theta"] == pytest.approx(0.03129, abs=5e-6)


def test_a_flat_topped_peak_is_one_peak():
    t = np.arange(7.0)
    V = np.array([0.0, 1.0, 3.0, 3.0, 1.0, 0.0, 0.0])
    flight = gh.Flight(t, V, 0 * t, 0 * t, 0 * t, "ok", "", gh.Glider(), 1.0, 0.0, 6.0, 1.0,
                       "euler")
    on_grid = gh.velocity_peaks(flight, refine=False)
    assert on_grid.t == pytest.approx([2.0])
    refined = gh.velocity_peaks(flight)
    assert refined.t == pytest.approx([2.5])  # the parabola through 1, 3, 3 peaks halfway
    assert refined.V == pytest.approx([3.25])


def test_a_figure_is_described_by_its_titles_with_their_numbers():
    fig, (left, right) = plt.subplots(1, 2)
    fig.suptitle("Figure 9.9: two views")
    for ax in (left, right):  # a title repeated on two panels is said once
        ax.set_title(f"V_eq = {50.8343:.2f} m/s")
    assert rp.describe_figure(fig) == "Figure 9.9: two views; V_eq = 50.83 m/s"
    plain, ax = plt.subplots()
    ax.set(xlabel="time t (s)", ylabel="speed V (m/s)")
    assert rp.describe_figure(plain) == "speed V (m/s) against time t (s)"
    plt.close("all")
    with pytest.raises(ValueError, match="fig must be a matplotlib Figure"):
        rp.describe_figure("Figure 1")


def test_turning_points_of_a_sampled_sine():
    t = np.linspace(0.0, 4 * math.pi, 4001)
    maxima, minima = gh.turning_points(np.sin(t))
    assert t[maxima] == pytest.approx([math.pi / 2, 5 * math.pi / 2], abs=4e-3)
    assert t[minima] == pytest.approx([3 * math.pi / 2, 7 * math.pi / 2], abs=4e-3)
    assert [k.size for k in gh.turning_points(t)] == [0, 0]  # a monotone curve has none


def test_first_swing_against_an_independent_reading(glider):
    """The height about the steady descent, read with scipy's peak finder on the dense output."""
    from scipy.signal import find_peaks

    flight = gh.reference(glider, 30.0, -0.1, 200.0)
    t = np.arange(0.0, 200.0, 1 / 64)
    V_eq, theta_eq = gh.equilibrium(glider)
    relative = flight.dense(t)[3] - V_eq * math.sin(theta_eq) * t
    peak = find_peaks(relative)[0][0]
    trough = find_peaks(-relative[peak:])[0][0] + peak
    assert gh.first_swing(flight, t) == pytest.approx(0.5 * (relative[peak] - relative[trough]),
                                                      rel=1e-12)
    assert gh.height_about_descent(flight, t)[1] == pytest.approx(relative, abs=1e-9)
    # On the steady glide there is no swing to read.
    assert gh.first_swing(gh.simulate(glider, V_eq, theta_eq, 50.0, 0.5, "rk4")) is None
    with pytest.raises(ValueError, match="dense output"):
        gh.first_swing(gh.simulate(glider, 30.0, -0.1, 10.0, 0.5), t)


def test_centre_of_swing_is_the_fitted_centre_not_the_window_mean(glider):
    period = gh.phugoid_period(glider)
    lam = gh.eigenvalues(glider)[0]
    t = np.linspace(0.0, 10 * period, 4001)
    values = 7.0 + 3.0 * np.exp(lam.real * t) * np.cos(lam.imag * t + 0.4)
    centre = gh.centre_of_swing(t, values, glider)
    assert centre.fit.centre == pytest.approx(7.0, abs=1e-9)
    window = t >= t[-1] - 3 * period
    assert centre.mean == pytest.approx(values[window].mean(), rel=1e-15)
    assert centre.mean != pytest.approx(7.0, abs=1e-3)  # the decay biases the plain mean
    assert gh.centre_of_swing(t, np.full_like(t, 2.0), glider).fit is None


def test_growth_rate_of_a_small_swing_is_the_real_part_of_the_eigenvalue(glider):
    V_eq, theta_eq = gh.equilibrium(glider)
    flight = gh.reference(glider, 1.01 * V_eq, theta_eq, 1500.0)
    rate = gh.growth_rate(flight, V_eq, (0.0, 1500.0))
    assert rate == pytest.approx(gh.eigenvalues(glider)[0].real, rel=1e-3)


def test_growth_rate_of_euler_beyond_its_limit_is_positive(glider):
    V_eq, theta_eq = gh.equilibrium(glider)
    flight = gh.simulate(glider, 1.01 * V_eq, theta_eq, 1000.0, 0.25)  # limit: 0.21 s
    lam = gh.eigenvalues(glider)[0]
    linear = math.log(abs(1 + 0.25 * lam)) / 0.25  # Euler's own growth, 1/s
    assert gh.growth_rate(flight, V_eq, (0.0, 500.0)) == pytest.approx(linear, rel=0.05)


def test_growth_rate_says_when_the_swing_has_died_out(glider):
    V_eq, theta_eq = gh.equilibrium(glider)
    steady = gh.simulate(glider, V_eq, theta_eq, 500.0, 0.25)  # no swing: peaks of round-off
    with pytest.raises(ValueError, match=r"flight: 0 speed peak.*the swing has died out"):
        gh.growth_rate(steady, V_eq)
    with pytest.raises(ValueError, match=r"window must be \(low, high\) with low < high"):
        gh.growth_rate(steady, V_eq, (1500.0, 200.0))


def test_first_intervals_of_a_small_swing_are_the_phugoid_period(glider):
    V_eq, theta_eq = gh.equilibrium(glider)
    flight = gh.reference(glider, 1.001 * V_eq, theta_eq, 120.0)
    assert gh.first_intervals(flight) == pytest.approx(gh.phugoid_period(glider), rel=1e-4)
    peaks = gh.velocity_peaks(flight).t
    assert gh.first_intervals(flight, 1) == peaks[1] - peaks[0]


def test_first_intervals_of_a_large_swing_are_longer_than_the_linear_period(glider):
    V_eq, theta_eq = gh.equilibrium(glider)
    flight = gh.reference(glider, 1.5 * V_eq, theta_eq, 120.0)
    assert gh.first_intervals(flight) > 1.005 * gh.phugoid_period(glider)  # 23.17 s, 23.03 s


def test_first_intervals_need_two_peaks(glider):
    V_eq, theta_eq = gh.equilibrium(glider)
    short = gh.simulate(glider, 1.01 * V_eq, theta_eq, 30.0, 0.25)  # one peak in 30 s
    with pytest.raises(ValueError, match="flight must have at least two speed peaks"):
        gh.first_intervals(short)
    with pytest.raises(ValueError, match="count must be a whole number"):
        gh.first_intervals(short, 1.5)


def test_step_difference_is_fine_minus_coarse_at_whole_seconds(glider):
    study = gh.step_difference(glider, "theta", -0.02702, 25.8, 20.0, 1 / 32)
    coarse = gh.frozen_equation(glider, "theta", -0.02702, 25.8, 20.0, 1 / 32)
    fine = gh.frozen_equation(glider, "theta", -0.02702, 25.8, 20.0, 1 / 64)
    assert list(study.seconds) == list(range(21))
    assert np.array_equal(study.coarse.values, coarse.values)
    assert np.array_equal(study.difference, fine.values[::64] - coarse.values[::32])


def test_step_difference_halves_with_the_step_as_euler_is_first_order(glider):
    largest = [np.abs(gh.step_difference(glider, "theta", -0.02702, 25.8, 200.0, dt).difference)
               .max() for dt in (1 / 32, 1 / 64)]
    assert largest[1] / largest[0] == pytest.approx(0.5, rel=0.02)


def test_step_difference_ends_where_a_run_stops(glider):
    # The report's text's angle, +0.02702 rad held with C_D = 1.15 kg/m: the speed reaches zero.
    climb = gh.step_difference(dataclasses.replace(glider, CD=1.15), "V", 25.8, 0.02702, 200.0,
                               0.5)
    assert climb.fine.status == "zero_speed"
    assert climb.seconds[-1] == int(min(climb.coarse.t[-1], climb.fine.t[-1]))
