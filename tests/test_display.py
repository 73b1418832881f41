"""How a chapter shows a table (rp.Table) and a numbered equation (rp.Equation)."""

import os

import mistune
import pytest
import sympy as sp
from bs4 import BeautifulSoup

import reproduction as rp

HEADERS = [" case", "C_D    C_L  ", "V_eq (m/s)"]
ROWS = [("  1  ", "0.155 5.746", "    25.799"), ("  2  ", "0.04  1.48 ", "    50.834")]


def rendered(table):
    """The markdown form as HTML (mistune, with GitHub's tables), parsed."""
    html = mistune.create_markdown(plugins=["table"])(table._repr_markdown_())
    return BeautifulSoup(html, features="html.parser")


def test_the_plain_text_is_the_lines_the_cell_printed():
    table = rp.Table(HEADERS, ROWS, title="1/2 rho S = 6.125 kg/m", notes=["case 3: far off"])
    assert repr(table) == ("1/2 rho S = 6.125 kg/m\n"
                           " case | C_D    C_L   | V_eq (m/s)\n"
                           "  1   | 0.155 5.746 |     25.799\n"
                           "  2   | 0.04  1.48  |     50.834\n"
                           "case 3: far off")


def test_the_plain_text_can_leave_the_header_out():
    table = rp.Table(["quantity", "Euler"], [("    V: report 50.83", "Euler 50.8343")],
                     plain_header=False)
    assert repr(table) == "    V: report 50.83 | Euler 50.8343"
    assert "| quantity | Euler |" in table._repr_markdown_()


def test_the_markdown_is_a_table_of_the_stripped_cells_numbers_right_aligned():
    table = rp.Table(HEADERS, ROWS, title="the four cases", notes=["case 3: far off"])
    assert table._repr_markdown_() == ("the four cases\n"
                                       "\n"
                                       "| case | C\\_D    C\\_L | V\\_eq (m/s) |\n"
                                       "|---:|---|---:|\n"
                                       "| 1 | 0.155 5.746 | 25.799 |\n"
                                       "| 2 | 0.04  1.48 | 50.834 |\n"
                                       "\n"
                                       "case 3: far off")
    page = rendered(table)
    assert [th.get_text() for th in page.find_all("th")] == ["case", "C_D    C_L", "V_eq (m/s)"]
    assert [[td.get_text() for td in tr.find_all("td")] for tr in page.find_all("tr")[1:]] == [
        ["1", "0.155 5.746", "25.799"], ["2", "0.04  1.48", "50.834"]]
    assert [p.get_text() for p in page.find_all("p")] == ["the four cases", "case 3: far off"]


def test_a_bar_in_a_value_is_escaped_and_stays_in_its_cell():
    table = rp.Table(["dt (s)", "Euler: ln|R|/dt (1/s)"], [("1/2", "+0.01074 |R| > 1")],
                     notes=["limit: -2 Re(lambda) / |lambda|^2"])
    markdown = table._repr_markdown_()
    assert "| dt (s) | Euler: ln\\|R\\|/dt (1/s) |" in markdown
    assert "| 1/2 | +0.01074 \\|R\\| \\> 1 |" in markdown
    page = rendered(table)
    assert [th.get_text() for th in page.find_all("th")] == ["dt (s)", "Euler: ln|R|/dt (1/s)"]
    assert [td.get_text() for td in page.find_all("td")] == ["1/2", "+0.01074 |R| > 1"]
    assert page.find("p").get_text() == "limit: -2 Re(lambda) / |lambda|^2"


@pytest.mark.parametrize("text", [
    "C_D*2 and *emphasis*", "`code` and $x$", "[a link](x.html) <b>bold</b>", "a ~strike~ \\ back",
])
def test_markup_in_a_value_or_a_note_reads_as_itself(text):
    page = rendered(rp.Table(["value"], [(text,)], notes=[text]))
    assert page.find("td").get_text() == text
    assert page.find("p").get_text() == text
    assert page.find(["em", "strong", "code", "a", "b", "del"]) is None


@pytest.mark.parametrize("note", ["# 1 heading", "- a list", "+ a list", "> a quote",
                                  "1. a numbered list", "2) another", "=== a rule"])
def test_a_note_never_begins_a_block(note):
    page = rendered(rp.Table(["value"], [("1",)], notes=[note]))
    assert [p.get_text() for p in page.find_all("p")] == [note]


@pytest.mark.parametrize(("call", "name"), [
    (lambda: rp.Table([], []), "headers"),
    (lambda: rp.Table("case", []), "headers"),
    (lambda: rp.Table(["a", 1], []), "headers"),
    (lambda: rp.Table(["a", "b"], [("1", "2"), ("3",)]), r"rows\[1\]"),
    (lambda: rp.Table(["a"], [("1\n2",)]), r"rows\[0\]"),
    (lambda: rp.Table(["a"], [(1.5,)]), r"rows\[0\]"),
    (lambda: rp.Table(["a"], "1"), "rows"),
    (lambda: rp.Table(["a"], [], title=None), "title"),
    (lambda: rp.Table(["a"], [], notes="a note"), "notes"),
    (lambda: rp.Table(["a"], [], notes=[3]), "notes"),
    (lambda: rp.Table(["a"], [], plain_header=1), "plain_header"),
])
def test_a_table_refuses_what_it_cannot_show(call, name):
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        call()


def test_an_equation_is_labelled_display_maths_beside_sympys_own_forms():
    x = sp.Symbol("x")
    equation = sp.Eq(x**2, 2)
    shown = rp.Equation(equation, "eq-2-1")
    assert shown._repr_markdown_() == "$$\nx^{2} = 2\n$$ (eq-2-1)"
    assert shown._repr_latex_() == equation._repr_latex_() == "$\\displaystyle x^{2} = 2$"
    assert repr(shown) == sp.pretty(equation)

    class Printer:  # IPython's pretty printer, which the notebook's sympy printing extends
        def pretty(self, value):
            self.shown = value

    printer = Printer()
    shown._repr_pretty_(printer, False)
    assert printer.shown is equation


@pytest.mark.parametrize(("equation", "label", "name"), [
    ("x = 2", "eq-2-1", "equation"),
    (sp.Symbol("x") ** 2, "eq-2-1", "equation"),
    (sp.Eq(sp.Symbol("x"), 2), "Eq 2.1", "label"),
    (sp.Eq(sp.Symbol("x"), 2), "", "label"),
    (sp.Eq(sp.Symbol("x"), 2), 21, "label"),
])
def test_an_equation_refuses_what_it_cannot_number(equation, label, name):
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        rp.Equation(equation, label)


SHOWN_FIGURE_SCRIPT = """
import base64
from IPython.core.interactiveshell import InteractiveShell
shell = InteractiveShell.instance()
import matplotlib
matplotlib.use("module://matplotlib_inline.backend_inline")  # what %matplotlib inline selects
import matplotlib.pyplot as plt
import reproduction as rp
rp.use_style()
fig, ax = plt.subplots()
ax.plot([0, 1], [1, 0])
ax.set(xlabel="t (s)", ylabel="V (m/s)")
rp.save_figure(fig, "shown")
path = rp.BUILD / "figures" / "shown.png"
print("before showing", path.exists())
data, metadata = shell.display_formatter.format(fig)
print("after showing", path.read_bytes() == base64.b64decode(data["image/png"]))
print("text", data["text/plain"])
"""


def test_a_named_figure_is_written_once_shown_as_the_png_the_notebook_shows(tmp_path):
    """In a kernel styled by use_style, save_figure's file is the shown PNG (one drawing)."""
    import subprocess
    import sys
    from pathlib import Path

    notebooks = Path(rp.__file__).parent
    result = subprocess.run([sys.executable, "-c", SHOWN_FIGURE_SCRIPT], cwd=notebooks,
                            env={**os.environ, rp.BUILD_ENV: str(tmp_path)}, text=True,
                            capture_output=True, check=True)
    assert result.stdout.splitlines() == ["before showing False", "after showing True",
                                          "text V (m/s) against t (s)"]


def test_a_named_figure_outside_a_kernel_is_written_at_once(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    monkeypatch.setattr(rp, "BUILD", tmp_path)
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    rp.save_figure(fig, "at_once")
    plt.close(fig)
    assert (tmp_path / "figures" / "at_once.png").read_bytes().startswith(b"\x89PNG")
