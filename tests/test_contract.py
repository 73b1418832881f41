"""The input contract: every public function gives a ValueError naming the parameter, or a
finite result -- never another exception, NaN/inf, a warning (pytest makes warnings errors)
or a hang."""

import dataclasses
import math
import re
from fractions import Fraction

import matplotlib.pyplot as plt
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import course
import glider_helpers as gh
import reproduction as rp

G = gh.Glider()
POLAR = gh.DragPolar.with_best_glide(37.0, e=0.9, AR=22.5)
PLANE = gh.Sailplane(POLAR)
FLIGHT = gh.simulate(G, 30.0, -0.1, 5.0, 0.25)
REF = gh.reference(G, 30.0, -0.1, 5.0)
BATCH = gh.simulate(G, np.array([30.0, 20.0]), np.array([-0.1, 0.1]), 5.0, 0.25)


def ledger_add(**changes):
    arguments = dict(id="a", section="1", claim="c", unit="m", report="1.0", method=1.0)
    ledger = rp.Ledger("t")
    ledger.add(**{**arguments, **changes})
    return ledger.rows[-1]


# (parameter the message must name, call)
BAD_INPUTS = [
    ("glider", lambda: gh.simulate(None, 30.0, -0.1, 10.0, 0.1)),
    ("glider", lambda: gh.reference("G", 30.0, -0.1, 10.0)),
    ("glider", lambda: gh.equilibrium(POLAR)),
    ("glider", lambda: gh.rhs(None, 30.0, 0.0)),
    ("glider", lambda: gh.frozen_equation(1.0, "V", 30.0, 0.0, 10.0)),
    ("glider", lambda: gh.plot_direction_field(None)),
    ("method", lambda: gh.simulate(G, 30.0, -0.1, 10.0, 0.1, method=1)),
    ("method", lambda: gh.simulate(G, 30.0, -0.1, 10.0, 0.1, method=["euler"])),
    ("method", lambda: gh.simulate(G, 30.0, -0.1, 10.0, 0.1, method="Euler")),
    ("CD", lambda: gh.Glider(CD=1e200)),
    ("CL", lambda: gh.Glider(CD=0.0, CL=1e-300)),
    ("m", lambda: gh.Glider(m=1e-300)),
    ("g", lambda: gh.Glider(g=1e300)),
    ("m", lambda: gh.Glider(m=np.array([390.0]))),
    ("dt", lambda: gh.simulate(G, 30.0, -0.1, 10.0, 5e-324)),
    ("dt", lambda: gh.simulate(G, 30.0, -0.1, 1e8, 1e-2, sample_every=None)),
    ("dt", lambda: gh.reference(G, 30.0, -0.1, 1e6, dt=1e-6)),
    ("dt", lambda: gh.frozen_equation(G, "V", 30.0, 0.0, 1e6, 1e-6)),
    ("t_end", lambda: gh.simulate(G, 30.0, -0.1, math.inf, 0.1)),
    ("t_end", lambda: gh.simulate(G, 30.0, -0.1, 1e300, 1e295)),
    ("t_end", lambda: gh.frozen_equation(G, "V", 30.0, 0.0, 1e300)),
    ("V0", lambda: gh.simulate(G, [[30.0]], -0.1, 10.0, 0.1)),
    ("V0", lambda: gh.simulate(G, [], -0.1, 10.0, 0.1)),
    ("V0", lambda: gh.simulate(G, np.array(["a"]), -0.1, 10.0, 0.1)),
    ("V0", lambda: gh.simulate(G, [30.0, "x"], -0.1, 10.0, 0.1)),
    ("V0", lambda: gh.reference(G, np.array([30.0, 20.0]), -0.1, 10.0)),
    ("theta0", lambda: gh.reference(G, 30.0, math.nan, 10.0)),
    ("x0", lambda: gh.reference(G, 30.0, 0.0, 10.0, x0=math.inf)),
    ("sample_every", lambda: gh.simulate(G, 30.0, -0.1, 10.0, 0.1, sample_every=True)),
    ("sample_every", lambda: gh.simulate(G, 30.0, -0.1, 10.0, 0.1, sample_every="2")),
    ("rtol", lambda: gh.reference(G, 30.0, -0.1, 10.0, rtol=-1.0)),
    ("atol", lambda: gh.reference(G, 30.0, -0.1, 10.0, atol=math.nan)),
    ("V", lambda: gh.rhs(G, 0.0, 0.0)),
    ("V", lambda: gh.rhs(G, np.array([30.0, -1.0]), 0.0)),
    ("V", lambda: gh.rhs(G, 1e200, 0.0)),
    ("theta", lambda: gh.rhs(G, 30.0, math.inf)),
    ("V", lambda: gh.jacobian(G, V=0.0)),
    ("V", lambda: gh.jacobian(G, V=1e-200)),
    ("theta", lambda: gh.jacobian(G, V=30.0, theta="0")),
    ("variable", lambda: gh.frozen_equation(G, "x", 30.0, 0.0, 10.0)),
    ("initial", lambda: gh.frozen_equation(G, "V", -1.0, 0.0, 10.0)),
    ("frozen", lambda: gh.frozen_equation(G, "theta", 0.0, 0.0, 10.0)),
    ("coarse", lambda: gh.observed_order(None, 1.0, 2.0)),
    ("coarse", lambda: gh.observed_order(1.0, 1.0, 1.0)),
    ("coarse", lambda: gh.observed_order(1.0, 2.0, 2.0)),
    ("ratio", lambda: gh.observed_order(1.0, 2.0, 2.5, ratio=1.0)),
    ("fine", lambda: gh.observed_order(1.0, 2.0, math.nan)),
    ("error", lambda: gh.halve_until(1.0, 0.5, 1.0)),
    ("dt", lambda: gh.halve_until(lambda dt: 1.0, 0.5, math.inf)),
    ("smallest", lambda: gh.halve_until(lambda dt: 1.0, 0.5, 1.0, smallest=0.0)),
    ("target", lambda: gh.halve_until(lambda dt: 1.0, 0.5, 1.0, smallest=0.1)),
    ("error", lambda: gh.halve_until(lambda dt: math.nan, 0.5, 1.0)),
    ("error", lambda: gh.halve_until(lambda dt: "small", 0.5, 1.0)),
    ("target", lambda: gh.halve_until(lambda dt: 1.0, -1.0, 1.0)),
    ("theta", lambda: gh.wrap_angle(math.nan)),
    ("theta", lambda: gh.wrap_angle("pi")),
    ("flight", lambda: gh.velocity_peaks(None)),
    ("flight", lambda: gh.velocity_peaks(BATCH)),
    ("refine", lambda: gh.velocity_peaks(FLIGHT, refine="yes")),
    ("flight", lambda: gh.oscillation_period(FLIGHT)),
    ("flight", lambda: gh.max_errors(BATCH, REF)),
    ("ref", lambda: gh.max_errors(FLIGHT, FLIGHT)),
    ("ref", lambda: gh.max_errors(FLIGHT, gh.reference(G, 31.0, -0.1, 5.0))),
    ("ref", lambda: gh.max_errors(gh.simulate(G, 30.0, -0.1, 9.0, 0.25), REF)),
    ("flight", lambda: gh.touchdown(FLIGHT)),
    ("flight", lambda: gh.touchdown(BATCH)),
    ("ground", lambda: gh.touchdown(FLIGHT, ground=math.nan)),
    ("index", lambda: BATCH.member(2)),
    ("index", lambda: BATCH.member(0.5)),
    ("CD", lambda: gh.Glider(CD=0.0).lift_to_drag),
    ("CD0", lambda: gh.DragPolar(math.inf, 0.9, 22.5)),
    ("e", lambda: gh.DragPolar(0.01, 0.0, 22.5)),
    ("AR", lambda: gh.DragPolar(0.01, 0.9, "22.5")),
    ("best_glide", lambda: gh.DragPolar.with_best_glide(0.0, 0.9, 22.5)),
    ("CL", lambda: POLAR.CD(math.nan)),
    ("CL", lambda: POLAR.lift_to_drag([0.5, math.inf])),
    ("polar", lambda: gh.Sailplane(None)),
    ("wing_area", lambda: gh.Sailplane(POLAR, wing_area=-1.0)),
    ("m", lambda: gh.Sailplane(POLAR, m=0.0)),
    ("CL", lambda: PLANE.glider(0.0)),
    ("CL", lambda: PLANE.speed_polar([0.5, -0.1])),
    ("CL", lambda: PLANE.speed_polar("0.5")),
    ("V", lambda: PLANE.trim_for_speed(1e4)),
    ("V", lambda: PLANE.trim_for_speed(0.1)),
    ("coefficient", lambda: gh.lumped(math.nan)),
    ("rho", lambda: gh.lumped(1.0, rho=0.0)),
    ("wing_area", lambda: gh.lumped(1.0, wing_area=math.inf)),
    ("notebook", lambda: rp.Ledger("../../x")),
    ("notebook", lambda: rp.Ledger("")),
    ("notebook", lambda: rp.Ledger(None)),
    ("report", lambda: ledger_add(report=1.0)),
    ("report", lambda: ledger_add(report="roughly 100")),
    ("report", lambda: ledger_add(report="nan")),
    ("report", lambda: ledger_add(report="<= ")),
    ("method", lambda: ledger_add(method=math.nan)),
    ("method", lambda: ledger_add(method="1.0")),
    ("converged", lambda: ledger_add(converged=math.inf)),
    ("explained", lambda: ledger_add(explained=1.0)),
    ("explained", lambda: ledger_add(explained=(math.nan, "why"))),
    ("explained", lambda: ledger_add(explained=(1.0, None))),
    ("inconsistent", lambda: ledger_add(inconsistent=False)),
    ("about_method", lambda: ledger_add(about_method="yes")),
    ("id", lambda: ledger_add(id=3)),
    ("note", lambda: ledger_add(note=None)),
    ("applies", lambda: ledger_add(applies="yes")),
    ("method", lambda: rp.Ledger("t", method=None)),
    ("method_verdict", lambda: rp.Claim("a", "1", "c", "m", None, "", None, None, "fine", "n/a")),
    ("model_verdict", lambda: rp.Claim("a", "1", "c", "m", None, "", None, None, "n/a", "differs")),
    ("function", lambda: course.explore(None)),
    ("fig", lambda: rp.save_figure(None, "x")),
    ("name", lambda: rp.save_figure(plt.figure(), "../x")),
    ("quantity", lambda: gh.plot_time_series(FLIGHT, "speed")),
    ("flight", lambda: gh.plot_trajectory(None)),
    ("ax", lambda: gh.plot_phase(FLIGHT, ax="here")),
    ("wrap", lambda: gh.plot_phase(FLIGHT, wrap=None)),
    ("style", lambda: gh.plot_trajectory(FLIGHT, colour="red")),
    ("V_range", lambda: gh.plot_direction_field(G, V_range=(40.0, 10.0))),
    ("V_range", lambda: gh.plot_direction_field(G, V_range=(0.0, 10.0))),
    ("theta_range", lambda: gh.plot_direction_field(G, theta_range=1.0)),
    ("resolution", lambda: gh.plot_direction_field(G, resolution=1e9)),
    ("t", lambda: gh.Flight(np.arange(3.0), np.ones(2), np.ones(2), np.ones(2), np.ones(2), "ok",
                            "", G, 1.0, 0.0, 1.0, 0.5, "euler")),
    ("status", lambda: gh.Flight(np.arange(2.0), *[np.ones(2)] * 4, "stalled", "", G, 1.0, 0.0,
                                 1.0, 0.5, "euler")),
    ("V", lambda: gh.Flight(np.arange(2.0), np.array([1.0, math.nan]), *[np.ones(2)] * 3, "ok",
                            "", G, 1.0, 0.0, 1.0, 0.5, "euler")),
]


@pytest.mark.parametrize(("parameter", "call"), BAD_INPUTS, ids=[f"{k}-{p}" for k, (p, _) in
                                                                  enumerate(BAD_INPUTS)])
def test_bad_input_is_a_value_error_naming_the_parameter(parameter, call):
    with pytest.raises(ValueError, match=rf"\b{re.escape(parameter)}\b"):
        call()
    plt.close("all")


def test_reference_work_is_capped(monkeypatch):
    monkeypatch.setattr(gh, "MAX_REFERENCE_EVALUATIONS", 2_000)
    with pytest.raises(ValueError, match=r"t_end = 1e\+07 s needs more than 2e\+03"):
        gh.reference(G, 30.0, -0.1, 1e7)


def test_t_end_that_is_not_a_whole_number_of_steps_says_where_the_flight_ended():
    flight = gh.simulate(G, 30.0, -0.1, 1.0, 0.6)
    assert flight.t[-1] == pytest.approx(1.2)
    assert "reached t = 1.2 s" in flight.message
    assert "not a whole number of steps" in flight.message
    assert gh.simulate(G, 30.0, -0.1, 1.2, 0.2).message == "reached t_end = 1.2 s"
    # 0.6 s is beyond Euler's stability limit (0.21 s): the message says so after the end.
    assert gh.simulate(G, 30.0, -0.1, 1.2, 0.6).message.startswith("reached t_end = 1.2 s;")


@pytest.mark.parametrize("t_end", [0.3, 100.2, 7.7])
def test_reference_grid_never_leaves_the_time_span(t_end):
    sampled = gh.reference(G, 30.0, -0.1, t_end, dt=0.1)
    assert sampled.status == "ok"
    assert sampled.t.size == round(t_end / 0.1) + 1
    assert sampled.t[-1] == pytest.approx(t_end)


@pytest.mark.parametrize("method", ["euler", "rk4"])
@pytest.mark.parametrize("V0", [1e-320, 1e200, 2e154])
def test_overflow_is_diverged_identically_alone_and_in_a_batch(method, V0):
    alone = gh.simulate(G, V0, 0.3, 10.0, 0.5, method)
    batch = gh.simulate(G, np.array([V0, 30.0]), np.array([0.3, 0.3]), 10.0, 0.5, method)
    assert alone.status == batch.status[0] == "diverged"
    assert alone.message == batch.message[0]
    assert "nan" not in alone.message and "inf" not in alone.message
    assert batch.status[1] == "ok"
    assert np.isfinite(alone.V).all() and np.isfinite(np.ma.getdata(batch.V)).all()


def test_ledger_writes_strict_json_inside_the_build_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(rp, "BUILD", tmp_path)
    ledger = rp.Ledger("99_test")
    ledger.add("a", "1", "claim", "m", "2.50", 2.5, 2.49)
    path = ledger.save()
    assert path.parent == tmp_path / "ledger"
    assert "NaN" not in path.read_text(encoding="utf-8")


def finite(value, seen=0):
    """True when nothing in a result is NaN or inf (numbers, arrays, tuples, Flights, text)."""
    if isinstance(value, str):
        return not re.search(r"\b(nan|inf)\b", value)
    if isinstance(value, bool | int) or value is None:
        return True
    if isinstance(value, float | complex | np.number):
        return bool(np.isfinite(value))
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "US" or bool(np.isfinite(np.ma.getdata(value)).all())
    if isinstance(value, tuple | list):
        return all(finite(v) for v in value)
    if isinstance(value, dict):
        return all(finite(v) for v in value.values())
    if dataclasses.is_dataclass(value):
        return all(finite(getattr(value, f.name)) for f in dataclasses.fields(value)
                   if f.name not in ("glider", "dense"))
    return True


ANYTHING = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-100.0, max_value=100.0),
    st.integers(min_value=-10**6, max_value=10**6),
    st.sampled_from([None, "1", "abc", True, [], [1.0, 2.0], (3.0,), 5e-324, 1e308, -0.0]),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=1, max_size=3).map(np.array),
)
FUZZED = {
    "Glider": (gh.Glider, 4),
    "simulate": (lambda *a: gh.simulate(G, *a[:4], method=("euler", "rk4")[len(str(a)) % 2],
                                        sample_every=None), 4),
    "reference": (lambda *a: gh.reference(G, *a[:3], rtol=1e-8, atol=1e-8, dt=a[3]), 4),
    "frozen_equation": (lambda *a: gh.frozen_equation(G, "V", *a[:4]), 4),
    "rhs": (lambda *a: gh.rhs(G, a[0], a[1]), 2),
    "jacobian": (lambda *a: gh.jacobian(G, a[0], a[1]), 2),
    "observed_order": (gh.observed_order, 4),
    "wrap_angle": (gh.wrap_angle, 1),
    "lumped": (gh.lumped, 3),
    "DragPolar": (gh.DragPolar, 3),
    "speed_polar": (lambda *a: PLANE.speed_polar(a[0]), 1),
    "trim_for_speed": (lambda *a: PLANE.trim_for_speed(a[0]), 1),
    "touchdown": (lambda *a: gh.touchdown(FLIGHT, a[0]), 1),
    "halve_until": (lambda *a: gh.halve_until(lambda dt: dt, *a[:3]), 3),
    "ledger": (lambda *a: ledger_add(method=a[0], converged=a[1], explained=(a[2], "why")), 3),
}


@pytest.mark.parametrize("name", list(FUZZED))
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_input_gives_a_value_error_or_a_finite_result(name, data):
    function, arity = FUZZED[name]
    arguments = [data.draw(ANYTHING, label=f"argument {k}") for k in range(arity)]
    try:
        with pytest.MonkeyPatch.context() as patch:
            # Small limits keep each example quick; the limits themselves are tested above.
            patch.setattr(gh, "MAX_FLIGHT_STEPS", 20_000)
            patch.setattr(gh, "MAX_REFERENCE_EVALUATIONS", 20_000)
            result = function(*arguments)
    except ValueError as error:  # it may quote the bad value, but it names a parameter
        assert re.match(r"^[A-Za-z_][\w\[\], /=.+-]* ", str(error)), str(error)
    else:
        assert finite(result), result


@pytest.mark.parametrize("dt", [None, 1.0])
def test_a_reference_that_fails_at_once_says_so_with_finite_arrays(dt):
    # From 1e-300 m/s dtheta/dt is about -1e300 rad/s: DOP853 cannot take a first step.
    flight = gh.reference(G, 1e-300, 0.0, 1.0, rtol=1e-8, atol=1e-8, dt=dt)
    assert flight.status == "diverged"
    assert finite(flight)


TT_FIT = np.linspace(0.0, 100.0, 200)


@pytest.mark.parametrize(("name", "call"), [
    ("z", lambda: gh.amplification_factor("euler", 10**400)),
    ("lam", lambda: gh.stability_limit("rk4", 10**400)),
    ("lam", lambda: gh.stability_limit("euler", Fraction(10**400, 7))),
    ("V_range", lambda: gh.plot_direction_field(gh.Glider(), V_range=(10.0, 1e200))),
    ("V", lambda: gh.rhs(gh.Glider(), np.array(np.nan), 0.0)),
    ("t_end", lambda: gh.reference(gh.Glider(), 30.0, -0.1, 1.1e9)),
    ("guess", lambda: gh.fit_damped_oscillation(TT_FIT, np.cos(0.27 * TT_FIT), complex(-0.01, 27))),
    ("t", lambda: gh.fit_damped_oscillation(np.ones(10), np.arange(10.0), complex(-0.01, 0.27))),
    ("values", lambda: gh.fit_damped_oscillation(TT_FIT, np.ones(200), complex(-0.01, 0.27))),
])
def test_the_kinds_a_strangers_probe_found_are_refused_by_name(name, call):
    with pytest.raises(ValueError, match=rf"^{name}\b|\b{name} ="):
        call()


def test_a_fit_sees_no_scale():
    tiny = gh.fit_damped_oscillation(TT_FIT, 1e-10 * np.cos(0.27 * TT_FIT), complex(-0.02, 0.25))
    assert tiny.omega == pytest.approx(0.27, rel=1e-9)


def test_rk4s_stability_limit_is_as_accurate_for_any_size_of_lambda():
    unit = gh.stability_limit("rk4", complex(-0.3, 0.4))
    for scale in (1e-40, 1e10, 1e50):
        assert gh.stability_limit("rk4", complex(-0.3, 0.4) * scale) * scale == pytest.approx(
            unit, rel=1e-13)


def test_the_steps_take_a_batch_of_states_as_their_docstrings_say():
    f = gh.slope(gh.Glider(), "numpy")
    batch = (np.array([30.0, 40.0]), np.array([-0.1, -0.2]), 0.0, 0.0)
    for step in (gh.euler_step, gh.rk4_step):
        together = step(f, batch, 0.1)
        for k in range(2):
            alone = step(gh.slope(gh.Glider()), (batch[0][k], batch[1][k], 0.0, 0.0), 0.1)
            assert [float(np.broadcast_to(v, 2)[k]) for v in together] == pytest.approx(alone)


def test_a_refused_batch_refuses_before_it_copies_its_starts():
    import tracemalloc

    starts = np.full(2_000_000, 30.0)
    tracemalloc.start()
    with pytest.raises(ValueError, match="flight-steps"):
        gh.simulate(gh.Glider(), starts, -0.1, 600.0, 1 / 64)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 4 * starts.nbytes  # the checks' temporaries, never four copies of the starts


def test_a_start_angle_beyond_what_sin_and_cos_resolve_is_refused_as_wrap_angle_refuses():
    for call in (lambda: gh.simulate(gh.Glider(), 30.0, 1e300, 10.0, 0.1),
                 lambda: gh.simulate(gh.Glider(), 30.0, [0.0, 2e9], 10.0, 0.1),
                 lambda: gh.reference(gh.Glider(), 30.0, -1e10, 10.0),
                 lambda: gh.reference(gh.Glider(), 30.0, 1001.0, 10.0),
                 lambda: gh.wrap_angle(1e300)):
        with pytest.raises(ValueError, match=r"theta0?(\[1\])? must be .*(1e\+09|1000)"):
            call()


def test_describe_glide_keeps_the_digits_of_a_small_glider_and_takes_the_height():
    tiny = gh.describe_glide(gh.Glider(m=1e-9))
    assert "steady glide 8.14e-05 m/s (0.000293 km/h)" in tiny and "period 3.69e-05 s" in tiny
    assert gh.describe_glide(gh.Glider()).startswith("steady glide 50.8 m/s (183 km/h)")
    assert gh.describe_glide(gh.Glider(), y=0.0) == gh.describe_glide(gh.Glider())
