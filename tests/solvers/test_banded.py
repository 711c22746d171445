"""Tests of the banded O(N) eigensolver (bs_pin.solvers.banded).

The banded O(N) path held to the dense Pinocchio path, and the Sturm count to LAPACK.

Measured on random machines (hypothesis, N = 4..40): frequencies agree to 3e-11 relative at
most, the static stiffness to 1e-13; the tests ask for 1e-9 (the issue's bound).

The banded solver's parts checked one by one on cases with known answers.

The analytic case: ``A = E_blocks (x) diag(c) + a T (x) E_s`` with T = tridiag(-1, 2, -1), i.e.
diagonal blocks ``diag(c) + 2 a E`` and sub-diagonal blocks ``-a E``; its eigenvalues are
``c_j + 2 a (1 - cos(k pi / (blocks + 1)))``, k = 1..blocks, j = 1..s.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bs_pin.errors import ModelError, StrokeError, WorkpieceError
from bs_pin.model.layout import (
    COMPONENTS,
    LayoutBatch,
    LoadPoint,
    Workpiece,
    build_layout,
    build_layout_batch,
)
from bs_pin.model.machine import Machine, reference_machine
from bs_pin.solvers import analysis, banded
from bs_pin.solvers import plan as plans
from bs_pin.solvers import sweep as sweeps

from ..conftest import fuzz, machines, workpieces

TOL = 1e-9


def assembled(plan, batch):
    """The banded backend's blocks of a batch: D, B, h (padded) and the blocks of L^-1."""
    asm = plans.assemble(plan, batch)
    return (*banded.band_blocks(plan, asm), asm.l_inv)


def _check_against_dense(layout) -> None:
    dense = analysis.analyse(layout, "multibody")
    fast = analysis.analyse(layout, "banded")
    k = len(fast.frequencies_hz)
    assert k >= 10
    # every mode below 1 kHz (and the first above) is there, none skipped
    assert np.sum(dense.frequencies_hz < 1000.0) < k
    # 1e-9, or the dense solver's own round-off where that is larger: eigh's eigenvalue error
    # is ~ eps lambda_max, so a frequency f_j is good to ~ eps (f_max / f_j)^2 / 2 relative
    # (random machines with a 1e6 stiffness spread measured 1.1e-9 against a bound of 3e-9)
    bound = TOL + 8 * np.finfo(float).eps * (dense.frequencies_hz[-1] / dense.frequencies_hz[:k]) ** 2
    assert np.all(np.abs(fast.frequencies_hz / dense.frequencies_hz[:k] - 1.0) <= bound)
    assert fast.feed_mode == dense.feed_mode
    assert fast.static_axial_stiffness_n_per_m == pytest.approx(dense.static_axial_stiffness_n_per_m, rel=TOL)
    # the shapes: for a mode clear of its neighbours, the same shape up to sign (by label)
    index = [dense.labels.index(label) for label in fast.labels]
    mass = dense.system.mass[np.ix_(index, index)]
    f = dense.frequencies_hz
    for j in range(k):
        gap = min(abs(f[j] - f[i]) for i in range(len(f)) if i != j) / f[j]
        if gap > 1e-4:
            overlap = fast.shapes[:, j] @ mass @ dense.shapes[index, j]
            assert abs(overlap) == pytest.approx(1.0, abs=1e-6)
    # the sparse M and K are Pinocchio's, reordered
    np.testing.assert_allclose(fast.system.mass.toarray(), mass, atol=1e-12 * np.abs(mass).max())
    stiffness = dense.system.stiffness[np.ix_(index, index)]
    np.testing.assert_allclose(fast.system.stiffness.toarray(), stiffness, atol=1e-10 * np.abs(stiffness).max())


@pytest.mark.slow
@pytest.mark.parametrize("segments", [4, 9, 17, 33])
@pytest.mark.parametrize("support", ["fixed-fixed", "fixed-floating"])
def test_banded_equals_the_dense_pinocchio_path_on_the_reference_machine(segments: int, support: str) -> None:
    m = reference_machine()
    _check_against_dense(build_layout(m, 0.37, support, Workpiece(40.0, (0.2, -0.1), 0.15), segments))


@pytest.mark.slow
@fuzz(12)
@given(data=st.data())
def test_banded_equals_the_dense_path_on_random_machines(data) -> None:
    m = data.draw(machines())
    stroke = data.draw(st.floats(m.stroke.min, m.stroke.max))
    layout = build_layout(m, stroke, data.draw(st.sampled_from(["fixed-fixed", "fixed-floating"])),
                          data.draw(workpieces(m)), data.draw(st.integers(4, 40)))
    _check_against_dense(layout)


def test_banded_with_the_servo_rotor_equals_the_dense_path() -> None:
    m = reference_machine()
    servo = dataclasses.replace(m, coupling=dataclasses.replace(m.coupling, motor="servo", inertia=5e-5),
                                motor=dataclasses.replace(m.motor, rotor_inertia=1.2e-3, servo_stiffness=2e4))
    _check_against_dense(build_layout(servo, 0.8, "fixed-fixed", None, 20))


@pytest.mark.slow
@pytest.mark.parametrize("contact, segments", [("centre", 21), ("distributed", 30)])
def test_banded_equals_the_dense_path_for_every_nut_contact(contact: str, segments: int) -> None:
    m = reference_machine()
    m = dataclasses.replace(m, nut=dataclasses.replace(m.nut, screw_contact=contact))
    _check_against_dense(build_layout(m, 0.61, "fixed-floating", Workpiece(25.0, (-0.1, 0.05), 0.15), segments))


@pytest.mark.slow
def test_a_refined_sweep_takes_the_banded_path_and_equals_the_plain_one() -> None:
    m = reference_machine()
    strokes = np.linspace(m.stroke.min, m.stroke.max, 7)
    r = sweeps.sweep(m, strokes, "fixed-floating", segments=sweeps.BANDED_MIN_SEGMENTS + 1, shapes=True)
    k = r.frequencies_hz.shape[1]
    assert 10 <= k < 6 * (sweeps.BANDED_MIN_SEGMENTS + 2)  # the lowest modes only
    for i, s in enumerate(strokes):
        one = analysis.analyse(build_layout(m, float(s), "fixed-floating", None, sweeps.BANDED_MIN_SEGMENTS + 1))
        np.testing.assert_allclose(r.frequencies_hz[i], one.frequencies_hz[:k], rtol=TOL)
        assert r.feed_mode[i] == one.feed_mode
        assert r.static_axial_stiffness_n_per_m[i] == pytest.approx(one.static_axial_stiffness_n_per_m, rel=TOL)
        assert sweeps.sweep_mode_kinds(r, 6)[i] == [one.mode_info(j).kind for j in range(6)]


def test_the_sturm_count_equals_lapack_eigenvalue_counts() -> None:
    m = reference_machine()
    layout_batch = build_layout_batch(m, [0.3, 0.9], "fixed-fixed", None, 12)
    plan = plans.plan_of(layout_batch)
    d, b, _, _ = assembled(plan, layout_batch)
    eigenvalues = np.linalg.eigvalsh(banded.band_to_dense(d, b))
    for sigma in (1e4, 1e6, 4e7, 3e8):
        expected = np.sum(eigenvalues < sigma, axis=1)
        assert list(banded.negative_count(d, b, np.full(2, sigma))) == list(expected)
        assert expected.max() > 0 or sigma == 1e4


def test_the_band_is_narrow_whatever_the_number_of_bodies() -> None:
    m = reference_machine()
    for n in (8, 100, 1000):
        plan = plans.plan_sweep(m, "fixed-fixed", n)
        assert plan.width == 2  # the table next to the nut's screw body
        assert plan.blocks == math.ceil((n + 1) / 2)


def test_a_free_body_is_refused_not_solved() -> None:
    m = reference_machine()
    free = dataclasses.replace(m, guides=dataclasses.replace(m.guides, lateral=0.0),
                               nut=dataclasses.replace(m.nut, radial=0.0))
    with pytest.raises(ModelError, match="singular"):
        analysis.analyse(build_layout(free, 0.5, "fixed-fixed", None, 20), "banded")


# ------------------------------------------------------------------ memory and the CLI
def test_a_dense_path_that_would_not_fit_is_refused_naming_the_memory(monkeypatch) -> None:
    monkeypatch.setenv("BS_PIN_MEMORY_LIMIT", "1 GB")
    layout = build_layout(reference_machine(), 0.5, "fixed-fixed", None, 100)
    with pytest.raises(ModelError, match=r"^the multibody path at 606 coordinates needs about 14\.7 GB, more "
                                         r"than the 1 GB allowed \(BS_PIN_MEMORY_LIMIT\): use the banded path"):
        analysis.analyse(layout, "multibody")
    assert analysis.analyse(layout, "banded").feed_mode_hz > 100.0  # O(N) memory: it runs


def test_a_bad_memory_limit_names_the_variable(monkeypatch) -> None:
    monkeypatch.setenv("BS_PIN_MEMORY_LIMIT", "lots")
    with pytest.raises(Exception, match="BS_PIN_MEMORY_LIMIT = 'lots'"):
        analysis.available_memory_bytes()


@pytest.mark.slow
def test_modes_with_a_thousand_segments(capsys) -> None:
    from bs_pin.cli.main import main

    assert main(["modes", "--stroke", "0.5", "--segments", "1000", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["segments"] == 1000 and out["path"] == "banded"
    f = np.array(out["frequencies_hz"])
    assert np.all(np.diff(f) >= 0) and len(f) >= 10
    # converged: within 0.5 % of the auto-refined screw's frequencies
    auto = analysis.analyse(build_layout(reference_machine(), 0.5, "fixed-fixed", None, 64), "banded")
    np.testing.assert_allclose(f[:10], auto.frequencies_hz[:10], rtol=5e-3)


def test_the_multibody_path_too_large_is_exit_2_one_line(monkeypatch, capsys) -> None:
    from bs_pin.cli.main import main

    monkeypatch.setenv("BS_PIN_MEMORY_LIMIT", "500 MB")
    assert main(["modes", "--stroke", "0.5", "--segments", "80", "--path", "multibody"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "486 coordinates needs about" in err and "500 MB allowed (BS_PIN_MEMORY_LIMIT)" in err


# ------------------------------------------------------------------ auto and validity
@pytest.mark.slow
def test_auto_segments_follows_its_rule() -> None:
    m: Machine = reference_machine()
    r = analysis.auto_segments(m, 0.2, "fixed-fixed")
    n = r.segments
    assert r.converged and n in analysis.AUTO_SEQUENCE

    def first_ten(k: int) -> np.ndarray:  # the dense lumped path: an independent solve
        return analysis.analyse(build_layout(m, 0.2, "fixed-fixed", None, k), "lumped").frequencies_hz[:10]

    assert np.max(np.abs(first_ten(2 * n) / first_ten(n) - 1.0)) < analysis.AUTO_TOL
    if n > analysis.AUTO_SEQUENCE[0]:
        assert np.max(np.abs(first_ten(n) / first_ten(n // 2) - 1.0)) >= analysis.AUTO_TOL


def test_modes_defaults_to_the_refined_screw_and_says_which(capsys) -> None:
    from bs_pin.cli.main import main

    assert main(["modes", "--stroke", "0.2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["segments"] == out["refinement"]["segments"] > 3
    assert "0.5 %" in out["refinement"]["rule"] and out["provenance"]["segments_rule"] == out["refinement"]["rule"]
    # the case: 76.7 Hz lateral with the refined screw, not the three-block 22.5 Hz
    assert out["modes"][0]["frequency_hz"] == pytest.approx(76.7, abs=0.3)
    assert all(mode["valid"] for mode in out["modes"])


def test_the_three_block_models_lateral_and_torsional_modes_are_marked(capsys) -> None:
    from bs_pin.cli.main import main

    assert main(["modes", "--stroke", "0.2", "--segments", "3", "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)["modes"]
    marked = [m for m in modes if not m["valid"]]
    assert {m["kind"] for m in marked} >= {"lateral y", "lateral z", "torsion"}
    assert all(m["kind"] in analysis.THREE_BLOCK_INVALID_KINDS for m in marked)
    assert next(m for m in modes if m["feed"])["valid"]  # the feed mode is what it is for
    assert "outside the three-block model's validity" in marked[0]["validity"]
    assert main(["modes", "--stroke", "0.2", "--segments", "3"]) == 0
    text = capsys.readouterr().out
    assert "22.48* lateral y" in text and "\n* outside the three-block model's validity" in text


def chain(c, a: float, blocks: int, n: int = 1):
    """(D, B, eigenvalues ascending) of the analytic block-tridiagonal chain, n copies."""
    c = np.asarray(c, dtype=float)
    s = len(c)
    d = np.broadcast_to(np.diag(c) + 2 * a * np.eye(s), (n, blocks, s, s)).copy()
    b = np.broadcast_to(-a * np.eye(s), (n, blocks - 1, s, s)).copy()
    k = np.arange(1, blocks + 1)
    lam = np.sort((c[None, :] + 2 * a * (1 - np.cos(k * np.pi / (blocks + 1)))[:, None]).ravel())
    return d, b, lam


def random_band(n: int, blocks: int, s: int, seed: int, shift: float = 0.0):
    """(D, B) of random symmetric block-tridiagonal matrices with non-symmetric B blocks."""
    rng = np.random.default_rng(seed)
    d = rng.standard_normal((n, blocks, s, s))
    d = d + np.swapaxes(d, 2, 3) + shift * np.eye(s)
    b = rng.standard_normal((n, blocks - 1, s, s))
    return d, b


# ------------------------------------------------------------------ dense and sparse
def test_dense_places_every_block_and_its_transpose() -> None:
    d, b = random_band(2, 4, 3, seed=1)
    a = banded.band_to_dense(d, b)
    assert a.shape == (2, 12, 12)
    for i in range(4):
        np.testing.assert_array_equal(a[:, 3 * i:3 * i + 3, 3 * i:3 * i + 3], d[:, i])
        for j in range(4):
            if j == i + 1:
                np.testing.assert_array_equal(a[:, 3 * j:3 * j + 3, 3 * i:3 * i + 3], b[:, i])
                np.testing.assert_array_equal(a[:, 3 * i:3 * i + 3, 3 * j:3 * j + 3], np.swapaxes(b[:, i], 1, 2))
            elif abs(i - j) > 1:
                assert not a[:, 3 * i:3 * i + 3, 3 * j:3 * j + 3].any()
    for k in range(2):
        np.testing.assert_array_equal(banded.dense_sparse_blocks(d[k], b[k]).toarray(), a[k])


def test_the_analytic_chain_has_its_known_eigenvalues() -> None:
    d, b, lam = chain([1.0, 3.5, 7.25], 2.0, 5)
    np.testing.assert_allclose(np.linalg.eigvalsh(banded.band_to_dense(d, b))[0], lam, rtol=1e-13)


# ------------------------------------------------------------------ factor and solve
@pytest.mark.parametrize("blocks", [1, 2, 5])
def test_factor_and_solve_equal_a_dense_solve(blocks: int) -> None:
    d, b = random_band(3, blocks, 4, seed=blocks, shift=40.0)  # diagonally dominant: positive definite
    a = banded.band_to_dense(d, b)
    assert np.all(np.linalg.eigvalsh(a) > 0)
    rhs = np.random.default_rng(7).standard_normal((3, 4 * blocks, 2))
    f = banded.factor(d, b)
    np.testing.assert_allclose(banded.solve_factored(f, rhs), np.linalg.solve(a, rhs), rtol=1e-12, atol=1e-14)
    # the kept arrays are what their names say
    assert f.l_inv.shape == (blocks, 3, 4, 4) and f.g.shape == (blocks - 1, 3, 4, 4)
    np.testing.assert_array_equal(f.l_inv_t, np.swapaxes(f.l_inv, 2, 3))
    np.testing.assert_array_equal(f.g_t, np.swapaxes(f.g, 2, 3))
    lower = np.linalg.inv(f.l_inv[0, 0])
    np.testing.assert_allclose(lower @ lower.T, d[0, 0], rtol=1e-13)
    assert np.allclose(np.triu(lower, 1), 0.0)


def test_factor_with_a_shift_per_configuration() -> None:
    d, b, lam = chain([1.0, 2.0, 4.0], 1.0, 6, n=3)
    sigma = np.array([0.0, 0.5, -3.0])
    f = banded.factor(d, b, sigma)
    rhs = np.random.default_rng(3).standard_normal((3, 18, 1))
    a = banded.band_to_dense(d, b)
    for i in range(3):
        expected = np.linalg.solve(a[i] - sigma[i] * np.eye(18), rhs[i])
        np.testing.assert_allclose(banded.solve_factored(f, rhs)[i], expected, rtol=1e-12)
    # a scalar shift is every configuration's
    np.testing.assert_allclose(banded.solve_factored(banded.factor(d, b, 0.5), rhs)[2],
                               np.linalg.solve(a[2] - 0.5 * np.eye(18), rhs[2]), rtol=1e-12)


def test_factor_rows_keeps_the_configurations_asked_for() -> None:
    d, b = random_band(4, 3, 2, seed=5, shift=30.0)
    f = banded.factor(d, b)
    rhs = np.random.default_rng(4).standard_normal((4, 6, 1))
    which = np.array([False, True, False, True])
    np.testing.assert_allclose(banded.solve_factored(f.rows(which), rhs[which]), banded.solve_factored(f, rhs)[which], rtol=1e-14)
    np.testing.assert_allclose(banded.solve_factored(f.rows(np.array([2])), rhs[[2]]), banded.solve_factored(f, rhs)[[2]], rtol=1e-14)


@pytest.mark.parametrize("at", [0, 3])
def test_a_matrix_that_is_not_positive_definite_is_refused(at: int) -> None:
    d, b, lam = chain([1.0, 2.0], 1.0, 4)
    # a shift above the lowest eigenvalue: the factor fails in some block
    with pytest.raises(ModelError, match=r"^a stiffness matrix of the sweep is singular \(a free direction\)$"):
        banded.factor(d, b, lam[0] + 1e-3)
    d2 = d.copy()
    d2[0, at] = -np.eye(2)  # one block negative definite on its own
    with pytest.raises(ModelError, match=r"^a stiffness matrix of the sweep is singular \(a free direction\)$"):
        banded.factor(d2, b)


# ------------------------------------------------------------------ the Sturm count
def test_the_sturm_count_at_shifts_between_known_eigenvalues() -> None:
    d, b, lam = chain([1.0, 3.5, 7.25], 2.0, 5, n=1)
    mids = np.concatenate([[lam[0] - 1.0], 0.5 * (lam[1:] + lam[:-1]), [lam[-1] + 1.0]])
    for expected, sigma in enumerate(mids):
        if expected < len(lam) and sigma == lam[expected]:
            continue
        assert banded.negative_count(d, b, np.array([sigma]))[0] == np.sum(lam < sigma) == expected


def test_the_sturm_count_per_configuration_on_random_matrices() -> None:
    d, b = random_band(3, 6, 4, seed=11)  # indefinite
    lam = np.linalg.eigvalsh(banded.band_to_dense(d, b))
    # a different shift in every configuration, each halfway between two of its eigenvalues
    picks = np.array([3, 11, 20])
    sigma = 0.5 * (lam[np.arange(3), picks] + lam[np.arange(3), picks + 1])
    counts = banded.negative_count(d, b, sigma)
    assert counts.dtype.kind == "i" and list(counts) == list(picks + 1)  # counts, not floats
    for i in range(3):  # and each shift in turn for all
        counts = banded.negative_count(d, b, np.full(3, sigma[i]))
        assert list(counts) == list(np.sum(lam < sigma[i], axis=1))


def test_the_sturm_count_of_one_block() -> None:
    d, b = random_band(1, 1, 5, seed=2)
    lam = np.linalg.eigvalsh(d[0, 0])
    for j in range(4):
        assert banded.negative_count(d, b, np.array([0.5 * (lam[j] + lam[j + 1])]))[0] == j + 1


# ------------------------------------------------------------------ the plan
def test_a_plan_keeps_what_it_was_built_for() -> None:
    m = reference_machine()
    plan = plans.plan_sweep(m, "fixed-floating", 12, 0.15)
    assert plan.machine is m and plan.support == "fixed-floating" and plan.segments == 12
    assert plan.workpiece_side == 0.15
    assert plan.width == 2 and plan.size == 12 and plan.blocks == 7 and plan.padded == 84
    assert plan.nv == 6 * len(plan.body_order) == len(plan.labels) == len(plan.coordinate_kinds)
    assert plan.labels[:6] == tuple((plan.body_order[0], c) for c in COMPONENTS)
    assert plan.body_order[plan.load_body] == "table"
    for a in (plan.end_spring, plan.end_body, plan.end_sign, plan.end_lead, plan.pair_first, plan.pair_second):
        assert not a.flags.writeable  # a cached plan is shared by every sweep: read-only
    # a workpiece is a part of the table: the plan is the one without it
    bare = plans.plan_sweep(m, "fixed-floating", 12)
    assert bare.workpiece_side is None and bare.body_order == plan.body_order
    # a side that cannot fit on the table is refused as a batch with that cube refuses it
    with pytest.raises(WorkpieceError, match=r"^workpiece side = 5\.0: the cube must fit on the table top"):
        plans.plan_sweep(m, "fixed-floating", 12, 5.0)
    # the defaults: fixed-fixed, 33 segments, no workpiece
    for default in (plans.plan_sweep(m), plans.plan_for(m)):
        assert (default.support, default.segments, default.workpiece_side) == ("fixed-fixed", 3, None)
        assert default.nv == 24  # the paper's three blocks and the table
    # the same plan, cached
    assert plans.plan_for(m, "fixed-floating", 12, 0.15) is plans.plan_for(m, "fixed-floating", 12, 0.15)
    assert plans.plan_for(m, "fixed-floating", 12, 0.15).workpiece_side == 0.15


def test_the_plan_of_a_machine_with_a_short_stroke_range() -> None:
    m = reference_machine()
    short = dataclasses.replace(m, stroke=dataclasses.replace(m.stroke, min=0.5, max=0.6))
    # built at the middle of the range (any stroke outside it is refused)
    plan = plans.plan_sweep(short, "fixed-fixed", 8, 0.15)
    assert plan.body_order == plans.plan_sweep(m, "fixed-fixed", 8).body_order
    with pytest.raises(StrokeError):
        build_layout_batch(short, [0.7], "fixed-fixed", None, 8)


# ------------------------------------------------------------------ chunks
def reference_batch(n: int = 4, segments: int = 20, support: str = "fixed-fixed"):
    m = reference_machine()
    strokes = np.linspace(m.stroke.min, m.stroke.max, n)
    return m, plans.plan_sweep(m, support, segments), build_layout_batch(m, strokes, support, None, segments)


def same_result(a, b, rtol: float = 1e-9) -> None:
    np.testing.assert_allclose(a.frequencies_hz, b.frequencies_hz, rtol=rtol)
    np.testing.assert_array_equal(a.feed_mode, b.feed_mode)
    np.testing.assert_allclose(a.feed_mode_hz, b.feed_mode_hz, rtol=rtol)
    np.testing.assert_allclose(a.static_axial_stiffness_n_per_m, b.static_axial_stiffness_n_per_m, rtol=rtol)
    np.testing.assert_array_equal(a.certified, b.certified)
    np.testing.assert_array_equal(a.fallback, b.fallback)
    for x, y in ((a.shapes, b.shapes), (a.energy, b.energy)):
        assert (x is None) == (y is None)
        if x is not None:  # up to sign; the energies are sign-free
            assert x.shape == y.shape
    if a.energy is not None:
        np.testing.assert_allclose(a.energy, b.energy, atol=1e-6)


def test_lowest_modes_gives_no_shapes_unless_asked() -> None:
    _, plan, lb = reference_batch(2)
    r = banded.lowest_modes(plan, lb)
    assert r.shapes is None and r.energy is None
    assert r.frequencies_hz.shape[1] >= 10


class Spy:
    """Records the (i, j) of every LayoutBatch.configurations call, and banded.assemble calls."""

    def __init__(self, monkeypatch) -> None:
        self.chunks: list[tuple[int, int]] = []
        self.assembled: list[int] = []
        configurations, assemble = LayoutBatch.configurations, banded.assemble

        def spy_configurations(batch, i, j):
            self.chunks.append((i, j))
            return configurations(batch, i, j)

        def spy_assemble(plan, batch, load_point=None):
            self.assembled.append(len(batch.strokes))
            return assemble(plan, batch, load_point)

        monkeypatch.setattr(LayoutBatch, "configurations", spy_configurations)
        monkeypatch.setattr(banded, "assemble", spy_assemble)


@pytest.mark.slow
@pytest.mark.parametrize("fit", [0, 1, 2, 3, 5])
def test_a_chunk_is_as_many_configurations_as_fit_the_work_bound(monkeypatch, fit: int) -> None:
    _, plan, lb = reference_batch(5)
    whole = banded.lowest_modes(plan, lb, count=6, shapes=True)
    per_config = 8 * plan.padded * (4 * 6 + 24 * banded.BLOCK)  # bytes of one configuration's arrays
    monkeypatch.setattr(banded, "WORK_BYTES", fit * per_config if fit else per_config // 2)  # exactly fit
    spy = Spy(monkeypatch)
    r = banded.lowest_modes(plan, lb, count=6, shapes=True)
    size = max(fit, 1)
    assert spy.chunks == [(i, min(i + size, 5)) for i in range(0, 5, size)]
    same_result(r, whole)
    bare = banded.lowest_modes(plan, lb, count=6)  # no shapes: none joined
    assert bare.shapes is None and bare.energy is None
    np.testing.assert_allclose(bare.frequencies_hz, whole.frequencies_hz, rtol=1e-9)


def test_a_chunk_that_found_fewer_modes_is_solved_again_for_the_batch_k(monkeypatch) -> None:
    _, plan, lb = reference_batch(4)
    # count 1 below 150 Hz: strokes 0 and 3 need three modes (77, 77 Hz lateral, 152-160 Hz feed),
    # 1 and 2 four (123, 123 Hz lateral, the feed at 140-142 Hz, and the first above 150 Hz)
    each = [banded.lowest_modes(plan, lb.configurations(i, i + 1), count=1, below_hz=150.0, shapes=True)
            for i in range(4)]
    widths = [e.frequencies_hz.shape[1] for e in each]
    assert widths == [3, 4, 4, 3]  # what each needs
    k = max(widths)
    # what each chunk's Lanczos run certified before the batch's k is known: at least its
    # need, more where the residuals allowed (near the tolerance: how many depends on the CPU)
    certified = [banded._lowest(plan, lb.configurations(i, i + 1), 1, 150.0, True)[0].frequencies_hz.shape[1]
                 for i in range(4)]
    assert all(c >= w for c, w in zip(certified, widths))
    monkeypatch.setattr(banded, "WORK_BYTES", 1)  # one configuration a chunk
    spy = Spy(monkeypatch)
    r = banded.lowest_modes(plan, lb, count=1, below_hz=150.0, shapes=True)
    assert r.frequencies_hz.shape == (4, k) and r.shapes.shape == (4, plan.nv, k) and r.energy.shape == r.shapes.shape
    # once per chunk, and again for each chunk with fewer than k certified, not for the others
    assert set(spy.assembled) == {1} and len(spy.assembled) == 4 + sum(c < k for c in certified)
    monkeypatch.undo()
    full = banded.lowest_modes(plan, lb, count=k, below_hz=150.0, shapes=True)
    same_result(r, full)
    np.testing.assert_array_equal(r.feed_mode, [2, 2, 2, 2])
    np.testing.assert_allclose(r.feed_mode_hz, [e.feed_mode_hz[0] for e in each], rtol=1e-9)


# ------------------------------------------------------------------ the feed mode beyond count
@pytest.mark.slow
@pytest.mark.parametrize("segments", [8, 20])  # the dense direct solve (nv <= 90), and Lanczos
def test_the_feed_mode_is_found_when_it_lies_above_count_and_below_hz(segments: int) -> None:
    """A bug this mutation run found: asked for fewer modes than the feed mode's index and a
    ``below_hz`` under it, the dense direct solve named the first mode the feed mode (118.6 Hz
    instead of 143.8 Hz) and a batch refused ("internal: a feed mode beyond the modes kept")."""
    m = reference_machine()
    layout = build_layout(m, 0.5, "fixed-fixed", None, segments)
    dense = analysis.analyse(layout, "multibody")
    assert dense.feed_mode == 2 and dense.frequencies_hz[2] > 140.0
    for count in (1, 2, 3):
        r = banded.layout_modes(layout, count, 10.0)
        assert r.feed_mode == 2 and len(r.frequencies_hz) == 3
        np.testing.assert_allclose(r.frequencies_hz, dense.frequencies_hz[:3], rtol=1e-9)
    strokes = np.linspace(m.stroke.min, m.stroke.max, 4)
    lb = build_layout_batch(m, strokes, "fixed-fixed", None, segments)
    r = banded.lowest_modes(plans.plan_of(lb), lb, count=2, below_hz=100.0)
    for i, s in enumerate(strokes):
        one = analysis.analyse(build_layout(m, float(s), "fixed-fixed", None, segments), "multibody")
        assert r.feed_mode[i] == one.feed_mode
        assert r.feed_mode_hz[i] == pytest.approx(one.feed_mode_hz, rel=1e-9)


# ------------------------------------------------------------------ certification and fallbacks
def decoupled_nut():
    """The reference machine with a nut of no radial and no tilt stiffness: the screw's bending
    is decoupled from the table, and its y and z bending modes are exact pairs (a round screw
    on isotropic bearings); the load excites only the table and the screw's axial/torsion
    subspace, an invariant subspace of A."""
    m = reference_machine()
    return dataclasses.replace(m, nut=dataclasses.replace(m.nut, radial=0.0, tilt=0.0))


def check_batch_against_dense(m, r, strokes, segments: int, below_hz: float = 1000.0) -> None:
    k = r.frequencies_hz.shape[1]
    for i, s in enumerate(strokes):
        one = analysis.analyse(build_layout(m, float(s), "fixed-fixed", None, segments), "multibody")
        assert np.sum(one.frequencies_hz < below_hz) < k
        np.testing.assert_allclose(r.frequencies_hz[i], one.frequencies_hz[:k], rtol=1e-9)
        assert r.feed_mode[i] == one.feed_mode
        assert r.feed_mode_hz[i] == pytest.approx(one.feed_mode_hz, rel=1e-9)
        assert r.static_axial_stiffness_n_per_m[i] == pytest.approx(one.static_axial_stiffness_n_per_m, rel=1e-9)
        if r.energy is not None:  # each mode's kinetic energy terms sum to 1 (mass-normalised)
            np.testing.assert_allclose(r.energy[i].sum(axis=0), 1.0, rtol=1e-9)


@pytest.mark.slow
def test_exact_pairs_missed_by_a_single_vector_lanczos_are_caught_by_the_sturm_count(monkeypatch) -> None:
    """One start vector finds one vector of each exact pair: the Sturm count sees the partner
    missing, and the second try (a block of two) certifies every configuration."""
    m = decoupled_nut()
    strokes = np.linspace(m.stroke.min, m.stroke.max, 6)
    lb = build_layout_batch(m, strokes, "fixed-fixed", None, 20)
    plan = plans.plan_of(lb)
    assert plan.nv > banded.DENSE_DIRECT_MAX
    monkeypatch.setattr(banded, "BLOCK", 1)
    r = banded.lowest_modes(plan, lb, shapes=True)
    assert r.fallback.all() and r.certified.all()
    f = r.frequencies_hz
    assert np.any(np.abs(f[:, 1:] / f[:, :-1] - 1) < 1e-12)  # the exact pairs are there
    check_batch_against_dense(m, r, strokes, 20)


@pytest.mark.slow
def test_a_breakdown_goes_on_from_fresh_directions(monkeypatch) -> None:
    """25 modes with one start vector: the load's Krylov space exhausts its invariant subspace
    (breakdown: Lanczos goes on from fresh directions at dimension 38, the subspace's size).
    Whichever configurations Lanczos certifies on this CPU's kernels, every one it does not
    certify went on to the second try, and every answer is the dense path's."""
    m = decoupled_nut()
    strokes = np.linspace(m.stroke.min, m.stroke.max, 6)
    lb = build_layout_batch(m, strokes, "fixed-fixed", None, 16)
    monkeypatch.setattr(banded, "BLOCK", 1)
    seeds = []
    rng = np.random.default_rng

    def spy(seed=None):
        seeds.append(seed)
        return rng(seed)

    monkeypatch.setattr(np.random, "default_rng", spy)
    r = banded.lowest_modes(plans.plan_of(lb), lb, count=25, shapes=True)
    monkeypatch.undo()
    assert banded.SEED + 38 in seeds  # fresh directions at dim 38: the breakdown
    assert r.frequencies_hz.shape == (6, 25)
    assert np.all(r.fallback | r.certified)  # not certified by the first try: tried again
    check_batch_against_dense(m, r, strokes, 16)


@pytest.mark.slow
def test_a_configuration_no_lanczos_try_certifies_gets_the_dense_solvers_modes(monkeypatch) -> None:
    """The last configuration's Sturm count is made to disagree with Lanczos (one eigenvalue
    more below sigma than it found, as when a mode was missed), so neither the first try nor
    the second (a larger block) certifies it on any CPU: the dense solver gives its modes, and
    only it is marked not Sturm-checked."""
    m = decoupled_nut()
    strokes = np.linspace(m.stroke.min, m.stroke.max, 6)
    lb = build_layout_batch(m, strokes, "fixed-fixed", None, 16)
    plan = plans.plan_of(lb)
    last = assembled(plan, lb)[0][-1]
    count = banded.negative_count
    lied = []

    def missed_one(d, b, sigma):
        c = count(d, b, sigma)
        target = np.array([np.allclose(di, last, rtol=1e-12, atol=0.0) for di in d])
        lied.append(int(target.sum()))
        return c + target

    monkeypatch.setattr(banded, "negative_count", missed_one)
    r = banded.lowest_modes(plan, lb, count=25, shapes=True)
    monkeypatch.undo()
    assert lied.count(1) >= 2  # both tries asked about it
    assert r.frequencies_hz.shape == (6, 25)
    assert r.fallback[-1] and not r.certified[-1]
    np.testing.assert_array_equal(r.certified[:-1], [True] * 5)
    check_batch_against_dense(m, r, strokes, 16)


@pytest.mark.slow
def test_every_mode_below_hz_is_more_than_lanczos_holds_so_the_dense_solver_gives_them(monkeypatch) -> None:
    m = reference_machine()
    layout = build_layout(m, 0.5, "fixed-fixed", None, 16)
    dense = analysis.analyse(layout, "multibody")
    r = banded.layout_modes(layout, 10, 1e6)  # every one of the 102 modes is below 1 MHz
    assert len(r.frequencies_hz) == 102 and r.fallback and not r.certified
    np.testing.assert_allclose(r.frequencies_hz, dense.frequencies_hz, rtol=1e-9)
    assert r.feed_mode == dense.feed_mode
    monkeypatch.setattr(banded, "DENSE_FALLBACK_MAX", 101)
    with pytest.raises(ModelError, match=r"^the banded eigensolver could not certify the lowest modes of 1 "
                                         r"configuration\(s\) of 102 coordinates, too many for the dense solver$"):
        banded.layout_modes(layout, 10, 1e6)
    monkeypatch.setattr(banded, "DENSE_FALLBACK_MAX", 102)
    assert len(banded.layout_modes(layout, 10, 1e6).frequencies_hz) == 102


# ------------------------------------------------------------------ how many modes
def test_the_dense_direct_solve_keeps_what_the_neediest_configuration_needs() -> None:
    m = reference_machine()
    strokes = np.linspace(m.stroke.min, m.stroke.max, 4)
    lb = build_layout_batch(m, strokes, "fixed-fixed", None, 8)
    plan = plans.plan_of(lb)
    assert plan.nv <= banded.DENSE_DIRECT_MAX
    below = [np.sum(analysis.analyse(build_layout(m, float(s), "fixed-fixed", None, 8), "multibody")
                    .frequencies_hz < 150.0) for s in strokes]
    r = banded.lowest_modes(plan, lb, count=1, below_hz=150.0)
    assert r.frequencies_hz.shape == (4, max(below) + 1) and max(below) > min(below)
    assert banded.lowest_modes(plan, lb, count=9, below_hz=150.0).frequencies_hz.shape == (4, 9)
    assert banded.lowest_modes(plan, lb, count=plan.nv + 5).frequencies_hz.shape == (4, plan.nv)  # at most nv


def test_a_mode_exactly_at_below_hz_is_the_first_above_not_below() -> None:
    """The rule is lambda < (2 pi below_hz)^2, strictly. Exactly at the boundary it is tested on
    the eigenvalue itself (_dense_modes takes the bound in rad^2/s^2 and repeats the same eigh
    on the same matrices in this process: the same bits); through ``below_hz`` on the two
    neighbouring floats around the eigenvalue's frequency, since (2 pi f)^2 need not hit an
    eigenvalue exactly for any float f (it depends on the CPU's LAPACK kernels)."""
    m = reference_machine()
    lb = build_layout_batch(m, [0.5], "fixed-fixed", None, 8)
    plan = plans.plan_of(lb)
    d, b, h, _ = assembled(plan, lb)
    lam = np.linalg.eigh(banded.band_to_dense(d, b))[0][0]  # the dense direct solve's own eigenvalues
    h_unit = h / np.linalg.norm(h, axis=1, keepdims=True)
    assert banded._dense_modes(d, b, plan.nv, 1, float(lam[6]), h_unit)[2] == 7  # exactly at: not below
    assert banded._dense_modes(d, b, plan.nv, 1, float(np.nextafter(lam[6], np.inf)), h_unit)[2] == 8
    # the largest f with (2 pi f)^2 <= lambda_6 and the next float: a bounded search (a few ulps)
    f = math.sqrt(lam[6]) / (2 * math.pi)
    for _ in range(64):
        if (2.0 * math.pi * f) ** 2 > lam[6]:
            f = float(np.nextafter(f, -np.inf))
        elif (2.0 * math.pi * float(np.nextafter(f, np.inf))) ** 2 <= lam[6]:
            f = float(np.nextafter(f, np.inf))
        else:
            break
    else:
        pytest.fail("no float frequency brackets eigenvalue 6 within 64 ulps")
    above = float(np.nextafter(f, np.inf))
    assert (2.0 * math.pi * f) ** 2 <= lam[6] < (2.0 * math.pi * above) ** 2
    assert banded.lowest_modes(plan, lb, count=1, below_hz=f).frequencies_hz.shape == (1, 7)
    assert banded.lowest_modes(plan, lb, count=1, below_hz=above).frequencies_hz.shape == (1, 8)


# ------------------------------------------------------------------ a load elsewhere
def test_a_load_elsewhere_is_the_layouts_own() -> None:
    m = reference_machine()
    layout = build_layout(m, 0.5, "fixed-fixed", None, 20)
    x, _, z = layout.load.point_world
    layout = dataclasses.replace(layout, load=LoadPoint("table", (x + 0.05, 0.03, z + 0.02), (0.6, 0.8, 0.0)))
    lumped = analysis.analyse(layout, "lumped")
    r = banded.layout_modes(layout)
    assert r.static_axial_stiffness_n_per_m == pytest.approx(lumped.static_axial_stiffness_n_per_m, rel=1e-9)
    assert r.static_axial_stiffness_n_per_m > 2 * banded.layout_modes(build_layout(m, 0.5, "fixed-fixed", None, 20)) \
        .static_axial_stiffness_n_per_m  # not the default load's (x at the table's centre of gravity)
    index = [lumped.labels.index(label) for label in r.labels]
    np.testing.assert_allclose(r.load, lumped.system.load[index], rtol=1e-12, atol=1e-15)
    assert r.feed_mode == analysis.analyse(layout, "multibody").feed_mode
    assert r.certified and not r.fallback
    # the sparse M and K, and their static stiffness 1 / (g^T K^-1 g)
    k = r.stiffness.toarray()
    assert 1.0 / (r.load @ np.linalg.solve(k, r.load)) == pytest.approx(r.static_axial_stiffness_n_per_m, rel=1e-9)
    np.testing.assert_allclose(r.mass.toarray(), lumped.system.mass[np.ix_(index, index)], atol=1e-12)


def test_on_the_dense_direct_path_only_the_chunks_with_fewer_modes_are_solved_again(monkeypatch) -> None:
    """The dense direct solve keeps exactly what its configuration needs, so each chunk's width
    is known: those with k already are kept as they are."""
    m = reference_machine()
    strokes = np.linspace(m.stroke.min, m.stroke.max, 4)
    lb = build_layout_batch(m, strokes, "fixed-fixed", None, 8)
    plan = plans.plan_of(lb)
    widths = [banded.lowest_modes(plan, lb.configurations(i, i + 1), count=1, below_hz=150.0).frequencies_hz.shape[1]
              for i in range(4)]
    k = max(widths)
    assert 0 < widths.count(k) < 4
    monkeypatch.setattr(banded, "WORK_BYTES", 1)
    spy = Spy(monkeypatch)
    r = banded.lowest_modes(plan, lb, count=1, below_hz=150.0)
    assert r.frequencies_hz.shape == (4, k)
    assert len(spy.assembled) == 4 + sum(w < k for w in widths)


@pytest.mark.parametrize("mass_diameter", [0.06, 0.08, 0.1])
@pytest.mark.parametrize("nut_coupled", [True, False])
def test_a_feed_mode_high_among_the_modes_is_proven_not_guessed(mass_diameter: float, nut_coupled: bool) -> None:
    """A heavy screw (its mass diameter 2 to 3 times its stiffness diameter) puts three to eight
    lateral and torsional modes below the feed mode: asked for one mode below 1 Hz, Lanczos must
    go on until the feed mode is proven (its share of the load more than every mode not found
    could carry), and name it as the dense path does."""
    m = reference_machine()
    nut = m.nut if nut_coupled else decoupled_nut().nut
    m = dataclasses.replace(m, screw=dataclasses.replace(m.screw, mass_diameter=mass_diameter), nut=nut)
    layout = build_layout(m, 0.5, "fixed-fixed", None, 20)
    dense = analysis.analyse(layout, "multibody")
    assert dense.feed_mode >= 3
    r = banded.layout_modes(layout, 1, 1.0)
    assert r.feed_mode == dense.feed_mode and r.certified
    k = len(r.frequencies_hz)
    assert k > dense.feed_mode
    np.testing.assert_allclose(r.frequencies_hz, dense.frequencies_hz[:k], rtol=1e-9)


@pytest.mark.slow
def test_a_batch_proves_each_configurations_feed_mode_on_its_own() -> None:
    """The proof is per configuration: one configuration's well-converged feed mode proves
    nothing about another's."""
    m = reference_machine()
    m = dataclasses.replace(m, screw=dataclasses.replace(m.screw, mass_diameter=0.1), nut=decoupled_nut().nut)
    strokes = np.linspace(m.stroke.min, m.stroke.max, 5)
    lb = build_layout_batch(m, strokes, "fixed-fixed", None, 20)
    r = banded.lowest_modes(plans.plan_of(lb), lb, count=1, below_hz=1.0)
    k = r.frequencies_hz.shape[1]
    for i, s in enumerate(strokes):
        one = analysis.analyse(build_layout(m, float(s), "fixed-fixed", None, 20), "multibody")
        assert r.feed_mode[i] == one.feed_mode >= 3
        np.testing.assert_allclose(r.frequencies_hz[i], one.frequencies_hz[:k], rtol=1e-9)


@pytest.mark.slow
def test_sixty_modes_fit_the_first_lanczos_run() -> None:
    """The basis may grow to 4 count + 6 blocks (here 258 vectors): the 60 lowest modes of a
    60-segment screw (126 vectors) need no second try."""
    m = reference_machine()
    layout = build_layout(m, 0.5, "fixed-fixed", None, 60)
    r = banded.layout_modes(layout, 60, 1.0)
    k = len(r.frequencies_hz)
    assert k >= 60 and r.certified and not r.fallback
    dense = analysis.analyse(layout, "multibody")
    np.testing.assert_allclose(r.frequencies_hz, dense.frequencies_hz[:k], rtol=1e-9)


def test_a_single_start_vector_in_the_loads_invariant_subspace_is_refused_by_the_sturm_count(monkeypatch) -> None:
    """With one start vector (the load) and the screw's bending decoupled from the table, Lanczos
    sees only the load's invariant subspace: asked for one mode, it finds the feed mode
    (143.8 Hz) and proves it, but the Sturm count finds the bending pair below it (49.1 Hz)
    missing. Accepting that one mode would be wrong; the fallbacks give the pair too."""
    m = decoupled_nut()
    layout = build_layout(m, 0.5, "fixed-fixed", None, 20)
    dense = analysis.analyse(layout, "multibody")
    monkeypatch.setattr(banded, "BLOCK", 1)
    r = banded.layout_modes(layout, 1, 1.0)
    assert r.fallback and r.feed_mode == dense.feed_mode == 2
    k = len(r.frequencies_hz)
    np.testing.assert_allclose(r.frequencies_hz, dense.frequencies_hz[:k], rtol=1e-9)
    assert r.frequencies_hz[0] == pytest.approx(49.07, abs=0.01)


def test_a_load_that_does_no_work_is_refused() -> None:
    layout = build_layout(reference_machine(), 0.5, "fixed-fixed", None, 20)
    layout = dataclasses.replace(layout, load=LoadPoint("table", layout.load.point_world, (0.0, 0.0, 0.0)))
    with pytest.raises(ModelError, match=r"^the static load does no work on any coordinate \(zero load vector\)$"):
        banded.layout_modes(layout)


def test_the_same_modes_on_every_run() -> None:
    """Fixed start vectors: two runs agree to the bit (not only to round-off)."""
    _, plan, lb = reference_batch(3)
    a, b = (banded.lowest_modes(plan, lb, shapes=True) for _ in range(2))
    np.testing.assert_array_equal(a.frequencies_hz, b.frequencies_hz)
    np.testing.assert_array_equal(a.shapes, b.shapes)


def test_ninety_coordinates_are_solved_dense_and_say_so() -> None:
    m = reference_machine()
    lb = build_layout_batch(m, [0.3, 0.9], "fixed-fixed", None, 14)
    plan = plans.plan_of(lb)
    assert plan.nv == banded.DENSE_DIRECT_MAX == 90
    r = banded.lowest_modes(plan, lb, count=1, below_hz=150.0)
    assert r.fallback.dtype == bool and not r.fallback.any() and r.certified.all()
    # the dense solve keeps exactly what is needed: every mode below 150 Hz, the next and the feed mode
    below = [np.sum(analysis.analyse(build_layout(m, s, "fixed-fixed", None, 14), "multibody").frequencies_hz < 150.0)
             for s in (0.3, 0.9)]
    assert r.frequencies_hz.shape == (2, max(max(below) + 1, int(r.feed_mode.max()) + 1))


# ------------------------------------------------------------------ refusals
def test_a_batch_of_another_plan_is_refused() -> None:
    _, plan, lb = reference_batch(2, segments=20)
    other = build_layout_batch(reference_machine(), [0.5], "fixed-fixed", None, 8)
    with pytest.raises(ValueError, match=r"^the batch is not a layout of this sweep plan \(other bodies or springs\)$"):
        assembled(plan, other)
    # the same bodies, one spring fewer
    with pytest.raises(ValueError, match=r"^the batch is not a layout of this sweep plan"):
        assembled(plan, dataclasses.replace(lb, bushings=lb.bushings[:-1]))


def test_a_body_without_mass_or_with_a_rotary_inertia_not_positive_is_refused() -> None:
    _, plan, lb = reference_batch(2, segments=20)
    body = plan.body_order[3]

    def with_parts(**change):
        return dataclasses.replace(lb, parts=tuple(dataclasses.replace(p, **{k: f(p) for k, f in change.items()})
                                                   if p.body == body else p for p in lb.parts))

    with np.errstate(invalid="ignore", divide="ignore"):  # its centre of gravity is 0/0
        massless = with_parts(mass=lambda p: np.where(np.arange(2) == 1, 0.0, p.mass))
        with pytest.raises(ModelError, match=rf"^body '{body}' has no mass: its mass matrix is not positive definite$"):
            plans.mass_factors(plan, massless)
    flat = with_parts(inertia=lambda p: p.inertia * np.array([1.0, -1.0, 1.0]))
    with pytest.raises(ModelError, match=rf"^body '{body}': its rotary inertia is not positive definite$"):
        plans.mass_factors(plan, flat)
    centres, l_inv = plans.mass_factors(plan, lb)  # and what it gives: M = L L^T body by body
    props = lb.mass_properties()
    m, _, inertia = props[body]
    block = np.linalg.inv(l_inv[:, 3])
    np.testing.assert_allclose(block[:, :3, :3] @ np.swapaxes(block[:, :3, :3], 1, 2), m[:, None, None] * np.eye(3))
    np.testing.assert_allclose(block[:, 3:, 3:] @ np.swapaxes(block[:, 3:, 3:], 1, 2), inertia, rtol=1e-12)
    np.testing.assert_array_equal(centres[:, 3], props[body][1])


@pytest.mark.slow
def test_a_feed_mode_beyond_the_modes_every_configuration_certified_is_asked_for() -> None:
    """A heavy screw on the reference nut: across the stroke the feed mode is the 6th to the 9th
    mode. Some configurations certify fewer modes than another's feed mode index; the batch is
    solved again asking for that many, and every configuration's feed mode is the dense path's."""
    m = reference_machine()
    m = dataclasses.replace(m, screw=dataclasses.replace(m.screw, mass_diameter=0.1))
    strokes = np.linspace(m.stroke.min, m.stroke.max, 6)
    lb = build_layout_batch(m, strokes, "fixed-fixed", None, 20)
    r = banded.lowest_modes(plans.plan_of(lb), lb, count=1, below_hz=1.0, shapes=True)
    np.testing.assert_array_equal(r.feed_mode, [8, 6, 5, 5, 6, 8])
    assert r.frequencies_hz.shape == (6, 9) and r.shapes.shape[2] == 9
    assert r.certified.all() and not r.fallback.any()
    check_batch_against_dense(m, r, strokes, 20, below_hz=1.0)
