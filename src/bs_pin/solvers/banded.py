r"""The refined screw at O(N) a configuration: block-tridiagonal assembly, shift-invert block
Lanczos, and a Sturm count that proves no mode was missed.

The screw is a chain, so with the bodies in band order (reverse Cuthill-McKee over the springs:
the table lands next to the screw's nut body, the rotor next to the first screw body) a spring
joins bodies at most ``w`` places apart. Grouping ``w`` consecutive bodies into one super-block
of ``s = 6 w`` coordinates makes the mass-reduced stiffness

.. math:: A = L^{-1} K L^{-T},\qquad M = L L^T \ (\text{block diagonal: } m E_3,\ I_c),

block tridiagonal: diagonal blocks D_i and sub-diagonal blocks B_i = A_{i+1,i}, each s x s.
Every step below is O(N) in time and memory:

1. :func:`band_blocks`: the pairs of ends of the one assembly (:func:`bs_pin.solvers.plan.assemble`:
   each end's Jacobian piece times its body's ``L_b^{-T}``), ``A_ab += J_a^T diag(k) J_b``,
   scattered into D and B.
2. :func:`factor`: the block Cholesky factor of ``A - sigma E`` (diagonal blocks L_i and
   sub-diagonal blocks C_i = B_i L_i^{-T}); :func:`solve_factored` applies ``(A - sigma E)^{-1}``.
3. :func:`lowest_modes`: block Lanczos on ``A^{-1}`` (shift-invert at 0, blocks of 3 vectors:
   the load direction h and two fixed pseudo-random ones, so that near-degenerate y/z pairs of
   the screw come together), full re-orthogonalisation, Rayleigh-Ritz; a Ritz pair counts
   once its residual ``|A^{-1} y - theta y| < RESIDUAL_TOL theta``. It stops when every
   configuration has ``count`` modes, every mode below ``below_hz``, and a proven feed mode
   (``max_j (h^ . y_j)^2 > 1 - sum_j (h^ . y_j)^2``: no mode not found can carry more of the load).
4. The Sturm check: the number of negative eigenvalues of the block LDL^T factors of
   ``A - sigma E`` (Sylvester's law of inertia), sigma just above the highest mode found, must
   equal the number of modes found. A configuration that fails it (a missed degenerate partner)
   is solved again with a larger block, then by the dense LAPACK eigensolver.

The static stiffness along the load is ``1 / (h^T A^{-1} h)``. The tests hold this backend to
the dense one and to the plain Pinocchio path to 1e-9 on random machines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse

from ..errors import ModelError
from ..modal import Label, frequencies_from_eigenvalues
from ..model.layout import Layout, LayoutBatch, as_batch
from .plan import Assembled, SweepPlan, SweepResult, assemble, join, plan_of

BLOCK = 3  # Lanczos block size: the load and two more (a y/z pair of the screw converges together)
RESIDUAL_TOL = 1e-9  # |A^-1 y - theta y| / theta of a converged Ritz pair (eigenvalue error ~ its square)
STURM_MARGIN = 1e-7  # sigma = (1 + margin) x the highest mode found, for the inertia count
CHECK_EVERY = 3  # Lanczos blocks between convergence checks (each is a dense eigh of the projection)
FIRST_CHECK = 2  # the first check once the basis holds this many x the modes wanted
DEFAULT_COUNT = 10
DEFAULT_BELOW_HZ = 1000.0
WORK_BYTES = 256 * 2**20  # bound on the stacked arrays of one chunk of configurations
SEED = 20261215  # the fixed start vectors: the same modes on every run



# ------------------------------------------------------------------------------ the blocks
def band_blocks(plan: SweepPlan, asm: Assembled) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""The mass-reduced stiffness A = L^-1 K L^-T of every configuration as block-tridiagonal
    blocks D (n, blocks, s, s) and B (n, blocks - 1, s, s) [1/s^2], and ``h = L^-1 g`` padded
    (n, padded), band order; the padding decoupled far above every mode."""
    n, s = asm.h.shape[0], plan.size
    flat = (plan.band_scatter @ asm.pairs(plan).reshape(n, -1).T).T
    n_d = plan.blocks * s * s
    d = flat[:, :n_d].reshape(n, plan.blocks, s, s)
    b = flat[:, n_d:].reshape(n, plan.blocks - 1, s, s)
    d = 0.5 * (d + np.swapaxes(d, 2, 3))
    pad = plan.padded - plan.nv
    if pad:  # decoupled unit coordinates: far above every mode, and never in a start vector
        scale = np.abs(d).max(axis=(1, 2, 3))
        idx = np.arange(s - pad, s)
        d[:, -1, idx, idx] = 1e3 * scale[:, None]
    h = np.zeros((n, plan.padded))
    h[:, :plan.nv] = asm.h
    return d, b, h

# ------------------------------------------------------------------------------ factor and solve
@dataclass(frozen=True)
class Factor:
    """Block Cholesky factor L L^T of a block-tridiagonal matrix, kept as what the two sweeps of
    :func:`solve` multiply by, block-major (each block's n matrices contiguous, which the
    stacked products need to run at BLAS speed): the inverses of the diagonal blocks L_i
    (blocks, n, s, s) and their transposes, and G_i = L_(i+1)^-1 C_i (blocks - 1, n, s, s) and
    their transposes, C_i = B_i L_i^-T the sub-diagonal blocks."""

    l_inv: np.ndarray
    l_inv_t: np.ndarray
    g: np.ndarray
    g_t: np.ndarray

    def rows(self, which: np.ndarray) -> Factor:
        """The factor of the configurations ``which`` (a boolean or index array)."""
        return Factor(self.l_inv[:, which], self.l_inv_t[:, which], self.g[:, which], self.g_t[:, which])


def factor(d: np.ndarray, b: np.ndarray, sigma: np.ndarray | float = 0.0) -> Factor:
    """L L^T = A - sigma E for block-tridiagonal A (D (n, blocks, s, s), B (n, blocks - 1, s, s)).
    Raises ModelError when it is not positive definite (sigma = 0: a free direction)."""
    n, blocks, s, _ = d.shape
    eye = np.eye(s) * np.broadcast_to(np.asarray(sigma, dtype=float), (n,))[:, None, None]
    l_inv = np.empty((blocks, n, s, s))
    g = np.empty((max(blocks - 1, 0), n, s, s))
    schur = d[:, 0] - eye
    try:
        for i in range(blocks):
            l_inv[i] = np.linalg.inv(np.linalg.cholesky(schur))
            if i + 1 < blocks:
                c = b[:, i] @ np.swapaxes(l_inv[i], 1, 2)
                schur = d[:, i + 1] - eye - c @ np.swapaxes(c, 1, 2)
                g[i] = c  # times L_(i+1)^-1 below, once that is known
    except np.linalg.LinAlgError:
        raise ModelError("a stiffness matrix of the sweep is singular (a free direction)") from None
    g = l_inv[1:] @ g
    return Factor(l_inv, np.ascontiguousarray(np.swapaxes(l_inv, 2, 3)), g,
                  np.ascontiguousarray(np.swapaxes(g, 2, 3)))


def solve_factored(f: Factor, r: np.ndarray) -> np.ndarray:
    """(A - sigma E)^-1 r for r (n, padded, m): O(N m).

    Forward, L y = r: y_0 = L_0^-1 r_0, y_(i+1) = L_(i+1)^-1 r_(i+1) - G_i y_i. Backward,
    L^T x = y, i.e. L_i^T x_i + C_i^T x_(i+1) = y_i: with w_i = L_i^T x_i this is
    w_i = y_i - G_i^T w_(i+1) (w_last = y_last), then x_i = L_i^-T w_i.
    """
    blocks, n, s, _ = f.l_inv.shape
    rb = np.ascontiguousarray(np.moveaxis(r.reshape(n, blocks, s, -1), 1, 0))  # (blocks, n, s, m)
    y = f.l_inv @ rb  # every L_i^-1 r_i in one call; the sweeps subtract
    for i in range(1, blocks):
        y[i] -= f.g[i - 1] @ y[i - 1]
    for i in range(blocks - 2, -1, -1):
        y[i] -= f.g_t[i] @ y[i + 1]
    x = f.l_inv_t @ y
    return np.moveaxis(x, 0, 1).reshape(n, blocks * s, -1)


def negative_count(d: np.ndarray, b: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """The number of eigenvalues of A below sigma (n,), by Sylvester's law of inertia: the
    negative eigenvalues of the Schur complements of the block LDL^T factor of A - sigma E
    (:func:`factor_shifted`)."""
    return factor_shifted(d, b, sigma)[2]


def factor_shifted(d: np.ndarray, b: np.ndarray, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The block LDL^T factor of ``A - sigma E`` (block tridiagonal, D (n, blocks, s, s),
    B (n, blocks - 1, s, s); sigma (n,)), symmetric indefinite: the inverses of the Schur
    complements S_i (blocks, n, s, s), G_i = B_i S_i^-1 (blocks - 1, n, s, s), and the number
    of negative eigenvalues of A - sigma E (n,) (Sylvester: the inertia of the S_i)."""
    n, blocks, s, _ = d.shape
    eye = np.eye(s) * sigma[:, None, None]
    s_inv = np.empty((blocks, n, s, s))
    g = np.empty((max(blocks - 1, 0), n, s, s))
    negative = np.zeros(n, dtype=int)
    schur = d[:, 0] - eye
    for i in range(blocks):
        schur = 0.5 * (schur + np.swapaxes(schur, 1, 2))
        negative += np.sum(np.linalg.eigvalsh(schur) < 0.0, axis=1)
        s_inv[i] = np.linalg.inv(schur)
        if i + 1 < blocks:
            g[i] = b[:, i] @ s_inv[i]
            schur = d[:, i + 1] - eye - g[i] @ np.swapaxes(b[:, i], 1, 2)
    return s_inv, g, negative


def solve_shifted(s_inv: np.ndarray, g: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``(A - sigma E)^-1 r`` for r (n, padded) from :func:`factor_shifted`'s factor:
    forward ``y_(i+1) = r_(i+1) - G_i y_i``, backward ``x_i = S_i^-1 y_i - G_i^T x_(i+1)``."""
    blocks, n, s, _ = s_inv.shape
    y = np.ascontiguousarray(np.moveaxis(r.reshape(n, blocks, s), 1, 0))[..., None]  # (blocks, n, s, 1)
    for i in range(1, blocks):
        y[i] -= g[i - 1] @ y[i - 1]
    x = np.empty_like(y)
    x[-1] = s_inv[-1] @ y[-1]
    for i in range(blocks - 2, -1, -1):
        x[i] = s_inv[i] @ y[i] - np.swapaxes(g[i], 1, 2) @ x[i + 1]
    return np.moveaxis(x[..., 0], 0, 1).reshape(n, blocks * s)


def band_matvec(d: np.ndarray, b: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``A z`` for block-tridiagonal A and z (n, padded)."""
    n, blocks, s, _ = d.shape
    zb = z.reshape(n, blocks, s, 1)
    out = d @ zb
    out[:, 1:] += b @ zb[:, :-1]
    out[:, :-1] += np.swapaxes(b, 2, 3) @ zb[:, 1:]
    return out.reshape(n, blocks * s)


def band_to_dense(d: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The full A (n, padded, padded) of block-tridiagonal (D, B): for the fallback and tests."""
    n, blocks, s, _ = d.shape
    a = np.zeros((n, blocks * s, blocks * s))
    for i in range(blocks):
        a[:, i * s:(i + 1) * s, i * s:(i + 1) * s] = d[:, i]
        if i + 1 < blocks:
            a[:, (i + 1) * s:(i + 2) * s, i * s:(i + 1) * s] = b[:, i]
            a[:, i * s:(i + 1) * s, (i + 1) * s:(i + 2) * s] = np.swapaxes(b[:, i], 1, 2)
    return a


# ------------------------------------------------------------------------------ the modes
def _wanted(theta: np.ndarray, converged: np.ndarray, count: int, below: float) -> np.ndarray:
    """How many of the lowest eigenvalues 1/theta each configuration needs: ``count``, and every
    one below ``below`` [rad^2/s^2] and the first above it (theta descending)."""
    low = np.sum((1.0 / theta < below) & converged, axis=1)
    return np.maximum(count, low + 1)


def _lanczos(f: Factor, start: np.ndarray, count: int, below: float, max_dim: int, mask: np.ndarray):
    """Block Lanczos on A^-1 from ``start`` (n, padded, b), fully re-orthogonalised (block
    Arnoldi: A^-1 Q_j = sum_i Q_i H_ij + Q_(j+1) R_j). Returns eigenvalues (n, m) of A
    ascending, Ritz vectors (n, padded, m) and per configuration the number of leading converged
    pairs (the residual of Ritz pair (theta, V s) is |R_j s_j|, s_j its last block).

    The basis is kept as rows (n, m, padded): each configuration's vectors contiguous."""
    n, p, block = start.shape  # mask (p,): 1 on the real coordinates, 0 on the padding
    rows = np.zeros((n, max_dim + block, p))
    hess = np.zeros((n, max_dim + block, max_dim + block))
    rows[:, :block] = np.swapaxes(np.linalg.qr(start)[0], 1, 2)
    dim, steps = block, 0
    while True:
        w = solve_factored(f, np.swapaxes(rows[:, dim - block:dim], 1, 2))
        v = rows[:, :dim]  # (n, dim, p)
        before = np.linalg.norm(w, axis=1)
        coeff = v @ w
        w = w - np.swapaxes(v, 1, 2) @ coeff
        again = v @ w  # the second pass keeps the basis orthogonal to round-off ("twice is enough")
        w = w - np.swapaxes(v, 1, 2) @ again
        q, r = np.linalg.qr(w)
        lost = np.linalg.norm(w, axis=1) < 1e-10 * before  # (n, block): an invariant subspace found
        if np.any(lost):
            # breakdown: go on from fresh directions orthogonal to the basis, with no coupling
            # to it (A^-1 V = V H exactly there), so that the Arnoldi relation still holds
            at = np.flatnonzero(lost.any(axis=1))
            fresh = np.random.default_rng(SEED + dim).standard_normal((len(at), p, block)) * mask[None, :, None]
            for _ in range(2):
                fresh = fresh - np.swapaxes(v[at], 1, 2) @ (v[at] @ fresh)
            q[at], _ = np.linalg.qr(fresh)
            r[at] = 0.0
        hess[:, :dim, dim - block:dim] = coeff + again
        hess[:, dim:dim + block, dim - block:dim] = r
        rows[:, dim:dim + block] = np.swapaxes(q, 1, 2)
        steps += 1
        last = dim + block > max_dim
        if (dim >= FIRST_CHECK * count and steps % CHECK_EVERY == 0) or last:
            h = hess[:, :dim, :dim]
            theta, s = np.linalg.eigh(np.ascontiguousarray(0.5 * (h + np.swapaxes(h, 1, 2))))
            theta, s = theta[:, ::-1], s[:, :, ::-1]  # largest 1/lambda first: the lowest modes
            residual = np.linalg.norm(r @ s[:, dim - block:dim, :], axis=1)
            converged = (theta > 0) & (residual < RESIDUAL_TOL * np.abs(theta))
            leading = np.argmin(np.concatenate([converged, np.zeros((n, 1), bool)], axis=1), axis=1)
            need = _wanted(theta, converged, count, below)
            if last or np.all(leading >= need):
                ritz = np.swapaxes(v, 1, 2) @ np.ascontiguousarray(s)
                if last or np.all(_feed_proven(ritz, theta, leading, start[:, :, 0])):
                    return 1.0 / theta, ritz, leading
        dim += block


def _feed_proven(ritz: np.ndarray, theta: np.ndarray, leading: np.ndarray, h_unit: np.ndarray) -> np.ndarray:
    """Per configuration: does the feed mode lie among the first ``leading`` converged modes,
    proven? (its share (h^ . y)^2 exceeds what all modes not found could carry together)."""
    shares = (np.swapaxes(ritz, 1, 2) @ h_unit[:, :, None])[:, :, 0] ** 2
    mask = np.arange(theta.shape[1])[None, :] < leading[:, None]
    found = np.where(mask, shares, 0.0)
    return found.max(axis=1) > 1.0 - found.sum(axis=1)


def lowest_modes(plan: SweepPlan, batch: LayoutBatch, count: int = DEFAULT_COUNT,
                 below_hz: float = DEFAULT_BELOW_HZ, shapes: bool = False) -> SweepResult:
    """The lowest modes of every configuration: at least ``count``, every one below ``below_hz``
    [Hz], the first above it, and the feed mode (see the module's docstring); the same number k
    for every configuration of the batch; and the static stiffness along the load."""
    n = len(batch.strokes)
    chunk = max(1, min(n, int(WORK_BYTES // (8 * plan.padded * (4 * count + 24 * BLOCK)))))
    pieces = [batch.configurations(i, min(i + chunk, n)) for i in range(0, n, chunk)]
    parts = [_lowest(plan, piece, count, below_hz, shapes) for piece in pieces]
    k = max(needed for _, needed in parts)
    # one k for the whole batch; a chunk that found fewer (rare: a mode crossing below_hz
    # between chunks) is solved again asking for k
    parts = [p if p[0].frequencies_hz.shape[1] >= k else _lowest(plan, piece, k, below_hz, shapes)
             for p, piece in zip(parts, pieces)]
    return join([result.truncated(k) for result, _ in parts])


DENSE_DIRECT_MAX = 90  # coordinates up to which the dense LAPACK solve is the cheaper one
DENSE_FALLBACK_MAX = 1500  # coordinates up to which a configuration the Sturm check refuses goes dense


def _lowest(plan: SweepPlan, batch: LayoutBatch, count: int, below_hz: float,
            shapes: bool) -> tuple[SweepResult, int]:
    asm = assemble(plan, batch)
    return _lowest_assembled(plan, asm, *band_blocks(plan, asm), count, below_hz, shapes)


def _lowest_assembled(plan: SweepPlan, asm: Assembled, d: np.ndarray, b: np.ndarray, h: np.ndarray,
                      count: int, below_hz: float, shapes: bool) -> tuple[SweepResult, int]:
    """The lowest modes of one chunk, and how many modes its configurations need together."""
    n = d.shape[0]
    if not np.all(np.any(h != 0.0, axis=1)):
        raise ModelError("the static load does no work on any coordinate (zero load vector)")
    f = factor(d, b)
    static = 1.0 / np.einsum("ni,ni->n", h, solve_factored(f, h[:, :, None])[:, :, 0])
    below = (2.0 * math.pi * below_hz) ** 2
    count = min(count, plan.nv)
    h_unit = h / np.linalg.norm(h, axis=1, keepdims=True)
    if plan.nv <= DENSE_DIRECT_MAX:  # a small model: LAPACK on the dense A costs less than Lanczos
        lam, vec, k = _dense_modes(d, b, plan.nv, count, below, h_unit)
        leading = need = np.full(n, k)
        fallback = np.zeros(n, dtype=bool)
    else:
        lam, vec, leading, need = _certified(plan, f, d, b, h_unit, count, below, BLOCK)
        fallback = leading < need
    if np.any(fallback):  # a second try: a larger block and other start vectors
        again = _certified(plan, f, d[fallback], b[fallback], h_unit[fallback], count, below, 2 * BLOCK,
                           sub=fallback)
        lam, vec, leading, need = _merge((lam, vec, leading, need), again, fallback)
    still = leading < need
    if np.any(still):
        if plan.nv > DENSE_FALLBACK_MAX:
            raise ModelError(f"the banded eigensolver could not certify the lowest modes of {int(still.sum())} "
                             f"configuration(s) of {plan.nv} coordinates, too many for the dense solver")
        dl, dv, k = _dense_modes(d[still], b[still], plan.nv, count, below, h_unit[still])
        lam, vec, leading, need = _merge((lam, vec, leading, need),
                                         (dl, dv, np.full(int(still.sum()), k), np.full(int(still.sum()), k)), still)
    # each configuration's feed mode among its own certified modes (proven there by Lanczos;
    # the dense solves keep it); one beyond the modes every configuration has: ask for it
    share = np.abs(np.einsum("np,npk->nk", h_unit, vec))
    feed = np.argmax(np.where(np.arange(vec.shape[2])[None, :] < leading[:, None], share, -1.0), axis=1)
    k = int(leading.min())
    if feed.max() >= k:
        return _lowest_assembled(plan, asm, d, b, h, int(feed.max()) + 1, below_hz, shapes)
    lam, vec = lam[:, :k], vec[:, :, :k]
    frequencies, _ = frequencies_from_eigenvalues(lam)
    phi = energy = feed_y = None
    if shapes:
        nb = len(plan.body_order)
        y = vec[:, :plan.nv].reshape(n, nb, 6, k)
        phi = (np.swapaxes(asm.l_inv, 2, 3) @ y).reshape(n, plan.nv, k)  # L^-T y, body by body
        energy = phi * (np.linalg.inv(asm.l_inv) @ y).reshape(n, plan.nv, k)  # M phi = L L^T L^-T y = L y
        feed_y = vec[np.arange(n), :plan.nv, feed]
    result = SweepResult(asm.strokes_m, frequencies, feed, frequencies[np.arange(n), feed], static, phi, energy,
                         plan.labels if shapes else None, plan.coordinate_kinds if shapes else None,
                         ~still, fallback, feed_y)
    return result, max(int(need.max()), int(feed.max()) + 1)


def _certified(plan: SweepPlan, f: Factor, d: np.ndarray, b: np.ndarray, h_unit: np.ndarray, count: int,
               below: float, block: int, sub: np.ndarray | None = None):
    """Lanczos, then the Sturm check of the modes it found: (eigenvalues (n, m), vectors
    (n, padded, m), the number k of lowest modes certified (0: none), the number needed).
    The check counts the eigenvalues below sigma = (1 + STURM_MARGIN) lambda_k at the largest k
    whose next Ritz value lies clear of that margin."""
    if sub is not None:
        f = f.rows(sub)
    max_dim = min(plan.nv - block, max(4 * count, 96) + 6 * block)
    mask = (np.arange(plan.padded) < plan.nv).astype(float)
    lam, vec, leading = _lanczos(f, _start(h_unit, plan, block), count, below, max_dim, mask)
    n, m = lam.shape
    converged = np.arange(m)[None, :] < leading[:, None]
    need = _wanted(1.0 / lam, converged, count, below)
    rows = np.arange(n)
    k = leading.copy()
    nxt = np.minimum(k, m - 1)
    clear = lam[rows, nxt] > lam[rows, np.maximum(k - 1, 0)] * (1.0 + 100 * STURM_MARGIN)
    k = np.where(clear | (k >= m), k, k - 1)  # step back from a boundary inside a close pair
    k = np.maximum(k, 0)
    ok = (k >= need) & _feed_proven(vec, 1.0 / lam, k, h_unit)
    sigma = lam[rows, np.maximum(k - 1, 0)] * (1.0 + STURM_MARGIN)
    if np.any(ok):
        ok &= negative_count(d, b, np.where(ok, sigma, -1.0)) == np.where(ok, k, 0)
    return lam, vec, np.where(ok, k, 0), need


def _merge(first, second, where: np.ndarray):
    """The arrays of ``first`` with the rows ``where`` replaced by ``second``'s (padded to one m)."""
    lam, vec, leading, need = first
    lam2, vec2, leading2, need2 = second
    m = max(lam.shape[1], lam2.shape[1])

    def pad(a: np.ndarray, axis: int) -> np.ndarray:
        widths = [(0, 0)] * a.ndim
        widths[axis] = (0, m - a.shape[axis])
        return np.pad(a, widths, constant_values=np.inf if a.ndim == 2 else 0.0)

    lam, vec, lam2, vec2 = pad(lam, 1), pad(vec, 2), pad(lam2, 1), pad(vec2, 2)
    lam[where], vec[where] = lam2, vec2
    leading, need = leading.copy(), need.copy()
    leading[where], need[where] = leading2, need2
    return lam, vec, leading, need


def _dense_modes(d: np.ndarray, b: np.ndarray, nv: int, count: int, below: float,
                 h_unit: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """The lowest k eigenpairs by LAPACK on the dense A, O(nv^3): k = count, or every one below
    ``below`` and the first above it, or up to the feed mode (the one of largest share of the
    load ``h_unit``), whichever is most in any configuration, at most nv."""
    lam, vec = np.linalg.eigh(band_to_dense(d, b))
    feed = np.argmax(np.abs(np.einsum("np,npk->nk", h_unit, vec[:, :, :nv])), axis=1)
    k = min(nv, max(count, int(np.max(np.sum(lam[:, :nv] < below, axis=1))) + 1, int(feed.max()) + 1))
    return lam[:, :k], vec[:, :, :k], k


def _start(h_unit: np.ndarray, plan: SweepPlan, block: int) -> np.ndarray:
    """The first Lanczos block: the load direction and block - 1 fixed pseudo-random vectors,
    zero on the padding (which stays decoupled)."""
    n, p = h_unit.shape
    rng = np.random.default_rng(SEED)
    start = np.zeros((n, p, block))
    start[:, :, 0] = h_unit
    start[:, :plan.nv, 1:] = rng.standard_normal((plan.nv, block - 1))[None]
    return start


# ------------------------------------------------------------------------------ one layout
@dataclass(frozen=True)
class LayoutModes:
    """The lowest modes of one layout by this path, band order.

    Attributes:
        labels: (body, component) of the nv coordinates.
        frequencies_hz: (k,) [Hz]; shapes (nv, k) mass-normalised.
        feed_mode: index (from 0) among them; static_axial_stiffness_n_per_m [N/m] along the load.
        mass, stiffness: M and K as sparse (CSR) matrices [kg, kg*m^2; N/m, N, N*m/rad].
        load: (nv,) g of the layout's load.
        certified, fallback: see :class:`bs_pin.solvers.plan.SweepResult`.
    """

    labels: tuple[Label, ...]
    body_kinds: dict[str, str]
    frequencies_hz: np.ndarray
    shapes: np.ndarray
    feed_mode: int
    static_axial_stiffness_n_per_m: float
    mass: scipy.sparse.csr_matrix
    stiffness: scipy.sparse.csr_matrix
    load: np.ndarray
    certified: bool
    fallback: bool


def layout_modes(layout: Layout, count: int = DEFAULT_COUNT, below_hz: float = DEFAULT_BELOW_HZ) -> LayoutModes:
    """The lowest modes (at least ``count``, all below ``below_hz`` [Hz], and the feed mode)
    and the static stiffness of one layout, O(N)."""
    batch = as_batch(layout)
    plan = plan_of(batch, load=layout.load)
    asm = assemble(plan, batch)
    d, b, h = band_blocks(plan, asm)
    result, _ = _lowest_assembled(plan, asm, d, b, h, count, below_hz, True)
    nv = plan.nv
    l_blocks = np.linalg.inv(asm.l_inv[0])  # (nb, 6, 6): M = L L^T body by body
    l_full = scipy.sparse.block_diag(list(l_blocks), format="csr")
    mass = (l_full @ l_full.T).tocsr()
    a = scipy.sparse.csr_matrix(dense_sparse_blocks(d[0], b[0]))[:nv, :nv]
    stiffness = (l_full @ a @ l_full.T).tocsr()
    g = (l_blocks @ h[0, :nv].reshape(-1, 6, 1)).reshape(nv)  # g = L h
    kinds = {body: kind for body, kind in zip(plan.body_order, plan.body_kinds)}
    return LayoutModes(plan.labels, kinds, result.frequencies_hz[0], result.shapes[0], int(result.feed_mode[0]),
                       float(result.static_axial_stiffness_n_per_m[0]), mass, stiffness, g,
                       bool(result.certified[0]), bool(result.fallback[0]))


def dense_sparse_blocks(d: np.ndarray, b: np.ndarray) -> scipy.sparse.coo_matrix:
    """A block-tridiagonal matrix (D (blocks, s, s), B (blocks - 1, s, s)) as a sparse matrix."""
    blocks, s, _ = d.shape
    grid = np.empty((blocks, blocks), dtype=object)  # object: bmat must not see a 4-D array
    for i in range(blocks):
        grid[i, i] = scipy.sparse.coo_matrix(d[i])
        if i + 1 < blocks:
            grid[i + 1, i], grid[i, i + 1] = scipy.sparse.coo_matrix(b[i]), scipy.sparse.coo_matrix(b[i].T)
    return scipy.sparse.bmat(grid, format="coo")
