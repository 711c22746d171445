"""Dynamic stiffness of the feed axis: receptance at the table's centre of gravity vs frequency.

Beyond the paper (which gives static stiffness and natural frequencies only): with modal
damping ratio zeta on every mode, the collocated receptance of a unit force along a
direction e at the table's moving centre of gravity (generalised force g) is, by modal
superposition over the mass-normalised modes phi_j (phi^T M phi = 1, K phi_j = w_j^2 M phi_j),

    H(w) = X / F = sum_j (g . phi_j)^2 / (w_j^2 - w^2 + 2 i zeta w_j w)        [m/N]

and the dynamic stiffness is |F / X| = 1 / |H(w)| [N/m]. At w = 0 the sum over all modes is
exactly g^T K^-1 g = 1 / static stiffness, because K^-1 = Phi diag(1 / w_j^2) Phi^T.

The same response without modes, used as an independent check:

    H(w) = g^T (K - w^2 M + i w C)^-1 g,    C = M Phi diag(2 zeta w_j) Phi^T M   [N*s/m]

(C is the damping matrix whose modal projection Phi^T C Phi is diag(2 zeta w_j): the two
forms are the same function of w to rounding).

With the lowest modes only (the banded path, :func:`bs_pin.solvers.analysis.analyse_banded`, for a
finely refined screw) the modes not found are added as their static part, the residual
compliance r = g^T K^-1 g - sum_found (g . phi_j)^2 / w_j^2 >= 0 (the mode-acceleration
method): H(w) = sum_found ... + r, exact at w = 0 and, for the modes missing from the sum all
above w_max, within about (w_max / w_next)^2 r of the full sum below w_max.

A rigid-body (free) mode has w_j = 0: its term -(g.phi_j)^2 / w^2 is unbounded at w -> 0 and
the axis has no static stiffness along it, so a model with one is refused (ModelError).

Units: frequencies f [Hz], angular frequencies w = 2 pi f [rad/s], receptance [m/N], dynamic
stiffness [N/m]. Pure functions over arrays; the CLI (``cli_frf``) writes CSV and plots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .. import modal
from ..errors import BsPinError, ModelError
from ..modal import System
from ..model.layout import COMPONENTS, Layout
from .analysis import Analysis

DIRECTIONS = ("x", "y", "z")
DEFAULT_ZETA = 0.03  # typical modal damping of a ball-screw feed axis (2-5 %)
DEFAULT_POINTS = 400
F_MAX_OVER_HIGHEST_MODE = 1.2  # default grid reaches past the last resonance, so none is cut
F_MIN_BELOW_LOWEST_MODE = 10.0  # default grid starts a decade below the first resonance
PEAKS_REFINED = 3  # grid peaks refined to their true maximum (close peaks may swap order)
DENSE_MAX_SEGMENTS = 64  # the default path: a dense one up to here (~4 GB multibody), banded above (O(N))
REFINED_F_MAX_HZ = 1000.0  # a refined screw's default top of the grid [Hz] (at least 1.2 x its 10th mode)
BANDED_MODES_ABOVE = 1.5  # the banded path sums every mode below this x f_max, the rest as their static part


# ------------------------------------------------------------------------------ checks
def check_damping_ratio(zeta: float, name: str = "zeta") -> float:
    """Modal damping ratio, 0 < zeta < 1 (underdamped: a resonance exists to speak of)."""
    if not (isinstance(zeta, (int, float)) and math.isfinite(zeta) and 0.0 < zeta < 1.0):
        raise BsPinError(f"{name} = {zeta!r}: must be a damping ratio with 0 < zeta < 1 "
                         "(e.g. 0.03 for 3 % of critical)")
    return float(zeta)


def check_count(value: int, name: str, minimum: int, what: str = "") -> int:
    """An integer count >= ``minimum`` (a bool is not a count); ``what`` explains it."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise BsPinError(f"{name} = {value!r}: must be an integer >= {minimum}{what}")
    return value


def check_points(points: int, name: str = "points") -> int:
    """Number of frequency-grid points, at least 10 (fewer cannot resolve a resonance)."""
    return check_count(points, name, 10)


def check_f_max(f_max_hz: float, name: str = "f_max_hz") -> float:
    """Upper end of the frequency grid [Hz], finite and > 0."""
    if not (isinstance(f_max_hz, (int, float)) and math.isfinite(f_max_hz) and f_max_hz > 0.0):
        raise BsPinError(f"{name} = {f_max_hz!r}: must be a finite frequency > 0 [Hz]")
    return float(f_max_hz)


def check_elastic(modes: modal.Modes) -> None:
    """Refuse a model with a rigid-body mode: its receptance is unbounded at w -> 0."""
    rigid = np.flatnonzero(modes.rigid)
    if rigid.size:
        numbers = ", ".join(f"#{j + 1}" for j in rigid)
        raise ModelError(f"the model has {rigid.size} rigid-body (0 Hz) mode(s) ({numbers}): "
                         "a free direction has no finite receptance or dynamic stiffness; "
                         "ground it with a spring first")


def _omega(frequencies_hz: np.ndarray) -> np.ndarray:
    return 2.0 * np.pi * np.asarray(frequencies_hz, dtype=float)


# -------------------------------------------------------------------------- load vectors
def table_load_vector(system: System, layout: Layout, direction: str) -> np.ndarray:
    """Generalised force of a unit force along ``direction`` at the layout's load point.

    The load point P (the table's moving centre of gravity) is a material point of body B with
    reference point c. P moves by u_P = u + theta x r, r = P - c, so the virtual work of a
    force e is e . u + theta . (r x e): the force enters B's translations as e and its
    rotations as the moment r x e. For the table, P is c itself, so r = 0 and the y load is a
    unit entry on ("table", "y"). Entries are placed by the system's (body, component) labels,
    so any coordinate ordering (lumped or multibody) is served.
    """
    if direction not in DIRECTIONS:
        raise BsPinError(f"direction = {direction!r}: must be one of {', '.join(DIRECTIONS)}")
    body = layout.body(layout.load.body)
    e = np.zeros(3)
    e[DIRECTIONS.index(direction)] = 1.0
    r = np.asarray(layout.load.point_world, dtype=float) - np.asarray(body.reference_world)
    wrench = np.concatenate([e, np.cross(r, e)])
    index = {label: i for i, label in enumerate(system.labels)}
    g = np.zeros(len(system.labels))
    for component, value in zip(COMPONENTS, wrench):
        g[index[(body.name, component)]] = value
    return g


# ----------------------------------------------------------------------------- responses
def modal_receptance(modes: modal.Modes, load: np.ndarray, frequencies_hz: np.ndarray,
                     zeta: float, residual: float = 0.0) -> np.ndarray:
    """H(f) = sum_j (g . phi_j)^2 / (w_j^2 - w^2 + 2 i zeta w_j w) + ``residual`` [m/N],
    complex, one per f (``residual``: the static compliance of the modes not in ``modes``)."""
    check_elastic(modes)
    check_damping_ratio(zeta)
    participation_squared = (np.asarray(load) @ modes.shapes) ** 2  # (g . phi_j)^2 [1/kg]
    w_j = _omega(modes.frequencies_hz)[None, :]
    w = _omega(frequencies_hz)[:, None]
    return (participation_squared / (w_j**2 - w**2 + 2j * zeta * w_j * w)).sum(axis=1) + residual


def residual_compliance(modes: modal.Modes, load: np.ndarray, compliance: float) -> float:
    """[m/N] r = g^T K^-1 g - sum_j (g . phi_j)^2 / w_j^2: the static compliance along g of the
    modes not in ``modes`` (0 for a complete set, to rounding; never below 0)."""
    check_elastic(modes)
    found = float(np.sum((np.asarray(load) @ modes.shapes) ** 2 / _omega(modes.frequencies_hz) ** 2))
    return max(compliance - found, 0.0)


def modal_damping_matrix(mass: np.ndarray, modes: modal.Modes, zeta: float) -> np.ndarray:
    """C = M Phi diag(2 zeta w_j) Phi^T M [N*s/m]: Phi^T C Phi = diag(2 zeta w_j) as Phi^T M Phi = E."""
    check_elastic(modes)
    check_damping_ratio(zeta)
    m_phi = mass @ modes.shapes
    return m_phi @ np.diag(2.0 * zeta * _omega(modes.frequencies_hz)) @ m_phi.T


def direct_receptance(mass: np.ndarray, stiffness: np.ndarray, load: np.ndarray,
                      frequencies_hz: np.ndarray, zeta: float,
                      modes: modal.Modes | None = None) -> np.ndarray:
    """H(f) = g^T (K - w^2 M + i w C)^-1 g [m/N] by a linear solve at every frequency.

    Independent of the modal sum except for C, which needs the modes to be modal damping.
    """
    modes = modes if modes is not None else modal.solve_modes(mass, stiffness)
    damping = modal_damping_matrix(mass, modes, zeta)
    g = np.asarray(load, dtype=complex)
    out = np.empty(len(np.atleast_1d(frequencies_hz)), dtype=complex)
    for i, w in enumerate(_omega(np.atleast_1d(frequencies_hz))):
        out[i] = g @ np.linalg.solve(stiffness - w**2 * mass + 1j * w * damping, g)
    return out


def dominant_mode(modes: modal.Modes, load: np.ndarray, frequency_hz: float, zeta: float) -> int:
    """Index of the mode whose term of the modal sum is largest in magnitude at ``frequency_hz``."""
    check_elastic(modes)
    w_j, w = _omega(modes.frequencies_hz), 2.0 * math.pi * frequency_hz
    terms = (np.asarray(load) @ modes.shapes) ** 2 / np.abs(w_j**2 - w**2 + 2j * zeta * w_j * w)
    return int(np.argmax(terms))


# ---------------------------------------------------------------------- grid and minimum
def default_f_max_hz(modes: modal.Modes) -> float:
    """[Hz] a little past the highest natural frequency, so every resonance is on the grid."""
    return F_MAX_OVER_HIGHEST_MODE * float(modes.frequencies_hz.max())


def resonance_frequencies_hz(modes: modal.Modes, zeta: float) -> np.ndarray:
    """Each f_j and, when 2 zeta^2 < 1, f_j sqrt(1 - 2 zeta^2) [Hz].

    The latter is where an isolated mode's |H| peaks (d|H|/dw = 0 of 1/|w_j^2 - w^2 + 2i zeta w_j w|),
    so a grid holding both cannot step over a peak however coarse it is elsewhere.
    """
    f = modes.frequencies_hz
    if 2.0 * zeta**2 < 1.0:
        f = np.concatenate([f, f * math.sqrt(1.0 - 2.0 * zeta**2)])
    return f


def frequency_grid(modes: modal.Modes, zeta: float, f_max_hz: float | None = None,
                   points: int = DEFAULT_POINTS) -> np.ndarray:
    """Log-spaced [Hz] from a decade below the first mode to f_max, plus the resonance points.

    Sorted, unique, all in (0, f_max]. ``points`` counts the log-spaced part only.
    """
    check_elastic(modes)
    f_max_hz = default_f_max_hz(modes) if f_max_hz is None else check_f_max(f_max_hz)
    check_points(points)
    f_min_hz = min(float(modes.frequencies_hz.min()), f_max_hz) / F_MIN_BELOW_LOWEST_MODE
    resonances = resonance_frequencies_hz(modes, zeta)
    grid = np.concatenate([np.geomspace(f_min_hz, f_max_hz, points),
                           resonances[(resonances >= f_min_hz) & (resonances <= f_max_hz)]])
    return np.unique(grid)


def minimum_dynamic_stiffness(modes: modal.Modes, load: np.ndarray, zeta: float,
                              frequencies_hz: np.ndarray, residual: float = 0.0) -> tuple[float, float]:
    """(min over f of |F/X| [N/m], the f where it is [Hz]) over the grid's range.

    The grid's best few local peaks of |H| are refined by a bounded scalar search between
    their neighbours, so the minimum does not depend on the grid spacing.
    """
    f = np.asarray(frequencies_hz, dtype=float)
    magnitude = np.abs(modal_receptance(modes, load, f, zeta, residual))

    def negative_magnitude(fi: float) -> float:
        return -float(np.abs(modal_receptance(modes, load, np.array([fi]), zeta, residual))[0])

    interior = np.r_[False, (magnitude[1:-1] >= magnitude[:-2]) & (magnitude[1:-1] >= magnitude[2:]), False]
    candidates = np.flatnonzero(interior)
    candidates = candidates[np.argsort(-magnitude[candidates])][:PEAKS_REFINED]
    best_f, best_h = float(f[np.argmax(magnitude)]), float(magnitude.max())
    for i in candidates:
        found = scipy.optimize.minimize_scalar(negative_magnitude, bounds=(f[i - 1], f[i + 1]),
                                               method="bounded", options={"xatol": 1e-9 * f[i]})
        if -found.fun > best_h:
            best_f, best_h = float(found.x), -float(found.fun)
    return 1.0 / best_h, best_f


# ------------------------------------------------------------------- the model to respond
def default_path(segments: int, dense: str = "multibody") -> str:
    """The path of a response: ``dense`` (every mode) up to DENSE_MAX_SEGMENTS screw bodies,
    ``"banded"`` (the lowest modes and the static residual, O(N)) above."""
    return "banded" if segments > DENSE_MAX_SEGMENTS else dense


def response_analysis(layout: Layout, path: str, f_max_hz: float | None = None) -> tuple[Analysis, float | None]:
    """The analysis a frequency response of ``layout`` needs on ``path`` and the top of its grid
    [Hz] (None: :func:`default_f_max_hz`, the three-block screw's default).

    A refined screw's highest modes are its discretisation's (tens of kHz at N = 32), not the
    axis': its grid stops at REFINED_F_MAX_HZ, or 1.2 x its 10th mode if that is higher. On the
    banded path every mode below BANDED_MODES_ABOVE x the top is computed."""
    from .analysis import analyse, analyse_banded

    if path == "banded":
        result = analyse_banded(layout, below_hz=BANDED_MODES_ABOVE * (f_max_hz or REFINED_F_MAX_HZ))
    else:
        result = analyse(layout, path)
    if f_max_hz is None and layout.segments > 3:
        tenth = float(result.modes.frequencies_hz[min(9, len(result.modes.frequencies_hz) - 1)])
        f_max_hz = max(REFINED_F_MAX_HZ, 1.2 * tenth)
        if path == "banded" and f_max_hz > REFINED_F_MAX_HZ:  # every mode up to 1.5 x that top too
            result = analyse_banded(layout, below_hz=BANDED_MODES_ABOVE * f_max_hz)
    return result, f_max_hz


# ------------------------------------------------------------------------ one direction
@dataclass(frozen=True)
class FrequencyResponse:
    """Collocated receptance along one direction at the table's centre of gravity.

    Attributes:
        direction: "x", "y" or "z".
        zeta: modal damping ratio.
        frequencies_hz: [Hz] the grid.
        receptance_m_per_n: [m/N] complex H at each grid frequency.
        static_stiffness_in_direction_n_per_m: [N/m] 1 / (g^T K^-1 g) by a static solve.
        receptance_at_zero_m_per_n: [m/N] the modal sum at w = 0 (equals 1 / static stiffness
            for a complete set of modes; without the residual for the lowest modes only, so
            that the check shows the share of the compliance the modes found miss).
        residual_m_per_n: [m/N] the static compliance of the modes not computed, added to H
            (0 for a complete set).
        modes_in_sum: the number of modes in the modal sum.
        min_dynamic_stiffness_n_per_m: [N/m] min over the grid's range of 1 / |H|.
        min_frequency_hz: [Hz] where that minimum is.
    """

    direction: str
    zeta: float
    frequencies_hz: np.ndarray
    receptance_m_per_n: np.ndarray
    static_stiffness_in_direction_n_per_m: float
    receptance_at_zero_m_per_n: float
    min_dynamic_stiffness_n_per_m: float
    min_frequency_hz: float
    residual_m_per_n: float = 0.0
    modes_in_sum: int = 0

    @property
    def dynamic_stiffness_n_per_m(self) -> np.ndarray:
        """[N/m] |F/X| = 1 / |H| at each grid frequency."""
        return 1.0 / np.abs(self.receptance_m_per_n)

    @property
    def static_check_relative_difference(self) -> float:
        """|H(0)| * static stiffness - 1 of the modal sum: zero to rounding when it is complete,
        the share of the static compliance in the modes not computed otherwise."""
        return abs(self.receptance_at_zero_m_per_n * self.static_stiffness_in_direction_n_per_m - 1.0)


def frequency_response(analysis: Analysis, layout: Layout, direction: str = "x",
                       zeta: float = DEFAULT_ZETA, f_max_hz: float | None = None,
                       points: int = DEFAULT_POINTS,
                       frequencies_hz: np.ndarray | None = None) -> FrequencyResponse:
    """The receptance along ``direction`` of an analysed layout, its static check and minimum.

    ``frequencies_hz`` overrides the grid (e.g. to share one grid between directions).
    """
    check_damping_ratio(zeta)
    modes, system = analysis.modes, analysis.system
    load = table_load_vector(system, layout, direction)
    f = frequency_grid(modes, zeta, f_max_hz, points) if frequencies_hz is None else frequencies_hz
    stiffness = modal.static_stiffness(system.stiffness, load)  # sparse K on the banded path: O(N)
    residual = 0.0 if analysis.complete else residual_compliance(modes, load, 1.0 / stiffness)
    h = modal_receptance(modes, load, f, zeta, residual)
    h_zero = float(modal_receptance(modes, load, np.array([0.0]), zeta)[0].real)
    k_min, f_min = minimum_dynamic_stiffness(modes, load, zeta, f, residual)
    return FrequencyResponse(direction, zeta, np.asarray(f, dtype=float), h, stiffness, h_zero, k_min, f_min,
                             residual, len(modes.frequencies_hz))
