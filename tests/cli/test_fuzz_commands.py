"""Valid random machines through every command, and each output held to what must be true of it.

The random command lines of test_fuzz.py are mostly argparse rejections; here each command gets a
machine file that varies every field (conftest.machines) and flags drawn from what the command
takes, so the runs succeed and their outputs can be checked: against the library on the same
configuration and against physics (feed mode positive, static stiffness between the springs'
series and parallel bounds, fixed-fixed at least as stiff as fixed-floating).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bs_pin.solvers.analysis import analyse, analyse_urdf
from bs_pin.cli.main import main
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import SUPPORTS, Machine, machine_to_dict
from bs_pin.studies.crosscheck import TOLERANCE, frequency_difference

from .. import springs
from ..conftest import fuzz, machines

BOUND = 1e-9  # relative slack on the bounds (round-off)


def number(x: float) -> str:
    """The shortest text that reads back as x, without an exponent: argparse takes "-1e-05" for
    an option, not a number (its negative-number pattern has no exponent), so a command line
    writes -0.00001."""
    return np.format_float_positional(float(x), unique=True, trim="-")


def toml_value(value: Any) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return repr(float(value))


def write_machine(m: Machine, path: Path) -> Path:
    """The machine as a TOML file (what a user writes; read back by ``--machine``)."""
    raw = machine_to_dict(m)
    lines = [f"name = {toml_value(raw.pop('name'))}"]
    for section, table in raw.items():
        lines += ["", f"[{section}]", *(f"{key} = {toml_value(value)}" for key, value in table.items())]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@st.composite
def configuration_flags(draw: st.DrawFn, m: Machine) -> tuple[list[str], float, str, Workpiece | None, int]:
    """--stroke, --support, --segments and maybe a workpiece, and what they mean."""
    stroke = draw(st.floats(m.stroke.min, m.stroke.max))
    support = draw(st.sampled_from(SUPPORTS))
    segments = draw(st.sampled_from([3, 3, 4, 7]))
    flags = ["--stroke", number(stroke), "--support", support, "--segments", str(segments)]
    workpiece = None
    if draw(st.booleans()):
        side = min(m.table.size[:2]) * draw(st.floats(0.1, 0.9))
        half_l, half_w = m.table.size[0] / 2 - side / 2, m.table.size[1] / 2 - side / 2
        workpiece = Workpiece(draw(st.floats(1.0, 200.0)), (draw(st.floats(-half_l, half_l)),
                                                            draw(st.floats(-half_w, half_w))), side)
        flags += ["--workpiece-mass", number(workpiece.mass), "--workpiece-at", number(workpiece.at[0]),
                  number(workpiece.at[1]), "--workpiece-side", number(side)]
    return flags, stroke, support, workpiece, segments


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    if "--machine" in argv:  # the strategies reach beyond the plausible ranges on purpose
        argv = [*argv, "--allow-implausible"]
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def assert_within_bounds(layout, k: float) -> None:
    lower, upper = springs.static_stiffness_bounds(layout)
    assert lower * (1 - BOUND) <= k <= upper * (1 + BOUND), (lower, k, upper)


CASES = 4  # per command: ~1 s each for most; report and validate below run fewer


@fuzz(CASES)
@given(m=machines(), data=st.data())
def test_modes_on_random_machines(m: Machine, data, tmp_path_factory, capsys) -> None:
    path = write_machine(m, tmp_path_factory.mktemp("m") / "machine.toml")
    flags, stroke, support, wp, segments = data.draw(configuration_flags(m))
    code, out, err = run(["modes", "--machine", str(path), *flags, "--json",
                          "--path", data.draw(st.sampled_from(["multibody", "lumped"]))], capsys)
    assert code == 0, err
    got = json.loads(out)
    layout = build_layout(m, stroke, support, wp, segments)
    expected = analyse(layout, "lumped")
    f = np.array(got["frequencies_hz"])
    assert np.all(np.diff(f) >= 0) and got["feed_mode_hz"] > 0
    # the cross-check's rule: relative, down to the eigensolver's round-off floor
    assert frequency_difference(f, expected.modes.frequencies_hz) <= TOLERANCE
    assert got["feed_mode_number"] == expected.feed_mode_number
    assert got["static_axial_stiffness_n_per_m"] == pytest.approx(expected.static_axial_stiffness_n_per_m, rel=1e-8)
    assert_within_bounds(layout, got["static_axial_stiffness_n_per_m"])


@fuzz(CASES)
@given(m=machines(), data=st.data())
def test_urdf_on_random_machines(m: Machine, data, tmp_path_factory, capsys) -> None:
    folder = tmp_path_factory.mktemp("u")
    path = write_machine(m, folder / "machine.toml")
    flags, stroke, support, wp, segments = data.draw(configuration_flags(m))
    code, _, err = run(["urdf", "--machine", str(path), *flags, "-o", str(folder / "axis.urdf")], capsys)
    assert code == 0, err
    from_file = analyse_urdf((folder / "axis.urdf").read_text(encoding="utf-8"))
    expected = analyse(build_layout(m, stroke, support, wp, segments), "lumped")
    assert frequency_difference(from_file.modes.frequencies_hz, expected.modes.frequencies_hz) <= TOLERANCE
    assert from_file.static_axial_stiffness_n_per_m == pytest.approx(expected.static_axial_stiffness_n_per_m, rel=1e-8)


@pytest.mark.slow
@fuzz(CASES)
@given(m=machines(), segments=st.sampled_from([3, 5]))
def test_crosscheck_on_random_machines(m: Machine, segments: int, tmp_path_factory, capsys) -> None:
    path = write_machine(m, tmp_path_factory.mktemp("c") / "machine.toml")
    code, out, err = run(["crosscheck", "--machine", str(path), "--points", "2", "--segments", str(segments)],
                         capsys)
    assert code == 0, out + err
    assert "PASS" in out and "FAIL" not in out


@fuzz(CASES)
@given(m=machines(), data=st.data())
def test_frf_on_random_machines(m: Machine, data, tmp_path_factory, capsys) -> None:
    path = write_machine(m, tmp_path_factory.mktemp("f") / "machine.toml")
    flags, stroke, support, wp, segments = data.draw(configuration_flags(m))
    zeta = data.draw(st.floats(0.005, 0.3))
    code, out, err = run(["frf", "--machine", str(path), *flags, "--zeta", number(zeta), "--points", "10",
                          "--direction", "x", "y", "--json"], capsys)
    assert code == 0, err
    x = json.loads(out)["directions"]["x"]
    layout = build_layout(m, stroke, support, wp, segments)
    static = analyse(layout).static_axial_stiffness_n_per_m
    assert x["static_stiffness_in_direction_n_per_m"] == pytest.approx(static, rel=1e-8)
    assert x["static_check_relative_difference"] < 1e-8
    # damping keeps the dynamic stiffness above zero, resonance brings it below the static one
    assert 0 < x["min_dynamic_stiffness_n_per_m"] < static and x["min_at_hz"] > 0


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def paper_places_fit(m: Machine) -> bool:
    """The position study puts the machine's cube at the paper's (+-0.25, +-0.15) m."""
    half_a = m.workpiece.side / 2
    return m.table.size[0] / 2 - half_a >= 0.25 - 1e-12 and m.table.size[1] / 2 - half_a >= 0.15 - 1e-12


@pytest.mark.slow
@fuzz(2 * CASES)
@given(m=machines(), study=st.sampled_from(["stroke", "mass", "position", "map"]), data=st.data())
def test_study_on_random_machines(m: Machine, study: str, data, tmp_path_factory, capsys) -> None:
    folder = tmp_path_factory.mktemp("s")
    path = write_machine(m, folder / "machine.toml")
    argv = ["study", study, "--machine", str(path), "--out", str(folder / "out")]
    stroke = data.draw(st.floats(m.stroke.min, m.stroke.max))
    if study == "stroke":
        argv += ["--points", "3"]
    else:
        argv += ["--stroke", number(stroke)]
    argv += {"mass": ["--points", "3"], "map": ["--grid", "2", "3"]}.get(study, [])
    code, _, err = run(argv, capsys)
    # the placements scale with the table (studies.paper.study_plan): every study runs on any machine
    assert code == 0, err
    rows = read_csv(folder / "out" / f"{study}.csv")
    assert rows and all(float(r["feed_mode_hz"]) > 0 for r in rows)
    if study == "stroke":
        by_support = {s: [r for r in rows if r["support"] == s] for s in SUPPORTS}
        for ff, fl in zip(*by_support.values()):  # adding bearing 2's axial spring only stiffens
            assert float(ff["static_axial_stiffness_n_per_um"]) >= float(fl["static_axial_stiffness_n_per_um"]) * (1 - BOUND)
        for r in rows:
            assert_within_bounds(build_layout(m, float(r["stroke_m"]), r["support"]),
                                 1e6 * float(r["static_axial_stiffness_n_per_um"]))
    elif study == "mass":
        no_wp = [r for r in rows if float(r["workpiece_mass_kg"]) == 0.0]
        for r in no_wp:
            assert float(r["feed_mode_hz"]) == pytest.approx(
                analyse(build_layout(m, stroke, r["support"]), "lumped").feed_mode_hz, rel=1e-8)
    else:
        assert len(rows) == 2 * (5 if study == "position" else 6)


@pytest.mark.slow
@fuzz(CASES)
@given(m=machines(), data=st.data())
def test_place_on_random_machines(m: Machine, data, tmp_path_factory, capsys) -> None:
    path = write_machine(m, tmp_path_factory.mktemp("p") / "machine.toml")
    stroke = data.draw(st.floats(m.stroke.min, m.stroke.max))
    side = min(m.table.size[:2]) * data.draw(st.floats(0.1, 0.9))
    mass = data.draw(st.floats(1.0, 200.0))
    objective = data.draw(st.sampled_from(["frequency", "dynamic-stiffness"]))
    code, out, err = run(["place", "--machine", str(path), "--workpiece-mass", number(mass), "--workpiece-side",
                          number(side), "--stroke", number(stroke), "--grid", "3", "--objective", objective,
                          "--json", "--segments", data.draw(st.sampled_from(["3", "8"]))], capsys)
    assert code == 0, err
    got = json.loads(out)
    (u_lo, u_hi), (v_lo, v_hi) = got["bounds_m"]["u"], got["bounds_m"]["v"]
    assert u_hi == pytest.approx(m.table.size[0] / 2 - side / 2) and v_hi == pytest.approx(m.table.size[1] / 2 - side / 2)
    u, v = got["best_at_m"]
    assert u_lo - 1e-12 <= u <= u_hi + 1e-12 and v_lo - 1e-12 <= v <= v_hi + 1e-12
    assert got["best_value"] >= got["centre_value"] > 0


@pytest.mark.slow
@fuzz(CASES)
@given(m=machines(), data=st.data())
def test_view_on_random_machines(m: Machine, data, tmp_path_factory, capsys) -> None:
    folder = tmp_path_factory.mktemp("v")
    path = write_machine(m, folder / "machine.toml")
    flags, *_ = data.draw(configuration_flags(m))
    mode = data.draw(st.sampled_from(["feed", "1", "3"]))
    code, _, err = run(["view", "--machine", str(path), *flags, "--mode", mode, "--no-browser",
                        "--html", str(folder / "mode.html")], capsys)
    assert code == 0, err
    page = (folder / "mode.html").read_text(encoding="utf-8")
    assert "<html" in page.lower() and len(page) > 10_000


def paper_studies_fit(m: Machine) -> bool:
    """The report runs the paper's studies at s = 0.9 m with the five places of the paper."""
    return m.stroke.min <= 0.9 <= m.stroke.max and paper_places_fit(m)


@pytest.mark.slow
@fuzz(2)
@given(m=machines().filter(paper_studies_fit))
def test_report_on_random_machines(m: Machine, tmp_path_factory, capsys) -> None:
    folder = tmp_path_factory.mktemp("r")
    path = write_machine(m, folder / "machine.toml")
    # N = 8 for the refined screw and a coarse map: the defaults on random machines are the main
    # job's test (tests/model/test_machine_inputs.py); the subject here is the findings and the
    # stroke table
    code, out, err = run(["report", "--machine", str(path), "--no-fe", "--no-viewer", "--segments", "8", "--grid", "5", "4",
                          "--out",
                          str(folder / "report")], capsys)
    assert code == 0, err
    findings = json.loads((folder / "report" / "findings.json").read_text())
    assert [f["id"] for f in findings] == list(range(1, 8))
    assert all(f["holds"] in (True, False) for f in findings[:6]) and findings[6]["holds"] is None
    rows = read_csv(folder / "report" / "stroke.csv")
    for r in rows[:: max(1, len(rows) // 4)]:
        assert_within_bounds(build_layout(m, float(r["stroke_m"]), r["support"]),
                             1e6 * float(r["static_axial_stiffness_n_per_um"]))


@pytest.mark.slow
@fuzz(1)
@given(m=machines())
def test_validate_on_a_random_machine(m: Machine, tmp_path_factory, capsys, opensees) -> None:
    code, out, err = run(["validate", "--machine", str(write_machine(m, tmp_path_factory.mktemp("a") / "m.toml")),
                          "--points", "2", "--json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert len(data["rows"]) == 2 * 2 * 2
    assert all(math.isfinite(r["feed_error_lumped_vs_fe"]) and r["feed_hz"]["fe"] > 0 for r in data["rows"])
