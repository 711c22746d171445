"""The study backend's steps 1-3 (:mod:`bs_pin.solvers.feed`) compiled by numba, one
configuration at a time in the band's storage ``ab[j, k] = A[j + k, j]`` (k <= w, the band's
half-width in coordinates): the pairs of ends summed straight into the band, LDL^T without
pivoting (its negative pivots are the Sturm count), triangular solves. The numpy version over
stacked blocks is the reference; the tests hold the two within 1e-12."""

from __future__ import annotations

import functools

import numpy as np

from .plan import PLAN_CACHE_SIZE, Assembled, SweepPlan

try:
    import numba
except ImportError:  # the optional dependency (bs_pin[fast]): the numpy version runs instead
    numba = None

AVAILABLE = numba is not None


def _jit(fn):
    return numba.njit(cache=True, nogil=True)(fn) if AVAILABLE else fn


@_jit
def _band(ends, stiff, end_spring, end_body, first, second, nv, w):
    """A = sum over pairs of ends J_e1^T diag(k) J_e2, lower band only."""
    ab = np.zeros((nv, w + 1))
    for p in range(first.shape[0]):
        e1, e2 = first[p], second[p]
        sp = end_spring[e1]
        r0, c0 = 6 * end_body[e1], 6 * end_body[e2]
        if r0 < c0:
            continue  # the upper triangle: the pair (e2, e1) gives its transpose
        for k in range(6):  # one spring component at a time: a guide or the coupling has few
            kk = stiff[sp, k]
            if kk == 0.0:
                continue
            for i in range(6):
                a = kk * ends[e1, k, i]
                if a == 0.0:
                    continue
                row = r0 + i
                for j in range(min(6, row - c0 + 1)):
                    ab[c0 + j, row - c0 - j] += a * ends[e2, k, j]
    return ab


@_jit
def _ldl(ab, last, sigma, work, pivots):
    """LDL^T of A - sigma E into ``work`` (L below the diagonal, unit diagonal implied) and
    ``pivots``; returns the number of negative pivots (-1: a zero pivot). Column j holds rows
    j..last[j] (the envelope: the factor fills nothing outside it)."""
    nv = ab.shape[0]
    work[:, :] = ab
    for j in range(nv):
        work[j, 0] -= sigma
    negative = 0
    for j in range(nv):
        dj = work[j, 0]
        if dj == 0.0:
            return -1
        if dj < 0.0:
            negative += 1
        pivots[j] = dj
        top = last[j] - j
        for i in range(1, top + 1):
            li = work[j, i] / dj
            for k in range(i, top + 1):
                work[j + i, k - i] -= li * work[j, k]
            work[j, i] = li
    return negative


@_jit
def _solve(work, last, pivots, r):
    """x = (L D L^T)^-1 r."""
    nv = work.shape[0]
    y = r.copy()
    for j in range(nv):
        yj = y[j]
        for k in range(1, last[j] - j + 1):
            y[j + k] -= work[j, k] * yj
    for j in range(nv):
        y[j] /= pivots[j]
    for j in range(nv - 1, -1, -1):
        s = y[j]
        for k in range(1, last[j] - j + 1):
            s -= work[j, k] * y[j + k]
        y[j] = s
    return y


@_jit
def _matvec(ab, last, z):
    nv = ab.shape[0]
    out = np.zeros(nv)
    for j in range(nv):
        out[j] += ab[j, 0] * z[j]
        for k in range(1, last[j] - j + 1):
            out[j + k] += ab[j, k] * z[j]
            out[j] += ab[j, k] * z[j + k]
    return out


@_jit
def _unit(v):
    s = 0.0
    for x in v:
        s += x * x
    return v / np.sqrt(s)


@_jit
def _kernel(ends, stiff, h, end_spring, end_body, first, second, last, w, attempts, tol, solves, share_min, gamma):
    n, nv = h.shape
    static = np.empty(n)
    rho_out = np.empty(n)
    residual = np.empty(n)
    sigma = np.zeros(n)
    sigma_hi = np.zeros(n)
    below = np.zeros(n, dtype=np.int64)
    below_hi = np.zeros(n, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    singular = np.zeros(n, dtype=np.bool_)
    shapes = np.empty((n, nv))
    work = np.empty((nv, w + 1))
    pivots = np.empty(nv)
    for c in range(n):
        ab = _band(ends[c], stiff[c], end_spring, end_body, first, second, nv, w)
        if _ldl(ab, last, 0.0, work, pivots) != 0:
            singular[c] = True
            continue
        x = _solve(work, last, pivots, h[c])
        static[c] = 1.0 / np.dot(h[c], x)
        z0 = _unit(x)
        rho0 = np.dot(z0, _matvec(ab, last, z0))
        h_norm = np.sqrt(np.dot(h[c], h[c]))
        z, rho = z0, rho0
        res = np.inf
        for a in range(attempts.shape[0]):
            if a > 0 and abs(np.dot(h[c], z)) < share_min * h_norm:
                z, rho = z0, rho0  # another mode than the load's: start again from the static shape
            sig = (1.0 - attempts[a, 0]) * rho
            neg = _ldl(ab, last, sig, work, pivots)
            if neg < 0:
                continue
            for _ in range(solves):
                # w = (A - sig E)^-1 z: rho(w) = sig + w.z / w.w, (A - rho E) w = z - (rho - sig) w
                y = _solve(work, last, pivots, z)
                yy = np.dot(y, y)
                rho = sig + np.dot(y, z) / yy
                step = np.sqrt(np.sum((z - (rho - sig) * y) ** 2) / yy)
                z = y / np.sqrt(yy)
                if step < tol * rho:
                    break
            az = _matvec(ab, last, z)  # the residual the proof uses, from A itself
            rho = np.dot(z, az)
            res = np.sqrt(np.sum((az - rho * z) ** 2))
            # plus the bound of its own rounding (gamma: gamma_k of the band's rows, from run())
            res += gamma * (np.sqrt(np.sum(_matvec(np.abs(ab), last, np.abs(z)) ** 2)) + abs(rho))
            # the count on the other side of rho: above for a shift below it, below for one above
            other = (1.0 + attempts[a, 1]) * rho if attempts[a, 0] > 0 else (1.0 - attempts[a, 1]) * rho
            neg2 = _ldl(ab, last, other, work, pivots)
            if attempts[a, 0] > 0:
                sigma[c], sigma_hi[c], below[c], below_hi[c] = sig, other, neg, neg2
            else:
                sigma[c], sigma_hi[c], below[c], below_hi[c] = other, sig, neg2, neg
            if res < tol * rho and sigma[c] < rho < sigma_hi[c] and below_hi[c] - below[c] == 1:
                done[c] = True
                break
        shapes[c] = z
        rho_out[c], residual[c] = rho, res
    return static, rho_out, residual, sigma, sigma_hi, below, below_hi, done, singular, shapes


@functools.lru_cache(maxsize=PLAN_CACHE_SIZE)  # per plan (equality is identity): 10 ms at N = 1000
def envelope(plan: SweepPlan) -> np.ndarray:
    """The last row of column j of A's lower triangle that can be non-zero (nv,): from the
    pairs of ends, the envelope of every row's first non-zero column (the LDL^T factor of a
    matrix fills only its envelope)."""
    nv = plan.nv
    first_col = np.arange(nv)
    for e1, e2 in zip(plan.pair_first, plan.pair_second):
        r0, c0 = 6 * plan.end_body[e1], 6 * plan.end_body[e2]
        if r0 >= c0:
            first_col[r0:r0 + 6] = np.minimum(first_col[r0:r0 + 6], c0)
    # last[j] = max {r : first_col[r] <= j}: the running maximum over rows sorted by first column
    last = np.full(nv, -1)
    np.maximum.at(last, first_col, np.arange(nv))
    out = np.maximum.accumulate(np.maximum(last, np.arange(nv))).astype(np.int64)
    out.setflags(write=False)
    return out


def run(plan: SweepPlan, asm: Assembled, attempts: tuple, residual: float, solves: int, share_min: float,
        rounding) -> tuple:
    """The kernel on one assembled chunk: what :func:`bs_pin.solvers.feed.feed_numpy` returns;
    ``rounding(k)`` bounds the rounding of a residual of rows of k - 2 terms
    (:func:`bs_pin.solvers.feed.gamma`)."""
    from ..errors import ModelError

    w = 6 * plan.width + 5  # the band's half width

    static, rho, res, sigma, sigma_hi, below, below_hi, done, singular, z = _kernel(
        np.ascontiguousarray(asm.ends), np.ascontiguousarray(asm.stiffness), np.ascontiguousarray(asm.h),
        plan.end_spring.astype(np.int64), plan.end_body.astype(np.int64), plan.pair_first.astype(np.int64),
        plan.pair_second.astype(np.int64), envelope(plan), w, np.array(attempts, dtype=float),
        residual, solves, share_min, rounding(2 * w + 3))
    if np.any(singular):
        raise ModelError("a stiffness matrix of the sweep is singular (a free direction)")
    return static, rho, res, sigma, sigma_hi, below, below_hi, done, z
