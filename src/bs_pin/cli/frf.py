"""``bs-pin frf``: receptance and dynamic stiffness at the table over frequency."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from ..solvers import frf
from ..solvers.analysis import check_memory
from ..report.files import save_figure
from ..engines.memory import dense_memory_bytes
from ..report.text import frf_json, frf_summary
from . import options

FRF_PATHS = ("multibody", "lumped", "banded")


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "frf", help="dynamic stiffness |F/X| at the table vs frequency (modal damping)",
        description="Receptance X/F and dynamic stiffness F/X at the table's centre of gravity "
                    "by modal superposition with modal damping ratio zeta.")
    options.add_configuration(p, segments=options.AUTO)
    p.add_argument("--zeta", type=float, default=frf.DEFAULT_ZETA, metavar="ZETA",
                   help=f"modal damping ratio of every mode, 0 < zeta < 1 (default {frf.DEFAULT_ZETA})")
    p.add_argument("--direction", nargs="+", choices=frf.DIRECTIONS, default=["x"],
                   help="force and response direction(s) at the table (default: x, the feed axis)")
    p.add_argument("--f-max", type=options.FREQUENCY, metavar="HZ",
                   help=f"highest frequency [Hz] (default: the three-block screw {frf.F_MAX_OVER_HIGHEST_MODE:g} x "
                        f"its highest natural frequency; a refined one {frf.REFINED_F_MAX_HZ:g} Hz, or 1.2 x its "
                        "10th mode if higher: its highest modes are the discretisation's, not the axis')")
    p.add_argument("--points", type=int, default=frf.DEFAULT_POINTS, metavar="N",
                   help=f"log-spaced frequencies, >= 10 (default {frf.DEFAULT_POINTS}); the "
                        "resonance frequencies are always added")
    p.add_argument("--path", choices=FRF_PATHS, default=None,
                   help=f"which model computes (default: multibody, through the URDF, up to "
                        f"{frf.DENSE_MAX_SEGMENTS} screw bodies; banded above: the modes below "
                        f"{frf.BANDED_MODES_ABOVE:g} x f_max and the static part of the rest, O(N))")
    p.add_argument("--csv", metavar="FILE", help="write the curves as CSV (units in the header)")
    p.add_argument("--png", metavar="FILE", help="write a plot of |X/F| and |F/X|")
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    # flags first, so a bad one is reported before any model is built
    zeta = frf.check_damping_ratio(args.zeta, "--zeta")
    points = frf.check_points(args.points, "--points")
    f_max = None if args.f_max is None else frf.check_f_max(args.f_max, "--f-max")
    directions = list(dict.fromkeys(args.direction))  # each once, in the order given
    options.output_file(args.csv, "--csv")
    options.output_file(args.png, "--png")
    layout = options.layout_from_args(args)
    path = args.path or frf.default_path(layout.segments)
    if path != "banded":
        nv = 6 * len(layout.bodies)
        check_memory(dense_memory_bytes(nv, path), f"frf on the {path} path", nv,
                     "use --path banded (O(N) memory) or fewer screw segments")
    result, f_max = frf.response_analysis(layout, path, f_max)
    grid = frf.frequency_grid(result.modes, zeta, f_max, points)
    responses = [frf.frequency_response(result, layout, d, zeta, frequencies_hz=grid)
                 for d in directions]
    # with --json, stdout holds the JSON object only: notes about files go to stderr
    notes = sys.stderr if args.json else sys.stdout
    if args.csv or args.png:
        from ..report import build, plots  # matplotlib: only when a file is asked for

        if args.csv:
            build.write_frf_csv(Path(args.csv), responses)
            print(f"wrote {args.csv}", file=notes)
        if args.png:
            save_figure(plots.frf_figure(responses, result, layout), Path(args.png))
            print(f"wrote {args.png}", file=notes)
    if args.json:
        print(json.dumps({**frf_json(layout, result, responses), "provenance": options.provenance(args, layout.segments)}, indent=2))
    else:
        print(frf_summary(layout, result, responses))
    return 0
