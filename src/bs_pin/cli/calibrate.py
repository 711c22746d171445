"""``bs-pin calibrate``: fit joint stiffnesses to measured natural frequencies."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ..errors import BsPinError
from ..report.files import atomic_write_text, check_folder_output
from ..measured.measurements import read_modal_table, read_sensors, read_shapes
from ..measured import calibration
from . import options


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "calibrate", help="fit joint stiffnesses to measured modes, with 95 %% intervals",
        description="Least squares on the relative frequency residuals of every measured mode of every "
                    "configuration at once, in log-parameters, with analytic eigenvalue sensitivities and "
                    "a multi-start; then 95 % intervals, the correlation matrix, the singular values of the "
                    "scaled Jacobian and a verdict per parameter (docs/measurements.md).")
    options.add_machine(p)
    p.add_argument("--measured", required=True, metavar="FILE", help="modal-table CSV (docs/measurements.md)")
    p.add_argument("--fit", nargs="+", default=list(calibration.DEFAULT_FIT), metavar="P",
                   help="parameters to fit (default: " + " ".join(calibration.DEFAULT_FIT) + "); also "
                        + ", ".join(p for p in calibration.PARAMETERS if p not in calibration.DEFAULT_FIT))
    p.add_argument("--sensors", metavar="FILE", help="sensors TOML, for --shapes")
    p.add_argument("--shapes", metavar="FILE",
                   help="measured mode shapes at the sensors (long CSV or UFF 55): pairs those modes by MAC")
    p.add_argument("--bounds", type=float, nargs=2, default=list(calibration.DEFAULT_BOUNDS), metavar=("LO", "HI"),
                   help="the fit keeps each parameter within these factors of its initial value (default 0.1 10)")
    p.add_argument("--starts", type=int, default=calibration.DEFAULT_STARTS, metavar="N",
                   help=f"fits from the initial values and N-1 Latin-hypercube starts (default "
                        f"{calibration.DEFAULT_STARTS})")
    p.add_argument("-o", "--output", metavar="FILE", help="write the updated machine TOML")
    p.add_argument("--report", metavar="DIR", help="write an HTML report folder (replaced whole)")
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    p.set_defaults(func=run)
    return p


def summary(result: calibration.Calibration, measured_from: str) -> str:
    lines = [f"{result.machine.name} calibrated to {measured_from}: {len(result.residuals)} modes, "
             f"{len({r.row.configuration for r in result.residuals})} configurations",
             f"rms frequency error {result.rms_before_pct:.3g} % -> {result.rms_after_pct:.3g} % "
             f"(residual sd {result.sigma_pct:.3g} %, {result.dof} dof; {result.agreeing_starts} of "
             f"{len(result.starts)} starts reached the best fit)", "",
             f"  {'parameter':<20} {'initial':>11} {'fitted':>11} {'95 % interval':>25}  verdict"]
    for p in result.parameters:
        lines.append(f"  {p.name:<20} {p.initial:11.4g} {p.value:11.4g} {p.ci95[0]:12.4g} .. {p.ci95[1]:<10.4g}  "
                     f"{p.verdict}")
    if result.correlated_pairs:
        lines += ["", "strongly correlated (|r| > 0.8): " + "; ".join(f"{a} / {b}: r = {r:+.3f}"
                                                                    for a, b, r in result.correlated_pairs)]
    for c in result.combinations:
        lines += ["", f"not separated: {', '.join(c.parameters)}",
                  f"  the data determine {c.description} (95 % within a factor {c.factor95:.3g})"]
        if c.separate_by:
            lines.append(f"  to separate them, measure {c.separate_by} (|r| would fall to {c.correlation_after:.2f})")
    lines += ["", "singular values of the scaled Jacobian: " + ", ".join(f"{s:.3g}" for s in result.singular_values)]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    names = calibration.check_parameters(args.fit, "--fit")
    bounds = calibration.check_bounds(args.bounds, "--bounds")
    if bool(args.sensors) != bool(args.shapes):
        raise BsPinError("--sensors and --shapes go together: the shapes are values at the sensors")
    output = options.output_file(args.output, "-o")
    report = check_folder_output(args.report, "--report") if args.report else None
    starts = options.check_option_count(args.starts, "--starts", 1)
    machine = options.machine_from_args(args)
    rows = read_modal_table(args.measured, "--measured")
    shapes = None
    if args.shapes:
        shapes = read_shapes(args.shapes, rows, read_sensors(args.sensors, "--sensors"), "--shapes")
    result = calibration.calibrate(machine, rows, names, shapes, bounds, starts)
    toml_text = calibration.updated_machine_toml(result, args.measured)
    notes = sys.stderr if args.json else sys.stdout
    if output is not None:
        atomic_write_text(output, toml_text)
        print(f"wrote {output}", file=notes)
    if report is not None:
        from ..report.calibration import write_calibration_report  # matplotlib: only when asked for

        print(f"wrote {write_calibration_report(report, result, args.measured, toml_text)}", file=notes)
    if args.json:
        print(json.dumps({**calibration.calibration_json(result), "provenance": options.provenance(args)}, indent=2))
    else:
        print(summary(result, args.measured))
    return 0
