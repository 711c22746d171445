"""Where to clamp the workpiece: the table position that maximises a dynamic objective.

Beyond the paper (which maps the feed-mode frequency over the table, its Fig. 11, and stops
there): search the centre positions (u, v) [m] of a cube of side a that keep it on a table of
length L and width W,

    |u| <= L/2 - a/2,    |v| <= W/2 - a/2,

for the one maximising an objective J(u, v):
- ``"frequency"``: the feed-mode frequency f_feed [Hz];
- ``"dynamic-stiffness"``: the minimum over frequency of the dynamic stiffness along x at the
  table's moving centre of gravity, min_f |F/X| [N/m] (``frf``, modal damping zeta).

Over several strokes s_k (the whole travel) the objective is the worst case,
J(u, v) = min_k J_k(u, v): the position that is best when the nut is at its worst place.

Method: J on a regular grid of the admissible rectangle (the centre is always evaluated too),
then a bounded local refinement (``scipy.optimize.minimize``, Powell, derivative-free because
a worst case over strokes has kinks) inside the grid cell around the best grid point. The
refined point is kept only if it is better, so the result is never worse than any grid point.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.optimize

from ..solvers import frf
from ..solvers.analysis import analyse
from ..errors import BsPinError
from ..model.layout import Workpiece, build_layout, check_workpiece, workpiece_bounds
from ..model.machine import Machine
from .paper import even_points

OBJECTIVES = ("frequency", "dynamic-stiffness")
UNITS = {"frequency": "Hz", "dynamic-stiffness": "N/m"}
DEFAULT_GRID = 11
DEFAULT_STROKE_POINTS = 5
# "fast": the feed-mode frequency over all the strokes of one placement in one batch on the
# fast path (bs_pin.solvers.sweep, equal to the plain paths to 1e-9); the dynamic-stiffness objective
# needs the modal shapes of each configuration and takes the lumped path then (equal to the
# multibody path to ~1e-12, bs-pin crosscheck).
DEFAULT_PATH = "fast"
PLACEMENT_PATHS = ("fast", "lumped", "multibody")


@dataclass(frozen=True)
class Placement:
    """The best workpiece position found and how much it gains over the table centre.

    Attributes:
        objective: "frequency" [Hz] or "dynamic-stiffness" [N/m]; ``unit`` names it.
        strokes_m: [m] the nut positions the worst case is taken over (one: a single stroke).
        support: bearing arrangement.
        mass_kg, side_m: the cube.
        bounds_m: ((u_min, u_max), (v_min, v_max)) [m] of admissible centres.
        best_at_m: [m] (u, v) of the best position.
        best_value: objective there.
        centre_value: objective at (0, 0).
        grid_u_m, grid_v_m: [m] the grid axes; grid_values[i, j] is J(grid_u_m[i], grid_v_m[j]).
    """

    objective: str
    strokes_m: tuple[float, ...]
    support: str
    mass_kg: float
    side_m: float
    bounds_m: tuple[tuple[float, float], tuple[float, float]]
    best_at_m: tuple[float, float]
    best_value: float
    centre_value: float
    grid_u_m: np.ndarray
    grid_v_m: np.ndarray
    grid_values: np.ndarray

    @property
    def unit(self) -> str:
        return UNITS[self.objective]

    @property
    def margin(self) -> float:
        """best - centre, in the objective's unit (>= 0)."""
        return self.best_value - self.centre_value

    @property
    def margin_percent(self) -> float:
        """100 (best - centre) / centre [%]."""
        return 100.0 * self.margin / self.centre_value


def check_objective(objective: str, name: str = "objective") -> str:
    if objective not in OBJECTIVES:
        raise BsPinError(f"{name} = {objective!r}: must be one of {', '.join(OBJECTIVES)}")
    return objective


def check_grid(points: int | tuple[int, int] | list[int], name: str = "grid") -> tuple[int, int]:
    """Grid points (nu, nv) along the table's u (x) and v (y) axes, each at least 2 (the two
    edges of the table); one number is the same along both."""
    if isinstance(points, (tuple, list)):
        if len(points) != 2:
            raise BsPinError(f"{name} = {list(points)}: give NU NV, the points along u and v")
        return (frf.check_count(points[0], name, 2, " (points per table axis)"),
                frf.check_count(points[1], name, 2, " (points per table axis)"))
    n = frf.check_count(points, name, 2, " (points per table axis)")
    return n, n


def placement_bounds(machine: Machine, side_m: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """((-u_max, u_max), (-v_max, v_max)) [m] from :func:`bs_pin.model.layout.workpiece_bounds`."""
    u_max, v_max = workpiece_bounds(machine, side_m)
    return (-u_max, u_max), (-v_max, v_max)


def whole_stroke(machine: Machine, points: int = DEFAULT_STROKE_POINTS,
                 name: str = "stroke points") -> tuple[float, ...]:
    """[m] ``points`` evenly spaced nut positions over [stroke.min, stroke.max], ends included."""
    frf.check_count(points, name, 2)
    return tuple(float(s) for s in even_points(machine.stroke.min, machine.stroke.max, points))


def objective_value(machine: Machine, at_m: tuple[float, float], strokes_m: tuple[float, ...],
                    support: str, mass_kg: float, side_m: float, objective: str,
                    zeta: float = frf.DEFAULT_ZETA, path: str = DEFAULT_PATH, segments: int = 3) -> float:
    """J(u, v) = min over strokes of the objective with the cube centred at ``at_m`` [m]."""
    workpiece = Workpiece(mass_kg, (float(at_m[0]), float(at_m[1])), side_m)
    if objective == "frequency" and path == "fast":
        from .paper import StudyOptions, feed_frequencies

        return float(feed_frequencies(machine, support, list(strokes_m), [workpiece] * len(strokes_m),
                                      StudyOptions("fast", segments=segments)).min())
    values = []
    for s in strokes_m:
        layout = build_layout(machine, s, support, workpiece, segments)
        result = analyse(layout, "lumped" if path == "fast" else path)
        if objective == "frequency":
            values.append(result.feed_mode_hz)
        else:
            values.append(frf.frequency_response(result, layout, "x", zeta).min_dynamic_stiffness_n_per_m)
    return min(values)


def best_placement(machine: Machine, mass_kg: float, strokes_m: tuple[float, ...],
                   support: str = "fixed-fixed", objective: str = "frequency",
                   side_m: float | None = None, grid: int | tuple[int, int] = DEFAULT_GRID,
                   zeta: float = frf.DEFAULT_ZETA, path: str = DEFAULT_PATH,
                   refine: bool = True, segments: int = 3) -> Placement:
    """Grid search then bounded local refinement of J(u, v) over the admissible rectangle.

    Args:
        machine: The machine.
        mass_kg: [kg] cube mass (> 0).
        strokes_m: [m] nut positions; J is the worst case over them (use ``whole_stroke``).
        support: "fixed-fixed" or "fixed-floating".
        objective: "frequency" or "dynamic-stiffness".
        side_m: [m] cube side (default: ``machine.workpiece.side``).
        grid: points per table axis (>= 2), or (nu, nv) along u and v.
        zeta: modal damping ratio for "dynamic-stiffness".
        path: "fast" (default), "lumped" or "multibody" (see DEFAULT_PATH).
        refine: run the local refinement after the grid.
        segments: rigid screw bodies (3: the paper's three-block screw).
    """
    check_objective(objective)
    nu, nv = check_grid(grid)
    frf.check_damping_ratio(zeta)
    if not strokes_m:
        raise BsPinError("strokes = (): need at least one nut position [m]")
    side_m = machine.workpiece.side if side_m is None else side_m
    # the layout's own check: positive mass and side, a cube that fits on the table
    check_workpiece(machine, Workpiece(mass_kg, (0.0, 0.0), side_m))
    (u_lo, u_hi), (v_lo, v_hi) = bounds = placement_bounds(machine, side_m)
    strokes_m = tuple(float(s) for s in strokes_m)

    def value(at: tuple[float, float]) -> float:
        return objective_value(machine, at, strokes_m, support, mass_kg, side_m, objective, zeta, path, segments)

    grid_u, grid_v = even_points(u_lo, u_hi, nu), even_points(v_lo, v_hi, nv)
    values = np.array([[value((u, v)) for v in grid_v] for u in grid_u])
    i, j = np.unravel_index(int(np.argmax(values)), values.shape)
    best_at, best = (float(grid_u[i]), float(grid_v[j])), float(values[i, j])
    centre = value((0.0, 0.0))
    if centre > best:
        best_at, best = (0.0, 0.0), centre
    if refine:
        best_at, best = _refine(value, best_at, best, grid_u, grid_v)
    return Placement(objective, strokes_m, support, mass_kg, side_m, bounds, best_at, best, centre,
                     grid_u, grid_v, values)


def _refine(value: Callable[[tuple[float, float]], float], start: tuple[float, float], start_value: float, grid_u: np.ndarray,
            grid_v: np.ndarray) -> tuple[tuple[float, float], float]:
    """Powell inside the grid cell(s) around ``start``, clipped to the table; kept if better."""
    step_u, step_v = grid_u[1] - grid_u[0], grid_v[1] - grid_v[0]
    cell = [(max(grid_u[0], start[0] - step_u), min(grid_u[-1], start[0] + step_u)),
            (max(grid_v[0], start[1] - step_v), min(grid_v[-1], start[1] + step_v))]
    # J ~ 1e2 Hz or 1e7 N/m: minimise the ratio to the start so tolerances mean the same
    found = scipy.optimize.minimize(lambda x: -value((x[0], x[1])) / start_value, np.array(start),
                                    method="Powell", bounds=cell, options={"xtol": 1e-6, "ftol": 1e-10})
    at = (float(np.clip(found.x[0], *cell[0])), float(np.clip(found.x[1], *cell[1])))
    refined = value(at)
    return (at, refined) if refined > start_value else (start, start_value)
