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
import story_range as sr

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def chapter_values(chapter):
    """The chapter's own parameters, as its parameters cell sets them."""
    return {key: parse_value(entry["default"]) for key, entry in
            papermill.inspect_notebook(str(NOTEBOOKS / f"{chapter}.ipynb")).items()}


@pytest.fixture(scope="module")
def ranges(glider):
    """Each chapter's computed ranges at the report's glider."""
    return {chapter: sr.story_range(glider, chapter, chapter_values(chapter))
            for chapter in STORY_CHAPTERS}


@pytest.mark.parametrize("chapter", STORY_CHAPTERS)
def test_the_report_glider_is_inside(glider, ranges, chapter):
    for field, (low, high) in ranges[chapter].items():
        assert low <= getattr(glider, field) <= high
    assert "story holds for m" in sr.check_story(glider, chapter, chapter_values(chapter))


@pytest.mark.parametrize("chapter", STORY_CHAPTERS)
def test_without_drag_the_story_holds(glider, chapter):
    no_drag = dataclasses.replace(glider, CD=0.0)
    sr.check_story(no_drag, chapter, chapter_values(chapter))  # raises if refused


@pytest.mark.parametrize("chapter", STORY_CHAPTERS)
@pytest.mark.parametrize("field", ["m", "g", "CD", "CL"])
def test_the_ends_are_accepted_and_just_beyond_refused(glider, ranges, chapter, field):
    values = chapter_values(chapter)
    parameter = next(p for p in gh.PARAMETERS if p.field == field)
    low, high = ranges[chapter][field]
    for end in (low, high):
        sr.check_story(dataclasses.replace(glider, **{field: end}), chapter, values)
    beyond = [v for v in (low * (1 - 1e-6), high * (1 + 1e-6))
              if parameter.low < v < parameter.high]
    for value in beyond:
        with pytest.raises(ValueError, match=rf"\({field} = .*story needs"):
            sr.check_story(dataclasses.replace(glider, **{field: value}), chapter, values)


def test_the_first_chapter_holds_over_the_helpers_ranges(ranges):
    assert ranges["01_data"] == {p.field: (p.low, p.high) for p in gh.PARAMETERS}


def test_the_period_bound_follows_the_scaling(glider, ranges):
    # T goes as sqrt(m): the mass at a period bound is exact (03: six periods in t_end; 02: two
    # in t_early, where it compares the peak intervals).
    period = gh.phugoid_period(glider)
    for chapter, bound in (("03_simulation", chapter_values("03_simulation")["t_end"] / 6),
                           ("02_step_size", chapter_values("02_step_size")["t_early"] / 2)):
        assert ranges[chapter]["m"][1] == pytest.approx(glider.m * (bound / period) ** 2,
                                                        rel=1e-6)


def test_a_refusal_names_parameter_quantity_and_ranges(glider):
    values = chapter_values("02_step_size")
    heavy = dataclasses.replace(glider, m=1e12)
    with pytest.raises(ValueError) as refused:
        sr.check_story(heavy, "02_step_size", values)
    message = str(refused.value)
    assert "(m = 1e+12 kg)" in message
    assert "the phugoid period is 1.17e+06 s; this chapter's story needs at most 100 s" in message
    low, high = sr.story_range(heavy, "02_step_size", values)["m"]
    assert f"m {sr._inward(low, True)} to {sr._inward(high, False)} kg" in message
    for field in ("g", "CD", "CL"):  # every parameter's range, given or none
        assert re.search(rf"\b{field}\b", message.split("holds for")[-1])


def test_no_oscillation_is_said_in_words(glider):
    brick = dataclasses.replace(glider, CD=5.0)  # real eigenvalues
    with pytest.raises(ValueError, match=r"does not exist \(the eigenvalues are real"):
        sr.check_story(brick, "04_validation", chapter_values("04_validation"))


def test_printed_ends_are_rounded_inwards():
    assert sr._inward(118.32, True) == "119"
    assert sr._inward(7351.95, False) == "7.35e+03"
    assert float(sr._inward(0.0883968, True)) >= 0.0883968
    assert sr._inward(0.0, True) == "0"


def test_the_swing_bound_is_three_swings_to_a_millionth():
    zeta = sr._phugoid_conditions(2000.0, 1 / 64, 200.0, 2, "", (5.0, -0.2))[0].high
    per_period = 2 * math.pi * zeta / math.sqrt(1 - zeta**2)
    assert math.exp(-sr.SWINGS_COUNTED * per_period) == pytest.approx(sr.SWING_FLOOR)


def test_lanchester_looping_speed(glider):
    ratio = sr._looping(30.0, 0.0)(glider)
    assert ratio == pytest.approx(30.0 / (gh.equilibrium(glider)[0] * math.sqrt(3)))


def test_an_unknown_chapter_is_refused(glider):
    with pytest.raises(ValueError, match="chapter must be one of"):
        sr.story_conditions("06_nowhere", {})


@pytest.mark.parametrize("chapter", STORY_CHAPTERS)
def test_each_chapter_checks_its_glider(chapter):
    import nbformat

    nb = nbformat.read(NOTEBOOKS / f"{chapter}.ipynb", as_version=4)
    (cell,) = [c for c in nb.cells if c.cell_type == "code" and "gh.Glider(" in c.source
               and "glider =" in c.source and "rp.this_run" in c.source]
    assert f'sr.check_story(glider, "{chapter}", run_values)' in cell.source
    assert "story holds for m" in "".join(o.get("text", "") for o in cell.outputs)


# Chapter 05: the range is on its own parameters (sr.REFINED_PARAMETERS), the story on the
# gh.Sailplane it builds from them.
REFINED = "05_refinement"


@pytest.fixture(scope="module")
def refined_values():
    return chapter_values(REFINED)


@pytest.fixture(scope="module")
def refined_ranges(refined_values):
    return sr.story_range(sr.refined_sailplane(refined_values), REFINED, refined_values)


def test_the_report_sailplane_is_inside(refined_values, refined_ranges):
    for p in sr.REFINED_PARAMETERS:
        low, high = refined_ranges[p.field]
        assert low < refined_values[p.field] <= high
    text = sr.check_story(sr.refined_sailplane(refined_values), REFINED, refined_values)
    assert text.startswith("This chapter's story holds for m ")


def test_the_refined_defaults_are_the_notebooks(refined_values):
    assert {p.field: p.default for p in sr.REFINED_PARAMETERS} == {
        p.field: refined_values[p.field] for p in sr.REFINED_PARAMETERS}


@pytest.mark.parametrize("field", [p.field for p in sr.REFINED_PARAMETERS])
def test_a_refined_range_is_inside_what_the_helper_accepts(refined_values, field):
    parameter = next(p for p in sr.REFINED_PARAMETERS if p.field == field)
    values = {**refined_values, field: parameter.high * (1 + 1e-9)}
    with pytest.raises(ValueError):  # the helper itself refuses just beyond its end
        polar = gh.DragPolar.with_best_glide(values["best_glide"], e=values["oswald"],
                                             AR=values["aspect_ratio"])
        gh.Sailplane(polar, m=values["m"], g=values["g"], rho=values["rho"],
                     wing_area=values["wing_area"]).glider(values["CL_max"])


@pytest.mark.parametrize("field", [p.field for p in sr.REFINED_PARAMETERS])
def test_the_refined_ends_are_accepted_and_just_beyond_refused(refined_values, refined_ranges,
                                                               field):
    parameter = next(p for p in sr.REFINED_PARAMETERS if p.field == field)
    low, high = refined_ranges[field]
    for end in (low, high):
        values = {**refined_values, field: end}
        sr.check_story(sr.refined_sailplane(values), REFINED, values)  # raises if refused
    beyond = [v for v in (low * (1 - 1e-6), high * (1 + 1e-6))
              if parameter.low < v < parameter.high]
    assert beyond  # every range but oswald's top (the helper's e = 1) ends inside
    for value in beyond:
        values = {**refined_values, field: value}
        with pytest.raises(ValueError, match=rf"\({field} = .*story needs"):
            sr.check_story(sr.refined_sailplane(values), REFINED, values)


def test_the_refined_ranges_follow_the_scaling(refined_values, refined_ranges):
    # The trim at a speed goes as m g / (rho S): the heaviest m, the largest g and the
    # smallest rho and S are one bound, the typical speed's trim at c_L,max.
    m_high = refined_ranges["m"][1]
    assert refined_ranges["g"][1] == pytest.approx(refined_values["g"] * m_high
                                                   / refined_values["m"], rel=1e-6)
    assert refined_ranges["rho"][0] == pytest.approx(refined_values["rho"] * refined_values["m"]
                                                     / m_high, rel=1e-6)
    # The best glide's c_L is pi e AR / (2 L/D): its bound at c_L,max is exact.
    assert refined_ranges["best_glide"][0] == pytest.approx(
        math.pi * refined_values["oswald"] * refined_values["aspect_ratio"]
        / (2 * refined_values["CL_max"]), rel=1e-6)


def test_the_closed_form_speed_is_the_models(refined_values):
    plane = sr.refined_sailplane(refined_values)
    for CL in (0.05, 0.5, 1.4, 9.0):
        assert sr._speed(refined_values, plane.polar, CL) == pytest.approx(
            plane.speed_polar([CL]).V[0], rel=1e-12)
    assert sr._trim(refined_values, plane.polar, 93 / 3.6) == pytest.approx(
        plane.trim_for_speed(93 / 3.6), rel=1e-9)


def test_a_refined_refusal_names_parameter_quantity_and_ranges(refined_values):
    values = {**refined_values, "m": 1000.0}
    with pytest.raises(ValueError) as refused:
        sr.check_story(sr.refined_sailplane(values), REFINED, values)
    message = str(refused.value)
    assert "(m = 1000 kg)" in message
    assert ("the typical speed's trim c_L over c_L,max is 1.71; this chapter's story needs "
            "at most 1") in message
    for p in sr.REFINED_PARAMETERS:  # every parameter's range
        assert re.search(rf"\b{p.field}\b", message.split("holds for")[-1])


def test_a_never_exceed_speed_beyond_the_dive_is_said_in_words(refined_values):
    values = {**refined_values, "m": 20.0}
    with pytest.raises(ValueError, match=r"does not exist \(V_never_exceed = 220 km/h is faster "
                                         r"than the vertical dive"):
        sr.check_story(sr.refined_sailplane(values), REFINED, values)


def test_a_sailplane_not_built_from_the_values_is_refused(refined_values):
    with pytest.raises(ValueError, match="glider must be built from the chapter's values; its "
                                         "m differ"):
        sr.check_story(sr.refined_sailplane({**refined_values, "m": 400.0}), REFINED,
                       refined_values)
    with pytest.raises(ValueError, match=r"glider must be 05_refinement's gh\.Sailplane"):
        sr.check_story(gh.Glider(), REFINED, refined_values)


def test_the_refined_chapter_checks_its_sailplane():
    import nbformat

    nb = nbformat.read(NOTEBOOKS / f"{REFINED}.ipynb", as_version=4)
    (cell,) = [c for c in nb.cells
               if c.cell_type == "code" and "cirrus = gh.Sailplane(" in c.source]
    assert f'sr.check_story(cirrus, "{REFINED}", run_values)' in cell.source
    assert "story holds for m" in "".join(o.get("text", "") for o in cell.outputs)


@pytest.mark.parametrize(("CD", "CL"), [(0.04, 1.48), (0.2, 1.48), (0.005, 6.5)])
def test_the_work_estimate_never_undercounts_the_converged_flight(CD, CL):
    """What the story conditions charge a converged 2000 s flight is at least what it costs
    (counted), and not much more (the bound would refuse gliders it could fly)."""
    glider = gh.Glider(CD=CD, CL=CL)
    counted = gh.reference(glider, 5.0, -0.2, 2000.0, rtol=1e-13, atol=1e-13).rhs_evaluations
    estimate = sr._reference_work(2000.0)(glider)
    assert counted <= estimate <= 2.5 * counted


def test_a_round_end_prints_round_and_the_runs_own_value_is_inside_what_is_printed():
    # The search stops just inside an end (to 1e-7): a bound of 0.3 reads 0.3, not 0.301.
    assert sr._inward(0.30000001, True) == "0.3" and sr._inward(9.9999995, False) == "10"
    parameter = gh.PARAMETERS[0]
    assert sr.ranges_text((parameter,), {"m": (1.2237, 13.2)}, {"m": 1.225}) == \
        "m 1.224 to 13.2 kg"


def test_towards_a_refused_zero_the_search_stops_at_a_tiny_value():
    assert sr._end_from(1.0, 0.0, lambda v: v > 0) == pytest.approx(1e-24)
