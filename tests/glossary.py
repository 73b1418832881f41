"""The glossary's terms and where each chapter first uses them (pytest does not collect this
file; tests/test_notebooks.py checks that every first use links the glossary).

A first use is the first match of a term's pattern in a chapter's markdown cells, in order,
outside headings, code, maths, HTML tags and links to anything but the glossary.
"""

from __future__ import annotations

import re

#: Where the glossary is: its chapter and heading. Each entry starts with an anchor of its own
#: (:func:`anchor`), and a chapter links a term to its entry's anchor (:func:`term_links`).
GLOSSARY_CHAPTER = "01_data"
GLOSSARY_HEADING = "## Glossary"
#: An entry: "- <a id="glossary-..."></a>**Name** — definition".
ENTRY = re.compile(r'^- (?:<a id="([\w-]+)"></a>)?\*\*([^*]+)\*\* — ', re.MULTILINE)


def anchor(name: str) -> str:
    """The anchor of the glossary entry called ``name``: ``glossary-`` and the words before its
    first comma, lower case, ASCII letters and digits joined by '-'."""
    words = re.findall(r"[a-z0-9]+", name.split(",")[0].lower())
    return "glossary-" + "-".join(words)


def entry_of(term: str, names: list[str]) -> str:
    """The entry (of ``names``) that defines ``term``: the first whose name holds the term's
    words before its first comma."""
    key = term.lower().split(",")[0]
    return next(name for name in names if key in name.lower())


def term_links(glossary: str, chapter: str) -> dict[str, str]:
    """Where ``chapter`` links each term of :data:`TERMS`: its entry's anchor in the glossary
    text ``glossary``, from 01 itself or from another chapter."""
    names = [name for _, name in ENTRY.findall(glossary)]
    base = "" if chapter == GLOSSARY_CHAPTER else f"{GLOSSARY_CHAPTER}.ipynb"
    return {term: f"{base}#{anchor(entry_of(term, names))}" for term in TERMS}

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


def _regions(text: str, targets: set[str]) -> tuple[list[tuple[int, int]],
                                                  list[tuple[tuple[int, int], str]]]:
    """The spans of ``text`` a first use cannot be in, and the texts of its links to the
    glossary (``targets``) with where each points."""
    blocked, linked = [], []
    for pattern in (_FENCE, _HEADING, _INLINE):
        blocked += [m.span() for m in pattern.finditer(text)]
    for m in _LINK.finditer(text):
        if m.group(2) in targets:
            linked.append((m.span(1), m.group(2)))
            blocked.append((m.end(1), m.end()))  # "](...)": the target itself
        else:
            blocked.append(m.span())
    return blocked, linked


def _within(span: tuple[int, int], regions: list[tuple[int, int]]) -> bool:
    return any(start <= span[0] and span[1] <= end for start, end in regions)


def _touches(span: tuple[int, int], regions: list[tuple[int, int]]) -> bool:
    return any(span[0] < end and start < span[1] for start, end in regions)


def first_uses(sources: list[str], links: dict[str, str]) -> dict[str, tuple[int, int, int,
                                                                             bool]]:
    """For each term used in ``sources`` (markdown, in order): (source index, start, end,
    whether that first use is a link to the term's own entry, ``links[term]``)."""
    found = {}
    regions = [_regions(text, set(links.values())) for text in sources]
    for term, pattern in TERMS.items():
        for index, text in enumerate(sources):
            blocked, linked = regions[index]
            spans = [span for span, _ in linked]
            for m in re.finditer(pattern, text, re.IGNORECASE):
                if _within(m.span(), spans):
                    found[term] = (index, *m.span(), any(
                        _within(m.span(), [span]) and target == links[term]
                        for span, target in linked))
                    break
                if not _touches(m.span(), blocked + spans):
                    found[term] = (index, *m.span(), False)
                    break
            if term in found:
                break
    return found


def chapter_sources(nb: object, chapter: str, glossary: str) -> tuple[list[int], list[str],
                                                                    dict[str, str]]:
    """The cells of a chapter whose first uses count (markdown, not the glossary itself nor the
    cells shown only in JupyterLab), their sources, and where they link each term (the
    glossary text ``glossary`` gives the anchors)."""
    indices = [i for i, cell in enumerate(nb.cells) if cell.cell_type == "markdown"
               and GLOSSARY_HEADING not in cell.source
               and "code-only" not in cell.metadata.get("tags", [])]
    return indices, [nb.cells[i].source for i in indices], term_links(glossary, chapter)
