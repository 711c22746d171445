"""The fast path at its edges (mutation run of batch.py): batches longer than one chunk, the
refusals word for word, and the pool's start (one BLAS thread per spawned worker).

Each batched answer is held to the plain lumped path (its own derivation) at the configurations
on both sides of a chunk boundary; the pool is watched through the standard library's own
entry point, not through the module's private names.
"""

from __future__ import annotations

import multiprocessing
import os

import numpy as np
import pytest

from bs_pin.solvers import batch as fast
from bs_pin.solvers.analysis import analyse
from bs_pin.solvers.batch import (
    CHUNK,
    WORKER_ENV,
    SweepResult,
    layout_batch,
    sweep_mode_kinds,
    plan_for,
    solve,
    sweep,
)
from bs_pin.errors import BsPinError
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import Machine


def test_a_batch_longer_than_a_chunk_keeps_every_configuration_in_order(machine: Machine) -> None:
    n = 2 * CHUNK + 3
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, n)
    masses = np.linspace(1.0, 150.0, n)
    workpieces = [Workpiece(float(m), (0.1, -0.05), 0.15) for m in masses]
    plan = plan_for(machine, "fixed-fixed", 3, 0.15)
    result = solve(plan, layout_batch(plan, strokes, workpieces), shapes=True)
    assert result.frequencies_hz.shape == (n, plan.nv) and result.shapes.shape == (n, plan.nv, plan.nv)
    assert result.mass.shape == (n, plan.nv, plan.nv)
    for i in (0, CHUNK - 1, CHUNK, 2 * CHUNK - 1, 2 * CHUNK, n - 1):
        plain = analyse(build_layout(machine, float(strokes[i]), "fixed-fixed", workpieces[i]), "lumped")
        assert result.feed_mode_hz[i] == pytest.approx(plain.feed_mode_hz, rel=1e-9), i
        assert result.static_axial_stiffness_n_per_m[i] == pytest.approx(plain.static_axial_stiffness_n_per_m, rel=1e-9), i
        np.testing.assert_allclose(result.frequencies_hz[i, 6:], plain.modes.frequencies_hz[6:], rtol=1e-8)
        # the shapes are mass-normalised against their own configuration's M
        phi, m = result.shapes[i], result.mass[i]
        np.testing.assert_allclose(phi.T @ m @ phi, np.eye(plan.nv), rtol=0, atol=1e-9)


def test_mode_kinds_need_the_shapes_and_the_masses(machine: Machine) -> None:
    plan = plan_for(machine, "fixed-fixed", 3, None)
    with_shapes = solve(plan, layout_batch(plan, [0.9]), shapes=True)
    plain = analyse(build_layout(machine, 0.9, "fixed-fixed"), "lumped")
    assert sweep_mode_kinds(plan, with_shapes, 4) == [[plain.mode_info(j).kind for j in range(4)]]
    for result in (solve(plan, layout_batch(plan, [0.9])),
                   SweepResult(*(getattr(with_shapes, f) for f in
                                 ("frequencies_hz", "feed_mode", "feed_mode_hz", "static_axial_stiffness_n_per_m")),
                               shapes=with_shapes.shapes, mass=None),
                   SweepResult(*(getattr(with_shapes, f) for f in
                                 ("frequencies_hz", "feed_mode", "feed_mode_hz", "static_axial_stiffness_n_per_m")),
                               shapes=None, mass=with_shapes.mass)):
        with pytest.raises(ValueError) as info:
            sweep_mode_kinds(plan, result, 4)
        assert str(info.value) == "mode kinds need the shapes: solve with shapes=True first"


def test_one_sweep_takes_one_workpiece_side(machine: Machine) -> None:
    with pytest.raises(ValueError) as info:
        sweep(machine, "fixed-fixed", [0.5, 0.9], [Workpiece(10.0, (0, 0), 0.15), Workpiece(10.0, (0, 0), 0.1)])
    assert str(info.value) == "one sweep takes one workpiece side"
    with pytest.raises(ValueError, match="^one sweep takes one workpiece side$"):
        sweep(machine, "fixed-fixed", [0.5, 0.7, 0.9], [Workpiece(10.0, (0, 0), s) for s in (0.15, 0.1, 0.12)])
    same = sweep(machine, "fixed-fixed", [0.5, 0.9], [None, Workpiece(10.0, (0, 0), 0.1)])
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
    two = sweep(machine, "fixed-floating", strokes, jobs=2)
    assert methods == ["spawn"]
    assert len(log) == 1
    processes, env = log[0]
    assert processes == 2
    expected = dict(WORKER_ENV, **({"OPENBLAS_NUM_THREADS": "3"} if preset else {}))
    assert env == expected
    assert dict(os.environ) == before
    np.testing.assert_array_equal(two.feed_mode_hz, sweep(machine, "fixed-floating", strokes).feed_mode_hz)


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
    result = sweep(machine, "fixed-fixed", np.linspace(0.3, 1.2, 40))
    assert asked == []
    assert result.frequencies_hz.shape == (40, 24)  # 3 screw bodies and the table, 6 coordinates each
    assert result.shapes is None and result.mass is None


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
    sweep(machine, "fixed-fixed", np.linspace(0.3, 1.2, 999), jobs=2)
    assert calls == []
    sweep(machine, "fixed-fixed", np.linspace(0.3, 1.2, 1000), jobs=2)
    assert calls[0] == ("pool", 2) and calls[-2:] == ["close", "join"]


def test_one_task_is_solved_here_and_two_on_the_pool(machine: Machine, monkeypatch) -> None:
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 0.0)
    calls: list = []
    _watch_pools(monkeypatch, calls)
    sweep(machine, "fixed-fixed", [0.9], jobs=2)
    assert calls == []
    sweep(machine, "fixed-fixed", [0.5, 0.9], jobs=2)
    assert calls == [("pool", 2), "close", "join"]


def test_a_progress_bar_on_one_process_starts_no_pool(machine: Machine, monkeypatch) -> None:
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 0.0)
    calls: list = []
    _watch_pools(monkeypatch, calls)
    ticks: list = []
    sweep(machine, "fixed-fixed", np.linspace(0.3, 1.2, 100), progress=lambda: ticks.append(1))
    assert calls == [] and len(ticks) == 100


def test_an_error_in_the_progress_ends_the_pool_at_once(machine: Machine, monkeypatch) -> None:
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 0.0)
    calls: list = []
    _watch_pools(monkeypatch, calls)

    def progress() -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(machine, "fixed-fixed", np.linspace(0.3, 1.2, 40), jobs=2, progress=progress)
    assert calls == [("pool", 2), "terminate", "join"]


@pytest.mark.parametrize("n, pieces", [(100, [8] * 12 + [4]), (400, [20] * 20), (10_260, [512] * 20 + [20])])
def test_a_progress_bar_sees_the_sweep_in_about_twenty_pieces(machine: Machine, monkeypatch, n, pieces) -> None:
    """With a progress bar one process works in pieces of n / 20 configurations, at least 8 and
    at most CHUNK; without one, in pieces of CHUNK."""
    sizes: list = []
    real = fast.solve

    def solve_and_count(plan, batch, shapes=False):
        sizes.append(len(batch.strokes))
        return real(plan, batch, shapes)

    monkeypatch.setattr(fast, "solve", solve_and_count)
    strokes = np.linspace(0.3, 1.2, n)
    ticks: list = []
    sweep(machine, "fixed-fixed", strokes, progress=lambda: ticks.append(1))
    assert sizes == pieces and len(ticks) == n
    sizes.clear()
    sweep(machine, "fixed-fixed", strokes)
    assert sizes == [CHUNK] * (n // CHUNK) + ([n % CHUNK] if n % CHUNK else [])


def test_a_sweep_refuses_unequal_lists_and_jobs_that_are_no_count(machine: Machine) -> None:
    with pytest.raises(ValueError) as info:
        sweep(machine, "fixed-fixed", [0.5, 0.9], [None])
    assert str(info.value) == "workpiece: 1 workpieces for 2 strokes; give one workpiece, or one per stroke"
    for jobs in (True, 2.0, 0, -1):
        with pytest.raises(BsPinError) as err:
            sweep(machine, "fixed-fixed", [0.9], jobs=jobs)
        assert str(err.value) == f"jobs = {jobs!r}: must be a positive integer"
