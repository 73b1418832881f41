"""What ``make report`` keeps between builds, trusted by content, never by file times.

Each chapter's execution is an *entry* in ``<build>/cache/<chapter>/``: the executed notebook,
the files the run wrote (its ledger and figures), and ``manifest.json``, which records the
entry's *key* and the SHA-256 of every file in it. The key is the digest of everything that
decides the outputs (:func:`chapter_key`): the chapter's code cells and kernel, the helper,
the modules beside the chapters, the lock, the executor, and each environment variable that
changes an output. An entry is used only when its manifest reads, its key is the current
one and every file still has its recorded digest (:func:`valid`); anything else (no entry,
a truncated or hand-edited file, another key) executes the chapter again.

The book is put together from the current notebook — its markdown, its summary — and the
entry's code cells with their outputs (:func:`merge`): the notebook a fresh execution
would have given.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path

#: The cell metadata a stored or executed notebook keeps (run.normalize strips the rest):
#: tags, JupyterLab's collapsed state (of a cell, and of a heading's section: a "Looking
#: closer" opens folded), myst-nb's figure caption and name.
CELL_METADATA = ("tags", "jupyter", "jp-MarkdownHeadingCollapsed", "mystnb")
#: The notebook metadata a chapter's execution depends on (the summary is prose).
RUN_METADATA = ("kernelspec",)
#: Environment variables that change what a chapter prints: the project's own (all but
#: GLIDER_BUILD, which only says where files go) and those that move numpy's round-off.
OUTPUT_ENV_PREFIXES = ("GLIDER_", "NPY_", "OPENBLAS_", "MKL_", "OMP_", "PYTHONHASHSEED")
OUTPUT_ENV_IGNORED = ("GLIDER_BUILD",)
MANIFEST = "manifest.json"
#: The entry's executed notebook, beside the files the run wrote.
EXECUTED = "executed.ipynb"


def _kept(cell: dict) -> dict:
    return {k: v for k, v in cell.get("metadata", {}).items() if k in CELL_METADATA}


def _text(source: str | list[str]) -> str:
    return source if isinstance(source, str) else "".join(source)


def read(path: Path) -> dict:
    """A parsed ``.ipynb`` (or any JSON file)."""
    return json.loads(path.read_text(encoding="utf-8"))


def code_digest(notebook: dict) -> str:
    """SHA-256 of what executing ``notebook`` (a parsed ``.ipynb``) runs: each code cell's id,
    source and kept metadata (its tags: ``parameters`` among them), in order, and the
    kernel. Markdown and outputs do not enter it."""
    cells = [[cell.get("id"), _text(cell["source"]), _kept(cell)]
             for cell in notebook["cells"] if cell["cell_type"] == "code"]
    run = {key: notebook.get("metadata", {}).get(key) for key in RUN_METADATA}
    text = json.dumps([run, cells], sort_keys=True, ensure_ascii=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def output_environment(environ: dict[str, str] | None = None) -> dict[str, str]:
    """The variables of ``environ`` (default: this process's) that change an output."""
    environ = os.environ if environ is None else environ
    return {name: value for name, value in sorted(environ.items())
            if name.startswith(OUTPUT_ENV_PREFIXES) and name not in OUTPUT_ENV_IGNORED
            and value != ""}  # set to nothing is not set


def chapter_key(notebook: Path, inputs: list[Path], environ: dict[str, str],
                parameters: dict[str, object] | None = None) -> str:
    """The key of a chapter's execution: its code (:func:`code_digest`), the content of
    each of ``inputs`` (the helper, the modules, the lock, the executor), the variables of
    ``environ`` that change an output, and the papermill ``parameters``."""
    parts = {"code": code_digest(read(notebook)),
             "inputs": {path.name: file_digest(path) for path in sorted(inputs)},
             "environment": output_environment(environ),
             "parameters": parameters or {}}
    text = json.dumps(parts, sort_keys=True, ensure_ascii=False, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def manifest_of(folder: Path, key: str) -> dict:
    """The manifest of ``folder`` as it is now: ``key`` and each file's digest."""
    files = sorted(p for p in folder.rglob("*") if p.is_file() and p.name != MANIFEST)
    return {"key": key, "files": {p.relative_to(folder).as_posix(): file_digest(p)
                                  for p in files}}


def seal(folder: Path, key: str) -> None:
    """Record ``key`` and the digest of every file of ``folder`` in its manifest."""
    partial = folder / f"{MANIFEST}.partial"
    partial.write_text(json.dumps(manifest_of(folder, key), indent=1, sort_keys=True) + "\n",
                       encoding="utf-8")
    partial.replace(folder / MANIFEST)


def why_invalid(folder: Path, key: str, what: str = "cache entry") -> str | None:
    """Why the entry (or any sealed folder: ``what`` it is) ``folder`` cannot be used for
    ``key``, in words; None when it can: its manifest reads, holds ``key``, and lists
    exactly the files there are, each with its recorded digest."""
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        recorded, files = manifest["key"], dict(manifest["files"])
    except FileNotFoundError:
        return "nothing cached"
    except (OSError, ValueError, KeyError, TypeError):
        return f"its {what} could not be read"
    if recorded != key:
        return "what it runs changed"
    for name, digest in sorted(files.items()):
        path = folder / name
        try:
            if file_digest(path) != digest:
                return f"{name} in its {what} was changed"
        except OSError:
            return f"{name} in its {what} is missing"
    now = {p.relative_to(folder).as_posix() for p in folder.rglob("*")
           if p.is_file() and p.name != MANIFEST}
    extra = sorted(now - set(files))
    return f"its {what} holds {extra[0]}, which was not written with it" if extra else None


def discard(folder: Path) -> None:
    shutil.rmtree(folder, ignore_errors=True)


def merge(source: dict, executed: dict) -> dict:
    """The notebook a fresh execution of ``source`` would give, from ``executed``, an earlier
    execution of the same code: ``source``'s markdown and raw cells and its summary, with
    ``executed``'s code cells (outputs and all).

    Raises
    ------
    ValueError
        If the two do not run the same code (a stale cache: the build must not use it).
    """
    if code_digest(source) != code_digest(executed):
        raise ValueError("the cached execution does not run this notebook's code")
    code = iter(cell for cell in executed["cells"] if cell["cell_type"] == "code")
    cells = [next(code) if cell["cell_type"] == "code" else {**cell, "metadata": _kept(cell)}
             for cell in source["cells"]]
    metadata = {k: v for k, v in executed["metadata"].items() if k != "summary"}
    if "summary" in source.get("metadata", {}):
        metadata["summary"] = source["metadata"]["summary"]
    return {**executed, "metadata": metadata, "cells": cells}
