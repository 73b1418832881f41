"""The range each chapter's story holds for (reproduction.check_story): computed, printed by
the chapter, and refused beyond it by name."""

import dataclasses
import math
import re
from pathlib import Path

import papermill
import pytest
from book.run import STORY_CHAPTERS, parse_value

import glider_helpers as gh
import reproduction as rp

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def chapter_values(chapter):
    """The chapter's own parameters, as its parameters cell sets them."""
    return {key: parse_value(entry["default"]) for key, entry in
            papermill.inspect_notebook(str(NOTEBOOKS / f"{chapter}.ipynb")).items()}


@pytest.fixture(scope="module")
def ranges(glider):
    """Each chapter's computed ranges at the report's glider."""
    return {chapter: rp.story_range(glider, chapter, chapter_values(chapter))
            for chapter in STORY_CHAPTERS}


@pytest.mark.parametrize("chapter", STORY_CHAPTERS)
def test_the_report_glider_is_inside(glider, ranges, chapter):
    for field, (low, high) in ranges[chapter].items():
        assert low <= getattr(glider, field) <= high
    assert "story holds for m" in rp.check_story(glider, chapter, chapter_values(chapter))


@pytest.mark.parametrize("chapter", STORY_CHAPTERS)
def test_without_drag_the_story_holds(glider, chapter):
    no_drag = dataclasses.replace(glider, CD=0.0)
    rp.check_story(no_drag, chapter, chapter_values(chapter))  # raises if refused


@pytest.mark.parametrize("chapter", STORY_CHAPTERS)
@pytest.mark.parametrize("field", ["m", "g", "CD", "CL"])
def test_the_ends_are_accepted_and_just_beyond_refused(glider, ranges, chapter, field):
    values = chapter_values(chapter)
    parameter = next(p for p in gh.PARAMETERS if p.field == field)
    low, high = ranges[chapter][field]
    for end in (low, high):
        rp.check_story(dataclasses.replace(glider, **{field: end}), chapter, values)
    beyond = [v for v in (low * (1 - 1e-6), high * (1 + 1e-6))
              if parameter.low < v < parameter.high]
    for value in beyond:
        with pytest.raises(ValueError, match=rf"\({field} = .*story needs"):
            rp.check_story(dataclasses.replace(glider, **{field: value}), chapter, values)


def test_the_first_chapter_holds_over_the_helpers_ranges(ranges):
    assert ranges["01_data"] == {p.field: (p.low, p.high) for p in gh.PARAMETERS}


def test_the_period_bound_follows_the_scaling(glider, ranges):
    # T goes as sqrt(m): the mass at the 02 period bound (2 periods in t_study) is exact.
    values = chapter_values("02_step_size")
    period = gh.phugoid_period(glider)
    bound = values["t_study"] / 2
    assert ranges["02_step_size"]["m"][1] == pytest.approx(glider.m * (bound / period) ** 2,
                                                           rel=1e-8)


def test_a_refusal_names_parameter_quantity_and_ranges(glider):
    values = chapter_values("02_step_size")
    heavy = dataclasses.replace(glider, m=1e12)
    with pytest.raises(ValueError) as refused:
        rp.check_story(heavy, "02_step_size", values)
    message = str(refused.value)
    assert "(m = 1e+12 kg)" in message
    assert "the phugoid period is 1.17e+06 s; this chapter's story needs at most 100 s" in message
    low, high = rp.story_range(heavy, "02_step_size", values)["m"]
    assert f"m {rp._inward(low, True)} to {rp._inward(high, False)} kg" in message
    for field in ("g", "CD", "CL"):  # every parameter's range, given or none
        assert re.search(rf"\b{field}\b", message.split("holds for")[-1])


def test_no_oscillation_is_said_in_words(glider):
    brick = dataclasses.replace(glider, CD=5.0)  # real eigenvalues
    with pytest.raises(ValueError, match=r"does not exist \(the eigenvalues are real"):
        rp.check_story(brick, "04_validation", chapter_values("04_validation"))


def test_printed_ends_are_rounded_inwards():
    assert rp._inward(118.32, True) == "119"
    assert rp._inward(7351.95, False) == "7.35e+03"
    assert float(rp._inward(0.0883968, True)) >= 0.0883968
    assert rp._inward(0.0, True) == "0"


def test_the_swing_bound_is_three_swings_to_a_millionth():
    zeta = rp._phugoid_conditions(2000.0, 1 / 64, 200.0, 2, "", (5.0, -0.2))[0].high
    per_period = 2 * math.pi * zeta / math.sqrt(1 - zeta**2)
    assert math.exp(-rp.SWINGS_COUNTED * per_period) == pytest.approx(rp.SWING_FLOOR)


def test_lanchester_looping_speed(glider):
    ratio = rp._looping(30.0, 0.0)(glider)
    assert ratio == pytest.approx(30.0 / (gh.equilibrium(glider)[0] * math.sqrt(3)))


def test_an_unknown_chapter_is_refused(glider):
    with pytest.raises(ValueError, match="chapter must be one of"):
        rp.story_conditions("06_nowhere", {})


@pytest.mark.parametrize("chapter", STORY_CHAPTERS)
def test_each_chapter_checks_its_glider(chapter):
    import nbformat

    nb = nbformat.read(NOTEBOOKS / f"{chapter}.ipynb", as_version=4)
    (cell,) = [c for c in nb.cells if c.cell_type == "code" and "gh.Glider(" in c.source
               and "glider =" in c.source and "rp.this_run" in c.source]
    assert f'rp.check_story(glider, "{chapter}", run_values)' in cell.source
    assert "story holds for m" in "".join(o.get("text", "") for o in cell.outputs)
