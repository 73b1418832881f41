"""Bad input raises a ValueError naming the parameter and the accepted range."""

import math

import numpy as np
import pytest

import glider_helpers as gh


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("m", 0.0, r"m must be in \[1e-12, 1e\+12\] kg"),
        ("m", -390.0, r"m must be in \[1e-12, 1e\+12\] kg"),
        ("g", 0.0, r"g must be in \[1e-12, 1e\+12\] m/s"),
        ("CD", -0.01, r"CD must be in \[0, 1e\+12\] kg/m"),
        ("CL", 0.0, r"CL must be in \[1e-12, 1e\+12\] kg/m"),
        ("CD", math.nan, "CD must be a finite number"),
        ("CL", math.inf, "CL must be a finite number"),
        ("CD", "abc", "CD must be a number"),
        ("CD", "0.04", "not the string '0.04'.*-p CD 0.04"),
        ("m", None, "m must be a number"),
        ("CL", [1.48], "CL must be a number"),
        ("CL", True, "CL must be a number"),
    ],
)
def test_bad_glider_parameters(field, value, expected):
    with pytest.raises(ValueError, match=expected):
        gh.Glider(**{field: value})


GOOD = dict(V0=30.0, theta0=-0.1, t_end=10.0, dt=0.1)


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        (dict(dt=0.0), "dt must be > 0 s"),
        (dict(dt=-0.1), "dt must be > 0 s"),
        (dict(dt=20.0), r"dt must be in \(0, t_end\]"),
        (dict(t_end=0.0), r"t_end must be in \(0, 1e\+09\] s"),
        (dict(t_end=-5.0), r"t_end must be in \(0, 1e\+09\] s"),
        (dict(V0=0.0), "V0 must be > 0 m/s"),
        (dict(V0=-3.0), "V0 must be > 0 m/s"),
        (dict(V0=math.nan), "V0 must be a finite number"),
        (dict(theta0=math.inf), "theta0 must be a finite number"),
        (dict(V0="30"), "V0 must be a number .*not the string"),
        (dict(theta0=None), "theta0 must be a number"),
        (dict(dt="fast"), "dt must be a number"),
        (dict(V0=np.array([30.0, -1.0])), r"V0\[1\] must be a finite number \(> 0 m/s\)"),
        (dict(V0=np.array([30.0, 20.0]), theta0=np.array([0.1, 0.2, 0.3])),
         "equal length"),
        (dict(method="leapfrog"), "method must be one of"),
        (dict(t_end=1e6, dt=1e-4), r"flight-steps, beyond the limit"),
        (dict(sample_every=0), "sample_every must be in \\[1, 2e\\+08\\]"),
        (dict(sample_every=2.5), "sample_every must be a whole number"),
    ],
)
def test_bad_simulation_inputs(glider, changes, expected):
    with pytest.raises(ValueError, match=expected):
        gh.simulate(glider, **{**GOOD, **changes})


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        (dict(V0=0.0), "V0 must be > 0 m/s"),
        (dict(t_end=-1.0), r"t_end must be in \(0, 1e\+09\] s"),
        (dict(rtol=0.0), r"rtol must be in \[1e-13, 0.01\]"),
        (dict(theta0="x"), "theta0 must be a number"),
    ],
)
def test_bad_reference_inputs(glider, changes, expected):
    args = {"V0": 30.0, "theta0": -0.1, "t_end": 10.0, **changes}
    with pytest.raises(ValueError, match=expected):
        gh.reference(glider, **args)


def test_numpy_scalars_are_numbers(glider):
    flight = gh.simulate(glider, np.float64(30.0), np.float32(-0.1), np.int64(1), 0.5)
    assert flight.status == "ok"
    assert gh.Glider(CD=np.float64(0.04)).CD == 0.04


def test_glider_is_frozen(glider):
    with pytest.raises(AttributeError):
        glider.CD = 1.0


@pytest.mark.parametrize(("call", "message"), [
    (lambda g: gh.simulate(g, 5.0), "missing a required argument: 'theta0'"),
    (lambda g: gh.simulate(g, 5.0, -0.2, 10.0, 0.1, "euler", 0.0, 0.0, 5),
     "too many positional arguments"),
    (lambda g: gh.simulate(g, 5.0, -0.2, 10.0, 0.1, V0=3.0), "multiple values for argument 'V0'"),
    (lambda g: gh.simulate(g, 5.0, -0.2, 10.0, 0.1, bogus=1), "unexpected keyword argument"),
    (lambda g: gh.reference(g, 5.0, -0.2, 10.0, 1.0), "too many positional arguments"),
])
def test_a_call_that_does_not_bind_is_a_type_error_that_says_why(glider, call, message):
    with pytest.raises(TypeError, match=message):
        call(glider)


def test_an_argument_is_checked_however_it_is_passed(glider):
    by_position = gh.simulate(glider, 5.0, -0.2, 1.0, 0.25, "rk4")
    by_keyword = gh.simulate(theta0=-0.2, V0=5.0, dt=0.25, t_end=1.0, method="rk4",
                             glider=glider)
    assert np.array_equal(by_position.V, by_keyword.V)
    for call in (lambda: gh.simulate(glider, 5.0, -0.2, 1.0, -0.25),
                 lambda: gh.simulate(glider, 5.0, -0.2, 1.0, dt=-0.25)):
        with pytest.raises(ValueError, match=r"dt must be > 0 s; got -0.25"):
            call()
    with pytest.raises(ValueError, match=r"V0 must be a number \(> 0 m/s\), not the string '5'"):
        gh.simulate(glider, "5", -0.2, 1.0, dt="x")  # the first bad argument, as declared
