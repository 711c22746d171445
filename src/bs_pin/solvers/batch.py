"""The fast sweep path: one Pinocchio model per (machine, support, segments, workpiece or not),
then every configuration of a sweep is only arrays.

What changes from one configuration to the next is the nut position and the workpiece: body
reference points, masses, inertias, bushing points and the load point. The topology, the
velocity ordering and the Jacobian structure do not. The path is three pure steps:

1. :func:`plan_sweep` (cached per process by :func:`plan_for`) builds the URDF of a reference
   configuration into a Pinocchio model once, checks that every body is a world-aligned free
   flyer, and freezes into a :class:`SweepPlan` the index arrays, Pinocchio's frame Jacobian
   at every bushing end as a 6 x 6 piece on its body's columns,
   ``J_ref = [[E, -[r_ref]x], [0, E]]``, and ``d^T J_lin`` at the load point on its body's.
2. :func:`assemble` builds M, K and the load vector g of a whole :class:`LayoutBatch` with
   numpy: each piece is moved to its new lever arm only,
   ``J = J_ref - [[0, [r - r_ref]x], [0, 0]]`` (rigid-body velocity transfer), the lead row
   applied, ``K = sum J_rel^T diag(k) J_rel``; M is block diagonal (m E3 and the inertia about
   the moving centre of gravity, parallel-axis theorem); ``g = d^T J_lin(P)`` for a unit force
   along d at the load point P.
3. :func:`solve_batch` reduces ``K phi = omega^2 M phi`` with the block Cholesky factor
   ``M = L L^T`` to ``A y = omega^2 y``, ``A = L^-1 K L^-T``, ``phi = L^-T y``, and solves it by
   LAPACK for the whole batch at once (numpy's stacked eigvalsh / eigh). Every observable comes
   from g through ``h = L^-1 g``: the static stiffness ``1 / (g^T K^-1 g) = 1 / (h^T A^-1 h)``
   and the feed mode ``argmax_j |g^T phi_j| = argmax_j |h^T y_j|``.

:func:`sweep` runs the three over chunks of configurations, on one process or a pool.
Results equal the plain path (URDF + Pinocchio per configuration) to ~1e-12 (tests).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from ..errors import ArgumentError, BsPinError, ModelError
from ..model.layout import GROUND, LayoutBatch, Workpiece, build_layout_batch, workpieces_per_stroke
from ..model.machine import Machine
from ..modal import Label, coordinate_kinds, frequencies_from_eigenvalues, mode_kinds
from ..model.rigid import point_transfer, skew_batch
from ..model.urdf import layout_to_urdf

if TYPE_CHECKING:
    from multiprocessing.pool import Pool

CHUNK = 512  # configurations per stacked LAPACK call (bounds memory, keeps the cache warm)
DENSE_MAX_DOF = 96  # up to this many coordinates K is assembled as one D^T diag(k) D product
PLAN_CACHE_SIZE = 32  # plans kept per process: a study uses 2 supports x (with, without) workpiece
# The process pool (docs/performance.md, "Process pool"): a spawned worker costs 0.5-1.2 s to
# start (interpreter, numpy, Pinocchio, its plan) on the 2-core reference machine, so a pool
# starts only for sweeps estimated above POOL_MIN_SECONDS on one process. The estimate is
# SECONDS_PER_CONFIG[0] + SECONDS_PER_CONFIG[1] nv^3 a configuration, measured there (one BLAS
# thread: 48 us for nv = 24, 5.1 ms for nv = 204).
SECONDS_PER_CONFIG = (40e-6, 6e-10)
BANDED_SECONDS_PER_CONFIG = (5e-4, 8e-6)  # the banded path, a + b nv [s] (docs/performance.md)
POOL_MIN_SECONDS = 2.0
TASKS_PER_JOB = 8  # tasks per worker: the workers finish together although they start apart
TASK_SECONDS = 0.1  # but no task longer than this: a long last task leaves a worker idle


def _frozen(*arrays: np.ndarray) -> None:
    """The arrays made read-only: a plan is shared by every batch and must not change."""
    for a in arrays:
        a.setflags(write=False)


@dataclass(frozen=True, eq=False)
class SweepPlan:
    """Everything of a sweep that does not change from one configuration to the next.

    Built by :func:`plan_sweep`; its arrays are read-only. Coordinates are Pinocchio's velocity
    order: body ``body_order[i]`` owns columns 6i..6i+5 (ux, uy, uz, rx, ry, rz of its centre of
    gravity, world axes). Equality is identity (a plan is a cache entry, not a value).

    Attributes:
        machine, support, segments, workpiece_side: what the plan was built for
            (``workpiece_side`` [m], None: batches without a workpiece only).
        labels: (body, component) of each of the ``nv`` coordinates.
        body_order: the bodies in coordinate order.
        body_kinds: "screw" or "table" of each body of ``body_order``
            (:func:`bs_pin.model.layout.body_kind`).
        coordinate_kinds: :func:`bs_pin.modal.coordinate_kinds` of every coordinate.
        n_springs: bushings of every batch of this plan.
        end_spring, end_block, end_sign: per bushing end on a moving body: its spring, its
            body's block, -1 for end A and +1 for end B (delta = J_B q - J_A q).
        end_piece: (E, 6, 6) Pinocchio's Jacobian of each end on its body's columns at the
            reference configuration; end_lever (E, 3) [m] its lever arm P - c there.
        end_lead: (E,) [m/rad] the spring's lead coupling (delta_x += lead delta_rx).
        pair_first, pair_second, pair_sum, k_index: the block-wise K: every pair of ends of one
            spring, the sum of the pairs landing on one 6 x 6 block, the block's flat indices.
        dense: K as one D^T diag(k) D product (nv <= DENSE_MAX_DOF).
        rows_kept, rows_dropped: rows of the stacked deflection D with non-zero stiffness in
            the reference machine, and the others; d_index, d_src: where each piece entry goes
            in the flat D.
        m_trans_index, m_rot_index: flat indices of the masses and 3 x 3 inertias in M.
        load_body, load_block: the body the static load acts on and its block.
        load_direction: (3,) the load's unit direction, world axes.
        load_piece: (6,) d^T J_lin(P) of Pinocchio's load frame on the load body's columns at
            the reference configuration; load_lever (3,) [m] P - c there.
    """

    machine: Machine
    support: str
    segments: int
    workpiece_side: float | None
    labels: tuple[Label, ...]
    nv: int
    body_order: tuple[str, ...]
    body_kinds: tuple[str, ...]
    coordinate_kinds: tuple[str, ...]
    n_springs: int
    end_spring: np.ndarray
    end_block: np.ndarray
    end_sign: np.ndarray
    end_piece: np.ndarray
    end_lever: np.ndarray
    end_lead: np.ndarray
    pair_first: np.ndarray
    pair_second: np.ndarray
    pair_sum: np.ndarray
    k_index: np.ndarray
    dense: bool
    rows_kept: np.ndarray
    rows_dropped: np.ndarray
    d_index: np.ndarray
    d_src: np.ndarray
    m_trans_index: np.ndarray
    m_rot_index: np.ndarray
    load_body: str
    load_block: int
    load_direction: np.ndarray
    load_piece: np.ndarray
    load_lever: np.ndarray


@dataclass(frozen=True)
class SweepResult:
    """Per configuration: frequencies (n, k) [Hz] ascending (rigid modes 0 Hz), feed-mode
    index and frequency [Hz], static stiffness along the load [N/m]; shapes (n, nv, k)
    mass-normalised columns phi (phi^T M phi = E) and the mass matrices (n, nv, nv) (dense path)
    or the kinetic-energy terms phi_i (M phi)_i (n, nv, k) (banded path) when asked for.

    k = nv on the dense path (N < BANDED_MIN_SEGMENTS); the banded path of a refined screw
    gives the lowest modes only: at least 10, every one below 1 kHz, and the feed mode."""

    frequencies_hz: np.ndarray
    feed_mode: np.ndarray
    feed_mode_hz: np.ndarray
    static_axial_stiffness_n_per_m: np.ndarray
    shapes: np.ndarray | None = None
    mass: np.ndarray | None = None
    energy: np.ndarray | None = None
    coordinate_kinds: tuple[str, ...] | None = None


# ------------------------------------------------------------------------------ the plan
def plan_sweep(machine: Machine, support: str = "fixed-fixed", segments: int = 3,
               workpiece_side: float | None = None) -> SweepPlan:
    """The frozen plan of every sweep of this machine, support, screw and workpiece side [m].

    Builds the Pinocchio model of the mid-stroke configuration once and checks what the batched
    assembly relies on: every body is one free flyer of 6 world-aligned coordinates, and every
    Jacobian piece (bushing ends, load point) is the rigid transfer [[E, -[r]x], [0, E]].

    Raises:
        ModelError: the model is not of that form.
    """
    from ..engines import multibody  # Pinocchio: here only, once per plan

    mid = 0.5 * (machine.stroke.min + machine.stroke.max)
    wp = Workpiece(1.0, (0.0, 0.0), workpiece_side) if workpiece_side is not None else None
    reference = build_layout_batch(machine, [mid], support, [wp], segments)
    layout = reference.at(0)
    mb = multibody.load_multibody(layout_to_urdf(layout))
    labels, nv = tuple(mb.dof_labels), mb.model.nv
    columns = {body: labels.index((body, "x")) for body in reference.body_names}
    body_order = tuple(sorted(reference.body_names, key=lambda b: columns[b]))
    if [columns[b] for b in body_order] != list(range(0, nv, 6)):
        raise ModelError("fast path: every body must be one free-flyer of 6 coordinates")
    block = {body: columns[body] // 6 for body in body_order}
    refs = {body: r[0] for body, r in reference.reference_points().items()}
    springs = _plan_springs(reference, multibody.relative_jacobians_by_end(mb), block, refs, nv)
    kinds = dict(zip(reference.body_names, reference.body_kinds))

    # The load: Pinocchio's load frame, checked like the bushing pieces.
    load = layout.load
    load_block = block[load.body]
    direction = np.asarray(load.direction, dtype=float)
    g_ref = multibody.load_vector(mb)
    lever = np.asarray(load.point_world) - refs[load.body]
    piece = g_ref[6 * load_block:6 * load_block + 6].copy()
    expected = direction @ point_transfer(refs[load.body], load.point_world)[:3]
    others = np.delete(g_ref, np.s_[6 * load_block:6 * load_block + 6])
    if not np.allclose(piece, expected, atol=1e-12) or np.any(others):
        raise ModelError("fast path: Pinocchio's load vector is not a rigid-body transfer to the "
                         f"load point of {load.body!r}")
    if not np.allclose(lever, 0.0, atol=1e-12):
        # assemble() puts the default load point at the load body's centre of gravity, as
        # LayoutBatch.at() does: refuse a layout whose rule has moved it.
        raise ModelError(f"fast path: the layout's load point is not the centre of gravity of {load.body!r}")

    plan = SweepPlan(
        machine=machine, support=support, segments=segments, workpiece_side=workpiece_side,
        labels=labels, nv=nv, body_order=body_order, body_kinds=tuple(kinds[b] for b in body_order),
        coordinate_kinds=tuple(coordinate_kinds(labels, kinds)), n_springs=len(reference.bushings),
        **springs, **_plan_mass(body_order, columns, nv),
        load_body=load.body, load_block=load_block, load_direction=direction, load_piece=piece,
        load_lever=lever)
    _frozen(*(v for v in vars(plan).values() if isinstance(v, np.ndarray)))
    return plan


def _plan_springs(reference: LayoutBatch, jacobians: list[tuple[np.ndarray, np.ndarray]],
                  block: dict[str, int], refs: dict[str, np.ndarray], nv: int) -> dict:
    """Index arrays of every bushing end and Pinocchio's 6 x 6 Jacobian pieces.

    Pieces are checked against the rigid-body transfer [[E, -[r]x], [0, E]]: the assembly
    relies on it to move a piece to a new lever arm.
    """
    spring, blk, sign, pieces, levers, lead = [], [], [], [], [], []
    for index, (b, ends) in enumerate(zip(reference.bushings, jacobians)):
        for body, jac, sgn in ((b.body_a, ends[0], -1.0), (b.body_b, ends[1], 1.0)):
            if body == GROUND:
                continue
            col = 6 * block[body]
            piece = jac[:, col:col + 6]
            lever = b.point[0] - refs[body]
            if not np.allclose(piece, point_transfer(refs[body], b.point[0]), atol=1e-12):
                raise ModelError(f"fast path: Pinocchio's Jacobian of bushing {b.name!r} on {body!r} "
                                 "is not a rigid-body transfer of a world-aligned free body")
            spring.append(index), blk.append(block[body]), sign.append(sgn)
            pieces.append(piece), levers.append(lever), lead.append(b.lead)
    # Every pair of ends of one spring adds J_e1^T diag(k) J_e2 to block (e1, e2) of K.
    pairs = [(e1, e2) for e1 in range(len(spring)) for e2 in range(len(spring)) if spring[e1] == spring[e2]]
    targets = sorted({(blk[e1], blk[e2]) for e1, e2 in pairs})
    pair_sum = np.zeros((len(targets), len(pairs)))  # sums the pairs that land on one block
    for p, (e1, e2) in enumerate(pairs):
        pair_sum[targets.index((blk[e1], blk[e2])), p] = 1.0
    k_index = np.array([[(6 * bi + i) * nv + 6 * bj + j for i in range(6) for j in range(6)]
                        for bi, bj in targets]).ravel()
    # Rows of D whose stiffness is zero in the machine (the coupling's five, a guide's four,
    # ...) carry no energy: D keeps only the others (about half of them).
    k_ref = np.concatenate([b.stiffness[0] for b in reference.bushings])
    rows_kept = np.flatnonzero(k_ref != 0.0)
    rank = {g: r for r, g in enumerate(rows_kept)}
    d_index, d_src = [], []
    for e in range(len(spring)):
        for i in range(6):
            if 6 * spring[e] + i in rank:
                d_index += [rank[6 * spring[e] + i] * nv + 6 * blk[e] + j for j in range(6)]
                d_src += [36 * e + 6 * i + j for j in range(6)]
    return dict(end_spring=np.array(spring), end_block=np.array(blk), end_sign=np.array(sign),
                end_piece=np.array(pieces), end_lever=np.array(levers), end_lead=np.array(lead),
                pair_first=np.array([p[0] for p in pairs]), pair_second=np.array([p[1] for p in pairs]),
                pair_sum=pair_sum, k_index=k_index,
                # small models: all springs' deflections as one matrix D (kept rows x nv),
                # K = D^T diag(k) D in one product (a BLAS call beats many 6 x 6 products)
                dense=nv <= DENSE_MAX_DOF, rows_kept=rows_kept,
                rows_dropped=np.flatnonzero(k_ref == 0.0), d_index=np.array(d_index, dtype=int),
                d_src=np.array(d_src, dtype=int))


def _plan_mass(body_order: Sequence[str], columns: dict[str, int], nv: int) -> dict:
    """Where each body's mass and rotary inertia go in M (flat indices)."""
    cols = [columns[b] for b in body_order]
    return dict(m_trans_index=np.array([[(c + i) * nv + c + i for i in range(3)] for c in cols]).ravel(),
                m_rot_index=np.array([[(c + 3 + i) * nv + c + 3 + j for i in range(3) for j in range(3)]
                                      for c in cols]).ravel())


@functools.lru_cache(maxsize=PLAN_CACHE_SIZE)
def plan_for(machine: Machine, support: str = "fixed-fixed", segments: int = 3,
             side: float | None = None) -> SweepPlan:
    """:func:`plan_sweep`, cached per process (least recently used, PLAN_CACHE_SIZE plans):
    the Pinocchio model of a (machine, support, segments, workpiece side) is built once."""
    return plan_sweep(machine, support, segments, side)


def layout_batch(plan: SweepPlan, strokes, workpieces: Sequence[Workpiece | None] | None = None) -> LayoutBatch:
    """The batch layout of these configurations (nut positions [m], workpieces), checked like
    any layout and refused when the plan was built without a workpiece and one is given."""
    if workpieces is not None and plan.workpiece_side is None and any(w is not None for w in workpieces):
        raise ArgumentError("this sweep plan was built without a workpiece",
                            "workpiece", None, "a plan built with a workpiece")
    return build_layout_batch(plan.machine, strokes, plan.support,
                              list(workpieces) if workpieces is not None else None, plan.segments)


# ------------------------------------------------------------------------------ assembly
def assemble(plan: SweepPlan, batch: LayoutBatch,
             load_point: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""M, K (n, nv, nv) and the load vector G (n, nv) of every configuration of a batch, in the
    plan's coordinate order [kg, kg*m^2; N/m, N, N*m/rad; -, m].

    ``g = d^T T(P)[:3]`` on the load body's columns: the generalised force of a unit force along
    the plan's load direction d at the load point P, ``T(P) = [[E, -[r]x], [0, E]]``,
    r = P - c (the same rigid transfer that moves the bushing pieces).

    Args:
        load_point: (n, 3) or (3,) [m] P, world frame, on the plan's load body; default the
            layout's load point (:meth:`LayoutBatch.at`: the load body's centre of gravity).
    """
    if set(batch.body_names) != set(plan.body_order) or len(batch.bushings) != plan.n_springs:
        raise ValueError("the batch is not a layout of this sweep plan (other bodies or springs)")
    n, nv = len(batch.strokes), plan.nv
    props = batch.mass_properties()
    refs_by_body = {b: centre for b, (_, centre, _) in props.items()}
    refs = np.stack([refs_by_body[b] for b in plan.body_order], axis=1)  # (n, nb, 3)
    m = _mass(plan, props, len(batch.strokes))
    # K: move each Pinocchio piece to its new lever arm, then sum J^T diag(k) J.
    points = np.stack([b.point for b in batch.bushings], axis=1)  # (n, S, 3)
    stiffness = np.stack([b.stiffness for b in batch.bushings], axis=1)  # (n, S, 6)
    shift = points[:, plan.end_spring] - refs[:, plan.end_block] - plan.end_lever
    jac = np.broadcast_to(plan.end_piece, (n,) + plan.end_piece.shape).copy()
    jac[:, :, :3, 3:] -= skew_batch(shift)
    jac[:, :, 0, :] += plan.end_lead[:, None] * jac[:, :, 3, :]  # the nut's thread
    jac *= plan.end_sign[:, None, None]
    flat_k = stiffness.reshape(n, -1)
    if plan.dense and not np.any(flat_k[:, plan.rows_dropped]):
        d = np.zeros((n, len(plan.rows_kept) * nv))
        d[:, plan.d_index] = jac.reshape(n, -1)[:, plan.d_src]  # ends of one spring share its rows
        d = d.reshape(n, len(plan.rows_kept), nv)
        k = np.swapaxes(d, 1, 2) @ (flat_k[:, plan.rows_kept, None] * d)
    else:  # large models, or a batch with stiffness where the reference machine has none
        weighted = stiffness[:, plan.end_spring, :, None] * jac
        pair = np.swapaxes(jac[:, plan.pair_first], 2, 3) @ weighted[:, plan.pair_second]  # (n, P, 6, 6)
        blocks = plan.pair_sum @ pair.reshape(n, len(plan.pair_first), 36)  # (n, T, 36)
        k = np.zeros((n, nv * nv))
        k[:, plan.k_index] = blocks.reshape(n, -1)
        k = k.reshape(n, nv, nv)
    # G: the load piece moved to the load point like a bushing piece, d^T [[0, [s]x]] removed.
    c = refs_by_body[plan.load_body]
    p = c if load_point is None else np.broadcast_to(np.asarray(load_point, dtype=float), c.shape)
    g = np.zeros((n, nv))
    b0 = 6 * plan.load_block
    g[:, b0:b0 + 6] = plan.load_piece
    g[:, b0 + 3:b0 + 6] -= np.einsum("i,nij->nj", plan.load_direction, skew_batch(p - c - plan.load_lever))
    return m, 0.5 * (k + np.swapaxes(k, 1, 2)), g


def _mass(plan: SweepPlan, props: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]], n: int) -> np.ndarray:
    """M (n, nv, nv): m E3 and the inertia about the moving centre of gravity of every body,
    from :meth:`LayoutBatch.mass_properties`."""
    nv = plan.nv
    m = np.zeros((n, nv * nv))
    trans = [np.repeat(props[body][0][:, None], 3, axis=1) for body in plan.body_order]
    rot = [props[body][2].reshape(n, 9) for body in plan.body_order]
    m[:, plan.m_trans_index] = np.concatenate(trans, axis=1)
    m[:, plan.m_rot_index] = np.concatenate(rot, axis=1)
    return m.reshape(n, nv, nv)


# ------------------------------------------------------------------------------ the solve
def solve_batch(plan: SweepPlan, m: np.ndarray, k: np.ndarray, g: np.ndarray,
                shapes: bool = False) -> SweepResult:
    r"""Modes, feed mode and static stiffness of every (M, K, g) of a batch.

    M's blocks are m E3 and a 3 x 3 inertia, so ``L^-1`` is block diagonal (E3 / sqrt(m) and the
    inverse Cholesky factor of the inertia) and ``A = L^-1 K L^-T`` costs O(nv^2) a
    configuration. With ``h = L^-1 g`` and y the unit eigenvectors of A:

    - static stiffness ``k_s = 1 / (h^T A^-1 h)`` [N/m] (= 1 / g^T K^-1 g);
    - feed mode ``argmax_j |h^T y_j|`` (= ``argmax_j |g^T phi_j|``), found without the
      eigenvectors unless ``shapes`` (see :func:`_feed_mode_targeted`);
    - frequencies by :func:`bs_pin.modal.frequencies_from_eigenvalues` (one rigid-mode rule).

    Raises:
        ModelError: an M not positive definite, a singular K (a free direction), or a zero g.
    """
    n, nv = m.shape[0], plan.nv
    if m.shape != (n, nv, nv) or k.shape != (n, nv, nv) or g.shape != (n, nv):
        raise ValueError(f"solve_batch needs M, K (n, {nv}, {nv}) and G (n, {nv}), "
                         f"not {m.shape}, {k.shape}, {g.shape}")
    nb = nv // 6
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
    h = (blocks @ g.reshape(n, nb, 6, 1)).reshape(n, nv)  # L^-1 g
    if not np.all(np.any(h != 0.0, axis=1)):
        raise ModelError("the static load does no work on any coordinate (zero load vector): "
                         "there is no stiffness along it")
    try:
        x = np.linalg.solve(a, h[:, :, None])[:, :, 0]  # A^-1 h: also the start of the feed-mode search
    except np.linalg.LinAlgError:
        raise ModelError("a stiffness matrix of the sweep is singular (a free direction)") from None
    static = 1.0 / np.einsum("ni,ni->n", h, x)
    if shapes:
        eigenvalues, y = np.linalg.eigh(a)
        phi = (np.swapaxes(blocks, 2, 3) @ y.reshape(n, nb, 6, nv)).reshape(n, nv, nv)  # L^-T y
        feed = np.argmax(np.abs(np.einsum("ni,nij->nj", h, y)), axis=1)
    else:
        eigenvalues = np.linalg.eigvalsh(a)
        feed = _feed_mode_targeted(a, eigenvalues, x, h)
        phi = None
    frequencies, _ = frequencies_from_eigenvalues(eigenvalues)
    return SweepResult(frequencies, feed, frequencies[np.arange(n), feed], static,
                       phi, m if shapes else None)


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


def solve(plan: SweepPlan, batch: LayoutBatch, shapes: bool = False) -> SweepResult:
    """:func:`assemble` then :func:`solve_batch` over the batch, CHUNK configurations at a time
    (bounds the memory of the stacked arrays)."""
    n = len(batch.strokes)
    chunks = [batch] if n <= CHUNK else [batch.configurations(i, min(i + CHUNK, n)) for i in range(0, n, CHUNK)]
    return _join([solve_batch(plan, *assemble(plan, chunk), shapes=shapes) for chunk in chunks])


def sweep_mode_kinds(plan: SweepPlan | None, result: SweepResult, count: int) -> list[list[str]]:
    """Kind of each of the lowest ``count`` modes of every configuration: the kind holding the
    largest share of its kinetic energy phi_i (M phi)_i (:func:`bs_pin.modal.mode_kinds`).
    A banded result carries its energies and coordinate kinds (``plan`` unused)."""
    if result.energy is not None and result.coordinate_kinds is not None:
        return mode_kinds(result.energy[:, :, :count], result.coordinate_kinds).tolist()
    if plan is None or result.shapes is None or result.mass is None:
        raise ArgumentError("mode kinds need the shapes: solve with shapes=True first",
                            "shapes", None, "a result solved with shapes=True")
    phi = result.shapes[:, :, :count]
    energy = phi * np.einsum("nij,njm->nim", result.mass, phi)  # (n, nv, count)
    return mode_kinds(energy, plan.coordinate_kinds).tolist()


def _join(results: list[SweepResult]) -> SweepResult:
    """Results of consecutive chunks as one, in order."""
    if len(results) == 1:
        return results[0]
    names = ("frequencies_hz", "feed_mode", "feed_mode_hz", "static_axial_stiffness_n_per_m", "shapes", "mass",
             "energy")
    return SweepResult(*(np.concatenate([getattr(r, f) for r in results])
                         if getattr(results[0], f) is not None else None for f in names),
                       coordinate_kinds=results[0].coordinate_kinds)


# ----------------------------------------------------------------- sweeps, in parallel too
def _side(workpieces: Sequence[Workpiece | None]) -> float | None:
    sides = {w.side for w in workpieces if w is not None}
    if len(sides) > 1:
        raise ArgumentError("one sweep takes one workpiece side",
                            "workpieces", workpieces, "one workpiece side for the whole sweep")
    return sides.pop() if sides else None


BANDED_MIN_SEGMENTS = 24  # from here a sweep takes the banded path: it is the faster one (docs/performance.md)


def _solve_part(args: tuple) -> SweepResult:
    """One task of a sweep; in a pool worker the plan comes from that process's own cache."""
    machine, support, segments, side, strokes, workpieces, shapes = args
    if segments >= BANDED_MIN_SEGMENTS:
        return banded_sweep_part(machine, support, segments, side, strokes, workpieces, shapes)
    plan = plan_for(machine, support, segments, side)
    return solve(plan, layout_batch(plan, strokes, workpieces), shapes)


def banded_sweep_part(machine: Machine, support: str, segments: int, side: float | None, strokes,
                      workpieces, shapes: bool = False, count: int = 10) -> SweepResult:
    """A refined screw's sweep on the banded path (:mod:`bs_pin.solvers.banded`): the lowest modes."""
    from . import banded

    plan = banded.band_plan_for(machine, support, segments, side)
    if workpieces is not None and side is None and any(w is not None for w in workpieces):
        raise ArgumentError("this sweep plan was built without a workpiece",
                            "workpiece", None, "a plan built with a workpiece")
    batch = build_layout_batch(machine, strokes, support, list(workpieces) if workpieces is not None else None,
                               segments)
    r = banded.lowest_modes(plan, batch, count=count, shapes=shapes)
    return SweepResult(r.frequencies_hz, r.feed_mode, r.feed_mode_hz, r.static_axial_stiffness_n_per_m,
                       r.shapes, None, r.energy, plan.coordinate_kinds if shapes else None)


def task_size(n: int, nv: int, jobs: int) -> int | None:
    """Configurations per pool task of an n-configuration sweep of nv coordinates on ``jobs``
    processes, or None: solve it in this process (one job, or a sweep whose estimated time
    on one process, ``n c(nv)``, is below POOL_MIN_SECONDS, when the pool's start-up would cost
    more than it gains).

    Tasks: n / (TASKS_PER_JOB jobs) configurations, but none of more than TASK_SECONDS.
    """
    seconds = SECONDS_PER_CONFIG[0] + SECONDS_PER_CONFIG[1] * nv**3
    if nv >= 6 * (BANDED_MIN_SEGMENTS + 1):  # the banded path: O(nv)
        seconds = BANDED_SECONDS_PER_CONFIG[0] + BANDED_SECONDS_PER_CONFIG[1] * nv
    if jobs == 1 or n * seconds < POOL_MIN_SECONDS:
        return None
    return max(1, min(-(-n // (TASKS_PER_JOB * jobs)), math.ceil(TASK_SECONDS / seconds)))


# One BLAS thread per worker: the pool is the parallelism, and BLAS threads of several processes
# competing for the same cores make every stacked call slower (docs/performance.md).
WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _spawn_pool(processes: int) -> Pool:
    """A pool of fresh interpreters ("spawn": forking a process that has loaded Pinocchio and
    OpenBLAS's threads is unsafe), each with WORKER_ENV unless the caller's environment says
    otherwise. A spawned process inherits the environment of the moment it starts, so the
    variables are set only while the pool starts its workers."""
    import multiprocessing
    import os

    added = {k: v for k, v in WORKER_ENV.items() if k not in os.environ}
    os.environ.update(added)
    try:
        return multiprocessing.get_context("spawn").Pool(processes)
    finally:
        for k in added:
            os.environ.pop(k, None)


def sweep(machine: Machine, support: str, strokes, workpieces: Sequence[Workpiece | None] | None = None,
          segments: int = 3, shapes: bool = False, jobs: int = 1,
          progress: Callable[[], None] | None = None) -> SweepResult:
    """Solve many configurations (nut positions [m], workpieces) on the fast path, in order,
    on ``jobs`` processes.

    ``jobs`` > 1 starts a pool only for a sweep long enough to gain from it (:func:`task_size`).
    Its workers are spawned (:func:`_spawn_pool`) and each builds its plan once through
    :func:`plan_for`. The results are bit-identical to one process when BLAS runs one thread in
    every process (always for the paper's 24-coordinate model, which OpenBLAS does not thread);
    a multi-threaded BLAS in the calling process sums in another order than the one-thread
    workers, and results then agree to the eigensolver's accuracy (~1e-11 relative for the
    lowest frequencies of a 33-body screw). ``progress`` (optional) is called once per
    configuration as tasks finish.
    """
    strokes = list(np.atleast_1d(np.asarray(strokes, dtype=float)))
    workpieces = workpieces_per_stroke(workpieces, len(strokes))
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise BsPinError(f"jobs = {jobs!r}: must be a positive integer")
    side = _side(workpieces)
    step = task_size(len(strokes), 6 * (segments + 1), jobs)  # nv: N screw bodies and the table
    # with a progress bar, one process still works in pieces (about 20) so that the bar moves;
    # the batched solve gives every configuration the same numbers whatever the piece size
    size = step or (min(CHUNK, max(8, -(-len(strokes) // 20))) if progress is not None else CHUNK)
    tasks = [(machine, support, segments, side, strokes[i:i + size], workpieces[i:i + size], shapes)
             for i in range(0, len(strokes), size)]
    pool = None
    if step is None or len(tasks) == 1:
        iterator = map(_solve_part, tasks)
    else:
        pool = _spawn_pool(min(jobs, len(tasks)))
        iterator = pool.imap(_solve_part, tasks)  # imap keeps the order of the tasks
    results = []
    try:
        for task, result in zip(tasks, iterator):
            results.append(result)
            if progress is not None:
                for _ in task[4]:
                    progress()
    except BaseException:  # an interrupt or an error: end the workers now, leave none behind
        if pool is not None:
            pool.terminate()
            pool.join()
            pool = None
        raise
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    k = max(r.frequencies_hz.shape[1] for r in results)
    # banded tasks each keep the modes they needed (every one below 1 kHz): one k for the
    # sweep, by solving a task that kept fewer again for k
    results = [r if r.frequencies_hz.shape[1] == k else
               banded_sweep_part(*task[:-1], shapes=shapes, count=k) for r, task in zip(results, tasks)]
    return _join(results)
