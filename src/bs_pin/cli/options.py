"""The arguments several commands share, and turning them into library objects.

Every command module adds its arguments with these functions, so one concept has one spelling
(``--machine``, ``--stroke``, ``--support``, ``--workpiece-*``, ``--segments``, ``--jobs``) and
one check. Bad input raises :class:`bs_pin.errors.BsPinError`; ``cli.main`` prints it.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any, Callable, Sequence

from ..solvers.analysis import check_layout, check_machine, finest_refinement
from ..errors import BsPinError, ImplausibleValue
from ..report.files import check_file_output, check_folder_output
from ..model.layout import Layout, Workpiece, build_layout, check_segments, check_stroke
from ..model.machine import MOUNTINGS, Machine, load_machine, reference_machine
from ..model.rules import SUPPORT_ALIASES
from ..studies.paper import StudyPlan, StudyOptions, refinement, study_plan
from ..model.units import KINDS, UnitError, parse_quantity

SWEEP_PATHS = ("fast", "multibody", "lumped")


# ------------------------------------------------------------------------ arguments
def add_machine(p: argparse.ArgumentParser) -> None:
    p.add_argument("--machine", metavar="FILE",
                   help="machine TOML file (default: the embedded reference machine); numbers in SI or "
                        'with units ("800 N/um", "34 mm")')
    p.add_argument("--allow-implausible", action="store_true",
                   help="let values (and results) far outside what feed axes have through, with a warning "
                        "(research cases)")


EXAMPLES = {"m": "400 mm", "kg": "20 kg", "Hz": "1.2 kHz"}  # what a value with a unit looks like


def quantity(unit: str) -> Callable[[str], float]:
    """An argparse type: a plain number in the SI unit ``unit`` (``m``, ``kg``, ``Hz``), or a
    number with a unit (``"400 mm"``, ``"400mm"``, ``"20 kg"``) converted to it by pint."""

    def parse(text: str) -> float:
        try:
            return float(text)
        except ValueError:
            pass
        try:
            value = parse_quantity(text, unit)
        except UnitError as err:
            raise argparse.ArgumentTypeError(f"{text!r} {err}") from None
        if value is None:
            raise argparse.ArgumentTypeError(f"{text!r} is not {KINDS[unit]}: give a number in {unit}, or one "
                                             f"with a unit, e.g. '{EXAMPLES[unit]}'")
        return value

    parse.__name__ = unit  # argparse names the type in its own messages
    return parse


LENGTH, MASS, FREQUENCY = quantity("m"), quantity("kg"), quantity("Hz")


AUTO = "auto"


def segments_value(text: str) -> int | str:
    """``--segments``: an integer, or ``auto``."""
    if text == AUTO:
        return AUTO
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer in [3, 1000] or 'auto', not {text!r}") from None


def add_segments(p: argparse.ArgumentParser, default: int | str = 3) -> None:
    if default == AUTO:
        text = ("rigid screw bodies: auto = refined until the first ten frequencies move less than 0.5 %% "
                "from N to 2N (default); 3 = the paper's three-block screw (its lateral and torsional "
                "modes are marked as outside its validity); N = 4..1000 = that refined screw")
    else:
        text = ("rigid screw bodies: 3 = the paper's three-block screw (default); N >= 4 = refined "
                "rigid-finite-element screw")
    p.add_argument("--segments", type=segments_value, default=default, metavar="N", help=text)


def support_value(text: str) -> str:
    """A mounting as typed: the catalogues' "fixed-supported" is the paper's "fixed-floating"."""
    return SUPPORT_ALIASES.get(text, text)


def add_support(p: argparse.ArgumentParser, action: str | None = None, default: str | None = "fixed-fixed",
                text: str = "bearing arrangement (default: fixed-fixed)") -> None:
    p.add_argument("--support", type=support_value, choices=MOUNTINGS, default=default, action=action,
                   metavar="{" + ",".join(MOUNTINGS[:2]) + "(=fixed-supported)," + MOUNTINGS[2] + "}",
                   help=text + "; fixed-floating is the catalogues' fixed-supported (far bearing radial "
                   "only), fixed-free has no far bearing")


def add_configuration(p: argparse.ArgumentParser, stroke_required: bool = True,
                      segments: int | str = 3) -> None:
    """--machine, --stroke, --support, --workpiece-mass/-at/-side and --segments."""
    add_machine(p)
    p.add_argument("--stroke", type=LENGTH, required=stroke_required, metavar="S",
                   help="nut-centre position x [m] (or with a unit: 400mm), within [stroke.min, stroke.max]")
    add_support(p)
    p.add_argument("--workpiece-mass", type=MASS, metavar="KG",
                   help="workpiece cube mass [kg] (0 or absent: no workpiece)")
    p.add_argument("--workpiece-at", type=LENGTH, nargs=2, metavar=("U", "V"),
                   help="workpiece centre from the table centre in the table plane [m] (default 0 0)")
    p.add_argument("--workpiece-side", type=LENGTH, metavar="M",
                   help="workpiece cube side [m] (default: workpiece.side of the machine)")
    add_segments(p, segments)


def add_sweep_options(p: argparse.ArgumentParser, segments: bool = True) -> None:
    """--path, --jobs and (``segments``) --segments of the commands that sweep many configurations."""
    p.add_argument("--path", choices=SWEEP_PATHS, default="fast",
                   help="fast: one Pinocchio model, batched solves (default); multibody: URDF + "
                        "Pinocchio per configuration; lumped: the hand-derived model")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="processes for the fast path (same results, same order as 1)")
    if segments:
        add_segments(p)


def add_study_plan(p: argparse.ArgumentParser, grid: bool = True) -> None:
    """What the paper's studies use (default: the machine's [studies] table, else the paper's
    proportions)."""
    p.add_argument("--study-stroke", type=LENGTH, metavar="S",
                   help="nut position of the mass, position and map studies [m] (default: [studies] "
                        "stroke, else 0.6 of the span)")
    p.add_argument("--placements", type=LENGTH, nargs="+", metavar="U V",
                   help="workpiece centres of the position study, pairs U V [m] (default: the centre and "
                        "(+-0.3125 a, +-0.25 b) of the table)")
    p.add_argument("--masses", type=MASS, nargs="+", metavar="KG",
                   help="sensitivity masses [kg]; the mass sweep goes up to the largest (default: "
                        "0.1-0.5 x the table mass)")
    if grid:
        p.add_argument("--grid", type=int, nargs=2, metavar=("NU", "NV"),
                       help="map resolution along u (x) and v (y) (default 25 19)")


def plan_from_args(args: argparse.Namespace, machine: Machine) -> StudyPlan:
    """The studies' plan of :func:`add_study_plan`'s arguments."""
    placements = None
    if args.placements is not None:
        if len(args.placements) % 2:
            raise BsPinError(f"--placements = {' '.join(map(str, args.placements))}: give pairs U V")
        placements = list(zip(args.placements[0::2], args.placements[1::2]))
    if args.grid is not None and (args.grid[0] < 2 or args.grid[1] < 2):
        raise BsPinError(f"--grid = {args.grid}: needs at least 2 x 2 points")
    return study_plan(machine, args.study_stroke, placements, args.masses, args.grid)


def add_out(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument("--out", default=default, metavar="DIR", help=f"output folder (default: {default})")


def provenance(args: argparse.Namespace, segments: int | None = None) -> dict[str, str]:
    """What produced an output: bs_pin's version, the machine file and the SHA-256 of its bytes,
    the screw refinement, the date (UTC) and the command line."""
    import datetime
    import hashlib
    import shlex
    from importlib import resources

    from ..version import VERSION

    if getattr(args, "urdf", None):  # bs-pin modes --urdf: the URDF is the whole input
        name, data = f"URDF {args.urdf}", Path(args.urdf).read_bytes()
    elif getattr(args, "machine", None):
        name, data = str(args.machine), Path(args.machine).read_bytes()
    else:
        name = "the embedded reference machine (bs_pin/data/reference-machine.toml)"
        data = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_bytes()
    out = {"bs_pin": VERSION, "machine": name, "sha256": hashlib.sha256(data).hexdigest()}
    if segments is not None:
        out["segments"] = str(segments)
        refinement = getattr(args, "refinement", None)
        if refinement is not None:
            out["segments_rule"] = refinement.rule
    out["date"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    out["command"] = shlex.join(["bs-pin", *getattr(args, "argv", [])])
    return out


def refuse(args: argparse.Namespace, dests: Sequence[str], because: str) -> None:
    """A flag given that would have no effect is an error saying why (never silently ignored)."""
    given = getattr(args, "given", {})
    for dest in dests:
        if dest in given:
            value = getattr(args, dest)
            shown = " ".join(map(str, value)) if isinstance(value, (list, tuple)) else value
            shown = "" if value is True else f" = {shown}"
            raise BsPinError(f"{given[dest]}{shown}: has no effect {because}")


# ------------------------------------------------------------------ library objects
def machine_table(args: argparse.Namespace) -> dict[str, Any]:
    """The machine file's table as read (catalogue inputs as given): what a sample edits."""
    import tomllib
    from importlib import resources

    text = (Path(args.machine).read_text(encoding="utf-8") if args.machine
            else resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8"))
    return tomllib.loads(text)


def machine_from_args(args: argparse.Namespace) -> Machine:
    """The machine of --machine (or the embedded one), refused if a body of it is left free or
    a value or result is implausible (warned about with --allow-implausible)."""
    plausibility = "warn" if getattr(args, "allow_implausible", False) else "error"
    hint = "pass --allow-implausible"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ImplausibleValue)
        machine = (load_machine(args.machine, "--machine", plausibility, hint) if args.machine
                   else reference_machine())
        check_machine(machine, plausibility, hint)
    for warning in caught:
        if issubclass(warning.category, ImplausibleValue):
            print(f"bs-pin: warning: implausible, let through: {warning.message}", file=sys.stderr)
    return machine


def workpiece_from_args(args: argparse.Namespace, machine: Machine) -> Workpiece | None:
    """The workpiece of --workpiece-mass/-at/-side (None without a mass, or with mass 0)."""
    if args.workpiece_mass is None and (args.workpiece_at is not None or args.workpiece_side is not None):
        raise BsPinError("--workpiece-at/--workpiece-side need --workpiece-mass KG")
    if args.workpiece_mass is None or args.workpiece_mass == 0:
        return None
    return Workpiece(args.workpiece_mass, tuple(args.workpiece_at or (0.0, 0.0)),
                     args.workpiece_side if args.workpiece_side is not None else machine.workpiece.side)


def layout_from_args(args: argparse.Namespace) -> Layout:
    """The configuration of the arguments of :func:`add_configuration`; an ill-conditioning
    warning is printed on stderr."""
    machine = machine_from_args(args)
    workpiece = workpiece_from_args(args, machine)
    segments = resolve_segments(args, machine, args.stroke, args.support, workpiece)
    # the free-body and conditioning screen solves the dense lumped model: on a long refined
    # screw it looks at the paper's model of the same configuration (the same springs)
    screened = build_layout(machine, args.stroke, args.support, workpiece,
                            segments if segments <= SCREEN_MAX_SEGMENTS else 3)
    warning = check_layout(screened)
    if warning:
        print(f"bs-pin: warning: {warning}", file=sys.stderr)
    return screened if segments <= SCREEN_MAX_SEGMENTS else build_layout(
        machine, args.stroke, args.support, workpiece, segments)


SCREEN_MAX_SEGMENTS = 64


def resolve_segments(args: argparse.Namespace, machine: Machine, stroke: float | Sequence[float], support: str,
                     workpiece: Workpiece | None) -> int:
    """``--segments`` as a number: ``auto`` is chosen by convergence at this configuration, or
    at each of several strokes, the finest N of them (kept in ``args.refinement`` for the
    outputs)."""
    if args.segments == AUTO:
        strokes = [stroke] if isinstance(stroke, (int, float)) else list(stroke)
        args.refinement = finest_refinement(machine, [check_stroke(machine, s) for s in strokes], support, workpiece)
        return args.refinement.segments
    args.refinement = None
    return check_segments(args.segments)


def study_options_from_args(args: argparse.Namespace, machine: Machine | None = None) -> StudyOptions:
    """How a study sweeps (--path, --jobs, --segments; ``auto`` by convergence on ``machine``,
    the finest N of both mountings at the ends and the middle of the stroke)."""
    if args.path != "fast":
        refuse(args, ["jobs"], f"with --path {args.path}: only the fast path runs in processes")
    if args.jobs < 1:
        raise BsPinError(f"--jobs = {args.jobs}: must be a positive integer")
    segments = getattr(args, "segments", 3)
    if segments == AUTO:
        if machine is None:  # checking the options alone: N comes with the machine
            return StudyOptions(path=args.path, jobs=args.jobs)
        segments = stroke_refinement(args, machine)
    return StudyOptions(path=args.path, jobs=args.jobs, segments=check_segments(segments))


def stroke_refinement(args: argparse.Namespace, machine: Machine) -> int:
    """N of :func:`bs_pin.studies.paper.refinement` (kept in ``args.refinement`` for the outputs)."""
    args.refinement = refinement(machine)
    return args.refinement.segments


def check_option_count(value: int, flag: str, minimum: int, what: str = "") -> int:
    """An integer option of at least ``minimum``."""
    if value < minimum:
        allowed = "must be a positive integer" if minimum == 1 else f"must be at least {minimum}"
        raise BsPinError(f"{flag} = {value}: {allowed}{what}")
    return value


# ---------------------------------------------------------------------------- output
def output_file(path: str | None, flag: str) -> Path | None:
    """A file the user asked for, checked before the work starts (its folder exists and is
    writable); an existing file is replaced, with a note on stderr."""
    if path is None:
        return None
    if not path.strip():
        raise BsPinError(f"{flag} = {path!r}: give a file name")
    checked = check_file_output(path, flag)
    if checked.exists():
        print(f"note: {flag} {path} exists and is replaced", file=sys.stderr)
    return checked


def out_folder(args: argparse.Namespace) -> Path:
    """The --out folder of a command that writes a folder whole (``report``), checked before the
    work starts: new, empty, or one bs-pin wrote before (it is then replaced whole)."""
    out = check_folder_output(args.out, "--out")
    if out.is_dir() and any(out.iterdir()):
        print(f"note: {out} holds an earlier bs-pin output: it is replaced whole", file=sys.stderr)
    return out


def out_dir(args: argparse.Namespace) -> Path:
    """The --out folder of a command that adds files to a folder (``study``), checked before the
    work starts; it is created only when the files are written (no empty folder on a failure)."""
    if not str(args.out).strip():
        raise BsPinError(f"--out = {args.out!r}: give a folder name")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise BsPinError(f"--out = {str(out)!r}: must be a folder (a file of that name exists)")
    check_folder_output(out, "--out", force=True)
    return out


def progress_bar(total: int, label: str, unit: str = "config") -> tuple[Any, Callable[[], None]]:
    """A tqdm bar on stderr and its tick function: shown only when stderr is a terminal (never
    in a pipe, a file or a test), redrawn at least every second, gone when done."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=label, unit=unit, file=sys.stderr, disable=None, leave=False,
               mininterval=0.2, maxinterval=1.0)
    return bar, (lambda: bar.update(1))
