"""Quantities with units in machine files, and engineering units for people to read.

A machine value may be a plain number (SI, as it always was) or a string with units, e.g.
``"800 N/um"``, ``"34 mm"``, ``"1.2e4 N*m/rad"``, ``"3.2 kN"``, parsed by pint and converted to
SI after its dimension is checked. pint is imported (and its registry built, ~0.15 s) only when
a string with units is met.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import Any

from ..errors import ArgumentError

# the SI unit of each kind of machine value, as the schema names it, and what it measures
KINDS: dict[str, str] = {
    "m": "a length", "kg": "a mass", "N/m": "a stiffness", "N*m/rad": "a rotational stiffness",
    "Pa": "a modulus (a pressure)", "kg/m^3": "a density", "kg*m^2": "an inertia", "N": "a force",
    "rad": "an angle", "-": "a pure number", "Hz": "a frequency",
}

# how people read each kind (catalogue units): (unit text, SI per unit)
ENGINEERING: dict[str, tuple[str, float]] = {
    "m": ("mm", 1e-3), "kg": ("kg", 1.0), "N/m": ("N/um", 1e6), "N*m/rad": ("kN*m/rad", 1e3),
    "Pa": ("GPa", 1e9), "kg/m^3": ("kg/m^3", 1.0), "kg*m^2": ("kg*cm^2", 1e-4), "N": ("kN", 1e3),
    "rad": ("deg", math.pi / 180.0), "-": ("", 1.0), "Hz": ("Hz", 1.0),
}


class UnitError(ValueError):
    """A string that is a quantity of the wrong dimension (``str(err)`` says which)."""


@lru_cache(maxsize=1)
def _registry() -> Any:
    import pint

    return pint.UnitRegistry()


def parse_quantity(text: str, unit: str) -> float | None:
    """``text`` (e.g. ``"800 N/um"``) in the SI unit ``unit`` (a key of :data:`KINDS`); None if
    ``text`` is not a quantity at all (no number, unknown unit); :class:`UnitError` if it is one
    of another dimension. A number without a unit is not accepted as a string."""
    if not re.match(r"^\s*[-+]?(\d|\.\d)", text):
        return None  # a quantity starts with its number
    registry = _registry()
    try:
        quantity = registry.Quantity(text.strip().replace("µ", "u").replace("μ", "u"))
    except Exception:  # noqa: BLE001 - pint's parser raises anything (even AssertionError) on junk
        return None
    if not isinstance(quantity, registry.Quantity) or not isinstance(quantity.magnitude, (int, float)):
        return None
    if quantity.dimensionless and unit not in ("rad", "-") and quantity.unitless:
        return None  # "300": give a unit, or write the plain number
    target = registry.Quantity(1.0, "dimensionless" if unit == "-" else unit)
    if quantity.dimensionality != target.dimensionality:
        raise UnitError(f"is {_kind_of(quantity)}, not {KINDS.get(unit, unit)} [{unit}]")
    value = float(quantity.to(target.units).magnitude)
    return float(f"{value:.15g}") if math.isfinite(value) else value  # no 7849.999999999999


def _kind_of(quantity: Any) -> str:
    registry = _registry()
    for unit, kind in KINDS.items():
        if unit != "-" and quantity.dimensionality == registry.Quantity(1.0, unit).dimensionality:
            return kind
    return f"a quantity of {quantity.dimensionality}"


def engineering(value: float, unit: str) -> str:
    """An SI value as people read it, e.g. 8e8 [N/m] -> ``"800 N/um"``, 0.034 [m] -> ``"34 mm"``."""
    shown, per = ENGINEERING.get(unit, (unit, 1.0))
    if unit == "m" and abs(value) >= 1.0:
        shown, per = "m", 1.0  # a span of 3.2 m, not 3200 mm
    return f"{value / per:.4g} {shown}".rstrip()


def parse_quantity_bytes(text: str) -> float:
    """A memory size [bytes] from ``"2 GB"``, ``"512 MiB"`` or a plain number of bytes;
    ValueError for anything else."""
    try:
        value = float(text)
    except ValueError:
        try:
            value = float(_registry().Quantity(text.strip()).to("byte").magnitude)
        except Exception:  # noqa: BLE001 - pint raises anything on junk
            raise ArgumentError(f"{text!r} is not a memory size (bytes, or e.g. '2 GB')",
                                "text", text, "a memory size: bytes, or with a unit ('2 GB')") from None
    if not math.isfinite(value) or value <= 0:
        raise ArgumentError(f"{text!r} is not a positive memory size", "text", text, "a positive memory size")
    return value
