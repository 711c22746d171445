"""An independent finite-element model of the feed axis in OpenSeesPy (docs/model.md, "Findings": finding 7).

The lumped model idealises each free screw length as one cantilever spring
(EA/l, 3EI/l^3, 3EI/l^3, GJ/l, EI/l, EI/l) between rigid screw blocks. This module does not:
the screw is a continuous line of 3D Euler-Bernoulli beam elements with consistent mass,
and everything else is taken from the same :class:`~bs_pin.model.layout.Layout`:

- screw: ``elasticBeamColumn`` elements along x = 0 .. L with ``-cMass``, A = pi d^2/4,
  Iy = Iz = pi d^4/64, J = 2I, mass per length rho A (d and rho A from the layout's screw
  parts, E and G from the :class:`~bs_pin.model.machine.Screw`). Nodes at x = 0, s - ln/2, s,
  s + ln/2, L and every screw body's centre, refined in between. The ``segment`` bushings of the layout are NOT used:
  the beam itself is the screw, which is the point of the comparison.
- bearings, coupling, guides: ``zeroLength`` springs from fixed ground nodes, world axes,
  with the layout's stiffness vectors (zero entries omitted); a bearing whose elastic centre is
  off the screw's end acts there on a rigid arm (``rigidLink beam``) from the end's node.
- nut, diagonal (``nut.model = "diagonal"``): a ``zeroLength`` spring between the screw node at
  the nut point and a table node there, with the diagonal k = (kx, ky, kz, krx, kry, krz).
- nut, lead-coupled (``nut.model = "lead"``): a zeroLength element has a diagonal stiffness, so
  the thread is built from its geometry instead (:func:`lead_nut_springs`): ``LEAD_SPRINGS``
  springs at the ball-circle radius r, equally spaced around the screw, each along the normal
  of the thread in the axial-tangential plane, on rigid arms; the radial and tilt stiffness is a
  separate zeroLength spring. No row operation of the lumped derivation is used.
- table (+ workpiece): one rigid body. A massless master node at the moving centre of
  gravity, rigidly linked (``rigidLink beam``, Transformation handler) to a slave node at the
  nut point and at every guide point. Its mass and full 3x3 inertia about that centre
  (parallel-axis merged, :func:`bs_pin.model.rigid.merge_mass`) are carried by
  rigidly linked point masses (:func:`equivalent_point_masses`), because OpenSees nodal mass
  is diagonal and would drop the products of inertia of an off-centre workpiece.

M and K are read back from OpenSees (``GimmeMCK`` + ``printA``); the modes come from
``eigen`` and are mass-normalised here with that M. The default is ARPACK (``genBandArpack``,
n_modes < n_dofs). ``fullGenLapack`` returns every mode of a small model but needs care: its
vectors are not mass-orthonormal (OpenSees issue #184), and on the feed axis roundoff turns
degenerate y/z screw pairs high in the spectrum into complex eigenvalues that OpenSees
reports as -|lambda| and sorts first, so ``eigen('-fullGenLapack', n)`` returns garbage for
small n (see :func:`run_eigen` for the work-around).

What the engine checks showed (tests/engines/test_fe.py): ``elasticBeamColumn -cMass`` in OpenSeesPy
3.7 includes the torsional rotary inertia rho J per length (a clamped-free shaft gives
f = sqrt(G/rho)/(4L) within 0.03 % at 20 elements), so no nodal rotary mass is added. The
default lumped mass (no -cMass) has no rotational mass at all: a torsion-only model then has a
singular mass matrix. -cMass omits the bending rotary inertia rho I (Euler-Bernoulli): a
relative error of order (pi r / l)^2 / 2, about 0.05 % for the first lateral screw mode.

What the comparison shows on the reference machine (scripts/fe_check.py, docs/validation.md):
with the diagonal nut the feed mode is 1.8-3.7 % below the lumped one over the stroke, both
supports, almost all of it because the screw is flexible up to the nut centre here and rigid
over the nut block there (``rigid_nut`` brings it to 0.0-0.4 %); with the lead nut and
``rigid_nut`` it is within 0.93 %. The lateral screw modes are another matter: the three-block
model's lowest (rigid block rocking on the bearing tilt spring, ~44 Hz at s = 0.9 m) has no FE
counterpart; the FE's lowest lateral mode is ~124 Hz.

The nut contact (``nut.screw_contact``): ``rigid_nut=True`` is the rigid contact; a layout with
the centre or distributed contact is built with the beam through the nut and its nut springs
at beam nodes placed at their points (``rigid_nut=False``).

OpenSees keeps one global domain: every call wipes it before and after, so this module is not
thread-safe.
"""

from __future__ import annotations

import atexit
import contextlib
import math
import os
import sys
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ArgumentError, ModelError
from ..model.layout import COMPONENTS, GROUND, Body, Bushing, Layout
from ..model.machine import Screw
from ..model.rigid import merge_mass, point_transfer

DEFAULT_ELEMENTS_PER_METRE = 40.0
DEFAULT_N_MODES = 20
SOLVERS = ("fullGenLapack", "genBandArpack")
NUT_BODY = "screw_nut"
TABLE_BODY = "table"
VECXZ = (0.0, 0.0, 1.0)  # beam local z = world z, so local y = world y: Iy, Iz are world-aligned
POINT_TOL = 1e-9  # [m] two points closer than this are the same node position


# ----------------------------------------------------------------------------- results
def opensees() -> Any:
    """The ``openseespy.opensees`` module, imported on first use (OpenSees is optional).

    OpenSees prints "Process 0 Terminating" to the terminal when the process ends, after every
    result: once it is loaded, the process's stdout and stderr are sent to /dev/null at the very
    end (after Python's own output is flushed), so a command's output ends with its own last line.
    """
    import openseespy.opensees as ops

    global _SILENCED
    if not _SILENCED:
        atexit.register(_silence_at_exit)
        _SILENCED = True
    return ops


_SILENCED = False


def _silence_at_exit() -> None:
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    with contextlib.suppress(OSError):
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.dup2(null, 2)


@dataclass(frozen=True)
class SharedPoint:
    """A point whose 6 motions the FE result reports, and the lumped body it belongs to."""

    name: str  # "bearing_1", "screw_left_centre", "nut_screw", ..., "table"
    body: str  # layout body the point is a material point of
    point_world: tuple[float, float, float]  # [m]


@dataclass(frozen=True)
class FeResult:
    """Modes of the FE model.

    Attributes:
        frequencies_hz: [Hz] ascending, ``n_modes`` of them.
        shapes: mass-normalised mode values at the shared points, shape (6 x points, n_modes),
            rows labelled by ``labels``: [m] translations and [rad] rotations per sqrt(kg).
        labels: (point name, component) of each row of ``shapes``.
        points: the shared points (:func:`shared_points`): on the screw axis bearing 1
            (x = 0), the centres of the screw bodies but the nut block, the nut point (x = s)
            and bearing 2 (x = L); then the table's master node at the moving centre of gravity.
        load_response: g . phi of each mode, the mass-normalised displacement along the
            layout's load direction at its load point [m/sqrt(kg)] (the load sits on the table:
            u_P = u_c + theta x (P - c) from the table's master node c).
        feed_mode: index of the mode with the largest |load_response| (docs/model.md, "Load, feed mode and static stiffness").
        n_dofs: free equations of the FE model.
        n_elements: screw beam elements.
        eigen_residual: max over modes of |K phi - omega^2 M phi| / |K phi| with OpenSees' own
            M and K: a check that the eigen solution and the read-back matrices agree.
        nut_model: ``"lead"`` (the nut built of thread springs, :func:`lead_nut_springs`) or
            ``"diagonal"`` (a plain zeroLength nut).
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    labels: list[tuple[str, str]]
    points: tuple[SharedPoint, ...]
    load_response: np.ndarray
    feed_mode: int
    n_dofs: int
    n_elements: int
    eigen_residual: float
    nut_model: str

    @property
    def feed_mode_hz(self) -> float:
        """[Hz] frequency of the feed mode."""
        return float(self.frequencies_hz[self.feed_mode])


# ----------------------------------------------------------------- pure geometry / mass
@dataclass(frozen=True)
class ScrewSection:
    """A uniform piece of the screw (one screw body of the layout): x range [m], A [m^2],
    I [m^4], mass per length [kg/m]."""

    body: str
    x0: float
    x1: float
    area: float
    second_moment: float
    mass_per_length: float


def screw_sections(layout: Layout, screw: Screw) -> list[ScrewSection]:
    """The screw bodies of the layout (3 blocks, or N rigid elements) as beam sections in x order.

    rho A comes from the layout's parts (mass / length), the section (A, I) from the screw's
    root diameter; the parts' diameter (dims[0], the mass diameter) must agree with ``screw``
    (whose E and G the beam uses), else the caller passed another machine.
    The bodies must tile the screw without gaps.
    """
    sections = []
    for body in (b for b in layout.bodies if b.kind == "screw"):
        part = body.parts[0]
        diameter, length = part.dims[0], part.dims[1]
        centre = part.centre_world[0]
        if not math.isclose(diameter, screw.mass_d, rel_tol=1e-9):
            raise ModelError(f"layout screw diameter {diameter!r} m differs from the given screw's "
                             f"{screw.mass_d!r} m: pass the machine the layout was built from")
        d_root = screw.diameter
        sections.append(ScrewSection(body.name, centre - length / 2.0, centre + length / 2.0,
                                     math.pi * d_root**2 / 4.0, math.pi * d_root**4 / 64.0,
                                     part.mass / length))
    sections.sort(key=lambda sec: sec.x0)
    if any(abs(a.x1 - b.x0) > POINT_TOL for a, b in zip(sections[:-1], sections[1:])):
        raise ModelError("the layout's screw bodies leave gaps along x: not one continuous screw")
    return sections


def screw_stations(sections: list[ScrewSection], stroke: float,
                   elements_per_metre: float, points: tuple[float, ...] = ()) -> np.ndarray:
    """Node x positions [m]: every section end and centre, the nut centre and the other
    ``points`` (the nut's contact points), each interval split into
    ceil(length x elements_per_metre) equal elements (at least one)."""
    candidates = sorted({sections[0].x0, stroke, *points, *(s.x1 for s in sections),
                         *((s.x0 + s.x1) / 2.0 for s in sections)})
    keys = [candidates[0]]  # points closer than POINT_TOL are one node (a contact point is its
    for x in candidates[1:]:  # body's centre up to round-off): no element of length ~1e-17
        if x - keys[-1] > POINT_TOL:
            keys.append(x)
        elif x in (stroke, *points):
            keys[-1] = x  # the spring's own x wins
    xs = [keys[0]]
    for a, b in zip(keys[:-1], keys[1:]):
        n = max(1, math.ceil((b - a) * elements_per_metre - 1e-9))
        xs.extend(a + (b - a) * np.arange(1, n) / n)
        xs.append(b)  # the key point itself, not a + (b - a) with its rounding
    return np.array(xs)


def equivalent_point_masses(mass: float, inertia: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """Point masses (m_i, r_i) about the centre with the body's mass, first and second moments.

    The second-moment tensor S = sum m r r^T = tr(I)/2 E - I is split on its eigenvectors e_k
    (S_k >= 0 for a physical inertia): a pair m/4 at +-a_k e_k gives 2 (m/8) a_k^2 = S_k with
    a_k = sqrt(4 S_k / m), and m/4 stays at the centre. Then sum m_i = m, sum m_i r_i = 0 and
    sum m_i (|r_i|^2 E - r_i r_i^T) = I exactly, products of inertia included.
    """
    second = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    values, vectors = np.linalg.eigh(0.5 * (second + second.T))
    if values.min() < -1e-12 * max(values.max(), 1e-300):
        raise ModelError("inertia tensor violates the triangle inequality: not a rigid body")
    points = [(mass / 4.0, np.zeros(3))]
    for value, axis in zip(np.clip(values, 0.0, None), vectors.T):
        arm = math.sqrt(4.0 * value / mass) * axis
        points += [(mass / 8.0, arm), (mass / 8.0, -arm)]
    return points


def shared_points(layout: Layout, sections: list[ScrewSection]) -> tuple[SharedPoint, ...]:
    """Points on the screw axis, in x order: bearing 1, the centre of every screw body but the
    nut block, the nut point (x = s), bearing 2; then the table's moving centre of gravity.

    With the paper's three blocks: bearing_1, screw_left_centre, nut_screw,
    screw_right_centre, bearing_2, table. The block centres are the lumped model's own screw
    coordinates; without them a MAC cannot tell the screw's lateral modes apart (bearings and
    nut barely move in them).
    """
    first, last = sections[0], sections[-1]
    nut = next(sec.body for sec in sections if sec.x0 - POINT_TOL <= layout.stroke <= sec.x1 + POINT_TOL)
    axis = [SharedPoint("bearing_1", first.body, (first.x0, 0.0, 0.0)),
            SharedPoint("nut_screw", nut, (layout.stroke, 0.0, 0.0)),
            SharedPoint("bearing_2", last.body, (last.x1, 0.0, 0.0))]
    axis += [SharedPoint(f"{sec.body}_centre", sec.body, ((sec.x0 + sec.x1) / 2.0, 0.0, 0.0))
             for sec in sections if sec.body != NUT_BODY]
    axis.sort(key=lambda p: p.point_world[0])
    table = SharedPoint("table", TABLE_BODY, tuple(layout.body(TABLE_BODY).reference_world))
    return tuple(axis) + (table,)


def check_fe_layout(layout: Layout) -> None:
    """The FE model knows screw bodies, one table and a motor rotor; the nut springs join a
    screw body to the table (lead-coupled or not)."""
    names = {b.name for b in layout.bodies}
    others = [b.name for b in layout.bodies if b.kind not in ("screw", "rotor") and b.name != TABLE_BODY]
    if not any(b.kind == "screw" for b in layout.bodies) or TABLE_BODY not in names or others:
        raise ModelError(f"the FE model expects screw bodies and one {TABLE_BODY!r} body, got {sorted(names)}")
    for b in layout.bushings:
        if b.lead and (b.kind != "nut" or b.body_b != TABLE_BODY or b.body_a == GROUND):
            raise ModelError(f"bushing {b.name!r} is lead-coupled but is no nut from a screw body to the "
                             f"{TABLE_BODY!r}: the FE model builds the thread only there")


# ----------------------------------------------------------------- the lead-coupled nut
LEAD_SPRINGS = 3  # thread springs around the ball circle (>= 3: their lateral parts are isotropic)
TIE = 1e6  # stiffness of the ties of the nut's intermediate node, over the stiffness they carry
TIE_MASS = 1e-9  # [kg], and [kg*m^2] about each axis: the intermediate node's mass (M stays regular)


@dataclass(frozen=True)
class ThreadSpring:
    """One spring of the lead-coupled nut: at ``offset`` [m] from the nut point (on the ball
    circle), along the unit ``direction``, of ``stiffness`` [N/m]; ``radial`` is the unit vector
    from the axis to it (the second orientation vector of its zeroLength element)."""

    offset: tuple[float, float, float]
    direction: tuple[float, float, float]
    radial: tuple[float, float, float]
    stiffness: float


def lead_nut_springs(axial: float, lead: float, radius: float, count: int = LEAD_SPRINGS) -> list[ThreadSpring]:
    r"""The thread of a lead-coupled nut as ``count`` line springs on the ball circle.

    Derivation. Let the screw side (body a) and the nut side (body b) move by small rigid motions
    about the nut point C; their relative motion there is (du, dtheta). Spring i sits at
    rho_i = r e_r(phi_i), phi_i = 2 pi i / count, e_r = (0, cos phi, sin phi), and points along
    the unit n_i = (r e_x + L e_phi) / sqrt(r^2 + L^2), e_phi = (0, -sin phi, cos phi),
    L = p / 2 pi: the normal of the thread flank in the axial-tangential plane, i.e. the
    direction perpendicular to the helix tangent (-L e_x + r e_phi) of a thread whose turn
    moves the nut by +L per radian in the layout's sign (e = dx + L d(theta_x)). Its stretch
    is n_i . (du + dtheta x rho_i), and dtheta_x e_x x rho_i = r dtheta_x e_phi, so

    .. math::

        s_i = a (du_x + L\,d\theta_x) + a r (\sin\phi_i\,d\theta_y - \cos\phi_i\,d\theta_z)
              + b (\cos\phi_i\,du_z - \sin\phi_i\,du_y),
        \quad a = r / \sqrt{r^2 + L^2},\ b = L / \sqrt{r^2 + L^2}.

    With count >= 3 equally spaced springs (sum sin = sum cos = sum sin cos = 0,
    sum sin^2 = sum cos^2 = count/2) and stiffness k_h each, the energy is

    .. math::

        V = \frac12 k_h\,\mathrm{count}\,a^2 (du_x + L\,d\theta_x)^2
          + \frac12 k_h \frac{\mathrm{count}}{2} a^2 [(r\,d\theta_y - \frac{L}{r} du_y)^2
          + (\frac{L}{r} du_z - r\,d\theta_z)^2],

    so k_h = k_ax / (count a^2) = k_ax (r^2 + L^2) / (count r^2) gives exactly the lumped nut's
    axial term 1/2 k_ax (du_x + L dtheta_x)^2, and no coupling between the y and z planes. The
    second term, a lateral-tilt coupling of a helix (a line force has no pitch, so no set of
    positive line springs has the axial term alone), must not act: the springs therefore join
    the screw's ring to an intermediate node that follows the screw in du_y, du_z, dtheta_y,
    dtheta_z and the nut side in du_x, dtheta_x (ties of ``TIE`` times the stiffness they
    carry), so they see (du_x, dtheta_x) only. The radial and tilt stiffness of the nut is a
    separate zeroLength spring. The result does not depend on r (checked in tests/engines/test_fe.py).
    """
    if count < 3:
        raise ArgumentError(f"a lead nut needs at least 3 thread springs, not {count}",
                            "count", count, "at least 3 thread springs")
    if not (axial > 0 and radius > 0):
        raise ArgumentError("the thread springs need an axial stiffness > 0 and a radius > 0",
                            "axial", axial, "an axial stiffness > 0 and a radius > 0")
    norm = math.hypot(radius, lead)
    a = radius / norm
    springs = []
    for i in range(count):
        phi = 2.0 * math.pi * i / count
        c, s = math.cos(phi), math.sin(phi)
        springs.append(ThreadSpring((0.0, radius * c, radius * s),
                                    (radius / norm, -lead * s / norm, lead * c / norm),
                                    (0.0, c, s), axial / (count * a * a)))
    return springs


# ----------------------------------------------------------------- OpenSees construction
class _Tags:
    """Consecutive integer tags for OpenSees objects of one kind."""

    def __init__(self) -> None:
        self.last = 0

    def next(self) -> int:
        self.last += 1
        return self.last


@dataclass
class _Model:
    """Tags of the OpenSees objects that the result is read from."""

    screw_nodes: dict[float, int] = field(default_factory=dict)  # x [m] -> node
    master: int = 0  # table master node
    masters: dict[str, int] = field(default_factory=dict)  # rigid body (table, rotor) -> its master node
    slaves: set[int] = field(default_factory=set)  # nodes whose equations are a master's
    table_points: dict[tuple[object, ...], int] = field(default_factory=dict)
    free_nodes: list[int] = field(default_factory=list)  # other nodes that own equations (the nut's)
    n_elements: int = 0
    nodes: _Tags = field(default_factory=_Tags)
    elements: _Tags = field(default_factory=_Tags)
    materials: _Tags = field(default_factory=_Tags)


def _node(ops, m: _Model, xyz) -> int:
    tag = m.nodes.next()
    ops.node(tag, *(float(v) for v in xyz))
    return tag


def _add_screw(ops, m: _Model, sections: list[ScrewSection], stations: np.ndarray,
               screw: Screw) -> None:
    """Beam elements between consecutive stations, each with its section's properties.

    The polar constant J = 2I (solid circle); -cMass gives the consistent mass matrix, its
    torsional part rho J = rho A (J/A) per length included (checked in tests/engines/test_fe.py).
    That is the section's d^2/8 per unit mass, while the screw's metal (its mass diameter d_m,
    above the root diameter of the section) turns with d_m^2/8: the difference,
    rho A (d_m^2 - d^2)/8 per length, goes onto the nodes as rotary mass about x, half of each
    element's to either end (8.8 % on the torsion mode of a 32 x 10 screw without it).
    """
    ops.geomTransf("Linear", 1, *VECXZ)
    for x in stations:
        m.screw_nodes[float(x)] = _node(ops, m, (x, 0.0, 0.0))
    extra = screw.mass_d**2 - screw.diameter**2  # >= 0: the machine refuses a mass diameter below the root
    rotary = dict.fromkeys(m.screw_nodes.values(), 0.0)
    for a, b in zip(stations[:-1], stations[1:]):
        sec = next(s for s in sections if s.x0 - POINT_TOL <= (a + b) / 2.0 <= s.x1 + POINT_TOL)
        i_ = sec.second_moment
        ops.element("elasticBeamColumn", m.elements.next(), m.screw_nodes[float(a)],
                    m.screw_nodes[float(b)], sec.area, screw.youngs_modulus, screw.shear_modulus,
                    2.0 * i_, i_, i_, 1, "-mass", sec.mass_per_length, "-cMass")
        m.n_elements += 1
        half = 0.5 * (b - a) * sec.mass_per_length * extra / 8.0
        rotary[m.screw_nodes[float(a)]] += half
        rotary[m.screw_nodes[float(b)]] += half
    if extra > 0.0:
        for tag, inertia in rotary.items():
            ops.mass(tag, 0.0, 0.0, 0.0, inertia, 0.0, 0.0)


def _add_table(ops, m: _Model, table: Body) -> None:
    """Master node at the moving centre of gravity; mass and inertia as linked point masses."""
    mass, centre, inertia = merge_mass([p.mass for p in table.parts], [p.centre_world for p in table.parts],
                                       [p.inertia_about_centre for p in table.parts])
    m.master = _node(ops, m, centre)
    m.masters[table.name] = m.master
    for point_mass, arm in equivalent_point_masses(mass, inertia):
        tag = _node(ops, m, centre + arm)
        ops.mass(tag, point_mass, point_mass, point_mass, 0.0, 0.0, 0.0)
        ops.rigidLink("beam", m.master, tag)
        m.slaves.add(tag)


def _add_rotor(ops, m: _Model, rotor: Body) -> None:
    """The motor's rotor: one node at its centre of gravity carrying its mass and its inertia
    about that centre directly (a node mass has rotational terms: diagonal, the rotor is
    axis-aligned)."""
    mass, centre, inertia = merge_mass([p.mass for p in rotor.parts], [p.centre_world for p in rotor.parts],
                                       [p.inertia_about_centre for p in rotor.parts])
    tag = _node(ops, m, centre)
    ops.mass(tag, mass, mass, mass, *(float(v) for v in np.diag(inertia)))
    m.masters[rotor.name] = tag


def _table_node(ops, m: _Model, point, body: str = TABLE_BODY) -> int:
    """The rigid body's material point at ``point``: a slave node rigidly linked to its master
    (the master itself when the point is its centre)."""
    key = (body,) + tuple(round(float(v), 12) for v in point)
    if key not in m.table_points:
        tag = _node(ops, m, point)
        ops.rigidLink("beam", m.masters[body], tag)
        m.slaves.add(tag)
        m.table_points[key] = tag
    return m.table_points[key]


def _screw_node(m: _Model, point) -> int:
    x, y, z = point
    hit = [tag for xs, tag in m.screw_nodes.items() if abs(xs - x) <= POINT_TOL]
    if not hit or abs(y) > POINT_TOL or abs(z) > POINT_TOL:
        raise ModelError(f"spring point {tuple(point)} is not a node on the screw axis")
    return hit[0]


def _end_node(ops, m: _Model, body: str, point) -> int:
    """The node of ``body`` at ``point``: a new fixed node for the ground."""
    if body == GROUND:
        tag = _node(ops, m, point)
        ops.fix(tag, 1, 1, 1, 1, 1, 1)
        return tag
    if body in m.masters:
        return _table_node(ops, m, point, body)
    return _screw_node(m, point)


def _bearing_arm(ops, m: _Model, point) -> int:
    """The node of a bearing's elastic centre off the screw's end (``Bearing.centre``): on a rigid
    arm from the end's node, the middle of the set that the inner rings clamp."""
    end = min((min(m.screw_nodes), max(m.screw_nodes)), key=lambda x: abs(x - point[0]))
    if abs(end - point[0]) <= POINT_TOL:
        return m.screw_nodes[end]
    tag = _node(ops, m, point)
    ops.rigidLink("beam", m.screw_nodes[end], tag)
    m.slaves.add(tag)
    return tag


def _add_spring(ops, m: _Model, bushing: Bushing, radius: float) -> None:
    """A zeroLength element (world axes) with the bushing's non-zero stiffnesses; a lead-coupled
    bushing (the nut) as thread springs (:func:`_add_lead_nut`, ``radius`` [m] the ball circle);
    a bearing of the screw at its elastic centre (:func:`_bearing_arm`)."""
    a = _end_node(ops, m, bushing.body_a, bushing.point_world)
    if bushing.kind == "bearing" and bushing.body_b not in m.masters:
        b = _bearing_arm(ops, m, bushing.point_world)
    else:
        b = _end_node(ops, m, bushing.body_b, bushing.point_world)
    if bushing.lead:
        _add_lead_nut(ops, m, a, b, bushing.point_world, bushing.stiffness, bushing.lead, radius)
    else:
        _zero_length(ops, m, a, b, {i + 1: k for i, k in enumerate(bushing.stiffness)})


def _zero_length(ops, m: _Model, a: int, b: int, stiffness: dict[int, float]) -> None:
    """A zeroLength element from node a to node b, world axes, with the non-zero stiffnesses of
    ``stiffness`` (direction 1..6 -> [N/m] or [N*m/rad])."""
    dirs = [d for d, k in stiffness.items() if k != 0.0]
    if not dirs:
        return
    mats = []
    for d in dirs:
        mats.append(m.materials.next())
        ops.uniaxialMaterial("Elastic", mats[-1], float(stiffness[d]))
    ops.element("zeroLength", m.elements.next(), a, b, "-mat", *mats, "-dir", *dirs)


def _add_lead_nut(ops, m: _Model, screw: int, nut: int, point, stiffness, lead: float,
                  radius: float) -> None:
    """The lead-coupled nut between the screw node and the nut-side node at ``point``
    (:func:`lead_nut_springs`): thread springs from a ring rigidly linked to the screw node to a
    ring on an intermediate node, which is tied to the screw in y, z, ry, rz and to the nut side
    in x, rx; the radial and tilt (and any other) stiffness as a zeroLength spring beside."""
    if screw in m.slaves:
        raise ModelError("the lead nut's screw node is itself constrained (a rigid nut block): "
                         "its thread ring cannot hang from it")
    axial = float(stiffness[0])
    middle = _node(ops, m, point)
    ops.mass(middle, *(TIE_MASS,) * 6)
    m.free_nodes.append(middle)
    centre = np.asarray(point, dtype=float)
    for spring in lead_nut_springs(axial, lead, radius):
        ends = []
        for retained in (screw, middle):
            ends.append(_node(ops, m, centre + spring.offset))
            ops.rigidLink("beam", retained, ends[-1])
            m.slaves.add(ends[-1])
        material = m.materials.next()
        ops.uniaxialMaterial("Elastic", material, spring.stiffness)
        ops.element("zeroLength", m.elements.next(), *ends, "-mat", material, "-dir", 1,
                    "-orient", *spring.direction, *spring.radial)
    tilt = axial * radius**2
    _zero_length(ops, m, screw, middle, {2: TIE * axial, 3: TIE * axial, 5: TIE * tilt, 6: TIE * tilt})
    _zero_length(ops, m, middle, nut, {1: TIE * axial, 4: TIE * axial * lead**2})
    _zero_length(ops, m, screw, nut, {i + 1: k for i, k in enumerate(stiffness) if i > 0})


def _stiffen_nut(ops, m: _Model, nut: ScrewSection, stroke: float) -> None:
    """Make the screw inside the nut rigid: its nodes follow the nut-centre node.

    This is the lumped model's assumption (the screw_nut block is rigid over l_n); the
    beam elements inside keep their mass and lose their (now unused) flexibility.
    """
    centre = _screw_node(m, (stroke, 0.0, 0.0))
    for x, tag in m.screw_nodes.items():
        if tag != centre and nut.x0 - POINT_TOL <= x <= nut.x1 + POINT_TOL:
            ops.rigidLink("beam", centre, tag)
            m.slaves.add(tag)


def _build(ops, layout: Layout, sections: list[ScrewSection], screw: Screw,
           elements_per_metre: float, rigid_nut: bool) -> _Model:
    m = _Model()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    on_axis = tuple(float(b.point_world[0]) for b in layout.bushings if b.kind == "nut")
    _add_screw(ops, m, sections, screw_stations(sections, layout.stroke, elements_per_metre, on_axis), screw)
    if rigid_nut:
        _stiffen_nut(ops, m, next(sec for sec in sections if sec.body == NUT_BODY), layout.stroke)
    _add_table(ops, m, layout.body(TABLE_BODY))
    for rotor in (b for b in layout.bodies if b.kind == "rotor"):
        _add_rotor(ops, m, rotor)
    radius = screw.mass_d / 2.0  # the ball circle (the result does not depend on it)
    for bushing in layout.bushings:
        if bushing.kind != "segment":  # the beam replaces the lumped cantilever springs
            _add_spring(ops, m, bushing, radius)
    return m


# ----------------------------------------------------------------- OpenSees solution
def _read_matrix(ops, m_factor: float, k_factor: float) -> np.ndarray:
    """m_factor M + k_factor K of the free equations, via the GimmeMCK integrator."""
    ops.integrator("GimmeMCK", m_factor, 0.0, k_factor)
    ops.analysis("Transient")
    ops.analyze(1, 0.0)
    n = ops.systemSize()
    return np.array(ops.printA("-ret")).reshape(n, n)


def system_matrices(ops) -> tuple[np.ndarray, np.ndarray]:
    """(M, K) of the current OpenSees domain, rigid links condensed by Transformation."""
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.algorithm("Linear")
    mass = _read_matrix(ops, 1.0, 0.0)
    stiffness = _read_matrix(ops, 0.0, 1.0)
    return 0.5 * (mass + mass.T), 0.5 * (stiffness + stiffness.T)


def run_eigen(ops, n_modes: int, n_dofs: int, solver: str) -> tuple[np.ndarray, list[int]]:
    """(omega^2 [rad^2/s^2], 1-based OpenSees mode numbers) of the lowest ``n_modes`` modes.

    ARPACK (genBandArpack) returns them in order, mass-orthonormal, but needs
    n_modes < n_dofs. fullGenLapack (LAPACK dggev on the dense pencil) is asked for all modes:
    OpenSees' FullGenEigenSolver reports an eigenvalue that roundoff made complex (a split
    degenerate pair, e.g. the y/z screw modes far up the spectrum) as -|lambda| and sorts
    those first, so the positive ones are taken in ascending order, and a complex one below
    the highest mode kept is an error. Its console banner goes to /dev/null.
    """
    if solver not in SOLVERS:
        raise ArgumentError(f"solver must be one of {SOLVERS}, not {solver!r}", "solver", solver, f"one of {SOLVERS}")
    if solver == "genBandArpack":
        if n_modes >= n_dofs:
            raise ModelError(f"ARPACK needs n_modes < n_dofs = {n_dofs}; use fullGenLapack")
        values = np.array(ops.eigen("-genBandArpack", n_modes))
        return values, list(range(1, n_modes + 1))
    ops.logFile(os.devnull, "-noEcho")
    try:
        values = np.array(ops.eigen("-fullGenLapack", n_dofs))
    finally:
        ops.logFile(os.devnull)  # echo on the console again (the log file itself is void)
    real = [i for i in np.argsort(values) if values[i] > 0.0][:n_modes]
    complex_ = -values[values < 0.0]
    if real and complex_.size and complex_.min() <= values[real[-1]]:
        raise ModelError("fullGenLapack returned a complex eigenvalue among the modes asked for")
    return values[real], [int(i) + 1 for i in real]


def equation_vector(ops, mode: int, owners: list[int], n_dofs: int) -> np.ndarray:
    """Eigenvector ``mode`` (1-based) in equation numbering, from the nodes that own equations.

    Slave nodes report the master's equation numbers but their own (transformed) motion, so
    only non-slave nodes may fill the vector; every equation must be filled.
    """
    v = np.full(n_dofs, np.nan)
    for tag in owners:
        for eq, value in zip(ops.nodeDOFs(tag), ops.nodeEigenvector(tag, mode)):
            if eq >= 0:
                v[eq] = value
    if np.isnan(v).any():
        raise ModelError("an equation of the FE model belongs to no node (constraint mapping)")
    return v


def _residual(m: np.ndarray, k: np.ndarray, omega2: float, v: np.ndarray) -> float:
    kv = k @ v
    return float(np.linalg.norm(kv - omega2 * (m @ v)) / max(np.linalg.norm(kv), 1e-300))


# ----------------------------------------------------------------- entry point
def fe_modes(layout: Layout, screw: Screw,
             elements_per_metre: float = DEFAULT_ELEMENTS_PER_METRE,
             n_modes: int = DEFAULT_N_MODES, solver: str = "genBandArpack",
             rigid_nut: bool = False) -> FeResult:
    """Natural frequencies and shared-point mode shapes of the FE feed axis.

    Args:
        layout: ``build_layout(machine, stroke, support, workpiece)`` with nut.model = "diagonal".
        screw: the machine's screw (E and G [Pa]; d and rho are read from the layout and
            checked against it).
        elements_per_metre: screw mesh density [1/m]; each interval between the section ends
            and the nut centre gets ceil(length x density) elements.
        n_modes: modes to return (fullGenLapack: at most the number of equations).
        solver: ``"genBandArpack"`` (n_modes < n_dofs) or ``"fullGenLapack"`` (dense, all modes).
        rigid_nut: make the screw rigid over the screw_nut block (the nut length l_n with the
            paper's three blocks), as the lumped model does (default False: the beam is
            flexible up to the nut centre, where the nut spring acts). A diagnostic that
            separates that assumption from the cantilever idealisation.
    """
    ops = opensees()

    check_fe_layout(layout)
    if not elements_per_metre > 0:
        raise ArgumentError(f"elements_per_metre must be > 0, not {elements_per_metre!r}",
                            "elements_per_metre", elements_per_metre, "> 0")
    sections = screw_sections(layout, screw)
    points = shared_points(layout, sections)
    ops.wipe()
    try:
        model = _build(ops, layout, sections, screw, elements_per_metre, rigid_nut)
        mass, stiffness = system_matrices(ops)
        n_dofs = mass.shape[0]
        omega2, numbers = run_eigen(ops, n_modes, n_dofs, solver)
        owners = ([t for t in model.screw_nodes.values() if t not in model.slaves] + [model.master]
                  + [t for body, t in model.masters.items() if body != TABLE_BODY] + model.free_nodes)
        point_nodes = [model.master if p.body == TABLE_BODY else _screw_node(model, p.point_world)
                       for p in points]
        shapes, residual = [], 0.0
        for j, w2 in zip(numbers, omega2):
            v = equation_vector(ops, j, owners, n_dofs)
            scale = 1.0 / math.sqrt(float(v @ mass @ v))  # phi^T M phi = 1
            residual = max(residual, _residual(mass, stiffness, float(w2), v))
            shapes.append(scale * np.concatenate([ops.nodeEigenvector(t, j) for t in point_nodes]))
    finally:
        ops.wipe()
    shapes_arr = np.array(shapes).T
    labels = [(p.name, c) for p in points for c in COMPONENTS]
    load_response = _load_response(layout, points, shapes_arr)
    frequencies = np.sqrt(np.clip(omega2, 0.0, None)) / (2.0 * math.pi)
    nut_model = "lead" if any(b.lead for b in layout.bushings if b.kind == "nut") else "diagonal"
    return FeResult(frequencies, shapes_arr, labels, points, load_response,
                    int(np.argmax(np.abs(load_response))), n_dofs, model.n_elements, residual, nut_model)


def _load_response(layout: Layout, points: tuple[SharedPoint, ...], shapes: np.ndarray) -> np.ndarray:
    """g . phi of every mode: the table's master-node motion carried to the layout's load point."""
    load = layout.load
    if load.body != TABLE_BODY:
        raise ModelError(f"the FE model takes a static load on the table, not on {load.body!r}")
    k = next(i for i, p in enumerate(points) if p.body == TABLE_BODY)
    master = np.asarray(points[k].point_world)
    transfer = point_transfer(master, load.point_world)[:3]  # (u_P) from (u_c, theta)
    return np.asarray(load.direction, dtype=float) @ transfer @ shapes[6 * k:6 * k + 6]


# ----------------------------------------------------------------- engine check
def beam_frequencies(screw: Screw, length: float, n_elements: int,
                     left: tuple[int, ...], right: tuple[int, ...],
                     active: tuple[int, ...] = (1, 1, 1, 1, 1, 1), n_modes: int = 6) -> np.ndarray:
    """[Hz] lowest frequencies of a uniform screw beam alone, built exactly as in
    :func:`fe_modes` (same element, section and mass), for textbook checks.

    Args:
        screw: d, rho, E, G of the beam; ``length`` [m] along x from 0.
        n_elements: equal beam elements.
        left, right: 6 fixity flags (1 = fixed) of the end nodes, (ux, uy, uz, rx, ry, rz).
        active: 6 flags of the motions kept free at every node (0 = fixed everywhere), to
            isolate one family: e.g. (0, 0, 0, 1, 0, 0) leaves torsion alone, so its mass
            must come from the element's torsional rotary inertia or the pencil is singular.
    """
    ops = opensees()

    area = math.pi * screw.diameter**2 / 4.0
    section = ScrewSection("beam", 0.0, length, area, math.pi * screw.diameter**4 / 64.0,
                           screw.density * math.pi * screw.mass_d**2 / 4.0)  # the metal's, as the layout's parts
    stations = np.linspace(0.0, length, n_elements + 1)
    ops.wipe()
    try:
        m = _Model()
        ops.model("basic", "-ndm", 3, "-ndf", 6)
        _add_screw(ops, m, [section], stations, screw)
        tags = list(m.screw_nodes.values())
        for i, tag in enumerate(tags):
            end = left if i == 0 else right if i == len(tags) - 1 else (0,) * 6
            ops.fix(tag, *(int(e or not a) for e, a in zip(end, active)))
        n_dofs = system_matrices(ops)[0].shape[0]
        omega2, _ = run_eigen(ops, min(n_modes, n_dofs - 1), n_dofs, "genBandArpack")
    finally:
        ops.wipe()
    return np.sqrt(omega2) / (2.0 * math.pi)


def lead_nut_stiffness(axial: float, lead: float, radius: float, radial: float = 0.0, tilt: float = 0.0,
                       count: int = LEAD_SPRINGS) -> np.ndarray:
    """6 x 6 stiffness [N/m, N, N*m/rad] of one rigid body on the lead-coupled nut of
    :func:`fe_modes`, the screw side held fixed, for textbook checks: OpenSees' K read back and
    the nut's intermediate node condensed out (K_bb - K_bi K_ii^-1 K_ib). The lumped nut is
    k_ax [[1, L], [L, L^2]] on (x, rx), L = ``lead`` [m/rad], and (radial, radial, tilt, tilt)
    on (y, z, ry, rz)."""
    ops = opensees()
    ops.wipe()
    try:
        m = _Model()
        ops.model("basic", "-ndm", 3, "-ndf", 6)
        screw, body = _node(ops, m, (0.0, 0.0, 0.0)), _node(ops, m, (0.0, 0.0, 0.0))
        ops.fix(screw, 1, 1, 1, 1, 1, 1)
        ops.mass(body, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
        _add_lead_nut(ops, m, screw, body, (0.0, 0.0, 0.0), (axial, radial, radial, 0.0, tilt, tilt),
                      lead, radius)
        ops.logFile(os.devnull, "-noEcho")  # K has a null direction without a torsion spring
        try:
            _, stiffness = system_matrices(ops)
        finally:
            ops.logFile(os.devnull)
        own = list(ops.nodeDOFs(body))
        inner = [eq for tag in m.free_nodes for eq in ops.nodeDOFs(tag)]
    finally:
        ops.wipe()
    k_bb, k_bi, k_ii = stiffness[np.ix_(own, own)], stiffness[np.ix_(own, inner)], stiffness[np.ix_(inner, inner)]
    return k_bb - k_bi @ np.linalg.solve(k_ii, k_bi.T)


def lead_nut_frequencies(axial: float, lead: float, radius: float, table_mass: float,
                         screw_inertia: float, coupling: float) -> np.ndarray:
    """[Hz] the two modes of the textbook feed drive on the lead-coupled nut of :func:`fe_modes`:
    a table of ``table_mass`` [kg] free along x only, driven through the nut by a screw that only
    turns (polar inertia ``screw_inertia`` [kg*m^2], held to the ground by a torsion spring
    ``coupling`` [N*m/rad]). By hand: e = u - L theta, so
    K = [[k_c + k_ax L^2, -k_ax L], [-k_ax L, k_ax]] on (theta, u), M = diag(J, m)."""
    ops = opensees()
    ops.wipe()
    try:
        m = _Model()
        ops.model("basic", "-ndm", 3, "-ndf", 6)
        ground, screw, table = (_node(ops, m, (0.0, 0.0, 0.0)) for _ in range(3))
        ops.fix(ground, 1, 1, 1, 1, 1, 1)
        ops.fix(screw, 1, 1, 1, 0, 1, 1)
        ops.fix(table, 0, 1, 1, 1, 1, 1)
        ops.mass(screw, 0.0, 0.0, 0.0, screw_inertia, 0.0, 0.0)
        ops.mass(table, table_mass, 0.0, 0.0, 0.0, 0.0, 0.0)
        _zero_length(ops, m, ground, screw, {4: coupling})
        _add_lead_nut(ops, m, screw, table, (0.0, 0.0, 0.0), (axial, 0.0, 0.0, 0.0, 0.0, 0.0), lead, radius)
        n_dofs = system_matrices(ops)[0].shape[0]
        omega2, _ = run_eigen(ops, 2, n_dofs, "genBandArpack")
    finally:
        ops.wipe()
    return np.sqrt(omega2) / (2.0 * math.pi)
