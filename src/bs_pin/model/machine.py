"""The typed machine description: TOML loading, validation, the embedded reference machine.

The schema is docs/machine.md's: one table per component, SI units
throughout ([m], [kg], [N/m] for translation, [N*m/rad] for rotation, [Pa], [kg/m^3]).
Every field is checked on load; a bad one raises :class:`~bs_pin.errors.ConfigError` naming
the field, the value, what is allowed and, for a file, where it is.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import MISSING, dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any, Callable

from ..errors import ConfigError
from . import catalogue
from .plausibility import PLAUSIBILITY_HINT, Finding, check_plausible
from .uncertainty import Distribution, JointLognormal, parse_joint, parse_spec
from .rules import (
    FAR_BEARING,
    FAR_BEARING_DEFAULTS,
    FIELDS,
    MOTOR,
    MOUNTINGS,
    NON_EMPTY_TEXT,
    NUT_CONTACTS,
    NUT_MODELS,
    OPTIONAL,
    STUDIES,
    SUPPORT_ALIASES,
    SUPPORTS,
    Rule,
    did_you_mean,
    is_finite_number,
)


@dataclass(frozen=True)
class Screw:
    span: float  # [m] bearing 1 (x = 0) to bearing 2 (x = span)
    diameter: float  # [m] effective (root) diameter: area, second moments, stiffness
    lead: float  # [m] nut travel per screw revolution
    youngs_modulus: float  # [Pa]
    shear_modulus: float  # [Pa]
    density: float  # [kg/m^3]
    mass_diameter: float | None = None  # [m] diameter of the screw's mass (None: ``diameter``)
    dn_limit: float | None = None  # [m/s] the nut circulation's d0 n limit (catalogue: mm/min), optional

    @property
    def mass_d(self) -> float:
        """[m] the diameter the screw's mass and rotary inertia are computed with."""
        return self.diameter if self.mass_diameter is None else self.mass_diameter

    @property
    def nominal_d(self) -> float:
        """[m] the nominal (ball-centre) diameter d0: 2 mass_d - root from the catalogue's two
        diameters (their mean is the mass diameter), else the root diameter."""
        return self.diameter if self.mass_diameter is None else 2.0 * self.mass_diameter - self.diameter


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
    """A support bearing (set) at one end of the screw: its stiffnesses act at its elastic centre,
    ``centre`` [m] from the set's middle (the screw's end) towards the nut (negative: beyond the
    end), carried on a rigid arm from the end (docs/machine.md, "Bearing sets")."""

    axial: float  # [N/m]
    radial: float  # [N/m]
    tilt: float  # [N*m/rad]
    centre: float = 0.0  # [m]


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
    far_bearing: Bearing | None = None  # the far end's own bearing; None: the same as ``bearing``
    uncertainty: tuple[Distribution | JointLognormal, ...] = ()  # [uncertainty]: the uncertain inputs
    sources: tuple[tuple[str, str], ...] = field(default=(), compare=False, hash=False, repr=False)

    def source(self, key: str) -> str:
        """Where the value ``section.key`` came from: "given", "default" or the formula."""
        return dict(self.sources).get(key, "given")

    @property
    def far_end_bearing(self) -> Bearing:
        """The bearing at the far end (x = span): ``far_bearing``, else the motor end's."""
        return self.far_bearing if self.far_bearing is not None else self.bearing

    @property
    def mountings(self) -> tuple[str, ...]:
        """The mountings the axis can take: every one of MOUNTINGS, but fixed-fixed only where the
        far bearing carries axial load (a radial-only far bearing is fixed-supported or free)."""
        radial_only = self.far_bearing is not None and self.far_bearing.axial == 0.0
        return tuple(m for m in MOUNTINGS if m != "fixed-fixed" or not radial_only)

    @property
    def paper_mountings(self) -> tuple[str, ...]:
        """The paper's mountings (SUPPORTS) the axis can take: both, or fixed-floating alone where
        the far bearing is radial-only."""
        return tuple(s for s in SUPPORTS if s in self.mountings)


# --------------------------------------------------------------------------- schema
SECTION_TYPES: dict[str, type] = {"screw": Screw, "nut": Nut, "bearing": Bearing, "coupling": Coupling,
                                  "table": Table, "guides": Guides, "stroke": Stroke, "workpiece": WorkpieceSpec}
SCHEMA: dict[str, tuple[type, dict[str, Rule]]] = {s: (SECTION_TYPES[s], FIELDS[s]) for s in FIELDS}
TOP_LEVEL = ("name",) + tuple(SCHEMA) + ("far_bearing", "motor", "studies", "uncertainty")



@dataclass
class _Resolution:
    """One section's values on their way from what was given to SI ones, and where each derived
    value came from."""

    section: str
    given: dict[str, Any]
    where: Callable[[str | None], str | None]
    values: dict[str, Any] = field(default_factory=dict)
    sources: list[tuple[str, str]] = field(default_factory=list)
    findings: list[Finding] = field(default_factory=list)  # implausible by a cross-field rule

    def derive(self, key: str, value: float, how: str, inputs: tuple[str, ...]) -> None:
        if key in self.given:
            raise ConfigError(f"{self.section}.{key}", self.given[key], f"give {self.section}.{key} or the "
                              f"catalogue values {', '.join(inputs)}, not both", self.where(key))
        self.values[key] = value
        self.sources.append((f"{self.section}.{key}", how))

    def need(self, keys: tuple[str, ...], because: str) -> None:
        for key in keys:
            if key not in self.given:
                raise ConfigError(f"{self.section}.{key}", None, f"missing key in [{self.section}]: {because} "
                                  + ", ".join(keys), self.where(None))

    def unused(self, keys: tuple[str, ...], without: str) -> None:
        """Refuse catalogue keys given without the one they modify."""
        for key in keys:
            if key in self.given:
                raise ConfigError(f"{self.section}.{key}", self.given[key], f"has no effect without {without}",
                                  self.where(key))


def _resolve_screw(r: _Resolution) -> None:
    if "nominal_diameter" in r.given or "root_diameter" in r.given:
        r.need(("nominal_diameter", "root_diameter"), "the screw's catalogue diameters are both of")
        d_n, d_r = r.values.pop("nominal_diameter"), r.values.pop("root_diameter")
        if d_r >= d_n:
            raise ConfigError("screw.root_diameter", d_r, f"must be less than screw.nominal_diameter = "
                              f"{d_n!r} m", r.where("root_diameter"))
        inputs = ("nominal_diameter", "root_diameter")
        r.derive("diameter", d_r, "root_diameter (stiffness and bending)", inputs)
        r.derive("mass_diameter", 0.5 * (d_n + d_r), "(nominal_diameter + root_diameter) / 2 (mass)", inputs)


def _resolve_nut(r: _Resolution) -> None:
    keys = ("catalogue_rigidity", "preload", "dynamic_load_rating")
    if not any(k in r.given for k in keys):
        r.unused(("catalogue_factor",), "nut.catalogue_rigidity, preload and dynamic_load_rating")
        return
    r.need(keys, "a catalogue nut rigidity needs")
    factor = r.values.pop("catalogue_factor", catalogue.NUT_FACTOR)
    k_cat, preload, rating = (r.values.pop(k) for k in keys)
    if preload >= rating:  # the nut would be loaded beyond its rating before any work
        raise ConfigError("nut.preload", preload, f"must be below nut.dynamic_load_rating = {rating:g} N "
                          "(preloads are 1-15 % of it)", r.where("preload"), shown=f"{preload:g} N")
    lo, hi = PRELOAD_SHARE
    if not lo <= preload / rating <= hi:
        r.findings.append(Finding("nut.preload", preload, f"is {100 * preload / rating:.3g} % of "
                                  f"nut.dynamic_load_rating = {rating:g} N; ball-nut preloads are "
                                  f"{100 * lo:g}-{100 * hi:g} % of it"))
    r.derive("axial", catalogue.nut_axial_stiffness(k_cat, preload, rating, factor),
             f"{factor:g} x catalogue_rigidity x (preload / (0.1 x dynamic_load_rating))^(1/3)", keys)


def _resolve_bearing(r: _Resolution) -> None:
    if "catalogue_axial" not in r.given:
        r.unused(("arrangement", "contact_angle", "spread", "row_width", "pitch_radius"), f"{r.section}.catalogue_axial")
        return
    r.need(("catalogue_axial", "arrangement"), "a catalogue bearing set needs")
    axial, arrangement = r.values.pop("catalogue_axial"), r.values.pop("arrangement")
    angle = r.values.pop("contact_angle", catalogue.SUPPORT_BEARING_ANGLE_RAD)
    spread = r.values.pop("spread", None)
    width, pitch = r.values.pop("row_width", None), r.values.pop("pitch_radius", None)
    if (width is None) != (pitch is None):
        r.need(("row_width", "pitch_radius"), "the rows' geometry needs both of")
    if width is not None and spread is not None:
        raise ConfigError(f"{r.section}.spread", r.given["spread"], "give the load-centre spread or the rows' "
                          "row_width and pitch_radius, not both", r.where("spread"))
    radial, tilt, centre = catalogue.bearing_set(axial, arrangement, angle, spread, width, pitch)
    if width is not None:  # the rows' geometry places the elastic centre (a 2-row spread: the middle)
        r.derive("centre", centre, f"elastic centre of the {arrangement} set's load centres",
                 ("catalogue_axial", "arrangement", "row_width", "pitch_radius"))
    r.derive("axial", axial, f"catalogue_axial of the {arrangement} set", ("catalogue_axial",))
    if "radial" not in r.given:
        r.derive("radial", radial, f"catalogue_axial x cot^2(contact angle {math.degrees(angle):g} deg)",
                 ("catalogue_axial", "arrangement"))
    if "tilt" not in r.given:
        if tilt is None:
            raise ConfigError("bearing.tilt", None, "missing key in [bearing]: a catalogue bearing set "
                              "needs its tilt rigidity, or bearing.spread (the rows' load-centre "
                              "spread) or bearing.row_width and bearing.pitch_radius to derive it from",
                              r.where(None))
        if width is not None:
            centres = ", ".join(f"{1e3 * x:+.1f}" for x in catalogue.load_centres(arrangement, angle, None, width, pitch))
            r.derive("tilt", float(tilt), f"rows of the {arrangement} set, {width:g} m wide, pitch radius {pitch:g} m: "
                     f"load centres {centres} mm, tilt about their elastic centre at {1e3 * centre:+.2f} mm, "
                     "where the spring acts",
                     ("catalogue_axial", "arrangement", "row_width", "pitch_radius"))
        else:
            r.derive("tilt", float(tilt), f"rows of the {arrangement} set over spread {spread:g} m",
                     ("catalogue_axial", "arrangement", "spread"))


def _resolve_guides(r: _Resolution) -> None:
    if "catalogue_radial" in r.given or "catalogue_reverse_radial" in r.given:
        r.need(("catalogue_radial", "catalogue_reverse_radial"), "a catalogue guide block needs")
        r.derive("normal", catalogue.guide_normal(r.values.pop("catalogue_radial"),
                                                  r.values.pop("catalogue_reverse_radial")),
                 "(catalogue_radial + catalogue_reverse_radial) / 2", ("catalogue_radial", "catalogue_reverse_radial"))
    if "catalogue_lateral" in r.given:
        r.derive("lateral", r.values.pop("catalogue_lateral"), "catalogue_lateral", ("catalogue_lateral",))


PRELOAD_SHARE = (0.01, 0.15)  # ball-nut preloads, as a share of the dynamic load rating Ca
RESOLVERS: dict[str, Callable[[_Resolution], None]] = {
    "screw": _resolve_screw, "nut": _resolve_nut, "bearing": _resolve_bearing, "far_bearing": _resolve_bearing,
    "guides": _resolve_guides}


def _resolve(section: str, given: dict[str, Any], where: Callable[[str | None], str | None]) -> _Resolution:
    """The section's SI values from what was given: catalogue values -> SI ones (never both)."""
    r = _Resolution(section, given, where, dict(given))
    if section in RESOLVERS:
        RESOLVERS[section](r)
    return r


def _suggest(key: str, valid: tuple[str, ...] | list[str]) -> str:
    return "unknown key" + did_you_mean(key, valid) + " Valid keys: " + ", ".join(valid)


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
        name = NON_EMPTY_TEXT("name", raw["name"])
    except ConfigError as err:
        raise ConfigError(err.field, err.value, err.allowed, where("", "name"), err.shown) from None
    parts: dict[str, Any] = {}
    sources: list[tuple[str, str]] = []
    findings: list[Finding] = []
    for section, (cls, rules) in SCHEMA.items():
        if section not in raw:
            raise ConfigError(section, None, f"missing table [{section}] with keys "
                              + ", ".join(rules), where("", None))
        parts[section] = _section(section, cls, rules, OPTIONAL.get(section, {}), {}, raw[section], where, sources,
                                  findings)
    if "far_bearing" in raw:
        parts["far_bearing"] = _section("far_bearing", Bearing, FAR_BEARING, OPTIONAL["bearing"], FAR_BEARING_DEFAULTS,
                                        raw["far_bearing"], where, sources, findings)
    parts["studies"] = _studies(raw.get("studies"), where)
    parts["motor"] = _motor(raw.get("motor"), parts["coupling"], where)
    machine = Machine(name=name, **parts, sources=tuple(sources))
    try:
        check_consistency(machine)
    except ConfigError as err:
        section, _, key = err.field.partition(".")
        written = raw.get(section, {}).get(key) if isinstance(raw.get(section), dict) else None
        if isinstance(written, (int, float)) and not isinstance(written, bool):
            written = repr(written)  # 18, not the 18.0 it was read as
        raise ConfigError(err.field, err.value, err.allowed, where(section, key.split("[")[0] or None),
                          written if isinstance(written, str) else err.shown) from None  # as the file writes it
    check_plausible(resolved_values(machine), plausibility, lambda section, key: where(section, key), raw,
                    hint or PLAUSIBILITY_HINT, findings)
    if "uncertainty" in raw:
        machine = replace(machine, uncertainty=uncertain_inputs(machine, raw, raw["uncertainty"], where))
    return machine


def uncertain_inputs(machine: Machine, raw: dict[str, Any], table: Any,
                     where: Callable[[str, str | None], str | None] | None = None
                     ) -> tuple[Distribution | JointLognormal, ...]:
    """The uncertain inputs of ``table`` ({field: spec}, the [uncertainty] table or --uncertain):
    each field a numeric field of the machine (a resolved value, or a catalogue input the file
    gives), its nominal value the machine's; ``correlated`` a joint lognormal of several fields
    (docs/uncertainty.md), none of which may also be given on its own."""
    if not isinstance(table, dict):
        raise ConfigError("uncertainty", table, "must be a table [uncertainty] of field = spec",
                          where("", "uncertainty") if where else None)
    resolved = resolved_values(machine)
    out: list[Distribution | JointLognormal] = []
    if "correlated" in table:
        try:
            joint = parse_joint(table["correlated"], {k: float(v) for k, v in resolved.items()
                                                      if isinstance(v, (int, float)) and not isinstance(v, bool)})
        except ConfigError as err:
            raise ConfigError(err.field, err.value, err.allowed, where("uncertainty", None) if where else None,
                              err.shown) from None
        twice = [f for f in joint.fields if f in table]
        if twice:
            raise ConfigError(f"uncertainty.{twice[0]}", table[twice[0]], "is in the correlated group too: give "
                              "it once", where("uncertainty", None) if where else None)
        out.append(joint)
    for name, spec in table.items():
        if name == "correlated":
            continue
        section, _, key = name.partition(".")
        nominal = resolved.get(name)
        given = raw.get(section, {}).get(key) if isinstance(raw.get(section), dict) else None
        rule = OPTIONAL.get(section, {}).get(key)
        if nominal is None and given is not None and rule is not None:
            nominal = rule(name, given)
        try:
            if isinstance(nominal, bool) or not isinstance(nominal, (int, float)):
                raise ConfigError(f"uncertainty.{name}", spec, "names no numeric field of the machine (e.g. "
                                  "nut.axial, bearing.tilt, table.mass, or a catalogue input the file gives)")
            out.append(parse_spec(name, spec, float(nominal), positive=float(nominal) > 0.0))
        except ConfigError as err:
            raise ConfigError(err.field, err.value, err.allowed, where("uncertainty", None) if where else None,
                              err.shown) from None
    return tuple(out)


def _section(section: str, cls: type, rules: dict[str, Rule], optional: dict[str, Rule], defaults: dict[str, Any],
             table: Any, where: Callable[[str, str | None], str | None], sources: list[tuple[str, str]],
             findings: list[Finding]) -> Any:
    """One table of the machine file: every key checked by its rule, catalogue values resolved,
    defaults filled in (their source "default"), missing keys refused; the sources of derived
    values and the cross-field plausibility findings added to ``sources`` and ``findings``."""
    if not isinstance(table, dict):
        raise ConfigError(section, table, f"must be a table [{section}]", where("", section))
    valid = list(rules) + list(optional)
    for key in table:
        if key not in valid:
            raise ConfigError(f"{section}.{key}", table[key], _suggest(key, valid), where(section, key))
    given = {}
    for key, value in table.items():
        try:
            given[key] = {**rules, **optional}[key](f"{section}.{key}", value)
        except ConfigError as err:
            raise ConfigError(err.field, err.value, err.allowed, where(section, key), err.shown) from None
    resolution = _resolve(section, given, lambda key: where(section, key))
    values = resolution.values
    sources += resolution.sources
    findings += resolution.findings
    for key, value in defaults.items():
        if key not in values:
            values[key] = value
            sources.append((f"{section}.{key}", "default"))
    for key, rule in rules.items():
        if key not in values:
            raise ConfigError(f"{section}.{key}", None, f"missing key in [{section}]; "
                              + rule.allowed(key), where(section, None))
    return cls(**values)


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
    if m.screw.mass_d < m.screw.diameter:
        raise ConfigError("screw.mass_diameter", m.screw.mass_d, "the screw's metal cannot be thinner than its "
                          f"root: at least screw.diameter = {m.screw.diameter!r} m (the mean of the nominal and "
                          "root diameters)")
    # a bearing's elastic centre lies between its end and the nut's travel (beyond the end too)
    near, far = m.stroke.min - ln / 2.0, span - m.stroke.max - ln / 2.0
    for section, bearing, room in (("bearing", m.bearing, near if m.far_bearing else min(near, far)),
                                   ("far_bearing", m.far_bearing, far)):
        if bearing is not None and not abs(bearing.centre) < room:
            raise ConfigError(f"{section}.centre", bearing.centre, "the elastic centre must lie within "
                              f"{room:.4g} m of its end of the screw, short of the nut's travel"
                              + (" (in mm? lengths are in metres, or say '12 mm')" if abs(bearing.centre) >= 1.0 else ""))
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
    if m.uncertainty:
        out["uncertainty"] = {("correlated" if isinstance(d, JointLognormal) else d.field): d.written
                              for d in m.uncertainty}
    if m.far_bearing is not None:
        out["far_bearing"] = {f.name: getattr(m.far_bearing, f.name) for f in fields(m.far_bearing)}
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


def _plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def check_support(support: str) -> str:
    """A mounting's name, checked (kept apart from the machine: the paper compares them): one of
    MOUNTINGS, or the catalogues' "fixed-supported" for the paper's "fixed-floating", which is
    what it returns."""
    if support in SUPPORT_ALIASES:
        return SUPPORT_ALIASES[support]
    if support not in MOUNTINGS:
        raise ConfigError("support", support, "must be one of " + ", ".join(map(repr, MOUNTINGS))
                          + " ('fixed-supported' is 'fixed-floating')"
                          + (did_you_mean(support, list(MOUNTINGS) + list(SUPPORT_ALIASES))
                             if isinstance(support, str) else ""))
    return support


__all__ = [
    "Machine", "Screw", "Nut", "Bearing", "Coupling", "Motor", "Table", "Guides", "Stroke",
    "WorkpieceSpec", "SUPPORTS", "MOUNTINGS", "NUT_MODELS", "NUT_CONTACTS", "load_machine", "machine_from_toml",
    "machine_from_dict", "machine_to_dict", "reference_machine", "replace", "check_support",
    "is_finite_number",
]
