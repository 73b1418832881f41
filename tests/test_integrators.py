"""Fixed-step integrators against independent facts and the converged reference."""

import math

import numpy as np
import pytest

import glider_helpers as gh


def specific_energy(flight, g):
    return 0.5 * np.asarray(flight.V) ** 2 + g * np.asarray(flight.y)


def test_energy_is_conserved_without_drag():
    glider = gh.Glider(CD=0.0)
    flight = gh.simulate(glider, 30.0, -0.1, 600.0, 1 / 64, "rk4")
    energy = specific_energy(flight, glider.g)
    assert flight.status == "ok"
    assert np.max(np.abs(energy / energy[0] - 1)) < 1e-6


def test_energy_decreases_at_every_step_with_drag(glider):
    flight = gh.simulate(glider, 30.0, -0.1, 600.0, 1 / 64, "rk4")
    assert np.all(np.diff(specific_energy(flight, glider.g)) < 0)


@pytest.mark.parametrize(("method", "order"), [("euler", 1), ("rk4", 4)])
def test_observed_order_of_convergence(glider, method, order):
    # One component (V [m/s]) at one time, from three nested steps.
    coarse = 1 / 32 if method == "euler" else 1 / 4
    V_end = [gh.simulate(glider, 30.0, -0.1, 50.0, coarse / 2**k, method).V[-1] for k in range(3)]
    assert gh.observed_order(*V_end) == pytest.approx(order, abs=0.15)


def test_report_section_4_5_velocity_peaks_on_the_grid(glider):
    flight = gh.simulate(glider, 5.0, -0.2, 70.0, 1 / 64)
    peaks = gh.velocity_peaks(flight, refine=False)
    assert peaks.t[:3] == pytest.approx([11.546875, 34.953125, 58.265625], abs=1e-12)
    assert np.round(peaks.V[:3], 7) == pytest.approx([82.9064880, 78.2344283, 74.2331653],
                                                     abs=1e-12)


def test_rk4_agrees_with_reference_on_x_2000(glider, flight_4_4_reference):
    rk4 = gh.simulate(glider, 5.0, -0.2, 2000.0, 0.25, "rk4")
    assert flight_4_4_reference.status == "ok"
    assert abs(rk4.x[-1] - flight_4_4_reference.x[-1]) < 1.0


def test_reference_is_converged(glider, flight_4_4_reference):
    looser = gh.reference(glider, 5.0, -0.2, 2000.0, rtol=1e-10, atol=1e-10)
    assert looser.final == pytest.approx(flight_4_4_reference.final, rel=1e-7)


def test_reference_dense_output_and_grid(glider, flight_4_4_reference):
    sampled = gh.reference(glider, 5.0, -0.2, 2000.0, dt=1.0)
    assert sampled.t == pytest.approx(np.arange(2001.0))
    assert sampled.final == pytest.approx(flight_4_4_reference.final, rel=1e-9)
    assert flight_4_4_reference.dense(1000.0) == pytest.approx(
        [sampled.V[1000], sampled.theta[1000], sampled.x[1000], sampled.y[1000]], rel=1e-9)


def test_euler_takes_round_t_end_over_dt_steps(glider):
    flight = gh.simulate(glider, 30.0, -0.1, 1.0, 0.3)
    assert flight.steps == 3
    assert flight.t == pytest.approx([0.0, 0.3, 0.6, 0.9])


def test_euler_step_is_the_report_update(glider):
    flight = gh.simulate(glider, 30.0, -0.1, 0.5, 0.5)
    dV, dtheta, dx, dy = gh.rhs(glider, 30.0, -0.1)
    assert [flight.V[1], flight.theta[1], flight.x[1], flight.y[1]] == pytest.approx(
        [30.0 + 0.5 * dV, -0.1 + 0.5 * dtheta, 0.5 * dx, 0.5 * dy], rel=1e-15)


def test_steady_glide_stays_put(glider):
    V_eq, theta_eq = gh.equilibrium(glider)
    flight = gh.simulate(glider, V_eq, theta_eq, 100.0, 0.5, "rk4")
    assert np.ptp(flight.V) < 1e-9
    assert flight.x[-1] == pytest.approx(V_eq * math.cos(theta_eq) * 100.0, rel=1e-12)


def test_sampling_keeps_every_kth_step_and_the_last(glider):
    full = gh.simulate(glider, 30.0, -0.1, 10.0, 0.1, "rk4")
    sampled = gh.simulate(glider, 30.0, -0.1, 10.0, 0.1, "rk4", sample_every=30)
    assert sampled.t == pytest.approx([0.0, 3.0, 6.0, 9.0, 10.0])
    assert sampled.x == pytest.approx(full.x[[0, 30, 60, 90, 100]], rel=1e-15)
    ends = gh.simulate(glider, 30.0, -0.1, 10.0, 0.1, "rk4", sample_every=None)
    assert ends.t == pytest.approx([0.0, 10.0])
    assert ends.final == pytest.approx(full.final, rel=1e-15)


# A slow vertical climb: the exact path comes within ~1e-3 m/s of zero speed.
CLIMB = (2.0, math.pi / 2)


@pytest.mark.parametrize("method", ["euler", "rk4"])
def test_slow_vertical_climb_stalls_with_a_message(glider, method):
    flight = gh.simulate(glider, *CLIMB, 10.0, 1 / 64, method)
    assert flight.status == "zero_speed"
    assert flight.t[-1] == pytest.approx(0.2, abs=0.02)
    assert "speed reaches zero after t = " in flight.message
    assert "smaller dt" in flight.message
    for values in (flight.V, flight.theta, flight.x, flight.y):
        assert np.isfinite(values).all()
    assert (flight.V > 0).all()


def test_reference_flies_the_climb_through(glider):
    flight = gh.reference(glider, *CLIMB, 10.0)
    assert flight.status == "ok"
    assert 0 < flight.V.min() < 5e-3
    assert flight.theta[-1] > math.pi / 2  # it looped over the top, backwards


def test_reference_stalls_when_speed_reaches_zero_within_its_tolerance(glider):
    # Straight up at 1 cm/s the path turns only at V ~ 1e-12 m/s: below what
    # atol = 1e-9 resolves, so the speed event fires as V hits zero at V0/g.
    flight = gh.reference(glider, 0.01, math.pi / 2, 1.0, rtol=1e-6, atol=1e-9)
    assert flight.status == "zero_speed"
    assert flight.t[-1] == pytest.approx(0.01 / glider.g, rel=1e-6)
    assert flight.final[0] == pytest.approx(0.0, abs=1e-9)  # the event's root
    assert (flight.V[:-1] > 1e-6).all()
    assert "speed reaches zero" in flight.message


def test_non_finite_state_is_diverged():
    glider = gh.Glider(CD=0.0, CL=1e-3, m=1e-3)
    flight = gh.simulate(glider, 1e200, 0.0, 10.0, 1.0)
    assert flight.status == "diverged"
    assert np.isfinite(flight.V).all()
    assert "diverged at t = " in flight.message


@pytest.mark.parametrize("method", ["euler", "rk4"])
@pytest.mark.parametrize("sample_every", [1, 7, None])
def test_batch_equals_separate_runs(glider, method, sample_every):
    starts = [(5.0, -0.2), CLIMB, (30.0, 0.1), (40.0, -math.pi / 4)]
    V0, theta0 = (np.array(column) for column in zip(*starts, strict=True))
    batch = gh.simulate(glider, V0, theta0, 20.0, 1 / 64, method, sample_every=sample_every)
    assert list(batch.status) == ["ok", "zero_speed", "ok", "ok"]
    assert batch.V.shape == (batch.t.size, 4)
    for index, (V_start, theta_start) in enumerate(starts):
        alone = gh.simulate(glider, V_start, theta_start, 20.0, 1 / 64, method,
                            sample_every=sample_every)
        member = batch.member(index)
        assert member.status == alone.status
        assert member.message == alone.message
        for name in ("t", "V", "theta", "x", "y"):
            assert np.array_equal(getattr(member, name), getattr(alone, name)), name


def test_batch_masks_what_follows_a_stall(glider):
    batch = gh.simulate(glider, np.array([2.0, 30.0]), np.array([math.pi / 2, 0.0]), 5.0, 1 / 64)
    assert np.ma.count_masked(batch.V[:, 1]) == 0
    assert np.ma.count_masked(batch.V[:, 0]) == batch.t.size - (batch.steps[0] + 1)
    assert np.isfinite(np.ma.getdata(batch.V)).all()


def test_frozen_speed_equation_against_its_closed_form(glider):
    # theta frozen at 0: m dV/dt = -C_D V**2, so V(t) = V0 / (1 + C_D V0 t / m).
    solution = gh.frozen_equation(glider, "V", 25.8, 0.0, 200.0)
    exact = 25.8 / (1 + glider.CD * 25.8 * solution.t / glider.m)
    assert solution.status == "ok"
    assert solution.t == pytest.approx(np.arange(201.0))
    assert solution.values == pytest.approx(exact, rel=1e-10)
    def euler_error(dt):
        euler = gh.frozen_equation(glider, "V", 25.8, 0.0, 200.0, dt)
        return np.max(np.abs(euler.values - 25.8 / (1 + glider.CD * 25.8 * euler.t / glider.m)))

    assert euler_error(0.5) == pytest.approx(0.00621, abs=5e-6)
    assert euler_error(1.0) / euler_error(0.5) == pytest.approx(2.0, abs=0.01)  # first order


@pytest.mark.parametrize(("t_end", "dt", "steps"), [(0.3, 0.1, 3), (1.0, 0.1, 10), (0.7, 0.1, 7),
                                                    (2.0, 1 / 3, 6)])
def test_step_count_is_round_t_end_over_dt_everywhere(glider, t_end, dt, steps):
    assert gh.simulate(glider, 30.0, -0.1, t_end, dt).steps == steps
    assert gh.simulate(glider, 30.0, -0.1, t_end, dt, "rk4").t.size == steps + 1
    assert gh.frozen_equation(glider, "V", 30.0, 0.0, t_end, dt).t.size == steps + 1
    assert gh.reference(glider, 30.0, -0.1, t_end, dt=dt).t.size == steps + 1


def test_a_step_that_lands_exactly_on_zero_speed_stops_there():
    # m = 1, C_D = 0, straight up: dV/dt = -g exactly, so V0 = g dt reaches V = 0.0 in one step.
    glider = gh.Glider(m=1.0, CD=0.0)
    V0 = glider.g * 0.5
    assert V0 + 0.5 * gh.rhs(glider, V0, math.pi / 2)[0] == 0.0
    alone = gh.simulate(glider, V0, math.pi / 2, 2.0, 0.5)
    batch = gh.simulate(glider, np.array([V0, 30.0]), np.array([math.pi / 2, 0.0]), 2.0, 0.5)
    assert alone.status == batch.status[0] == "zero_speed"
    assert alone.steps == batch.steps[0] == 0
    assert alone.message == batch.message[0]
    assert "V = 0 m/s <= 0" in alone.message
    assert batch.status[1] == "ok"


def test_euler_is_the_report_appendix_c_loop(glider):
    from benchmark import appendix_c  # the report's loop, as printed

    _, report = appendix_c(30.0, -0.1, 600.0, 64)
    euler = gh.simulate(glider, 30.0, -0.1, 600.0, 1 / 64)
    for k, name in enumerate(("V", "theta", "x", "y")):
        difference = np.max(np.abs(getattr(euler, name) - report[k]))
        assert difference <= 1e-12 * np.max(np.abs(report[k])), name  # round-off only


@pytest.mark.parametrize("sample_every", [1, 7, None])
def test_a_fixed_step_flight_ends_where_it_comes_down_to_the_ground(glider, sample_every):
    """Euler's touchdown is on its own path: where touchdown() finds it on the whole flight."""
    whole = gh.simulate(glider, 30.0, -0.1, 600.0, 1 / 64)
    landed = gh.simulate(glider, 30.0, -0.1, 600.0, 1 / 64, ground=-500.0,
                         sample_every=sample_every)
    crossing = gh.touchdown(whole, ground=-500.0)
    assert landed.ok and landed.message.startswith("reached the ground, y = -500 m")
    assert landed.y[-1] == -500.0
    assert landed.t[-1] == pytest.approx(crossing.t, rel=1e-12)
    assert landed.x[-1] == pytest.approx(crossing.x, rel=1e-12)
    assert landed.V[-1] == pytest.approx(crossing.V, rel=1e-12)
    assert np.all(np.asarray(landed.y)[:-1] > -500.0)
    assert landed.steps == math.ceil(crossing.t / (1 / 64))


def test_rk4s_touchdown_is_the_converged_one_to_its_accuracy(glider):
    rk4 = gh.simulate(glider, 30.0, -0.1, 600.0, 0.25, "rk4", ground=-500.0)
    converged = gh.reference(glider, 30.0, -0.1, 600.0, ground=-500.0)
    assert rk4.t[-1] == pytest.approx(converged.t[-1], abs=1e-3)
    assert rk4.x[-1] == pytest.approx(converged.x[-1], abs=0.05)


def test_ground_is_refused_above_the_start_and_for_a_batch(glider):
    with pytest.raises(ValueError, match="ground must be below y0"):
        gh.simulate(glider, 30.0, -0.1, 10.0, 0.5, y0=100.0, ground=100.0)
    with pytest.raises(ValueError, match="ground ends a single flight"):
        gh.simulate(glider, [30.0, 20.0], -0.1, 10.0, 0.5, ground=-5.0)
    with pytest.raises(ValueError, match="ground must be"):
        gh.simulate(glider, 30.0, -0.1, 10.0, 0.5, ground=float("nan"))


def test_a_step_beyond_the_stability_limit_says_so_in_the_message(glider):
    limit = gh.stability_limit("euler", gh.eigenvalues(glider)[0])
    inside = gh.simulate(glider, 30.0, -0.1, 100.0, 0.9 * limit)
    beyond = gh.simulate(glider, 30.0, -0.1, 100.0, 1.1 * limit)
    huge = gh.simulate(glider, 30.0, -0.1, 1e9, 1e9)
    assert "stability limit" not in inside.message
    assert f"Euler's stability limit on this glider's phugoid, {limit:.3g} s" in beyond.message
    assert "the method's, not the model's" in huge.message
    batch = gh.simulate(glider, [30.0, 20.0], -0.1, 100.0, 1.1 * limit)
    assert all("stability limit" in message for message in batch.message)


@pytest.mark.parametrize("ground", [None, 0.0])
def test_dense_output_at_many_times_is_scipys_to_the_last_bit(glider, ground):
    # The reference evaluates many times at once; scipy's OdeSolution, time by time segment.
    flight = gh.reference(glider, 60.0, 0.0, 400.0, y0=500.0, ground=ground)
    scipy_solution = flight.dense.solution
    rng = np.random.default_rng(2017)
    end = float(flight.t[-1])
    for times in (np.arange(0.0, end, 1 / 64), flight.t, rng.uniform(-5.0, end + 5.0, 999),
                  np.sort(rng.uniform(0.0, end, 50))[::-1], np.array([end])):
        assert np.array_equal(flight.dense(times), scipy_solution(times))
    for time in (0.0, float(flight.t[7]), end / 3):
        assert np.array_equal(flight.dense(time), scipy_solution(time))


def test_batch_whose_members_all_stop_keeps_each_last_state(glider):
    # Both climb straight up slowly and stop, at different steps; the rest of the batch's rows
    # hold each one's last valid state, as a member they are what a separate run gives.
    V0, theta0 = np.array([2.0, 3.0]), np.array([math.pi / 2, 1.4])
    batch = gh.simulate(glider, V0, theta0, 30.0, 1 / 16, sample_every=3)
    assert list(batch.status) == ["zero_speed", "zero_speed"]
    assert batch.steps[0] != batch.steps[1]
    for index in range(2):
        alone = gh.simulate(glider, V0[index], theta0[index], 30.0, 1 / 16, sample_every=3)
        member = batch.member(index)
        assert member.message == alone.message
        for name in ("t", "V", "theta", "x", "y"):
            assert np.array_equal(getattr(member, name), getattr(alone, name)), name
        beneath = np.ma.getdata(batch.V)[batch.t > alone.t[-1], index]
        assert beneath.size and (beneath == alone.V[-1]).all()
    assert np.array_equal(batch.final[:, 0], gh.simulate(glider, 2.0, math.pi / 2, 30.0,
                                                         1 / 16).final)


def test_batch_with_members_that_stop_and_diverge_equals_separate_runs():
    glider = gh.Glider(CD=0.0, CL=1e-3, m=1e-3)  # a start at 1e200 m/s overflows in a step
    starts = [(1e200, 0.0), (30.0, 0.1), (2.0, math.pi / 2), (20.0, -0.3)]
    V0, theta0 = (np.array(column) for column in zip(*starts, strict=True))
    for method in ("euler", "rk4"):
        batch = gh.simulate(glider, V0, theta0, 10.0, 0.01, method, sample_every=4)
        assert batch.status[0] == "diverged"
        for index, (V_start, theta_start) in enumerate(starts):
            alone = gh.simulate(glider, V_start, theta_start, 10.0, 0.01, method,
                                sample_every=4)
            member = batch.member(index)
            assert (member.status, member.message) == (alone.status, alone.message)
            for name in ("t", "V", "theta", "x", "y"):
                assert np.array_equal(getattr(member, name), getattr(alone, name)), name
