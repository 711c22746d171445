"""Machine + stroke + support + workpiece -> plain data: the bodies and the bushings.

This is the one place that knows where every body and every spring of the feed axis is
(MODEL.md, "Bodies" and "Springs"). The URDF writer, the lumped model, the FE model and the
viewer all read a :class:`Layout`; none of them re-derives a position or a stiffness.

Conventions: world frame x along the screw from bearing 1 (x = 0) to bearing 2 (x = span),
z up, y = z x x. Every moving body has 6 small-motion coordinates (ux, uy, uz, rx, ry, rz)
about its reference point (its centre of gravity, parts fixed to it included), world axes.
Stiffness vectors are (k_x, k_y, k_z, k_rx, k_ry, k_rz) in [N/m] and [N*m/rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, StrokeError, WorkpieceError
from .machine import Machine, check_support, is_finite_number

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
    row becomes delta_x + lead * delta_rx (the nut's screw-thread coupling).
    """

    name: str
    kind: str  # bearing, coupling, segment, nut, guide
    body_a: str
    body_b: str
    point_world: tuple[float, float, float]
    stiffness: tuple[float, float, float, float, float, float]
    lead: float = 0.0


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
    """Solid cylinder along x about its centre [kg*m^2]: Ixx = m d^2/8, Iyy = Izz = m(d^2/16 + l^2/12)."""
    axial = mass * diameter**2 / 8.0
    transverse = mass * (diameter**2 / 16.0 + length**2 / 12.0)
    return np.diag([axial, transverse, transverse])


def box_inertia(mass: float, lx: float, ly: float, lz: float) -> np.ndarray:
    """Solid box about its centre [kg*m^2]: Ixx = m(ly^2 + lz^2)/12, and cyclically."""
    return np.diag([mass * (ly**2 + lz**2), mass * (lx**2 + lz**2), mass * (lx**2 + ly**2)]) / 12.0


def centre_of_gravity(parts: tuple[Part, ...]) -> tuple[float, float, float]:
    """Mass-weighted mean of the parts' centres [m] (the paper's eq. 11)."""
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
        raise StrokeError(float(stroke), machine.stroke.min, machine.stroke.max)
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
                             f"side <= {2.0 * min(half_l, half_w)!r} m")
    if not isinstance(workpiece.at, (tuple, list)) or len(workpiece.at) != 2:
        raise WorkpieceError("at", workpiece.at, "must be (u, v), 2 finite numbers [m]")
    u, v = workpiece.at
    for field, value in (("at[0] (u)", u), ("at[1] (v)", v)):
        if not is_finite_number(value):
            raise WorkpieceError(field, value, "must be a finite number [m]")
    half_a = workpiece.side / 2.0
    if abs(u) + half_a > half_l + 1e-12:
        raise WorkpieceError("at[0] (u)", u, f"the cube (side {workpiece.side!r} m) must stay on "
                             f"the table: |u| <= {_bound(half_l - half_a)!r} m")
    if abs(v) + half_a > half_w + 1e-12:
        raise WorkpieceError("at[1] (v)", v, f"the cube (side {workpiece.side!r} m) must stay on "
                             f"the table: |v| <= {_bound(half_w - half_a)!r} m")
    return workpiece


# ------------------------------------------------------------------------------ layout
SCREW_RGBA = (0.55, 0.58, 0.62, 1.0)
NUT_RGBA = (0.85, 0.55, 0.15, 1.0)
TABLE_RGBA = (0.20, 0.40, 0.75, 1.0)
WORKPIECE_RGBA = (0.75, 0.20, 0.20, 1.0)


def _screw_body(machine: Machine, name: str, x0: float, x1: float, rgba) -> Body:
    d, rho = machine.screw.diameter, machine.screw.density
    length = x1 - x0
    mass = rho * math.pi * d**2 / 4.0 * length
    centre = ((x0 + x1) / 2.0, 0.0, 0.0)
    part = Part(name, mass, centre, _tuple3x3(cylinder_x_inertia(mass, d, length)),
                "cylinder_x", (d, length), rgba)
    return Body(name, "screw", centre, (part,))


def cantilever_stiffness(machine: Machine, length: float) -> tuple[float, ...]:
    """Screw segment of free length l as a cantilever (MODEL.md, paper eq. for K_s):

    (EA/l, 3EI/l^3, 3EI/l^3, GJ/l, EI/l, EI/l) with A = pi d^2/4, I = pi d^4/64, J = 2I.
    """
    s = machine.screw
    area = math.pi * s.diameter**2 / 4.0
    second_moment = math.pi * s.diameter**4 / 64.0
    e, g = s.youngs_modulus, s.shear_modulus
    bending = 3.0 * e * second_moment / length**3
    tilt = e * second_moment / length
    return (e * area / length, bending, bending, g * 2.0 * second_moment / length, tilt, tilt)


PAPER_SEGMENTS = 3
MAX_SEGMENTS = 400


def check_segments(segments: int) -> int:
    """N rigid screw bodies: 3 (the paper) or a refined screw with 4 <= N <= MAX_SEGMENTS."""
    if isinstance(segments, bool) or not isinstance(segments, int) or not 3 <= segments <= MAX_SEGMENTS:
        raise ConfigError("segments", segments, f"must be an integer in [3, {MAX_SEGMENTS}] "
                          "(3: the paper's three-block screw)")
    return segments


def _paper_screw(machine: Machine, x_left: float, x_right: float) -> tuple[list[Body], list[Bushing]]:
    """The paper's screw: left block, nut block, right block, two cantilever springs."""
    span = machine.screw.span
    bodies = [_screw_body(machine, "screw_left", 0.0, x_left, SCREW_RGBA),
              _screw_body(machine, "screw_nut", x_left, x_right, NUT_RGBA),
              _screw_body(machine, "screw_right", x_right, span, SCREW_RGBA)]
    springs = [Bushing("segment_1", "segment", "screw_left", "screw_nut", (x_left, 0.0, 0.0),
                       cantilever_stiffness(machine, x_left)),
               Bushing("segment_2", "segment", "screw_nut", "screw_right", (x_right, 0.0, 0.0),
                       cantilever_stiffness(machine, span - x_right))]
    return bodies, springs


def rfe_stiffness(machine: Machine, length: float) -> tuple[float, ...]:
    """Spring of one rigid-finite-element step of length Delta (Timoshenko beam):

    (EA/D, k GA/D, k GA/D, GJ/D, EI/D, EI/D), shear factor k = 6(1 + nu)/(7 + 6 nu) of a solid
    circle (Cowper), nu = E/2G - 1.
    """
    s = machine.screw
    area = math.pi * s.diameter**2 / 4.0
    second_moment = math.pi * s.diameter**4 / 64.0
    e, g = s.youngs_modulus, s.shear_modulus
    nu = e / (2.0 * g) - 1.0
    shear = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu) * g * area / length
    return (e * area / length, shear, shear, g * 2.0 * second_moment / length,
            e * second_moment / length, e * second_moment / length)


def _refined_screw(machine: Machine, x_left: float, x_right: float,
                   segments: int) -> tuple[list[Body], list[Bushing]]:
    """Rigid-finite-element screw (Wittbrodt et al.): each free length l is cut into n steps
    of length D = l/n; a spring of :func:`rfe_stiffness` sits at the middle of each step, and the
    rigid bodies lie between spring points (half steps at the bearings). The half steps next to
    the nut belong to the nut body. N = n_left + 1 + n_right, n_left = ceil((N - 1)/2).
    """
    span = machine.screw.span
    n_left = (segments - 1 + 1) // 2
    n_right = segments - 1 - n_left
    d_left, d_right = x_left / n_left, (span - x_right) / n_right
    cuts_left = [(k - 0.5) * d_left for k in range(1, n_left + 1)]  # spring points
    cuts_right = [x_right + (k - 0.5) * d_right for k in range(1, n_right + 1)]
    edges = [0.0, *cuts_left, *cuts_right, span]
    names = ([f"screw_left_{k}" for k in range(1, n_left + 1)] + ["screw_nut"]
             + [f"screw_right_{k}" for k in range(1, n_right + 1)])
    bodies = [_screw_body(machine, name, x0, x1, NUT_RGBA if name == "screw_nut" else SCREW_RGBA)
              for name, x0, x1 in zip(names, edges[:-1], edges[1:])]
    springs = []
    for k, x in enumerate(cuts_left + cuts_right):
        side, step = ("left", d_left) if k < n_left else ("right", d_right)
        index = k + 1 if k < n_left else k + 1 - n_left
        springs.append(Bushing(f"segment_{side}_{index}", "segment", names[k], names[k + 1],
                               (x, 0.0, 0.0), rfe_stiffness(machine, step)))
    return bodies, springs


def build_layout(machine: Machine, stroke: float, support: str = "fixed-fixed",
                 workpiece: Workpiece | None = None, segments: int = 3) -> Layout:
    """Bodies and bushings of the feed axis with the nut centre at x = ``stroke`` [m].

    Args:
        machine: The machine description.
        stroke: Nut-centre x [m], within ``[stroke.min, stroke.max]``.
        support: ``"fixed-fixed"`` or ``"fixed-floating"`` (bearing 2 without axial stiffness).
        workpiece: Optional cube on the table, rigidly fixed to it.
        segments: Rigid screw bodies N. 3 is the paper's model (two cantilever segments and the
            nut block); N >= 4 is the refined rigid-finite-element screw (:func:`_refined_screw`).
    """
    s = check_stroke(machine, stroke)
    check_support(support)
    if workpiece is not None:
        check_workpiece(machine, workpiece)
    span, ln = machine.screw.span, machine.nut.length
    x_left, x_right = s - ln / 2.0, s + ln / 2.0
    if x_left <= 0.0 or x_right >= span:
        raise StrokeError(s, ln / 2.0, span - ln / 2.0, "a screw segment would have no length")
    check_segments(segments)
    if segments == PAPER_SEGMENTS:
        screw_bodies, screw_springs = _paper_screw(machine, x_left, x_right)
    else:
        screw_bodies, screw_springs = _refined_screw(machine, x_left, x_right, segments)
    first, last = screw_bodies[0].name, screw_bodies[-1].name

    t = machine.table
    ox, oy = t.nut_offset
    table_centre = (s - ox, -oy, t.cog_height)
    table_part = Part("table", t.mass, table_centre,
                      _tuple3x3(box_inertia(t.mass, *t.size)), "box", tuple(t.size), TABLE_RGBA)
    parts: tuple[Part, ...] = (table_part,)
    if workpiece is not None:
        a = workpiece.side
        u, v = workpiece.at
        centre = (table_centre[0] + u, table_centre[1] + v, t.cog_height + t.size[2] / 2.0 + a / 2.0)
        parts += (Part("workpiece", workpiece.mass, centre,
                       _tuple3x3(box_inertia(workpiece.mass, a, a, a)), "box", (a, a, a),
                       WORKPIECE_RGBA),)
    table = Body("table", "table", centre_of_gravity(parts), parts)

    b = machine.bearing
    bearing_1 = (b.axial, b.radial, b.radial, 0.0, b.tilt, b.tilt)
    bearing_2 = ((b.axial if support == "fixed-fixed" else 0.0),) + bearing_1[1:]
    n = machine.nut
    if n.model == "lead":
        nut_k, lead = (n.axial, n.radial, n.radial, 0.0, n.tilt, n.tilt), machine.screw.lead / (2 * math.pi)
    else:
        nut_k, lead = (n.axial, n.radial, n.radial, n.torsion, n.tilt, n.tilt), 0.0
    g = machine.guides
    bushings = [
        Bushing("bearing_1", "bearing", GROUND, first, (0.0, 0.0, 0.0), bearing_1),
        Bushing("coupling", "coupling", GROUND, first, (0.0, 0.0, 0.0),
                (0.0, 0.0, 0.0, machine.coupling.torsion, 0.0, 0.0)),
        Bushing("bearing_2", "bearing", GROUND, last, (span, 0.0, 0.0), bearing_2),
        *screw_springs,
        Bushing("nut", "nut", "screw_nut", "table", (s, 0.0, 0.0), nut_k, lead),
    ]
    for i, (bx, by) in enumerate(g.blocks, start=1):
        point = (table_centre[0] + bx, table_centre[1] + by, t.cog_height - g.depth)
        bushings.append(Bushing(f"guide_{i}", "guide", GROUND, "table", point,
                                (0.0, g.lateral, g.normal, 0.0, 0.0, 0.0)))
    load = LoadPoint("table", table.reference_world, (1.0, 0.0, 0.0))
    return Layout(machine.name, s, support, (*screw_bodies, table), tuple(bushings), load, workpiece,
                  segments)


def dof_labels(layout: Layout) -> list[tuple[str, str]]:
    """(body, component) of every coordinate, in layout order."""
    return [(b.name, c) for b in layout.bodies for c in COMPONENTS]
