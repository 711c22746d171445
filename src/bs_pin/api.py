"""The public functions that span several modules: :func:`sweep` over many nut positions.

The rest of the public API lives where it is computed and is re-exported by ``bs_pin``
(:func:`bs_pin.analyse` in ``analysis``, :func:`bs_pin.build_layout` in ``layout``, ...).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .solvers.analysis import analyse
from .errors import BsPinError
from .model.layout import Workpiece, build_layout, check_segments, workpieces_per_stroke
from .model.machine import Machine, check_support

SWEEP_PATHS = ("fast", "multibody", "lumped")


@dataclass(frozen=True)
class SweepResult:
    """Results over n configurations, as arrays (row i: configuration i).

    Attributes:
        strokes_m: (n,) [m] nut-centre positions.
        frequencies_hz: (n, nv) [Hz] all natural frequencies of each configuration, ascending.
        feed_mode_index: (n,) 0-based index of the feed mode into each row of ``frequencies_hz``
            (the feed mode's *number*, as ``bs-pin`` prints it, is index + 1).
        feed_mode_hz: (n,) [Hz] the feed mode's frequency.
        static_axial_stiffness_n_per_m: (n,) [N/m] static stiffness along the load at the table.
    """

    strokes_m: np.ndarray
    frequencies_hz: np.ndarray
    feed_mode_index: np.ndarray
    feed_mode_hz: np.ndarray
    static_axial_stiffness_n_per_m: np.ndarray


def sweep(machine: Machine, strokes: Sequence[float] | np.ndarray, support: str = "fixed-fixed",
          workpiece: Workpiece | Sequence[Workpiece | None] | None = None, segments: int = 3,
          jobs: int = 1, path: str = "fast", progress: Callable[[], None] | None = None) -> SweepResult:
    """Modes, feed mode and static stiffness at many nut positions.

    Args:
        machine: The machine (:func:`bs_pin.load_machine` or :func:`bs_pin.reference_machine`).
        strokes: [m] nut-centre positions, each within ``[stroke.min, stroke.max]``.
        support: ``"fixed-fixed"`` or ``"fixed-floating"``.
        workpiece: One workpiece for every stroke, one per stroke (None: none there), or None.
        segments: Rigid screw bodies: 3 is the paper's three-block screw, N >= 4 a refined one.
        jobs: Processes for the fast path (results and their order do not depend on it).
        path: ``"fast"`` (one Pinocchio model, batched LAPACK; the default), ``"multibody"``
            (URDF + Pinocchio per configuration) or ``"lumped"`` (the hand-derived model).
            They agree to ~1e-9.
        progress: Called once per configuration as results come in.

    Example:
        >>> import numpy as np, bs_pin
        >>> result = bs_pin.sweep(bs_pin.reference_machine(), np.linspace(0.2, 1.3, 12))
        >>> result.feed_mode_hz.shape, bool(result.feed_mode_hz.min() > 100.0)
        ((12,), True)
    """
    if path not in SWEEP_PATHS:
        raise BsPinError(f"path = {path!r}: must be one of {', '.join(SWEEP_PATHS)}")
    check_support(support)
    check_segments(segments)
    strokes_m = np.atleast_1d(np.asarray(strokes, dtype=float))
    workpieces = workpieces_per_stroke(workpiece, len(strokes_m))
    if path == "fast":
        from .solvers.batch import sweep as fast_sweep  # Pinocchio: only when a sweep is run

        r = fast_sweep(machine, support, strokes_m, workpieces, segments, jobs=jobs, progress=progress)
        return SweepResult(strokes_m, r.frequencies_hz, np.asarray(r.feed_mode), r.feed_mode_hz,
                           r.static_axial_stiffness_n_per_m)
    results = []
    for s, wp in zip(strokes_m, workpieces):
        results.append(analyse(build_layout(machine, float(s), support, wp, segments), path))
        if progress is not None:
            progress()
    return SweepResult(strokes_m, np.array([r.frequencies_hz for r in results]),
                       np.array([r.feed_mode for r in results]),
                       np.array([r.feed_mode_hz for r in results]),
                       np.array([r.static_axial_stiffness_n_per_m for r in results]))
