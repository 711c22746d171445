r"""How sure is the answer: bands, Sobol' indices and the robustness of the paper's findings over
the uncertain inputs of a machine (docs/uncertainty.md).

A run is a Saltelli design (SALib) on scrambled Sobol' points: for N base samples and D
uncertain inputs, N (D + 2) machines, each swept over the stroke on every mounting asked, on the
fast path. The machines share their bodies and springs, so every support has one sweep plan and
a chunk of samples is one stacked batch (:func:`bs_pin.model.layout.stack_batches`). Every
sample is a draw from the joint distribution, so the bands (p5, p50, p95) take all of them; the
first-order and total indices of the minimum static stiffness and the minimum feed mode over
the stroke come from SALib's estimator (Jansen for S_T, Saltelli 2010 for S_1) with bootstrap
95 % intervals.

Chunks are pure functions of (machine, design rows): they can run in any order, on any worker,
again after a worker died, and give the same numbers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import ArgumentError, ConfigError
from ..model.layout import stack_batches
from ..model.machine import Machine, check_consistency, machine_from_dict, resolved_values
from ..model.uncertainty import Distribution, JointLognormal, columns, replace_fields, sample_values
from ..model.units import UnitError, parse_quantity
from ..studies.findings import everywhere_greater, has_interior_minimum, strictly_decreasing

QUANTILES = (5.0, 50.0, 95.0)
CHUNK_SAMPLES = 256  # samples per chunk: a task of Dask, a file of a resumable run
OBSERVABLES = {"static_axial_stiffness": ("static", "N/m"), "feed_mode": ("feed", "Hz")}
REQUIREMENT = re.compile(r"^\s*([a-z_]+)\s*(>=|<=|>|<)\s*(.+?)\s*$")


@dataclass(frozen=True)
class Setup:
    """What a run computes: the uncertain inputs, the design (``base_samples`` N, ``seed``),
    the mountings and stroke points of every evaluation, the screw bodies."""

    distributions: tuple[Distribution | JointLognormal, ...]
    base_samples: int
    seed: int
    supports: tuple[str, ...]
    strokes_m: tuple[float, ...]
    segments: int = 3
    chunk: int = CHUNK_SAMPLES  # samples per chunk
    # configurations of one sample's paper studies for findings 4-6 (paper.count_configurations of
    # the machine's study plan; 0: findings 1-3 only, decided on the stroke sweeps)
    findings_per_sample: int = 0

    @property
    def names(self) -> list[str]:
        """The sampled fields, one column of the design each."""
        return columns(self.distributions)

    @property
    def groups(self) -> list[str]:
        """What the indices are reported for: each independent input, each correlated group."""
        return [d.field for d in self.distributions]

    @property
    def samples(self) -> int:
        """N (G + 2): the Saltelli design of first and total indices of G inputs or groups."""
        return self.base_samples * (len(self.distributions) + 2)

    @property
    def configurations(self) -> int:
        """Evaluations x stroke points x mountings: the configurations a run solves (and, with
        findings 4-6, the paper's studies of every sample: ``findings_per_sample`` each)."""
        return self.samples * (len(self.strokes_m) * len(self.supports) + self.findings_per_sample)

    @property
    def all_findings(self) -> bool:
        """Findings 4-6 too: the paper's studies of every sample."""
        return self.findings_per_sample > 0

    @property
    def chunks(self) -> int:
        return -(-self.samples // self.chunk)

    def fingerprint(self, machine: Machine) -> dict[str, Any]:
        """What a resumed run must share with the one it resumes, by name."""
        return {"machine": {k: v for k, v in sorted(resolved_values(machine).items())},
                "parameters": {d.field: d.describe() for d in self.distributions},
                "seed": self.seed, "base_samples": self.base_samples, "supports": list(self.supports),
                "strokes_m": list(self.strokes_m), "segments": self.segments, "chunk": self.chunk,
                "findings_per_sample": self.findings_per_sample}


def problem(setup: Setup) -> dict[str, Any]:
    """SALib's problem on the unit cube (each input mapped through its own distribution); a
    correlated group's columns move together in the design (SALib's groups), so its indices
    are the group's."""
    names = setup.names
    out: dict[str, Any] = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    if len(names) != len(setup.distributions):
        out["groups"] = [d.field for d in setup.distributions
                         for _ in (d.fields if isinstance(d, JointLognormal) else (d.field,))]
    return out


def design(setup: Setup) -> np.ndarray:
    """(N (G + 2), columns) SI values of the Saltelli design: scrambled Sobol' points (SALib),
    each column through its input's inverse distribution function, a correlated group's
    columns jointly (the Cholesky factor of its covariance)."""
    import warnings

    from SALib.sample import sobol

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # N not a power of two: said where the run is printed
        unit = sobol.sample(problem(setup), setup.base_samples, calc_second_order=False, scramble=True,
                            seed=setup.seed)
    return sample_values(setup.distributions, unit)


def machine_sampler(machine: Machine, fields: Sequence[str],
                    raw: Mapping[str, Any] | None = None) -> Callable[[Mapping[str, float]], Machine]:
    """The machine of one sample's values: resolved fields replaced directly; a catalogue input
    (``nut.preload``, ...) replaced in the machine file's table ``raw`` and resolved again, so
    every value derived from it follows.

    Raises:
        ConfigError: a field that is no numeric field of this machine.
    """
    resolved = resolved_values(machine)
    catalogue = [f for f in fields if f not in resolved]
    for f in fields:
        if f in resolved and not isinstance(resolved[f], (int, float)):
            raise ConfigError(f"uncertainty.{f}", resolved[f], "is not a number: only numeric fields can be uncertain")
    if catalogue:
        if raw is None:
            raise ConfigError(f"uncertainty.{catalogue[0]}", None, "is no resolved field of the machine "
                              "(a catalogue input needs the machine file)")
        for f in catalogue:
            section, _, key = f.partition(".")
            if not isinstance(raw.get(section), Mapping) or key not in raw[section]:
                raise ConfigError(f"uncertainty.{f}", None, "is not a numeric field of this machine "
                                  "(e.g. nut.axial, table.mass, bearing.tilt, nut.preload where the file gives it)")

        def rebuild(values: Mapping[str, float]) -> Machine:
            # the sample's own file, without the [uncertainty] it was drawn from
            table = {s: (dict(v) if isinstance(v, Mapping) else v) for s, v in raw.items() if s != "uncertainty"}
            for f, value in values.items():
                section, _, key = f.partition(".")
                table[section][key] = float(value)
            return machine_from_dict(table, plausibility="off")

        return rebuild

    def replaced(values: Mapping[str, float]) -> Machine:
        m = replace_fields(machine, values)
        check_consistency(m)
        return m

    return replaced


@dataclass(frozen=True)
class ChunkTask:
    """One chunk of samples: everything a worker needs (picklable)."""

    machine: Machine
    raw: Mapping[str, Any] | None
    setup: Setup
    index: int
    values: np.ndarray  # (m, D) SI


def evaluate_chunk(task: ChunkTask) -> dict[str, np.ndarray]:
    """Static stiffness [N/m] and feed mode [Hz] (m, supports, points) of a chunk's samples: one
    stacked batch per support on the nominal machine's sweep plan (the samples share its bodies
    and springs); a sample whose lead differs from it (a structural value of the plan) gets its own."""
    from ..solvers.plan import layout_batch, plan_for
    from ..solvers.sweep import solve

    setup = task.setup
    rebuild = machine_sampler(task.machine, setup.names, task.raw)
    machines = [rebuild(dict(zip(setup.names, row))) for row in task.values]
    m, p = len(machines), len(setup.strokes_m)
    static = np.empty((m, len(setup.supports), p))
    feed = np.empty_like(static)
    for j, support in enumerate(setup.supports):
        plan = plan_for(task.machine, support, setup.segments, None)
        batches = [layout_batch(plan, setup.strokes_m, machine=one) for one in machines]
        try:
            result = solve(plan, stack_batches(batches), modes=False)
            static[:, j] = result.static_axial_stiffness_n_per_m.reshape(m, p)
            feed[:, j] = result.feed_mode_hz.reshape(m, p)
        except ArgumentError:  # other leads: one plan per sample
            for i, one in enumerate(machines):
                own = plan_for(one, support, setup.segments, None)
                r = solve(own, layout_batch(own, setup.strokes_m), modes=False)
                static[i, j], feed[i, j] = r.static_axial_stiffness_n_per_m, r.feed_mode_hz
    out = {"static": static, "feed": feed}
    if setup.all_findings:
        out["findings"] = np.array([paper_findings(one, setup.segments) for one in machines], dtype=float)
    return out


FINDINGS_STUDIED = (4, 5, 6)  # the findings --findings all adds: decided on every sample's paper studies


def paper_findings(machine: Machine, segments: int = 3) -> list[bool]:
    """Findings 4-6 of ``machine`` decided as the report decides them (studies.findings), on the
    paper's studies of that machine (its own study plan)."""
    from .findings import decide_findings
    from .paper import StudyOptions, run_paper_studies

    decided = decide_findings(run_paper_studies(machine, how=StudyOptions(segments=segments)), machine.table.nut_offset)
    return [bool(f["holds"]) for f in decided if f["id"] in FINDINGS_STUDIED]


def tasks(machine: Machine, raw: Mapping[str, Any] | None, setup: Setup, values: np.ndarray) -> list[ChunkTask]:
    return [ChunkTask(machine, raw, setup, i, values[i * setup.chunk:(i + 1) * setup.chunk])
            for i in range(setup.chunks)]


# ------------------------------------------------------------------ requirements
@dataclass(frozen=True)
class Requirement:
    """``observable op value`` over the whole stroke, e.g. static_axial_stiffness >= 200 N/um."""

    text: str
    observable: str  # "static" or "feed"
    op: str
    value: float  # SI

    def holds(self, y: np.ndarray) -> np.ndarray:
        """Per sample (rows of y, stroke points along the last axis): does it hold everywhere?"""
        worst = y.min(axis=-1) if self.op in (">=", ">") else y.max(axis=-1)
        return {">=": worst >= self.value, ">": worst > self.value, "<=": worst <= self.value,
                "<": worst < self.value}[self.op]


def parse_requirement(text: str) -> Requirement:
    found = REQUIREMENT.match(text)
    names = ", ".join(OBSERVABLES)
    if not found or found.group(1) not in OBSERVABLES:
        raise ArgumentError(f"requirement = {text!r}: must be 'OBSERVABLE OP VALUE UNIT' with OBSERVABLE one of "
                            f"{names} and OP one of >=, >, <=, < (e.g. \"feed_mode >= 120 Hz\")",
                            "requirement", text, f"OBSERVABLE OP VALUE, OBSERVABLE one of {names}")
    name, op, quantity = found.groups()
    kind, unit = OBSERVABLES[name]
    try:
        value = parse_quantity(quantity, unit)
    except UnitError as err:
        raise ArgumentError(f"requirement = {text!r}: {quantity!r} {err}", "requirement", text, unit) from None
    if value is None:
        raise ArgumentError(f"requirement = {text!r}: {quantity!r} must be a quantity with its unit "
                            f"(e.g. \"200 N/um\", \"120 Hz\")", "requirement", text, f"a quantity in {unit}")
    return Requirement(text, kind, op, value)


# ------------------------------------------------------------------ the summary
@dataclass(frozen=True)
class Result:
    """A run's numbers: the nominal curves, every sample's curves, and what they say."""

    setup: Setup
    nominal: dict[str, np.ndarray]  # "static", "feed": (supports, points)
    samples: dict[str, np.ndarray]  # "static", "feed": (M, supports, points)
    requirements: tuple[Requirement, ...] = ()
    sobol: dict = field(default_factory=dict)

    def band(self, kind: str, support: int) -> dict[str, list[float]]:
        y = self.samples[kind][:, support]
        q = np.percentile(y, QUANTILES, axis=0)
        return {"nominal": self.nominal[kind][support].tolist(), "p5": q[0].tolist(), "p50": q[1].tolist(),
                "p95": q[2].tolist()}

    def band_of_minimum(self, kind: str, support: int) -> dict[str, float]:
        y = self.samples[kind][:, support].min(axis=1)
        q = np.percentile(y, QUANTILES)
        return {"nominal": float(self.nominal[kind][support].min()), "p5": float(q[0]), "p50": float(q[1]),
                "p95": float(q[2])}


def sobol_indices(setup: Setup, y: np.ndarray) -> dict[str, dict[str, float]]:
    """First-order and total indices of y (M,) with bootstrap 95 % intervals (SALib)."""
    from SALib.analyze import sobol

    if np.ptp(y) == 0.0:  # an output no input moves: every index is 0
        zero = {n: 0.0 for n in setup.groups}
        return {"S1": zero, "ST": dict(zero), "S1_conf": dict(zero), "ST_conf": dict(zero)}
    out = sobol.analyze(problem(setup), np.asarray(y, dtype=float), calc_second_order=False, conf_level=0.95,
                        num_resamples=200, print_to_console=False,
                        seed=setup.seed + 1)  # SALib reads a seed of 0 as "none" (the global RNG)
    return {key: {n: float(v) for n, v in zip(setup.groups, out[key])} for key in ("S1", "ST", "S1_conf", "ST_conf")}


def findings_robustness(result: Result) -> list[dict[str, Any]]:
    """Findings 1-3 (decided on the stroke sweeps of the paper mountings) per sample: the
    fraction of samples in which each holds, and at the nominal machine; each of them only where
    the run has its mountings (1: fixed-fixed, 2: fixed-floating, 3: both)."""
    s = result.setup.supports
    ff = s.index("fixed-fixed") if "fixed-fixed" in s else None
    fl = s.index("fixed-floating") if "fixed-floating" in s else None
    decided = [i for i, needs in ((1, (ff,)), (2, (fl,)), (3, (ff, fl))) if None not in needs]
    k, f = result.samples["static"], result.samples["feed"]
    rule = {1: lambda static, feed: has_interior_minimum(static[ff]) and has_interior_minimum(feed[ff]),
            2: lambda static, feed: strictly_decreasing(static[fl]) and strictly_decreasing(feed[fl]),
            3: lambda static, feed: everywhere_greater(static[ff], static[fl]) and everywhere_greater(feed[ff], feed[fl])}

    def rules(static: np.ndarray, feed: np.ndarray) -> list[bool]:
        return [rule[i](static, feed) for i in decided]

    held = np.array([rules(k[i], f[i]) for i in range(len(k))]).reshape(len(k), len(decided))
    nominal = rules(result.nominal["static"], result.nominal["feed"])
    out = [{"id": fid, "holds_fraction": float(held[:, i].mean()), "holds_nominal": bool(nominal[i])}
           for i, fid in enumerate(decided)]
    if "findings" in result.samples:  # --findings all: 4-6 from every sample's paper studies
        more = result.samples["findings"]
        out += [{"id": fid, "holds_fraction": float(more[:, i].mean()), "holds_nominal": bool(result.nominal["findings"][i])}
                for i, fid in enumerate(FINDINGS_STUDIED)]
    return out


def summarize(result: Result) -> dict[str, Any]:
    """The JSON of a run (docs/uncertainty.md): every key the issue names but provenance and seconds."""
    setup = result.setup
    supports = {}
    for j, support in enumerate(setup.supports):
        minima = {"min_static_axial_stiffness_n_per_m": result.samples["static"][:, j].min(axis=1),
                  "min_feed_mode_hz": result.samples["feed"][:, j].min(axis=1)}
        supports[support] = {
            "stroke_m": list(setup.strokes_m),
            "static_axial_stiffness_n_per_m": result.band("static", j),
            "feed_mode_hz": result.band("feed", j),
            "min_static_axial_stiffness_n_per_m": result.band_of_minimum("static", j),
            "min_feed_mode_hz": result.band_of_minimum("feed", j),
            "sobol": {key: sobol_indices(setup, y) for key, y in minima.items()},
            "requirements": [{"requirement": r.text,
                              "probability": float(r.holds(result.samples[r.observable][:, j]).mean()),
                              "nominal": bool(r.holds(result.nominal[r.observable][j][None])[0])}
                             for r in result.requirements],
        }
    requirements = [{"requirement": r.text, "probability_every_mounting": float(np.mean(
        np.all([r.holds(result.samples[r.observable][:, j]) for j in range(len(setup.supports))], axis=0)))}
        for r in result.requirements]
    return {"samples": setup.samples, "base_samples": setup.base_samples, "seed": setup.seed,
            "configurations": setup.configurations,
            "segments": setup.segments,
            "parameters": {d.field: d.describe() for d in setup.distributions},
            "supports": supports, "findings": findings_robustness(result), "requirements": requirements}


def dask_mapper(client) -> Callable[[Callable, list], Any]:
    """A mapper running each chunk as a task of a Dask cluster (``distributed.Client``), yielding
    (index, arrays) as they finish; a task whose worker died runs again elsewhere."""
    def mapper(fn: Callable, items: list):
        from distributed import as_completed

        futures = {client.submit(fn, item, pure=False, retries=2): item.index for item in items}
        for future in as_completed(futures):
            yield futures[future], future.result()

    return mapper


def nominal_curves(machine: Machine, setup: Setup) -> dict[str, np.ndarray]:
    """The nominal machine's static stiffness and feed mode (supports, points)."""
    from ..solvers.sweep import sweep

    static, feed = [], []
    for support in setup.supports:
        r = sweep(machine, list(setup.strokes_m), support, segments=setup.segments, modes=False)
        static.append(r.static_axial_stiffness_n_per_m), feed.append(r.feed_mode_hz)
    out = {"static": np.array(static), "feed": np.array(feed)}
    if setup.all_findings:
        out["findings"] = np.array(paper_findings(machine, setup.segments), dtype=float)
    return out


def run(machine: Machine, setup: Setup, raw: Mapping[str, Any] | None = None,
        requirements: Sequence[Requirement] = (), done: Mapping[int, dict[str, np.ndarray]] | None = None,
        on_chunk: Callable[[int, dict[str, np.ndarray]], None] | None = None,
        mapper: Callable[[Callable, list], Any] | None = None,
        progress: Callable[[int], None] | None = None) -> Result:
    """Every chunk not in ``done`` evaluated (by ``mapper``, default this process, yielding
    (index, arrays) as chunks finish in any order), ``on_chunk`` called with each as it
    finishes (a face writes it), ``progress`` with its number of samples; then the summary's
    inputs, chunks in index order whatever order they came in."""
    every = tasks(machine, raw, setup, design(setup))
    chunks: dict[int, dict[str, np.ndarray]] = dict(done or {})
    todo = [t for t in every if t.index not in chunks]
    if progress is not None:
        progress(sum(len(t.values) for t in every if t.index in chunks))
    if mapper is None:
        def mapper(fn, items):  # noqa: E306 - one process: in order
            return ((item.index, fn(item)) for item in items)
    for index, arrays in mapper(evaluate_chunk, todo):
        chunks[index] = arrays
        if on_chunk is not None:
            on_chunk(index, arrays)
        if progress is not None:
            progress(len(arrays["static"]))
    ordered = [chunks[i] for i in range(setup.chunks)]
    samples = {k: np.concatenate([c[k] for c in ordered]) for k in ordered[0]}
    return Result(setup, nominal_curves(machine, setup), samples, tuple(requirements))
