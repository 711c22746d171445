"""Properties of every valid machine: what must hold whatever the numbers, on random machines
that vary every field (conftest.machines), both supports, with and without a workpiece, on the
paper's three-block screw and on refined screws.

- the feed mode is positive and is docs/model.md's: the mode with the largest table-x entry;
- the static stiffness lies between the series and the parallel bounds of the springs
  (tests/springs.py: a load path that balances the load, and rigid translations);
- a rigid translation of the whole machine changes nothing (M, K, modes, stiffness);
- the two paths agree on refined screws too (the cross-check's 1e-9).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bs_pin.model.layout import Layout, build_layout
from bs_pin.solvers.analysis import analyse, build_system
from bs_pin.studies.crosscheck import TOLERANCE, compare_layout, frequency_difference

from . import springs
from .conftest import any_configuration, fuzz

BOUND = 1e-9  # relative slack on the bounds: round-off of the solves (the engines agree to ~1e-12)


@pytest.mark.slow
@fuzz(40)
@given(any_configuration(max_segments=16))
def test_feed_mode_is_positive_and_moves_the_table_along_x_most(config) -> None:
    m, stroke, support, workpiece, segments = config
    layout = build_layout(m, stroke, support, workpiece, segments)
    result = analyse(layout, "lumped")
    assert result.feed_mode_hz > 0 and not result.modes.rigid[result.feed_mode]
    table_x = result.system.labels.index(("table", "x"))
    assert result.feed_mode == int(np.argmax(np.abs(result.modes.shapes[table_x])))


@pytest.mark.slow
@fuzz(40)
@given(any_configuration(max_segments=16), st.sampled_from(["multibody", "lumped"]))
def test_static_stiffness_lies_between_the_series_and_parallel_bounds(config, path: str) -> None:
    m, stroke, support, workpiece, segments = config
    layout = build_layout(m, stroke, support, workpiece, segments)
    lower, upper = springs.static_stiffness_bounds(layout)
    k = analyse(layout, path).static_axial_stiffness_n_per_m
    assert lower * (1 - BOUND) <= k <= upper * (1 + BOUND), (lower, k, upper)
    assert upper <= m.nut.axial * (1 + BOUND)  # the nut alone is in series with everything


def translated(layout: Layout, t: np.ndarray) -> Layout:
    """The same machine moved rigidly by t [m]: every body, part, spring point and the load point."""
    def move(p) -> tuple[float, float, float]:
        return tuple(float(v) for v in np.asarray(p) + t)  # type: ignore[return-value]

    bodies = tuple(dataclasses.replace(b, reference_world=move(b.reference_world),
                                       parts=tuple(dataclasses.replace(p, centre_world=move(p.centre_world))
                                                   for p in b.parts)) for b in layout.bodies)
    bushings = tuple(dataclasses.replace(b, point_world=move(b.point_world)) for b in layout.bushings)
    return dataclasses.replace(layout, bodies=bodies, bushings=bushings,
                               load=dataclasses.replace(layout.load, point_world=move(layout.load.point_world)))


@pytest.mark.slow
@fuzz(30)
@given(any_configuration(max_segments=12), st.tuples(*[st.floats(-5.0, 5.0)] * 3),
       st.sampled_from(["multibody", "lumped"]))
def test_a_rigid_translation_of_the_whole_machine_changes_nothing(config, t, path: str) -> None:
    """Nothing in the physics knows where the origin is: the engines (the multibody one through
    the URDF text of the moved layout) give the same M, K, load, modes and stiffness."""
    m, stroke, support, workpiece, segments = config
    layout = build_layout(m, stroke, support, workpiece, segments)
    here, there = build_system(layout, path), build_system(translated(layout, np.asarray(t)), path)
    assert there.labels == here.labels
    scale = max(1.0, float(np.max(np.abs(t))))  # lever arms are differences of larger numbers
    for a, b in ((there.mass, here.mass), (there.stiffness, here.stiffness)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale * np.abs(b).max())
    np.testing.assert_allclose(there.load, here.load, rtol=0, atol=1e-12 * scale)
    moved, base = analyse(translated(layout, np.asarray(t)), path), analyse(layout, path)
    # relative, down to the eigensolver's round-off floor (crosscheck.frequency_difference)
    assert frequency_difference(moved.modes.frequencies_hz, base.modes.frequencies_hz) <= TOLERANCE
    assert moved.feed_mode == base.feed_mode
    assert abs(moved.static_axial_stiffness_n_per_m / base.static_axial_stiffness_n_per_m - 1) < 1e-8


@pytest.mark.slow
@fuzz(25)
@given(any_configuration(max_segments=24).filter(lambda c: c[4] > 3))
def test_the_two_paths_agree_on_refined_screws(config) -> None:
    """The cross-check (M, K, every frequency, the static stiffness to 1e-9) on N = 4..24."""
    m, stroke, support, workpiece, segments = config
    comparison = compare_layout(build_layout(m, stroke, support, workpiece, segments))
    assert comparison.worst <= TOLERANCE, comparison
