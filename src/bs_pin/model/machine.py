"""The typed machine description: TOML loading, validation, the embedded reference machine.

The schema is docs/machine.md's: one table per component, SI units
throughout ([m], [kg], [N/m] for translation, [N*m/rad] for rotation, [Pa], [kg/m^3]).
Every field is checked on load; a bad one raises :class:`~bs_pin.errors.ConfigError` naming
the field, the value, what is allowed and, for a file, where it is.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from dataclasses import MISSING, dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any, Callable

from . import catalogue
from ..errors import ArgumentError, ConfigError, ImplausibleValue
from .units import UnitError, engineering, parse_quantity

SUPPORTS = ("fixed-fixed", "fixed-floating")
NUT_MODELS = ("lead", "diagonal")
NUT_CONTACTS = ("rigid", "centre", "distributed")  # how the screw meets the nut (docs/model.md)
MOTOR_MODELS = ("locked", "servo")


@dataclass(frozen=True)
class Screw:
    span: float  # [m] bearing 1 (x = 0) to bearing 2 (x = span)
    diameter: float  # [m] effective (root) diameter: area, second moments, stiffness
    lead: float  # [m] nut travel per screw revolution
    youngs_modulus: float  # [Pa]
    shear_modulus: float  # [Pa]
    density: float  # [kg/m^3]
    mass_diameter: float | None = None  # [m] diameter of the screw's mass (None: ``diameter``)

    @property
    def mass_d(self) -> float:
        """[m] the diameter the screw's mass and rotary inertia are computed with."""
        return self.diameter if self.mass_diameter is None else self.mass_diameter


@dataclass(frozen=True)
class Nut:
    length: float  # [m] engaged screw length (the middle screw block)
    model: str  # "lead" or "diagonal"
    axial: float  # [N/m]
    radial: float  # [N/m]
    tilt: float  # [N*m/rad]
    torsion: float  # [N*m/rad], used by model = "diagonal" only
    screw_contact: str = "rigid"  # "rigid" (screw rigid over the nut), "centre" or "distributed"


@dataclass(frozen=True)
class Bearing:
    axial: float  # [N/m]
    radial: float  # [N/m]
    tilt: float  # [N*m/rad]


@dataclass(frozen=True)
class Coupling:
    torsion: float  # [N*m/rad]
    motor: str  # "locked" (the motor shaft held at zero) or "servo" (a rotor held by [motor])
    inertia: float | None = None  # [kg*m^2] the coupling's own, on the motor side (servo only)


@dataclass(frozen=True)
class Motor:
    """The optional ``[motor]`` table, used with ``coupling.motor = "servo"``: the rotor is a body
    of inertia ``rotor_inertia`` (+ ``coupling.inertia``) held in rotation by the position loop's
    torsional stiffness ``servo_stiffness``."""

    rotor_inertia: float | None = None  # [kg*m^2]
    servo_stiffness: float | None = None  # [N*m/rad]


@dataclass(frozen=True)
class Table:
    mass: float  # [kg]
    size: tuple[float, float, float]  # [m] length (x), width (y), height (z)
    cog_height: float  # [m] centre of gravity above the screw axis
    nut_offset: tuple[float, float]  # [m] nut centre relative to the table centre (x, y)


@dataclass(frozen=True)
class Guides:
    normal: float  # [N/m] per block, along z
    lateral: float  # [N/m] per block, along y
    depth: float  # [m] contact points below the table's centre of gravity
    blocks: tuple[tuple[float, float], ...]  # [m] (x, y) of each block from the table centre


@dataclass(frozen=True)
class Stroke:
    min: float  # [m] lowest admissible nut-centre x
    max: float  # [m] highest admissible nut-centre x


@dataclass(frozen=True)
class WorkpieceSpec:
    side: float  # [m] cube side
    mass: float  # [kg]


@dataclass(frozen=True)
class StudySpec:
    """The optional ``[studies]`` table: what the paper's studies use on this machine (None:
    from the paper's proportions, see :func:`bs_pin.studies.paper.study_plan`)."""

    stroke: float | None = None  # [m] nut position of the mass, position and map studies
    placements: tuple[tuple[float, float], ...] | None = None  # [m] (u, v) of the cube centres
    masses: tuple[float, ...] | None = None  # [kg] the sensitivity masses (the sweep goes 0 to the largest)
    map_grid: tuple[float, float] | None = None  # points of the table map along u and v


@dataclass(frozen=True)
class Machine:
    """A whole feed axis. Immutable; derive variants with :func:`dataclasses.replace`.

    ``sources`` says where each resolved value came from (``(("nut.axial", "given"), ...)``;
    catalogue-derived values name their formula); it takes no part in equality or hashing.
    """

    name: str
    screw: Screw
    nut: Nut
    bearing: Bearing
    coupling: Coupling
    table: Table
    guides: Guides
    stroke: Stroke
    workpiece: WorkpieceSpec
    studies: StudySpec = StudySpec()
    motor: Motor = Motor()
    sources: tuple[tuple[str, str], ...] = field(default=(), compare=False, hash=False, repr=False)

    def source(self, key: str) -> str:
        """Where the value ``section.key`` came from: "given", "default" or the formula."""
        return dict(self.sources).get(key, "given")


# --------------------------------------------------------------------------- schema
# Each rule takes (field, value) and returns the cleaned value or raises ConfigError.
Rule = Callable[[str, Any], Any]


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

    return rule


def _positive(unit: str) -> Rule:
    return _bounded(f"must be a finite number > 0 [{unit}]", lambda x: x > 0.0, unit)


def _non_negative(unit: str) -> Rule:
    return _bounded(f"must be a finite number >= 0 [{unit}]", lambda x: x >= 0.0, unit)


def _real(unit: str) -> Rule:
    return _bounded(f"must be a finite number [{unit}]", math.isfinite, unit)


def _arrangement(field: str, value: Any) -> str:
    """A bearing set's arrangement by its catalogue letters, in any case ("db" is DB)."""
    choices = tuple(catalogue.ARRANGEMENT_ROWS)
    allowed = "must be one of " + ", ".join(choices)
    if not isinstance(value, str):
        raise ConfigError(field, value, allowed)
    if value.strip().upper() in choices:
        return value.strip().upper()
    raise ConfigError(field, value, allowed + _did_you_mean(value.strip().upper(), choices))


def _contact_angle(field: str, value: Any) -> float:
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


def _fraction(field: str, value: Any) -> float:
    x = _number(field, value, "must be a number with 0 < value <= 1 [-]")
    if not 0.0 < x <= 1.0:
        raise ConfigError(field, value, "must be a number with 0 < value <= 1 [-]")
    return x


def _allowed(rule: Rule, field: str) -> str:
    """What ``rule`` accepts, in words: every rule rejects ``None`` with that text."""
    try:
        rule(field, None)
    except ConfigError as err:
        return err.allowed
    return "any value"


def _choice(choices: tuple[str, ...]) -> Rule:
    def rule(field: str, value: Any) -> str:
        if value not in choices:
            raise ConfigError(field, value, "must be one of " + ", ".join(map(repr, choices)))
        return value

    return rule


def _text(field: str, value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(field, value, "must be a non-empty string")
    return value


def _vector(n: int, item: Rule, unit: str) -> Rule:
    def rule(field: str, value: Any) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise ConfigError(field, value, f"must be a list of {n} numbers [{unit}]")
        return tuple(item(f"{field}[{i}]", v) for i, v in enumerate(value))

    return rule


def _blocks(field: str, value: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        raise ConfigError(field, value, "must be a list of at least 3 [x, y] pairs [m]")
    pair = _vector(2, lambda f, v: _number(f, v, unit="m"), "m")
    return tuple(pair(f"{field}[{i}]", v) for i, v in enumerate(value))  # type: ignore[misc]


def _placements(field: str, value: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, (list, tuple)) or len(value) < 2:
        raise ConfigError(field, value, "must be a list of at least 2 [u, v] cube centres [m]")
    pair = _vector(2, lambda f, v: _number(f, v, unit="m"), "m")
    return tuple(pair(f"{field}[{i}]", v) for i, v in enumerate(value))  # type: ignore[misc]


def _masses(field: str, value: Any) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) < 2:
        raise ConfigError(field, value, "must be a list of at least 2 workpiece masses > 0 [kg]")
    item = _positive("kg")
    return tuple(item(f"{field}[{i}]", v) for i, v in enumerate(value))


def _grid(field: str, value: Any) -> tuple[int, int]:
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 2 for v in value)):
        raise ConfigError(field, value, "must be [NU, NV], two integers >= 2 (map points along u and v)")
    return int(value[0]), int(value[1])


SCHEMA: dict[str, tuple[type, dict[str, Rule]]] = {
    "screw": (Screw, {
        "span": _positive("m"), "diameter": _positive("m"), "lead": _positive("m"),
        "youngs_modulus": _positive("Pa"), "shear_modulus": _positive("Pa"),
        "density": _positive("kg/m^3"),
    }),
    "nut": (Nut, {
        "length": _positive("m"), "model": _choice(NUT_MODELS), "axial": _positive("N/m"),
        "radial": _non_negative("N/m"), "tilt": _non_negative("N*m/rad"),
        "torsion": _non_negative("N*m/rad"),
    }),
    "bearing": (Bearing, {
        "axial": _positive("N/m"), "radial": _non_negative("N/m"),
        "tilt": _non_negative("N*m/rad"),
    }),
    "coupling": (Coupling, {"torsion": _positive("N*m/rad"), "motor": _choice(MOTOR_MODELS)}),
    "table": (Table, {
        "mass": _positive("kg"), "size": _vector(3, _positive("m"), "m"),
        "cog_height": _real("m"), "nut_offset": _vector(2, _real("m"), "m"),
    }),
    "guides": (Guides, {
        "normal": _positive("N/m"), "lateral": _positive("N/m"), "depth": _real("m"),
        "blocks": _blocks,
    }),
    "stroke": (Stroke, {"min": _real("m"), "max": _real("m")}),
    "workpiece": (WorkpieceSpec, {"side": _positive("m"), "mass": _positive("kg")}),
}
# Keys a section may have beside its SI ones: catalogue values from which SI ones are derived
# (bs_pin.model.catalogue, docs/machine.md), and SI values with a default.
OPTIONAL: dict[str, dict[str, Rule]] = {
    "screw": {"nominal_diameter": _positive("m"), "root_diameter": _positive("m"), "mass_diameter": _positive("m")},
    "nut": {"screw_contact": _choice(NUT_CONTACTS),
            "catalogue_rigidity": _positive("N/m"), "preload": _positive("N"),
            "dynamic_load_rating": _positive("N"), "catalogue_factor": _fraction},
    "bearing": {"catalogue_axial": _positive("N/m"), "arrangement": _arrangement,
                "contact_angle": _contact_angle, "spread": _positive("m")},
    "guides": {"catalogue_radial": _positive("N/m"), "catalogue_reverse_radial": _positive("N/m"),
               "catalogue_lateral": _positive("N/m")},
    "coupling": {"inertia": _non_negative("kg*m^2")},
}
MOTOR: dict[str, Rule] = {"rotor_inertia": _positive("kg*m^2"), "servo_stiffness": _positive("N*m/rad")}
STUDIES: dict[str, Rule] = {"stroke": _real("m"), "placements": _placements, "masses": _masses, "map_grid": _grid}
TOP_LEVEL = ("name",) + tuple(SCHEMA) + ("motor", "studies")


def _resolve(section: str, given: dict[str, Any], where: Callable[[str], str | None]
             ) -> tuple[dict[str, Any], list[tuple[str, str]]]:
    """The section's SI values from what was given: catalogue values -> SI ones (never both)."""
    values, sources = dict(given), []

    def derive(key: str, value: float, how: str, inputs: tuple[str, ...]) -> None:
        if key in given:
            raise ConfigError(f"{section}.{key}", given[key], f"give {section}.{key} or the catalogue "
                              f"values {', '.join(inputs)}, not both", where(key))
        values[key] = value
        sources.append((f"{section}.{key}", how))

    def need(keys: tuple[str, ...], because: str) -> None:
        for key in keys:
            if key not in given:
                raise ConfigError(f"{section}.{key}", None, f"missing key in [{section}]: {because} "
                                  + ", ".join(keys), where(None))

    if section == "screw":
        if "nominal_diameter" in given or "root_diameter" in given:
            need(("nominal_diameter", "root_diameter"), "the screw's catalogue diameters are both of")
            d_n, d_r = given.pop("nominal_diameter"), given.pop("root_diameter")
            values.pop("nominal_diameter"), values.pop("root_diameter")
            if d_r >= d_n:
                raise ConfigError("screw.root_diameter", d_r, f"must be less than screw.nominal_diameter = "
                                  f"{d_n!r} m", where("root_diameter"))
            derive("diameter", d_r, "root_diameter (stiffness and bending)", ("nominal_diameter", "root_diameter"))
            derive("mass_diameter", 0.5 * (d_n + d_r), "(nominal_diameter + root_diameter) / 2 (mass)",
                   ("nominal_diameter", "root_diameter"))
    elif section == "nut":
        keys = ("catalogue_rigidity", "preload", "dynamic_load_rating")
        if any(k in given for k in keys):
            need(keys, "a catalogue nut rigidity needs")
            factor = values.pop("catalogue_factor", catalogue.NUT_FACTOR)
            k_cat, preload, rating = (values.pop(k) for k in keys)
            if preload >= rating:  # the nut would be loaded beyond its rating before any work
                raise ConfigError("nut.preload", preload, f"must be below nut.dynamic_load_rating = {rating:g} N "
                                  "(preloads are 1-15 % of it)", where("preload"), shown=f"{preload:g} N")
            derive("axial", catalogue.nut_axial_stiffness(k_cat, preload, rating, factor),
                   f"{factor:g} x catalogue_rigidity x (preload / (0.1 x dynamic_load_rating))^(1/3)", keys)
        elif "catalogue_factor" in given:
            raise ConfigError("nut.catalogue_factor", given["catalogue_factor"], "has no effect without "
                              "nut.catalogue_rigidity, preload and dynamic_load_rating", where("catalogue_factor"))
    elif section == "bearing":
        if "catalogue_axial" in given:
            need(("catalogue_axial", "arrangement"), "a catalogue bearing set needs")
            axial, arrangement = values.pop("catalogue_axial"), values.pop("arrangement")
            angle = values.pop("contact_angle", catalogue.SUPPORT_BEARING_ANGLE_RAD)
            spread = values.pop("spread", None)
            radial, tilt = catalogue.bearing_set(axial, arrangement, angle, spread)
            derive("axial", axial, f"catalogue_axial of the {arrangement} set", ("catalogue_axial",))
            if "radial" not in given:
                derive("radial", radial, f"catalogue_axial x cot^2(contact angle {math.degrees(angle):g} deg)",
                       ("catalogue_axial", "arrangement"))
            if "tilt" not in given:
                if tilt is None:
                    raise ConfigError("bearing.tilt", None, "missing key in [bearing]: a catalogue bearing set "
                                      "needs its tilt rigidity, or bearing.spread (the rows' load-centre "
                                      "spread) to derive it from", where(None))
                derive("tilt", float(tilt), f"rows of the {arrangement} set over spread {spread:g} m",
                       ("catalogue_axial", "arrangement", "spread"))
        else:
            for key in ("arrangement", "contact_angle", "spread"):
                if key in given:
                    raise ConfigError(f"bearing.{key}", given[key], "has no effect without "
                                      "bearing.catalogue_axial", where(key))
    elif section == "guides":
        if "catalogue_radial" in given or "catalogue_reverse_radial" in given:
            need(("catalogue_radial", "catalogue_reverse_radial"), "a catalogue guide block needs")
            derive("normal", catalogue.guide_normal(values.pop("catalogue_radial"),
                                                    values.pop("catalogue_reverse_radial")),
                   "(catalogue_radial + catalogue_reverse_radial) / 2", ("catalogue_radial", "catalogue_reverse_radial"))
        if "catalogue_lateral" in given:
            derive("lateral", values.pop("catalogue_lateral"), "catalogue_lateral", ("catalogue_lateral",))
    return values, sources


def _did_you_mean(text: str, valid: tuple[str, ...] | list[str]) -> str:
    """'; did you mean 'x'?' for the closest valid name, or nothing."""
    close = difflib.get_close_matches(text, list(valid), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def _suggest(key: str, valid: tuple[str, ...] | list[str]) -> str:
    return "unknown key" + _did_you_mean(key, valid) + " Valid keys: " + ", ".join(valid)


def _line_of(text: str | None, section: str, key: str | None) -> int | None:
    """1-based line of ``key`` inside ``[section]`` of a TOML text (best effort)."""
    if text is None:
        return None
    current = ""
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        header = re.match(r"^\[([^\]]+)\]", stripped)
        if header:
            current = header.group(1).strip()
            if key is None and current == section:
                return number
            continue
        if key is not None and current == section and re.match(rf"^{re.escape(key)}\s*=", stripped):
            return number
    return None


def machine_from_dict(raw: dict[str, Any], source: str | None = None,
                      text: str | None = None, plausibility: str = "error",
                      hint: str | None = None) -> Machine:
    """Validate a parsed machine description and build the typed :class:`Machine`.

    Args:
        raw: The TOML document as a dict; any number may be a string with units ("800 N/um").
        source: Name of the file it came from, for messages.
        text: The TOML text, to locate offending lines in messages.
        plausibility: What a value 100x or more outside its plausible range
            (:data:`PLAUSIBLE`) does: ``"error"`` (ConfigError), ``"warn"`` (an
            :class:`~bs_pin.errors.ImplausibleValue` warning) or ``"off"``.
        hint: How a message says to let a research case through (a face names its flag).
    """

    def where(section: str, key: str | None) -> str | None:
        if source is None:
            return None
        line = _line_of(text, section, key) if section else _line_of_top(text, key)
        return f"{source}:{line}" if line else source

    for key in raw:
        if key not in TOP_LEVEL:
            if isinstance(raw[key], dict):  # an unknown [table]
                raise ConfigError(f"[{key}]", "(a table)", _suggest(key, TOP_LEVEL), where("", key))
            raise ConfigError(key, raw[key], _suggest(key, TOP_LEVEL), where("", key))
    if "name" not in raw:
        raise ConfigError("name", None, "missing key: a non-empty string is required",
                          where("", None))
    try:
        name = _text("name", raw["name"])
    except ConfigError as err:
        raise ConfigError(err.field, err.value, err.allowed, where("", "name"), err.shown) from None
    parts: dict[str, Any] = {}
    sources: list[tuple[str, str]] = []
    for section, (cls, rules) in SCHEMA.items():
        if section not in raw:
            raise ConfigError(section, None, f"missing table [{section}] with keys "
                              + ", ".join(rules), where("", None))
        table = raw[section]
        if not isinstance(table, dict):
            raise ConfigError(section, table, f"must be a table [{section}]", where("", section))
        optional = OPTIONAL.get(section, {})
        valid = list(rules) + list(optional)
        for key in table:
            if key not in valid:
                raise ConfigError(f"{section}.{key}", table[key], _suggest(key, valid),
                                  where(section, key))
        given = {}
        for key, value in table.items():
            try:
                given[key] = {**rules, **optional}[key](f"{section}.{key}", value)
            except ConfigError as err:
                raise ConfigError(err.field, err.value, err.allowed, where(section, key), err.shown) from None
        values, derived = _resolve(section, given, lambda key, s=section: where(s, key))
        sources += derived
        for key, rule in rules.items():
            if key not in values:
                raise ConfigError(f"{section}.{key}", None, f"missing key in [{section}]; "
                                  + _allowed(rule, key), where(section, None))
        parts[section] = cls(**values)
    parts["studies"] = _studies(raw.get("studies"), where)
    parts["motor"] = _motor(raw.get("motor"), parts["coupling"], where)
    machine = Machine(name=name, **parts, sources=tuple(sources))
    try:
        check_consistency(machine)
    except ConfigError as err:
        section, _, key = err.field.partition(".")
        raise ConfigError(err.field, err.value, err.allowed,
                          where(section, key.split("[")[0] or None)) from None
    check_plausible(machine, plausibility, lambda section, key: where(section, key), raw,
                    hint or PLAUSIBILITY_HINT)
    return machine


def _motor(table: Any, coupling: Coupling, where: Callable[[str, str | None], str | None]) -> Motor:
    """The [motor] table: required with coupling.motor = "servo", of no effect (an error) without."""
    if table is not None and not isinstance(table, dict):
        raise ConfigError("motor", table, "must be a table [motor]", where("", "motor"))
    values = {}
    for key, value in (table or {}).items():
        if key not in MOTOR:
            raise ConfigError(f"motor.{key}", value, _suggest(key, list(MOTOR)), where("motor", key))
        try:
            values[key] = MOTOR[key](f"motor.{key}", value)
        except ConfigError as err:
            raise ConfigError(err.field, err.value, err.allowed, where("motor", key), err.shown) from None
    if coupling.motor == "servo":
        for key in MOTOR:
            if key not in values:
                raise ConfigError(f"motor.{key}", None, "missing key in [motor]: coupling.motor = 'servo' needs "
                                  "motor.rotor_inertia [kg*m^2] and motor.servo_stiffness [N*m/rad]",
                                  where("motor", None) or where("coupling", "motor"))
    else:
        given = [f"motor.{k}" for k in values] + (["coupling.inertia"] if coupling.inertia is not None else [])
        if given:
            section, _, key = given[0].partition(".")
            raise ConfigError(given[0], values.get(key, coupling.inertia), "has no effect with coupling.motor = "
                              "'locked': a locked motor shaft does not move (set coupling.motor = 'servo')",
                              where(section, key))
    return Motor(**values)


def _studies(table: Any, where: Callable[[str, str | None], str | None]) -> StudySpec:
    if table is None:
        return StudySpec()
    if not isinstance(table, dict):
        raise ConfigError("studies", table, "must be a table [studies]", where("", "studies"))
    values = {}
    for key, value in table.items():
        if key not in STUDIES:
            raise ConfigError(f"studies.{key}", value, _suggest(key, list(STUDIES)), where("studies", key))
        try:
            values[key] = STUDIES[key](f"studies.{key}", value)
        except ConfigError as err:
            raise ConfigError(err.field, err.value, err.allowed, where("studies", key), err.shown) from None
    return StudySpec(**values)


def _line_of_top(text: str | None, key: str | None) -> int | None:
    if text is None or key is None:
        return None
    for number, line in enumerate(text.splitlines(), start=1):
        if re.match(rf"^\s*\[?{re.escape(key)}\]?\s*(=|#|$)", line):
            return number
    return None


def check_consistency(m: Machine) -> None:
    """Checks that span several fields: geometry that does not fit together."""
    span, ln = m.screw.span, m.nut.length
    if ln >= span:
        raise ConfigError("nut.length", ln, f"must be shorter than screw.span = {span!r} m")
    if m.stroke.min >= m.stroke.max:
        raise ConfigError("stroke.min", m.stroke.min,
                          f"must be less than stroke.max = {m.stroke.max!r} m")
    lo, hi = ln / 2.0, span - ln / 2.0
    if m.stroke.min <= lo:
        raise ConfigError("stroke.min", m.stroke.min, f"must exceed nut.length/2 = {lo!r} m "
                          "so that the left screw segment has a length")
    if m.stroke.max >= hi:
        raise ConfigError("stroke.max", m.stroke.max, f"must be below screw.span - nut.length/2"
                          f" = {hi!r} m so that the right screw segment has a length")
    half_l, half_w = m.table.size[0] / 2.0, m.table.size[1] / 2.0
    ox, oy = m.table.nut_offset
    if abs(ox) > half_l:
        raise ConfigError("table.nut_offset[0]", ox, f"the nut must lie under the table: |x| <= {half_l!r} m")
    if abs(oy) > half_w:
        raise ConfigError("table.nut_offset[1]", oy, f"the nut must lie under the table: |y| <= {half_w!r} m")
    for i, (x, y) in enumerate(m.guides.blocks):
        if abs(x) > half_l or abs(y) > half_w:
            raise ConfigError(f"guides.blocks[{i}]", [x, y], "guide blocks must lie under the "
                              f"table: |x| <= {half_l!r} m and |y| <= {half_w!r} m")
    xs = {x for x, _ in m.guides.blocks}
    ys = {y for _, y in m.guides.blocks}
    if len(xs) < 2 or len(ys) < 2:
        raise ConfigError("guides.blocks", [list(b) for b in m.guides.blocks],
                          "blocks must span the table in both x and y (at least two distinct x "
                          "and two distinct y), or the table is free to rock")
    side = m.workpiece.side
    if side > min(m.table.size[0], m.table.size[1]):
        raise ConfigError("workpiece.side", side, "the cube must fit on the table top: side <= "
                          f"{min(m.table.size[0], m.table.size[1])!r} m")


def load_machine(path: str | Path, name: str = "path", plausibility: str = "error",
                 hint: str | None = None) -> Machine:
    """Load and validate a machine TOML file (``name``: what to call the path in an error;
    ``plausibility``: see :func:`machine_from_dict`)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(name, str(path), f"must be a readable file ({err.strerror})") from None
    except UnicodeDecodeError as err:
        raise ConfigError(name, str(path), f"must be a UTF-8 text file ({err.reason} at "
                          f"byte {err.start})") from None
    return machine_from_toml(text, source=str(path), plausibility=plausibility, hint=hint)


def machine_from_toml(text: str, source: str = "<machine>", plausibility: str = "error",
                      hint: str | None = None) -> Machine:
    """Parse and validate a machine from TOML text (``plausibility``: see :func:`machine_from_dict`)."""
    try:
        raw = tomllib.loads(text)
    except ValueError as err:  # TOMLDecodeError, or an integer with too many digits
        raise _syntax_error(err, text, source) from None
    return machine_from_dict(raw, source=source, text=text, plausibility=plausibility, hint=hint)


def _syntax_error(err: ValueError, text: str, source: str) -> ConfigError:
    """The TOML parser's complaint as a ConfigError naming ``source:line`` and that line."""
    found = re.search(r"at line (\d+)", str(err))
    number = int(found.group(1)) if found else 0
    lines = text.splitlines()
    bad = lines[number - 1].strip() if 0 < number <= len(lines) else "(end of file)"
    where = f"{source}:{number}" if number else source
    return ConfigError("TOML syntax", bad, f"is not valid TOML ({err})", where)


def reference_machine() -> Machine:
    """The embedded reference machine (``bs_pin/data/reference-machine.toml``)."""
    text = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8")
    return machine_from_toml(text, source="reference-machine.toml")


def machine_to_dict(m: Machine) -> dict[str, Any]:
    """The TOML-shaped dict of a machine in SI (inverse of :func:`machine_from_dict`): the
    resolved values, optional ones only where set (an optional choice at its default, as
    ``nut.screw_contact = "rigid"``, is left out)."""
    out: dict[str, Any] = {"name": m.name}
    for section in SCHEMA:
        part = getattr(m, section)
        out[section] = {f.name: _plain(getattr(part, f.name)) for f in fields(part)
                        if getattr(part, f.name) is not None
                        and not (f.default is not MISSING and getattr(part, f.name) == f.default)}
    studies = {f.name: _plain(getattr(m.studies, f.name)) for f in fields(m.studies)
               if getattr(m.studies, f.name) is not None}
    motor = {f.name: getattr(m.motor, f.name) for f in fields(m.motor) if getattr(m.motor, f.name) is not None}
    if motor:
        out["motor"] = motor
    if studies:
        out["studies"] = studies
    return out


def resolved_values(m: Machine) -> dict[str, float | str]:
    """Every resolved value as one flat ``{"section.key": SI value}`` (vectors as ``key[i]``)."""
    out: dict[str, float | str] = {}
    for section, table in machine_to_dict(m).items():
        if not isinstance(table, dict):
            continue
        for key, value in table.items():
            if isinstance(value, list):
                for i, v in enumerate(value):
                    if isinstance(v, list):
                        for j, w in enumerate(v):
                            out[f"{section}.{key}[{i}][{j}]"] = w
                    else:
                        out[f"{section}.{key}[{i}]"] = v
            else:
                out[f"{section}.{key}"] = value
    return out


def unit_of(key: str) -> str:
    """The SI unit of ``section.key`` (``-`` for a choice or a count)."""
    section, _, name = key.partition(".")
    name = name.split("[")[0]
    rule = {**SCHEMA.get(section, (None, {}))[1], **OPTIONAL.get(section, {}),
            **(STUDIES if section == "studies" else {}), **(MOTOR if section == "motor" else {})}.get(name)
    if rule is None:
        return "-"
    text = _allowed(rule, key)
    found = re.search(r"\[([^\]]+)\]\s*$", text)
    return found.group(1) if found else "-"


# ------------------------------------------------------------------- plausibility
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


def check_plausible(m: Machine, plausibility: str = "error",
                    where: Callable[[str, str | None], str | None] | None = None,
                    raw: dict[str, Any] | None = None, hint: str = PLAUSIBILITY_HINT) -> list[str]:
    """Values 100x or more outside their plausible range (:data:`PLAUSIBLE`): refused
    (``"error"``), warned about (``"warn"``: an ImplausibleValue warning each) or let be
    (``"off"``). ``hint`` says how to let a research case through. Returns the messages."""
    if plausibility not in ("error", "warn", "off"):
        raise ArgumentError(f"plausibility = {plausibility!r}: must be 'error', 'warn' or 'off'",
                            "plausibility", plausibility, "'error', 'warn' or 'off'")
    messages = []
    for key, value in resolved_values(m).items():
        base = re.sub(r"\[\d+\]", "", key)
        rule = PLAUSIBLE.get(base)
        if rule is None or not isinstance(value, (int, float)) or value == 0.0:
            continue
        x = abs(float(value))
        if rule.lo / IMPLAUSIBLE_FACTOR < x < rule.hi * IMPLAUSIBLE_FACTOR:
            continue
        unit = unit_of(base)
        section, _, name = base.partition(".")
        typed = (raw or {}).get(section, {}).get(name.split("[")[0]) if isinstance((raw or {}).get(section), dict) else None
        shown = typed if isinstance(typed, str) else f"{value:g} {unit}"
        text = (f"{rule.what} is typically {engineering(rule.lo, unit)} to {engineering(rule.hi, unit)}"
                + _slip(x, rule, unit, typed))
        if plausibility == "error":
            raise ConfigError(key, value, f"{text} (a research case: {hint})",
                              where(section, name.split("[")[0]) if where else None, shown)
        messages.append(f"{key} = {shown}: {text}")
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


def _plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def check_support(support: str) -> str:
    """Validate a support name (kept apart from the machine: the paper compares both)."""
    if support not in SUPPORTS:
        raise ConfigError("support", support, "must be one of " + ", ".join(map(repr, SUPPORTS)))
    return support


__all__ = [
    "Machine", "Screw", "Nut", "Bearing", "Coupling", "Motor", "Table", "Guides", "Stroke",
    "WorkpieceSpec", "SUPPORTS", "NUT_MODELS", "NUT_CONTACTS", "load_machine", "machine_from_toml",
    "machine_from_dict", "machine_to_dict", "reference_machine", "replace", "check_support",
    "is_finite_number",
]
