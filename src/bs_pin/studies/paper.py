"""The paper's studies as pure functions: sweeps over stroke, workpiece mass and placement.

Each returns plain arrays; the faces (CLI, report) write CSV and plots from them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ..analysis import analyse
from ..layout import Workpiece, build_layout, workpiece_bounds
from ..machine import SUPPORTS, Machine

Progress = Optional[Callable[[], None]]  # called once per analysed configuration


def _tick(progress: Progress) -> None:
    if progress is not None:
        progress()


@dataclass(frozen=True)
class Sweep:
    """How a study computes: ``path`` "fast" (one Pinocchio model, batched; the default),
    "multibody" (URDF + Pinocchio per configuration) or "lumped"; ``jobs`` processes for the
    fast path; ``segments`` rigid screw bodies (3: the paper's model)."""

    path: str = "fast"
    jobs: int = 1
    segments: int = 3


DEFAULT = Sweep()


def feed_frequencies(machine: Machine, support: str, strokes, workpieces, how: Sweep = DEFAULT,
                     progress: Progress = None) -> np.ndarray:
    """Feed-mode frequency [Hz] of each (stroke, workpiece) configuration."""
    if how.path == "fast":
        from ..sweep import sweep

        return sweep(machine, support, strokes, workpieces, how.segments, jobs=how.jobs,
                     progress=progress).feed_frequency_hz
    out = []
    for s, wp in zip(strokes, workpieces):
        out.append(analyse(build_layout(machine, float(s), support, wp, how.segments), how.path).feed_frequency_hz)
        _tick(progress)
    return np.array(out)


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
                 how: Sweep = DEFAULT, progress: Progress = None) -> StrokeSweep:
    """Sweep the nut over the stroke (default: 23 points over [stroke.min, stroke.max])."""
    if strokes_m is None:
        strokes_m = np.linspace(machine.stroke.min, machine.stroke.max, 23)
    strokes_m = np.asarray(strokes_m, dtype=float)
    if how.path == "fast":
        from ..sweep import mode_kinds, plan_for, sweep

        result = sweep(machine, support, strokes_m, [workpiece] * len(strokes_m), how.segments,
                       shapes=True, jobs=how.jobs, progress=progress)
        side = workpiece.side if workpiece is not None else None
        kinds = mode_kinds(plan_for(machine, support, how.segments, side), result, n_lowest)
        return StrokeSweep(support, strokes_m, result.static_stiffness_n_per_m, result.feed_frequency_hz,
                           result.frequencies_hz[:, :n_lowest], kinds)
    k, f, low, kinds = [], [], [], []
    for s in strokes_m:
        one = analyse(build_layout(machine, float(s), support, workpiece, how.segments), how.path)
        k.append(one.static_stiffness_n_per_m)
        f.append(one.feed_frequency_hz)
        low.append(one.modes.frequencies_hz[:n_lowest])
        kinds.append([one.mode_info(j).kind for j in range(n_lowest)])
        _tick(progress)
    return StrokeSweep(support, strokes_m, np.array(k), np.array(f), np.array(low), kinds)


# ------------------------------------------------------------------- workpiece mass
PAPER_STROKE_M = 0.9  # the paper's nut position for the mass study
SENSITIVITY_MASSES_KG = (30.0, 60.0, 90.0, 120.0, 150.0)


@dataclass(frozen=True)
class MassSweep:
    """Feed-mode frequency [Hz] vs workpiece mass [kg] (cube at the table centre)."""

    support: str
    stroke_m: float
    masses_kg: np.ndarray
    feed_frequency_hz: np.ndarray


def mass_sweep(machine: Machine, support: str, masses_kg: np.ndarray | None = None,
               stroke_m: float = PAPER_STROKE_M, how: Sweep = DEFAULT,
               progress: Progress = None) -> MassSweep:
    """Workpiece mass 0..150 kg at the table centre (mass 0: no workpiece), nut at ``stroke_m``."""
    if masses_kg is None:
        masses_kg = np.linspace(0.0, 150.0, 31)
    side = machine.workpiece.side
    workpieces = [Workpiece(float(m), (0.0, 0.0), side) if m > 0 else None for m in masses_kg]
    f = feed_frequencies(machine, support, [stroke_m] * len(workpieces), workpieces, how, progress)
    return MassSweep(support, stroke_m, np.asarray(masses_kg, dtype=float), f)


# --------------------------------------------------------------- workpiece position
PAPER_POSITIONS_M = ((0.0, 0.0), (0.25, 0.15), (0.25, -0.15), (-0.25, 0.15), (-0.25, -0.15))


@dataclass(frozen=True)
class PositionStudy:
    """Feed-mode frequency [Hz] with the machine's workpiece at each (u, v) [m]."""

    support: str
    stroke_m: float
    positions_m: tuple[tuple[float, float], ...]
    feed_frequency_hz: np.ndarray

    @property
    def spread_hz(self) -> float:
        """L = f_max - f_min over the positions [Hz] (the paper's L_a, L_b)."""
        return float(self.feed_frequency_hz.max() - self.feed_frequency_hz.min())


def position_study(machine: Machine, support: str,
                   positions_m: tuple[tuple[float, float], ...] = PAPER_POSITIONS_M,
                   stroke_m: float = PAPER_STROKE_M, how: Sweep = DEFAULT,
                   progress: Progress = None) -> PositionStudy:
    """The machine's workpiece cube at each table-plane position (default: the paper's five)."""
    wp = machine.workpiece
    workpieces = [Workpiece(wp.mass, tuple(p), wp.side) for p in positions_m]
    f = feed_frequencies(machine, support, [stroke_m] * len(workpieces), workpieces, how, progress)
    return PositionStudy(support, stroke_m, tuple(positions_m), f)


# ------------------------------------------------------------------- surface map
@dataclass(frozen=True)
class SurfaceMap:
    """Feed-mode frequency [Hz] over the table surface: ``f[i, j]`` at (u[j], v[i]) [m]."""

    support: str
    stroke_m: float
    u_m: np.ndarray
    v_m: np.ndarray
    feed_frequency_hz: np.ndarray


def surface_map(machine: Machine, support: str, nu: int = 25, nv: int = 19,
                stroke_m: float = PAPER_STROKE_M, how: Sweep = DEFAULT,
                progress: Progress = None) -> SurfaceMap:
    """The machine's workpiece over an nu x nv grid of the admissible table surface."""
    wp = machine.workpiece
    umax, vmax = workpiece_bounds(machine, wp.side)
    u, v = np.linspace(-umax, umax, nu), np.linspace(-vmax, vmax, nv)
    workpieces = [Workpiece(wp.mass, (float(uj), float(vi)), wp.side) for vi in v for uj in u]
    f = feed_frequencies(machine, support, [stroke_m] * len(workpieces), workpieces, how, progress)
    return SurfaceMap(support, stroke_m, u, v, f.reshape(nv, nu))


# ------------------------------------------------------------------- sensitivity
@dataclass(frozen=True)
class MassSensitivity:
    """The paper's Tables 8-10: H_i = Delta f_i / Delta m_i per mass, and the paired t-test.

    Delta m_i = m_i / m_table, Delta f_i = (f_i - f_0) / f_0, H_i = Delta f_i / Delta m_i.
    t-test: paired, one-tailed, alternative mean(H_a - H_b) < 0 (fixed-fixed more sensitive).
    """

    masses_kg: np.ndarray
    h_a: np.ndarray
    h_b: np.ndarray
    t: float
    df: int
    p: float

    @property
    def mean_h_a(self) -> float:
        return float(self.h_a.mean())

    @property
    def mean_h_b(self) -> float:
        return float(self.h_b.mean())


def sensitivity(masses_kg: np.ndarray, f0_hz: float, f_hz: np.ndarray, table_mass_kg: float) -> np.ndarray:
    """H_i = ((f_i - f_0) / f_0) / (m_i / m_table) [-]."""
    return ((np.asarray(f_hz) - f0_hz) / f0_hz) / (np.asarray(masses_kg) / table_mass_kg)


def mass_sensitivity(machine: Machine, stroke_m: float = PAPER_STROKE_M,
                     masses_kg: tuple[float, ...] = SENSITIVITY_MASSES_KG,
                     how: Sweep = DEFAULT) -> MassSensitivity:
    """H_a (fixed-fixed), H_b (fixed-floating) at the given masses and their paired t-test."""
    import scipy.stats

    masses = np.array((0.0,) + tuple(masses_kg))
    h = {}
    for support in ("fixed-fixed", "fixed-floating"):
        sweep = mass_sweep(machine, support, masses, stroke_m, how)
        h[support] = sensitivity(masses[1:], sweep.feed_frequency_hz[0], sweep.feed_frequency_hz[1:],
                                 machine.table.mass)
    test = scipy.stats.ttest_rel(h["fixed-fixed"], h["fixed-floating"], alternative="less")
    return MassSensitivity(masses[1:], h["fixed-fixed"], h["fixed-floating"], float(test.statistic),
                           int(len(masses_kg) - 1), float(test.pvalue))


# ------------------------------------------------------------------- all of them
@dataclass(frozen=True)
class PaperStudies:
    """Every study of the paper, both supports (keys of each dict: the support)."""

    stroke: dict[str, StrokeSweep]
    mass: dict[str, MassSweep]
    position: dict[str, PositionStudy]
    surface: dict[str, SurfaceMap]
    mass_sensitivity: MassSensitivity


def count_configurations(stroke_points: int, mass_points: int, map_grid: tuple[int, int]) -> int:
    """How many configurations :func:`run_paper_studies` analyses (for a progress bar)."""
    per_support = (stroke_points + mass_points + len(PAPER_POSITIONS_M) + map_grid[0] * map_grid[1]
                   + 1 + len(SENSITIVITY_MASSES_KG))
    return 2 * per_support


def run_paper_studies(machine: Machine, stroke_points: int = 23, mass_points: int = 31,
                      map_grid: tuple[int, int] = (25, 19), how: Sweep = DEFAULT,
                      progress: Progress = None) -> PaperStudies:
    """Stroke sweeps, mass sweeps, the five placements, the surface maps and the sensitivity."""
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, stroke_points)
    masses = np.linspace(0.0, 150.0, mass_points)
    return PaperStudies(
        stroke={s: stroke_sweep(machine, s, strokes, how=how, progress=progress) for s in SUPPORTS},
        mass={s: mass_sweep(machine, s, masses, how=how, progress=progress) for s in SUPPORTS},
        position={s: position_study(machine, s, how=how, progress=progress) for s in SUPPORTS},
        surface={s: surface_map(machine, s, *map_grid, how=how, progress=progress) for s in SUPPORTS},
        mass_sensitivity=_counted_sensitivity(machine, how, progress),
    )


def _counted_sensitivity(machine: Machine, how: Sweep, progress: Progress) -> MassSensitivity:
    result = mass_sensitivity(machine, how=how)
    for _ in range(2 * (1 + len(SENSITIVITY_MASSES_KG))):
        _tick(progress)
    return result
