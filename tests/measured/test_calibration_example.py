"""The worked example of the calibration ships and runs: scripts/make_test_data.py writes the
files of examples/calibrate/, examples/calibrate_synthetic.py goes FRFs -> EMA -> fit."""

from __future__ import annotations

import os
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bs_pin.cli.main import main
from bs_pin.measured.measurements import read_frf_uff, read_modal_table

ROOT = Path(__file__).resolve().parents[2]
pytest.importorskip("pyuff", reason="pyuff is not installed (make test installs the calibrate extra)")
pytest.importorskip("sdypy.EMA", reason="sdypy-EMA is not installed (make test installs the calibrate extra)")


@pytest.mark.slow
def test_the_example_recovers_the_offsets_from_emas_and_a_modal_table(tmp_path, capsys) -> None:
    old = Path.cwd()
    os.chdir(tmp_path)
    try:
        namespace = runpy.run_path(str(ROOT / "examples" / "calibrate_synthetic.py"))
    finally:
        os.chdir(old)
    fit, true = namespace["fit"], namespace["true"]
    calibration = namespace["calibration"]
    for p in fit.parameters:
        lo, hi = p.ci95
        assert lo <= calibration.parameter_value(true, p.name) <= hi, p.name
    assert fit.rms_after_pct < 0.3 < fit.rms_before_pct
    assert "EMA fixed-fixed, stroke 0.3 m" in capsys.readouterr().out
    assert (tmp_path / "ema-stability.png").stat().st_size > 10_000


def table_cells(path: Path) -> list[tuple[str, float]]:
    """A CSV's cells in order: (the text, or "#" for a number; its value, or 0)."""
    cells = []
    for line in path.read_text().splitlines():
        for cell in line.split(",") if not line.startswith("#") else [line]:
            try:
                cells.append(("#", float(cell)))
            except ValueError:
                cells.append((cell, 0.0))
    return cells


@pytest.mark.slow
def test_the_shipped_files_are_what_the_script_writes(tmp_path) -> None:
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "make_test_data.py"), "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(ROOT / "src")})
    assert out.returncode == 0, out.stderr
    shipped = ROOT / "examples" / "calibrate"
    assert (tmp_path / "sensors.toml").read_text() == (shipped / "sensors.toml").read_text()
    # the numbers come from LAPACK, whose last bits depend on the CPU's kernels: compared at the
    # spread measured over OPENBLAS_CORETYPE Haswell, Sandybridge, Prescott, Zen and the default
    # (frequencies 4e-12 relative; shapes 2e-7 of the file's largest value, from the nearly
    # repeated pair at 25.9 Hz, 1e-8 apart), the text beside them exactly
    for name, rtol, atol in (("modes.csv", 1e-9, 0.0), ("shapes.csv", 1e-9, 5e-6)):
        fresh, kept = table_cells(tmp_path / name), table_cells(shipped / name)
        assert [t for t, _ in fresh] == [t for t, _ in kept], name
        a, b = np.array([v for _, v in fresh]), np.array([v for _, v in kept])
        np.testing.assert_allclose(a, b, rtol=rtol, atol=atol * np.abs(b).max(), err_msg=name)
    for uff in sorted(shipped.glob("*.uff")):
        assert read_frf_uff(uff).frf.shape == read_frf_uff(tmp_path / uff.name).frf.shape


@pytest.mark.slow
def test_the_readme_walk_through_runs(tmp_path, capsys) -> None:
    """examples/calibrate/README.md: ema on a shipped FRF file, then calibrate with the shapes."""
    shipped = ROOT / "examples" / "calibrate"
    assert main(["ema", str(shipped / "frf-fixed-fixed-s1-60kg.uff"), "--stroke", "1.0", "--support", "fixed-fixed",
                 "--workpiece-mass", "60", "--sensors", str(shipped / "sensors.toml"),
                 "--out", str(tmp_path / "ema.csv")]) == 0
    assert any(r.mode == "feed" for r in read_modal_table(tmp_path / "ema.csv"))
    assert main(["calibrate", "--measured", str(shipped / "modes.csv"), "--sensors", str(shipped / "sensors.toml"),
                 "--shapes", str(shipped / "shapes.csv"), "-o", str(tmp_path / "updated.toml"),
                 "--report", str(tmp_path / "report")]) == 0
    out = capsys.readouterr().out
    assert "not separated: bearing.axial, nut.axial" in out
    assert (tmp_path / "report" / "index.html").exists()


@pytest.mark.slow
def test_ema_takes_the_files_own_lines_as_its_band(tmp_path, capsys) -> None:
    """A file whose lines stop at 599.75 Hz is analysed with no --band; a band partly outside
    the lines is clipped with a note; one wholly outside is refused in one line."""
    from dataclasses import replace

    from bs_pin.report.measured_files import write_frf_uff

    full = read_frf_uff(ROOT / "examples" / "calibrate" / "frf-fixed-fixed-s0.5.uff")
    grid = np.arange(0.0, 599.751, 0.25)
    frf = np.array([np.interp(grid, full.frequencies_hz, h.real) + 1j * np.interp(grid, full.frequencies_hz, h.imag)
                    for h in full.frf])
    short = tmp_path / "short.uff"
    write_frf_uff(short, replace(full, frequencies_hz=grid, frf=frf))
    assert read_frf_uff(short).frequencies_hz[-1] == 599.75
    args = ["ema", str(short), "--stroke", "0.5", "--support", "fixed-fixed"]
    assert main([*args, "--out", str(tmp_path / "a.csv")]) == 0
    found = [r.frequency_hz for r in read_modal_table(tmp_path / "a.csv")]
    assert len(found) >= 2 and max(found) < 599.75
    capsys.readouterr()
    assert main([*args, "--band", "5", "800", "--out", str(tmp_path / "b.csv")]) == 0
    assert "bs-pin: note: --band = [5, 800] Hz clipped to the measured lines: [5, 599.75] Hz" in capsys.readouterr().err
    assert main([*args, "--band", "650", "800", "--out", str(tmp_path / "c.csv")]) == 2
    assert capsys.readouterr().err.strip() == ("bs-pin: error: --band = [650, 800] Hz: lies outside the measured "
                                               "lines [0, 599.75] Hz")
    assert not (tmp_path / "c.csv").exists()
