"""The studies' plan, points, counts and sensitivity (mutation run of studies/paper.py).

What the paper's studies use on a machine and why (the notes, word for word), what they refuse
(the messages, at the edges), the study points, the number of analyses a progress bar counts,
the sensitivity H and its t-test recomputed from their definitions, and the headline's extremes
read off curves drawn by hand.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.stats

from bs_pin.errors import ConfigError
from bs_pin.model.layout import workpiece_bounds
from bs_pin.model.machine import Machine, StudySpec
from bs_pin.studies import paper
from bs_pin.studies.paper import (
    MAP_GRID,
    MASSES_OF_TABLE,
    PLACEMENT_OF_TABLE,
    STROKE_OF_SPAN,
    StrokeSweep,
    StudyPlan,
    StudyOptions,
    count_configurations,
    even_points,
    headline,
    sensitivity,
    study_plan,
)

LUMPED = StudyOptions("lumped")


# ------------------------------------------------------------------------ even points
def test_even_points_take_the_short_decimal_and_keep_the_ends() -> None:
    assert even_points(0.0, 0.9, 10).tolist() == [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    assert even_points(-0.3, 0.3, 5).tolist() == [-0.3, -0.15, 0.0, 0.15, 0.3]
    assert even_points(0.2, 1.3, 2).tolist() == [0.2, 1.3]
    assert even_points(0.5, 0.5, 1).tolist() == [0.5]
    # points that are no short decimal stay as linspace puts them
    assert even_points(0.0, 1.0, 4).tolist() == np.linspace(0.0, 1.0, 4).tolist()
    # the ends are the range's own limits, even when they are no short decimal
    lo, hi = 0.1 + 0.2, 1.0 / 3.0
    points = even_points(lo, hi, 3)
    assert points[0] == lo and points[-1] == hi
    assert points.dtype == float


def test_even_points_take_a_decimal_only_within_a_few_ulps() -> None:
    """A point 4 ulps from a short decimal is taken as it, 6 ulps off is not (a real value)."""
    x = 0.3
    near = x + 4 * np.spacing(x)
    far = x + 6 * np.spacing(x)
    assert even_points(0.0, 2 * near, 3)[1] == 0.3
    assert even_points(0.0, 2 * far, 3)[1] == far
    five = x + 5 * np.spacing(x)
    assert even_points(0.0, 2 * five, 3)[1] == five


# ------------------------------------------------------------------------ the plan
def test_the_plan_constants_are_the_papers_proportions() -> None:
    assert STROKE_OF_SPAN == 0.6 and PLACEMENT_OF_TABLE == (0.3125, 0.25)
    assert MASSES_OF_TABLE == (0.1, 0.2, 0.3, 0.4, 0.5) and MAP_GRID == (25, 19)


def test_the_reference_plan_says_why_each_value(machine: Machine) -> None:
    plan = study_plan(machine)
    assert plan == StudyPlan(0.9, ((0.0, 0.0), (0.25, 0.15), (0.25, -0.15), (-0.25, 0.15), (-0.25, -0.15)),
                             (30.0, 60.0, 90.0, 120.0, 150.0), (25, 19), plan.notes)
    assert plan.notes == (
        "study stroke 0.9 m: 0.6 of the 1.5 m span, as in the paper",
        "placements: the centre and (+-0.25, +-0.15) m, at (+-0.3125 a, +-0.25 b) of the 0.8 x 0.6 m table "
        "as in the paper",
        "masses: 30, 60, 90, 120, 150 kg, 0.1-0.5 x the 300 kg table, as in the paper",
    )
    assert all(isinstance(v, float) for p in plan.placements_m for v in p)


def test_given_values_are_noted_as_given(machine: Machine) -> None:
    plan = study_plan(machine, stroke_m=0.7, placements_m=[[0.1, 0.0], [0, -0.2]], masses_kg=[5, 10],
                      map_grid=[3, 2])
    assert plan == StudyPlan(0.7, ((0.1, 0.0), (0.0, -0.2)), (5.0, 10.0), (3, 2),
                             ("study stroke 0.7 m: given", "placements: 2 given", "masses: given"))
    assert type(plan.stroke_m) is float and all(type(m) is float for m in plan.masses_kg)
    assert all(type(n) is int for n in plan.map_grid)


def test_values_from_the_machine_studies_table_are_noted_so(machine: Machine) -> None:
    m = dataclasses.replace(machine, studies=StudySpec(stroke=0.6, placements=((0.0, 0.1),), masses=(10.0, 20.0, 40.0),
                                                       map_grid=(5, 4)))
    plan = study_plan(m)
    assert plan == StudyPlan(0.6, ((0.0, 0.1),), (10.0, 20.0, 40.0), (5, 4),
                             ("study stroke 0.6 m: from [studies]", "placements: 1 from [studies]",
                              "masses: from [studies]"))
    # an argument wins over the table
    given = study_plan(m, stroke_m=0.5, placements_m=[[0.0, 0.0]], masses_kg=[1.0, 2.0], map_grid=(2, 2))
    assert (given.stroke_m, given.placements_m, given.masses_kg, given.map_grid) == (0.5, ((0.0, 0.0),), (1.0, 2.0), (2, 2))
    assert given.notes == ("study stroke 0.5 m: given", "placements: 1 given", "masses: given")


def test_a_short_stroke_and_a_small_table_clip_the_plan_with_a_note(machine: Machine) -> None:
    short = dataclasses.replace(machine, stroke=dataclasses.replace(machine.stroke, max=0.8))
    assert study_plan(short).notes[0] == ("study stroke 0.8 m: 0.6 of the 1.5 m span, as in the paper "
                                          "(0.9 m, clipped into the stroke [0.2, 0.8] m)")
    low = dataclasses.replace(machine, stroke=dataclasses.replace(machine.stroke, min=1.0))
    plan = study_plan(low)
    assert plan.stroke_m == 1.0
    assert plan.notes[0] == ("study stroke 1 m: 0.6 of the 1.5 m span, as in the paper "
                             "(0.9 m, clipped into the stroke [1, 1.3] m)")
    narrow = dataclasses.replace(machine, table=dataclasses.replace(machine.table, size=(0.3, 0.25, 0.12)))
    u_max, v_max = workpiece_bounds(narrow, narrow.workpiece.side)
    assert (u_max, v_max) == pytest.approx((0.075, 0.05))
    plan = study_plan(narrow)
    assert plan.placements_m[1] == (u_max, v_max)  # 0.3125 a = 0.094, 0.25 b = 0.0625: both clipped
    assert plan.placements_m == ((0.0, 0.0), (u_max, v_max), (u_max, -v_max), (-u_max, v_max), (-u_max, -v_max))
    assert plan.notes[1] == ("placements: the centre and (+-0.075, +-0.05) m, at (+-0.3125 a, +-0.25 b) of the "
                             "0.3 x 0.25 m table as in the paper (clipped so the 0.15 m cube stays on the table)")
    wide = dataclasses.replace(machine, table=dataclasses.replace(machine.table, size=(0.8, 0.25, 0.12)))
    plan = study_plan(wide)  # only v clipped
    assert plan.placements_m[1] == (0.25, workpiece_bounds(wide, 0.15)[1])
    assert plan.notes[1].endswith("(clipped so the 0.15 m cube stays on the table)")


def test_the_study_stroke_must_lie_in_the_stroke(machine: Machine) -> None:
    assert study_plan(machine, stroke_m=0.2).stroke_m == 0.2
    assert study_plan(machine, stroke_m=1.3).stroke_m == 1.3
    for bad in (0.19, 1.31, math.nan, math.inf):
        with pytest.raises(ConfigError) as info:
            study_plan(machine, stroke_m=bad)
        assert str(info.value) == (f"studies.stroke = {bad!r}: the mass, position and map studies' nut position "
                                   "must lie in the stroke [0.2, 1.3] m")
        assert info.value.field == "studies.stroke"


def test_a_placement_must_keep_the_cube_on_the_table(machine: Machine) -> None:
    u_max, v_max = workpiece_bounds(machine, 0.15)
    assert study_plan(machine, placements_m=[(u_max + 5e-13, -v_max - 5e-13)]).placements_m == (
        (u_max + 5e-13, -v_max - 5e-13),)
    at = study_plan(machine, placements_m=[(u_max + 1e-12, 0.0), (0.0, -(v_max + 1e-12))]).placements_m
    assert at == ((u_max + 1e-12, 0.0), (0.0, -(v_max + 1e-12)))  # exactly at the tolerance: kept
    for i, bad in ((1, (u_max + 2e-12, 0.0)), (2, (0.0, -v_max - 2e-12)), (1, (-0.4, 0.0))):
        places = [(0.0, 0.0)] * i + [bad]
        with pytest.raises(ConfigError) as info:
            study_plan(machine, placements_m=places)
        assert info.value.field == f"studies.placements[{i}]"
        assert str(info.value) == (f"studies.placements[{i}] = {list(bad)!r}: the 0.15 m cube must stay on the "
                                   "table: |u| <= 0.325 m and |v| <= 0.225 m")


@pytest.mark.parametrize("masses", [[30.0], [], [30.0, 0.0], [30.0, -1.0], [30.0, math.nan], [math.inf, 30.0]])
def test_the_sensitivity_needs_two_positive_masses(machine: Machine, masses) -> None:
    with pytest.raises(ConfigError) as info:
        study_plan(machine, masses_kg=masses)
    assert str(info.value) == (f"studies.masses = {[float(m) for m in masses]!r}: the sensitivity study needs at "
                               "least 2 workpiece masses > 0 [kg]")


@pytest.mark.parametrize("grid", [(1, 3), (3, 1), (2,), (2, 2, 2), (0, 5)])
def test_the_map_needs_two_by_two_points(machine: Machine, grid) -> None:
    with pytest.raises(ConfigError) as info:
        study_plan(machine, map_grid=grid)
    assert str(info.value) == f"studies.map_grid = {list(grid)!r}: the map needs at least 2 x 2 points"
    assert study_plan(machine, map_grid=(2, 2)).map_grid == (2, 2)


# ------------------------------------------------------------------------ counting
def test_the_reference_studies_count_their_analyses(machine: Machine) -> None:
    # per support: 23 strokes, 31 masses, 5 places, 25 x 19 map points, 1 + 5 sensitivity runs
    assert count_configurations(23, 31, study_plan(machine)) == 2 * (23 + 31 + 5 + 475 + 6) == 1080


@pytest.mark.parametrize("how", [LUMPED, StudyOptions("fast")], ids=["lumped", "fast"])
def test_the_progress_ticks_once_per_analysed_configuration(machine: Machine, how: StudyOptions) -> None:
    plan = study_plan(machine, placements_m=[(0.0, 0.0), (0.1, 0.1)], masses_kg=(30.0, 60.0), map_grid=(3, 2))
    ticks = []
    studies = paper.run_paper_studies(machine, stroke_points=3, mass_points=2, plan=plan, how=how,
                                      progress=lambda: ticks.append(1))
    assert len(ticks) == count_configurations(3, 2, plan) == 2 * (3 + 2 + 2 + 6 + 1 + 2)
    assert studies.plan is plan
    assert studies.mass["fixed-fixed"].masses_kg.tolist() == [0.0, 60.0]  # 0 to the largest mass
    assert studies.surface["fixed-floating"].feed_mode_hz.shape == (2, 3)
    assert studies.mass_sensitivity.df == 1 and studies.mass_sensitivity.masses_kg.tolist() == [30.0, 60.0]


# ------------------------------------------------------------------------ sensitivity
def test_sensitivity_is_the_relative_frequency_change_per_relative_mass() -> None:
    # f = f0 (1 - 0.1 m / m_table): H = -0.1 at every mass
    masses = np.array([30.0, 60.0, 150.0])
    np.testing.assert_allclose(sensitivity(masses, 200.0, 200.0 * (1 - 0.1 * masses / 300.0), 300.0), -0.1,
                               rtol=1e-12)
    assert sensitivity([50.0], 100.0, [90.0], 200.0).tolist() == pytest.approx([-0.4])


def test_the_t_test_is_paired_and_one_tailed(machine: Machine) -> None:
    sens = paper.mass_sensitivity(machine, 0.9, (30.0, 90.0, 150.0), how=LUMPED)
    d = sens.h_a - sens.h_b
    t = d.mean() / (d.std(ddof=1) / math.sqrt(len(d)))
    assert sens.t == pytest.approx(t, rel=1e-9) and sens.df == 2
    assert sens.p == pytest.approx(scipy.stats.t.cdf(t, 2), rel=1e-9)  # alternative: mean(H_a - H_b) < 0
    assert sens.p < 0.5 and sens.mean_h_a == pytest.approx(sens.h_a.mean()) and sens.mean_h_b < 0
    assert sens.masses_kg.tolist() == [30.0, 90.0, 150.0]


def test_a_mass_sweep_with_a_zero_mass_has_no_workpiece_there(machine: Machine) -> None:
    from bs_pin.solvers.analysis import analyse
    from bs_pin.model.layout import build_layout

    sweep = paper.mass_sweep(machine, "fixed-fixed", [0.0, 40.0], 0.9, how=LUMPED)
    assert sweep.stroke_m == 0.9 and sweep.masses_kg.tolist() == [0.0, 40.0] and sweep.masses_kg.dtype == float
    assert sweep.feed_mode_hz[0] == pytest.approx(
        analyse(build_layout(machine, 0.9, "fixed-fixed"), "lumped").feed_mode_hz, rel=1e-12)
    assert sweep.feed_mode_hz[1] < sweep.feed_mode_hz[0]


# ------------------------------------------------------------------------ the headline
def test_the_headline_reads_the_extremes_off_the_sweeps(machine: Machine) -> None:
    s = np.array([0.3, 0.8, 1.2])
    drawn = StrokeSweep("fixed-floating", s, np.array([3e8, 1e8, 2e8]), np.array([250.0, 300.0, 200.0]),
                        np.zeros((3, 1)), [["axial"]] * 3)
    h = headline(machine, {"fixed-floating": drawn}, how=LUMPED, segments=6)["fixed-floating"]
    assert (h.support, h.segments) == ("fixed-floating", 6)
    assert h.stiffness_min == (1e8, 0.8) and h.stiffness_max == (3e8, 0.3)
    assert h.feed_min == (200.0, 1.2) and h.feed_max == (300.0, 0.8)
    # the lowest lateral and torsional modes of the refined screw at those strokes: the first
    # mode of each kind at each stroke, the lowest of them
    refined = paper.stroke_sweep(machine, "fixed-floating", s, n_lowest=12, how=StudyOptions("lumped", 1, 6))
    for prefix, got in (("lateral", h.first_lateral), ("torsion", h.first_torsion)):
        firsts = [(float(f[[k.startswith(prefix) for k in kinds].index(True)]), float(x))
                  for x, f, kinds in zip(s, refined.lowest_frequencies_hz, refined.lowest_kinds)]
        assert got == min(firsts) and got[0] > 0


def test_a_headline_without_such_a_mode_says_infinity(machine: Machine) -> None:
    """With fewer modes asked than the screw has below its first torsion, no torsion mode is found."""
    s = np.array([0.9])
    drawn = StrokeSweep("fixed-fixed", s, np.array([1e8]), np.array([300.0]), np.zeros((1, 1)), [["axial"]])
    h = headline(machine, {"fixed-fixed": drawn}, how=LUMPED, segments=3)["fixed-fixed"]
    kinds = paper.stroke_sweep(machine, "fixed-fixed", s, n_lowest=12, how=StudyOptions("lumped", 1, 3)).lowest_kinds[0]
    for prefix, got in (("lateral", h.first_lateral), ("torsion", h.first_torsion)):
        if not any(k.startswith(prefix) for k in kinds):
            assert got[0] == math.inf and math.isnan(got[1])
        else:
            assert got[0] > 0 and got[1] == 0.9


@pytest.mark.slow
def test_the_summarys_refined_screw_is_the_finest_n_over_the_stroke_and_supports(machine: Machine,
                                                                                 monkeypatch) -> None:
    """The summary's N: by convergence at both ends and the middle of the stroke on both supports,
    the finest; on the reference machine 32 everywhere."""
    import bs_pin.solvers.analysis

    assert paper.refined_segments(machine) == 32
    asked = []

    def fake(m, stroke, support, workpiece=None):
        asked.append((support, stroke))
        return bs_pin.solvers.analysis.Refinement(64 if (support, stroke) == ("fixed-floating", m.stroke.min) else 16,
                                          ((8, (1.0,)),), True)

    monkeypatch.setattr(bs_pin.solvers.analysis, "auto_segments", fake)
    lo, hi = machine.stroke.min, machine.stroke.max
    assert paper.refined_segments(machine) == 64
    assert sorted(asked) == sorted((sup, s) for sup in ("fixed-fixed", "fixed-floating") for s in (lo, 0.5 * (lo + hi), hi))
