"""Tests of the fast sweep path (bs_pin.solvers.sweep on the plan and the dense backend).

The fast sweep path gives the plain path's numbers, in the same order, on any number of jobs.

At its edges: batches longer than one chunk, the
refusals word for word, and the pool's start (one BLAS thread per spawned worker).

Each batched answer is held to the plain lumped path (its own derivation) at the configurations
on both sides of a chunk boundary; the pool is watched through the standard library's own
entry point, not through the module's private names.

Its feed mode on spectra built to fool its shortcut.

``solve_reduced`` finds the feed mode (the largest |g . phi_j|) without all the eigenvectors:
a candidate from the static shape, one inverse iteration, and a proof that the candidate
holds more than half of the load's share. These tests give it (M, K, g) whose answer is
known from the full eigendecomposition and where a careless proof goes wrong: a mode the
load does not excite lying where the static shape points, two modes closer than the inverse
iteration can tell apart with the load shared between them, and random spectra by the batch.
M is the identity (unit masses and inertias: a valid block-diagonal mass matrix), so the
eigenvectors of K are the mode shapes and g is h.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bs_pin.errors import ArgumentError, BsPinError, ModelError
from bs_pin.modal import kind_of_coordinate
from bs_pin.model.layout import (
    Workpiece,
    body_kind,
    build_layout,
    build_layout_batch,
    stack_batches,
)
from bs_pin.model.machine import Machine, Stroke, reference_machine
from bs_pin.solvers import dense as dense_backend
from bs_pin.solvers import sweep as fast
from bs_pin.solvers.analysis import analyse, build_system
from bs_pin.solvers.dense import solve_reduced
from bs_pin.solvers.plan import assemble, layout_batch, plan_for, plan_sweep
from bs_pin.solvers.sweep import (
    BANDED_MIN_SEGMENTS,
    BANDED_SECONDS_PER_CONFIG,
    CHUNK,
    FEED_SECONDS_PER_CONFIG,
    POOL_MIN_SECONDS,
    SECONDS_PER_CONFIG,
    TASK_SECONDS,
    TASKS_PER_JOB,
    WORKER_ENV,
    feed_mode_switches,
    solve,
    sweep,
    sweep_mode_kinds,
    task_size,
)
from bs_pin.studies.paper import StudyOptions, mass_sweep, stroke_sweep, surface_map

from ..conftest import configurations, scale_masses, scale_stiffnesses

TOL = 1e-9


def plain(machine, stroke, support, workpiece, segments=3):
    return analyse(build_layout(machine, stroke, support, workpiece, segments))


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(configurations(), st.sampled_from([3, 3, 6]))
def test_fast_equals_plain_on_random_machines(config, segments: int) -> None:
    m, stroke, support, workpiece = config
    side = workpiece.side if workpiece is not None else None
    plan = plan_sweep(m, support, segments, side)
    batch = layout_batch(plan, [stroke, m.stroke.min], [workpiece, workpiece])
    result = solve(plan, batch)
    mass, stiffness, _ = assemble(plan, batch).physical(plan)
    # exactly symmetric (what a symmetric eigensolver or a check of K = K^T takes on trust)
    np.testing.assert_array_equal(stiffness, np.swapaxes(stiffness, 1, 2))
    for i, s in enumerate((stroke, m.stroke.min)):
        ref = plain(m, s, support, workpiece, segments)
        system = build_system(build_layout(m, s, support, workpiece, segments), "multibody").permuted_to(plan.labels)
        assert np.abs(mass[i] - system.mass).max() <= TOL * np.abs(system.mass).max()
        assert np.abs(stiffness[i] - system.stiffness).max() <= TOL * np.abs(system.stiffness).max()
        np.testing.assert_allclose(result.frequencies_hz[i], ref.modes.frequencies_hz, rtol=TOL,
                                   atol=TOL * ref.modes.frequencies_hz.max())
        assert result.feed_mode_hz[i] == pytest.approx(ref.feed_mode_hz, rel=TOL)
        assert result.static_axial_stiffness_n_per_m[i] == pytest.approx(ref.static_axial_stiffness_n_per_m, rel=TOL)


def test_targeted_feed_mode_equals_the_full_eigendecomposition(machine: Machine, monkeypatch) -> None:
    """The same feed mode, and proven by the targeted path's own bound: the eigenvectors (its
    fallback) are never computed for these configurations, so a wrong candidate, shift or solve,
    which would only make it fall back, is seen too."""
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, 40)
    heavy = [Workpiece(float(m), (0.3, -0.2), 0.15) for m in np.linspace(1, 400, 40)]
    eigh, calls = np.linalg.eigh, []
    for workpieces in ([None] * 40, heavy):
        monkeypatch.setattr(np.linalg, "eigh", lambda a, *args, **kw: calls.append(len(a)) or eigh(a, *args, **kw))
        fast = sweep(machine, strokes, "fixed-floating", workpieces)
        monkeypatch.setattr(np.linalg, "eigh", eigh)
        full = sweep(machine, strokes, "fixed-floating", workpieces, shapes=True)
        np.testing.assert_array_equal(fast.feed_mode, full.feed_mode)
    assert calls == []


def test_jobs_give_the_same_results_in_the_same_order(machine: Machine) -> None:
    workpieces = [Workpiece(15.6, (u, v), 0.15) for u in np.linspace(-0.3, 0.3, 9) for v in (-0.2, 0.0, 0.2)]
    strokes = np.linspace(0.2, 1.3, len(workpieces))
    one = sweep(machine, strokes, "fixed-fixed", workpieces, jobs=1)
    two = sweep(machine, strokes, "fixed-fixed", workpieces, jobs=2)
    np.testing.assert_array_equal(one.frequencies_hz, two.frequencies_hz)
    np.testing.assert_array_equal(one.static_axial_stiffness_n_per_m, two.static_axial_stiffness_n_per_m)


@pytest.mark.parametrize("support", ["fixed-fixed", "fixed-floating"])
def test_studies_on_the_fast_path_match_the_plain_path(machine: Machine, support: str) -> None:
    strokes = np.linspace(0.2, 1.3, 6)
    fast, slow = stroke_sweep(machine, support, strokes), stroke_sweep(machine, support, strokes, how=StudyOptions("multibody"))
    np.testing.assert_allclose(fast.feed_mode_hz, slow.feed_mode_hz, rtol=TOL)
    np.testing.assert_allclose(fast.static_axial_stiffness_n_per_m, slow.static_axial_stiffness_n_per_m, rtol=TOL)
    np.testing.assert_allclose(fast.lowest_frequencies_hz, slow.lowest_frequencies_hz, rtol=TOL)
    assert fast.lowest_kinds == slow.lowest_kinds
    masses = np.array([0.0, 40.0, 150.0])
    np.testing.assert_allclose(mass_sweep(machine, support, masses).feed_mode_hz,
                               mass_sweep(machine, support, masses, how=StudyOptions("lumped")).feed_mode_hz, rtol=TOL)
    np.testing.assert_allclose(surface_map(machine, support, 3, 3).feed_mode_hz,
                               surface_map(machine, support, 3, 3, how=StudyOptions("multibody")).feed_mode_hz, rtol=TOL)


def test_a_sweeper_without_workpiece_refuses_one(machine: Machine) -> None:
    with pytest.raises(ArgumentError, match="^this sweep plan was built without a workpiece$") as info:
        layout_batch(plan_sweep(machine), [0.5], [Workpiece(10.0, (0.0, 0.0), 0.15)])
    assert (info.value.field, info.value.value, info.value.allowed) == ("workpiece", None, "a plan built with a workpiece")


def test_bad_jobs_is_a_clear_error(capsys, tmp_path) -> None:
    from bs_pin.cli.main import main

    assert main(["study", "position", "--jobs", "0", "--out", str(tmp_path / "out")]) == 2
    assert "--jobs = 0" in capsys.readouterr().err


def test_a_batch_longer_than_a_chunk_keeps_every_configuration_in_order(machine: Machine) -> None:
    n = 2 * CHUNK + 3
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, n)
    masses = np.linspace(1.0, 150.0, n)
    workpieces = [Workpiece(float(m), (0.1, -0.05), 0.15) for m in masses]
    plan = plan_for(machine, "fixed-fixed", 3, 0.15)
    result = solve(plan, layout_batch(plan, strokes, workpieces), shapes=True)
    assert result.frequencies_hz.shape == (n, plan.nv) and result.shapes.shape == (n, plan.nv, plan.nv)
    assert result.energy.shape == (n, plan.nv, plan.nv)
    for i in (0, CHUNK - 1, CHUNK, 2 * CHUNK - 1, 2 * CHUNK, n - 1):
        plain = analyse(build_layout(machine, float(strokes[i]), "fixed-fixed", workpieces[i]), "lumped")
        assert result.feed_mode_hz[i] == pytest.approx(plain.feed_mode_hz, rel=1e-9), i
        assert result.static_axial_stiffness_n_per_m[i] == pytest.approx(plain.static_axial_stiffness_n_per_m, rel=1e-9), i
        np.testing.assert_allclose(result.frequencies_hz[i, 6:], plain.modes.frequencies_hz[6:], rtol=1e-8)
        # the shapes are mass-normalised against their own configuration's M, and the energies
        # are their phi_i (M phi)_i
        phi = result.shapes[i]
        m = build_system(layout_batch(plan, [strokes[i]], [workpieces[i]]).at(0), "multibody").permuted_to(plan.labels).mass
        np.testing.assert_allclose(phi.T @ m @ phi, np.eye(plan.nv), rtol=0, atol=1e-9)
        np.testing.assert_allclose(result.energy[i], phi * (m @ phi), rtol=0, atol=1e-9)


def test_mode_kinds_need_the_energies_and_the_coordinate_kinds(machine: Machine) -> None:
    plan = plan_for(machine, "fixed-fixed", 3, None)
    with_shapes = solve(plan, layout_batch(plan, [0.9]), shapes=True)
    plain = analyse(build_layout(machine, 0.9, "fixed-fixed"), "lumped")
    assert sweep_mode_kinds(with_shapes, 4) == [[plain.mode_info(j).kind for j in range(4)]]
    for result in (solve(plan, layout_batch(plan, [0.9])),
                   dataclasses.replace(with_shapes, energy=None),
                   dataclasses.replace(with_shapes, coordinate_kinds=None)):
        with pytest.raises(ValueError) as info:
            sweep_mode_kinds(result, 4)
        assert str(info.value) == "mode kinds need the shapes: solve with shapes=True first"


def test_one_sweep_takes_one_workpiece_side(machine: Machine) -> None:
    two_sides = [Workpiece(10.0, (0, 0), 0.15), Workpiece(10.0, (0, 0), 0.1)]
    with pytest.raises(ArgumentError) as info:
        sweep(machine, [0.5, 0.9], "fixed-fixed", two_sides)
    assert str(info.value) == "one sweep takes one workpiece side"
    assert (info.value.field, info.value.value, info.value.allowed) == (
        "workpieces", two_sides, "one workpiece side for the whole sweep")
    with pytest.raises(ValueError, match="^one sweep takes one workpiece side$"):
        sweep(machine, [0.5, 0.7, 0.9], "fixed-fixed", [Workpiece(10.0, (0, 0), s) for s in (0.15, 0.1, 0.12)])
    same = sweep(machine, [0.5, 0.9], "fixed-fixed", [None, Workpiece(10.0, (0, 0), 0.1)])
    assert same.feed_mode_hz.shape == (2,)


class _RecordingContext:
    """multiprocessing's context, recording how the pool is asked for and the environment its
    workers would inherit; the pool runs the tasks in this process."""

    def __init__(self, log: list) -> None:
        self.log = log

    def Pool(self, processes):  # noqa: N802 (the standard library's name)
        self.log.append((processes, {k: os.environ.get(k) for k in WORKER_ENV}))
        return _InlinePool()


class _InlinePool:
    def imap(self, func, tasks):
        return map(func, tasks)

    def close(self) -> None: ...

    def join(self) -> None: ...

    def terminate(self) -> None: ...


@pytest.mark.parametrize("preset", [False, True])
def test_the_pool_is_spawned_with_one_blas_thread_per_worker(machine: Machine, monkeypatch, preset: bool) -> None:
    """Workers are fresh interpreters ("spawn") started with one BLAS thread each, unless the
    caller set the variable (then the caller's value); the caller's environment is left as it
    was."""
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 0.0)
    for k in WORKER_ENV:
        monkeypatch.delenv(k, raising=False)
    if preset:
        monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")
    before = dict(os.environ)
    methods, log = [], []

    def get_context(method=None):
        methods.append(method)
        return _RecordingContext(log)

    monkeypatch.setattr(multiprocessing, "get_context", get_context)
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, 40)
    two = sweep(machine, strokes, "fixed-floating", jobs=2)
    assert methods == ["spawn"]
    assert len(log) == 1
    processes, env = log[0]
    assert processes == 2
    expected = dict(WORKER_ENV, **({"OPENBLAS_NUM_THREADS": "3"} if preset else {}))
    assert env == expected
    assert dict(os.environ) == before
    np.testing.assert_array_equal(two.feed_mode_hz, sweep(machine, strokes, "fixed-floating").feed_mode_hz)


def test_a_pool_starts_from_exactly_pool_min_seconds(monkeypatch) -> None:
    """Solved in this process only when the estimate n c(nv) is below POOL_MIN_SECONDS."""
    c24 = fast.SECONDS_PER_CONFIG[0] + fast.SECONDS_PER_CONFIG[1] * 24**3
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 1000 * c24)
    assert fast.task_size(1000, 24, 2) is not None
    assert fast.task_size(999, 24, 2) is None


def test_a_long_configuration_makes_short_tasks() -> None:
    """nv = 6006 (1000 screw bodies, the banded path): c = 0.5 ms + 8 us x 6006 = 48.5 ms a
    configuration, so a task of TASK_SECONDS = 0.1 s holds 3; nv = 552 (91 bodies, banded):
    4.9 ms, so 20 of them (0.1 s) stay on one process."""
    assert fast.TASK_SECONDS == 0.1 and fast.TASKS_PER_JOB == 8
    assert fast.task_size(1000, 6006, 2) == 3
    assert fast.task_size(20, 552, 2) is None


def test_a_sweep_by_default_is_the_papers_model_without_shapes_on_one_process(machine: Machine,
                                                                               monkeypatch) -> None:
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 0.0)  # any pool would start: none must
    asked: list = []
    monkeypatch.setattr(multiprocessing, "get_context", lambda method=None: asked.append(method))
    result = sweep(machine, np.linspace(0.3, 1.2, 40), "fixed-fixed")
    assert asked == []
    assert result.frequencies_hz.shape == (40, 24)  # 3 screw bodies and the table, 6 coordinates each
    assert result.shapes is None and result.energy is None


class _CallLog(_InlinePool):
    """The inline pool, recording what the sweep asks of it."""

    def __init__(self, calls: list) -> None:
        self.calls = calls

    def close(self) -> None:
        self.calls.append("close")

    def join(self) -> None:
        self.calls.append("join")

    def terminate(self) -> None:
        self.calls.append("terminate")


def _watch_pools(monkeypatch, calls: list) -> None:
    class Context:
        def Pool(self, processes):  # noqa: N802
            calls.append(("pool", processes))
            return _CallLog(calls)

    monkeypatch.setattr(multiprocessing, "get_context", lambda method=None: Context())


def test_a_pool_starts_when_the_estimate_of_the_papers_model_reaches_the_threshold(machine: Machine,
                                                                                   monkeypatch) -> None:
    """The estimate is of the sweep's own model: nv = 6 (N + 1) = 24 coordinates for N = 3."""
    c24 = fast.SECONDS_PER_CONFIG[0] + fast.SECONDS_PER_CONFIG[1] * 24**3
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 1000 * c24)
    calls: list = []
    _watch_pools(monkeypatch, calls)
    sweep(machine, np.linspace(0.3, 1.2, 999), "fixed-fixed", jobs=2)
    assert calls == []
    sweep(machine, np.linspace(0.3, 1.2, 1000), "fixed-fixed", jobs=2)
    assert calls[0] == ("pool", 2) and calls[-2:] == ["close", "join"]


def test_one_task_is_solved_here_and_two_on_the_pool(machine: Machine, monkeypatch) -> None:
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 0.0)
    calls: list = []
    _watch_pools(monkeypatch, calls)
    sweep(machine, [0.9], "fixed-fixed", jobs=2)
    assert calls == []
    sweep(machine, [0.5, 0.9], "fixed-fixed", jobs=2)
    assert calls == [("pool", 2), "close", "join"]


def test_a_progress_bar_on_one_process_starts_no_pool(machine: Machine, monkeypatch) -> None:
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 0.0)
    calls: list = []
    _watch_pools(monkeypatch, calls)
    ticks: list = []
    sweep(machine, np.linspace(0.3, 1.2, 100), "fixed-fixed", progress=lambda: ticks.append(1))
    assert calls == [] and len(ticks) == 100


def test_an_error_in_the_progress_ends_the_pool_at_once(machine: Machine, monkeypatch) -> None:
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 0.0)
    calls: list = []
    _watch_pools(monkeypatch, calls)

    def progress() -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(machine, np.linspace(0.3, 1.2, 40), "fixed-fixed", jobs=2, progress=progress)
    assert calls == [("pool", 2), "terminate", "join"]


@pytest.mark.slow
@pytest.mark.parametrize("n, pieces", [(100, [8] * 12 + [4]), (400, [20] * 20), (10_260, [512] * 20 + [20])])
def test_a_progress_bar_sees_the_sweep_in_about_twenty_pieces(machine: Machine, monkeypatch, n, pieces) -> None:
    """With a progress bar one process works in pieces of n / 20 configurations, at least 8 and
    at most CHUNK; without one, in pieces of CHUNK."""
    sizes: list = []
    real = fast.solve

    def solve_and_count(plan, batch, shapes=False, backend=None, count=10, modes=True):
        sizes.append(len(batch.strokes))
        return real(plan, batch, shapes, backend, count, modes)

    monkeypatch.setattr(fast, "solve", solve_and_count)
    strokes = np.linspace(0.3, 1.2, n)
    ticks: list = []
    sweep(machine, strokes, "fixed-fixed", progress=lambda: ticks.append(1))
    assert sizes == pieces and len(ticks) == n
    sizes.clear()
    sweep(machine, strokes, "fixed-fixed")
    assert sizes == [CHUNK] * (n // CHUNK) + ([n % CHUNK] if n % CHUNK else [])


def test_a_sweep_refuses_unequal_lists_and_jobs_that_are_no_count(machine: Machine) -> None:
    with pytest.raises(ValueError) as info:
        sweep(machine, [0.5, 0.9], "fixed-fixed", [None])
    assert str(info.value) == "workpiece: 1 workpieces for 2 strokes; give one workpiece, or one per stroke"
    for jobs in (True, 2.0, 0, -1):
        with pytest.raises(BsPinError) as err:
            sweep(machine, [0.9], "fixed-fixed", jobs=jobs)
        assert str(err.value) == f"jobs = {jobs!r}: must be a positive integer"


@pytest.fixture(autouse=True)
def fresh_plans() -> None:
    """Every test builds its own plans: one cached by an earlier test would hide the plan
    builder from it."""
    plan_for.cache_clear()


@pytest.fixture
def plan(machine: Machine):
    return plan_for(machine, "fixed-fixed", 3, None)  # 24 coordinates


def _rotation(nv: int, seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((nv, nv)))
    return q


def _stiffness(q: np.ndarray, eigenvalues: np.ndarray) -> np.ndarray:
    k = (q * eigenvalues) @ q.T
    return 0.5 * (k + k.T)


def _feed_by_eigh(k: np.ndarray, g: np.ndarray) -> tuple[int, np.ndarray]:
    """The feed mode and the load's share of every mode, from all the eigenvectors."""
    _, y = np.linalg.eigh(k)
    share = (g @ y) ** 2 / (g @ g)
    return int(np.argmax(share)), share


def _unit_masses(n: int, nv: int) -> np.ndarray:
    """L^-1 of M = E: identity blocks."""
    return np.broadcast_to(np.eye(6), (n, nv // 6, 6, 6)).copy()


def _solve(plan, ks: list[np.ndarray], gs: list[np.ndarray], shapes: bool = False):
    n, nv = len(ks), plan.nv
    return solve_reduced(np.zeros(n), np.stack(ks), np.stack(gs), _unit_masses(n, nv), shapes=shapes)


def _spectrum(nv: int, low: list[float], top: float = 2e6) -> np.ndarray:
    lam = np.geomspace(5e5, top, nv)
    lam[:len(low)] = low
    return np.sort(lam)


def test_a_mode_the_load_does_not_excite_is_never_the_feed_mode(plan) -> None:
    """The load excites modes 0 and 2 only (shares 1/101 and 100/101); mode 1, between them,
    lies nearest the static shape's Rayleigh quotient. Its inverse iteration cannot reach it
    (the static shape has no part along it) and lands near mode 2: a proof that trusts the
    iterate would name mode 1, which does no work under the load."""
    nv = plan.nv
    ks, gs = [], []
    for seed, middle in enumerate((3.5e4, 3.3e4, 3.7e4)):
        q = _rotation(nv, seed)
        ks.append(_stiffness(q, _spectrum(nv, [1e4, middle, 4e4])))
        gs.append(q[:, 0] + 10.0 * q[:, 2])
    for shapes in (False, True):
        result = _solve(plan, ks, gs, shapes)
        np.testing.assert_array_equal(result.feed_mode, [2, 2, 2])
        np.testing.assert_allclose(result.feed_mode_hz, np.sqrt(4e4) / (2 * np.pi), rtol=1e-12)
    for k, g in zip(ks, gs):
        feed, share = _feed_by_eigh(k, g)
        assert feed == 2 and share[1] < 1e-20


@pytest.mark.parametrize("unit", [1e-6, 1e-3, 1e3])
def test_the_feed_mode_does_not_depend_on_the_unit_of_stiffness(plan, unit: float) -> None:
    """K in other units (every eigenvalue times the same factor, gaps below 1 included) has the
    same modes and feed mode: the unexcited mode between the two loaded ones is never named."""
    nv = plan.nv
    ks, gs = [], []
    for seed, middle in enumerate((3.5e4, 3.3e4, 3.7e4)):
        q = _rotation(nv, seed)
        ks.append(unit * _stiffness(q, _spectrum(nv, [1e4, middle, 4e4])))
        gs.append(q[:, 0] + 10.0 * q[:, 2])
    np.testing.assert_array_equal(_solve(plan, ks, gs).feed_mode, [2, 2, 2])


def test_the_static_shape_points_at_a_mode_holding_less_than_half_the_load(plan) -> None:
    """The lowest mode (every coordinate alike) holds 0.3 of the load, the next 0.6: the static
    shape is nearly the lowest mode (it divides each share by the eigenvalue), the iterate
    confirms that mode, and it is not the feed mode: the answer is the one of 0.6."""
    nv = plan.nv
    ks, gs = [], []
    for seed in range(3):
        start = np.random.default_rng(40 + seed).standard_normal((nv, nv))
        start[:, 0] = 1.0
        q, _ = np.linalg.qr(start)
        lam = np.geomspace(2e6, 1e8, nv)
        lam[:2] = [1e4 * (1 + seed), 1e6]
        ks.append(_stiffness(q, lam))
        gs.append(np.sqrt(0.3) * q[:, 0] + np.sqrt(0.6) * q[:, 1] + np.sqrt(0.1) * q[:, nv - 1])
    for k, g in zip(ks, gs):
        assert _feed_by_eigh(k, g)[0] == 1
    np.testing.assert_array_equal(_solve(plan, ks, gs).feed_mode, [1, 1, 1])


def test_the_lowest_mode_unexcited_and_the_feed_mode_above_it(plan) -> None:
    """The load does no work on the lowest mode (a lateral mode under an axial load): the
    feed mode is the next one up, whatever Rayleigh quotient the static shape has."""
    nv = plan.nv
    ks, gs, feeds = [], [], []
    for seed in range(6):
        q = _rotation(nv, 10 + seed)
        k = _stiffness(q, _spectrum(nv, [1e3 * (1 + seed), 2e4, 6e4, 9e4]))
        g = 3.0 * q[:, 1] + q[:, 2] + 0.5 * q[:, 3] + 0.2 * q[:, nv - 1]
        ks.append(k), gs.append(g)
        feed, share = _feed_by_eigh(k, g)
        assert share[0] < 1e-20
        feeds.append(feed)
    result = _solve(plan, ks, gs)
    assert feeds == [1] * 6
    np.testing.assert_array_equal(result.feed_mode, feeds)


@pytest.mark.parametrize("top", [2e6, 2e9, 2e12])
@pytest.mark.parametrize("lower_share", [0.55, 0.40])
def test_two_modes_closer_than_the_inverse_iteration_can_part(plan, top: float, lower_share: float) -> None:
    """Two modes 1e-12 x the largest eigenvalue apart (far below the iteration's shift, 1e-9
    of the eigenvalue): an iterate is then any mix of the two and holds their joint share of
    the load, 0.95, so it proves nothing about either. The answer is the mode of the larger
    share (0.55 against 0.40; the other 0.05 on the highest mode pulls the Rayleigh quotient
    above both), on any scale of stiffness."""
    nv = plan.nv
    pair = 3e-3 * top
    ks, gs = [], []
    for seed in range(3):
        q = _rotation(nv, 20 + seed)
        lam = _spectrum(nv, [1e-4 * top, pair, pair + 1e-12 * top], top=top)
        lam[3:] = np.geomspace(2e-2 * top, top, nv - 3)
        ks.append(_stiffness(q, lam))
        gs.append(np.sqrt(lower_share) * q[:, 1] + np.sqrt(0.95 - lower_share) * q[:, 2]
                  + np.sqrt(0.05) * q[:, nv - 1])
    expected = 1 if lower_share > 0.5 else 2
    for k, g in zip(ks, gs):
        feed, share = _feed_by_eigh(k, g)
        assert feed == expected and abs(share[1] - lower_share) < 1e-2
    np.testing.assert_array_equal(_solve(plan, ks, gs).feed_mode, [expected] * 3)


def test_random_spectra_by_the_batch_equal_the_full_eigendecomposition(plan) -> None:
    """Random stiffness spectra and loads, some with close pairs or unexcited modes, solved
    as one batch: the feed mode and its frequency are the full eigendecomposition's, and the
    static stiffness is 1 / (g^T K^-1 g)."""
    nv, rng = plan.nv, np.random.default_rng(7)
    ks, gs = [], []
    for i in range(60):
        q = _rotation(nv, 100 + i)
        lam = np.sort(10.0 ** rng.uniform(3, 8, nv))
        if i % 3 == 1:  # a close pair somewhere
            j = int(rng.integers(0, nv - 1))
            lam[j + 1] = lam[j] * (1 + 10.0 ** rng.uniform(-13, -5))
            lam = np.sort(lam)
        c = rng.standard_normal(nv) * 10.0 ** rng.uniform(-3, 0, nv)
        if i % 4 == 2:  # modes the load does not excite
            c[rng.choice(nv, 6, replace=False)] = 0.0
        ks.append(_stiffness(q, lam)), gs.append(q @ c)
    result = _solve(plan, ks, gs)
    checked = 0
    for i, (k, g) in enumerate(zip(ks, gs)):
        feed, share = _feed_by_eigh(k, g)
        top2 = np.sort(share)[-2:]
        if top2[1] - top2[0] < 1e-3:  # no clear winner: any of the two is right
            continue
        checked += 1
        assert result.feed_mode[i] == feed, i
        w = np.linalg.eigvalsh(k)
        assert result.feed_mode_hz[i] == pytest.approx(np.sqrt(w[feed]) / (2 * np.pi), rel=1e-12)
        assert result.static_axial_stiffness_n_per_m[i] == pytest.approx(1.0 / (g @ np.linalg.solve(k, g)), rel=1e-9)
    assert checked >= 50


# ------------------------------------------------------------------ the plan and the dispatch
def test_the_plan_defaults_to_three_screw_segments_and_no_workpiece(machine: Machine) -> None:
    plan = plan_sweep(machine)
    assert (plan.support, plan.segments, plan.workpiece_side, plan.nv) == ("fixed-fixed", 3, None, 24)


def test_a_plan_is_built_inside_a_short_stroke(machine: Machine) -> None:
    """The plan's reference configuration is the middle of the machine's stroke, so a machine
    whose stroke is only 0.6-0.9 m has a plan and its sweep is the plain path's."""
    short = dataclasses.replace(machine, stroke=Stroke(0.6, 0.9))
    strokes = [0.6, 0.75, 0.9]
    result = sweep(short, strokes, "fixed-fixed")
    for i, s in enumerate(strokes):
        plain = analyse(build_layout(short, s, "fixed-fixed"), "lumped")
        assert result.feed_mode_hz[i] == pytest.approx(plain.feed_mode_hz, rel=1e-9)
        assert result.static_axial_stiffness_n_per_m[i] == pytest.approx(plain.static_axial_stiffness_n_per_m, rel=1e-9)


def test_more_than_nine_segments_a_side_take_pinocchios_pieces_by_body_name(machine: Machine) -> None:
    """With 23 segments the bodies screw_left_10 and screw_left_2 sort one way by name and the
    other way in Pinocchio's coordinates, and the plan's band order is a third: its pieces are
    Pinocchio's, found by body name, and its answers are the plain path's."""
    segments = BANDED_MIN_SEGMENTS - 1
    plan = plan_for(machine, "fixed-floating", segments, None)
    assert plan.pinocchio and list(plan.body_order) != sorted(plan.body_order)
    result = sweep(machine, [0.45], "fixed-floating", segments=segments)
    plain = analyse(build_layout(machine, 0.45, "fixed-floating", None, segments))
    np.testing.assert_allclose(result.frequencies_hz[0, 6:16], plain.frequencies_hz[6:16], rtol=1e-9)
    assert result.feed_mode[0] == plain.feed_mode
    assert result.static_axial_stiffness_n_per_m[0] == pytest.approx(plain.static_axial_stiffness_n_per_m, rel=1e-9)


def test_mode_kinds_of_a_result_from_its_energies_alone(machine: Machine) -> None:
    """A result is classified from its energies and coordinate kinds, not its shapes; one with
    the shapes but no energies is refused."""
    plan = plan_for(machine, "fixed-fixed", 3, None)
    dense = solve(plan, layout_batch(plan, [0.9]), shapes=True)
    plain = analyse(build_layout(machine, 0.9, "fixed-fixed"), "lumped")
    assert sweep_mode_kinds(dataclasses.replace(dense, shapes=None), 4) == [[plain.mode_info(j).kind for j in range(4)]]
    with pytest.raises(ValueError, match="^mode kinds need the shapes: solve with shapes=True first$"):
        sweep_mode_kinds(dataclasses.replace(dense, energy=None), 4)


REFINED = BANDED_MIN_SEGMENTS + 1


def banded_sweep_part(machine, support, segments, side, strokes, workpieces, shapes=False, count=10):
    """A sweep's task on the banded backend: the plan of the machine, a batch, solve()."""
    plan = plan_for(machine, support, segments, side)
    assert fast.backend_for(plan) == "banded"
    return solve(plan, layout_batch(plan, strokes, workpieces), shapes, count=count)


@pytest.mark.slow
def test_a_banded_part_is_the_plain_path_with_a_workpiece(machine: Machine) -> None:
    """The banded part of a sweep with a workpiece: its frequencies, feed mode and frequency and
    static stiffness are the plain path's; without ``shapes`` it keeps no shapes or kinds."""
    workpiece = Workpiece(80.0, (0.2, -0.1), 0.15)
    strokes = [0.3, 1.1]
    part = banded_sweep_part(machine, "fixed-floating", REFINED, 0.15, strokes, [workpiece, workpiece])
    assert part.shapes is None and part.energy is None and part.coordinate_kinds is None
    k = part.frequencies_hz.shape[1]
    for i, s in enumerate(strokes):
        plain = analyse(build_layout(machine, s, "fixed-floating", workpiece, REFINED))
        np.testing.assert_allclose(part.frequencies_hz[i], plain.frequencies_hz[:k], rtol=1e-9)
        assert part.feed_mode[i] == plain.feed_mode
        assert part.feed_mode_hz[i] == pytest.approx(plain.feed_mode_hz, rel=1e-9)
        assert part.static_axial_stiffness_n_per_m[i] == pytest.approx(plain.static_axial_stiffness_n_per_m, rel=1e-9)
    with_shapes = banded_sweep_part(machine, "fixed-floating", REFINED, 0.15, strokes, [workpiece, None],
                                    shapes=True)
    assert with_shapes.shapes is not None and with_shapes.energy is not None
    assert with_shapes.coordinate_kinds is not None and len(with_shapes.coordinate_kinds) == 6 * (REFINED + 1)


def test_a_banded_part_without_workpieces_and_its_refusal(machine: Machine) -> None:
    """``workpieces=None`` is a sweep without any; a workpiece for a part planned without one
    is refused word for word."""
    part = banded_sweep_part(machine, "fixed-fixed", REFINED, None, [0.7], None)
    plain = analyse(build_layout(machine, 0.7, "fixed-fixed", None, REFINED))
    assert part.static_axial_stiffness_n_per_m[0] == pytest.approx(plain.static_axial_stiffness_n_per_m, rel=1e-9)
    with pytest.raises(ValueError) as info:
        banded_sweep_part(machine, "fixed-fixed", REFINED, None, [0.7], [Workpiece(10.0)])
    assert str(info.value) == "this sweep plan was built without a workpiece"


def test_a_banded_part_gives_the_modes_asked_for(machine: Machine) -> None:
    """At least ``count`` modes (10 by default), and every one below 1 kHz: on a machine ten
    times stiffer fewer than ten lie below 1 kHz, so the default gives exactly ten."""
    stiff = scale_stiffnesses(machine, 10.0)
    default = banded_sweep_part(stiff, "fixed-fixed", REFINED, None, [0.7], None)
    assert np.sum(default.frequencies_hz[0] < 1000.0) < 9
    assert default.frequencies_hz.shape == (1, 10)
    many = banded_sweep_part(machine, "fixed-fixed", REFINED, None, [0.7], None, count=30)
    assert many.frequencies_hz.shape[1] >= 30
    plain = analyse(build_layout(machine, 0.7, "fixed-fixed", None, REFINED), count=30)
    np.testing.assert_allclose(many.frequencies_hz[0, :30], plain.frequencies_hz[:30], rtol=1e-9)


def test_the_plan_knows_the_kind_of_every_body_and_coordinate(machine: Machine) -> None:
    plan = plan_for(machine, "fixed-floating", 6, 0.15)
    assert plan.body_kinds == tuple(body_kind(b) for b in plan.body_order)
    assert plan.coordinate_kinds == tuple(kind_of_coordinate(body_kind(body), axis) for body, axis in plan.labels)


def test_a_batch_with_stiffness_where_the_plans_machine_has_none(machine: Machine) -> None:
    """A plan of a machine whose nut has no tilt stiffness drops those rows from its deflection
    matrix; a batch of the reference machine (same bodies and springs, a tilt-stiff nut)
    assembled on that plan still gets every spring: its K is Pinocchio's."""
    no_tilt = dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, tilt=0.0))
    plan = plan_sweep(no_tilt, "fixed-fixed", 3)
    batch = build_layout_batch(machine, [0.4, 1.0], "fixed-fixed", None, 3)
    _, k, _ = assemble(plan, batch).physical(plan)
    for i in range(2):
        system = build_system(batch.at(i), "multibody").permuted_to(plan.labels)
        assert np.abs(k[i] - system.stiffness).max() <= 1e-9 * np.abs(system.stiffness).max()


def test_solve_reduced_keeps_no_shapes_unless_asked(plan) -> None:
    nv = plan.nv
    q = _rotation(nv, 3)
    result = solve_reduced(np.zeros(1), _stiffness(q, _spectrum(nv, []))[None], q[:, :1].T.copy(), _unit_masses(1, nv))
    assert result.shapes is None and result.energy is None and result.feed_mode.tolist() == [0]


@pytest.mark.slow
def test_a_sweep_of_the_banded_segments_takes_the_banded_path_with_its_workpiece(machine: Machine) -> None:
    """From BANDED_MIN_SEGMENTS segments on (24 included) a sweep gives the banded path's
    lowest modes, not all 6 (N + 1); with a workpiece they are the plain path's with it."""
    workpiece = Workpiece(60.0, (-0.15, 0.1), 0.15)
    for segments in (BANDED_MIN_SEGMENTS, REFINED):
        result = sweep(machine, [0.8], "fixed-fixed", [workpiece], segments=segments)
        k = result.frequencies_hz.shape[1]
        assert 10 <= k < 6 * (segments + 1)
    plain = analyse(build_layout(machine, 0.8, "fixed-fixed", workpiece, REFINED))
    np.testing.assert_allclose(result.frequencies_hz[0], plain.frequencies_hz[:k], rtol=1e-9)
    assert result.static_axial_stiffness_n_per_m[0] == pytest.approx(plain.static_axial_stiffness_n_per_m, rel=1e-9)


@pytest.mark.parametrize("segments", [BANDED_MIN_SEGMENTS, BANDED_MIN_SEGMENTS + 3])
def test_the_pool_estimate_of_a_banded_sweep_is_the_banded_paths(segments: int) -> None:
    """A sweep of 24 or more segments is solved on the banded path, and its pool decision uses
    that path's time a configuration, a + b nv, not the dense path's a + b nv^3."""
    nv = 6 * (segments + 1)
    seconds = BANDED_SECONDS_PER_CONFIG[0] + BANDED_SECONDS_PER_CONFIG[1] * nv
    assert SECONDS_PER_CONFIG[0] + SECONDS_PER_CONFIG[1] * nv**3 > seconds  # the two differ
    below = math.ceil(POOL_MIN_SECONDS / seconds) - 1
    assert task_size(below, nv, 2) is None
    assert task_size(below + 1, nv, 2) == min(-(-(below + 1) // (TASKS_PER_JOB * 2)), math.ceil(TASK_SECONDS / seconds))


def test_the_pool_estimate_below_the_banded_segments_is_the_dense_paths() -> None:
    """23 segments (nv = 144) are solved on the dense path, and estimated as such."""
    nv = 6 * BANDED_MIN_SEGMENTS
    seconds = SECONDS_PER_CONFIG[0] + SECONDS_PER_CONFIG[1] * nv**3
    below = math.ceil(POOL_MIN_SECONDS / seconds) - 1
    assert task_size(below, nv, 2) is None and task_size(below + 1, nv, 2) is not None


@pytest.mark.slow
def test_banded_tasks_that_keep_different_numbers_of_modes_are_joined_on_the_most(machine: Machine) -> None:
    """On a machine four times stiffer, a 600 kg workpiece brings an eleventh mode below 1 kHz
    that a 1 kg one does not: the sweep's two tasks (a progress bar makes pieces of 8) keep 10
    and 11 modes, and the first is solved again for 11, shapes and all."""
    stiff = scale_stiffnesses(machine, 4.0)
    workpieces = [Workpiece(1.0, (0.0, 0.0), 0.15)] * 8 + [Workpiece(600.0, (0.0, 0.0), 0.15)] * 8
    ticks = []
    result = sweep(stiff, [0.75] * 16, "fixed-fixed", workpieces, segments=REFINED, shapes=True,
                   progress=lambda: ticks.append(1))
    assert len(ticks) == 16
    assert result.frequencies_hz.shape == (16, 11) and result.energy.shape == (16, 6 * (REFINED + 1), 11)
    assert result.coordinate_kinds is not None
    for i in (0, 15):
        plain = analyse(build_layout(stiff, 0.75, "fixed-fixed", workpieces[i], REFINED), count=11)
        np.testing.assert_allclose(result.frequencies_hz[i], plain.frequencies_hz[:11], rtol=1e-9)
    assert np.sum(result.frequencies_hz[0] < 1000.0) < np.sum(result.frequencies_hz[15] < 1000.0)


def test_solve_reduced_refuses_any_one_array_of_the_wrong_shape(plan) -> None:
    nv, eye = plan.nv, np.eye(plan.nv)
    good = (1e6 * eye[None], np.ones((1, nv)), _unit_masses(1, nv))
    for bad in range(3):
        arrays = list(good)
        arrays[bad] = arrays[bad][..., :-1] if bad != 1 else arrays[bad][:, :-6]
        with pytest.raises(ValueError) as info:
            solve_reduced(np.zeros(1), *arrays)
        if bad == 1:
            nv_bad = nv - 6
            assert str(info.value) == (f"solve_reduced needs A (n, {nv_bad}, {nv_bad}) and L^-1 (n, {nv_bad // 6}, 6, 6), "
                                       f"not {arrays[0].shape}, {arrays[2].shape}")
        else:
            assert str(info.value) == (f"solve_reduced needs A (n, {nv}, {nv}) and L^-1 (n, {nv // 6}, 6, 6), "
                                       f"not {arrays[0].shape}, {arrays[2].shape}")


def test_solve_reduced_refuses_what_has_no_modes_word_for_word(plan) -> None:
    """A free direction of K and a load doing no work are refused, each in its own words,
    wherever in the batch (a body without mass: see the plan's mass factors)."""
    nv, eye = plan.nv, np.eye(plan.nv)
    l_inv, k, g = _unit_masses(2, nv), 1e6 * np.stack([eye, eye]), np.ones((2, nv))
    free = k.copy()
    free[1, 4, :] = free[1, :, 4] = 0.0
    with pytest.raises(ModelError) as info:
        solve_reduced(np.zeros(2), free, g, l_inv)
    assert str(info.value) == "a stiffness matrix of the sweep is singular (a free direction)"
    unloaded = g.copy()
    unloaded[1] = 0.0
    with pytest.raises(ModelError) as info:
        solve_reduced(np.zeros(2), k, unloaded, l_inv)
    assert str(info.value) == ("the static load does no work on any coordinate (zero load vector): "
                               "there is no stiffness along it")


def test_a_batch_of_other_springs_or_other_bodies_is_refused_word_for_word(machine: Machine) -> None:
    """Three guide blocks for four: the same bodies, a spring fewer; four segments for three:
    other bodies. Either is refused."""
    plan = plan_sweep(machine, "fixed-fixed", 3)
    three = dataclasses.replace(machine, guides=dataclasses.replace(machine.guides, blocks=machine.guides.blocks[:3]))
    for batch in (build_layout_batch(three, [0.9], "fixed-fixed", None, 3),
                  build_layout_batch(machine, [0.9], "fixed-fixed", None, 4)):
        with pytest.raises(ValueError) as info:
            assemble(plan, batch)
        assert str(info.value) == "the batch is not a layout of this sweep plan (other bodies or springs)"


def test_a_long_batch_is_solved_chunk_by_chunk(machine: Machine, monkeypatch) -> None:
    """``solve`` hands LAPACK at most CHUNK configurations at a time (the memory of the stacked
    arrays), in order, and joins them to the one-call answer."""
    plan = plan_sweep(machine)
    batch = layout_batch(plan, np.linspace(0.2, 1.3, 11))
    whole = solve(plan, batch)
    sizes, solve_dense_of = [], dense_backend.solve_dense

    def counted(p, asm, shapes=False):
        sizes.append(len(asm.strokes_m))
        return solve_dense_of(p, asm, shapes)

    monkeypatch.setattr(fast, "CHUNK", 4)
    monkeypatch.setattr(dense_backend, "solve_dense", counted)
    chunked = solve(plan, batch)
    assert sizes == [4, 4, 3]
    np.testing.assert_array_equal(chunked.frequencies_hz, whole.frequencies_hz)
    np.testing.assert_array_equal(chunked.feed_mode, whole.feed_mode)


# ------------------------------------------------------------------ machines that share one layout
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.floats(0.3, 3.0), st.floats(0.3, 3.0), st.floats(0.5, 2.0)), min_size=2, max_size=4),
       st.sampled_from(["fixed-fixed", "fixed-floating"]))
def test_a_batch_of_machines_that_differ_in_values_is_solved_on_one_plan(factors, support: str) -> None:
    """Machines that differ in their stiffnesses, masses and the nut's rigidity (what an
    uncertainty study samples), stacked into one batch and solved on the plan of the first:
    every configuration is the plain path's of its own machine, and no second plan is built."""
    base = reference_machine()
    machines = []
    for k, m, nut in factors:
        one = scale_masses(scale_stiffnesses(base, k), m)
        machines.append(dataclasses.replace(one, nut=dataclasses.replace(one.nut, axial=one.nut.axial * nut)))
    strokes = [base.stroke.min, 0.5 * (base.stroke.min + base.stroke.max), base.stroke.max]
    plan_for.cache_clear()
    plan = plan_for(machines[0], support, 3, None)
    stacked = stack_batches([layout_batch(plan, strokes, machine=m) for m in machines])
    result = solve(plan, stacked)
    assert plan_for.cache_info().misses == 1 and len(result.strokes_m) == len(strokes) * len(machines)
    for i, m in enumerate(machines):
        for j, s in enumerate(strokes):
            ref = analyse(build_layout(m, s, support), "lumped")
            row = i * len(strokes) + j
            assert result.feed_mode_hz[row] == pytest.approx(ref.feed_mode_hz, rel=TOL)
            assert result.static_axial_stiffness_n_per_m[row] == pytest.approx(ref.static_axial_stiffness_n_per_m, rel=TOL)
            np.testing.assert_allclose(result.frequencies_hz[row, 6:], ref.modes.frequencies_hz[6:], rtol=1e-8)


@pytest.mark.slow
def test_a_batch_of_machines_on_the_banded_backend(machine: Machine) -> None:
    """The same on a refined screw (banded backend): a softer nut and a heavier table share the
    plan of the reference machine."""
    other = dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, axial=0.7 * machine.nut.axial),
                                table=dataclasses.replace(machine.table, mass=1.3 * machine.table.mass))
    plan = plan_for(machine, "fixed-fixed", REFINED, None)
    stacked = stack_batches([layout_batch(plan, [0.4, 1.1], machine=m) for m in (machine, other)])
    result = solve(plan, stacked)
    for row, (m, s) in enumerate([(machine, 0.4), (machine, 1.1), (other, 0.4), (other, 1.1)]):
        ref = analyse(build_layout(m, s, "fixed-fixed", None, REFINED), "banded")
        assert result.feed_mode_hz[row] == pytest.approx(ref.feed_mode_hz, rel=TOL)
        assert result.static_axial_stiffness_n_per_m[row] == pytest.approx(ref.static_axial_stiffness_n_per_m, rel=TOL)


def test_batches_of_other_layouts_or_leads_are_not_stacked(machine: Machine) -> None:
    plan = plan_for(machine, "fixed-fixed", 3, None)
    other_lead = dataclasses.replace(machine, screw=dataclasses.replace(machine.screw, lead=2 * machine.screw.lead))
    for other in (build_layout_batch(machine, [0.9], "fixed-fixed", None, 4), layout_batch(plan, [0.9], machine=other_lead)):
        with pytest.raises(ValueError) as info:
            stack_batches([layout_batch(plan, [0.9]), other])
        assert str(info.value) == (f"batch of {machine.name!r}: other bodies, parts, springs or leads than "
                                   f"{machine.name!r}'s")


def test_the_dense_backend_returns_what_was_asked_and_says_it_is_exact(machine: Machine) -> None:
    """Without shapes: no shapes, energies, labels, kinds or reduced feed shape (and by default);
    every configuration certified, none a fallback, as booleans; the strokes as floats even when
    given as integers (a plain list of whole metres)."""
    plan = plan_for(machine, "fixed-fixed")
    asm = assemble(plan, layout_batch(plan, [0.5, 0.9]))
    for r in (dense_backend.solve_dense(plan, asm), dense_backend.solve_dense(plan, asm, False)):
        assert (r.shapes, r.energy, r.labels, r.coordinate_kinds, r.feed_reduced) == (None,) * 5
        assert r.certified.dtype == bool and r.certified.tolist() == [True, True]
        assert r.fallback.dtype == bool and r.fallback.tolist() == [False, False]
    with_shapes = dense_backend.solve_dense(plan, asm, True)
    assert with_shapes.labels == plan.labels and with_shapes.coordinate_kinds == plan.coordinate_kinds
    whole = solve_reduced([1, 2], asm.reduced(plan), asm.h, asm.l_inv)
    assert whole.strokes_m.dtype == np.float64 and whole.strokes_m.tolist() == [1.0, 2.0]


def test_a_result_without_shapes_has_no_mode_kinds_or_feed_identity(machine: Machine) -> None:
    """The mode kinds and the feed mode's identity of a result solved without shapes: each an
    ArgumentError with its field, value and what is allowed (the sweep on its default mounting,
    fixed-fixed)."""
    bare = sweep(machine, [0.5, 0.9])
    np.testing.assert_array_equal(bare.feed_mode_hz, sweep(machine, [0.5, 0.9], "fixed-fixed").feed_mode_hz)
    shapes = ("shapes", None, "a result solved with shapes=True")
    for call, message in ((lambda: sweep_mode_kinds(bare, 4), "mode kinds need the shapes: solve with shapes=True first"),
                          (lambda: feed_mode_switches(bare),
                           "the feed mode's identity needs the shapes: solve with shapes=True first")):
        with pytest.raises(ArgumentError) as info:
            call()
        assert str(info.value) == message and (info.value.field, info.value.value, info.value.allowed) == shapes


def test_a_sweep_of_the_feed_mode_alone_is_costed_on_the_study_backend(machine: Machine, monkeypatch) -> None:
    """From BANDED_MIN_SEGMENTS bodies a configuration costs the banded backend's a + b nv (the
    default) or, with ``modes`` False, the study backend's: a sweep too short for a pool on the
    study backend runs in this process though the banded one would take a pool."""
    nv = 6 * (BANDED_MIN_SEGMENTS + 1)
    banded_s = BANDED_SECONDS_PER_CONFIG[0] + BANDED_SECONDS_PER_CONFIG[1] * nv
    feed_s = FEED_SECONDS_PER_CONFIG[0] + FEED_SECONDS_PER_CONFIG[1] * nv
    assert feed_s < banded_s
    assert fast.estimated_seconds(nv) == fast.estimated_seconds(nv, True) == pytest.approx(banded_s, rel=1e-15)
    assert fast.estimated_seconds(nv, False) == pytest.approx(feed_s, rel=1e-15)
    n = 4
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", n * math.sqrt(feed_s * banded_s))  # between the two
    assert task_size(n, nv, 2, False) is None and task_size(n, nv, 2) is not None
    calls: list = []
    _watch_pools(monkeypatch, calls)
    strokes = np.linspace(0.3, 1.2, n)
    sweep(machine, strokes, "fixed-fixed", segments=BANDED_MIN_SEGMENTS, jobs=2, modes=False)
    assert calls == []
    sweep(machine, strokes, "fixed-fixed", segments=BANDED_MIN_SEGMENTS, jobs=2)
    assert calls[0] == ("pool", 2)
    # the study backend keeps the feed mode's shape when asked, and only then
    plan = plan_for(machine, "fixed-fixed", BANDED_MIN_SEGMENTS)
    batch = layout_batch(plan, strokes)
    assert solve(plan, batch, modes=False).feed_reduced is None
    assert solve(plan, batch, shapes=True, modes=False).feed_reduced.shape == (n, nv)


@pytest.mark.parametrize("path", ["lumped", "multibody"])
def test_the_plain_paths_are_the_path_asked_for_and_return_what_was_asked(machine: Machine, monkeypatch,
                                                                           path: str) -> None:
    """Each configuration on the path named (not the default one); without shapes no shapes,
    energies, labels, kinds or feed shape; the strokes as floats (with shapes:
    tests/solvers/test_sweep.py, every path's result type and reduced feed shape)."""
    from bs_pin.solvers import analysis

    build, paths = analysis.build_system, []
    monkeypatch.setattr(analysis, "build_system", lambda layout, p: paths.append(p) or build(layout, p))
    strokes = [0.5, 0.9]
    bare = sweep(machine, strokes, "fixed-fixed", path=path)
    assert paths == [path, path]
    assert (bare.shapes, bare.energy, bare.labels, bare.coordinate_kinds, bare.feed_reduced) == (None,) * 5
    assert bare.strokes_m.dtype == np.float64 and bare.strokes_m.tolist() == strokes
