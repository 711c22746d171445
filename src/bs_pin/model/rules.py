"""The rules of the machine file's fields: each checks a value, gives it in SI units and says
what is allowed (docs/machine.md); each carries its field's SI unit."""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any, Callable

from ..errors import ConfigError
from . import catalogue
from .units import UnitError, parse_quantity

SUPPORTS = ("fixed-fixed", "fixed-floating")  # the paper's two: every study compares them
# every mounting an axis can have, by the paper's names; the catalogues' "fixed-supported" is
# the paper's "fixed-floating" (the far bearing radial only, its axial released)
MOUNTINGS = ("fixed-fixed", "fixed-floating", "fixed-free")
SUPPORT_ALIASES = {"fixed-supported": "fixed-floating"}
CATALOGUE_NAMES = {"fixed-fixed": "fixed-fixed", "fixed-floating": "fixed-supported", "fixed-free": "fixed-free"}
NUT_MODELS = ("lead", "diagonal")
NUT_CONTACTS = ("rigid", "centre", "distributed")  # how the screw meets the nut (docs/model.md)
MOTOR_MODELS = ("locked", "servo")


# Each rule takes (field, value) and returns the cleaned value or raises ConfigError.
@dataclass(frozen=True)
class Rule:
    """The rule of one machine-file field: its check (field name, value) -> the SI value, or a
    ConfigError saying what is allowed; the field's SI unit ("-" for a choice, a count or text)."""

    check: Callable[[str, Any], Any]
    unit: str = "-"

    def __call__(self, field: str, value: Any) -> Any:
        return self.check(field, value)

    def allowed(self, field: str) -> str:
        """What the rule accepts, in words: every rule rejects ``None`` with that text."""
        try:
            self.check(field, None)
        except ConfigError as err:
            return err.allowed
        return "any value"


def is_finite_number(value: object) -> bool:
    """True for an int or float that is a finite float (not a bool, NaN, inf or a huge int)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int too large for a float
        return False


UNIT_EXAMPLES = {"m": '"34 mm"', "N/m": '"800 N/um"', "N*m/rad": '"1.2e4 N*m/rad"', "Pa": '"206 GPa"',
                 "kg/m^3": '"7.85 g/cm^3"', "kg": '"120 kg"', "kg*m^2": '"2.5 kg*cm^2"', "N": '"3.2 kN"',
                 "rad": '"60 deg"'}


def _number(field: str, value: Any, allowed: str = "must be a finite number", unit: str | None = None) -> float:
    """``value`` as a float in SI; a string with units (``"800 N/um"``) is converted to ``unit``
    after its dimension is checked; a non-number, a bool, NaN or inf raises with ``allowed``."""
    if isinstance(value, str) and unit is not None:
        try:
            converted = parse_quantity(value, unit)
        except UnitError as err:
            raise ConfigError(field, value, f"{err}; give it in units of {KINDS_TEXT.get(unit, unit)}, "
                              f"e.g. {UNIT_EXAMPLES.get(unit, unit)}") from None
        if converted is not None:
            if not is_finite_number(converted):
                raise ConfigError(field, value, allowed)
            return converted
    if not is_finite_number(value):
        raise ConfigError(field, value, allowed)
    return float(value)


KINDS_TEXT = {"m": "length", "N/m": "force per length", "N*m/rad": "torque per angle", "Pa": "pressure",
              "kg/m^3": "mass per volume", "kg": "mass", "kg*m^2": "mass times length squared", "N": "force",
              "rad": "angle"}


MAGNITUDE_RANGE = (1e-12, 1e15)  # |x| of any non-zero machine value, SI units


def _bounded(allowed: str, ok: Callable[[float], bool], unit: str | None = None) -> Rule:
    def rule(field: str, value: Any) -> float:
        x = _number(field, value, allowed, unit)
        if not ok(x):
            raise ConfigError(field, value, allowed)
        lo, hi = MAGNITUDE_RANGE
        if x != 0.0 and not lo <= abs(x) <= hi:
            # no feed axis needs it, and squares and cubes of it would overflow double precision
            raise ConfigError(field, value, f"is out of the range bs_pin computes with: {lo:g} <= |value| "
                              f"<= {hi:g} in SI units (or exactly 0 where zero is allowed)")
        return x

    return Rule(rule, unit or "-")


def _positive(unit: str) -> Rule:
    return _bounded(f"must be a finite number > 0 [{unit}]", lambda x: x > 0.0, unit)


def _non_negative(unit: str) -> Rule:
    return _bounded(f"must be a finite number >= 0 [{unit}]", lambda x: x >= 0.0, unit)


def _real(unit: str) -> Rule:
    return _bounded(f"must be a finite number [{unit}]", math.isfinite, unit)


def _arrangement_check(field: str, value: Any) -> str:
    """A bearing set's arrangement by its catalogue letters, in any case ("db" is DB)."""
    choices = tuple(catalogue.ARRANGEMENT_ROWS)
    allowed = "must be one of " + ", ".join(choices)
    if not isinstance(value, str):
        raise ConfigError(field, value, allowed)
    if value.strip().upper() in choices:
        return value.strip().upper()
    raise ConfigError(field, value, allowed + did_you_mean(value.strip().upper(), choices))


def _contact_angle_check(field: str, value: Any) -> float:
    """An angular-contact angle, strictly between 0 and 90 degrees (0: a radial bearing with no
    axial stiffness, 90: a thrust bearing with no radial one). A bare number is radians: one
    above 2 pi was meant in degrees."""
    allowed = "must be an angle strictly between 0 and 90 deg (e.g. \"60 deg\"; a bare number is radians)"
    x = _number(field, value, allowed, "rad")
    if not isinstance(value, str) and x > 2.0 * math.pi:
        raise ConfigError(field, value, f"{allowed}; in degrees? write '{value:g} deg'")
    if not 0.0 < x < 0.5 * math.pi:
        raise ConfigError(field, value, allowed)
    return x


def _fraction_check(field: str, value: Any) -> float:
    x = _number(field, value, "must be a number with 0 < value <= 1 [-]")
    if not 0.0 < x <= 1.0:
        raise ConfigError(field, value, "must be a number with 0 < value <= 1 [-]")
    return x


def _choice(choices: tuple[str, ...]) -> Rule:
    def rule(field: str, value: Any) -> str:
        if value not in choices:
            raise ConfigError(field, value, "must be one of " + ", ".join(map(repr, choices)))
        return value

    return Rule(rule)


def _text_check(field: str, value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(field, value, "must be a non-empty string")
    return value


def _vector(n: int, item: Rule, unit: str) -> Rule:
    def rule(field: str, value: Any) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise ConfigError(field, value, f"must be a list of {n} numbers [{unit}]")
        return tuple(item(f"{field}[{i}]", v) for i, v in enumerate(value))

    return Rule(rule, unit)


def _blocks_check(field: str, value: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        raise ConfigError(field, value, "must be a list of at least 3 [x, y] pairs [m]")
    pair = _vector(2, lambda f, v: _number(f, v, unit="m"), "m")
    return tuple(pair(f"{field}[{i}]", v) for i, v in enumerate(value))  # type: ignore[misc]


def _placements_check(field: str, value: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, (list, tuple)) or len(value) < 2:
        raise ConfigError(field, value, "must be a list of at least 2 [u, v] cube centres [m]")
    pair = _vector(2, lambda f, v: _number(f, v, unit="m"), "m")
    return tuple(pair(f"{field}[{i}]", v) for i, v in enumerate(value))  # type: ignore[misc]


def _masses_check(field: str, value: Any) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) < 2:
        raise ConfigError(field, value, "must be a list of at least 2 workpiece masses > 0 [kg]")
    item = _positive("kg")
    return tuple(item(f"{field}[{i}]", v) for i, v in enumerate(value))


def _grid_check(field: str, value: Any) -> tuple[int, int]:
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 2 for v in value)):
        raise ConfigError(field, value, "must be [NU, NV], two integers >= 2 (map points along u and v)")
    return int(value[0]), int(value[1])


_arrangement = Rule(_arrangement_check)
_contact_angle = Rule(_contact_angle_check, "rad")
_fraction = Rule(_fraction_check)
NON_EMPTY_TEXT = Rule(_text_check)  # the machine's name
_blocks = Rule(_blocks_check, "m")
_placements = Rule(_placements_check, "m")
_masses = Rule(_masses_check, "kg")
_grid = Rule(_grid_check)


FIELDS: dict[str, dict[str, Rule]] = {  # each section's SI fields
    "screw": {
        "span": _positive("m"), "diameter": _positive("m"), "lead": _positive("m"),
        "youngs_modulus": _positive("Pa"), "shear_modulus": _positive("Pa"),
        "density": _positive("kg/m^3"),
    },
    "nut": {
        "length": _positive("m"), "model": _choice(NUT_MODELS), "axial": _positive("N/m"),
        "radial": _non_negative("N/m"), "tilt": _non_negative("N*m/rad"),
        "torsion": _non_negative("N*m/rad"),
    },
    "bearing": {
        "axial": _positive("N/m"), "radial": _non_negative("N/m"),
        "tilt": _non_negative("N*m/rad"),
    },
    "coupling": {"torsion": _positive("N*m/rad"), "motor": _choice(MOTOR_MODELS)},
    "table": {
        "mass": _positive("kg"), "size": _vector(3, _positive("m"), "m"),
        "cog_height": _real("m"), "nut_offset": _vector(2, _real("m"), "m"),
    },
    "guides": {
        "normal": _positive("N/m"), "lateral": _positive("N/m"), "depth": _real("m"),
        "blocks": _blocks,
    },
    "stroke": {"min": _real("m"), "max": _real("m")},
    "workpiece": {"side": _positive("m"), "mass": _positive("kg")},
}
# Keys a section may have beside its SI ones: catalogue values from which SI ones are derived
# (bs_pin.model.catalogue, docs/machine.md), and SI values with a default.
OPTIONAL: dict[str, dict[str, Rule]] = {
    "screw": {"nominal_diameter": _positive("m"), "root_diameter": _positive("m"), "mass_diameter": _positive("m"),
              "dn_limit": _positive("m/s")},
    "nut": {"screw_contact": _choice(NUT_CONTACTS),
            "catalogue_rigidity": _positive("N/m"), "preload": _positive("N"),
            "dynamic_load_rating": _positive("N"), "catalogue_factor": _fraction},
    "bearing": {"catalogue_axial": _positive("N/m"), "arrangement": _arrangement,
                "contact_angle": _contact_angle, "spread": _positive("m"), "row_width": _positive("m"),
                "pitch_radius": _positive("m"), "centre": _real("m")},
    "guides": {"catalogue_radial": _positive("N/m"), "catalogue_reverse_radial": _positive("N/m"),
               "catalogue_lateral": _positive("N/m")},
    "coupling": {"inertia": _non_negative("kg*m^2")},
}
# the far end's bearing ([far_bearing], optional: without it the far end carries [bearing]'s):
# a radial-only bearing (deep-groove, needle: no axial, no tilt) is allowed there
FAR_BEARING: dict[str, Rule] = {"axial": _non_negative("N/m"), "radial": _positive("N/m"),
                                "tilt": _non_negative("N*m/rad")}
FAR_BEARING_DEFAULTS = {"axial": 0.0, "tilt": 0.0, "centre": 0.0}
MOTOR: dict[str, Rule] = {"rotor_inertia": _positive("kg*m^2"), "servo_stiffness": _positive("N*m/rad")}
STUDIES: dict[str, Rule] = {"stroke": _real("m"), "placements": _placements, "masses": _masses, "map_grid": _grid}


def did_you_mean(text: str, valid: tuple[str, ...] | list[str]) -> str:
    """'; did you mean 'x'?' for the closest valid name, or nothing."""
    close = difflib.get_close_matches(text, list(valid), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def unit_of(key: str) -> str:
    """The SI unit of ``section.key`` (``-`` for a choice or a count)."""
    section, _, name = key.partition(".")
    name = name.split("[")[0]
    rule = {**FIELDS.get(section, {}), **OPTIONAL.get(section, {}), **(FAR_BEARING if section == "far_bearing" else {}),
            **(OPTIONAL["bearing"] if section == "far_bearing" else {}),
            **(STUDIES if section == "studies" else {}), **(MOTOR if section == "motor" else {})}.get(name)
    return "-" if rule is None else rule.unit
