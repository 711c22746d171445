"""The ``bs-pin`` command line. I/O only: every number comes from the library.

Bad input of any kind ends with one line ``bs-pin: error: ...`` on stderr and exit code 2,
never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Callable, Sequence

from ..errors import BsPinError
from ..layout import Layout, Workpiece, build_layout
from ..machine import SUPPORTS, Machine, load_machine, reference_machine

EXIT_BAD_INPUT = 2
EXIT_CHECK_FAILED = 1


class UsageError(BsPinError):
    """A command line argparse could not parse (bad flag, bad number, bad choice)."""


class _Parser(argparse.ArgumentParser):
    """argparse, but its errors go through the one error path of :func:`main`."""

    def error(self, message: str):  # type: ignore[override]
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _machine(args: argparse.Namespace) -> Machine:
    """The machine of --machine (or the embedded one), refused if a body of it is left free."""
    from ..analysis import check_restrained

    machine = load_machine(args.machine) if args.machine else reference_machine()
    mid = 0.5 * (machine.stroke.min + machine.stroke.max)
    for support in SUPPORTS:
        check_restrained(build_layout(machine, mid, support))
    return machine


def _add_machine(p: argparse.ArgumentParser) -> None:
    p.add_argument("--machine", metavar="FILE",
                   help="machine TOML file (default: the embedded reference machine)")


def _add_configuration(p: argparse.ArgumentParser, stroke_required: bool = True) -> None:
    _add_machine(p)
    p.add_argument("--stroke", type=float, required=stroke_required, metavar="S",
                   help="nut-centre position x [m], within [stroke.min, stroke.max]")
    p.add_argument("--support", choices=SUPPORTS, default="fixed-fixed",
                   help="bearing arrangement (default: fixed-fixed)")
    p.add_argument("--workpiece-mass", type=float, metavar="KG",
                   help="workpiece cube mass [kg] (0 or absent: no workpiece)")
    p.add_argument("--workpiece-at", type=float, nargs=2, metavar=("U", "V"),
                   help="workpiece centre from the table centre in the table plane [m] (default 0 0)")
    p.add_argument("--workpiece-side", type=float, metavar="M",
                   help="workpiece cube side [m] (default: workpiece.side of the machine)")
    _add_segments(p)


def _layout(args: argparse.Namespace) -> Layout:
    machine = _machine(args)
    workpiece = None
    if args.workpiece_mass is None and (args.workpiece_at is not None or args.workpiece_side is not None):
        raise BsPinError("--workpiece-at/--workpiece-side need --workpiece-mass KG")
    if args.workpiece_mass is not None and args.workpiece_mass != 0:
        workpiece = Workpiece(args.workpiece_mass, tuple(args.workpiece_at or (0.0, 0.0)),
                              args.workpiece_side if args.workpiece_side is not None
                              else machine.workpiece.side)
    from ..analysis import check_layout

    layout = build_layout(machine, args.stroke, args.support, workpiece, args.segments)
    warning = check_layout(layout)
    if warning:
        print(f"bs-pin: warning: {warning}", file=sys.stderr)
    return layout


# ------------------------------------------------------------------------------ urdf
def cmd_urdf(args: argparse.Namespace) -> int:
    from ..io_files import atomic_write_text, check_output
    from ..urdf import layout_to_urdf

    if args.output != "-":
        check_output(args.output, args.force, "-o")
    text = layout_to_urdf(_layout(args))
    if args.output == "-":
        sys.stdout.write(text)
    else:
        atomic_write_text(args.output, text)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0


# ----------------------------------------------------------------------------- modes
def cmd_modes(args: argparse.Namespace) -> int:
    from ..analysis import analyse, analyse_system, multibody_system
    from ..report.text import configuration_json, describe, modes_json, modes_table

    if args.count < 1:
        raise BsPinError(f"--count = {args.count}: must be a positive integer")
    if args.urdf is not None:  # any URDF with bushing elements: the generic engine
        try:
            text = Path(args.urdf).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise BsPinError(f"--urdf = {args.urdf!r}: must be a readable UTF-8 file ({err})") from None
        system = multibody_system(text)
        kinds = {body: ("screw" if body.startswith("screw") else "table") for body, _ in system.labels}
        result = analyse_system(system, kinds)
        title, meta = f"URDF {args.urdf}", {"urdf": args.urdf}
    else:
        if args.stroke is None:
            raise BsPinError("--stroke S is required (or --urdf FILE)")
        layout = _layout(args)
        result = analyse(layout, args.path)
        title, meta = describe(layout), configuration_json(layout)
    if args.json:
        print(json.dumps(modes_json(meta, result, args.count), indent=2))
    else:
        print(modes_table(title, result, args.count))
    return 0


# ------------------------------------------------------------------------ crosscheck
def cmd_crosscheck(args: argparse.Namespace) -> int:
    from ..report.text import crosscheck_table
    from ..studies.crosscheck import crosscheck

    if args.points < 2:
        raise BsPinError(f"--points = {args.points}: must be at least 2")
    rows = crosscheck(_machine(args), args.points, args.segments)
    print(crosscheck_table(rows, args.tolerance))
    return 0 if max(r.worst for r in rows) <= args.tolerance else EXIT_CHECK_FAILED


# ----------------------------------------------------------------------- studies
def _progress_bar(total: int, label: str):
    """A tqdm bar on stderr (silent when stderr is not a terminal) and its tick function."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=label, unit="config", file=sys.stderr, disable=None, leave=False)
    return bar, (lambda: bar.update(1))


def _out_dir(args: argparse.Namespace) -> Path:
    """The output folder; says so when files already in it will be replaced."""
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise BsPinError(f"--out = {str(out)!r}: must be a folder (a file of that name exists)")
    if out.is_dir() and any(out.iterdir()):
        print(f"note: {out} is not empty: files of the same name in it are replaced", file=sys.stderr)
    out.mkdir(parents=True, exist_ok=True)
    return out


def _add_segments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--segments", type=int, default=3, metavar="N",
                   help="rigid screw bodies: 3 = the paper's three-block screw (default); "
                        "N >= 4 = refined rigid-finite-element screw")


def _add_sweep_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--path", choices=("fast", "multibody", "lumped"), default="fast",
                   help="fast: one Pinocchio model, batched solves (default); multibody: URDF + "
                        "Pinocchio per configuration; lumped: the hand-derived model")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="processes for the fast path (same results, same order as 1)")
    _add_segments(p)


def _sweep_options(args: argparse.Namespace):
    from ..layout import check_segments
    from ..studies.paper import Sweep

    if args.jobs < 1:
        raise BsPinError(f"--jobs = {args.jobs}: must be a positive integer")
    return Sweep(path=args.path, jobs=args.jobs, segments=check_segments(args.segments))


def cmd_study(args: argparse.Namespace) -> int:
    import numpy as np

    from ..io_files import save_figure
    from ..report import build as report
    from ..report import plots
    from ..studies import paper as studies

    machine, out = _machine(args), _out_dir(args)
    how = _sweep_options(args)
    both = SUPPORTS
    if args.grid is not None and (args.grid[0] < 2 or args.grid[1] < 2):
        raise BsPinError(f"--grid = {args.grid}: needs at least 2 x 2 points")
    if args.points < 3:
        raise BsPinError(f"--points = {args.points}: must be at least 3")
    nu, nv = args.grid or (25, 19)
    totals = {"stroke": args.points, "mass": args.points, "position": len(studies.PAPER_POSITIONS_M),
              "map": nu * nv}
    bar, tick = _progress_bar(2 * totals[args.study], f"study {args.study}")
    with bar:
        if args.study == "stroke":
            strokes = np.linspace(machine.stroke.min, machine.stroke.max, args.points)
            data = [studies.stroke_sweep(machine, s, strokes, how=how, progress=tick) for s in both]
            report.write_stroke_csv(out / "stroke.csv", data)
            fig = plots.stroke_figure(data)
        elif args.study == "mass":
            data = [studies.mass_sweep(machine, s, np.linspace(0.0, 150.0, args.points),
                                       stroke_m=args.stroke, how=how, progress=tick) for s in both]
            report.write_mass_csv(out / "mass.csv", data)
            fig = plots.mass_figure(data, studies.SENSITIVITY_MASSES_KG)
        elif args.study == "position":
            data = [studies.position_study(machine, s, stroke_m=args.stroke, how=how, progress=tick)
                    for s in both]
            report.write_position_csv(out / "position.csv", data)
            fig = plots.position_figure(data)
        else:
            data = [studies.surface_map(machine, s, nu, nv, stroke_m=args.stroke, how=how, progress=tick)
                    for s in both]
            report.write_map_csv(out / "map.csv", data)
            fig = plots.map_figure(data, machine)
    save_figure(fig, out / f"{args.study}.png")
    print(f"wrote {out / (args.study + '.csv')} and {out / (args.study + '.png')}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from ..report import build as report
    from ..studies import paper as studies
    from ..studies.crosscheck import crosscheck

    machine, out = _machine(args), _out_dir(args)
    total = studies.count_configurations(23, 31, (25, 19))
    bar, tick = _progress_bar(total, "report")
    with bar:
        results = studies.run_paper_studies(machine, how=_sweep_options(args), progress=tick)
    rows = crosscheck(machine)
    extra, fe_error = [], None
    if not args.no_viewer:
        extra.append(report.mode_pages_section(report.write_mode_pages(out, machine)))
    validation = _report_validation(machine, out) if not args.no_fe else None
    if validation is not None:
        extra.append(report.validation_section(validation, "validation-convergence.png"))
        fe_error = validation.max_feed_error_lumped_vs_fe
    report.write_report(out, machine, results, rows, extra, fe_error)
    findings = json.loads((out / "findings.json").read_text())
    for f in findings:
        verdict = {True: "holds", False: "DOES NOT HOLD", None: "not evaluated"}[f["holds"]]
        print(f"finding {f['id']}: {verdict} - {f['statement']}")
    print(f"report: {(out / 'index.html').resolve()}")
    return 0


def _report_validation(machine: Machine, out: Path):
    """The FE validation for the report, or None (with a note) when OpenSeesPy is missing."""
    import numpy as np

    try:
        import openseespy.opensees  # noqa: F401
    except ImportError as err:
        print(f"note: no FE validation in the report (OpenSeesPy unavailable: {err}); "
              "finding 7 stays not evaluated", file=sys.stderr)
        return None
    from ..studies.validation import validate

    strokes = np.linspace(machine.stroke.min, machine.stroke.max, 5)
    bar, tick = _progress_bar(4 * len(strokes), "FE validation")
    with bar:
        result = validate(machine, strokes, progress=tick)
    _convergence_png(machine, result, str(out / "validation-convergence.png"))
    return result


def cmd_validate(args: argparse.Namespace) -> int:
    import numpy as np

    from ..report.text import validation_table
    from ..studies.validation import validate, validation_json

    machine = _machine(args)
    if args.points < 2:
        raise BsPinError(f"--points = {args.points}: must be at least 2")
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, args.points)
    bar, tick = _progress_bar(4 * args.points, "validate")
    with bar:
        result = validate(machine, strokes, progress=tick)
    if args.png:
        _convergence_png(machine, result, args.png)
    if args.json:
        print(json.dumps(validation_json(result), indent=2))
    else:
        print(validation_table(result))
        if args.png:
            print(f"convergence plot: {args.png}")
    return 0


def _convergence_png(machine: Machine, result, path: str) -> None:
    import matplotlib.pyplot as plt

    from ..analysis import analyse
    from ..io_files import save_figure
    from ..layout import build_layout
    from ..report.plots import convergence_figure
    from ..studies.validation import REFINED_CRITERION, diagonal_nut_machine

    mid = result.rows[len(result.rows) // 8].stroke_m  # where the convergence was decided
    lumped = analyse(build_layout(diagonal_nut_machine(machine), mid, "fixed-fixed"), "lumped").modes.frequencies_hz
    fig = convergence_figure(result.convergence, result.fe_reference_hz, lumped, REFINED_CRITERION)
    save_figure(fig, path)
    plt.close(fig)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="bs-pin",
        description="Ball-screw feed axis: parametric URDF, Pinocchio modes and static "
                    "stiffness, cross-checked by a hand-derived lumped model.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("urdf", help="write the URDF of one configuration")
    _add_configuration(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="output file ('-': stdout)")
    p.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    p.set_defaults(func=cmd_urdf)

    p = sub.add_parser("modes", help="natural frequencies, mode kinds and static stiffness")
    _add_configuration(p, stroke_required=False)
    p.add_argument("--urdf", metavar="FILE",
                   help="analyse this URDF (any robot with bs_pin:bushing elements) instead of a machine")
    p.add_argument("--count", type=int, default=10, metavar="N", help="modes to list (default 10)")
    p.add_argument("--path", choices=("multibody", "lumped"), default="multibody",
                   help="which model computes (default: multibody, through the URDF)")
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("crosscheck", help="multibody vs lumped model over the stroke")
    _add_machine(p)
    p.add_argument("--points", type=int, default=7, metavar="N", help="stroke positions (default 7)")
    p.add_argument("--tolerance", type=float, default=1e-9, help="largest relative difference allowed")
    _add_segments(p)
    p.set_defaults(func=cmd_crosscheck)

    p = sub.add_parser("study", help="one of the paper's studies: CSV + PNG")
    p.add_argument("study", choices=("stroke", "mass", "position", "map"),
                   help="stroke sweep, workpiece mass, five placements, or the table-surface map")
    _add_machine(p)
    p.add_argument("--out", default="study", metavar="DIR", help="output folder (default: study)")
    p.add_argument("--points", type=int, default=23, metavar="N",
                   help="points of the stroke or mass sweep (default 23)")
    p.add_argument("--stroke", type=float, default=0.9, metavar="S",
                   help="nut position for the mass, position and map studies [m] (default 0.9)")
    p.add_argument("--grid", type=int, nargs=2, metavar=("NU", "NV"),
                   help="map resolution along u (x) and v (y) (default 25 19)")
    _add_sweep_options(p)
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("report", help="the main job: every study, statistics, findings, cross-check")
    _add_machine(p)
    p.add_argument("--out", default="report", metavar="DIR", help="output folder (default: report)")
    p.add_argument("--no-fe", action="store_true", help="skip the FE validation (finding 7 not evaluated)")
    p.add_argument("--no-viewer", action="store_true", help="skip the animated mode pages")
    _add_sweep_options(p)
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("validate", help="3-block lumped vs refined multibody vs OpenSees FE")
    _add_machine(p)
    p.add_argument("--points", type=int, default=5, metavar="N", help="stroke positions (default 5)")
    p.add_argument("--png", metavar="FILE", default="validation-convergence.png",
                   help="convergence plot (error vs N) (default validation-convergence.png; '' for none)")
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    p.set_defaults(func=cmd_validate)

    from .frf import add_frf_parser
    from .place import add_place_parser
    from .view import add_view_parser

    add_frf_parser(sub, _add_configuration)
    add_place_parser(sub, _add_machine)
    add_view_parser(sub, _add_configuration)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    import warnings

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        func: Callable[[argparse.Namespace], int] = args.func
        with warnings.catch_warnings():
            # numpy's overflow notes on absurd inputs: every result is checked for finiteness and
            # such input ends in a clear error, so the notes are noise on the terminal
            warnings.simplefilter("ignore", RuntimeWarning)
            return func(args)
    except BsPinError as err:
        print(f"bs-pin: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
