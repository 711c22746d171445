"""Rigid-body primitives every engine may share: geometry, not physics of the feed axis.

These are textbook identities (a cross-product matrix, the small-motion transfer of a rigid
body to one of its points, the parallel-axis theorem, solid-body inertias, circular sections).
The engines are independent derivations of the feed axis *from* them: sharing the primitives
lets each engine stay short without sharing a formula of the model they check each other on.

Units: m, kg, kg*m^2; rotations in rad. Every function is pure.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

__all__ = ["skew", "skew_batch", "point_transfer", "merge_mass", "cylinder_x_principal",
           "box_principal", "circular_section", "rotation_from_rpy", "spring_frame_rotation"]


def skew(r: Sequence[float] | np.ndarray) -> np.ndarray:
    """[r]x, the 3 x 3 matrix with [r]x v = r x v."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def skew_batch(r: np.ndarray) -> np.ndarray:
    """[r]x for every row of r (..., 3) -> (..., 3, 3)."""
    out = np.zeros(r.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -r[..., 2], r[..., 1]
    out[..., 1, 0], out[..., 1, 2] = r[..., 2], -r[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -r[..., 1], r[..., 0]
    return out


def point_transfer(reference: Sequence[float] | np.ndarray, point: Sequence[float] | np.ndarray) -> np.ndarray:
    r"""T(P), 6 x 6: the small motion (u_P, theta) of material point P of a rigid body from the
    motion (u_c, theta) of its reference point c (world axes):

    .. math:: u_P = u_c + \theta \times r = u_c - [r]_\times \theta,\qquad r = P - c.
    """
    t = np.eye(6)
    t[:3, 3:] = -skew(np.asarray(point, dtype=float) - np.asarray(reference, dtype=float))
    return t


def rotation_from_rpy(rpy: Sequence[float]) -> np.ndarray:
    r"""R, 3 x 3, of roll-pitch-yaw angles [rad], URDF's convention (fixed axes x, then y, then z):

    .. math:: R = R_z(y)\,R_y(p)\,R_x(r).
    """
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def spring_frame_rotation(rpy: Sequence[float]) -> np.ndarray:
    """R6 = blockdiag(R, R), 6 x 6, of a spring frame at ``rpy`` to world: a deflection
    (translation, rotation) in world axes is R6^T times it in the spring frame's axes."""
    r = rotation_from_rpy(rpy)
    out = np.zeros((6, 6))
    out[:3, :3] = out[3:, 3:] = r
    return out


def merge_mass(masses: Sequence[float], centres: Sequence[Sequence[float]],
               inertias: Sequence[np.ndarray]) -> tuple[float, np.ndarray, np.ndarray]:
    r"""(m, c, I_c) of rigidly joined solids (parallel-axis theorem).

    .. math:: m = \sum m_p,\quad c = \sum m_p c_p / m,\quad
              I_c = \sum I_p + m_p (|d_p|^2 E - d_p d_p^T),\ d_p = c_p - c

    Args:
        masses: [kg] of each solid.
        centres: [m] each solid's centre of gravity, world frame.
        inertias: [kg*m^2] each solid's 3 x 3 inertia about its own centre, world axes.
    """
    mass = float(sum(masses))
    centre = sum(m * np.asarray(c, dtype=float) for m, c in zip(masses, centres)) / mass
    inertia = np.zeros((3, 3))
    for m, c, i in zip(masses, centres, inertias):
        d = np.asarray(c, dtype=float) - centre
        inertia += np.asarray(i, dtype=float) + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, centre, inertia


def cylinder_x_principal(mass, diameter, length) -> tuple:
    """Solid cylinder along x about its centre [kg*m^2]: Ixx = m d^2/8, Iyy = Izz = m(d^2/16 + l^2/12).

    Arguments may be arrays (one value per configuration).
    """
    axial = mass * diameter**2 / 8.0
    transverse = mass * (diameter**2 / 16.0 + length**2 / 12.0)
    return axial, transverse, transverse


def box_principal(mass, lx, ly, lz) -> tuple:
    """Solid box about its centre [kg*m^2]: Ixx = m(ly^2 + lz^2)/12, and cyclically."""
    return mass * (ly**2 + lz**2) / 12.0, mass * (lx**2 + lz**2) / 12.0, mass * (lx**2 + ly**2) / 12.0


def circular_section(diameter: float) -> tuple[float, float, float]:
    """Solid circle of diameter d [m]: (A, I, J) = (pi d^2/4, pi d^4/64, 2 I) [m^2, m^4, m^4]."""
    second_moment = math.pi * diameter**4 / 64.0
    return math.pi * diameter**2 / 4.0, second_moment, 2.0 * second_moment
