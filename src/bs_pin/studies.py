"""The paper's studies as pure functions: sweeps over stroke, workpiece mass and placement.

Each returns plain arrays; the faces (CLI, report) write CSV and plots from them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .analysis import analyse
from .layout import Workpiece, build_layout
from .machine import Machine


@dataclass(frozen=True)
class StrokeSweep:
    """Static axial stiffness [N/m] and feed-mode frequency [Hz] at each stroke [m]."""

    support: str
    strokes_m: np.ndarray
    static_stiffness_n_per_m: np.ndarray
    feed_frequency_hz: np.ndarray
    lowest_frequencies_hz: np.ndarray  # (n_strokes, n_lowest)
    lowest_kinds: list[list[str]]


def stroke_sweep(machine: Machine, support: str, strokes_m: np.ndarray | None = None,
                 workpiece: Workpiece | None = None, n_lowest: int = 4,
                 path: str = "multibody") -> StrokeSweep:
    """Sweep the nut over the stroke (default: 23 points over [stroke.min, stroke.max])."""
    if strokes_m is None:
        strokes_m = np.linspace(machine.stroke.min, machine.stroke.max, 23)
    k, f, low, kinds = [], [], [], []
    for s in strokes_m:
        result = analyse(build_layout(machine, float(s), support, workpiece), path)
        k.append(result.static_stiffness_n_per_m)
        f.append(result.feed_frequency_hz)
        low.append(result.modes.frequencies_hz[:n_lowest])
        kinds.append([result.mode_info(j).kind for j in range(n_lowest)])
    return StrokeSweep(support, np.asarray(strokes_m, dtype=float), np.array(k), np.array(f),
                       np.array(low), kinds)
