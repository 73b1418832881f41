"""Sphinx configuration of the book (``make report`` renders the executed chapters with it).

The chapters are rendered as they were executed (myst-nb, ``nb_execution_mode = "off"``):
the engine never runs a notebook. Everything a page loads is beside it (MathJax from the
pinned jupyter-server-mathjax package, the theme's assets), so the book reads offline from
``file://``. The report's figure and equation numbers are kept: a figure named
``fig-3-3`` is Figure 3.3, ``fig-3-a`` Figure 3.A (ours, not in the report), ``fig-3-1b``
Figure 3.1b, ``fig-e-1`` Figure E.1 (an appendix's), an equation labelled ``eq-2-1`` is (2.1).
"""

from __future__ import annotations

import re
from pathlib import Path

import jupyter_server_mathjax
from docutils import nodes

project = "The glider-trajectory report, executable"
author = "the glider-report project"
copyright = "2026, the glider-report project"
language = "en"

extensions = ["myst_nb", "sphinx_togglebutton", "sphinxcontrib.bibtex"]
exclude_patterns = ["_build", "**.ipynb_checkpoints"]

# The notebooks were executed by make report (papermill); the engine only renders them.
nb_execution_mode = "off"
nb_render_markdown_format = "myst"
# A model answer's code is shown collapsed; everything else is in the stored outputs.
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist", "html_image",
                          "attrs_inline"]
myst_heading_anchors = 3
myst_dmath_double_inline = True

numfig = True
math_numfig = True
numfig_format = {"figure": "Figure %s", "table": "Table %s", "code-block": "Listing %s"}

#: One bibliography beside the chapters.
bibtex_bibfiles = [str(Path(__file__).resolve().parent.parent / "references.bib")]
bibtex_default_style = "plain"
bibtex_reference_style = "author_year"

# A broken reference fails the build (make report runs sphinx-build -W -n).
nitpicky = True

html_theme = "sphinx_book_theme"
html_title = project
html_static_path = ["_static"]
html_css_files = ["book.css"]
html_extra_path = []
# Each page's download button offers its source; make report puts the executed notebook
# there for a chapter.
html_copy_source = True
html_sourcelink_suffix = ""
html_show_sourcelink = False
html_last_updated_fmt = None
html_theme_options = {
    "use_download_button": True,
    "use_fullscreen_button": False,
    "use_repository_button": False,
    "show_toc_level": 2,
    "navigation_with_keys": False,
}
# MathJax 2.7 beside the pages (copied by the build into _static/, where Sphinx points a
# relative mathjax_path), never a CDN.
mathjax_path = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
mathjax2_config = {
    # myst-nb marks each notebook's cells tex2jax_ignore and Sphinx's maths "math": MathJax 2
    # typesets the maths and what the outputs print as TeX, nothing else.
    "tex2jax": {"ignoreClass": "tex2jax_ignore|mathjax_ignore|document",
                "processClass": "tex2jax_process|mathjax_process|math|output_area"},
    # STIX-Web is the only web font the pinned MathJax carries.
    "HTML-CSS": {"availableFonts": [], "preferredFont": None, "webFont": "STIX-Web",
                 "imageFont": None, "linebreaks": {"automatic": True}},
    "messageStyle": "none",
}
MATHJAX_FOLDER = Path(jupyter_server_mathjax.__file__).parent / "static"

#: A figure's or an equation's name that carries the report's number: a chapter (or an
#: appendix's letter), then the number within it (ours are letters).
REPORT_NUMBER = re.compile(r"(?:fig|equation-eq)-(\d+|[a-z])-([0-9a-z]+)")


def _part(text: str) -> int | str:
    """One part of a number as it is printed: 3, "A" (a letter alone), "1b" (kept as it is)."""
    return int(text) if text.isdigit() else text.upper() if text.isalpha() else text


def keep_report_numbers(_app: object, env: object) -> list[str]:
    """Number each figure and equation as the report does (from its name), after Sphinx
    numbered them in order."""
    for numbers in env.toc_fignumbers.values():
        for figtype in ("figure", "displaymath"):
            for node_id in numbers.get(figtype, {}):
                match = REPORT_NUMBER.fullmatch(node_id)
                if match:
                    numbers[figtype][node_id] = (_part(match[1]), _part(match[2]))
    return []


#: How a section of the forensic work begins: the book shows it collapsed under its heading.
LOOKING_CLOSER = "Looking closer"
togglebutton_hint = "Show"
togglebutton_hint_hide = "Hide"


def collapse_looking_closer(_app: object, doctree: nodes.document) -> None:
    """Fold each "Looking closer: ..." section under its heading (sphinx-togglebutton's
    ``toggle`` class, opened for print by make pdf); the heading stays in the contents."""
    for section in list(doctree.findall(nodes.section)):
        title = section.next_node(nodes.title)
        if title is None or not title.astext().startswith(LOOKING_CLOSER):
            continue
        body = [child for child in section.children if child is not title
                and not isinstance(child, nodes.target)]
        folded = nodes.container(classes=["toggle", "looking-closer"])
        for child in body:
            section.remove(child)
            folded += child
        section += folded


def setup(app: object) -> dict[str, bool]:
    app.connect("env-get-updated", keep_report_numbers, priority=900)
    app.connect("doctree-read", collapse_looking_closer)
    return {"parallel_read_safe": True}
