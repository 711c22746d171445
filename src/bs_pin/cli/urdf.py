"""``bs-pin urdf``: the URDF text of one configuration."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..report.files import atomic_write_text
from ..model.urdf import layout_to_urdf
from . import options


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("urdf", help="write the URDF of one configuration")
    options.add_configuration(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="output file ('-': stdout)")
    # an existing FILE is replaced (with a note), as every output of every command; --force, which
    # this command once required for that, is accepted and does nothing
    p.add_argument("--force", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    if args.output != "-":
        options.output_file(args.output, "-o")
    text = layout_to_urdf(options.layout_from_args(args))
    if args.output == "-":
        sys.stdout.write(text)
    else:
        atomic_write_text(args.output, text)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0
