"""Plausibility: the range each machine value has on machine-tool feed axes, and the unit slips
(a number typed in mm where metres are read) that put a value far outside it."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from ..errors import ArgumentError, ConfigError, ImplausibleValue
from .rules import unit_of
from .units import UnitError, engineering, parse_quantity


@dataclass(frozen=True)
class Plausible:
    """The range [lo, hi] (SI) a value has on machine-tool feed axes, and what the value is."""

    lo: float
    hi: float
    what: str


PLAUSIBLE: dict[str, Plausible] = {
    "screw.span": Plausible(0.1, 10.0, "the screw span (bearing to bearing)"),
    "screw.diameter": Plausible(0.004, 0.2, "the screw's root diameter"),
    "screw.mass_diameter": Plausible(0.004, 0.2, "the screw's mass diameter"),
    "screw.lead": Plausible(5e-4, 0.1, "a ball-screw lead"),
    "screw.youngs_modulus": Plausible(1.5e11, 2.5e11, "the Young's modulus of screw steel"),
    "screw.shear_modulus": Plausible(5e10, 1e11, "the shear modulus of screw steel"),
    "screw.density": Plausible(7.0e3, 8.5e3, "the density of screw steel"),
    "nut.length": Plausible(0.01, 0.5, "a ball-nut length"),
    "nut.axial": Plausible(5e7, 3e9, "ball-nut axial stiffness"),
    "nut.radial": Plausible(1e7, 1e10, "ball-nut radial stiffness"),
    "nut.tilt": Plausible(1e2, 1e8, "ball-nut tilt stiffness"),
    "nut.torsion": Plausible(1.0, 1e6, "the diagonal nut's torsional stiffness"),
    "bearing.axial": Plausible(5e7, 1e10, "support-bearing axial stiffness"),
    "bearing.radial": Plausible(1e7, 1e10, "support-bearing radial stiffness"),
    "bearing.tilt": Plausible(1e2, 1e8, "support-bearing tilt stiffness"),
    "far_bearing.axial": Plausible(5e7, 1e10, "support-bearing axial stiffness"),
    "far_bearing.radial": Plausible(1e7, 1e10, "support-bearing radial stiffness"),
    "far_bearing.tilt": Plausible(1e2, 1e8, "support-bearing tilt stiffness"),
    "coupling.torsion": Plausible(1e2, 1e7, "a coupling's torsional stiffness"),
    "table.mass": Plausible(1.0, 1e4, "a table mass"),
    "table.size": Plausible(0.02, 5.0, "a table dimension"),
    "table.cog_height": Plausible(1e-3, 2.0, "the table's centre-of-gravity height above the screw"),
    "guides.normal": Plausible(1e7, 1e10, "a guide block's normal stiffness"),
    "guides.lateral": Plausible(1e7, 1e10, "a guide block's lateral stiffness"),
    "guides.depth": Plausible(1e-3, 1.0, "the guide contact depth below the table's centre of gravity"),
    "workpiece.side": Plausible(0.005, 2.0, "a workpiece cube side"),
    "workpiece.mass": Plausible(0.01, 1e4, "a workpiece mass"),
    "motor.rotor_inertia": Plausible(1e-6, 1.0, "a servo motor's rotor inertia"),
    "motor.servo_stiffness": Plausible(1e2, 1e8, "a position loop's torsional stiffness"),
    "coupling.inertia": Plausible(1e-7, 0.1, "a coupling's inertia"),
}
PLAUSIBILITY_HINT = "load it with plausibility='warn'"
IMPLAUSIBLE_FACTOR = 100.0  # a value this far outside its range is refused (unless asked not to)
SLIPS: dict[str, tuple[str, ...]] = {  # the units a value is most likely typed in, by SI unit
    "m": ("mm", "cm", "um"), "N/m": ("N/um", "N/mm", "kN/mm"), "N*m/rad": ("N*m/urad", "N*m/mrad", "N*mm/rad"),
    "Pa": ("GPa", "MPa", "N/mm^2"), "kg/m^3": ("g/cm^3", "kg/dm^3"), "kg": ("g", "t"), "kg*m^2": ("kg*cm^2",),
}


@dataclass(frozen=True)
class Finding:
    """A value implausible by a rule across fields (a preload against its nut's rating): its
    ``section.key``, SI value and what is implausible about it, judged as the ranges are."""

    key: str
    value: float
    text: str


def check_plausible(values: dict[str, float | str], plausibility: str = "error",
                    where: Callable[[str, str | None], str | None] | None = None,
                    raw: dict[str, Any] | None = None, hint: str = PLAUSIBILITY_HINT,
                    findings: Sequence[Finding] = ()) -> list[str]:
    """``findings`` and values (a machine's ``resolved_values``) 100x or more outside their
    plausible range (:data:`PLAUSIBLE`): refused (``"error"``), warned about (``"warn"``: an
    ImplausibleValue warning each) or let be (``"off"``). A value is shown as the file writes
    it (``raw``). ``hint`` says how to let a research case through. Returns the messages."""
    if plausibility not in ("error", "warn", "off"):
        raise ArgumentError(f"plausibility = {plausibility!r}: must be 'error', 'warn' or 'off'",
                            "plausibility", plausibility, "'error', 'warn' or 'off'")
    messages = []

    def judge(key: str, value: float, text: str, typed: Any) -> None:
        section, _, name = key.partition(".")
        unit = unit_of(re.sub(r"\[\d+\]", "", key))
        shown = typed if isinstance(typed, str) else f"{value:g} {unit}"
        if plausibility == "error":
            raise ConfigError(key, value, f"{text} (a research case: {hint})",
                              where(section, name.split("[")[0]) if where else None, shown)
        messages.append(f"{key} = {shown}: {text}")

    def written(key: str) -> Any:
        section, _, name = re.sub(r"\[\d+\]", "", key).partition(".")
        return (raw or {}).get(section, {}).get(name) if isinstance((raw or {}).get(section), dict) else None

    for f in findings:
        judge(f.key, f.value, f.text, written(f.key))
    for key, value in values.items():
        base = re.sub(r"\[\d+\]", "", key)
        rule = PLAUSIBLE.get(base)
        if rule is None or not isinstance(value, (int, float)) or value == 0.0:
            continue
        x = abs(float(value))
        if rule.lo / IMPLAUSIBLE_FACTOR < x < rule.hi * IMPLAUSIBLE_FACTOR:
            continue
        unit = unit_of(base)
        typed = written(key)
        judge(key, value, f"{rule.what} is typically {engineering(rule.lo, unit)} to {engineering(rule.hi, unit)}"
              + _slip(x, rule, unit, typed), typed)
    if plausibility == "warn":
        import warnings

        for message in messages:
            warnings.warn(message, ImplausibleValue, stacklevel=2)
    return messages


def _slip(x: float, rule: Plausible, unit: str, typed: Any) -> str:
    """'; did you mean "800 N/um"?' when the number as typed, read in a common unit, is plausible."""
    if isinstance(typed, str):
        return ""
    for slip in SLIPS.get(unit, ()):
        try:
            si = parse_quantity(f"{x:g} {slip}", unit)
        except UnitError:
            continue
        if si is not None and rule.lo <= si <= rule.hi:
            return f'; did you mean "{x:g} {slip}"?'
    return ""
