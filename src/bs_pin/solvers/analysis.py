"""One feed-axis configuration analysed by either path: (M, K, load) -> modes and stiffness.

``path="multibody"`` goes layout -> URDF text -> Pinocchio (the file is what is analysed);
``path="lumped"`` goes layout -> the hand-derived equations. Both give a :class:`System`
whose coordinates are labelled (body, component), so results can be compared by label.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np
import scipy.linalg

from .. import modal
from ..engines import lumped
from ..engines.memory import available_memory_bytes, dense_memory_bytes, memory_text
from ..errors import ArgumentError, ImplausibleValue, ModelError
from ..modal import System
from ..model.layout import (
    COMPONENTS,
    Bushing,
    Layout,
    body_kind,
    build_layout,
    dof_labels,
    min_segments,
)
from ..model.machine import Machine
from ..model.urdf import layout_to_urdf

PATHS = ("multibody", "lumped", "banded")
# The paper's three-block screw holds the feed mode; its lateral and torsional modes are rigid
# screw blocks rocking on the bearing-tilt and cantilever springs, not the beam's bending and
# twisting (docs/validation.md: up to 1576 % off in frequency, low MAC).
THREE_BLOCK_INVALID_KINDS = ("lateral y", "lateral z", "torsion")
SCREW_SHARE = 0.1  # a mode with at least this share of its kinetic energy in the screw is the screw's
THREE_BLOCK_REASON = ("outside the three-block model's validity: its screw is three rigid blocks, so its "
                      "lateral and torsional modes are blocks rocking on the bearing and cantilever springs, "
                      "not the screw's bending or twisting (use a refined screw)")


@dataclass(frozen=True)
class ModeInfo:
    """One mode described: ``index`` counts from 0 (``number`` = index + 1 is what the command
    line prints); kinetic-energy fractions per body and per kind of motion sum to 1."""

    index: int
    frequency_hz: float
    kind: str
    rigid: bool
    energy_by_body: dict[str, float]
    energy_by_kind: dict[str, float]

    @property
    def number(self) -> int:
        """The mode's number, counted from 1 (as ``bs-pin modes`` lists it)."""
        return self.index + 1


@dataclass(frozen=True)
class Analysis:
    """Modes and static stiffness of one configuration.

    Mode *indices* count from 0 (they index :attr:`frequencies_hz` and the columns of
    :attr:`shapes`); mode *numbers* count from 1 (what ``bs-pin`` prints, ``--mode N``):
    ``feed_mode`` is an index, ``feed_mode_number`` = ``feed_mode + 1``.

    Attributes:
        system: M [kg, kg*m^2], K [N/m, N, N*m/rad], the load vector g and the labels.
        modes: All modes, ascending: frequencies [Hz], mass-normalised shapes (phi^T M phi = 1,
            columns), rigid-mode flags.
        feed_mode: 0-based index of the feed mode, the mode with the largest |g . phi|.
        static_axial_stiffness_n_per_m: [N/m] 1 / (g^T K^-1 g), the static stiffness along the load
            (a unit force along x at the table's centre of gravity: the axial stiffness).
        body_kinds: ``"screw"`` or ``"table"`` of each body (for the mode kinds).
        warnings: what the user should know about this result (an ill-conditioned model:
            :func:`analyse_urdf` fills it; the machine path warns from ``check_layout``).

    Without a load (a URDF with no ``bs_pin:load`` element, ``system.load`` None) the modes
    are all there, and ``feed_mode``, ``static_axial_stiffness_n_per_m`` and the properties derived
    from them are None: not available, never NaN.
    """

    system: System
    modes: modal.Modes
    feed_mode: int | None
    static_axial_stiffness_n_per_m: float | None
    body_kinds: dict[str, str] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    segments: int | None = None  # screw bodies of the layout (None: a URDF)
    complete: bool = True  # all modes (False: the banded path's lowest ones only)

    def outside_validity(self, index: int) -> str | None:
        """Why mode ``index`` (from 0) is outside the model's validity, or None: a lateral or
        torsional mode of the paper's three-block screw with at least SCREW_SHARE of its kinetic
        energy in the screw (THREE_BLOCK_REASON)."""
        if self.segments != 3:
            return None
        info = self.mode_info(index)
        screw = sum(v for body, v in info.energy_by_body.items() if self.body_kinds.get(body) == "screw")
        if info.kind in THREE_BLOCK_INVALID_KINDS and screw >= SCREW_SHARE:
            return THREE_BLOCK_REASON
        return None

    @property
    def has_load(self) -> bool:
        """Whether there is a static load (and so a feed mode and a static stiffness)."""
        return self.feed_mode is not None

    @property
    def feed_mode_hz(self) -> float | None:
        """[Hz] the feed mode's natural frequency."""
        return None if self.feed_mode is None else float(self.modes.frequencies_hz[self.feed_mode])

    @property
    def feed_mode_number(self) -> int | None:
        """The feed mode's number, counted from 1 (as ``bs-pin modes`` prints it)."""
        return None if self.feed_mode is None else self.feed_mode + 1

    @property
    def frequencies_hz(self) -> np.ndarray:
        """[Hz] every natural frequency, ascending (0 for a rigid-body mode)."""
        return self.modes.frequencies_hz

    @property
    def shapes(self) -> np.ndarray:
        """Mass-normalised mode shapes, one column per mode (index from 0); row i is the
        coordinate :attr:`labels` [i] in [m] or [rad] per [kg^0.5]."""
        return self.modes.shapes

    @property
    def labels(self) -> list[tuple[str, str]]:
        """(body, component) of every coordinate, component one of x, y, z, rx, ry, rz."""
        return self.system.labels

    def shape_of(self, index: int) -> dict[tuple[str, str], float]:
        """Mode ``index`` (0-based) as {(body, component): value}."""
        return {label: float(v) for label, v in zip(self.labels, self.modes.shapes[:, index])}

    def mode_info(self, j: int) -> ModeInfo:
        """Frequency, kind and energy fractions of mode index ``j`` (0-based)."""
        fractions = modal.energy_fractions(self.system.mass, self.modes.shapes[:, j])
        kind, by_kind, by_body = modal.classify(fractions, self.system.labels, self.body_kinds)
        return ModeInfo(j, float(self.modes.frequencies_hz[j]), kind, bool(self.modes.rigid[j]),
                        by_body, by_kind)


def multibody_system(urdf_text: str) -> System:
    """(M, K, load) of any URDF with bushing elements, through Pinocchio."""
    from ..engines import multibody  # Pinocchio is imported only when this path is used

    return system_of_multibody(multibody.load_multibody(urdf_text))


def system_of_multibody(mb) -> System:
    """(M, K, load) of an already built :class:`bs_pin.engines.multibody.MultibodyModel`
    (building one costs ~nv^3: reuse it)."""
    from ..engines import multibody

    load = None if mb.springs.load is None else multibody.load_vector(mb)
    return System(multibody.mass_matrix(mb), multibody.stiffness_matrix(mb), load, mb.dof_labels)


def lumped_system(layout: Layout) -> System:
    """(M, K, load) by the hand-derived lumped equations."""
    return System(lumped.mass_matrix(layout), lumped.stiffness_matrix(layout),
                  lumped.load_vector(layout), dof_labels(layout))


def build_system(layout: Layout, path: str = "multibody") -> System:
    """The system of a layout by the chosen path."""
    if path == "multibody":
        return multibody_system(layout_to_urdf(layout))
    if path == "lumped":
        return lumped_system(layout)
    raise ArgumentError(f"path must be one of {PATHS}, not {path!r}", "path", path, f"one of {PATHS}")


def analyse_system(system: System, body_kinds: dict[str, str] | None = None) -> Analysis:
    """Modes, feed mode and static stiffness of a system (without a load: the modes, and None
    for the other two)."""
    modes = modal.solve_modes(system.mass, system.stiffness)
    if system.load is None:
        return Analysis(system, modes, None, None, body_kinds or {})
    return Analysis(system, modes, modal.feed_mode_index(modes, system.load),
                    modal.static_stiffness(system.stiffness, system.load), body_kinds or {})


def analyse(layout: Layout, path: str = "multibody", count: int = 10) -> Analysis:
    """Analyse one configuration of the feed axis: all modes, the feed mode, the static stiffness.

    Args:
        layout: The configuration, from :func:`bs_pin.build_layout`.
        path: ``"multibody"`` (layout -> URDF text -> Pinocchio's CRBA and frame Jacobians; the
            default), ``"lumped"`` (the hand-derived equations) or ``"banded"`` (O(N): the lowest
            modes only, see :func:`analyse_banded`). They agree to ~1e-12 (banded: 1e-9).
        count: modes the banded path computes at least (the dense paths compute all).

    Example:
        >>> import bs_pin
        >>> layout = bs_pin.build_layout(bs_pin.reference_machine(), 0.75)
        >>> result = bs_pin.analyse(layout)
        >>> round(result.feed_mode_hz, 2), result.feed_mode_number
        (140.07, 5)
    """
    kinds = {b.name: b.kind for b in layout.bodies}
    if path == "banded":
        return analyse_banded(layout, count)
    if path not in PATHS:
        raise ArgumentError(f"path must be one of {PATHS}, not {path!r}", "path", path, f"one of {PATHS}")
    check_memory(dense_memory_bytes(6 * len(layout.bodies), path), f"the {path} path", len(layout.bodies) * 6)
    return replace(analyse_system(build_system(layout, path), kinds), segments=layout.segments)


AUTO_SEQUENCE = (8, 16, 32, 64, 128, 256, 512)  # N, doubling
AUTO_TOL = 5e-3  # the first ten frequencies move less than this from N to 2N
AUTO_MODES = 10


@dataclass(frozen=True)
class Refinement:
    """The screw refinement chosen by convergence: ``segments`` N, and the first ten
    frequencies [Hz] of every N tried (``history``), the last pair within AUTO_TOL."""

    segments: int
    history: tuple[tuple[int, tuple[float, ...]], ...]
    converged: bool

    @property
    def rule(self) -> str:
        """The rule, as said where the result is printed."""
        if not self.converged:
            return (f"auto: N = {self.segments}, the largest tried; the first {AUTO_MODES} frequencies still "
                    f"moved more than {100 * AUTO_TOL:g} % from N/2 to N")
        return (f"auto: N = {self.segments}, the first {AUTO_MODES} frequencies move less than "
                f"{100 * AUTO_TOL:g} % from N to 2N")

    def as_json(self) -> dict:
        return {"segments": self.segments, "rule": self.rule, "converged": self.converged,
                "history": [{"segments": n, "frequencies_hz": list(f)} for n, f in self.history]}


@functools.lru_cache(maxsize=64)  # a command run again on the same configuration (tests, the report)
def auto_segments(machine: Machine, stroke: float, support: str = "fixed-fixed",
                  workpiece=None, sequence: tuple[int, ...] = AUTO_SEQUENCE) -> Refinement:
    """The refined screw's N chosen by convergence at this configuration: the smallest N of
    ``sequence`` whose first ten natural frequencies change by less than AUTO_TOL (0.5 %) from N
    to the next (2N); by the banded path, so each try costs O(N)."""
    history: list[tuple[int, tuple[float, ...]]] = []
    for n in sequence:
        f = analyse_banded(build_layout(machine, stroke, support, workpiece, n), AUTO_MODES).frequencies_hz
        history.append((n, tuple(float(v) for v in f[:AUTO_MODES])))
        if len(history) > 1:
            before, now = np.array(history[-2][1]), np.array(history[-1][1])
            if np.max(np.abs(now / before - 1.0)) < AUTO_TOL:
                return Refinement(history[-2][0], tuple(history), True)
    return Refinement(sequence[-1], tuple(history), False)


def finest_refinement(machine: Machine, strokes: Sequence[float], support: str = "fixed-fixed",
                      workpiece=None) -> Refinement:
    """:func:`auto_segments` at each of ``strokes`` [m]: the finest (the first of them on a tie).
    An N converged with the nut at mid-span need not be with the nut at an end."""
    return max((auto_segments(machine, float(s), support, workpiece) for s in strokes), key=lambda r: r.segments)


def ends_and_middle(lo: float, hi: float) -> tuple[float, ...]:
    """[m] the strokes a refinement over [lo, hi] is chosen at: both ends and the middle."""
    return tuple(sorted({lo, 0.5 * (lo + hi), hi}))


def analyse_banded(layout: Layout, count: int = 10, below_hz: float = 1000.0) -> Analysis:
    """The banded path (:mod:`bs_pin.solvers.banded`): the lowest modes only, at least ``count``, every
    one below ``below_hz`` [Hz] and the feed mode, in O(N) time and memory; M and K are sparse."""
    from . import banded

    r = banded.layout_modes(layout, count, below_hz)
    modes = modal.Modes(r.frequencies_hz, r.shapes, np.zeros(len(r.frequencies_hz), dtype=bool))
    return Analysis(System(r.mass, r.stiffness, r.load, list(r.labels)), modes, r.feed_mode,
                    r.static_axial_stiffness_n_per_m, r.body_kinds, layout.segments, complete=False)


BANDED_HINT = "use the banded path (O(N) memory) or fewer screw segments"


def check_memory(needed: float, what: str, nv: int, hint: str = BANDED_HINT) -> None:
    """Refuse (ModelError) a computation estimated to need more memory than is available
    (:func:`bs_pin.engines.memory.available_memory_bytes`); ``hint`` says what to do instead."""
    available, source = available_memory_bytes()
    if available is not None and needed > available:
        have = "available" if source == "MemAvailable" else f"allowed ({source})"
        raise ModelError(f"{what} at {nv} coordinates needs about {memory_text(needed)}, more than the "
                         f"{memory_text(available)} {have}: {hint}")


def analyse_urdf(urdf_text: str, memory_limit_bytes: int | None = None) -> Analysis:
    """Analyse any URDF whose springs are ``bs_pin:bushing`` elements (and whose static load, if
    any, is a ``bs_pin:load`` element), through Pinocchio: the generic engine, not only feed axes.

    Links whose names start with ``screw`` count as screw bodies for the mode kinds, every
    other link as a table-like body; any joint type works (``modal.motion_component``). Without
    a load the feed mode and static stiffness are None. An eigenvalue spread of (K, M) above
    :data:`CONDITION_WARNING` puts a warning naming the springs behind it in ``warnings``.
    A model too large for the memory (``multibody.check_data_memory``; ``memory_limit_bytes``
    overrides the available memory) is refused before Pinocchio's Data is built.
    """
    from ..engines import multibody

    mb = multibody.load_multibody(urdf_text, memory_limit_bytes)
    system = system_of_multibody(mb)
    result = analyse_system(system, {body: body_kind(body) for body, _ in system.labels})
    warning = spring_conditioning_warning(mb.springs.bushings, multibody.relative_jacobians(mb), result.modes)
    return dataclasses.replace(result, warnings=(warning,)) if warning else result


def _carriers(system: System, shape: np.ndarray) -> list[tuple[str, str, float]]:
    """(body, component, share) of the coordinates carrying >= 10 % of a motion: one shape
    (n,), or a subspace (n, r) given by any basis of it."""
    basis = shape.reshape(len(shape), -1)
    # the kinetic-energy share of each coordinate in the subspace, diag(P) / r with the
    # M-orthogonal projector P = F (F^T M F)^-1 F^T M: the same for every basis F of it, so a
    # repeated rigid mode (or null space) names the same body whichever basis LAPACK returned
    mf = system.mass @ basis
    share = np.einsum("ir,ir->i", basis @ np.linalg.inv(basis.T @ mf), mf) / basis.shape[1]
    return [(*system.labels[i], float(share[i])) for i in _ranked(share) if share[i] >= 0.1]


TIE_RTOL = 1e-6  # values this close (relative) are equal: a basis or kernel choice, not physics


def _ranked(values: np.ndarray, rtol: float = TIE_RTOL) -> list[int]:
    """Indices of ``values`` largest first; values within ``rtol`` of the first of their run
    count as tied and keep their own order (layout order), whatever their last bits."""
    order = [int(i) for i in np.argsort(-np.asarray(values), kind="stable")]
    out: list[int] = []
    start = 0
    while start < len(order):  # runs over the sorted indices: at most len(order) steps
        end = start + 1
        top = values[order[start]]
        while end < len(order) and values[order[end]] >= top - rtol * abs(top):
            end += 1
        out += sorted(order[start:end])
        start = end
    return out


FREE_TOL = 1e-9  # singular value / largest below which a spring-deflection direction is free


def free_motions(layout: Layout) -> np.ndarray:
    """The motions no spring resists, from the springs' geometry alone (lever arms included,
    stiffness magnitudes not): the null space of the stacked deflection rows D_(s,c) of every
    spring component with k_(s,c) > 0. Columns: an orthonormal basis (n x r; r = 0: none).

    Unlike an eigenvalue threshold, this does not mistake a very soft elastic mode of an
    ill-conditioned machine (a stiffness spread of 1e14) for a free body.
    """
    rows = [d[c] for d, b in zip(lumped.deflection_matrices(layout), layout.bushings)
            for c in range(6) if b.stiffness[c] > 0.0]
    n = 6 * len(layout.bodies)
    if not rows:
        return np.eye(n)
    _, sigma, vt = np.linalg.svd(np.array(rows))
    rank = int(np.sum(sigma > FREE_TOL * sigma[0]))
    return vt[rank:].T


def _lumped_modes(layout: Layout) -> tuple[System, modal.Modes]:
    system = lumped_system(layout)
    return system, modal.solve_modes(system.mass, system.stiffness)


FEED_MODE_FLOOR_HZ = 1.0  # no machine-tool feed axis has a feed mode below this
STIFFNESS_FLOOR_N_PER_M = 1e6  # nor an axial stiffness at the table below 1 N/um


def check_machine(machine: Machine, plausibility: str = "error", hint: str = "plausibility='warn'") -> Machine:
    """A machine whose bodies are all held, under each support, with a plausible result: the
    layout at mid-stroke of each is screened by :func:`check_restrained` (a free body raises
    ModelError naming it), and a feed mode below 1 Hz or an axial stiffness below 1 N/um is a
    ModelError (``plausibility="warn"``: an ImplausibleValue warning; ``"off"``: nothing).
    ``hint`` says how to let a research case through."""
    import warnings

    mid = 0.5 * (machine.stroke.min + machine.stroke.max)
    for support in machine.paper_mountings:  # the paper's two, where possible
        layout = build_layout(machine, mid, support, segments=min_segments(machine))  # the nut contact's
        system, modes = _lumped_modes(layout)
        _refuse_free_bodies(layout, system, modes)
        if plausibility == "off":
            continue
        feed = float(modes.frequencies_hz[modal.feed_mode_index(modes, system.load)])
        stiffness = modal.static_stiffness(system.stiffness, system.load)
        problems = []
        if feed < FEED_MODE_FLOOR_HZ:
            problems.append(f"its feed mode is {feed:.3g} Hz (below {FEED_MODE_FLOOR_HZ:g} Hz)")
        if stiffness < STIFFNESS_FLOOR_N_PER_M:
            problems.append(f"its axial stiffness at the table is {stiffness / 1e6:.3g} N/um (below "
                            f"{STIFFNESS_FLOOR_N_PER_M / 1e6:g} N/um)")
        if problems:
            text = (f"machine {machine.name!r} at mid-stroke ({mid:g} m, {support}): {' and '.join(problems)}; "
                    "no machine-tool feed axis is that soft: a stiffness or a mass is probably in the wrong "
                    "unit (a plain number is SI: N/m, kg, m)")
            if plausibility == "error":
                raise ModelError(f"{text} (a research case: {hint})")
            warnings.warn(text, ImplausibleValue, stacklevel=2)
    return machine


def check_restrained(layout: Layout) -> None:
    """Refuse a feed axis with a body free to move (a zero stiffness where one is needed)."""
    _refuse_free_bodies(layout, *_lumped_modes(layout))


def check_layout(layout: Layout) -> str | None:
    """:func:`check_restrained` and :func:`conditioning_warning` on one eigen-solve: raises for
    a free body, returns the ill-conditioning warning or None."""
    system, modes = _lumped_modes(layout)
    _refuse_free_bodies(layout, system, modes)
    return _conditioning_warning(layout, modes)


def _refuse_free_bodies(layout: Layout, system: System, modes: modal.Modes) -> None:
    """Raises :class:`~bs_pin.errors.ModelError` naming the free body and direction, and the
    springs that act on it with a zero stiffness in that direction; or, when the modes that
    look rigid are held by springs after all (:func:`free_motions`), the ill-conditioning that
    makes them look so, naming the stiff and the soft spring."""
    n_rigid = int(np.count_nonzero(modes.rigid))
    if n_rigid == 0:
        return
    free = free_motions(layout)
    if free.shape[1] == 0:
        raise ModelError(_conditioning_text(layout, modes, "is too large to analyse (its lowest modes fall "
                                            f"below {modal.RIGID_TOL:g} of the highest and look rigid)")
                         + "; bring the largest and smallest stiffnesses closer together")
    if free.shape[1] == n_rigid:  # every rigid mode is free: the body carrying most of them
        carriers = _carriers(system, modes.shapes[:, modes.rigid])
    else:  # some flagged modes are free, others only ill-conditioned: the free motions
        carriers = _carriers(system, free)
    body, component, _ = carriers[0]
    others = sorted({b for b, _, _ in carriers[1:]} - {body})
    zero = [b.name for b in layout.bushings if body in (b.body_a, b.body_b)
            and b.stiffness[COMPONENTS.index(component)] == 0.0]
    along = f" (together with {', '.join(others)})" if others else ""
    raise ModelError(f"{body} is free to move along {component}{along} (a rigid-body mode at 0 Hz): "
                     f"the springs on it with zero {component} stiffness are {', '.join(zero) or 'none'}; "
                     "give one of them (or its machine parameter) a positive stiffness")


CONDITION_WARNING = 1e8  # lambda_max / lambda_min of (K, M) above which the lowest modes lose half their digits


def conditioning_warning(layout: Layout) -> str | None:
    """A warning when the eigenvalue spread of (K, M) exceeds CONDITION_WARNING, naming the
    springs behind it: the one storing most strain energy in the highest mode and the one
    storing most in the lowest (their stiffness ratio is what spreads the spectrum)."""
    return _conditioning_warning(layout, _lumped_modes(layout)[1])


def _ill_conditioned(modes: modal.Modes) -> bool:
    omega2 = (2 * np.pi * modes.frequencies_hz) ** 2
    elastic = np.flatnonzero(~modes.rigid)
    return len(elastic) >= 2 and omega2[elastic[-1]] / omega2[elastic[0]] > CONDITION_WARNING


def _conditioning_warning(layout: Layout, modes: modal.Modes) -> str | None:
    if not _ill_conditioned(modes):
        return None
    return _conditioning_text(layout, modes, f"> {CONDITION_WARNING:.0e}") + ": their stiffness ratio causes it"


def spring_conditioning_warning(bushings: Sequence[Bushing], deflections: Sequence[np.ndarray],
                                modes: modal.Modes) -> str | None:
    """:func:`conditioning_warning` for any model: its springs, their deflection matrices D
    (6 x nv each, in the springs' own axes, ``multibody.relative_jacobians``) and its modes.
    Names the springs by their ``bs_pin:bushing`` names."""
    if not _ill_conditioned(modes):
        return None
    eigenvalues = (2 * np.pi * modes.frequencies_hz) ** 2
    return (_spread_text(eigenvalues, modes, bushings, deflections, f"> {CONDITION_WARNING:.0e}")
            + ": their stiffness ratio causes it")


def _conditioning_text(layout: Layout, modes: modal.Modes, verdict: str) -> str:
    """The eigenvalue spread of (K, M) and the springs behind it: the spring component storing
    most strain energy in the highest mode and the one storing most in the lowest."""
    eigenvalues = scipy.linalg.eigh(lumped.stiffness_matrix(layout), lumped.mass_matrix(layout),
                                    eigvals_only=True) if verdict.startswith("is too") else (
        (2 * np.pi * modes.frequencies_hz) ** 2)
    return _spread_text(eigenvalues, modes, layout.bushings, lumped.deflection_matrices(layout), verdict)


def _spread_text(eigenvalues: np.ndarray, modes: modal.Modes, bushings: Sequence[Bushing],
                 deflections: Sequence[np.ndarray], verdict: str) -> str:
    """The text of :func:`_conditioning_text` from the eigenvalues and the springs' deflection
    matrices (any engine's: the lumped D, or the multibody's in each spring frame)."""
    positive = np.flatnonzero(eigenvalues > 0.0)
    low, high = int(positive[0]), int(np.argmax(eigenvalues))
    stiffnesses = [b.stiffness for b in bushings]

    def dominant(j: int) -> str:
        energies = modal.spring_component_energies(deflections, stiffnesses, modes.shapes[:, j])
        # springs within 0.1 % of the most are tied (an ill-conditioned mode's shape is not
        # known better): the first in layout order, so that every CPU names the same one
        tied = energies >= energies.max() * (1.0 - 1e-3)
        spring, component = np.unravel_index(int(np.argmax(tied)), energies.shape)
        b = bushings[spring]
        return f"{b.name} k_{COMPONENTS[component]} = {b.stiffness[component]:.3g}"

    spread = eigenvalues[high] / eigenvalues[low]
    accuracy = (f"the lowest eigenvalues are only accurate to about {spread * np.finfo(float).eps:.0e} relative"
                if spread * np.finfo(float).eps < 1.0 else "the lowest eigenvalues are lost in round-off")
    return (f"ill-conditioned model: eigenvalue spread {spread:.2e} {verdict}, {accuracy}; the highest "
            f"mode is held by {dominant(high)}, the lowest by {dominant(low)}")


def first_screw_bending_hz(machine: Machine, support: str, segments: int = 33) -> float:
    """[Hz] the lowest mode of the refined screw (``segments`` bodies, lumped path) whose kinetic
    energy is mostly lateral motion of the screw, at mid-stroke: the model's counterpart of the
    catalogue critical speed (x 60 for 1/min). Nut and table are attached, as in the machine."""
    mid = 0.5 * (machine.stroke.min + machine.stroke.max)
    result = analyse(build_layout(machine, mid, support, segments=segments), "lumped")
    for j in range(len(result.frequencies_hz)):
        info = result.mode_info(j)
        screw = sum(v for body, v in info.energy_by_body.items() if result.body_kinds.get(body) == "screw")
        if info.kind.startswith("lateral") and screw > 0.5 and not info.rigid:
            return info.frequency_hz
    raise ModelError("the refined screw has no lateral mode: is it held at all?")
