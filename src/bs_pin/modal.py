"""(M, K) -> modes, feed mode, static stiffness, mode kinds. Pure functions over arrays.

Modes solve the generalised symmetric eigenproblem K phi = omega^2 M phi with phi mass-
normalised (phi^T M phi = 1); f = omega / 2 pi [Hz], ascending. An eigenvalue below
``RIGID_TOL`` (1e-12) x the largest one is a rigid-body (free) mode: reported as 0 Hz and flagged,
never as NaN or as a tiny imaginary frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .errors import ModelError

RIGID_TOL = 1e-12  # eigenvalue / largest eigenvalue below which a mode counts as rigid: below
# it an eigenvalue is within a few hundred round-offs (eps * lambda_max) of zero


@dataclass(frozen=True)
class Modes:
    """Natural frequencies [Hz] ascending, mass-normalised shapes (columns), rigid-mode flags."""

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    rigid: np.ndarray


def check_mass_matrix(m: np.ndarray) -> None:
    """M must be finite, symmetric and positive definite."""
    if not np.all(np.isfinite(m)):
        raise ModelError("mass matrix has non-finite entries: a machine value is too large (or small) "
                         "to compute with in double precision")
    if not np.allclose(m, m.T, rtol=1e-12, atol=1e-12 * np.abs(m).max()):
        raise ModelError("mass matrix is not symmetric")
    try:
        np.linalg.cholesky(m)
    except np.linalg.LinAlgError:
        raise ModelError("mass matrix is not positive definite: a coordinate has no inertia") from None


def solve_modes(m: np.ndarray, k: np.ndarray) -> Modes:
    """All modes of (M, K)."""
    check_mass_matrix(m)
    if not np.all(np.isfinite(k)):
        raise ModelError("stiffness matrix has non-finite entries: a machine value is too large (or "
                         "small) to compute with in double precision")
    eigenvalues, shapes = scipy.linalg.eigh(k, m)
    scale = max(float(np.abs(eigenvalues).max()), np.finfo(float).tiny)
    rigid = eigenvalues <= RIGID_TOL * scale
    if np.any(eigenvalues < -1e-8 * scale):
        raise ModelError("stiffness matrix is not positive semidefinite (a negative stiffness?)")
    omega_squared = np.where(rigid, 0.0, eigenvalues)
    return Modes(np.sqrt(omega_squared) / (2.0 * np.pi), shapes, rigid)


def feed_mode_index(modes: Modes, load: np.ndarray) -> int:
    """The mode with the largest |load . phi| (the table's x motion for the feed axis)."""
    return int(np.argmax(np.abs(load @ modes.shapes)))


def static_compliance(k: np.ndarray, load: np.ndarray) -> float:
    """Displacement along the load per unit load [m/N]: g^T u with K u = g.

    K positive definite: a Cholesky solve. K singular (a free direction): the load is split on
    K's eigenvectors; a load with a share along a free direction has infinite compliance.
    """
    try:
        return float(load @ scipy.linalg.cho_solve(scipy.linalg.cho_factor(k), load))
    except np.linalg.LinAlgError:
        pass
    eigenvalues, vectors = np.linalg.eigh(k)
    free = eigenvalues <= RIGID_TOL * max(float(np.abs(eigenvalues).max()), np.finfo(float).tiny)
    shares = vectors.T @ load
    if np.any(np.abs(shares[free]) > 1e-9 * np.linalg.norm(load)):
        return math.inf
    return float(np.sum(shares[~free] ** 2 / eigenvalues[~free]))


def static_stiffness(k: np.ndarray, load: np.ndarray) -> float:
    """Static stiffness along the load [N/m] = 1 / compliance (0 along a free direction)."""
    if not np.any(load):
        raise ModelError("the static load does no work on any coordinate (zero load vector): "
                         "there is no stiffness along it")
    compliance = static_compliance(k, load)
    return 0.0 if math.isinf(compliance) else 1.0 / compliance


def energy_fractions(m: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """Modal kinetic-energy fraction of each coordinate: phi_i (M phi)_i / (phi^T M phi)."""
    per_dof = shape * (m @ shape)
    return per_dof / per_dof.sum()


MODE_KINDS = ("axial", "lateral y", "lateral z", "torsion", "table rocking")


def kind_of_coordinate(body_kind: str, component: str) -> str:
    """Which kind of motion a coordinate stands for (a screw's tilt about y bends it in z)."""
    if component in ("x", "y", "z"):
        return {"x": "axial", "y": "lateral y", "z": "lateral z"}[component]
    if body_kind == "screw":
        return {"rx": "torsion", "ry": "lateral z", "rz": "lateral y"}[component]
    return "table rocking"


def classify(fractions: np.ndarray, labels: list[tuple[str, str]],
             body_kinds: dict[str, str]) -> tuple[str, dict[str, float], dict[str, float]]:
    """(kind, energy fraction per kind, energy fraction per body) of one mode."""
    by_kind = {kind: 0.0 for kind in MODE_KINDS}
    by_body: dict[str, float] = {}
    for fraction, (body, comp) in zip(fractions, labels):
        by_kind[kind_of_coordinate(body_kinds.get(body, "table"), comp)] += float(fraction)
        by_body[body] = by_body.get(body, 0.0) + float(fraction)
    return max(by_kind, key=lambda kind: by_kind[kind]), by_kind, by_body
