"""The lumped path: the paper's Lagrange model written out by hand (numpy only, no Pinocchio).

Coordinates: for each body i of the layout, q_i = (u_i, theta_i) = (ux, uy, uz, rx, ry, rz),
the small displacement of its centre of gravity c_i and its small rotation (world axes).

Kinetic energy (paper eq. 1-2), with parts fixed to a body merged by eq. 11-12:
    T = 1/2 sum_i ( m_i |u_i'|^2 + theta_i'^T I_i theta_i' ),
    m_i = sum_p m_p,   c_i = sum_p m_p c_p / m_i                         (eq. 11)
    I_i = sum_p [ I_p + m_p ( |d_p|^2 E - d_p d_p^T ) ],  d_p = c_p - c_i   (eq. 12)
so M = blockdiag(m_i E3, I_i).

Potential energy (paper eq. 3-5): a material point P of body i moves by
    u_P = u_i + theta_i x r = T_i(P) q_i,   T_i(P) = [[E, -[r]x], [0, E]],  r = P - c_i,
a spring between bodies a and b at P deflects by delta = T_b(P) q_b - T_a(P) q_a (the ground
has T = 0), the nut's axial row lead-coupled: delta_x += (p / 2 pi) delta_rx, and
    V = 1/2 sum_springs delta^T diag(k) delta   =>   K = sum D^T diag(k) D
with D the 6 x n matrix holding +T_b(P) in body b's columns and -T_a(P) in body a's.
"""

from __future__ import annotations

import numpy as np

from ..model.layout import GROUND, Body, Layout
from ..model.rigid import merge_mass, point_transfer, spring_frame_rotation

DOF_PER_BODY = 6


def merged_mass_properties(body: Body) -> tuple[float, np.ndarray, np.ndarray]:
    """(m, c, I about c) of a body and the parts fixed to it: eq. 11 and 12 of the paper."""
    parts = body.parts
    return merge_mass([p.mass for p in parts], [p.centre_world for p in parts],
                      [p.inertia_about_centre for p in parts])


def mass_matrix(layout: Layout) -> np.ndarray:
    """M = blockdiag(m_i E3, I_i) over the layout's bodies [kg, kg*m^2]."""
    n = DOF_PER_BODY * len(layout.bodies)
    m = np.zeros((n, n))
    for i, body in enumerate(layout.bodies):
        mass, _, inertia = merged_mass_properties(body)
        block = slice(DOF_PER_BODY * i, DOF_PER_BODY * (i + 1))
        m[block, block] = np.block([[mass * np.eye(3), np.zeros((3, 3))],
                                    [np.zeros((3, 3)), inertia]])
    return m


def body_centres(layout: Layout) -> dict[str, tuple[int, np.ndarray]]:
    """Body name -> (its index in the layout, its centre of gravity c_i [m])."""
    return {b.name: (i, merged_mass_properties(b)[1]) for i, b in enumerate(layout.bodies)}


def deflection_matrix(layout: Layout, centres, body_a: str, body_b: str, point,
                      lead: float = 0.0, rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """D (6 x n) with delta = D q for a spring from body_a to body_b at ``point``, in the axes
    of the spring frame at ``rpy`` (world when zero)."""
    d = np.zeros((6, DOF_PER_BODY * len(layout.bodies)))
    for name, sign in ((body_b, 1.0), (body_a, -1.0)):
        if name == GROUND:
            continue
        i, centre = centres[name]
        d[:, DOF_PER_BODY * i:DOF_PER_BODY * (i + 1)] += sign * point_transfer(centre, point)
    if any(rpy):
        d = spring_frame_rotation(rpy).T @ d
    if lead:
        d[0] += lead * d[3]
    return d


def deflection_matrices(layout: Layout) -> list[np.ndarray]:
    """D (6 x n) of every spring of the layout, in layout order (delta = D q)."""
    centres = body_centres(layout)
    return [deflection_matrix(layout, centres, b.body_a, b.body_b, b.point_world, b.lead, b.rpy)
            for b in layout.bushings]


def stiffness_matrix(layout: Layout) -> np.ndarray:
    """K = sum D^T diag(k) D over every spring of the layout [N/m, N, N*m/rad].

    D has non-zero 6 x 6 blocks only in the columns of the spring's two bodies, so each spring
    adds D_i^T diag(k) D_j to four 6 x 6 blocks of K (i, j its bodies).
    """
    centres = body_centres(layout)
    n = DOF_PER_BODY * len(layout.bodies)
    k_total = np.zeros((n, n))
    for b in layout.bushings:
        blocks = []
        for name, sign in ((b.body_b, 1.0), (b.body_a, -1.0)):
            if name == GROUND:
                continue
            i, centre = centres[name]
            t = sign * point_transfer(centre, b.point_world)
            if any(b.rpy):  # the spring frame's axes
                t = spring_frame_rotation(b.rpy).T @ t
            if b.lead:
                t[0] += b.lead * t[3]
            blocks.append((slice(DOF_PER_BODY * i, DOF_PER_BODY * (i + 1)), t))
        for rows, ti in blocks:
            for cols, tj in blocks:
                k_total[rows, cols] += ti.T @ np.diag(b.stiffness) @ tj
    return 0.5 * (k_total + k_total.T)


def load_vector(layout: Layout) -> np.ndarray:
    """Generalised force of a unit force along the load direction at the load point."""
    centres = body_centres(layout)
    d = deflection_matrix(layout, centres, GROUND, layout.load.body, layout.load.point_world)
    return np.asarray(layout.load.direction) @ d[:3]
