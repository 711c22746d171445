"""The OpenSeesPy FE model: the engine against textbook beams, then the feed axis against the
lumped model (docs/model.md finding 7: within 10 %).

The lead-coupled nut (the studies' nut) is built in the FE from thread springs on the ball
circle (fe.lead_nut_springs), checked first on textbook cases (one rigid body on the nut, the
two-mass feed drive), then on the feed axis. The older comparisons use nut.model = "diagonal"
with nut.torsion = k_ax (p / 2 pi)^2 on both sides, the paper's literal K_n.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bs_pin.solvers.analysis import analyse
from bs_pin.engines import fe
from bs_pin.engines.lumped import merged_mass_properties
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import SUPPORTS, Machine
from bs_pin.studies import validation

# Every test needs OpenSees: without it each one skips saying why (and fails under CI).
pytestmark = pytest.mark.usefixtures("opensees")

# Engine checks against Blevins / Rao, 20 elements: each tolerance a few times the error measured
# on the reference screw (so a lost mass term or a wrong element stiffness shows, while a
# change of platform or OpenSees version does not).
BENDING = 2e-7  # measured 5.4e-8 (clamped-free, beta L to 16 digits; 2.6e-6 with beta L = 1.8751)
PINNED = 2e-6  # measured 4.2e-7
BAR = 1e-3  # measured 2.57e-4, axial and torsion alike: the lumped/consistent mass of 20 elements
PAPER = 0.10  # the paper's lumped-vs-FE criterion (docs/model.md finding 7): what the model must meet
RIGID_NUT = 0.01  # FE with the screw rigid over the nut vs lumped: measured 0.27 % (fixed-fixed),
# 0.40 % (fixed-floating), 0.22 % (off-centre workpiece)
STROKES = np.round(np.arange(0.2, 1.3001, 0.1), 10)  # 12 positions over the whole travel
CLAMPED, FREE = (1,) * 6, (0,) * 6


@pytest.fixture(scope="module")
def diagonal(machine: Machine) -> Machine:
    torsion = machine.nut.axial * (machine.screw.lead / (2.0 * math.pi)) ** 2
    return dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, model="diagonal",
                                                                torsion=torsion))


# ------------------------------------------------------------------ engine vs textbook
def beam_constants(machine: Machine, length: float = 1.5) -> dict[str, float]:
    s = machine.screw
    area, second = math.pi * s.diameter**2 / 4.0, math.pi * s.diameter**4 / 64.0
    return {"L": length, "c": math.sqrt(s.youngs_modulus * second / (s.density * area)),
            "bar": math.sqrt(s.youngs_modulus / s.density), "shaft": math.sqrt(s.shear_modulus / s.density)}


def test_clamped_free_bending_matches_textbook(machine: Machine) -> None:
    """f1 = (beta L)^2 / (2 pi L^2) sqrt(EI / rho A), beta L = 1.8751040687 (Blevins table 8-1,
    the root of cos(bL) cosh(bL) = -1), in y and z."""
    k = beam_constants(machine)
    f = fe.beam_frequencies(machine.screw, k["L"], 20, CLAMPED, FREE, (0, 1, 1, 0, 1, 1), 4)
    beta_l = 1.875104068711961
    assert math.cos(beta_l) * math.cosh(beta_l) == pytest.approx(-1.0, abs=1e-12)
    expected = beta_l**2 / (2 * math.pi * k["L"] ** 2) * k["c"]
    assert f[:2] == pytest.approx([expected, expected], rel=BENDING)


def test_pinned_pinned_bending_matches_textbook(machine: Machine) -> None:
    """f1 = pi^2 / (2 pi L^2) sqrt(EI / rho A): bending in the x-y plane alone."""
    k = beam_constants(machine)
    f = fe.beam_frequencies(machine.screw, k["L"], 20, (1, 1, 1, 1, 0, 0), (0, 1, 1, 0, 0, 0),
                            (0, 1, 0, 0, 0, 1), 3)
    assert f[0] == pytest.approx(math.pi / (2 * k["L"] ** 2) * k["c"], rel=PINNED)


def test_clamped_free_axial_matches_textbook(machine: Machine) -> None:
    """f1 = sqrt(E / rho) / (4 L) (Rao, longitudinal bar)."""
    k = beam_constants(machine)
    f = fe.beam_frequencies(machine.screw, k["L"], 20, CLAMPED, FREE, (1, 0, 0, 0, 0, 0), 3)
    assert f[0] == pytest.approx(k["bar"] / (4 * k["L"]), rel=BAR)


def test_cmass_includes_torsional_rotary_inertia(machine: Machine) -> None:
    """f1 = sqrt(G / rho) / (4 L) for a circular shaft (Rao): only torsion is left free, so the
    whole mass of the problem is -cMass's rho J per length; without it M would be singular."""
    k = beam_constants(machine)
    f = fe.beam_frequencies(machine.screw, k["L"], 20, CLAMPED, FREE, (0, 0, 0, 1, 0, 0), 3)
    assert f[0] == pytest.approx(k["shaft"] / (4 * k["L"]), rel=BAR)


def test_a_screw_turns_with_the_inertia_of_its_metal_not_of_its_root(machine: Machine) -> None:
    """A threaded screw's section is its root diameter d, its mass the metal of d_m > d: the
    shaft's f1 = sqrt(G / rho) / (4 L) (d / d_m)^2 (polar inertia rho pi d_m^4 / 32 per length,
    as the layout's screw bodies have it), not -cMass's section-based rho J alone (d_m / d higher)."""
    k = beam_constants(machine)
    screw = dataclasses.replace(machine.screw, mass_diameter=1.2 * machine.screw.diameter)
    f = fe.beam_frequencies(screw, k["L"], 20, CLAMPED, FREE, (0, 0, 0, 1, 0, 0), 3)
    assert f[0] == pytest.approx(k["shaft"] / (4 * k["L"]) / 1.2**2, rel=BAR)


def test_full_beam_contains_the_torsion_mode(machine: Machine) -> None:
    """With all 6 motions free the torsion frequency is still in the spectrum (no spurious
    massless rotation pushes it away)."""
    k = beam_constants(machine)
    f = fe.beam_frequencies(machine.screw, k["L"], 20, CLAMPED, FREE, n_modes=16)
    assert np.min(np.abs(f / (k["shaft"] / (4 * k["L"])) - 1.0)) < BAR


# ------------------------------------------------------------------ building blocks
def test_point_masses_reproduce_mass_centre_and_full_inertia(diagonal: Machine) -> None:
    """An off-centre workpiece gives the table products of inertia; the point masses keep them."""
    layout = build_layout(diagonal, 0.7, "fixed-fixed", Workpiece(40.0, (0.2, -0.1), 0.15))
    mass, _, inertia = merged_mass_properties(layout.body("table"))
    assert np.abs(inertia - np.diag(np.diag(inertia))).max() > 1e-3  # the test has teeth
    points = fe.equivalent_point_masses(mass, inertia)
    assert sum(m for m, _ in points) == pytest.approx(mass, rel=1e-14)
    assert np.allclose(sum(m * r for m, r in points), 0.0, atol=1e-12)
    rebuilt = sum(m * (r @ r * np.eye(3) - np.outer(r, r)) for m, r in points)
    assert np.allclose(rebuilt, inertia, rtol=1e-12, atol=1e-12 * np.abs(inertia).max())


# ------------------------------------------------------------------ the lead-coupled nut
TIE = 5e-6  # the thread springs' ties (fe.TIE = 1e6 times what they carry): measured 2.0e-6


def test_thread_springs_are_thread_normals_on_the_ball_circle() -> None:
    """Each spring is a unit vector perpendicular to the helix tangent (-L, r e_phi) at its
    point of the ball circle, equally spaced, and the set's axial stiffness is k_ax."""
    lead, radius, axial = 0.01 / (2 * math.pi), 0.017, 8e8
    springs = fe.lead_nut_springs(axial, lead, radius, 4)
    for i, spring in enumerate(springs):
        phi = 2 * math.pi * i / 4
        e_phi = np.array([0.0, -math.sin(phi), math.cos(phi)])
        assert np.asarray(spring.offset) == pytest.approx(radius * np.array([0.0, math.cos(phi), math.sin(phi)]))
        n = np.asarray(spring.direction)
        assert n @ n == pytest.approx(1.0) and n @ np.asarray(spring.radial) == pytest.approx(0.0, abs=1e-15)
        assert n @ (-lead * np.array([1.0, 0, 0]) + radius * e_phi) == pytest.approx(0.0, abs=1e-15)
    assert sum(sp.stiffness * sp.direction[0] ** 2 for sp in springs) == pytest.approx(axial, rel=1e-14)
    with pytest.raises(ValueError, match="at least 3"):
        fe.lead_nut_springs(axial, lead, radius, 2)


@pytest.mark.parametrize("radius", [0.005, 0.017, 0.05])
def test_lead_nut_is_the_lumped_nut_on_one_rigid_body(machine: Machine, radius: float) -> None:
    """A rigid body on the OpenSees lead nut (screw side fixed): K = k_ax [[1, L], [L, L^2]] on
    (x, rx), the radial and tilt springs on their own diagonal, no lateral-tilt or y-z coupling
    (the helix's own lateral-tilt coupling is tied out), whatever the ball-circle radius."""
    nut, lead = machine.nut, machine.screw.lead / (2 * math.pi)
    k = fe.lead_nut_stiffness(nut.axial, lead, radius, nut.radial, nut.tilt)
    expected = np.diag([0.0, nut.radial, nut.radial, 0.0, nut.tilt, nut.tilt])
    expected[np.ix_([0, 3], [0, 3])] = nut.axial * np.array([[1.0, lead], [lead, lead**2]])
    scale = np.sqrt(np.outer(np.diag(expected), np.diag(expected)))  # each entry against its own size
    assert np.all(np.abs(k - expected)[scale > 0] <= TIE * scale[scale > 0])
    off = np.abs(k[np.ix_([1, 2, 4, 5], [1, 2, 4, 5])] - np.diag(np.diag(k)[[1, 2, 4, 5]]))
    assert off.max() < 1e-9 * nut.radial  # measured ~1e-7 N/m of 3e8
    assert np.abs(k[np.ix_([0, 3], [1, 2, 4, 5])]).max() < 1e-9 * nut.axial


def test_lead_nut_feed_drive_matches_the_hand_formula(machine: Machine) -> None:
    """The textbook two-mass feed drive: a table (300 kg, x only) on the nut, a screw that only
    turns (J) held by the coupling; omega^2 from det(K - omega^2 M) = 0 with
    K = [[k_c + k_ax L^2, -k_ax L], [-k_ax L, k_ax]]."""
    nut, lead, kc, mass, inertia = machine.nut, machine.screw.lead / (2 * math.pi), machine.coupling.torsion, 300.0, 1e-3
    k = np.array([[kc + nut.axial * lead**2, -nut.axial * lead], [-nut.axial * lead, nut.axial]])
    m = np.diag([inertia, mass])
    # the 2 x 2 pencil in closed form: det = 0 is a quadratic in omega^2
    a, b, c = m[0, 0] * m[1, 1], -(k[0, 0] * m[1, 1] + k[1, 1] * m[0, 0]), np.linalg.det(k)
    omega2 = np.sort([(-b - math.sqrt(b * b - 4 * a * c)) / (2 * a), (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)])
    f = fe.lead_nut_frequencies(nut.axial, lead, 0.017, mass, inertia, kc)
    assert f == pytest.approx(np.sqrt(omega2) / (2 * math.pi), rel=TIE)  # measured 8e-7, 2e-7
    # the low one is nearly the table on the thread in series with the coupling (the J -> 0
    # limit), a little below it: measured -1.6 %
    series = nut.axial * kc / (kc + nut.axial * lead**2)
    assert -0.03 < f[0] / (math.sqrt(series / mass) / (2 * math.pi)) - 1.0 < 0.0


@pytest.mark.slow
def test_eigen_is_consistent_and_solvers_agree(diagonal: Machine) -> None:
    """ARPACK and fullGenLapack (with its complex-eigenvalue work-around) give the same modes,
    and both satisfy K phi = omega^2 M phi with the M, K read back from OpenSees."""
    layout = build_layout(diagonal, 0.9, "fixed-floating")
    arpack = fe.fe_modes(layout, diagonal.screw, n_modes=12)
    lapack = fe.fe_modes(layout, diagonal.screw, n_modes=12, solver="fullGenLapack")
    assert lapack.frequencies_hz == pytest.approx(arpack.frequencies_hz, rel=1e-8)  # measured 2.8e-9
    assert max(arpack.eigen_residual, lapack.eigen_residual) < 5e-8  # measured 4.3e-10 and 1.0e-8
    assert abs(lapack.load_response[arpack.feed_mode]) == pytest.approx(
        abs(arpack.load_response[arpack.feed_mode]), rel=1e-12)  # measured 3e-15
    assert np.all(np.diff(arpack.frequencies_hz) >= 0)


@pytest.mark.slow
def test_fe_does_not_depend_on_the_lumped_discretisation(diagonal: Machine) -> None:
    """The FE screw is the beam: a layout with 20 rigid screw elements gives the same FE modes."""
    three = fe.fe_modes(build_layout(diagonal, 0.63, "fixed-fixed"), diagonal.screw, n_modes=8)
    refined = fe.fe_modes(build_layout(diagonal, 0.63, "fixed-fixed", segments=20), diagonal.screw,
                          n_modes=8)
    assert refined.frequencies_hz == pytest.approx(three.frequencies_hz, rel=1e-5)  # measured 3.6e-6


@pytest.mark.slow
@pytest.mark.parametrize("support", SUPPORTS)
def test_mesh_convergence(diagonal: Machine, support: str) -> None:
    """Doubling the element count moves the first 10 FE frequencies by less than 5e-5 (measured
    1.2e-5 for both supports: the mesh of 40 elements per metre is converged)."""
    layout = build_layout(diagonal, 0.9, support)
    coarse = fe.fe_modes(layout, diagonal.screw, elements_per_metre=40.0, n_modes=10)
    fine = fe.fe_modes(layout, diagonal.screw, elements_per_metre=80.0, n_modes=10)
    assert fine.n_elements >= 2 * coarse.n_elements - 2
    assert np.max(np.abs(coarse.frequencies_hz / fine.frequencies_hz - 1.0)) < 5e-5


# ------------------------------------------------------------------ feed axis vs lumped
@pytest.fixture(scope="module")
def sweep(diagonal: Machine) -> dict[str, np.ndarray]:
    """Feed-mode frequency [Hz] over the stroke: lumped, FE, FE with a rigid nut block."""
    out: dict[str, np.ndarray] = {}
    for support in SUPPORTS:
        rows = []
        for s in STROKES:
            layout = build_layout(diagonal, float(s), support)
            rows.append((analyse(layout, "lumped").feed_mode_hz,
                         fe.fe_modes(layout, diagonal.screw, n_modes=8).feed_mode_hz,
                         fe.fe_modes(layout, diagonal.screw, n_modes=8,
                                     rigid_nut=True).feed_mode_hz))
        out[support] = np.array(rows)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("support", SUPPORTS)
def test_feed_mode_fe_within_paper_criterion_of_lumped(sweep, support: str) -> None:
    """Measured on the reference machine: FE below lumped by 1.9-3.0 % (fixed-fixed) and
    1.8-3.7 % (fixed-floating, s = 0.2 m the worst), the screw inside the nut being flexible in
    FE and rigid in lumped. The paper's 10 % is the finding; the band around the measured
    error is the regression check (a model change of a percent shows)."""
    lumped, fe_hz, _ = sweep[support].T
    error = fe_hz / lumped - 1.0
    assert np.max(np.abs(error)) < PAPER
    assert np.all(error < -0.01) and np.all(error > -0.06)


@pytest.mark.parametrize("support", SUPPORTS)
def test_rigid_nut_block_explains_the_difference(sweep, support: str) -> None:
    """With the screw rigid over the nut, as the lumped model has it, FE and lumped agree within
    1 %: the cantilever idealisation itself is accurate for the feed mode (what is left is the
    screw's distributed mass, measured 0.0-0.4 %). The rigid nut block is 4-7 times closer to
    the lumped model than the flexible one: the nut explains the difference."""
    lumped, fe_hz, rigid = sweep[support].T
    assert np.max(np.abs(rigid / lumped - 1.0)) < RIGID_NUT
    assert np.max(np.abs(rigid / lumped - 1.0)) < 0.5 * np.min(np.abs(fe_hz / lumped - 1.0))


def test_fe_reproduces_the_stroke_findings(sweep) -> None:
    """Findings 1-3 from the FE side: fixed-fixed dips inside the stroke, fixed-floating falls
    monotonically, fixed-fixed is higher everywhere."""
    ff, fl = sweep["fixed-fixed"][:, 1], sweep["fixed-floating"][:, 1]
    assert 0 < int(np.argmin(ff)) < len(ff) - 1
    assert np.all(np.diff(fl) < 0)
    assert np.all(ff > fl)


def test_workpiece_off_centre_feed_mode(diagonal: Machine) -> None:
    """With a workpiece off-centre (products of inertia) FE still meets the paper's criterion
    (measured -1.94 %: checked in [-4 %, -1 %]), and with a rigid nut block it matches the
    lumped model within 1 % (measured -0.22 %)."""
    layout = build_layout(diagonal, 0.9, "fixed-fixed", Workpiece(60.0, (0.25, 0.15), 0.15))
    lumped = analyse(layout, "lumped").feed_mode_hz
    error = fe.fe_modes(layout, diagonal.screw).feed_mode_hz / lumped - 1.0
    assert abs(error) < PAPER and -0.04 < error < -0.01
    rigid = fe.fe_modes(layout, diagonal.screw, rigid_nut=True).feed_mode_hz
    assert rigid / lumped - 1.0 == pytest.approx(0.0, abs=RIGID_NUT)


def test_feed_modes_pair_by_mac(diagonal: Machine) -> None:
    """The FE feed mode and the lumped feed mode are the same shape at the shared points."""
    layout = build_layout(diagonal, 0.9, "fixed-fixed")
    result = fe.fe_modes(layout, diagonal.screw, n_modes=12)
    lumped = analyse(layout, "lumped")
    at_points = validation.shapes_at_points(layout, lumped.modes.shapes, lumped.system.labels, result.points)
    assert at_points.shape[0] == result.shapes.shape[0] == 6 * len(result.points)
    mac = validation.mac_matrix(result.shapes, at_points)
    assert int(np.argmax(mac[result.feed_mode])) == lumped.feed_mode
    assert mac[result.feed_mode, lumped.feed_mode] > 0.9  # measured 0.946; the next best 0.21


# ------------------------------------------------------------------ the lead nut on the feed axis
LEAD_RIGID_NUT = 0.015  # lead FE (screw rigid over the nut) vs lumped lead: measured 0.93 % worst


@pytest.mark.slow
@pytest.mark.parametrize("support", SUPPORTS)
def test_lead_nut_fe_matches_the_lumped_lead_model(machine: Machine, support: str) -> None:
    """The studies' nut (nut.model = "lead"): the FE with thread springs and the screw rigid
    over the nut block, as the lumped model has it, agrees on the feed mode within
    LEAD_RIGID_NUT over the stroke (measured -0.93 % to +0.05 %), its eigen solution is
    consistent, and the FE feed mode is the lumped feed mode's shape (MAC > 0.9)."""
    assert machine.nut.model == "lead"
    errors = []
    for s in STROKES[::2]:
        layout = build_layout(machine, float(s), support)
        result = fe.fe_modes(layout, machine.screw, n_modes=12, rigid_nut=True)
        lumped = analyse(layout, "lumped")
        assert result.nut_model == "lead" and result.eigen_residual < 5e-6  # measured <= 1.1e-6
        errors.append(result.feed_mode_hz / lumped.feed_mode_hz - 1.0)
        at_points = validation.shapes_at_points(layout, lumped.modes.shapes, lumped.system.labels, result.points)
        assert validation.mac_matrix(result.shapes, at_points)[result.feed_mode, lumped.feed_mode] > 0.9
    assert np.max(np.abs(errors)) < LEAD_RIGID_NUT


@pytest.mark.slow
def test_lead_and_diagonal_fe_differ_as_the_lumped_models_do(machine: Machine, diagonal: Machine) -> None:
    """The lead nut is not the diagonal one: the FE sees the difference the lumped path sees
    (the lead nut 7.4 % and 2.8 % lower here; FE and lumped ratios within 0.51 % of each other, measured),
    so the FE thread is not a diagonal spring in disguise."""
    for support in SUPPORTS:
        lead, diag = build_layout(machine, 1.2, support), build_layout(diagonal, 1.2, support)
        fe_ratio = (fe.fe_modes(lead, machine.screw, rigid_nut=True).feed_mode_hz
                    / fe.fe_modes(diag, diagonal.screw, rigid_nut=True).feed_mode_hz)
        lumped_ratio = analyse(lead, "lumped").feed_mode_hz / analyse(diag, "lumped").feed_mode_hz
        assert fe_ratio == pytest.approx(lumped_ratio, rel=1.5e-2) and fe_ratio < 0.985


@pytest.mark.parametrize("support, far", [("fixed-free", None), ("fixed-floating", "radial-only")])
def test_every_mounting_and_a_far_bearing_of_its_own_in_fe(diagonal: Machine, support: str, far) -> None:
    """The FE model reads the far end from the layout like every engine: fixed-free (no far
    bearing) and a radial-only far bearing (fixed-supported) meet the paper's criterion for the
    feed mode, and with a rigid nut block match the lumped model within 1 %, as the paper's two
    mountings do."""
    machine = diagonal if far is None else dataclasses.replace(
        diagonal, far_bearing=dataclasses.replace(diagonal.bearing, axial=0.0, tilt=0.0, radial=2e8))
    layout = build_layout(machine, 0.9, support)
    lumped = analyse(layout, "lumped").feed_mode_hz
    assert abs(fe.fe_modes(layout, machine.screw).feed_mode_hz / lumped - 1.0) < PAPER
    assert fe.fe_modes(layout, machine.screw, rigid_nut=True).feed_mode_hz / lumped - 1.0 == pytest.approx(
        0.0, abs=RIGID_NUT)


@pytest.mark.slow
def test_a_bearing_at_its_elastic_centre_moves_the_fe_beam_as_the_refined_model(diagonal: Machine) -> None:
    """``bearing.centre`` reaches the FE model (a rigid arm from the screw's end): the lateral
    modes move 5-8 % for a centre 3 cm inward or beyond the end, and in the same ratio as the
    refined lumped model's (within 0.3 % measured, 0.6 % allowed); the feed mode does not move."""
    def modes(centre: float) -> tuple[np.ndarray, np.ndarray]:
        m = dataclasses.replace(diagonal, bearing=dataclasses.replace(diagonal.bearing, centre=centre))
        layout = build_layout(m, 0.9, "fixed-floating", None, 33)
        return analyse(layout, "lumped").modes.frequencies_hz[:5], fe.fe_modes(layout, m.screw).frequencies_hz[:5]

    lumped_0, fe_0 = modes(0.0)
    for centre in (0.03, -0.03):
        lumped, fem = modes(centre)
        assert fem[0] == pytest.approx(fe_0[0], rel=1e-6) and lumped[0] == pytest.approx(lumped_0[0], rel=1e-6)
        moved = fem[[1, 3]] / fe_0[[1, 3]]
        assert np.all(np.abs(moved - 1.0) > 0.04) and np.all(np.sign(moved - 1.0) == np.sign(centre))
        assert moved == pytest.approx(lumped[[1, 3]] / lumped_0[[1, 3]], rel=6e-3)
