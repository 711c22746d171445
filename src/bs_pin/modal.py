"""(M, K) -> modes, feed mode, static stiffness, mode kinds. Pure functions over arrays.

Modes solve the generalised symmetric eigenproblem K phi = omega^2 M phi with phi mass-
normalised (phi^T M phi = 1); f = omega / 2 pi [Hz], ascending. An eigenvalue below
``RIGID_TOL`` (1e-12) x the largest one is a rigid-body (free) mode: reported as 0 Hz and flagged,
never as NaN or as a tiny imaginary frequency.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from .errors import ModelError

RIGID_TOL = 1e-12  # eigenvalue / largest eigenvalue below which a mode counts as rigid: below
# it an eigenvalue is within a few hundred round-offs (eps * lambda_max) of zero

Label = tuple[str, str]  # (body, component) of one coordinate


@dataclass(frozen=True)
class System:
    """What every engine builds: mass matrix M [kg, kg*m^2], stiffness matrix K [N/m, N,
    N*m/rad], the generalised force g of the unit static load, and the coordinate labels
    (body, component), in the engine's own coordinate order.

    Every observable is defined from these: the feed mode is the mode with the largest
    |g . phi|, the static stiffness along the load is 1 / (g^T K^-1 g). ``load`` is None for a
    URDF without a ``bs_pin:load`` element: the modes are there, those two are not.
    """

    mass: np.ndarray
    stiffness: np.ndarray
    load: np.ndarray | None
    labels: list[Label]

    def permuted_to(self, labels: Sequence[Label]) -> "System":
        """The same system with its coordinates reordered to ``labels``."""
        index = {label: i for i, label in enumerate(self.labels)}
        p = np.array([index[label] for label in labels])
        return System(self.mass[np.ix_(p, p)], self.stiffness[np.ix_(p, p)],
                      None if self.load is None else self.load[p], list(labels))


def rigid_mask(eigenvalues: np.ndarray) -> np.ndarray:
    """Which eigenvalues (last axis: one spectrum; leading axes: a batch) are rigid-body modes:
    lambda <= RIGID_TOL x the spectrum's largest |lambda|."""
    scale = np.maximum(np.abs(eigenvalues).max(axis=-1, keepdims=True), np.finfo(float).tiny)
    return eigenvalues <= RIGID_TOL * scale


def frequencies_from_eigenvalues(eigenvalues: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(f [Hz], rigid flags) of eigenvalues omega^2 [rad^2/s^2]: f = sqrt(omega^2) / 2 pi, and
    exactly 0 Hz for a rigid-body mode (never NaN or an imaginary frequency)."""
    rigid = rigid_mask(eigenvalues)
    return np.sqrt(np.where(rigid, 0.0, eigenvalues)) / (2.0 * np.pi), rigid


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
    try:
        eigenvalues, shapes = scipy.linalg.eigh(k, m)
    except (np.linalg.LinAlgError, ValueError):
        raise ModelError("the eigenproblem (K, M) cannot be solved in double precision: a mass, inertia "
                         "or stiffness is too small or too large beside the others") from None
    scale = max(float(np.abs(eigenvalues).max()), np.finfo(float).tiny)
    if np.any(eigenvalues < -1e-8 * scale):
        raise ModelError("stiffness matrix is not positive semidefinite (a negative stiffness?)")
    frequencies, rigid = frequencies_from_eigenvalues(eigenvalues)
    return Modes(frequencies, shapes, rigid)


def clusters(values: np.ndarray, rtol: float) -> list[list[int]]:
    """Runs of consecutive (ascending) values each within ``rtol`` (relative) of the next:
    nearly repeated frequencies or eigenvalues, whose shapes a solver may mix at will."""
    values = np.asarray(values, dtype=float)
    if not len(values):
        return []
    tied = np.diff(values) <= rtol * np.maximum(np.abs(values[1:]), 1e-300)
    groups = [[0]]
    for j, together in enumerate(tied, start=1):
        if together:
            groups[-1].append(j)
        else:
            groups.append([j])
    return groups


CANONICAL_SEED = 20261219  # the fixed probe vectors of canonical_shapes


def canonical_shapes(frequencies_hz: np.ndarray, shapes: np.ndarray, mass: np.ndarray,
                     rtol: float = 1e-6) -> np.ndarray:
    """Mass-normalised shapes with a basis that does not depend on the eigensolver's last bits.

    LAPACK returns each shape with an arbitrary sign, and any orthonormal basis of a (nearly)
    repeated eigenspace: which one depends on the CPU's kernels. Each cluster of frequencies
    (``clusters`` with ``rtol``) is replaced by the Gram-Schmidt orthonormalisation (in the M
    inner product) of the projections P R of fixed pseudo-random vectors R on its span,
    P = V V^T M: P R and so the new basis depend on the subspace alone, and a single shape gets
    the sign that makes phi^T M r > 0."""
    out = np.array(shapes, dtype=float, copy=True)
    probes = np.random.default_rng(CANONICAL_SEED).standard_normal(out.shape)
    for group in clusters(frequencies_hz, rtol):
        v = out[:, group]
        c = v.T @ mass @ probes[:, : len(group)]  # V^T M R: the probes' coordinates in the basis
        q, r = np.linalg.qr(c)
        out[:, group] = v @ (q * np.where(np.diag(r) < 0.0, -1.0, 1.0))
    return out


def feed_mode_index(modes: Modes, load: np.ndarray) -> int:
    """The mode with the largest |load . phi| (the table's x motion for the feed axis)."""
    return int(np.argmax(np.abs(load @ modes.shapes)))


def static_compliance(k: np.ndarray, load: np.ndarray) -> float:
    """Displacement along the load per unit load [m/N]: g^T u with K u = g.

    K positive definite: a Cholesky solve. K singular (a free direction): the load is split on
    K's eigenvectors; a load with a share along a free direction has infinite compliance. A
    sparse K (the banded path's) is solved sparse, O(N) for a chain.
    """
    if scipy.sparse.issparse(k):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", scipy.sparse.linalg.MatrixRankWarning)
            u = scipy.sparse.linalg.spsolve(scipy.sparse.csc_matrix(k), np.asarray(load, dtype=float))
        return float(load @ u) if np.all(np.isfinite(u)) else math.inf
    try:
        return float(load @ scipy.linalg.cho_solve(scipy.linalg.cho_factor(k), load))
    except np.linalg.LinAlgError:
        pass
    eigenvalues, vectors = np.linalg.eigh(k)
    free = rigid_mask(eigenvalues)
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
OTHER_KIND = "other"  # a coordinate that is no motion along or about one world axis
AXES = ("x", "y", "z")
MOTION_TOL = 1e-9  # |off-axis part| of a unit motion below which it is along (about) a world axis


def _direction_text(v: np.ndarray) -> str:
    return "(" + " ".join(f"{float(c) + 0.0:.4g}" for c in v) + ")"


def motion_component(twist: Sequence[float], tol: float = MOTION_TOL) -> str:
    """The component name of a coordinate from the motion it makes, a twist (linear then
    angular velocity, world axes, at the joint's origin) per unit coordinate velocity.

    A pure translation along (rotation about) a world axis is that axis: ``"x"`` .. ``"z"``
    (``"rx"`` .. ``"rz"``), ``"-x"`` for the negative axis (a revolute about ``0 0 -1``). Any
    other translation is ``"along (a b c)"``, rotation ``"about (a b c)"`` (unit direction), and
    a motion that is both (a helical joint) ``"mixed"``: their kind is :data:`OTHER_KIND`.
    """
    t = np.asarray(twist, dtype=float).reshape(6)
    scale = max(float(np.abs(t).max()), np.finfo(float).tiny)
    linear, angular = t[:3] / scale, t[3:] / scale
    for part, prefix, rest, word in ((linear, "", angular, "along"), (angular, "r", linear, "about")):
        if np.abs(rest).max() > tol:
            continue
        unit = part / np.linalg.norm(part)
        i = int(np.argmax(np.abs(unit)))
        if np.abs(np.delete(unit, i)).max() <= tol:
            return ("-" if unit[i] < 0 else "") + prefix + AXES[i]
        return f"{word} {_direction_text(unit)}"
    return "mixed"


def is_translation(component: str) -> bool:
    """Whether a coordinate of this component is a length [m] (else an angle [rad] or mixed)."""
    return component.lstrip("-") in AXES or component.startswith("along")


def kind_of_coordinate(body_kind: str, component: str) -> str:
    """Which kind of motion a coordinate stands for (a screw's tilt about y bends it in z); a
    coordinate along or about no world axis is :data:`OTHER_KIND`."""
    axis = component.lstrip("-")  # a motion along -x is still axial
    if axis in AXES:
        return {"x": "axial", "y": "lateral y", "z": "lateral z"}[axis]
    if axis not in ("rx", "ry", "rz"):
        return OTHER_KIND
    if body_kind in ("screw", "rotor"):  # the drive train turns about x
        return {"rx": "torsion", "ry": "lateral z", "rz": "lateral y"}[axis]
    return "table rocking"


def kinds_present(kinds: Sequence[str]) -> tuple[str, ...]:
    """:data:`MODE_KINDS`, and :data:`OTHER_KIND` after them when a coordinate is of that kind."""
    return MODE_KINDS + ((OTHER_KIND,) if OTHER_KIND in kinds else ())


def coordinate_kinds(labels: Sequence[Label], body_kinds: Mapping[str, str]) -> list[str]:
    """:func:`kind_of_coordinate` of every coordinate (a body of unknown kind counts as a table)."""
    return [kind_of_coordinate(body_kinds.get(body, "table"), comp) for body, comp in labels]


def kind_energies(energy: np.ndarray, kinds: Sequence[str]) -> np.ndarray:
    """Energy per mode kind: ``energy`` (..., nv, m) per coordinate and mode -> (..., k, m), the
    k kinds of :func:`kinds_present` (``len(MODE_KINDS)``, one more with an ``"other"``)."""
    masks = np.array([[kd == kind for kd in kinds] for kind in kinds_present(kinds)], dtype=float)
    return np.einsum("kd,...dm->...km", masks, energy)


def mode_kinds(energy: np.ndarray, kinds: Sequence[str]) -> np.ndarray:
    """The kind of each mode: the one holding the largest share of its kinetic energy.

    ``energy`` (..., nv, m): each coordinate's share phi_i (M phi)_i of each of m modes (a
    leading batch axis is allowed); ``kinds`` from :func:`coordinate_kinds`. Returns (..., m)
    kind names (ties go to the first of ``MODE_KINDS``).
    """
    return np.asarray(kinds_present(kinds), dtype=object)[np.argmax(kind_energies(energy, kinds), axis=-2)]


def classify(fractions: np.ndarray, labels: Sequence[Label],
             body_kinds: Mapping[str, str]) -> tuple[str, dict[str, float], dict[str, float]]:
    """(kind, energy fraction per kind, energy fraction per body) of one mode (the kind as
    :func:`mode_kinds` picks it)."""
    kinds = coordinate_kinds(labels, body_kinds)
    by_kind = {kind: 0.0 for kind in kinds_present(kinds)}
    by_body: dict[str, float] = {}
    for fraction, kind, (body, _) in zip(fractions, kinds, labels):
        by_kind[kind] += float(fraction)
        by_body[body] = by_body.get(body, 0.0) + float(fraction)
    return max(by_kind, key=lambda kind: by_kind[kind]), by_kind, by_body


def spring_component_energies(deflections: Sequence[np.ndarray], stiffnesses: Sequence[Sequence[float]],
                              shape: np.ndarray) -> np.ndarray:
    """Strain energy 1/2 k_c (D phi)_c^2 of each spring (rows) and component c (columns) in the
    mode shape ``phi`` [J at unit modal amplitude]; D (6 x nv) is the spring's deflection matrix."""
    return np.array([0.5 * np.asarray(k, dtype=float) * (d @ shape) ** 2
                     for d, k in zip(deflections, stiffnesses)]).reshape(len(deflections), 6)


def spring_energies(deflections: Sequence[np.ndarray], stiffnesses: Sequence[Sequence[float]],
                    shape: np.ndarray) -> np.ndarray:
    """1/2 (D phi)^T diag(k) (D phi) of each spring [J at unit modal amplitude]."""
    return spring_component_energies(deflections, stiffnesses, shape).sum(axis=1)


def energy_shares(energies: np.ndarray) -> np.ndarray:
    """Each spring's fraction of the total; all zero when there is no strain energy (rigid mode)."""
    total = float(energies.sum())
    return energies / total if total > 0.0 else np.zeros_like(energies)
