"""The book's command line, which the Makefile runs as ``python -m book COMMAND``.

Commands::

    report                   execute what changed, then render build/report/ (make report)
    pdf                      the report printed to build/report/glider-report.pdf (make pdf)
    notebooks                execute every notebook and store it (make notebooks)
    run                      one parameterised run into build/runs/ (NB and P from the environment)
    sweep                    the parameter sweeps into build/sweep/
    cases                    every chapter at every case of Table 4.1 into build/cases/
    ends                     every chapter at both ends of its story's ranges into build/ends/
    lab-copies               a student's own copies of the chapters, where missing (make lab)
    lab-update               newer chapters into those copies, the answers kept (make lab-update)
"""

from __future__ import annotations

import sys

from book import build, lab, pdf, run

COMMANDS = {"report": build.command_report, "pdf": pdf.command_pdf,
            "notebooks": run.command_notebooks, "run": run.command_run,
            "sweep": run.command_sweep, "cases": run.command_cases, "ends": run.command_ends,
            "lab-copies": lab.command_lab_copies, "lab-update": lab.command_lab_update}


#: The commands that write what make report reads: one at a time (build.one_build_at_a_time).
LOCKED = {"notebooks"}


def main(argv: list[str]) -> int:
    if argv and argv[0] in COMMANDS:
        try:
            if argv[0] in LOCKED:
                with build.one_build_at_a_time(build.BUILD, f"make {argv[0]}"):
                    return COMMANDS[argv[0]](argv[1:])
            return COMMANDS[argv[0]](argv[1:])
        except KeyboardInterrupt:  # Ctrl-C: one line, no traceback
            print(f"\nmake {argv[0]}: interrupted", file=sys.stderr)
            return 130
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
