"""The scripts are examples a user runs: each one runs, and says what it should."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def run(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
def test_bench_json_has_the_contract_keys_and_sane_ratios() -> None:
    out = run(str(SCRIPTS / "bench_sweep.py"), "--strokes", "40", "--grid", "5", "--repeats", "1", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert set(data) >= {"configs", "naive_s_per_config", "fast_s_per_config", "lapack_s_per_config"}
    assert data["configs"] == 2 * (40 + 25)
    assert data["fast_s_per_config"] < data["naive_s_per_config"]
    refined = {"refined_n", "refined_s_per_config", "dense_refined_s_per_config", "n1000_s_per_config"}
    assert set(data) >= refined and data["refined_n"] == 33
    assert all(data[key] > 0 for key in refined)
    floors = {f"{p}_{k}_s_per_config" for p in ("floor", "floor_n100") for k in ("banded_lapack", "dense_subset", "ritz")}
    assert set(data) >= floors and all(data[key] > 0 for key in floors)
    study = {"study_refined_s_per_config", "study_n100_s_per_config", "study_fast_s_per_config"}
    assert set(data) >= study | {"study_refined_over_fast", "study_n100_over_fast", "study_kernel"}
    assert all(data[key] > 0 for key in study)
    assert data["study_refined_over_fast"] == pytest.approx(data["study_refined_s_per_config"] / data["study_fast_s_per_config"])


@pytest.mark.slow
def test_the_sobol_indices_converge_on_the_quadrature_as_n_grows() -> None:
    """scripts/sobol_convergence.py: the bootstrap intervals narrow from N = 64 to 256, and the
    first-order indices lie within them (and 0.05) of the 10 x 10 quadrature of the same model."""
    out = run(str(SCRIPTS / "sobol_convergence.py"), "--max", "256", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    rows, reference = data["rows"], data["quadrature_S1"]
    assert [r["base_samples"] for r in rows] == [64, 128, 256]
    for field in ("nut.axial", "table.mass"):
        conf = [r["S1_conf"][field] for r in rows]
        assert conf[2] < conf[1] < conf[0]
        last = rows[-1]
        assert abs(last["S1"][field] - reference[field]) < last["S1_conf"][field] + 0.05


def test_committed_urdf_models_are_current() -> None:
    out = run(str(SCRIPTS / "generate_urdf_models.py"), "--check")
    assert out.returncode == 0, out.stderr


@pytest.mark.slow
def test_profile_script_names_the_eigensolver() -> None:
    out = run(str(SCRIPTS / "profile_sweep.py"), "--strokes", "200")
    assert out.returncode == 0, out.stderr
    assert "per configuration" in out.stdout and "eig" in out.stdout


@pytest.mark.slow
def test_robot_demo_runs() -> None:
    from .engines.test_robot_generic import MISSING

    if MISSING:
        pytest.skip(MISSING)
    out = run(str(SCRIPTS / "robot_demo.py"))
    assert out.returncode == 0, out.stderr
    assert "Hz" in out.stdout


@pytest.mark.slow
def test_fe_check_runs() -> None:
    pytest.importorskip("openseespy.opensees", reason="OpenSeesPy is not installed (make test installs it)")
    out = run(str(SCRIPTS / "fe_check.py"), "--points", "3")  # both ends and the middle: the script runs
    assert out.returncode == 0, out.stderr
    assert "feed-mode frequency" in out.stdout


def test_golden_outputs_compare_holds_text_exactly_and_long_numbers_to_their_tolerance(tmp_path) -> None:
    """The comparison of scripts/golden_outputs.py: a date or a run time may change, a long
    number within rtol, nothing else (a short number, a word, a missing file)."""
    sys.path.insert(0, str(SCRIPTS))
    try:
        import golden_outputs as golden
    finally:
        sys.path.pop(0)
    long_a, long_b = "236.07231452874711", "236.07231452874745"  # 1.4e-15 apart
    assert golden.compare_texts(f"k = {long_a} N/m", f"k = {long_b} N/m", 1e-12)[0] == []
    assert golden.compare_texts(f"k = {long_a} N/m", f"k = {long_b} N/m", 1e-16)[0] != []
    assert golden.compare_texts("k = 236.1 N/um", "k = 236.2 N/um", 1e-2)[0] != []  # printed short: exact
    assert golden.compare_texts("feed mode #3", "feed mode #4", 1.0)[0] != []
    assert golden.compare_texts("axial", "lateral", 1.0)[0][0].startswith("text:")
    old, new = tmp_path / "old", tmp_path / "new"
    for folder, date, seconds in ((old, "2026-12-19T10:00:00", 1.5), (new, "2026-12-20T11:00:00", 2.5)):
        (folder / "report").mkdir(parents=True)
        (folder / "report" / "x.json").write_text(f'{{"date": "{date}", "seconds": {seconds}, "k": 1.0}}')
    assert golden.compare(old, new, 1e-12) == 0
    (new / "report" / "x.json").write_text('{"date": "x", "seconds": 1, "k": 2.0}')
    assert golden.compare(old, new, 1e-12) == 1
    (tmp_path / "empty").mkdir()  # a run that wrote nothing (its commands not found) is no match
    assert golden.compare(tmp_path / "empty", tmp_path / "empty", 1e-12) == 1
