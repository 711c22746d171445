"""The layout's small public helpers against what their documentation says (survivors of the
mutation run, docs/testing.md): the marker radius, the cube's admissible table area, the
batch's reference points, the body-kind rule and the segment count."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bs_pin.errors import ConfigError
from bs_pin.layout import (
    Workpiece,
    body_kind,
    build_layout,
    build_layout_batch,
    check_segments,
    marker_radius,
    workpiece_bounds,
)
from bs_pin.machine import Machine

from .test_physics import single_body_layout


def test_a_marker_is_a_little_thicker_than_the_screw(machine: Machine) -> None:
    """architecture.md: 0.6 x the largest screw diameter, 2 cm without a screw."""
    assert marker_radius(build_layout(machine, 0.9)) == pytest.approx(0.6 * machine.screw.diameter, rel=1e-15)
    assert marker_radius(single_body_layout(1.0, (0.1, 0.1, 0.1), (1, 1, 1, 1, 1, 1))) == 0.02


def test_the_cube_centre_stays_half_a_side_inside_the_table(machine: Machine) -> None:
    """(L/2 - a/2, W/2 - a/2) for a table L x W and a cube of side a."""
    assert workpiece_bounds(machine, 0.15) == pytest.approx((0.4 - 0.075, 0.3 - 0.075), abs=1e-15)
    other = dataclasses.replace(machine, table=dataclasses.replace(machine.table, size=(1.2, 0.5, 0.3)))
    assert workpiece_bounds(other, 0.1) == pytest.approx((0.55, 0.2), abs=1e-15)


def test_the_batchs_reference_points_are_each_bodys_centre_of_gravity(machine: Machine) -> None:
    """What the fast path moves its Jacobians to: the (moving) centre of gravity of each body
    in each configuration, the workpiece included."""
    strokes = [0.3, 0.9, 1.2]
    wps = [None, Workpiece(40.0, (0.2, -0.1), 0.15), Workpiece(5.0, (-0.3, 0.2), 0.15)]
    batch = build_layout_batch(machine, strokes, "fixed-fixed", wps, 5)
    points = batch.reference_points()
    assert set(points) == set(batch.body_names)
    for i, (s, wp) in enumerate(zip(strokes, wps)):
        plain = build_layout(machine, s, "fixed-fixed", wp, 5)
        for body in plain.bodies:
            np.testing.assert_allclose(points[body.name][i], body.reference_world, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("name, kind", [("screw_left", "screw"), ("screw_nut", "screw"), ("screw_right_3", "screw"),
                                        ("table", "table"), ("carriage", "table"), ("workpiece", "table")])
def test_a_body_is_a_screw_body_by_its_name(name: str, kind: str) -> None:
    assert body_kind(name) == kind


@pytest.mark.parametrize("good", [3, 4, 400])
def test_segment_counts_from_3_to_400(good: int) -> None:
    assert check_segments(good) == good


@pytest.mark.parametrize("bad", [2, 401, 3.0, True, "5", None])
def test_other_segment_counts_are_refused_naming_the_range(bad: object) -> None:
    with pytest.raises(ConfigError, match=r"^segments = .*: must be an integer in \[3, 400\] \(3: the paper's "
                                          r"three-block screw\)$"):
        check_segments(bad)  # type: ignore[arg-type]
