"""``bs-pin machine show|check [FILE | --machine FILE]``: every resolved value with its source, and the catalogue checks."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..errors import BsPinError
from ..model import catalogue
from ..model.layout import far_end_springs
from ..model.machine import MOUNTINGS, Machine, resolved_values
from ..model.rules import CATALOGUE_NAMES, unit_of
from ..studies.checks import screw_checks
from ..model.units import engineering
from . import options


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("machine", help="a machine file: every resolved value, or its catalogue checks",
                              description="show: every value of the machine in SI and in engineering units, "
                                          "with where it came from (given, or derived by which formula). "
                                          "check: the screw's critical speed and buckling load (catalogue "
                                          "formulas, safety factors applied) beside the model's own.")
    inner = p.add_subparsers(dest="what", required=True, metavar="show|check")
    for name, helptext in (("show", "every resolved value, SI and engineering units, and its source"),
                           ("check", "critical speed and buckling load of the screw")):
        q = inner.add_parser(name, help=helptext)
        q.add_argument("file", nargs="?", metavar="FILE", help="machine TOML (the same as --machine FILE)")
        options.add_machine(q)
        if name == "check":
            options.add_support(q, action="append", default=None,
                                text="only this mounting (repeatable; default: every one the machine can take)")
        q.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
        q.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    if args.file is not None and args.machine is not None and args.file != args.machine:
        raise BsPinError(f"FILE = {args.file!r} and --machine = {args.machine!r}: give the machine once")
    args.machine = args.machine or args.file
    machine = options.machine_from_args(args)
    if args.what == "show":
        values = resolved_values(machine)
        if args.json:
            print(json.dumps(values, indent=2))
        else:
            print(show_table(machine, values))
        return 0
    checks = screw_checks(machine, tuple(dict.fromkeys(args.support)) if args.support else None)
    if args.json:
        print(json.dumps(checks, indent=2))
    else:
        print(check_table(machine, checks))
    return 0


def _base(key: str) -> str:
    return key.split("[")[0]


def show_table(machine: Machine, values: dict[str, float | str]) -> str:
    lines = [f"machine {machine.name}", "", f"{'value':<26}{'SI':>16}  {'as read':<16}source"]
    for key, value in values.items():
        unit = unit_of(_base(key))
        si = f"{value:.6g} {unit}" if isinstance(value, float) and unit != "-" else str(value)
        read = engineering(value, unit) if isinstance(value, float) and unit != "-" else ""
        lines.append(f"{key:<26}{si:>16}  {read:<16}{machine.source(_base(key))}")
    return "\n".join(lines + [""] + mounting_lines(machine))


def mounting_lines(machine: Machine) -> list[str]:
    """What each end of the screw carries under each mounting."""
    def springs(axial: float, radial: float, tilt: float) -> str:
        parts = [f"{what} {engineering(v, unit)}" for what, v, unit in
                 (("axial", axial, "N/m"), ("radial", radial, "N/m"), ("tilt", tilt, "N*m/rad")) if v > 0.0]
        return ", ".join(parts) if parts else "nothing"

    def acting(x: float) -> str:  # where the springs act: the set's elastic centre, if off its end
        return f", acting at x = {x:.4g} m (its elastic centre)"

    b, span = machine.bearing, machine.screw.span
    which = "[far_bearing]" if machine.far_bearing is not None else "[bearing], as at the motor end"
    far_centre = machine.far_end_bearing.centre
    lines = ["mountings: what each end carries",
             f"  motor end (x = 0), every mounting: {springs(b.axial, b.radial, b.tilt)}"
             + (acting(b.centre) if b.centre else ""),
             f"  far end (x = {span:g} m), {which}" + (acting(span - far_centre) if far_centre else "") + ":"]
    for support in MOUNTINGS:
        if support not in machine.mountings:
            lines.append(f"    {support:<34} not possible (the far bearing takes no axial load)")
            continue
        k = far_end_springs(machine, support)  # (x, y, z, rx, ry, rz), as the layout's bearing 2
        carried = "nothing (no far bearing)" if support == "fixed-free" else springs(k[0], k[1], k[4])
        name = support if CATALOGUE_NAMES[support] == support else f"{support} ({CATALOGUE_NAMES[support]})"
        lines.append(f"    {name:<34} {carried}")
    return lines


def check_table(machine: Machine, rows: list[dict[str, float | str]]) -> str:
    s = machine.screw
    lines = [f"machine {machine.name}: screw root diameter {s.diameter * 1e3:.4g} mm over {s.span:g} m between "
             "the supports",
             f"critical speed n_c = 60 lambda^2/(2 pi L^2) sqrt(E I/(rho A)), permissible "
             f"{catalogue.CRITICAL_SPEED_SAFETY:g} n_c; buckling P_k = eta pi^2 E I/L^2, permissible "
             f"{catalogue.BUCKLING_SAFETY:g} P_k or the yield limit P_2 = 116 d_r^2 (d_r in mm), the lower "
             "(docs/machine.md)"]
    if s.dn_limit is not None:
        lines.append(f"DN limit d0 n = {s.dn_limit * 6e4:.0f} mm/min over d0 = {s.nominal_d * 1e3:.4g} mm: "
                     f"{rows[0]['dn_speed_rpm']:.0f} 1/min (the permitted speed is the lower of it and 0.8 n_c)")
    lines += ["", f"{'support':<34}{'n_c [1/min]':>12}{'permitted':>11}{'limit':>16}{'model alone':>13}{'with nut':>10}"
                  f"{'P_k [kN]':>10}{'P_2 [kN]':>10}{'permitted':>11}  limit"]
    for r in rows:
        name = r["support"] if r["catalogue_name"] == r["support"] else f"{r['support']} ({r['catalogue_name']})"
        lines.append(f"{name:<34}{r['critical_speed_rpm']:>12.0f}{r['permissible_speed_rpm']:>11.0f}"
                     f"{r['speed_limit']:>16}{r['model_screw_alone_rpm']:>13.0f}{r['model_with_nut_rpm']:>10.0f}"
                     f"{r['buckling_load_n'] / 1e3:>10.1f}{r['yield_load_n'] / 1e3:>10.1f}"
                     f"{r['permissible_load_n'] / 1e3:>11.1f}  {r['load_limit']}")
    lines.append("model: 60 x the first bending frequency [1/min] of the refined screw (33 bodies) at "
                 "mid-stroke: alone, a plain screw on the machine's own bearings (the catalogue's case, which "
                 "takes them as rigid), and with the nut, which holds the screw in the middle")
    return "\n".join(lines)
