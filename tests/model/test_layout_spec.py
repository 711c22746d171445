"""The layout against the physics contract, typed from the page and nothing else.

Every engine and the fast path read the same :class:`~bs_pin.model.layout.Layout`, so a wrong
position or stiffness in ``layout.py`` is invisible to the cross-checks between them, and the
committed URDF files are regenerated from the layout (``make urdf-models``). This file is the
one check of the layout itself: :func:`spec_layout` writes down what ``docs/model.md``
("Bodies", "Springs", "Load, feed mode and static stiffness" and, for the refined screw,
"Refined screw") says, with textbook formulas typed here from those pages, reading only the
machine's raw fields. It calls nothing of ``bs_pin.model.layout`` but the two functions under test,
``build_layout`` and ``build_layout_batch``, and nothing of ``bs_pin.model.rigid``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bs_pin.errors import ConfigError
from bs_pin.model.layout import Layout, Workpiece, build_layout, build_layout_batch
from bs_pin.model.machine import Machine

from ..conftest import any_configuration, fuzz

REL = 1e-12  # the layout is closed-form arithmetic: it must agree to round-off (measured <= 4e-16)


# ---------------------------------------------------------------------------- the spec
@dataclass(frozen=True)
class SpecPart:
    name: str
    mass: float  # [kg]
    centre: np.ndarray  # [m] world
    inertia: np.ndarray  # [kg m^2] 3 x 3 about its own centre, world axes
    shape: str
    dims: tuple[float, ...]  # [m]


@dataclass(frozen=True)
class SpecBody:
    name: str
    kind: str
    parts: tuple[SpecPart, ...]

    @property
    def mass(self) -> float:
        return sum(p.mass for p in self.parts)

    @property
    def centre(self) -> np.ndarray:
        """Centre of gravity of the parts (docs/model.md: the body's reference point)."""
        return sum(p.mass * p.centre for p in self.parts) / self.mass

    @property
    def inertia(self) -> np.ndarray:
        """About the body's centre: each part's own plus m (|d|^2 E - d d^T) (Steiner)."""
        c = self.centre
        out = np.zeros((3, 3))
        for p in self.parts:
            d = p.centre - c
            out += p.inertia + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
        return out


@dataclass(frozen=True)
class SpecSpring:
    kind: str
    body_a: str
    body_b: str
    point: np.ndarray  # [m] world
    k: np.ndarray  # (k_x, k_y, k_z, k_rx, k_ry, k_rz)
    lead: float  # [m/rad] p / 2 pi on the nut's axial row, else 0


@dataclass(frozen=True)
class Spec:
    bodies: tuple[SpecBody, ...]
    springs: dict[str, SpecSpring]
    load_body: str
    load_point: np.ndarray
    load_direction: np.ndarray


def solid_cylinder_along_x(mass: float, d: float, length: float) -> np.ndarray:
    """I_xx = m d^2 / 8, I_yy = I_zz = m (d^2 / 16 + l^2 / 12) (solid cylinder, axis x)."""
    return np.diag([mass * d**2 / 8, mass * (d**2 / 16 + length**2 / 12), mass * (d**2 / 16 + length**2 / 12)])


def solid_box(mass: float, a: float, b: float, c: float) -> np.ndarray:
    """I_xx = m (b^2 + c^2) / 12 and cyclically (solid box a x b x c)."""
    return np.diag([mass * (b**2 + c**2) / 12, mass * (a**2 + c**2) / 12, mass * (a**2 + b**2) / 12])


def spec_layout(m: Machine, s: float, support: str, wp: Workpiece | None, segments: int) -> Spec:
    """docs/model.md's bodies and springs of the feed axis, from the machine's raw fields."""
    d, rho, big_e, big_g = m.screw.diameter, m.screw.density, m.screw.youngs_modulus, m.screw.shear_modulus
    area, i_ = math.pi * d**2 / 4, math.pi * d**4 / 64
    j_ = 2 * i_
    span, ln = m.screw.span, m.nut.length
    x_l, x_r = s - ln / 2, s + ln / 2
    l1, l2 = x_l, span - x_r

    if segments == 3:  # docs/model.md: three blocks, two cantilever springs at the nut block's ends
        names = ["screw_left", "screw_nut", "screw_right"]
        edges = [0.0, x_l, x_r, span]

        def cantilever(length: float) -> np.ndarray:
            return np.array([big_e * area / length, 3 * big_e * i_ / length**3, 3 * big_e * i_ / length**3,
                             big_g * j_ / length, big_e * i_ / length, big_e * i_ / length])

        segment_springs = [("segment_1", 0, x_l, cantilever(l1)), ("segment_2", 1, x_r, cantilever(l2))]
    elif m.nut.screw_contact != "rigid":  # docs/model.md, "The nut contact": flexible through the nut
        nu = big_e / (2 * big_g) - 1
        cowper = 6 * (1 + nu) / (7 + 6 * nu)

        def timoshenko(step: float) -> np.ndarray:
            return np.array([big_e * area / step, cowper * big_g * area / step, cowper * big_g * area / step,
                             big_g * j_ / step, big_e * i_ / step, big_e * i_ / step])

        # contact points: the nut centre, or the midpoints of 5 equal parts of the nut length
        xs = [s] if m.nut.screw_contact == "centre" else [x_l + (j - 0.5) * ln / 5 for j in range(1, 6)]
        count = len(xs)
        n_left = math.ceil((segments - count) / 2)
        n_right = segments - count - n_left
        step_l, step_r = xs[0] / n_left, (span - xs[-1]) / n_right
        nut_names = ["screw_nut"] if count == 1 else [f"screw_nut_{j}" for j in range(1, count + 1)]
        names = ([f"screw_left_{k}" for k in range(1, n_left + 1)] + nut_names
                 + [f"screw_right_{k}" for k in range(1, n_right + 1)])
        left_points = [(k - 0.5) * step_l for k in range(1, n_left + 1)]
        inner_points = [(a + b) / 2 for a, b in zip(xs[:-1], xs[1:])]  # one step between contacts
        right_points = [xs[-1] + (k - 0.5) * step_r for k in range(1, n_right + 1)]
        edges = [0.0, *left_points, *inner_points, *right_points, span]
        segment_springs = ([(f"segment_left_{k}", k - 1, x, timoshenko(step_l))
                            for k, x in enumerate(left_points, start=1)]
                           + [(f"segment_nut_{j}", n_left + j - 1, x, timoshenko(xs[j] - xs[j - 1]))
                              for j, x in enumerate(inner_points, start=1)]
                           + [(f"segment_right_{k}", n_left + count + k - 2, x, timoshenko(step_r))
                              for k, x in enumerate(right_points, start=1)])
    else:  # docs/model.md: rigid finite elements, a Timoshenko step spring mid-step
        n_left = math.ceil((segments - 1) / 2)
        n_right = segments - 1 - n_left
        step_l, step_r = l1 / n_left, l2 / n_right
        nu = big_e / (2 * big_g) - 1
        cowper = 6 * (1 + nu) / (7 + 6 * nu)  # shear factor of a solid circle

        def timoshenko(step: float) -> np.ndarray:
            return np.array([big_e * area / step, cowper * big_g * area / step, cowper * big_g * area / step,
                             big_g * j_ / step, big_e * i_ / step, big_e * i_ / step])

        names = ([f"screw_left_{k}" for k in range(1, n_left + 1)] + ["screw_nut"]
                 + [f"screw_right_{k}" for k in range(1, n_right + 1)])
        left_points = [(k - 0.5) * step_l for k in range(1, n_left + 1)]
        right_points = [x_r + (k - 0.5) * step_r for k in range(1, n_right + 1)]
        edges = [0.0, *left_points, *right_points, span]
        segment_springs = ([(f"segment_left_{k}", k - 1, x, timoshenko(step_l))
                            for k, x in enumerate(left_points, start=1)]
                           + [(f"segment_right_{k}", n_left + k - 1, x, timoshenko(step_r))
                              for k, x in enumerate(right_points, start=1)])
    bodies = []
    for name, x0, x1 in zip(names, edges[:-1], edges[1:]):
        mass = rho * area * (x1 - x0)
        bodies.append(SpecBody(name, "screw", (SpecPart(name, mass, np.array([(x0 + x1) / 2, 0.0, 0.0]),
                                                        solid_cylinder_along_x(mass, d, x1 - x0),
                                                        "cylinder_x", (d, x1 - x0)),)))
    t = m.table
    a, b, c = t.size
    ox, oy = t.nut_offset
    h = t.cog_height
    table_cog = np.array([s - ox, -oy, h])
    parts = [SpecPart("table", t.mass, table_cog, solid_box(t.mass, a, b, c), "box", (a, b, c))]
    if wp is not None:
        u, v = wp.at
        side = wp.side
        parts.append(SpecPart("workpiece", wp.mass, np.array([s - ox + u, -oy + v, h + c / 2 + side / 2]),
                              np.eye(3) * wp.mass * side**2 / 6, "box", (side, side, side)))
    table = SpecBody("table", "table", tuple(parts))
    bodies.append(table)

    br = m.bearing
    bearing = np.array([br.axial, br.radial, br.radial, 0.0, br.tilt, br.tilt])
    far = m.far_bearing if m.far_bearing is not None else br  # [far_bearing], else [bearing]
    bearing_2 = np.array([far.axial, far.radial, far.radial, 0.0, far.tilt, far.tilt])
    if support == "fixed-floating":
        bearing_2[0] = 0.0  # bearing 2 carries no axial load
    elif support == "fixed-free":
        bearing_2[:] = 0.0  # no bearing 2
    n = m.nut
    if n.model == "lead":
        nut_k, lead = np.array([n.axial, n.radial, n.radial, 0.0, n.tilt, n.tilt]), m.screw.lead / (2 * math.pi)
    else:
        nut_k, lead = np.array([n.axial, n.radial, n.radial, n.torsion, n.tilt, n.tilt]), 0.0
    origin = np.zeros(3)
    springs = {
        # each set's springs at its elastic centre, from its end towards the nut
        "bearing_1": SpecSpring("bearing", "world", names[0], np.array([br.centre, 0.0, 0.0]), bearing, 0.0),
        "coupling": SpecSpring("coupling", "world", names[0], origin,
                               np.array([0, 0, 0, m.coupling.torsion, 0, 0], dtype=float), 0.0),
        "bearing_2": SpecSpring("bearing", "world", names[-1], np.array([span - far.centre, 0.0, 0.0]), bearing_2,
                                0.0),
    }
    if m.nut.screw_contact == "distributed":  # docs/model.md: axial and radial split equally, no tilt
        share = np.array([nut_k[0], nut_k[1], nut_k[2], nut_k[3], 0.0, 0.0]) / 5
        for j, x in enumerate(xs, start=1):
            springs[f"nut_{j}"] = SpecSpring("nut", f"screw_nut_{j}", "table", np.array([x, 0.0, 0.0]), share, lead)
    else:
        springs["nut"] = SpecSpring("nut", "screw_nut", "table", np.array([s, 0.0, 0.0]), nut_k, lead)
    for name, left, x, k in segment_springs:
        springs[name] = SpecSpring("segment", names[left], names[left + 1], np.array([x, 0.0, 0.0]), k, 0.0)
    g = m.guides
    for i, (bx, by) in enumerate(g.blocks, start=1):  # fixed on the table: its own centre of gravity
        springs[f"guide_{i}"] = SpecSpring("guide", "world", "table", table_cog + [bx, by, -g.depth],
                                           np.array([0.0, g.lateral, g.normal, 0.0, 0.0, 0.0]), 0.0)
    # the static load: a unit x force at the (moving) centre of gravity of the table
    return Spec(tuple(bodies), springs, "table", table.centre, np.array([1.0, 0.0, 0.0]))


# ---------------------------------------------------------------------------- comparison
def close(got, want, scale: float, what: str) -> None:
    """Equal to round-off: relative REL, absolute REL x ``scale`` (the size of the quantity)."""
    np.testing.assert_allclose(np.asarray(got, dtype=float), np.asarray(want, dtype=float), rtol=REL,
                               atol=REL * scale, err_msg=what)


def assert_layout_is_the_spec(layout: Layout, spec: Spec, m: Machine) -> None:
    length = max(m.screw.span, *m.table.size, abs(m.table.cog_height), abs(m.guides.depth))
    assert [b.name for b in layout.bodies] == [b.name for b in spec.bodies]
    for body, want in zip(layout.bodies, spec.bodies):
        assert body.kind == want.kind, body.name
        assert [p.name for p in body.parts] == [p.name for p in want.parts], body.name
        close(body.mass, want.mass, want.mass, f"{body.name} mass")
        close(body.reference_world, want.centre, length, f"{body.name} centre of gravity")
        for part, p in zip(body.parts, want.parts):
            close(part.mass, p.mass, p.mass, f"{part.name} mass")
            close(part.centre_world, p.centre, length, f"{part.name} centre")
            close(part.inertia_about_centre, p.inertia, np.abs(p.inertia).max(), f"{part.name} inertia")
            assert part.shape == p.shape, part.name
            close(part.dims, p.dims, length, f"{part.name} dims")
        # the body's inertia about its reference point, from the layout's parts by Steiner
        got_inertia = SpecBody(body.name, body.kind, tuple(
            SpecPart(p.name, p.mass, np.asarray(p.centre_world), np.asarray(p.inertia_about_centre), p.shape, p.dims)
            for p in body.parts)).inertia
        close(got_inertia, want.inertia, np.abs(want.inertia).max(), f"{body.name} inertia about its centre")
    assert {b.name for b in layout.bushings} == set(spec.springs)
    for spring in layout.bushings:
        want = spec.springs[spring.name]
        assert (spring.kind, spring.body_a, spring.body_b) == (want.kind, want.body_a, want.body_b), spring.name
        close(spring.point_world, want.point, length, f"{spring.name} point")
        close(spring.stiffness, want.k, max(want.k.max(), 1.0), f"{spring.name} stiffness")
        close(spring.lead, want.lead, m.screw.lead, f"{spring.name} lead")
    assert layout.load.body == spec.load_body
    close(layout.load.point_world, spec.load_point, length, "load point")
    close(layout.load.direction, spec.load_direction, 1.0, "load direction")


# ---------------------------------------------------------------------------- the tests
REFERENCE_CASES = [(0.9, "fixed-fixed", None, 3), (0.2, "fixed-floating", None, 3),
                   (1.3, "fixed-fixed", Workpiece(15.6, (0.25, -0.15), 0.15), 3),
                   (0.63, "fixed-floating", Workpiece(40.0, (-0.1, 0.2), 0.1), 3),
                   (0.9, "fixed-fixed", None, 4), (0.75, "fixed-floating", Workpiece(15.6, (0.2, 0.1), 0.15), 9),
                   (1.1, "fixed-fixed", None, 20)]


@pytest.mark.parametrize("stroke, support, workpiece, segments", REFERENCE_CASES)
def test_reference_machine_layout_is_the_spec(machine: Machine, stroke: float, support: str,
                                              workpiece: Workpiece | None, segments: int) -> None:
    layout = build_layout(machine, stroke, support, workpiece, segments)
    assert (layout.machine_name, layout.stroke, layout.support, layout.workpiece, layout.segments) == \
        (machine.name, stroke, support, workpiece, segments)
    assert_layout_is_the_spec(layout, spec_layout(machine, stroke, support, workpiece, segments), machine)


CONTACT_CASES = [("centre", 0.9, "fixed-fixed", None, 4), ("centre", 0.2, "fixed-floating", None, 33),
                 ("distributed", 0.75, "fixed-fixed", Workpiece(15.6, (0.2, 0.1), 0.15), 7),
                 ("distributed", 1.3, "fixed-floating", None, 33), ("rigid", 0.6, "fixed-fixed", None, 3)]


@pytest.mark.parametrize("contact, stroke, support, workpiece, segments", CONTACT_CASES)
def test_nut_contact_layout_is_the_spec(machine: Machine, contact: str, stroke: float, support: str,
                                        workpiece: Workpiece | None, segments: int) -> None:
    m = dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, screw_contact=contact))
    assert_layout_is_the_spec(build_layout(m, stroke, support, workpiece, segments),
                              spec_layout(m, stroke, support, workpiece, segments), m)


def test_nut_contact_values_read_off_the_docs(machine: Machine) -> None:
    """Numbers typed from docs/model.md with no formula: the centre contact puts the nut spring
    at s inside screw_nut, the two half steps next to it; the distributed one puts 5 springs of
    1/5 of the nut's axial and radial stiffness, no tilt, at s - 0.04, ..., s + 0.04 (l_n = 0.1 m),
    and their tilt stiffness from the spread is k_r/5 x sum of squares = 6e7 x 0.004 = 2.4e5 N*m/rad
    (24 times the catalogue tilt of 1e4: why the first lateral mode moves with the contact)."""
    centre = dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, screw_contact="centre"))
    layout = build_layout(centre, 0.75, "fixed-fixed", None, 5)  # 2 steps of 0.375 m each side
    nut = layout.body("screw_nut").parts[0]
    assert nut.centre_world[0] == pytest.approx(0.75, abs=1e-15) and nut.dims[1] == pytest.approx(0.375)
    assert [b.point_world for b in layout.bushings if b.kind == "nut"] == [(0.75, 0.0, 0.0)]
    spread = dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, screw_contact="distributed"))
    springs = [b for b in build_layout(spread, 0.75, "fixed-fixed", None, 33).bushings if b.kind == "nut"]
    assert [b.point_world[0] for b in springs] == pytest.approx([0.71, 0.73, 0.75, 0.77, 0.79], abs=1e-15)
    assert all(b.stiffness == pytest.approx((1.6e8, 6e7, 6e7, 0.0, 0.0, 0.0)) for b in springs)
    assert sum(b.stiffness[1] * (b.point_world[0] - 0.75) ** 2 for b in springs) == pytest.approx(2.4e5)


@pytest.mark.parametrize("contact, low", [("centre", 4), ("distributed", 7)])
def test_nut_contact_needs_a_refined_screw(machine: Machine, contact: str, low: int) -> None:
    m = dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, screw_contact=contact))
    with pytest.raises(ConfigError, match=f"nut.screw_contact = '{contact}' needs a refined screw of at least {low}"):
        build_layout(m, 0.9, "fixed-fixed", None, low - 1)
    build_layout(m, 0.9, "fixed-fixed", None, low)


@pytest.mark.slow
@fuzz(60)
@given(any_configuration(analysable=False, max_segments=30), st.sampled_from(["centre", "distributed"]))
def test_random_machine_contact_layout_is_the_spec(config, contact: str) -> None:
    m, stroke, support, workpiece, segments = config
    m = dataclasses.replace(m, nut=dataclasses.replace(m.nut, screw_contact=contact))
    segments = max(segments, 4 if contact == "centre" else 7)
    assert_layout_is_the_spec(build_layout(m, stroke, support, workpiece, segments),
                              spec_layout(m, stroke, support, workpiece, segments), m)
    batch = build_layout_batch(m, [m.stroke.min, stroke, m.stroke.max], support, None, segments)
    for i, s in enumerate(batch.strokes):
        assert_layout_is_the_spec(batch.at(i), spec_layout(m, float(s), support, None, segments), m)


def test_reference_machine_values_read_off_the_machine_file(machine: Machine) -> None:
    """A few numbers of the reference machine at s = 0.9 m, fixed-floating, typed from
    reference-machine.toml and docs/model.md's tables with no formula at all: a check of the spec
    function above as much as of the layout."""
    layout = build_layout(machine, 0.9, "fixed-floating")
    springs = {b.name: b for b in layout.bushings}
    assert layout.body("table").reference_world == pytest.approx((0.9, -0.05, 0.10), abs=1e-15)
    assert springs["guide_1"].point_world == pytest.approx((1.15, 0.17, 0.03), abs=1e-15)
    assert springs["guide_4"].point_world == pytest.approx((0.65, -0.27, 0.03), abs=1e-15)
    assert springs["guide_2"].stiffness == (0.0, 6.0e8, 8.0e8, 0.0, 0.0, 0.0)  # (0, lateral, normal, 0, 0, 0)
    assert springs["bearing_1"].stiffness == (7.5e8, 3.0e8, 3.0e8, 0.0, 5.0e4, 5.0e4)
    assert springs["bearing_2"].stiffness == (0.0, 3.0e8, 3.0e8, 0.0, 5.0e4, 5.0e4)  # floating: k_x = 0
    assert springs["bearing_2"].point_world == (1.5, 0.0, 0.0)
    assert springs["coupling"].stiffness == (0.0, 0.0, 0.0, 1.2e4, 0.0, 0.0)
    assert springs["coupling"].point_world == (0.0, 0.0, 0.0) == springs["bearing_1"].point_world
    assert springs["nut"].stiffness == (8.0e8, 3.0e8, 3.0e8, 0.0, 1.0e4, 1.0e4)
    assert springs["nut"].point_world == (0.9, 0.0, 0.0)
    assert springs["nut"].lead == pytest.approx(0.010 / (2 * math.pi), rel=1e-15)
    assert springs["segment_1"].point_world == pytest.approx((0.85, 0.0, 0.0), abs=1e-15)
    assert springs["segment_2"].point_world == pytest.approx((0.95, 0.0, 0.0), abs=1e-15)
    assert layout.body("table").mass == 300.0
    assert layout.body("screw_nut").mass == pytest.approx(7850.0 * math.pi * 0.034**2 / 4 * 0.10, rel=1e-14)


@pytest.mark.slow
@fuzz(150)
@given(any_configuration(analysable=False, max_segments=30))
def test_random_machine_layout_is_the_spec(config) -> None:
    """Every field of the machine varies (zero radial, tilt and torsion stiffnesses, any guide
    set, negative depth and height included), any stroke of the travel, both supports, any
    workpiece, three or a refined screw."""
    m, stroke, support, workpiece, segments = config
    assert_layout_is_the_spec(build_layout(m, stroke, support, workpiece, segments),
                              spec_layout(m, stroke, support, workpiece, segments), m)


@pytest.mark.slow
@fuzz(40)
@given(any_configuration(analysable=False, max_segments=12))
def test_batched_layout_is_the_spec_in_every_configuration(config) -> None:
    """The fast path reads the batch's arrays directly: each configuration's row is the spec, and
    so is the plain layout the batch hands out for it."""
    m, stroke, support, workpiece, segments = config
    strokes = [m.stroke.min, stroke, m.stroke.max]
    side = workpiece.side if workpiece is not None else m.workpiece.side
    wps = [None if workpiece is None else workpiece, Workpiece(1.0, (0.0, 0.0), side),
           None if workpiece is None else Workpiece(2 * workpiece.mass, (-workpiece.at[0], workpiece.at[1]), side)]
    batch = build_layout_batch(m, strokes, support, wps, segments)
    length = max(m.screw.span, *m.table.size, abs(m.table.cog_height), abs(m.guides.depth))
    for i, (s, wp) in enumerate(zip(strokes, wps)):
        spec = spec_layout(m, s, support, wp, segments)
        assert_layout_is_the_spec(batch.at(i), spec, m)
        parts = {p.name: p for b in spec.bodies for p in b.parts}
        assert {p.name for p in batch.parts} >= set(parts)
        for p in batch.parts:
            if p.name not in parts:  # the workpiece slot of a configuration without one
                assert p.name == "workpiece" and wp is None and p.mass[i] == 0.0
                continue
            close(p.mass[i], parts[p.name].mass, parts[p.name].mass, f"{p.name} mass, row {i}")
            close(p.centre[i], parts[p.name].centre, length, f"{p.name} centre, row {i}")
            close(np.diag(p.inertia[i]), parts[p.name].inertia, np.abs(parts[p.name].inertia).max(),
                  f"{p.name} inertia, row {i}")
        for b in batch.bushings:
            want = spec.springs[b.name]
            close(b.point[i], want.point, length, f"{b.name} point, row {i}")
            close(b.stiffness[i], want.k, max(want.k.max(), 1.0), f"{b.name} stiffness, row {i}")
            assert (b.body_a, b.body_b, b.lead) == (want.body_a, want.body_b, pytest.approx(want.lead, rel=REL))


def test_the_spec_is_exercised_where_it_differs(machine: Machine) -> None:
    """The checks above have teeth: the features the planted layout bugs would blur are not
    degenerate on the reference machine (a depth, an off-centre nut, unequal guide stiffnesses,
    unequal free lengths, a Poisson ratio making the Cowper factor differ from 1)."""
    assert machine.guides.depth != 0 and machine.guides.lateral != machine.guides.normal
    assert machine.table.nut_offset[1] != 0 and machine.screw.lead > 0
    nu = machine.screw.youngs_modulus / (2 * machine.screw.shear_modulus) - 1
    assert abs(6 * (1 + nu) / (7 + 6 * nu) - 1) > 0.05
    spec = spec_layout(machine, 0.4, "fixed-fixed", None, 3)
    assert spec.springs["segment_1"].k[1] != spec.springs["segment_2"].k[1]
