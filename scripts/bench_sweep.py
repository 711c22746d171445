"""Benchmark of the sweep paths, measured side by side in one run on the same configurations.

    python scripts/bench_sweep.py [--strokes 1000] [--grid 51] [--repeats 5] [--json]
    python scripts/bench_sweep.py --segments-scan 3,10,30,100      # cost vs screw refinement
    python scripts/bench_sweep.py --pool 3:120000,33:475 --repeats 3  # jobs=1 vs jobs=2

- naive:  regenerate the URDF and rebuild the Pinocchio model for every configuration, then
          M, K, eigh, static solve (the plain path of the core: analysis.analyse);
- fast:   the fast path end to end (bs_pin.solvers.sweep: batch layout, assembly, stacked LAPACK);
- lapack: scipy.linalg.eigh(K, M) alone on the very same (M, K) pairs, precomputed: the floor.
- refined: the refined screw on the banded path (N = 33, 100, 1000) and the dense fast path (N = 33);
- floor_*: what LAPACK takes for the refined target's 16 lowest modes on the banded path's own
          matrices at N = 33 (floor_n100_*: N = 100), and a Krylov method's Rayleigh-Ritz alone.
- study:  the refined screw on the study backend (bs_pin.solvers.feed: static stiffness and the
          feed mode only, what the studies read) on the fast path's very configurations, N = 33
          and 100: study_refined_s_per_config, study_n100_s_per_config, and their ratios to fast.

Configurations: a stroke sweep of ``--strokes`` points and a ``--grid`` x ``--grid`` placement
map of the machine's workpiece at s = 0.9 m, both supports. naive is timed on a subsample (it
is ~50x slower) and reported per configuration. Medians of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time

import numpy as np
import scipy.linalg

from bs_pin.solvers import feed
from bs_pin.solvers.analysis import analyse
from bs_pin.solvers.plan import assemble, layout_batch, plan_for
from bs_pin.solvers.sweep import solve, sweep, task_size
from bs_pin.model.layout import Workpiece, build_layout, workpiece_bounds
from bs_pin.model.machine import SUPPORTS, reference_machine


def configurations(machine, strokes: int, grid: int):
    """(support, stroke, workpiece) of the stroke sweeps and the placement maps."""
    wp = machine.workpiece
    umax = machine.table.size[0] / 2 - wp.side / 2
    vmax = machine.table.size[1] / 2 - wp.side / 2
    out = []
    for support in SUPPORTS:
        out += [(support, float(s), None) for s in np.linspace(machine.stroke.min, machine.stroke.max, strokes)]
        out += [(support, 0.9, Workpiece(wp.mass, (float(u), float(v)), wp.side))
                for u in np.linspace(-umax, umax, grid) for v in np.linspace(-vmax, vmax, grid)]
    return out


def time_it(fn, repeats: int) -> float:
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs)


def run_fast(machine, configs, segments: int = 3, modes: bool = True) -> None:
    for support in SUPPORTS:
        for with_wp in (False, True):
            group = [(s, w) for sup, s, w in configs if sup == support and (w is not None) == with_wp]
            if group:
                sweep(machine, [s for s, _ in group], support, [w for _, w in group], segments, modes=modes)


def run_naive(machine, configs, segments: int = 3) -> None:
    for support, s, wp in configs:
        analyse(build_layout(machine, s, support, wp, segments))


def matrices(machine, configs, segments: int = 3):
    pairs = []
    for support in SUPPORTS:
        for with_wp in (False, True):
            group = [(s, w) for sup, s, w in configs if sup == support and (w is not None) == with_wp]
            if not group:
                continue
            plan = plan_for(machine, support, segments, group[0][1].side if with_wp else None)
            m, k, _ = assemble(plan, layout_batch(plan, [s for s, _ in group], [w for _, w in group])).physical(plan)
            pairs += list(zip(m, k))
    return pairs


def measure(machine, configs, repeats: int, segments: int = 3, naive_sample: int = 200) -> dict:
    pairs = matrices(machine, configs, segments)
    sample = configs[:: max(1, len(configs) // naive_sample)]
    run_fast(machine, configs[:50], segments)  # warm-up: Pinocchio models built, caches filled
    fast = time_it(lambda: run_fast(machine, configs, segments), repeats) / len(configs)
    lapack = time_it(lambda: [scipy.linalg.eigh(k, m) for m, k in pairs], repeats) / len(pairs)
    naive = time_it(lambda: run_naive(machine, sample, segments), max(1, repeats // 2)) / len(sample)
    return {"configs": len(configs), "segments": segments, "naive_s_per_config": naive,
            "fast_s_per_config": fast, "lapack_s_per_config": lapack}


REFINED_N = 33


def study_rows(machine, configs, repeats: int) -> dict:
    """The study backend on the fast path's configurations (what a study sweeps: the stroke
    sweep and the placement maps), N = 33 and 100, and the fast path again beside them."""
    run_fast(machine, configs[:50], REFINED_N, modes=False), run_fast(machine, configs[:50], 100, modes=False)
    fast = time_it(lambda: run_fast(machine, configs), repeats) / len(configs)
    study = time_it(lambda: run_fast(machine, configs, REFINED_N, modes=False), repeats) / len(configs)
    study100 = time_it(lambda: run_fast(machine, configs, 100, modes=False), repeats) / len(configs)
    return {"study_kernel": feed.kernel_name(), "study_fast_s_per_config": fast,
            "study_refined_s_per_config": study, "study_n100_s_per_config": study100,
            "study_refined_over_fast": study / fast, "study_n100_over_fast": study100 / fast}


def refined_rows(machine, strokes: int, repeats: int, n1000_strokes: int = 8) -> dict:
    """The refined screw, measured side by side in this run: stroke sweeps of both supports,
    every mode below 1 kHz and the feed mode, on the banded path (N = 33, 100, 1000) and on the
    dense fast path (the path before the banded one: one Pinocchio model, stacked eigh) at N = 33."""

    def banded_run(n: int, points: int) -> None:
        for support in SUPPORTS:
            plan = plan_for(machine, support, n, None)
            solve(plan, layout_batch(plan, np.linspace(machine.stroke.min, machine.stroke.max, points)),
                  backend="banded")

    def dense_run(n: int, points: int) -> None:
        for support in SUPPORTS:
            plan = plan_for(machine, support, n, None)
            solve(plan, layout_batch(plan, np.linspace(machine.stroke.min, machine.stroke.max, points)),
                  backend="dense")

    banded_run(REFINED_N, 4), banded_run(100, 4), banded_run(1000, 2), dense_run(REFINED_N, 4)  # warm-up
    per = 2 * strokes
    return {"refined_n": REFINED_N,
            "refined_s_per_config": time_it(lambda: banded_run(REFINED_N, strokes), repeats) / per,
            "dense_refined_s_per_config": time_it(lambda: dense_run(REFINED_N, strokes), repeats) / per,
            "n100_s_per_config": time_it(lambda: banded_run(100, strokes), repeats) / per,
            "n1000_s_per_config": time_it(lambda: banded_run(1000, n1000_strokes), repeats) / (2 * n1000_strokes)}


def floor_rows(machine, strokes: int, repeats: int, wanted: int = 16, basis: int = 54,
               n: int = REFINED_N, prefix: str = "floor") -> dict:
    """What the refined target cannot go below with LAPACK, on the very matrices the banded path
    solves at N = ``n`` (the mass-reduced A, stroke sweeps of both supports): the lowest ``wanted``
    eigenpairs (the modes below 1 kHz and the first above) by scipy's banded eigensolver
    (``eig_banded``, LAPACK dsbevx) and by the dense subset one (``eigh(subset_by_index)``,
    dsyevr), and the Rayleigh-Ritz step alone of a Krylov method (stacked eigh of ``basis`` x
    ``basis`` projected matrices): each per configuration."""
    from bs_pin.solvers import banded

    pairs = []
    for support in SUPPORTS:
        plan = plan_for(machine, support, n, None)
        batch = layout_batch(plan, np.linspace(machine.stroke.min, machine.stroke.max, strokes))
        d, b, _ = banded.band_blocks(plan, assemble(plan, batch))
        a = banded.band_to_dense(d, b)[:, :plan.nv, :plan.nv]
        width = 2 * plan.size - 1
        for m in a:
            lower = np.zeros((width + 1, plan.nv))  # LAPACK's lower band storage
            for k in range(width + 1):
                lower[k, :plan.nv - k] = np.diagonal(m, -k)
            pairs.append((m, lower))
    rng = np.random.default_rng(0)
    ritz = rng.standard_normal((len(pairs), basis, basis))
    ritz = ritz + np.swapaxes(ritz, 1, 2)

    def banded_run() -> None:
        for _, lower in pairs:
            scipy.linalg.eig_banded(lower, lower=True, select="i", select_range=(0, wanted - 1))

    def dense_run() -> None:
        for m, _ in pairs:
            scipy.linalg.eigh(m, subset_by_index=(0, wanted - 1), driver="evr")

    banded_run(), dense_run()  # warm-up
    return {f"{prefix}_banded_lapack_s_per_config": time_it(banded_run, repeats) / len(pairs),
            f"{prefix}_dense_subset_s_per_config": time_it(dense_run, repeats) / len(pairs),
            f"{prefix}_ritz_s_per_config": time_it(lambda: np.linalg.eigh(ritz), repeats) / len(pairs),
            f"{prefix}_wanted_modes": wanted, f"{prefix}_basis": basis}


def refined_scan(machine, ns: list[int], repeats: int, dense_max: int = 64) -> list[dict]:
    """Cost per configuration against N on the banded path and (N <= dense_max) the dense fast
    path, side by side: stroke sweeps of both supports, fewer strokes for larger N."""

    rows = []
    for n in ns:
        points = max(4, min(100, 4000 // n))
        strokes = np.linspace(machine.stroke.min, machine.stroke.max, points)
        # the study backend is cheap enough for more strokes: a batch's fixed costs (the layout of
        # 1,000 bodies, ~20 ms) would otherwise be a third of its time at N = 1000
        many = np.linspace(machine.stroke.min, machine.stroke.max, max(32, min(200, 16000 // n)))

        def run(backend: str, at: np.ndarray) -> float:
            """Seconds per configuration of stroke sweeps of both supports on ``backend``."""

            def both() -> None:
                for support in SUPPORTS:
                    plan = plan_for(machine, support, n, None)
                    solve(plan, layout_batch(plan, at), backend=backend)

            both()  # warm-up: the plan, and the study kernel's compilation
            return time_it(both, repeats) / (2 * len(at))

        row = {"segments": n, "nv": 6 * (n + 1), "configs": 2 * points,
               "banded_s_per_config": run("banded", strokes),
               "study_configs": 2 * len(many), "study_s_per_config": run("feed", many)}
        if n <= dense_max:
            row["dense_s_per_config"] = run("dense", strokes)
        rows.append(row)
    return rows


def plot_scan(rows: list[dict], path: str) -> None:
    """Cost per configuration against N, log-log, both paths."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.subplots()
    n = [r["segments"] for r in rows]
    ax.loglog(n, [1e3 * r["banded_s_per_config"] for r in rows], "o-", label="banded: 16 modes (block Lanczos, O(N))")
    ax.loglog(n, [1e3 * r["study_s_per_config"] for r in rows], "^-",
              label="study backend: static stiffness + feed mode (O(N))")
    dense = [r for r in rows if "dense_s_per_config" in r]
    ax.loglog([r["segments"] for r in dense], [1e3 * r["dense_s_per_config"] for r in dense], "s--",
              label="dense fast path (stacked eigh, O(N^3))")
    ax.set(xlabel="screw bodies N", ylabel="ms per configuration",
           title="Refined screw: cost of one configuration")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def pool_rows(machine, cases: str, repeats: int) -> list[dict]:
    """jobs=1 against jobs=2 for each N:n of ``cases`` (n configurations of the placement grid at
    s = 0.9 m, N screw bodies): min of ``repeats`` alternating runs [s]."""
    wp = machine.workpiece
    umax, vmax = workpiece_bounds(machine, wp.side)
    grid = [Workpiece(wp.mass, (float(u), float(v)), wp.side)
            for v in np.linspace(-vmax, vmax, 19) for u in np.linspace(-umax, umax, 25)]
    rows = []
    for case in cases.split(","):
        segments, n = (int(x) for x in case.split(":"))
        workpieces = (grid * (-(-n // len(grid))))[:n]
        plan_for(machine, "fixed-fixed", segments, wp.side)  # one process: its plan is built already
        times: dict[int, list[float]] = {1: [], 2: []}
        for _ in range(repeats):
            for jobs in (1, 2):
                times[jobs].append(time_it(lambda: sweep(machine, [0.9] * n, "fixed-fixed", workpieces,
                                                         segments, jobs=jobs), 1))
        step = task_size(n, 6 * (segments + 1), 2)
        rows.append({"segments": segments, "configs": n, "task_configs": step,
                     "jobs1_s": min(times[1]), "jobs2_s": min(times[2])})
    return rows


def uncertainty_row(machine, base_samples: int, repeats: int) -> dict:
    """An uncertainty run (nut.axial ±30 %, 23 stroke points, both supports; the Sobol' indices and
    bands included) against the fast path on as many configurations of the nominal machine in
    one sweep per support (its best case: ``uncertainty_fast_s_per_config``), and against the
    fast path called machine by machine (what a loop over the samples would cost), side by side."""
    from bs_pin.model.uncertainty import parse_spec, replace_fields
    from bs_pin.studies import uncertainty as unc

    strokes = tuple(np.linspace(machine.stroke.min, machine.stroke.max, 23))
    setup = unc.Setup((parse_spec("nut.axial", "±30 %", machine.nut.axial),), base_samples, 0, tuple(SUPPORTS),
                      strokes, 3)
    machines = [replace_fields(machine, {"nut.axial": v}) for v in unc.design(setup)[:, 0]]

    def uncertainty() -> None:
        unc.summarize(unc.run(machine, setup))

    def fast() -> None:  # the nominal machine, as many configurations in one sweep per support
        for support in SUPPORTS:
            sweep(machine, list(strokes) * setup.samples, support)

    def one_by_one() -> None:
        for m in machines[:64]:
            for support in SUPPORTS:
                sweep(m, list(strokes), support)

    uncertainty(), fast()
    configs = setup.samples * len(strokes) * len(SUPPORTS)
    u = time_it(uncertainty, repeats) / configs
    f = time_it(fast, repeats) / configs
    loop = time_it(one_by_one, 1) / (64 * len(strokes) * len(SUPPORTS))
    return {"configs": configs, "uncertainty_s_per_config": u, "uncertainty_fast_s_per_config": f,
            "uncertainty_over_fast": u / f, "machine_by_machine_s_per_config": loop}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strokes", type=int, default=1000)
    parser.add_argument("--grid", type=int, default=51)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="print one JSON object only")
    parser.add_argument("--segments-scan", metavar="N,N,...",
                        help="time per configuration vs the number of screw bodies (stroke sweep)")
    parser.add_argument("--refined-scan", metavar="N,N,...",
                        help="banded against dense fast path per configuration vs N (and --plot FILE.png)")
    parser.add_argument("--plot", metavar="FILE.png", help="with --refined-scan: the cost-vs-N plot")
    parser.add_argument("--uncertainty", type=int, metavar="N",
                        help="an uncertainty run of N base samples of nut.axial against the fast path on the "
                             "same configurations: uncertainty_s_per_config, uncertainty_fast_s_per_config")
    parser.add_argument("--pool", metavar="N:n,N:n,...",
                        help="wall time of n-configuration sweeps of N screw bodies on jobs=1 and jobs=2")
    args = parser.parse_args()
    machine = reference_machine()
    if args.refined_scan:
        rows = refined_scan(machine, [int(x) for x in args.refined_scan.split(",")], args.repeats)
        if args.plot:
            plot_scan(rows, args.plot)
        if args.json:
            print(json.dumps(rows))
            return 0
        print(f"{'N':>5} {'nv':>6} {'study [ms]':>11} {'banded [ms]':>12} {'dense [ms]':>11} {'dense/banded':>13}")
        for r in rows:
            d, b = r.get("dense_s_per_config"), r["banded_s_per_config"]
            dense_ms = f"{1e3 * d:.3f}" if d else "-"
            ratio = f"{d / b:.2f}" if d else "-"
            print(f"{r['segments']:>5} {r['nv']:>6} {1e3 * r['study_s_per_config']:>11.3f} {1e3 * b:>12.3f} "
                  f"{dense_ms:>11} {ratio:>13}")
        return 0
    if args.uncertainty:
        row = uncertainty_row(machine, args.uncertainty, args.repeats)
        if args.json:
            print(json.dumps(row))
        else:
            print(f"uncertainty run: {1e6 * row['uncertainty_s_per_config']:.1f} us a configuration; the fast path on "
                  f"the same configurations {1e6 * row['uncertainty_fast_s_per_config']:.1f} us; ratio "
                  f"{row['uncertainty_over_fast']:.2f} ({row['configs']} configurations)")
        return 0
    if args.pool:
        rows = pool_rows(machine, args.pool, args.repeats)
        if args.json:
            print(json.dumps(rows))
            return 0
        print(f"{'N':>4} {'configs':>8} {'task':>6} {'jobs=1 [s]':>11} {'jobs=2 [s]':>11} {'2 / 1':>6}")
        for r in rows:
            print(f"{r['segments']:>4} {r['configs']:>8} {str(r['task_configs'] or '-'):>6} {r['jobs1_s']:>11.3f} "
                  f"{r['jobs2_s']:>11.3f} {r['jobs2_s'] / r['jobs1_s']:>6.2f}")
        return 0
    if args.segments_scan:
        rows = []
        for n in (int(x) for x in args.segments_scan.split(",")):
            strokes = max(20, args.strokes // max(1, n // 3))
            configs = [(s, x, None) for s in SUPPORTS for x in np.linspace(0.2, 1.3, strokes)]
            rows.append(measure(machine, configs, max(1, args.repeats // 2), n, naive_sample=10 if n <= 30 else 3))
        if args.json:
            print(json.dumps(rows))
        else:
            print(f"{'N':>5} {'nv':>5} {'naive [ms]':>11} {'fast [ms]':>10} {'lapack [ms]':>12} {'naive/fast':>11} {'fast/lapack':>12}")
            for r in rows:
                print(f"{r['segments']:>5} {6 * (r['segments'] + 1):>5} {1e3 * r['naive_s_per_config']:>11.3f} "
                      f"{1e3 * r['fast_s_per_config']:>10.3f} {1e3 * r['lapack_s_per_config']:>12.3f} "
                      f"{r['naive_s_per_config'] / r['fast_s_per_config']:>11.1f} "
                      f"{r['fast_s_per_config'] / r['lapack_s_per_config']:>12.2f}")
        return 0
    configs = configurations(machine, args.strokes, args.grid)
    result = measure(machine, configs, args.repeats)
    result.update(study_rows(machine, configs, args.repeats))
    result.update(refined_rows(machine, max(8, args.strokes // 4), args.repeats))
    result.update(floor_rows(machine, max(8, args.strokes // 4), args.repeats))
    result.update(floor_rows(machine, 8, args.repeats, n=100, prefix="floor_n100"))
    fast = result["fast_s_per_config"]
    result.update(refined_over_fast=result["refined_s_per_config"] / fast,
                  n100_over_fast=result["n100_s_per_config"] / fast,
                  dense_refined_over_refined=result["dense_refined_s_per_config"] / result["refined_s_per_config"])
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"machine: {platform.processor() or platform.machine()}, python {sys.version.split()[0]}, "
          f"numpy {np.__version__}, scipy {scipy.__version__}")
    print(f"{result['configs']} configurations ({args.strokes}-point stroke sweep + {args.grid}x{args.grid} "
          f"placement map, both supports), median of {args.repeats}")
    for key in ("naive", "fast", "lapack"):
        print(f"  {key:<7} {1e6 * result[key + '_s_per_config']:10.1f} us per configuration")
    print(f"  naive/fast  = {result['naive_s_per_config'] / result['fast_s_per_config']:.1f}x")
    print(f"  fast/lapack = {result['fast_s_per_config'] / result['lapack_s_per_config']:.2f}x")
    print("refined screw (banded path, modes below 1 kHz and the feed mode, stroke sweeps):")
    print(f"  N = 33    {1e6 * result['refined_s_per_config']:10.1f} us per configuration "
          f"(refined/fast = {result['refined_over_fast']:.1f}; target <= 3)")
    print(f"  N = 33 on the dense fast path {1e6 * result['dense_refined_s_per_config']:10.1f} us "
          f"({result['dense_refined_over_refined']:.1f}x the banded path)")
    print(f"  N = 100   {1e6 * result['n100_s_per_config']:10.1f} us (n100/fast = {result['n100_over_fast']:.1f}; "
          "target <= 10)")
    print(f"  N = 1000  {1e3 * result['n1000_s_per_config']:10.1f} ms per configuration (target < 50 ms)")
    print(f"refined screw on the study backend ({result['study_kernel']} kernel; static stiffness and feed mode, "
          f"the same configurations; fast {1e6 * result['study_fast_s_per_config']:.1f} us beside them):")
    print(f"  N = 33    {1e6 * result['study_refined_s_per_config']:10.1f} us per configuration "
          f"(/ fast = {result['study_refined_over_fast']:.2f}; target <= 5)")
    print(f"  N = 100   {1e6 * result['study_n100_s_per_config']:10.1f} us per configuration "
          f"(/ fast = {result['study_n100_over_fast']:.2f}; target <= 10)")
    print(f"floors at N = 33 (the lowest {result['floor_wanted_modes']} eigenpairs of the same matrices), / fast:")
    for key, what in (("floor_banded_lapack", "LAPACK banded (eig_banded)"),
                      ("floor_dense_subset", "LAPACK dense subset (dsyevr)"),
                      ("floor_ritz", f"Rayleigh-Ritz alone ({result['floor_basis']}-vector basis)")):
        value = result[key + "_s_per_config"]
        print(f"  {what:<40} {1e6 * value:10.1f} us  ({value / fast:.1f}x fast)")
    print("  at N = 100: LAPACK banded "
          f"{1e3 * result['floor_n100_banded_lapack_s_per_config']:.2f} ms "
          f"({result['floor_n100_banded_lapack_s_per_config'] / fast:.0f}x fast), dense subset "
          f"{1e3 * result['floor_n100_dense_subset_s_per_config']:.2f} ms "
          f"({result['floor_n100_dense_subset_s_per_config'] / fast:.0f}x fast)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
