"""Dynamic stiffness (frf.py, cli_frf.py): modal sum vs direct solve, static limit, textbook SDOF."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Sequence

import numpy as np
import pytest

from bs_pin.cli import main as cli
from bs_pin.errors import BsPinError, ModelError
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import SUPPORTS, Machine
from bs_pin.solvers import frf
from bs_pin.solvers.analysis import analyse

from ..test_physics import single_body_layout

PATHS = ("multibody", "lumped")


# --------------------------------------------------------------------- CLI test harness
def run_cli(argv: Sequence[str]) -> int:
    """``bs-pin argv`` as ``cli.main`` runs it."""
    return cli.main(list(argv))


# ------------------------------------------------------------------------- the library
@pytest.fixture(scope="module")
def loaded(machine: Machine):
    """An off-centre workpiece: the moving centre of gravity is off the table centre."""
    layout = build_layout(machine, 0.6, "fixed-fixed", Workpiece(40.0, (0.2, -0.1), 0.15))
    return layout, analyse(layout, "lumped")


@pytest.mark.parametrize("path", PATHS)
def test_x_load_vector_is_the_systems_static_load(machine: Machine, path: str) -> None:
    layout = build_layout(machine, 0.9, "fixed-floating", Workpiece(60.0, (-0.25, 0.15), 0.15))
    system = analyse(layout, path).system
    np.testing.assert_array_equal(frf.table_load_vector(system, layout, "x"), system.load)
    y_load = frf.table_load_vector(system, layout, "y")
    assert y_load[system.labels.index(("table", "y"))] == 1.0 and np.count_nonzero(y_load) == 1


@pytest.mark.parametrize("direction", frf.DIRECTIONS)
def test_modal_sum_equals_the_direct_solve(loaded, direction: str) -> None:
    layout, result = loaded
    load = frf.table_load_vector(result.system, layout, direction)
    f = frf.frequency_grid(result.modes, 0.03, points=40)
    modal_h = frf.modal_receptance(result.modes, load, f, 0.03)
    direct_h = frf.direct_receptance(result.system.mass, result.system.stiffness, load, f, 0.03)
    np.testing.assert_allclose(modal_h, direct_h, rtol=1e-9, atol=0.0)


def test_damping_matrix_is_modal(loaded) -> None:
    _, result = loaded
    c = frf.modal_damping_matrix(result.system.mass, result.modes, 0.05)
    projected = result.modes.shapes.T @ c @ result.modes.shapes
    expected = np.diag(2 * 0.05 * 2 * np.pi * result.modes.frequencies_hz)
    np.testing.assert_allclose(projected, expected, atol=1e-9 * expected.max())


@pytest.mark.parametrize("direction", frf.DIRECTIONS)
def test_receptance_at_zero_is_the_static_compliance(loaded, direction: str) -> None:
    """The modal sum over all modes at w = 0 is g^T Phi diag(1/w_j^2) Phi^T g = g^T K^-1 g."""
    layout, result = loaded
    response = frf.frequency_response(result, layout, direction, 0.03, points=20)
    assert response.static_check_relative_difference < 1e-9
    if direction == "x":
        assert response.static_stiffness_in_direction_n_per_m == pytest.approx(result.static_axial_stiffness_n_per_m, rel=1e-12)
    assert response.min_dynamic_stiffness_n_per_m < response.static_stiffness_in_direction_n_per_m


@pytest.mark.parametrize("zeta", [0.01, 0.05, 0.3])
def test_single_spring_mass_gives_the_textbook_peak(zeta: float) -> None:
    """x of one mass on one spring: |H(w_n)| = 1/(2 zeta k); max |H| = 1/(2 zeta sqrt(1-zeta^2) k)
    at w_n sqrt(1 - 2 zeta^2)."""
    m, k = 12.0, 3.0e6
    layout = single_body_layout(m, (0.3, 0.5, 0.7), (k, 5.0e6, 7.0e6, 1.1e3, 1.3e3, 1.7e3))
    result = analyse(layout, "lumped")
    f_n = math.sqrt(k / m) / (2 * math.pi)
    load = frf.table_load_vector(result.system, layout, "x")
    h_n = frf.modal_receptance(result.modes, load, np.array([f_n]), zeta)[0]
    assert abs(h_n) == pytest.approx(1 / (2 * zeta * k), rel=1e-12)
    response = frf.frequency_response(result, layout, "x", zeta, points=10)
    assert response.min_dynamic_stiffness_n_per_m == pytest.approx(2 * zeta * math.sqrt(1 - zeta**2) * k,
                                                                   rel=1e-9)
    assert response.min_frequency_hz == pytest.approx(f_n * math.sqrt(1 - 2 * zeta**2), rel=1e-6)


@pytest.mark.parametrize("support", SUPPORTS)
@pytest.mark.parametrize("stroke", [0.2, 0.75, 1.3])
def test_minimum_along_x_is_at_the_feed_mode(machine: Machine, support: str, stroke: float) -> None:
    """The dynamic stiffness along x is least at the feed mode's damped peak, f_n sqrt(1 - 2 zeta^2):
    9.0e-4 below f_n at zeta = 0.03, a shift the tolerance must see. Measured off the damped
    peak by at most 1.5e-5 (the other modes' tails, s = 0.2 m fixed-fixed the worst)."""
    zeta = 0.03
    layout = build_layout(machine, stroke, support)
    result = analyse(layout, "lumped")
    response = frf.frequency_response(result, layout, "x", zeta, points=50)
    damped_peak = result.feed_mode_hz * math.sqrt(1 - 2 * zeta**2)
    assert response.min_frequency_hz == pytest.approx(damped_peak, rel=5e-5)
    assert abs(response.min_frequency_hz / result.feed_mode_hz - 1) > 5e-4  # the shift is seen
    load = frf.table_load_vector(result.system, layout, "x")
    assert frf.dominant_mode(result.modes, load, response.min_frequency_hz, 0.03) == result.feed_mode


def test_grid_holds_every_damped_resonance(loaded) -> None:
    _, result = loaded
    f = frf.frequency_grid(result.modes, 0.03, points=10)
    for f_j in result.modes.frequencies_hz:
        assert np.any(np.isclose(f, f_j * math.sqrt(1 - 2 * 0.03**2), rtol=1e-15))
    assert np.all(np.diff(f) > 0) and f[-1] == pytest.approx(frf.default_f_max_hz(result.modes))


def test_rigid_mode_is_refused() -> None:
    layout = single_body_layout(2.0, (0.1, 0.1, 0.1), (1e6, 0.0, 1e6, 1e3, 1e3, 1e3))
    result = analyse(layout, "lumped")
    with pytest.raises(ModelError, match="rigid-body"):
        frf.frequency_response(result, layout, "x")


@pytest.mark.parametrize("check, bad", [(frf.check_damping_ratio, 0.0), (frf.check_damping_ratio, 1.0),
                                        (frf.check_damping_ratio, math.nan), (frf.check_points, 9),
                                        (frf.check_f_max, 0.0), (frf.check_f_max, math.inf)])
def test_bad_parameters_name_the_value(check, bad) -> None:
    with pytest.raises(BsPinError, match=f"value = {bad!r}"):
        check(bad, "value")


# ------------------------------------------------------------------------------ the CLI
@pytest.mark.slow
def test_frf_cli_writes_csv_and_png(tmp_path: Path, capsys) -> None:
    table, plot = tmp_path / "frf.csv", tmp_path / "frf.png"
    assert run_cli(["frf", "--stroke", "0.9", "--direction", "x", "z", "--points", "30",
                    "--csv", str(table), "--png", str(plot)]) == 0
    out = capsys.readouterr().out
    assert "min |F/X|" in out and "feed mode" in out
    with table.open(encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == ["frequency_hz", "receptance_m_per_n_x", "phase_deg_x", "dynamic_stiffness_n_per_m_x",
                       "receptance_m_per_n_z", "phase_deg_z", "dynamic_stiffness_n_per_m_z"]
    data = np.array(rows[1:], dtype=float)
    assert len(data) >= 30 and np.all(np.diff(data[:, 0]) > 0)
    np.testing.assert_allclose(data[:, 1] * data[:, 3], 1.0, rtol=1e-12)
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.stat().st_size > 20_000


def test_frf_cli_json_matches_the_library(capsys, machine: Machine) -> None:
    assert run_cli(["frf", "--stroke", "0.5", "--support", "fixed-floating", "--workpiece-mass", "30",
                    "--workpiece-at", "0.1", "0.1", "--zeta", "0.05", "--path", "lumped", "--json",
                    "--segments", "3"]) == 0
    data = json.loads(capsys.readouterr().out)
    layout = build_layout(machine, 0.5, "fixed-floating", Workpiece(30.0, (0.1, 0.1), 0.15))
    expected = frf.frequency_response(analyse(layout, "lumped"), layout, "x", 0.05)
    x = data["directions"]["x"]
    assert x["min_dynamic_stiffness_n_per_m"] == pytest.approx(expected.min_dynamic_stiffness_n_per_m,
                                                               rel=1e-9)
    assert x["min_at_hz"] == pytest.approx(expected.min_frequency_hz, rel=1e-6)
    assert x["static_check_relative_difference"] < 1e-9 and data["zeta"] == 0.05


@pytest.mark.parametrize("flag, value", [("--zeta", "0"), ("--zeta", "1"), ("--zeta", "-0.2"),
                                         ("--points", "9"), ("--f-max", "0"), ("--f-max", "-50")])
def test_frf_cli_bad_flag_exits_2_naming_it(capsys, flag: str, value: str) -> None:
    assert run_cli(["frf", "--stroke", "0.9", flag, value]) == 2
    err = capsys.readouterr().err
    given = repr(int(value)) if flag == "--points" else repr(float(value))
    assert err.startswith(f"bs-pin: error: {flag} = {given}: must") and err.count("\n") == 1


def test_frf_cli_bad_direction_exits_2(capsys) -> None:
    # argparse's own error: SystemExit(2) from a plain parser, or 2 returned by a main() that
    # turns parser errors into its one-line form
    try:
        code = run_cli(["frf", "--stroke", "0.9", "--direction", "w"])
    except SystemExit as stop:
        code = stop.code
    assert code == 2 and "--direction" in capsys.readouterr().err


@pytest.mark.slow
def test_a_dense_frf_that_would_not_fit_says_what_to_do_and_the_viewer_needs_no_dense_model(
        capsys, monkeypatch, tmp_path) -> None:
    """A screw too fine for the memory on a dense path is refused naming the need and the way out
    (frf: its banded path), before any model is built; the viewer of that screw builds no dense
    model (the banded path's modes, no Pinocchio Data) and writes its page within the limit."""
    monkeypatch.setenv("BS_PIN_MEMORY_LIMIT", "500 MB")
    assert run_cli(["frf", "--stroke", "0.5", "--segments", "100", "--path", "multibody"]) == 2
    assert capsys.readouterr().err == (
        "bs-pin: error: frf on the multibody path at 606 coordinates needs about 14.7 GB, more than the 500 MB "
        "allowed (BS_PIN_MEMORY_LIMIT): use --path banded (O(N) memory) or fewer screw segments\n")
    page = tmp_path / "view.html"
    assert run_cli(["view", "--stroke", "0.5", "--segments", "100", "--no-browser", "--html", str(page)]) == 0
    assert "feed mode" in capsys.readouterr().out and page.stat().st_size > 1e5


# ------------------------------------------------------------- the lowest modes only (banded)
@pytest.fixture(scope="module")
def refined_pair(machine: Machine):
    layout = build_layout(machine, 0.5, "fixed-fixed", None, 32)
    return layout, analyse(layout, "multibody"), analyse(layout, "banded")


@pytest.mark.parametrize("direction", ["x", "y", "z"])
def test_the_lowest_modes_and_the_static_residual_give_the_full_response(refined_pair, direction: str) -> None:
    """The banded path's modes (up to 1.36 kHz here) and the static part of the rest against the
    modal sum over all 210 modes, up to 1 kHz: |H| within 2e-3 (measured 7.3e-4 at 1 kHz, 3.2e-5
    below 500 Hz: the quasi-static error grows as (f / f_missing)^2), the static stiffness to
    round-off, the minimum of |F/X| within 1e-5 (measured 3.3e-7)."""
    layout, dense, band = refined_pair
    assert dense.complete and not band.complete and len(band.modes.frequencies_hz) < 30
    grid = np.geomspace(5.0, 1000.0, 600)
    a = frf.frequency_response(dense, layout, direction, 0.03, frequencies_hz=grid)
    b = frf.frequency_response(band, layout, direction, 0.03, frequencies_hz=grid)
    error = np.abs(b.receptance_m_per_n / a.receptance_m_per_n - 1.0)
    assert error.max() < 2e-3 and error[grid < 500.0].max() < 1e-4
    assert b.static_stiffness_in_direction_n_per_m == pytest.approx(a.static_stiffness_in_direction_n_per_m, rel=1e-12)
    assert b.min_dynamic_stiffness_n_per_m == pytest.approx(a.min_dynamic_stiffness_n_per_m, rel=1e-5)
    assert b.min_frequency_hz == pytest.approx(a.min_frequency_hz, rel=1e-4)
    # the residual is what the found modes miss of the static compliance; H(0) with it is exact
    assert a.residual_m_per_n == 0.0 and a.modes_in_sum == len(dense.modes.frequencies_hz)
    assert 0.0 < b.residual_m_per_n < 1e-3 / b.static_stiffness_in_direction_n_per_m
    assert b.static_check_relative_difference == pytest.approx(b.residual_m_per_n * b.static_stiffness_in_direction_n_per_m,
                                                               rel=1e-9)
    h0 = frf.modal_receptance(band.modes, frf.table_load_vector(band.system, layout, direction), np.array([0.0]),
                              0.03, b.residual_m_per_n)[0]
    assert h0.real * b.static_stiffness_in_direction_n_per_m == pytest.approx(1.0, rel=1e-12) and h0.imag == 0.0


@pytest.mark.slow
def test_frf_of_a_fine_screw_takes_the_banded_path(capsys) -> None:
    """Above 64 screw bodies the default path is the banded one (O(N)); it says so, sums the
    modes below 1.5 f_max and agrees with a coarser refinement; up to 64 it is the dense sum."""
    out = {}
    for n in (48, 200):
        assert run_cli(["frf", "--stroke", "0.5", "--segments", str(n), "--points", "40", "--json"]) == 0
        out[n] = json.loads(capsys.readouterr().out)
    assert out[48]["all_modes"] and not out[200]["all_modes"]
    assert out[200]["f_max_hz"] == 1000.0 and max(out[200]["natural_frequencies_hz"]) > 1500.0
    assert out[200]["modes_in_sum"] == len(out[200]["natural_frequencies_hz"]) < 40
    a, b = out[48]["directions"]["x"], out[200]["directions"]["x"]
    assert b["min_dynamic_stiffness_n_per_m"] == pytest.approx(a["min_dynamic_stiffness_n_per_m"], rel=5e-3)
    assert run_cli(["frf", "--stroke", "0.5", "--segments", "200", "--points", "40"]) == 0
    assert "modal sum of the " in capsys.readouterr().out


def test_the_static_compliance_of_a_sparse_stiffness_is_the_dense_one() -> None:
    """The banded path's K is sparse: solved sparse, the same number; a free direction: inf."""
    import scipy.sparse

    from bs_pin import modal

    rng = np.random.default_rng(2)
    a = rng.normal(size=(30, 30))
    k = a @ a.T + 30 * np.eye(30)
    g = rng.normal(size=30)
    sparse = scipy.sparse.csr_matrix(k)
    assert modal.static_compliance(sparse, g) == pytest.approx(modal.static_compliance(k, g), rel=1e-12)
    free = scipy.sparse.csr_matrix(np.diag([1.0, 2.0, 0.0]))
    assert modal.static_compliance(free, np.array([1.0, 0.0, 1.0])) == math.inf
    assert modal.static_stiffness(free, np.array([1.0, 0.0, 1.0])) == 0.0


@pytest.mark.slow
def test_the_default_top_frequency_is_the_axis_range_for_a_refined_screw(capsys) -> None:
    """A refined screw's highest modes are its discretisation's (tens of kHz at N = 32): the grid
    stops at 1 kHz (1.2 x the 10th mode if that is higher); the three-block screw's at 1.2 x its
    highest mode, as always. Given --f-max wins on both."""
    tops = {}
    for argv in (["--segments", "32"], ["--segments", "3"], ["--segments", "32", "--f-max", "3 kHz"],
                 ["--segments", "200"]):
        assert run_cli(["frf", "--stroke", "0.5", "--points", "20", "--json", *argv]) == 0
        data = json.loads(capsys.readouterr().out)
        tops[" ".join(argv)] = (data["f_max_hz"], data["natural_frequencies_hz"])
    assert tops["--segments 32"][0] == 1000.0 and tops["--segments 200"][0] == 1000.0
    assert 1.2 * sorted(tops["--segments 32"][1])[9] < 1000.0 < max(tops["--segments 32"][1])
    f3 = tops["--segments 3"]
    assert f3[0] == pytest.approx(frf.F_MAX_OVER_HIGHEST_MODE * max(f3[1]), rel=1e-12)
    assert tops["--segments 32 --f-max 3 kHz"][0] == 3000.0
