"""The suite's own rules, the ones conftest.py sets for every test process."""

from __future__ import annotations

import os

import numpy as np
import scipy.linalg


def test_each_test_process_runs_its_blas_with_one_thread_or_the_callers_count() -> None:
    """conftest.py sets OPENBLAS_NUM_THREADS=1 (unless the caller set it) before numpy loads, so
    numpy's and scipy's OpenBLAS start that many threads: two xdist workers with two OpenBLAS
    threads each on two cores took twice as long. A plugin that imported numpy before conftest
    would leave the default thread count in force, and fail here."""
    from threadpoolctl import threadpool_info

    np.linalg.eigh(np.eye(3))  # both libraries loaded and used
    scipy.linalg.eigh(np.eye(3))
    openblas = [lib for lib in threadpool_info() if lib["internal_api"] == "openblas"]
    assert len(openblas) >= 2, openblas  # numpy's and scipy's
    expected = int(os.environ["OPENBLAS_NUM_THREADS"])
    assert [lib["num_threads"] for lib in openblas] == [expected] * len(openblas)


def test_the_suite_sets_the_variables_of_the_librarys_pool_rule() -> None:
    """conftest.py writes sweep.WORKER_ENV out (importing it would load numpy first): the same
    variables, each set in every test process."""
    from bs_pin.solvers.sweep import WORKER_ENV

    from .conftest import BLAS_THREADS

    assert BLAS_THREADS == WORKER_ENV
    assert all(name in os.environ for name in WORKER_ENV)
