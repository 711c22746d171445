"""Uncertainty: the specs, the estimator (analytic and quadrature references), the batched
evaluation against the plain path, Dask workers and resumed runs giving the one-process numbers."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from bs_pin.cli.main import main
from bs_pin.errors import ConfigError
from bs_pin.model.layout import build_layout
from bs_pin.model.machine import reference_machine
from bs_pin.model.uncertainty import Distribution, parse_assignment, parse_spec, replace_fields
from bs_pin.solvers.analysis import analyse
from bs_pin.studies import uncertainty as unc

NUT = 7.5e8  # the reference nut's axial stiffness [N/m]


# ------------------------------------------------------------------ specs
@pytest.mark.parametrize("spec, kind, params", [
    ("±20 %", "uniform", (0.8 * NUT, 1.2 * NUT)),
    ("+-20%", "uniform", (0.8 * NUT, 1.2 * NUT)),
    ("±150 N/um", "uniform", (NUT - 1.5e8, NUT + 1.5e8)),
    ({"distribution": "uniform", "min": "600 N/um", "max": 9e8}, "uniform", (6e8, 9e8)),
    ({"distribution": "normal", "sd": "50 N/um"}, "normal", (NUT, 5e7)),
    ({"distribution": "triangular", "min": "600 N/um", "max": "900 N/um"}, "triangular", (6e8, NUT, 9e8)),
    ({"distribution": "lognormal", "sd_factor": 1.2}, "lognormal", (math.log(NUT), math.log(1.2))),
])
def test_a_spec_is_a_distribution_in_si(spec, kind: str, params: tuple) -> None:
    d = parse_spec("nut.axial", spec, NUT)
    assert d.kind == kind and d.nominal == NUT
    np.testing.assert_allclose(d.params, params, rtol=1e-12)


def test_a_lognormal_by_mean_and_sd_has_that_mean_and_sd() -> None:
    d = parse_spec("nut.axial", {"distribution": "lognormal", "mean": NUT, "sd": 0.2 * NUT}, NUT)
    x = d.ppf((np.arange(200_000) + 0.5) / 200_000)
    assert x.mean() == pytest.approx(NUT, rel=1e-3) and x.std() == pytest.approx(0.2 * NUT, rel=1e-2)


@pytest.mark.parametrize("spec, message", [
    ({"distribution": "normal", "sd": "300 N/um"}, "a normal with mean - 4 sd <= 0"),
    ("±120 %", "its lower end must be > 0"),
    ("20 %", 'must be "±X %", "±X <unit>" or a table'),
    ({"distribution": "beta"}, "uncertainty.nut.axial.distribution = 'beta': must be one of 'uniform', 'normal'"),
    ({"distribution": "normal", "sd": "50 N/um", "width": 1}, "is not a parameter of a normal distribution"),
    ("±5 kg", "the half-width is a mass, not a stiffness [N/m]"),
])
def test_a_bad_or_non_physical_spec_is_refused_naming_the_field(spec, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_spec("nut.axial", spec, NUT)
    assert message in str(info.value)
    if "normal with" in message:
        assert "use a lognormal" in str(info.value)


def test_an_assignment_and_a_replaced_machine() -> None:
    assert parse_assignment("nut.axial=±20 %") == ("nut.axial", "±20 %")
    with pytest.raises(ConfigError):
        parse_assignment("nut.axial")
    # the machine file's table, inline on the command line, is the same distribution
    field, spec = parse_assignment('table.mass={ distribution = "lognormal", sd_factor = 1.3 }')
    assert (field, spec) == ("table.mass", {"distribution": "lognormal", "sd_factor": 1.3})
    assert parse_spec(field, spec, 300.0).describe() == parse_spec(field, {"distribution": "lognormal",
                                                                           "sd_factor": 1.3}, 300.0).describe()
    with pytest.raises(ConfigError, match="not a TOML inline table"):
        parse_assignment("table.mass={ distribution = lognormal }")
    m = reference_machine()
    other = replace_fields(m, {"nut.axial": 5e8, "table.size[1]": 0.7})
    assert other.nut.axial == 5e8 and other.table.size == (m.table.size[0], 0.7, m.table.size[2])
    assert other.bearing is m.bearing


# ------------------------------------------------------------------ the estimator
def setup_of(*dists: Distribution, n: int = 256, supports=("fixed-fixed", "fixed-floating"), points: int = 9,
             chunk: int = unc.CHUNK_SAMPLES) -> unc.Setup:
    m = reference_machine()
    strokes = tuple(np.linspace(m.stroke.min, m.stroke.max, points))
    return unc.Setup(tuple(dists), n, 7, tuple(supports), strokes, 3, chunk)


def test_the_ishigami_function_through_the_estimator_has_its_analytic_indices() -> None:
    """Ishigami (a = 7, b = 0.1) on U(-pi, pi)^3: S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424,
    0.2437), through the very design and index code of a run."""
    from SALib.test_functions import Ishigami

    dists = [Distribution(f"x{i}", "uniform", (-math.pi, math.pi), 0.0, "") for i in range(3)]
    setup = setup_of(*dists, n=4096)
    s = unc.sobol_indices(setup, Ishigami.evaluate(unc.design(setup)))
    np.testing.assert_allclose([s["S1"][f"x{i}"] for i in range(3)], [0.3139, 0.4424, 0.0], atol=0.03)
    np.testing.assert_allclose([s["ST"][f"x{i}"] for i in range(3)], [0.5576, 0.4424, 0.2437], atol=0.03)
    assert all(0.0 < s["ST_conf"][f"x{i}"] < 0.05 for i in range(3))


def test_the_design_is_quasi_random_and_reproducible() -> None:
    d = Distribution("nut.axial", "uniform", (1.0, 2.0), 1.5, "")
    setup = setup_of(d, n=64)
    a, b = unc.design(setup), unc.design(setup)
    assert a.shape == (64 * 3, 1) and np.array_equal(a, b)
    assert np.all((a > 1.0) & (a < 2.0))
    other = unc.design(dataclasses.replace(setup, seed=8))
    assert not np.array_equal(a, other)


def quantile_model(m, fraction: float, support: str, strokes) -> float:
    """The model's minimum static stiffness with the nut at ``fraction`` x its nominal."""
    one = replace_fields(m, {"nut.axial": fraction * m.nut.axial})
    return min(analyse(build_layout(one, s, support), "lumped").static_axial_stiffness_n_per_m for s in strokes)


@pytest.mark.slow
def test_the_bands_of_an_output_monotone_in_one_input_are_at_its_quantiles() -> None:
    """nut.axial ±30 % (uniform): the static stiffness rises with it, so the p5/p95 of its
    minimum over the stroke are the model at 0.73 and 1.27 x the nominal nut (0.5 %); the table
    mass, uncertain too, has no part in a static stiffness (total index < 0.02); and each sample
    is the plain path's."""
    m = reference_machine()
    nut = parse_spec("nut.axial", "±30 %", m.nut.axial)
    mass = parse_spec("table.mass", "±20 %", m.table.mass)
    setup = setup_of(nut, mass, n=512)
    result = unc.run(m, setup)
    data = unc.summarize(result)
    for j, support in enumerate(setup.supports):
        band = data["supports"][support]["min_static_axial_stiffness_n_per_m"]
        assert band["p5"] == pytest.approx(quantile_model(m, 0.73, support, setup.strokes_m), rel=5e-3)
        assert band["p95"] == pytest.approx(quantile_model(m, 1.27, support, setup.strokes_m), rel=5e-3)
        assert band["nominal"] == pytest.approx(quantile_model(m, 1.0, support, setup.strokes_m), rel=1e-9)
        sobol = data["supports"][support]["sobol"]["min_static_axial_stiffness_n_per_m"]
        assert sobol["ST"]["table.mass"] < 0.02 and sobol["ST"]["nut.axial"] > 0.98
    # two samples against the plain path, configuration by configuration
    values = unc.design(setup)
    for row in (0, len(values) - 1):
        one = replace_fields(m, dict(zip(setup.names, values[row])))
        for j, support in enumerate(setup.supports):
            for p, s in enumerate(setup.strokes_m):
                plain = analyse(build_layout(one, s, support), "lumped")
                assert result.samples["feed"][row, j, p] == pytest.approx(plain.feed_mode_hz, rel=1e-9)
                assert result.samples["static"][row, j, p] == pytest.approx(plain.static_axial_stiffness_n_per_m,
                                                                            rel=1e-9)


@pytest.mark.slow
def test_first_order_indices_match_a_tensor_grid_quadrature() -> None:
    """The first-order indices of the minimum feed mode (nut.axial ±30 %, table.mass ±30 %, both
    uniform) against the variance decomposition by 10 x 10 Gauss-Legendre quadrature of the same
    model: S1_i = Var(E[Y | X_i]) / Var(Y), within 0.05."""
    m = reference_machine()
    nut, mass = parse_spec("nut.axial", "±30 %", m.nut.axial), parse_spec("table.mass", "±30 %", m.table.mass)
    setup = setup_of(nut, mass, n=1024, supports=("fixed-fixed",), points=5)
    s = unc.summarize(unc.run(m, setup))["supports"]["fixed-fixed"]["sobol"]["min_feed_mode_hz"]
    nodes, weights = np.polynomial.legendre.leggauss(10)
    u, w = 0.5 * (nodes + 1.0), 0.5 * weights
    grid = np.array([[u_i, u_j] for u_i in u for u_j in u])
    values = np.column_stack([nut.ppf(grid[:, 0]), mass.ppf(grid[:, 1])])
    task = unc.ChunkTask(m, None, setup, 0, values)
    y = unc.evaluate_chunk(task)["feed"][:, 0].min(axis=1).reshape(10, 10)
    mean = w @ y @ w
    var = w @ (y - mean) ** 2 @ w
    s1 = [float(w @ (y @ w - mean) ** 2) / var, float(w @ (w @ y - mean) ** 2) / var]
    assert s["S1"]["nut.axial"] == pytest.approx(s1[0], abs=0.05)
    assert s["S1"]["table.mass"] == pytest.approx(s1[1], abs=0.05)


def test_requirements_are_probabilities_over_the_whole_stroke() -> None:
    r = unc.parse_requirement("static_axial_stiffness >= 200 N/um")
    assert (r.observable, r.op, r.value) == ("static", ">=", 2e8)
    y = np.array([[2.5e8, 2.1e8], [2.5e8, 1.9e8]])
    assert r.holds(y).tolist() == [True, False]
    assert unc.parse_requirement("feed_mode < 300 Hz").holds(np.array([[250.0, 299.0], [100.0, 301.0]])).tolist() == [
        True, False]
    for bad, message in (("stiffness >= 200 N/um", "must be 'OBSERVABLE OP VALUE UNIT'"),
                         ("feed_mode >= 120 N", "'120 N' is a force, not a frequency [Hz]"),
                         ("feed_mode >= 120", "must be a quantity with its unit")):
        with pytest.raises(ValueError) as info:
            unc.parse_requirement(bad)
        assert message in str(info.value)


# ------------------------------------------------------------------ Dask and resumed runs
@pytest.mark.slow
def test_two_dask_workers_give_the_one_process_numbers() -> None:
    """A real LocalCluster of two worker processes (one BLAS thread each), chunks finishing in
    any order: the numbers of one process, bit for bit on this machine."""
    from distributed import Client, LocalCluster

    m = reference_machine()
    setup = setup_of(parse_spec("nut.axial", "±20 %", m.nut.axial), parse_spec("bearing.tilt", "±50 %", m.bearing.tilt),
                     n=32, points=5, chunk=16)
    one = unc.run(m, setup)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      env={"OPENBLAS_NUM_THREADS": "1"}) as cluster, Client(cluster) as client:
        two = unc.run(m, setup, mapper=unc.dask_mapper(client))
    for key in ("static", "feed"):
        np.testing.assert_allclose(two.samples[key], one.samples[key], rtol=1e-12, atol=0.0)


@pytest.mark.slow
def test_a_worker_killed_during_a_run_costs_time_not_numbers() -> None:
    """One of two Dask worker processes killed (SIGKILL) once the first chunk is in: the
    scheduler runs its chunks on the other (retries), the run finishes with every chunk, and the
    numbers are the one-process numbers."""
    import os
    import signal

    from distributed import Client, LocalCluster

    m = reference_machine()
    setup = setup_of(parse_spec("nut.axial", "±20 %", m.nut.axial), n=32, points=5, chunk=8)
    one = unc.run(m, setup)
    killed: list[int] = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      env={"OPENBLAS_NUM_THREADS": "1"}) as cluster, Client(cluster) as client:
        pids = sorted(client.run(os.getpid).values())

        def kill_one(index: int, arrays) -> None:
            if not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        two = unc.run(m, setup, mapper=unc.dask_mapper(client), on_chunk=kill_one)
        assert pids[0] not in client.run(os.getpid).values()  # that worker is gone (its nanny started another)
    assert killed and setup.chunks == 12
    for key in ("static", "feed"):
        np.testing.assert_allclose(two.samples[key], one.samples[key], rtol=1e-12, atol=0.0)


def test_a_run_resumed_from_its_chunks_gives_the_numbers_of_one_run() -> None:
    m = reference_machine()
    setup = setup_of(parse_spec("nut.axial", "±20 %", m.nut.axial), n=16, points=5, chunk=8)
    whole = unc.run(m, setup)
    kept: dict = {}

    def interrupted(index: int, arrays) -> None:
        kept[index] = arrays
        if len(kept) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        unc.run(m, setup, on_chunk=interrupted)
    assert setup.chunks == 6 and len(kept) == 2
    resumed = unc.run(m, setup, done=kept)
    for key in ("static", "feed"):
        np.testing.assert_array_equal(resumed.samples[key], whole.samples[key])


@pytest.mark.slow
def test_the_command_writes_resumes_and_refuses_another_run(tmp_path, capsys) -> None:
    out = tmp_path / "unc"
    args = ["uncertainty", "--uncertain", "nut.axial=±20 %", "--samples", "16", "--points", "5", "--out", str(out),
            "--require", "static_axial_stiffness >= 150 N/um"]
    assert main(args + ["--json"]) == 0
    first = json.loads(capsys.readouterr().out)
    assert {"samples", "configurations", "seconds", "parameters", "supports", "findings", "requirements",
            "provenance"} <= set(first)
    ff = first["supports"]["fixed-fixed"]
    assert set(ff) >= {"stroke_m", "static_axial_stiffness_n_per_m", "feed_mode_hz", "min_static_axial_stiffness_n_per_m",
                       "min_feed_mode_hz", "sobol"}
    assert set(ff["sobol"]["min_feed_mode_hz"]) == {"S1", "ST", "S1_conf", "ST_conf"}
    assert [f["id"] for f in first["findings"]] == [1, 2, 3] and first["samples"] == 48
    assert json.loads((out / "uncertainty.json").read_text())["supports"] == first["supports"]
    assert (out / "bands.csv").exists() and (out / "bands.png").exists() and (out / "sobol.png").exists()
    # a chunk lost: the same command again computes it and gives the same numbers
    chunks = sorted((out / "chunks").glob("chunk-*.npz"))
    assert chunks
    chunks[0].unlink()
    assert main(args + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["supports"] == first["supports"]
    # another seed in the same folder: refused, naming what changed
    assert main(args + ["--seed", "3"]) == 2
    assert "its seed differ" in capsys.readouterr().err


def test_the_command_refuses_what_it_cannot_do(capsys) -> None:
    assert main(["uncertainty"]) == 2
    assert "no uncertain input" in capsys.readouterr().err
    assert main(["uncertainty", "--uncertain", "nut.stiffness=±20 %"]) == 2
    assert "uncertainty.nut.stiffness" in capsys.readouterr().err
    assert main(["uncertainty", "--uncertain", "nut.axial=±20 %", "--require", "x > 1"]) == 2
    assert "OBSERVABLE OP VALUE" in capsys.readouterr().err


@pytest.mark.slow
def test_the_report_of_a_machine_with_uncertain_inputs_has_its_uncertainty_section(tmp_path, capsys) -> None:
    from importlib import resources

    text = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8")
    path = tmp_path / "axis.toml"
    path.write_text(text + '\n[uncertainty]\n"nut.axial" = "±20 %"\n"table.mass" = "±10 %"\n', encoding="utf-8")
    out = tmp_path / "report"
    # the smallest other studies (refined screw, map, masses): the section under test is the
    # three-block sweeps' uncertainty
    assert main(["report", "--machine", str(path), "--out", str(out), "--no-fe", "--no-viewer", "--segments", "4",
                 "--grid", "2", "2", "--masses", "20", "40"]) == 0
    md = (out / "index.md").read_text(encoding="utf-8")
    section = md.split("## Uncertainty", 1)[1].split("\n## ", 1)[0]
    assert "nut.axial ±20 %, table.mass ±10 %" in section and "1024 samples" in section
    assert "| fixed-fixed | min static stiffness [N/µm] | 235.8 |" in section
    data = json.loads((out / "uncertainty.json").read_text())
    assert data["supports"]["fixed-fixed"]["min_static_axial_stiffness_n_per_m"]["nominal"] == pytest.approx(2.358e8, rel=1e-3)
    assert (out / "uncertainty-bands.png").stat().st_size > 10_000 and (out / "uncertainty-sobol.png").exists()
    page = (out / "index.html").read_text(encoding="utf-8")
    assert "<img src='uncertainty-sobol.png' alt='Sobol&#x27; indices'>" in page  # the quote escaped, not closing alt
    # (a machine without [uncertainty] has no such section: tests/report/test_report.py)


# ------------------------------------------------------------------ correlated inputs
JOINT = {"fields": ["nut.axial", "bearing.axial"], "cov_ln": [[0.01, 0.008], [0.008, 0.02]]}


def test_a_correlated_group_is_sampled_with_its_covariance_and_indexed_as_one() -> None:
    from bs_pin.model.machine import machine_from_dict, machine_to_dict, uncertain_inputs

    m = reference_machine()
    inputs = uncertain_inputs(m, {}, {"correlated": JOINT, "table.mass": "±10 %"})
    joint = inputs[0]
    assert joint.field == "correlated(nut.axial, bearing.axial)" and joint.nominal == (m.nut.axial, m.bearing.axial)
    setup = setup_of(*inputs, n=2048)
    assert setup.names == ["nut.axial", "bearing.axial", "table.mass"]
    assert setup.groups == ["correlated(nut.axial, bearing.axial)", "table.mass"] and setup.samples == 2048 * 4
    values = unc.design(setup)
    logs = np.log(values[:, :2])
    np.testing.assert_allclose(np.cov(logs.T), JOINT["cov_ln"], rtol=0.05)
    np.testing.assert_allclose(np.median(values[:, :2], axis=0), [m.nut.axial, m.bearing.axial], rtol=0.01)
    # the machine file's table survives its round trip
    table = machine_to_dict(dataclasses.replace(m, uncertainty=inputs))
    assert machine_from_dict(table).uncertainty == inputs


@pytest.mark.slow
def test_the_indices_of_a_correlated_group_are_the_groups() -> None:
    """The two stiffnesses as one correlated group and the table mass: the group carries the
    whole variance of a static stiffness, the mass none."""
    from bs_pin.model.machine import uncertain_inputs

    m = reference_machine()
    setup = setup_of(*uncertain_inputs(m, {}, {"correlated": JOINT, "table.mass": "±10 %"}), n=512, points=5)
    s = unc.summarize(unc.run(m, setup))["supports"]["fixed-fixed"]["sobol"]["min_static_axial_stiffness_n_per_m"]
    assert set(s["ST"]) == {"correlated(nut.axial, bearing.axial)", "table.mass"}
    assert s["ST"]["correlated(nut.axial, bearing.axial)"] > 0.95 and s["ST"]["table.mass"] < 0.02


@pytest.mark.parametrize("spec, message", [
    ({"fields": ["nut.axial"], "cov_ln": [[0.01]]}, "two or more fields"),
    ({"fields": ["nut.axial", "nut.stiffness"], "cov_ln": [[0.01, 0], [0, 0.01]]},
     "uncertainty.correlated.fields = 'nut.stiffness': names no numeric field"),
    ({"fields": ["nut.axial", "bearing.axial"], "cov_ln": [[0.01, 0.02], [0.02, 0.01]]}, "symmetric positive definite 2 x 2"),
    ({"fields": ["nut.axial", "bearing.axial"], "cov_ln": [[0.01, 0.0], [0.0, 0.01]], "median": ["800 N/um"]},
     "must be a list of 2 values"),
])
def test_a_bad_correlated_group_is_refused(spec, message: str) -> None:
    from bs_pin.model.machine import uncertain_inputs

    with pytest.raises(ConfigError) as info:
        uncertain_inputs(reference_machine(), {}, {"correlated": spec})
    assert message in str(info.value)
    with pytest.raises(ConfigError, match="is in the correlated group too"):
        uncertain_inputs(reference_machine(), {}, {"correlated": JOINT, "nut.axial": "±5 %"})


def test_a_catalogue_input_is_sampled_before_its_resolution() -> None:
    """nut.preload uncertain: each sample's nut stiffness is the catalogue formula at the sampled
    preload (0.8 K (F / 0.1 Ca)^(1/3)), the file's [uncertainty] left out of the sample."""
    import tomllib
    from importlib import resources

    from bs_pin.model.catalogue import nut_axial_stiffness
    from bs_pin.model.machine import machine_from_toml

    text = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8").replace(
        "axial = 8.0e8\n", 'catalogue_rigidity = "980 N/um"\npreload = "1.2 kN"\ndynamic_load_rating = "12 kN"\n', 1)
    text += '\n[uncertainty]\n"nut.preload" = "±20 %"\n'
    m = machine_from_toml(text)
    (d,) = m.uncertainty
    assert (d.field, d.nominal, d.params) == ("nut.preload", 1200.0, pytest.approx((960.0, 1440.0)))
    rebuild = unc.machine_sampler(m, ["nut.preload"], tomllib.loads(text))
    for preload in (960.0, 1200.0, 1440.0):
        sample = rebuild({"nut.preload": preload})
        assert sample.nut.axial == pytest.approx(nut_axial_stiffness(980e6, preload, 12e3), rel=1e-12)
        assert sample.uncertainty == ()
    with pytest.raises(ConfigError, match="a catalogue input needs the machine file"):
        unc.machine_sampler(m, ["nut.preload"], None)


@pytest.mark.slow
def test_findings_four_to_six_per_sample_are_the_reports_rules_on_each_sampled_machine(tmp_path, capsys) -> None:
    """--findings all: findings 4-6 decided for every sample as the report decides them, on that
    sample's own paper studies (recomputed here from the design), kept in the chunks (a resumed
    run gives the same), and their cost printed."""
    from bs_pin.studies.findings import decide_findings
    from bs_pin.studies.paper import count_configurations, run_paper_studies, study_plan

    m = reference_machine()
    # a table from 120 to 480 kg: the sensitivity and placement findings are put to the test
    args = ["uncertainty", "--uncertain", "table.mass=±60 %",
            "--samples", "4", "--points", "5", "--findings", "all", "--out", str(tmp_path / "u")]
    assert main(args) == 0
    said = capsys.readouterr()
    per_sample = count_configurations(23, 31, study_plan(m))
    assert f"findings 4-6: {per_sample} configurations of the paper's studies per sample" in said.err
    data = json.loads((tmp_path / "u" / "uncertainty.json").read_text())
    assert [f["id"] for f in data["findings"]] == [1, 2, 3, 4, 5, 6]
    assert data["configurations"] == data["samples"] * (5 * 2 + per_sample)
    setup = unc.Setup((parse_spec("table.mass", "±60 %", m.table.mass),), 4, 0, ("fixed-fixed", "fixed-floating"), (0.2, 0.475, 0.75, 1.025, 1.3),
                      findings_per_sample=per_sample)
    rebuild = unc.machine_sampler(m, setup.names, None)
    held = []
    for row in unc.design(setup):
        one = rebuild(dict(zip(setup.names, row)))
        decided = decide_findings(run_paper_studies(one), one.table.nut_offset)
        held.append([f["holds"] for f in decided if f["id"] in (4, 5, 6)])
    expected = np.mean(held, axis=0)
    assert [f["holds_fraction"] for f in data["findings"][3:]] == pytest.approx(expected.tolist())
    # resumed from its chunks: the same fractions
    assert main(args + ["--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["findings"] == data["findings"]
