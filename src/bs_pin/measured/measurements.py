"""Measured modal data in and out: the modal table (CSV), sensors (TOML), mode shapes at the
sensors (long-format CSV or UFF 55) and measured FRFs (UFF 58). Readers and writers only: the
fit is :mod:`bs_pin.measured.calibration`, the pole picking :mod:`bs_pin.measured.ema`.

Formats (docs/measurements.md):

- **modal table** (CSV, ``#`` starts a comment line), one row per measured mode, header
  ``support,stroke_m,workpiece_mass_kg,workpiece_u_m,workpiece_v_m,mode,frequency_hz,damping_ratio``;
  ``mode`` is ``feed`` (the axial mode a table accelerometer sees in x) or empty (paired
  automatically); ``damping_ratio`` may be empty; a workpiece mass of 0 means no workpiece.
- **sensors** (TOML): ``[[sensor]]`` tables with ``name``, ``node`` (its node number in UFF
  files), ``body`` (``table`` or ``screw``), ``point`` [m] (table: from the table's centre of
  gravity; screw: world, x from bearing 1) and ``direction`` (``x``, ``y``, ``z``, ``-x``, ...).
- **shapes** (long CSV): ``support,stroke_m,workpiece_mass_kg,workpiece_u_m,workpiece_v_m,
  frequency_hz,sensor,value``: one sensor value of one mode per row; the mode is the modal-table
  row of that configuration and frequency. Or UFF 55 (one set per mode, node values r1..r3).
- **FRFs** (UFF 58): one set per response, all with the same reference and frequency lines.

Every bad row or entry raises :class:`MeasurementError` with ``file:line``.
"""

from __future__ import annotations

import csv
import io
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..errors import MeasurementError
from ..model.machine import SUPPORTS

MODAL_HEADER = ("support", "stroke_m", "workpiece_mass_kg", "workpiece_u_m", "workpiece_v_m",
                "mode", "frequency_hz", "damping_ratio")
SHAPES_HEADER = ("support", "stroke_m", "workpiece_mass_kg", "workpiece_u_m", "workpiece_v_m",
                 "frequency_hz", "sensor", "value")
MODE_LABELS = ("feed", "")
SENSOR_BODIES = ("table", "screw")
DIRECTIONS = ("x", "y", "z", "-x", "-y", "-z")
UFF_DIRECTION = {"x": 1, "y": 2, "z": 3, "-x": -1, "-y": -2, "-z": -3}  # UFF direction codes
FRF_FORMS = {8: "receptance", 11: "mobility", 12: "accelerance"}  # UFF 58 ordinate data types
SHAPE_MATCH_RTOL = 1e-6  # a shape's frequency names its modal-table row to this relative tolerance
UFF_MATCH_RTOL = 1e-4  # a UFF 55 set's frequency (6 digits in the file) within this of its row's


# ------------------------------------------------------------------------- data types
@dataclass(frozen=True)
class Configuration:
    """One measured set-up of the axis: support, nut position [m], workpiece (mass 0: none)."""

    support: str
    stroke_m: float
    workpiece_mass_kg: float = 0.0
    workpiece_u_m: float = 0.0
    workpiece_v_m: float = 0.0

    def describe(self) -> str:
        wp = (f", workpiece {self.workpiece_mass_kg:g} kg at ({self.workpiece_u_m:g}, "
              f"{self.workpiece_v_m:g}) m" if self.workpiece_mass_kg else "")
        return f"{self.support}, stroke {self.stroke_m:g} m{wp}"

    def cells(self) -> list[object]:
        return [self.support, self.stroke_m, self.workpiece_mass_kg, self.workpiece_u_m, self.workpiece_v_m]


@dataclass(frozen=True)
class MeasuredMode:
    """One row of the modal table: ``mode`` is ``"feed"`` or ``""``, ``damping_ratio`` None when
    not given; ``where`` is ``file:line`` of the row (for messages)."""

    configuration: Configuration
    mode: str
    frequency_hz: float
    damping_ratio: float | None = None
    where: str = ""


@dataclass(frozen=True)
class Sensor:
    """A uniaxial sensor: a point of the table (from its centre of gravity) or of the screw
    (world coordinates), measuring along ``direction`` (unit vector, world axes)."""

    name: str
    node: int
    body: str
    point: tuple[float, float, float]
    direction: str
    where: str = ""

    @property
    def unit_vector(self) -> np.ndarray:
        e = np.zeros(3)
        axis = self.direction.lstrip("-")
        e["xyz".index(axis)] = -1.0 if self.direction.startswith("-") else 1.0
        return e


@dataclass(frozen=True)
class FrfSet:
    """Measured FRFs of one configuration: ``frf`` (n_responses, n_freq) complex, ``frequencies_hz``
    (n_freq,), one reference (node, direction), each response's (node, direction), and the form
    (``receptance`` [m/N], ``mobility`` [m/s/N] or ``accelerance`` [m/s^2/N])."""

    frequencies_hz: np.ndarray
    frf: np.ndarray
    responses: tuple[tuple[int, str], ...]
    reference: tuple[int, str]
    form: str


# ------------------------------------------------------------------------ cell rules
def _number(text: str, field: str, where: str, allowed: str, ok=lambda x: True,
            empty: float | None = None) -> float:
    text = text.strip()
    if not text and empty is not None:
        return empty
    try:
        value = float(text)
    except ValueError:
        raise MeasurementError(field, text, allowed, where) from None
    if not math.isfinite(value) or not ok(value):
        raise MeasurementError(field, text, allowed, where)
    return value


def read_text_file(path: str | Path, name: str) -> str:
    """A measured-data file's text; a MeasurementError naming ``name`` where it cannot be read."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except OSError as err:
        raise MeasurementError(name, str(path), f"must be a readable file ({err.strerror})") from None
    except UnicodeDecodeError as err:
        raise MeasurementError(name, str(path), f"must be a UTF-8 text file ({err.reason} at "
                               f"byte {err.start})") from None


def _data_lines(text: str) -> list[tuple[int, list[str]]]:
    """(line number, cells) of every line that is not blank nor a ``#`` comment."""
    out = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        out.append((number, next(csv.reader([line]))))
    return out


def _configuration(cells: Sequence[str], where: str) -> Configuration:
    support = cells[0].strip()
    if support not in SUPPORTS:
        raise MeasurementError("support", support, "must be one of " + ", ".join(map(repr, SUPPORTS)), where)
    stroke = _number(cells[1], "stroke_m", where, "must be a finite number [m]")
    mass = _number(cells[2], "workpiece_mass_kg", where, "must be a finite number >= 0 [kg] (0 or empty: "
                   "no workpiece)", lambda x: x >= 0.0, empty=0.0)
    u = _number(cells[3], "workpiece_u_m", where, "must be a finite number [m] (empty: 0)", empty=0.0)
    v = _number(cells[4], "workpiece_v_m", where, "must be a finite number [m] (empty: 0)", empty=0.0)
    if mass == 0.0 and (u or v):
        raise MeasurementError("workpiece_u_m" if u else "workpiece_v_m", cells[3 if u else 4].strip(),
                               "a workpiece position needs a workpiece mass > 0", where)
    return Configuration(support, stroke, mass, u, v)


def _check_header(lines: list[tuple[int, list[str]]], header: Sequence[str], source: str) -> None:
    if not lines:
        raise MeasurementError("header", "(no data)", "the file must start with the header "
                               + ",".join(header), source)
    number, cells = lines[0]
    if [c.strip() for c in cells] != list(header):
        raise MeasurementError("header", ",".join(cells), "must be " + ",".join(header), f"{source}:{number}")


# ------------------------------------------------------------------------ modal table
def modal_table_from_text(text: str, source: str = "<modal table>") -> tuple[MeasuredMode, ...]:
    """The rows of a modal-table CSV text, checked (``source`` names it in messages)."""
    lines = _data_lines(text)
    _check_header(lines, MODAL_HEADER, source)
    modes: list[MeasuredMode] = []
    feed_rows: dict[Configuration, str] = {}
    for number, cells in lines[1:]:
        where = f"{source}:{number}"
        if len(cells) != len(MODAL_HEADER):
            raise MeasurementError("row", ",".join(cells), f"must have {len(MODAL_HEADER)} fields "
                                   f"({','.join(MODAL_HEADER)}), not {len(cells)}", where)
        config = _configuration(cells, where)
        label = cells[5].strip()
        if label not in MODE_LABELS:
            raise MeasurementError("mode", label, "must be 'feed' (the axial mode seen by a table "
                                   "accelerometer in x) or empty (paired automatically)", where)
        frequency = _number(cells[6], "frequency_hz", where, "must be a finite frequency > 0 [Hz]",
                            lambda x: x > 0.0)
        damping = (None if not cells[7].strip() else
                   _number(cells[7], "damping_ratio", where, "must be empty or a damping ratio "
                           "0 <= zeta < 1", lambda x: 0.0 <= x < 1.0))
        if label == "feed":
            if config in feed_rows:
                raise MeasurementError("mode", "feed", f"a second feed mode for {config.describe()} "
                                       f"(the first is at {feed_rows[config]}): one per configuration", where)
            feed_rows[config] = where
        modes.append(MeasuredMode(config, label, frequency, damping, where))
    if not modes:
        raise MeasurementError("rows", 0, "the modal table has a header but no measured mode", source)
    return tuple(modes)


def read_modal_table(path: str | Path, name: str = "path") -> tuple[MeasuredMode, ...]:
    """The measured modes of a modal-table CSV file (``name``: what to call the path in an error)."""
    return modal_table_from_text(read_text_file(path, name), str(path))


def modal_table_text(modes: Iterable[MeasuredMode], header: bool = True, comment: str = "") -> str:
    buffer = io.StringIO()
    if comment:
        for line in comment.splitlines():
            buffer.write(f"# {line}\n")
    writer = csv.writer(buffer, lineterminator="\n")
    if header:
        writer.writerow(MODAL_HEADER)
    for m in modes:
        writer.writerow([*_cells(m.configuration.cells()), m.mode, repr(float(m.frequency_hz)),
                         "" if m.damping_ratio is None else repr(float(m.damping_ratio))])
    return buffer.getvalue()


def _cells(values: Iterable[object]) -> list[object]:
    return [repr(float(v)) if isinstance(v, float) else v for v in values]


# ------------------------------------------------------------------------------ sensors
def _toml_entry_line(text: str, header: str, k: int) -> int | None:
    """1-based line of the k-th (0-based) ``[[header]]`` of a TOML text."""
    seen = -1
    for number, line in enumerate(text.splitlines(), start=1):
        if re.match(rf"^\s*\[\[\s*{re.escape(header)}\s*\]\]", line):
            seen += 1
            if seen == k:
                return number
    return None


def sensors_from_toml(text: str, source: str = "<sensors>") -> tuple[Sensor, ...]:
    """The sensors of a sensors TOML text, checked."""
    try:
        raw = tomllib.loads(text)
    except ValueError as err:
        found = re.search(r"at line (\d+)", str(err))
        where = f"{source}:{found.group(1)}" if found else source
        raise MeasurementError("TOML syntax", source, f"is not valid TOML ({err})", where) from None
    unknown = [k for k in raw if k != "sensor"]
    if unknown:
        raise MeasurementError(unknown[0], raw[unknown[0]], "unknown key: a sensors file holds "
                               "[[sensor]] tables only", source)
    entries = raw.get("sensor")
    if not isinstance(entries, list) or not entries:
        raise MeasurementError("sensor", entries, "must be one or more [[sensor]] tables", source)
    keys = ("name", "node", "body", "point", "direction")
    sensors: list[Sensor] = []
    for k, entry in enumerate(entries):
        line = _toml_entry_line(text, "sensor", k)
        where = f"{source}:{line}" if line else source
        for key in entry:
            if key not in keys:
                raise MeasurementError(f"sensor[{k}].{key}", entry[key], "unknown key; valid keys: "
                                       + ", ".join(keys), where)
        name = entry.get("name")
        if not isinstance(name, str) or not name.strip() or "," in name:
            raise MeasurementError(f"sensor[{k}].name", name, "must be a non-empty name without commas", where)
        node = entry.get("node", k + 1)
        if isinstance(node, bool) or not isinstance(node, int) or node < 1:
            raise MeasurementError(f"sensor[{k}].node", node, "must be a positive integer (its node "
                                   "number in UFF files; default: its place in the list)", where)
        body = entry.get("body")
        if body not in SENSOR_BODIES:
            raise MeasurementError(f"sensor[{k}].body", body, "must be one of "
                                   + ", ".join(map(repr, SENSOR_BODIES)), where)
        point = entry.get("point")
        if (not isinstance(point, list) or len(point) != 3
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                           for v in point)):
            raise MeasurementError(f"sensor[{k}].point", point, "must be a list of 3 finite numbers [m] "
                                   "(table: from its centre of gravity; screw: world, x from bearing 1)", where)
        direction = entry.get("direction")
        if direction not in DIRECTIONS:
            raise MeasurementError(f"sensor[{k}].direction", direction, "must be one of "
                                   + ", ".join(map(repr, DIRECTIONS)), where)
        for other in sensors:
            if other.name == name or other.node == node:
                what, value = ("name", name) if other.name == name else ("node", node)
                raise MeasurementError(f"sensor[{k}].{what}", value, f"is also that of sensor "
                                       f"{other.name!r} ({other.where}): each sensor has its own", where)
        sensors.append(Sensor(name, node, body, tuple(float(v) for v in point), direction, where))  # type: ignore[arg-type]
    return tuple(sensors)


def read_sensors(path: str | Path, name: str = "path") -> tuple[Sensor, ...]:
    return sensors_from_toml(read_text_file(path, name), str(path))


def sensors_toml(sensors: Sequence[Sensor]) -> str:
    out = ["# sensors: body 'table' points are from the table's centre of gravity, 'screw' points are",
           "# world coordinates (x from bearing 1); direction is the measured axis", ""]
    for s in sensors:
        out += ["[[sensor]]", f'name = "{s.name}"', f"node = {s.node}", f'body = "{s.body}"',
                f"point = [{', '.join(repr(float(v)) for v in s.point)}]", f'direction = "{s.direction}"', ""]
    return "\n".join(out)


# ------------------------------------------------------------------------------- shapes
@dataclass(frozen=True)
class Shapes:
    """Measured mode shapes: ``values[i]`` holds the sensors' values (NaN: not measured) of
    modal-table row i; rows without a shape are absent."""

    sensors: tuple[Sensor, ...]
    values: dict[int, np.ndarray]


def _row_of(modes: Sequence[MeasuredMode], config: Configuration | None, frequency: float,
            rtol: float, taken=lambda i: False) -> list[int]:
    """The modal-table rows a shape of this configuration and frequency can belong to: those
    within ``rtol``, nearest first; of a repeated pair, the first not ``taken`` yet."""
    rows = sorted((abs(m.frequency_hz - frequency), i) for i, m in enumerate(modes)
                  if (config is None or m.configuration == config)
                  and abs(m.frequency_hz - frequency) <= rtol * m.frequency_hz)
    free = [i for _, i in rows if not taken(i)]
    return free[:1] if free else [i for _, i in rows]


def shapes_from_csv_text(text: str, modes: Sequence[MeasuredMode], sensors: Sequence[Sensor],
                         source: str = "<shapes>") -> Shapes:
    """Mode shapes from a long-format CSV (``SHAPES_HEADER``), each row tied to the modal-table
    row of the same configuration and frequency."""
    lines = _data_lines(text)
    _check_header(lines, SHAPES_HEADER, source)
    by_name = {s.name: k for k, s in enumerate(sensors)}
    values: dict[int, np.ndarray] = {}
    for number, cells in lines[1:]:
        where = f"{source}:{number}"
        if len(cells) != len(SHAPES_HEADER):
            raise MeasurementError("row", ",".join(cells), f"must have {len(SHAPES_HEADER)} fields "
                                   f"({','.join(SHAPES_HEADER)}), not {len(cells)}", where)
        config = _configuration(cells, where)
        frequency = _number(cells[5], "frequency_hz", where, "must be a finite frequency > 0 [Hz]",
                            lambda x: x > 0.0)
        sensor = cells[6].strip()
        if sensor not in by_name:
            raise MeasurementError("sensor", sensor, "must be a sensor of the sensors file: "
                                   + ", ".join(by_name), where)
        value = _number(cells[7], "value", where, "must be a finite number")
        k = by_name[sensor]
        rows = _row_of(modes, config, frequency, SHAPE_MATCH_RTOL,
                       lambda i: i in values and not np.isnan(values[i][k]))
        if len(rows) != 1:
            raise MeasurementError("frequency_hz", cells[5].strip(), f"must be the frequency of one "
                                   f"mode of the modal table at {config.describe()} "
                                   f"({'none' if not rows else f'{len(rows)}, each with a value of this sensor'} "
                                   "found)", where)
        vector = values.setdefault(rows[0], np.full(len(sensors), np.nan))
        vector[by_name[sensor]] = value
    return Shapes(tuple(sensors), values)


def shapes_csv_text(rows: Iterable[tuple[MeasuredMode, Sequence[float]]], sensors: Sequence[Sensor],
                    header: bool = True) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    if header:
        writer.writerow(SHAPES_HEADER)
    for mode, vector in rows:
        for sensor, value in zip(sensors, vector):
            writer.writerow([*_cells(mode.configuration.cells()), repr(float(mode.frequency_hz)),
                             sensor.name, repr(float(value))])
    return buffer.getvalue()


CONFIG_TAG = "bs_pin config"  # UFF id lines hold 80 characters: the tag is kept short


def config_tag(config: Configuration) -> str:
    """The id line a UFF set written by bs_pin carries to name its configuration."""
    return (f"{CONFIG_TAG} {config.support} s={config.stroke_m!r} m={config.workpiece_mass_kg!r} "
            f"u={config.workpiece_u_m!r} v={config.workpiece_v_m!r}")


def _config_of_tag(text: str) -> Configuration | None:
    if not isinstance(text, str):
        return None
    found = re.search(rf"{CONFIG_TAG} (\S+) s=(\S+) m=(\S+) u=(\S+) v=(\S+)", text)
    if not found or found.group(1) not in SUPPORTS:
        return None
    try:
        return Configuration(found.group(1), *(float(found.group(i)) for i in range(2, 6)))
    except ValueError:
        return None


def _uff_sets(path: str | Path, name: str) -> list[dict[str, Any]]:
    import pyuff  # optional: the calibrate extra

    path = Path(path)
    if not path.is_file():
        raise MeasurementError(name, str(path), "must be a readable UFF file (no such file)")
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as err:  # pyuff raises bare Exceptions on a malformed file
        raise MeasurementError(name, str(path), f"must be a readable UFF file ({err})") from None
    return [sets] if isinstance(sets, dict) else list(sets)


def shapes_from_uff(path: str | Path, modes: Sequence[MeasuredMode], sensors: Sequence[Sensor],
                    name: str = "path") -> Shapes:
    """Mode shapes from UFF 55 sets (r1..r3 per node; a sensor's value is r . direction). A set
    written by bs_pin names its configuration in an id line (any other may be any row); each set
    is tied to the row whose frequency is within 1e-4 of its own."""
    values: dict[int, np.ndarray] = {}
    sets = [s for s in _uff_sets(path, name) if s.get("type") == 55]
    if not sets:
        raise MeasurementError(name, str(path), "must hold UFF 55 (mode shape) data sets")
    for k, s in enumerate(sets):
        where = f"{path}: set {k + 1}"
        frequency = float(s.get("freq", float("nan")))
        config = next((c for c in (_config_of_tag(s.get(f"id{i}", "")) for i in range(1, 6)) if c), None)
        rows = _row_of(modes, config, frequency, UFF_MATCH_RTOL, lambda i: i in values)  # UFF: 6 digits
        if len(rows) != 1:
            raise MeasurementError("freq", frequency, f"must be the frequency of one mode of the modal "
                                   f"table ({'none' if not rows else len(rows)} found)", where)
        nodes = [int(n) for n in s["node_nums"]]
        r = np.stack([np.asarray(s[f"r{i}"]) for i in (1, 2, 3)], axis=1)
        vector = np.full(len(sensors), np.nan)
        for j, sensor in enumerate(sensors):
            if sensor.node in nodes:
                vector[j] = float(np.real(r[nodes.index(sensor.node)] @ sensor.unit_vector))
        values[rows[0]] = vector
    return Shapes(tuple(sensors), values)


def read_shapes(path: str | Path, modes: Sequence[MeasuredMode], sensors: Sequence[Sensor],
                name: str = "path") -> Shapes:
    """Mode shapes from a ``.uff``/``.unv`` (UFF 55) or a long-format CSV file."""
    if Path(path).suffix.lower() in (".uff", ".unv"):
        return shapes_from_uff(path, modes, sensors, name)
    return shapes_from_csv_text(read_text_file(path, name), modes, sensors, str(path))


# ---------------------------------------------------------------------------------- FRFs
def read_frf_uff(path: str | Path, name: str = "path") -> FrfSet:
    """Measured FRFs from the UFF 58 sets of a file: one reference, one frequency line."""
    sets = [s for s in _uff_sets(path, name) if s.get("type") == 58]
    if not sets:
        raise MeasurementError(name, str(path), "must hold UFF 58 (function at nodal DOF) data sets")
    first = sets[0]
    freq = np.real(np.asarray(first["x"], dtype=complex)).astype(float)
    reference = (int(first["ref_node"]), _direction(int(first["ref_dir"]), f"{path}: set 1", "ref_dir"))
    form_code = int(first.get("ordinate_spec_data_type", 12))
    form = FRF_FORMS.get(form_code)
    if form is None:
        raise MeasurementError("ordinate_spec_data_type", form_code, "must be 8 (displacement: receptance), "
                               "11 (velocity: mobility) or 12 (acceleration: accelerance)", f"{path}: set 1")
    data, responses = [], []
    for k, s in enumerate(sets, start=1):
        where = f"{path}: set {k}"
        if int(s.get("func_type", 4)) != 4:
            raise MeasurementError("func_type", s.get("func_type"), "must be 4 (frequency response "
                                   "function)", where)
        x = np.real(np.asarray(s["x"], dtype=complex)).astype(float)
        if x.shape != freq.shape or not np.allclose(x, freq, rtol=1e-9, atol=0.0):
            raise MeasurementError("x", f"{len(x)} lines from {x[0]:g} Hz", "every FRF of the file must "
                                   f"share the frequency lines of set 1 ({len(freq)} from {freq[0]:g} Hz)", where)
        ref = (int(s["ref_node"]), _direction(int(s["ref_dir"]), where, "ref_dir"))
        if ref != reference:
            raise MeasurementError("ref_node/ref_dir", ref, f"every FRF of the file must have the "
                                   f"reference of set 1 {reference}", where)
        if FRF_FORMS.get(int(s.get("ordinate_spec_data_type", 12))) != form:
            raise MeasurementError("ordinate_spec_data_type", s.get("ordinate_spec_data_type"),
                                   f"every FRF of the file must be a {form} like set 1", where)
        y = np.asarray(s["data"], dtype=complex)
        if not np.all(np.isfinite(y)):
            raise MeasurementError("data", "non-finite values", "must be finite", where)
        data.append(y)
        responses.append((int(s["rsp_node"]), _direction(int(s["rsp_dir"]), where, "rsp_dir")))
    if len(freq) < 16 or np.any(np.diff(freq) <= 0):
        raise MeasurementError("x", f"{len(freq)} lines", "must be at least 16 increasing frequency "
                               "lines [Hz]", f"{path}: set 1")
    return FrfSet(freq, np.array(data), tuple(responses), reference, form)


def _direction(code: int, where: str, field: str) -> str:
    for name, value in UFF_DIRECTION.items():
        if value == code:
            return name
    raise MeasurementError(field, code, "must be a translation direction code: 1, 2, 3 (x, y, z) "
                           "or -1, -2, -3", where)


def configuration_of_frf_uff(path: str | Path, name: str = "path") -> Configuration | None:
    """The configuration a bs_pin-written UFF 58 file names in its id lines (None: not named)."""
    for s in _uff_sets(path, name):
        for i in range(1, 6):
            config = _config_of_tag(s.get(f"id{i}", ""))
            if config:
                return config
    return None


__all__ = [
    "MODAL_HEADER", "SHAPES_HEADER", "MeasurementError", "Configuration", "MeasuredMode", "Sensor",
    "FrfSet", "Shapes", "modal_table_from_text", "read_modal_table", "modal_table_text",
    "sensors_from_toml", "read_sensors", "sensors_toml", "shapes_from_csv_text",
    "shapes_csv_text", "shapes_from_uff", "read_shapes",
    "read_frf_uff", "read_text_file", "config_tag", "configuration_of_frf_uff",
]
