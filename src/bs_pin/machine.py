"""The typed machine description: TOML loading, validation, the embedded reference machine.

The schema is that of ``shared/reference-machine.toml``: one table per component, SI units
throughout ([m], [kg], [N/m] for translation, [N*m/rad] for rotation, [Pa], [kg/m^3]).
Every field is checked on load; a bad one raises :class:`~bs_pin.errors.ConfigError` naming
the field, the value, what is allowed and, for a file, where it is.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from dataclasses import dataclass, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any, Callable

from .errors import ConfigError

SUPPORTS = ("fixed-fixed", "fixed-floating")
NUT_MODELS = ("lead", "diagonal")
MOTOR_MODELS = ("locked",)


@dataclass(frozen=True)
class Screw:
    span: float  # [m] bearing 1 (x = 0) to bearing 2 (x = span)
    diameter: float  # [m] effective (root) diameter
    lead: float  # [m] nut travel per screw revolution
    youngs_modulus: float  # [Pa]
    shear_modulus: float  # [Pa]
    density: float  # [kg/m^3]


@dataclass(frozen=True)
class Nut:
    length: float  # [m] engaged screw length (the middle screw block)
    model: str  # "lead" or "diagonal"
    axial: float  # [N/m]
    radial: float  # [N/m]
    tilt: float  # [N*m/rad]
    torsion: float  # [N*m/rad], used by model = "diagonal" only


@dataclass(frozen=True)
class Bearing:
    axial: float  # [N/m]
    radial: float  # [N/m]
    tilt: float  # [N*m/rad]


@dataclass(frozen=True)
class Coupling:
    torsion: float  # [N*m/rad]
    motor: str  # "locked"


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
class Machine:
    """A whole feed axis. Immutable; derive variants with :func:`dataclasses.replace`."""

    name: str
    screw: Screw
    nut: Nut
    bearing: Bearing
    coupling: Coupling
    table: Table
    guides: Guides
    stroke: Stroke
    workpiece: WorkpieceSpec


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


def _number(field: str, value: Any, allowed: str = "must be a finite number") -> float:
    """``value`` as a float; a non-number, a bool, NaN or inf raises with ``allowed``."""
    if not is_finite_number(value):
        raise ConfigError(field, value, allowed)
    return float(value)


MAGNITUDE_RANGE = (1e-12, 1e15)  # |x| of any non-zero machine value, SI units


def _bounded(allowed: str, ok: Callable[[float], bool]) -> Rule:
    def rule(field: str, value: Any) -> float:
        x = _number(field, value, allowed)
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
    return _bounded(f"must be a finite number > 0 [{unit}]", lambda x: x > 0.0)


def _non_negative(unit: str) -> Rule:
    return _bounded(f"must be a finite number >= 0 [{unit}]", lambda x: x >= 0.0)


def _real(unit: str) -> Rule:
    return _bounded(f"must be a finite number [{unit}]", math.isfinite)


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
    pair = _vector(2, _number, "m")
    return tuple(pair(f"{field}[{i}]", v) for i, v in enumerate(value))  # type: ignore[misc]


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
TOP_LEVEL = ("name",) + tuple(SCHEMA)


def _suggest(key: str, valid: tuple[str, ...] | list[str]) -> str:
    close = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return "unknown key" + hint + " Valid keys: " + ", ".join(valid)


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
                      text: str | None = None) -> Machine:
    """Validate a parsed machine description and build the typed :class:`Machine`.

    Args:
        raw: The TOML document as a dict.
        source: Name of the file it came from, for messages.
        text: The TOML text, to locate offending lines in messages.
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
        raise ConfigError(err.field, err.value, err.allowed, where("", "name")) from None
    parts: dict[str, Any] = {}
    for section, (cls, rules) in SCHEMA.items():
        if section not in raw:
            raise ConfigError(section, None, f"missing table [{section}] with keys "
                              + ", ".join(rules), where("", None))
        table = raw[section]
        if not isinstance(table, dict):
            raise ConfigError(section, table, f"must be a table [{section}]", where("", section))
        for key in table:
            if key not in rules:
                raise ConfigError(f"{section}.{key}", table[key], _suggest(key, list(rules)),
                                  where(section, key))
        values = {}
        for key, rule in rules.items():
            if key not in table:
                raise ConfigError(f"{section}.{key}", None, f"missing key in [{section}]; "
                                  + _allowed(rule, key), where(section, None))
            try:
                values[key] = rule(f"{section}.{key}", table[key])
            except ConfigError as err:
                raise ConfigError(err.field, err.value, err.allowed, where(section, key)) from None
        parts[section] = cls(**values)
    machine = Machine(name=name, **parts)
    try:
        check_consistency(machine)
    except ConfigError as err:
        section, _, key = err.field.partition(".")
        raise ConfigError(err.field, err.value, err.allowed,
                          where(section, key.split("[")[0] or None)) from None
    return machine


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


def load_machine(path: str | Path, name: str = "path") -> Machine:
    """Load and validate a machine TOML file (``name``: what to call the path in an error)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(name, str(path), f"must be a readable file ({err.strerror})") from None
    except UnicodeDecodeError as err:
        raise ConfigError(name, str(path), f"must be a UTF-8 text file ({err.reason} at "
                          f"byte {err.start})") from None
    return machine_from_toml(text, source=str(path))


def machine_from_toml(text: str, source: str = "<machine>") -> Machine:
    """Parse and validate a machine from TOML text."""
    try:
        raw = tomllib.loads(text)
    except ValueError as err:  # TOMLDecodeError, or an integer with too many digits
        raise _syntax_error(err, text, source) from None
    return machine_from_dict(raw, source=source, text=text)


def _syntax_error(err: ValueError, text: str, source: str) -> ConfigError:
    """The TOML parser's complaint as a ConfigError naming ``source:line`` and that line."""
    found = re.search(r"at line (\d+)", str(err))
    number = int(found.group(1)) if found else 0
    lines = text.splitlines()
    bad = lines[number - 1].strip() if 0 < number <= len(lines) else "(end of file)"
    where = f"{source}:{number}" if number else source
    return ConfigError("TOML syntax", bad, f"is not valid TOML ({err})", where)


def reference_machine() -> Machine:
    """The embedded reference machine (a copy of ``shared/reference-machine.toml``)."""
    text = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8")
    return machine_from_toml(text, source="reference-machine.toml")


def machine_to_dict(m: Machine) -> dict[str, Any]:
    """The TOML-shaped dict of a machine (inverse of :func:`machine_from_dict`)."""
    out: dict[str, Any] = {"name": m.name}
    for section in SCHEMA:
        part = getattr(m, section)
        out[section] = {f.name: _plain(getattr(part, f.name)) for f in fields(part)}
    return out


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
    "Machine", "Screw", "Nut", "Bearing", "Coupling", "Table", "Guides", "Stroke",
    "WorkpieceSpec", "SUPPORTS", "NUT_MODELS", "load_machine", "machine_from_toml",
    "machine_from_dict", "machine_to_dict", "reference_machine", "replace", "check_support",
    "is_finite_number",
]
