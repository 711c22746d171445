"""How much memory a computation may take, and what the dense paths need (no Pinocchio here).

One place for the limit: ``BS_PIN_MEMORY_LIMIT`` (bytes, or with a unit: ``"2 GB"``) if set,
else ``MemAvailable`` of /proc/meminfo. The dense paths are refused before they start when their
estimate exceeds it (``analysis.check_memory``, ``engines.multibody.check_data_memory``).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from ..errors import ModelError

MEMORY_LIMIT_VARIABLE = "BS_PIN_MEMORY_LIMIT"  # environment: the memory [bytes] a model may take
# [B] peak memory of building a Pinocchio Data, per nv^3: measured in engines/multibody.py
# (estimated_memory_bytes: 65-67 B for nv = 102..360)
DATA_BYTES_PER_NV3 = 66
DENSE_ARRAYS = 8  # nv x nv arrays a dense path holds at once (M, K, shapes, LAPACK's work)


def memory_text(n_bytes: float) -> str:
    """A memory size for a message: ``"1.6 GB"``, ``"73 MB"``."""
    return f"{n_bytes / 1e9:.3g} GB" if n_bytes >= 1e9 else f"{n_bytes / 1e6:.3g} MB"


def pinocchio_data_bytes(nv: int) -> int:
    """[B] the peak memory of building a Pinocchio ``Data`` of nv coordinates: 66 nv^3."""
    return int(DATA_BYTES_PER_NV3 * int(nv) ** 3)


def dense_memory_bytes(nv: int, path: str = "multibody") -> float:
    """[B] what a dense path needs for a model of nv coordinates: DENSE_ARRAYS nv x nv arrays,
    and Pinocchio's Data on the multibody path."""
    return DENSE_ARRAYS * 8.0 * nv**2 + (pinocchio_data_bytes(nv) if path == "multibody" else 0.0)


def _limit_from(text: str) -> int:
    try:
        value = float(text)
    except ValueError:
        from ..model.units import parse_quantity_bytes

        try:
            value = parse_quantity_bytes(text)
        except ValueError:
            value = float("nan")
    if not value >= 0 or math.isinf(value):
        raise ModelError(f"{MEMORY_LIMIT_VARIABLE} = {text!r}: must be a number of bytes >= 0 (e.g. 8e9, "
                         "or with a unit: '8 GB')")
    return int(value)


def available_memory_bytes() -> tuple[int | None, str]:
    """([B] the memory a model may take, where that figure comes from): ``BS_PIN_MEMORY_LIMIT``
    if set, else ``MemAvailable`` of /proc/meminfo, else (None, "unknown"). The source is
    ``"BS_PIN_MEMORY_LIMIT"``, ``"MemAvailable"`` or ``"unknown"``."""
    text = os.environ.get(MEMORY_LIMIT_VARIABLE)
    if text is not None:
        return _limit_from(text), MEMORY_LIMIT_VARIABLE
    try:
        for line in Path("/proc/meminfo").read_text(encoding="ascii").splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024, "MemAvailable"
    except (OSError, ValueError, IndexError):
        pass
    return None, "unknown"
