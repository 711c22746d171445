"""Machine + stroke + support + workpiece -> plain data: the bodies and the bushings.

This is the one place that knows where every body and every spring of the feed axis is
(docs/model.md, "Bodies" and "Springs"). The URDF writer, the lumped model, the FE model and the
viewer all read a :class:`Layout`; none of them re-derives a position or a stiffness.

Conventions: world frame x along the screw from its motor end (x = 0, the middle of bearing
set 1) to its far end (x = span, bearing 2's), z up, y = z x x; each bearing's springs act at its
elastic centre, x = c_1 and span - c_2 (``Bearing.centre``, 0 unless the rows' geometry is given). Every moving body has 6 small-motion coordinates (ux, uy, uz, rx, ry, rz)
about its reference point (its centre of gravity, parts fixed to it included), world axes.
Stiffness vectors are (k_x, k_y, k_z, k_rx, k_ry, k_rz) in [N/m] and [N*m/rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from ..errors import ArgumentError, ConfigError, StrokeError, WorkpieceError
from .machine import Machine, check_support
from .rigid import box_principal, circular_section, cylinder_x_principal
from .rules import is_finite_number

GROUND = "world"
COMPONENTS = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class Part:
    """A rigid solid: the link of a body, or a part rigidly fixed to it (the workpiece).

    Attributes:
        name: Link name in the URDF.
        mass: [kg]
        centre_world: [m] its own centre of gravity, world frame.
        inertia_about_centre: [kg*m^2] 3x3 inertia about its own centre, world axes.
        shape: ``"cylinder_x"`` (dims = (diameter, length)) or ``"box"`` (dims = (lx, ly, lz)).
        dims: [m] shape dimensions.
        rgba: Display colour.
    """

    name: str
    mass: float
    centre_world: tuple[float, float, float]
    inertia_about_centre: tuple[tuple[float, float, float], ...]
    shape: str
    dims: tuple[float, ...]
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True)
class Body:
    """A moving rigid body with 6 coordinates, made of one or more parts.

    ``reference_world`` is the centre of gravity of all its parts together [m], world frame:
    the point whose small displacement the body's translational coordinates are.
    """

    name: str
    kind: str  # "screw" or "table"
    reference_world: tuple[float, float, float]
    parts: tuple[Part, ...]

    @property
    def mass(self) -> float:
        """[kg] total mass of the body's parts."""
        return sum(p.mass for p in self.parts)


@dataclass(frozen=True)
class Bushing:
    """A linear spring joining ``body_b`` to ``body_a`` (``GROUND`` for the frame) at a point.

    Deflection: delta = J_b(P) q - J_a(P) q (linear then angular, world axes); energy
    1/2 delta^T diag(stiffness) delta. With ``lead`` = p/(2 pi) [m/rad] non-zero, the axial
    row becomes delta_x + lead * delta_rx (the nut's screw-thread coupling). ``rpy`` [rad]
    turns the spring frame from world (URDF convention R = Rz(y) Ry(p) Rx(r)): stiffness and
    lead are then in the spring frame's axes, delta = R6^T (J_b - J_a) q, R6 = blockdiag(R, R).
    """

    name: str
    kind: str  # bearing, coupling, segment, nut, guide
    body_a: str
    body_b: str
    point_world: tuple[float, float, float]
    stiffness: tuple[float, float, float, float, float, float]
    lead: float = 0.0
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class LoadPoint:
    """Where and along what the static load is applied: a point of ``body`` [m], a unit direction."""

    body: str
    point_world: tuple[float, float, float]
    direction: tuple[float, float, float]


@dataclass(frozen=True)
class Workpiece:
    """A solid cube on the table top.

    Attributes:
        mass: [kg] (> 0).
        at: [m] (u, v) of its centre from the table centre in the table plane.
        side: [m] cube side.
    """

    mass: float
    at: tuple[float, float] = (0.0, 0.0)
    side: float = 0.15


@dataclass(frozen=True)
class Layout:
    """Everything the models need: bodies, springs and the static load point."""

    machine_name: str
    stroke: float
    support: str
    bodies: tuple[Body, ...]
    bushings: tuple[Bushing, ...]
    load: LoadPoint
    workpiece: Workpiece | None
    segments: int = 3

    def body(self, name: str) -> Body:
        return next(b for b in self.bodies if b.name == name)


# ----------------------------------------------------------------------------- inertias
def cylinder_x_inertia(mass: float, diameter: float, length: float) -> np.ndarray:
    """3x3 form of :func:`bs_pin.model.rigid.cylinder_x_principal` [kg*m^2]."""
    return np.diag(cylinder_x_principal(mass, diameter, length))


def box_inertia(mass: float, lx: float, ly: float, lz: float) -> np.ndarray:
    """3x3 form of :func:`bs_pin.model.rigid.box_principal` [kg*m^2]."""
    return np.diag(box_principal(mass, lx, ly, lz))


ROTOR = "motor_rotor"  # the motor's rotor body (coupling.motor = "servo" only)


def body_kind(name: str) -> str:
    """``"screw"`` for a screw body (its name starts with ``screw``), ``"rotor"`` for the motor's
    rotor, else ``"table"``: the one rule that tells the bodies apart, for layouts and for URDFs
    read back."""
    if name.startswith("screw"):
        return "screw"
    return "rotor" if name == ROTOR else "table"


def marker_radius(layout: "Layout") -> float:
    """[m] the drawn radius of a spring marker: a little thicker than the screw (2 cm without one)."""
    diameters = [p.dims[0] for b in layout.bodies if b.kind == "screw" for p in b.parts if p.shape == "cylinder_x"]
    return 0.6 * max(diameters) if diameters else 0.02


def workpiece_bounds(machine: Machine, side: float) -> tuple[float, float]:
    """Largest |u|, |v| [m] of the centre of a cube of ``side`` [m] that keeps it on the table:
    (L/2 - a/2, W/2 - a/2) for a table of length L and width W."""
    return machine.table.size[0] / 2.0 - side / 2.0, machine.table.size[1] / 2.0 - side / 2.0


def centre_of_gravity(parts: tuple[Part, ...]) -> tuple[float, float, float]:
    """Mass-weighted mean of the parts' centres [m] (the paper's eq. 11)."""
    if len(parts) == 1:  # exactly its own centre (m c / m may be off by one ulp)
        return tuple(float(v) for v in parts[0].centre_world)  # type: ignore[return-value]
    total = sum(p.mass for p in parts)
    c = sum(p.mass * np.asarray(p.centre_world) for p in parts) / total
    return tuple(float(v) for v in c)  # type: ignore[return-value]


def _tuple3x3(a: np.ndarray) -> tuple[tuple[float, float, float], ...]:
    return tuple(tuple(float(v) for v in row) for row in a)  # type: ignore[return-value]


# ------------------------------------------------------------------------------ checks
def check_stroke(machine: Machine, stroke: float) -> float:
    """The nut-centre position, checked against ``[stroke.min, stroke.max]`` [m]."""
    if not is_finite_number(stroke):
        raise StrokeError(stroke, machine.stroke.min, machine.stroke.max, "must be a finite number")
    if not machine.stroke.min <= stroke <= machine.stroke.max:
        raise StrokeError(float(stroke), machine.stroke.min, machine.stroke.max,
                          _mm_slip(stroke, machine.stroke.min <= stroke / 1000.0 <= machine.stroke.max))
    return float(stroke)


def _bound(x: float) -> float:
    """A limit for a message, without the float noise of a subtraction (to 1e-12 m)."""
    return round(x, 12)


def check_workpiece(machine: Machine, workpiece: Workpiece) -> Workpiece:
    """A workpiece of positive mass and side whose footprint lies on the table top."""
    for field, value in (("mass", workpiece.mass), ("side", workpiece.side)):
        if not is_finite_number(value) or value <= 0:
            raise WorkpieceError(field, value, "must be a positive finite number "
                                 + ("[kg]" if field == "mass" else "[m]"))
    half_l, half_w = machine.table.size[0] / 2.0, machine.table.size[1] / 2.0
    if workpiece.side > 2.0 * min(half_l, half_w):
        raise WorkpieceError("side", workpiece.side, "the cube must fit on the table top: "
                             f"side <= {2.0 * min(half_l, half_w)!r} m"
                             + _bracketed(_mm_slip(workpiece.side, workpiece.side / 1000.0 <= 2.0 * min(half_l, half_w))))
    if not isinstance(workpiece.at, (tuple, list)) or len(workpiece.at) != 2:
        raise WorkpieceError("at", workpiece.at, "must be (u, v), 2 finite numbers [m]")
    u, v = workpiece.at
    for field, value in (("at[0] (u)", u), ("at[1] (v)", v)):
        if not is_finite_number(value):
            raise WorkpieceError(field, value, "must be a finite number [m]")
    half_a = workpiece.side / 2.0
    if abs(u) + half_a > half_l + 1e-12:
        raise WorkpieceError("at[0] (u)", u, f"the cube (side {workpiece.side!r} m) must stay on "
                             f"the table: |u| <= {_bound(half_l - half_a)!r} m"
                             + _bracketed(_mm_slip(u, abs(u) / 1000.0 + half_a <= half_l)))
    if abs(v) + half_a > half_w + 1e-12:
        raise WorkpieceError("at[1] (v)", v, f"the cube (side {workpiece.side!r} m) must stay on "
                             f"the table: |v| <= {_bound(half_w - half_a)!r} m"
                             + _bracketed(_mm_slip(v, abs(v) / 1000.0 + half_a <= half_w)))
    return workpiece


def _mm_slip(value: float, fits_in_mm: bool) -> str:
    """The likely slip of a length of a metre or more that would fit read as millimetres, for a
    message ("" for none)."""
    if not (fits_in_mm and abs(value) >= 1.0):
        return ""
    return f"in mm? lengths are in metres: {value / 1000.0:g} m, or say '{value:g} mm'"


def _bracketed(note: str) -> str:
    return f" ({note})" if note else ""


# ------------------------------------------------------------------------------ layout
SCREW_RGBA = (0.55, 0.58, 0.62, 1.0)
NUT_RGBA = (0.85, 0.55, 0.15, 1.0)
TABLE_RGBA = (0.20, 0.40, 0.75, 1.0)
WORKPIECE_RGBA = (0.75, 0.20, 0.20, 1.0)
PAPER_SEGMENTS = 3
MAX_SEGMENTS = 1000


def check_segments(segments: int) -> int:
    """N rigid screw bodies: 3 (the paper) or a refined screw with 4 <= N <= MAX_SEGMENTS."""
    if isinstance(segments, bool) or not isinstance(segments, int) or not 3 <= segments <= MAX_SEGMENTS:
        raise ConfigError("segments", segments, f"must be an integer in [3, {MAX_SEGMENTS}] "
                          "(3: the paper's three-block screw)")
    return segments


def cantilever_stiffness(machine: Machine, length):
    """Screw segment of free length l as a cantilever (docs/model.md, "Springs"; the paper's K_s):

    (EA/l, 3EI/l^3, 3EI/l^3, GJ/l, EI/l, EI/l) with A = pi d^2/4, I = pi d^4/64, J = 2I.
    ``length`` may be an array [m]; so are the six stiffnesses then.
    """
    s = machine.screw
    area, second_moment, polar = circular_section(s.diameter)
    e, g = s.youngs_modulus, s.shear_modulus
    bending = 3.0 * e * second_moment / length**3
    tilt = e * second_moment / length
    return (e * area / length, bending, bending, g * polar / length, tilt, tilt)


def rfe_stiffness(machine: Machine, length):
    """Spring of one rigid-finite-element step of length D (Timoshenko beam):

    (EA/D, k GA/D, k GA/D, GJ/D, EI/D, EI/D), shear factor k = 6(1 + nu)/(7 + 6 nu) of a solid
    circle (Cowper), nu = E/2G - 1.
    """
    s = machine.screw
    area, second_moment, polar = circular_section(s.diameter)
    e, g = s.youngs_modulus, s.shear_modulus
    nu = e / (2.0 * g) - 1.0
    shear = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu) * g * area / length
    return (e * area / length, shear, shear, g * polar / length,
            e * second_moment / length, e * second_moment / length)


@dataclass(frozen=True)
class PartBatch:
    """One part over n configurations: mass (n,) [kg], centre (n, 3) [m], principal inertia
    (n, 3) [kg*m^2] about world axes (every part is axis-aligned), dims (n, k) [m]."""

    name: str
    body: str
    shape: str
    rgba: tuple[float, float, float, float]
    mass: np.ndarray
    centre: np.ndarray
    inertia: np.ndarray
    dims: np.ndarray


@dataclass(frozen=True)
class BushingBatch:
    """One spring over n configurations: point (n, 3) [m], stiffness (n, 6) [N/m, N*m/rad]."""

    name: str
    kind: str
    body_a: str
    body_b: str
    point: np.ndarray
    stiffness: np.ndarray
    lead: float = 0.0


@dataclass(frozen=True)
class LayoutBatch:
    """The layout of n configurations at once (same bodies and springs in each), as arrays.

    :func:`build_layout` is this with n = 1, so the scalar and the batched models are one code.
    """

    machine_name: str
    support: str
    segments: int
    strokes: np.ndarray
    body_names: tuple[str, ...]
    body_kinds: tuple[str, ...]
    parts: tuple[PartBatch, ...]
    bushings: tuple[BushingBatch, ...]
    workpieces: tuple[Workpiece | None, ...]

    def reference_points(self) -> dict[str, np.ndarray]:
        """Centre of gravity (n, 3) [m] of each body's parts (eq. 11)."""
        out = {}
        by_body: dict[str, list[PartBatch]] = {body: [] for body in self.body_names}
        for p in self.parts:
            by_body[p.body].append(p)
        for body in self.body_names:
            parts = by_body[body]
            mass = sum(p.mass for p in parts)
            out[body] = sum(p.mass[:, None] * p.centre for p in parts) / mass[:, None]
        return out

    def mass_properties(self) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """(m (n,) [kg], c (n, 3) [m], I_c (n, 3, 3) [kg*m^2]) of each body's parts together
        (eq. 11 and 12): I_c = sum I_p + m_p (|d|^2 E - d d^T), d = c_p - c."""
        refs, eye3 = self.reference_points(), np.eye(3)
        by_body: dict[str, list[PartBatch]] = {body: [] for body in self.body_names}
        for p in self.parts:
            by_body[p.body].append(p)
        out = {}
        for body, parts in by_body.items():
            inertia = np.zeros((len(self.strokes), 3, 3))
            for p in parts:
                d = p.centre - refs[body]
                inertia += (p.inertia[:, :, None] * eye3 + p.mass[:, None, None]
                            * ((d * d).sum(axis=1)[:, None, None] * eye3 - d[:, :, None] * d[:, None, :]))
            out[body] = (sum(p.mass for p in parts), refs[body], inertia)
        return out

    def configurations(self, i: int, j: int) -> LayoutBatch:
        """Configurations i..j-1 of the batch."""
        if i == 0 and j == len(self.strokes):
            return self
        return self.select(np.arange(i, j))

    def select(self, which: np.ndarray) -> LayoutBatch:
        """The configurations ``which`` (an integer index array) of the batch, in that order."""
        k = np.asarray(which, dtype=int)
        parts = tuple(replace(p, mass=p.mass[k], centre=p.centre[k], inertia=p.inertia[k], dims=p.dims[k])
                      for p in self.parts)
        springs = tuple(replace(b, point=b.point[k], stiffness=b.stiffness[k]) for b in self.bushings)
        return replace(self, strokes=self.strokes[k], parts=parts, bushings=springs,
                       workpieces=tuple(self.workpieces[int(i)] for i in k))

    def at(self, i: int) -> Layout:
        """Configuration i as a plain :class:`Layout`."""
        def vec(a: np.ndarray) -> tuple[float, ...]:
            return tuple(float(x) for x in a)

        wp = self.workpieces[i]
        parts = [Part(p.name, float(p.mass[i]), vec(p.centre[i]),  # type: ignore[arg-type]
                      _tuple3x3(np.diag(p.inertia[i])), p.shape, vec(p.dims[i]), p.rgba)
                 for p in self.parts if wp is not None or p.name != "workpiece"]
        owner = {p.name: p.body for p in self.parts}  # one pass: a refined screw has 1000 bodies
        by_body: dict[str, list[Part]] = {name: [] for name in self.body_names}
        for p in parts:
            by_body[owner[p.name]].append(p)
        bodies = []
        for name, kind in zip(self.body_names, self.body_kinds):
            own = tuple(by_body[name])
            bodies.append(Body(name, kind, centre_of_gravity(own), own))
        bushings = tuple(Bushing(b.name, b.kind, b.body_a, b.body_b, vec(b.point[i]),  # type: ignore[arg-type]
                                 vec(b.stiffness[i]), b.lead) for b in self.bushings)  # type: ignore[arg-type]
        table = next(b for b in bodies if b.name == "table")
        return Layout(self.machine_name, float(self.strokes[i]), self.support, tuple(bodies), bushings,
                      LoadPoint(table.name, table.reference_world, (1.0, 0.0, 0.0)), wp, self.segments)


def far_end_springs(machine: Machine, support: str) -> tuple[float, ...]:
    """The six stiffnesses of bearing 2 under a mounting (docs/model.md, "Springs"): the far
    bearing's, all of them fixed-fixed, its axial released fixed-floating (fixed-supported), none
    fixed-free (no bearing).

    Raises:
        ConfigError: a mounting the machine cannot take (:attr:`Machine.mountings`: fixed-fixed
            on a radial-only far bearing).
    """
    support = check_support(support)
    if support not in machine.mountings:
        raise ConfigError("support", support, "the far bearing carries no axial load (far_bearing.axial = 0, a "
                          "radial-only bearing): mount it fixed-floating (fixed-supported)")
    if support == "fixed-free":
        return (0.0,) * 6
    far = machine.far_end_bearing
    return ((far.axial if support == "fixed-fixed" else 0.0), far.radial, far.radial, 0.0, far.tilt, far.tilt)


def _screw_part(machine: Machine, name: str, x0: np.ndarray, x1: np.ndarray, rgba) -> PartBatch:
    # the screw's mass and rotary inertia (and its drawing) use its mass diameter, its springs the
    # root diameter (rfe_stiffness, cantilever_stiffness): the two differ for a threaded screw
    d, rho = machine.screw.mass_d, machine.screw.density
    length = x1 - x0
    mass = rho * math.pi * d**2 / 4.0 * length
    zeros = np.zeros_like(length)
    return PartBatch(name, name, "cylinder_x", rgba, mass, np.stack([(x0 + x1) / 2.0, zeros, zeros], axis=1),
                     np.stack(cylinder_x_principal(mass, d, length), axis=1),
                     np.stack([np.full_like(length, d), length], axis=1))


NUT_CONTACT_POINTS = 5  # n_c of nut.screw_contact = "distributed"


def contact_points(machine: Machine, stroke):
    """The x [m] of the nut's contact points on the screw, by ``nut.screw_contact``: none for
    ``"rigid"`` (the nut block is rigid), ``[s]`` for ``"centre"``, and for ``"distributed"``
    the midpoints of NUT_CONTACT_POINTS equal parts of [s - l_n/2, s + l_n/2]."""
    contact = machine.nut.screw_contact
    if contact == "rigid":
        return []
    if contact == "centre":
        return [stroke]
    ln, n = machine.nut.length, NUT_CONTACT_POINTS
    return [stroke - ln / 2.0 + (j - 0.5) * ln / n for j in range(1, n + 1)]


def min_segments(machine: Machine) -> int:
    """The fewest screw bodies N the nut contact allows: 3 for ``"rigid"``, 4 for ``"centre"``,
    NUT_CONTACT_POINTS + 2 for ``"distributed"`` (a body per contact point and at least one
    rigid-finite-element step on each side)."""
    return {"rigid": PAPER_SEGMENTS, "centre": 4, "distributed": NUT_CONTACT_POINTS + 2}[machine.nut.screw_contact]


def check_contact(machine: Machine, segments: int) -> None:
    """A refined screw (N >= :func:`min_segments`) for a contact other than ``"rigid"``."""
    low = min_segments(machine)
    if segments < low:
        raise ConfigError("segments", segments, f"nut.screw_contact = {machine.nut.screw_contact!r} needs a "
                          f"refined screw of at least {low} bodies (3 is the paper's rigid nut block)")


def _screw_names(segments: int, contacts: int = 0) -> tuple[list[str], int]:
    """Body names of the screw, left to right, and the number left of the nut.

    ``contacts``: 0 for the rigid nut block (one ``screw_nut``), 1 for the centre contact (one
    ``screw_nut``), m > 1 for distributed contacts (``screw_nut_1..m``)."""
    if segments == PAPER_SEGMENTS and contacts == 0:
        return ["screw_left", "screw_nut", "screw_right"], 1
    nut = ["screw_nut"] if contacts <= 1 else [f"screw_nut_{j}" for j in range(1, contacts + 1)]
    outer = segments - len(nut)
    n_left = (outer + 1) // 2  # ceil(outer / 2); rigid and centre: ceil((N - 1) / 2)
    n_right = outer - n_left
    return ([f"screw_left_{k}" for k in range(1, n_left + 1)] + nut
            + [f"screw_right_{k}" for k in range(1, n_right + 1)]), n_left


def _screw(machine: Machine, x_left: np.ndarray, x_right: np.ndarray,
           segments: int, contacts: list[np.ndarray] | None = None) -> tuple[list[PartBatch], list[BushingBatch]]:
    """The screw bodies and the springs between them.

    N = 3, the paper: left block [0, s - l_n/2], nut block, right block, joined by two cantilever
    springs at the nut block's ends. N >= 4, rigid finite elements (Wittbrodt et al.): each free
    length l is cut into n steps D = l/n with a :func:`rfe_stiffness` spring at the middle of each
    step; bodies lie between spring points (half steps at the bearings; the half steps next to
    the nut belong to the nut body); n_left = ceil((N - 1)/2), n_right = N - 1 - n_left.

    With ``contacts`` (the m contact points x_1 < .. < x_m of a screw flexible through the nut),
    the free lengths are [0, x_1], [x_j, x_j+1] (one step each) and [x_m, L]: each contact point
    is the junction of two half steps inside its own body ``screw_nut`` (m = 1) or
    ``screw_nut_j``; n_left = ceil((N - m)/2), n_right = N - m - n_left. ``x_left`` and
    ``x_right`` are then x_1 and x_m.
    """
    span = machine.screw.span
    m = len(contacts or [])
    names, n_left = _screw_names(segments, m)
    n_right = len(names) - max(m, 1) - n_left
    if segments == PAPER_SEGMENTS and m == 0:
        cuts = [x_left, x_right]
        stiffness = [cantilever_stiffness(machine, x_left), cantilever_stiffness(machine, span - x_right)]
        spring_names = ["segment_1", "segment_2"]
    else:
        d_left, d_right = x_left / n_left, (span - x_right) / n_right
        inner = [(a + b) / 2.0 for a, b in zip((contacts or [])[:-1], (contacts or [])[1:])]
        cuts = ([(k - 0.5) * d_left for k in range(1, n_left + 1)] + inner
                + [x_right + (k - 0.5) * d_right for k in range(1, n_right + 1)])
        stiffness = ([rfe_stiffness(machine, d_left)] * n_left
                     + [rfe_stiffness(machine, b - a) for a, b in zip((contacts or [])[:-1], (contacts or [])[1:])]
                     + [rfe_stiffness(machine, d_right)] * n_right)
        spring_names = ([f"segment_left_{k}" for k in range(1, n_left + 1)]
                        + [f"segment_nut_{j}" for j in range(1, len(inner) + 1)]
                        + [f"segment_right_{k}" for k in range(1, n_right + 1)])
    zeros = np.zeros_like(x_left)
    edges = [zeros, *cuts, np.full_like(x_left, span)]
    parts = [_screw_part(machine, name, x0, x1, NUT_RGBA if name.startswith("screw_nut") else SCREW_RGBA)
             for name, x0, x1 in zip(names, edges[:-1], edges[1:])]
    springs = [BushingBatch(spring_name, "segment", names[k], names[k + 1],
                            np.stack([x, zeros, zeros], axis=1), np.stack(k6, axis=1))
               for k, (spring_name, x, k6) in enumerate(zip(spring_names, cuts, stiffness))]
    return parts, springs


ROTOR_RGBA = (0.35, 0.35, 0.40, 1.0)
ROTOR_DIAMETER_OF_SCREW = 3.0  # the rotor is drawn (and its mass placed) as a cylinder this x the screw


def _rotor_part(machine: Machine, n: int) -> PartBatch:
    """The motor's rotor, with the coupling's own inertia on it: a solid cylinder along x left of
    the screw (x < 0) whose polar inertia is rotor_inertia + coupling.inertia [kg*m^2]. Only its
    polar inertia is given; its mass, m = 8 I / d^2 for the drawn diameter d, only makes its
    translations (held by the motor's bearings) well posed, far above the modes of interest."""
    inertia = machine.motor.rotor_inertia + (machine.coupling.inertia or 0.0)
    d = ROTOR_DIAMETER_OF_SCREW * machine.screw.diameter
    length = 2.0 * d
    mass = 8.0 * inertia / d**2
    principal = cylinder_x_principal(mass, d, length)
    return PartBatch(ROTOR, ROTOR, "cylinder_x", ROTOR_RGBA, np.full(n, mass),
                     _constant(n, (-length / 2.0, 0.0, 0.0)), _constant(n, principal), _constant(n, (d, length)))


def _constant(n: int, values) -> np.ndarray:
    return np.tile(np.asarray(values, dtype=float), (n, 1))


def _check_workpieces(machine: Machine, workpieces: list[Workpiece | None]) -> None:
    """check_workpiece on each, with a vectorised pass first (a sweep has thousands)."""
    present = [wp for wp in workpieces if wp is not None]
    if not present:
        return
    try:
        values = np.array([(wp.mass, wp.side, wp.at[0], wp.at[1]) for wp in present], dtype=float)
        half_l, half_w = machine.table.size[0] / 2.0, machine.table.size[1] / 2.0
        sides = values[:, 1]
        fine = bool(np.all(np.isfinite(values)) and np.all(values[:, :2] > 0)
                    and np.all(sides <= 2.0 * min(half_l, half_w))
                    and np.all(np.abs(values[:, 2]) + sides / 2.0 <= half_l + 1e-12)
                    and np.all(np.abs(values[:, 3]) + sides / 2.0 <= half_w + 1e-12)
                    and all(type(wp.mass) in (float, int, np.float64) for wp in present))
    except (TypeError, ValueError, IndexError):
        fine = False
    if not fine:  # find the first bad one and say what is wrong with it
        for wp in present:
            check_workpiece(machine, wp)


def workpieces_per_stroke(workpieces: Workpiece | Sequence[Workpiece | None] | None,
                          n: int) -> list[Workpiece | None]:
    """One entry per stroke of n: None (no workpiece anywhere), one workpiece for every stroke,
    or one per stroke (None: none there)."""
    if workpieces is None or isinstance(workpieces, Workpiece):
        return [workpieces] * n
    out = list(workpieces)
    if len(out) != n:
        raise ArgumentError(f"workpiece: {len(out)} workpieces for {n} strokes; give one workpiece, or one "
                            "per stroke", "workpiece", len(out), "one workpiece, or one per stroke")
    return out


def build_layout_batch(machine: Machine, strokes, support: str = "fixed-fixed",
                       workpieces: list[Workpiece | None] | None = None,
                       segments: int = PAPER_SEGMENTS) -> LayoutBatch:
    """Bodies and springs of n configurations of the feed axis (docs/model.md, "Bodies", "Springs"), as arrays.

    Args:
        machine: The machine description.
        strokes: Nut-centre x of each configuration [m], within ``[stroke.min, stroke.max]``.
        support: ``"fixed-fixed"``, ``"fixed-floating"`` (``"fixed-supported"``: bearing 2 without axial
            stiffness) or ``"fixed-free"`` (no bearing 2).
        workpieces: One per configuration (None: no workpiece); the same side for all.
        segments: Rigid screw bodies N: 3 is the paper's model, N >= 4 the refined screw.
    """
    s = np.array([check_stroke(machine, x) for x in np.atleast_1d(np.asarray(strokes, dtype=object))],
                 dtype=float)
    n = len(s)
    support = check_support(support)
    check_segments(segments)
    workpieces = workpieces_per_stroke(workpieces, n)
    _check_workpieces(machine, workpieces)
    span, ln = machine.screw.span, machine.nut.length
    x_left, x_right = s - ln / 2.0, s + ln / 2.0
    bad = (x_left <= 0.0) | (x_right >= span)
    if bad.any():
        raise StrokeError(float(s[bad][0]), ln / 2.0, span - ln / 2.0, "a screw segment would have no length")
    check_contact(machine, segments)
    contacts = contact_points(machine, s)
    if contacts:  # the screw flexible through the nut: the free lengths end at the contact points
        parts, screw_springs = _screw(machine, contacts[0], contacts[-1], segments, contacts)
    else:
        parts, screw_springs = _screw(machine, x_left, x_right, segments)
    first, last = parts[0].name, parts[-1].name

    t = machine.table
    ox, oy = t.nut_offset
    table_centre = np.stack([s - ox, np.full(n, -oy), np.full(n, t.cog_height)], axis=1)
    parts.append(PartBatch("table", "table", "box", TABLE_RGBA, np.full(n, t.mass), table_centre,
                           _constant(n, np.diag(box_inertia(t.mass, *t.size))), _constant(n, t.size)))
    with_wp = [wp for wp in workpieces if wp is not None]
    if with_wp:
        side = with_wp[0].side
        if any(wp.side != side for wp in with_wp):
            raise ArgumentError("a batch of configurations takes one workpiece side",
                                "workpieces", workpieces, "one workpiece side for the whole batch")
        mass = np.array([wp.mass if wp is not None else 0.0 for wp in workpieces])
        at = np.array([wp.at if wp is not None else (0.0, 0.0) for wp in workpieces], dtype=float)
        centre = np.stack([table_centre[:, 0] + at[:, 0], table_centre[:, 1] + at[:, 1],
                           np.full(n, t.cog_height + t.size[2] / 2.0 + side / 2.0)], axis=1)
        parts.append(PartBatch("workpiece", "table", "box", WORKPIECE_RGBA, mass, centre,
                               np.stack(box_principal(mass, side, side, side), axis=1),
                               _constant(n, (side, side, side))))

    servo = machine.coupling.motor == "servo"
    b = machine.bearing
    bearing_1 = (b.axial, b.radial, b.radial, 0.0, b.tilt, b.tilt)
    bearing_2 = far_end_springs(machine, support)
    nut = machine.nut
    if nut.model == "lead":
        nut_k, lead = (nut.axial, nut.radial, nut.radial, 0.0, nut.tilt, nut.tilt), machine.screw.lead / (2 * math.pi)
    else:
        nut_k, lead = (nut.axial, nut.radial, nut.radial, nut.torsion, nut.tilt, nut.tilt), 0.0
    origin = _constant(n, (0.0, 0.0, 0.0))
    # each set's springs at its elastic centre, measured from its end of the screw towards the nut
    near_centre = _constant(n, (b.centre, 0.0, 0.0))
    far_centre = _constant(n, (span - machine.far_end_bearing.centre, 0.0, 0.0))
    bushings = [
        BushingBatch("bearing_1", "bearing", GROUND, first, near_centre, _constant(n, bearing_1)),
        BushingBatch("coupling", "coupling", ROTOR if servo else GROUND, first, origin,
                     _constant(n, (0.0, 0.0, 0.0, machine.coupling.torsion, 0.0, 0.0))),
        BushingBatch("bearing_2", "bearing", GROUND, last, far_centre, _constant(n, bearing_2)),
        *screw_springs,
        *_nut_springs(machine, s, contacts, nut_k, lead),
    ]
    if servo:
        parts.append(_rotor_part(machine, n))
        centre = parts[-1].centre
        bushings += [
            BushingBatch("servo", "servo", GROUND, ROTOR, centre,
                         _constant(n, (0.0, 0.0, 0.0, machine.motor.servo_stiffness, 0.0, 0.0))),
            BushingBatch("motor_bearings", "bearing", GROUND, ROTOR, centre,
                         _constant(n, (b.axial, b.radial, b.radial, 0.0, b.tilt, b.tilt))),
        ]
    g = machine.guides
    for i, (bx, by) in enumerate(g.blocks, start=1):
        point = np.stack([table_centre[:, 0] + bx, table_centre[:, 1] + by,
                          np.full(n, t.cog_height - g.depth)], axis=1)
        bushings.append(BushingBatch(f"guide_{i}", "guide", GROUND, "table", point,
                                     _constant(n, (0.0, g.lateral, g.normal, 0.0, 0.0, 0.0))))
    names = tuple(p.name for p in parts if p.body == p.name)
    kinds = tuple(body_kind(name) for name in names)
    return LayoutBatch(machine.name, support, segments, s, names, kinds, tuple(parts), tuple(bushings),
                       tuple(workpieces))


def _nut_springs(machine: Machine, s: np.ndarray, contacts: list[np.ndarray], nut_k, lead: float) -> list[BushingBatch]:
    """The nut spring(s) from the screw to the table (docs/model.md, "Nut contact"): one ``nut`` at
    (s, 0, 0) on ``screw_nut`` for the rigid and the centre contact; for the distributed one
    ``nut_1..n_c`` at the contact points on ``screw_nut_j``, each with 1/n_c of the axial, radial
    (and a diagonal nut's torsional) stiffness and no tilt: the tilt follows from the spread."""
    n = len(s)
    zeros = np.zeros(n)
    if machine.nut.screw_contact != "distributed":
        return [BushingBatch("nut", "nut", "screw_nut", "table", np.stack([s, zeros, zeros], axis=1),
                             _constant(n, nut_k), lead)]
    share = len(contacts)
    k = tuple(v / share for v in nut_k[:4]) + (0.0, 0.0)
    return [BushingBatch(f"nut_{j}", "nut", f"screw_nut_{j}", "table", np.stack([x, zeros, zeros], axis=1),
                         _constant(n, k), lead) for j, x in enumerate(contacts, start=1)]


def build_layout(machine: Machine, stroke: float, support: str = "fixed-fixed",
                 workpiece: Workpiece | None = None, segments: int = PAPER_SEGMENTS) -> Layout:
    """Bodies and bushings of the feed axis with the nut centre at x = ``stroke`` [m].

    See :func:`build_layout_batch` (this is its one-configuration case).
    """
    if not is_finite_number(stroke):
        check_stroke(machine, stroke)
    return build_layout_batch(machine, [stroke], support, [workpiece], segments).at(0)


def dof_labels(layout: Layout) -> list[tuple[str, str]]:
    """(body, component) of every coordinate, in layout order."""
    return [(b.name, c) for b in layout.bodies for c in COMPONENTS]


def stack_batches(batches: Sequence[LayoutBatch]) -> LayoutBatch:
    """Batches with the same bodies, parts and springs (of one machine, or of machines that
    differ in values: stiffnesses, masses, lengths) as one batch, in order: a sweep plan of
    one of them solves them all in one stacked call.

    Raises:
        ArgumentError: the batches differ in bodies, parts, springs, support, screw bodies
            or a spring's lead (the plan's one structural value).
    """
    first = batches[0]

    def layout_of(b: LayoutBatch) -> tuple:
        return (b.support, b.segments, b.body_names, tuple((p.name, p.body) for p in b.parts),
                tuple((s.name, s.body_a, s.body_b, s.lead) for s in b.bushings))

    for b in batches[1:]:
        if layout_of(b) != layout_of(first):
            raise ArgumentError(f"batch of {b.machine_name!r}: other bodies, parts, springs or leads than "
                                f"{first.machine_name!r}'s", "batches", b.machine_name,
                                "batches of one layout (values may differ)")
    parts = tuple(replace(p, **{f: np.concatenate([getattr(b.parts[i], f) for b in batches])
                                for f in ("mass", "centre", "inertia", "dims")})
                  for i, p in enumerate(first.parts))
    springs = tuple(replace(s, point=np.concatenate([b.bushings[i].point for b in batches]),
                            stiffness=np.concatenate([b.bushings[i].stiffness for b in batches]))
                    for i, s in enumerate(first.bushings))
    names = {b.machine_name for b in batches}
    return replace(first, machine_name=first.machine_name if len(names) == 1 else f"{len(names)} machines",
                   strokes=np.concatenate([b.strokes for b in batches]), parts=parts, bushings=springs,
                   workpieces=tuple(w for b in batches for w in b.workpieces))


def as_batch(layout: Layout) -> LayoutBatch:
    """One layout as a batch of one configuration (its parts axis-aligned, as every layout of
    :func:`build_layout` is): the inverse of :meth:`LayoutBatch.at`."""
    parts = []
    for body in layout.bodies:
        for p in body.parts:
            inertia = np.asarray(p.inertia_about_centre, dtype=float)
            if np.any(inertia != np.diag(np.diag(inertia))):
                raise ArgumentError(f"part {p.name!r}: a batch takes axis-aligned parts (a diagonal inertia)",
                                    "parts", p.name, "axis-aligned parts (a diagonal inertia)")
            parts.append(PartBatch(p.name, body.name, p.shape, p.rgba, np.array([p.mass]),
                                   np.array([p.centre_world], dtype=float), np.diag(inertia)[None, :],
                                   np.array([p.dims], dtype=float)))
    bushings = tuple(BushingBatch(b.name, b.kind, b.body_a, b.body_b, np.array([b.point_world], dtype=float),
                                  np.array([b.stiffness], dtype=float), b.lead) for b in layout.bushings)
    return LayoutBatch(layout.machine_name, layout.support, layout.segments, np.array([layout.stroke]),
                       tuple(b.name for b in layout.bodies), tuple(b.kind for b in layout.bodies),
                       tuple(parts), bushings, (layout.workpiece,))
