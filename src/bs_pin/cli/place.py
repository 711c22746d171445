"""``bs-pin place``: the best place to clamp the workpiece. I/O only; numbers from ``placement``.

Wire-up in ``cli.build_parser``: ``add_place_parser(sub, _add_machine)``. The handler imports
``cli._machine`` lazily, because ``cli`` imports this module.
"""

from __future__ import annotations

import argparse
import json
from typing import Any, Callable

from .. import frf
from ..machine import SUPPORTS
from ..studies import placement


def add_place_parser(subparsers: Any, add_machine: Callable[[argparse.ArgumentParser], None]
                     ) -> argparse.ArgumentParser:
    """Register ``place`` on ``subparsers``; ``add_machine`` adds --machine."""
    p = subparsers.add_parser(
        "place", help="best workpiece position on the table (feed-mode frequency or dynamic stiffness)",
        description="Grid search over the table surface, then a bounded local refinement, for the "
                    "workpiece centre that maximises the objective (worst case over the stroke "
                    "with --whole-stroke).")
    add_machine(p)
    p.add_argument("--mass", type=float, required=True, metavar="KG", help="workpiece cube mass [kg]")
    p.add_argument("--side", type=float, metavar="M",
                   help="workpiece cube side [m] (default: workpiece.side of the machine)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--stroke", type=float, metavar="S",
                       help="one nut-centre position x [m]")
    where.add_argument("--whole-stroke", action="store_true",
                       help="worst case over the travel (the default when --stroke is not given)")
    p.add_argument("--stroke-points", type=int, default=placement.DEFAULT_STROKE_POINTS, metavar="N",
                   help=f"nut positions over the travel for --whole-stroke (default "
                        f"{placement.DEFAULT_STROKE_POINTS}, ends included)")
    p.add_argument("--support", choices=SUPPORTS, default="fixed-fixed",
                   help="bearing arrangement (default: fixed-fixed)")
    p.add_argument("--objective", choices=placement.OBJECTIVES, default="frequency",
                   help="maximise the feed-mode frequency [Hz] or the minimum dynamic stiffness "
                        "along x [N/m] (default: frequency)")
    p.add_argument("--zeta", type=float, default=frf.DEFAULT_ZETA, metavar="ZETA",
                   help=f"modal damping ratio for --objective dynamic-stiffness (default {frf.DEFAULT_ZETA})")
    p.add_argument("--grid", type=int, default=placement.DEFAULT_GRID, metavar="N",
                   help=f"grid points per table axis, >= 2 (default {placement.DEFAULT_GRID})")
    p.add_argument("--path", choices=placement.PLACEMENT_PATHS, default=placement.DEFAULT_PATH,
                   help=f"which model computes (default: {placement.DEFAULT_PATH}; the paths agree "
                        "to 1e-9)")
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    p.set_defaults(func=cmd_place)
    return p


def cmd_place(args: argparse.Namespace) -> int:
    from ..layout import check_stroke
    from .main import _machine  # lazy: cli imports this module

    frf.check_damping_ratio(args.zeta, "--zeta")
    placement.check_grid(args.grid, "--grid")
    machine = _machine(args)
    if args.stroke is not None:
        strokes = (check_stroke(machine, args.stroke),)
    else:
        strokes = placement.whole_stroke(machine, args.stroke_points, "--stroke-points")
    result = placement.best_placement(machine, args.mass, strokes, support=args.support,
                                      objective=args.objective, side_m=args.side, grid=args.grid,
                                      zeta=args.zeta, path=args.path)
    if args.json:
        print(json.dumps(place_json(result), indent=2))
    else:
        print(place_summary(result))
    return 0


def _format(value: float, unit: str) -> str:
    # frequencies in Hz, stiffnesses in the catalogue unit N/um
    return f"{value:.3f} Hz" if unit == "Hz" else f"{value / 1e6:.3f} N/um"


def place_summary(result: placement.Placement) -> str:
    """The best position, its value and its margin over the table centre."""
    strokes = (f"stroke {result.strokes_m[0]:g} m" if len(result.strokes_m) == 1 else
               f"worst case over {len(result.strokes_m)} strokes "
               f"{result.strokes_m[0]:g}-{result.strokes_m[-1]:g} m")
    (u_lo, u_hi), (v_lo, v_hi) = result.bounds_m
    what = {"frequency": "feed-mode frequency",
            "dynamic-stiffness": "minimum dynamic stiffness along x"}[result.objective]
    u, v = result.best_at_m
    return "\n".join([
        f"{result.mass_kg:g} kg cube of side {result.side_m:g} m, {result.support}, {strokes}",
        f"maximising the {what}; centres searched: u in [{u_lo:g}, {u_hi:g}] m, "
        f"v in [{v_lo:g}, {v_hi:g}] m ({len(result.grid_u_m)} x {len(result.grid_v_m)} grid + refinement)",
        f"  best   (u, v) = ({u:+.4f}, {v:+.4f}) m   {_format(result.best_value, result.unit)}",
        f"  centre (u, v) = ({0.0:+.4f}, {0.0:+.4f}) m   {_format(result.centre_value, result.unit)}",
        f"  margin over the centre: {_format(result.margin, result.unit)} "
        f"({result.margin_percent:+.3f} %)",
    ])


def place_json(result: placement.Placement) -> dict[str, Any]:
    """The JSON object of ``bs-pin place --json``; values in SI ([Hz] or [N/m])."""
    return {
        "objective": result.objective, "unit": result.unit, "support": result.support,
        "strokes_m": list(result.strokes_m), "mass_kg": result.mass_kg, "side_m": result.side_m,
        "bounds_m": {"u": list(result.bounds_m[0]), "v": list(result.bounds_m[1])},
        "best_at_m": list(result.best_at_m), "best_value": result.best_value,
        "centre_value": result.centre_value, "margin": result.margin,
        "margin_percent": result.margin_percent,
        "grid_points": [len(result.grid_u_m), len(result.grid_v_m)],
    }
