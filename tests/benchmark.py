"""Benchmark (``make bench``): accuracy per cost against the report's own loop, and feedback times.

Not collected by pytest. Part 1: every integrator case is timed in this one process, as the
median of several repeats after a warm-up, and reported as a ratio to the baseline -- the
report's Appendix C loop, re-created below. Part 2: what a person waits on -- each notebook,
``make report``, ``make test``, every explorer's redraw and the helper's import -- as
multiples of a floor measured in the same run (papermill on a notebook whose only cell
imports the helper). Ratios are what holds on a noisy machine. Results go to stdout and to
``build/bench.json``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import nbformat
import numpy as np

import glider_helpers as gh
import reproduction as rp

ROOT = Path(__file__).resolve().parent.parent

REPEATS = 5
V0, THETA0, T_END, DT = 5.0, -0.2, 2000.0, 1 / 64  # Section 4.4 flight
BATCH_T_END = 200.0  # s
BATCH_SAMPLE_EVERY = 64  # store one sample a second: 10 000 flights stay far below 2 GiB
TARGETS = {"rk4 ratio": 25.0, "euler ratio": 4.0, "batch ratio": 100.0, "reference s": 2.0}
#: Part 2: make report, make test and each chapter as multiples of the floor (a chapter under
#: papermill: issue 36's "the speed of a student"), an explorer's redraw [s], and
#: the helper's import [s] beyond importing what it imports at its top (numpy, sympy,
#: matplotlib.pyplot; scipy's parts are imported where they are used): the derived model
#: comes from its cache (glider_helpers.derive_model), not from sympy's solve.
FEEDBACK_TARGETS = {"make report": 6.0, "make test": 7.0, "chapter": 3.0, "explorer s": 0.3,
                    "import s": 0.3}
#: What the helper imports at its top: the floor its own import is measured against.
HELPER_DEPENDENCIES = "import numpy, sympy, matplotlib.pyplot"
EXPLORE_CALL = re.compile(r"course\.explore\((\w+)")
#: make report that executes nothing, and one after an edit of one chapter's prose, as
#: multiples of a full make report in the same run; make test as a multiple of that full one.
REBUILD_TARGETS = {"no-op": 0.1, "prose": 0.2, "make test": 1.5}


def appendix_c(V_init: float, th_init: float, t_end: float, t_step: float,
               m: float = 390, g: float = 9.81, Cd: float = 0.04, Cl: float = 1.48):
    """The report's Appendix C loop, as printed (numpy scalars, whole trajectory stored)."""
    Dt = 1 / t_step
    n_steps = int(round(t_end / Dt))  # noqa: RUF046 -- as the report wrote it
    X = np.zeros(4)
    dXdt = np.zeros(4)
    t_arr = np.zeros(n_steps + 1)
    X_arr = np.zeros((4, n_steps + 1))
    X_arr[0, 0] = V_init
    X_arr[1, 0] = th_init
    for i in range(1, n_steps + 1):
        t = t_arr[i - 1]
        V = X_arr[0, i - 1]
        th = X_arr[1, i - 1]
        x = X_arr[2, i - 1]
        y = X_arr[3, i - 1]
        X[0] = V
        X[1] = th
        X[2] = x
        X[3] = y
        dVdt = (-Cd * V**2 - m * g * np.sin(th)) / m
        dthdt = (Cl * V**2 - m * g * np.cos(th)) / (m * V)
        dxdt = V * np.cos(th)
        dydt = V * np.sin(th)
        dXdt[0] = dVdt
        dXdt[1] = dthdt
        dXdt[2] = dxdt
        dXdt[3] = dydt
        Xnew = X + Dt * dXdt
        X_arr[:, i] = Xnew
        t_arr[i] = t + Dt
    return t_arr, X_arr


def timed(run: Callable[[], object], repeats: int = REPEATS) -> tuple[object, list[float]]:
    """Warm up once, then time ``repeats`` calls [s]; return the last result and the times."""
    result = run()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return result, times


def peak_memory(run: Callable[[], object]) -> float:
    """Peak memory traced while ``run`` runs [bytes] (numpy reports to tracemalloc)."""
    tracemalloc.start()
    run()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return float(peak)


def largest_rk4_step(glider: gh.Glider, x_exact: float, limit: float = 1.0) -> float:
    """Largest step of 2, 1, 1/2, ... s whose RK4 x(2000 s) is within ``limit`` m."""
    return gh.halve_until(
        lambda h: abs(gh.simulate(glider, V0, THETA0, T_END, h, "rk4").x[-1] - x_exact),
        limit, 2.0)[0]


def main() -> int:
    glider = gh.Glider()
    reference, ref_times = timed(lambda: gh.reference(glider, V0, THETA0, T_END))
    x_exact = float(reference.x[-1])
    first_peak = gh.velocity_peaks(reference)
    peak_t, peak_V = float(first_peak.t[0]), float(first_peak.V[0])
    rk4_dt = largest_rk4_step(glider, x_exact)
    n_base = round(T_END / DT)

    (t_b, X_b), base_times = timed(lambda: appendix_c(V0, THETA0, T_END, 64))
    base = statistics.median(base_times)
    base_rate = n_base / base
    baseline_flight = gh.Flight(t_b, *X_b, status="ok", message="", glider=glider, V0=V0,
                                theta0=THETA0, t_end=T_END, dt=DT, method="euler")
    rows = []

    def record(case: str, method: str, step: str, times: list[float], steps: float,
               evaluations: float, flight: gh.Flight | None, ratio: float,
               memory: float | None = None) -> None:
        median = statistics.median(times)
        row = {"case": case, "method": method, "step": step,
               "median_s": median, "min_s": min(times), "max_s": max(times),
               "steps_per_s": steps / median, "rhs_per_s": evaluations / median,
               "x_error_m": None, "peak_V_error": None, "peak_t_error": None,
               "ratio_to_baseline": ratio,
               "peak_memory_MiB": None if memory is None else memory / 2**20}
        if flight is not None:
            row["x_error_m"] = float(flight.x[-1]) - x_exact
            peaks = gh.velocity_peaks(flight)
            row["peak_V_error"] = float(peaks.V[0]) - peak_V
            row["peak_t_error"] = float(peaks.t[0]) - peak_t
        rows.append(row)

    record("4.4 flight", "Appendix C loop", "1/64 s", base_times, n_base, n_base,
           baseline_flight, 1.0)
    euler, times = timed(lambda: gh.simulate(glider, V0, THETA0, T_END, DT))
    record("4.4 flight", "gh euler", "1/64 s", times, n_base, n_base, euler,
           base / statistics.median(times))
    # Relative to each variable's largest value: theta passes through zero, where an
    # element-by-element relative difference says nothing.
    same = max(float(np.max(np.abs(getattr(euler, q) - X_b[k])) / np.max(np.abs(X_b[k])))
               for k, q in enumerate(("V", "theta", "x", "y")))
    rk4, times = timed(lambda: gh.simulate(glider, V0, THETA0, T_END, rk4_dt, "rk4"))
    n_rk4 = round(T_END / rk4_dt)
    record("4.4 flight", "gh rk4", f"{rk4_dt:g} s", times, n_rk4, 4 * n_rk4, rk4,
           base / statistics.median(times))
    record("4.4 flight", "gh reference (DOP853)", "adaptive", ref_times, reference.steps,
           reference.rhs_evaluations, reference, base / statistics.median(ref_times))

    rng = np.random.default_rng(2017)
    n_batch = round(BATCH_T_END / DT)
    for size in (1_000, 10_000):
        V_starts = rng.uniform(10.0, 40.0, size)
        theta_starts = rng.uniform(-math.pi / 4, math.pi / 4, size)
        for method in ("euler", "rk4"):
            def run(method=method, V_starts=V_starts, theta_starts=theta_starts):
                return gh.simulate(glider, V_starts, theta_starts, BATCH_T_END, DT, method,
                                   sample_every=BATCH_SAMPLE_EVERY)

            batch, times = timed(run, repeats=REPEATS if size == 1_000 or method == "euler" else 3)
            flight_steps = size * n_batch
            record(f"batch of {size}, {BATCH_T_END:g} s", f"gh {method}", "1/64 s", times,
                   flight_steps, flight_steps * gh.EVALUATIONS_PER_STEP[method], None,
                   (flight_steps / statistics.median(times)) / base_rate, peak_memory(run))
            statuses, numbers = np.unique(batch.status, return_counts=True)
            rows[-1]["statuses"] = {s: int(n) for s, n in zip(statuses, numbers, strict=True)}

    # Keeping every step against keeping none, 1 000 flights x 12 800 steps: the kept states
    # should cost little beyond the integration, and little memory beyond their own bytes.
    V_starts, theta_starts = rng.uniform(10.0, 40.0, 1_000), rng.uniform(-0.5, 0.5, 1_000)
    keeping = {}
    for label, every in (("every step kept", 1), ("none kept", None)):
        def run(every=every):
            return gh.simulate(glider, V_starts, theta_starts, BATCH_T_END, DT, sample_every=every)

        batch, times = timed(run, repeats=3)
        flight_steps = 1_000 * n_batch
        record(f"batch of 1000, {label}", "gh euler", "1/64 s", times, flight_steps,
               flight_steps, None, (flight_steps / statistics.median(times)) / base_rate,
               peak_memory(run))
        kept_bytes = sum(np.ma.getdata(getattr(batch, q)).size * 8
                         for q in ("V", "theta", "x", "y"))
        rows[-1]["returned_MiB"] = kept_bytes / 2**20
        keeping[label] = rows[-1]
    header = (f"{'case':<22} {'method':<22} {'step':>9} {'median s':>9} {'min s':>8} {'max s':>8} "
              f"{'steps/s':>10} {'x err (m)':>10} {'peak V err':>10} {'ratio':>8}")
    print(f"Benchmark on {platform.machine()}, {platform.python_version()}, "
          f"numpy {np.__version__}; "
          f"median of {REPEATS} after a warm-up; ratio = speed relative to the Appendix C loop")
    print(header)
    for r in rows:
        def f(v, spec):
            return f"{'-':>10}" if v is None else format(v, spec)
        print(f"{r['case']:<22} {r['method']:<22} {r['step']:>9} {r['median_s']:>9.4f} "
              f"{r['min_s']:>8.4f} "
              f"{r['max_s']:>8.4f} {r['steps_per_s']:>10.3g} {f(r['x_error_m'], '+10.3g')} "
              f"{f(r['peak_V_error'], '+10.2g')} {r['ratio_to_baseline']:>8.1f}"
              + (f"  peak memory {r['peak_memory_MiB']:.0f} MiB" if r["peak_memory_MiB"] else ""))
    euler_row, rk4_row, ref_row = rows[1], rows[2], rows[3]
    batch_row = next(r for r in rows
                     if r["case"].startswith("batch of 10000") and "euler" in r["method"])
    kept, none = keeping["every step kept"], keeping["none kept"]
    checks = [
        ("RK4 |x error| < 1 m and >= 25x the baseline",
         abs(rk4_row["x_error_m"]) < 1 and rk4_row["ratio_to_baseline"] >= TARGETS["rk4 ratio"]),
        (f"Euler same result as the baseline (max rel. diff {same:.1e}) and >= 4x",
         same <= 1e-10 and euler_row["ratio_to_baseline"] >= TARGETS["euler ratio"]),
        ("batch of 10 000 (Euler) >= 100x the baseline's steps/s, memory < 2 GiB",
         batch_row["ratio_to_baseline"] >= TARGETS["batch ratio"]
         and batch_row["peak_memory_MiB"] < 2048),
        ("reference on the 2000 s flight < 2 s", ref_row["median_s"] < TARGETS["reference s"]),
        (("a batch keeping every step >= 0.7x the throughput of one keeping none "
          f"({kept['steps_per_s'] / none['steps_per_s']:.2f}x)"),
         kept["steps_per_s"] >= 0.7 * none["steps_per_s"]),
        (("... and its peak memory <= 1.3x the bytes of the returned arrays "
          f"({kept['peak_memory_MiB'] / kept['returned_MiB']:.2f}x)"),
         kept["peak_memory_MiB"] <= 1.3 * kept["returned_MiB"]),
    ]
    feedback_rows, feedback_checks = feedback() if "--integrators" not in sys.argv else ([], [])
    checks += feedback_checks
    for text, ok in checks:
        print(f"{'PASS' if ok else 'MISS'}  {text}")
    out = rp.build_folder() / "bench.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": platform.machine(), "python": platform.python_version(),
                               "numpy": np.__version__, "repeats": REPEATS,
                               "euler_vs_baseline_max_rel_diff": same, "rows": rows,
                               "feedback": feedback_rows,
                               "checks": dict(checks)}, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


def wall(command: list[str], **keywords: object) -> float:
    """Seconds that ``command`` takes (it must succeed)."""
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, **keywords)
    return time.perf_counter() - start


def run_notebook(notebook: Path, folder: Path, timing_cell: str = "") -> tuple[float, dict]:
    """Papermill one notebook as make report does; ``timing_cell`` is appended and its
    printed ``EXPLORER name seconds`` lines are returned. Returns (seconds without that
    cell, {explorer: seconds})."""
    nb = nbformat.read(notebook, as_version=4)
    if timing_cell:
        nb.cells.append(nbformat.v4.new_code_cell(timing_cell))
    source, output = folder / notebook.name, folder / f"out_{notebook.name}"
    nbformat.write(nb, source)
    env = {**os.environ, "GLIDER_BATCH": "1", rp.BUILD_ENV: str(folder / "build")}
    seconds = wall([sys.executable, "-m", "papermill", str(source), str(output), "--cwd",
                    str(ROOT / "notebooks"), "-k", "glider", "--no-progress-bar",
                    "--no-request-save-on-cell-execute"],  # written once, as make report does
                   env=env, stderr=subprocess.DEVNULL)
    executed = nbformat.read(output, as_version=4)
    explorers = {}
    if timing_cell:
        last = executed.cells[-1]
        seconds -= float(last.metadata.get("papermill", {}).get("duration") or 0.0)
        text = "".join(o.get("text", "") for o in last.outputs if o.get("output_type") == "stream")
        explorers = {name: float(value) for name, value in
                     re.findall(r"EXPLORER (\w+) ([0-9.e+-]+)", text)}
    return seconds, explorers


def timing_cell(names: list[str], repeats: int = 3) -> str:
    """A cell that calls each explorer with its defaults ``repeats`` times, figure drawn."""
    lines = ["import time as _time", "import matplotlib.pyplot as _plt"]
    for name in names:
        lines += ["_t = []",
                  f"for _ in range({repeats}):",
                  "    _s = _time.perf_counter()",
                  f"    {name}()",
                  "    _t.append(_time.perf_counter() - _s)",
                  "    _plt.close('all')",
                  f"print('EXPLORER {name}', sorted(_t)[len(_t) // 2])"]
    return "\n".join(lines)


def make_report(project: Path, build: Path) -> tuple[float, list[str]]:
    """``make report`` in ``project`` (a copy, with this project's venv) into ``build``:
    seconds, and the chapters it executed."""
    start = time.perf_counter()
    result = subprocess.run(["make", "report", f"VENV={ROOT / '.venv'}"], cwd=project,
                            env={**os.environ, rp.BUILD_ENV: str(build)}, check=True,
                            capture_output=True, text=True)
    seconds = time.perf_counter() - start
    return seconds, re.findall(r"^== (\w+): executing", result.stdout, re.MULTILINE)


def report_tree(build: Path) -> dict[str, str]:
    """Every file make report wrote, by path: its SHA-256 (two builds of the same sources
    must give the same)."""
    files = [path for path in (build / "report").rglob("*") if path.is_file()]
    return {str(path.relative_to(build)): hashlib.sha256(path.read_bytes()).hexdigest()
            for path in files}


def rebuilds() -> tuple[list[dict], list[tuple[str, bool]]]:
    """make report in a copy of the project: a full build (nothing cached), the same again,
    one sentence of 03's prose edited, and the edit undone; the trees compared."""
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as scratch:
        project, build = Path(scratch) / "project", Path(scratch) / "build"
        shutil.copytree(ROOT, project, ignore=shutil.ignore_patterns(
            ".git", ".venv", "build", "__pycache__", ".*_cache", ".ipynb_checkpoints"))
        full, executed_full = make_report(project, build)
        first = report_tree(build)
        noop, executed_noop = make_report(project, build)
        same_noop = report_tree(build) == first
        notebook = project / "notebooks" / "03_simulation.ipynb"
        original = notebook.read_bytes()
        edited = nbformat.read(notebook, as_version=4)
        prose = next(c for c in edited.cells if c.cell_type == "markdown" and ". " in c.source)
        prose.source = prose.source.replace(". ", ". One more sentence. ", 1)
        nbformat.write(edited, notebook)
        prose_s, executed_prose = make_report(project, build)
        notebook.write_bytes(original)
        _, executed_back = make_report(project, build)
        same_back = report_tree(build) == first
    rows += [{"what": "make report, full (nothing cached)", "seconds": full,
              "executed": executed_full},
             {"what": "make report, again (nothing changed)", "seconds": noop,
              "executed": executed_noop},
             {"what": "make report, one sentence of 03's prose edited", "seconds": prose_s,
              "executed": executed_prose}]
    chapters = len(list((ROOT / "notebooks").glob("*.ipynb")))
    checks = [
        (f"a full make report executes all {chapters} chapters ({len(executed_full)})",
         len(executed_full) == chapters),
        ((f"make report again executes nothing ({len(executed_noop)}), takes <= "
          f"{REBUILD_TARGETS['no-op']:g} x the full one ({noop / full:.3f}), and leaves the "
          "tree byte-identical"), not executed_noop and noop <= REBUILD_TARGETS["no-op"] * full
         and same_noop),
        ((f"after an edit of 03's prose make report executes nothing ({len(executed_prose)}) "
          f"and takes <= {REBUILD_TARGETS['prose']:g} x the full one ({prose_s / full:.3f})"),
         not executed_prose and prose_s <= REBUILD_TARGETS["prose"] * full),
        (("with the edit undone, the tree is the full build's again, byte for byte "
          f"({len(first)} files, {len(executed_back)} chapters executed)"),
         same_back and not executed_back),
    ]
    return rows, checks


def feedback() -> tuple[list[dict], list[tuple[str, bool]]]:
    """Part 2: the floor, each notebook, every explorer, the import, make report, make test."""
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        floor_nb = folder / "floor.ipynb"
        cell = nbformat.v4.new_code_cell("import glider_helpers as gh")
        nb = nbformat.v4.new_notebook(cells=[cell])
        nbformat.write(nb, floor_nb)
        floor = statistics.median(run_notebook(floor_nb, folder)[0] for _ in range(3))
        rows.append({"what": "floor: papermill, one cell importing the helper", "seconds": floor})
        explorer_times = {}
        for notebook in sorted((ROOT / "notebooks").glob("*.ipynb")):
            names = EXPLORE_CALL.findall(notebook.read_text(encoding="utf-8"))
            seconds, found = run_notebook(notebook, folder, timing_cell(names))
            rows.append({"what": f"notebook {notebook.stem}", "seconds": seconds})
            explorer_times.update({f"{notebook.stem}: {k}": v for k, v in found.items()})
    wall([sys.executable, "-c", "import glider_helpers"], cwd=ROOT)  # its derived model kept
    base = statistics.median(wall([sys.executable, "-c", HELPER_DEPENDENCIES]) for _ in range(5))
    helper = statistics.median(wall([sys.executable, "-c", "import glider_helpers"], cwd=ROOT)
                               for _ in range(5))
    rebuild_rows, rebuild_checks = rebuilds()
    report = rebuild_rows[0]["seconds"]
    test = wall(["make", "test"], cwd=ROOT)
    rows += [*rebuild_rows, {"what": "make test", "seconds": test}]
    rows += [{"what": f"explorer {k}", "seconds": v} for k, v in explorer_times.items()]
    rows += [{"what": "import glider_helpers beyond numpy, sympy, matplotlib.pyplot",
              "seconds": helper - base}]
    print(f"\nFeedback on {platform.machine()}: floor = {floor:.2f} s (papermill on a notebook "
          "whose only cell imports the helper)")
    for row in rows:
        row["floor_multiple"] = row["seconds"] / floor
        print(f"  {row['what']:<58} {row['seconds']:8.2f} s {row['floor_multiple']:6.1f} x floor")
    slowest = max(explorer_times.values(), default=math.inf)
    chapters = {row["what"].removeprefix("notebook "): row["floor_multiple"] for row in rows
                if row["what"].startswith("notebook ")}
    over = [f"{name} {multiple:.1f}" for name, multiple in chapters.items()
            if multiple > FEEDBACK_TARGETS["chapter"]]
    checks = [
        ((f"every chapter <= {FEEDBACK_TARGETS['chapter']:g} x floor "
          f"({'over: ' + ', '.join(over) if over else 'all within'})"), not over),
        (f"make report <= {FEEDBACK_TARGETS['make report']:g} x floor ({report / floor:.1f})",
         report / floor <= FEEDBACK_TARGETS["make report"]),
        (f"make test <= {FEEDBACK_TARGETS['make test']:g} x floor ({test / floor:.1f})",
         test / floor <= FEEDBACK_TARGETS["make test"]),
        *rebuild_checks,
        ((f"make test <= {REBUILD_TARGETS['make test']:g} x the full make report "
          f"({test / report:.2f})"), test <= REBUILD_TARGETS["make test"] * report),
        ((f"every explorer redraws in <= {FEEDBACK_TARGETS['explorer s']:g} s (slowest "
         f"{slowest:.2f} s)"), slowest <= FEEDBACK_TARGETS["explorer s"]),
        ((f"importing the helper costs <= {FEEDBACK_TARGETS['import s']:g} s beyond its "
         f"dependencies ({helper - base:.2f} s)"), helper - base <= FEEDBACK_TARGETS["import s"]),
    ]
    return rows, checks


if __name__ == "__main__":
    sys.exit(main())
