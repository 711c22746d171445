"""Explicit rules that decide the paper's findings from computed curves (no hand-set answers)."""

from __future__ import annotations

import numpy as np


def has_interior_minimum(y: np.ndarray) -> bool:
    """U-shaped: the minimum is at neither end and the curve falls to it, then rises."""
    y = np.asarray(y, dtype=float)
    i = int(np.argmin(y))
    if i == 0 or i == len(y) - 1:
        return False
    return bool(np.all(np.diff(y[: i + 1]) < 0) and np.all(np.diff(y[i:]) > 0))


def strictly_decreasing(y: np.ndarray) -> bool:
    """Every step lower than the one before."""
    return bool(np.all(np.diff(np.asarray(y, dtype=float)) < 0))


def everywhere_greater(a: np.ndarray, b: np.ndarray) -> bool:
    """a > b at every point."""
    return bool(np.all(np.asarray(a) > np.asarray(b)))
