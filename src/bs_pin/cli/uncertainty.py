"""``bs-pin uncertainty``: bands, Sobol' indices, the findings' robustness and the probability of
requirements over the uncertain inputs of a machine, resumable, on a Dask cluster if asked."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BsPinError
from ..model.machine import SUPPORTS
from ..model.uncertainty import parse_assignment
from ..solvers.sweep import estimated_seconds
from . import options

DEFAULT_SAMPLES = 256
# Local Dask workers pay only for a long run (docs/performance.md, "Uncertainty runs"): starting
# two workers costs ~3 s on the 2-core reference machine, so --jobs N starts them only for a run
# estimated above DASK_MIN_SECONDS on one process, at SECONDS_PER_CONFIG a configuration.
DASK_MIN_SECONDS = 10.0
SECONDS_PER_CONFIG = 1.1e-4


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "uncertainty", help="how sure is the answer: bands, Sobol' indices, findings' robustness",
        description="Samples the uncertain inputs (the machine file's [uncertainty] table and --uncertain) "
                    "by a Saltelli design on scrambled Sobol' points, sweeps the stroke of every sample on "
                    "each mounting, and gives the p5/p50/p95 bands of the static stiffness and the feed "
                    "mode, the first and total Sobol' indices of their minima over the stroke, how often "
                    "the paper's findings 1-3 hold, and the probability of each --require.")
    options.add_machine(p)
    p.add_argument("--uncertain", action="append", default=[], metavar="FIELD=SPEC",
                   help='an uncertain input, e.g. "nut.axial=±20 %%" (uniform), "table.mass=±10 kg"; '
                        "repeatable; overrides the file's [uncertainty] entry of that field")
    p.add_argument("--samples", type=int, default=DEFAULT_SAMPLES, metavar="N",
                   help=f"base samples N (default {DEFAULT_SAMPLES}; a power of two): N (D + 2) evaluations "
                        "for D uncertain inputs")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the scrambled Sobol' points (default 0)")
    options.add_support(p, action="append", default=None,
                        text="a mounting to evaluate (repeatable; default fixed-fixed and fixed-floating, those the axis takes)")
    p.add_argument("--points", type=int, default=23, metavar="K", help="stroke points of each sweep (default 23)")
    options.add_segments(p)
    p.add_argument("--require", action="append", default=[], metavar="EXPR",
                   help='a requirement over the whole stroke, e.g. "static_axial_stiffness >= 200 N/um", '
                        '"feed_mode >= 120 Hz": its probability is given (repeatable)')
    p.add_argument("--findings", choices=("1-3", "all"), default="1-3",
                   help="which of the paper's findings are sampled: 1-3 (default, from the stroke sweeps) or "
                        "all (4-6 too: the paper's mass, placement and map studies run for every sample, "
                        "about 20 x the configurations; the count is printed)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="write uncertainty.json, the bands (CSV) and figures there; finished chunks are kept "
                        "as they finish, and the same command again resumes")
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=int, default=1, metavar="N",
                       help="local Dask workers (default 1: this process)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from ..model.machine import uncertain_inputs
    from ..studies import paper
    from ..studies import uncertainty as unc

    options.check_option_count(args.samples, "--samples", 2)
    options.check_option_count(args.points, "--points", 3)
    if args.jobs < 1:
        raise BsPinError(f"--jobs = {args.jobs}: must be a positive integer")
    if isinstance(args.segments, str):
        raise BsPinError("--segments = auto: give a number of screw bodies for an uncertainty run (3: the paper's)")
    requirements = [unc.parse_requirement(r) for r in args.require]
    table = options.machine_table(args)
    machine = options.machine_from_args(args)
    given = dict(parse_assignment(text) for text in args.uncertain)
    chosen = {d.field: d for d in machine.uncertainty}
    grouped = {f for d in machine.uncertainty for f in getattr(d, "fields", ())}
    for field in given:
        if field in grouped:
            raise BsPinError(f"--uncertain {field}: is in the machine file's correlated group; change the "
                             "group there")
    chosen.update({d.field: d for d in uncertain_inputs(machine, table, given)})
    distributions = list(chosen.values())
    if not distributions:
        raise BsPinError("no uncertain input: give --uncertain FIELD=SPEC (e.g. \"nut.axial=±20 %\") or an "
                         "[uncertainty] table in the machine file")
    # default: the paper's mountings the machine can take (fixed-floating alone on a radial-only far bearing)
    supports = tuple(dict.fromkeys(args.support)) if args.support else machine.paper_mountings
    strokes = tuple(float(s) for s in paper.even_points(machine.stroke.min, machine.stroke.max, args.points))
    studies = paper.count_configurations(23, 31, paper.study_plan(machine)) if args.findings == "all" else 0
    if studies and len(machine.paper_mountings) < len(SUPPORTS):
        raise BsPinError(f"--findings all: the findings compare the paper's two mountings, and {paper.NOT_FIXED_FIXED}")
    if studies and not {"fixed-fixed", "fixed-floating"} <= set(supports):
        raise BsPinError("--findings all: the findings compare the paper's two mountings; give both --support "
                         "fixed-fixed and --support fixed-floating, or none")
    setup = unc.Setup(tuple(distributions), args.samples, args.seed, supports, strokes, int(args.segments),
                      findings_per_sample=studies)
    if args.samples & (args.samples - 1):
        print(f"note: --samples {args.samples} is not a power of two: the Sobol' points lose their balance "
              "(use 256, 512, 1024, ...)", file=sys.stderr)
    out = Path(args.out) if args.out else None
    done = _resume(out, setup, machine) if out else {}
    if out:
        _start(out, setup, machine)
    if not args.json:
        print(f"{len(distributions)} uncertain input(s), {args.samples} base samples: {setup.samples} evaluations "
              f"x {len(strokes)} points x {len(supports)} mountings = "
              f"{setup.samples * len(strokes) * len(supports)} configurations"
              + (f", and findings 4-6: {studies} configurations of the paper's studies per sample, "
                 f"{setup.samples * studies} in all" if studies else "")
              + (f" ({sum(len(c['static']) for c in done.values())} done before)" if done else ""),
              file=sys.stderr)
    bar, _ = options.progress_bar(setup.samples, "uncertainty", unit="sample")
    start = time.perf_counter()
    # a refined screw on the study backend: its cost a + b nv against the three-block screw's
    seconds = setup.configurations * SECONDS_PER_CONFIG * (estimated_seconds(6 * (setup.segments + 1), modes=False)
                                                           / estimated_seconds(24, modes=False))
    local = args.jobs > 1 and not args.scheduler and seconds < DASK_MIN_SECONDS
    if local and not args.json:
        print(f"note: about {seconds:.0f} s of work: solved in this process (local "
              f"workers pay from about {DASK_MIN_SECONDS:g} s)", file=sys.stderr)
    with bar, _Workers(args, local) as mapper:
        result = unc.run(machine, setup, table, requirements, done,
                         on_chunk=(lambda i, arrays: _keep_chunk(out, i, arrays)) if out else None,
                         mapper=mapper, progress=bar.update)
    data = {**unc.summarize(result), "seconds": time.perf_counter() - start,
            "provenance": options.provenance(args, setup.segments)}
    if out:
        _write_outputs(out, result, data)
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(text_summary(data))
        if out:
            print(f"wrote {out / 'uncertainty.json'}, bands.csv, bands.png and sobol.png")
    return 0


class _Workers:
    """This process (default), local Dask workers (--jobs N > 1) or a scheduler (--scheduler)."""

    def __init__(self, args: argparse.Namespace, local: bool = False) -> None:
        self.args, self.local, self.client, self.cluster = args, local, None, None

    def __enter__(self):
        from ..studies.uncertainty import dask_mapper

        if self.args.scheduler:
            from distributed import Client

            try:
                self.client = Client(self.args.scheduler, timeout="10s")
            except (OSError, TimeoutError) as err:
                raise BsPinError(f"--scheduler = {self.args.scheduler!r}: no Dask scheduler answers there "
                                 f"({err})") from None
        elif self.args.jobs > 1 and not self.local:
            from distributed import Client, LocalCluster

            self.cluster = LocalCluster(n_workers=self.args.jobs, threads_per_worker=1, processes=True,
                                        dashboard_address=None, env={"OPENBLAS_NUM_THREADS": "1",
                                                                     "OMP_NUM_THREADS": "1"})
            self.client = Client(self.cluster)
        return dask_mapper(self.client) if self.client is not None else None

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _resume(out: Path, setup, machine) -> dict[int, dict[str, np.ndarray]]:
    """The chunks an earlier run of the same setup left in ``out``; a different setup is refused,
    naming what changed."""
    manifest = out / "chunks" / "setup.json"
    fingerprint = json.loads(json.dumps(setup.fingerprint(machine)))
    if not manifest.exists():
        return {}
    before = json.loads(manifest.read_text(encoding="utf-8"))
    changed = [k for k in fingerprint if before.get(k) != fingerprint[k]]
    if changed:
        raise BsPinError(f"--out = {str(out)!r} holds chunks of another run (its {', '.join(changed)} differ): "
                         "give another --out, or delete its chunks folder to start again")
    done = {}
    for path in sorted((out / "chunks").glob("chunk-*.npz")):
        with np.load(path) as data:
            done[int(path.stem.split("-")[1])] = {key: data[key] for key in data.files}
    return done


def _keep_chunk(out: Path, index: int, arrays: dict[str, np.ndarray]) -> None:
    """A finished chunk, written at once and atomically (a resumed run reads it)."""
    import io

    from ..report.files import atomic_write_bytes

    folder = out / "chunks"
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    atomic_write_bytes(folder / f"chunk-{index:05d}.npz", buffer.getvalue())


def _start(out: Path, setup, machine) -> None:
    """The chunks folder and the setup a resumed run must share (written before any chunk)."""
    from ..report.files import atomic_write_text, check_folder_output

    check_folder_output(out, "--out", force=True)
    (out / "chunks").mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "chunks" / "setup.json", json.dumps(setup.fingerprint(machine), indent=1))


def _write_outputs(out: Path, result, data: dict) -> None:
    from ..report import plots
    from ..report.files import atomic_write_text, save_figure, write_csv

    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "uncertainty.json", json.dumps(data, indent=2))
    rows = []
    for support, d in data["supports"].items():
        for i, s in enumerate(d["stroke_m"]):
            rows.append([support, s] + [d[k][q][i] for k in ("static_axial_stiffness_n_per_m", "feed_mode_hz")
                                        for q in ("nominal", "p5", "p50", "p95")])
    write_csv(out / "bands.csv", ["support", "stroke_m"] + [f"{k}_{q}" for k in ("static_axial_stiffness_n_per_m",
                                                                                  "feed_mode_hz")
                                                             for q in ("nominal", "p5", "p50", "p95")], rows)
    save_figure(plots.uncertainty_bands_figure(data), out / "bands.png")
    save_figure(plots.sobol_figure(data), out / "sobol.png")


def text_summary(data: dict) -> str:
    from ..report.text import MICRO

    lines = [f"{data['samples']} samples ({data['base_samples']} base, seed {data['seed']}), "
             f"{data['configurations']} configurations in {data['seconds']:.1f} s", ""]
    for support, d in data["supports"].items():
        k, f = d["min_static_axial_stiffness_n_per_m"], d["min_feed_mode_hz"]
        lines.append(f"{support}: minimum over the stroke (nominal; p5 .. p95)")
        lines.append(f"  static stiffness {k['nominal'] / MICRO:.1f} N/um; {k['p5'] / MICRO:.1f} .. {k['p95'] / MICRO:.1f}")
        lines.append(f"  feed mode        {f['nominal']:.1f} Hz; {f['p5']:.1f} .. {f['p95']:.1f}")
        for key, label in (("min_static_axial_stiffness_n_per_m", "static stiffness"), ("min_feed_mode_hz", "feed mode")):
            s = d["sobol"][key]
            ranked = sorted(s["ST"], key=lambda n: -s["ST"][n])
            lines.append(f"  what matters for the {label} (total index S_T ± 95 %): "
                         + ", ".join(f"{n} {s['ST'][n]:.2f} ± {s['ST_conf'][n]:.2f}" for n in ranked))
        for r in d["requirements"]:
            lines.append(f"  P({r['requirement']}) = {r['probability']:.3f}" + ("" if r["nominal"] else " (the nominal machine fails it)"))
        lines.append("")
    for f in data["findings"]:
        lines.append(f"finding {f['id']} holds in {100 * f['holds_fraction']:.1f} % of the samples"
                     + ("" if f["holds_nominal"] else " (not at the nominal machine)"))
    for r in data["requirements"]:
        lines.append(f"P({r['requirement']} on every mounting) = {r['probability_every_mounting']:.3f}")
    return "\n".join(lines).rstrip()
