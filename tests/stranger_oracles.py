"""The independent computations of the stranger's probe (tests/stranger.py): mpmath at 40
digits and plain Python loops, no helper code, and the helpers the cases call by name."""

# The oracles zip rows of equal length, and unpack tuples by name to say what they hold.
# ruff: noqa: B905, RUF059

import itertools
import math
from fractions import Fraction

import matplotlib
import mpmath as mp
import numpy as np
import sympy as sp  # noqa: F401 - the cases (code in strings) call it by name

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import course  # noqa: F401 - the cases call it by name
import glider_helpers as gh
import reproduction as rp  # noqa: F401 - the cases call it by name

mp.mp.dps = 40
G = gh.Glider()
POLAR = gh.DragPolar.with_best_glide(37.0, 0.9, 22.5)
TT = np.linspace(0.0, 60.0, 400)


def close(a, b, rel, tiny=0.0):
    a, b = complex(a), complex(b)
    return abs(a - b) <= rel * abs(b) + tiny


def f(x):
    return float(np.asarray(x, dtype=float)) if not isinstance(x, (int, Fraction)) else float(x)


def steady(glider):
    return glider, gh.equilibrium(glider), gh.jacobian(glider), gh.eigenvalues(glider)


def mp_steady(m, g, CD, CL):
    m, g, CD, CL = (mp.mpf(f(v)) for v in (m, g, CD, CL))
    theta = -mp.atan(CD / CL)
    V = mp.sqrt(m * g * mp.cos(theta) / CL)
    return m, g, CD, CL, V, theta


def mp_jacobian(m, g, CD, CL, V, theta):
    return [
        [-2 * CD * V / m, -g * mp.cos(theta)],
        [CL / m + g * mp.cos(theta) / V**2, g * mp.sin(theta) / V],
    ]


def mp_eigs(J):
    tr, det = J[0][0] + J[1][1], J[0][0] * J[1][1] - J[0][1] * J[1][0]
    root = mp.sqrt(mp.mpc(tr**2 / 4 - det))
    return sorted(
        [complex(tr / 2 + root), complex(tr / 2 - root)], key=lambda z: (-z.imag, -z.real)
    )


def equilibrium_ok(r, m, g, CD, CL):
    *_, V, theta = mp_steady(m, g, CD, CL)
    return close(r[0], V, 1e-12) and close(r[1], theta, 1e-12)


def jacobian_ok(r, m, g, CD, CL):
    J = mp_jacobian(*mp_steady(m, g, CD, CL))
    return all(close(r[i][j], J[i][j], 1e-9, 1e-300) for i in range(2) for j in range(2))


def eigenvalues_ok(r, m, g, CD, CL):
    lam = mp_eigs(mp_jacobian(*mp_steady(m, g, CD, CL)))
    scale = max(abs(z) for z in lam)
    return all(close(a, b, 0, 1e-9 * scale) for a, b in zip(r, lam))


def steady_ok(r, m, g, CD, CL):
    glider, eq, J, lam = r
    return (
        glider.m == f(m)
        and glider.g == f(g)
        and glider.CD == f(CD)
        and glider.CL == f(CL)
        and equilibrium_ok(eq, m, g, CD, CL)
        and jacobian_ok(J, m, g, CD, CL)
        and eigenvalues_ok(lam, m, g, CD, CL)
    )


def phugoid_period_ok(r, m, g, CD, CL):
    lam = mp_eigs(mp_jacobian(*mp_steady(m, g, CD, CL)))[0]
    return close(r, 2 * math.pi / lam.imag, 1e-9)


def damping_ratio_ok(r, m, g, CD, CL):
    lam = mp_eigs(mp_jacobian(*mp_steady(m, g, CD, CL)))[0]
    return close(r, -lam.real / abs(lam), 1e-9, 1e-12)


def describe_glide_ok(r, m, g, CD, CL):
    steady = mp_steady(m, g, CD, CL)
    V = steady[4]
    lam = mp_eigs(mp_jacobian(*steady))[0]
    def shown(value, decimals=1):  # digits kept below 10: a tiny glider's speed is not "0.0"
        return f"{value:.{decimals}f}" if abs(value) >= 10 else f"{value:.3g}"

    speed = f"steady glide {shown(float(V))} m/s ({shown(3.6 * float(V), 0)} km/h)"
    if abs(lam.imag) > 0:
        return (isinstance(r, str) and r.startswith(speed)
                and f"phugoid period {shown(2 * math.pi / float(lam.imag))} s" in r)
    return (isinstance(r, str) and r.startswith(speed)
            and r.endswith("no phugoid (real eigenvalues)"))


def own_rates(V, theta, m=390.0, g=9.81, CD=0.04, CL=1.48):
    return (
        (-CD * V * V - m * g * math.sin(theta)) / m,
        (CL * V * V - m * g * math.cos(theta)) / (m * V),
        V * math.cos(theta),
        V * math.sin(theta),
    )


def own_flight(V, theta, dt, n, method, x=0.0, y=0.0):
    """Plain loops, no helper: the states, stopping where V would leave (0, inf)."""
    states = [(V, theta, x, y)]
    for _ in range(n):
        s = states[-1]
        try:
            if method == "euler":
                k = own_rates(s[0], s[1])
                new = tuple(a + dt * b for a, b in zip(s, k))
            else:
                k1 = own_rates(s[0], s[1])
                s2 = tuple(a + dt / 2 * b for a, b in zip(s, k1))
                if not s2[0] > 0:
                    break
                k2 = own_rates(s2[0], s2[1])
                s3 = tuple(a + dt / 2 * b for a, b in zip(s, k2))
                if not s3[0] > 0:
                    break
                k3 = own_rates(s3[0], s3[1])
                s4 = tuple(a + dt * b for a, b in zip(s, k3))
                if not s4[0] > 0:
                    break
                k4 = own_rates(s4[0], s4[1])
                new = tuple(
                    a + dt / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4)
                )
        except (OverflowError, ZeroDivisionError):
            break
        if not (new[0] > 0 and all(math.isfinite(q) for q in new)):
            break
        states.append(new)
    return states


def simulate_state_ok(r, V, theta, dt, n, method):
    want = own_flight(V, theta, dt, n, method)[-1]
    return all(close(a, b, 1e-12, 1e-12) for a, b in zip(r, want))


def simulate_ok(r, V0, theta0, t_end, dt, method, x0, y0, every):
    if not (1e-3 < f(V0) < 1e4 and abs(f(theta0)) < 1e3):
        return isinstance(r.message, str)  # far from any glide the state is chaotic: not compared
    n = round(f(t_end) / f(dt))
    states = own_flight(f(V0), f(theta0), f(dt), n, method, f(x0), f(y0))
    final = states[-1]
    stopped = len(states) - 1 < n
    if stopped != (r.status != "ok"):
        return False
    return all(close(a, b, 1e-11, 1e-9) for a, b in zip(r.final, final)) and close(
        r.t[-1], (len(states) - 1) * f(dt), 1e-12
    )


def batch_ok(r, V0, theta0, t_end, dt):
    V0, theta0 = np.broadcast_arrays(np.asarray(V0, float), np.asarray(theta0, float))
    return all(
        simulate_ok(r.member(i), V0[i], theta0[i], t_end, dt, r.method, 0.0, 0.0, 1)
        for i in range(V0.size)
    )


def reference_ok(r, V0, theta0, t_end, dt, rtol, atol):
    if r.status != "ok" or not 1e-3 < f(V0) < 1e3:
        return isinstance(r.message, str) and len(r.message) > 0
    own = own_flight(f(V0), f(theta0), 1e-3, round(min(f(r.t[-1]), 2.0) / 1e-3), "rk4")
    tolerance = 1e3 * (f(rtol) + f(atol)) + 1e-9
    return all(
        close(a, b, tolerance, tolerance)
        for a, b in zip(r.dense(len(own[1:]) * 1e-3) if len(own) > 1 else r.final, own[-1])
    )


def frozen_ok(r, variable, initial, frozen, t_end, dt):
    t_end = f(t_end)
    if r.status == "ok" and abs(r.t[-1] - t_end) > 1e-9 * t_end + (f(dt) / 2 if dt else 0):
        return False  # "reached t_end" must mean it
    return all(np.isfinite(r.values)) and r.t.size == r.values.size


def rhs_ok(r, V, theta):
    V, theta = np.broadcast_arrays(np.asarray(V, float), np.asarray(theta, float))
    for index in np.ndindex(V.shape):
        v, th = mp.mpf(float(V[index])), mp.mpf(float(theta[index]))
        m, g, CD, CL = (mp.mpf(x) for x in (390.0, 9.81, 0.04, 1.48))
        want = (
            (-CD * v * v - m * g * mp.sin(th)) / m,
            (CL * v * v - m * g * mp.cos(th)) / (m * v),
            v * mp.cos(th),
            v * mp.sin(th),
        )
        scale = (CD * v * v / m + g, (CL * v * v + m * g) / (m * v), v, v)  # the terms' size
        for k in range(4):
            got = np.asarray(r[k])[index] if np.ndim(r[k]) else r[k]
            if not close(got, want[k], 0, 1e-13 * scale[k]):
                return False
    return True


def amplification_ok(r, method, z):
    z = np.asarray(z, dtype=complex)
    want = 1 + z if method == "euler" else 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    return np.allclose(r, want, rtol=1e-12, atol=0)


def limit_ok(r, method, lam):
    lam = complex(lam)
    R = (
        (lambda z: 1 + z)
        if method == "euler"
        else (lambda z: 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)
    )
    return (
        r > 0
        and math.isfinite(r)
        and close(abs(R(r * lam)), 1.0, 1e-6)
        and abs(R(0.99 * r * lam)) <= 1
    )


def order_ok(r, c, m, f_, ratio):
    want = mp.log(
        abs(mp.mpf(float(c)) - mp.mpf(float(m))) / abs(mp.mpf(float(m)) - mp.mpf(float(f_)))
    ) / mp.log(mp.mpf(float(ratio)))
    return close(r, want, 1e-12, 1e-12)


def wrap_ok(r, theta):
    theta = np.atleast_1d(np.asarray(theta, float))
    r = np.atleast_1d(r)
    for a, b in zip(theta, r):
        want = mp.mpf(float(a)) - 2 * mp.pi * mp.floor((mp.mpf(float(a)) + mp.pi) / (2 * mp.pi))
        if want <= -mp.pi:
            want += 2 * mp.pi
        if not (-math.pi < b <= math.pi or close(abs(b), math.pi, 1e-12)):
            return False
        diff = abs(mp.mpf(float(b)) - want)
        if min(diff, abs(diff - 2 * mp.pi)) > 1e-7:
            return False
    return True


def lumped_ok(r, c, rho, S):
    return np.allclose(r, 0.5 * f(rho) * f(S) * np.asarray(c, dtype=float), rtol=1e-14, atol=0)


def stall_ok(r, m, CL, g, rho, S):
    want = mp.sqrt(
        2 * mp.mpf(f(m)) * mp.mpf(f(g)) / (mp.mpf(f(rho)) * mp.mpf(f(S)) * mp.mpf(f(CL)))
    )
    return close(r, want, 1e-12)


def polar_values(p):
    return (
        p,
        p.induced_factor,
        p.CL_best_glide,
        p.CL_min_sink,
        p.best_glide,
        p.CD(0.5),
        p.lift_to_drag(0.5),
    )


def polar_ok(r, CD0, e, AR):
    p, k, best, slow, ld, cd, ld_half = r
    CD0, e, AR = (mp.mpf(f(v)) for v in (CD0, e, AR))
    k_want = 1 / (mp.pi * e * AR)
    return (
        close(k, k_want, 1e-12)
        and close(best, mp.sqrt(CD0 / k_want), 1e-12)
        and close(slow, mp.sqrt(3 * CD0 / k_want), 1e-12)
        and close(ld, 1 / (2 * mp.sqrt(CD0 * k_want)), 1e-9)
        and close(cd, CD0 + k_want / 4, 1e-12)
        and close(ld_half, mp.mpf(0.5) / (CD0 + k_want / 4), 1e-12)
    )


def best_glide_ok(r, L, e, AR):
    return close(r[4], f(L), 1e-9) and polar_ok(r, r[0].CD0, e, AR)


def ld_ok(r, CL):
    CL = np.asarray(CL, float)
    return np.allclose(r, CL / (0.01 + CL**2 / (math.pi * 0.9 * 22.5)), rtol=1e-12, atol=0)


def sail_values(s):
    return s, s.speed_polar([0.5, 1.0]), s.glider(0.8)


def sail_ok(r, m, g, rho, S):
    s, polar, glider = r
    for k, c in enumerate((0.5, 1.0)):
        CL, CD = (
            0.5 * f(rho) * f(S) * c,
            0.5 * f(rho) * f(S) * (POLAR.CD0 + POLAR.induced_factor * c * c),
        )
        *_, V, theta = mp_steady(m, g, CD, CL)
        if not (close(polar.V[k], V, 1e-12) and close(polar.sink[k], -V * mp.sin(theta), 1e-11)):
            return False
    return True


def trim_ok(r, V):
    return close(gh.Sailplane(POLAR).speed_polar([r]).V[0], f(V), 1e-9)


def hand_flight(t, V, status="ok", dt=None, method="euler", glider=G):
    V = np.asarray(V, dtype=float) if np.ndim(V) else V
    zeros = np.zeros(np.shape(V))
    y = -np.arange(np.size(V), dtype=float) if np.ndim(V) == 1 else zeros
    return gh.Flight(
        t=np.asarray(t, dtype=float),
        V=V,
        theta=zeros,
        x=np.cumsum(np.ones(np.shape(V))) if np.ndim(V) == 1 else zeros,
        y=y,
        status=status,
        message="",
        glider=glider,
        V0=1.0,
        theta0=0.0,
        t_end=float(np.max(t)) if np.size(t) else 1.0,
        dt=dt,
        method=method,
    )


def close_plot(ax):
    plt.close(ax.figure)
    return True


def flight_ok(public, r, F, raw):
    t, V = np.asarray(F.t, float), np.asarray(np.ma.getdata(F.V), float)
    if public == "velocity_peaks":
        i = [k for k in range(1, len(V) - 1) if V[k] > V[k - 1] and V[k] >= V[k + 1]]
        if len(r.t) != len(i):
            return False
        if raw or F.dense is not None:
            return raw is False or (np.array_equal(r.t, t[i]) and np.array_equal(r.V, V[i]))
        for k, tp, vp in zip(i, r.t, r.V):
            a, b, c = np.polyfit(t[k - 1 : k + 2] - t[k], V[k - 1 : k + 2], 2)
            if a >= 0:
                want_t, want_V = t[k], V[k]
            else:
                want_t, want_V = t[k] - b / (2 * a), c - b * b / (4 * a)
            if not (close(tp, want_t, 1e-9, 1e-9) and close(vp, want_V, 1e-9, 1e-9)):
                return False
        return True
    if public == "first_intervals":
        return intervals_ok(r, F, 2)
    if public == "growth_rate":
        return growth_ok(r, F, 20.0, (0.0, 100.0))
    if public == "oscillation_period":
        p = gh.velocity_peaks(F)
        return close(r, (p.t[-1] - p.t[0]) / (p.t.size - 1), 1e-12)
    if public in ("first_swing", "height_about_descent"):
        V_eq, theta_eq = gh.equilibrium(F.glider)
        h = np.asarray(F.y, float) - V_eq * np.sin(theta_eq) * t
        if public == "height_about_descent":
            return np.array_equal(r[0], t) and np.allclose(r[1], h, rtol=1e-12, atol=1e-9)
        up = [k for k in range(1, len(h) - 1) if h[k] > h[k - 1] and h[k] >= h[k + 1]]
        down = [k for k in range(1, len(h) - 1) if h[k] < h[k - 1] and h[k] <= h[k + 1]
                and up and k > up[0]]
        if not (up and down):
            return r is None
        return close(r, 0.5 * (h[up[0]] - h[down[0]]), 1e-9, 1e-9)
    if public == "touchdown":
        y = np.asarray(F.y, float) + 50.0
        k = int(np.argmax(y <= 0))
        if F.dense is not None:
            return abs(F.dense(r.t)[3] + 50.0) < 1e-6
        s = y[k - 1] / (y[k - 1] - y[k])
        return close(r.t, t[k - 1] + s * (t[k] - t[k - 1]), 1e-9, 1e-12)
    return r is True


def intervals_ok(r, F, count):
    """first_intervals: the mean of the first ``count`` gaps between the peaks, summed here."""
    p = [float(t) for t in gh.velocity_peaks(F).t]
    gaps = [b - a for a, b in itertools.pairwise(p)][: int(count)]
    return close(r, math.fsum(gaps) / len(gaps), 1e-12)


def growth_ok(r, F, centre, window):
    """growth_rate: the least-squares slope of ln(V_peak - centre) on the peak times, written
    out (the means, then the sums of products) over the peaks inside the window."""
    p = gh.velocity_peaks(F)
    keep = [(float(t), math.log(float(v) - centre)) for t, v in zip(p.t, p.V, strict=True)
            if window[0] < t < window[1] and v - centre > 1e-8 * centre]
    mt = math.fsum(a for a, _ in keep) / len(keep)
    my = math.fsum(b for _, b in keep) / len(keep)
    slope = (math.fsum((a - mt) * (b - my) for a, b in keep)
             / math.fsum((a - mt) ** 2 for a, _ in keep))
    return close(r, slope, 1e-8, 1e-12)


def step_ok(r, variable, initial, frozen, t_end, dt):
    """step_difference: the two runs are frozen_equation's at dt and dt/2, and the difference
    is fine minus coarse at each whole second both reach."""
    coarse = gh.frozen_equation(gh.Glider(), variable, initial, frozen, t_end, dt)
    fine = gh.frozen_equation(gh.Glider(), variable, initial, frozen, t_end, f(dt) / 2)
    if not (np.array_equal(r.coarse.values, coarse.values)
            and np.array_equal(r.fine.values, fine.values)):
        return False
    reached = min(float(coarse.t[-1]), float(fine.t[-1]))
    seconds = list(range(int(reached) + 1))
    want = [fine.values[round(k / (f(dt) / 2))] - coarse.values[round(k / f(dt))]
            for k in seconds]
    return list(r.seconds) == seconds and list(r.difference) == want
