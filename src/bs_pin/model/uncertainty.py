r"""Uncertain inputs: a machine field and the distribution of its value, and machines sampled
from them (docs/uncertainty.md).

A spec is ``"±20 %"`` (``"+-20 %"``; uniform over the nominal value ± 20 %), ``"±5 N/um"`` (uniform,
an absolute half-width in any unit of the field), or a table
``{ distribution = "normal" | "lognormal" | "uniform" | "triangular", ... }`` with its parameters
in the field's units (numbers in SI or strings with units):

- ``uniform``: ``min``, ``max``;
- ``normal``: ``mean`` (default the nominal value), ``sd``;
- ``lognormal``: ``median`` (default the nominal value) and ``sd_factor`` (the geometric
  standard deviation, > 1: ln x ~ N(ln median, ln sd_factor)), or ``mean`` and ``sd``
  (ln x ~ N(mu, s), s^2 = ln(1 + (sd / mean)^2), mu = ln mean - s^2 / 2);
- ``triangular``: ``min``, ``mode`` (default the nominal value), ``max``.

A sample is the machine with those fields replaced; a catalogue input (``nut.preload``, ...) is
replaced before its catalogue resolution, so every value derived from it follows. The sampling
changes no physics.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from .rules import unit_of
from .units import UnitError, parse_quantity

DISTRIBUTIONS = ("uniform", "normal", "lognormal", "triangular")
NORMAL_SIGMAS = 4.0  # a normal of a positive quantity must keep mean - 4 sd > 0
PLUS_MINUS = re.compile(r"^\s*(?:±|\+-|\+/-)\s*(.+?)\s*$")


@dataclass(frozen=True)
class Distribution:
    """The distribution of one machine field's value, in SI units.

    Attributes:
        field: ``section.key`` (``section.key[i]`` for a vector's element).
        kind: one of DISTRIBUTIONS.
        params: uniform (min, max); normal (mean, sd); lognormal (mu, s) of ln x;
            triangular (min, mode, max).
        nominal: the machine's own value of the field.
        spec: the spec as written (a table as its JSON text; for outputs and the resume check).
    """

    field: str
    kind: str
    params: tuple[float, ...]
    nominal: float
    spec: str

    @property
    def written(self) -> Any:
        """The spec as the machine file writes it (a string, or a table)."""
        return json.loads(self.spec) if self.spec.startswith("{") else self.spec

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """The value at each probability u in (0, 1) (the inverse distribution function)."""
        from scipy import stats

        u = np.clip(np.asarray(u, dtype=float), 1e-12, 1.0 - 1e-12)
        if self.kind == "uniform":
            lo, hi = self.params
            return lo + (hi - lo) * u
        if self.kind == "normal":
            return stats.norm.ppf(u, loc=self.params[0], scale=self.params[1])
        if self.kind == "lognormal":
            return np.exp(stats.norm.ppf(u, loc=self.params[0], scale=self.params[1]))
        lo, mode, hi = self.params
        return stats.triang.ppf(u, (mode - lo) / (hi - lo), loc=lo, scale=hi - lo)

    def describe(self) -> dict[str, Any]:
        """The distribution for a JSON output: kind, parameters by name, nominal value."""
        names = {"uniform": ("min", "max"), "normal": ("mean", "sd"), "lognormal": ("mu_ln", "sigma_ln"),
                 "triangular": ("min", "mode", "max")}[self.kind]
        return {"distribution": self.kind, **dict(zip(names, self.params)), "nominal": self.nominal,
                "unit": unit_of(self.field.split("[")[0]), "spec": self.spec}


def _quantity(field: str, text: Any, unit: str, what: str) -> float:
    """A spec parameter: an SI number, or a string with a unit of the field's dimension."""
    if isinstance(text, bool) or not isinstance(text, (int, float, str)):
        raise ConfigError(f"uncertainty.{field}", text, f"{what} must be a number [{unit}] or a quantity "
                          f"with its unit")
    if isinstance(text, (int, float)):
        value = float(text)
    else:
        try:
            parsed = parse_quantity(text, unit)
        except UnitError as err:
            raise ConfigError(f"uncertainty.{field}", text, f"{what} {err}") from None
        if parsed is None:
            raise ConfigError(f"uncertainty.{field}", text, f"{what} must be a quantity in {unit} "
                              "(e.g. \"±20 %\" or \"5 N/um\")")
        value = parsed
    if not math.isfinite(value):
        raise ConfigError(f"uncertainty.{field}", text, f"{what} must be finite")
    return value


def parse_spec(field: str, spec: Any, nominal: float, positive: bool = True) -> Distribution:
    """The distribution of ``field`` (nominal value ``nominal``, SI) from its spec (module
    docstring). ``positive``: the field must stay > 0 (every stiffness, mass and length).

    Raises:
        ConfigError: a spec that is not one, or one that can give a non-physical value (a
            normal with mean - 4 sd <= 0: use a lognormal).
    """
    unit = unit_of(field.split("[")[0])
    name = f"uncertainty.{field}"
    shown = spec if isinstance(spec, str) else (json.dumps(dict(spec), sort_keys=True)
                                                if isinstance(spec, Mapping) else str(spec))
    if isinstance(spec, str):
        found = PLUS_MINUS.match(spec)
        if not found:
            raise ConfigError(name, spec, "must be \"±X %\", \"±X <unit>\" or a table { distribution = ... }")
        width = found.group(1).replace(" ", "")
        if width.endswith("%"):
            try:
                share = float(width[:-1]) / 100.0
            except ValueError:
                raise ConfigError(name, spec, "must be \"±X %\" with a number X") from None
            if not 0.0 < share < math.inf:
                raise ConfigError(name, spec, "must be \"±X %\" with X > 0")
            half = share * abs(nominal)
        else:
            half = _quantity(field, found.group(1), unit, "the half-width")
            if half <= 0.0:
                raise ConfigError(name, spec, "the half-width must be > 0")
        dist = Distribution(field, "uniform", (nominal - half, nominal + half), nominal, shown)
    elif isinstance(spec, Mapping):
        kind = spec.get("distribution")
        if kind not in DISTRIBUTIONS:
            raise ConfigError(f"{name}.distribution", kind, "must be one of " + ", ".join(map(repr, DISTRIBUTIONS)))
        keys = {"uniform": ("min", "max"), "normal": ("mean", "sd"),
                "lognormal": ("median", "sd_factor", "mean", "sd"), "triangular": ("min", "mode", "max")}[kind]
        for key in spec:
            if key != "distribution" and key not in keys:
                raise ConfigError(f"{name}.{key}", spec[key], f"is not a parameter of a {kind} distribution "
                                  f"(those are {', '.join(keys)})")

        def get(key: str, default: float | None = None, plain: bool = False) -> float:
            if key not in spec:
                if default is None:
                    raise ConfigError(f"{name}.{key}", None, f"missing: a {kind} distribution needs "
                                      + ", ".join(k for k in keys if k not in ("mean", "mode", "median")
                                                  or kind != "lognormal"))
                return default
            return (_quantity(field, spec[key], "-", key) if plain else _quantity(field, spec[key], unit, key))

        if kind == "uniform":
            lo, hi = get("min"), get("max")
            if not lo < hi:
                raise ConfigError(f"{name}.max", spec["max"], f"must exceed min = {spec['min']!r}")
            dist = Distribution(field, kind, (lo, hi), nominal, shown)
        elif kind == "normal":
            mean, sd = get("mean", nominal), get("sd")
            if sd <= 0.0:
                raise ConfigError(f"{name}.sd", spec["sd"], "must be > 0")
            dist = Distribution(field, kind, (mean, sd), nominal, shown)
        elif kind == "lognormal":
            if "sd_factor" in spec:
                median, factor = get("median", nominal), get("sd_factor", plain=True)
                if factor <= 1.0:
                    raise ConfigError(f"{name}.sd_factor", spec["sd_factor"], "must be > 1 (the geometric "
                                      "standard deviation: 1.2 for about ±20 %)")
                if median <= 0.0:
                    raise ConfigError(f"{name}.median", spec.get("median", median), "must be > 0")
                dist = Distribution(field, kind, (math.log(median), math.log(factor)), nominal, shown)
            else:
                mean, sd = get("mean", nominal), get("sd")
                if mean <= 0.0 or sd <= 0.0:
                    raise ConfigError(name, shown, "a lognormal needs mean > 0 and sd > 0 (or median and sd_factor)")
                s2 = math.log1p((sd / mean) ** 2)
                dist = Distribution(field, kind, (math.log(mean) - 0.5 * s2, math.sqrt(s2)), nominal, shown)
        else:
            lo, mode, hi = get("min"), get("mode", nominal), get("max")
            if not lo <= mode <= hi or not lo < hi:
                raise ConfigError(name, shown, "a triangular distribution needs min <= mode <= max, min < max")
            dist = Distribution(field, kind, (lo, mode, hi), nominal, shown)
    else:
        raise ConfigError(name, spec, "must be \"±X %\", \"±X <unit>\" or a table { distribution = ... }")
    if positive:
        if dist.kind == "normal" and dist.params[0] - NORMAL_SIGMAS * dist.params[1] <= 0.0:
            raise ConfigError(name, shown, f"a normal with mean - {NORMAL_SIGMAS:g} sd <= 0 gives non-physical "
                              f"values of a quantity that must be > 0: use a lognormal "
                              f"({{ distribution = \"lognormal\", mean = ..., sd = ... }})")
        if dist.kind in ("uniform", "triangular") and dist.params[0] <= 0.0:
            raise ConfigError(name, shown, "its lower end must be > 0 (the quantity must stay positive): "
                              "narrow it or use a lognormal")
    return dist


@dataclass(frozen=True)
class JointLognormal:
    """Correlated inputs (a calibrated machine's fitted parameters): ln x ~ N(mu, C) jointly.

    Attributes:
        fields: the inputs, in order; mu (D,) ln of their medians (SI); cov (D, D) the covariance
            of their logarithms; nominal (D,) the machine's values; spec as written (JSON text).
    """

    fields: tuple[str, ...]
    mu: tuple[float, ...]
    cov: tuple[tuple[float, ...], ...]
    nominal: tuple[float, ...]
    spec: str

    @property
    def field(self) -> str:
        """The group's name: what its Sobol' indices are reported under."""
        return "correlated(" + ", ".join(self.fields) + ")"

    @property
    def written(self) -> Any:
        """The group as the machine file writes it."""
        return json.loads(self.spec)

    def transform(self, u: np.ndarray) -> np.ndarray:
        """(M, D) values from (M, D) probabilities: correlated through the Cholesky factor of C."""
        from scipy import stats

        z = stats.norm.ppf(np.clip(np.asarray(u, dtype=float), 1e-12, 1.0 - 1e-12))
        return np.exp(np.asarray(self.mu) + z @ np.linalg.cholesky(np.asarray(self.cov)).T)

    def describe(self) -> dict[str, Any]:
        return {"distribution": "joint lognormal", "fields": list(self.fields), "mu_ln": list(self.mu),
                "cov_ln": [list(r) for r in self.cov], "nominal": list(self.nominal), "spec": self.spec}


def parse_joint(spec: Any, nominal: Mapping[str, float]) -> JointLognormal:
    """``correlated = { fields = [...], median = [...], cov_ln = [[...]] }`` of [uncertainty]:
    medians in the fields' units (default the machine's values), the covariance of ln x.

    Raises:
        ConfigError: fields not numeric fields of the machine, a covariance that is not a
            symmetric positive definite D x D matrix, a median <= 0.
    """
    name = "uncertainty.correlated"
    if not isinstance(spec, Mapping) or not isinstance(spec.get("fields"), list) or len(spec["fields"]) < 2:
        raise ConfigError(name, spec, "must be a table { fields = [two or more fields], median = [...], "
                          "cov_ln = [[...]] } (the covariance of their logarithms)")
    fields = tuple(str(f) for f in spec["fields"])
    for f in fields:
        if f not in nominal:
            raise ConfigError(f"{name}.fields", f, "names no numeric field of the machine")
    d = len(fields)
    medians = spec.get("median", [nominal[f] for f in fields])
    if not isinstance(medians, list) or len(medians) != d:
        raise ConfigError(f"{name}.median", medians, f"must be a list of {d} values, one per field")
    mu = []
    for f, m in zip(fields, medians):
        value = _quantity(f, m, unit_of(f.split("[")[0]), "the median")
        if value <= 0.0:
            raise ConfigError(f"{name}.median", m, "must be > 0 (a lognormal's median)")
        mu.append(math.log(value))
    cov = spec.get("cov_ln")
    try:
        c = np.array(cov, dtype=float)
        ok = c.shape == (d, d) and np.all(np.isfinite(c)) and np.allclose(c, c.T, rtol=1e-12, atol=0.0)
        if ok:
            np.linalg.cholesky(c)
    except (TypeError, ValueError, np.linalg.LinAlgError):
        ok = False
    if not ok:
        raise ConfigError(f"{name}.cov_ln", cov, f"must be a symmetric positive definite {d} x {d} matrix "
                          "(the covariance of the fields' logarithms)")
    return JointLognormal(fields, tuple(mu), tuple(tuple(map(float, r)) for r in c), tuple(nominal[f] for f in fields),
                          json.dumps(dict(spec), sort_keys=True))


def parse_assignment(text: str) -> tuple[str, str | dict[str, Any]]:
    """``FIELD=SPEC`` of ``--uncertain``: (field, spec), the spec as the machine file writes it
    (``±X %``, ``±X <unit>``, or an inline table ``{ distribution = "lognormal", sd_factor = 1.3 }``,
    read as TOML)."""
    field, sep, spec = text.partition("=")
    if not sep or not field.strip() or not spec.strip():
        raise ConfigError("uncertain", text, "must be FIELD=SPEC, e.g. \"nut.axial=±20 %\"")
    spec = spec.strip()
    if spec.startswith("{"):
        import tomllib

        try:
            return field.strip(), dict(tomllib.loads(f"spec = {spec}")["spec"])
        except tomllib.TOMLDecodeError as err:
            raise ConfigError(f"uncertainty.{field.strip()}", spec, f"is not a TOML inline table ({err})") from None
    return field.strip(), spec


def replace_fields(machine, values: Mapping[str, float]):
    """The machine with each resolved field ``section.key`` (or ``section.key[i]``) set to its SI
    value; a machine is frozen, so this is a new one."""
    sections: dict[str, dict[str, Any]] = {}
    for field, value in values.items():
        section, _, key = field.partition(".")
        name, index = (key.split("[")[0], int(key.split("[")[1].rstrip("]"))) if "[" in key else (key, None)
        current = sections.setdefault(section, {})
        if index is None:
            current[name] = float(value)
        else:
            vector = list(current.get(name, getattr(getattr(machine, section), name)))
            vector[index] = float(value)
            current[name] = tuple(vector)
    return replace(machine, **{s: replace(getattr(machine, s), **kv) for s, kv in sections.items()})


def columns(inputs: Sequence[Distribution | JointLognormal]) -> list[str]:
    """The fields of the inputs, one column each (a joint group's fields in its order)."""
    return [f for d in inputs for f in (d.fields if isinstance(d, JointLognormal) else (d.field,))]


def sample_values(inputs: Sequence[Distribution | JointLognormal], unit: np.ndarray) -> np.ndarray:
    """(M, columns) SI values of M samples from (M, columns) probabilities (a quasi-random design):
    each independent input through its inverse distribution function, a joint group jointly."""
    out, j = [], 0
    for d in inputs:
        if isinstance(d, JointLognormal):
            out.append(d.transform(unit[:, j:j + len(d.fields)]))
            j += len(d.fields)
        else:
            out.append(d.ppf(unit[:, j])[:, None])
            j += 1
    return np.hstack(out)
