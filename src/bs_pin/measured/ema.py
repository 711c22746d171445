"""Experimental modal analysis of measured FRFs: poles by sdypy-EMA's LSCF over model orders,
stable poles picked automatically from the stability diagram, modal constants by LSFD.

Automatic selection (no GUI): at every model order n the physical poles (0 < zeta < MAX_DAMPING,
inside the band) are compared with those of order n - 1; a pole is *stable* when one of order
n - 1 lies within FREQUENCY_TOL in frequency and DAMPING_TOL (relative) in damping. Stable poles
of all orders are grouped by frequency (a group: neighbours within FREQUENCY_TOL); a group that
is stable at no fewer than MIN_STABLE_SHARE of the orders is a mode, and its pole at the highest
order is the one kept. LSFD (with lower and upper residuals) then fits the modal constants of
every FRF to those poles, which gives the reconstructed FRFs and real (normal) mode shapes.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import BsPinError
from .measurements import FrfSet

FREQUENCY_TOL = 0.005  # relative frequency change between orders of a stable pole
DAMPING_TOL = 0.05  # relative damping change between orders of a stable pole
MAX_DAMPING = 0.2  # poles with more damping than this are not structural modes
MIN_STABLE_SHARE = 0.3  # a mode is stable at at least this share of the model orders
DEFAULT_ORDER = 40  # highest LSCF model order (pol_order_high)
MIN_ORDER = 6


class EmaError(BsPinError):
    """FRFs that cannot be analysed as asked (a band, an order, no stable pole)."""


@dataclass(frozen=True)
class OrderPoles:
    """The physical poles of one model order: frequencies [Hz], damping ratios, stability flags."""

    order: int
    frequencies_hz: np.ndarray
    damping: np.ndarray
    stable: np.ndarray


@dataclass(frozen=True)
class EmaResult:
    """Identified modes (ascending): frequencies [Hz], damping ratios, how many orders each was
    stable at; real mode shapes (responses x modes); the stability diagram; the measured and the
    reconstructed FRFs over the band."""

    frequencies_hz: np.ndarray
    damping: np.ndarray
    stable_count: np.ndarray
    shapes: np.ndarray
    constants: np.ndarray  # complex modal constants (responses x modes)
    orders: tuple[OrderPoles, ...]
    band_hz: tuple[float, float]
    measured: FrfSet
    reconstructed: np.ndarray  # (responses, frequency lines of the band)
    band_lines: np.ndarray  # indices of the band's frequency lines in measured.frequencies_hz

    def fit_error(self) -> np.ndarray:
        """Relative difference |H_rec - H| / |H| (RMS over the band) of every response."""
        h = self.measured.frf[:, self.band_lines]
        return np.sqrt(np.mean(np.abs(self.reconstructed - h) ** 2, axis=1) / np.mean(np.abs(h) ** 2, axis=1))


def _check_order(lower: float, upper: float, name: str) -> None:
    if not (math.isfinite(lower) and math.isfinite(upper) and 0.0 <= lower < upper):
        raise EmaError(f"{name} = [{lower!r}, {upper!r}]: must be two frequencies 0 <= lower < upper [Hz]")


DEFAULT_LOWER_HZ = 5.0  # [Hz] the default band's lower end (if the file's lines reach below it)


def band_of(frfs: FrfSet, band: Sequence[float] | None, name: str = "band") -> tuple[float, float, str | None]:
    """(lower, upper [Hz], a note or None): the band to analyse. None: the file's measured lines,
    from DEFAULT_LOWER_HZ up (an accelerance falls to zero towards 0 Hz, where a feed axis has no
    mode, and the poles' fit needs its lines off zero). A band partly outside the lines is
    clipped to them (the note says so); one wholly outside is refused."""
    f = frfs.frequencies_hz
    if band is None:
        return max(float(f[0]), min(DEFAULT_LOWER_HZ, float(f[-1]) / 2)), float(f[-1]), None
    lower, upper = (float(x) for x in band)
    _check_order(lower, upper, name)
    if upper <= f[0] or lower >= f[-1]:
        raise EmaError(f"{name} = [{lower:g}, {upper:g}] Hz: lies outside the measured lines "
                       f"[{f[0]:g}, {f[-1]:g}] Hz")
    lo, hi = max(lower, float(f[0])), min(upper, float(f[-1]))
    note = None if (lo, hi) == (lower, upper) else (
        f"{name} = [{lower:g}, {upper:g}] Hz clipped to the measured lines: [{lo:g}, {hi:g}] Hz")
    return lo, hi, note


def check_band(frfs: FrfSet, lower: float, upper: float, name: str = "band") -> tuple[float, float]:
    f = frfs.frequencies_hz
    _check_order(lower, upper, name)
    if upper > f[-1] or lower < f[0] and lower > 0.0 and f[0] > lower:
        raise EmaError(f"{name} = [{lower!r}, {upper!r}]: must lie within the measured lines "
                       f"[{f[0]:g}, {f[-1]:g}] Hz")
    if np.count_nonzero((f >= lower) & (f <= upper)) < 4 * MIN_ORDER:
        raise EmaError(f"{name} = [{lower!r}, {upper!r}]: holds too few measured lines to fit "
                       f"(at least {4 * MIN_ORDER})")
    return float(lower), float(upper)


def stability(model, lower: float, upper: float) -> tuple[OrderPoles, ...]:
    """The physical poles of every order and their stability against the order before."""
    orders = []
    previous_f = previous_z = np.empty(0)
    for k, (f_all, z_all) in enumerate(zip(model.pole_freq, model.pole_xi)):
        f_all, z_all = np.asarray(f_all, dtype=float), np.asarray(z_all, dtype=float)
        keep = np.isfinite(f_all) & (f_all > lower) & (f_all < upper) & (z_all > 0.0) & (z_all < MAX_DAMPING)
        f, z = f_all[keep], z_all[keep]
        stable = np.zeros(len(f), dtype=bool)
        for i in range(len(f)):
            if previous_f.size:
                j = int(np.argmin(np.abs(previous_f - f[i])))
                stable[i] = (abs(previous_f[j] - f[i]) <= FREQUENCY_TOL * f[i]
                             and abs(previous_z[j] - z[i]) <= DAMPING_TOL * z[i])
        orders.append(OrderPoles(2 * (k + 1), f, z, stable))
        previous_f, previous_z = f, z
    return tuple(orders)


def select_poles(orders: tuple[OrderPoles, ...]) -> list[tuple[int, float, float, int]]:
    """The automatically selected modes: (order index, frequency, damping, stable count) each."""
    stable = sorted((f, z, k) for k, o in enumerate(orders) for f, z, s in zip(o.frequencies_hz, o.damping, o.stable) if s)
    groups: list[list[tuple[float, float, int]]] = []
    for pole in stable:
        if groups and pole[0] - groups[-1][-1][0] <= FREQUENCY_TOL * pole[0]:
            groups[-1].append(pole)
        else:
            groups.append([pole])
    need = max(2, int(math.ceil(MIN_STABLE_SHARE * len(orders))))
    picked = []
    for g in groups:
        count = len({k for _, _, k in g})
        if count >= need:
            f, z, k = max(g, key=lambda p: p[2])  # the pole of the highest order
            picked.append((k, f, z, count))
    return picked


def identify(frfs: FrfSet, lower: float = 5.0, upper: float = 600.0, max_order: int = DEFAULT_ORDER) -> EmaResult:
    """The modes of the FRFs in [lower, upper] Hz (module docstring)."""
    from sdypy import EMA  # optional: the calibrate extra

    lower, upper = check_band(frfs, lower, upper)
    if isinstance(max_order, bool) or not isinstance(max_order, int) or max_order < MIN_ORDER:
        raise EmaError(f"max_order = {max_order!r}: must be an integer >= {MIN_ORDER}")
    # a little beyond the band, so that a mode at its edge is fitted with both its flanks
    f = frfs.frequencies_hz
    top = float(min(f[-1], upper * 1.1))
    model = EMA.Model(frf=frfs.frf, freq=f, lower=lower, upper=top, pol_order_high=max_order,
                      frf_form=frfs.form)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.get_poles(method="lscf", show_progress=False)
    orders = stability(model, lower, upper)
    picked = select_poles(orders)
    if not picked:
        raise EmaError(f"band = [{lower:g}, {upper:g}] Hz: no pole is stable over the model orders "
                       f"(up to {2 * max_order}); check the FRFs or widen the band")
    pole_ind = []
    for k, fk, _, _ in picked:
        freqs = np.asarray(model.pole_freq[k], dtype=float)
        xis = np.asarray(model.pole_xi[k], dtype=float)
        # the root of that order with this frequency and positive damping
        candidates = np.flatnonzero((xis > 0) & np.isfinite(freqs))
        j = int(candidates[np.argmin(np.abs(freqs[candidates] - fk))])
        pole_ind.append([k, j])  # all_poles[k] and pole_freq[k] list the roots in one order
    model.pole_ind = np.asarray(pole_ind, dtype=int)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reconstructed, constants = model.get_constants(method="lsfd", f_lower=lower, f_upper=upper)
        shapes = np.real(model.normal_mode())
    poles = np.array([model.all_poles[k][j] for k, j in pole_ind])
    wn = np.abs(poles)
    freqs = wn / (2 * np.pi)
    damping = -np.real(poles) / wn
    order = np.argsort(freqs)
    rec_all = np.asarray(reconstructed)  # sdypy-EMA reconstructs the lines below its upper (not the last one)
    lines = np.flatnonzero((f >= lower) & (f <= upper) & (np.arange(len(f)) < rec_all.shape[1]))
    rec = rec_all[:, lines]
    return EmaResult(freqs[order], damping[order], np.array([p[3] for p in picked])[order],
                     np.asarray(shapes)[:, order], np.asarray(constants)[:, order], orders, (lower, upper),
                     frfs, rec, lines)


def feed_mode_of(result: EmaResult, response: int) -> int:
    """The identified mode with the largest modal constant in FRF ``response`` (a table sensor
    along x: the feed mode, the axial mode that sensor sees)."""
    return int(np.argmax(np.abs(result.constants[response])))


__all__ = ["EmaError", "EmaResult", "OrderPoles", "identify", "stability", "select_poles", "feed_mode_of",
           "check_band", "band_of"]
