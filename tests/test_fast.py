"""The fast sweep path gives the plain path's numbers, in the same order, on any number of jobs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bs_pin.solvers.analysis import analyse, build_system
from bs_pin.solvers.batch import assemble, layout_batch, plan_sweep, solve, sweep
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import Machine
from bs_pin.studies.paper import StudyOptions, mass_sweep, stroke_sweep, surface_map

from .conftest import configurations

TOL = 1e-9


def plain(machine, stroke, support, workpiece, segments=3):
    return analyse(build_layout(machine, stroke, support, workpiece, segments))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(configurations(), st.sampled_from([3, 3, 6]))
def test_fast_equals_plain_on_random_machines(config, segments: int) -> None:
    m, stroke, support, workpiece = config
    side = workpiece.side if workpiece is not None else None
    plan = plan_sweep(m, support, segments, side)
    batch = layout_batch(plan, [stroke, m.stroke.min], [workpiece, workpiece])
    result = solve(plan, batch)
    mass, stiffness, _ = assemble(plan, batch)
    for i, s in enumerate((stroke, m.stroke.min)):
        ref = plain(m, s, support, workpiece, segments)
        system = build_system(build_layout(m, s, support, workpiece, segments), "multibody")
        assert np.abs(mass[i] - system.mass).max() <= TOL * np.abs(system.mass).max()
        assert np.abs(stiffness[i] - system.stiffness).max() <= TOL * np.abs(system.stiffness).max()
        np.testing.assert_allclose(result.frequencies_hz[i], ref.modes.frequencies_hz, rtol=TOL,
                                   atol=TOL * ref.modes.frequencies_hz.max())
        assert result.feed_mode_hz[i] == pytest.approx(ref.feed_mode_hz, rel=TOL)
        assert result.static_axial_stiffness_n_per_m[i] == pytest.approx(ref.static_axial_stiffness_n_per_m, rel=TOL)


def test_targeted_feed_mode_equals_the_full_eigendecomposition(machine: Machine) -> None:
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, 40)
    heavy = [Workpiece(float(m), (0.3, -0.2), 0.15) for m in np.linspace(1, 400, 40)]
    for workpieces in ([None] * 40, heavy):
        fast = sweep(machine, "fixed-floating", strokes, workpieces)
        full = sweep(machine, "fixed-floating", strokes, workpieces, shapes=True)
        np.testing.assert_array_equal(fast.feed_mode, full.feed_mode)


def test_jobs_give_the_same_results_in_the_same_order(machine: Machine) -> None:
    workpieces = [Workpiece(15.6, (u, v), 0.15) for u in np.linspace(-0.3, 0.3, 9) for v in (-0.2, 0.0, 0.2)]
    strokes = np.linspace(0.2, 1.3, len(workpieces))
    one = sweep(machine, "fixed-fixed", strokes, workpieces, jobs=1)
    two = sweep(machine, "fixed-fixed", strokes, workpieces, jobs=2)
    np.testing.assert_array_equal(one.frequencies_hz, two.frequencies_hz)
    np.testing.assert_array_equal(one.static_axial_stiffness_n_per_m, two.static_axial_stiffness_n_per_m)


@pytest.mark.parametrize("support", ["fixed-fixed", "fixed-floating"])
def test_studies_on_the_fast_path_match_the_plain_path(machine: Machine, support: str) -> None:
    strokes = np.linspace(0.2, 1.3, 6)
    fast, slow = stroke_sweep(machine, support, strokes), stroke_sweep(machine, support, strokes, how=StudyOptions("multibody"))
    np.testing.assert_allclose(fast.feed_mode_hz, slow.feed_mode_hz, rtol=TOL)
    np.testing.assert_allclose(fast.static_axial_stiffness_n_per_m, slow.static_axial_stiffness_n_per_m, rtol=TOL)
    np.testing.assert_allclose(fast.lowest_frequencies_hz, slow.lowest_frequencies_hz, rtol=TOL)
    assert fast.lowest_kinds == slow.lowest_kinds
    masses = np.array([0.0, 40.0, 150.0])
    np.testing.assert_allclose(mass_sweep(machine, support, masses).feed_mode_hz,
                               mass_sweep(machine, support, masses, how=StudyOptions("lumped")).feed_mode_hz, rtol=TOL)
    np.testing.assert_allclose(surface_map(machine, support, 3, 3).feed_mode_hz,
                               surface_map(machine, support, 3, 3, how=StudyOptions("multibody")).feed_mode_hz, rtol=TOL)


def test_a_sweeper_without_workpiece_refuses_one(machine: Machine) -> None:
    with pytest.raises(ValueError, match="^this sweep plan was built without a workpiece$"):
        layout_batch(plan_sweep(machine), [0.5], [Workpiece(10.0, (0.0, 0.0), 0.15)])


def test_bad_jobs_is_a_clear_error(capsys, tmp_path) -> None:
    from bs_pin.cli.main import main

    assert main(["study", "position", "--jobs", "0", "--out", str(tmp_path / "out")]) == 2
    assert "--jobs = 0" in capsys.readouterr().err
