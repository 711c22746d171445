"""Model updating: fit joint stiffnesses to measured natural frequencies, with honest statistics.

The forward model is the lumped path (exact to 1e-12 against the multibody one). Every fittable
parameter p is a spring stiffness of the machine (or a screw modulus of the three-block screw),
and each enters K linearly and M not at all: K(p) = K_rest + sum_i p_i K_i, where K_i = dK/dp_i
is assembled by the lumped engine from the layout's springs with their stiffness vectors
replaced by dk/dp_i (zero for the springs p_i does not act on). dk/dp_i is read off two layouts,
(k(p_i) - k(p_i = 0)) / p_i, exact because every spring stiffness is proportional to the
parameters it comes from. So per configuration M, K_rest and the K_i are built once, and every
model evaluation is one generalised eigenproblem.

Eigenvalue sensitivities are analytic (mass-normalised phi, phi^T M phi = 1):

    d lambda_j / d p_i = phi_j^T (dK/dp_i - lambda_j dM/dp_i) phi_j        (dM/dp_i = 0 here)

and for a cluster of repeated eigenvalues (the axisymmetric screw's y/z bending pairs) the
derivative of the cluster's mean (the trace of the projected matrix / its size), which is
smooth where the individual ones are not.

The fit: relative frequency residuals r = f_model / f_measured - 1 over every paired measured
mode of every configuration, in log-parameters theta = ln p (scipy.optimize.least_squares,
trust-region reflective, bounds a factor around the initial values), from the initial values
and from Latin-hypercube starts inside the bounds; the pairing is redone after each fit until
it no longer changes. Statistics at the best fit (Gauss-Newton, residuals independent with one
variance): s^2 = |r|^2 / (n - p), Cov(theta) = s^2 (J^T J)^-1, 95 % intervals
theta +- t(0.975, n - p) sqrt(Cov_ii), mapped to p by exp (so they are factors, asymmetric in p).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg

from .. import modal
from ..solvers.analysis import lumped_system
from ..engines import lumped
from ..errors import BsPinError
from ..model.layout import (
    GROUND,
    Layout,
    Workpiece,
    build_layout,
    check_stroke,
    check_workpiece,
)
from ..model.machine import Machine, machine_from_dict, machine_to_dict
from .measurements import Configuration, MeasuredMode, Sensor, Shapes
from ..studies.validation import mac_matrix

PARAMETERS: dict[str, str] = {  # name -> unit; every one a stiffness the springs are proportional to
    "bearing.axial": "N/m", "bearing.radial": "N/m", "bearing.tilt": "N*m/rad",
    "nut.axial": "N/m", "nut.radial": "N/m", "nut.tilt": "N*m/rad", "nut.torsion": "N*m/rad",
    "coupling.torsion": "N*m/rad", "guides.normal": "N/m", "guides.lateral": "N/m",
    "screw.youngs_modulus": "Pa", "screw.shear_modulus": "Pa",
}
DEFAULT_FIT = ("bearing.axial", "bearing.radial", "bearing.tilt", "nut.axial", "nut.radial", "nut.tilt",
               "coupling.torsion", "guides.normal", "guides.lateral")
DEFAULT_BOUNDS = (0.1, 10.0)  # fitted values stay within these factors of the initial ones
DEFAULT_STARTS = 8  # the initial values plus 7 Latin-hypercube starts
START_SPREAD = 4.0  # the starts lie within this factor of the initial values
MAX_PAIRING_ROUNDS = 10
DEGENERATE_RTOL = 1e-7  # eigenvalues this close (relative) form one cluster
WIDE_INTERVAL = 2.0  # an interval hi / lo wider than this: not identifiable
CORRELATION_LIMIT = 0.95  # |r| beyond this with another parameter: not separately identifiable
CORRELATION_FLAG = 0.8  # |r| beyond this: flagged as strongly correlated
CONFIDENCE = 0.95
CANDIDATE_WORKPIECE_SHARE = 0.2  # a suggested workpiece: this share of the table mass
SUGGESTED_MODES = 6  # a suggested measurement: this many lowest modes of the configuration

PHYSICS = {  # what a pair's determined combination is, in words, and why it is one
    frozenset(("bearing.axial", "nut.axial")): "bearing.axial and nut.axial in series (the axial load "
                                               "path table -> nut -> screw -> bearings)",
    frozenset(("bearing.axial", "screw.youngs_modulus")): "bearing.axial and the screw's EA in series",
    frozenset(("nut.axial", "screw.youngs_modulus")): "nut.axial and the screw's EA in series",
    frozenset(("bearing.radial", "bearing.tilt")): "the bearings' radial and tilt stiffness together "
                                                  "(both hold the screw ends in bending)",
    frozenset(("nut.radial", "guides.normal")): "nut.radial and guides.normal in parallel on the table",
    frozenset(("nut.radial", "guides.lateral")): "nut.radial and guides.lateral in parallel on the table",
    frozenset(("coupling.torsion", "nut.axial")): "coupling.torsion and nut.axial through the lead "
                                                  "(the screw's rotation is axial motion of the table)",
}


class CalibrationError(BsPinError):
    """A calibration that cannot be set up as asked (a parameter, a pairing, too few modes)."""


# ------------------------------------------------------------------------ parameters
def check_bounds(bounds: Sequence[float], name: str = "bounds") -> tuple[float, float]:
    """Two factors lo < 1 < hi around the initial values."""
    if len(bounds) != 2 or not all(isinstance(b, (int, float)) and math.isfinite(b) for b in bounds) \
            or not 0.0 < bounds[0] < 1.0 < bounds[1]:
        raise CalibrationError(f"{name} = {' '.join(map(repr, bounds))}: must be two factors lo < 1 < hi "
                               "around the initial values (e.g. 0.1 10)")
    return float(bounds[0]), float(bounds[1])


def check_parameters(names: Sequence[str], name: str = "fit") -> tuple[str, ...]:
    """The fitted parameters: known, each once."""
    names = tuple(names)
    if not names:
        raise CalibrationError(f"{name} = []: name at least one parameter: " + ", ".join(PARAMETERS))
    for p in names:
        if p not in PARAMETERS:
            raise CalibrationError(f"{name} = {p!r}: must be one of " + ", ".join(PARAMETERS))
    if len(set(names)) != len(names):
        twice = next(p for p in names if names.count(p) > 1)
        raise CalibrationError(f"{name} = {twice!r}: is named twice")
    return names


def parameter_value(machine: Machine, name: str) -> float:
    section, key = name.split(".")
    return float(getattr(getattr(machine, section), key))


def with_values(machine: Machine, values: Mapping[str, float]) -> Machine:
    """The machine with the parameters set (not validated: see :func:`updated_machine`)."""
    for name, value in values.items():
        section, key = name.split(".")
        machine = dataclasses.replace(machine, **{section: dataclasses.replace(getattr(machine, section),
                                                                              **{key: float(value)})})
    return machine


def workpiece_of(machine: Machine, config: Configuration) -> Workpiece | None:
    if not config.workpiece_mass_kg:
        return None
    return Workpiece(config.workpiece_mass_kg, (config.workpiece_u_m, config.workpiece_v_m), machine.workpiece.side)


def layout_of(machine: Machine, config: Configuration, segments: int = 3) -> Layout:
    return build_layout(machine, config.stroke_m, config.support, workpiece_of(machine, config), segments)


# --------------------------------------------------------------------------- sensors
def sensor_matrix(layout: Layout, sensors: Sequence[Sensor]) -> np.ndarray:
    """C (n_sensors x n) with the sensor readings C q: a table sensor's point is taken from the
    table's centre (the table part's centre of gravity), a screw sensor's point is world and
    belongs to the screw body whose extent holds its x."""
    centres = lumped.body_centres(layout)
    table_part = next(p for b in layout.bodies for p in b.parts if p.name == "table")
    rows = []
    for s in sensors:
        if s.body == "table":
            body = "table"
            point = np.asarray(table_part.centre_world) + np.asarray(s.point)
        else:
            point = np.asarray(s.point, dtype=float)
            body = next((b.name for b in layout.bodies if b.kind == "screw"
                         and abs(point[0] - b.parts[0].centre_world[0]) <= b.parts[0].dims[1] / 2 + 1e-12), None)
            if body is None:
                raise CalibrationError(f"{s.where}: sensor {s.name!r} point = {list(s.point)!r}: a screw "
                                       f"sensor's x must lie on the screw, 0 <= x <= span")
        d = lumped.deflection_matrix(layout, centres, GROUND, body, point)
        rows.append(s.unit_vector @ d[:3])
    return np.array(rows)


# ------------------------------------------------------------------- the linear model
@dataclass(frozen=True)
class ConfigModel:
    """One configuration as the fit sees it: K(p) = rest + sum_i p_i parts[i], M constant."""

    configuration: Configuration
    mass: np.ndarray
    rest: np.ndarray
    parts: tuple[np.ndarray, ...]
    load: np.ndarray
    sensors: np.ndarray | None
    labels: tuple[tuple[str, str], ...]

    def stiffness(self, values: np.ndarray) -> np.ndarray:
        k = self.rest.copy()
        for v, part in zip(values, self.parts):
            k += v * part
        return k


def stiffness_derivative(machine: Machine, config: Configuration, name: str,
                         layout: Layout | None = None) -> np.ndarray:
    """dK/dp of one parameter: the lumped K assembled from the springs p acts on, with their
    stiffness vectors replaced by dk/dp = (k(p) - k(p = 0)) / p (exact: k is proportional to p)."""
    value = parameter_value(machine, name)
    if value == 0.0:  # any reference value does (k is proportional to p): take p = 1
        machine, value, layout = with_values(machine, {name: 1.0}), 1.0, None
    layout = layout or layout_of(machine, config)
    zero = layout_of(with_values(machine, {name: 0.0}), config)
    derivative = tuple(dataclasses.replace(b, stiffness=tuple((np.asarray(b.stiffness) - np.asarray(b0.stiffness))
                                                              / value))
                       for b, b0 in zip(layout.bushings, zero.bushings))
    return lumped.stiffness_matrix(dataclasses.replace(layout, bushings=derivative))


def config_model(machine: Machine, config: Configuration, names: Sequence[str],
                 sensors: Sequence[Sensor] | None = None) -> ConfigModel:
    layout = layout_of(machine, config)
    system = lumped_system(layout)
    parts = tuple(stiffness_derivative(machine, config, n, layout) for n in names)
    rest = system.stiffness - sum(parameter_value(machine, n) * k for n, k in zip(names, parts))
    return ConfigModel(config, system.mass, rest, parts, system.load,
                       sensor_matrix(layout, sensors) if sensors else None, tuple(system.labels))


def eigen(model: ConfigModel, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(eigenvalues omega^2 ascending, mass-normalised shapes) at the parameter values."""
    k = model.stiffness(values)
    if not np.all(np.isfinite(k)):
        raise CalibrationError("the stiffness matrix has non-finite entries at the fitted values")
    return scipy.linalg.eigh(k, model.mass)


def eigenvalue_sensitivities(eigenvalues: np.ndarray, shapes: np.ndarray, dk: Sequence[np.ndarray],
                             dm: Sequence[np.ndarray | None] | None = None) -> np.ndarray:
    """d lambda_j / d p_i = phi_j^T (dK_i - lambda_j dM_i) phi_j for every mode j (rows) and
    parameter i (columns); shapes mass-normalised. Repeated eigenvalues (relative gap below
    DEGENERATE_RTOL) get the derivative of their cluster's mean."""
    dm = list(dm) if dm is not None else [None] * len(dk)
    out = np.empty((len(eigenvalues), len(dk)))
    groups = [g for g in modal.clusters(eigenvalues, DEGENERATE_RTOL) if len(g) > 1]
    for i, (k_i, m_i) in enumerate(zip(dk, dm)):
        out[:, i] = np.einsum("ji,jk,ki->i", shapes, k_i, shapes, optimize=True)
        if m_i is not None:
            out[:, i] -= eigenvalues * np.einsum("ji,jk,ki->i", shapes, m_i, shapes, optimize=True)
    return cluster_means(out, groups)


def cluster_means(derivatives: np.ndarray, groups: Sequence[Sequence[int]]) -> np.ndarray:
    """Each cluster's rows replaced by their mean: the derivative of the cluster's mean
    eigenvalue (the trace of phi_c^T dK phi_c over its size, whatever basis of the cluster)."""
    for g in groups:
        derivatives[list(g)] = derivatives[list(g)].mean(axis=0)
    return derivatives


def frequencies_hz(eigenvalues: np.ndarray) -> np.ndarray:
    return modal.frequencies_from_eigenvalues(eigenvalues)[0]


# ----------------------------------------------------------------------------- pairing
def pair(model_hz: np.ndarray, rigid: np.ndarray, feed_index: int, rows: Sequence[MeasuredMode],
         measured_shapes: Sequence[np.ndarray | None], model_shapes: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Model mode index for each measured row of one configuration, one-to-one: ``feed`` rows to
    the feed mode, rows with a shape by MAC (Hungarian assignment), the rest by the nearest
    frequency (assignment on |ln f_model / f_measured|). Also the MAC of each pair (NaN: none)."""
    from scipy.optimize import linear_sum_assignment

    n = len(rows)
    index = np.full(n, -1)
    macs = np.full(n, np.nan)
    free = [j for j in range(len(model_hz)) if not rigid[j]]
    for r, row in enumerate(rows):
        if row.mode == "feed":
            index[r] = feed_index
            free = [j for j in free if j != feed_index]
    shaped = [r for r in range(n) if index[r] < 0 and measured_shapes[r] is not None and model_shapes is not None]
    plain = [r for r in range(n) if index[r] < 0 and r not in shaped]
    if len(shaped) + len(plain) > len(free):
        raise CalibrationError(f"{rows[0].where}: {n} measured modes at {rows[0].configuration.describe()}: "
                               f"the model has {len(free) + (n - len(shaped) - len(plain))} elastic modes")
    if shaped:
        cost = np.empty((len(shaped), len(free)))
        groups = modal.clusters(model_hz ** 2, DEGENERATE_RTOL)
        for a, r in enumerate(shaped):
            mac = sensor_subspace_mac(measured_shapes[r], model_shapes, groups)[free]
            # MAC first; the frequency distance breaks near-ties
            cost[a] = 1.0 - mac + np.abs(np.log(np.maximum(model_hz[free], 1e-300) / rows[r].frequency_hz))
        rr, cc = linear_sum_assignment(cost)
        for a, b in zip(rr, cc):
            index[shaped[a]] = free[b]
        free = [j for j in free if j not in set(index)]
    if plain:
        cost = np.abs(np.log(model_hz[free][None, :] / np.array([rows[r].frequency_hz for r in plain])[:, None]))
        rr, cc = linear_sum_assignment(cost)
        for a, b in zip(rr, cc):
            index[plain[a]] = free[b]
    groups = modal.clusters(model_hz ** 2, DEGENERATE_RTOL)
    for r in range(n):
        macs[r] = pair_mac(measured_shapes[r], model_shapes, int(index[r]), groups)
    return index, macs


# ------------------------------------------------------------------------- the problem
@dataclass(frozen=True)
class Problem:
    """Everything the fit needs, built once: the machine, the parameters, the measured rows
    grouped by configuration, one linear model per configuration, the measured shapes."""

    machine: Machine
    names: tuple[str, ...]
    initial: np.ndarray
    rows: tuple[MeasuredMode, ...]
    groups: tuple[tuple[int, ...], ...]  # row indices of each configuration
    models: tuple[ConfigModel, ...]
    shapes: tuple[np.ndarray | None, ...]  # per row
    stack: "Stack"


def check_rows(machine: Machine, rows: Sequence[MeasuredMode]) -> None:
    """Each row's configuration fits the machine (stroke in the travel, workpiece on the table)."""
    for row in rows:
        c = row.configuration
        try:
            check_stroke(machine, c.stroke_m)
            wp = workpiece_of(machine, c)
            if wp is not None:
                check_workpiece(machine, wp)
        except BsPinError as err:
            raise CalibrationError(f"{row.where}: {err}") from None


def build_problem(machine: Machine, rows: Sequence[MeasuredMode], names: Sequence[str] = DEFAULT_FIT,
                  shapes: Shapes | None = None) -> Problem:
    names = check_parameters(names)
    rows = tuple(rows)
    if not rows:
        raise CalibrationError("measured = []: give at least one measured mode")
    check_rows(machine, rows)
    if len(rows) <= len(names):
        raise CalibrationError(f"measured modes = {len(rows)}: a fit of {len(names)} parameters needs more "
                               f"measured modes than parameters (at least {len(names) + 1}) to leave a "
                               "residual to judge it by")
    configs = list(dict.fromkeys(r.configuration for r in rows))
    groups = tuple(tuple(i for i, r in enumerate(rows) if r.configuration == c) for c in configs)
    sensors = shapes.sensors if shapes is not None else None
    models = tuple(config_model(machine, c, names, sensors) for c in configs)
    for name, k in zip(names, zip(*(m.parts for m in models))):
        if all(not np.any(part) for part in k):
            raise CalibrationError(f"fit = {name!r}: has no effect on any measured configuration "
                                   f"(e.g. nut.torsion with nut.model = 'lead'); leave it out")
    per_row = tuple(shapes.values.get(i) if shapes is not None else None for i in range(len(rows)))
    initial = np.array([parameter_value(machine, n) for n in names])
    for name, value in zip(names, initial):
        if not value > 0.0:
            raise CalibrationError(f"fit = {name!r}: its initial value is {value!r}; a fit in log-parameters "
                                   "starts from a positive value: set one in the machine")
    return Problem(machine, names, initial, rows, groups, models, per_row, stack_of(models))


@dataclass(frozen=True)
class Stack:
    """The configurations' models in standard form, stacked for batched solves: with M = L L^T,
    A(p) = L^-1 K(p) L^-T = rest + sum_i p_i parts[i] has the eigenvalues of (K, M) and
    eigenvectors y with phi = L^-T y (mass-normalised); load = L^-1 g, sensors = C L^-T."""

    rest: np.ndarray  # (c, n, n)
    parts: np.ndarray  # (c, p, n, n)
    load: np.ndarray  # (c, n)
    sensors: np.ndarray | None  # (c, s, n)
    back: np.ndarray  # (c, n, n): L^-T


def stack_of(models: Sequence[ConfigModel]) -> Stack:
    rest, parts, load, sensors, back = [], [], [], [], []
    for m in models:
        linv = scipy.linalg.solve_triangular(np.linalg.cholesky(m.mass), np.eye(len(m.mass)), lower=True)

        def standard(k: np.ndarray) -> np.ndarray:
            a = linv @ k @ linv.T
            return 0.5 * (a + a.T)

        rest.append(standard(m.rest))
        parts.append([standard(k) for k in m.parts])
        load.append(linv @ m.load)
        back.append(linv.T)
        if m.sensors is not None:
            sensors.append(m.sensors @ linv.T)
    return Stack(np.array(rest), np.array(parts), np.array(load), np.array(sensors) if sensors else None,
                 np.array(back))


@dataclass(frozen=True)
class Evaluation:
    """The model at one parameter point, for every measured row: its paired mode (index), the
    mode's frequency [Hz], the relative residual, its Jacobian row in ln p, the MAC of the pair,
    and the paired mode's eigenvector in standard form (what the tracking follows)."""

    pairing: tuple[int, ...]
    model_hz: np.ndarray
    residuals: np.ndarray
    jacobian: np.ndarray
    mac: np.ndarray
    feed: tuple[int, ...]  # model feed-mode index per configuration
    all_hz: tuple[np.ndarray, ...]
    vectors: np.ndarray  # (rows, n)


def track(reference: np.ndarray, y: np.ndarray, rows: Sequence[MeasuredMode], feed: int,
          rigid: np.ndarray) -> np.ndarray:
    """Mode index per row following the reference eigenvectors through mode crossings: feed rows
    go to the feed mode, the others to the modes of largest overlap (y_ref . y)^2 (the MAC in the
    mass metric), one-to-one."""
    from scipy.optimize import linear_sum_assignment

    index = np.full(len(rows), -1)
    free = [j for j in range(y.shape[1]) if not rigid[j]]
    for r, row in enumerate(rows):
        if row.mode == "feed":
            index[r] = feed
    free = [j for j in free if j != feed or not any(row.mode == "feed" for row in rows)]
    others = [r for r in range(len(rows)) if index[r] < 0]
    if others:
        overlap = (reference[others] @ y[:, free]) ** 2
        rr, cc = linear_sum_assignment(-overlap)
        for a, b in zip(rr, cc):
            index[others[a]] = free[b]
    return index


def evaluate(problem: Problem, theta: np.ndarray, reference: np.ndarray | None = None,
             jacobian: bool = True) -> Evaluation:
    """Residuals (and Jacobian) at theta = ln p. ``reference`` None pairs the modes anew (feed,
    MAC at the sensors, frequency: :func:`pair`); else each row follows its reference eigenvector
    (:func:`track`). One batched eigen-solve of every configuration (:class:`Stack`)."""
    values = np.exp(theta)
    st = problem.stack
    n = len(problem.rows)
    index = np.full(n, -1)
    model_hz, residuals = np.empty(n), np.empty(n)
    jac = np.zeros((n, len(values)))
    macs = np.full(n, np.nan)
    vectors = np.zeros((n, st.rest.shape[1]))
    a = st.rest + np.einsum("p,cpij->cij", values, st.parts)
    if not np.all(np.isfinite(a)):
        raise CalibrationError("the stiffness matrix has non-finite entries at the fitted values")
    lam, y = np.linalg.eigh(a)
    hz_all, rigid_all = modal.frequencies_from_eigenvalues(lam)
    feeds = np.argmax(np.abs(np.einsum("cn,cnm->cm", st.load, y)), axis=1)
    at_all = np.einsum("csn,cnm->csm", st.sensors, y) if st.sensors is not None else None
    dlam_all = np.einsum("cji,cpjk,cki->cip", y, st.parts, y, optimize=True) if jacobian else None
    for c, group in enumerate(problem.groups):
        g = list(group)
        hz, at_sensors = hz_all[c], (at_all[c] if at_all is not None else None)
        rows = [problem.rows[i] for i in group]
        shapes = [problem.shapes[i] for i in group]
        if reference is None:
            idx, mac = pair(hz, rigid_all[c], int(feeds[c]), rows, shapes, at_sensors)
        else:
            idx = track(reference[g], y[c], rows, int(feeds[c]), rigid_all[c])
            groups = modal.clusters(lam[c], DEGENERATE_RTOL)
            mac = np.array([pair_mac(sh, at_sensors, j, groups) for sh, j in zip(shapes, idx)])
        index[g] = idx
        macs[g] = mac
        vectors[g] = y[c][:, idx].T
        measured = np.array([r.frequency_hz for r in rows])
        model_hz[g] = hz[idx]
        residuals[g] = hz[idx] / measured - 1.0
        if dlam_all is not None:
            dlam = cluster_means(dlam_all[c].copy(), [k for k in modal.clusters(lam[c], DEGENERATE_RTOL) if len(k) > 1])[idx]
            # f = sqrt(lambda) / 2 pi: df/dln p = p dlambda/dp / (8 pi^2 f); r = f / f_meas - 1
            dfdtheta = dlam * values[None, :] / (8.0 * math.pi**2 * np.maximum(hz[idx], 1e-300)[:, None])
            jac[g] = dfdtheta / measured[:, None]
    return Evaluation(tuple(int(i) for i in index), model_hz, residuals, jac, macs,
                      tuple(int(f) for f in feeds), tuple(hz_all), vectors)


def sensor_subspace_mac(shape: np.ndarray, at_sensors: np.ndarray, groups: Sequence[Sequence[int]]) -> np.ndarray:
    """MAC of a measured shape with every model mode at the sensors (NaN entries: not measured);
    for a cluster of repeated eigenvalues, the MAC with the cluster's subspace (the share of the
    shape it spans), the same for each member: any basis of it is as good as another."""
    seen = np.isfinite(shape)
    a, b = shape[seen], at_sensors[seen]
    out = mac_matrix(a[:, None], b)[0]
    for g in groups:
        if len(g) > 1:
            q, _ = np.linalg.qr(b[:, list(g)])
            out[list(g)] = float(np.sum((q.T @ a) ** 2) / (a @ a))
    return np.nan_to_num(out)


def pair_mac(shape: np.ndarray | None, at_sensors: np.ndarray | None, j: int,
             groups: Sequence[Sequence[int]] = ()) -> float:
    """MAC of a measured shape (NaN entries: not measured) and model mode j at the sensors (of
    its subspace when j is one of a cluster of repeated modes, :func:`sensor_subspace_mac`)."""
    if shape is None or at_sensors is None:
        return math.nan
    return float(sensor_subspace_mac(shape, at_sensors, groups)[j])


# ----------------------------------------------------------------------------- the fit
@dataclass(frozen=True)
class Start:
    """One start of the multi-start fit: where it began and ended (ln p), its cost 1/2 |r|^2,
    and the pairing rounds it took."""

    theta0: np.ndarray
    theta: np.ndarray
    cost: float
    rounds: int
    pairing: tuple[int, ...]
    vectors: np.ndarray  # the paired modes' eigenvectors at the end (the pairing's reference)


def fit_from(problem: Problem, theta0: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> Start:
    """least_squares from theta0: inside a fit each measured mode follows its model mode through
    crossings (:func:`track`); after it the modes are paired anew (:func:`pair`), and the fit is
    repeated until that pairing is the one the fit ended with."""
    theta = np.clip(theta0, lo, hi)
    ev = evaluate(problem, theta, jacobian=False)
    rounds = 0
    for rounds in range(1, MAX_PAIRING_ROUNDS + 1):
        reference = ev.vectors
        cache: dict[bytes, Evaluation] = {}

        def at(t: np.ndarray) -> Evaluation:  # least_squares asks for r and J at the same points
            key = t.tobytes()
            if key not in cache:
                cache.clear()
                cache[key] = evaluate(problem, t, reference)
            return cache[key]

        import scipy.optimize  # here: `bs-pin --help` need not load it

        result = scipy.optimize.least_squares(
            lambda t: at(t).residuals, theta, jac=lambda t: at(t).jacobian, bounds=(lo, hi),
            method="trf", x_scale=1.0, xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=200)
        theta = result.x
        tracked = evaluate(problem, theta, reference, jacobian=False)
        ev = evaluate(problem, theta, jacobian=False)
        if ev.pairing == tracked.pairing or np.sum(ev.residuals ** 2) >= np.sum(tracked.residuals ** 2) * (1 - 1e-9):
            ev = tracked  # the fresh pairing is no better (at most a swap inside a repeated pair)
            break
    cost = 0.5 * float(np.sum(ev.residuals ** 2))
    return Start(np.asarray(theta0), theta, cost, rounds, ev.pairing, ev.vectors)


def start_points(theta0: np.ndarray, lo: np.ndarray, hi: np.ndarray, starts: int, seed: int) -> list[np.ndarray]:
    """The initial values, then Latin-hypercube points (seeded: reproducible) log-uniform within
    START_SPREAD of them (and inside the bounds)."""
    import scipy.stats

    points = [theta0]
    if starts > 1:
        sample = scipy.stats.qmc.LatinHypercube(d=len(theta0), seed=seed).random(starts - 1)
        a = np.maximum(lo, theta0 - math.log(START_SPREAD))
        b = np.minimum(hi, theta0 + math.log(START_SPREAD))
        points += list(a + sample * (b - a))
    return points


@dataclass(frozen=True)
class FittedParameter:
    name: str
    unit: str
    initial: float
    value: float
    ci95: tuple[float, float]
    identifiable: bool
    verdict: str  # identifiable, or why not

    @property
    def factor(self) -> float:
        """hi / lo of the 95 % interval (inf: not determined at all)."""
        lo, hi = self.ci95
        return hi / lo if lo > 0 else math.inf


@dataclass(frozen=True)
class Combination:
    """A group of parameters the data do not separate: the combination they do determine
    (prod p_i^w_i, weights summing to 1 in absolute value), how well (its 95 % interval as a
    factor), and the measurement that would separate them best among those tried."""

    parameters: tuple[str, ...]
    weights: tuple[float, ...]
    description: str
    factor95: float
    separate_by: str
    correlation_after: float


@dataclass(frozen=True)
class ResidualRow:
    row: MeasuredMode
    model_mode: int  # number, from 1
    measured_hz: float
    initial_hz: float
    updated_hz: float
    mac: float | None
    initial_mode: int

    @property
    def error_pct(self) -> float:
        return 100.0 * (self.updated_hz / self.measured_hz - 1.0)

    @property
    def initial_error_pct(self) -> float:
        return 100.0 * (self.initial_hz / self.measured_hz - 1.0)


@dataclass(frozen=True)
class Calibration:
    """The result: the fitted parameters and their statistics, the residuals before and after,
    the starts of the multi-start fit, and the updated machine."""

    machine: Machine
    updated: Machine
    parameters: tuple[FittedParameter, ...]
    correlation: np.ndarray
    singular_values: np.ndarray
    singular_vectors: np.ndarray  # columns: right singular vectors of the scaled Jacobian
    residuals: tuple[ResidualRow, ...]
    rms_before_pct: float
    rms_after_pct: float
    sigma_pct: float  # the residual standard deviation s [%]
    dof: int
    starts: tuple[Start, ...]
    combinations: tuple[Combination, ...]
    correlated_pairs: tuple[tuple[str, str, float], ...]
    mac: tuple[tuple[Configuration, np.ndarray, np.ndarray, np.ndarray], ...]  # (config, measured Hz, model Hz, MAC)
    bounds: tuple[float, float]
    covariance_ln: np.ndarray | None = None  # (p, p) of ln p: the fitted parameters' joint lognormal

    def joint_distribution(self) -> dict:
        """The fitted parameters' joint lognormal, as a machine file's ``correlated`` entry of
        [uncertainty] (docs/uncertainty.md): medians the fitted values, ``cov_ln`` the covariance
        of their logarithms."""
        return {"fields": [p.name for p in self.parameters], "median": [p.value for p in self.parameters],
                "cov_ln": [[float(x) for x in row] for row in self.covariance_ln]}

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def agreeing_starts(self) -> int:
        """Starts that reached the best cost (to 1e-6 relative, or 1e-20 absolute)."""
        best = min(s.cost for s in self.starts)
        return sum(1 for s in self.starts if s.cost <= best * (1 + 1e-6) + 1e-20)


def covariance(jac: np.ndarray, s2: float) -> np.ndarray:
    """s^2 (J^T J)^-1 by the SVD; a direction J does not see at all (singular value below 1e-12 of
    the largest) gives the parameters in it an infinite variance."""
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    keep = sv > 1e-12 * sv[0]
    v = vt.T
    cov = s2 * (v[:, keep] / sv[keep] ** 2) @ v[:, keep].T
    for j in np.flatnonzero(~keep):
        for i in np.flatnonzero(np.abs(v[:, j]) > 1e-6):
            cov[i, i] = math.inf
    return cov


def correlation_of(cov: np.ndarray) -> np.ndarray:
    sd = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    corr[~np.isfinite(corr)] = np.nan
    np.fill_diagonal(corr, 1.0)
    return np.clip(corr, -1.0, 1.0)


def candidate_configurations(machine: Machine) -> list[Configuration]:
    """Measurements a separation is sought among: both supports, five strokes over the travel,
    without and with a workpiece of CANDIDATE_WORKPIECE_SHARE x the table mass."""
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, 5)
    mass = round(CANDIDATE_WORKPIECE_SHARE * machine.table.mass, 6)
    return [Configuration(support, float(s), wp) for support in ("fixed-fixed", "fixed-floating")
            for s in strokes for wp in (0.0, mass)]


def suggest_measurement(problem: Problem, values: np.ndarray, jac: np.ndarray,
                        group: Sequence[int]) -> tuple[str, float]:
    """The candidate configuration whose SUGGESTED_MODES lowest modes, added to the data, bring
    the largest |correlation| inside ``group`` lowest; (its description, that |correlation|)."""
    machine = with_values(problem.machine, dict(zip(problem.names, values)))
    best: tuple[float, str] = (math.inf, "")
    measured = set(r.configuration for r in problem.rows)
    for config in candidate_configurations(machine):
        if config in measured:
            continue
        model = config_model(machine, config, problem.names)
        lam, phi = eigen(model, values)
        hz, rigid = modal.frequencies_from_eigenvalues(lam)
        modes = np.flatnonzero(~rigid)[:SUGGESTED_MODES]
        dlam = eigenvalue_sensitivities(lam, phi, model.parts)[modes]
        rows = dlam * values[None, :] / (8.0 * math.pi**2 * hz[modes][:, None] ** 2)
        corr = correlation_of(covariance(np.vstack([jac, rows]), 1.0))
        block = np.abs(corr[np.ix_(group, group)])
        np.fill_diagonal(block, 0.0)
        worst = float(np.nanmax(block)) if block.size > 1 else 0.0
        if worst < best[0]:
            best = (worst, config.describe())
    return best[1], best[0]


def describe_combination(names: Sequence[str], weights: np.ndarray) -> str:
    known = PHYSICS.get(frozenset(names))
    if known and np.all(weights > 0):
        return known
    terms = " * ".join(f"{n}^{w:.2f}" for n, w in zip(names, weights) if abs(w) >= 0.01)
    kind = "a weighted product (they act together, as springs in series or in parallel do)" \
        if np.all(weights > 0) else "a ratio (raising one and lowering the other keeps the frequencies)"
    return f"{terms}: {kind}"


def statistics(problem: Problem, best: Start) -> tuple:
    ev = evaluate(problem, best.theta, best.vectors)
    n, p = ev.jacobian.shape
    dof = n - p
    s2 = float(np.sum(ev.residuals ** 2)) / dof
    cov = covariance(ev.jacobian, s2)
    corr = correlation_of(cov)
    import scipy.stats

    t = float(scipy.stats.t.ppf(0.5 + CONFIDENCE / 2.0, dof))
    sd = np.sqrt(np.diag(cov))
    return ev, dof, s2, cov, corr, t, sd


def calibrate(machine: Machine, rows: Sequence[MeasuredMode], fit: Sequence[str] = DEFAULT_FIT,
              shapes: Shapes | None = None, bounds: tuple[float, float] = DEFAULT_BOUNDS,
              starts: int = DEFAULT_STARTS, seed: int = 0) -> Calibration:
    """Fit ``fit`` to the measured modes of every configuration at once (module docstring).

    Args:
        machine: The model to update; its values are the initial ones.
        rows: The measured modes (:func:`bs_pin.measured.measurements.read_modal_table`).
        fit: The parameters to fit (names of ``PARAMETERS``).
        shapes: Measured shapes at sensors, for pairing by MAC.
        bounds: Factors (lo < 1 < hi) around the initial values the fit stays within.
        starts: Fits from the initial values and starts - 1 Latin-hypercube points.
        seed: Of the Latin hypercube.
    """
    lo_f, hi_f = check_bounds(bounds)
    if isinstance(starts, bool) or not isinstance(starts, int) or starts < 1:
        raise CalibrationError(f"starts = {starts!r}: must be a positive integer")
    problem = build_problem(machine, rows, fit, shapes)
    theta0 = np.log(problem.initial)
    lo, hi = theta0 + math.log(lo_f), theta0 + math.log(hi_f)
    runs = tuple(fit_from(problem, t0, lo, hi) for t0 in start_points(theta0, lo, hi, starts, seed))
    best = min(runs, key=lambda r: r.cost)
    ev, dof, s2, cov, corr, t, sd = statistics(problem, best)
    values = np.exp(best.theta)
    initial_ev = evaluate(problem, theta0, jacobian=False)

    groups = correlated_groups(corr)
    parameters, combos = [], []
    in_group = {i: g for g in groups for i in g}
    for i, name in enumerate(problem.names):
        # the linearised interval, clipped to the bounds (the fit explored no further)
        ci = (float(np.exp(max(best.theta[i] - t * sd[i], lo[i]))), float(np.exp(min(best.theta[i] + t * sd[i], hi[i]))))
        at_bound = min(best.theta[i] - lo[i], hi[i] - best.theta[i]) < 1e-6
        wide = not math.isfinite(sd[i]) or ci[1] / ci[0] > WIDE_INTERVAL or at_bound
        ok = not wide and i not in in_group
        if ok:
            verdict = "identifiable"
        elif i in in_group:
            others = [f"{problem.names[j]} (r = {corr[i, j]:+.3f})" for j in in_group[i] if j != i]
            verdict = "not separately identifiable from " + ", ".join(others)
        elif at_bound:
            verdict = (f"not identifiable: the fit ran to its bound ({'x' if best.theta[i] > theta0[i] else '/'}"
                       f"{hi_f if best.theta[i] > theta0[i] else 1 / lo_f:g} the initial value)")
        else:
            verdict = ("not identifiable: the measured modes hardly depend on it (95 % interval "
                       f"a factor {ci[1] / ci[0]:.3g} wide)" if math.isfinite(sd[i]) else
                       "not identifiable: no measured mode depends on it")
        parameters.append(FittedParameter(name, PARAMETERS[name], float(problem.initial[i]), float(values[i]),
                                           ci, ok, verdict))
    for g in groups:
        block = cov[np.ix_(g, g)]
        w_all, v_all = np.linalg.eigh(np.where(np.isfinite(block), block, 0.0))
        w = v_all[:, 0] / np.sum(np.abs(v_all[:, 0]))
        w = w * np.sign(w[np.argmax(np.abs(w))])
        names = tuple(problem.names[i] for i in g)
        factor = float(np.exp(2.0 * t * math.sqrt(max(w @ block @ w, 0.0)))) if np.all(np.isfinite(block)) else math.inf
        where, after = suggest_measurement(problem, values, ev.jacobian, g)
        combos.append(Combination(names, tuple(float(x) for x in w), describe_combination(names, w), factor,
                                  f"the {SUGGESTED_MODES} lowest modes at {where}" if where else "", after))
    pairs = tuple((problem.names[i], problem.names[j], float(corr[i, j]))
                  for i in range(len(problem.names)) for j in range(i + 1, len(problem.names))
                  if np.isfinite(corr[i, j]) and abs(corr[i, j]) > CORRELATION_FLAG)
    _, sv, vt = np.linalg.svd(ev.jacobian, full_matrices=False)
    residual_rows = tuple(ResidualRow(r, ev.pairing[k] + 1, r.frequency_hz, float(initial_ev.model_hz[k]),
                                      float(ev.model_hz[k]), None if np.isnan(ev.mac[k]) else float(ev.mac[k]),
                                      initial_ev.pairing[k] + 1)
                          for k, r in enumerate(problem.rows))
    return Calibration(
        machine, updated_machine(machine, dict(zip(problem.names, values))), tuple(parameters), corr, sv, vt.T,
        residual_rows, rms_pct(initial_ev.residuals), rms_pct(ev.residuals), 100.0 * math.sqrt(s2), dof, runs,
        tuple(combos), pairs, mac_tables(problem, best.theta, ev), (lo_f, hi_f), joint_covariance(cov, lo_f, hi_f))


PRIOR_FLOOR = 1e-12  # eigenvalues of the joint covariance below this share of the largest are raised to it


def joint_covariance(cov: np.ndarray, lo_f: float, hi_f: float) -> np.ndarray:
    """The covariance of ln p a prediction after calibration should carry: the fit's, but a
    parameter no measured mode determines (an infinite variance) keeps its prior, ln p uniform
    over the bounds (variance ln(hi/lo)^2 / 12) and uncorrelated; the result symmetric positive
    definite (eigenvalues floored at PRIOR_FLOOR of the largest)."""
    c = np.array(cov, dtype=float)
    free = ~np.isfinite(np.diag(c))
    c[free, :] = 0.0
    c[:, free] = 0.0
    c[free, free] = math.log(hi_f / lo_f) ** 2 / 12.0
    c = np.where(np.isfinite(c), c, 0.0)
    c = 0.5 * (c + c.T)
    w, v = np.linalg.eigh(c)
    w = np.maximum(w, PRIOR_FLOOR * max(float(w.max()), 1e-300))
    return (v * w) @ v.T


def rms_pct(residuals: np.ndarray) -> float:
    return 100.0 * float(np.sqrt(np.mean(residuals ** 2)))


def correlated_groups(corr: np.ndarray) -> list[list[int]]:
    """Connected groups of parameters linked by |correlation| > CORRELATION_LIMIT."""
    n = len(corr)
    seen: set[int] = set()
    groups = []
    for i in range(n):
        if i in seen:
            continue
        stack, group = [i], []
        while stack:
            a = stack.pop()
            if a in seen:
                continue
            seen.add(a)
            group.append(a)
            stack += [b for b in range(n) if b not in seen and np.isfinite(corr[a, b])
                      and abs(corr[a, b]) > CORRELATION_LIMIT]
        if len(group) > 1:
            groups.append(sorted(group))
    return groups


def mac_tables(problem: Problem, theta: np.ndarray, ev: Evaluation):
    """Per configuration with measured shapes: measured Hz, model Hz (the lowest modes up to the
    highest paired one) and the MAC of every measured shape against every such model mode."""
    out = []
    values = np.exp(theta)
    for model, group in zip(problem.models, problem.groups):
        shaped = [i for i in group if problem.shapes[i] is not None]
        if not shaped or model.sensors is None:
            continue
        lam, phi = eigen(model, values)
        hz = frequencies_hz(lam)
        top = min(len(hz), max(ev.pairing[i] for i in group) + 2)
        at = model.sensors @ phi[:, :top]
        mac = np.array([mac_matrix(problem.shapes[i][np.isfinite(problem.shapes[i])][:, None],
                                   at[np.isfinite(problem.shapes[i])])[0] for i in shaped])
        out.append((model.configuration, np.array([problem.rows[i].frequency_hz for i in shaped]), hz[:top], mac))
    return tuple(out)


def updated_machine(machine: Machine, values: Mapping[str, float]) -> Machine:
    """The machine with the fitted values, validated as a machine file would be."""
    raw = machine_to_dict(with_values(machine, values))
    return machine_from_dict(raw, source="the updated machine")


# ------------------------------------------------------------------------------ outputs
def _toml_value(value: object) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    return str(value)


def updated_machine_toml(result: Calibration, measured_from: str) -> str:
    """The updated machine as TOML, with comments saying what was fitted, from which file."""
    raw = machine_to_dict(result.updated)
    fitted = {p.name: p for p in result.parameters}
    # what a prediction with the fitted machine should carry: the fit's joint distribution
    # (replacing the original's entries of the fitted fields)
    kept = {k: v for k, v in raw.pop("uncertainty", {}).items()
            if k not in fitted and not (k == "correlated" and set(v["fields"]) & set(fitted))}
    if len(result.parameters) == 1:
        p = result.parameters[0]
        kept[p.name] = {"distribution": "lognormal", "median": p.value,
                        "sd_factor": math.exp(math.sqrt(float(result.covariance_ln[0, 0])))}
    else:
        kept["correlated"] = result.joint_distribution()
    raw["uncertainty"] = kept
    lines = [f"# {result.machine.name} calibrated by bs-pin calibrate to the measured modes of {measured_from}",
             f"# fitted: {', '.join(fitted)}; rms frequency error {result.rms_before_pct:.3g} % -> "
             f"{result.rms_after_pct:.3g} %", "", f"name = {_toml_value(raw['name'])}"]
    for section, table in raw.items():
        if section == "name":
            continue
        lines += ["", f"[{section}]"]
        if section == "uncertainty":
            lines.append("# the fitted parameters' joint lognormal (cov_ln: of their logarithms; a parameter the "
                         "data do not determine keeps its prior, uniform in ln over the fit's bounds)")
        for key, value in table.items():
            line = f"{_toml_value(key) if '.' in key else key} = {_toml_value(value)}"
            p = fitted.get(f"{section}.{key}")
            if p is not None:
                lo, hi = p.ci95
                line += (f"  # fitted from {p.initial:.6g} (95 % interval {lo:.4g} .. {hi:.4g}; "
                         f"{p.verdict})")
            lines.append(line)
    return "\n".join(lines) + "\n"


def calibration_json(result: Calibration) -> dict:
    def num(x: float) -> float | None:
        return float(x) if math.isfinite(x) else None

    return {
        "parameters": {p.name: {"unit": p.unit, "initial": p.initial, "value": p.value,
                                "ci95": [num(p.ci95[0]), num(p.ci95[1])], "identifiable": p.identifiable,
                                "verdict": p.verdict} for p in result.parameters},
        "correlation": {"parameters": list(result.names),
                        "matrix": [[num(x) for x in row] for row in result.correlation]},
        "correlated_pairs": [{"parameters": [a, b], "correlation": r} for a, b, r in result.correlated_pairs],
        "singular_values": [float(x) for x in result.singular_values],
        "combinations": [{"parameters": list(c.parameters), "weights": list(c.weights),
                          "determined": c.description, "factor95": num(c.factor95),
                          "separate_by": c.separate_by, "correlation_after": num(c.correlation_after)}
                         for c in result.combinations],
        "residuals": [{"support": r.row.configuration.support, "stroke_m": r.row.configuration.stroke_m,
                       "workpiece_mass_kg": r.row.configuration.workpiece_mass_kg,
                       "workpiece_u_m": r.row.configuration.workpiece_u_m,
                       "workpiece_v_m": r.row.configuration.workpiece_v_m, "mode": r.row.mode,
                       "model_mode_number": r.model_mode, "measured_hz": r.measured_hz,
                       "initial_hz": r.initial_hz, "updated_hz": r.updated_hz, "mac": r.mac}
                      for r in result.residuals],
        "rms_error_before_pct": result.rms_before_pct,
        "rms_error_after_pct": result.rms_after_pct,
        "residual_sd_pct": result.sigma_pct,
        "dof": result.dof,
        "starts": {"count": len(result.starts), "agreeing": result.agreeing_starts,
                   "costs": [s.cost for s in result.starts]},
        "bounds": list(result.bounds),
    }


__all__ = [
    "PARAMETERS", "DEFAULT_FIT", "CalibrationError", "ConfigModel", "Calibration", "FittedParameter",
    "Combination", "ResidualRow", "Start", "check_parameters", "parameter_value", "with_values",
    "sensor_matrix", "stiffness_derivative", "config_model", "eigen", "eigenvalue_sensitivities",
    "pair", "build_problem", "evaluate", "calibrate", "updated_machine", "updated_machine_toml",
    "calibration_json", "layout_of", "workpiece_of",
]
