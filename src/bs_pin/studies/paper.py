"""The paper's studies as pure functions: sweeps over stroke, workpiece mass and placement.

Each returns plain arrays; the faces (CLI, report) write CSV and plots from them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np

from ..errors import ConfigError
from ..model.layout import Workpiece, workpiece_bounds
from ..model.machine import SUPPORTS, Machine

Progress = Optional[Callable[[], None]]  # called once per analysed configuration


def even_points(lo: float, hi: float, n: int) -> np.ndarray:
    """``n`` evenly spaced points from ``lo`` to ``hi``, ends included; where linspace's
    round-off lands a few ulps from a short decimal (0.30000000000000004), the decimal is taken,
    so a CSV reads 0.3. Points that are not short decimals (-0.2979166666666667) stay as they are."""
    points = np.linspace(lo, hi, n)
    out = [float(v) for v in points]
    for i in range(1, n - 1):  # the ends stay lo and hi exactly: they may be a range's limits
        short = float(f"{out[i]:.12g}")
        if abs(short - out[i]) <= 4.0 * np.spacing(abs(out[i])):
            out[i] = short
    return np.array(out)


def _tick(progress: Progress) -> None:
    if progress is not None:
        progress()


@dataclass(frozen=True)
class StudyOptions:
    """How a study computes: ``path`` "fast" (one Pinocchio model, batched; the default),
    "multibody" (URDF + Pinocchio per configuration) or "lumped"; ``jobs`` processes for the
    fast path; ``segments`` rigid screw bodies (3: the paper's model)."""

    path: str = "fast"
    jobs: int = 1
    segments: int = 3


DEFAULT = StudyOptions()


def feed_frequencies(machine: Machine, support: str, strokes, workpieces, how: StudyOptions = DEFAULT,
                     progress: Progress = None) -> np.ndarray:
    """Feed-mode frequency [Hz] of each (stroke, workpiece) configuration."""
    from ..solvers.sweep import sweep

    return sweep(machine, strokes, support, list(workpieces), how.segments, jobs=how.jobs, path=how.path,
                 progress=progress, modes=False).feed_mode_hz


@dataclass(frozen=True)
class StrokeSweep:
    """Static axial stiffness [N/m] and feed-mode frequency [Hz] at each stroke [m]."""

    support: str
    strokes_m: np.ndarray
    static_axial_stiffness_n_per_m: np.ndarray
    feed_mode_hz: np.ndarray
    lowest_frequencies_hz: np.ndarray  # (n_strokes, n_lowest)
    lowest_kinds: list[list[str]]
    segments: int = 3  # rigid screw bodies of the model swept
    feed_mode_number: np.ndarray | None = None  # (n_strokes,) the feed mode's number (from 1)
    feed_switches: tuple[dict, ...] = ()  # where the feed mode becomes another mode (solvers.sweep.feed_mode_switches)


def stroke_sweep(machine: Machine, support: str, strokes_m: np.ndarray | None = None,
                 workpiece: Workpiece | None = None, n_lowest: int = 4,
                 how: StudyOptions = DEFAULT, progress: Progress = None) -> StrokeSweep:
    """Sweep the nut over the stroke (default: 23 points over [stroke.min, stroke.max])."""
    if strokes_m is None:
        strokes_m = even_points(machine.stroke.min, machine.stroke.max, 23)
    strokes_m = np.asarray(strokes_m, dtype=float)
    from ..solvers.sweep import feed_mode_switches, sweep, sweep_mode_kinds

    result = sweep(machine, strokes_m, support, [workpiece] * len(strokes_m), how.segments, jobs=how.jobs,
                   path=how.path, progress=progress, shapes=True)
    return StrokeSweep(support, strokes_m, result.static_axial_stiffness_n_per_m, result.feed_mode_hz,
                       result.frequencies_hz[:, :n_lowest], sweep_mode_kinds(result, n_lowest), how.segments,
                       result.feed_mode + 1, tuple(feed_mode_switches(result)))


# ------------------------------------------------------------------ the mountings
# why a paper mounting is missing: a radial-only far bearing is the one thing that removes one
NOT_FIXED_FIXED = "the far bearing is radial-only, so the axis cannot be mounted fixed-fixed"


# ---------------------------------------------------------------------- the plan
# The paper's studies in proportion to the machine, so that they run on any axis: on the
# paper's (and the reference) machine these give its numbers exactly.
STROKE_OF_SPAN = 0.6  # the mass, position and map studies' nut at 0.6 of the span (0.9 of 1.5 m)
PLACEMENT_OF_TABLE = (0.3125, 0.25)  # cube centres at (+-0.3125 a, +-0.25 b): (+-0.25, +-0.15) m
MASSES_OF_TABLE = (0.1, 0.2, 0.3, 0.4, 0.5)  # sensitivity masses x the table mass: 30..150 kg
MAP_GRID = (25, 19)


def _decimal(x: float) -> float:
    return float(f"{x:.12g}")  # 0.6 x 1.5 is 0.8999999999999999 in binary: the plan says 0.9


@dataclass(frozen=True)
class StudyPlan:
    """What the paper's studies use on one machine, and why (``notes``).

    Attributes:
        stroke_m: [m] nut position of the mass, position, map and sensitivity studies.
        placements_m: [m] (u, v) of the workpiece centre in the position study, the centre first.
        masses_kg: [kg] the sensitivity masses; the mass sweep runs from 0 to the largest.
        map_grid: points of the table map along u and v.
        notes: how each value was chosen (from the machine's [studies] table, the command line,
            or the paper's proportions), and any clipping into the stroke or onto the table.
    """

    stroke_m: float
    placements_m: tuple[tuple[float, float], ...]
    masses_kg: tuple[float, ...]
    map_grid: tuple[int, int]
    notes: tuple[str, ...] = ()


def study_plan(machine: Machine, stroke_m: float | None = None,
               placements_m: Sequence[Sequence[float]] | None = None,
               masses_kg: Sequence[float] | None = None,
               map_grid: Sequence[int] | None = None) -> StudyPlan:
    """The studies of ``machine``: each value from the argument, else the machine's ``[studies]``
    table, else the paper's proportions (nut at 0.6 of the span; cube centres at (+-0.3125 a,
    +-0.25 b) of the table's length a and width b; masses 0.1-0.5 x the table mass), clipped into
    the stroke and onto the table with a note. A given value that cannot be used is a
    :class:`~bs_pin.errors.ConfigError` naming the study and the value."""
    spec, notes = machine.studies, []
    lo, hi = machine.stroke.min, machine.stroke.max
    if stroke_m is None and spec.stroke is None:
        wanted = _decimal(STROKE_OF_SPAN * machine.screw.span)
        stroke = min(max(wanted, lo), hi)
        notes.append(f"study stroke {stroke:g} m: 0.6 of the {machine.screw.span:g} m span, as in the paper"
                     + ("" if stroke == wanted else f" ({wanted:g} m, clipped into the stroke [{lo:g}, {hi:g}] m)"))
    else:
        stroke = float(stroke_m if stroke_m is not None else spec.stroke)
        if not (math.isfinite(stroke) and lo <= stroke <= hi):
            raise ConfigError("studies.stroke", stroke, f"the mass, position and map studies' nut position "
                              f"must lie in the stroke [{lo!r}, {hi!r}] m")
        notes.append(f"study stroke {stroke:g} m: " + ("given" if stroke_m is not None else "from [studies]"))
    side = machine.workpiece.side
    u_max, v_max = workpiece_bounds(machine, side)
    if placements_m is None and spec.placements is None:
        a, b = machine.table.size[0], machine.table.size[1]
        u = _decimal(PLACEMENT_OF_TABLE[0] * a)
        v = _decimal(PLACEMENT_OF_TABLE[1] * b)
        cu, cv = min(u, u_max), min(v, v_max)
        placements = ((0.0, 0.0), (cu, cv), (cu, -cv), (-cu, cv), (-cu, -cv))
        notes.append(f"placements: the centre and (+-{cu:g}, +-{cv:g}) m, at (+-0.3125 a, +-0.25 b) of the "
                     f"{a:g} x {b:g} m table as in the paper"
                     + ("" if (cu, cv) == (u, v) else f" (clipped so the {side:g} m cube stays on the table)"))
    else:
        given = placements_m if placements_m is not None else spec.placements
        placements = tuple((float(pu), float(pv)) for pu, pv in given)  # type: ignore[misc]
        for i, (pu, pv) in enumerate(placements):
            if abs(pu) > u_max + 1e-12 or abs(pv) > v_max + 1e-12:
                raise ConfigError(f"studies.placements[{i}]", [pu, pv], f"the {side:g} m cube must stay on the "
                                  f"table: |u| <= {u_max:g} m and |v| <= {v_max:g} m")
        notes.append(f"placements: {len(placements)} " + ("given" if placements_m is not None else "from [studies]"))
    if masses_kg is None and spec.masses is None:
        masses = tuple(_decimal(f * machine.table.mass) for f in MASSES_OF_TABLE)
        notes.append(f"masses: {', '.join(f'{m:g}' for m in masses)} kg, 0.1-0.5 x the {machine.table.mass:g} kg "
                     "table, as in the paper")
    else:
        masses = tuple(float(m) for m in (masses_kg if masses_kg is not None else spec.masses))  # type: ignore[union-attr]
        if len(masses) < 2 or any(not (math.isfinite(m) and m > 0) for m in masses):
            raise ConfigError("studies.masses", list(masses), "the sensitivity study needs at least 2 "
                              "workpiece masses > 0 [kg]")
        notes.append("masses: " + ("given" if masses_kg is not None else "from [studies]"))
    grid = tuple(map_grid if map_grid is not None else (spec.map_grid or MAP_GRID))
    if len(grid) != 2 or any(int(n) < 2 for n in grid):
        raise ConfigError("studies.map_grid", list(grid), "the map needs at least 2 x 2 points")
    return StudyPlan(stroke, placements, masses, (int(grid[0]), int(grid[1])), tuple(notes))


# ------------------------------------------------------------------- workpiece mass


@dataclass(frozen=True)
class MassSweep:
    """Feed-mode frequency [Hz] vs workpiece mass [kg] (cube at the table centre)."""

    support: str
    stroke_m: float
    masses_kg: np.ndarray
    feed_mode_hz: np.ndarray
    feed_mode_number: np.ndarray | None = None  # (n,) the feed mode's number (from 1)
    feed_switches: tuple[dict, ...] = ()  # where the feed mode becomes another mode


def mass_sweep(machine: Machine, support: str, masses_kg: np.ndarray | None = None,
               stroke_m: float | None = None, how: StudyOptions = DEFAULT,
               progress: Progress = None) -> MassSweep:
    """Workpiece mass at the table centre (mass 0: no workpiece), nut at ``stroke_m``; defaults
    from :func:`study_plan`: 31 masses from 0 to the largest sensitivity mass."""
    plan = study_plan(machine) if masses_kg is None or stroke_m is None else None
    if masses_kg is None:
        masses_kg = even_points(0.0, max(plan.masses_kg), 31)
    if stroke_m is None:
        stroke_m = plan.stroke_m
    side = machine.workpiece.side
    workpieces = [Workpiece(float(m), (0.0, 0.0), side) if m > 0 else None for m in masses_kg]
    from ..solvers.sweep import feed_mode_switches, sweep

    r = sweep(machine, [stroke_m] * len(workpieces), support, workpieces, how.segments, jobs=how.jobs, path=how.path,
              progress=progress, shapes=True, modes=False)
    return MassSweep(support, stroke_m, np.asarray(masses_kg, dtype=float), r.feed_mode_hz, r.feed_mode + 1,
                     tuple(feed_mode_switches(r)))


# --------------------------------------------------------------- workpiece position


@dataclass(frozen=True)
class PositionStudy:
    """Feed-mode frequency [Hz] with the machine's workpiece at each (u, v) [m]."""

    support: str
    stroke_m: float
    positions_m: tuple[tuple[float, float], ...]
    feed_mode_hz: np.ndarray

    @property
    def spread_hz(self) -> float:
        """L = f_max - f_min over the positions [Hz] (the paper's L_a, L_b)."""
        return float(self.feed_mode_hz.max() - self.feed_mode_hz.min())


def position_study(machine: Machine, support: str,
                   positions_m: tuple[tuple[float, float], ...] | None = None,
                   stroke_m: float | None = None, how: StudyOptions = DEFAULT,
                   progress: Progress = None) -> PositionStudy:
    """The machine's workpiece cube at each table-plane position (default: :func:`study_plan`'s
    five, the paper's on the reference machine)."""
    if positions_m is None or stroke_m is None:
        plan = study_plan(machine)
        positions_m = plan.placements_m if positions_m is None else positions_m
        stroke_m = plan.stroke_m if stroke_m is None else stroke_m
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
    feed_mode_hz: np.ndarray


def surface_map(machine: Machine, support: str, nu: int = 25, nv: int = 19,
                stroke_m: float | None = None, how: StudyOptions = DEFAULT,
                progress: Progress = None) -> SurfaceMap:
    """The machine's workpiece over an nu x nv grid of the admissible table surface."""
    stroke_m = study_plan(machine).stroke_m if stroke_m is None else stroke_m
    wp = machine.workpiece
    umax, vmax = workpiece_bounds(machine, wp.side)
    u, v = even_points(-umax, umax, nu), even_points(-vmax, vmax, nv)
    workpieces = [Workpiece(wp.mass, (float(uj), float(vi)), wp.side) for vi in v for uj in u]
    f = feed_frequencies(machine, support, [stroke_m] * len(workpieces), workpieces, how, progress)
    return SurfaceMap(support, stroke_m, u, v, f.reshape(nv, nu))


# ------------------------------------------------------------------- sensitivity
@dataclass(frozen=True)
class MassSensitivity:
    """The paper's Tables 8-10: H_i = Delta f_i / Delta m_i per mass, and the paired t-test.

    Delta m_i = m_i / m_table, Delta f_i = (f_i - f_0) / f_0, H_i = Delta f_i / Delta m_i.
    t-test: paired, one-tailed, alternative mean(H_a - H_b) < 0 (fixed-fixed more sensitive).
    On an axis that cannot be mounted fixed-fixed, h_a, t, df and p are None (no test without a pair).
    """

    masses_kg: np.ndarray
    h_a: np.ndarray | None
    h_b: np.ndarray | None
    t: float | None
    df: int | None
    p: float | None

    @property
    def mean_h_a(self) -> float | None:
        return None if self.h_a is None else float(self.h_a.mean())

    @property
    def mean_h_b(self) -> float | None:
        return None if self.h_b is None else float(self.h_b.mean())


def sensitivity(masses_kg: np.ndarray, f0_hz: float, f_hz: np.ndarray, table_mass_kg: float) -> np.ndarray:
    """H_i = ((f_i - f_0) / f_0) / (m_i / m_table) [-]."""
    return ((np.asarray(f_hz) - f0_hz) / f0_hz) / (np.asarray(masses_kg) / table_mass_kg)


def mass_sensitivity(machine: Machine, stroke_m: float | None = None,
                     masses_kg: tuple[float, ...] | None = None,
                     how: StudyOptions = DEFAULT) -> MassSensitivity:
    """H_a (fixed-fixed), H_b (fixed-floating) at the given masses (default: the plan's) and
    their paired t-test; of the paper's mountings the machine can take (:attr:`Machine.paper_mountings`)."""
    import scipy.stats

    if stroke_m is None or masses_kg is None:
        plan = study_plan(machine)
        stroke_m = plan.stroke_m if stroke_m is None else stroke_m
        masses_kg = plan.masses_kg if masses_kg is None else masses_kg

    masses = np.array((0.0,) + tuple(masses_kg))
    h = {}
    for support in machine.paper_mountings:
        sweep = mass_sweep(machine, support, masses, stroke_m, how)
        h[support] = sensitivity(masses[1:], sweep.feed_mode_hz[0], sweep.feed_mode_hz[1:],
                                 machine.table.mass)
    if len(h) < len(SUPPORTS):
        return MassSensitivity(masses[1:], h.get("fixed-fixed"), h.get("fixed-floating"), None, None, None)
    test = scipy.stats.ttest_rel(h["fixed-fixed"], h["fixed-floating"], alternative="less")
    return MassSensitivity(masses[1:], h["fixed-fixed"], h["fixed-floating"], float(test.statistic),
                           int(len(masses_kg) - 1), float(test.pvalue))


# ------------------------------------------------------------------- all of them
@dataclass(frozen=True)
class PaperStudies:
    """Every study of the paper, on the paper's supports the machine can take (keys of each
    dict: the support; both, or fixed-floating alone: :attr:`Machine.paper_mountings`)."""

    stroke: dict[str, StrokeSweep]
    mass: dict[str, MassSweep]
    position: dict[str, PositionStudy]
    surface: dict[str, SurfaceMap]
    mass_sensitivity: MassSensitivity
    plan: StudyPlan | None = None

    @property
    def supports(self) -> tuple[str, ...]:
        """The mountings studied, in the paper's order: both, or fixed-floating alone."""
        return tuple(s for s in SUPPORTS if s in self.stroke)


def count_configurations(stroke_points: int, mass_points: int, plan: StudyPlan, supports: int = len(SUPPORTS)) -> int:
    """How many configurations :func:`run_paper_studies` analyses on ``supports`` mountings (for a progress bar)."""
    per_support = (stroke_points + mass_points + len(plan.placements_m) + plan.map_grid[0] * plan.map_grid[1]
                   + 1 + len(plan.masses_kg))
    return supports * per_support


def run_paper_studies(machine: Machine, stroke_points: int = 23, mass_points: int = 31,
                      plan: StudyPlan | None = None, how: StudyOptions = DEFAULT,
                      progress: Progress = None, stroke: dict[str, StrokeSweep] | None = None) -> PaperStudies:
    """Stroke sweeps, mass sweeps, the placements, the surface maps and the sensitivity, as
    ``plan`` (default: :func:`study_plan` of the machine) says, on the paper's mountings the
    machine can take (:attr:`Machine.paper_mountings`); ``stroke``: the stroke sweeps when they are
    computed already (they are not counted by ``progress`` then)."""
    plan = study_plan(machine) if plan is None else plan
    strokes = even_points(machine.stroke.min, machine.stroke.max, stroke_points)
    masses = even_points(0.0, max(plan.masses_kg), mass_points)
    at = plan.stroke_m
    supports = machine.paper_mountings
    if stroke is None:
        stroke = {s: stroke_sweep(machine, s, strokes, how=how, progress=progress) for s in supports}
    return PaperStudies(
        stroke=stroke,
        mass={s: mass_sweep(machine, s, masses, at, how=how, progress=progress) for s in supports},
        position={s: position_study(machine, s, plan.placements_m, at, how=how, progress=progress)
                  for s in supports},
        surface={s: surface_map(machine, s, *plan.map_grid, stroke_m=at, how=how, progress=progress)
                 for s in supports},
        mass_sensitivity=_counted_sensitivity(machine, plan, how, progress),
        plan=plan,
    )


def _counted_sensitivity(machine: Machine, plan: StudyPlan, how: StudyOptions, progress: Progress) -> MassSensitivity:
    result = mass_sensitivity(machine, plan.stroke_m, plan.masses_kg, how=how)
    for _ in range(len(machine.paper_mountings) * (1 + len(plan.masses_kg))):
        _tick(progress)
    return result


# ------------------------------------------------------- the refined screw beside the paper's
REFINED_BESIDE = 0.01  # a refined study is shown beside the three-block one where they differ more


@dataclass(frozen=True)
class Difference:
    """How far a study on the refined screw lies from the paper's three-block one: the largest
    relative difference ``|refined / three-block - 1|`` of a quantity over the study's points.

    Attributes:
        study: "stroke", "mass", "position" or "map"; support; quantity: "feed mode" [Hz] or
            "static stiffness" [N/m].
        largest: the relative difference; at: where, in words; three_block, refined: the two
            values there.
    """

    study: str
    support: str
    quantity: str
    largest: float
    at: str
    three_block: float
    refined: float

    @property
    def beside(self) -> bool:
        """More than REFINED_BESIDE apart: the report shows the refined study beside."""
        return self.largest > REFINED_BESIDE


def refined_studies(machine: Machine, plan: StudyPlan, segments: int, how: StudyOptions = DEFAULT,
                    progress: Progress = None, stroke: dict[str, StrokeSweep] | None = None) -> PaperStudies:
    """Every study of :func:`run_paper_studies` again on a refined screw of ``segments`` bodies
    (the mass, position, map and sensitivity studies on the study backend, which computes only
    the feed mode and the static stiffness); ``stroke``: the refined stroke sweeps when they are
    computed already (:func:`refined_sweeps`)."""
    return run_paper_studies(machine, plan=plan, how=StudyOptions(how.path, how.jobs, segments), progress=progress,
                             stroke=stroke)


def differences(three: PaperStudies, refined: PaperStudies) -> list[Difference]:
    """Per study, support and quantity, the largest difference of the refined studies from the
    three-block ones (the same points)."""

    def largest(study: str, support: str, quantity: str, a: np.ndarray, b: np.ndarray, where: list[str]) -> Difference:
        a, b = np.ravel(a), np.ravel(b)
        rel = np.abs(b / a - 1.0)
        i = int(np.argmax(rel))
        return Difference(study, support, quantity, float(rel[i]), where[i], float(a[i]), float(b[i]))

    out = []
    for support in three.stroke:
        st3, stn = three.stroke[support], refined.stroke[support]
        at_s = [f"s = {x:.3g} m" for x in st3.strokes_m]
        out.append(largest("stroke", support, "static stiffness", st3.static_axial_stiffness_n_per_m,
                           stn.static_axial_stiffness_n_per_m, at_s))
        out.append(largest("stroke", support, "feed mode", st3.feed_mode_hz, stn.feed_mode_hz, at_s))
        m3, mn = three.mass[support], refined.mass[support]
        out.append(largest("mass", support, "feed mode", m3.feed_mode_hz, mn.feed_mode_hz,
                           [f"{x:.3g} kg" for x in m3.masses_kg]))
        p3, pn = three.position[support], refined.position[support]
        out.append(largest("position", support, "feed mode", p3.feed_mode_hz, pn.feed_mode_hz,
                           [f"(u, v) = ({u:.3g}, {v:.3g}) m" for u, v in p3.positions_m]))
        s3, sn = three.surface[support], refined.surface[support]
        out.append(largest("map", support, "feed mode", s3.feed_mode_hz, sn.feed_mode_hz,
                           [f"(u, v) = ({u:.3g}, {v:.3g}) m" for v in s3.v_m for u in s3.u_m]))
    return out


# ---------------------------------------------------------------------- the headline


@dataclass(frozen=True)
class Headline:
    """The answers a designer comes for, per support, over the stroke: how stiff, how fast,
    where the axis is weakest. Stiffness [N/m], frequencies [Hz], positions [m]."""

    support: str
    stiffness_min: tuple[float, float]  # (value, stroke)
    stiffness_max: tuple[float, float]
    feed_min: tuple[float, float]
    feed_max: tuple[float, float]
    first_lateral: tuple[float, float]  # the lowest lateral mode over the stroke, refined screw
    first_torsion: tuple[float, float]
    segments: int


def refinement(machine: Machine):
    """The refined screw of the summary and of ``--segments auto`` over the stroke: N chosen by
    convergence (:func:`bs_pin.solvers.analysis.auto_segments`) at both ends and the middle of
    the stroke, the finest of the paper's supports the machine takes (an N converged with the nut
    at mid-span need not be with the nut at an end); a :class:`bs_pin.solvers.analysis.Refinement`."""
    from ..solvers.analysis import ends_and_middle, finest_refinement

    strokes = ends_and_middle(machine.stroke.min, machine.stroke.max)
    return max((finest_refinement(machine, strokes, support) for support in machine.paper_mountings),
               key=lambda r: r.segments)


def refined_segments(machine: Machine) -> int:
    """N of :func:`refinement`."""
    return refinement(machine).segments


def refined_sweeps(machine: Machine, sweeps: dict[str, StrokeSweep], how: StudyOptions = DEFAULT,
                   segments: int | None = None, n_lowest: int = 12,
                   progress: Progress = None) -> dict[str, StrokeSweep]:
    """The stroke sweeps of ``sweeps`` again with a refined screw (``segments``; None: by
    convergence, :func:`refined_segments`): the lateral and torsional modes the three-block
    screw misses."""
    n = refined_segments(machine) if segments is None else segments
    return {support: stroke_sweep(machine, support, sw.strokes_m, n_lowest=n_lowest,
                                  how=StudyOptions(how.path, how.jobs, n), progress=progress)
            for support, sw in sweeps.items()}


def headline(machine: Machine, sweeps: dict[str, StrokeSweep], how: StudyOptions = DEFAULT,
             segments: int | None = None, refined: dict[str, StrokeSweep] | None = None) -> dict[str, Headline]:
    """Per support: the extremes of static stiffness and feed mode from ``sweeps`` (the paper's
    stroke sweeps) and the lowest lateral and torsional modes over the same strokes with a
    refined screw (``refined``, or :func:`refined_sweeps` of ``segments`` bodies; None: by
    convergence): the three-block screw misses the lateral modes."""
    if refined is None:
        refined = refined_sweeps(machine, sweeps, how, segments)
    out = {}
    for support, sw in sweeps.items():
        refined_sweep = refined[support]
        n_refined = refined_sweep.segments

        def lowest(prefix: str) -> tuple[float, float]:
            best = (math.inf, math.nan)
            for s, freqs, kinds in zip(refined_sweep.strokes_m, refined_sweep.lowest_frequencies_hz,
                                       refined_sweep.lowest_kinds):
                for f, kind in zip(freqs, kinds):
                    if kind.startswith(prefix) and f > 0.0:
                        best = min(best, (float(f), float(s)))
                        break
            return best

        k, f, x = sw.static_axial_stiffness_n_per_m, sw.feed_mode_hz, sw.strokes_m
        out[support] = Headline(support, (float(k.min()), float(x[k.argmin()])), (float(k.max()), float(x[k.argmax()])),
                                (float(f.min()), float(x[f.argmin()])), (float(f.max()), float(x[f.argmax()])),
                                lowest("lateral"), lowest("torsion"), n_refined)
    return out
