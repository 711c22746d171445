"""One feed-axis configuration analysed by either path: (M, K, load) -> modes and stiffness.

``path="multibody"`` goes layout -> URDF text -> Pinocchio (the file is what is analysed);
``path="lumped"`` goes layout -> the hand-derived equations. Both give a :class:`System`
whose coordinates are labelled (body, component), so results can be compared by label.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from . import modal
from .engines import lumped
from .errors import ImplausibleValue, ModelError
from .layout import (
    COMPONENTS,
    Layout,
    body_kind,
    build_layout,
    dof_labels,
    min_segments,
)
from .machine import SUPPORTS, Machine
from .modal import System
from .urdf import layout_to_urdf

PATHS = ("multibody", "lumped")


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
        static_stiffness_n_per_m: [N/m] 1 / (g^T K^-1 g), the static stiffness along the load
            (a unit force along x at the table's centre of gravity: the axial stiffness).
        body_kinds: ``"screw"`` or ``"table"`` of each body (for the mode kinds).
    """

    system: System
    modes: modal.Modes
    feed_mode: int
    static_stiffness_n_per_m: float
    body_kinds: dict[str, str] = field(default_factory=dict)

    @property
    def feed_frequency_hz(self) -> float:
        """[Hz] the feed mode's natural frequency (same as :attr:`feed_mode_hz`)."""
        return float(self.modes.frequencies_hz[self.feed_mode])

    @property
    def feed_mode_hz(self) -> float:
        """[Hz] the feed mode's natural frequency."""
        return self.feed_frequency_hz

    @property
    def feed_mode_number(self) -> int:
        """The feed mode's number, counted from 1 (as ``bs-pin modes`` prints it)."""
        return self.feed_mode + 1

    @property
    def static_axial_stiffness_n_per_m(self) -> float:
        """[N/m] static stiffness along the load at the table (divide by 1e6 for N/um)."""
        return self.static_stiffness_n_per_m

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
    from .engines import multibody  # Pinocchio is imported only when this path is used

    return system_of_multibody(multibody.load_multibody(urdf_text))


def system_of_multibody(mb) -> System:
    """(M, K, load) of an already built :class:`bs_pin.engines.multibody.MultibodyModel`
    (building one costs ~nv^3: reuse it)."""
    from .engines import multibody

    return System(multibody.mass_matrix(mb), multibody.stiffness_matrix(mb),
                  multibody.load_vector(mb), mb.dof_labels)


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
    raise ValueError(f"path must be one of {PATHS}, not {path!r}")


def analyse_system(system: System, body_kinds: dict[str, str] | None = None) -> Analysis:
    """Modes, feed mode and static stiffness of a system."""
    modes = modal.solve_modes(system.mass, system.stiffness)
    return Analysis(system, modes, modal.feed_mode_index(modes, system.load),
                    modal.static_stiffness(system.stiffness, system.load), body_kinds or {})


def analyse(layout: Layout, path: str = "multibody") -> Analysis:
    """Analyse one configuration of the feed axis: all modes, the feed mode, the static stiffness.

    Args:
        layout: The configuration, from :func:`bs_pin.build_layout`.
        path: ``"multibody"`` (layout -> URDF text -> Pinocchio's CRBA and frame Jacobians; the
            default) or ``"lumped"`` (the hand-derived equations). They agree to ~1e-12.

    Example:
        >>> import bs_pin
        >>> layout = bs_pin.build_layout(bs_pin.reference_machine(), 0.75)
        >>> result = bs_pin.analyse(layout)
        >>> round(result.feed_mode_hz, 2), result.feed_mode_number
        (140.07, 5)
    """
    kinds = {b.name: b.kind for b in layout.bodies}
    return analyse_system(build_system(layout, path), kinds)


def analyse_urdf(urdf_text: str) -> Analysis:
    """Analyse any URDF whose springs are ``bs_pin:bushing`` elements (and whose static load is
    a ``bs_pin:load`` element), through Pinocchio: the generic engine, not only feed axes.

    Links whose names start with ``screw`` count as screw bodies for the mode kinds, every
    other link as a table-like body.
    """
    system = multibody_system(urdf_text)
    return analyse_system(system, {body: body_kind(body) for body, _ in system.labels})


def free_directions(system: System, modes: modal.Modes) -> list[list[tuple[str, str, float]]]:
    """The rigid-body modes of (K, M) (``modal.RIGID_TOL``): for each, the coordinates
    (body, component, kinetic-energy share) carrying at least 10 % of it, largest first."""
    return [_carriers(system, modes.shapes[:, j]) for j in np.flatnonzero(modes.rigid)]


def _carriers(system: System, shape: np.ndarray) -> list[tuple[str, str, float]]:
    share = modal.energy_fractions(system.mass, shape)
    order = np.argsort(-share)
    return [(*system.labels[i], float(share[i])) for i in order if share[i] >= 0.1]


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
    for support in SUPPORTS:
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
    if free.shape[1] == n_rigid:
        carriers = free_directions(system, modes)[0]
    else:  # some flagged modes are free, others only ill-conditioned: name a free one
        carriers = _carriers(system, free[:, 0])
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


def _conditioning_warning(layout: Layout, modes: modal.Modes) -> str | None:
    omega2 = (2 * np.pi * modes.frequencies_hz) ** 2
    elastic = np.flatnonzero(~modes.rigid)
    if len(elastic) < 2 or omega2[elastic[-1]] / omega2[elastic[0]] <= CONDITION_WARNING:
        return None
    return _conditioning_text(layout, modes, f"> {CONDITION_WARNING:.0e}") + ": their stiffness ratio causes it"


def _conditioning_text(layout: Layout, modes: modal.Modes, verdict: str) -> str:
    """The eigenvalue spread of (K, M) and the springs behind it: the spring component storing
    most strain energy in the highest mode and the one storing most in the lowest."""
    eigenvalues = scipy.linalg.eigh(lumped.stiffness_matrix(layout), lumped.mass_matrix(layout),
                                    eigvals_only=True) if verdict.startswith("is too") else (
        (2 * np.pi * modes.frequencies_hz) ** 2)
    positive = np.flatnonzero(eigenvalues > 0.0)
    low, high = int(positive[0]), int(np.argmax(eigenvalues))
    deflections = lumped.deflection_matrices(layout)
    stiffnesses = [b.stiffness for b in layout.bushings]

    def dominant(j: int) -> str:
        energies = modal.spring_component_energies(deflections, stiffnesses, modes.shapes[:, j])
        spring, component = np.unravel_index(int(np.argmax(energies)), energies.shape)
        b = layout.bushings[spring]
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
