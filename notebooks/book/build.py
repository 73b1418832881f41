"""``make report``: execute what changed, render the book with Sphinx, check it, put it in place.

1. Each chapter whose cache entry is not valid for its current key (book.cache) is executed
   again, two side by side, into a new entry that is sealed (its manifest) and then moved in.
2. The book's source is put together in a staging folder: each chapter's current notebook
   merged with its entry's outputs (cache.merge), made into a page (code hidden but for the
   parameters and the loops a reader should read, each model answer collapsed), and the
   index, conclusions and ledger pages (book.pages).
3. Sphinx renders it (myst-nb, nothing executed; warnings are errors, references nitpicky);
   the pages are checked (book.check) and the verdicts compared with the reviewed ones.
4. Only then does the new report take the old one's place, in two renames that an interrupt
   cannot split. A failure or an interrupt at any step leaves the previous report as it was.

One build at a time: every command that writes the build folder holds its lock
(:func:`one_build_at_a_time`); a second one waits, saying so.
"""

from __future__ import annotations

import ast
import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from concurrent.futures import Future
from pathlib import Path

import nbformat

import course
import reproduction as rp
from book import cache, check, pages
from book.run import BUILD, NOTEBOOKS, ROOT, RUN_INPUTS, execute, side_by_side

BOOK = Path(__file__).resolve().parent
CHAPTERS = sorted(NOTEBOOKS.glob("*.ipynb"))
#: What decides the book besides the chapters: its code, configuration and sources.
BOOK_INPUTS = [*sorted(BOOK.glob("*.py")), *sorted(BOOK.glob("*.md")),
               NOTEBOOKS / "references.bib", ROOT / "tests" / "expected_verdicts.json"]
CACHE = BUILD / "cache"
REPORT = BUILD / "report"
PDF_NAME = "glider-report.pdf"
#: The printed book, kept beside the report with the key of the book it printed.
PDF = BUILD / PDF_NAME
#: The code cells whose source a page shows: the parameters and the loops a reader should read.
SHOWN_CODE = {"parameters", "show-code"}
#: Cells that only do something in JupyterLab: the answer a reader fills in, and its check.
LAB_ONLY = {"code-only", "your-answer", "check"}


@contextlib.contextmanager
def one_build_at_a_time(build: Path, command: str) -> Iterator[None]:
    """Hold the build folder's lock while ``command`` runs; wait for another holder, saying
    who it is. The lock is the kernel's (flock), so a killed build leaves none behind."""
    build.mkdir(parents=True, exist_ok=True)
    with (build / ".lock").open("a+") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another build"
            print(f"{command}: waiting for {holder} to finish (one build at a time in "
                  f"{build})", flush=True)
            fcntl.flock(handle, fcntl.LOCK_EX)
        handle.seek(0)
        handle.truncate()
        handle.write(f"{command} (process {os.getpid()})\n")
        handle.flush()
        try:
            yield
        finally:
            handle.seek(0)
            handle.truncate()


def run_environment() -> dict[str, str]:
    """The environment make report executes in: unattended, with each model answer run (the
    book shows them collapsed)."""
    return {**os.environ, "GLIDER_BATCH": "1", course.ANSWERS_ENV: "1"}


def keys(environ: dict[str, str]) -> dict[str, str]:
    """Each chapter's current cache key."""
    return {notebook.stem: cache.chapter_key(notebook, RUN_INPUTS, environ)
            for notebook in CHAPTERS}


def _execute_entry(notebook: Path, entry: Path, key: str, position: int) -> None:
    """Execute ``notebook`` into a new entry beside ``entry``, seal it, and move it in.
    A failed run leaves its executed notebook in ``<build>/failed/``."""
    partial = entry.with_name(f".{entry.name}.partial-{os.getpid()}")
    cache.discard(partial)
    sys.stdout.write(f"== {notebook.stem}: executing\n")
    sys.stdout.flush()
    try:
        execute(notebook, partial / cache.EXECUTED, {}, partial, position)
    except BaseException:
        failed = partial / cache.EXECUTED.replace(".ipynb", ".FAILED.ipynb")
        if failed.exists():
            kept = BUILD / "failed" / notebook.name
            kept.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(failed, kept)
        cache.discard(partial)
        raise
    cache.seal(partial, key)
    cache.discard(entry)
    partial.rename(entry)


def execute_stale(current: dict[str, str]) -> list[str]:
    """Execute every chapter whose entry is not valid for its key, side by side; returns
    the chapters that failed (each said why)."""
    stale = {}
    for notebook in CHAPTERS:
        why = cache.why_invalid(CACHE / notebook.stem, current[notebook.stem])
        if why:
            stale[notebook] = why
            print(f"== {notebook.stem}: to execute ({why})", flush=True)
    if not stale:
        return []
    CACHE.mkdir(parents=True, exist_ok=True)
    (BUILD / "failed").mkdir(parents=True, exist_ok=True)
    for notebook in stale:
        (BUILD / "failed" / notebook.name).unlink(missing_ok=True)
    failed = []
    order = list(stale)

    def done(k: int, run: Future) -> None:
        name = order[k].stem
        if run.exception() is None:
            print(f"== {name}: executed", flush=True)
            return
        failed.append(name)
        print(f"make report: {name} failed:\n{str(run.exception()).strip()}\n"
              f"make report: its executed notebook is {BUILD / 'failed' / order[k].name}",
              file=sys.stderr, flush=True)

    workers = min(len(order), 2, os.cpu_count() or 1)
    side_by_side([(_execute_entry, (notebook, CACHE / notebook.stem, current[notebook.stem],
                                    k % workers)) for k, notebook in enumerate(order)],
                 done, workers)
    with contextlib.suppress(OSError):
        (BUILD / "failed").rmdir()  # gone when no chapter's failure is left in it
    return failed


def check_hint(check_cell: nbformat.NotebookNode | None) -> str:
    """The hint an exercise's check gives a wrong answer (its ``hint=``, a string literal)."""
    if check_cell is None:
        return ""
    for node in ast.walk(ast.parse(check_cell.source)):
        if isinstance(node, ast.Call) and ast.unparse(node.func) == "course.check":
            hint = next((k.value for k in node.keywords if k.arg == "hint"), None)
            return ast.literal_eval(hint) if isinstance(hint, ast.Constant) else ""
    return ""


def answer_cell(solution: nbformat.NotebookNode,
                check_cell: nbformat.NotebookNode | None) -> nbformat.NotebookNode:
    """An exercise's hint and model answer for a page, each a collapsed dropdown: the hint its
    check gives, then the answer's code, without the ``if answers:`` that keeps it from
    running in the stored notebook, and the model's answer that its check (run by make
    report) printed."""
    lines = solution.source.split("\n")
    start = lines.index("if answers:") + 1
    code = textwrap.dedent("\n".join(lines[start:]))
    printed = "".join(o.get("text", "") for o in (check_cell or {}).get("outputs", []))
    result = next((line for line in printed.splitlines()
                   if line.startswith(course.MODEL_ANSWER)), "")
    hint = check_hint(check_cell)
    hint = hint[:1].upper() + hint[1:]
    cell = nbformat.v4.new_markdown_cell(
        (f"```{{admonition}} A hint\n:class: dropdown hint\n\n{hint}\n```\n\n" if hint else "")
        + "````{admonition} The answer\n:class: dropdown answer\n\n"
        f"```python\n{code}\n```\n\n" + (f"{result}\n" if result else "") + "````",
        metadata={"tags": ["solution"]})
    cell.id = solution.get("id", "answer")  # it takes the solution's place: builds stay identical
    return cell


def page_notebook(merged: dict) -> nbformat.NotebookNode:
    """The executed chapter as its page shows it: code hidden but :data:`SHOWN_CODE`, the
    JupyterLab-only cells left out, each model answer collapsed, no widget state."""
    nb = nbformat.reads(json.dumps(merged), as_version=4)
    nb.metadata.pop("widgets", None)  # explorers draw their default here; no widget scripts
    cells = []
    for index, cell in enumerate(nb.cells):
        tags = set(cell.metadata.get("tags", []))
        if "solution" in tags:
            after = nb.cells[index + 1] if index + 1 < len(nb.cells) else None
            cells.append(answer_cell(cell, after if after is not None and "check" in
                                     after.metadata.get("tags", []) else None))
            continue
        if tags & LAB_ONLY:
            continue
        if cell.cell_type == "markdown":  # the claims' targets, which JupyterLab never shows
            cell.source = pages.book_labels(cell.source)
        if cell.cell_type == "code" and not tags & SHOWN_CODE:
            cell.metadata["tags"] = sorted(tags | {"remove-input"})
        for output in cell.get("outputs", []):  # the ledger's rows are for the ledger page
            data = output.get("data", {})
            data.pop(rp.LEDGER_MIME, None)
            if rp.TABLE_KEY_LAB in data.get("text/markdown", ""):  # the book has a key page
                data["text/markdown"] = data["text/markdown"].replace(rp.TABLE_KEY_LAB,
                                                                      rp.TABLE_KEY)
        figures = [o["data"] for o in cell.get("outputs", []) if "image/png" in o.get("data", {})]
        if figures:  # a figure's alt text: what it shows, its titles (rp.describe_figure)
            image = cell.metadata.setdefault("mystnb", {}).setdefault("image", {})
            image.setdefault("alt", "; ".join(dict.fromkeys(
                " ".join(str(f.get("text/plain", "a figure")).split()) for f in figures)))
        cells.append(cell)
    nb.cells = cells
    return nb


def digest_of(paths: list[Path], extra: object = None) -> str:
    """SHA-256 of the contents of ``paths`` (missing ones as missing) and ``extra``."""
    hashes = {str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path):
              cache.file_digest(path) if path.exists() else None for path in paths}
    text = json.dumps([hashes, extra], sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def book_key(current: dict[str, str]) -> str:
    """The key of the rendered book: what it shows (:func:`content_key`) and the printed
    book it links, if any."""
    content = content_key(current)
    return digest_of([], {"content": content, "pdf": pdf_for(current, content)})


def content_key(current: dict[str, str]) -> str:
    """What the printed book shows: the book's key without the PDF it links."""
    return digest_of([*CHAPTERS, *BOOK_INPUTS], {"executions": current})


def pdf_for(current: dict[str, str], content: str | None = None) -> str | None:
    """The printed book's digest when it was printed from the book as it is now (its
    :func:`content_key`, ``content`` where the caller has it), else None."""
    try:
        printed = json.loads(PDF.with_suffix(".json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if printed.get("key") != (content or content_key(current)) or not PDF.exists():
        return None
    digest = cache.file_digest(PDF)
    return digest if digest == printed.get("digest") else None


def write_source(source: Path, current: dict[str, str]) -> pages.Links:
    """The book's source in ``source``: the chapters' pages (each notebook merged with its
    execution), the index, conclusions, ledger and references, ledger.csv, the PDF."""
    files = source / "_files"
    # A page's download button offers its source: for a chapter, its executed notebook.
    (files / "_sources").mkdir(parents=True)
    for notebook in CHAPTERS:
        entry = CACHE / notebook.stem
        merged = cache.merge(cache.read(notebook), cache.read(entry / cache.EXECUTED))
        nbformat.write(nbformat.from_dict(merged), files / "_sources" / notebook.name)
        nbformat.write(page_notebook(merged), source / notebook.name)
        for folder in ("ledger", "figures"):
            if (entry / folder).is_dir():
                shutil.copytree(entry / folder, files / folder, dirs_exist_ok=True)
    ledgers = pages.read_ledgers(files / "ledger")
    link = pages.Links(CHAPTERS)
    pdf = PDF_NAME if pdf_for(current) else None
    if pdf:
        shutil.copyfile(PDF, source / PDF_NAME)
    pages.write_ledger_csv(ledgers, source / "ledger.csv")
    (source / "index.md").write_text(pages.index_page(CHAPTERS, ledgers, link, pdf),
                                     encoding="utf-8")
    (source / "conclusions.md").write_text(pages.conclusions_page(ledgers, link),
                                           encoding="utf-8")
    (source / "ledger.md").write_text(pages.ledger_page(CHAPTERS, ledgers, link),
                                      encoding="utf-8")
    shutil.copyfile(BOOK / "references.md", source / "references.md")
    return link


def sphinx(source: Path, output: Path, builder: str = "html") -> None:
    """Render ``source`` into ``output`` with the book's configuration: warnings are errors,
    references nitpicky, nothing kept from an earlier build."""
    command = [sys.executable, "-m", "sphinx", "-b", builder, "-W", "--keep-going", "-n", "-q",
               "-E", "-c", str(BOOK), "-d", str(output.parent / f".doctrees-{builder}"),
               str(source), str(output)]
    result = subprocess.run(command, capture_output=True, text=True, check=False,
                            env={**os.environ, "SOURCE_DATE_EPOCH": "0"})
    if result.returncode:
        raise RuntimeError("Sphinx could not render the book:\n"
                           + (result.stderr or result.stdout).strip())


def finish_site(source: Path, site: Path) -> None:
    """What the pages link besides themselves: MathJax, the executed notebooks, the ledgers
    and figures the chapters wrote (the download links themselves are Sphinx's)."""
    from book import conf

    shutil.copytree(conf.MATHJAX_FOLDER, site / "_static" / "mathjax",
                    ignore=shutil.ignore_patterns("localization"))
    shutil.copytree(source / "_files", site, dirs_exist_ok=True)
    shutil.copyfile(source / "ledger.csv", site / "ledger.csv")


def swap_in(new: Path, target: Path) -> None:
    """Put ``new`` in ``target``'s place; an interrupt cannot fall between the two renames."""
    old = target.with_name(f".{target.name}.old-{os.getpid()}")
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        if target.exists():
            target.rename(old)
        new.rename(target)
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    cache.discard(old)


def render(current: dict[str, str], key: str) -> int:
    """Steps 2–4 of the module's docstring; 0 when the new report is in place."""
    staging = BUILD / f".report-partial-{os.getpid()}"
    cache.discard(staging)
    try:
        print(f"== the book: {len(CHAPTERS)} chapters, each its current notebook with the "
              f"outputs of its execution ({CACHE})", flush=True)
        link = write_source(staging / "source", current)
        site = staging / "report"
        sphinx(staging / "source", site)
        finish_site(staging / "source", site)
        ledgers = pages.read_ledgers(site / "ledger")
        counts = pages.counts_of([(n, r) for n, rows in ledgers for r in rows])
        for which, label in (("method", "report's method"), ("model", "model")):
            print(f"ledger, {label}: " + ", ".join(f"{n} {v}" for v, n in counts[which].items())
                  + f" ({sum(counts[which].values())} claims); {link.count} claim links")
        problems = check.check_site(site, [notebook.stem for notebook in CHAPTERS])
        if problems:
            print("make report: the pages do not read as a book:\n  " + "\n  ".join(problems),
                  file=sys.stderr)
            return 1
        changes = check.verdict_changes(check.ledger_verdicts(site / "ledger"))
        if changes:
            print("make report: a verdict moved from the reviewed tests/expected_verdicts.json. "
                  "If the change is meant, review it and record it there, with the reason in "
                  "the commit message; if not, it is a bug:\n  " + "\n  ".join(changes),
                  file=sys.stderr)
            return 1
        cache.seal(site, key)
        swap_in(site, REPORT)
    except (RuntimeError, OSError, ValueError) as error:
        print(f"make report: {error}", file=sys.stderr)
        return 1
    finally:
        cache.discard(staging)
    return 0


def discard_leftovers() -> None:
    """What an interrupted or killed build left half-made: with the lock held, nothing else
    is writing them."""
    for old in BUILD.glob(f".{REPORT.name}.old-*"):  # killed between the swap's renames
        if REPORT.exists():
            cache.discard(old)
        else:
            old.rename(REPORT)
    for leftover in [*CACHE.glob(".*.partial-*"), *BUILD.glob(".report-partial-*"),
                     *BUILD.glob(".pdf-partial-*")]:
        cache.discard(leftover)


def report() -> int:
    """``make report`` (the lock held): execute what changed, render, check, put in place."""
    discard_leftovers()
    environ = run_environment()
    os.environ.update({k: environ[k] for k in ("GLIDER_BATCH", course.ANSWERS_ENV)})
    current = keys(environ)
    failed = execute_stale(current)
    if failed:
        kept = "; the previous report is as it was" if REPORT.exists() else ""
        print(f"make report: {', '.join(failed)} failed, so no new report was made{kept}",
              file=sys.stderr)
        return 1
    key = book_key(current)
    why = cache.why_invalid(REPORT, key, "report")
    if why is None:
        print(f"make report: nothing changed since the last build; open {REPORT / 'index.html'}")
        return 0
    said = {"what it runs changed": "the chapters or the book changed",
            "nothing cached": "no report yet" if not REPORT.exists() else
            "the report has no manifest"}.get(why, why)
    print(f"== the book: rendering ({said})", flush=True)
    status = render(current, key)
    if status == 0:
        print(f"open {REPORT / 'index.html'}")
    elif REPORT.exists():
        print("make report: the previous report is as it was (it does not show this change)",
              file=sys.stderr)
    return status


def command_report(_words: list[str]) -> int:
    """``make report``."""
    try:
        with one_build_at_a_time(BUILD, "make report"):
            return report()
    except KeyboardInterrupt:
        print("\nmake report: interrupted; the previous report, if any, is as it was",
              file=sys.stderr)
        return 130

