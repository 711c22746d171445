"""modal.py's bookkeeping held to its definitions: the permuted system, the kinetic-energy
fractions, the classifier's per-kind and per-body splits, the batched classifier and the
strain-energy shares (survivors of the mutation run, docs/testing.md)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from bs_pin import modal
from bs_pin.solvers.analysis import analyse, build_system
from bs_pin.errors import ModelError
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import Machine


@pytest.fixture(scope="module")
def refined(machine: Machine):
    """A refined screw with a workpiece: many bodies, every kind of mode among the lowest."""
    return analyse(build_layout(machine, 0.7, "fixed-fixed", Workpiece(30.0, (0.1, -0.1), 0.15), 6), "lumped")


def test_a_permuted_system_carries_the_labels_it_was_permuted_to(machine: Machine) -> None:
    system = build_system(build_layout(machine, 0.9), "lumped")
    order = system.labels[::-1]
    permuted = system.permuted_to(order)
    assert permuted.labels == order
    i, j = system.labels.index(("table", "x")), order.index(("table", "x"))
    assert permuted.mass[j, j] == system.mass[i, i] and permuted.load[j] == system.load[i]
    back = permuted.permuted_to(system.labels)
    np.testing.assert_array_equal(back.stiffness, system.stiffness)


def test_energy_fractions_are_each_coordinates_share_of_the_kinetic_energy(refined) -> None:
    m, phi = refined.system.mass, refined.modes.shapes[:, 3]
    fractions = modal.energy_fractions(m, phi)
    assert fractions.sum() == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_allclose(fractions, phi * (m @ phi) / (phi @ m @ phi), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(modal.energy_fractions(m, 3.0 * phi), fractions, rtol=1e-12, atol=1e-15)


def test_classify_splits_the_energy_by_kind_and_by_body(refined) -> None:
    """Each kind's and each body's share is the sum of its coordinates' fractions, typed here."""
    labels, kinds = refined.system.labels, refined.body_kinds
    for j in range(8):
        fractions = modal.energy_fractions(refined.system.mass, refined.modes.shapes[:, j])
        kind, by_kind, by_body = modal.classify(fractions, labels, kinds)
        coordinate_kinds = modal.coordinate_kinds(labels, kinds)
        expected_kind = {k: sum(f for f, ck in zip(fractions, coordinate_kinds) if ck == k) for k in modal.MODE_KINDS}
        expected_body = {b: sum(f for f, (lb, _) in zip(fractions, labels) if lb == b) for b, _ in labels}
        assert by_kind == pytest.approx(expected_kind, abs=1e-12)
        assert by_body == pytest.approx(expected_body, abs=1e-12)
        assert sum(by_kind.values()) == pytest.approx(1.0) and sum(by_body.values()) == pytest.approx(1.0)
        assert kind == max(expected_kind, key=expected_kind.get)


def test_the_batched_classifier_names_each_mode_as_classify_does(refined) -> None:
    """mode_kinds (the fast path's, a batch axis in front) agrees with classify mode by mode."""
    m, phi = refined.system.mass, refined.modes.shapes
    energy = phi * (m @ phi)  # (nv, modes): phi_i (M phi)_i per coordinate and mode
    kinds = modal.coordinate_kinds(refined.system.labels, refined.body_kinds)
    one = modal.mode_kinds(energy, kinds)
    expected = [refined.mode_info(j).kind for j in range(phi.shape[1])]
    assert list(one) == expected
    batch = modal.mode_kinds(np.stack([energy, energy[:, ::-1]]), kinds)
    assert list(batch[0]) == expected and list(batch[1]) == expected[::-1]
    per_kind = modal.kind_energies(energy, kinds)
    assert per_kind.shape == (len(modal.MODE_KINDS), phi.shape[1])
    np.testing.assert_allclose(per_kind.sum(axis=0), energy.sum(axis=0), rtol=1e-12)
    assert len(set(expected)) >= 3  # the test sees several kinds


def test_a_tie_goes_to_the_first_kind() -> None:
    kinds = ["lateral z", "axial"]
    assert list(modal.mode_kinds(np.array([[0.5], [0.5]]), kinds)) == ["axial"]


def test_an_unknown_body_counts_as_a_table() -> None:
    assert modal.coordinate_kinds([("carriage", "rx"), ("screw_x", "rx")], {"screw_x": "screw"}) == \
        ["table rocking", "torsion"]


def test_shares_are_fractions_of_the_total_and_zero_without_strain_energy() -> None:
    np.testing.assert_allclose(modal.energy_shares(np.array([0.2, 0.3])), [0.4, 0.6], rtol=1e-15)
    zeros = modal.energy_shares(np.zeros(3))
    assert zeros.dtype == float and np.array_equal(zeros, np.zeros(3))  # a rigid mode: no NaN


def test_spring_energies_are_half_k_delta_squared() -> None:
    d = [np.array([[1.0, 0.0], [0.0, 2.0], [0, 0], [0, 0], [0, 0], [0, 0]])]
    k = [(4, 1, 0, 0, 0, 0)]  # integer stiffnesses are numbers like any other
    energies = modal.spring_component_energies(d, k, np.array([0.5, 1.0]))
    np.testing.assert_allclose(energies, [[0.5 * 4 * 0.25, 0.5 * 1 * 4.0, 0, 0, 0, 0]])
    assert modal.spring_energies(d, k, np.array([0.5, 1.0])) == pytest.approx([2.5])


def test_rigid_modes_are_judged_against_their_own_spectrum_in_a_batch() -> None:
    """Each row is one configuration's spectrum: a soft first mode of a soft machine is not rigid
    because another configuration of the sweep is stiff."""
    batch = np.array([[1e-3, 1.0], [1e6, 1e12]])
    np.testing.assert_array_equal(modal.rigid_mask(batch), [[False, False], [False, False]])
    np.testing.assert_array_equal(modal.rigid_mask(np.array([1e-13, 1.0])), [True, False])


def test_a_singular_stiffness_still_gives_the_compliance_along_its_elastic_directions() -> None:
    """K = diag(0, 2, 4): a load (0, 1, 3) does no work on the free direction, so the compliance
    is 1/2 + 9/4; a load with a share along it is infinitely compliant (stiffness 0)."""
    k = np.diag([0.0, 2.0, 4.0])
    assert modal.static_compliance(k, np.array([0.0, 1.0, 3.0])) == pytest.approx(2.75, rel=1e-12)
    assert modal.static_stiffness(k, np.array([0.0, 1.0, 3.0])) == pytest.approx(1 / 2.75, rel=1e-12)
    assert modal.static_compliance(k, np.array([1.0, 1.0, 0.0])) == np.inf
    assert modal.static_stiffness(k, np.array([1.0, 1.0, 0.0])) == 0.0


def test_the_free_share_threshold_is_relative_to_the_load() -> None:
    """A share along the free direction below 1e-9 of |load| is round-off, above it a real one:
    the same for a large load (|load| = 1e3) as for a unit one."""
    k = np.diag([0.0, 2.0])
    assert modal.static_compliance(k, np.array([5e-7, 1e3])) == pytest.approx(1e6 / 2, rel=1e-9)
    assert modal.static_compliance(k, np.array([5e-6, 1e3])) == np.inf


def test_a_zero_load_is_refused_saying_why() -> None:
    with pytest.raises(ModelError, match=r"^the static load does no work on any coordinate \(zero load "
                                               r"vector\): there is no stiffness along it$"):
        modal.static_stiffness(np.eye(2), np.zeros(2))


def test_a_rigid_mode_is_exactly_zero_hz_even_from_a_round_off_negative_eigenvalue() -> None:
    f, rigid = modal.frequencies_from_eigenvalues(np.array([-1e-14, 1e-13, (2 * np.pi) ** 2]))
    np.testing.assert_array_equal(rigid, [True, True, False])
    np.testing.assert_array_equal(f[:2], [0.0, 0.0])
    assert f[2] == pytest.approx(1.0, rel=1e-15)


@pytest.mark.parametrize("mass, message", [
    (np.array([[1.0, np.nan], [np.nan, 1.0]]), r"mass matrix has non-finite entries: a machine value is too large "
                                                r"\(or small\) to compute with in double precision$"),
    (np.array([[1.0, 0.5], [0.0, 1.0]]), "mass matrix is not symmetric"),
    (np.array([[1.0, 0.0], [0.0, 0.0]]), "mass matrix is not positive definite: a coordinate has no inertia"),
])
def test_a_bad_mass_matrix_is_refused_saying_what_is_wrong(mass: np.ndarray, message: str) -> None:
    with pytest.raises(ModelError, match=f"^{message}"):
        modal.check_mass_matrix(mass)


@pytest.mark.parametrize("mass, symmetric", [
    (np.array([[1e3, 1e-10], [0.0, 1e3]]), True),  # round-off: 1e-13 of the largest entry
    (np.array([[2.0, 1.0 + 1e-7], [1.0, 2.0]]), False),  # 1e-7 relative: a real asymmetry
    (np.array([[1e-10, 1e-11], [0.0, 1e-10]]), False),  # tiny masses are judged at their own scale
])
def test_symmetry_is_judged_relative_to_the_matrix(mass: np.ndarray, symmetric: bool) -> None:
    if symmetric:
        modal.check_mass_matrix(mass)
    else:
        with pytest.raises(ModelError, match="^mass matrix is not symmetric$"):
            modal.check_mass_matrix(mass)


def test_a_bad_stiffness_matrix_is_refused_saying_what_is_wrong() -> None:
    m = np.eye(2)
    with pytest.raises(ModelError, match=r"^stiffness matrix has non-finite entries: a machine value is too large "
                                         r"\(or small\) to compute with in double precision$"):
        modal.solve_modes(m, np.array([[1.0, 0.0], [0.0, np.inf]]))
    with pytest.raises(ModelError, match=r"^stiffness matrix is not positive semidefinite \(a negative stiffness\?\)$"):
        modal.solve_modes(m, np.diag([-1e-6, 1.0]))
    modes = modal.solve_modes(m, np.diag([-1e-10, 1.0]))  # round-off below zero: a rigid mode
    assert modes.rigid[0] and modes.frequencies_hz[0] == 0.0
    np.testing.assert_allclose(np.abs(modes.shapes), np.eye(2), atol=1e-12)  # mass-normalised


def test_the_negative_eigenvalue_threshold_scales_with_the_spectrum() -> None:
    """-1e-3 beside 1e6 is round-off (1e-9 of the scale): a rigid mode; -1 beside 1e6 is not."""
    assert modal.solve_modes(np.eye(2), np.diag([-1e-3, 1e6])).rigid[0]
    with pytest.raises(ModelError, match="not positive semidefinite"):
        modal.solve_modes(np.eye(2), np.diag([-1.0, 1e6]))


def test_each_threshold_belongs_to_the_side_its_rule_says() -> None:
    """At exactly the threshold: an eigenvalue of RIGID_TOL x the largest is rigid (<=); a
    negative eigenvalue of exactly -1e-8 x the largest is still round-off (refused only below
    it); a free share of exactly 1e-9 |load| is still round-off (infinite only above it)."""
    np.testing.assert_array_equal(modal.rigid_mask(np.array([modal.RIGID_TOL, 1.0])), [True, False])
    assert modal.solve_modes(np.eye(2), np.diag([-1e-8, 1.0])).rigid[0]
    assert np.isfinite(modal.static_compliance(np.diag([0.0, 2.0]), np.array([1e-9, 1.0])))


def test_canonical_shapes_depend_on_the_eigenspaces_alone() -> None:
    """Two bases of the same modes (each shape's sign flipped, a repeated pair turned by any
    angle) give one canonical basis, still mass-orthonormal eigenvectors of (K, M)."""
    rng = np.random.default_rng(3)
    n = 7
    a = rng.standard_normal((n, n))
    m = a @ a.T + n * np.eye(n)
    l = np.linalg.cholesky(m)
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    lam = np.array([1.0, 4.0, 4.0, 9.0, 16.0, 16.0 * (1 + 1e-9), 25.0])  # two (nearly) repeated pairs
    shapes = np.linalg.solve(l.T, q)  # M-orthonormal: phi^T M phi = I
    k = m @ shapes @ np.diag(lam) @ shapes.T @ m
    hz = np.sqrt(lam) / (2 * np.pi)
    turn = np.eye(n)
    for i, t in ((1, 0.7), (4, -2.1)):
        turn[i:i + 2, i:i + 2] = [[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]]
    other = shapes @ turn @ np.diag([-1, 1, -1, 1, 1, -1, -1])
    one, two = modal.canonical_shapes(hz, shapes, m), modal.canonical_shapes(hz, other, m)
    np.testing.assert_allclose(one, two, atol=1e-12)
    np.testing.assert_allclose(one.T @ m @ one, np.eye(n), atol=1e-12)
    np.testing.assert_allclose(k @ one, m @ one @ np.diag(lam), atol=1e-9 * lam.max())
    assert not np.allclose(one, shapes)  # the signs and the pairs' bases were changed


def test_clusters_are_runs_of_values_each_close_to_the_next() -> None:
    assert modal.clusters([1.0, 1.0 + 1e-8, 1.0 + 2e-8, 2.0, 3.0, 3.0 + 1e-9], 1e-7) == [[0, 1, 2], [3], [4, 5]]
    assert modal.clusters([1.0, 1.0 + 1e-6], 1e-7) == [[0], [1]]
    assert modal.clusters([], 1e-7) == []


def test_clusters_judge_each_gap_relative_to_its_values() -> None:
    assert modal.clusters([1000.0, 1000.0 + 1e-4], 1e-6) == [[0, 1]]  # 1e-7 relative at 1 kHz
    assert modal.clusters([1e-9, 2e-9], 1e-7) == [[0], [1]]  # small values at their own scale
    assert modal.clusters([5.0, 5.0], 0.0) == [[0, 1]]  # an exact repeat ties at any rtol
    assert modal.clusters([0.0, 2.0], 1.0) == [[0, 1]]  # a gap of exactly rtol x value ties


def test_canonical_shapes_of_integer_shapes_are_floats() -> None:
    """A hand-written basis of a repeated pair (the identity, as integers) gets the canonical
    basis, which is not made of integers."""
    out = modal.canonical_shapes(np.array([2.0, 2.0]), np.eye(2, dtype=int), np.eye(2))
    np.testing.assert_allclose(out.T @ out, np.eye(2), atol=1e-12)
    assert not np.allclose(np.abs(out), np.eye(2))


def test_solving_modes_warns_of_nothing() -> None:
    """No warning of any kind, a deprecation included: one is an error in a later numpy."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        modes = modal.solve_modes(np.diag([2.0, 1.0]), np.array([[3.0, -1.0], [-1.0, 1.0]]))
    assert not modes.rigid.any()


def test_an_eigenproblem_lapack_cannot_solve_is_a_model_error_saying_so(monkeypatch) -> None:
    """LAPACK's own failure (it can fail to converge on a pencil of extreme scales, on some
    CPUs' kernels and not others) is a ModelError naming what to look at."""
    def fails(*args, **kwargs):
        raise np.linalg.LinAlgError("the algorithm failed to compute an eigenvalue")

    monkeypatch.setattr(modal.scipy.linalg, "eigh", fails)
    with pytest.raises(ModelError, match=r"^the eigenproblem \(K, M\) cannot be solved in double precision: "
                                         r"a mass, inertia or stiffness is too small or too large beside the "
                                         r"others$"):
        modal.solve_modes(np.eye(2), np.eye(2))
