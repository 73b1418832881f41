"""The reproduction ledger: verdicts computed from the values, rows saved as computed."""

import json

import pytest

import glider_helpers as gh


def added(*arguments, ledger=None, **keywords):
    """The row that Ledger.add computes."""
    ledger = gh.Ledger("t") if ledger is None else ledger
    ledger.add(*arguments, **keywords)
    return ledger.rows[-1]


@pytest.mark.parametrize(
    ("printed", "tolerance"),
    [("50.83", 0.005), ("-0.02702", 5e-6), ("30000", 0.5), ("1.5e3", 50.0), ("23.3", 0.05)],
)
def test_tolerance_is_half_the_last_printed_digit(printed, tolerance):
    assert added("a", "1", "c", "u", printed, 0.0).tolerance == pytest.approx(tolerance)


@pytest.mark.parametrize(
    ("ours", "verdict"),
    [(50.834, "reproduced"), (50.8349, "reproduced"), (50.8351, "differs"), (50.82, "differs")],
)
def test_value_verdicts(ours, verdict):
    assert added("V", "4.1", "V_eq", "m/s", "50.83", ours).verdict == verdict


def test_difference_is_ours_minus_report():
    row = added("x", "4.4", "x", "m", "100446.31", 100611.65)
    assert row.verdict == "differs"
    assert row.difference == pytest.approx(165.34)


def test_bound_claims():
    ledger = gh.Ledger("t")
    assert added("a", "3.3", "within", "m/s", "0.1", 0.05, bound=True, ledger=ledger).verdict == "reproduced"
    assert added("b", "3.3", "within", "m/s", "0.1", 1.14, bound=True, ledger=ledger).verdict == "differs"


def test_inconsistent_and_not_applicable():
    ledger = gh.Ledger("t")
    assert added("a", "4.7", "starts", "-", "1", 3, consistent=False, ledger=ledger).verdict == \
        "report inconsistent"
    assert added("b", "4.4", "x", "m", None, 1.0, ledger=ledger).verdict == "n/a"
    assert ledger.counts() == {"reproduced": 0, "differs": 0, "report inconsistent": 1, "n/a": 1}


def test_reference_deviation_goes_into_the_note():
    row = added("V", "4.1", "V", "m/s", "50.83", 50.834, 50.9, note="n")
    assert row.note.startswith("n; converged - report = +0.07 m/s (outside")


def test_adding_an_id_again_replaces_the_row():
    ledger = gh.Ledger("t")
    ledger.add("a", "1", "c", "u", "1.0", 1.0)
    ledger.add("a", "1", "c", "u", "1.0", 2.0)
    assert len(ledger.rows) == 1
    assert ledger.rows[0].reproduced == 2.0


def test_save_writes_the_rows_with_the_documented_keys(tmp_path, monkeypatch):
    monkeypatch.setattr(gh, "BUILD", tmp_path)
    ledger = gh.Ledger("99_test")
    ledger.add("a", "1", "claim", "m", "2.50", 2.5, 2.49, note="x")
    rows = json.loads(ledger.save().read_text(encoding="utf-8"))
    assert rows[0]["verdict"] == "reproduced"
    assert {"id", "section", "claim", "unit", "report", "reproduced", "reference", "verdict",
            "note"} <= set(rows[0])


def test_text_and_markdown_show_every_row():
    ledger = gh.Ledger("t")
    ledger.add("a", "1", "first", "m", "1.0", 1.0)
    ledger.add("b", "2", "second | piped", "m", "1.0", 3.0)
    text, markdown = repr(ledger), ledger._repr_markdown_()
    assert "2 claims (1 reproduced, 1 differs)" in text
    assert "differs (+2 m)" in text
    assert markdown.count("\n") == 3
    assert "second \\| piped" in markdown
    assert "**differs (+2 m)**" in markdown


def test_printed_values_apply_only_to_the_report_parameters():
    report = dict(m=390.0, CD=0.04)
    same = gh.Ledger("t", dict(m=390.0, CD=0.04), report)
    other = gh.Ledger("t", dict(m=390.0, CD=0.05), report)
    assert added("a", "1", "c", "m", "1.0", 1.0, ledger=same).verdict == "reproduced"
    assert added("a", "1", "c", "m", "1.0", 1.0, ledger=other).verdict == "n/a"
    assert added("b", "1", "c", "m", "1.0", 1.0, ledger=other, applies=True).verdict == \
        "reproduced"
