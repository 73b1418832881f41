"""Maintenance of the stored notebooks (run by the Makefile, not collected by pytest).

``python tests/notebook_tools.py normalize NB.ipynb ...`` removes what papermill
and nbclient record about one particular run (timestamps, durations) and renames
the random ids of widget models in order of appearance, so that re-executing an
unchanged notebook leaves ``git diff`` empty. Outputs themselves are kept.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import nbformat

VOLATILE_CELL_KEYS = ("papermill", "execution", "ExecuteTime")


def normalize(path: Path) -> None:
    """Strip run-specific metadata from one notebook, in place.

    Parameters
    ----------
    path : pathlib.Path
        The notebook file.
    """
    nb = nbformat.read(path, as_version=4)
    nb.metadata.pop("papermill", None)
    for cell in nb.cells:
        for key in VOLATILE_CELL_KEYS:
            cell.metadata.pop(key, None)
    nb = _rename_widget_ids(nb)
    nbformat.write(nb, path)


def _rename_widget_ids(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Replace the random uuid4 hex ids of widget models by sequential ones."""
    text = json.dumps(nb, sort_keys=False)
    ids: dict[str, str] = {}

    def stable(match: re.Match[str]) -> str:
        return ids.setdefault(match.group(0), f"{len(ids) + 1:032x}")

    text = re.sub(r"(?<![0-9a-f])[0-9a-f]{32}(?![0-9a-f])", stable, text)
    return nbformat.from_dict(json.loads(text))


def main(argv: list[str]) -> int:
    if len(argv) < 2 or argv[0] != "normalize":
        print(__doc__, file=sys.stderr)
        return 2
    for name in argv[1:]:
        normalize(Path(name))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
