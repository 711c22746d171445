"""The lumped path's spring deflections D (delta = D q), held to docs/model.md's point motion.

``lumped.deflection_matrices`` is what the analysis reads for the springs' forces and the
viewer's energy shares, and no other test reached it (mutation run, docs/testing.md). Each D is
checked column by column against tests/springs.py (cross products on unit coordinates, B's
point motion minus A's, the axial row lead-coupled), on plain and refined screws, and against
the physical facts it stands for: a rigid translation deflects no spring between two bodies,
turning the screw at the nut feeds the nut by lead x angle, which end of a spring is called A
changes the deflection's sign and not the energy, and a spring joining a body to itself never
deflects.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bs_pin.engines import lumped
from bs_pin.model.layout import GROUND, Bushing, Layout, build_layout, dof_labels
from bs_pin.model.machine import Machine

from .. import springs

CASES = [(0.3, "fixed-fixed", 3), (0.9, "fixed-floating", 3), (0.75, "fixed-fixed", 9),
         (1.2, "fixed-floating", 4)]


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"s{c[0]}-{c[1]}-N{c[2]}")
def layout(request, machine: Machine) -> Layout:
    stroke, support, segments = request.param
    return build_layout(machine, stroke, support, segments=segments)


def test_each_spring_deflection_is_b_point_motion_minus_a(layout: Layout) -> None:
    labels = dof_labels(layout)
    ds = lumped.deflection_matrices(layout)
    assert len(ds) == len(layout.bushings)
    for d, spring in zip(ds, layout.bushings):
        assert d.shape == (6, len(labels))
        np.testing.assert_allclose(d, springs.deflection(layout, labels, spring), rtol=0, atol=1e-12,
                                   err_msg=spring.name)


def test_the_springs_energy_is_the_stiffness_matrix_quadratic_form(layout: Layout) -> None:
    """V = 1/2 sum delta^T diag(k) delta = 1/2 q^T K q for any q (K checked in test_physics)."""
    q = np.random.default_rng(7).standard_normal(6 * len(layout.bodies))
    energy = sum(float(np.sum(np.asarray(s.stiffness) * (d @ q) ** 2))
                 for s, d in zip(layout.bushings, lumped.deflection_matrices(layout)))
    assert energy == pytest.approx(float(q @ lumped.stiffness_matrix(layout) @ q), rel=1e-12)


def test_a_rigid_translation_deflects_no_spring_between_two_bodies(layout: Layout) -> None:
    q = np.tile([1e-3, -2e-3, 3e-3, 0.0, 0.0, 0.0], len(layout.bodies))
    for d, spring in zip(lumped.deflection_matrices(layout), layout.bushings):
        delta = d @ q
        if GROUND in (spring.body_a, spring.body_b):
            assert np.any(delta[:3] != 0), spring.name
        else:
            np.testing.assert_allclose(delta, 0.0, rtol=0, atol=1e-15, err_msg=spring.name)


def test_turning_the_screw_at_the_nut_feeds_the_nut_by_lead_times_angle(layout: Layout, machine: Machine) -> None:
    """The nut's screw body turned by theta about the screw axis through the nut point (so the
    point itself stays put), the table held: delta = (-(p / 2 pi) theta, 0, 0, -theta, 0, 0),
    the screw body being the nut spring's body A."""
    nut = next(s for s in layout.bushings if s.kind == "nut")
    assert nut.lead == pytest.approx(machine.screw.lead / (2 * math.pi), rel=1e-12)
    labels = dof_labels(layout)
    theta = 1e-3
    body = layout.body(nut.body_a)
    rotation = np.array([theta, 0.0, 0.0])
    # u_c = theta x (c - P): the point P of the body does not move
    u = np.cross(rotation, np.asarray(body.reference_world) - np.asarray(nut.point_world))
    q = np.zeros(len(labels))
    for c, v in zip(("x", "y", "z", "rx", "ry", "rz"), [*u, *rotation]):
        q[labels.index((body.name, c))] = v
    delta = lumped.deflection_matrices(layout)[list(layout.bushings).index(nut)] @ q
    np.testing.assert_allclose(delta, [-nut.lead * theta, 0, 0, -theta, 0, 0], rtol=0, atol=1e-15)


def _reversed(spring: Bushing) -> Bushing:
    return dataclasses.replace(spring, body_a=spring.body_b, body_b=spring.body_a)


def test_naming_the_other_end_a_flips_the_deflection_and_keeps_the_stiffness(layout: Layout) -> None:
    """Every spring with its ends swapped (the grounded ones then have the ground as B): each
    delta changes sign, K does not (the energy is quadratic in delta)."""
    swapped = dataclasses.replace(layout, bushings=tuple(_reversed(s) for s in layout.bushings))
    assert any(s.body_b == GROUND for s in swapped.bushings)
    for d, d_swapped in zip(lumped.deflection_matrices(layout), lumped.deflection_matrices(swapped)):
        np.testing.assert_allclose(d_swapped, -d, rtol=0, atol=1e-15)
    np.testing.assert_allclose(lumped.stiffness_matrix(swapped), lumped.stiffness_matrix(layout),
                               rtol=1e-13, atol=1e-6)
    labels = dof_labels(swapped)
    for d, spring in zip(lumped.deflection_matrices(swapped), swapped.bushings):
        np.testing.assert_allclose(d, springs.deflection(swapped, labels, spring), rtol=0, atol=1e-12)


def test_a_spring_joining_a_body_to_itself_never_deflects(layout: Layout) -> None:
    table = layout.body("table")
    loop = Bushing("loop", "guide", "table", "table", table.reference_world, (1e8,) * 6, lead=1e-3)
    looped = dataclasses.replace(layout, bushings=(*layout.bushings, loop))
    np.testing.assert_array_equal(lumped.deflection_matrices(looped)[-1], 0.0)
    np.testing.assert_allclose(lumped.stiffness_matrix(looped), lumped.stiffness_matrix(layout),
                               rtol=0, atol=1e-6)
