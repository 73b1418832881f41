"""The symbolic model and what is derived from it: equilibrium, Jacobian, eigenvalues."""

import dataclasses
import math
import re
import sys

import matplotlib.pyplot as plt
import numpy as np
import pytest
import scipy.optimize
import sympy as sp
from conftest import TABLE_4_1

import glider_helpers as gh


def test_closed_forms_are_what_sympy_derives():
    M = gh.MODEL
    assert sp.simplify(M.theta_eq + sp.atan(M.C_D / M.C_L)) == 0
    closed_V = sp.sqrt(M.m * M.g * sp.cos(M.theta_eq) / M.C_L)
    assert sp.simplify(M.V_eq - closed_V) == 0


@pytest.mark.parametrize(("CD", "CL"), [*TABLE_4_1, (0.5, 6.0), (1.0, 0.5)])
def test_the_phugoid_in_closed_form_is_the_eigenvalues(CD, CL):
    """zeta = 3 sin|theta_eq| / (2 sqrt 2), T = 2 pi V_eq / (g sqrt(2 - 9/4 sin^2 theta_eq))."""
    glider = gh.Glider(CD=CD, CL=CL)
    V_eq, theta_eq = gh.equilibrium(glider)
    sin_glide = math.sin(-theta_eq)
    assert gh.damping_ratio(glider) == pytest.approx(3 * sin_glide / (2 * math.sqrt(2)),
                                                     rel=1e-12)
    period = 2 * math.pi * V_eq / (glider.g * math.sqrt(2 - 9 / 4 * sin_glide**2))
    assert gh.phugoid_period(glider) == pytest.approx(period, rel=1e-12)


def test_a_glide_steeper_than_zeta_one_has_no_phugoid():
    # zeta = 1 where sin|theta_eq| = 2 sqrt(2) / 3, i.e. C_D / C_L = 2 sqrt(2): steeper, no swing.
    steep = gh.Glider(CD=2 * math.sqrt(2) * 1.01, CL=1.0)
    assert gh.damping_ratio(steep) == pytest.approx(1.0, abs=1e-12)  # |lambda|'s ratio saturates
    with pytest.raises(ValueError, match="does not oscillate"):
        gh.phugoid_period(steep)


@pytest.mark.parametrize(("CD", "CL"), list(TABLE_4_1))
def test_equilibrium_is_a_fixed_point(CD, CL):
    glider = gh.Glider(CD=CD, CL=CL)
    V_eq, theta_eq = gh.equilibrium(glider)
    dV, dtheta, _, _ = gh.rhs(glider, V_eq, theta_eq)
    assert abs(dV) < 1e-10
    assert abs(dtheta) < 1e-10


@pytest.mark.parametrize(("CD", "CL"), list(TABLE_4_1))
def test_equilibrium_matches_equations_4_1_and_4_2(CD, CL):
    glider = gh.Glider(CD=CD, CL=CL)
    V_eq, theta_eq = gh.equilibrium(glider)
    assert theta_eq == pytest.approx(-math.atan(CD / CL), rel=1e-14)
    V_closed = math.sqrt(glider.m * glider.g * math.cos(theta_eq) / CL)
    assert V_eq == pytest.approx(V_closed, rel=1e-14)


@pytest.mark.parametrize(("CD", "CL"), list(TABLE_4_1))
def test_jacobian_matches_central_differences(CD, CL):
    glider = gh.Glider(CD=CD, CL=CL)
    V_eq, theta_eq = gh.equilibrium(glider)
    steps = (1e-5 * V_eq, 1e-6)
    numeric = np.empty((2, 2))
    for col, h in enumerate(steps):
        shift = np.zeros(2)
        shift[col] = h
        plus = np.array(gh.rhs(glider, V_eq + shift[0], theta_eq + shift[1])[:2])
        minus = np.array(gh.rhs(glider, V_eq - shift[0], theta_eq - shift[1])[:2])
        numeric[:, col] = (plus - minus) / (2 * h)
    assert gh.jacobian(glider) == pytest.approx(numeric, rel=1e-6, abs=1e-9)


def test_numeric_rhs_is_the_sympy_expression(glider):
    M = gh.MODEL
    state = {M.V: 37.0, M.theta: 0.3}
    params = glider.substitutions
    exact = [float(e.subs({**state, **params})) for e in M.rhs]
    assert gh.rhs(glider, 37.0, 0.3) == pytest.approx(exact, rel=1e-14)


@pytest.mark.parametrize(("CD", "CL"), list(TABLE_4_1))
def test_table_4_1_to_the_printed_digits(CD, CL):
    theta_report, V_report, period_report = TABLE_4_1[(CD, CL)]
    glider = gh.Glider(CD=CD, CL=CL)
    V_eq, theta_eq = gh.equilibrium(glider)
    assert round(theta_eq, 5) == theta_report
    assert round(V_eq, 2) == pytest.approx(V_report, abs=0.011)  # printed 195.20 for 195.205
    assert round(gh.phugoid_period(glider), 3) == period_report


# Appendix E prints MathCAD's eigenvalues with 20 digits.  MathCAD used the
# literal 61.85386 for sqrt(m g) = 61.8538600250..., so only ~10 digits are the
# model's; those are checked here.
APPENDIX_E = {
    (0.155, 5.746): -0.015380249117859692743 + 0.53752823314043435729j,
    (0.04, 1.48): -0.0078206583347437412573 + 0.27280287815901961412j,
    (0.009, 0.1): -0.0067570956236706587345 + 0.070749165469117760089j,
    (1.15, 1.74): -0.18943773365304595807 + 0.26275380565632381246j,
}


@pytest.mark.parametrize(("CD", "CL"), list(APPENDIX_E))
def test_appendix_e_eigenvalues(CD, CL):
    lam = gh.eigenvalues(gh.Glider(CD=CD, CL=CL))
    report = APPENDIX_E[(CD, CL)]
    assert lam[0] == pytest.approx(report, rel=1e-9)
    assert lam[1] == pytest.approx(report.conjugate(), rel=1e-9)
    assert lam[0].imag > 0


def test_damping_ratio_and_period_from_eigenvalues(glider):
    lam = gh.eigenvalues(glider)[0]
    assert gh.damping_ratio(glider) == pytest.approx(-lam.real / abs(lam))
    assert gh.phugoid_period(glider) == pytest.approx(2 * math.pi / lam.imag)
    assert 0 < gh.damping_ratio(glider) < 1


def test_drag_free_glider_is_undamped():
    glider = gh.Glider(CD=0.0)
    assert gh.equilibrium(glider)[1] == 0.0
    assert gh.damping_ratio(glider) == pytest.approx(0.0, abs=1e-15)


def test_the_helper_defaults_are_the_report_values():
    # Table 2.1 and Section 3.1.4: what every notebook relies on when it passes nothing.
    assert gh.Glider().arguments == {"m": 390.0, "g": 9.81, "C_D": 0.04, "C_L": 1.48}
    assert gh.RHO_SEA_LEVEL == 1.225
    plane = gh.Sailplane(gh.DragPolar(0.01, 0.9, 22.5))
    assert (plane.m, plane.g, plane.rho, plane.wing_area) == (390.0, 9.81, 1.225, 10.0)
    assert gh.lumped(1.0) == pytest.approx(6.125, rel=1e-15)  # 1/2 rho S with S = 10 m**2


def test_the_reference_defaults_to_rtol_and_atol_1e_12(glider):
    default = gh.reference(glider, 30.0, -0.1, 50.0)
    explicit = gh.reference(glider, 30.0, -0.1, 50.0, rtol=1e-12, atol=1e-12)
    looser = gh.reference(glider, 30.0, -0.1, 50.0, rtol=1e-11, atol=1e-11)
    assert np.array_equal(default.final, explicit.final)
    assert default.rhs_evaluations > looser.rhs_evaluations


def thrust_rates(V, theta, m, g, C_D, C_L, T):
    """The report's equations with a constant thrust T [N] along the path."""
    dV, dtheta, dx, dy = gh.report_rates(V, theta, m, g, C_D, C_L)
    return dV + T / m, dtheta, dx, dy


THRUST = gh.Parameter("T", "T", "N", 0.0, 1e12, 0.0)


@pytest.fixture(scope="module")
def thrust_glider():
    """The glider class of the report's model with a thrust term, derived the same way."""
    return gh.glider_class(gh.derive_model(thrust_rates, (*gh.PARAMETERS, THRUST)), "ThrustGlider")


@pytest.mark.parametrize("thrust", [0.0, 100.0, 1500.0])
def test_a_model_with_one_more_term_goes_through_the_same_path(thrust_glider, thrust):
    glider = thrust_glider(T=thrust)
    V_eq, theta_eq = gh.equilibrium(glider)
    assert max(abs(r) for r in gh.rhs(glider, V_eq, theta_eq)[:2]) < 1e-10  # a fixed point
    weight = glider.m * glider.g
    assert theta_eq == pytest.approx(-math.asin((glider.CD * V_eq**2 - thrust) / weight), abs=1e-12)
    steps = (1e-5 * V_eq, 1e-6)
    numeric = np.empty((2, 2))
    for col, h in enumerate(steps):
        shift = np.eye(2)[col] * h
        plus = np.array(gh.rhs(glider, V_eq + shift[0], theta_eq + shift[1])[:2])
        minus = np.array(gh.rhs(glider, V_eq - shift[0], theta_eq - shift[1])[:2])
        numeric[:, col] = (plus - minus) / (2 * h)
    assert gh.jacobian(glider) == pytest.approx(numeric, rel=1e-6, abs=1e-9)
    if thrust == 0.0:  # the term at 0 is the report's glider (its own expressions: last bits)
        assert gh.equilibrium(glider) == pytest.approx(gh.equilibrium(gh.Glider()), rel=1e-14)
        assert gh.jacobian(glider) == pytest.approx(gh.jacobian(gh.Glider()), rel=1e-13)


def test_the_parameters_are_written_once():
    assert [f.name for f in dataclasses.fields(gh.Glider)] == [p.field for p in gh.PARAMETERS]
    assert [s.name for s in gh.MODEL.parameters] == [p.symbol for p in gh.PARAMETERS]
    assert gh.Glider() == gh.Glider(**{p.field: p.default for p in gh.PARAMETERS})


def test_thrust_that_no_glide_can_balance_is_refused_by_name(thrust_glider):
    # Past the weight no steady glide holds the path (sin(theta_eq) would exceed 1).
    too_much = thrust_glider(T=5000.0)
    for derived in (gh.equilibrium, gh.jacobian, gh.eigenvalues, gh.phugoid_period):
        with pytest.raises(ValueError, match=r"no steady glide .*T = 5000 N \(default 0\)"):
            derived(too_much)
    with pytest.raises(ValueError, match=r"T must be in \[0, 1e\+12\] N"):
        thrust_glider(T=-1.0)
    # Its direction field is drawn all the same: only the steady glide's star is missing.
    ax = gh.plot_direction_field(too_much)
    assert ax.collections and not [line for line in ax.lines if line.get_marker() == "*"]
    plt.close(ax.figure)


SCALE_HEIGHT = gh.Parameter("H", "H", "m", 1.0, 1e6, 8500.0, "scale height of the air")


def thin_air_rates(V, theta, y, m, g, C_D, C_L, H):
    """The report's equations in air whose density falls as exp(-y/H) with height y [m]:
    both lumped coefficients scale with the density."""
    density = sp.exp(-y / H)
    return gh.report_rates(V, theta, m, g, C_D * density, C_L * density)


@pytest.fixture(scope="module")
def thin_air_glider():
    model = gh.derive_model(thin_air_rates, (*gh.PARAMETERS, SCALE_HEIGHT))
    return gh.glider_class(model, "ThinAirGlider")()


def test_a_model_whose_air_thins_with_height(thin_air_glider):
    glider, y = thin_air_glider, 3000.0
    V_sea, theta_sea = gh.equilibrium(glider)
    assert (V_sea, theta_sea) == pytest.approx(gh.equilibrium(gh.Glider()), rel=1e-14)
    V_eq, theta_eq = gh.equilibrium(glider, y=y)
    assert V_eq == pytest.approx(V_sea * math.exp(y / (2 * glider.H)), rel=1e-13)
    assert theta_eq == pytest.approx(theta_sea, abs=1e-15)
    rates = gh.rhs(glider, V_eq, theta_eq, y)
    assert max(abs(r) for r in rates[:2]) < 1e-12  # a fixed point at that height
    assert gh.rhs(glider, V_eq, theta_eq)[0] != pytest.approx(0.0, abs=1e-6)  # not at y = 0
    numeric = np.empty((2, 2))
    for col, h in enumerate((1e-5 * V_eq, 1e-6)):
        shift = np.eye(2)[col] * h
        plus = np.array(gh.rhs(glider, V_eq + shift[0], theta_eq + shift[1], y)[:2])
        minus = np.array(gh.rhs(glider, V_eq - shift[0], theta_eq - shift[1], y)[:2])
        numeric[:, col] = (plus - minus) / (2 * h)
    assert gh.jacobian(glider, y=y) == pytest.approx(numeric, rel=1e-6, abs=1e-9)
    # Thinner air, faster glide: the phugoid is slower by the same factor as V_eq.
    assert gh.phugoid_period(glider, y) == pytest.approx(
        gh.phugoid_period(glider) * math.exp(y / (2 * glider.H)), rel=1e-12)
    assert gh.damping_ratio(glider, y) == pytest.approx(gh.damping_ratio(glider), rel=1e-12)


def test_a_glide_in_thinning_air_slows_as_it_sinks_into_denser_air(thin_air_glider):
    glider = thin_air_glider
    V_eq, theta_eq = gh.equilibrium(glider, y=3000.0)
    flight = gh.reference(glider, V_eq, theta_eq, 120.0, y0=3000.0)
    assert flight.y[-1] < 3000.0 - 150.0
    # The height changes slowly against the phugoid: the glide follows the local steady glide.
    assert flight.V[-1] == pytest.approx(gh.equilibrium(glider, y=flight.y[-1])[0], rel=1e-4)
    assert flight.V[-1] < V_eq


def test_the_report_results_do_not_depend_on_the_new_height_argument(glider):
    assert gh.equilibrium(glider, y=1234.0) == gh.equilibrium(glider)
    assert np.array_equal(gh.jacobian(glider, y=1234.0), gh.jacobian(glider))


def test_what_a_student_calls_is_what_they_read():
    import inspect

    for step in (gh.euler_step, gh.rk4_step):
        source = inspect.getsource(step)
        assert source.startswith("@accepts(") and f"def {step.__name__}(" in source
        assert step.__wrapped__.__code__.co_firstlineno > 0
        assert gh.STEPS[step.__name__.split("_")[0]] is step.__wrapped__
    assert "class Glider(" in inspect.getsource(gh.Glider)
    for field in ("m : float", "CD : float", "[kg/m], in [0, 1e+12]"):
        assert field in gh.Glider.__doc__
    helper = inspect.getsource(gh)
    assert "ROUNDOFF" not in helper and "2**-48" not in helper


def induced_drag_rates(V, theta, m, g, C_D, C_L, K):
    """Drag with an induced part, D = C_D V**2 + K / V**2: two forward steady glides."""
    return ((-(C_D * V**2 + K / V**2) - m * g * sp.sin(theta)) / m,
            (C_L * V**2 - m * g * sp.cos(theta)) / (m * V), V * sp.cos(theta), V * sp.sin(theta))


INDUCED_TABLE = (*gh.PARAMETERS, gh.Parameter("K", "K", "kg m**3/s**2", 0.0, 1e12, 1e5,
                                              "induced drag: C_D V**2 + K / V**2"))


@pytest.fixture(scope="module")
def induced_drag_glider():
    return gh.glider_class(gh.derive_model(induced_drag_rates, INDUCED_TABLE), "Induced")()


def test_of_two_steady_glides_the_stable_one_is_taken(induced_drag_glider):
    # The slow steep dive (5.11 m/s at -1.561 rad, a saddle) is sympy's first root; the glide
    # is the stable one, which a root finder confirms from a start near it.
    V_eq, theta_eq = gh.equilibrium(induced_drag_glider)
    lam = gh.eigenvalues(induced_drag_glider)
    assert (lam.real < 0).all() and lam[0].imag > 0.2  # a phugoid
    found = scipy.optimize.fsolve(lambda u: gh.rhs(induced_drag_glider, u[0], u[1])[:2],
                                  [40.0, -0.1], xtol=1e-13)
    assert (V_eq, theta_eq) == pytest.approx(tuple(found), rel=1e-9)
    assert V_eq == pytest.approx(50.826, abs=1e-3) and theta_eq == pytest.approx(-0.03713,
                                                                                  abs=1e-5)


def test_near_chooses_a_steady_glide_and_no_stable_one_is_refused_naming_them():
    def reversed_rates(V, theta, m, g, C_D, C_L, K):  # time reversed: the phugoid grows
        return tuple(-rate for rate in induced_drag_rates(V, theta, m, g, C_D, C_L, K))

    with pytest.raises(ValueError, match=r"2 steady glides at the table's defaults, 0 of them "
                       r"stable: V = 5\.11333 m/s, theta = -1\.56068 rad \(unstable.*near="):
        gh.derive_model(reversed_rates, INDUCED_TABLE)
    dive = gh.glider_class(gh.derive_model(reversed_rates, INDUCED_TABLE, near=(5.0, -1.5)), "D")()
    assert gh.equilibrium(dive) == pytest.approx((5.11333, -1.56068), rel=1e-5)


def test_derive_model_names_the_cause_of_what_it_refuses():
    def with_numpy(V, theta, m, g, C_D, C_L):
        return (np.exp(-V) - g * sp.sin(theta), C_L * V - g * sp.cos(theta) / V, V, V)

    with pytest.raises(ValueError, match=r"written with sympy.*sp\.exp, sp\.sin"):
        gh.derive_model(with_numpy)

    def with_math(V, theta, m, g, C_D, C_L):
        return (-C_D * V**2 / m - g * math.sin(theta), 0 * V, V, V)

    with pytest.raises(ValueError, match=r"written with sympy"):
        gh.derive_model(with_math)

    def missing_a_symbol(V, theta, m, g, C_D):
        return (0 * V, 0 * V, V, V)

    with pytest.raises(ValueError, match=r"by name: .*C_L"):
        gh.derive_model(missing_a_symbol)

    named_model = (*gh.PARAMETERS, gh.Parameter("M", "model", "", 0.0, 1.0, 0.5))
    with pytest.raises(ValueError, match=r"field name\(s\) model are the Glider class's own"):
        gh.derive_model(lambda V, theta, m, g, C_D, C_L, M: gh.report_rates(V, theta, m, g, C_D,
                                                                            C_L), named_model)

    def along_the_track(V, theta, x, m, g, C_D, C_L):
        return gh.report_rates(V, theta, m, g, C_D * (1 + x / 1e4), C_L)

    with pytest.raises(ValueError, match=r"must not depend on x"):
        gh.derive_model(along_the_track)


def test_sympy_assumes_of_a_parameter_what_its_range_declares():
    by_name = {s.name: s for s in gh.MODEL.parameters}
    assert by_name["m"].is_positive and by_name["C_L"].is_positive
    assert by_name["C_D"].is_nonnegative and by_name["C_D"].is_positive is None  # [0, 1e12]
    table = (*gh.PARAMETERS, gh.Parameter("w", "w", "m/s", -50.0, 50.0, 0.0, "a wind"))
    model = gh.derive_model(lambda V, theta, m, g, C_D, C_L, w: gh.report_rates(
        V, theta, m, g, C_D, C_L), table)
    assert next(s for s in model.parameters if s.name == "w").is_positive is None


SCALE = 1.0  # a global the rates below use: changing it must change the derivation's key


def scaled_rates(V, theta, m, g, C_D, C_L):
    return gh.report_rates(V, theta, m, g, SCALE * C_D, C_L)


def test_a_derivation_is_kept_and_used_again_until_what_it_came_from_changes(tmp_path,
                                                                              monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    derived = []
    original = gh._derive
    monkeypatch.setattr(gh, "_derive", lambda *a: derived.append(a) or original(*a))
    first = gh.derive_model(scaled_rates)
    assert gh.derive_model(scaled_rates) == first and len(derived) == 1  # kept: not derived
    monkeypatch.setattr(sys.modules[__name__], "SCALE", 2.0)
    doubled = gh.derive_model(scaled_rates)  # the same source, another value it uses
    assert len(derived) == 2 and doubled.theta_eq != first.theta_eq
    entry = gh._model_cache() / f"{gh._derivation_key(scaled_rates, gh.PARAMETERS, None)}.pickle"
    entry.write_bytes(b"not a pickle")  # unreadable: derived again and kept again
    assert gh.derive_model(scaled_rates) == doubled and len(derived) == 3
    assert gh.derive_model(scaled_rates) == doubled and len(derived) == 3
    monkeypatch.setattr(sys.modules[__name__], "SCALE", 1.0)
    assert gh.derive_model(scaled_rates) == first and len(derived) == 3  # the first one kept
    assert len(list(entry.parent.glob("*.pickle"))) == 2


def test_a_cache_that_cannot_be_written_still_derives(tmp_path, monkeypatch):
    blocked = tmp_path / "a file"
    blocked.write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocked))  # a file, not a folder
    assert gh.derive_model().V_eq == gh.MODEL.V_eq


def test_the_helper_reads_physics_first_and_the_readme_says_where():
    """The core a student reads top-down comes before the derivation and the machinery, and
    the README's line for simulate is the helper's."""
    import inspect
    import re
    from pathlib import Path

    def line(obj):
        return inspect.getsourcelines(inspect.unwrap(obj))[1]

    core = [gh.report_rates, gh.Glider, gh.euler_step, gh.rk4_step, gh.simulate, gh.reference,
            gh.equilibrium, gh.jacobian, gh.eigenvalues]
    lines = [line(obj) for obj in core]
    assert lines == sorted(lines)
    machinery = [gh.derive_model, gh.SymbolicModel, gh.Flight, gh.checked_real, gh.checked_kind]
    assert max(lines) < min(line(obj) for obj in machinery)
    assert max(lines) < 550  # the core fits the first ~500 lines
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    stated = int(re.search(r"`simulate` starts at line (\d+)", readme).group(1))
    assert line(gh.simulate) == stated  # where its @accepts declaration starts it


EARTH_RADIUS = gh.Parameter("R", "R", "m", 1.0, 1e9, 6.371e6, "the Earth's radius")


def gravity_with_height_rates(V, theta, y, m, g, C_D, C_L, R):
    """Gravity that falls off as (R / (R + y))**2: a square of a sum in a denominator."""
    return gh.report_rates(V, theta, m, g * (R / (R + y))**2, C_D, C_L)


def lone_induced_drag_rates(V, theta, m, g, C_D, C_L, K):
    """Induced drag kept a term of its own, K / V**2, with V**2 alone in a denominator."""
    return ((-C_D * V**2 - K / V**2 - m * g * sp.sin(theta)) / m,
            (C_L * V**2 - m * g * sp.cos(theta)) / (m * V), V * sp.cos(theta),
            V * sp.sin(theta))


@pytest.mark.parametrize(("rates", "table"), [
    (gh.report_rates, gh.PARAMETERS),
    (thin_air_rates, (*gh.PARAMETERS, SCALE_HEIGHT)),
    (thrust_rates, (*gh.PARAMETERS, THRUST._replace(default=1500.0))),
    (induced_drag_rates, INDUCED_TABLE),
    (lone_induced_drag_rates, INDUCED_TABLE),
    (gravity_with_height_rates, (*gh.PARAMETERS, EARTH_RADIUS)),
], ids=["report", "thin air", "thrust", "induced drag", "K/V**2 alone", "gravity with height"])
def test_every_models_numeric_rhs_is_its_sympy_expression(rates, table):
    """What a flight steps with (the printed source, floats and arrays) is what sympy
    derived, at states away from the glide and off the ground."""
    model = gh.derive_model(rates, table)
    glider = gh.glider_class(model)()
    values = dict(zip(model.parameters, glider.arguments.values(), strict=True))
    for V, theta, y in ((37.0, 0.3, 0.0), (12.5, -1.1, 2500.0), (80.0, 0.05, -300.0)):
        at = {**values, model.V: V, model.theta: theta, model.state[3]: y}
        exact = [float(sp.N(e.subs(at), 30)) for e in model.rhs]
        assert gh.slope(glider)(V, theta, 0.0, y) == pytest.approx(exact, rel=1e-13)
        assert [float(r) for r in gh.slope(glider, "numpy")(V, theta, 0.0, y)] == \
            pytest.approx(exact, rel=1e-13)


STALL_SPEED = gh.Parameter("V_s", "V_s", "m/s", 0.0, 1e3, 20.0, "a speed where the rates change")


def stalling_lift_rates(V, theta, m, g, C_D, C_L, V_s):
    """Lift that halves below V_s: a Piecewise the batch must choose element by element."""
    return gh.report_rates(V, theta, m, g, C_D, sp.Piecewise((C_L, V > V_s), (C_L / 2, True)))


def airbrake_rates(V, theta, m, g, C_D, C_L, V_s):
    """Drag doubled above V_s, as a step (sp.Heaviside; its derivative is DiracDelta)."""
    return gh.report_rates(V, theta, m, g, C_D * (1 + sp.Heaviside(V - V_s)), C_L)


def growing_drag_rates(V, theta, m, g, C_D, C_L, V_s):
    """Drag coefficient that grows with V beyond V_s (sp.Max: Python's max takes numbers)."""
    return gh.report_rates(V, theta, m, g, sp.Max(C_D, C_D * V / V_s), C_L)


@pytest.mark.parametrize("rates", [stalling_lift_rates, airbrake_rates, growing_drag_rates],
                         ids=["Piecewise", "Heaviside", "Max"])
def test_rates_that_choose_between_branches_fly_alone_and_in_a_batch(rates):
    glider = gh.glider_class(gh.derive_model(rates, (*gh.PARAMETERS, STALL_SPEED)))()
    starts = np.array([30.0, 70.0]), np.array([-0.1, 0.2])
    batch = gh.simulate(glider, *starts, 60.0, 0.05, "rk4")
    for k in range(2):
        alone = gh.simulate(glider, starts[0][k], starts[1][k], 60.0, 0.05, "rk4")
        assert np.array_equal(batch.member(k).V, alone.V) and alone.ok
    assert (np.linalg.eigvals(gh.jacobian(glider)).real < 0).all()  # the Jacobian evaluates


@pytest.mark.parametrize(("function", "named"), [
    (lambda V: sp.Function("drag_factor")(V), "drag_factor(V), a function sympy knows nothing"),
    (lambda V: 1 + sp.besselj(0, V / 100) / 10, "besselj, which one flight's numbers (math)"),
], ids=["undefined", "besselj"])
def test_rates_numbers_cannot_evaluate_are_refused_naming_the_function(function, named):
    def rates(V, theta, m, g, C_D, C_L):
        return gh.report_rates(V, theta, m, g, C_D * function(V), C_L)

    with pytest.raises(ValueError, match=re.escape(named)):
        gh.derive_model(rates)


def with_extra(symbol):
    """The report's rates and a table with one more parameter, ``symbol`` (default 0.5)."""
    table = (*gh.PARAMETERS, gh.Parameter(symbol, "extra", "-", 0.0, 10.0, 0.5))

    def rates(V, theta, m, g, C_D, C_L, **extra):
        return gh.report_rates(V, theta, m, g, C_D * (1 + extra[symbol] / 100), C_L)

    return rates, table


@pytest.mark.parametrize(("symbol", "named"), [
    ("lambda", "lambda cannot name a parameter"),
    ("sin", "sin name a function the rates use"),
    ("theta", "theta cannot name a parameter"),
])
def test_a_symbol_the_generated_code_needs_is_refused_by_name(symbol, named):
    rates, table = with_extra(symbol)
    with pytest.raises(ValueError, match=re.escape(named)):
        gh.derive_model(rates, table)


def test_a_parameter_named_e_or_gamma_is_a_parameter():
    for symbol in ("e", "gamma", "pi"):
        rates, table = with_extra(symbol)
        glider = gh.glider_class(gh.derive_model(rates, table))()
        assert gh.equilibrium(glider)[0] == pytest.approx(50.834, abs=1e-3)
