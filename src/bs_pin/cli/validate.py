"""``bs-pin validate``: the paper's lumped model and the refined multibody model against FE."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..report.text import validation_report
from ..studies.paper import even_points
from ..studies.validation import validate_all, validation_json, validation_steps
from . import options


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("validate", help="3-block lumped vs refined multibody vs OpenSees FE (lead and diagonal nut, nut contact)")
    options.add_machine(p)
    p.add_argument("--points", type=int, default=5, metavar="N", help="stroke positions (default 5)")
    p.add_argument("--png", metavar="FILE",
                   help="also write the convergence plot (error vs N) as this PNG file")
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    options.check_option_count(args.points, "--points", 2)
    options.output_file(args.png, "--png")
    machine = options.machine_from_args(args)
    strokes = even_points(machine.stroke.min, machine.stroke.max, args.points)
    bar, tick = options.progress_bar(validation_steps(args.points, len(machine.paper_mountings)), "validate")
    with bar:
        result = validate_all(machine, strokes, progress=tick)
    if args.png:
        from ..report import build  # matplotlib: only when a figure is drawn

        build.write_convergence_png(result, args.png)
    if args.json:
        print(json.dumps({**validation_json(result), "provenance": options.provenance(args, result.lead.segments)},
                         indent=2))
    else:
        print(validation_report(result))
        if args.png:
            print(f"convergence plot: {args.png}")
    return 0
