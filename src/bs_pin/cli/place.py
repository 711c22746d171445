"""``bs-pin place``: the best place on the table to clamp the workpiece."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..solvers import frf
from ..solvers.analysis import ends_and_middle
from ..errors import BsPinError
from ..model.layout import check_stroke
from ..report.text import place_json, place_summary
from ..studies import placement
from . import options


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "place", help="best workpiece position on the table (feed-mode frequency or dynamic stiffness)",
        description="Grid search over the table surface, then a bounded local refinement, for the "
                    "workpiece centre that maximises the objective (worst case over the stroke "
                    "with --whole-stroke).")
    options.add_machine(p)
    p.add_argument("--workpiece-mass", type=options.MASS, metavar="KG", help="workpiece cube mass [kg] (required)")
    p.add_argument("--workpiece-side", type=options.LENGTH, metavar="M",
                   help="workpiece cube side [m] (default: workpiece.side of the machine)")
    # the spellings of release 0.1, kept for one release: the same options as everywhere else
    p.add_argument("--mass", type=options.MASS, dest="workpiece_mass", help=argparse.SUPPRESS)
    p.add_argument("--side", type=options.LENGTH, dest="workpiece_side", help=argparse.SUPPRESS)
    where = p.add_mutually_exclusive_group()
    where.add_argument("--stroke", type=options.LENGTH, metavar="S",
                       help="one nut-centre position x [m]")
    where.add_argument("--whole-stroke", action="store_true",
                       help="worst case over the travel (the default when --stroke is not given)")
    p.add_argument("--stroke-points", type=int, default=placement.DEFAULT_STROKE_POINTS, metavar="N",
                   help=f"nut positions over the travel for --whole-stroke (default "
                        f"{placement.DEFAULT_STROKE_POINTS}, ends included)")
    options.add_support(p)
    p.add_argument("--objective", choices=placement.OBJECTIVES, default="frequency",
                   help="maximise the feed-mode frequency [Hz] or the minimum dynamic stiffness "
                        "along x [N/m] (default: frequency)")
    p.add_argument("--zeta", type=float, default=frf.DEFAULT_ZETA, metavar="ZETA",
                   help=f"modal damping ratio for --objective dynamic-stiffness (default {frf.DEFAULT_ZETA})")
    p.add_argument("--grid", type=int, nargs="+", default=[placement.DEFAULT_GRID], metavar=("NU", "NV"),
                   help="grid points along u (x) and v (y) of the table, each >= 2 (default "
                        f"{placement.DEFAULT_GRID} {placement.DEFAULT_GRID}; one number: the same along both)")
    p.add_argument("--path", choices=placement.PLACEMENT_PATHS, default=placement.DEFAULT_PATH,
                   help=f"which model computes (default: {placement.DEFAULT_PATH}; the paths agree "
                        "to 1e-9)")
    options.add_segments(p, options.AUTO)
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    if args.workpiece_mass is None:
        raise BsPinError("--workpiece-mass KG is required: the mass of the workpiece to place")
    frf.check_damping_ratio(args.zeta, "--zeta")
    grid = placement.check_grid(args.grid[0] if len(args.grid) == 1 else args.grid, "--grid")
    if args.objective == "frequency":
        options.refuse(args, ["zeta"], "with --objective frequency: damping moves no natural frequency")
    if args.stroke is not None:
        options.refuse(args, ["stroke_points"], "with --stroke S: only --whole-stroke takes several strokes")
    machine = options.machine_from_args(args)
    if args.stroke is not None:
        strokes = (check_stroke(machine, args.stroke),)
    else:
        strokes = placement.whole_stroke(machine, args.stroke_points, "--stroke-points")
    side = args.workpiece_side if args.workpiece_side is not None else machine.workpiece.side
    # auto: N converged at both ends and the middle of the strokes (the finest), cube centred
    ends = ends_and_middle(min(strokes), max(strokes))
    segments = options.resolve_segments(args, machine, ends, args.support,
                                        options.Workpiece(args.workpiece_mass, (0.0, 0.0), side))
    result = placement.best_placement(machine, args.workpiece_mass, strokes, support=args.support,
                                      objective=args.objective, side_m=args.workpiece_side, grid=grid,
                                      zeta=args.zeta, path=args.path, segments=segments)
    if args.json:
        print(json.dumps({**place_json(result), "provenance": options.provenance(args, segments)}, indent=2))
    else:
        print(place_summary(result))
        if args.refinement is not None:
            at = ", ".join(f"{s:g}" for s in ends)
            print(f"screw: {segments} bodies ({args.refinement.rule}; the finest of s = {at} m)")
    return 0
