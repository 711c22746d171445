"""``bs-pin crosscheck``: the multibody path against the lumped path over the stroke."""

from __future__ import annotations

import argparse
from typing import Any

from ..report.text import crosscheck_table
from ..studies.crosscheck import TOLERANCE, crosscheck
from . import options

EXIT_CHECK_FAILED = 1


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("crosscheck", help="multibody vs lumped model over the stroke")
    options.add_machine(p)
    p.add_argument("--points", type=int, default=7, metavar="N", help="stroke positions (default 7)")
    p.add_argument("--tolerance", type=float, default=TOLERANCE, help="largest relative difference allowed")
    options.add_segments(p)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    options.check_option_count(args.points, "--points", 2)
    rows = crosscheck(options.machine_from_args(args), args.points, args.segments)
    print(crosscheck_table(rows, args.tolerance))
    return 0 if max(r.worst for r in rows) <= args.tolerance else EXIT_CHECK_FAILED
