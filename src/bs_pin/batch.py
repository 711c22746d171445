"""The fast sweep path: one Pinocchio model per (support, segments, workpiece or not), then
every configuration of a sweep is only arrays.

What changes from one configuration to the next is the nut position and the workpiece: body
reference points, masses, inertias and bushing points. The topology, the velocity ordering and
the Jacobian structure do not. So, once per :class:`FastSweeper`:

- the URDF of a reference configuration is built into a Pinocchio model;
- for every bushing end, Pinocchio's frame Jacobian at the reference configuration is kept as a
  6 x 6 piece on its body's columns, ``J_ref = [[E, -[r_ref]x], [0, E]]``;

and per configuration (vectorised over a batch with numpy):

- the piece is corrected for the new lever arm only: ``J = J_ref - [[0, [r - r_ref]x], [0, 0]]``
  (rigid-body velocity transfer), lead row applied, ``K = sum J_rel^T diag(k) J_rel``;
- M is block diagonal (free bodies, reference point = centre of gravity): m E3 and the inertia
  about the moving centre of gravity by the parallel-axis theorem;
- the generalised eigenproblem is reduced with the block Cholesky factor of M,
  A = L^-1 K L^-T, and solved by LAPACK for the whole batch at once (numpy's stacked eigh);
- the static stiffness is one stacked solve K u = g.

Results equal the plain path (URDF + Pinocchio per configuration) to ~1e-12 (tests).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ModelError
from .layout import GROUND, LayoutBatch, Workpiece, build_layout_batch
from .machine import Machine
from .modal import RIGID_TOL, kind_of_coordinate
from .urdf import layout_to_urdf

CHUNK = 512  # configurations per stacked LAPACK call (bounds memory, keeps the cache warm)
DENSE_MAX_DOF = 96  # up to this many coordinates K is assembled as one D^T diag(k) D product


def _skew_batch(r: np.ndarray) -> np.ndarray:
    """[r]x for every row of r (n, 3) -> (n, 3, 3)."""
    out = np.zeros(r.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -r[..., 2], r[..., 1]
    out[..., 1, 0], out[..., 1, 2] = r[..., 2], -r[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -r[..., 1], r[..., 0]
    return out


@dataclass(frozen=True)
class SweepResult:
    """Per configuration: frequencies (n, nv) [Hz], feed-mode index and frequency, static
    axial stiffness [N/m]; shapes (n, nv, nv) mass-normalised columns and the mass matrices
    when asked for."""

    frequencies_hz: np.ndarray
    feed_mode: np.ndarray
    feed_frequency_hz: np.ndarray
    static_stiffness_n_per_m: np.ndarray
    shapes: np.ndarray | None = None
    mass: np.ndarray | None = None


class FastSweeper:
    """Sweeps of one machine, support and screw refinement, with or without a workpiece."""

    def __init__(self, machine: Machine, support: str = "fixed-fixed", segments: int = 3,
                 workpiece_side: float | None = None):
        from .engines import multibody  # Pinocchio: once, here

        self.machine, self.support, self.segments = machine, support, segments
        self.workpiece_side = workpiece_side
        mid = 0.5 * (machine.stroke.min + machine.stroke.max)
        wp = Workpiece(1.0, (0.0, 0.0), workpiece_side) if workpiece_side is not None else None
        self.reference = build_layout_batch(machine, [mid], support, [wp], segments)
        mb = multibody.load_multibody(layout_to_urdf(self.reference.at(0)))
        self.labels = mb.dof_labels
        self.nv = mb.model.nv
        self.columns = {body: self.labels.index((body, "x")) for body in self.reference.body_names}
        self.body_order = sorted(self.reference.body_names, key=lambda b: self.columns[b])
        if [self.columns[b] for b in self.body_order] != list(range(0, self.nv, 6)):
            raise ModelError("fast path: every body must be one free-flyer of 6 coordinates")
        self._prepare_stiffness(multibody.relative_jacobians_by_end(mb))
        self._prepare_mass()
        self.table_x = self.labels.index(("table", "x"))
        self.kind_of_dof = [kind_of_coordinate("table" if body == "table" else "screw", comp)
                            for body, comp in self.labels]

    def _prepare_stiffness(self, jacobians: list[tuple[np.ndarray, np.ndarray]]) -> None:
        """Index arrays of every bushing end and Pinocchio's 6 x 6 Jacobian pieces.

        Pieces are checked against the rigid-body transfer [[E, -[r]x], [0, E]]: the fast path
        relies on it to move a piece to a new lever arm.
        """
        refs = self.reference.reference_points()
        block = {body: self.columns[body] // 6 for body in self.reference.body_names}
        spring, blk, sign, pieces, levers, lead = [], [], [], [], [], []
        for index, (b, ends) in enumerate(zip(self.reference.bushings, jacobians)):
            for body, jac, sgn in ((b.body_a, ends[0], -1.0), (b.body_b, ends[1], 1.0)):
                if body == GROUND:
                    continue
                col = self.columns[body]
                piece = jac[:, col:col + 6]
                lever = b.point[0] - refs[body][0]
                expected = np.eye(6)
                expected[:3, 3:] = -_skew_batch(lever)
                if not np.allclose(piece, expected, atol=1e-12):
                    raise ModelError(f"fast path: Pinocchio's Jacobian of bushing {b.name!r} on {body!r} "
                                     "is not a rigid-body transfer of a world-aligned free body")
                spring.append(index), blk.append(block[body]), sign.append(sgn)
                pieces.append(piece), levers.append(lever), lead.append(b.lead)
        self.end_spring, self.end_block = np.array(spring), np.array(blk)
        self.end_sign, self.end_piece = np.array(sign), np.array(pieces)
        self.end_lever, self.end_lead = np.array(levers), np.array(lead)
        self.end_body = [self.body_order[i] for i in blk]
        # Every pair of ends of one spring adds J_e1^T diag(k) J_e2 to block (e1, e2) of K.
        pairs = [(e1, e2) for e1 in range(len(spring)) for e2 in range(len(spring)) if spring[e1] == spring[e2]]
        self.pair_first, self.pair_second = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
        targets = sorted({(blk[e1], blk[e2]) for e1, e2 in pairs})
        self.pair_sum = np.zeros((len(targets), len(pairs)))  # sums the pairs that land on one block
        for p, (e1, e2) in enumerate(pairs):
            self.pair_sum[targets.index((blk[e1], blk[e2])), p] = 1.0
        self.k_index = np.array([[(6 * bi + i) * self.nv + 6 * bj + j for i in range(6) for j in range(6)]
                                 for bi, bj in targets]).ravel()
        # Small models: all springs' deflections as one matrix D (6S x nv), K = D^T diag(k) D in one
        # product per configuration (a BLAS call beats many 6 x 6 products); large models: blocks.
        self.dense = self.nv <= DENSE_MAX_DOF
        # Rows of D whose stiffness is zero in the machine (the coupling's five, a guide's four,
        # ...) carry no energy: D keeps only the others (about half of them).
        k_ref = np.concatenate([b.stiffness[0] for b in self.reference.bushings])
        self.rows_kept = np.flatnonzero(k_ref != 0.0)
        self.rows_dropped = np.flatnonzero(k_ref == 0.0)
        rank = {g: r for r, g in enumerate(self.rows_kept)}
        d_index, src_index = [], []
        for e in range(len(spring)):
            for i in range(6):
                if 6 * spring[e] + i in rank:
                    d_index += [rank[6 * spring[e] + i] * self.nv + 6 * blk[e] + j for j in range(6)]
                    src_index += [36 * e + 6 * i + j for j in range(6)]
        self.d_index, self.d_src = np.array(d_index), np.array(src_index)
        self.d_rows = len(self.rows_kept)

    def _prepare_mass(self) -> None:
        """Where each body's mass and rotary inertia go in M (flat indices)."""
        self.m_trans_index = np.array([[(c + i) * self.nv + c + i for i in range(3)]
                                       for c in (self.columns[b] for b in self.body_order)]).ravel()
        self.m_rot_index = np.array([[(c + 3 + i) * self.nv + c + 3 + j for i in range(3) for j in range(3)]
                                     for c in (self.columns[b] for b in self.body_order)]).ravel()

    # ------------------------------------------------------------------ batches
    def layouts(self, strokes, workpieces=None) -> LayoutBatch:
        """The batch layout of these configurations (checked like any layout)."""
        if workpieces is not None and self.workpiece_side is None and any(w is not None for w in workpieces):
            raise ValueError("this sweeper was built without a workpiece")
        return build_layout_batch(self.machine, strokes, self.support, workpieces, self.segments)

    def matrices(self, batch: LayoutBatch) -> tuple[np.ndarray, np.ndarray]:
        """M and K (n, nv, nv) in Pinocchio's coordinate order."""
        n, nv = len(batch.strokes), self.nv
        refs_by_body = batch.reference_points()
        refs = np.stack([refs_by_body[b] for b in self.body_order], axis=1)  # (n, nb, 3)
        # M: m E3 and the inertia about the moving centre of gravity (parallel-axis theorem).
        m = np.zeros((n, nv * nv))
        eye3 = np.eye(3)
        trans, rot = [], []
        for body in self.body_order:
            parts = [p for p in batch.parts if p.body == body]
            inertia = np.zeros((n, 3, 3))
            for p in parts:
                d = p.centre - refs_by_body[body]
                inertia += (p.inertia[:, :, None] * eye3
                            + p.mass[:, None, None] * ((d * d).sum(axis=1)[:, None, None] * eye3
                                                       - d[:, :, None] * d[:, None, :]))
            total = sum(p.mass for p in parts)
            trans.append(np.repeat(total[:, None], 3, axis=1))
            rot.append(inertia.reshape(n, 9))
        m[:, self.m_trans_index] = np.concatenate(trans, axis=1)
        m[:, self.m_rot_index] = np.concatenate(rot, axis=1)
        # K: move each Pinocchio piece to its new lever arm, then sum J^T diag(k) J by blocks.
        points = np.stack([b.point for b in batch.bushings], axis=1)  # (n, S, 3)
        stiffness = np.stack([b.stiffness for b in batch.bushings], axis=1)  # (n, S, 6)
        shift = points[:, self.end_spring] - refs[:, self.end_block] - self.end_lever
        jac = np.broadcast_to(self.end_piece, (n,) + self.end_piece.shape).copy()
        jac[:, :, :3, 3:] -= _skew_batch(shift)
        jac[:, :, 0, :] += self.end_lead[:, None] * jac[:, :, 3, :]  # the nut's thread
        jac *= self.end_sign[:, None, None]
        flat_k = stiffness.reshape(n, -1)
        if self.dense and not np.any(flat_k[:, self.rows_dropped]):
            d = np.zeros((n, self.d_rows * nv))
            d[:, self.d_index] = jac.reshape(n, -1)[:, self.d_src]  # ends of one spring share its rows
            d = d.reshape(n, self.d_rows, nv)
            k = np.swapaxes(d, 1, 2) @ (flat_k[:, self.rows_kept, None] * d)
        else:
            weighted = stiffness[:, self.end_spring, :, None] * jac
            pair = np.swapaxes(jac[:, self.pair_first], 2, 3) @ weighted[:, self.pair_second]  # (n, P, 6, 6)
            blocks = self.pair_sum @ pair.reshape(n, len(self.pair_first), 36)  # (n, T, 36)
            k = np.zeros((n, nv * nv))
            k[:, self.k_index] = blocks.reshape(n, -1)
            k = k.reshape(n, nv, nv)
        return m.reshape(n, nv, nv), 0.5 * (k + np.swapaxes(k, 1, 2))

    def solve(self, batch: LayoutBatch, shapes: bool = False) -> SweepResult:
        """Modes, feed mode and static stiffness of every configuration of a batch."""
        n = len(batch.strokes)
        chunks = [batch] if n <= CHUNK else [_slice(batch, i, min(i + CHUNK, n)) for i in range(0, n, CHUNK)]
        return _join([self._solve_chunk(*self.matrices(chunk), shapes) for chunk in chunks])

    def _solve_chunk(self, m: np.ndarray, k: np.ndarray, keep_shapes: bool) -> SweepResult:
        n, nv = m.shape[0], self.nv
        nb = nv // 6
        # M's blocks are m E3 (translations) and a 3 x 3 inertia: L^-1 = E3 / sqrt(m) and the
        # inverse Cholesky factor of the inertia.
        rot = m.reshape(n, nb, 6, nb, 6)[:, np.arange(nb), 3:, np.arange(nb), 3:]  # (nb, n, 3, 3)
        masses = np.diagonal(m, axis1=1, axis2=2)[:, 0::6].T  # (nb, n)
        try:
            if np.any(masses <= 0):
                raise np.linalg.LinAlgError
            l_rot = np.linalg.inv(np.linalg.cholesky(rot))
        except np.linalg.LinAlgError:
            raise ModelError("a mass matrix of the sweep is not positive definite") from None
        blocks = np.zeros((n, nb, 6, 6))  # the 6 x 6 diagonal blocks of L^-1
        scale = 1.0 / np.sqrt(masses)  # (nb, n)
        for i in range(3):
            blocks[:, :, i, i] = scale.T
        blocks[:, :, 3:, 3:] = np.swapaxes(l_rot, 0, 1)
        # A = L^-1 K L^-T block by block: O(nv^2) work, not the O(nv^3) of full products
        a = (blocks @ k.reshape(n, nb, 6, nv)).reshape(n, nv, nb, 6)
        a = (np.swapaxes(a, 1, 2) @ np.swapaxes(blocks, 2, 3))  # (n, nb, nv, 6)
        a = np.ascontiguousarray(np.swapaxes(a, 1, 2).reshape(n, nv, nv))  # symmetric to round-off
        # The table-x coordinate is a translation: its row of L^-1 is e_t / sqrt(m_t), so
        # L^-1 g = e_t / sqrt(m_t) and the static deflection there is (A^-1)_tt / m_t.
        t = self.table_x
        e_t = np.zeros((n, nv, 1))
        e_t[:, t, 0] = 1.0
        try:
            x = np.linalg.solve(a, e_t)[:, :, 0]  # A^-1 e_t: also the start of the feed-mode search
        except np.linalg.LinAlgError:
            raise ModelError("a stiffness matrix of the sweep is singular (a free direction)") from None
        static = m[:, t, t] / x[:, t]
        if keep_shapes:
            eigenvalues, y = np.linalg.eigh(a)
            phi = (np.swapaxes(blocks, 2, 3) @ y.reshape(n, nb, 6, nv)).reshape(n, nv, nv)  # L^-T y
            feed = np.argmax(np.abs(phi[:, t, :]), axis=1)
        else:
            eigenvalues = np.linalg.eigvalsh(a)
            feed = self._feed_mode_targeted(a, eigenvalues, x)
            phi = None
        scale = np.maximum(np.abs(eigenvalues).max(axis=1, keepdims=True), np.finfo(float).tiny)
        omega2 = np.where(eigenvalues <= RIGID_TOL * scale, 0.0, eigenvalues)
        frequencies = np.sqrt(omega2) / (2.0 * np.pi)
        return SweepResult(frequencies, feed, frequencies[np.arange(n), feed], static,
                           phi, m if keep_shapes else None)

    def _feed_mode_targeted(self, a: np.ndarray, eigenvalues: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Index of the feed mode (largest |y_t|, y the unit eigenvectors of A) without all of them.

        The static shape x = A^-1 e_t is close to the feed mode; its Rayleigh quotient picks a
        candidate eigenvalue, one shifted inverse iteration (shift 1e-9 relative below it) gives that eigenvector y_c, and if
        y_c,t^2 > 1/2 no other mode can have a larger share (the y_j,t^2 sum to 1): the candidate
        is proven. Configurations where it is not (or the candidate is nearly degenerate) fall
        back to the full eigendecomposition.
        """
        n, nv = x.shape
        t = self.table_x
        rayleigh = np.einsum("ni,nij,nj->n", x, a, x) / np.einsum("ni,ni->n", x, x)
        candidate = np.argmin(np.abs(eigenvalues - rayleigh[:, None]), axis=1)
        lam = eigenvalues[np.arange(n), candidate]
        scale = np.abs(eigenvalues).max(axis=1)
        gaps = np.abs(eigenvalues - lam[:, None])
        gaps[np.arange(n), candidate] = np.inf
        separated = gaps.min(axis=1) > 1e-6 * scale
        shift = lam - 1e-9 * np.maximum(np.abs(lam), 1e-300)
        eye = np.eye(nv)
        z = np.linalg.solve(a - shift[:, None, None] * eye, x[:, :, None])[:, :, 0]
        share = z[:, t] ** 2 / np.einsum("ni,ni->n", z, z)
        proven = separated & np.isfinite(share) & (share > 0.5)
        if not proven.all():
            rest = ~proven
            _, y = np.linalg.eigh(a[rest])
            candidate = candidate.copy()
            candidate[rest] = np.argmax(np.abs(y[:, t, :]), axis=1)
        return candidate

    def mode_kinds(self, result: SweepResult, count: int) -> list[list[str]]:
        """Kind of each of the lowest ``count`` modes (largest kinetic-energy share by kind)."""
        if result.shapes is None or result.mass is None:
            raise ValueError("solve(..., shapes=True) first")
        phi = result.shapes[:, :, :count]
        energy = phi * np.einsum("nij,njm->nim", result.mass, phi)  # (n, nv, count)
        kinds = sorted(set(self.kind_of_dof))
        masks = np.array([[kd == kind for kd in self.kind_of_dof] for kind in kinds], dtype=float)
        by_kind = np.einsum("kd,ndm->nkm", masks, energy)
        winner = np.argmax(by_kind, axis=1)
        return [[kinds[w] for w in row] for row in winner]


def _slice(batch: LayoutBatch, i: int, j: int) -> LayoutBatch:
    """Configurations i..j-1 of a batch."""
    from dataclasses import replace

    parts = tuple(replace(p, mass=p.mass[i:j], centre=p.centre[i:j], inertia=p.inertia[i:j], dims=p.dims[i:j])
                  for p in batch.parts)
    springs = tuple(replace(b, point=b.point[i:j], stiffness=b.stiffness[i:j]) for b in batch.bushings)
    return replace(batch, strokes=batch.strokes[i:j], parts=parts, bushings=springs,
                   workpieces=batch.workpieces[i:j])


# ----------------------------------------------------------------- sweeps, in parallel too
_SWEEPERS: dict[tuple, FastSweeper] = {}  # one per process: the Pinocchio model is built once


def sweeper_for(machine: Machine, support: str, segments: int, side: float | None) -> FastSweeper:
    """The (cached) sweeper of this machine, support, screw and workpiece side."""
    key = (machine, support, segments, side)
    if key not in _SWEEPERS:
        _SWEEPERS[key] = FastSweeper(machine, support, segments, side)
    return _SWEEPERS[key]


def _side(workpieces) -> float | None:
    sides = {w.side for w in workpieces if w is not None}
    if len(sides) > 1:
        raise ValueError("one sweep takes one workpiece side")
    return sides.pop() if sides else None


def _solve_part(args) -> SweepResult:
    machine, support, segments, side, strokes, workpieces, shapes = args
    sweeper = sweeper_for(machine, support, segments, side)
    return sweeper.solve(sweeper.layouts(strokes, workpieces), shapes)


def _join(results: list[SweepResult]) -> SweepResult:
    """Results of consecutive chunks as one, in order."""
    if len(results) == 1:
        return results[0]
    names = ("frequencies_hz", "feed_mode", "feed_frequency_hz", "static_stiffness_n_per_m", "shapes", "mass")
    return SweepResult(*(np.concatenate([getattr(r, f) for r in results])
                         if getattr(results[0], f) is not None else None for f in names))


def sweep(machine: Machine, support: str, strokes, workpieces=None, segments: int = 3,
          shapes: bool = False, jobs: int = 1, progress=None) -> SweepResult:
    """Solve many configurations on the fast path, in order, on ``jobs`` processes.

    ``progress`` (optional) is called once per configuration as chunks finish.
    """
    strokes = list(np.atleast_1d(np.asarray(strokes, dtype=float)))
    workpieces = list(workpieces) if workpieces is not None else [None] * len(strokes)
    if len(workpieces) != len(strokes):
        raise ValueError(f"{len(workpieces)} workpieces for {len(strokes)} strokes")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        from .errors import BsPinError

        raise BsPinError(f"--jobs = {jobs!r}: must be a positive integer")
    side = _side(workpieces)
    step = max(1, min(CHUNK, -(-len(strokes) // (4 * jobs)) if jobs > 1 else CHUNK))
    tasks = [(machine, support, segments, side, strokes[i:i + step], workpieces[i:i + step], shapes)
             for i in range(0, len(strokes), step)]
    results = []
    if jobs == 1:
        iterator = map(_solve_part, tasks)
        pool = None
    else:
        import multiprocessing

        pool = multiprocessing.get_context("fork").Pool(jobs)
        iterator = pool.imap(_solve_part, tasks)  # imap keeps the order of the tasks
    try:
        for task, result in zip(tasks, iterator):
            results.append(result)
            if progress is not None:
                for _ in task[4]:
                    progress()
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    return _join(results)
