"""The glossary's terms and where each chapter first uses them (pytest does not collect this
file; tests/test_notebooks.py checks that every first use links the glossary).

A first use is the first match of a term's pattern in a chapter's markdown cells, in order,
outside headings, code, maths, HTML tags and links to anything but the glossary.
"""

from __future__ import annotations

import re

#: Where the glossary is, from another chapter and from 01 itself.
GLOSSARY_CHAPTER = "01_data"
GLOSSARY_LINK = f"{GLOSSARY_CHAPTER}.ipynb#Glossary"
GLOSSARY_HEADING = "## Glossary"

#: Each glossary entry and the words that use it (regular expressions, case-insensitive).
TERMS = {
    "angle of attack": r"angles? of attack",
    "best glide": r"best[ -]glide",
    "converged solution": r"\bconverged\b",
    "damping ratio": r"damping ratios?",
    "dense output": r"dense output",
    "drag polar": r"drag polars?",
    "eigenvalue": r"eigenvalues?",
    "equilibrium": r"\bequilibri(?:um|a)\b|steady glides?",
    "explicit (forward) Euler": r"\bEuler\b",
    "flight-path angle": r"flight-path angle",
    "global and local error": r"\b(?:global|local) errors?",
    "invariant curve": r"invariant curves?",
    "Jacobian": r"Jacobians?",
    "Lanchester's approximation": r"Lanchester",
    "lift-to-drag ratio, glide ratio": r"lift-to-drag|glide ratio|\bL/D\b",
    "lumped and dimensionless coefficients": r"\blumped\b",
    "minimum sink": r"minimum sink",
    "nullcline": r"nullclines?",
    "numerical damping": r"numerical damping",
    "observed order": r"observed orders?",
    "Oswald factor": r"Oswald(?: factor)?",
    "phase plane": r"phase[ -]plane",
    "phugoid": r"phugoids?",
    "RK4": r"\bRK4\b|Runge[–-]Kutta",
    "sink rate": r"sink rates?",
    "speed polar": r"speed polars?",
    "stability region": r"stability (?:region|limit)s?",
    "stable spiral": r"stable spirals?",
    "stall": r"\bstall(?:s|ed|ing)?\b",
    "trim": r"\btrim(?:s|med)?\b",
    "vertical exaggeration": r"(?:vertical )?exaggerat(?:ion|ed|es)",
}

_FENCE = re.compile(r"^```.*?^```", re.MULTILINE | re.DOTALL)
_HEADING = re.compile(r"^#.*$", re.MULTILINE)
_INLINE = re.compile(r"`[^`\n]*`|\$\$.*?\$\$|\$[^$\n]*\$|<[^>\n]*>", re.DOTALL)
_LINK = re.compile(r"\[([^\]\n]*)\]\(([^)\s]*)\)")


def _regions(text: str, link: str) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """The spans of ``text`` a first use cannot be in, and the texts of its glossary links."""
    blocked, linked = [], []
    for pattern in (_FENCE, _HEADING, _INLINE):
        blocked += [m.span() for m in pattern.finditer(text)]
    for m in _LINK.finditer(text):
        if m.group(2) == link:
            linked.append(m.span(1))
            blocked.append((m.end(1), m.end()))  # "](...)": the target itself
        else:
            blocked.append(m.span())
    return blocked, linked


def _within(span: tuple[int, int], regions: list[tuple[int, int]]) -> bool:
    return any(start <= span[0] and span[1] <= end for start, end in regions)


def _touches(span: tuple[int, int], regions: list[tuple[int, int]]) -> bool:
    return any(span[0] < end and start < span[1] for start, end in regions)


def first_uses(sources: list[str], link: str = GLOSSARY_LINK) -> dict[str, tuple[int, int, int,
                                                                                  bool]]:
    """For each term used in ``sources`` (markdown, in order): (source index, start, end,
    whether that first use is a link to the glossary)."""
    found = {}
    regions = [_regions(text, link) for text in sources]
    for term, pattern in TERMS.items():
        for index, text in enumerate(sources):
            blocked, linked = regions[index]
            for m in re.finditer(pattern, text, re.IGNORECASE):
                if _within(m.span(), linked):
                    found[term] = (index, *m.span(), True)
                    break
                if not _touches(m.span(), blocked + linked):
                    found[term] = (index, *m.span(), False)
                    break
            if term in found:
                break
    return found


def chapter_sources(nb: object, chapter: str) -> tuple[list[int], list[str], str]:
    """The cells of a chapter whose first uses count (markdown, not the glossary itself nor the
    cells shown only in JupyterLab), their sources, and how they link the glossary."""
    indices = [i for i, cell in enumerate(nb.cells) if cell.cell_type == "markdown"
               and GLOSSARY_HEADING not in cell.source
               and "code-only" not in cell.metadata.get("tags", [])]
    link = "#Glossary" if chapter == GLOSSARY_CHAPTER else GLOSSARY_LINK
    return indices, [nb.cells[i].source for i in indices], link
