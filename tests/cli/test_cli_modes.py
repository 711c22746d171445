"""`bs-pin modes`: the table a user reads and the JSON a script reads."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from bs_pin.solvers.analysis import analyse
from bs_pin.cli.main import main
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import Machine


def test_modes_json_is_one_object_with_the_contract_keys(capsys, machine: Machine) -> None:
    assert main(["modes", "--stroke", "0.9", "--support", "fixed-floating", "--workpiece-mass", "60",
                 "--count", "6", "--json", "--segments", "3"]) == 0
    data = json.loads(capsys.readouterr().out)
    expected = analyse(build_layout(machine, 0.9, "fixed-floating", Workpiece(60.0, (0.0, 0.0), 0.15)), "lumped")
    np.testing.assert_allclose(data["frequencies_hz"], expected.modes.frequencies_hz, rtol=1e-9)
    assert len(data["frequencies_hz"]) == 24 and data["frequencies_hz"] == sorted(data["frequencies_hz"])
    assert data["feed_mode_hz"] == pytest.approx(expected.feed_mode_hz, rel=1e-9)
    assert data["static_axial_stiffness_n_per_m"] == pytest.approx(expected.static_axial_stiffness_n_per_m, rel=1e-9)
    assert len(data["modes"]) == 6
    for mode in data["modes"]:
        assert set(mode) >= {"index", "frequency_hz", "kind", "energy_fractions"}
        assert sum(mode["energy_fractions"].values()) == pytest.approx(1.0)
        assert mode["kind"] in ("axial", "lateral y", "lateral z", "torsion", "table rocking")


def test_feed_mode_is_axial_and_table_dominated(capsys) -> None:
    assert main(["modes", "--stroke", "0.75", "--json", "--count", "24"]) == 0
    data = json.loads(capsys.readouterr().out)
    feed = data["modes"][data["feed_mode_index"] - 1]
    assert feed["kind"] == "axial" and feed["feed"]
    assert feed["energy_fractions"]["table"] > 0.5
    # refined by default: at s = 0.75 m the feed mode (139.6 Hz) is the lowest, the screw's first
    # bending pair (146.9 Hz) next; the three-block screw put "lateral" modes at 60.5 Hz below it,
    # and marks them as outside its validity
    assert data["segments"] > 3 and data["modes"][0]["feed"] and data["modes"][1]["kind"].startswith("lateral")
    assert main(["modes", "--stroke", "0.75", "--json", "--segments", "3"]) == 0
    paper = json.loads(capsys.readouterr().out)
    assert paper["modes"][0]["kind"].startswith("lateral") and not paper["modes"][0]["valid"]


@pytest.mark.slow
def test_modes_table_marks_the_feed_mode(capsys) -> None:
    assert main(["modes", "--stroke", "0.75", "--count", "3"]) == 0
    out = capsys.readouterr().out
    assert "N/um" in out and "<- feed" in out and "lateral" in out


@pytest.mark.slow
def test_help_runs_for_every_command() -> None:
    for command in ([], ["urdf"], ["modes"], ["crosscheck"]):
        run = subprocess.run([sys.executable, "-m", "bs_pin.cli", *command, "--help"], capture_output=True, text=True)
        assert run.returncode == 0 and "usage: bs-pin" in run.stdout


@pytest.mark.slow
def test_an_ill_conditioned_machine_is_warned_about_with_the_springs_named(capsys, tmp_path) -> None:
    from importlib import resources

    text = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text()
    machine = tmp_path / "stiff-guides.toml"
    machine.write_text(text.replace("normal = 8.0e8", "normal = 1.0e15", 1))
    # 1e15 N/m is far beyond any guide block: a research case, let through with a warning; the
    # spread is the three-block model's (its 22 Hz block rocking against the guides' 1e15; the
    # refined screw's lowest mode is 3.5x higher and its spread below the 1e8 of the warning)
    assert main(["modes", "--machine", str(machine), "--stroke", "0.9", "--count", "1", "--allow-implausible",
                 "--segments", "3"]) == 0
    err = capsys.readouterr().err
    assert err.startswith("bs-pin: warning: implausible, let through: guides.normal = 1e+15 N/m")
    assert "bs-pin: warning: ill-conditioned model" in err and "guide_1 k_z = 1e+15" in err
    assert main(["modes", "--stroke", "0.9", "--count", "1"]) == 0
    assert "warning" not in capsys.readouterr().err  # the reference machine is well conditioned


def test_an_extreme_stiffness_spread_is_not_mistaken_for_a_free_body() -> None:
    """Issue: nut tilt 1e13 and guides 1e4 gave 'table is free to move along rx' although the
    soft mode is elastic (1.96 Hz): the springs' geometry (lever arms) holds every motion."""
    import dataclasses

    from bs_pin.solvers.analysis import check_layout, free_motions
    from bs_pin.errors import ModelError
    from bs_pin.model.layout import build_layout
    from bs_pin.model.machine import reference_machine

    m = reference_machine()
    m = dataclasses.replace(m, nut=dataclasses.replace(m.nut, model="diagonal", tilt=1e13),
                            guides=dataclasses.replace(m.guides, normal=1e4, lateral=1e4))
    layout = build_layout(m, 0.75)
    assert free_motions(layout).shape[1] == 0
    with pytest.raises(ModelError, match="ill-conditioned model: eigenvalue spread 1.0.e\\+14 is too large") as info:
        check_layout(layout)
    assert "nut k_ry = 1e+13" in str(info.value) and "k_z = 1e+04" in str(info.value)
    assert "free to move" not in str(info.value)
    # a body that is free by geometry is still named as free
    ref = reference_machine()
    free = dataclasses.replace(ref, bearing=dataclasses.replace(ref.bearing, radial=0.0),
                               nut=dataclasses.replace(ref.nut, radial=0.0))
    assert free_motions(build_layout(free, 0.75)).shape[1] >= 1
    with pytest.raises(ModelError, match="free to move along"):
        check_layout(build_layout(free, 0.75))


def test_modes_exports_the_shapes_it_lists(tmp_path, capsys) -> None:
    import csv

    import numpy as np

    from bs_pin import analyse, build_layout, reference_machine

    path = tmp_path / "shapes.csv"
    assert main(["modes", "--stroke", "0.75", "--count", "6", "--shapes", str(path), "--segments", "3"]) == 0
    rows = list(csv.reader(path.open()))
    result = analyse(build_layout(reference_machine(), 0.75))
    assert rows[0][:4] == ["body", "coordinate", "unit", f"mode1_{result.frequencies_hz[0]:.6g}hz"]
    assert len(rows) == 1 + len(result.labels) and len(rows[0]) == 3 + 6
    phi = np.array([[float(v) for v in r[3:]] for r in rows[1:]])
    np.testing.assert_allclose(phi.T @ result.system.mass @ phi, np.eye(6), atol=1e-10)  # mass-normalised
    assert {r[2] for r in rows[1:]} == {"m/sqrt(kg)", "rad/sqrt(kg)"}


@pytest.mark.parametrize("v", ["-1e-05", "-2.5E-3", "-.1", "-0"])
def test_a_negative_number_in_any_notation_is_a_value_not_an_option(capsys, v: str) -> None:
    """argparse's own pattern took -1e-05 for an option: ``--workpiece-at 0 -1e-05`` was refused."""
    assert main(["modes", "--stroke", "0.5", "--workpiece-mass", "10", "--workpiece-at", "0", v,
                 "--segments", "3", "--json", "--count", "1"]) == 0
    assert json.loads(capsys.readouterr().out)["workpiece"]["at_m"] == [0.0, float(v)]
    # a number with something after it is a value with a (here unknown) unit, named as such
    assert main(["modes", "--stroke", "0.5", "--workpiece-at", "0", "-1e-05x", "--segments", "3"]) == 2
    assert "argument --workpiece-at: '-1e-05x' is not a length" in capsys.readouterr().err
    assert main(["modes", "--stroke", "0.5", "--workpiece-at", "0", "-x", "--segments", "3"]) == 2
    assert "expected 2 arguments" in capsys.readouterr().err


def _modes_json(capsys, argv: list[str]) -> dict:
    assert main(["modes", "--json", "--segments", "3", *argv]) == 0
    data = json.loads(capsys.readouterr().out)
    data.pop("provenance")  # the command line and the date differ
    return data


@pytest.mark.parametrize("si, with_units", [
    (["--stroke", "0.4"], ["--stroke", "400mm"]),
    (["--stroke", "0.4"], ["--stroke", "40 cm"]),
    (["--stroke", "0.75", "--workpiece-mass", "20", "--workpiece-at", "0", "-0.05"],
     ["--stroke", "750 mm", "--workpiece-mass", "20kg", "--workpiece-at", "0", "-50mm"]),
    (["--stroke", "0.75", "--workpiece-mass", "2", "--workpiece-side", "0.1"],
     ["--stroke", "0.75", "--workpiece-mass", "2000 g", "--workpiece-side", "100 mm"]),
])
def test_command_line_values_with_units_are_the_si_values(capsys, si: list[str], with_units: list[str]) -> None:
    """A length, mass or frequency with its unit gives the very same result as the SI number."""
    assert _modes_json(capsys, with_units) == _modes_json(capsys, si)


def test_a_frequency_with_a_unit(capsys) -> None:
    assert main(["frf", "--stroke", "0.75", "--segments", "3", "--f-max", "1.2kHz", "--points", "20", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["f_max_hz"] == 1200.0


@pytest.mark.parametrize("argv, message", [
    (["--stroke", "400"], "stroke = 400.0 m: must lie in [0.2, 1.3] m (in mm? lengths are in metres: 0.4 m, "
                          "or say '400 mm')"),
    (["--stroke", "0.4kg"], "argument --stroke: '0.4kg' is a mass, not a length [m]"),
    (["--stroke", "0.4", "--workpiece-mass", "20 mm"], "argument --workpiece-mass: '20 mm' is a length, not a mass [kg]"),
    (["--stroke", "0.4 parsecs x"], "argument --stroke: '0.4 parsecs x' is not a length: give a number in m, or one "
                                    "with a unit, e.g. '400 mm'"),
    (["--stroke", "2 m"], "stroke = 2.0 m: must lie in [0.2, 1.3] m"),
])
def test_a_value_in_the_wrong_unit_is_one_line_naming_it(capsys, argv: list[str], message: str) -> None:
    assert main(["modes", "--segments", "3", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"bs-pin: error: {message}") and err.count("\n") == 1, err


def _csv_rows(path) -> list[dict[str, str]]:
    import csv

    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_a_refined_stroke_study_equals_modes_at_every_stroke(capsys, tmp_path) -> None:
    """`bs-pin study stroke --segments 33` equals `bs-pin modes --segments 33` at every stroke:
    the feed mode and the static stiffness within 1e-9, the feed mode's number the same."""
    assert main(["study", "stroke", "--segments", "33", "--points", "5", "--out", str(tmp_path)]) == 0
    rows = _csv_rows(tmp_path / "stroke.csv")
    assert len(rows) == 10
    for row in rows:
        capsys.readouterr()
        assert main(["modes", "--segments", "33", "--stroke", row["stroke_m"], "--support", row["support"], "--json"]) == 0
        one = json.loads(capsys.readouterr().out)
        assert float(row["feed_mode_hz"]) == pytest.approx(one["feed_mode_hz"], rel=1e-9)
        assert float(row["static_axial_stiffness_n_per_um"]) * 1e6 == pytest.approx(one["static_axial_stiffness_n_per_m"],
                                                                                    rel=1e-9)
        assert int(row["feed_mode_number"]) == one["feed_mode_number"]


@pytest.mark.slow
def test_a_refined_mass_study_on_the_study_backend_equals_modes(capsys, tmp_path) -> None:
    """The mass study of a refined screw takes the study backend (feed mode and static stiffness
    only): each mass as `bs-pin modes` finds it, and `--segments auto` says which N."""
    assert main(["study", "mass", "--segments", "auto", "--points", "4", "--out", str(tmp_path)]) == 0
    said = capsys.readouterr().out
    n = int(said.split("screw: ")[1].split(" bodies")[0])
    assert n >= 8 and "the finest of both mountings" in said
    for row in _csv_rows(tmp_path / "mass.csv"):
        mass = float(row["workpiece_mass_kg"])
        extra = ["--workpiece-mass", row["workpiece_mass_kg"]] if mass > 0 else []
        assert main(["modes", "--segments", str(n), "--stroke", row["stroke_m"], "--support", row["support"],
                     "--json", *extra]) == 0
        one = json.loads(capsys.readouterr().out)
        assert float(row["feed_mode_hz"]) == pytest.approx(one["feed_mode_hz"], rel=1e-9)
        assert int(row["feed_mode_number"]) == one["feed_mode_number"]
