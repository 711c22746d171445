r"""The study backend: only what the studies read of a refined screw, proven per configuration.

The studies (stroke, mass, position, map, placement, sensitivity) and the uncertainty runs read
the static stiffness along the load and the feed mode (its frequency, its number and, to follow
it from one configuration to the next, its shape), not the sixteen lowest modes the banded
backend finds. So, on the banded backend's mass-reduced ``A = L^-1 K L^-T`` and ``h = L^-1 g``:

1. **Static stiffness**: ``x = A^-1 h`` by the LDL^T factor of A (all pivots positive: A is
   positive definite), ``k = 1 / (h^T x)``.
2. **Feed mode**: inverse iteration from the static shape, ``z <- (A - sigma E)^-1 z``, with a
   shift below its Rayleigh quotient ``rho = z^T A z`` (:data:`ATTEMPTS`); it stops at the
   residual ``r = |A z - rho z| < RESIDUAL rho``.
3. **The proof** (the load-share proof of the fast path, with Sturm counts for the gap):
   Sylvester's law of inertia gives the number of eigenvalues below a shift as the number of
   negative pivots of the LDL^T factor of ``A - shift E``; those of the iteration's own shift
   and of one on the other side of rho, ``sigma < rho < sigma_hi``, must differ by exactly one
   (else the next attempt closes in). With r the computed residual plus a bound of its rounding
   (:func:`gamma`), there is an eigenvalue within r of rho
   (``r < delta = min(rho - sigma, sigma_hi - rho)``), so it is that one, every
   other eigenvalue is at least delta from rho, and ``|lambda - rho| <= r^2 / delta``,
   ``sin angle(z, y) <= r / delta`` (Davis-Kahan) for its unit eigenvector y. With
   ``a = |h^ . z|`` (h^ = h / |h|), ``|h^ . y| >= a cos - sqrt(1 - a^2) sin``; above ``1/sqrt 2``
   its share of the load exceeds that of all other modes together: y is the feed mode
   (``argmax_j |g^T phi_j|``), its number is the count below sigma plus one.
4. A configuration whose proof fails (the load split over two modes, another mode within
   1e-5 of it) is solved by the full banded backend: never a wrong answer.

Two implementations of steps 1-2 (the proof is one function, :func:`proof`), held to each
other within 1e-12 on the reference machine's variants: a kernel compiled by numba
when it is installed (``pip install bs_pin[fast]``; one configuration at a time in the
band's LAPACK-style storage, no Python in the loop) and numpy over the stacked configurations
(block-tridiagonal, the banded backend's blocks). ``BS_PIN_KERNEL=numpy`` forces the latter.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..modal import frequencies_from_eigenvalues
from ..model.layout import LayoutBatch
from . import banded
from .plan import Assembled, SweepPlan, SweepResult, assemble, join

# The attempts, (s, g): the factor's shift (1 - s) rho, the count on the other side of rho at
# (1 + g) rho (s > 0) or (1 - g) rho (s < 0); an attempt whose vector lost the load (share below
# SHARE_MIN: it found another mode) starts again from the static shape. The static shape's
# Rayleigh quotient lies 0.2-0.5 % above the feed mode on the reference machine's refined
# screws, so the first shift converges in a few solves; a mode within 0.5 % below draws the
# vector away (the shift from above then finds the feed mode), and pairs 1e-4 apart occur near
# crossings (the attempts close in on them).
ATTEMPTS = ((0.005, 1e-3), (-0.005, 1e-3), (1e-3, 1e-3), (1e-4, 1e-4), (1e-5, 1e-5))
RESIDUAL = 1e-8  # |A z - rho z| / rho at which the iteration stops (eigenvalue error <= r^2 / delta)
SOLVES_PER_FACTOR = 8  # inverse-iteration steps on one factor
SHARE_MIN = 1.0 / math.sqrt(2.0)  # |h^ . y| above this: more than half the load's share
CHUNK = 512  # configurations per stacked call (numpy) or per kernel call


def kernel_name() -> str:
    """"numba" when the compiled kernel runs, else "numpy" (``BS_PIN_KERNEL`` may force numpy)."""
    if os.environ.get("BS_PIN_KERNEL", "").lower() == "numpy":
        return "numpy"
    from . import _feed_kernel

    return "numba" if _feed_kernel.AVAILABLE else "numpy"


def feed_modes(plan: SweepPlan, batch: LayoutBatch, shapes: bool = False, kernel: str | None = None) -> SweepResult:
    """The static stiffness and the feed mode of every configuration of ``batch`` (the plan's
    bodies and springs): a :class:`SweepResult` whose ``frequencies_hz`` has no columns (no
    other mode is computed), ``feed_mode`` the feed mode's position in the spectrum (from 0),
    ``feed_reduced`` its unit shape in mass-reduced coordinates when ``shapes``."""
    kernel = kernel or kernel_name()
    n = len(batch.strokes)
    parts = [_chunk(plan, batch.configurations(i, min(i + CHUNK, n)), shapes, kernel) for i in range(0, n, CHUNK)]
    return join(parts)


def _chunk(plan: SweepPlan, batch: LayoutBatch, shapes: bool, kernel: str) -> SweepResult:
    asm = assemble(plan, batch)
    if kernel == "numba":
        from . import _feed_kernel

        raw = _feed_kernel.run(plan, asm, ATTEMPTS, RESIDUAL, SOLVES_PER_FACTOR, SHARE_MIN, gamma)
    else:
        raw = feed_numpy(plan, asm)
    static, lam, residual, sigma, sigma_hi, below, below_hi, done, z = raw
    h_unit = asm.h / np.linalg.norm(asm.h, axis=1, keepdims=True)
    share = np.abs(np.einsum("ni,ni->n", h_unit, z))
    proven = done & proof(lam, residual, sigma, sigma_hi, below, below_hi, share)
    number = below.copy()
    fallback = ~proven
    hz, _ = frequencies_from_eigenvalues(lam)
    feed_y = z if shapes else None
    if np.any(fallback):  # the full banded backend where the proof did not settle it
        at = np.flatnonzero(fallback)
        full = banded.lowest_modes(plan, batch.select(at), shapes=shapes)
        number[at], hz[at] = full.feed_mode, full.feed_mode_hz
        if shapes:
            feed_y[at] = full.feed_reduced
    n = len(static)
    return SweepResult(asm.strokes_m, np.zeros((n, 0)), number, hz, static, None, None, None, None,
                       np.ones(n, dtype=bool), fallback, feed_y)


# ------------------------------------------------------------------------------ numpy
def gamma(k: int) -> float:
    """Higham's gamma_k = k u / (1 - k u) (Accuracy and Stability, 3.1): a computed residual
    ``|A z - rho z|`` of rows of k - 2 terms is within gamma_k (| |A| |z| | + |rho|) of the true
    one. Both kernels add that to the residual they return: beside rho it is eps-kappa-sized on
    an ill-conditioned machine (|A| ~ its highest eigenvalue), and the proof needs a bound."""
    return k * EPS / (1.0 - k * EPS)


EPS = float(np.finfo(float).eps)


def proof(rho: np.ndarray, residual: np.ndarray, sigma: np.ndarray, sigma_hi: np.ndarray, below: np.ndarray,
          below_hi: np.ndarray, share: np.ndarray) -> np.ndarray:
    """Step 3 of the module's docstring, per configuration: is z's eigenvalue alone in
    (sigma, sigma_hi) and its eigenvector's share of the load above one half? ``residual`` is a
    bound of the true one (the computed one plus its rounding, :func:`gamma`)."""
    delta = np.minimum(rho - sigma, sigma_hi - rho)
    ok = (below_hi - below == 1) & (residual < delta) & (delta > 0.0)
    sin = np.clip(residual / np.where(delta > 0.0, delta, 1.0), 0.0, 1.0)
    bound = share * np.sqrt(1.0 - sin**2) - np.sqrt(np.clip(1.0 - share**2, 0.0, 1.0)) * sin
    return ok & (bound > SHARE_MIN)


def feed_numpy(plan: SweepPlan, asm: Assembled):
    """Steps 1-2 over the stacked configurations, and what the proof reads (n,) each: the
    static stiffness [N/m], the eigenvalue rho [rad^2/s^2] and residual of the unit vector z
    (n, nv, mass-reduced), the shifts either side and the eigenvalues counted below them, and
    whether the attempts settled (converged, one eigenvalue between the shifts)."""
    d, b, h = banded.band_blocks(plan, asm)
    n = d.shape[0]
    f = banded.factor(d, b)
    x = banded.solve_factored(f, h[:, :, None])[:, :, 0]
    static = 1.0 / np.einsum("ni,ni->n", h, x)
    z0 = x / np.linalg.norm(x, axis=1, keepdims=True)
    rho0 = np.einsum("ni,ni->n", z0, banded.band_matvec(d, b, z0))
    h_unit = h / np.linalg.norm(h, axis=1, keepdims=True)
    z, rho = z0.copy(), rho0.copy()
    sigma, sigma_hi = np.zeros(n), np.zeros(n)
    below, below_hi = np.zeros(n, dtype=int), np.zeros(n, dtype=int)
    residual = np.full(n, np.inf)
    done = np.zeros(n, dtype=bool)
    for attempt, (low, high) in enumerate(ATTEMPTS):
        todo = np.flatnonzero(~done)
        if not len(todo):
            break
        if attempt > 0:  # another mode than the load's: start again from the static shape
            again = todo[np.abs(np.einsum("ni,ni->n", h_unit[todo], z[todo])) < SHARE_MIN]
            z[again], rho[again] = z0[again], rho0[again]
        sig = (1.0 - low) * rho[todo]
        s_inv, g, neg = banded.factor_shifted(d[todo], b[todo], sig)
        zt = z[todo]
        active = np.ones(len(todo), dtype=bool)
        for _ in range(SOLVES_PER_FACTOR):  # each configuration until its own step is small
            a = np.flatnonzero(active)
            if not len(a):
                break
            # w = (A - sig E)^-1 z: rho(w) = sig + w.z / w.w, (A - rho E) w = z - (rho - sig) w
            y = banded.solve_shifted(s_inv[:, a], g[:, a], zt[a])
            yy = np.einsum("ni,ni->n", y, y)
            rn = sig[a] + np.einsum("ni,ni->n", y, zt[a]) / yy
            left = zt[a] - (rn - sig[a])[:, None] * y  # (A - rho E) w
            step = np.sqrt(np.einsum("ni,ni->n", left, left) / yy)
            zt[a] = y / np.sqrt(yy)[:, None]
            active[a] = ~(step < RESIDUAL * rn)
        az = banded.band_matvec(d[todo], b[todo], zt)  # the residual the proof uses, from A itself
        rt = np.einsum("ni,ni->n", zt, az)
        size = np.linalg.norm(banded.band_matvec(np.abs(d[todo]), np.abs(b[todo]), np.abs(zt)), axis=1)
        res = np.linalg.norm(az - rt[:, None] * zt, axis=1) + gamma(3 * d.shape[2] + 2) * (size + np.abs(rt))
        z[todo], rho[todo], residual[todo] = zt, rt, res
        # the count on the other side of rho: above for a shift below it, below for one above
        other = (1.0 + high) * rt if low > 0 else (1.0 - high) * rt
        neg2 = banded.negative_count(d[todo], b[todo], other)
        lo, hi, n_lo, n_hi = (sig, other, neg, neg2) if low > 0 else (other, sig, neg2, neg)
        sigma[todo], sigma_hi[todo], below[todo], below_hi[todo] = lo, hi, n_lo, n_hi
        done[todo] = (res < RESIDUAL * rt) & (lo < rt) & (rt < hi) & (n_hi - n_lo == 1)
    return static, rho, residual, sigma, sigma_hi, below, below_hi, done, z[:, :plan.nv]
