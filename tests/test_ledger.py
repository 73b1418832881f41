"""The reproduction ledger: one precision rule, two verdicts per claim, causes checked."""

import dataclasses
import json
import re
from pathlib import Path

import nbformat
import pytest

import glider_helpers as gh
import reproduction as rp

ROOT = Path(__file__).resolve().parent.parent


def added(*arguments, ledger=None, **keywords):
    """The row that Ledger.add computes."""
    ledger = rp.Ledger("t", method="Euler") if ledger is None else ledger
    ledger.add(*arguments, **keywords)
    return ledger.rows[-1]


@pytest.mark.parametrize(
    ("printed", "low", "high"),
    [("50.83", 50.825, 50.835), ("-0.02702", -0.027025, -0.027015), ("30000", 29999.5, 30000.5),
     ("1.5e3", 1450.0, 1550.0), ("about 23.3", 23.25, 23.35), ("about 900", 850.0, 950.0),
     ("about 30000", 25000.0, 35000.0), ("about 8", 7.5, 8.5), ("36–38.5", 36.0, 38.5),
     # MathCAD's 20 digits: compared to the 15th significant one, all a double holds.
     ("0.53752823314043435729", 0.53752823314043385729, 0.53752823314043485729)],
)
def test_the_precision_rule(printed, low, high):
    limits = rp.agreement(printed)
    assert limits.low == pytest.approx(low, rel=1e-8)
    assert limits.high == pytest.approx(high, rel=1e-8)


def test_a_bound_has_no_lower_end():
    limits = rp.agreement("<= 0.1")
    assert limits.low == -float("inf") and limits.high == 0.1


@pytest.mark.parametrize(
    ("ours", "verdict"),
    [(50.834, "reproduced"), (50.835, "reproduced"), (50.8351, "differs — unexplained"),
     (50.82, "differs — unexplained")],
)
def test_method_verdicts(ours, verdict):
    assert added("V", "4.1", "V_eq", "m/s", "50.83", ours).method_verdict == verdict


def test_both_verdicts_and_the_euler_artefact():
    row = added("P1V", "4.5", "peak", "m/s", "82.9064880", 82.90648801, 82.7511)
    assert (row.method_verdict, row.model_verdict) == ("reproduced", "differs — explained")
    assert row.cause.startswith("the printed digits are those of Euler")
    assert row.verdict_text("model") == "differs — explained (-0.155 m/s)"


def test_an_explanation_counts_only_when_it_reproduces_the_printed_value():
    right = added("x", "4.4", "x", "m", "100446.31", 100611.65, 100680.39,
                  explained=(100446.308, "another start"))
    wrong = added("x", "4.4", "x", "m", "100446.31", 100611.65, 100680.39,
                  explained=(100450.0, "another start"), ruled_out="the step")
    assert (right.method_verdict, right.model_verdict) == ("differs — explained",) * 2
    assert "another start: gives 100446.31 m" in right.cause
    assert (wrong.method_verdict, wrong.model_verdict) == ("differs — unexplained",) * 2
    assert "tried another start (100450.00 m)" in wrong.cause
    assert "ruled out: the step" in wrong.cause


def test_bounds_and_claims_about_the_method():
    within = added("a", "3.3", "within", "m/s", "<= 0.1", 0.05, about_method=True)
    beyond = added("b", "3.3", "within", "m/s", "<= 0.1", 1.14, about_method=True)
    assert (within.method_verdict, within.model_verdict) == ("reproduced", "n/a")
    assert beyond.method_verdict == "differs — unexplained"
    assert beyond.verdict_text("method") == "differs — unexplained (+1.04 m/s)"


def test_inconsistent_and_not_applicable():
    ledger = rp.Ledger("t")
    row = added("a", "4.7", "starts", "-", "1", 3, inconsistent="Table vs code", ledger=ledger)
    assert (row.method_verdict, row.model_verdict) == ("report inconsistent",) * 2
    assert row.cause == "Table vs code"
    assert added("b", "4.4", "x", "m", None, 1.0, ledger=ledger).method_verdict == "n/a"
    counts = ledger.counts()
    assert counts["method"]["report inconsistent"] == 1 and counts["method"]["n/a"] == 1


def test_adding_an_id_again_replaces_the_row():
    ledger = rp.Ledger("t")
    ledger.add("a", "1", "c", "u", "1.0", 1.0)
    ledger.add("a", "1", "c", "u", "1.0", 2.0)
    assert len(ledger.rows) == 1
    assert ledger.rows[0].method == 2.0


def test_save_writes_the_rows_with_the_documented_keys(tmp_path, monkeypatch):
    monkeypatch.setattr(rp, "BUILD", tmp_path)
    ledger = rp.Ledger("99_test")
    ledger.add("a", "1", "claim", "m", "2.50", 2.5, 2.49, note="x")
    rows = json.loads(ledger.save().read_text(encoding="utf-8"))
    assert (rows[0]["method_verdict"], rows[0]["model_verdict"]) == ("reproduced",
                                                                     "differs — explained")
    assert {"id", "section", "claim", "unit", "report", "rule", "method", "converged",
            "method_verdict", "model_verdict", "cause", "question", "note",
            "source", "kind", "ours", "procedure"} == set(rows[0])


def test_text_and_markdown_show_the_rule_and_every_row():
    ledger = rp.Ledger("t")
    ledger.add("a", "1", "first", "m", "1.0", 1.0)
    ledger.add("b", "2", "second | piped", "m", "1.0", 3.0)
    bundle = ledger._repr_mimebundle_()
    text, markdown = bundle["text/plain"], bundle["text/markdown"]
    assert "2 claims (report's method: 1 reproduced, 1 differs — unexplained; model: 2 n/a)" in text
    assert rp.PRECISION_RULE in text
    # In JupyterLab, which serves no book pages, the key itself, folded; the book's page links
    # its key page instead (test_book).
    assert markdown.startswith(f"{rp.TABLE_KEY_LAB}\n\n| ")
    assert markdown.startswith("<details><summary>") and rp.HOW_TO_READ in markdown
    assert "differs — unexplained (+2 m)" in text
    assert markdown.count("\n") == rp.TABLE_KEY_LAB.count("\n") + 5
    assert "second \\| piped" in markdown
    assert "**differs — unexplained (+2 m)**" in markdown


def test_both_numbers_are_shown_to_the_reports_digits():
    row = added("a", "1", "c", "m/s", "50.83", 50.834278, 50.8342)
    assert (row.shown(row.method), row.shown(row.converged)) == ("50.83", "50.83")


def test_printed_values_apply_only_to_the_report_parameters():
    report = dict(m=390.0, CD=0.04)
    same = rp.Ledger("t", dict(m=390.0, CD=0.04), report)
    other = rp.Ledger("t", dict(m=390.0, CD=0.05), report)
    assert added("a", "1", "c", "m", "1.0", 1.0, ledger=same).method_verdict == "reproduced"
    assert added("a", "1", "c", "m", "1.0", 1.0, ledger=other).method_verdict == "n/a"
    assert added("b", "1", "c", "m", "1.0", 1.0, ledger=other, applies=True).method_verdict == \
        "reproduced"


def test_the_model_verdict_can_have_a_cause_of_its_own():
    row = added("x", "4.4", "x", "m", "100446.31", 100611.65, 100680.39,
                explained=(100446.308, "another start"),
                model_explained=(100446.308, "another start, and Euler's error"))
    assert (row.method_verdict, row.model_verdict) == ("differs — explained",) * 2
    assert "another start: gives 100446.31 m" in row.cause
    assert "model: another start, and Euler's error: gives 100446.31 m" in row.cause


def test_a_model_explanation_that_misses_leaves_the_model_unexplained():
    row = added("x", "4.4", "x", "m", "100446.31", 100611.65, 100680.39,
                explained=(100446.308, "another start"), model_explained=(100500.0, "a guess"))
    assert (row.method_verdict, row.model_verdict) == ("differs — explained",
                                                       "differs — unexplained")


def test_an_input_is_not_a_verdict():
    row = added("R1", "pub.", "best L/D", "-", "36–38.5", 37.0, 37.0, given="fitted to 37")
    assert (row.method_verdict, row.model_verdict) == ("n/a", "n/a")
    assert row.cause == "fitted to 37"


def test_nothing_printed_is_said_so():
    row = added("M1", "4.4", "minimum flying speed", "m/s", None, 21.1, question="open")
    assert (row.method_verdict, row.model_verdict) == ("n/a", "n/a")
    assert row.cause == "nothing printed to compare with"


def test_every_row_says_where_its_printed_value_comes_from():
    assert added("a", "1", "c", "m", "1.0", 1.0).source == "report"
    assert added("a", "1", "c", "m", "1.0", 1.0, source="published").source == "published"
    with pytest.raises(ValueError, match="source must be one of"):
        added("a", "1", "c", "m", "1.0", 1.0, source="wikipedia")


def test_a_model_explanation_of_its_own_is_not_called_an_artefact_of_the_method():
    row = added("P0", "4.5", "period", "s", "about 23.3", 23.33, 23.354,
                model_explained=(23.33, "the count is too coarse"))
    assert (row.method_verdict, row.model_verdict) == ("reproduced", "differs — explained")
    assert "digits are" not in row.cause and "model: the count is too coarse" in row.cause


def test_a_glider_with_one_more_parameter_is_not_the_reports_case():
    import sympy as sp

    def rates(V, theta, y, m, g, C_D, C_L, H):
        return gh.report_rates(V, theta, m, g, C_D * sp.exp(-y / H), C_L * sp.exp(-y / H))

    height = gh.Parameter("H", "H", "m", 1.0, 1e6, 8500.0)
    thin_air = gh.glider_class(gh.derive_model(rates, (*gh.PARAMETERS, height)), "ThinAir")()
    # Every shared field has the report's value, and no dict names the new one.
    assert {f: getattr(thin_air, f) for f in ("m", "g", "CD", "CL")} == dataclasses.asdict(
        rp.REPORT_GLIDER)
    for glider, verdict in ((rp.REPORT_GLIDER, "reproduced"), (thin_air, "n/a"),
                            (dataclasses.replace(rp.REPORT_GLIDER, CD=0.041), "n/a")):
        ledger = rp.Ledger("x", dict(t_end=600.0), dict(t_end=600.0), glider=glider)
        ledger.add("a", "1", "c", "m/s", "50.83", 50.834, 50.834)
        assert (ledger.rows[0].method_verdict, ledger.rows[0].model_verdict) == (verdict,) * 2


@pytest.mark.parametrize("printed", ["38.5–36", "2–2"])
def test_a_range_runs_from_low_to_high(printed):
    with pytest.raises(ValueError, match="report's range must run from low to high"):
        rp.agreement(printed)


@pytest.mark.parametrize("value", ["50.8", 10**400, float("nan")])
def test_a_claim_holds_numbers_only(value):
    with pytest.raises(ValueError, match="method must be"):
        rp.Claim("a", "1", "c", "m", "1.0", "rule", value, 1.0, "reproduced", "reproduced")


@pytest.mark.parametrize("value", [10**400, "1.0"])
def test_shown_refuses_what_is_not_a_float_by_name(value):
    with pytest.raises(ValueError, match="value must be a number"):
        rp.agreement("50.83").shown(value)


def test_shown_takes_any_real_number():
    from fractions import Fraction

    assert rp.agreement("0.333").shown(Fraction(1, 3)) == "0.333"


def test_verdict_text_knows_its_two_columns():
    claim = rp.Claim("a", "1", "c", "m", "1.0", "rule", 1.0, 1.0, "reproduced", "reproduced")
    with pytest.raises(ValueError, match="which must be one of"):
        claim.verdict_text("converged")


@pytest.mark.parametrize(("printed", "low", "high"), [
    ("50.83", 50.825, 50.835), ("about 900", 850.0, 950.0), ("0.00076", 0.000755, 0.000765),
    ("about 30000", 25000.0, 35000.0), ("1.5e3", 1450.0, 1550.0),
    ("-0.02702", -0.027025, -0.027015),
])
def test_the_last_printed_digit_sets_the_tolerance(printed, low, high):
    limits = rp.agreement(printed)
    assert (limits.low, limits.high) == pytest.approx((low, high), rel=1e-8)  # and a slack


def test_a_loose_printed_value_is_marked_a_weak_test_only_where_ours_agrees():
    ledger = rp.Ledger("t")
    ledger.add("loose", "1", "c", "m", "about 100", 82.0)  # about 100: ± 50, half the value
    ledger.add("tight", "1", "c", "m", "about 900", 929.0)  # ± 50 is 6 %
    ledger.add("missed", "1", "c", "m", "about 100", 182.0)
    remarks = {row.id: row.remarks() for row in ledger.rows}
    assert remarks["loose"] == "weak test: about ± 50 admits 50% either way"
    assert "weak test" not in remarks["tight"] and "weak test" not in remarks["missed"]


def test_what_ours_is_leads_the_remarks_and_a_method_claim_needs_no_model_cause():
    ledger = rp.Ledger("t")
    ledger.add("a", "1", "step", "s", "0.25", 0.25, about_method=True, ours="the step alone",
               note="n")
    row = ledger.rows[0]
    assert (row.model_verdict, row.remarks()) == ("n/a", "ours: the step alone; n")


def test_a_run_says_first_whether_it_is_the_reports_case_and_what_differs():
    same = rp.this_run({"V0": 30.0}, {"V0": 30.0}, glider=gh.Glider())
    assert same.startswith("This run is the report's case")
    heavier = rp.this_run({"V0": 20.0}, {"V0": 30.0}, glider=gh.Glider(m=500.0))
    assert " ".join(heavier.split()).startswith(
        "This run is NOT the report's case: m = 500 kg, the report's 390; V0 = 20, the report's "
        "30. The prose was written for the report's")
    assert max(len(line) for line in heavier.splitlines()) <= 88  # a page's output width
    assert rp.run_differences({}, {}, glider=gh.Glider(CD=0.155)) == [
        "CD = 0.155 kg/m, the report's 0.04"]
    assert rp.Ledger("t", {"V0": 20.0}, {"V0": 30.0}).report_case is False
    assert rp.Ledger("t", {"V0": 30.0}, {"V0": 30.0}, glider=gh.Glider()).report_case is True


def test_each_stored_chapter_says_first_that_it_is_the_reports_case():
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        cells = nbformat.read(path, as_version=4).cells
        printed = next("".join(o.get("text", "") for o in c.outputs) for c in cells
                       if c.cell_type == "code" and any(o.get("text") for o in c.outputs))
        assert printed.startswith("This run is the report's case"), path.stem


def stored_rows():
    """Every reproduction table row the chapters store (as displayed), as (notebook, row)."""
    for path in sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("0*.ipynb")):
        for cell in nbformat.read(path, as_version=4).cells:
            for output in cell.get("outputs", []):
                for row in output.get("data", {}).get(rp.LEDGER_MIME, []):
                    yield path.stem, row


def test_every_row_names_the_reports_procedure_its_method_column_follows():
    """The column rule: 'the report's method' is the report's own procedure as it describes
    it (its section and words), never a choice of ours; a row that names none fails."""
    rows = list(stored_rows())
    assert len(rows) >= 60
    named = re.compile(r"the report's procedure: [^;]*(§|Appendix|Table|Figure)")
    unnamed = [f"{notebook} {row['id']}" for notebook, row in rows
               if not named.search(row["cause and note"])]
    assert not unnamed, f"rows without the report's procedure (section and words): {unnamed}"


def test_a_contradiction_needs_no_printed_value():
    """The report contradicts itself whether or not it prints one number for the claim."""
    row = added("Q1", "4.7", "one set of starts", "-", None, 3.0, inconsistent="three differ")
    assert (row.method_verdict, row.model_verdict) == ("report inconsistent",) * 2
    assert row.report is None
