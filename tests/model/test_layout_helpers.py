"""The layout's small public helpers against what their documentation says (survivors of the
mutation run, docs/testing.md): the marker radius, the cube's admissible table area, the
batch's reference points, the body-kind rule and the segment count."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bs_pin.errors import ConfigError
from bs_pin.model.layout import (
    Workpiece,
    body_kind,
    build_layout,
    build_layout_batch,
    check_segments,
    marker_radius,
    workpiece_bounds,
)
from bs_pin.model.machine import Machine

from ..test_physics import single_body_layout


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


@pytest.mark.parametrize("good", [3, 4, 400, 1000])
def test_segment_counts_from_3_to_1000(good: int) -> None:
    assert check_segments(good) == good


@pytest.mark.parametrize("bad", [2, 1001, 3.0, True, "5", None])
def test_other_segment_counts_are_refused_naming_the_range(bad: object) -> None:
    with pytest.raises(ConfigError) as info:
        check_segments(bad)  # type: ignore[arg-type]
    assert str(info.value) == f"segments = {bad!r}: must be an integer in [3, 1000] (3: the paper's three-block screw)"


# ----------------------------------------------------------------- the workpiece's checks
@pytest.mark.parametrize("workpiece, message", [
    (Workpiece(1.0, (0.0, 0.0), 0.7), "workpiece side = 0.7: the cube must fit on the table top: side <= 0.6 m"),
    (Workpiece(1.0, (0.0,), 0.1), "workpiece at = (0.0,): must be (u, v), 2 finite numbers [m]"),  # type: ignore[arg-type]
    (Workpiece(1.0, (0.0, float("nan")), 0.1), "workpiece at[1] (v) = nan: must be a finite number [m]"),
    (Workpiece(1.0, (float("inf"), 0.0), 0.1), "workpiece at[0] (u) = inf: must be a finite number [m]"),
    (Workpiece(1.0, (0.4, 0.0), 0.15), "workpiece at[0] (u) = 0.4: the cube (side 0.15 m) must stay on the table: "
                                       "|u| <= 0.325 m"),
    (Workpiece(1.0, (0.0, -0.3), 0.15), "workpiece at[1] (v) = -0.3: the cube (side 0.15 m) must stay on the "
                                        "table: |v| <= 0.225 m"),
])
def test_a_workpiece_off_the_table_is_refused_in_words(machine: Machine, workpiece: Workpiece, message: str) -> None:
    from bs_pin.errors import WorkpieceError

    with pytest.raises(WorkpieceError) as info:
        build_layout(machine, 0.9, workpiece=workpiece)
    assert str(info.value) == message


@pytest.mark.parametrize("workpiece", [Workpiece(1.0, (0.0, 0.0), 0.6),  # as wide as the table
                                       Workpiece(1.0, (0.325, 0.225), 0.15),  # touching two edges
                                       Workpiece(1.0, (-0.325, -0.225), 0.15)])
def test_a_workpiece_on_the_edge_is_on_the_table(machine: Machine, workpiece: Workpiece) -> None:
    """The limits belong to the table: a cube flush with its edges is accepted."""
    layout = build_layout(machine, 0.9, workpiece=workpiece)
    assert layout.workpiece == workpiece and layout.machine_name == machine.name


@pytest.mark.parametrize("segments", [3, 6])
def test_the_nut_block_is_drawn_in_the_nut_colour(machine: Machine, segments: int) -> None:
    from bs_pin.model.layout import NUT_RGBA, SCREW_RGBA, TABLE_RGBA

    layout = build_layout(machine, 0.9, segments=segments)
    colours = {b.name: b.parts[0].rgba for b in layout.bodies}
    assert colours.pop("screw_nut") == NUT_RGBA and colours.pop("table") == TABLE_RGBA
    assert set(colours.values()) == {SCREW_RGBA} and NUT_RGBA != SCREW_RGBA


@pytest.mark.parametrize("size, at", [((0.4, 0.8, 0.12), (0.3, 0.0)),  # longer across than along: off in u
                                      ((0.8, 0.3, 1.0), (0.0, 0.3)),  # taller than wide: off in v
                                      ((0.8, 0.6, 0.12), (0.0, 0.29))])
def test_a_batch_refuses_what_one_configuration_refuses(machine: Machine, size, at) -> None:
    """The batch screens its workpieces in one vectorised pass first; whatever the table's
    proportions, a cube off the table is refused as build_layout refuses it."""
    from bs_pin.errors import WorkpieceError

    table = dataclasses.replace(machine, table=dataclasses.replace(machine.table, size=size, nut_offset=(0.0, 0.0)))
    wp = Workpiece(10.0, at, 0.1)
    with pytest.raises(WorkpieceError) as single:
        build_layout(table, 0.9, workpiece=wp)
    with pytest.raises(WorkpieceError) as batch:
        build_layout_batch(table, [0.5, 0.9], workpieces=[Workpiece(10.0, (0.0, 0.0), 0.1), wp])
    assert str(batch.value) == str(single.value)


def test_the_batch_defaults_are_fixed_fixed_without_workpieces(machine: Machine) -> None:
    batch = build_layout_batch(machine, [0.5, 0.9])
    assert batch.support == "fixed-fixed" and batch.workpieces == (None, None) and batch.segments == 3
    bearing_2 = next(b for b in batch.bushings if b.name == "bearing_2")
    assert bearing_2.stiffness[:, 0].tolist() == [machine.bearing.axial] * 2


def test_a_batch_takes_one_workpiece_per_stroke(machine: Machine) -> None:
    with pytest.raises(ValueError, match=r"^workpiece: 1 workpieces for 2 strokes; give one workpiece, or one per stroke$"):
        build_layout_batch(machine, [0.5, 0.6], workpieces=[None])


@pytest.mark.parametrize("stroke", [0.05, 1.45])
def test_a_nut_at_a_bearing_leaves_no_screw_segment(machine: Machine, stroke: float) -> None:
    """A machine whose travel (unchecked, built with replace) reaches the bearings: the nut
    centre at nut.length/2 or span - nut.length/2 leaves a segment of zero length, refused."""
    from bs_pin.errors import StrokeError

    loose = dataclasses.replace(machine, stroke=dataclasses.replace(machine.stroke, min=0.05, max=1.45))
    with pytest.raises(StrokeError) as info:
        build_layout(loose, stroke)
    assert str(info.value) == f"stroke = {stroke!r} m: must lie in [0.05, 1.45] m (a screw segment would have no length)"
    build_layout(loose, 0.0501)  # just inside: a short segment, but a segment


@pytest.mark.parametrize("workpiece", [Workpiece(1.0, (0.0, 0.0), 0.6), Workpiece(1.0, (0.325, 0.225), 0.15),
                                       Workpiece(1.0, (-0.325, -0.225), 0.15)])
def test_check_workpiece_itself_puts_the_edge_on_the_table(machine: Machine, workpiece: Workpiece) -> None:
    """build_layout screens valid cubes in a vectorised pass and calls check_workpiece only for
    a bad one, so the single check is asked directly here."""
    from bs_pin.model.layout import check_workpiece

    assert check_workpiece(machine, workpiece) is workpiece


def test_a_batch_takes_one_workpiece_side(machine: Machine) -> None:
    with pytest.raises(ValueError, match=r"^a batch of configurations takes one workpiece side$"):
        build_layout_batch(machine, [0.5, 0.6], workpieces=[Workpiece(1.0, (0.0, 0.0), 0.1),
                                                            Workpiece(1.0, (0.0, 0.0), 0.2)])


def test_a_stroke_that_is_no_number_is_refused_in_words(machine: Machine) -> None:
    from bs_pin.errors import StrokeError

    with pytest.raises(StrokeError) as info:
        build_layout(machine, float("nan"))
    assert str(info.value) == "stroke = nan m: must lie in [0.2, 1.3] m (must be a finite number)"


@pytest.mark.parametrize("mass", [True, np.float32(10.0)])
def test_a_mass_that_is_no_plain_number_is_refused_in_a_batch_too(machine: Machine, mass) -> None:
    """The vectorised screen converts whatever it gets to floats (True -> 1.0); only the types
    it knows pass it, the rest go to check_workpiece, which refuses them by name."""
    from bs_pin.errors import WorkpieceError

    with pytest.raises(WorkpieceError, match=r"^workpiece mass = .*: must be a positive finite number \[kg\]$"):
        build_layout_batch(machine, [0.9], workpieces=[Workpiece(mass, (0.0, 0.0), 0.1)])


@pytest.mark.parametrize("stroke, hint", [
    (400.0, " (in mm? lengths are in metres: 0.4 m, or say '400 mm')"),
    (1300.0, " (in mm? lengths are in metres: 1.3 m, or say '1300 mm')"),  # the upper end, read in mm
    (1300.5, ""), (1.4, ""), (5.0, ""), (-400.0, ""), (0.1, ""),
])
def test_a_stroke_in_millimetres_is_named_as_the_likely_slip(machine: Machine, stroke: float, hint: str) -> None:
    from bs_pin.errors import StrokeError
    from bs_pin.model.layout import check_stroke

    with pytest.raises(StrokeError) as err:
        check_stroke(machine, stroke)
    assert str(err.value) == f"stroke = {stroke!r} m: must lie in [0.2, 1.3] m{hint}"


@pytest.mark.parametrize("side, at, message", [
    (150.0, (0.0, 0.0), "workpiece side = 150.0: the cube must fit on the table top: side <= 0.6 m "
                        "(in mm? lengths are in metres: 0.15 m, or say '150 mm')"),
    (0.7, (0.0, 0.0), "workpiece side = 0.7: the cube must fit on the table top: side <= 0.6 m"),
    (601.0, (0.0, 0.0), "workpiece side = 601.0: the cube must fit on the table top: side <= 0.6 m"),
    (0.15, (100.0, 0.0), "workpiece at[0] (u) = 100.0: the cube (side 0.15 m) must stay on the table: "
                         "|u| <= 0.325 m (in mm? lengths are in metres: 0.1 m, or say '100 mm')"),
    (0.15, (0.35, 0.0), "workpiece at[0] (u) = 0.35: the cube (side 0.15 m) must stay on the table: |u| <= 0.325 m"),
    (0.15, (326.0, 0.0), "workpiece at[0] (u) = 326.0: the cube (side 0.15 m) must stay on the table: |u| <= 0.325 m"),
    (0.15, (0.0, -1.0), "workpiece at[1] (v) = -1.0: the cube (side 0.15 m) must stay on the table: |v| <= 0.225 m "
                        "(in mm? lengths are in metres: -0.001 m, or say '-1 mm')"),
    (0.15, (0.0, 0.9), "workpiece at[1] (v) = 0.9: the cube (side 0.15 m) must stay on the table: |v| <= 0.225 m"),
])
def test_a_workpiece_length_in_millimetres_is_named_as_the_likely_slip(machine: Machine, side: float, at,
                                                                        message: str) -> None:
    from bs_pin.errors import WorkpieceError
    from bs_pin.model.layout import Workpiece, check_workpiece

    with pytest.raises(WorkpieceError) as err:
        check_workpiece(machine, Workpiece(10.0, at, side))
    assert str(err.value) == message
