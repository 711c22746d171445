"""Three-way validation of the lumped idealisation: the paper's three-block model, the refined
rigid-finite-element multibody model and the OpenSees FE model (docs/model.md, "Findings": finding 7).

- The primary validation uses the studies' nut, ``nut.model = "lead"``, on all three models
  (in the FE the thread is built of springs on the ball circle, :func:`bs_pin.engines.fe.lead_nut_springs`);
  the secondary one the paper's literal diagonal nut with ``nut.torsion = k_ax (p/2 pi)^2``
  (:func:`diagonal_nut_machine`) on all three.
- The nut contact (``nut.screw_contact``: rigid, centre, distributed) is a modelling choice the
  data does not decide: its spread on the feed mode and the first lateral mode is reported as a
  modelling uncertainty (:func:`contact_spread`).
- The FE reference keeps the screw rigid over the nut block (``rigid_nut``), the nut
  idealisation all the lumped models share; the FE with a flexible screw under the nut is
  reported beside it as a sensitivity (it is 2-4 % lower on the feed mode).
- Modes are paired by the modal assurance criterion on the shared points (bearings, screw
  block centres, the nut point on the screw, the table's centre of gravity), one-to-one by
  :func:`scipy.optimize.linear_sum_assignment`, not by rank; FE modes within CLUSTER_TOL (0.5 %)
  of each other as one subspace (:func:`pair_modes`): either model may mix nearly repeated modes.
- The refined model's N is chosen by the one refinement rule of the package,
  :func:`bs_pin.solvers.analysis.auto_segments` (``--segments auto``): the smallest N of 8, 16, 32, ...
  whose first ten frequencies move less than 0.5 % from N to 2N.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .. import modal
from ..errors import ArgumentError
from ..solvers.analysis import Analysis, analyse, auto_segments
from ..engines import fe
from ..engines.lumped import merged_mass_properties
from ..model.layout import COMPONENTS, Layout, Workpiece, build_layout
from ..model.machine import Machine
from ..model.rigid import point_transfer
from .paper import even_points

COMPARED_MODES = 10
FEED_CRITERION = 0.10  # the paper's: lumped feed mode within 10 % of FE
REFINED_CRITERION = 0.02  # refined multibody vs FE, first ten paired modes


NUT_MODELS_VALIDATED = ("lead", "diagonal")  # the primary validation first
CONTACTS = ("rigid", "centre", "distributed")


def diagonal_nut_machine(machine: Machine) -> Machine:
    """The machine with the paper's diagonal nut and k_rx = k_ax (p / 2 pi)^2 [N*m/rad]."""
    torsion = machine.nut.axial * (machine.screw.lead / (2.0 * math.pi)) ** 2
    return dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, model="diagonal", torsion=torsion))


def nut_model_machine(machine: Machine, nut_model: str) -> Machine:
    """The machine with the lead-coupled nut (as the studies use it) or the diagonal one."""
    if nut_model not in NUT_MODELS_VALIDATED:
        raise ArgumentError(f"nut_model must be one of {NUT_MODELS_VALIDATED}, not {nut_model!r}",
                            "nut_model", nut_model, f"one of {NUT_MODELS_VALIDATED}")
    if nut_model == "diagonal":
        return diagonal_nut_machine(machine)
    return dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, model="lead"))


def contact_machine(machine: Machine, contact: str) -> Machine:
    """The machine with ``nut.screw_contact = contact``."""
    return dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, screw_contact=contact))


def shapes_at_points(layout: Layout, shapes: np.ndarray, labels: Sequence[tuple[str, str]],
                     points) -> np.ndarray:
    """Mode shapes (columns; coordinates ``labels`` = (body, component)) of a lumped or
    multibody model at world points (rows: 6 per point), so that two models' shapes have the
    same rows and can be paired by MAC.

    A point of the table (``point.body == "table"``) belongs to the table; a point on the screw
    axis to the screw body whose extent contains it (any N). (u_P, theta) = T_body(P) q_body.
    """
    index = {label: i for i, label in enumerate(labels)}
    rows = []
    for p in points:
        body = layout.body("table") if p.body == "table" else _screw_body_at(layout, p.point_world[0])
        centre = merged_mass_properties(body)[1]
        q = shapes[[index[(body.name, c)] for c in COMPONENTS]]
        rows.append(point_transfer(centre, np.asarray(p.point_world)) @ q)
    return np.vstack(rows)


def _screw_body_at(layout: Layout, x: float):
    for body in layout.bodies:
        part = body.parts[0]
        if body.kind == "screw" and part.centre_world[0] - part.dims[1] / 2 - 1e-12 <= x <= \
                part.centre_world[0] + part.dims[1] / 2 + 1e-12:
            return body
    raise ArgumentError(f"no screw body at x = {x}", "x", x, "a point on the screw")


def mac_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion MAC_ij = |a_i . b_j|^2 / (|a_i|^2 |b_j|^2) of two shape sets
    (columns). Rows mix metres and radians: the values are a pairing aid, not a metric."""
    num = np.abs(a.T @ b) ** 2
    denominator = np.outer(np.sum(a * a, axis=0), np.sum(b * b, axis=0))
    # a mode that does not move at the compared points (the motor rotor alone) pairs with nothing
    return np.divide(num, denominator, out=np.zeros_like(num), where=denominator > 0.0)


CLUSTER_TOL = 5e-3  # reference modes closer than this (relative) are paired as one subspace


def subspace_mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per column of ``b``: |P b_j|^2 / |b_j|^2, P the orthogonal projector on the span of the
    columns of ``a`` (the MAC of b_j with a subspace; with one column, the MAC)."""
    q, r = np.linalg.qr(a)
    q = q[:, np.abs(np.diag(r)) > 1e-12 * max(float(np.abs(r).max(initial=0.0)), 1e-300)]
    num = np.sum((q.T @ b) ** 2, axis=0)
    den = np.sum(b * b, axis=0)
    return np.divide(num, den, out=np.zeros_like(num), where=den > 0.0)


def pair_modes(reference: np.ndarray, other: np.ndarray, count: int, reference_hz: np.ndarray | None = None,
               other_hz: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """For the first ``count`` reference modes: the index of the paired other mode and the MAC,
    one-to-one (Hungarian assignment on the MAC).

    Given both frequency lists, reference modes within CLUSTER_TOL of each other are paired as a
    cluster: its partners are the other modes that lie best in the span of its shapes (a
    subspace MAC, the number returned for them), assigned to its modes in frequency order. Two
    models may mix nearly repeated modes differently (a lateral pair at the axial mode's
    frequency), and one-to-one MAC on such mixtures can pair a mode with a far one."""
    from scipy.optimize import linear_sum_assignment

    by_frequency = reference_hz is not None and other_hz is not None
    groups = modal.clusters(reference_hz[:count], CLUSTER_TOL) if by_frequency else [[j] for j in range(count)]
    rows = [g for g, members in enumerate(groups) for _ in members]  # a row per member of each group
    score = np.array([subspace_mac(reference[:, members], other) for members in groups])
    r, c = linear_sum_assignment(-score[rows])
    group_of = np.array(rows)[r]
    index, mac = np.empty(count, dtype=int), np.empty(count)
    for g, members in enumerate(groups):
        partners = c[group_of == g]
        if by_frequency:
            partners = partners[np.argsort(np.asarray(other_hz)[partners], kind="stable")]
        index[members] = partners
        mac[members] = score[g, partners]
    return index, mac


@dataclass(frozen=True)
class ValidationRow:
    """One configuration: the first FE modes and their partners in the two lumped models."""

    stroke_m: float
    support: str
    workpiece_kg: float
    fe_hz: np.ndarray
    lumped_hz: np.ndarray
    lumped_mac: np.ndarray
    refined_hz: np.ndarray
    refined_mac: np.ndarray
    fe_feed_hz: float
    fe_flexible_nut_feed_hz: float
    lumped_feed_hz: float
    refined_feed_hz: float

    @property
    def feed_error_lumped(self) -> float:
        return abs(self.lumped_feed_hz / self.fe_feed_hz - 1.0)

    @property
    def refined_errors(self) -> np.ndarray:
        return np.abs(self.refined_hz / self.fe_hz - 1.0)

    @property
    def lumped_errors(self) -> np.ndarray:
        return np.abs(self.lumped_hz / self.fe_hz - 1.0)


def refined_analyses(machine: Machine, strokes, support: str, workpiece: Workpiece | None,
                     segments: int) -> list[tuple[Layout, Analysis]]:
    """The refined multibody model at every stroke: one Pinocchio model, batched (fast path)."""
    from ..solvers.analysis import analyse_system
    from ..solvers.plan import assemble, layout_batch, plan_for
    from ..modal import System

    plan = plan_for(machine, support, segments, workpiece.side if workpiece else None)
    batch = layout_batch(plan, strokes, [workpiece] * len(strokes))
    mass, stiffness, load = assemble(plan, batch).physical(plan)
    kinds = dict(zip(plan.body_order, plan.body_kinds))
    out = []
    for i in range(len(strokes)):
        system = System(mass[i], stiffness[i], load[i], list(plan.labels))
        out.append((batch.at(i), analyse_system(system, kinds)))
    return out


def validate_configuration(machine: Machine, stroke: float, support: str, workpiece: Workpiece | None,
                           refined: tuple[Layout, Analysis], fe_elements_per_metre: float = 40.0) -> ValidationRow:
    """FE vs the paper's lumped model vs the refined multibody model at one configuration."""
    paper = build_layout(machine, stroke, support, workpiece)
    reference = fe.fe_modes(paper, machine.screw, fe_elements_per_metre, n_modes=COMPARED_MODES + 10,
                            rigid_nut=True)
    flexible = fe.fe_modes(paper, machine.screw, fe_elements_per_metre, n_modes=COMPARED_MODES + 2)
    lumped = analyse(paper, "lumped")
    refined_layout, refined_analysis = refined
    fe_hz = reference.frequencies_hz
    li, lm = pair_modes(reference.shapes, shapes_at_points(paper, lumped.modes.shapes, lumped.system.labels,
                                                           reference.points), COMPARED_MODES,
                        fe_hz, lumped.modes.frequencies_hz)
    ri, rm = pair_modes(reference.shapes, shapes_at_points(refined_layout, refined_analysis.modes.shapes,
                                                           refined_analysis.system.labels, reference.points),
                        COMPARED_MODES, fe_hz, refined_analysis.modes.frequencies_hz)
    return ValidationRow(stroke, support, workpiece.mass if workpiece else 0.0,
                         reference.frequencies_hz[:COMPARED_MODES],
                         lumped.modes.frequencies_hz[li], lm, refined_analysis.modes.frequencies_hz[ri], rm,
                         reference.feed_mode_hz, flexible.feed_mode_hz,
                         lumped.feed_mode_hz, refined_analysis.feed_mode_hz)


@dataclass(frozen=True)
class Validation:
    """The validation of one nut model: a row per configuration, the refined screw's N and its
    convergence history at the middle stroke (``convergence_support``: fixed-fixed, or fixed-floating
    on an axis that cannot be mounted fixed-fixed; no workpiece: every N tried by
    :func:`~bs_pin.solvers.analysis.auto_segments`, the last one 2N), where the FE frequencies of the
    convergence plot are that row's FE frequencies."""

    rows: list[ValidationRow]
    segments: int
    convergence: list[tuple[int, np.ndarray]]
    fe_reference_hz: np.ndarray  # FE frequencies at the convergence configuration (= its row's fe_hz)
    lumped_reference_hz: np.ndarray  # the paper's 3-block model there (the convergence plot's N = 3)
    nut_model: str
    segments_rule: str  # how N was chosen (Refinement.rule), as printed
    convergence_support: str = "fixed-fixed"  # the mounting of the convergence configuration

    @property
    def max_feed_error_lumped_vs_fe(self) -> float:
        return max(r.feed_error_lumped for r in self.rows)

    @property
    def max_error_refined_vs_fe_first10(self) -> float:
        return float(max(r.refined_errors.max() for r in self.rows))

    @property
    def max_error_lumped_vs_fe_first10(self) -> float:
        return float(max(r.lumped_errors.max() for r in self.rows))


def validate(machine: Machine, strokes: np.ndarray | None = None, progress=None,
             nut_model: str = "lead") -> Validation:
    """The whole validation of one nut model (``"lead"``, the studies' nut, or ``"diagonal"``)
    over the stroke, the paper's supports the machine can take, without and with the workpiece;
    the screw rigid over the nut (``nut.screw_contact = "rigid"``) on every model."""
    m = contact_machine(nut_model_machine(machine, nut_model), "rigid")
    if strokes is None:
        strokes = even_points(m.stroke.min, m.stroke.max, 5)
    mid = float(strokes[len(strokes) // 2])
    supports = m.paper_mountings
    first = supports[0]  # the convergence's mounting: fixed-fixed where the axis takes it
    refinement = auto_segments(m, mid, first)
    segments = refinement.segments
    history = [(n, np.array(f)) for n, f in refinement.history]
    wp = Workpiece(m.workpiece.mass, (0.0, 0.0), m.workpiece.side)
    rows = []
    for support in supports:
        for workpiece in (None, wp):
            refined = refined_analyses(m, strokes, support, workpiece, segments)
            for s, one in zip(strokes, refined):
                rows.append(validate_configuration(m, float(s), support, workpiece, one))
                if progress is not None:
                    progress()
    middle = next(r for r in rows if r.stroke_m == mid and r.support == first and r.workpiece_kg == 0.0)
    lumped = analyse(build_layout(m, mid, first), "lumped").modes.frequencies_hz
    return Validation(rows, segments, history, middle.fe_hz, lumped, nut_model, refinement.rule, first)


@dataclass(frozen=True)
class ContactRow:
    """Feed mode and first lateral mode [Hz] of each nut contact at one stroke and support
    (refined multibody screw, N bodies), and of the FE with each contact it can build."""

    stroke_m: float
    support: str
    feed_hz: dict[str, float]
    lateral_hz: dict[str, float]
    fe_feed_hz: dict[str, float]

    @property
    def feed_spread(self) -> float:
        """(max - min) / min of the feed-mode frequency over the contacts."""
        return _spread(self.feed_hz)

    @property
    def lateral_spread(self) -> float:
        return _spread(self.lateral_hz)


def _spread(values: dict[str, float]) -> float:
    v = np.array(list(values.values()))
    return float((v.max() - v.min()) / v.min())


@dataclass(frozen=True)
class ContactSpread:
    """The modelling uncertainty of the nut contact: rows over the stroke, both supports."""

    rows: list[ContactRow]
    segments: int
    nut_model: str

    @property
    def max_feed_spread(self) -> float:
        return max(r.feed_spread for r in self.rows)

    @property
    def max_lateral_spread(self) -> float:
        return max(r.lateral_spread for r in self.rows)


def first_lateral_hz(result: Analysis) -> float:
    """[Hz] the lowest elastic mode classified as lateral (y or z)."""
    return next(float(result.modes.frequencies_hz[j]) for j in range(len(result.modes.frequencies_hz))
                if not result.modes.rigid[j] and result.mode_info(j).kind.startswith("lateral"))


def contact_spread(machine: Machine, strokes, segments: int, progress=None) -> ContactSpread:
    """Feed mode and first lateral mode with each nut contact (rigid, centre, distributed) on
    the refined screw of N = ``segments`` bodies, the machine's nut model, no workpiece; and the
    FE feed mode of the rigid and the centre contact (the FE screw is rigid over the nut, or a
    beam through it with the nut spring at its centre) and of the distributed one."""
    rows = []
    for support in machine.paper_mountings:
        per_contact = {c: refined_analyses(contact_machine(machine, c), strokes, support, None, segments)
                       for c in CONTACTS}
        for i, s in enumerate(strokes):
            fe_feed = {}
            for c in CONTACTS:
                layout = per_contact[c][i][0]
                fe_feed[c] = fe.fe_modes(layout, machine.screw, n_modes=12,
                                         rigid_nut=(c == "rigid")).feed_mode_hz
            rows.append(ContactRow(float(s), support,
                                   {c: per_contact[c][i][1].feed_mode_hz for c in CONTACTS},
                                   {c: first_lateral_hz(per_contact[c][i][1]) for c in CONTACTS}, fe_feed))
            if progress is not None:
                progress()
    return ContactSpread(rows, segments, machine.nut.model)


@dataclass(frozen=True)
class ValidationSet:
    """What ``bs-pin validate`` and the report show: the lead nut (primary), the diagonal nut
    (secondary) and the spread over the nut contacts."""

    lead: Validation
    diagonal: Validation
    contacts: ContactSpread

    @property
    def primary(self) -> Validation:
        return self.lead

    @property
    def max_feed_error_lumped_vs_fe(self) -> float:
        """The primary (lead-nut) validation's worst feed-mode error: finding 7."""
        return self.lead.max_feed_error_lumped_vs_fe


def validation_steps(points: int, supports: int = 2) -> int:
    """Progress steps of :func:`validate_all` over ``points`` strokes on ``supports`` mountings."""
    return 2 * 2 * supports * points + supports * points


def validate_all(machine: Machine, strokes: np.ndarray | None = None, progress=None) -> ValidationSet:
    """The lead-nut validation, the diagonal-nut one and the nut-contact spread."""
    if strokes is None:
        strokes = even_points(machine.stroke.min, machine.stroke.max, 5)
    lead = validate(machine, strokes, progress, "lead")
    diagonal = validate(machine, strokes, progress, "diagonal")
    contacts = contact_spread(nut_model_machine(machine, "lead"), strokes, lead.segments, progress)
    return ValidationSet(lead, diagonal, contacts)


NUT_TEXT = {
    "lead": "lead (the studies' nut): the axial spring sees dx + p/2pi dtheta_x; in the FE thread springs "
            "on the ball circle (engines.fe.lead_nut_springs)",
    "diagonal": "diagonal (nut.torsion = k_ax (p/2pi)^2) on all three models: the paper's literal K_n",
}


def validation_json(v: Validation | ValidationSet) -> dict:
    """The JSON of ``bs-pin validate --json``: the primary (lead-nut) validation at the top level,
    the diagonal one under ``"diagonal"`` and the nut-contact spread under ``"screw_contact"``."""
    if isinstance(v, ValidationSet):
        return {**validation_json(v.lead), "diagonal": validation_json(v.diagonal),
                "screw_contact": contact_json(v.contacts)}
    rows = []
    for r in v.rows:
        rows.append({
            "stroke_m": r.stroke_m, "support": r.support, "workpiece_kg": r.workpiece_kg,
            "fe_hz": r.fe_hz.tolist(), "lumped_hz": r.lumped_hz.tolist(), "lumped_mac": r.lumped_mac.tolist(),
            "refined_hz": r.refined_hz.tolist(), "refined_mac": r.refined_mac.tolist(),
            "feed_hz": {"fe": r.fe_feed_hz, "fe_flexible_nut": r.fe_flexible_nut_feed_hz,
                        "lumped": r.lumped_feed_hz, "refined": r.refined_feed_hz},
            "feed_error_lumped_vs_fe": r.feed_error_lumped,
            "max_error_refined_vs_fe_first10": float(r.refined_errors.max()),
            "max_error_lumped_vs_fe_first10": float(r.lumped_errors.max()),
        })
    return {
        "nut_model": NUT_TEXT[v.nut_model],
        "fe_reference": "OpenSees elasticBeamColumn screw, rigid over the nut block like the lumped models",
        "segments": v.segments,
        "segments_rule": v.segments_rule,
        "convergence": [{"segments": n, "frequencies_hz": f.tolist()} for n, f in v.convergence],
        "convergence_fe_hz": v.fe_reference_hz.tolist(),
        "rows": rows,
        "max_feed_error_lumped_vs_fe": v.max_feed_error_lumped_vs_fe,
        "max_error_refined_vs_fe_first10": v.max_error_refined_vs_fe_first10,
        "max_error_lumped_vs_fe_first10": v.max_error_lumped_vs_fe_first10,
        "criteria": {"feed_lumped_vs_fe": FEED_CRITERION, "refined_vs_fe_first10": REFINED_CRITERION},
        "feed_holds": v.max_feed_error_lumped_vs_fe < FEED_CRITERION,
        "refined_holds": v.max_error_refined_vs_fe_first10 < REFINED_CRITERION,
    }


def contact_json(c: ContactSpread) -> dict:
    return {
        "choices": list(CONTACTS), "segments": c.segments, "nut_model": c.nut_model,
        "rows": [{"stroke_m": r.stroke_m, "support": r.support, "feed_hz": r.feed_hz, "first_lateral_hz": r.lateral_hz,
                  "fe_feed_hz": r.fe_feed_hz, "feed_spread": r.feed_spread, "lateral_spread": r.lateral_spread}
                 for r in c.rows],
        "max_feed_spread": c.max_feed_spread, "max_lateral_spread": c.max_lateral_spread,
    }
