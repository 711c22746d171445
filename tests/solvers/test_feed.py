"""Tests of the study backend (bs_pin.solvers.feed): the static stiffness and the feed mode of
a refined screw, proven per configuration, held to the full banded backend (and through it to
the dense Pinocchio path, tests/solvers/test_banded.py) to 1e-9 on random machines, every nut
contact and the servo rotor; its numba kernel held to its numpy version to 1e-12.

Measured on the reference machine (N = 33, 100): the feed frequency agrees with the banded
backend to 9e-13 relative at most, the static stiffness to 3e-12; the kernel with the numpy
version to 3e-14 and 6e-14 (the static stiffness on ill-conditioned random machines up to
kappa(A) eps, 1.1e-11 measured).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bs_pin.model.layout import Workpiece, build_layout_batch
from bs_pin.model.machine import reference_machine
from bs_pin.solvers import _feed_kernel, banded, feed
from bs_pin.solvers import plan as plans
from bs_pin.solvers import sweep as sweeps

from ..conftest import fuzz, machines, workpieces

TOL = 1e-9
KERNELS = ["numpy"] + (["numba"] if _feed_kernel.AVAILABLE else [])


def _check(m, support, strokes, workpiece, segments, kernels=KERNELS, between=1e-12):
    """Every kernel against the full banded backend at these strokes; the kernels to each
    other within ``between``."""
    batch = build_layout_batch(m, strokes, support, [workpiece] * len(strokes), segments)
    plan = plans.plan_of(batch, m, workpiece.side if workpiece else None)
    full = banded.lowest_modes(plan, batch, shapes=True)
    results = {}
    for kernel in kernels:
        r = feed.feed_modes(plan, batch, shapes=True, kernel=kernel)
        assert r.frequencies_hz.shape == (len(strokes), 0)
        np.testing.assert_array_equal(r.feed_mode, full.feed_mode)
        np.testing.assert_allclose(r.feed_mode_hz, full.feed_mode_hz, rtol=TOL)
        np.testing.assert_allclose(r.static_axial_stiffness_n_per_m, full.static_axial_stiffness_n_per_m, rtol=TOL)
        mac = np.einsum("ni,ni->n", r.feed_reduced, full.feed_reduced) ** 2
        assert np.all(mac > 1.0 - 1e-9)
        results[kernel] = r
    if len(results) == 2:
        a, b = results["numpy"], results["numba"]
        np.testing.assert_array_equal(a.feed_mode, b.feed_mode)
        np.testing.assert_allclose(a.feed_mode_hz, b.feed_mode_hz, rtol=between)
        # two orders of one solve of K x = g differ by up to kappa(A) eps
        d, b_, _ = banded.band_blocks(plan, plans.assemble(plan, batch))
        lam = np.linalg.eigvalsh(banded.band_to_dense(d, b_)[:, :plan.nv, :plan.nv])
        kappa = float(np.max(lam[:, -1] / lam[:, 0]))
        np.testing.assert_allclose(a.static_axial_stiffness_n_per_m, b.static_axial_stiffness_n_per_m,
                                   rtol=max(between, kappa * np.finfo(float).eps))
        # which configurations each proves may differ where a count or a shift sits at a
        # decision's edge in the last bits: both answers are the banded backend's (above)
    return results


@pytest.mark.slow
@fuzz(15)
@given(data=st.data())
def test_the_study_backend_equals_the_banded_one_on_random_machines(data) -> None:
    m = data.draw(machines())
    support = data.draw(st.sampled_from(m.mountings))
    strokes = np.linspace(m.stroke.min, m.stroke.max, data.draw(st.integers(2, 9)))
    # the two kernels solve in other orders: on an ill-conditioned random machine (a thin screw,
    # stiffnesses spread x100) their static stiffnesses differ by up to kappa eps (1.1e-11
    # measured) and their feed modes by up to 2.8e-11 (under OPENBLAS_CORETYPE=Prescott: the
    # residual of a Rayleigh quotient is computed to eps |A|, large beside rho there); on the
    # reference machine and its variants below, 1e-12 holds (6e-14 measured)
    _check(m, support, strokes, data.draw(workpieces(m)), data.draw(st.integers(24, 60)), between=1e-10)


@pytest.mark.slow
@pytest.mark.parametrize("support", ["fixed-fixed", "fixed-floating", "fixed-free"])
def test_the_study_backend_over_a_fine_stroke_sweep_of_the_reference_machine(support: str) -> None:
    """A fine sweep passes the crossings where another mode comes within 1e-4 of the feed mode
    (the attempts that close in) without a wrong answer."""
    m = reference_machine()
    results = _check(m, support, np.linspace(m.stroke.min, m.stroke.max, 160), None, 33)
    assert not any(r.fallback.any() for r in results.values())  # every one proven here (measured)


@pytest.mark.slow
@pytest.mark.parametrize("contact", ["rigid", "centre", "distributed"])
def test_the_study_backend_for_every_nut_contact(contact: str) -> None:
    m = reference_machine()
    m = dataclasses.replace(m, nut=dataclasses.replace(m.nut, screw_contact=contact))
    _check(m, "fixed-floating", np.linspace(m.stroke.min, m.stroke.max, 12), Workpiece(25.0, (-0.1, 0.05), 0.15), 30)


def test_the_study_backend_with_the_servo_rotor() -> None:
    m = reference_machine()
    servo = dataclasses.replace(m, screw=dataclasses.replace(m.screw, lead=0.020),
                                coupling=dataclasses.replace(m.coupling, motor="servo"),
                                motor=dataclasses.replace(m.motor, rotor_inertia=6e-3, servo_stiffness=2e3))
    # the mass sweep of this axis switches its feed mode from the axial to a drive-train mode
    side = m.workpiece.side
    for mass in (20.0, 100.0):
        _check(servo, "fixed-fixed", np.linspace(0.3, 1.2, 6), Workpiece(mass, (0.0, 0.0), side), 26)


def test_a_failed_proof_falls_back_to_the_banded_backend(monkeypatch) -> None:
    """One attempt whose window holds the mode below the feed mode: its count is two, nothing
    is proven, and every configuration goes to the banded backend with the same answer."""
    monkeypatch.setattr(feed, "ATTEMPTS", ((0.5, 1e-3),))
    m = reference_machine()
    for kernel, r in _check(m, "fixed-fixed", np.linspace(0.3, 1.2, 4), None, 25).items():
        assert r.fallback.all(), kernel


def test_the_proof_refuses_what_it_cannot_prove() -> None:
    rho, sigma, sigma_hi = np.full(5, 100.0), np.full(5, 99.9), np.full(5, 100.1)
    residual = np.array([1e-6, 1e-6, 0.2, 1e-6, 1e-6])
    below, below_hi = np.array([2, 2, 2, 2, 2]), np.array([3, 4, 3, 3, 3])
    share = np.array([0.99, 0.99, 0.99, 0.70, 0.7072])
    ok = feed.proof(rho, residual, sigma, sigma_hi, below, below_hi, share)
    # proven; two eigenvalues in the window; the residual wider than the window; half the load
    # or less (0.70^2 < 1/2); just above half with an angle bound of 1e-5
    assert ok.tolist() == [True, False, False, False, True]
    # the window is as narrow as its nearer side: a residual wider than the gap below, or above, is refused
    near = feed.proof(np.full(2, 100.0), np.full(2, 0.05), np.array([99.99, 99.0]), np.array([101.0, 100.01]),
                      np.full(2, 2), np.full(2, 3), np.full(2, 0.99))
    assert near.tolist() == [False, False]
    # the angle bound where it decides, |h.y| >= a cos - sqrt(1 - a^2) sin against 1/sqrt 2:
    # a = 0.8 at sin 0.1 (0.736) and 0.15 (0.701), a = 0.9 at sin 0.3 (0.728), a window of 0.5
    # (sin = r / 0.5 = 0.15)
    rho = np.full(4, 100.0)
    angle = feed.proof(rho, np.array([0.2, 0.3, 0.6, 0.075]), np.array([98.0, 98.0, 98.0, 99.5]),
                       np.array([102.0, 102.0, 102.0, 100.5]), np.full(4, 2), np.full(4, 3), np.array([0.8, 0.8, 0.9, 0.8]))
    assert angle.tolist() == [True, False, True, False]


def _random_band(rng, n, blocks, s):
    d = rng.standard_normal((n, blocks, s, s))
    d = d + np.swapaxes(d, 2, 3) + 2 * s * np.eye(s)
    b = rng.standard_normal((n, blocks - 1, s, s))
    return d, b


def test_the_shifted_factor_solves_and_counts_like_lapack() -> None:
    rng = np.random.default_rng(3)
    d, b = _random_band(rng, 4, 5, 6)
    a = banded.band_to_dense(d, b)
    lam = np.linalg.eigvalsh(a)
    sigma = np.array([lam[0, 0] - 1.0, 0.5 * (lam[1, 7] + lam[1, 8]), 0.5 * (lam[2, 20] + lam[2, 21]), lam[3, -1] + 1])
    s_inv, g, negative = banded.factor_shifted(d, b, sigma)
    assert negative.tolist() == [0, 8, 21, 30]
    r = rng.standard_normal((4, 30))
    x = banded.solve_shifted(s_inv, g, r)
    expected = np.linalg.solve(a - sigma[:, None, None] * np.eye(30), r[:, :, None])[:, :, 0]
    np.testing.assert_allclose(x, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
    np.testing.assert_allclose(banded.band_matvec(d, b, r), (a @ r[:, :, None])[:, :, 0], rtol=1e-12, atol=1e-12)


@pytest.mark.skipif(not _feed_kernel.AVAILABLE, reason="numba is not installed")
def test_the_kernels_band_factor_counts_and_solves_like_lapack() -> None:
    m = reference_machine()
    plan = plans.plan_for(m, "fixed-fixed", 30, None)
    asm = plans.assemble(plan, plans.layout_batch(plan, [0.7]))
    d, b, _ = banded.band_blocks(plan, asm)
    a = banded.band_to_dense(d, b)[0, :plan.nv, :plan.nv]
    last = _feed_kernel.envelope(plan)
    w = 6 * plan.width + 5
    ab = _feed_kernel._band(asm.ends[0], asm.stiffness[0], plan.end_spring.astype(np.int64),
                            plan.end_body.astype(np.int64), plan.pair_first.astype(np.int64),
                            plan.pair_second.astype(np.int64), plan.nv, w)
    # the band holds A's lower triangle, and nothing of A lies outside the envelope
    rows, cols = np.nonzero(np.tril(a))
    assert np.all(rows <= last[cols])
    lower = np.zeros_like(a)
    for j in range(plan.nv):
        for k in range(w + 1):
            if j + k < plan.nv:
                lower[j + k, j] = ab[j, k]
    np.testing.assert_allclose(lower, np.tril(a), rtol=0, atol=1e-12 * np.abs(a).max())
    lam = np.linalg.eigvalsh(a)
    work, pivots = np.empty_like(ab), np.empty(plan.nv)
    for count in (0, 3, 17):
        sigma = 0.5 * (lam[count - 1] + lam[count]) if count else 0.5 * lam[0]
        assert _feed_kernel._ldl(ab, last, sigma, work, pivots) == count
        r = np.arange(plan.nv, dtype=float)
        np.testing.assert_allclose(_feed_kernel._solve(work, last, pivots, r), np.linalg.solve(a - sigma * np.eye(plan.nv), r),
                                   rtol=1e-8)
    np.testing.assert_allclose(_feed_kernel._matvec(ab, last, r), a @ r, rtol=0, atol=1e-12 * np.abs(a @ r).max())


@pytest.mark.parametrize("kernel", KERNELS)
def test_the_residual_the_proof_reads_bounds_its_own_rounding(kernel: str) -> None:
    """Each kernel returns |A z - rho z| plus gamma_k (| |A| |z| | + |rho|), k a row's terms and
    two: what the proof reads is a bound of the true residual, not the computed one (which can be
    smaller than the truth by about that much on an ill-conditioned machine)."""
    m = reference_machine()
    plan = plans.plan_for(m, "fixed-floating", 30, None)
    asm = plans.assemble(plan, plans.layout_batch(plan, [0.3, 0.7, 1.2]))
    if kernel == "numba":
        raw = _feed_kernel.run(plan, asm, feed.ATTEMPTS, feed.RESIDUAL, feed.SOLVES_PER_FACTOR, feed.SHARE_MIN, feed.gamma)
        k = 2 * (6 * plan.width + 5) + 3
    else:
        raw = feed.feed_numpy(plan, asm)
        k = 3 * plan.size + 2
    rho, residual, z = raw[1], raw[2], raw[8]
    d, b, _ = banded.band_blocks(plan, asm)
    a = banded.band_to_dense(d, b)[:, :plan.nv, :plan.nv]
    plain = np.linalg.norm(np.einsum("nij,nj->ni", a, z) - rho[:, None] * z, axis=1)
    rounding = feed.gamma(k) * (np.linalg.norm(np.einsum("nij,nj->ni", np.abs(a), np.abs(z)), axis=1) + np.abs(rho))
    assert k * feed.EPS < feed.gamma(k) == pytest.approx(k * feed.EPS, rel=1e-12)  # ku / (1 - ku) > ku
    np.testing.assert_allclose(residual - plain, rounding, rtol=1e-3, atol=1e-3 * plain.max())


def test_the_kernel_can_be_forced_to_numpy(monkeypatch) -> None:
    monkeypatch.setenv("BS_PIN_KERNEL", "numpy")
    assert feed.kernel_name() == "numpy"
    monkeypatch.delenv("BS_PIN_KERNEL")
    assert feed.kernel_name() == ("numba" if _feed_kernel.AVAILABLE else "numpy")
    monkeypatch.setattr(_feed_kernel, "AVAILABLE", False)  # numba not installed: the numpy kernel
    assert feed.kernel_name() == "numpy"
    monkeypatch.setattr(_feed_kernel, "AVAILABLE", True)
    monkeypatch.setenv("BS_PIN_KERNEL", "NumPy")  # in any case
    assert feed.kernel_name() == "numpy"


@pytest.mark.skipif(not _feed_kernel.AVAILABLE, reason="numba not installed (make test installs it)")
def test_the_kernel_asked_for_is_the_one_that_runs(monkeypatch) -> None:
    """The two kernels agree to 1e-12, so only a spy tells which one ran."""
    m = reference_machine()
    plan = plans.plan_for(m, "fixed-fixed", 12, None)
    batch = plans.layout_batch(plan, [0.4, 0.9])
    ran = []
    real_numpy, real_numba = feed.feed_numpy, _feed_kernel.run
    monkeypatch.setattr(feed, "feed_numpy", lambda *a: ran.append("numpy") or real_numpy(*a))
    monkeypatch.setattr(_feed_kernel, "run", lambda *a: ran.append("numba") or real_numba(*a))
    for kernel in ("numba", "numpy", None):
        ran.clear()
        feed.feed_modes(plan, batch, kernel=kernel)
        assert ran == [kernel or feed.kernel_name()]


@pytest.mark.parametrize("kernel", KERNELS)
def test_the_feed_mode_numbers_are_integers_on_every_kernel(kernel: str) -> None:
    m = reference_machine()
    plan = plans.plan_for(m, "fixed-fixed", 12, None)
    result = feed.feed_modes(plan, plans.layout_batch(plan, [0.4, 0.9]), kernel=kernel)
    assert result.feed_mode.dtype.kind == "i" and not result.fallback.any()
    # the rest of the result as SweepResult says: its strokes, every configuration certified
    # (the feed mode proven, or the banded backend's), no shapes unless asked for
    assert result.strokes_m.tolist() == [0.4, 0.9] and result.frequencies_hz.shape == (2, 0)
    assert result.certified.dtype == bool and result.certified.all() and result.feed_reduced is None
    with_shapes = feed.feed_modes(plan, plans.layout_batch(plan, [0.4, 0.9]), shapes=True, kernel=kernel)
    assert with_shapes.feed_reduced.shape == (2, plan.nv)


def test_a_sweep_that_reads_only_the_feed_mode_takes_the_study_backend() -> None:
    m = reference_machine()
    strokes = np.linspace(m.stroke.min, m.stroke.max, 5)
    n = sweeps.BANDED_MIN_SEGMENTS + 2
    only = sweeps.sweep(m, strokes, "fixed-floating", segments=n, modes=False, shapes=True)
    every = sweeps.sweep(m, strokes, "fixed-floating", segments=n, shapes=True)
    assert only.frequencies_hz.shape == (5, 0) and every.frequencies_hz.shape[1] >= 10
    np.testing.assert_array_equal(only.feed_mode, every.feed_mode)
    np.testing.assert_allclose(only.feed_mode_hz, every.feed_mode_hz, rtol=TOL)
    np.testing.assert_allclose(only.static_axial_stiffness_n_per_m, every.static_axial_stiffness_n_per_m, rtol=TOL)
    # the three-block screw keeps its dense backend (and its modes) whatever is asked
    three = sweeps.sweep(m, strokes, "fixed-floating", modes=False)
    assert three.frequencies_hz.shape == (5, 24)
    assert sweeps.backend_for(plans.plan_for(m, "fixed-fixed", n, None), modes=False) == "feed"
