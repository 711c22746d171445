"""Multibody vs lumped: the same configuration by both paths, compared number by number.

Relative difference of two arrays: max |a - b| / max |b| (so entries that are zero on one
side and round-off on the other do not blow up). Frequencies compare one by one, ascending,
relative to themselves down to the round-off floor of the eigensolver (:func:`frequency_difference`);
rigid modes (0 Hz on both sides) count as equal.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..solvers.analysis import analyse_system, build_system
from ..model.layout import Layout, Workpiece, build_layout, workpiece_bounds
from ..model.machine import Machine
from .paper import even_points

TOLERANCE = 1e-9


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max |b| (0 when both are zero)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = float(np.abs(b).max())
    return float(np.abs(a - b).max()) / scale if scale > 0 else float(np.abs(a).max())


# A backward-stable symmetric eigensolver gives each eigenvalue omega^2 to an absolute error of a
# few eps x the largest one, so two correct solves of the same (M, K) differ in a low mode by
# about eps lambda_max / lambda_i relative. Eigenvalues are therefore compared relative to
# themselves, but never to less than ROUND_OFF_FLOOR x the largest: above it (every mode of a
# spread below 4.5e5, the whole reference machine) the measure is the plain relative difference.
ROUND_OFF_FLOOR = 10.0 * np.finfo(float).eps / TOLERANCE  # 2.2e-6


def frequency_difference(fa: np.ndarray, fb: np.ndarray) -> float:
    """Largest relative difference of paired frequencies [-], to first order |fa - fb| / fb:
    |fa^2 - fb^2| / (2 max(fb^2, ROUND_OFF_FLOOR fb_max^2)), i.e. of the eigenvalues, halved, with
    the round-off floor above (a low mode of an ill-conditioned but sound model, with M and K
    equal to 1e-16, differed by 1.2e-9 between the paths: round-off, not a model difference)."""
    fa, fb = np.asarray(fa, dtype=float), np.asarray(fb, dtype=float)
    scale = np.maximum(np.maximum(fb**2, ROUND_OFF_FLOOR * float(np.max(fb**2, initial=0.0))),
                       np.finfo(float).tiny)
    both_zero = (fa == 0) & (fb == 0)
    return float(np.where(both_zero, 0.0, np.abs(fa**2 - fb**2) / (2.0 * scale)).max())


@dataclass(frozen=True)
class Comparison:
    """Relative differences between the two paths for one configuration."""

    stroke: float
    support: str
    workpiece: str
    mass: float
    stiffness: float
    frequencies: float
    static_stiffness: float
    feed_mode_hz: float
    static_axial_stiffness_n_per_m: float

    @property
    def worst(self) -> float:
        return max(self.mass, self.stiffness, self.frequencies, self.static_stiffness)


def compare_layout(layout: Layout) -> Comparison:
    """Build the layout by both paths and compare M, K, all frequencies and static stiffness."""
    lumped_sys = build_system(layout, "lumped")
    multi_sys = build_system(layout, "multibody").permuted_to(lumped_sys.labels)
    a_multi, a_lumped = analyse_system(multi_sys), analyse_system(lumped_sys)
    wp = layout.workpiece
    return Comparison(
        stroke=layout.stroke, support=layout.support,
        workpiece=f"{wp.mass:g} kg @ ({wp.at[0]:g}, {wp.at[1]:g})" if wp else "none",
        mass=relative_difference(multi_sys.mass, lumped_sys.mass),
        stiffness=relative_difference(multi_sys.stiffness, lumped_sys.stiffness),
        frequencies=frequency_difference(a_multi.modes.frequencies_hz, a_lumped.modes.frequencies_hz),
        static_stiffness=abs(a_multi.static_axial_stiffness_n_per_m / a_lumped.static_axial_stiffness_n_per_m - 1),
        feed_mode_hz=a_multi.feed_mode_hz,
        static_axial_stiffness_n_per_m=a_multi.static_axial_stiffness_n_per_m,
    )


def crosscheck_configurations(machine: Machine, points: int = 7) -> list[tuple[float, str, Workpiece | None]]:
    """Strokes over the whole travel, the paper's supports the machine can take, without and with workpieces."""
    strokes = even_points(machine.stroke.min, machine.stroke.max, points)
    half_l, half_w = workpiece_bounds(machine, machine.workpiece.side)
    workpieces = [None, Workpiece(machine.workpiece.mass, (0.0, 0.0), machine.workpiece.side),
                  Workpiece(machine.workpiece.mass, (0.6 * half_l, -0.6 * half_w), machine.workpiece.side)]
    return [(float(s), support, wp) for support in machine.paper_mountings for wp in workpieces for s in strokes]


def crosscheck(machine: Machine, points: int = 7, segments: int = 3,
               progress: Callable[[], None] | None = None) -> list[Comparison]:
    """Compare both paths over the stroke, both supports, with and without workpiece
    (``progress``, if given, is called once per configuration compared)."""
    out = []
    for s, support, wp in crosscheck_configurations(machine, points):
        out.append(compare_layout(build_layout(machine, s, support, wp, segments)))
        if progress is not None:
            progress()
    return out
