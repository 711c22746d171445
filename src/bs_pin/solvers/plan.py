r"""What every sweep backend shares: one plan of bodies and spring ends, one batched assembly,
one result type.

What changes from one configuration of a sweep to the next is the nut position, the workpiece
and, for a batch of sampled machines, the stiffnesses and masses: body reference points,
masses, inertias, bushing points and stiffnesses, the load point. The bodies, the springs
between them and the velocity ordering do not. So:

1. :func:`plan_sweep` (cached per process by :func:`plan_for`) freezes into a :class:`SweepPlan`
   the bodies in band order (reverse Cuthill-McKee over the springs, so that the banded
   backend's blocks are narrow; any order serves the dense one) and, per bushing end on a
   moving body, its 6 x 6 Jacobian piece at a reference configuration,
   ``J_ref = [[E, -[r_ref]x], [0, E]]``. For a model the dense backend solves, the pieces are
   Pinocchio's frame Jacobians of the plan's URDF, checked to be that rigid transfer of a
   world-aligned free body; for a larger one (whose Pinocchio Data would cost 66 nv^3 bytes)
   they are the transfer itself.
2. :func:`assemble` moves each piece to its lever arm in every configuration,
   ``J = J_ref - [[0, [r - r_ref]x], [0, 0]]`` (rigid-body velocity transfer, exact), applies
   the lead row, and returns the pieces with the stiffnesses, the block-diagonal factor
   ``M = L L^T`` (``L^-1``: E3 / sqrt(m) and the inverse Cholesky factor of the inertia about
   the moving centre of gravity) and the load vector ``g = d^T J_lin(P)`` of a unit force along
   d at the load point P.
3. A backend reduces ``K phi = omega^2 M phi`` to ``A y = omega^2 y``,
   ``A = L^-1 K L^-T = sum (J L^-T)^T diag(k) (J L^-T)``, ``phi = L^-T y``, ``h = L^-1 g``, and
   returns a :class:`SweepResult`: the dense one (:mod:`bs_pin.solvers.dense`) by stacked
   LAPACK, the banded one (:mod:`bs_pin.solvers.banded`) by block Lanczos in O(N).
   :mod:`bs_pin.solvers.sweep` picks the backend and runs sweeps, in parallel too.

Nothing in the plan depends on a stiffness or a mass value except which spring components are
zero in its reference machine (the dense backend's shortcut, which checks it per batch): a
batch built from another machine with the same bodies and springs is solved with this plan.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ..errors import ArgumentError, ModelError
from ..modal import Label, coordinate_kinds
from ..model.layout import (
    COMPONENTS,
    GROUND,
    LayoutBatch,
    LoadPoint,
    Workpiece,
    build_layout_batch,
)
from ..model.machine import Machine
from ..model.rigid import point_transfer, skew_batch
from ..model.urdf import layout_to_urdf

PLAN_CACHE_SIZE = 32  # plans kept per process: a study uses 2 supports x (with, without) workpiece
DENSE_MAX_DOF = 96  # up to this many coordinates A is assembled as one D^T diag(k) D product
PINOCCHIO_MAX_DOF = 150  # up to here a plan takes its pieces from Pinocchio (its Data: 66 nv^3 = 0.2 GB)


@dataclass(frozen=True, eq=False)
class SweepPlan:
    """Everything of a sweep that does not change from one configuration to the next.

    Built by :func:`plan_of` (or :func:`plan_sweep` for a machine); its arrays are read-only.
    Coordinates in band order: body ``body_order[i]`` owns coordinates 6i..6i+5 (ux, uy, uz,
    rx, ry, rz of its centre of gravity, world axes). Equality is identity (a plan is a cache
    entry, not a value).

    Attributes:
        machine, support, segments, workpiece_side: what the plan was built for
            (``workpiece_side`` [m], None: batches without a workpiece only; machine None: a
            plan of one layout).
        labels, body_kinds, coordinate_kinds: of the ``nv`` coordinates (band order).
        pinocchio: the pieces are Pinocchio's frame Jacobians (else the rigid transfer).
        n_springs: bushings of every batch of this plan.
        end_spring, end_body, end_sign, end_lead: per bushing end on a moving body: its spring,
            its body's position in ``body_order``, -1 for end A and +1 for end B
            (delta = J_B q - J_A q), the spring's lead coupling [m/rad] (delta_x += lead delta_rx).
        end_piece: (E, 6, 6) the Jacobian of each end on its body's columns at the reference
            configuration; end_lever (E, 3) [m] its lever arm P - c there.
        pair_first, pair_second: the ends of one spring taken two by two (e1, e2).
        width, blocks, band_scatter: the banded backend's super-blocks of ``width`` bodies
            (the last padded with decoupled coordinates) and the 0/1 matrix summing the 36
            entries of every pair into their diagonal blocks D and sub-diagonal blocks B.
        rows_kept, rows_dropped, d_index, d_src: the dense shortcut (nv <= DENSE_MAX_DOF):
            rows of the stacked deflection D with non-zero stiffness in the reference machine
            and the others; where each piece entry goes in the flat D (empty above it).
        load_body: position of the body the static load acts on; load_direction (3,) its unit
            direction; load_piece (6,) d^T J_lin(P) on that body's columns at the reference
            configuration; load_lever (3,) [m] P - c there (kept in every configuration).
    """

    machine: Machine | None
    support: str
    segments: int
    workpiece_side: float | None
    labels: tuple[Label, ...]
    nv: int
    body_order: tuple[str, ...]
    body_kinds: tuple[str, ...]
    coordinate_kinds: tuple[str, ...]
    pinocchio: bool
    n_springs: int
    end_spring: np.ndarray
    end_body: np.ndarray
    end_sign: np.ndarray
    end_lead: np.ndarray
    end_piece: np.ndarray
    end_lever: np.ndarray
    pair_first: np.ndarray
    pair_second: np.ndarray
    width: int
    blocks: int
    band_scatter: scipy.sparse.csr_matrix
    rows_kept: np.ndarray
    rows_dropped: np.ndarray
    d_index: np.ndarray
    d_src: np.ndarray
    load_body: int
    load_direction: np.ndarray
    load_piece: np.ndarray
    load_lever: np.ndarray

    @property
    def size(self) -> int:
        """Coordinates per super-block of the banded backend."""
        return 6 * self.width

    @property
    def padded(self) -> int:
        """Coordinates including the padding of the last super-block."""
        return self.blocks * self.size

    @property
    def dense_shortcut(self) -> bool:
        """A is assembled as one D^T diag(k) D product (small models)."""
        return self.nv <= DENSE_MAX_DOF


@dataclass(frozen=True)
class SweepResult:
    """Results over n configurations, as arrays (row i: configuration i).

    Attributes:
        strokes_m: (n,) [m] nut-centre positions.
        frequencies_hz: (n, k) [Hz] ascending (rigid modes 0 Hz): all nv of them from the
            dense backend and the plain paths, the lowest from the banded one (at least 10,
            every one below 1 kHz and the first above, and the feed mode), none (k = 0) from
            the study backend (:mod:`bs_pin.solvers.feed`).
        feed_mode: (n,) 0-based position of the feed mode in each configuration's spectrum:
            the index into each row of ``frequencies_hz`` where that has it (the feed mode's
            *number*, as ``bs-pin`` prints it, is index + 1).
        feed_mode_hz: (n,) [Hz] the feed mode's frequency.
        static_axial_stiffness_n_per_m: (n,) [N/m] static stiffness along the load at the table.
        shapes: (n, nv, k) mass-normalised shapes phi (phi^T M phi = E), when asked for;
            energy (n, nv, k) their kinetic-energy terms phi_i (M phi)_i then; labels and
            coordinate_kinds of their nv coordinates.
        certified: (n,) True where every mode below the bound is proven found (the dense
            solvers: always; the banded one: its Sturm count).
        fallback: (n,) True where the banded backend needed a second try or the dense solver.
        feed_reduced: (n, nv) the feed mode's shape in mass-reduced coordinates y = L^T phi
            (unit length), with the shapes: what the feed mode's identity from one configuration
            to the next is judged by (:func:`bs_pin.solvers.sweep.feed_mode_switches`).
    """

    strokes_m: np.ndarray
    frequencies_hz: np.ndarray
    feed_mode: np.ndarray
    feed_mode_hz: np.ndarray
    static_axial_stiffness_n_per_m: np.ndarray
    shapes: np.ndarray | None = None
    energy: np.ndarray | None = None
    labels: tuple[Label, ...] | None = None
    coordinate_kinds: tuple[str, ...] | None = None
    certified: np.ndarray | None = None
    fallback: np.ndarray | None = None
    feed_reduced: np.ndarray | None = None

    def truncated(self, k: int) -> SweepResult:
        """The lowest k modes of every configuration (the feed mode must be among them)."""
        if np.any(self.feed_mode >= k):
            raise ModelError("internal: a feed mode beyond the modes kept")
        cut = (lambda a: None if a is None else a[:, :, :k])
        return SweepResult(self.strokes_m, self.frequencies_hz[:, :k], self.feed_mode, self.feed_mode_hz,
                           self.static_axial_stiffness_n_per_m, cut(self.shapes), cut(self.energy),
                           self.labels, self.coordinate_kinds, self.certified, self.fallback, self.feed_reduced)


ARRAYS = ("strokes_m", "frequencies_hz", "feed_mode", "feed_mode_hz", "static_axial_stiffness_n_per_m",
          "shapes", "energy", "certified", "fallback", "feed_reduced")


def join(results: Sequence[SweepResult]) -> SweepResult:
    """Results of consecutive batches (one k) as one, in order."""
    if len(results) == 1:
        return results[0]
    first = results[0]
    arrays = {f: (np.concatenate([getattr(r, f) for r in results]) if getattr(first, f) is not None else None)
              for f in ARRAYS}
    return SweepResult(**arrays, labels=first.labels, coordinate_kinds=first.coordinate_kinds)


# ------------------------------------------------------------------------------ the plan
def band_order(batch: LayoutBatch) -> tuple[list[str], int]:
    """The bodies in reverse Cuthill-McKee order of the spring graph, and the band's half-width
    in bodies (the largest distance, in that order, between the two bodies of a spring)."""
    names = list(batch.body_names)
    index = {b: i for i, b in enumerate(names)}
    rows, cols = [], []
    for b in batch.bushings:
        if b.body_a != GROUND and b.body_b != GROUND:
            rows += [index[b.body_a], index[b.body_b]]
            cols += [index[b.body_b], index[b.body_a]]
    graph = scipy.sparse.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(names),) * 2)
    order = [names[i] for i in reverse_cuthill_mckee(graph, symmetric_mode=True)]
    position = {b: i for i, b in enumerate(order)}
    width = max([abs(position[b.body_a] - position[b.body_b]) for b in batch.bushings
                 if b.body_a != GROUND and b.body_b != GROUND] or [1])
    return order, max(width, 1)


def plan_sweep(machine: Machine, support: str = "fixed-fixed", segments: int = 3,
               workpiece_side: float | None = None) -> SweepPlan:
    """The frozen plan of every sweep of this machine, support, screw and workpiece side [m],
    built at mid-stroke; with Pinocchio's pieces up to PINOCCHIO_MAX_DOF coordinates.

    Raises:
        ModelError: Pinocchio's model is not of the form the assembly relies on.
    """
    mid = 0.5 * (machine.stroke.min + machine.stroke.max)
    wp = Workpiece(1.0, (0.0, 0.0), workpiece_side) if workpiece_side is not None else None
    reference = build_layout_batch(machine, [mid], support, [wp], segments)
    nv = 6 * len(reference.body_names)
    pieces = _pinocchio_pieces(reference) if nv <= PINOCCHIO_MAX_DOF else None
    return plan_of(reference, machine, workpiece_side, pieces=pieces)


@functools.lru_cache(maxsize=PLAN_CACHE_SIZE)
def plan_for(machine: Machine, support: str = "fixed-fixed", segments: int = 3,
             side: float | None = None) -> SweepPlan:
    """:func:`plan_sweep`, cached per process (least recently used, PLAN_CACHE_SIZE plans):
    the Pinocchio model of a (machine, support, segments, workpiece side) is built once."""
    return plan_sweep(machine, support, segments, side)


def plan_of(reference: LayoutBatch, machine: Machine | None = None, workpiece_side: float | None = None,
            load: LoadPoint | None = None, pieces: tuple | None = None) -> SweepPlan:
    """The plan of the bodies and springs of ``reference`` (configuration 0 of any layout
    batch), its load ``load`` (default the layout's: along x at the table's centre of gravity).

    ``pieces`` (from :func:`_pinocchio_pieces`): Pinocchio's Jacobian piece of every bushing end
    and its load piece; None: the rigid transfers.
    """
    order, width = band_order(reference)
    position = {b: i for i, b in enumerate(order)}
    nb = len(order)
    nv = 6 * nb
    refs = {body: r[0] for body, r in reference.reference_points().items()}
    spring, body, sign, lead, piece, lever = [], [], [], [], [], []
    for index, b in enumerate(reference.bushings):
        for end, (name, sgn) in enumerate(((b.body_a, -1.0), (b.body_b, 1.0))):
            if name == GROUND:
                continue
            spring.append(index), body.append(position[name]), sign.append(sgn), lead.append(b.lead)
            lever.append(b.point[0] - refs[name])
            piece.append(point_transfer(refs[name], b.point[0]) if pieces is None else pieces[0][index][end])
    pairs = [(e1, e2) for e1 in range(len(spring)) for e2 in range(len(spring)) if spring[e1] == spring[e2]]
    load = load if load is not None else reference.at(0).load
    at = position[load.body]
    direction = np.asarray(load.direction, dtype=float)
    load_lever = np.asarray(load.point_world, dtype=float) - refs[load.body]
    load_piece = (direction @ point_transfer(refs[load.body], load.point_world)[:3] if pieces is None
                  else pieces[1])
    kinds = dict(zip(reference.body_names, reference.body_kinds))
    labels = tuple((b, c) for b in order for c in COMPONENTS)
    blocks = -(-nb // width)
    plan = SweepPlan(
        machine=machine, support=reference.support, segments=reference.segments, workpiece_side=workpiece_side,
        labels=labels, nv=nv, body_order=tuple(order), body_kinds=tuple(kinds[b] for b in order),
        coordinate_kinds=tuple(coordinate_kinds(list(labels), kinds)), pinocchio=pieces is not None,
        n_springs=len(reference.bushings), end_spring=np.array(spring, dtype=int),
        end_body=np.array(body, dtype=int), end_sign=np.array(sign), end_lead=np.array(lead),
        end_piece=np.array(piece).reshape(-1, 6, 6), end_lever=np.array(lever).reshape(-1, 3),
        pair_first=np.array([p[0] for p in pairs], dtype=int), pair_second=np.array([p[1] for p in pairs], dtype=int),
        width=width, blocks=blocks, band_scatter=_band_scatter(pairs, body, width, blocks),
        **_dense_rows(reference, spring, body, nv),
        load_body=at, load_direction=direction, load_piece=np.asarray(load_piece, dtype=float),
        load_lever=load_lever)
    for a in vars(plan).values():
        if isinstance(a, np.ndarray):
            a.setflags(write=False)
    return plan


def _band_scatter(pairs: list[tuple[int, int]], body: list[int], width: int, blocks: int) -> scipy.sparse.csr_matrix:
    """Where entry (i, j) of pair (e1, e2) lands: D (blocks, s, s) then B (blocks - 1, s, s), flat."""
    size = 6 * width
    n_d = blocks * size * size
    targets, sources = [], []
    for p, (e1, e2) in enumerate(pairs):
        b1, b2 = body[e1], body[e2]
        i1, i2 = b1 // width, b2 // width
        o1, o2 = 6 * (b1 % width), 6 * (b2 % width)
        if i1 == i2:
            base = i1 * size * size
        elif i1 == i2 + 1:
            base = n_d + i2 * size * size
        else:  # the upper triangle: B holds its transpose, added by the pair (e2, e1)
            continue
        for i in range(6):
            for j in range(6):
                targets.append(base + (o1 + i) * size + o2 + j)
                sources.append(36 * p + 6 * i + j)
    return scipy.sparse.csr_matrix((np.ones(len(targets)), (targets, sources)),
                                   shape=(n_d + (blocks - 1) * size * size, 36 * len(pairs)))


def _dense_rows(reference: LayoutBatch, spring: list[int], body: list[int], nv: int) -> dict:
    """The dense shortcut's index arrays: rows of the stacked deflection D whose stiffness is
    non-zero in the reference machine (the coupling's five zero rows, a guide's four, ... carry no
    energy: about half of them go) and where each end's piece entry lands in the flat D."""
    k_ref = np.concatenate([b.stiffness[0] for b in reference.bushings])
    rows_kept = np.flatnonzero(k_ref != 0.0)
    d_index: list[int] = []
    d_src: list[int] = []
    if nv <= DENSE_MAX_DOF:
        rank = {g: r for r, g in enumerate(rows_kept)}
        for e in range(len(spring)):
            for i in range(6):
                if 6 * spring[e] + i in rank:
                    d_index += [rank[6 * spring[e] + i] * nv + 6 * body[e] + j for j in range(6)]
                    d_src += [36 * e + 6 * i + j for j in range(6)]
    return dict(rows_kept=rows_kept, rows_dropped=np.flatnonzero(k_ref == 0.0),
                d_index=np.array(d_index, dtype=int), d_src=np.array(d_src, dtype=int))


def _pinocchio_pieces(reference: LayoutBatch) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray]:
    """Pinocchio's frame Jacobian of every bushing end (6 x 6 on its body's columns; None for
    the ground) and its load piece d^T J_lin(P) (6,), at configuration 0 of ``reference``.

    Checks what the assembly relies on: every body is one free flyer of 6 world-aligned
    coordinates, every piece the rigid transfer [[E, -[r]x], [0, E]] of its lever arm, the load
    point the load body's centre of gravity.

    Raises:
        ModelError: the model is not of that form.
    """
    from ..engines import multibody  # Pinocchio: here only, once per plan

    layout = reference.at(0)
    mb = multibody.load_multibody(layout_to_urdf(layout))
    labels, nv = tuple(mb.dof_labels), mb.model.nv
    columns = {body: labels.index((body, "x")) for body in reference.body_names}
    if sorted(columns.values()) != list(range(0, nv, 6)) or any(
            labels[columns[b] + i] != (b, c) for b in columns for i, c in enumerate(COMPONENTS)):
        raise ModelError("fast path: every body must be one free-flyer of 6 coordinates")
    refs = {body: r[0] for body, r in reference.reference_points().items()}
    ends = []
    for b, jacobians in zip(reference.bushings, multibody.relative_jacobians_by_end(mb)):
        pair = []
        for body, jac in zip((b.body_a, b.body_b), jacobians):
            if body == GROUND:
                pair.append(None)
                continue
            piece = jac[:, columns[body]:columns[body] + 6].copy()
            if not np.allclose(piece, point_transfer(refs[body], b.point[0]), atol=1e-12):
                raise ModelError(f"fast path: Pinocchio's Jacobian of bushing {b.name!r} on {body!r} "
                                 "is not a rigid-body transfer of a world-aligned free body")
            pair.append(piece)
        ends.append(tuple(pair))
    load = layout.load
    g = multibody.load_vector(mb)
    col = columns[load.body]
    piece = g[col:col + 6].copy()
    expected = np.asarray(load.direction) @ point_transfer(refs[load.body], load.point_world)[:3]
    if not np.allclose(piece, expected, atol=1e-12) or np.any(np.delete(g, np.s_[col:col + 6])):
        raise ModelError("fast path: Pinocchio's load vector is not a rigid-body transfer to the "
                         f"load point of {load.body!r}")
    if not np.allclose(np.asarray(load.point_world) - refs[load.body], 0.0, atol=1e-12):
        raise ModelError(f"fast path: the layout's load point is not the centre of gravity of {load.body!r}")
    return ends, piece


def layout_batch(plan: SweepPlan, strokes, workpieces: Sequence[Workpiece | None] | None = None,
                 machine: Machine | None = None) -> LayoutBatch:
    """The batch layout of these configurations (nut positions [m], workpieces) of the plan's
    machine (or ``machine``: one with the same bodies and springs, other values), checked like
    any layout and refused when the plan was built without a workpiece and one is given."""
    if workpieces is not None and plan.workpiece_side is None and any(w is not None for w in workpieces):
        raise ArgumentError("this sweep plan was built without a workpiece",
                            "workpiece", None, "a plan built with a workpiece")
    return build_layout_batch(machine if machine is not None else plan.machine, strokes, plan.support,
                              list(workpieces) if workpieces is not None else None, plan.segments)


# ------------------------------------------------------------------------------ the assembly
@dataclass(frozen=True)
class Assembled:
    """One batch of n configurations, assembled (plan coordinates).

    Attributes:
        strokes_m: (n,) [m].
        ends: (n, E, 6, 6) each bushing end's Jacobian J (lead row and sign applied) times its
            body's L^-T: the piece in the mass-reduced coordinates y = L^T q.
        stiffness: (n, S, 6) [N/m, N*m/rad] of every spring.
        l_inv: (n, nb, 6, 6) the diagonal blocks of L^-1, M = L L^T.
        h: (n, nv) L^-1 g, g the load vector.
    """

    strokes_m: np.ndarray
    ends: np.ndarray
    stiffness: np.ndarray
    l_inv: np.ndarray
    h: np.ndarray

    def pairs(self, plan: SweepPlan) -> np.ndarray:
        """(n, P, 6, 6) every pair of ends of one spring, ``J_e1^T diag(k) J_e2`` (reduced)."""
        weighted = self.stiffness[:, plan.end_spring, :, None] * self.ends
        return np.swapaxes(self.ends[:, plan.pair_first], 2, 3) @ weighted[:, plan.pair_second]

    def reduced(self, plan: SweepPlan) -> np.ndarray:
        """A = L^-1 K L^-T (n, nv, nv) [1/s^2], dense and symmetric.

        Small models (:attr:`SweepPlan.dense_shortcut`) stack every spring's reduced deflection
        rows into one D (kept rows x nv) and take ``A = D^T diag(k) D`` in one product (a BLAS
        call beats many 6 x 6 products); a batch with stiffness where the plan's reference
        machine has none, or a larger model, adds the pairs of ends block by block.
        """
        n, nv = self.h.shape
        flat_k = self.stiffness.reshape(n, -1)
        if plan.dense_shortcut and not np.any(flat_k[:, plan.rows_dropped]):
            d = np.zeros((n, len(plan.rows_kept) * nv))
            d[:, plan.d_index] = self.ends.reshape(n, -1)[:, plan.d_src]  # ends of one spring share its rows
            d = d.reshape(n, len(plan.rows_kept), nv)
            a = np.swapaxes(d, 1, 2) @ (flat_k[:, plan.rows_kept, None] * d)
        else:
            six = np.arange(6)
            rows = (6 * plan.end_body[plan.pair_first])[:, None, None] + six[None, :, None]  # (P, 6, 1)
            cols = (6 * plan.end_body[plan.pair_second])[:, None, None] + six[None, None, :]  # (P, 1, 6)
            flat = (rows * nv + cols).reshape(-1)  # every entry of every pair in the flat A
            a = np.zeros((n, nv * nv))
            for i, pair in enumerate(self.pairs(plan).reshape(n, -1)):
                a[i] = np.bincount(flat, weights=pair, minlength=nv * nv)
            a = a.reshape(n, nv, nv)
        return 0.5 * (a + np.swapaxes(a, 1, 2))

    def physical(self, plan: SweepPlan) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M, K (n, nv, nv) and g (n, nv) [kg, kg*m^2; N/m, N, N*m/rad; -, m]: L L^T, L A L^T, L h."""
        n, nb = self.h.shape[0], len(plan.body_order)
        l_blocks = np.linalg.inv(self.l_inv)  # (n, nb, 6, 6)
        m = np.zeros((n, nb, 6, nb, 6))
        m[:, np.arange(nb), :, np.arange(nb), :] = np.swapaxes(l_blocks @ np.swapaxes(l_blocks, 2, 3), 0, 1)
        a = self.reduced(plan).reshape(n, nb, 6, nb, 6)
        k = np.einsum("nbij,nbjck,ncmk->nbicm", l_blocks, a, l_blocks).reshape(n, 6 * nb, 6 * nb)
        g = (l_blocks @ self.h.reshape(n, nb, 6, 1)).reshape(n, 6 * nb)
        return m.reshape(n, 6 * nb, 6 * nb), 0.5 * (k + np.swapaxes(k, 1, 2)), g


def mass_factors(plan: SweepPlan, batch: LayoutBatch) -> tuple[np.ndarray, np.ndarray]:
    """Centres of gravity (n, nb, 3) [m] and the 6 x 6 blocks (n, nb, 6, 6) of L^-1, M = L L^T:
    E3 / sqrt(m) and the inverse Cholesky factor of the inertia about the centre of gravity
    (:meth:`LayoutBatch.mass_properties`).

    Raises:
        ModelError: a body without mass or with a rotary inertia not positive definite.
    """
    n = len(batch.strokes)
    props = batch.mass_properties()
    centres = np.stack([props[b][1] for b in plan.body_order], axis=1)
    mass = np.stack([props[b][0] for b in plan.body_order], axis=1)  # (n, nb)
    inertia = np.stack([props[b][2] for b in plan.body_order], axis=1)  # (n, nb, 3, 3)
    massless = np.flatnonzero(np.any(~(mass > 0), axis=0))
    if len(massless):
        raise ModelError(f"body {plan.body_order[massless[0]]!r} has no mass: its mass matrix is not positive definite")
    l_inv = np.zeros((n, len(plan.body_order), 6, 6))
    l_inv[:, :, [0, 1, 2], [0, 1, 2]] = 1.0 / np.sqrt(mass)[:, :, None]
    rotary = inverse_cholesky3(inertia)
    bad = np.flatnonzero(np.any(~np.isfinite(rotary), axis=(0, 2, 3)))
    if len(bad):
        raise ModelError(f"body {plan.body_order[bad[0]]!r}: its rotary inertia is not positive definite")
    l_inv[:, :, 3:, 3:] = rotary
    return centres, l_inv


def inverse_cholesky3(a: np.ndarray) -> np.ndarray:
    """``L^-1`` of ``a = L L^T`` for symmetric 3 x 3 matrices (..., 3, 3), in closed form: the
    stacked LAPACK calls cost ~1 us a matrix, 60 % of a refined screw's assembly. Not
    positive definite: NaN (the square root of a non-positive pivot) or inf."""
    with np.errstate(invalid="ignore", divide="ignore"):
        l11 = np.sqrt(a[..., 0, 0])
        l21, l31 = a[..., 1, 0] / l11, a[..., 2, 0] / l11
        l22 = np.sqrt(a[..., 1, 1] - l21 * l21)
        l32 = (a[..., 2, 1] - l31 * l21) / l22
        l33 = np.sqrt(a[..., 2, 2] - l31 * l31 - l32 * l32)
        out = np.zeros(a.shape)
        out[..., 0, 0], out[..., 1, 1], out[..., 2, 2] = 1.0 / l11, 1.0 / l22, 1.0 / l33
        out[..., 1, 0] = -l21 / (l11 * l22)
        out[..., 2, 1] = -l32 / (l22 * l33)
        out[..., 2, 0] = (l21 * l32 - l22 * l31) / (l11 * l22 * l33)
    return out


def assemble(plan: SweepPlan, batch: LayoutBatch, load_point: np.ndarray | None = None) -> Assembled:
    r"""Every configuration of ``batch`` in the plan's reduced coordinates (:class:`Assembled`).

    ``g = d^T T(P)[:3]`` on the load body's columns: the generalised force of a unit force along
    the plan's load direction d at the load point P, ``T(P) = [[E, -[r]x], [0, E]]``,
    r = P - c (the same rigid transfer that moves the bushing pieces).

    Args:
        load_point: (n, 3) or (3,) [m] P, world frame, on the plan's load body; default the
            point at the plan's load lever from the load body's centre of gravity (for a
            machine's plan: that centre, as :meth:`LayoutBatch.at` puts it).

    Raises:
        ArgumentError: the batch has other bodies or springs than the plan.
    """
    if set(batch.body_names) != set(plan.body_order) or len(batch.bushings) != plan.n_springs:
        raise ArgumentError("the batch is not a layout of this sweep plan (other bodies or springs)",
                            "batch", batch.machine_name, f"the {len(plan.body_order)} bodies and "
                            f"{plan.n_springs} springs of the plan")
    n = len(batch.strokes)
    centres, l_inv = mass_factors(plan, batch)
    points = np.stack([b.point for b in batch.bushings], axis=1)  # (n, S, 3)
    stiffness = np.stack([b.stiffness for b in batch.bushings], axis=1)  # (n, S, 6)
    shift = points[:, plan.end_spring] - centres[:, plan.end_body] - plan.end_lever
    jac = np.broadcast_to(plan.end_piece, (n,) + plan.end_piece.shape).copy()
    jac[:, :, :3, 3:] -= skew_batch(shift)
    jac[:, :, 0, :] += plan.end_lead[:, None] * jac[:, :, 3, :]  # the nut's thread
    jac *= plan.end_sign[:, None, None]
    # J L^-T, straight into A's coordinates: L^-T = diag(E3 / sqrt(m), R^T), R = L_I^-1
    jac[:, :, :, :3] *= l_inv[:, plan.end_body, 0, 0][:, :, None, None]
    jac[:, :, :, 3:] = jac[:, :, :, 3:] @ np.swapaxes(l_inv[:, plan.end_body, 3:, 3:], 2, 3)
    # g: the load piece moved to the load point like a bushing piece, d^T [[0, [s]x]] removed
    c = centres[:, plan.load_body]
    p = c + plan.load_lever if load_point is None else np.broadcast_to(np.asarray(load_point, dtype=float), c.shape)
    g = np.broadcast_to(plan.load_piece, (n, 6)).copy()
    g[:, 3:] -= np.einsum("i,nij->nj", plan.load_direction, skew_batch(p - c - plan.load_lever))
    h = np.zeros((n, plan.nv))
    at = 6 * plan.load_body
    h[:, at:at + 6] = (l_inv[:, plan.load_body] @ g[:, :, None])[:, :, 0]
    return Assembled(np.asarray(batch.strokes, dtype=float), jac, stiffness, l_inv, h)
