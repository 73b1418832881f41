"""Notebook pipeline: the command line the Makefile calls (pytest does not collect this file).

Sub-commands::

    notebooks                execute every notebook and store it (make notebooks)
    nbval [--probe] NB ...   pytest --nbval over stored notebooks (--probe: the round-off probe)
    run                      one parameterised run into build/runs/ (NB and P from the environment)
    sweep                    the parameter sweeps into build/sweep/
    cache NB TARGET [WHY]    execute one chapter into make report's cache (the Makefile's rule)
    report                   the book from the cache: build/report/ and build/ledger.csv
    exercises                every notebook with its model answers and their usual slips

Each job lives in a module of its own: ``nbrun`` (executing), ``nbcheck`` (nbval, the probe,
the reviewed verdicts), ``book`` (the pages, the index, the page check) and ``exercises``
(the answered run).
"""

from __future__ import annotations

import sys
from pathlib import Path

# The chapters' own modules (reproduction, course) sit beside them in notebooks/.
sys.path.insert(1, str(Path(__file__).resolve().parent.parent / "notebooks"))

import book
import exercises
import nbcheck
import nbrun

COMMANDS = {"notebooks": nbrun.command_notebooks, "nbval": nbcheck.command_nbval,
            "run": nbrun.command_run, "sweep": nbrun.command_sweep, "cases": nbrun.command_cases,
            "cache": book.command_cache, "report": book.command_report, "pdf": book.command_pdf,
            "exercises": exercises.command_exercises}


def main(argv: list[str]) -> int:
    if argv and argv[0] in COMMANDS:
        try:
            return COMMANDS[argv[0]](argv[1:])
        except KeyboardInterrupt:  # Ctrl-C: one line, no traceback (make report says its own)
            print(f"\nmake {argv[0]}: interrupted", file=sys.stderr)
            return 130
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
