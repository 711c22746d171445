"""The examples are real programs (scikit-fem style): each is run here and a number it
computes is checked; the README's Python quickstart is examples/quickstart.py, verbatim."""

from __future__ import annotations

import os
import re
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bs_pin

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


@pytest.fixture
def in_tmp(tmp_path: Path):
    """Run with a fresh working folder: the examples write their PNG there."""
    old = Path.cwd()
    os.chdir(tmp_path)
    try:
        yield tmp_path
    finally:
        os.chdir(old)


def test_quickstart_prints_the_feed_mode_and_writes_its_plot(in_tmp: Path, capsys) -> None:
    import matplotlib

    matplotlib.use("Agg")
    namespace = runpy.run_path(str(EXAMPLES / "quickstart.py"))
    result, sweep = namespace["result"], namespace["sweep"]
    assert result.feed_mode_hz == pytest.approx(140.07, abs=0.005)  # docs/model.md, s = 0.75 m
    assert result.feed_mode_number == result.feed_mode + 1
    out = capsys.readouterr().out
    assert f"feed mode #{result.feed_mode_number}: 140.07 Hz" in out and "236.1 N/um" in out
    # the sweep's point at s = 0.75 m is the single analysis
    strokes = namespace["strokes"]
    i = int(np.argmin(np.abs(strokes - 0.75)))
    assert strokes[i] == pytest.approx(0.75)
    assert sweep.feed_mode_hz[i] == pytest.approx(result.feed_mode_hz, rel=1e-9)
    assert (in_tmp / "quickstart.png").stat().st_size > 10_000


def test_readme_quickstart_is_the_example_verbatim() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Use it from Python", 1)[1]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block, "README: no python block under 'Use it from Python'"
    assert block.group(1) == (EXAMPLES / "quickstart.py").read_text(encoding="utf-8")


def test_compare_supports_finds_fixed_fixed_stiffer_everywhere(in_tmp: Path, capsys) -> None:
    namespace = runpy.run_path(str(EXAMPLES / "compare_supports.py"))
    results = namespace["main"]([])
    ff, fl = results[("fixed-fixed", False)], results[("fixed-floating", False)]
    assert np.all(ff.static_axial_stiffness_n_per_m > fl.static_axial_stiffness_n_per_m)
    # the paper's Fig. 3: fixed-fixed is weakest mid-span, fixed-floating at the floating end
    strokes = ff.strokes_m
    assert 0.6 < strokes[np.argmin(ff.static_axial_stiffness_n_per_m)] < 1.0
    assert strokes[np.argmin(fl.static_axial_stiffness_n_per_m)] == strokes[-1]
    # a workpiece lowers the feed mode
    assert np.all(results[("fixed-fixed", True)].feed_mode_hz < ff.feed_mode_hz)
    assert "lowest stiffness" in capsys.readouterr().out
    assert (in_tmp / "compare_supports.png").exists()


def test_own_urdf_matches_the_textbook_two_mass_chain(capsys) -> None:
    namespace = runpy.run_path(str(EXAMPLES / "own_urdf.py"))
    result = namespace["main"]([])
    axial = [j for j in range(len(result.frequencies_hz)) if result.mode_info(j).kind == "axial"]
    np.testing.assert_allclose(result.frequencies_hz[axial], namespace["textbook_axial_hz"](), rtol=1e-9)
    k1, k2 = namespace["K1"], namespace["K2"]
    assert result.static_axial_stiffness_n_per_m == pytest.approx(1.0 / (1.0 / k1 + 1.0 / k2), rel=1e-9)


@pytest.mark.slow
def test_own_urdf_on_a_ur_arm_when_example_robot_data_is_there() -> None:
    from .engines.test_robot_generic import MISSING

    if MISSING:
        pytest.skip(MISSING)
    out = subprocess.run([sys.executable, str(EXAMPLES / "own_urdf.py"), "--arm", "ur5"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "ur5: first frequencies" in out.stdout


def test_the_public_api_is_what_the_docs_promise() -> None:
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", bs_pin.__version__)
    for name in ("load_machine", "reference_machine", "Machine", "Workpiece", "build_layout", "analyse",
                 "sweep", "crosscheck", "BsPinError", "__version__"):
        assert name in bs_pin.__all__ and hasattr(bs_pin, name), name
    assert all(hasattr(bs_pin, name) for name in bs_pin.__all__)
    for error in (bs_pin.ConfigError, bs_pin.StrokeError, bs_pin.WorkpieceError, bs_pin.UrdfError,
                  bs_pin.ModelError):
        assert issubclass(error, bs_pin.BsPinError)


def test_version_after_install() -> None:
    out = subprocess.run([sys.executable, "-c", "import bs_pin; print(bs_pin.__version__)"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == bs_pin.__version__


@pytest.mark.parametrize("module", ["bs_pin.solvers.analysis", "bs_pin.solvers.sweep"])
def test_docstring_examples(module: str) -> None:
    import doctest
    import importlib

    failures, tried = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert tried > 0 and failures == 0


def test_input_errors_share_one_shape() -> None:
    """A machine file's and a measured file's errors are both FieldErrors: field, value, what
    is allowed, where."""
    for error in (bs_pin.ConfigError, bs_pin.MeasurementError):
        err = error("nut.axial", 800, "must be > 0 [N/m]", "f.toml:3")
        assert isinstance(err, bs_pin.FieldError) and isinstance(err, bs_pin.BsPinError)
        assert (err.field, err.value, err.allowed, err.where) == ("nut.axial", 800, "must be > 0 [N/m]", "f.toml:3")
        assert str(err) == "f.toml:3: nut.axial = 800: must be > 0 [N/m]"
    assert not issubclass(bs_pin.MeasurementError, bs_pin.ConfigError)


@pytest.mark.slow
def test_the_uncertainty_example_bands_the_answers_and_names_what_matters(in_tmp: Path, capsys) -> None:
    """The nut decides the stiffness minimum's spread on fixed-fixed; the nominal value lies in
    its band; the probability is a probability."""
    namespace = runpy.run_path(str(EXAMPLES / "uncertainty.py"))
    data = namespace["main"](["--samples", "64"])
    out = capsys.readouterr().out
    for support, d in data["supports"].items():
        k = d["min_static_axial_stiffness_n_per_m"]
        assert k["p5"] < k["nominal"] < k["p95"]
        assert f"{support}: min stiffness {k['nominal'] / 1e6:.1f} N/um" in out
        assert 0.0 <= d["requirements"][0]["probability"] <= 1.0
    st = data["supports"]["fixed-fixed"]["sobol"]["min_static_axial_stiffness_n_per_m"]["ST"]
    assert max(st, key=st.get) == "nut.axial"
    assert (in_tmp / "uncertainty_bands.png").stat().st_size > 10_000


@pytest.mark.slow
def test_the_refined_map_is_the_study_backends_and_near_the_three_block_one(in_tmp: Path, capsys) -> None:
    """examples/refined_map.py: a refined placement map through sweep(..., modes=False), each
    placement as the full banded path finds it, within a percent of the paper's map here."""
    from bs_pin.model.layout import build_layout_batch
    from bs_pin.solvers import banded
    from bs_pin.solvers.plan import plan_of

    namespace = runpy.run_path(str(EXAMPLES / "refined_map.py"))
    maps = namespace["main"](["--segments", "26", "--grid", "5", "3"])
    refined, three = maps["N = 26"], maps["three blocks"]
    assert refined.shape == (3, 5) and np.max(np.abs(refined / three - 1)) < 0.01
    m = bs_pin.reference_machine()
    stroke = 0.6 * m.stroke.min + 0.4 * m.stroke.max
    half_u, half_v = m.table.size[0] / 2 - m.workpiece.side / 2, m.table.size[1] / 2 - m.workpiece.side / 2
    corner = bs_pin.Workpiece(m.workpiece.mass, (half_u, -half_v), m.workpiece.side)
    batch = build_layout_batch(m, [stroke], "fixed-fixed", [corner], 26)
    full = banded.lowest_modes(plan_of(batch, m, m.workpiece.side), batch)
    assert refined[0, -1] == pytest.approx(full.feed_mode_hz[0], rel=1e-9)
    out = capsys.readouterr().out
    assert "placements needed the banded path" in out and (in_tmp / "refined_map.png").exists()
