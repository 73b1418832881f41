"""The "Try this" prompts under each explorer: what each says the reader will see, computed as
the explorer computes it (same helper calls, the prompt's values)."""

import math

import numpy as np
import pytest

import glider_helpers as gh

M, G = 390.0, 9.81  # the report's mass (kg) and g (m/s^2), every chapter's default
REPORT_GLIDER = gh.Glider(m=M, g=G, CD=0.04, CL=1.48)


# 01: explore_signs draws the direction field and the nullclines of gh.Glider(CD, CL).
def test_01_without_drag_the_speed_nullcline_is_level_flight():
    frictionless = gh.Glider(m=M, g=G, CD=0.0, CL=1.48)
    speeds = np.linspace(5.0, 80.0, 16)
    assert np.abs(gh.rhs(frictionless, speeds, 0.0)[0]).max() < 1e-12  # dV/dt = 0 along theta = 0
    assert (gh.rhs(frictionless, speeds, -0.1)[0] > 0).all()  # descending: faster, at any speed
    assert (gh.rhs(frictionless, speeds, 0.1)[0] < 0).all()  # climbing: slower


def test_01_case_1_coefficients_glide_at_about_26_m_s():
    V_eq, _ = gh.equilibrium(gh.Glider(m=M, g=G, CD=0.16, CL=5.75))
    assert V_eq == pytest.approx(26.0, abs=0.5)
    assert V_eq * 3.6 == pytest.approx(93.0, abs=2.0)  # the Cirrus' typical speed


def test_01_case_4_coefficients_dive_steeply():
    _, theta_eq = gh.equilibrium(gh.Glider(m=M, g=G, CD=1.15, CL=1.74))
    assert theta_eq == pytest.approx(-0.6, abs=0.05)  # "about -0.6 rad"


# 02: explore_angle_study differences Euler at dt and dt/2 on equation 2.2 alone.
def angle_difference(dt, CL=1.74, V=25.8, theta0=-0.02702, t_end=200.0):
    coarse = gh.frozen_equation(gh.Glider(m=M, g=G, CL=CL), "theta", theta0, V, t_end, dt)
    fine = gh.frozen_equation(gh.Glider(m=M, g=G, CL=CL), "theta", theta0, V, t_end, dt / 2)
    seconds = np.arange(0, int(t_end) + 1)
    return (fine.values[(seconds / (dt / 2)).round().astype(int)]
            - coarse.values[(seconds / dt).round().astype(int)])


def test_02_halving_the_step_halves_the_difference():
    ratio = np.abs(angle_difference(2.0**-6)).max() / np.abs(angle_difference(2.0**-5)).max()
    assert ratio == pytest.approx(0.5, abs=0.05)


def settled_angle(CL, V):
    """Where equation 2.2 alone takes the angle [rad] in 200 s at the frozen speed V [m/s]."""
    flight = gh.frozen_equation(gh.Glider(m=M, g=G, CL=CL), "theta", -0.02702, V, 200.0, 2.0**-5)
    return flight.values[-1]


def test_02_faster_the_angle_settles_higher():
    assert settled_angle(1.74, 25.8) == pytest.approx(-1.26, abs=0.005)
    assert settled_angle(1.74, 40.0) == pytest.approx(-0.76, abs=0.005)
    at_20_s = gh.frozen_equation(gh.Glider(m=M, g=G, CL=1.74), "theta", -0.02702, 40.0, 20.0,
                                 2.0**-5)
    assert at_20_s.values[-1] == pytest.approx(-0.71, abs=0.005)  # the figure's right edge


def test_02_little_lift_turns_the_path_nearly_vertical_and_is_the_worst_case():
    assert settled_angle(0.5, 25.8) == pytest.approx(-1.5, abs=0.02)
    worst = np.abs(angle_difference(2.0**-5, CL=0.5)).max()
    assert worst == pytest.approx(0.00099, abs=0.000005)
    assert worst > np.abs(angle_difference(2.0**-5, CL=1.74)).max()  # the report's "largest"


# 03: explore_flight flies gh.Glider(CD, CL) from (V_start, theta_start).
def test_03_case_1_glides_slower_and_swings_twice_as_often():
    case_1 = gh.Glider(m=M, g=G, CD=0.16, CL=5.74)
    assert gh.equilibrium(case_1)[0] == pytest.approx(26.0, abs=0.5)
    assert gh.phugoid_period(case_1) == pytest.approx(11.7, abs=0.05)
    assert gh.phugoid_period(REPORT_GLIDER) == pytest.approx(23.0, abs=0.05)


def test_03_a_start_on_the_steady_glide_hardly_swings():
    V_eq, _ = gh.equilibrium(REPORT_GLIDER)
    assert round(V_eq) == 51

    def swing(V_start, theta_start):
        flight = gh.reference(REPORT_GLIDER, V_start, theta_start, 600.0)
        return np.abs(flight.V - V_eq).max()

    assert swing(51.0, -0.02) < 0.05 * swing(30.0, -0.1)  # the explorer's default start


def test_03_little_drag_damps_slowly_and_glides_flatter():
    slippery = gh.Glider(m=M, g=G, CD=0.01, CL=1.48)
    assert gh.damping_ratio(slippery) < 0.3 * gh.damping_ratio(REPORT_GLIDER)
    assert abs(gh.equilibrium(slippery)[1]) < 0.3 * abs(gh.equilibrium(REPORT_GLIDER)[1])


# 04: explore_phase draws the converged and Euler (1/64 s) phase curves.
def test_04_small_drag_a_quarter_of_the_damping():
    slippery = gh.Glider(m=M, g=G, CD=0.01, CL=1.48)
    left_after_600_s = math.exp(gh.eigenvalues(slippery)[0].real * 600.0)
    assert left_after_600_s == pytest.approx(1 / 3, abs=0.03)
    assert gh.damping_ratio(slippery) / gh.damping_ratio(REPORT_GLIDER) == pytest.approx(
        0.25, abs=0.01)
    assert gh.damping_ratio(slippery) == pytest.approx(3 * math.sqrt(2) * 0.01 / (4 * 1.48),
                                                       rel=0.01)


def test_04_slow_and_steep_euler_stops_the_converged_flight_turns_over():
    euler = gh.simulate(REPORT_GLIDER, 1.0, 1.5, 150.0, 1 / 64)
    converged = gh.reference(REPORT_GLIDER, 1.0, 1.5, 150.0)
    assert euler.status == "zero_speed"
    assert converged.status == "ok"
    assert np.min(converged.theta) < 0 < converged.theta[0]  # over the top and down


def test_04_case_4_hardly_spirals():
    case_4 = gh.Glider(m=M, g=G, CD=1.15, CL=1.74)
    assert gh.damping_ratio(case_4) == pytest.approx(0.58, abs=0.01)
    # one turn: the amplitude falls by exp(-2 pi zeta / sqrt(1 - zeta^2)) per period
    zeta = gh.damping_ratio(case_4)
    assert math.exp(-2 * math.pi * zeta / math.sqrt(1 - zeta**2)) < 0.02


# 05: explore_trim draws the speed polar of gh.Sailplane(polar, mass) and the trim for a speed.
@pytest.fixture
def polar():
    return gh.DragPolar.with_best_glide(37.0, e=0.9, AR=22.5)


def cirrus(polar, mass=M):
    return gh.Sailplane(polar, m=mass, g=G, rho=1.225, wing_area=10.0)


def test_05_a_lighter_glider_flies_the_same_polar_slower(polar):
    trim = cirrus(polar, 250.0).trim_for_speed(78.0 / 3.6)
    assert round(float(polar.lift_to_drag(trim)), 1) == 37.0  # what the title shows at 78 km/h
    heavy = cirrus(polar).speed_polar([polar.CL_best_glide])
    light = cirrus(polar, 250.0).speed_polar([polar.CL_best_glide])
    assert light.V[0] / heavy.V[0] == pytest.approx(math.sqrt(250 / 390), rel=1e-9)
    assert light.sink[0] / heavy.sink[0] == pytest.approx(math.sqrt(250 / 390), rel=1e-9)
    assert (round(3.6 * light.V[0]), round(3.6 * heavy.V[0])) == (78, 97)
    assert light.lift_to_drag[0] == pytest.approx(37.0, abs=0.05)


def test_05_fast_a_poor_glide_and_a_long_phugoid(polar):
    trim = cirrus(polar).trim_for_speed(220.0 / 3.6)
    assert float(polar.lift_to_drag(trim)) == pytest.approx(13.8, abs=0.05)
    assert gh.phugoid_period(cirrus(polar).glider(trim)) == pytest.approx(27.8, abs=0.05)


def test_05_slow_beyond_the_stall(polar):
    trim = cirrus(polar).trim_for_speed(70.0 / 3.6)
    assert trim == pytest.approx(1.65, abs=0.005)
    assert trim > 1.4  # the assumed c_L,max of chapters 4 and 5


# The explorers' titles (gh.describe_glide, 01, 03 and 04) show the numbers the prompts promise.
@pytest.mark.parametrize(("CD", "CL", "promised"), [
    (0.16, 5.74, "(93 km/h)"),  # 01: case 1 glides at the Cirrus' typical speed
    (1.15, 1.74, "at -0.584 rad"),  # 01: case 4, "about -0.6 rad"
    (0.16, 5.74, "phugoid period 11.7 s"),  # 03: case 1 swings twice as often
    (0.04, 1.48, "phugoid period 23.0 s"),  # 03: "instead of 23.0 s"
    (1.15, 1.74, "damping ratio 0.58"),  # 04: case 4 hardly spirals
])
def test_an_explorer_title_shows_the_promised_number(CD, CL, promised):
    assert promised in gh.describe_glide(gh.Glider(m=M, g=G, CD=CD, CL=CL))


def test_04_the_title_says_how_much_of_the_swing_is_left():
    lam = gh.eigenvalues(gh.Glider(m=M, g=G, CD=0.01, CL=1.48))[0]
    assert f"{math.exp(lam.real * 600.0):.2f}" == "0.31"  # "still a third of its start"


def test_a_glider_that_does_not_oscillate_says_so():
    overdamped = gh.Glider(m=M, g=G, CD=20.0, CL=1.0)  # zeta > 1: real eigenvalues
    assert gh.describe_glide(overdamped).endswith("no phugoid (real eigenvalues)")
