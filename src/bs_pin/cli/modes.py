"""``bs-pin modes``: natural frequencies, mode kinds, the feed mode and the static stiffness."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from ..solvers.analysis import PATHS, analyse, analyse_urdf
from ..errors import BsPinError
from ..report.files import write_csv
from ..modal import is_translation
from ..report.text import configuration_json, describe, modes_json, modes_table
from . import options


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("modes", help="natural frequencies, mode kinds and static stiffness")
    options.add_configuration(p, stroke_required=False, segments=options.AUTO)
    p.add_argument("--urdf", metavar="FILE",
                   help="analyse this URDF (any robot with bs_pin:bushing elements) instead of a machine")
    p.add_argument("--count", type=int, default=10, metavar="N", help="modes to list (default 10)")
    p.add_argument("--path", choices=PATHS, default=None,
                   help="which model computes (default: multibody, through the URDF, for the paper's "
                        "three-block screw; banded, O(N), for a refined screw; multibody and lumped hold "
                        "every mode in dense matrices)")
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    p.add_argument("--shapes", metavar="FILE.csv",
                   help="also write the mass-normalised mode shapes of the listed modes as CSV: one row per "
                        "body and coordinate, with its unit, one column per mode")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    options.check_option_count(args.count, "--count", 1)
    shapes_file = options.output_file(args.shapes, "--shapes")
    if args.urdf is not None:  # any URDF with bushing elements: the generic engine
        options.refuse(args, ["machine", "allow_implausible", "stroke", "support", "workpiece_mass", "workpiece_at", "workpiece_side",
                              "segments", "path"],
                       "with --urdf FILE: the URDF is the whole configuration, and it goes through Pinocchio")
        try:
            text = Path(args.urdf).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise BsPinError(f"--urdf = {args.urdf!r}: must be a readable UTF-8 file ({err})") from None
        result = _analyse_urdf_file(text)
        title, meta = f"URDF {args.urdf}", {"urdf": args.urdf}
    else:
        if args.stroke is None:
            raise BsPinError("--stroke S is required (or --urdf FILE)")
        layout = options.layout_from_args(args)
        path = args.path or ("multibody" if layout.segments == 3 else "banded")
        result = analyse(layout, path, count=args.count)
        title, meta = describe(layout), configuration_json(layout)
        meta["path"] = path
        if args.refinement is not None:
            meta["refinement"] = args.refinement.as_json()
            title += f"\nscrew: {layout.segments} bodies ({args.refinement.rule})"
    if shapes_file is not None:
        write_model_shapes_csv(shapes_file, result, args.count)
    if args.json:
        print(json.dumps({**modes_json(meta, result, args.count), "provenance": options.provenance(args, meta.get("segments"))}, indent=2))
    else:
        print(modes_table(title, result, args.count))
    return 0


LARGE_MODEL_BYTES = 500e6  # [B] above this, say how much memory the model needs before building it


def _analyse_urdf_file(text: str):
    """analyse_urdf, with the model's memory checked first (one line, exit 2, when it does not
    fit), a note on stderr when it is large, and the result's warnings on stderr."""
    from ..engines import multibody  # Pinocchio only when a URDF is analysed

    nv = multibody.degrees_of_freedom(text)
    need = multibody.check_data_memory(nv)
    if need > LARGE_MODEL_BYTES:
        print(f"bs-pin: note: the URDF has {nv} degrees of freedom: building its model needs about "
              f"{multibody.memory_text(need)} of memory", file=sys.stderr)
    result = analyse_urdf(text)
    for warning in result.warnings:
        print(f"bs-pin: warning: {warning}", file=sys.stderr)
    return result


def write_model_shapes_csv(path, result, count: int) -> None:
    """Mode shapes for other tools: rows (body, coordinate, unit), columns mode 1..count with the
    frequency in the header; phi^T M phi = 1, so a translation is in m/sqrt(kg), a rotation in
    rad/sqrt(kg)."""
    n = min(count, len(result.frequencies_hz))
    header = ["body", "coordinate", "unit"] + [f"mode{j + 1}_{result.frequencies_hz[j]:.6g}hz" for j in range(n)]
    rows = [[body, comp, "m/sqrt(kg)" if is_translation(comp) else "rad/sqrt(kg)",
             *(float(v) for v in result.shapes[i, :n])] for i, (body, comp) in enumerate(result.labels)]
    write_csv(path, header, rows)
