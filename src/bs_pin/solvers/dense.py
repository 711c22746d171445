r"""The dense sweep backend: every mode of every configuration by stacked LAPACK.

For a batch assembled by :func:`bs_pin.solvers.plan.assemble`, ``A = L^-1 K L^-T`` is built
dense (n, nv, nv) and solved for the whole batch at once (numpy's stacked eigvalsh / eigh).
With ``h = L^-1 g`` and y the unit eigenvectors of A every observable comes from h: the static
stiffness ``1 / (g^T K^-1 g) = 1 / (h^T A^-1 h)`` and the feed mode
``argmax_j |g^T phi_j| = argmax_j |h^T y_j|``. O(nv^3) a configuration: the backend of the
paper's three-block screw and of screws up to ~23 bodies (:mod:`bs_pin.solvers.sweep`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ModelError
from ..modal import frequencies_from_eigenvalues
from .plan import Assembled, SweepPlan, SweepResult


def solve_dense(plan: SweepPlan, asm: Assembled, shapes: bool = False) -> SweepResult:
    """Every mode, the feed mode and the static stiffness of every configuration of ``asm``
    (:func:`solve_reduced` of its A)."""
    return solve_reduced(asm.strokes_m, asm.reduced(plan), asm.h, asm.l_inv, shapes,
                         plan.labels, plan.coordinate_kinds)


def solve_reduced(strokes_m: np.ndarray, a: np.ndarray, h: np.ndarray, l_inv: np.ndarray, shapes: bool = False,
                  labels: tuple | None = None, kinds: tuple | None = None) -> SweepResult:
    r"""Every mode, the feed mode and the static stiffness of every (A, h) of a batch:
    A = L^-1 K L^-T (n, nv, nv), h = L^-1 g (n, nv), L^-1's diagonal blocks (n, nv / 6, 6, 6).

    - static stiffness ``k_s = 1 / (h^T A^-1 h)`` [N/m] (= 1 / g^T K^-1 g);
    - feed mode ``argmax_j |h^T y_j|`` (= ``argmax_j |g^T phi_j|``), found without the
      eigenvectors unless ``shapes`` (see :func:`_feed_mode_targeted`);
    - frequencies by :func:`bs_pin.modal.frequencies_from_eigenvalues` (one rigid-mode rule);
    - with ``shapes``: ``phi = L^-T y`` and the energies ``phi_i (M phi)_i``, ``M phi = L y``.

    Raises:
        ModelError: a singular K (a free direction) or a zero load vector.
    """
    n, nv = h.shape
    if a.shape != (n, nv, nv) or l_inv.shape != (n, nv // 6, 6, 6):
        raise ValueError(f"solve_reduced needs A (n, {nv}, {nv}) and L^-1 (n, {nv // 6}, 6, 6), "
                         f"not {a.shape}, {l_inv.shape}")
    nb = nv // 6
    if not np.all(np.any(h != 0.0, axis=1)):
        raise ModelError("the static load does no work on any coordinate (zero load vector): "
                         "there is no stiffness along it")
    try:
        x = np.linalg.solve(a, h[:, :, None])[:, :, 0]  # A^-1 h: also the start of the feed-mode search
    except np.linalg.LinAlgError:
        raise ModelError("a stiffness matrix of the sweep is singular (a free direction)") from None
    static = 1.0 / np.einsum("ni,ni->n", h, x)
    phi = energy = feed_y = None
    if shapes:
        eigenvalues, y = np.linalg.eigh(a)
        feed = np.argmax(np.abs(np.einsum("ni,nij->nj", h, y)), axis=1)
        yb = y.reshape(n, nb, 6, nv)
        phi = (np.swapaxes(l_inv, 2, 3) @ yb).reshape(n, nv, nv)  # L^-T y, body by body
        energy = phi * (np.linalg.inv(l_inv) @ yb).reshape(n, nv, nv)  # M phi = L y
        feed_y = y[np.arange(n), :, feed]
    else:
        eigenvalues = np.linalg.eigvalsh(a)
        feed = _feed_mode_targeted(a, eigenvalues, x, h)
    frequencies, _ = frequencies_from_eigenvalues(eigenvalues)
    every = np.ones(n, dtype=bool)
    return SweepResult(np.asarray(strokes_m, dtype=float), frequencies, feed, frequencies[np.arange(n), feed],
                       static, phi, energy, labels if shapes else None, kinds if shapes else None, every, ~every,
                       feed_y)


def _feed_mode_targeted(a: np.ndarray, eigenvalues: np.ndarray, x: np.ndarray,
                        h: np.ndarray) -> np.ndarray:
    r"""Index of the feed mode (largest |h . y_j|, y the unit eigenvectors of A) without all of them.

    The static shape x = A^-1 h is close to the feed mode; its Rayleigh quotient picks a
    candidate eigenvalue lam, one shifted inverse iteration (shift 1e-9 relative below it)
    gives z, close to that eigenvector y_c. If |h^ . y_c| > 1/sqrt(2), h^ = h / |h|, no other
    mode can have a larger share (the (h^ . y_j)^2 sum to |h^|^2 = 1): the candidate is
    proven. z is only close to y_c when x has a part along y_c, so the proof bounds the
    distance instead of assuming it: with z^ = z / |z|, every other eigenvalue at least ``gap``
    from lam and the residual r = A z^ - lam z^, the angle between z^ and y_c has
    sin <= |r| / gap, so |h^ . y_c| >= |h^ . z^| - |r| / gap. Configurations where the bound
    does not prove it (a candidate the load does not excite, nearly degenerate modes) take
    the full eigendecomposition.
    """
    n, nv = x.shape
    rayleigh = np.einsum("ni,nij,nj->n", x, a, x) / np.einsum("ni,ni->n", x, x)
    candidate = np.argmin(np.abs(eigenvalues - rayleigh[:, None]), axis=1)
    lam = eigenvalues[np.arange(n), candidate]
    scale = np.abs(eigenvalues).max(axis=1)
    gaps = np.abs(eigenvalues - lam[:, None])
    gaps[np.arange(n), candidate] = np.inf
    gap = gaps.min(axis=1)
    separated = gap > 1e-6 * scale
    shift = lam - 1e-9 * np.maximum(np.abs(lam), 1e-300)
    z = np.linalg.solve(a - shift[:, None, None] * np.eye(nv), x[:, :, None])[:, :, 0]
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    unit = h / np.linalg.norm(h, axis=1, keepdims=True)
    residual = np.linalg.norm(np.einsum("nij,nj->ni", a, z) - lam[:, None] * z, axis=1)
    bound = np.abs(np.einsum("ni,ni->n", unit, z)) - residual / gap  # <= |h^ . y_c|
    proven = separated & np.isfinite(bound) & (bound > math.sqrt(0.5))
    if not proven.all():
        rest = ~proven
        _, y = np.linalg.eigh(a[rest])
        candidate = candidate.copy()
        candidate[rest] = np.argmax(np.abs(np.einsum("ni,nij->nj", h[rest], y)), axis=1)
    return candidate
