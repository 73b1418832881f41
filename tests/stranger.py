"""A stranger's probe of the input contract (pytest does not collect this file; the test is
tests/test_stranger.py, and ``python tests/stranger.py`` prints every case).

Written from the README's promise and the docstrings alone, not from test_contract.py: every
public function returns a finite, correct result or raises a ValueError that names the
parameter the caller passed and its range, and never says inf or nan unless the caller gave
it.  Each case runs in its own process (forked from a server started with ``python -W error``,
so a warning is an exception) under a time limit; each accepted result is checked against an
independent computation (mpmath at 40 digits, plain Python loops) where one exists.
"""

from __future__ import annotations

import json
import math
import os
import re
import select
import signal
import subprocess
import sys
from collections import Counter
from fractions import Fraction
from pathlib import Path

LIMIT = 20  # seconds per case
ROOT = Path(__file__).resolve().parent.parent
BREAKS = (
    "other exception",
    "unnamed ValueError",
    "non-finite",
    "warning",
    "wrong result",
    "timeout",
    "refused valid input",
    "accepted invalid input",
)


# ---------------------------------------------------------------- the values a stranger tries
def reals(
    lo: float,
    hi: float,
    lo_open: bool = False,
    hi_open: bool = False,
    typical: float | None = None,
    arrays: bool = False,
) -> list[tuple[str, bool | None]]:
    """(code of a value, accepted?) for a real parameter documented as within [lo, hi] (ends
    open as stated): the edges and just beyond, every number type, the non-numbers.  None for
    "accepted or refused by name" (a value the documentation leaves open)."""

    def inside(x: float) -> bool:
        return ((x > lo) if lo_open else (x >= lo)) and ((x < hi) if hi_open else (x <= hi))

    if typical is None:
        typical = min(max(1.0, lo * 2 if lo > 0 else 1.0), hi)
    out = []
    for x in (lo, hi):
        if math.isfinite(x):
            out += [
                (repr(x), inside(x)),
                (repr(math.nextafter(x, math.inf)), inside(math.nextafter(x, math.inf))),
                (repr(math.nextafter(x, -math.inf)), inside(math.nextafter(x, -math.inf))),
            ]
    for x in (0.0, -1.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1e308, -1e308, 1e-300):
        out.append((repr(x), inside(x)))
    out += [
        ("10**400", False),
        ("-10**400", False),
        ("Fraction(10**400, 7)", False),
        ("float('inf')", False),
        ("float('-inf')", False),
        ("float('nan')", False),
        ("True", False),
        ("None", False),
        ("'1.5'", False),
        ("complex(1, 0)", False),
        ("object()", False),
        ("[]", False),
    ]
    if not arrays:
        out += [(f"[{typical!r}]", False), (f"np.array([{typical!r}])", False)]
    out += [
        (f"np.float64({typical!r})", True),
        (f"np.float32({typical!r})", inside(float(__import__("numpy").float32(typical)))),
        (f"np.array({typical!r})", True),
        (f"Fraction({typical!r})", True),
        (f"np.longdouble({typical!r})", True),
    ]
    if typical == int(typical):
        out += [
            (repr(int(typical)), True),
            (f"np.int64({int(typical)})", True),
            (f"np.uint8({int(typical)})", True) if 0 <= typical < 256 else ("0", inside(0)),
        ]
    if lo_open and lo == 0 and hi > 1e-6:
        out.append(("Fraction(1, 10**400)", None))  # exactly > 0, but 0.0 as a float
    return out


# ----------------------------------------------------------------------------- the cases
def _family(
    public: str,
    template: str,
    base: dict[str, str],
    specs: dict[str, list],
    oracle: str = "",
    setup: str = "",
) -> list[dict]:
    """One case per (parameter, value): the others at their base values."""
    cases = []
    for name, values in specs.items():
        for code, accepted in values:
            arguments = {**base, name: code}
            cases.append(
                {
                    "public": public,
                    "call": template.format(**arguments),
                    "setup": setup,
                    "param": name,
                    "accepted": accepted,
                    "value": code,
                    "oracle": oracle.format(**arguments) if accepted else "",
                }
            )
    return cases


def cases() -> list[dict]:
    out = []
    glider = dict(m="390.0", g="9.81", CD="0.04", CL="1.48")
    glider_specs = {
        "m": reals(1e-12, 1e12, typical=390.0),
        "g": reals(1e-12, 1e12, typical=9.81),
        "CD": reals(0.0, 1e12, typical=0.04),
        "CL": reals(1e-12, 1e12, typical=1.48),
    }
    out += _family(
        "Glider",
        "steady(gh.Glider(m={m}, g={g}, CD={CD}, CL={CL}))",
        glider,
        glider_specs,
        oracle="steady_ok(r, {m}, {g}, {CD}, {CL})",
    )
    for m, g, CD, CL in [
        ("1e12", "1e12", "1e12", "1e-12"),
        ("1e-12", "1e-12", "1e-12", "1e12"),
        ("1e12", "1e-12", "0.0", "1e-12"),
        ("1e-12", "1e12", "1e12", "1e12"),
        ("390.0", "9.81", "1e12", "1e-12"),
        ("390.0", "9.81", "1e-12", "1e12"),
        ("1e12", "1e12", "1e-12", "1e-12"),
        ("5.0", "1e12", "3e11", "7e-12"),
    ]:
        for public in ("equilibrium", "jacobian", "eigenvalues"):
            out.append(
                {
                    "public": public,
                    "call": f"gh.{public}(gh.Glider({m}, {g}, {CD}, {CL}))",
                    "setup": "",
                    "param": "",
                    "accepted": True,
                    "value": "extreme",
                    "oracle": f"{public}_ok(r, {m}, {g}, {CD}, {CL})",
                }
            )
    for public in ("phugoid_period", "damping_ratio"):
        for CD, CL in [
            ("0.04", "1.48"),
            ("0.155", "5.746"),
            ("1.15", "1.74"),
            ("0.0", "1.48"),
            ("1e-9", "1.0"),
        ]:
            out.append(
                {
                    "public": public,
                    "call": f"gh.{public}(gh.Glider(390.0, 9.81, {CD}, {CL}))",
                    "setup": "",
                    "param": "",
                    "accepted": True,
                    "value": CD,
                    "oracle": f"{public}_ok(r, 390.0, 9.81, {CD}, {CL})",
                }
            )
        out.append(
            {
                "public": public,
                "call": f"gh.{public}(gh.Glider(390.0, 9.81, 1e3, 1.0))",
                "setup": "",
                "param": "glider",
                "accepted": None,
                "value": "overdamped",
                "oracle": f"{public}_ok(r, 390.0, 9.81, 1e3, 1.0)",
            }
        )
    for CD, CL in [("0.04", "1.48"), ("0.155", "5.746"), ("1.15", "1.74"), ("0.0", "1.48"),
                   ("1e3", "1.0")]:
        out.append(
            {
                "public": "describe_glide",
                "call": f"gh.describe_glide(gh.Glider(390.0, 9.81, {CD}, {CL}))",
                "setup": "",
                "param": "",
                "accepted": True,
                "value": CD,
                "oracle": f"describe_glide_ok(r, 390.0, 9.81, {CD}, {CL})",
            }
        )
    # simulate
    sim = dict(
        V0="20.0",
        theta0="0.1",
        t_end="3.0",
        dt="0.25",
        method="'euler'",
        x0="0.0",
        y0="0.0",
        sample_every="1",
    )
    sim_template = (
        "gh.simulate(G, {V0}, {theta0}, {t_end}, {dt}, {method}, {x0}, {y0}, "
        "sample_every={sample_every})"
    )
    out += _family(
        "simulate",
        sim_template,
        sim,
        {
            "V0": reals(0.0, math.inf, lo_open=True, typical=20.0, arrays=True),
            "theta0": reals(-1e9, 1e9, typical=0.1, arrays=True),
            "x0": reals(-math.inf, math.inf, typical=3.0, arrays=True),
            "y0": reals(-math.inf, math.inf, typical=3.0, arrays=True),
            # at most MAX_FLIGHT_STEPS = 2e8 steps of 0.25 s; long accepted flights are left out
            "t_end": [
                (c, a)
                for c, a in reals(0.25, 5e7, typical=3.0)
                if not (a and eval(c, {"np": __import__("numpy"), "Fraction": Fraction}) > 100)
            ],
            "dt": [
                (c, a)
                for c, a in reals(3.0 / 2e8, 3.0, typical=0.25)
                if c not in (repr(3.0 / 2e8), repr(math.nextafter(3.0 / 2e8, math.inf)))
            ],
            "sample_every": [
                (
                    c,
                    a
                    and float(eval(c, {"np": __import__("numpy"), "Fraction": Fraction})) % 1 == 0,
                )
                for c, a in reals(1, 2e8, typical=1.0)
                if c != "None"
            ]
            + [("None", True), ("2.5", False), ("3", True), ("200000000", True)],
            "method": [
                ("'euler'", True),
                ("'rk4'", True),
                ("'RK4'", False),
                ("'dop853'", False),
                ("None", False),
                ("4", False),
            ],
        },
        oracle="simulate_ok(r, {V0}, {theta0}, {t_end}, {dt}, {method}, {x0}, {y0}, "
        "{sample_every})",
    )
    for V0, theta0 in [
        ("[20.0, 30.0]", "[0.1, -0.2]"),
        ("np.array([20.0, 1.0])", "1.5"),
        ("[20.0, 30.0, 40.0]", "[0.0, 0.1]"),
        ("[[20.0]]", "0.0"),
        ("np.array([], float)", "0.0"),
        ("[20.0, -1.0]", "0.0"),
        ("[20.0, float('nan')]", "0.0"),
        ("(20.0, 30.0)", "(0.0, 0.0)"),
    ]:
        good = V0 in ("[20.0, 30.0]", "np.array([20.0, 1.0])", "(20.0, 30.0)")
        out.append(
            {
                "public": "simulate",
                "call": f"gh.simulate(G, {V0}, {theta0}, 3.0, 0.25)",
                "setup": "",
                "param": "V0",
                "accepted": good,
                "value": V0,
                "oracle": f"batch_ok(r, {V0}, {theta0}, 3.0, 0.25)" if good else "",
            }
        )
    out.append(
        {
            "public": "simulate",
            "call": "gh.simulate(G, 20, 0, 10, 5e-324)",
            "setup": "",
            "param": "dt",
            "accepted": False,
            "value": "5e-324",
            "oracle": "",
        }
    )
    out.append(
        {
            "public": "simulate",
            "call": "gh.simulate(G, 20, 0, 10**400, 1)",
            "setup": "",
            "param": "t_end",
            "accepted": False,
            "value": "10**400",
            "oracle": "",
        }
    )
    out.append(
        {
            "public": "simulate",
            "call": "gh.simulate(None, 20, 0, 1, 0.5)",
            "setup": "",
            "param": "glider",
            "accepted": False,
            "value": "None",
            "oracle": "",
        }
    )
    for V0, theta0 in [
        ("1e100", "0.0"),
        ("1e150", "0.0"),
        ("1e-100", "0.0"),
        ("1e-300", "1.0"),
        ("0.5", "1.5707963267948966"),
        ("1.0", "3.0"),
    ]:
        for method in ("'euler'", "'rk4'"):
            out.append(
                {
                    "public": "simulate",
                    "call": f"gh.simulate(G, {V0}, {theta0}, 5.0, 0.5, {method})",
                    "setup": "",
                    "param": "",
                    "accepted": True,
                    "value": V0,
                    "oracle": f"simulate_ok(r, {V0}, {theta0}, 5.0, 0.5, {method}, 0.0, 0.0, 1)",
                }
            )
    # reference
    ref = dict(V0="20.0", theta0="0.1", t_end="5.0", rtol="1e-10", atol="1e-10", dt="None")
    out += _family(
        "reference",
        "gh.reference(G, {V0}, {theta0}, {t_end}, rtol={rtol}, atol={atol}, dt={dt})",
        ref,
        {
            "V0": [(c, a) for c, a in reals(0.0, math.inf, lo_open=True, typical=20.0)[:14]],
            "theta0": reals(-1e3, 1e3, typical=0.1)[:15],
            "t_end": [
                ("5.0", True),
                ("0.0", False),
                ("-1.0", False),
                ("5e-324", None),
                ("10**400", False),
                ("float('inf')", False),
                ("'5'", False),
            ],
            "rtol": reals(1e-13, 1e-2, typical=1e-10)[:8],
            "atol": reals(1e-13, 1e-2, typical=1e-10)[:8],
            "dt": [
                ("0.5", True),
                ("0.0", False),
                ("6.0", False),
                ("5e-324", False),
                ("float('nan')", False),
                ("'0.5'", False),
            ],
        },
        oracle="reference_ok(r, {V0}, {theta0}, {t_end}, {dt}, {rtol}, {atol})",
    )
    # frozen_equation
    frozen = dict(variable="'V'", initial="20.0", frozen="0.1", t_end="3.0", dt="0.5")
    out += _family(
        "frozen_equation",
        "gh.frozen_equation(G, {variable}, {initial}, {frozen}, {t_end}, {dt})",
        frozen,
        {
            "variable": [("'V'", True), ("'theta'", True), ("'x'", False), ("None", False)],
            "initial": reals(0.0, math.inf, lo_open=True, typical=20.0)[:14],
            "frozen": reals(-math.inf, math.inf, typical=0.1)[:12],
            "t_end": [
                ("3.0", True),
                ("0.5", True),
                ("0.0", False),
                ("1e300", False),
                ("10**400", False),
            ],
            "dt": [
                ("None", True),
                ("0.5", True),
                ("0.0", False),
                ("5e-324", False),
                ("4.0", False),
                ("float('nan')", False),
            ],
        },
        oracle="frozen_ok(r, {variable}, {initial}, {frozen}, {t_end}, {dt})",
    )
    for variable, initial, frozen_value, dt in [
        ("'theta'", "0.0", "1e-300", "None"),
        ("'theta'", "0.0", "1e-300", "0.5"),
        ("'V'", "1e300", "0.0", "None"),
        ("'V'", "1e300", "0.0", "0.5"),
        ("'V'", "20.0", "0.0", "None"),
        ("'theta'", "0.0", "1e100", "None"),
        ("'V'", "1e-300", "-1.0", "None"),
        ("'theta'", "1e6", "20.0", "0.5"),
    ]:
        out.append(
            {
                "public": "frozen_equation",
                "call": f"gh.frozen_equation(G, {variable}, {initial}, {frozen_value}, 10.0, {dt})",
                "setup": "",
                "param": "",
                "accepted": None,
                "value": initial,
                "oracle": f"frozen_ok(r, {variable}, {initial}, {frozen_value}, 10.0, {dt})",
            }
        )
    for t_end in ("0.5", "0.25", "1.5", "2.999"):
        out.append(
            {
                "public": "frozen_equation",
                "call": f"gh.frozen_equation(G, 'V', 20, 0, {t_end})",
                "setup": "",
                "param": "",
                "accepted": True,
                "value": t_end,
                "oracle": f"frozen_ok(r, 'V', 20, 0, {t_end}, None)",
            }
        )
    # step_difference: the report's step study, two frozen_equation runs
    study = dict(variable="'theta'", initial="-0.02702", frozen="25.8", t_end="3.0", dt="0.5")
    out += _family(
        "step_difference",
        "gh.step_difference(G, {variable}, {initial}, {frozen}, {t_end}, {dt})",
        study,
        {
            "variable": [("'theta'", True), ("'x'", False), ("None", False)],
            "initial": [("-0.02702", True), ("float('nan')", False), ("'0.1'", False)],
            "frozen": [("25.8", True), ("0.0", False), ("-1.0", False), ("float('inf')", False)],
            "t_end": [("3.0", True), ("0.0", False), ("1e300", False), ("10**400", False)],
            "dt": [
                ("0.5", True),
                ("0.25", True),
                ("None", False),
                ("0.0", False),
                ("5e-324", False),
                ("4.0", False),
                ("float('nan')", False),
            ],
        },
        oracle="step_ok(r, {variable}, {initial}, {frozen}, {t_end}, {dt})",
    )
    for args in ("'V', 25.8, -0.02702, 3.0, 0.5", "'V', 25.8, 0.5, 30.0, 0.5"):  # the second stops
        out.append(
            {
                "public": "step_difference",
                "call": f"gh.step_difference(G, {args})",
                "setup": "",
                "param": "",
                "accepted": True,
                "value": args,
                "oracle": f"step_ok(r, {args})",
            }
        )
    # growth_rate and first_intervals: the arguments besides the flight
    swing = "F = gh.reference(G, 55.0, -0.027, 300.0)"
    for public, call, param, accepted, oracle in [
        ("growth_rate", "gh.growth_rate(F, 50.83)", "", True,
         "growth_ok(r, F, 50.83, (200.0, 1500.0))"),
        ("growth_rate", "gh.growth_rate(F, 50.83, (0.0, 300.0))", "", True,
         "growth_ok(r, F, 50.83, (0.0, 300.0))"),
        ("growth_rate", "gh.growth_rate(F, 0.0)", "centre", False, ""),
        ("growth_rate", "gh.growth_rate(F, -50.83)", "centre", False, ""),
        ("growth_rate", "gh.growth_rate(F, float('nan'))", "centre", False, ""),
        ("growth_rate", "gh.growth_rate(F, '50.83')", "centre", False, ""),
        ("growth_rate", "gh.growth_rate(F, 50.83, (300.0, 0.0))", "window", False, ""),
        ("growth_rate", "gh.growth_rate(F, 50.83, (0.0, float('inf')))", "window", False, ""),
        ("growth_rate", "gh.growth_rate(F, 50.83, 300.0)", "window", False, ""),
        ("growth_rate", "gh.growth_rate(F, 50.83, (400.0, 500.0))", "flight", False, ""),
        ("growth_rate", "gh.growth_rate(gh.simulate(G, [20, 30], 0, 5, 0.5), 50.83)", "flight",
         False, ""),
        ("first_intervals", "gh.first_intervals(F, 1)", "", True, "intervals_ok(r, F, 1)"),
        ("first_intervals", "gh.first_intervals(F, 50)", "", True, "intervals_ok(r, F, 50)"),
        ("first_intervals", "gh.first_intervals(F, np.int64(3))", "", True,
         "intervals_ok(r, F, 3)"),
        ("first_intervals", "gh.first_intervals(F, 0)", "count", False, ""),
        ("first_intervals", "gh.first_intervals(F, 1.5)", "count", False, ""),
        ("first_intervals", "gh.first_intervals(F, True)", "count", False, ""),
        ("first_intervals", "gh.first_intervals(F, 10**400)", "count", False, ""),
        ("first_intervals", "gh.first_intervals(None)", "flight", False, ""),
    ]:
        out.append(
            {
                "public": public,
                "call": call,
                "setup": swing,
                "param": param,
                "accepted": accepted,
                "value": call,
                "oracle": oracle if accepted else "",
            }
        )
    # rhs
    out += _family(
        "rhs",
        "gh.rhs(G, {V}, {theta})",
        dict(V="20.0", theta="0.1"),
        {
            "V": [
                (c, None if c in ("5e-324", "2.2250738585072014e-308", "1e+308") else a)
                for c, a in reals(0.0, math.inf, lo_open=True, typical=20.0, arrays=True)
            ]
            + [("[20.0, 30.0]", True), ("np.array([[1.0, 2.0]])", True)],
            "theta": [*reals(-math.inf, math.inf, typical=0.1, arrays=True), ("[0.0, 0.1]", True)],
        },
        oracle="rhs_ok(r, {V}, {theta})",
    )
    out.append(
        {
            "public": "rhs",
            "call": "gh.rhs(G, [20, 30, 40], [0, 0.1])",
            "setup": "",
            "param": "theta",
            "accepted": False,
            "value": "shapes",
            "oracle": "",
        }
    )
    for V in ("5e-324", "1e-200", "1e-160", "1e150", "1e160"):
        out.append(
            {
                "public": "rhs",
                "call": f"gh.rhs(G, {V}, 0.0)",
                "setup": "",
                "param": "V",
                "accepted": None,
                "value": V,
                "oracle": f"rhs_ok(r, {V}, 0.0)",
            }
        )
    # analysis helpers
    out += _family(
        "amplification_factor",
        "gh.amplification_factor({method}, {z})",
        dict(method="'euler'", z="complex(-0.1, 0.5)"),
        {
            "method": [("'euler'", True), ("'rk4'", True), ("'RK4'", False), ("None", False)],
            "z": [
                ("complex(-0.1, 0.5)", True),
                ("0.5", True),
                ("np.array([0.1, 1j])", True),
                ("complex(1e300, 1e300)", None),
                ("'1'", False),
                ("None", False),
                ("complex(float('nan'), 0)", False),
                ("[]", False),
            ],
        },
        oracle="amplification_ok(r, {method}, {z})",
    )
    out += _family(
        "stability_limit",
        "gh.stability_limit({method}, {lam})",
        dict(method="'euler'", lam="complex(-0.004, 0.27)"),
        {
            "method": [("'euler'", True), ("'rk4'", True), ("'Euler'", False)],
            "lam": [
                ("complex(-0.004, 0.27)", True),
                ("-0.5", True),
                ("complex(0.1, 0.3)", False),
                ("complex(-1e-300, 1.0)", None),
                ("complex(-1e300, 1e300)", None),
                ("0j", False),
                ("'x'", False),
                ("complex(float('inf'), 0)", False),
                ("5e-324j - 5e-324", None),
            ],
        },
        oracle="limit_ok(r, {method}, {lam})",
    )
    out += _family(
        "observed_order",
        "gh.observed_order({coarse}, {medium}, {fine}, {ratio})",
        dict(coarse="1.0", medium="0.5", fine="0.25", ratio="2.0"),
        {
            "coarse": [
                ("1.0", True),
                ("0.5", False),
                ("10**400", False),
                ("float('nan')", False),
                ("np.float32(1.0)", True),
            ],
            "medium": [("0.5", True), ("1.0", False), ("float('nan')", False)],
            "fine": [("0.25", True), ("0.5", False), ("Fraction(1, 4)", True)],
            "ratio": reals(1.0, math.inf, lo_open=True, typical=2.0)[:10],
        },
        oracle="order_ok(r, {coarse}, {medium}, {fine}, {ratio})",
    )
    out += _family(
        "wrap_angle",
        "gh.wrap_angle({theta})",
        dict(theta="0.1"),
        {
            "theta": reals(-1e9, 1e9, typical=0.1, arrays=True)  # noqa: RUF005
            + [
                ("[1e9, -1e9, 3.5]", True),
                ("1e16", False),
                ("-7.0", True),
                ("math.pi", True),
                ("-math.pi", True),
                ("3 * math.pi", True),
                ("1e8 + 0.5", True),
            ]
        },
        oracle="wrap_ok(r, {theta})",
    )
    out += _family(
        "lumped",
        "gh.lumped({coefficient}, {rho}, {wing_area})",
        dict(coefficient="1.4", rho="1.225", wing_area="10.0"),
        {
            "coefficient": reals(-1e3, 1e3, typical=1.4, arrays=True),
            "rho": reals(1e-6, 1e3, typical=1.225),
            "wing_area": reals(1e-6, 1e6, typical=10.0),
        },
        oracle="lumped_ok(r, {coefficient}, {rho}, {wing_area})",
    )
    out.append(
        {
            "public": "lumped",
            "call": "gh.lumped(1e308, 1e3, 1e6)",
            "setup": "",
            "param": "coefficient",
            "accepted": False,
            "value": "1e308",
            "oracle": "",
        }
    )
    out += _family(
        "stall_speed",
        "gh.stall_speed({m}, {CL_max}, {g}, {rho}, {wing_area})",
        dict(m="390.0", CL_max="1.4", g="9.81", rho="1.225", wing_area="10.0"),
        {
            "m": reals(1e-12, 1e12, typical=390.0)[:12],
            "CL_max": reals(1e-6, 100.0, typical=1.4)[:12],
            "g": reals(1e-12, 1e12, typical=9.81)[:8],
            "rho": reals(1e-6, 1e3, typical=1.225)[:8],
            "wing_area": reals(1e-6, 1e6, typical=10.0)[:8],
        },
        oracle="stall_ok(r, {m}, {CL_max}, {g}, {rho}, {wing_area})",
    )
    out += _family(
        "DragPolar",
        "polar_values(gh.DragPolar({CD0}, {e}, {AR}))",
        dict(CD0="0.0116", e="0.9", AR="22.5"),
        {
            "CD0": reals(1e-9, 10.0, typical=0.0116),
            "e": reals(1e-3, 1.0, typical=0.9),
            "AR": reals(1e-3, 1e3, typical=22.5),
        },
        oracle="polar_ok(r, {CD0}, {e}, {AR})",
    )
    out += _family(
        "DragPolar",
        "polar_values(gh.DragPolar.with_best_glide({best_glide}, {e}, {AR}))",
        dict(best_glide="37.0", e="0.9", AR="22.5"),
        {
            # c_D0 = pi e AR / (4 best_glide**2) must be in [1e-9, 10]
            "best_glide": reals(math.sqrt(math.pi * 0.9 * 22.5 / 40), 1e3, typical=37.0)[:14],
            "e": reals(1e-3, 1.0, typical=0.9)[:10],
            "AR": reals(1e-3, 1e3, typical=22.5)[:10],
        },
        oracle="best_glide_ok(r, {best_glide}, {e}, {AR})",
    )
    for CL in ("0.5", "np.array([0.2, 1.0])", "0.0", "-1.0", "1e200", "float('nan')", "'1'"):
        out.append(
            {
                "public": "DragPolar",
                "call": f"gh.DragPolar(0.01, 0.9, 22.5).lift_to_drag({CL})",
                "setup": "",
                "param": "CL",
                "accepted": None,
                "value": CL,
                "oracle": f"ld_ok(r, {CL})",
            }
        )
    out += _family(
        "Sailplane",
        "sail_values(gh.Sailplane(POLAR, {m}, {g}, {rho}, {wing_area}))",
        dict(m="390.0", g="9.81", rho="1.225", wing_area="10.0"),
        {
            "m": reals(1e-12, 1e12, typical=390.0)[:10],
            "g": reals(1e-12, 1e12, typical=9.81)[:8],
            "rho": reals(1e-6, 1e3, typical=1.225)[:10],
            "wing_area": reals(1e-6, 1e6, typical=10.0)[:10],
        },
        oracle="sail_ok(r, {m}, {g}, {rho}, {wing_area})",
    )
    for V in ("26.0", "1.0", "1000.0", "0.0", "float('nan')", "'26'", "10**400"):
        out.append(
            {
                "public": "Sailplane",
                "call": f"gh.Sailplane(POLAR).trim_for_speed({V})",
                "setup": "",
                "param": "V",
                "accepted": None,
                "value": V,
                "oracle": f"trim_ok(r, {V})",
            }
        )
    for CL in ("0.9", "0.0", "100.0", "1e-300", "[0.5, 1.0]", "float('inf')"):
        out.append(
            {
                "public": "Sailplane",
                "call": f"gh.Sailplane(POLAR).glider({CL})",
                "setup": "",
                "param": "CL",
                "accepted": None,
                "value": CL,
                "oracle": "",
            }
        )
    # flights: peaks, periods, touchdown, errors, hand-built flights
    flights = {
        "even": "gh.simulate(G, 20, 0, 808/64, 1/64)",
        "uneven": "gh.simulate(G, 20, 0, 808/64, 1/64, sample_every=128)",
        "sparse": "gh.simulate(G, 20, 0, 100, 1/64, sample_every=97)",
        "ends": "gh.simulate(G, 5, -0.2, 70, 1/64, sample_every=None)",
        "rk4": "gh.simulate(G, 30, -0.1, 60, 0.5, 'rk4', sample_every=3)",
        "reference": "gh.reference(G, 20, 0, 30)",
        "sampled reference": "gh.reference(G, 20, 0, 30, dt=0.7)",
        "hand-built uneven": "hand_flight([0, 1, 1.5, 4, 4.2, 7], [1, 3, 3.5, 2, 2.1, 5])",
        "hand-built peak at gap": "hand_flight([0, 0.1, 5], [1, 2, 1])",
        "hand-built flat": "hand_flight([0, 1, 2, 3], [1, 2, 2, 1])",
        "hand-built one": "hand_flight([0.0], [1.0])",
    }
    for label, code in flights.items():
        for public, call in (
            ("velocity_peaks", "gh.velocity_peaks(F)"),
            ("velocity_peaks", "gh.velocity_peaks(F, refine=False)"),
            ("oscillation_period", "gh.oscillation_period(F)"),
            ("first_intervals", "gh.first_intervals(F)"),
            ("growth_rate", "gh.growth_rate(F, 20.0, (0.0, 100.0))"),
            ("touchdown", "gh.touchdown(F, ground=-50.0)"),
            ("first_swing", "gh.first_swing(F)"),
            ("height_about_descent", "gh.height_about_descent(F)"),
            ("plot_phase", "close_plot(gh.plot_phase(F))"),
            ("plot_time_series", "close_plot(gh.plot_time_series(F, 'theta'))"),
            ("plot_trajectory", "close_plot(gh.plot_trajectory(F))"),
        ):
            out.append(
                {
                    "public": public,
                    "call": call,
                    "setup": f"F = {code}",
                    "param": "flight",
                    "accepted": None,
                    "value": label,
                    "oracle": f"flight_ok('{public}', r, F, {call.endswith('False)')})",
                }
            )
    for bad, param in [
        ("hand_flight([0, 2, 1], [1, 2, 1])", "t"),
        ("hand_flight([0, 1, 1], [1, 2, 1])", "t"),
        ("hand_flight([0, 1, float('nan')], [1, 2, 1])", "t"),
        ("hand_flight([0, 1, 2], [1, float('inf'), 1])", "V"),
        ("hand_flight([0, 1, 2], [1, 2])", "t"),
        ("hand_flight([0, 1, 2], [1, -2, 1])", "V"),
        ("hand_flight([[0, 1, 2]], [1, 2, 1])", "t"),
        ("hand_flight([], [])", "t"),
        ("hand_flight([0, 1, 2], [1, 2, 1], status='stalled')", "status"),
        ("hand_flight([0, 1, 2], [1, 2, 1], dt=-1.0)", "dt"),
        ("hand_flight([0, 1, 2], [1, 2, 1], method='verlet')", "method"),
        ("hand_flight([0, 1, 2], [1, 2, 1], glider=None)", "glider"),
    ]:
        out.append(
            {
                "public": "Flight",
                "call": bad,
                "setup": "",
                "param": param,
                "accepted": False,
                "value": bad,
                "oracle": "",
            }
        )
    for public, call, param in [
        ("velocity_peaks", "gh.velocity_peaks(gh.simulate(G, [20, 30], 0, 5, 0.5))", "flight"),
        ("velocity_peaks", "gh.velocity_peaks(None)", "flight"),
        ("velocity_peaks", "gh.velocity_peaks(gh.simulate(G, 20, 0, 5, 0.5), refine=1)", "refine"),
        ("touchdown", "gh.touchdown(gh.simulate(G, 20, 0, 5, 0.5), ground=1.0)", "ground"),
        ("touchdown", "gh.touchdown(gh.simulate(G, 20, 0, 5, 0.5), ground=float('nan'))", "ground"),
        ("touchdown", "gh.touchdown(gh.simulate(G, 20, 0, 5, 0.5), ground=-1e6)", "flight"),
        (
            "max_errors",
            "gh.max_errors(gh.simulate(G, 20, 0, 5, 0.5), gh.simulate(G, 20, 0, 5, 0.5))",
            "ref",
        ),
        (
            "max_errors",
            "gh.max_errors(gh.simulate(G, 20, 0, 5, 0.5), gh.reference(G, 21, 0, 5))",
            "ref",
        ),
        (
            "max_errors",
            "gh.max_errors(gh.simulate(G, 20, 0, 5, 0.5), gh.reference(G, 20, 0, 4))",
            "ref",
        ),
        ("max_errors", "gh.max_errors('x', gh.reference(G, 20, 0, 4))", "flight"),
        ("member", "gh.simulate(G, [20, 30], 0, 5, 0.5).member(2)", "index"),
        ("member", "gh.simulate(G, [20, 30], 0, 5, 0.5).member(1.5)", "index"),
        ("member", "gh.simulate(G, [20, 30], 0, 5, 0.5).member(10**400)", "index"),
        ("member", "gh.simulate(G, 20, 0, 5, 0.5).member(0)", "member"),
        ("fit_damped_oscillation", "gh.fit_damped_oscillation([0, 1, 2], [1, 2, 3], 1j)", "t"),
        ("first_swing", "gh.first_swing(None)", "flight"),
        ("first_swing", "gh.first_swing(gh.simulate(G, [20, 30], 0, 5, 0.5))", "flight"),
        ("first_swing", "gh.first_swing(gh.simulate(G, 20, 0, 5, 0.5), [1.0, 2.0])", "t"),
        ("height_about_descent", "gh.height_about_descent(gh.reference(G, 20, 0, 5), 'x')", "t"),
        (
            "height_about_descent",
            "gh.height_about_descent(gh.reference(G, 20, 0, 5), [1.0, float('nan')])",
            "t",
        ),
        ("turning_points", "gh.turning_points([1.0, float('inf'), 2.0])", "values"),
        ("turning_points", "gh.turning_points('abc')", "values"),
        ("turning_points", "gh.turning_points([])", "values"),
        ("centre_of_swing", "gh.centre_of_swing([0.0, 1.0], [1.0, 2.0], None)", "glider"),
        ("centre_of_swing", "gh.centre_of_swing([0.0, 1.0], [1.0, 2.0], G, periods=0)", "periods"),
        ("centre_of_swing", "gh.centre_of_swing([0.0, float('nan')], [1.0, 2.0], G)", "t"),
        (
            "fit_damped_oscillation",
            "gh.fit_damped_oscillation(np.arange(10.0), np.arange(10.0), 'x')",
            "guess",
        ),
        (
            "fit_damped_oscillation",
            "gh.fit_damped_oscillation(np.arange(10.0), np.arange(10.0), -1j)",
            "guess",
        ),
        (
            "fit_damped_oscillation",
            "gh.fit_damped_oscillation(np.arange(10.0), [float('nan')] * 10, 1j)",
            "values",
        ),
        ("halve_until", "gh.halve_until(lambda dt: dt, 1e-3, 1.0, 1e-2)", "target"),
        ("halve_until", "gh.halve_until(lambda dt: 'x', 1e-3, 1.0)", "error"),
        ("halve_until", "gh.halve_until(lambda dt: float('nan'), 1e-3, 1.0)", "error"),
        ("halve_until", "gh.halve_until(None, 1e-3, 1.0)", "error"),
        ("halve_until", "gh.halve_until(lambda dt: dt, 1e-3, 1.0, 2.0)", "smallest"),
        ("printed", "rp.printed(1.0, 5, 1e-6)", "spec"),
        ("printed", "rp.printed(1.0, '.2q', 1e-6)", "spec"),
        ("printed", "rp.printed(float('nan'), '.2f', 1e-6)", "value"),
        ("printed", "rp.printed(1.0, '.2f', 0.0)", "below"),
        ("printed", "rp.printed(1.0, '.2f', 1e-6, unit=3)", "unit"),
        ("printed", "rp.printed('1', '.2f', 1e-6)", "value"),
        ("agreement", "rp.agreement(3.0)", "report"),
        ("agreement", "rp.agreement('')", "report"),
        ("agreement", "rp.agreement('abc')", "report"),
        ("agreement", "rp.agreement('1e400')", "report"),
        ("agreement", "rp.agreement('nan')", "report"),
        ("agreement", "rp.agreement('inf')", "report"),
        ("check", "course.check('1.1', 3.0, float('nan'))", "expected"),
        ("check", "course.check('1.1', 1.0, 1.0, digits=0)", "digits"),
        ("check", "course.check('1.1', 1.0, 1.0, digits=2.5)", "digits"),
        ("check", "course.check('1.1', 1.0, 1.0, digits=True)", "digits"),
        ("figures", "course.figures(float('nan'), 3)", "value"),
        ("figures", "course.figures(1.0, 18)", "digits"),
        ("figures", "course.figures('1', 3)", "value"),
        ("last_figure", "course.last_figure(0.0, 3)", "expected"),
        ("last_figure", "course.last_figure(1.0, 0)", "digits"),
        ("last_figure", "course.last_figure(float('inf'), 3)", "expected"),
        ("check", "course.check('1.1', 1.0, 0.0)", "expected"),
        ("factor_slips", "course.factor_slips(['m/s'])", "unit"),
        ("checked_kind", "gh.checked_kind('speed', 3, str, 'a string')", "speed"),
        ("checked_kind", "gh.checked_kind('method', 'rk5', ('euler', 'rk4'))", "method"),
        ("checked_real", "gh.checked_real('dt', float('nan'), 's')", "dt"),
        ("checked_real", "gh.checked_real('dt', -1.0, 's', above=0.0)", "dt"),
        ("checked_real", "gh.checked_real('n', 2.5, whole=True)", "n"),
        ("save_figure", "rp.save_figure(FIG, '../escape')", "name"),
        ("save_figure", "rp.save_figure(FIG, 'a/b')", "name"),
        ("save_figure", "rp.save_figure(FIG, '')", "name"),
        ("save_figure", "rp.save_figure(FIG, '.hidden')", "name"),
        ("save_figure", "rp.save_figure(FIG, 'a\\\\b')", "name"),
        ("save_figure", "rp.save_figure(FIG, 'x' * 300)", "name"),
        ("save_figure", "rp.save_figure(None, 'ok')", "fig"),
        ("Ledger", "rp.Ledger('../escape')", "notebook"),
        ("Ledger", "rp.Ledger('a/b')", "notebook"),
        ("Ledger", "rp.Ledger('')", "notebook"),
        ("Ledger", "rp.Ledger(3)", "notebook"),
        ("Ledger", "rp.Ledger('x', {'m': 1.0}, {'m': float('nan')})", "report_parameters"),
        ("Ledger", "rp.Ledger('x', {'m': 1.0}, {'g': 9.81})", "parameters"),
        ("Ledger", "rp.Ledger('x').add('a', '1', 'c', 'm', '1.0', float('nan'))", "method"),
        ("Ledger", "rp.Ledger('x').add('a', '1', 'c', 'm', 1.0, 1.0)", "report"),
        ("Ledger", "rp.Ledger('x').add('a', '1', 'c', 'm', '1.0', 1.0, source='blog')", "source"),
        ("slope", "gh.slope(G, 'torch')", "module"),
        ("slope", "gh.slope(G, 'math', 'x')", "moving"),
        ("slope", "gh.slope('G')", "glider"),
        ("euler_step", "gh.euler_step(gh.slope(G), (20.0, 0.0), 0.1)", "state"),
        ("euler_step", "gh.euler_step(gh.slope(G), (20.0, 0.0, 0.0, 0.0), 'x')", "dt"),
        ("rk4_step", "gh.rk4_step(None, (20.0, 0.0, 0.0, 0.0), 0.1)", "f"),
        ("glider_class", "gh.glider_class(None)", "model"),
        ("glider_class", "gh.glider_class(gh.MODEL, 'not a name')", "name"),
        ("derive_model", "gh.derive_model(None)", "rates"),
        ("derive_model", "gh.derive_model(table=())", "table"),
        ("explore", "course.explore(None, a=(0, 1))", "function"),
        ("explore", "course.explore(lambda a: None, a='x')", "a"),
        ("mark_vertical_exaggeration", "gh.mark_vertical_exaggeration(None)", "ax"),
        ("describe_figure", "rp.describe_figure(None)", "fig"),
        ("Table", "rp.Table([], [])", "headers"),
        ("Table", "rp.Table(['a', 'b'], [('1', '2'), ('3',)])", "rows"),
        ("Table", "rp.Table(['a'], [('1\\n2',)])", "rows"),
        ("Table", "rp.Table(['a'], [(float('nan'),)])", "rows"),
        ("Table", "rp.Table(['a'], [], notes='a note')", "notes"),
        ("Equation", "rp.Equation('x = 2', 'eq-2-1')", "equation"),
        ("Equation", "rp.Equation(sp.Eq(sp.Symbol('x'), 2), 'Eq 2.1')", "label"),
        ("plot_direction_field", "close_plot(gh.plot_direction_field(G, (40.0, 10.0)))", "V_range"),
        (
            "plot_direction_field",
            "close_plot(gh.plot_direction_field(G, resolution=1))",
            "resolution",
        ),
        (
            "plot_direction_field",
            "close_plot(gh.plot_direction_field(G, resolution=10**6))",
            "resolution",
        ),
        ("plot_direction_field", "close_plot(gh.plot_direction_field(G, (0.0, 10.0)))", "V_range"),
        ("plot_stability_region", "close_plot(gh.plot_stability_region('heun'))", "method"),
        (
            "plot_stability_region",
            "close_plot(gh.plot_stability_region('rk4', re_range=(1.0, -1.0)))",
            "re_range",
        ),
        (
            "plot_time_series",
            "close_plot(gh.plot_time_series(gh.simulate(G, 20, 0, 5, 0.5), 'z'))",
            "quantity",
        ),
        ("plot_phase", "close_plot(gh.plot_phase(gh.simulate(G, 20, 0, 5, 0.5), wrap=2))", "wrap"),
    ]:
        out.append(
            {
                "public": public,
                "call": call,
                "setup": "FIG = plt.figure()",
                "param": param,
                "accepted": False,
                "value": call,
                "oracle": "",
            }
        )
    for public, call, oracle in [
        (
            "fit_damped_oscillation",
            ("gh.fit_damped_oscillation(TT, 2 + np.exp(-0.05 * TT) * "
             "np.cos(0.7 * TT), complex(-0.04, 0.69))"),
            "close(r.rate, -0.05, 1e-6) and close(r.omega, 0.7, 1e-6) and close(r.centre, 2, 1e-6)",
        ),
        ("halve_until", "gh.halve_until(lambda dt: dt, 1e-3, 1.0)", "r == (2.0**-10, 2.0**-10)"),
        ("printed", "rp.printed(1e-12, '.2f', 1e-9, 'm')", "r == '< 1e-09 m'"),
        ("printed", "rp.printed(np.float32(2.5), '.2f', 1e-9)", "r == '2.50'"),
        ("printed", "rp.printed(Fraction(1, 3), '.3f', 1e-9)", "r == '0.333'"),
        (
            "agreement",
            "rp.agreement('50.83')",
            "close(r.low, 50.825, 1e-12) and close(r.high, 50.835, 1e-12)",
        ),
        ("check", "course.check('1.1', 1.0, 1.0)", "r is None"),
        ("checked_kind", "gh.checked_kind('name', 'a', str)", "r == 'a'"),
        ("checked_real", "gh.checked_real('x', Fraction(1, 4), 'm', at_most=1.0)", "r == 0.25"),
        ("checked_real", "gh.checked_real('x', np.float32(2.5))", "r == 2.5"),
        ("describe_value", "gh.describe_value('3')", "r == \"'3' (a str)\""),
        ("describe_value", "gh.describe_value('x' * 100)", "len(r) < 80 and '...' in r"),
        ("unattended", "gh.unattended()", "isinstance(r, bool)"),
        ("check", "course.check('1.1', float('inf'), 1.0)", "r is None"),  # prints "not yet"
        ("check", "course.check('1.1', '3', 1.0)", "r is None"),
        ("check", "course.check('1.1', 8.6, 8.575, 'kg/m', digits=3)", "r is None"),
        ("figures", "course.figures(1170.4, 3)", "r == '1170'"),
        ("figures", "course.figures(0.000381398, 3)", "r == '0.000381'"),
        ("figures", "course.figures(np.float32(2.5), 2)", "r == '2.5'"),
        ("figures", "course.figures(-0.0, 3)", "r == '0'"),
        ("figures", "course.figures(1e300, 3)", "r == '1e+300'"),
        ("last_figure", "course.last_figure(8.575, 3)", "close(r, 0.01, 1e-12)"),
        ("last_figure", "course.last_figure(-1170.4, 2)", "close(r, 100.0, 1e-12)"),
        ("last_figure", "course.last_figure(Fraction(1, 3), 1)", "close(r, 0.1, 1e-12)"),
        ("check", "course.check('1.1', np.float32(1.0), Fraction(1), 'm')", "r is None"),
        (
            "factor_slips",
            "course.factor_slips('m/s')",
            ("r == {'the sign': -1.0, 'a factor of 2': 2.0, 'a factor of 1/2': 0.5, "
             "'the unit: that is km/h, the answer is in m/s': 3.6}"),
        ),
        ("factor_slips", "course.factor_slips('')",
         "set(r) == {'the sign', 'a factor of 2', 'a factor of 1/2'}"),
        ("save_figure", "rp.save_figure(FIG, 'probe_ok')", "r is None"),
        ("describe_figure", "rp.describe_figure(FIG)", "isinstance(r, str)"),
        ("Ledger", "rp.Ledger('probe_ok').add('a1', '1', 'c', 'm', '1.0', 1.0)", "r is None"),
        ("slope", "gh.slope(G)(20.0, 0.1, 0.0, 0.0)", "rhs_ok(r, 20.0, 0.1)"),
        (
            "euler_step",
            "gh.euler_step(gh.slope(G), (20.0, 0.1, 0.0, 0.0), 0.25)",
            "simulate_state_ok(r, 20.0, 0.1, 0.25, 1, 'euler')",
        ),
        (
            "rk4_step",
            "gh.rk4_step(gh.slope(G), (20.0, 0.1, 0.0, 0.0), 0.25)",
            "simulate_state_ok(r, 20.0, 0.1, 0.25, 1, 'rk4')",
        ),
        ("explore", "course.explore(lambda a=1.0: None, a=(0.0, 2.0))", "r is None"),
        ("sliders_shown", "course.sliders_shown()", "r is False"),
        (
            "turning_points",
            "gh.turning_points(np.sin(np.linspace(0.0, 13.0, 200)))",
            "[k.size for k in r] == [2, 2]",
        ),
        (
            "centre_of_swing",
            "gh.centre_of_swing(TT, 7.0 + np.exp(-0.0078 * TT) * np.cos(0.2728 * TT), G)",
            "r.fit is None and 'less than 3 phugoid periods' in r.why",
        ),
        (
            "mark_vertical_exaggeration",
            "gh.mark_vertical_exaggeration(gh.plot_trajectory(gh.simulate(G, 20, 0, 50, 0.5)))",
            "r > 0",
        ),
        ("plot_direction_field", "close_plot(gh.plot_direction_field(G))", "r"),
        ("plot_stability_region", "close_plot(gh.plot_stability_region('rk4'))", "r"),
        ("glider_class", "gh.glider_class(gh.MODEL, 'Other')(m=1.0).m", "r == 1.0"),
        ("use_style", "rp.use_style()", "r is None"),
        (
            "Table",
            "repr(rp.Table([' a', 'b'], [(' 1', '|2|')], notes=['n']))",
            "r == ' a | b\\n 1 | |2|\\nn'",
        ),
        (
            "Table",
            "rp.Table(['a'], [('x|y',)])._repr_markdown_()",
            "r == '| a |\\n|---|\\n| x\\\\|y |'",
        ),
        (
            "Equation",
            "rp.Equation(sp.Eq(sp.Symbol('x'), 2), 'eq-2-1')._repr_markdown_()",
            "r == '$$\\nx = 2\\n$$ (eq-2-1)'",
        ),
        ("derive_model", "gh.derive_model().parameters", "len(r) == 4"),
        ("member", "gh.simulate(G, [20, 30], 0, 5, 0.5).member(-1).V0", "r == 30.0"),
        ("report_rates", "gh.report_rates(*sp.symbols('V theta m g C_D C_L'))", "len(r) == 4"),
        ("Parameter", "gh.Parameter('k', 'k', 'N/m', 0.0, 1.0, 0.5).high", "r == 1.0"),
        (
            "Claim",
            "rp.Claim('a', '1', 'c', 'm', '1.0', 'rule', 1.0, 1.0, 'reproduced', 'reproduced').id",
            "r == 'a'",
        ),
    ]:
        out.append(
            {
                "public": public,
                "call": call,
                "setup": "FIG = plt.figure()",
                "param": "",
                "accepted": True,
                "value": call,
                "oracle": oracle,
            }
        )
    for k, case in enumerate(out):
        case["id"] = k
    return out


# --------------------------------------------------------------- the independent computations


# ------------------------------------------------------------------------ running the cases
NONFINITE_WORD = re.compile(r"\b(?:inf|-inf|nan|infinity)\b", re.IGNORECASE)


def _finite(value: object, depth: int = 0) -> bool:
    import numpy as np

    if depth > 4:
        return True
    if isinstance(value, bool | str) or value is None:
        return not (isinstance(value, str) and NONFINITE_WORD.search(value))
    if isinstance(value, int | float | complex):
        return all(math.isfinite(part) for part in (complex(value).real, complex(value).imag))
    if isinstance(value, np.ndarray | np.generic):
        data = np.ma.getdata(value)
        return data.dtype.kind not in "fc" or bool(np.isfinite(data).all())
    if isinstance(value, tuple | list):
        return all(_finite(v, depth + 1) for v in value)
    if hasattr(value, "__dataclass_fields__"):
        return all(
            _finite(getattr(value, name), depth + 1)
            for name in value.__dataclass_fields__
            if name not in ("glider", "dense", "polar")
        )
    return True


def _evaluate(case: dict, namespace: dict) -> dict:
    """Run one case (in the forked child) and say what happened."""
    nonfinite_input = bool(re.search(r"inf|nan|10\*\*400", case["value"]))
    try:
        exec(case["setup"], namespace)  # noqa: S102 - the cases are this file's own code
        result = eval(case["call"], namespace)
    except ValueError as error:
        message = str(error)
        named = not case["param"] or re.search(rf"\b{re.escape(case['param'])}\b", message)
        if NONFINITE_WORD.search(message) and not nonfinite_input:
            return {"outcome": "non-finite", "detail": f"ValueError: {message}"}
        if case["accepted"] is True:
            return {"outcome": "refused valid input", "detail": message}
        if not named:
            return {"outcome": "unnamed ValueError", "detail": message}
        return {"outcome": "named ValueError", "detail": message}
    except Warning as warning:
        return {"outcome": "warning", "detail": f"{type(warning).__name__}: {warning}"}
    except _Timeout:
        return {"outcome": "timeout", "detail": f"over {LIMIT} s"}
    except Exception as error:  # noqa: BLE001 - any other exception breaks the contract
        return {"outcome": "other exception", "detail": f"{type(error).__name__}: {error}"}
    if case["accepted"] is False:
        return {"outcome": "accepted invalid input", "detail": repr(result)[:200]}
    if not _finite(result):
        return {"outcome": "non-finite", "detail": repr(result)[:300]}
    if not case["oracle"]:
        return {"outcome": "finite", "detail": ""}
    namespace["r"] = result
    try:
        right = eval(case["oracle"], namespace)
    except Exception as error:  # noqa: BLE001 - the oracle could not say
        return {
            "outcome": "wrong result",
            "detail": f"oracle failed: {type(error).__name__}: "
            f"{error}; result {repr(result)[:200]}",
        }
    if not right:
        return {"outcome": "wrong result", "detail": repr(result)[:300]}
    return {"outcome": "finite, checked", "detail": ""}


class _Timeout(BaseException):
    pass


def _alarm(_signum: int, _frame: object) -> None:
    raise _Timeout


def serve() -> None:
    """Read cases (JSON lines) on stdin; fork one child per case; write results on stdout."""
    results = os.fdopen(os.dup(1), "w")  # what a case prints goes nowhere; results go here
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - for the server's whole life
    import stranger_oracles

    namespace = dict(vars(stranger_oracles))
    for line in sys.stdin:
        case = json.loads(line)
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:
            os.close(read)
            signal.signal(signal.SIGALRM, _alarm)
            signal.alarm(LIMIT)
            try:
                result = _evaluate(case, dict(namespace))
            except BaseException as error:  # noqa: BLE001 - the child must always answer
                result = {
                    "outcome": "timeout" if isinstance(error, _Timeout) else "other exception",
                    "detail": repr(error)[:200],
                }
            os.write(write, json.dumps(result).encode())
            os._exit(0)
        os.close(write)
        ready, _, _ = select.select([read], [], [], LIMIT + 10)
        if ready:
            chunks = []
            while chunk := os.read(read, 65536):
                chunks.append(chunk)
            result = json.loads(
                b"".join(chunks) or b'{"outcome": "other exception", "detail": "the process died"}'
            )
        else:
            os.kill(pid, signal.SIGKILL)
            result = {"outcome": "timeout", "detail": f"killed after {LIMIT + 10} s"}
        os.close(read)
        os.waitpid(pid, 0)
        print(json.dumps({"id": case["id"], **result}), file=results, flush=True)
    results.close()
    sys.stdout.close()


def run(selected: list[dict] | None = None, workers: int | None = None) -> list[dict]:
    """Every case (or ``selected``), spread over ``workers`` servers; the cases with results."""
    selected = cases() if selected is None else selected
    workers = workers or os.cpu_count() or 1
    env = {
        **os.environ,
        "MPLBACKEND": "Agg",
        "GLIDER_BATCH": "1",
        "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "notebooks"),
                                       os.environ.get("PYTHONPATH", "")]),
    }
    env.setdefault("GLIDER_BUILD", str(ROOT / "build" / "stranger"))
    servers = [
        subprocess.Popen(
            [sys.executable, "-W", "error", __file__, "--serve"],
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )
        for _ in range(workers)
    ]
    for k, server in enumerate(servers):
        server.stdin.write("".join(json.dumps(c) + "\n" for c in selected[k::workers]))
        server.stdin.close()
    results = {}
    for server in servers:
        for line in server.stdout:
            item = json.loads(line)
            results[item["id"]] = item
        server.stdout.close()
        server.wait()
    return [
        {
            **case,
            **results.get(
                case["id"], {"outcome": "other exception", "detail": "no answer from the server"}
            ),
        }
        for case in selected
    ]


def main() -> int:
    if "--serve" in sys.argv:
        serve()
        return 0
    results = run()
    for item in results:
        if item["outcome"] in BREAKS or "-v" in sys.argv:
            print(
                f"[{item['outcome']}] {item['public']}: "
                f"{item['setup'] + '; ' if item['setup'] else ''}{item['call']} -> "
                f"{item['detail'][:300]}"
            )
    counts = Counter(item["outcome"] for item in results)
    print(
        f"{len(results)} cases over {len({i['public'] for i in results})} public names: "
        + ", ".join(f"{n} {k}" for k, n in counts.most_common())
    )
    return 1 if any(counts[b] for b in BREAKS) else 0


if __name__ == "__main__":
    sys.exit(main())
