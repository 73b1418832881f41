"""Chapter 4's stored reproduction table: where each finding sorts, and what its cause says."""

import re
from pathlib import Path

import nbformat
from book import pages

import reproduction as rp

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "04_validation.ipynb"
#: A cause that changes an input of the flight: another start, another run, a parameter.
CHANGES_AN_INPUT = re.compile(r"\b(start|run|parameter)\b(?! at V_eq)|copied", re.IGNORECASE)
#: A cause that is the model's: its nonlinearity, its mathematics, or the method's artefact.
NAMES_THE_MODEL = re.compile(r"\bthe model'?s?\b|nonlinear|an artefact of", re.IGNORECASE)


def stored_rows():
    """The rows of 04's stored reproduction table (as displayed), each with the cause the
    book sorts by."""
    rows = [row for cell in nbformat.read(NOTEBOOK, as_version=4).cells
            for output in cell.get("outputs", [])
            for row in output.get("data", {}).get(rp.LEDGER_MIME, [])]
    assert rows, "04_validation stores no reproduction table (make notebooks NB=04_validation)"
    return [{**row, "cause": row["cause and note"].split("; open:")[0]} for row in rows]


def differs(row):
    return any(row[v].startswith("differs") for v in ("method_verdict", "model_verdict"))


def test_a_cause_that_changes_an_input_is_a_slip():
    """A printed value explained by another start or run (a copied result) is the report's
    slip, never 'the report differs from the model'."""
    rows = stored_rows()
    misplaced = [row["id"] for row in rows if differs(row) and row["kind"] != "slip"
                 and CHANGES_AN_INPUT.search(row["cause"].split("the report's procedure:")[-1]
                                             .split(";", 1)[-1])]
    assert not misplaced, f"rows explained by a changed input but not slips: {misplaced}"
    assert {row["id"]: row["kind"] for row in rows if row["id"] in ("F42", "F43")} == {
        "F42": "slip", "F43": "slip"}
    assert all(pages.finding(row) == "The report's own slips" for row in rows
               if row["id"] in ("F42", "F43"))


def test_differs_from_the_model_names_the_model():
    """Every row the book sorts under 'the report differs from the model' gives a cause that
    is the model's, not a changed input."""
    rows = [row for row in stored_rows() if not row["kind"]
            and pages.finding(row) == "The report differs from the model, and why"]
    assert rows, "no row sorts under 'the report differs from the model'"
    for row in rows:
        cause = row["cause"].split(";", 1)[-1]  # after the report's procedure
        assert NAMES_THE_MODEL.search(cause), f"{row['id']}: its cause does not name the model"
        assert not CHANGES_AN_INPUT.search(cause), f"{row['id']}: its cause changes an input"


def test_a_row_with_a_kind_sorts_into_its_section():
    misplaced = [row["id"] for row in stored_rows() if row["kind"] and differs(row)
                 and pages.finding(row) != pages.KIND_SECTIONS[row["kind"]]]
    assert not misplaced
