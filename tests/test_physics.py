"""Physics that must hold whatever the implementation: analytic limits and metamorphic laws."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from bs_pin.solvers.analysis import analyse, analyse_system, build_system, multibody_system
from bs_pin.model.layout import (
    GROUND,
    Body,
    Bushing,
    Layout,
    LoadPoint,
    Part,
    Workpiece,
    box_inertia,
    build_layout,
    cylinder_x_inertia,
)
from bs_pin.model.machine import SUPPORTS, Machine

from . import springs
from .conftest import scale_masses, scale_stiffnesses

PATHS = ("multibody", "lumped")


def single_body_layout(mass: float, inertia: tuple[float, float, float],
                       k: tuple[float, ...], offset=(0.0, 0.0, 0.0)) -> Layout:
    """One box on one bushing to the ground at its centre (+ offset)."""
    centre = (0.3, -0.2, 0.5)
    part = Part("block", mass, centre, tuple(tuple(float(v) for v in row) for row in np.diag(inertia)),
                "box", (0.1, 0.1, 0.1), (1, 0, 0, 1))
    point = tuple(c + o for c, o in zip(centre, offset))
    return Layout("single", 0.0, "none", (Body("block", "table", centre, (part,)),),
                  (Bushing("spring", "bushing", GROUND, "block", point, k),),
                  LoadPoint("block", centre, (1.0, 0.0, 0.0)), None)


@pytest.mark.parametrize("path", PATHS)
def test_single_spring_mass_gives_textbook_frequencies(path: str) -> None:
    m, inertia = 12.0, (0.3, 0.5, 0.7)
    k = (3.0e6, 5.0e6, 7.0e6, 1.1e3, 1.3e3, 1.7e3)
    result = analyse(single_body_layout(m, inertia, k), path)
    expected = sorted([math.sqrt(kk / m) / (2 * math.pi) for kk in k[:3]]
                      + [math.sqrt(kk / i) / (2 * math.pi) for kk, i in zip(k[3:], inertia)])
    np.testing.assert_allclose(result.modes.frequencies_hz, expected, rtol=1e-12)
    assert result.static_axial_stiffness_n_per_m == pytest.approx(k[0], rel=1e-12)
    assert result.modes.frequencies_hz[result.feed_mode] == pytest.approx(math.sqrt(k[0] / m) / (2 * math.pi))


@pytest.mark.parametrize("path", PATHS)
def test_offset_spring_couples_translation_and_rotation(path: str) -> None:
    """A spring k_x at lever arm r_z below the centre: K = k [[1, -r], [-r, r^2]] in (ux, ry)... ."""
    k, r = 2.0e6, 0.25
    layout = single_body_layout(5.0, (0.1, 0.2, 0.3), (k, 1e6, 1e6, 1e3, 1e3, 1e3), (0.0, 0.0, -r))
    stiffness = build_system(layout, path).stiffness
    # delta_x = ux + ry * r_z with r_z = -r  (theta x r: (theta_y r_z) along x)
    assert stiffness[0, 0] == pytest.approx(k)
    assert stiffness[0, 4] == pytest.approx(-k * r)
    assert stiffness[4, 4] == pytest.approx(1e3 + k * r * r)


@pytest.mark.parametrize("path", PATHS)
def test_free_direction_is_a_rigid_mode_not_nan(path: str) -> None:
    layout = single_body_layout(2.0, (0.1, 0.1, 0.1), (1e6, 0.0, 1e6, 1e3, 1e3, 1e3))
    result = analyse(layout, path)
    assert np.all(np.isfinite(result.modes.frequencies_hz))
    assert result.modes.rigid.sum() == 1 and result.modes.frequencies_hz[0] == 0.0
    assert result.mode_info(0).kind == "lateral y"


@pytest.mark.parametrize("alpha", [0.01, 4.0, 250.0])
@pytest.mark.parametrize("support", SUPPORTS)
def test_stiffness_scaling_scales_frequencies_by_sqrt_alpha(machine: Machine, alpha: float, support: str) -> None:
    wp = Workpiece(20.0, (0.1, -0.05), 0.15)
    base = analyse(build_layout(machine, 0.6, support, wp))
    scaled = analyse(build_layout(scale_stiffnesses(machine, alpha), 0.6, support, wp))
    np.testing.assert_allclose(scaled.modes.frequencies_hz, base.modes.frequencies_hz * math.sqrt(alpha), rtol=1e-9)
    assert scaled.static_axial_stiffness_n_per_m == pytest.approx(alpha * base.static_axial_stiffness_n_per_m, rel=1e-10)


@pytest.mark.parametrize("beta", [0.05, 3.0, 90.0])
@pytest.mark.parametrize("support", SUPPORTS)
def test_mass_scaling_divides_frequencies_by_sqrt_beta(machine: Machine, beta: float, support: str) -> None:
    base = analyse(build_layout(machine, 1.1, support, Workpiece(machine.workpiece.mass, (0.2, 0.1), 0.15)))
    heavy = scale_masses(machine, beta)
    scaled = analyse(build_layout(heavy, 1.1, support, Workpiece(heavy.workpiece.mass, (0.2, 0.1), 0.15)))
    np.testing.assert_allclose(scaled.modes.frequencies_hz, base.modes.frequencies_hz / math.sqrt(beta), rtol=1e-9)
    assert scaled.static_axial_stiffness_n_per_m == pytest.approx(base.static_axial_stiffness_n_per_m, rel=1e-10)


# ------------------------------------------------------------- series-spring formula
def axial_only(m: Machine, rigid_bearings: bool = False) -> Machine:
    """Every stiffness off the axial path made very large (radial, tilt, torsion, coupling, guides)."""
    big = 1e8  # relative to the reference values
    nut = dataclasses.replace(m.nut, radial=m.nut.radial * big, tilt=m.nut.tilt * big)
    bearing = dataclasses.replace(m.bearing, radial=m.bearing.radial * big, tilt=m.bearing.tilt * big,
                                  axial=m.bearing.axial * (big if rigid_bearings else 1.0))
    screw = dataclasses.replace(m.screw, shear_modulus=m.screw.shear_modulus * big)
    return dataclasses.replace(
        m, nut=nut, bearing=bearing, screw=screw,
        coupling=dataclasses.replace(m.coupling, torsion=m.coupling.torsion * big),
        guides=dataclasses.replace(m.guides, normal=m.guides.normal * big, lateral=m.guides.lateral * big))


def series(*k: float) -> float:
    return 1.0 / sum(1.0 / v for v in k)


# The off-axis springs are 1e8 times stiffer, not infinite: the network formula is met to
# 6e-10 .. 3.6e-9 (measured, both paths, every stroke and support); 1e-8 is a few times that.
NETWORK = 1e-8


@pytest.mark.parametrize("stroke", [0.2, 0.55, 0.9, 1.3])
@pytest.mark.parametrize("support", SUPPORTS)
def test_axial_stiffness_tends_to_spring_network(machine: Machine, stroke: float, support: str) -> None:
    m = axial_only(machine)
    ea = m.screw.youngs_modulus * math.pi * m.screw.diameter**2 / 4
    l1 = stroke - m.nut.length / 2
    l2 = m.screw.span - stroke - m.nut.length / 2
    left = series(ea / l1, m.bearing.axial)
    right = series(ea / l2, m.bearing.axial) if support == "fixed-fixed" else 0.0
    expected = series(m.nut.axial, left + right)
    for path in PATHS:
        got = analyse(build_layout(m, stroke, support), path).static_axial_stiffness_n_per_m
        assert got == pytest.approx(expected, rel=NETWORK), path


@pytest.mark.parametrize("support", SUPPORTS)
def test_rigid_bearings_give_the_catalogue_rigidity(machine: Machine, support: str) -> None:
    m = axial_only(machine, rigid_bearings=True)
    stroke = 0.8
    ea = m.screw.youngs_modulus * math.pi * m.screw.diameter**2 / 4
    l1 = stroke - m.nut.length / 2
    l2 = m.screw.span - stroke - m.nut.length / 2
    screw = ea * (l1 + l2) / (l1 * l2) if support == "fixed-fixed" else ea / l1
    got = analyse(build_layout(m, stroke, support)).static_axial_stiffness_n_per_m
    assert got == pytest.approx(series(m.nut.axial, screw), rel=NETWORK)


# ------------------------------------------------------------------- mass properties
def test_layout_inertias_match_pinocchio_formulas() -> None:
    """Cylinder along x = Pinocchio's z-cylinder with axes relabelled; box = FromBox."""
    m, d, length = 3.2, 0.04, 0.7
    cyl_z = pin.Inertia.FromCylinder(m, d / 2, length).inertia
    np.testing.assert_allclose(cylinder_x_inertia(m, d, length), np.diag(np.diag(cyl_z)[[2, 0, 1]]), rtol=1e-14)
    np.testing.assert_allclose(box_inertia(m, 0.8, 0.6, 0.12), pin.Inertia.FromBox(m, 0.8, 0.6, 0.12).inertia,
                               rtol=1e-14)


def test_workpiece_moves_the_centre_of_gravity_and_adds_its_mass(machine: Machine) -> None:
    wp = Workpiece(40.0, (0.2, -0.1), 0.15)
    layout = build_layout(machine, 0.9, "fixed-fixed", wp)
    table = layout.body("table")
    t = machine.table
    centre = np.array([0.9 - t.nut_offset[0], -t.nut_offset[1], t.cog_height])
    wp_centre = centre + [0.2, -0.1, t.size[2] / 2 + 0.075]
    expected = (t.mass * centre + 40.0 * wp_centre) / (t.mass + 40.0)
    np.testing.assert_allclose(table.reference_world, expected, rtol=1e-14)
    system = build_system(layout, "multibody")
    index = system.labels.index(("table", "x"))
    assert system.mass[index, index] == pytest.approx(t.mass + 40.0, rel=1e-14)
    # About the moving centre of gravity there is no translation-rotation coupling.
    block = system.mass[index:index + 6, index:index + 6]
    np.testing.assert_allclose(block[:3, 3:], 0.0, atol=1e-12)


def test_fixed_floating_drops_only_the_axial_stiffness_of_bearing_2(machine: Machine) -> None:
    ff = {b.name: b for b in build_layout(machine, 0.7, "fixed-fixed").bushings}
    fl = {b.name: b for b in build_layout(machine, 0.7, "fixed-floating").bushings}
    assert fl["bearing_2"].stiffness == (0.0,) + ff["bearing_2"].stiffness[1:]
    assert all(ff[n] == fl[n] for n in ff if n != "bearing_2")


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("support, workpiece, segments", [
    ("fixed-floating", None, 3), ("fixed-fixed", Workpiece(40.0, (0.2, -0.1), 0.15), 3),
    ("fixed-fixed", Workpiece(15.6, (-0.25, 0.15), 0.15), 7)])
def test_under_the_static_load_the_ground_holds_the_machine(machine: Machine, path: str, support: str,
                                                            workpiece: Workpiece | None, segments: int) -> None:
    """Solve K u = g for 1 kN along x at the table's (moving) centre of gravity, then take the
    forces of the grounded springs at u from their own deflections (tests/springs.py): they
    balance the load in force and moment (global equilibrium, which a K that is not the springs'
    would break), and the static stiffness is the load over the displacement along it there."""
    layout = build_layout(machine, 0.9, support, workpiece, segments)
    system = build_system(layout, path)
    u = np.linalg.solve(system.stiffness, 1000.0 * system.load)
    force, moment = springs.ground_reactions(layout, system.labels, u)
    load_point = np.asarray(layout.load.point_world)
    np.testing.assert_allclose(force, [-1000.0, 0.0, 0.0], rtol=0, atol=1e-9 * 1000.0)
    np.testing.assert_allclose(moment, -np.cross(load_point, [1000.0, 0.0, 0.0]), rtol=0, atol=1e-9 * 1000.0)
    along = springs.point_motion(layout, system.labels, u, "table", load_point)[0]
    assert analyse_system(system).static_axial_stiffness_n_per_m == pytest.approx(1000.0 / along, rel=1e-10)


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("support, workpiece, segments", [
    ("fixed-fixed", Workpiece(60.0, (0.1, 0.1), 0.15), 3), ("fixed-floating", None, 3),
    ("fixed-floating", Workpiece(30.0, (-0.2, -0.1), 0.1), 6)])
def test_matrices_are_the_kinetic_and_strain_energy_of_the_parts_and_springs(
        machine: Machine, path: str, support: str, workpiece: Workpiece | None, segments: int) -> None:
    """M and K of each engine, in its own coordinate order, are the quadratic forms of the kinetic
    energy (part by part, no parallel-axis formula) and of the springs' strain energy written from
    docs/model.md's definitions in tests/springs.py; g is the work of the unit load. Both definite."""
    layout = build_layout(machine, 0.4, support, workpiece, segments)
    s = build_system(layout, path)
    mass, stiffness = springs.mass_matrix(layout, s.labels), springs.stiffness_matrix(layout, s.labels)
    np.testing.assert_allclose(s.mass, mass, rtol=0, atol=1e-12 * np.abs(mass).max())
    np.testing.assert_allclose(s.stiffness, stiffness, rtol=0, atol=1e-12 * np.abs(stiffness).max())
    np.testing.assert_allclose(s.load, springs.load_vector(layout, s.labels), rtol=0, atol=1e-12)
    assert np.linalg.eigvalsh(s.mass).min() > 0 and np.linalg.eigvalsh(s.stiffness).min() > 0


def test_mode_shapes_are_mass_normalised(machine: Machine) -> None:
    result = analyse(build_layout(machine, 0.9, "fixed-fixed"))
    phi, m, k = result.modes.shapes, result.system.mass, result.system.stiffness
    np.testing.assert_allclose(phi.T @ m @ phi, np.eye(len(phi)), atol=1e-9)
    omega = 2 * np.pi * result.modes.frequencies_hz
    np.testing.assert_allclose(phi.T @ k @ phi, np.diag(omega**2), rtol=1e-8, atol=1e-6 * omega.max() ** 2)


@pytest.mark.parametrize("path", PATHS)
def test_load_along_a_free_direction_has_zero_static_stiffness(path: str) -> None:
    layout = single_body_layout(2.0, (0.1, 0.1, 0.1), (0.0, 1e6, 1e6, 1e3, 1e3, 1e3))
    result = analyse(layout, path)
    assert result.static_axial_stiffness_n_per_m == 0.0
    assert result.modes.rigid[0] and result.mode_info(0).kind == "axial"


PRISMATIC_URDF = """<robot name="slider" xmlns:bs_pin="https://github.com/bs-pin/bs_pin/urdf">
  <link name="base"/>
  <link name="carriage"><inertial><mass value="2.5"/>
    <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="carriage"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <bs_pin:bushing name="spring" body_a="world" body_b="carriage">
    <bs_pin:point xyz="0 0 0"/><bs_pin:stiffness translational="4e5 0 0" rotational="0 0 0"/>
  </bs_pin:bushing>
  <bs_pin:load body="carriage" xyz="0 0 0" direction="1 0 0"/>
</robot>"""


def test_one_dof_urdf_without_a_world_link_is_a_spring_mass() -> None:
    """A single prismatic joint (nv = 1) grounded through the reserved name 'world'."""
    result = analyse_system(multibody_system(PRISMATIC_URDF))
    assert result.modes.frequencies_hz == pytest.approx([math.sqrt(4e5 / 2.5) / (2 * math.pi)], rel=1e-12)
    assert result.static_axial_stiffness_n_per_m == pytest.approx(4e5, rel=1e-12)
