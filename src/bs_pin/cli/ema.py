"""``bs-pin ema``: the modes of measured FRFs (UFF 58) as modal-table rows, with the stability
diagram and the reconstructed FRFs as PNGs."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BsPinError
from ..report.files import save_figure
from ..model.machine import SUPPORTS
from ..measured.measurements import (
    Configuration,
    MeasuredMode,
    read_frf_uff,
    read_modal_table,
    read_sensors,
)
from ..report.measured_files import write_modal_table, write_shapes_csv
from ..measured import ema
from . import options


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "ema", help="modes of measured FRFs (UFF 58) by LSCF/LSFD, written as modal-table rows",
        description="Experimental modal analysis with sdypy-EMA: LSCF poles over the model orders, "
                    "stable poles picked automatically from the stability diagram, modal constants by "
                    "LSFD. Writes the modes as rows of a modal table (docs/measurements.md) for "
                    "'bs-pin calibrate', and two PNGs: the stability diagram and the reconstructed "
                    "FRFs over the measured ones.")
    p.add_argument("frf", metavar="FRF.uff", help="UFF file with the measured FRFs (data sets 58), one reference")
    p.add_argument("--stroke", type=options.LENGTH, required=True, metavar="S",
                   help="nut-centre position x [m] of the measured configuration")
    p.add_argument("--support", choices=SUPPORTS, required=True, help="bearing arrangement when measured")
    p.add_argument("--workpiece-mass", type=options.MASS, default=0.0, metavar="KG",
                   help="workpiece mass [kg] when measured (default 0: none)")
    p.add_argument("--workpiece-at", type=options.LENGTH, nargs=2, metavar=("U", "V"),
                   help="workpiece centre from the table centre [m] (default 0 0)")
    p.add_argument("--sensors", metavar="FILE",
                   help="sensors TOML: names the responses (a table sensor along x labels the feed "
                        "mode) and writes the mode shapes at them")
    p.add_argument("--out", required=True, metavar="FILE", help="modal-table CSV to write")
    p.add_argument("--append", action="store_true", help="add the rows to --out (and its shapes file)")
    p.add_argument("--band", type=options.FREQUENCY, nargs=2, metavar=("LO", "HI"),
                   help="frequency band [Hz] of the analysis (default: the file's measured lines from 5 Hz; one partly "
                        "outside them is clipped to them)")
    p.add_argument("--max-order", type=int, default=ema.DEFAULT_ORDER, metavar="N",
                   help=f"highest LSCF polynomial order (default {ema.DEFAULT_ORDER}; model orders up to 2N)")
    p.add_argument("--stability-png", metavar="FILE",
                   help="stability diagram (default: next to --out, <name>-stability.png)")
    p.add_argument("--frf-png", metavar="FILE",
                   help="reconstructed vs measured FRFs (default: next to --out, <name>-frf.png)")
    p.add_argument("--shapes-out", metavar="FILE",
                   help="mode shapes, long CSV (with --sensors; default: next to --out, <name>-shapes.csv)")
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    p.set_defaults(func=run)
    return p


def _beside(out: Path, suffix: str) -> str:
    return str(out.with_name(f"{out.stem}-{suffix}"))


def shapes_at_sensors(result: ema.EmaResult, sensors) -> tuple[np.ndarray, int | None]:
    """(sensors x modes) real shapes, NaN where a sensor has no response, and the index of the
    response of a table sensor along x (None: none)."""
    responses = result.measured.responses
    out = np.full((len(sensors), len(result.frequencies_hz)), np.nan)
    table_x = None
    for k, s in enumerate(sensors):
        match = [i for i, (node, _) in enumerate(responses) if node == s.node]
        if not match:
            continue
        i = match[0]
        axis, sensor_axis = responses[i][1].lstrip("-"), s.direction.lstrip("-")
        if axis != sensor_axis:
            raise BsPinError(f"--sensors: sensor {s.name!r} (node {s.node}) measures along {s.direction} but "
                             f"the FRF of node {s.node} is along {responses[i][1]}")
        sign = 1.0 if responses[i][1].startswith("-") == s.direction.startswith("-") else -1.0
        out[k] = sign * result.shapes[i]
        if s.body == "table" and sensor_axis == "x" and table_x is None:
            table_x = i
    return out, table_x


def run(args: argparse.Namespace) -> int:
    if not np.isfinite(args.stroke):
        raise BsPinError(f"--stroke = {args.stroke}: must be a finite number [m]")
    if args.workpiece_mass < 0 or not np.isfinite(args.workpiece_mass):
        raise BsPinError(f"--workpiece-mass = {args.workpiece_mass}: must be a finite mass >= 0 [kg]")
    if args.workpiece_at and not args.workpiece_mass:
        raise BsPinError("--workpiece-at needs --workpiece-mass KG")
    if args.workpiece_at and not np.all(np.isfinite(args.workpiece_at)):
        raise BsPinError(f"--workpiece-at = {' '.join(map(str, args.workpiece_at))}: must be two finite numbers [m]")
    out = options.output_file(args.out, "--out")
    assert out is not None
    if not args.sensors:
        options.refuse(args, ["shapes_out"], "without --sensors: there are no sensors to give shapes at")
    stability_png = options.output_file(args.stability_png or _beside(out, "stability.png"), "--stability-png")
    frf_png = options.output_file(args.frf_png or _beside(out, "frf.png"), "--frf-png")
    shapes_out = options.output_file(args.shapes_out or _beside(out, "shapes.csv"), "--shapes-out") \
        if args.sensors else None
    sensors = read_sensors(args.sensors, "--sensors") if args.sensors else None
    frfs = read_frf_uff(args.frf, "FRF.uff")
    lo, hi, note = ema.band_of(frfs, args.band, "--band")
    if note:
        print(f"bs-pin: note: {note}", file=sys.stderr)
    ema.check_band(frfs, lo, hi, "--band")
    result = ema.identify(frfs, lo, hi, options.check_option_count(args.max_order, "--max-order", ema.MIN_ORDER))
    u, v = args.workpiece_at or (0.0, 0.0)
    config = Configuration(args.support, float(args.stroke), float(args.workpiece_mass), float(u), float(v))
    labels = [""] * len(result.frequencies_hz)
    shapes, table_x = shapes_at_sensors(result, sensors) if sensors else (None, None)
    if table_x is not None:
        labels[ema.feed_mode_of(result, table_x)] = "feed"
    rows = [MeasuredMode(config, label, float(f), float(z))
            for label, f, z in zip(labels, result.frequencies_hz, result.damping)]
    notes = sys.stderr if args.json else sys.stdout
    appended = args.append and out.exists()
    if appended:
        old = [r for r in read_modal_table(out, "--out") if r.configuration == config]
        if old:
            raise BsPinError(f"--append: {out} already holds modes of {config.describe()} ({old[0].where}); "
                             "one ema per configuration (give another --out, or leave --append out to replace it)")
    write_modal_table(out, rows, append=args.append, name="--out",
                      comment=f"modes of {args.frf} by bs-pin ema (LSCF/LSFD, {lo:g}-{hi:g} Hz)")
    print(f"{'added to' if appended else 'wrote'} {out}", file=notes)
    if sensors and shapes_out is not None:
        present = ~np.all(np.isnan(shapes), axis=1)
        kept = tuple(s for s, keep in zip(sensors, present) if keep)
        write_shapes_csv(shapes_out, [(row, shapes[present, j]) for j, row in enumerate(rows)], kept,
                         append=args.append)
        print(f"wrote {shapes_out}", file=notes)
    from ..report import calibration as figures  # matplotlib: only now

    names = None
    if sensors:
        by_node = {s.node: s.name for s in sensors}
        names = [by_node.get(node, f"node {node}{d}") for node, d in frfs.responses]
    save_figure(figures.stability_figure(result), stability_png)
    save_figure(figures.reconstruction_figure(result, names), frf_png)
    print(f"wrote {stability_png}\nwrote {frf_png}", file=notes)
    if args.json:
        print(json.dumps({"configuration": config.__dict__, "modes": [
            {"frequency_hz": r.frequency_hz, "damping_ratio": r.damping_ratio, "mode": r.mode,
             "stable_orders": int(c)} for r, c in zip(rows, result.stable_count)],
            "fit_error": [float(e) for e in result.fit_error()]}, indent=2))
    else:
        print(f"{config.describe()}: {len(rows)} modes in {lo:g}-{hi:g} Hz")
        print("  frequency [Hz]  damping   stable orders  label")
        for r, c in zip(rows, result.stable_count):
            print(f"  {r.frequency_hz:14.3f}  {r.damping_ratio:7.4f}  {int(c):5d} of {len(result.orders):<5d}  {r.mode}")
        if table_x is None:
            print("  (no table sensor along x among the responses: no row is labelled feed)")
    return 0
