"""Every study computes what it is asked, the way it is asked (mutation run of studies/paper.py).

A study given a plan, a path, a screw of N bodies, a workpiece or a stroke must use each: each
value below is held to its own configuration analysed on the lumped path (the hand-derived
model) with the same screw, workpiece and nut position, on a plan whose stroke is not the
default one and a screw that is not the default three blocks, so a study that fell back to a
default would be seen. A study given everything it needs never consults the machine's plan.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing

import numpy as np
import pytest

from bs_pin.solvers import sweep as fast
from bs_pin.solvers.analysis import analyse
from bs_pin.errors import ConfigError
from bs_pin.model.layout import Workpiece, build_layout, workpiece_bounds
from bs_pin.model.machine import SUPPORTS, Machine, StudySpec, reference_machine
from bs_pin.studies import paper
from bs_pin.studies.paper import StudyOptions, even_points, study_plan

from ..solvers.test_fast_sweep import _RecordingContext

N = 4  # a screw of four bodies: not the default three


def lumped(machine: Machine, stroke: float, support: str, workpiece=None, segments: int = N):
    return analyse(build_layout(machine, stroke, support, workpiece, segments), "lumped")


@pytest.fixture(scope="module")
def small_side(machine: Machine) -> Machine:
    """The reference machine with a 0.1 m workpiece cube (the default Workpiece side is 0.15)."""
    return dataclasses.replace(machine, workpiece=dataclasses.replace(machine.workpiece, side=0.1))


@pytest.fixture(scope="module", params=["lumped", "fast"])
def studies(request, small_side: Machine):
    plan = study_plan(small_side, stroke_m=0.7, placements_m=[(0.0, 0.0), (0.2, -0.15)], masses_kg=(20.0, 40.0),
                      map_grid=(3, 2))
    return plan, paper.run_paper_studies(small_side, stroke_points=3, mass_points=2, plan=plan,
                                         how=StudyOptions(request.param, 1, N))


def test_the_stroke_sweeps_are_the_asked_screw_at_each_stroke(small_side: Machine, studies) -> None:
    _, st = studies
    for support in SUPPORTS:
        sw = st.stroke[support]
        assert sw.support == support and sw.strokes_m.tolist() == [0.2, 0.75, 1.3]
        assert sw.lowest_frequencies_hz.shape == (3, 4) and len(sw.lowest_kinds) == 3
        for i, s in enumerate(sw.strokes_m):
            one = lumped(small_side, float(s), support)
            assert sw.static_axial_stiffness_n_per_m[i] == pytest.approx(one.static_axial_stiffness_n_per_m, rel=1e-9)
            assert sw.feed_mode_hz[i] == pytest.approx(one.feed_mode_hz, rel=1e-9)
            np.testing.assert_allclose(sw.lowest_frequencies_hz[i], one.modes.frequencies_hz[:4], rtol=1e-8)
            assert sw.lowest_kinds[i] == [one.mode_info(j).kind for j in range(4)]


def test_the_mass_position_and_map_studies_are_at_the_plans_stroke(small_side: Machine, studies) -> None:
    plan, st = studies
    side = 0.1
    for support in SUPPORTS:
        ms = st.mass[support]
        assert (ms.support, ms.stroke_m, ms.masses_kg.tolist()) == (support, 0.7, [0.0, 40.0])
        assert ms.feed_mode_hz[0] == pytest.approx(lumped(small_side, 0.7, support).feed_mode_hz, rel=1e-9)
        assert ms.feed_mode_hz[1] == pytest.approx(
            lumped(small_side, 0.7, support, Workpiece(40.0, (0.0, 0.0), side)).feed_mode_hz, rel=1e-9)
        ps = st.position[support]
        assert (ps.support, ps.stroke_m, ps.positions_m) == (support, 0.7, ((0.0, 0.0), (0.2, -0.15)))
        for (u, v), f in zip(ps.positions_m, ps.feed_mode_hz):
            wp = Workpiece(small_side.workpiece.mass, (u, v), side)
            assert f == pytest.approx(lumped(small_side, 0.7, support, wp).feed_mode_hz, rel=1e-9)
        sm = st.surface[support]
        assert (sm.support, sm.stroke_m, sm.feed_mode_hz.shape) == (support, 0.7, (2, 3))
        u_max, v_max = workpiece_bounds(small_side, side)
        assert sm.u_m.tolist() == [-u_max, 0.0, u_max] and sm.v_m.tolist() == [-v_max, v_max]
        wp = Workpiece(small_side.workpiece.mass, (u_max, -v_max), side)  # f[i, j] at (u[j], v[i])
        assert sm.feed_mode_hz[0, 2] == pytest.approx(lumped(small_side, 0.7, support, wp).feed_mode_hz,
                                                           rel=1e-9)
    sens = st.mass_sensitivity
    for support, h in (("fixed-fixed", sens.h_a), ("fixed-floating", sens.h_b)):
        f0 = lumped(small_side, 0.7, support).feed_mode_hz
        expected = [(lumped(small_side, 0.7, support, Workpiece(m, (0.0, 0.0), side)).feed_mode_hz - f0) / f0
                    / (m / small_side.table.mass) for m in plan.masses_kg]
        np.testing.assert_allclose(h, expected, rtol=1e-7)


def test_a_stroke_sweep_carries_its_workpiece(small_side: Machine) -> None:
    wp = Workpiece(60.0, (0.15, 0.1), 0.1)
    for path in ("lumped", "fast"):
        sw = paper.stroke_sweep(small_side, "fixed-floating", [0.4, 1], wp, n_lowest=3, how=StudyOptions(path, 1, N))
        assert sw.strokes_m.dtype == float and sw.strokes_m.tolist() == [0.4, 1.0]
        assert sw.lowest_frequencies_hz.shape == (2, 3) and [len(k) for k in sw.lowest_kinds] == [3, 3]
        for i, s in enumerate((0.4, 1.0)):
            one = lumped(small_side, s, "fixed-floating", wp)
            assert sw.feed_mode_hz[i] == pytest.approx(one.feed_mode_hz, rel=1e-9), path
            assert sw.lowest_kinds[i] == [one.mode_info(j).kind for j in range(3)], path


def test_the_default_stroke_sweep_is_23_strokes_and_4_modes(machine: Machine) -> None:
    sw = paper.stroke_sweep(machine, "fixed-fixed", how=StudyOptions("lumped"))
    assert sw.strokes_m.tolist() == even_points(0.2, 1.3, 23).tolist()
    assert sw.lowest_frequencies_hz.shape == (23, 4) and {len(k) for k in sw.lowest_kinds} == {4}


def test_the_default_studies_follow_the_machines_plan(machine: Machine) -> None:
    st = paper.run_paper_studies(machine, stroke_points=2, mass_points=2)
    assert st.plan == study_plan(machine)
    assert st.surface["fixed-fixed"].feed_mode_hz.shape == (19, 25)
    assert st.stroke["fixed-fixed"].strokes_m.tolist() == [0.2, 1.3]
    assert paper.count_configurations(23, 31, st.plan) == 1080


def test_the_default_mass_sweep_is_31_masses(machine: Machine) -> None:
    ms = paper.mass_sweep(machine, "fixed-fixed", stroke_m=0.9)
    assert ms.masses_kg.tolist() == even_points(0.0, 150.0, 31).tolist()


def test_a_light_workpiece_is_a_workpiece_and_the_masses_are_floats(small_side: Machine) -> None:
    ms = paper.mass_sweep(small_side, "fixed-fixed", [0, 1], 0.7, how=StudyOptions("lumped", 1, N))
    assert ms.masses_kg.dtype == float and ms.masses_kg.tolist() == [0.0, 1.0]
    half = paper.mass_sweep(small_side, "fixed-fixed", [0.0, 0.5], 0.7, how=StudyOptions("lumped", 1, N))
    assert half.feed_mode_hz[1] == pytest.approx(
        lumped(small_side, 0.7, "fixed-fixed", Workpiece(0.5, (0.0, 0.0), 0.1)).feed_mode_hz, rel=1e-12)
    assert half.feed_mode_hz[1] < half.feed_mode_hz[0]


@pytest.fixture(scope="module")
def no_plan(machine: Machine) -> Machine:
    """A machine whose [studies] stroke lies off its stroke: consulting its plan raises."""
    bad = dataclasses.replace(machine, studies=StudySpec(stroke=5.0))
    with pytest.raises(ConfigError):
        study_plan(bad)
    return bad


def test_a_study_given_everything_never_consults_the_plan(no_plan: Machine) -> None:
    how = StudyOptions("lumped")
    assert paper.mass_sweep(no_plan, "fixed-fixed", [0.0, 20.0], 0.9, how=how).stroke_m == 0.9
    assert paper.position_study(no_plan, "fixed-fixed", ((0.0, 0.0),), 0.9, how=how).stroke_m == 0.9
    assert paper.surface_map(no_plan, "fixed-fixed", 2, 2, stroke_m=0.9, how=how).stroke_m == 0.9
    assert paper.mass_sensitivity(no_plan, 0.9, (20.0, 40.0), how=how).df == 1


def test_a_study_missing_a_value_takes_it_from_the_plan(machine: Machine) -> None:
    how = StudyOptions("lumped")
    assert paper.position_study(machine, "fixed-fixed", None, 0.7, how=how).positions_m == study_plan(machine).placements_m
    assert paper.position_study(machine, "fixed-fixed", None, 0.7, how=how).stroke_m == 0.7
    assert paper.position_study(machine, "fixed-fixed", ((0.1, 0.0),), None, how=how).stroke_m == 0.9
    assert paper.position_study(machine, "fixed-fixed", ((0.1, 0.0),), None, how=how).positions_m == ((0.1, 0.0),)
    assert paper.surface_map(machine, "fixed-fixed", 2, 2, how=how).stroke_m == 0.9
    assert paper.surface_map(machine, "fixed-fixed", 2, 2, stroke_m=0.7, how=how).stroke_m == 0.7
    assert paper.mass_sweep(machine, "fixed-fixed", None, 0.7, how=how).stroke_m == 0.7
    assert paper.mass_sweep(machine, "fixed-fixed", [0.0, 10.0], None, how=how).stroke_m == 0.9
    one = paper.mass_sensitivity(machine, 0.7, None, how=how)
    assert one.masses_kg.tolist() == [30.0, 60.0, 90.0, 120.0, 150.0]
    f0 = lumped(machine, 0.7, "fixed-fixed", segments=3).feed_mode_hz
    f30 = lumped(machine, 0.7, "fixed-fixed", Workpiece(30.0, (0.0, 0.0), 0.15), segments=3).feed_mode_hz
    assert one.h_a[0] == pytest.approx((f30 - f0) / f0 / (30.0 / 300.0), rel=1e-9)  # at 0.7 m, as given
    other = paper.mass_sensitivity(machine, None, (30.0, 60.0), how=how)
    f0 = lumped(machine, 0.9, "fixed-fixed", segments=3).feed_mode_hz
    f30 = lumped(machine, 0.9, "fixed-fixed", Workpiece(30.0, (0.0, 0.0), 0.15), segments=3).feed_mode_hz
    assert other.h_a[0] == pytest.approx((f30 - f0) / f0 / (30.0 / 300.0), rel=1e-9)  # the plan's 0.9 m
    assert other.masses_kg.tolist() == [30.0, 60.0]


def test_an_unknown_path_is_refused_by_every_study(machine: Machine) -> None:
    how = StudyOptions("abaqus")
    calls = [lambda: paper.stroke_sweep(machine, "fixed-fixed", [0.9], how=how),
             lambda: paper.mass_sweep(machine, "fixed-fixed", [0.0], 0.9, how=how),
             lambda: paper.position_study(machine, "fixed-fixed", ((0.0, 0.0),), 0.9, how=how)]
    for call in calls:
        with pytest.raises(ValueError, match="path must be one of .*, not 'abaqus'"):
            call()


def test_the_studies_hand_their_jobs_to_the_fast_path(machine: Machine, monkeypatch) -> None:
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 0.0)
    log: list = []
    monkeypatch.setattr(multiprocessing, "get_context", lambda method=None: _RecordingContext(log))
    strokes = np.linspace(0.3, 1.2, 40)
    paper.stroke_sweep(machine, "fixed-fixed", strokes, how=StudyOptions("fast", 2))
    assert len(log) == 1 and log[0][0] == 2
    paper.feed_frequencies(machine, "fixed-fixed", strokes, [None] * 40, how=StudyOptions("fast", 2))
    assert len(log) == 2 and log[1][0] == 2


def test_the_headline_runs_its_refined_sweep_as_asked(machine: Machine) -> None:
    s = np.array([0.9])
    drawn = paper.StrokeSweep("fixed-fixed", s, np.array([1e8]), np.array([300.0]), np.zeros((1, 1)), [["axial"]])
    h = paper.headline(machine, {"fixed-fixed": drawn}, how=StudyOptions("fast", 1), segments=6)["fixed-fixed"]
    assert h.first_lateral[1] == 0.9 and h.first_lateral[0] > 0 and not math.isinf(h.first_lateral[0])


def test_strokes_given_as_whole_metres_are_floats(machine: Machine) -> None:
    for path in ("lumped", "fast"):
        assert paper.stroke_sweep(machine, "fixed-fixed", [1], how=StudyOptions(path)).strokes_m.dtype == float


def test_the_default_map_is_25_by_19_and_the_default_curves_23_strokes_and_31_masses(machine: Machine) -> None:
    surface = paper.surface_map(machine, "fixed-fixed")
    assert surface.feed_mode_hz.shape == (19, 25) and len(surface.u_m) == 25 and len(surface.v_m) == 19
    plan = study_plan(machine, placements_m=[(0.0, 0.0)], masses_kg=(30.0, 60.0), map_grid=(2, 2))
    st = paper.run_paper_studies(machine, plan=plan)
    assert len(st.stroke["fixed-fixed"].strokes_m) == 23 and len(st.mass["fixed-floating"].masses_kg) == 31


SERVO = ('motor = "servo"\ninertia = "0.5 kg*cm^2"', '\n[motor]\nrotor_inertia = "60 kg*cm^2"\nservo_stiffness = "2e3 N*m/rad"\n')


def servo_axis():
    """A 20 mm-lead axis on a soft position loop with a heavy rotor: its drive-train mode lies
    near the axial feed mode, and a heavier workpiece brings it below."""
    from importlib import resources

    from bs_pin.model.machine import machine_from_toml

    text = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8")
    text = text.replace('motor = "locked"', SERVO[0]).replace("lead = 0.010", "lead = 0.020") + SERVO[1]
    return machine_from_toml(text, plausibility="off")


def test_a_feed_mode_that_becomes_another_mode_is_said_where(tmp_path, capsys) -> None:
    """Between 47.7 and 54.5 kg the servo axis's feed mode is no longer the 154 Hz axial mode but
    the 62 Hz drive-train mode (MAC 0 between the two shapes); the reference machine's sweeps
    have no such switch (their feed-mode numbers may change at crossings, the mode stays)."""
    from bs_pin.report.build import feed_switch_text, write_mass_csv

    m = servo_axis()
    masses = np.linspace(0.0, 150.0, 23)
    ms = paper.mass_sweep(m, "fixed-fixed", masses, 0.9)
    assert len(ms.feed_switches) == 1
    s = ms.feed_switches[0]
    assert (masses[s["index"] - 1], masses[s["index"]]) == pytest.approx((47.727, 54.545), abs=1e-3)
    assert (s["from_number"], s["to_number"]) == (6, 3) and s["mac"] < 0.01
    assert s["from_hz"] == pytest.approx(154.4, abs=0.1) and s["to_hz"] == pytest.approx(62.3, abs=0.1)
    assert feed_switch_text(ms, masses, "", "kg").startswith(
        "fixed-fixed: between 47.73 and 54.55 kg the feed mode changes from mode 6 (154.4 Hz) to mode 3 (62.3 Hz)")
    write_mass_csv(tmp_path / "mass.csv", [ms])
    lines = (tmp_path / "mass.csv").read_text().splitlines()
    assert lines[0].endswith(",feed_mode_hz,feed_mode_number") and lines[1].endswith(",6") and lines[-1].endswith(",3")
    for support in SUPPORTS:
        ref = paper.mass_sweep(reference_machine(), support, masses, 0.9)
        assert ref.feed_switches == () and paper.stroke_sweep(reference_machine(), support).feed_switches == ()
    crossing = paper.mass_sweep(dataclasses.replace(m, motor=dataclasses.replace(m.motor, servo_stiffness=2e4)),
                                "fixed-fixed", masses, 0.9)
    assert len(set(crossing.feed_mode_number)) > 1 and crossing.feed_switches == ()  # a crossing, not a switch
