"""One feed-axis configuration analysed by either path: (M, K, load) -> modes and stiffness.

``path="multibody"`` goes layout -> URDF text -> Pinocchio (the file is what is analysed);
``path="lumped"`` goes layout -> the hand-derived equations. Both give a :class:`System`
whose coordinates are labelled (body, component), so results can be compared by label.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import lumped, modal
from .layout import Layout, dof_labels
from .urdf import layout_to_urdf

PATHS = ("multibody", "lumped")


@dataclass(frozen=True)
class System:
    """Mass and stiffness matrices, the static load vector and the coordinate labels."""

    mass: np.ndarray
    stiffness: np.ndarray
    load: np.ndarray
    labels: list[tuple[str, str]]

    def permuted_to(self, labels: list[tuple[str, str]]) -> "System":
        """The same system with its coordinates reordered to ``labels``."""
        index = {label: i for i, label in enumerate(self.labels)}
        p = np.array([index[label] for label in labels])
        return System(self.mass[np.ix_(p, p)], self.stiffness[np.ix_(p, p)], self.load[p],
                      list(labels))


@dataclass(frozen=True)
class ModeInfo:
    index: int
    frequency_hz: float
    kind: str
    rigid: bool
    energy_by_body: dict[str, float]
    energy_by_kind: dict[str, float]


@dataclass(frozen=True)
class Analysis:
    """Modes and static stiffness of one configuration."""

    system: System
    modes: modal.Modes
    feed_mode: int
    static_stiffness_n_per_m: float
    body_kinds: dict[str, str] = field(default_factory=dict)

    @property
    def feed_frequency_hz(self) -> float:
        return float(self.modes.frequencies_hz[self.feed_mode])

    def mode_info(self, j: int) -> ModeInfo:
        fractions = modal.energy_fractions(self.system.mass, self.modes.shapes[:, j])
        kind, by_kind, by_body = modal.classify(fractions, self.system.labels, self.body_kinds)
        return ModeInfo(j, float(self.modes.frequencies_hz[j]), kind, bool(self.modes.rigid[j]),
                        by_body, by_kind)


def multibody_system(urdf_text: str) -> System:
    """(M, K, load) of any URDF with bushing elements, through Pinocchio."""
    from . import multibody  # Pinocchio is imported only when this path is used

    mb = multibody.load_multibody(urdf_text)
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
    """Analyse one configuration of the feed axis."""
    kinds = {b.name: b.kind for b in layout.bodies}
    return analyse_system(build_system(layout, path), kinds)
