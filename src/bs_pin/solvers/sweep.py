"""Sweeps: many configurations of one machine, on the backend that suits the model, in parallel.

:func:`solve` runs one batch through a backend, :func:`backend_for` picks it (the dense stacked
LAPACK one up to BANDED_MIN_SEGMENTS screw bodies, the banded O(N) one from there, and for a
sweep that reads only the static stiffness and the feed mode the study backend
:mod:`bs_pin.solvers.feed` there), and
:func:`sweep` is the public entry: nut positions and workpieces of a machine on the fast path
(one plan, batched; on a process pool when it pays) or, for cross-checks, configuration by
configuration on the plain multibody or lumped path; one :class:`SweepResult` from every path.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from ..errors import ArgumentError, BsPinError
from ..modal import energy_fractions, mode_kinds
from ..model.layout import (
    LayoutBatch,
    Workpiece,
    build_layout,
    check_segments,
    workpieces_per_stroke,
)
from ..model.machine import Machine, check_support
from . import banded, dense, feed
from .plan import SweepPlan, SweepResult, assemble, join, layout_batch, plan_for

if TYPE_CHECKING:
    from multiprocessing.pool import Pool

BACKENDS = ("dense", "banded", "feed")
BANDED_MIN_SEGMENTS = 24  # from here a sweep takes the banded backend: it is the faster one (docs/performance.md)
SWEEP_PATHS = ("fast", "multibody", "lumped")
CHUNK = 512  # configurations per stacked LAPACK call of the dense backend (bounds memory, keeps the cache warm)
# The process pool (docs/performance.md, "Process pool"): a spawned worker costs 0.5-1.2 s to
# start (interpreter, numpy, Pinocchio, its plan) on the 2-core reference machine, so a pool
# starts only for sweeps estimated above POOL_MIN_SECONDS on one process. The estimate is
# SECONDS_PER_CONFIG[0] + SECONDS_PER_CONFIG[1] nv^3 a configuration, measured there (one BLAS
# thread: 48 us for nv = 24, 5.1 ms for nv = 204).
SECONDS_PER_CONFIG = (40e-6, 6e-10)
BANDED_SECONDS_PER_CONFIG = (5e-4, 8e-6)  # the banded backend, a + b nv [s] (docs/performance.md)
FEED_SECONDS_PER_CONFIG = (2e-5, 8e-7)  # the study backend (numba kernel), a + b nv [s]
POOL_MIN_SECONDS = 2.0
TASKS_PER_JOB = 8  # tasks per worker: the workers finish together although they start apart
TASK_SECONDS = 0.1  # but no task longer than this: a long last task leaves a worker idle


def backend_for(plan: SweepPlan, modes: bool = True) -> str:
    """The backend of a plan's sweeps: "dense" below BANDED_MIN_SEGMENTS screw bodies, else
    "banded", or "feed" when the sweep reads only the static stiffness and the feed mode
    (``modes`` False)."""
    if plan.segments < BANDED_MIN_SEGMENTS:
        return "dense"
    return "banded" if modes else "feed"


def solve(plan: SweepPlan, batch: LayoutBatch, shapes: bool = False, backend: str | None = None,
          count: int = banded.DEFAULT_COUNT, modes: bool = True) -> SweepResult:
    """Every configuration of ``batch`` (any batch with the plan's bodies and springs) on
    ``backend`` (default :func:`backend_for` of ``modes``): the dense one CHUNK configurations at
    a time (bounds the memory of the stacked arrays), the banded one in chunks of its own memory
    bound, its lowest modes (at least ``count``), the feed one only the static stiffness and the
    feed mode (no ``frequencies_hz`` columns; with ``shapes`` its shape ``feed_reduced`` alone)."""
    backend = backend or backend_for(plan, modes)
    if backend not in BACKENDS:
        raise ArgumentError(f"backend = {backend!r}: must be one of {', '.join(BACKENDS)}",
                            "backend", backend, ", ".join(BACKENDS))
    if backend == "banded":
        return banded.lowest_modes(plan, batch, count=count, shapes=shapes)
    if backend == "feed":
        return feed.feed_modes(plan, batch, shapes=shapes)
    n = len(batch.strokes)
    chunks = [batch] if n <= CHUNK else [batch.configurations(i, min(i + CHUNK, n)) for i in range(0, n, CHUNK)]
    return join([dense.solve_dense(plan, assemble(plan, chunk), shapes) for chunk in chunks])


def sweep_mode_kinds(result: SweepResult, count: int) -> list[list[str]]:
    """Kind of each of the lowest ``count`` modes of every configuration: the kind holding the
    largest share of its kinetic energy phi_i (M phi)_i (:func:`bs_pin.modal.mode_kinds`)."""
    if result.energy is None or result.coordinate_kinds is None:
        raise ArgumentError("mode kinds need the shapes: solve with shapes=True first",
                            "shapes", None, "a result solved with shapes=True")
    return mode_kinds(result.energy[:, :, :count], result.coordinate_kinds).tolist()


FEED_MAC_MIN = 0.5  # below this MAC the feed modes of neighbouring points are two different modes


def feed_mode_switches(result: SweepResult, threshold: float = FEED_MAC_MIN) -> list[dict[str, float | int]]:
    """Where the feed mode of one point of a sweep is another mode than the point before: the MAC
    of the two feed shapes (mass-reduced, ``(y_a . y_b)^2``) below ``threshold``. A change of
    mode number alone is an ordinary crossing of two modes, not a switch. Each: the point's
    index, the feed mode's number before and after, their frequencies [Hz] and the MAC."""
    if result.feed_reduced is None:
        raise ArgumentError("the feed mode's identity needs the shapes: solve with shapes=True first",
                            "shapes", None, "a result solved with shapes=True")
    y = result.feed_reduced
    mac = np.einsum("ni,ni->n", y[1:], y[:-1]) ** 2
    return [{"index": int(i + 1), "from_number": int(result.feed_mode[i]) + 1, "to_number": int(result.feed_mode[i + 1]) + 1,
             "from_hz": float(result.feed_mode_hz[i]), "to_hz": float(result.feed_mode_hz[i + 1]), "mac": float(mac[i])}
            for i in np.flatnonzero(mac < threshold)]


# ----------------------------------------------------------------- sweeps, in parallel too
def _side(workpieces: Sequence[Workpiece | None]) -> float | None:
    sides = {w.side for w in workpieces if w is not None}
    if len(sides) > 1:
        raise ArgumentError("one sweep takes one workpiece side",
                            "workpieces", workpieces, "one workpiece side for the whole sweep")
    return sides.pop() if sides else None


def _solve_part(args: tuple) -> SweepResult:
    """One task of a sweep; in a pool worker the plan comes from that process's own cache."""
    machine, support, segments, side, strokes, workpieces, shapes, modes, count = args
    plan = plan_for(machine, support, segments, side)
    return solve(plan, layout_batch(plan, strokes, workpieces), shapes, count=count, modes=modes)


def estimated_seconds(nv: int, modes: bool = True) -> float:
    """Estimated time [s] of one configuration of nv coordinates on one BLAS thread: the dense
    backend's a + b nv^3, from BANDED_MIN_SEGMENTS bodies the banded or (``modes`` False) the
    study backend's a + b nv (measured: docs/performance.md)."""
    if nv >= 6 * (BANDED_MIN_SEGMENTS + 1):
        a, b = BANDED_SECONDS_PER_CONFIG if modes else FEED_SECONDS_PER_CONFIG
        return a + b * nv
    return SECONDS_PER_CONFIG[0] + SECONDS_PER_CONFIG[1] * nv**3


def task_size(n: int, nv: int, jobs: int, modes: bool = True) -> int | None:
    """Configurations per pool task of an n-configuration sweep of nv coordinates on ``jobs``
    processes, or None: solve it in this process (one job, or a sweep whose estimated time
    on one process, ``n c(nv)``, is below POOL_MIN_SECONDS, when the pool's start-up would cost
    more than it gains).

    Tasks: n / (TASKS_PER_JOB jobs) configurations, but none of more than TASK_SECONDS.
    """
    seconds = estimated_seconds(nv, modes)
    if jobs == 1 or n * seconds < POOL_MIN_SECONDS:
        return None
    return max(1, min(-(-n // (TASKS_PER_JOB * jobs)), math.ceil(TASK_SECONDS / seconds)))


# One BLAS thread per worker: the pool is the parallelism, and BLAS threads of several processes
# competing for the same cores make every stacked call slower (docs/performance.md).
WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _spawn_pool(processes: int) -> Pool:
    """A pool of fresh interpreters ("spawn": forking a process that has loaded Pinocchio and
    OpenBLAS's threads is unsafe), each with WORKER_ENV unless the caller's environment says
    otherwise. A spawned process inherits the environment of the moment it starts, so the
    variables are set only while the pool starts its workers."""
    import multiprocessing
    import os

    added = {k: v for k, v in WORKER_ENV.items() if k not in os.environ}
    os.environ.update(added)
    try:
        return multiprocessing.get_context("spawn").Pool(processes)
    finally:
        for k in added:
            os.environ.pop(k, None)


def _fast(machine: Machine, support: str, strokes: list[float], workpieces: list[Workpiece | None],
          segments: int, shapes: bool, modes: bool, jobs: int, progress: Callable[[], None] | None) -> SweepResult:
    """The fast path over tasks of configurations, on this process or a pool (:func:`task_size`)."""
    side = _side(workpieces)
    step = task_size(len(strokes), 6 * (segments + 1), jobs, modes)  # nv: N screw bodies and the table
    # with a progress bar, one process still works in pieces (about 20) so that the bar moves;
    # the batched solve gives every configuration the same numbers whatever the piece size
    size = step or (min(CHUNK, max(8, -(-len(strokes) // 20))) if progress is not None else CHUNK)
    count = banded.DEFAULT_COUNT
    tasks = [(machine, support, segments, side, strokes[i:i + size], workpieces[i:i + size], shapes, modes, count)
             for i in range(0, len(strokes), size)]
    pool = None
    if step is None or len(tasks) == 1:
        iterator = map(_solve_part, tasks)
    else:
        pool = _spawn_pool(min(jobs, len(tasks)))
        iterator = pool.imap(_solve_part, tasks)  # imap keeps the order of the tasks
    results = []
    try:
        for task, result in zip(tasks, iterator):
            results.append(result)
            if progress is not None:
                for _ in task[4]:
                    progress()
    except BaseException:  # an interrupt or an error: end the workers now, leave none behind
        if pool is not None:
            pool.terminate()
            pool.join()
            pool = None
        raise
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    k = max(r.frequencies_hz.shape[1] for r in results)
    # banded tasks each keep the modes they needed (every one below 1 kHz): one k for the
    # sweep, by solving a task that kept fewer again for k
    results = [r if r.frequencies_hz.shape[1] == k else _solve_part(task[:-1] + (k,))
               for r, task in zip(results, tasks)]
    return join(results)


def _plain(machine: Machine, support: str, strokes: list[float], workpieces: list[Workpiece | None],
           segments: int, path: str, shapes: bool, progress: Callable[[], None] | None) -> SweepResult:
    """Configuration by configuration on the plain multibody (URDF + Pinocchio) or lumped path."""
    from .analysis import analyse

    results = []
    for s, wp in zip(strokes, workpieces):
        results.append(analyse(build_layout(machine, float(s), support, wp, segments), path))
        if progress is not None:
            progress()
    energy = labels = kinds = phi = feed_y = None
    if shapes:
        from ..modal import coordinate_kinds

        phi = np.array([r.modes.shapes for r in results])
        # y = L^T phi with M = L L^T: the feed shape in mass-reduced coordinates, unit length
        feed_y = np.array([np.linalg.cholesky(r.system.mass).T @ r.modes.shapes[:, r.feed_mode] for r in results])
        feed_y /= np.linalg.norm(feed_y, axis=1, keepdims=True)
        energy = np.array([[energy_fractions(r.system.mass, r.modes.shapes[:, j]) for j in range(phi.shape[2])]
                           for r in results]).swapaxes(1, 2)
        labels = tuple(results[0].labels)
        kinds = tuple(coordinate_kinds(labels, results[0].body_kinds))
    every = np.ones(len(results), dtype=bool)
    return SweepResult(np.asarray(strokes, dtype=float), np.array([r.frequencies_hz for r in results]),
                       np.array([r.feed_mode for r in results]), np.array([r.feed_mode_hz for r in results]),
                       np.array([r.static_axial_stiffness_n_per_m for r in results]), phi, energy, labels, kinds,
                       every, ~every, feed_y)


def sweep(machine: Machine, strokes: Sequence[float] | np.ndarray, support: str = "fixed-fixed",
          workpiece: Workpiece | Sequence[Workpiece | None] | None = None, segments: int = 3,
          jobs: int = 1, path: str = "fast", progress: Callable[[], None] | None = None,
          shapes: bool = False, modes: bool = True) -> SweepResult:
    """Modes, feed mode and static stiffness at many nut positions.

    Args:
        machine: The machine (:func:`bs_pin.load_machine` or :func:`bs_pin.reference_machine`).
        strokes: [m] nut-centre positions, each within ``[stroke.min, stroke.max]``.
        support: ``"fixed-fixed"`` or ``"fixed-floating"``.
        workpiece: One workpiece for every stroke, one per stroke (None: none there), or None.
        segments: Rigid screw bodies: 3 is the paper's three-block screw, N >= 4 a refined one.
        jobs: Processes for the fast path (results and their order do not depend on it).
        path: ``"fast"`` (one plan, batched: the dense backend, or the banded one for a refined
            screw of BANDED_MIN_SEGMENTS bodies or more; the default), ``"multibody"`` (URDF +
            Pinocchio per configuration) or ``"lumped"`` (the hand-derived model). They agree
            to ~1e-9.
        progress: Called once per configuration as results come in.
        shapes: Keep the mode shapes and their kinetic energies (:func:`sweep_mode_kinds`);
            with ``modes`` False, the feed mode's shape alone (``feed_reduced``).
        modes: False: the sweep reads only the static stiffness and the feed mode. A refined
            screw then takes the study backend (:mod:`bs_pin.solvers.feed`: no other mode is
            computed, ``frequencies_hz`` has no columns, ``feed_mode`` is the feed mode's
            position in the spectrum); the other paths compute the modes anyway.

    The pool's workers are spawned and each builds its plan once; the results are bit-identical
    to one process when BLAS runs one thread in every process (always for the paper's
    24-coordinate model, which OpenBLAS does not thread); a multi-threaded BLAS in the calling
    process sums in another order than the one-thread workers, and results then agree to the
    eigensolver's accuracy (~1e-11 relative for the lowest frequencies of a 33-body screw).

    Example:
        >>> import numpy as np, bs_pin
        >>> result = bs_pin.sweep(bs_pin.reference_machine(), np.linspace(0.2, 1.3, 12))
        >>> result.feed_mode_hz.shape, bool(result.feed_mode_hz.min() > 100.0)
        ((12,), True)
    """
    if path not in SWEEP_PATHS:
        raise ArgumentError(f"path must be one of {SWEEP_PATHS}, not {path!r}", "path", path, f"one of {SWEEP_PATHS}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise BsPinError(f"jobs = {jobs!r}: must be a positive integer")
    support = check_support(support)
    check_segments(segments)
    strokes_m = [float(s) for s in np.atleast_1d(np.asarray(strokes, dtype=float))]
    workpieces = workpieces_per_stroke(workpiece, len(strokes_m))
    if path == "fast":
        return _fast(machine, support, strokes_m, workpieces, segments, shapes, modes, jobs, progress)
    return _plain(machine, support, strokes_m, workpieces, segments, path, shapes, progress)
