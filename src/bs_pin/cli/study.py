"""``bs-pin study``: one of the paper's studies, as CSV + PNG."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..errors import BsPinError
from ..report.files import save_figure
from ..model.machine import SUPPORTS
from ..studies import paper
from . import options

STUDIES = ("stroke", "mass", "position", "map")


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("study", help="one of the paper's studies: CSV + PNG")
    p.add_argument("study", choices=STUDIES,
                   help="stroke sweep, workpiece mass, five placements, or the table-surface map")
    options.add_machine(p)
    options.add_out(p, "study")
    p.add_argument("--points", type=int, default=23, metavar="N",
                   help="points of the stroke or mass sweep (default 23)")
    options.add_study_plan(p)
    # the spelling of release 0.1 for --study-stroke, kept for one release
    p.add_argument("--stroke", type=options.LENGTH, dest="study_stroke", help=argparse.SUPPRESS)
    options.add_sweep_options(p, segments=False)
    p.add_argument("--segments", type=options.segments_value, default=3, metavar="N",
                   help="rigid screw bodies: 3 = the paper's three-block screw (default); N >= 4 = a refined "
                        "screw (the stroke study finds its lowest modes, the others only the feed mode and the "
                        "static stiffness, proven per point); auto = refined until the first ten frequencies "
                        "move less than 0.5 %% from N to 2N")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from ..report import build, plots  # matplotlib: only when a figure is drawn

    if args.study == "stroke":
        options.refuse(args, ["study_stroke", "placements", "masses"],
                       "on the stroke study: it sweeps the nut over the whole stroke, without a workpiece")
    if args.study in ("position", "map"):
        options.refuse(args, ["points", "masses"], f"on the {args.study} study: they set the stroke and mass sweeps")
    if args.study != "map":
        options.refuse(args, ["grid"], f"on the {args.study} study: --grid sets the map")
    if args.study != "position":
        options.refuse(args, ["placements"], f"on the {args.study} study: --placements sets the position study")
    out = options.out_dir(args)
    options.study_options_from_args(args)  # the options' own errors before the machine is read
    if args.grid is not None and (args.grid[0] < 2 or args.grid[1] < 2):
        raise BsPinError(f"--grid = {args.grid}: needs at least 2 x 2 points")
    options.check_option_count(args.points, "--points", 3)
    machine = options.machine_from_args(args)
    how = options.study_options_from_args(args, machine)
    if args.segments == options.AUTO:
        print(f"screw: {how.segments} bodies ({args.refinement.rule}; the finest of both mountings at the ends and "
              "the middle of the stroke)")
    plan = options.plan_from_args(args, machine)
    nu, nv = plan.map_grid
    totals = {"stroke": args.points, "mass": args.points, "position": len(plan.placements_m),
              "map": nu * nv}
    # the paper's two mountings, as far as the axis takes them (a radial-only far bearing: no fixed-fixed)
    supports = machine.paper_mountings
    if len(supports) < len(SUPPORTS):
        print(f"note: {', '.join(s for s in SUPPORTS if s not in supports)} not studied: the far bearing carries "
              "no axial load (far_bearing.axial = 0)", file=sys.stderr)
    bar, tick = options.progress_bar(len(supports) * totals[args.study], f"study {args.study}")
    with bar:
        if args.study == "stroke":
            strokes = paper.even_points(machine.stroke.min, machine.stroke.max, args.points)
            data = [paper.stroke_sweep(machine, s, strokes, how=how, progress=tick) for s in supports]
            table = (build.write_stroke_csv, data)
            fig = plots.stroke_figure(data)
        elif args.study == "mass":
            data = [paper.mass_sweep(machine, s, paper.even_points(0.0, max(plan.masses_kg), args.points),
                                     stroke_m=plan.stroke_m, how=how, progress=tick) for s in supports]
            table = (build.write_mass_csv, data)
            fig = plots.mass_figure(data, plan.masses_kg)
        elif args.study == "position":
            data = [paper.position_study(machine, s, plan.placements_m, plan.stroke_m, how=how, progress=tick)
                    for s in supports]
            table = (build.write_position_csv, data)
            fig = plots.position_figure(data)
        else:
            data = [paper.surface_map(machine, s, nu, nv, stroke_m=plan.stroke_m, how=how, progress=tick)
                    for s in supports]
            table = (build.write_map_csv, data)
            fig = plots.map_figure(data, machine)
    # the folder is made only now, when there is something to put in it
    out.mkdir(parents=True, exist_ok=True)
    for name in (f"{args.study}.csv", f"{args.study}.png"):
        if (out / name).exists():
            print(f"note: {out / name} exists and is replaced", file=sys.stderr)
    write_table, rows = table
    write_table(out / f"{args.study}.csv", rows)
    save_figure(fig, out / f"{args.study}.png")
    if args.study in ("stroke", "mass"):
        axis = (lambda d: d.strokes_m, "s =", "m") if args.study == "stroke" else (lambda d: d.masses_kg, "", "kg")
        for d in data:
            text = build.feed_switch_text(d, axis[0](d), axis[1], axis[2])
            if text:
                print(f"note: {text}")
    print(f"wrote {out / (args.study + '.csv')} and {out / (args.study + '.png')}")
    return 0
