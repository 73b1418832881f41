"""Executing notebooks (``python -m book``, which the Makefile runs): one notebook through
papermill into a build folder, written as ``.partial`` and moved into place only when it
finished; the stored notebooks (``make notebooks``), parameterised
runs (``make run``) and sweeps (``make sweep``).

Papermill and nbclient record what belongs to one particular run (timestamps, durations) and
the kernel may split one print into several stream chunks; nbconvert's ClearMetadata and
CoalesceStreams preprocessors remove both, so re-executing an unchanged notebook leaves
``git diff`` empty.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import multiprocessing
import os
import re
import shlex
import shutil
import signal
import sys
import time
import uuid
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from pathlib import Path

import nbformat
from jupyter_client.manager import AsyncKernelManager
from jupyter_core.paths import jupyter_runtime_dir
from traitlets import CaselessStrEnum, default

import course
import reproduction as rp
import story_range as sr
from book.cache import CELL_METADATA, file_digest

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
KERNEL = "glider"
EXPECTED_VERDICTS = ROOT / "tests" / "expected_verdicts.json"
#: Where make writes: build/ beside the project, or the folder named by GLIDER_BUILD.
BUILD = rp.build_folder()
#: What decides a chapter's outputs besides its own code and parameters (cache.chapter_key):
#: the helper, the modules beside the chapters, the lock, this executor and the cache.
RUN_INPUTS = [ROOT / "glider_helpers.py", *sorted(NOTEBOOKS.glob("*.py")),
              ROOT / "environment.txt", Path(__file__).resolve(),
              Path(__file__).resolve().with_name("cache.py")]



def normalize(path: Path) -> None:
    """Strip run-specific metadata from one notebook and merge its streams, in place: the
    cells keep their tags, JupyterLab's "jupyter" entry (a model answer's collapsed source)
    and myst-nb's "mystnb" (a figure's caption and name), the notebook its kernel, language
    and chapter summary."""
    from nbconvert.preprocessors import ClearMetadataPreprocessor, CoalesceStreamsPreprocessor

    nb = nbformat.read(path, as_version=4)
    clear = ClearMetadataPreprocessor(
        preserve_cell_metadata_mask=set(CELL_METADATA),
        preserve_nb_metadata_mask={"kernelspec", "language_info", "summary"})
    nb, _ = clear.preprocess(nb, {})
    nb, _ = CoalesceStreamsPreprocessor().preprocess(nb, {})
    for cell in nb.cells:  # the preprocessor clears code cells only; papermill marks them all
        cell.metadata = {k: v for k, v in cell.metadata.items() if k in CELL_METADATA}
    nbformat.write(nb, path)


def parse_value(text: str) -> object:
    """Read a -p value as papermill does: int, float, True/False/None, else a string."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return {"True": True, "False": False, "None": None}.get(text, text)


def parse_parameters(words: list[str]) -> dict[str, object]:
    """``["-p", "CD", "0.155", ...]`` -> ``{"CD": 0.155, ...}``."""
    parameters: dict[str, object] = {}
    k = 0
    while k < len(words):
        if words[k] not in ("-p", "--parameters") or k + 2 >= len(words):
            raise SystemExit(f"parameters must be given as -p NAME VALUE; got {words[k:]}")
        parameters[words[k + 1]] = parse_value(words[k + 2])
        k += 3
    return parameters


def check_parameters(notebook: Path, parameters: dict[str, object]) -> None:
    """Refuse names the notebook's parameters cell does not define."""
    import papermill

    known = papermill.inspect_notebook(str(notebook))
    unknown = sorted(set(parameters) - set(known))
    if unknown:
        raise SystemExit(
            f"{notebook.name}: unknown parameter(s) {', '.join(unknown)}; "
            f"its parameters cell defines: {', '.join(known)}"
        )


#: The longest parameter part of a run's name (characters): a long value is cut, with a digest.
RUN_NAME_LENGTH = 120


def why_it_stopped(error: BaseException) -> str:
    """What stopped a run, in one line: the cell and the error's own message (a helper's
    ValueError names the parameter and its range)."""
    ename, evalue = getattr(error, "ename", None), getattr(error, "evalue", None)
    if ename is not None:  # papermill's: the kernel's error, in a cell
        where = getattr(error, "cell_index", None)
        source = (getattr(error, "source", "") or "").strip().splitlines()
        cell = f"cell {where}" if where is not None else "a cell"
        first = f" (`{source[0][:60]}`)" if source else ""
        return f"{cell}{first} raised {ename}: {evalue}"
    return f"{type(error).__name__}: {error}"


def run_name(notebook: str, parameters: dict[str, object]) -> str:
    """A file-safe name for a run: ``03_simulation__CD=0.155_CL=5.746``."""
    if not parameters:
        return notebook
    text = re.sub(r"[^A-Za-z0-9=._+-]", "-", "_".join(f"{k}={v}" for k, v in parameters.items()))
    if len(text) > RUN_NAME_LENGTH:  # a file name has at most 255 bytes: the rest as a digest
        digest = hashlib.sha256(text.encode()).hexdigest()[:12]
        text = f"{text[:RUN_NAME_LENGTH - 13]}~{digest}"
    return f"{notebook}__{text}"


def execute(notebook: Path, output: Path, parameters: dict[str, object], build: Path,
            position: int = 0) -> None:
    """Execute one notebook with papermill (cwd notebooks/), its files going to ``build``,
    in a kernel on IPC sockets (:class:`LocalKernelManager`); on a terminal a bar at line
    ``position`` shows the cell it is running.

    The executed notebook is written as ``<name>.partial.ipynb`` when the run ends, and
    renamed; a run a cell stopped leaves ``<name>.FAILED.ipynb`` (as far as it ran), a run
    whose kernel died or timed out leaves none.
    """
    import papermill

    output.parent.mkdir(parents=True, exist_ok=True)
    partial = output.with_suffix(".partial.ipynb")
    failed = output.with_suffix(".FAILED.ipynb")
    for stale in (output, partial, failed):
        stale.unlink(missing_ok=True)
    os.environ[rp.BUILD_ENV] = str(build.resolve())  # the kernel runs in notebooks/
    os.environ["GLIDER_BATCH"] = "1"
    try:
        # Written once, when the run ends (or at the cell that raised): papermill's default
        # writes the whole notebook, figures and all, before and after every cell (166 times
        # for 02, 1.6-5 s of a chapter's run on a loaded machine).
        papermill.execute_notebook(
            str(notebook), str(partial), parameters=parameters, cwd=str(NOTEBOOKS),
            request_save_on_cell_execute=False,
            kernel_name=KERNEL, execution_timeout=900, kernel_manager_class=LocalKernelManager,
            progress_bar={"desc": notebook.stem, "position": position, "leave": False,
                          "disable": not sys.stderr.isatty()},
        )
    except BaseException:
        if partial.exists():
            partial.rename(failed)
        raise
    normalize(partial)
    partial.rename(output)


def command_run(_words: list[str]) -> int:
    """``make run NB=... P="..."``: NB and P come through the environment, never a shell."""
    name = Path(os.environ.get("NB", "")).stem
    if not name:
        raise SystemExit('usage: make run NB=03_simulation P="-p CD 0.155 -p CL 5.746"')
    notebook = NOTEBOOKS / f"{name}.ipynb"
    if not re.fullmatch(r"[A-Za-z0-9_]+", name) or not notebook.exists():
        raise SystemExit(f"NB must name a notebook in notebooks/ "
                         f"({', '.join(p.stem for p in sorted(NOTEBOOKS.glob('*.ipynb')))}); "
                         f"got {os.environ.get('NB')!r}")
    try:
        words = shlex.split(os.environ.get("P", ""))
    except ValueError as error:
        raise SystemExit(f"P could not be read as parameters ({error})") from None
    parameters = parse_parameters(words)
    check_parameters(notebook, parameters)
    label = run_name(name, parameters)
    folder = BUILD / "runs" / label
    try:
        execute(notebook, folder / f"{label}.ipynb", parameters, folder)
    except Exception as error:  # noqa: BLE001 -- said in one line; the failed notebook is kept
        failed = folder / f"{label}.FAILED.ipynb"
        shown = failed.relative_to(ROOT) if failed.is_relative_to(ROOT) else failed
        left = (f"; the notebook as far as it ran is {shown}" if failed.exists()
                else "; it left no notebook")
        print(f"make run: {name} stopped: {why_it_stopped(error)}{left}", file=sys.stderr)
        return 1
    print(f"wrote {(folder / f'{label}.ipynb')} and its ledger and figures")
    return 0


#: The report's Table 4.1: (C_D, C_L) [kg/m] of its four cases; case 2 is the chapters' default.
TABLE_4_1_CASES = ((0.155, 5.746), (0.04, 1.48), (0.009, 0.1), (1.15, 1.74))
#: Two pairs (C_D, C_L) [kg/m] off Table 4.1 but inside every chapter's slider ranges.
OFF_TABLE_CASES = ((0.01, 0.2), (0.5, 6.0))
SWEEP_V0 = (10.0, 20.0, 30.0, 40.0)  # m/s, the report's initial range
SWEEP_THETA0 = tuple(round(k * math.pi / 8, 6) for k in range(-2, 3))  # rad, -pi/4 ... pi/4


def case_chapters() -> list[str]:
    """The chapters a case of Table 4.1 applies to: those whose parameters cell sets CD and CL."""
    import papermill

    return [path.stem for path in sorted(NOTEBOOKS.glob("*.ipynb"))
            if {"CD", "CL"} <= set(papermill.inspect_notebook(str(path)))]


def cases_plan() -> list[tuple[str, dict[str, object]]]:
    """The runs of ``make cases`` (in CI): every chapter at every case of Table 4.1."""
    return [(name, {"CD": cd, "CL": cl}) for name in case_chapters()
            for cd, cl in TABLE_4_1_CASES]


def sweep_plan() -> list[tuple[str, dict[str, object]]]:
    """The runs of ``make sweep``: :func:`cases_plan`, two cases off the table, every chapter
    at its defaults (each run's explorers also draw at their sliders' ends), and 03 over a
    grid of starts."""
    plan = cases_plan()
    chapters = dict.fromkeys(name for name, _ in plan)  # the case chapters, in order
    plan += [(name, {"CD": cd, "CL": cl}) for name in chapters for cd, cl in OFF_TABLE_CASES]
    plan += [(path.stem, {}) for path in sorted(NOTEBOOKS.glob("*.ipynb"))]
    plan += [("03_simulation", {"V0": v, "theta0": th}) for v in SWEEP_V0 for th in SWEEP_THETA0]
    return plan


def beyond_defaults(notebook: Path, parameters: dict[str, object]) -> dict[str, object]:
    """The ``parameters`` whose values differ from the notebook's parameters cell."""
    import papermill

    defaults = papermill.inspect_notebook(str(notebook))
    return {name: value for name, value in parameters.items()
            if name not in defaults or parse_value(defaults[name]["default"]) != value}


def reuse(notebook: Path, parameters: dict[str, object], output: Path) -> bool:
    """Copy make report's execution of ``notebook`` to ``output`` (and its ledger and figures
    beside it) when that execution ran what this run would: the same code, inputs,
    parameters and environment (its cache key). False when there is none to reuse."""
    from book import cache

    environ = {**os.environ, "GLIDER_BATCH": "1"}
    key = cache.chapter_key(notebook, RUN_INPUTS, environ, beyond_defaults(notebook, parameters))
    entry = BUILD / "cache" / notebook.stem
    if cache.why_invalid(entry, key) is not None:
        return False
    output.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(entry / cache.EXECUTED, output)
    for files in ("ledger", "figures"):
        if (entry / files).is_dir():
            shutil.copytree(entry / files, output.parent / files, dirs_exist_ok=True)
    return True


def _sweep_run(name: str, parameters: dict[str, object], folder: Path) -> dict[str, object]:
    """One run of a sweep, in a worker: its row of the summary. A run make report already
    did (same code, inputs, parameters, environment) is copied from its cache, not repeated."""
    label = run_name(name, parameters)
    start = time.perf_counter()
    error = ""
    notebook, output = NOTEBOOKS / f"{name}.ipynb", folder / label / f"{label}.ipynb"
    try:
        status = "ok (make report's execution)" if reuse(notebook, parameters, output) else ""
        if not status:
            execute(notebook, output, parameters, folder / label)
            status = "ok"
    except Exception as exc:  # noqa: BLE001 -- a failed run is listed; the sweep goes on
        status, error = "failed", " ".join(why_it_stopped(exc).split())
    row: dict[str, object] = {"run": label, "notebook": name, "status": status, "error": error,
                              "seconds": round(time.perf_counter() - start, 1),
                              **{f"param {k}": v for k, v in parameters.items()}}
    ledger = folder / label / "ledger" / f"{name}.json"
    if status.startswith("ok") and ledger.exists():
        for claim in json.loads(ledger.read_text(encoding="utf-8")):
            row[f"{claim['id']} {claim['claim']} ({claim['unit']})"] = claim["method"]
    return row


def sweep(plan: list[tuple[str, dict[str, object]]], folder: Path, command: str,
          ends: bool = False) -> int:
    """Execute ``plan`` side by side (one process per core; the later chapters, the longer
    runs, first), with ``ends`` each run's explorers drawing at their sliders' ends as well;
    write ``folder/summary.csv`` in the plan's order; 1 when a run failed."""
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    # For the workers: the cases run as make report does (each model answer run), so that
    # a case make report already executed (the chapters' defaults) is reused.
    os.environ.pop(course.ENDS_ENV, None)
    if ends:
        os.environ[course.ENDS_ENV] = "1"
    os.environ[course.ANSWERS_ENV] = "1"
    finished = []

    def done(_k: int, run: Future) -> None:
        row = run.result()
        finished.append(row)
        print(f"[{len(finished)}/{len(plan)}] {row['run']}: {row['status']} "
              f"({row['seconds']} s)" + (f": {row['error']}" if row["error"] else ""),
              flush=True)

    runs = side_by_side([(_sweep_run, (name, parameters, folder))
                         for name, parameters in reversed(plan)], done)
    rows = [run.result() for run in reversed(runs)]  # in the plan's order
    columns: list[str] = []
    for row in rows:
        columns += [c for c in row if c not in columns]
    summary = folder / "summary.csv"
    with summary.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    failed = [row["run"] for row in rows if not row["status"].startswith("ok")]
    reused = sum(row["status"] != "ok" for row in rows) - len(failed)
    print(f"make {command}: {len(rows)} runs, {len(rows) - len(failed)} finished "
          f"({reused} of them make report's executions, reused), "
          f"{len(failed)} failed{': ' + ', '.join(failed) if failed else ''}; "
          f"wrote {summary.relative_to(ROOT) if summary.is_relative_to(ROOT) else summary}")
    return 1 if failed else 0


def command_sweep(_words: list[str]) -> int:
    """``make sweep``: :func:`sweep_plan` into build/sweep/."""
    return sweep(sweep_plan(), BUILD / "sweep", "sweep", ends=True)


def command_cases(_words: list[str]) -> int:
    """``make cases``: every chapter at every case of Table 4.1 into build/cases/ (in CI)."""
    return sweep(cases_plan(), BUILD / "cases", "cases")


#: The chapters whose story has a documented range on their glider's parameters, and those
#: whose range is on their own (story_range.story_conditions, sr.RUN_VALUE_CHAPTERS).
STORY_CHAPTERS = ("01_data", "02_step_size", "03_simulation", "04_validation")
REFINED_CHAPTERS = tuple(sr.RUN_VALUE_CHAPTERS)
#: How far beyond a range's end a run must be refused [relative].
BEYOND = 1e-6


def ends_plan() -> list[tuple[str, str, str, float | None, bool]]:
    """The runs of ``make ends``: every story chapter with each of its glider's parameters (05:
    its own, sr.REFINED_PARAMETERS) at each end of the range its story holds for
    (``sr.story_range`` at the chapter's defaults, the others at the report's values), and
    just beyond each end (:data:`BEYOND`).  Each run is ``(chapter, parameter, "low"/"high",
    value, refused)``: ``refused`` when it lies beyond and must stop at the check, naming the
    parameter.  Where 05's range ends at the helper's own end, there is nothing beyond to
    run (value None): the helper refuses it under its own name."""
    import papermill

    import glider_helpers as gh

    plan = []
    for name in STORY_CHAPTERS + REFINED_CHAPTERS:
        defaults = {key: parse_value(entry["default"]) for key, entry in
                    papermill.inspect_notebook(str(NOTEBOOKS / f"{name}.ipynb")).items()}
        if name in REFINED_CHAPTERS:
            glider = sr.refined_sailplane(defaults)
            accepted = {p.field: (p.low, p.high) for p in sr.RUN_VALUE_CHAPTERS[name]}
        else:
            glider = gh.Glider(**{p.field: defaults[p.field] for p in gh.PARAMETERS})
            accepted = {}
        ranges = sr.story_range(glider, name, defaults)
        for field, (low, high) in ranges.items():
            plan += [(name, field, "low", low, False), (name, field, "high", high, False)]
            below = low * (1 - BEYOND) if low > 0 else -BEYOND
            above = high * (1 + BEYOND)
            if field in accepted:
                below = None if low <= accepted[field][0] else below
                above = None if high >= accepted[field][1] else above
            plan += [(name, field, "low", below, True), (name, field, "high", above, True)]
    return plan


def _ends_run(name: str, field: str, value: float, refused: bool, folder: Path
              ) -> dict[str, object]:
    """One run of ``make ends``, in a worker: ran to its end, or (``refused``) stopped at the
    glider's check with a message naming ``field``."""
    row = _sweep_run(name, {field: value}, folder)
    if refused:
        error = str(row["error"]).partition(" raised ")[2]  # the kernel's error, not its cell
        named = error.startswith("ValueError") and re.search(rf"\b{re.escape(field)}\b", error)
        row["status"] = "refused by name" if row["status"] == "failed" and named else (
            f"NOT refused by name ({row['status']})")
    return row


def command_ends(_words: list[str]) -> int:
    """``make ends``: :func:`ends_plan` (``NB=...``: those chapters' part) into build/ends/,
    two at a time, and a table of what each run did; 1 unless every end ran to the end and
    every run beyond was refused (or lies beyond the helper's own end)."""
    folder = BUILD / "ends"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    os.environ.pop(course.ENDS_ENV, None)
    os.environ[course.ANSWERS_ENV] = "1"  # each model answer runs as well
    plan = ends_plan()
    wanted = {Path(name).stem for name in os.environ.get("NB", "").split()}
    if wanted:  # NB=05_refinement: that chapter's part of the plan only
        plan = [run for run in plan if run[0] in wanted]
    start = time.perf_counter()
    rows: dict[int, dict[str, object]] = {}

    def done(k: int, run: Future) -> None:
        rows[k] = run.result()
        print(f"[{len(rows)}/{len(plan)}] {rows[k]['run']}: {rows[k]['status']} "
              f"({rows[k]['seconds']} s)", flush=True)

    runs = [k for k, (*_, value, _refused) in enumerate(plan) if value is not None]
    for k in set(range(len(plan))) - set(runs):  # the helper's own end: nothing beyond it
        rows[k] = {"status": "the helper's end (nothing beyond)"}
    side_by_side([(_ends_run, plan[k][:2] + plan[k][3:] + (folder,)) for k in runs],
                 lambda j, run: done(runs[j], run))
    table = [["chapter", "parameter", "end", "value", "at the end", "just beyond"]]
    bad = []
    for k in range(0, len(plan), 4):  # low, high, below the low, above the high
        name, field = plan[k][:2]
        for j, end in ((0, "low"), (1, "high")):
            at, beyond = rows[k + j], rows[k + 2 + j]
            table.append([name, field, end, f"{plan[k + j][3]:.6g}",
                          "ran to its end" if at["status"] == "ok" else
                          f"FAILED: {at['error']}", str(beyond["status"])])
            if at["status"] != "ok" or beyond["status"] not in (
                    "refused by name", "the helper's end (nothing beyond)"):
                bad.append(f"{name} {field} {end}")
    widths = [max(len(row[c]) for row in table) for c in range(4)]
    lines = [" | ".join(f"{cell:<{w}}" for cell, w in zip(row[:4], widths, strict=True))
             + " | " + " | ".join(row[4:]) for row in table]
    (folder / "ends.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))
    print(f"make ends: {len(plan)} runs in {time.perf_counter() - start:.0f} s; "
          + (f"{len(bad)} ends failed: {', '.join(bad)}" if bad else
             "every end ran to its end and every run just beyond was refused by name")
          + f"; wrote {folder / 'ends.txt'}")
    return 1 if bad else 0


def run_all(notebooks: list[Path], folder: Path,
            parameters: dict[str, object] | None = None) -> list[Path]:
    """Execute ``notebooks`` side by side (one process per core) into ``folder/notebooks``,
    with ``folder`` as their build and the same ``parameters``.  Returns the notebooks that
    failed (their executed copy is ``.FAILED``)."""
    failed = []
    workers = min(len(notebooks), os.cpu_count() or 1)

    def done(k: int, run: Future) -> None:
        if run.exception() is None:
            print(f"== {notebooks[k].stem}: executed", flush=True)
            return
        print(f"{notebooks[k].stem} failed: {run.exception()}", file=sys.stderr)
        failed.append(notebooks[k])

    side_by_side([(_run_one, (notebook, folder, parameters or {}, k % workers))
                  for k, notebook in enumerate(notebooks)], done, workers)
    return failed


def side_by_side(calls: list[tuple[Callable, tuple]], done: Callable[[int, Future], None],
                 workers: int | None = None) -> list[Future]:
    """Run ``calls`` (function, arguments) in worker processes, one per core unless
    ``workers``; ``done(k, future)`` as call k finishes.  Ctrl-C stops the workers at once,
    silently (the caller says so).  Returns the futures, in the order of ``calls``."""
    with ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1,
                             initializer=_leave_interrupts) as pool:
        runs = [pool.submit(function, *arguments) for function, arguments in calls]
        index = {run: k for k, run in enumerate(runs)}
        try:
            for run in as_completed(runs):
                done(index[run], run)
        except KeyboardInterrupt:
            for worker in multiprocessing.active_children():
                worker.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return runs


def _leave_interrupts() -> None:
    """In a worker: Ctrl-C is the parent's to handle (it stops the workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_one(notebook: Path, folder: Path, parameters: dict[str, object],
             position: int) -> None:
    # One write: two workers start at once, and print() writes the line and its end apart.
    sys.stdout.write(f"== {notebook.stem}: running\n")
    sys.stdout.flush()
    execute(notebook, folder / "notebooks" / notebook.name, parameters, folder, position)


def chosen_chapters() -> list[Path]:
    """The chapters a command works on: every one, or those ``NB`` names (``make notebooks
    NB=03_simulation``, several separated by spaces)."""
    chapters = sorted(NOTEBOOKS.glob("*.ipynb"))
    wanted = os.environ.get("NB", "").split()
    unknown = sorted(set(wanted) - {nb.stem for nb in chapters})
    if unknown:
        raise SystemExit(f"NB names no chapter: {', '.join(unknown)} (the chapters: "
                         f"{', '.join(nb.stem for nb in chapters)})")
    return [nb for nb in chapters if not wanted or nb.stem in wanted]


def command_notebooks(_words: list[str]) -> int:
    """``make notebooks``: execute every notebook from a clean kernel into build/stored/ and
    move each over its stored copy only when all of them ran (a failure leaves them as
    they were) and none was changed while they ran (an edit saved meanwhile, a student's
    answer among them, is never thrown away: the run refuses, naming the notebook)."""
    folder = BUILD / "stored"
    shutil.rmtree(folder, ignore_errors=True)
    notebooks = chosen_chapters()

    def digests() -> dict[Path, str]:
        return {nb: file_digest(nb) for nb in notebooks}

    read = digests()
    failed = run_all(notebooks, folder)
    if failed:
        print(f"make notebooks: {', '.join(n.stem for n in failed)} failed; the stored notebooks "
              f"are unchanged (the executed ones are in {folder / 'notebooks'})", file=sys.stderr)
        return 1
    changed = [nb.name for nb, digest in digests().items() if digest != read[nb]]
    if changed:
        print(f"make notebooks: {', '.join(changed)} changed while it ran (an edit was saved); "
              "nothing was stored, so the edit is kept. Run make notebooks again to store "
              f"outputs for the notebooks as they are now (the executed ones are in "
              f"{folder / 'notebooks'})", file=sys.stderr)
        return 1
    for notebook in notebooks:
        shutil.copyfile(folder / "notebooks" / notebook.name, notebook)
    print(f"stored {len(notebooks)} notebooks")
    return 0



class LocalKernelManager(AsyncKernelManager):
    """A kernel for this machine only: its sockets are files (IPC transport) in Jupyter's
    runtime folder (build/.cache/), not TCP ports, so nothing goes over the network and
    ipykernel has no plain-text TCP to warn about."""

    transport = CaselessStrEnum(["tcp", "ipc"], default_value="ipc", config=True)

    async def _async_launch_kernel(self, kernel_cmd: list[str], **kw: object) -> object:
        # The kernel's own log (not the notebook's output) goes to a file, so that a run
        # that is stopped, and its kernels with it, prints nothing from them.
        log = Path(jupyter_runtime_dir()) / "kernels.log"
        log.parent.mkdir(parents=True, exist_ok=True)
        with log.open("a") as stream:  # the kernel holds its own copy
            kw.setdefault("stderr", stream)
            return await super()._async_launch_kernel(kernel_cmd, **kw)

    @default("ip")
    def _ip_default(self) -> str:
        # One name per kernel: kernels run side by side, and the sockets are ip-1 ... ip-5.
        runtime = Path(jupyter_runtime_dir())
        runtime.mkdir(parents=True, exist_ok=True)
        return str(runtime / f"glider-{uuid.uuid4().hex[:12]}")
