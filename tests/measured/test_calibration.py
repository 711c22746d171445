"""Calibration to measured modes (issue 13): the readers, the linear model, the analytic
sensitivities, the fit and its statistics on the reference machine, EMA on synthetic FRFs."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import scipy.linalg

from bs_pin.solvers.analysis import lumped_system
from bs_pin.cli.main import main
from bs_pin.model.machine import load_machine, reference_machine
from bs_pin.measured.measurements import (
    Configuration,
    MeasurementError,
    modal_table_from_text,
    read_frf_uff,
    read_modal_table,
    read_shapes,
    sensors_from_toml,
    sensors_toml,
    shapes_from_uff,
)
from bs_pin.report.measured_files import write_frf_uff, write_modal_table, write_shapes_csv, write_shapes_uff
from bs_pin.measured import calibration as cal
from bs_pin.measured import synthetic as syn

pytest.importorskip("pyuff", reason="pyuff is not installed (make test installs the calibrate extra)")

HEADER = "support,stroke_m,workpiece_mass_kg,workpiece_u_m,workpiece_v_m,mode,frequency_hz,damping_ratio"
STROKES = (0.3, 0.5, 0.75, 1.0, 1.25)
OFFSETS = {"nut.axial": 0.6, "bearing.axial": 1.4, "guides.normal": 0.8}


def true_machine():
    m = reference_machine()
    return cal.with_values(m, {k: cal.parameter_value(m, k) * f for k, f in OFFSETS.items()})


def configurations(support: str) -> list[Configuration]:
    return [Configuration(support, s, w) for s in STROKES for w in (0.0, 60.0)]


@pytest.fixture(scope="module")
def fits() -> dict[tuple[str, float], cal.Calibration]:
    """The Done-when cases, each fitted once: (support, noise) -> calibration (default fit)."""
    out = {}
    for support, noise in (("fixed-fixed", 0.0), ("fixed-fixed", 0.002), ("fixed-floating", 0.002)):
        rows = syn.synthetic_modes(true_machine(), configurations(support), 6, noise, seed=1)
        out[(support, noise)] = cal.calibrate(reference_machine(), rows)
    return out


# ------------------------------------------------------------------------------ formats
def test_modal_table_round_trips_and_keeps_comments_out(tmp_path) -> None:
    rows = syn.synthetic_modes(reference_machine(), configurations("fixed-fixed")[:2], 3, 0.0)
    path = write_modal_table(tmp_path / "m.csv", rows, comment="a test\nsecond line")
    back = read_modal_table(path)
    assert [(r.configuration, r.mode, r.frequency_hz, r.damping_ratio) for r in back] == \
        [(r.configuration, r.mode, r.frequency_hz, r.damping_ratio) for r in rows]
    assert back[0].where == f"{path}:4"
    write_modal_table(path, rows[:1], append=True)
    assert len(read_modal_table(path)) == len(rows) + 1


@pytest.mark.parametrize("row, message", [
    ("fixed,0.5,0,0,0,,140,", "m.csv:3: support = 'fixed': must be one of 'fixed-fixed', 'fixed-floating'"),
    ("fixed-fixed,abc,0,0,0,,140,", "m.csv:3: stroke_m = 'abc': must be a finite number [m]"),
    ("fixed-fixed,0.5,-1,0,0,,140,", "m.csv:3: workpiece_mass_kg = '-1': must be a finite number >= 0 [kg]"),
    ("fixed-fixed,0.5,0,0.1,0,,140,", "m.csv:3: workpiece_u_m = '0.1': a workpiece position needs a workpiece mass"),
    ("fixed-fixed,0.5,0,0,0,axial,140,", "m.csv:3: mode = 'axial': must be 'feed'"),
    ("fixed-fixed,0.5,0,0,0,,0,", "m.csv:3: frequency_hz = '0': must be a finite frequency > 0 [Hz]"),
    ("fixed-fixed,0.5,0,0,0,,nan,", "m.csv:3: frequency_hz = 'nan'"),
    ("fixed-fixed,0.5,0,0,0,,140,1.5", "m.csv:3: damping_ratio = '1.5': must be empty or a damping ratio"),
    ("fixed-fixed,0.5,0,0,0,,140", "m.csv:3: row = 'fixed-fixed,0.5,0,0,0,,140': must have 8 fields"),
])
def test_a_bad_row_is_named_by_file_and_line(row: str, message: str, tmp_path) -> None:
    path = tmp_path / "m.csv"
    path.write_text(f"# comment\n{HEADER}\n{row}\n")
    with pytest.raises(MeasurementError) as err:
        read_modal_table(path)
    assert str(err.value).startswith(f"{tmp_path}/{message}")


def test_header_and_second_feed_row_are_refused() -> None:
    with pytest.raises(MeasurementError, match=r"^t:1: header = 'a,b': must be support,stroke_m"):
        modal_table_from_text("a,b\n", "t")
    text = f"{HEADER}\nfixed-fixed,0.5,,,,feed,140,\nfixed-fixed,0.5,,,,feed,150,\n"
    with pytest.raises(MeasurementError, match=r"^t:3: mode = 'feed': a second feed mode .* \(the first is at t:2\)"):
        modal_table_from_text(text, "t")


def test_sensors_are_checked_with_their_line() -> None:
    sensors = sensors_from_toml(sensors_toml(syn.DEFAULT_SENSORS))
    assert tuple(dataclasses.replace(s, where="") for s in sensors) == syn.DEFAULT_SENSORS  # round trip
    assert sensors[1].where == "<sensors>:11"
    assert [s.name for s in sensors] == [s.name for s in syn.DEFAULT_SENSORS]
    bad = '[[sensor]]\nname = "a"\nbody = "table"\npoint = [0, 0, 0]\ndirection = "x"\n\n[[sensor]]\nname = "b"\n' \
          'body = "carriage"\npoint = [0, 0, 0]\ndirection = "x"\n'
    with pytest.raises(MeasurementError, match=r"^s.toml:7: sensor\[1\].body = 'carriage': must be one of"):
        sensors_from_toml(bad, "s.toml")
    with pytest.raises(MeasurementError, match=r"sensor\[1\].name = 'a': is also that of sensor 'a'"):
        sensors_from_toml(bad.replace('"b"', '"a"').replace("carriage", "table"), "s.toml")


def test_shapes_csv_and_uff55_and_frf_uff58_round_trip(tmp_path) -> None:
    machine = reference_machine()
    rows = syn.synthetic_modes(machine, configurations("fixed-fixed")[:2], 4)
    shapes = syn.synthetic_shapes(machine, rows, syn.DEFAULT_SENSORS)
    sensors = syn.DEFAULT_SENSORS
    write_shapes_csv(tmp_path / "s.csv", shapes, sensors)
    write_shapes_uff(tmp_path / "s.uff", shapes, sensors)
    for name in ("s.csv", "s.uff"):
        got = read_shapes(tmp_path / name, rows, sensors)
        assert sorted(got.values) == list(range(len(rows)))
        for i, (_, values) in enumerate(shapes):  # UFF 55 keeps 6 digits, the CSV all
            np.testing.assert_allclose(got.values[i], values, rtol=1e-5 if name.endswith("uff") else 1e-15)
    with pytest.raises(MeasurementError, match="frequency_hz = .*: must be the frequency of one mode"):
        read_shapes(tmp_path / "s.csv", rows[4:], sensors)  # the first configuration left out
    f = np.linspace(0.0, 600.0, 601)
    frfs = syn.synthetic_frfs(machine, rows[0].configuration, sensors, f)
    write_frf_uff(tmp_path / "f.uff", frfs, rows[0].configuration)
    back = read_frf_uff(tmp_path / "f.uff")
    assert back.responses == frfs.responses and back.reference == frfs.reference and back.form == "accelerance"
    np.testing.assert_allclose(back.frf, frfs.frf, rtol=1e-12, atol=1e-12 * np.abs(frfs.frf).max())
    with pytest.raises(MeasurementError, match="must hold UFF 58"):
        read_frf_uff(tmp_path / "s.uff")
    with pytest.raises(MeasurementError, match="must hold UFF 55"):
        shapes_from_uff(tmp_path / "f.uff", rows, sensors)


# ------------------------------------------------------------------------ linear model
@pytest.mark.parametrize("support", ["fixed-fixed", "fixed-floating"])
def test_k_is_linear_in_every_fitted_parameter(support: str) -> None:
    """K(p) = K_rest + sum p_i dK/dp_i reproduces the lumped K of the changed machine."""
    machine = dataclasses.replace(reference_machine(), nut=dataclasses.replace(reference_machine().nut,
                                                                               model="diagonal", torsion=50.0))
    names = tuple(cal.PARAMETERS)
    config = Configuration(support, 0.9, 40.0, 0.1, -0.05)
    model = cal.config_model(machine, config, names)
    factors = np.linspace(0.5, 2.0, len(names))
    changed = cal.with_values(machine, {n: cal.parameter_value(machine, n) * f for n, f in zip(names, factors)})
    expected = lumped_system(cal.layout_of(changed, config)).stiffness
    got = model.stiffness(np.array([cal.parameter_value(changed, n) for n in names]))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def test_analytic_eigenvalue_sensitivities_equal_finite_differences() -> None:
    machine = reference_machine()
    names = cal.DEFAULT_FIT + ("screw.youngs_modulus",)
    config = Configuration("fixed-fixed", 0.62, 60.0, 0.1, 0.05)
    model = cal.config_model(machine, config, names)
    p = np.array([cal.parameter_value(machine, n) for n in names])
    lam, phi = cal.eigen(model, p)
    analytic = cal.eigenvalue_sensitivities(lam, phi, model.parts)
    # the repeated pairs have cluster means; near-repeated ones (gap < 1e-3) need a finite-difference
    # step below their gap, so they are left out here
    gap = np.minimum(np.r_[np.inf, np.diff(lam)], np.r_[np.diff(lam), np.inf]) / lam
    singles = [j for j in range(len(lam)) if gap[j] > 1e-3]
    assert len(singles) >= 12
    for i in range(len(names)):
        h = 1e-6 * p[i]
        up, down = p.copy(), p.copy()
        up[i] += h
        down[i] -= h
        fd = (cal.eigen(model, up)[0] - cal.eigen(model, down)[0]) / (2 * h)
        scale = p[i] / lam[singles]  # compared as d ln lambda / d ln p
        np.testing.assert_allclose(analytic[singles, i] * scale, fd[singles] * scale, rtol=1e-5, atol=3e-7,
                                   err_msg=names[i])
    # the dM term of the formula: a mass change, against finite differences too
    dm = np.diag(np.linspace(0.1, 1.0, len(lam)))
    got = cal.eigenvalue_sensitivities(lam, phi, [np.zeros_like(dm)], [dm])[:, 0]
    e = 1e-7
    fd = (scipy.linalg.eigh(model.stiffness(p), model.mass + e * dm, eigvals_only=True)
          - scipy.linalg.eigh(model.stiffness(p), model.mass - e * dm, eigvals_only=True)) / (2 * e)
    np.testing.assert_allclose(got[singles], fd[singles], rtol=1e-5)


def test_the_jacobian_of_the_residuals_equals_finite_differences() -> None:
    rows = syn.synthetic_modes(true_machine(), configurations("fixed-fixed")[:3], 6, 0.002)
    problem = cal.build_problem(reference_machine(), rows)
    theta = np.log(problem.initial) + 0.1
    ev = cal.evaluate(problem, theta)
    for i in range(len(theta)):
        step = np.zeros_like(theta)
        step[i] = 1e-6
        fd = (cal.evaluate(problem, theta + step, ev.vectors, False).residuals
              - cal.evaluate(problem, theta - step, ev.vectors, False).residuals) / 2e-6
        # a repeated pair's members have no derivative of their own: compare the pair's mean
        groups = {}
        for k, (row, f) in enumerate(zip(rows, ev.model_hz)):
            groups.setdefault((row.configuration, round(f, 4)), []).append(k)
        for members in groups.values():
            np.testing.assert_allclose(ev.jacobian[members, i].mean(), fd[members].mean(), rtol=1e-4, atol=1e-6)


# ------------------------------------------------------------------------- Done when
@pytest.mark.slow
def test_exact_recovery_without_noise(fits) -> None:
    result = fits[("fixed-fixed", 0.0)]
    truth = true_machine()
    assert result.rms_before_pct > 1.0 and result.rms_after_pct < 1e-7
    for p in result.parameters:
        assert p.value == pytest.approx(cal.parameter_value(truth, p.name), rel=1e-6), p.name


@pytest.mark.parametrize("support", ["fixed-fixed", "fixed-floating"])
def test_with_noise_every_true_value_lies_in_its_interval(fits, support: str) -> None:
    result = fits[(support, 0.002)]
    truth = true_machine()
    assert 0.1 < result.sigma_pct < 0.3  # the residual sd is the noise put in (0.2 %)
    for p in result.parameters:
        lo, hi = p.ci95
        assert lo <= cal.parameter_value(truth, p.name) <= hi, (p.name, p.ci95)


def test_fixed_fixed_identifies_the_offsets_and_flags_the_nut_bearing_correlation(fits) -> None:
    result = fits[("fixed-fixed", 0.002)]
    by_name = {p.name: p for p in result.parameters}
    flagged = {frozenset((a, b)): r for a, b, r in result.correlated_pairs}
    assert flagged[frozenset(("bearing.axial", "nut.axial"))] < -0.9
    # each of the three offsets is pinned down within a factor 1.5 although they are correlated
    for name in OFFSETS:
        assert by_name[name].factor < 1.5, name
    assert by_name["guides.normal"].identifiable
    combo = next(c for c in result.combinations if set(c.parameters) == {"bearing.axial", "nut.axial"})
    assert "in series" in combo.description and combo.separate_by


def test_fixed_floating_reports_bearing_and_nut_as_not_separately_identifiable(fits) -> None:
    result = fits[("fixed-floating", 0.002)]
    by_name = {p.name: p for p in result.parameters}
    for name, other in (("bearing.axial", "nut.axial"), ("nut.axial", "bearing.axial")):
        assert not by_name[name].identifiable
        assert f"not separately identifiable from {other}" in by_name[name].verdict
        assert by_name[name].factor > 2.0  # each alone is undetermined
    combo = next(c for c in result.combinations if set(c.parameters) == {"bearing.axial", "nut.axial"})
    assert combo.factor95 < 1.05  # but their series combination is known to a few per cent
    assert "in series" in combo.description
    assert "fixed-fixed" in combo.separate_by  # the measurement that would separate them
    assert by_name["guides.normal"].identifiable


@pytest.mark.slow
def test_a_bad_start_does_not_decide() -> None:
    """From initial values that swap the guides' modes, the fit from them alone ends in a wrong
    minimum; the other starts (and MAC pairing) find the truth."""
    from bs_pin.measured.measurements import Shapes

    truth = true_machine()
    rows = syn.synthetic_modes(truth, configurations("fixed-fixed")[::2], 6, 0.0)
    shapes = Shapes(syn.DEFAULT_SENSORS, {i: v for i, (_, v) in enumerate(
        syn.synthetic_shapes(truth, rows, syn.DEFAULT_SENSORS))})
    names = ("bearing.axial", "nut.axial", "guides.normal", "guides.lateral")
    bad = cal.with_values(reference_machine(), {"nut.axial": 1.6e9, "guides.normal": 4e8})
    result = cal.calibrate(bad, rows, names, shapes=shapes, starts=6, bounds=(0.05, 20.0))
    assert result.starts[0].cost > 1e-6  # the start at the initial values alone went wrong
    assert result.rms_after_pct < 1e-6 and result.agreeing_starts >= 2
    for p in result.parameters:
        assert p.value == pytest.approx(cal.parameter_value(truth, p.name), rel=1e-5)


def test_too_few_modes_and_unknown_parameters_are_refused() -> None:
    rows = syn.synthetic_modes(reference_machine(), configurations("fixed-fixed")[:1], 6)
    with pytest.raises(cal.CalibrationError, match="measured modes = 6: a fit of 9 parameters needs more"):
        cal.calibrate(reference_machine(), rows)
    with pytest.raises(cal.CalibrationError, match="fit = 'nut.axail': must be one of"):
        cal.calibrate(reference_machine(), rows, ["nut.axail"])
    with pytest.raises(cal.CalibrationError, match="fit = 'nut.torsion': has no effect"):
        cal.calibrate(reference_machine(), rows, ["nut.torsion"])
    far = [dataclasses.replace(rows[0], configuration=Configuration("fixed-fixed", 1.4), where="m.csv:3")] * 3
    with pytest.raises(cal.CalibrationError, match=r"^m.csv:3: stroke = 1.4 m: must lie in \[0.2, 1.3\] m"):
        cal.calibrate(reference_machine(), far, ["nut.axial"])


# ---------------------------------------------------------------------------------- EMA
@pytest.mark.parametrize("config", [Configuration("fixed-fixed", 0.5), Configuration("fixed-floating", 1.25, 60.0)],
                         ids=lambda c: c.describe())
def test_ema_finds_the_frfs_modes_below_600_hz_within_half_a_percent(config: Configuration) -> None:
    pytest.importorskip("sdypy.EMA", reason="sdypy-EMA is not installed (make test installs it)")
    from bs_pin.measured import ema

    machine = true_machine()
    f = np.arange(0.0, 800.0001, 0.5)
    frfs = syn.synthetic_frfs(machine, config, syn.DEFAULT_SENSORS, f, damping_ratio=0.02, noise=0.001, seed=4)
    hz, shapes, _, _, layout = syn.true_modes(machine, config)
    c = cal.sensor_matrix(layout, syn.DEFAULT_SENSORS)
    strength = np.abs(c[0] @ shapes) * np.max(np.abs(c @ shapes), axis=0)  # reference x response
    # the modes the FRFs show: a peak above 1 % of the strongest (the noise is 0.1 % of the peaks)
    present = [j for j in range(len(hz)) if 5 < hz[j] < 600 and strength[j] > 1e-2 * strength.max()]
    assert len(present) >= 3
    result = ema.identify(frfs, 5.0, 600.0)
    for j in present:  # each mode in the FRFs is found ...
        assert np.min(np.abs(result.frequencies_hz / hz[j] - 1)) < 0.005, hz[j]
    for found in result.frequencies_hz:  # ... and nothing that is not a mode of the axis: a weak
        # one (below 1 % of the strongest, 10 x the noise) may be found too, less accurately
        nearest = int(np.argmin(np.abs(found / hz - 1)))
        assert abs(found / hz[nearest] - 1) < (0.005 if nearest in present else 0.02), found
    np.testing.assert_allclose(result.damping, 0.02, atol=0.004)
    assert np.all(result.fit_error()[:6] < 0.05)  # the table sensors' FRFs are reconstructed


# ---------------------------------------------------------------------------------- CLI
@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """A measurement folder: the modal table, sensors, shapes and one FRF file."""
    folder = tmp_path_factory.mktemp("measured")
    machine = true_machine()
    rows = syn.synthetic_modes(machine, configurations("fixed-fixed")[::2], 6, 0.002, seed=2)
    write_modal_table(folder / "modes.csv", rows)
    write_shapes_csv(folder / "shapes.csv", syn.synthetic_shapes(machine, rows, syn.DEFAULT_SENSORS, 0.01),
                     syn.DEFAULT_SENSORS)
    (folder / "sensors.toml").write_text(sensors_toml(syn.DEFAULT_SENSORS))
    config = Configuration("fixed-fixed", 0.75, 60.0)
    frfs = syn.synthetic_frfs(machine, config, syn.DEFAULT_SENSORS, np.arange(0.0, 700.0001, 0.5), noise=0.001)
    write_frf_uff(folder / "frf.uff", frfs, config)
    return folder


@pytest.mark.slow
def test_cli_ema_writes_rows_shapes_and_both_charts(measured, capsys) -> None:
    pytest.importorskip("sdypy.EMA", reason="sdypy-EMA is not installed (make test installs it)")
    out = measured / "ema" / "modes.csv"
    out.parent.mkdir()
    argv = ["ema", str(measured / "frf.uff"), "--stroke", "0.75", "--support", "fixed-fixed",
            "--workpiece-mass", "60", "--sensors", str(measured / "sensors.toml"), "--out", str(out)]
    assert main(argv) == 0
    rows = read_modal_table(out)
    hz = syn.true_modes(true_machine(), Configuration("fixed-fixed", 0.75, 60.0))
    feed = [r for r in rows if r.mode == "feed"]
    assert len(feed) == 1 and feed[0].frequency_hz == pytest.approx(hz[0][hz[2]], rel=0.005)
    for name in ("modes-stability.png", "modes-frf.png", "modes-shapes.csv"):
        assert (out.parent / name).stat().st_size > 1000, name
    shapes = read_shapes(out.parent / "modes-shapes.csv", rows, sensors_from_toml(sensors_toml(syn.DEFAULT_SENSORS)))
    assert sorted(shapes.values) == list(range(len(rows)))
    assert main(argv + ["--append"]) == 2  # the same configuration twice is refused
    assert "already holds modes of fixed-fixed, stroke 0.75 m" in capsys.readouterr().err
    argv[3] = "0.5"  # (the same file taken as another stroke, to see the rows added)
    assert main(argv + ["--append"]) == 0
    assert len(read_modal_table(out)) == 2 * len(rows)
    assert "stable orders" in capsys.readouterr().out


@pytest.mark.slow
def test_cli_calibrate_writes_the_updated_machine_json_and_report(measured, tmp_path, capsys) -> None:
    argv = ["calibrate", "--measured", str(measured / "modes.csv"), "--sensors", str(measured / "sensors.toml"),
            "--shapes", str(measured / "shapes.csv"), "--fit", "nut.axial", "bearing.axial", "guides.normal",
            "guides.lateral", "-o", str(tmp_path / "updated.toml"), "--report", str(tmp_path / "report"), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {"parameters", "correlation", "residuals", "rms_error_before_pct", "rms_error_after_pct"}
    nut = data["parameters"]["nut.axial"]
    assert set(nut) >= {"initial", "value", "ci95", "identifiable"}
    assert nut["ci95"][0] <= 0.6 * 8e8 <= nut["ci95"][1]
    assert {"measured_hz", "initial_hz", "updated_hz", "mac"} <= set(data["residuals"][0])
    assert all(r["mac"] > 0.9 for r in data["residuals"])  # paired by MAC, and well
    assert data["rms_error_after_pct"] < 0.5 < data["rms_error_before_pct"]
    updated = load_machine(tmp_path / "updated.toml")
    assert updated.nut.axial == pytest.approx(nut["value"])
    text = (tmp_path / "updated.toml").read_text()
    assert "calibrated by bs-pin calibrate" in text and "# fitted from 8e+08" in text
    for name in ("index.html", "residuals.png", "correlation.png", "mac.png", "calibration.json", "updated.toml"):
        assert (tmp_path / "report" / name).exists(), name
    assert "Identified values against the catalogue values" in (tmp_path / "report" / "index.html").read_text()
    # what the fit leaves uncertain, as the fitted machine's [uncertainty]: the joint lognormal of
    # the fitted parameters, medians the fitted values, its log covariance the fit's (so the nut's
    # 95 % interval is ~ exp(+-1.96 sd)); a prediction with it carries the calibration's uncertainty
    (joint,) = updated.uncertainty
    assert joint.fields == ("nut.axial", "bearing.axial", "guides.normal", "guides.lateral")
    np.testing.assert_allclose(np.exp(joint.mu), [data["parameters"][f]["value"] for f in joint.fields], rtol=1e-12)
    cov = np.array(joint.cov)
    assert np.all(np.linalg.eigvalsh(cov) > 0)
    lo, hi = nut["ci95"]
    assert math.log(hi / lo) == pytest.approx(2 * 1.96 * math.sqrt(cov[0, 0]), rel=0.1)
    assert main(["uncertainty", "--machine", str(tmp_path / "updated.toml"), "--samples", "8", "--points", "3",
                 "--support", "fixed-fixed", "--json"]) == 0
    run = json.loads(capsys.readouterr().out)
    assert set(run["supports"]["fixed-fixed"]["sobol"]["min_feed_mode_hz"]["ST"]) == {
        "correlated(nut.axial, bearing.axial, guides.normal, guides.lateral)"}


def test_cli_calibrate_text_output_names_verdicts(measured, capsys) -> None:
    assert main(["calibrate", "--measured", str(measured / "modes.csv"), "--fit", "nut.axial", "bearing.axial",
                 "guides.normal", "--starts", "2"]) == 0
    out = capsys.readouterr().out
    assert "rms frequency error" in out and "95 % interval" in out and "singular values" in out


def test_cli_calibrate_bad_row_is_one_line_with_file_and_line(tmp_path, capsys) -> None:
    (tmp_path / "m.csv").write_text(f"{HEADER}\nfixed-fixed,0.5,,,,feed,-3,\n")
    assert main(["calibrate", "--measured", str(tmp_path / "m.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"bs-pin: error: {tmp_path}/m.csv:2: frequency_hz = '-3': must be a finite frequency > 0 [Hz]"
