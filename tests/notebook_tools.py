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


WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
UUID = re.compile(r"(?<![0-9a-f])[0-9a-f]{32}(?![0-9a-f])")


def _rename_widget_ids(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Give widget models ids that depend on their content, not on chance.

    The kernel names each widget model with a random uuid4 and reports the
    models in no fixed order. Here the models are visited depth first from
    the views shown in cell outputs (in cell order), children in the order
    their parent names them, and numbered in that order; the saved state is
    written in the same order.
    """
    holder = nb.metadata.get("widgets", {}).get(WIDGET_STATE)
    if not holder:
        return nb
    state = holder["state"]
    order: list[str] = []

    def visit(model_id: str) -> None:
        if model_id in order or model_id not in state:
            return
        order.append(model_id)
        for child in UUID.findall(json.dumps(state[model_id]["state"])):
            visit(child)

    for cell in nb.cells:
        for output in cell.get("outputs", []):
            view = output.get("data", {}).get(WIDGET_VIEW)
            if view:
                visit(view["model_id"])
    # Models no output shows (rare): after the others, by content.
    rest = sorted(set(state) - set(order), key=lambda k: UUID.sub("", json.dumps(state[k], sort_keys=True)))
    for model_id in rest:
        visit(model_id)
    new_id = {old: f"{k + 1:032x}" for k, old in enumerate(order)}
    holder["state"] = {old: state[old] for old in order}
    text = UUID.sub(lambda m: new_id.get(m.group(0), m.group(0)), json.dumps(nb))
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
