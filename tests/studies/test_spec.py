"""What docs/model.md fixes beyond the layout, checked against the page rather than against the code
that implements it: the studies' defaults (the paper's s = 0.9 m, masses, placements), the mode
kinds (which coordinate is which kind of motion) and the field an error names.

A default or a table like these is read by every path alike, so no cross-check between engines
can see it change; each test here types the contract's value and compares.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bs_pin.solvers.analysis import analyse
from bs_pin.errors import ConfigError
from bs_pin.model.layout import (
    GROUND,
    Body,
    Bushing,
    Layout,
    LoadPoint,
    Part,
    Workpiece,
    build_layout,
)
from bs_pin.model.machine import (
    SCHEMA,
    Machine,
    machine_from_dict,
    machine_to_dict,
    reference_machine,
)
from bs_pin.modal import MODE_KINDS, kind_of_coordinate
from bs_pin.studies import paper

from ..conftest import fuzz

# ------------------------------------------------------------------------ the studies
# docs/model.md, "Studies": the nut at s = 0.9 m for the mass and placement studies,
# masses 0-150 kg, H_i at 30..150 kg, the five placements of the 15.6 kg cube.
PAPER_S = 0.9
PAPER_MASSES = (30.0, 60.0, 90.0, 120.0, 150.0)
PAPER_PLACES = {(0.0, 0.0), (0.25, 0.15), (0.25, -0.15), (-0.25, 0.15), (-0.25, -0.15)}


def feed_hz(m: Machine, s: float, support: str, wp: Workpiece | None) -> float:
    return analyse(build_layout(m, s, support, wp), "lumped").feed_mode_hz


def test_mass_study_puts_the_nut_where_the_paper_does(machine: Machine) -> None:
    """The mass sweep's default nut position is 0.9 m, seen in its numbers, not only its label."""
    sweep = paper.mass_sweep(machine, "fixed-fixed", np.array([0.0, 60.0]), how=paper.StudyOptions("lumped"))
    assert sweep.stroke_m == PAPER_S
    wp = Workpiece(60.0, (0.0, 0.0), machine.workpiece.side)
    assert sweep.feed_mode_hz == pytest.approx([feed_hz(machine, PAPER_S, "fixed-fixed", None),
                                                     feed_hz(machine, PAPER_S, "fixed-fixed", wp)], rel=1e-12)


def test_default_mass_sweep_is_0_to_150_kg_at_the_table_centre(machine: Machine) -> None:
    sweep = paper.mass_sweep(machine, "fixed-floating", how=paper.StudyOptions("lumped"))
    assert sweep.masses_kg[0] == 0.0 and sweep.masses_kg[-1] == 150.0
    assert np.all(np.diff(sweep.masses_kg) > 0)
    i = int(np.argmin(np.abs(sweep.masses_kg - 75.0)))
    wp = Workpiece(float(sweep.masses_kg[i]), (0.0, 0.0), machine.workpiece.side)
    assert sweep.feed_mode_hz[i] == pytest.approx(feed_hz(machine, PAPER_S, "fixed-floating", wp), rel=1e-12)


def test_position_study_is_the_papers_five_places_at_0_9_m(machine: Machine) -> None:
    study = paper.position_study(machine, "fixed-fixed", how=paper.StudyOptions("lumped"))
    assert study.stroke_m == PAPER_S and set(study.positions_m) == PAPER_PLACES
    assert len(study.positions_m) == 5
    for (u, v), f in zip(study.positions_m, study.feed_mode_hz):
        wp = Workpiece(15.6, (u, v), 0.15)  # the paper's cube: 15.6 kg, side 0.15 m
        assert f == pytest.approx(feed_hz(machine, PAPER_S, "fixed-fixed", wp), rel=1e-12)


def test_surface_map_is_at_0_9_m(machine: Machine) -> None:
    surface = paper.surface_map(machine, "fixed-fixed", 3, 3, how=paper.StudyOptions("lumped"))
    assert surface.stroke_m == PAPER_S
    wp = Workpiece(15.6, (float(surface.u_m[0]), float(surface.v_m[0])), 0.15)
    assert surface.feed_mode_hz[0, 0] == pytest.approx(feed_hz(machine, PAPER_S, "fixed-fixed", wp), rel=1e-12)


def test_sensitivity_is_at_0_9_m_and_the_papers_masses(machine: Machine) -> None:
    """H_i = ((f_i - f_0)/f_0) / (m_i/m_table) at 30..150 kg with the nut at 0.9 m."""
    sens = paper.mass_sensitivity(machine, how=paper.StudyOptions("lumped"))
    assert tuple(sens.masses_kg) == PAPER_MASSES and sens.df == 4
    side = machine.workpiece.side
    for support, h in (("fixed-fixed", sens.h_a), ("fixed-floating", sens.h_b)):
        f0 = feed_hz(machine, PAPER_S, support, None)
        expected = [(feed_hz(machine, PAPER_S, support, Workpiece(mi, (0.0, 0.0), side)) - f0) / f0
                    / (mi / machine.table.mass) for mi in PAPER_MASSES]
        np.testing.assert_allclose(h, expected, rtol=1e-9)
        assert np.all(h < 0)  # docs/model.md: negative, the frequency falls with mass


def test_every_study_shares_the_papers_stroke(machine: Machine) -> None:
    studies = paper.run_paper_studies(machine, stroke_points=3, mass_points=2,
                                      plan=paper.study_plan(machine, map_grid=(2, 2)), how=paper.StudyOptions("lumped"))
    for support in ("fixed-fixed", "fixed-floating"):
        assert studies.mass[support].stroke_m == PAPER_S
        assert studies.position[support].stroke_m == PAPER_S
        assert studies.surface[support].stroke_m == PAPER_S
        assert studies.stroke[support].strokes_m[0] == machine.stroke.min
        assert studies.stroke[support].strokes_m[-1] == machine.stroke.max


# ------------------------------------------------------------------------ mode kinds
# docs/model.md, "Modes and mode kinds": x translations axial; y translations and a screw's r_z
# lateral y; z translations and a screw's r_y lateral z; a screw's r_x torsion; table rotations
# table rocking. (A rotation about y bends a beam along x in its x-z plane: its points move in z.)
KINDS = {
    ("screw", "x"): "axial", ("screw", "y"): "lateral y", ("screw", "z"): "lateral z",
    ("screw", "rx"): "torsion", ("screw", "ry"): "lateral z", ("screw", "rz"): "lateral y",
    ("table", "x"): "axial", ("table", "y"): "lateral y", ("table", "z"): "lateral z",
    ("table", "rx"): "table rocking", ("table", "ry"): "table rocking", ("table", "rz"): "table rocking",
    # the servo's rotor turns with the drive train, as the screw does
    ("rotor", "x"): "axial", ("rotor", "rx"): "torsion", ("rotor", "ry"): "lateral z", ("rotor", "rz"): "lateral y",
}


@pytest.mark.parametrize("body_kind, component", sorted(KINDS))
def test_each_coordinate_is_the_kind_the_model_page_says(body_kind: str, component: str) -> None:
    assert kind_of_coordinate(body_kind, component) == KINDS[(body_kind, component)]
    assert KINDS[(body_kind, component)] in MODE_KINDS


def rod(tilt_y: float, tilt_z: float) -> Layout:
    """One screw-like rod along x on a spring at its centre: stiff in everything but the two tilts."""
    centre, d, length, mass = (0.5, 0.0, 0.0), 0.04, 1.0, 10.0
    inertia = (mass * d**2 / 8, mass * (d**2 / 16 + length**2 / 12), mass * (d**2 / 16 + length**2 / 12))
    part = Part("screw_rod", mass, centre, tuple(tuple(float(v) for v in row) for row in np.diag(inertia)),
                "cylinder_x", (d, length), (1, 1, 1, 1))
    k = (1e9, 1e9, 1e9, 1e9, tilt_y, tilt_z)
    return Layout("rod", 0.5, "none", (Body("screw_rod", "screw", centre, (part,)),),
                  (Bushing("spring", "segment", GROUND, "screw_rod", centre, k),),
                  LoadPoint("screw_rod", centre, (1.0, 0.0, 0.0)), None)


@pytest.mark.parametrize("path", ["multibody", "lumped"])
def test_a_rod_rocking_about_y_is_a_lateral_z_mode(path: str) -> None:
    """The lowest mode of a rod soft only in tilt about y is a rotation about y: its ends move
    along z, a bending in the x-z plane: "lateral z". Soft about z instead: "lateral y"."""
    about_y = analyse(rod(1e2, 1e6), path)
    assert abs(about_y.shape_of(0)[("screw_rod", "ry")]) > 0.99 * np.abs(about_y.modes.shapes[:, 0]).max()
    assert about_y.mode_info(0).kind == "lateral z"
    about_z = analyse(rod(1e6, 1e2), path)
    assert about_z.mode_info(0).kind == "lateral y"


def test_the_feed_axis_lowest_bending_modes_are_named_by_their_plane(machine: Machine) -> None:
    """On a refined screw the bending modes come in pairs, one per plane; each is named by
    the plane its screw points move in (translations and the tilts agree)."""
    result = analyse(build_layout(machine, 0.9, "fixed-fixed", segments=12), "lumped")
    checked = 0
    for j in range(8):
        info = result.mode_info(j)
        if info.kind not in ("lateral y", "lateral z"):
            continue
        shape = result.shape_of(j)
        y = sum(shape[(b, "y")] ** 2 for b, c in result.labels if c == "y" and b.startswith("screw"))
        z = sum(shape[(b, "z")] ** 2 for b, c in result.labels if c == "z" and b.startswith("screw"))
        assert info.kind == ("lateral y" if y > z else "lateral z"), (j, y, z)
        checked += 1
    assert checked >= 2


# ------------------------------------------------------------------------ errors name the field
def with_offset(ox: float, oy: float) -> dict:
    raw = machine_to_dict(reference_machine())
    raw["table"]["nut_offset"] = [ox, oy]
    return raw


@pytest.mark.parametrize("offset, field, bound", [((0.5, 0.0), "table.nut_offset[0]", "|x| <= 0.4 m"),
                                                  ((-0.41, 0.05), "table.nut_offset[0]", "|x| <= 0.4 m"),
                                                  ((0.0, 0.31), "table.nut_offset[1]", "|y| <= 0.3 m"),
                                                  ((0.0, -0.5), "table.nut_offset[1]", "|y| <= 0.3 m")])
def test_a_nut_off_the_table_names_the_coordinate_that_is_off(offset, field: str, bound: str) -> None:
    with pytest.raises(ConfigError) as info:
        machine_from_dict(with_offset(*offset))
    assert info.value.field == field and bound in str(info.value)


VECTORS = [("table", "size", 3), ("table", "nut_offset", 2)]


@fuzz(120)
@given(st.sampled_from(VECTORS), st.data())
def test_one_bad_element_of_a_vector_is_named_by_its_index(vector, data) -> None:
    """Spoil one element of a vector field, keep the others: the error names that element.

    The spoiled value is either not a number (the schema's rule) or a number that puts the
    geometry off the table (the consistency rule): both must name ``field[i]``."""
    section, key, n = vector
    raw = machine_to_dict(reference_machine())
    values = list(raw[section][key])
    i = data.draw(st.integers(0, n - 1))
    if key == "size":
        values[i] = data.draw(st.sampled_from([0.0, -0.1, math.nan, math.inf, "x", True, None, -1e9]))
    else:
        half = raw["table"]["size"][i] / 2
        values[i] = data.draw(st.one_of(st.sampled_from([math.nan, "x", None, math.inf]),
                                        st.floats(half * 1.001, 1e3), st.floats(-1e3, -half * 1.001)))
    raw[section][key] = values
    with pytest.raises(ConfigError) as info:
        machine_from_dict(raw)
    assert info.value.field == f"{section}.{key}[{i}]", (values, str(info.value))


def test_the_schema_is_the_machine_files_sections() -> None:
    """The fields the fuzzers and the spec vary are those of the reference machine file."""
    raw = machine_to_dict(reference_machine())
    assert {s: set(rules) for s, (_, rules) in SCHEMA.items()} == {s: set(v) for s, v in raw.items() if s != "name"}
