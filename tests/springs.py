"""The springs' kinematics and energies written from docs/model.md's definitions, for the tests.

A third statement of "a material point P of a rigid body moves by u + theta x (P - c)" and of
the bushing's deflection and energy, written with cross products on unit coordinate vectors
rather than with transfer matrices, and evaluated in whatever coordinate order an engine
reports (its labels). The engines' M and K, the viewer's strain energies and the static
stiffness are checked against it. It reads a layout's geometry and stiffnesses as data; the
layout itself is checked against docs/model.md in ``test_layout_spec.py``.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from bs_pin.model.layout import Bushing, Layout

Label = tuple[str, str]
COMPONENTS = ("x", "y", "z", "rx", "ry", "rz")


def point_motion(layout: Layout, labels: Sequence[Label], q: np.ndarray, body: str,
                 point: Sequence[float]) -> np.ndarray:
    """(u_P, theta) of the material point P of ``body`` for coordinates q (zero for the ground)."""
    if body == "world":
        return np.zeros(6)
    index = {label: i for i, label in enumerate(labels)}
    u = np.array([q[index[(body, c)]] for c in ("x", "y", "z")])
    theta = np.array([q[index[(body, c)]] for c in ("rx", "ry", "rz")])
    r = np.asarray(point, dtype=float) - np.asarray(layout.body(body).reference_world, dtype=float)
    return np.concatenate([u + np.cross(theta, r), theta])


def deflection(layout: Layout, labels: Sequence[Label], spring: Bushing) -> np.ndarray:
    """D (6 x n): the spring's deflection delta = D q, B's point motion minus A's, the axial row
    lead-coupled (delta_x + lead delta_rx). Column by column: D's column j is delta for the unit
    coordinate j (only the two bodies' coordinates move the spring)."""
    n = len(labels)
    d = np.zeros((6, n))
    for j, (body, _) in enumerate(labels):
        if body not in (spring.body_a, spring.body_b):
            continue
        q = np.zeros(n)
        q[j] = 1.0
        delta = (point_motion(layout, labels, q, spring.body_b, spring.point_world)
                 - point_motion(layout, labels, q, spring.body_a, spring.point_world))
        delta[0] += spring.lead * delta[3]
        d[:, j] = delta
    return d


def stiffness_matrix(layout: Layout, labels: Sequence[Label]) -> np.ndarray:
    """K with q^T K q = sum over springs of delta^T diag(k) delta."""
    return sum(d.T @ np.diag(s.stiffness) @ d
               for s in layout.bushings for d in [deflection(layout, labels, s)])


def mass_matrix(layout: Layout, labels: Sequence[Label]) -> np.ndarray:
    """M with q'^T M q' = sum over every part of m |v_part|^2 + w^T I_part w (its own centre's
    velocity and the body's angular velocity): the kinetic energy, part by part, with no
    parallel-axis formula."""
    n = len(labels)
    m = np.zeros((n, n))
    for body in layout.bodies:
        for part in body.parts:
            t = np.zeros((6, n))
            for j in range(n):
                q = np.zeros(n)
                q[j] = 1.0
                t[:, j] = point_motion(layout, labels, q, body.name, part.centre_world)
            inertia = np.zeros((6, 6))
            inertia[:3, :3] = part.mass * np.eye(3)
            inertia[3:, 3:] = np.asarray(part.inertia_about_centre)
            m += t.T @ inertia @ t
    return m


def load_vector(layout: Layout, labels: Sequence[Label]) -> np.ndarray:
    """g with g . q = the work of the unit load: direction . u(load point)."""
    n = len(labels)
    g = np.zeros(n)
    for j in range(n):
        q = np.zeros(n)
        q[j] = 1.0
        g[j] = np.dot(layout.load.direction,
                      point_motion(layout, labels, q, layout.load.body, layout.load.point_world)[:3])
    return g


def strain_energies(layout: Layout, labels: Sequence[Label], q: np.ndarray) -> dict[str, float]:
    """1/2 delta^T diag(k) delta of every spring at coordinates q [J]."""
    return {s.name: 0.5 * float(np.sum(np.asarray(s.stiffness) * (deflection(layout, labels, s) @ q) ** 2))
            for s in layout.bushings}


def ground_reactions(layout: Layout, labels: Sequence[Label], q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Total force and moment about the origin that the grounded springs exert on the machine at
    coordinates q: each spring's force on its body B is -k o delta (linear part at its point,
    angular part a couple)."""
    force, moment = np.zeros(3), np.zeros(3)
    for s in layout.bushings:
        if s.body_a != "world":
            continue
        f = -np.asarray(s.stiffness) * (deflection(layout, labels, s) @ q)
        couple = f[3:] + s.lead * f[0] * np.array([1.0, 0.0, 0.0])  # the lead row's work on theta_x
        force += f[:3]
        moment += np.cross(np.asarray(s.point_world), f[:3]) + couple
    return force, moment


def static_stiffness_bounds(layout: Layout) -> tuple[float, float]:
    """(lower, upper) [N/m] bounds of the static stiffness along the load, from the springs alone.

    Upper (parallel, kinematic): k = min over u with g.u = 1 of u^T K u, so any such u bounds it;
    the rigid translations by 1 m along x of the table with a run of screw bodies around the
    nut (or of the table alone) are such u, each giving the x stiffness of the springs it cuts.

    Lower (series, complementary energy): the compliance is at most sum f^2 / k over any spring
    forces f that balance the load; the forces here take the load one way only: the nut's axial
    row, the screw to the left of the nut (axial and torsion), bearing 1 and the coupling, with the
    guide blocks (y, z) holding the table's moments. Asserted to balance (the path is admissible).
    """
    labels = [(b.name, c) for b in layout.bodies for c in COMPONENTS]
    ds = [deflection(layout, labels, s) for s in layout.bushings]
    screw = [b.name for b in layout.bodies if b.kind == "screw"]
    nut = screw.index("screw_nut")
    sets = [{layout.load.body}] + [{layout.load.body, *screw[i:j + 1]}
                                   for i in range(nut + 1) for j in range(nut, len(screw))]

    def translation_energy(moving: set[str]) -> float:  # q^T K q, the set moved 1 m along x
        q = np.array([1.0 if body in moving and c == "x" else 0.0 for body, c in labels])
        return sum(float(np.sum(np.asarray(s.stiffness) * (d @ q) ** 2)) for s, d in zip(layout.bushings, ds))

    upper = min(translation_energy(moving) for moving in sets)

    left = set(screw[:nut + 1])
    columns = []
    for s, d in zip(layout.bushings, ds):
        if s.kind == "nut":
            used = [0]
        elif s.kind == "segment" and {s.body_a, s.body_b} <= left:
            used = [0, 3]
        elif s.name == "bearing_1":
            used = [0]
        elif s.kind == "coupling":
            used = [3]
        elif s.kind == "guide":
            used = [1, 2]
        else:
            used = []
        columns += [d[c] * np.sqrt(s.stiffness[c]) for c in used if s.stiffness[c] > 0]
    a = np.array(columns).T  # sum_c D_c^T f_c = g with f_c = sqrt(k_c) y_c
    g = load_vector(layout, labels)
    y = np.linalg.lstsq(a, g, rcond=None)[0]
    assert np.linalg.norm(a @ y - g) < 1e-9 * np.linalg.norm(g), "the series load path does not balance the load"
    return 1.0 / float(y @ y), upper
