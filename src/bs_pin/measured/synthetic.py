"""Synthetic measurements of a model: what a modal test of a known axis would record.

For testing and for the worked example: a "true" machine (stiffnesses offset from the catalogue
ones) is measured at chosen configurations, giving modal-table rows (the lowest modes with
relative frequency noise), mode shapes at sensors, and FRFs (accelerance, modal damping, complex
noise) as a UFF 58 file would hold them. Pure functions; seeded noise (reproducible).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .. import modal
from ..solvers.analysis import lumped_system
from ..model.machine import Machine
from .measurements import Configuration, FrfSet, MeasuredMode, Sensor
from .calibration import layout_of, sensor_matrix

DEFAULT_SENSORS = (  # table corners and centre, and the screw near its middle
    Sensor("T0x", 1, "table", (0.0, 0.0, 0.06), "x"),
    Sensor("T1z", 2, "table", (0.4, 0.3, 0.06), "z"),
    Sensor("T2z", 3, "table", (-0.4, 0.3, 0.06), "z"),
    Sensor("T3z", 4, "table", (0.4, -0.3, 0.06), "z"),
    Sensor("T1y", 5, "table", (0.4, 0.3, 0.06), "y"),
    Sensor("T2y", 6, "table", (-0.4, -0.3, 0.06), "y"),
    Sensor("S1y", 7, "screw", (0.1, 0.0, 0.0), "y"),
    Sensor("S1z", 8, "screw", (0.1, 0.0, 0.0), "z"),
    Sensor("S2y", 9, "screw", (1.4, 0.0, 0.0), "y"),
    Sensor("S2z", 10, "screw", (1.4, 0.0, 0.0), "z"),
)


def true_modes(machine: Machine, config: Configuration,
               segments: int = 3) -> tuple[np.ndarray, np.ndarray, int, np.ndarray, object]:
    """(frequencies [Hz], mass-normalised shapes in the basis of ``modal.canonical_shapes``, feed
    index, load vector, layout) of one configuration (``segments`` > 3: a refined screw, for data with a model-form error)."""
    layout = layout_of(machine, config, segments)
    system = lumped_system(layout)
    modes = modal.solve_modes(system.mass, system.stiffness)
    # a measured shape has no sign and a repeated pair no preferred basis: fix both, so that the
    # data written are the same on every CPU (LAPACK's choice of either depends on its kernels)
    shapes = modal.canonical_shapes(modes.frequencies_hz, modes.shapes, system.mass)
    return modes.frequencies_hz, shapes, modal.feed_mode_index(modes, system.load), system.load, layout


def synthetic_modes(machine: Machine, configurations: Sequence[Configuration], count: int = 6,
                    noise: float = 0.0, seed: int = 0, damping_ratio: float | None = 0.02,
                    label_feed: bool = True, segments: int = 3) -> tuple[MeasuredMode, ...]:
    """The ``count`` lowest modes of each configuration as modal-table rows; each frequency times
    (1 + noise * N(0, 1)); the feed mode labelled ``feed`` when it is among them."""
    rng = np.random.default_rng(seed)
    rows = []
    for config in configurations:
        hz, _, feed, _, _ = true_modes(machine, config, segments)
        for j in range(count):
            f = float(hz[j] * (1.0 + noise * rng.standard_normal()))
            rows.append(MeasuredMode(config, "feed" if label_feed and j == feed else "", f, damping_ratio))
    return tuple(rows)


def synthetic_shapes(machine: Machine, rows: Sequence[MeasuredMode], sensors: Sequence[Sensor],
                     noise: float = 0.0, seed: int = 0, segments: int = 3) -> list[tuple[MeasuredMode, np.ndarray]]:
    """Each row's true mode shape at the sensors (the mode nearest its frequency), plus noise
    relative to the shape's largest value."""
    from scipy.optimize import linear_sum_assignment

    rng = np.random.default_rng(seed)
    out: dict[int, np.ndarray] = {}
    configs = list(dict.fromkeys(r.configuration for r in rows))
    for config in configs:
        mine = [i for i, r in enumerate(rows) if r.configuration == config]
        hz, shapes, _, _, layout = true_modes(machine, config, segments)
        # each row its own mode, the nearest in frequency (a repeated pair gets both members)
        cost = np.abs(hz[None, :] - np.array([rows[i].frequency_hz for i in mine])[:, None])
        _, modes = linear_sum_assignment(cost)
        at = sensor_matrix(layout, sensors) @ shapes
        for i, j in zip(mine, modes):
            values = at[:, j]
            out[i] = values + noise * np.max(np.abs(values)) * rng.standard_normal(len(values))
    return [(row, out[i]) for i, row in enumerate(rows)]


def synthetic_frfs(machine: Machine, config: Configuration, sensors: Sequence[Sensor],
                   frequencies_hz: np.ndarray, damping_ratio: float = 0.02, noise: float = 0.0,
                   seed: int = 0, reference: Sensor | None = None, segments: int = 3) -> FrfSet:
    """Accelerance A(w) = -w^2 sum_j (c . phi_j)(g . phi_j) / (w_j^2 - w^2 + 2 i zeta w_j w) of a
    unit force at the ``reference`` sensor's point along its direction (default: the first
    sensor) to every sensor c; complex noise relative to each FRF's peak."""
    rng = np.random.default_rng(seed)
    hz, shapes, _, _, layout = true_modes(machine, config, segments)
    ref = reference or sensors[0]
    load = sensor_matrix(layout, [ref])[0]
    c = sensor_matrix(layout, sensors)
    w = 2.0 * math.pi * np.asarray(frequencies_hz, dtype=float)
    wj = 2.0 * math.pi * hz
    participation = load @ shapes  # (modes,)
    at_sensors = c @ shapes  # (sensors, modes)
    denominator = wj[None, :] ** 2 - w[:, None] ** 2 + 2j * damping_ratio * wj[None, :] * w[:, None]
    frf = np.einsum("sm,m,fm->sf", at_sensors, participation, 1.0 / denominator) * (-(w ** 2))[None, :]
    if noise:
        peak = np.max(np.abs(frf), axis=1, keepdims=True)
        frf = frf + noise * peak * (rng.standard_normal(frf.shape) + 1j * rng.standard_normal(frf.shape)) / math.sqrt(2)
    return FrfSet(np.asarray(frequencies_hz, dtype=float), frf, tuple((s.node, s.direction) for s in sensors),
                  (ref.node, ref.direction), "accelerance")


__all__ = ["DEFAULT_SENSORS", "true_modes", "synthetic_modes", "synthetic_shapes", "synthetic_frfs"]
