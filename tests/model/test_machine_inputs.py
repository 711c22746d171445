"""Your machine, not the paper's: units, plausibility, catalogue inputs, studies for any axis,
the catalogue checks, and the example machines through the main job."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bs_pin import analyse, build_layout
from bs_pin.cli.main import main
from bs_pin.errors import ConfigError
from bs_pin.model.catalogue import (
    ARRANGEMENT_ROWS,
    bearing_set,
    buckling_load,
    critical_speed_rpm,
)
from bs_pin.model.machine import machine_from_toml, reference_machine
from bs_pin.model.plausibility import PLAUSIBLE
from bs_pin.studies.paper import study_plan

ROOT = Path(__file__).resolve().parents[2]
MACHINES = sorted((ROOT / "examples" / "machines").glob("*.toml"))
REFERENCE_TOML = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8")


def edited(old: str, new: str, section: str | None = None) -> str:
    start = REFERENCE_TOML.index(f"[{section}]") if section else 0
    i = REFERENCE_TOML.index(old, start)
    return REFERENCE_TOML[:i] + new + REFERENCE_TOML[i + len(old):]


def write(tmp_path: Path, text: str) -> str:
    path = tmp_path / "axis.toml"
    path.write_text(text)
    return str(path)


# ---------------------------------------------------------------------------------- units
def test_a_value_with_units_is_the_same_machine_as_its_si_number() -> None:
    with_units = machine_from_toml(edited("axial = 8.0e8", 'axial = "800 N/um"', "nut")
                                   .replace("diameter = 0.034 ", 'diameter = "34 mm" ')
                                   .replace("mass = 300.0", 'mass = "0.3 t"'))
    assert with_units == reference_machine()
    a = analyse(build_layout(with_units, 0.75))
    b = analyse(build_layout(reference_machine(), 0.75))
    assert (a.frequencies_hz == b.frequencies_hz).all()
    assert a.static_axial_stiffness_n_per_m == b.static_axial_stiffness_n_per_m


def test_a_catalogue_stiffness_typed_without_its_unit_is_refused_naming_the_unit(tmp_path, capsys) -> None:
    code = main(["modes", "--machine", write(tmp_path, edited("axial = 8.0e8", "axial = 800", "nut")),
                 "--stroke", "0.9"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.count("\n") == 0 and "Traceback" not in err
    assert re.search(r"axis\.toml:\d+: nut\.axial = 800 N/m: ball-nut axial stiffness is typically "
                     r"50 N/um to 3000 N/um; did you mean \"800 N/um\"\?", err), err


@pytest.mark.parametrize("old, new, section, needle", [
    ("diameter = 0.034 ", "diameter = 34 ", "screw", 'screw.diameter = 34 m: the screw\'s root diameter is typically '
                                                     '4 mm to 200 mm; did you mean "34 mm"?'),
    ("lead = 0.010 ", "lead = 10 ", "screw", 'did you mean "10 mm"?'),
    ("axial = 8.0e8", 'axial = "34 mm"', "nut", "nut.axial = '34 mm': is a length, not a stiffness [N/m]"),
    ("mass = 300.0", 'mass = "300 N"', "table", "table.mass = '300 N': is a force, not a mass [kg]"),
    ("youngs_modulus = 2.06e11", "youngs_modulus = 206", "screw", 'did you mean "206 GPa"?'),
])
def test_unit_slips_and_wrong_dimensions(old, new, section, needle, tmp_path, capsys) -> None:
    assert main(["modes", "--machine", write(tmp_path, edited(old, new, section)), "--stroke", "0.9"]) == 2
    assert needle in capsys.readouterr().err


@pytest.mark.slow
def test_allow_implausible_lets_a_research_case_through_with_a_warning(tmp_path, capsys) -> None:
    path = write(tmp_path, edited("axial = 8.0e8", "axial = 800", "nut"))
    assert main(["modes", "--machine", path, "--stroke", "0.9", "--allow-implausible"]) == 0
    captured = capsys.readouterr()
    assert "bs-pin: warning: implausible, let through: nut.axial = 800 N/m" in captured.err
    assert "its feed mode is 0.2" in captured.err  # the derived check says the result is absurd too
    assert "feed mode" in captured.out


def test_a_result_below_one_hertz_is_refused(tmp_path, capsys) -> None:
    # each value less than 100x outside its range (so not refused itself), the result absurd
    text = edited("mass = 300.0", "mass = 5.0e5", "table").replace("axial = 8.0e8", "axial = 1.0e6", 1)
    assert main(["modes", "--machine", write(tmp_path, text), "--stroke", "0.9"]) == 2
    err = capsys.readouterr().err
    assert "its feed mode is 0.2" in err and "below 1 Hz" in err and "below 1 N/um" in err
    assert main(["modes", "--machine", write(tmp_path, text), "--stroke", "0.9", "--allow-implausible"]) == 0


def test_every_plausible_range_holds_the_reference_and_the_example_machines() -> None:
    from bs_pin.model.machine import load_machine, resolved_values

    for machine in [reference_machine(), *(load_machine(p) for p in MACHINES)]:
        for key, value in resolved_values(machine).items():
            rule = PLAUSIBLE.get(re.sub(r"\[\d+\]", "", key))
            if rule is not None and isinstance(value, float) and value != 0.0:
                assert rule.lo <= abs(value) <= rule.hi, (machine.name, key, value)


# ------------------------------------------------------------------------------ catalogue
def test_a_catalogue_nut_resolves_by_the_cube_root_rule(tmp_path, capsys) -> None:
    nut = ('catalogue_rigidity = "980 N/um"\ndynamic_load_rating = "50 kN"\npreload = "5 kN"\n'
           "model = ")
    text = edited("axial = 8.0e8\n", "", "nut").replace('model = "lead"', nut + '"lead"')
    assert main(["machine", "show", "--json", write(tmp_path, text)]) == 0
    values = json.loads(capsys.readouterr().out)
    assert values["nut.axial"] == pytest.approx(784e6, rel=1e-12)  # 0.8 x 980 N/um at 10 % of Ca
    m = machine_from_toml(text.replace('preload = "5 kN"', 'preload = "2.5 kN"'))
    assert m.nut.axial == pytest.approx(0.8 * 980e6 * 0.5 ** (1 / 3), rel=1e-12)
    assert "catalogue_rigidity" in m.source("nut.axial")


def test_giving_a_value_and_its_catalogue_inputs_is_refused() -> None:
    text = edited('model = "lead"', 'catalogue_rigidity = "980 N/um"\ndynamic_load_rating = "50 kN"\n'
                  'preload = "5 kN"\nmodel = "lead"', "nut")
    with pytest.raises(ConfigError, match="give nut.axial or the catalogue values"):
        machine_from_toml(text)
    with pytest.raises(ConfigError, match="nut.dynamic_load_rating = None: missing key"):
        machine_from_toml(edited("axial = 8.0e8\n", 'catalogue_rigidity = "980 N/um"\npreload = "5 kN"\n', "nut"))


def test_nominal_and_root_diameters_split_stiffness_from_mass() -> None:
    text = edited("diameter = 0.034 ", 'nominal_diameter = "40 mm"\nroot_diameter = "34 mm"\n#', "screw")
    m = machine_from_toml(text)
    assert m.screw.diameter == 0.034 and m.screw.mass_d == pytest.approx(0.037)
    ref = reference_machine()
    a, b = build_layout(m, 0.75), build_layout(ref, 0.75)
    # springs from the root diameter: identical; the screw's mass from the mean: (37/34)^2 heavier
    assert [s.stiffness for s in a.bushings] == [s.stiffness for s in b.bushings]
    ratio = a.body("screw_left").mass / b.body("screw_left").mass
    assert ratio == pytest.approx((37 / 34) ** 2, rel=1e-12)


def ball_by_ball(axial: float, rows: int, alpha: float, spread: float, balls: int = 11,
                 same_way: bool = False) -> np.ndarray:
    """The 6 x 6 stiffness (about the set's centre, x along the axis) of ``rows`` rings of
    ``balls`` balls, each a spring along its contact line, which meets the axis at its row's
    load centre (evenly over ``spread``) at ``alpha`` to the radial plane; alternate rows face
    the other way (DB, DF) or all the same way (DT); scaled to the set's axial rigidity."""
    k = np.zeros((6, 6))
    for i in range(rows):
        centre = np.array([spread * (i / (rows - 1) - 0.5), 0.0, 0.0])
        side = 1.0 if same_way or i % 2 == 0 else -1.0
        for j in range(balls):
            psi = 2 * math.pi * (j + 0.3) / balls
            n = np.array([side * math.sin(alpha), math.cos(alpha) * math.cos(psi), math.cos(alpha) * math.sin(psi)])
            w = np.concatenate([n, np.cross(centre, n)])  # the wrench of a unit force along the line
            k += np.outer(w, w)
    return k * axial / k[0, 0]


def rows_of_balls(axial: float, arrangement: str, alpha: float, width: float, pitch_radius: float,
                  balls: int = 13) -> np.ndarray:
    """The 6 x 6 stiffness about the set's middle (x along the axis) of its rows side by side,
    ``width`` apart, each a ring of balls on ``pitch_radius``, each ball a spring along its
    contact line through the ball centre, leaning towards or away from the motor as the row
    faces (catalogue.ROW_FACING); scaled to the set's axial rigidity."""
    from bs_pin.model.catalogue import ROW_FACING

    facing = ROW_FACING[arrangement]
    k = np.zeros((6, 6))
    for i, f in enumerate(facing):
        x = (i - (len(facing) - 1) / 2) * width
        for j in range(balls):
            psi = 2 * math.pi * (j + 0.17) / balls
            ball = np.array([x, pitch_radius * math.cos(psi), pitch_radius * math.sin(psi)])
            n = np.array([f * math.sin(alpha), -math.cos(alpha) * math.cos(psi), -math.cos(alpha) * math.sin(psi)])
            w = np.concatenate([n, np.cross(ball, n)])
            k += np.outer(w, w)
    return k * axial / k[0, 0]


@pytest.mark.parametrize("arrangement", sorted(ARRANGEMENT_ROWS))
@pytest.mark.parametrize("degrees", [15.0, 40.0, 60.0, 75.0])
def test_a_bearing_set_from_its_rows_width_and_pitch_radius_is_its_balls(arrangement: str, degrees: float) -> None:
    """The load centres from the rows' width and pitch radius: radial, the elastic centre (where
    the ball sum's radial-tilt coupling vanishes) and the tilt about it, against the balls."""
    alpha, axial, width, radius = math.radians(degrees), 900e6, 0.015, 0.032
    radial, tilt, centre = bearing_set(axial, arrangement, alpha, row_width=width, pitch_radius=radius)
    k = rows_of_balls(axial, arrangement, alpha, width, radius)
    assert radial == pytest.approx(k[1, 1], rel=1e-12) and radial == pytest.approx(k[2, 2], rel=1e-12)
    # a force along y at x_c turns about z: K[1, 5] = k x_c; about the elastic centre it vanishes
    assert centre == pytest.approx(k[1, 5] / k[1, 1], abs=1e-12 * width)
    assert tilt == pytest.approx(k[5, 5] - k[1, 5] ** 2 / k[1, 1], rel=1e-9)
    assert tilt == pytest.approx(k[4, 4] - k[2, 4] ** 2 / k[2, 2], rel=1e-9)
    # the mean of the rows' leans: none for a set facing both ways alike, a third of a row's for
    # DBD and DFD, a whole row's for a tandem set
    lean = {"DB": 0, "DF": 0, "DBB": 0, "DFF": 0, "DBD": -1 / 3, "DFD": 1 / 3, "DT": 1, "DTD": 1, "DTT": 1}
    assert centre == pytest.approx(lean[arrangement] * radius * math.tan(alpha), abs=1e-15)


def _rows_given(arrangement: str) -> str:
    return REFERENCE_TOML.replace("axial = 7.5e8\nradial = 3.0e8\ntilt = 5.0e4\n",
                                  f'catalogue_axial = "900 N/um"\narrangement = "{arrangement}"\n'
                                  'row_width = "15 mm"\npitch_radius = "32 mm"\n')


@pytest.mark.parametrize("arrangement", ["DTD", "DBD", "DB"])
def test_the_axis_carries_each_set_at_its_elastic_centre_as_its_balls_do(arrangement: str) -> None:
    """The rows' geometry puts the set's springs at its elastic centre, from each end towards
    the nut (the far end's set mirrored): on the screw's rigid end they are the balls' lateral
    stiffness about the set's middle, radial-tilt coupling included."""
    from bs_pin.model.machine import machine_to_dict, machine_from_dict

    m = machine_from_toml(_rows_given(arrangement))
    alpha = math.radians(60.0)
    centre = bearing_set(900e6, arrangement, alpha, row_width=0.015, pitch_radius=0.032)[2]
    assert m.bearing.centre == pytest.approx(centre, abs=1e-15)
    assert m.source("bearing.centre") == f"elastic centre of the {arrangement} set's load centres"
    assert (arrangement == "DB") == (abs(m.bearing.centre) < 1e-15)  # DB leans both ways alike
    springs = {b.name: b for b in build_layout(m, 0.9, "fixed-fixed").bushings}
    c = springs["bearing_1"].point_world[0]
    assert c == m.bearing.centre and springs["bearing_2"].point_world[0] == m.screw.span - c
    k_r, k_t = springs["bearing_1"].stiffness[1], springs["bearing_1"].stiffness[5]
    # a spring at x = c on the rigid end: dy = u_y + c r_z, so about x = 0 [[k_r, k_r c], [k_r c, k_t + k_r c^2]]
    on_end = np.array([[k_r, k_r * c], [k_r * c, k_t + k_r * c * c]])
    balls = rows_of_balls(900e6, arrangement, alpha, 0.015, 0.032)
    assert on_end == pytest.approx(balls[np.ix_([1, 5], [1, 5])], rel=1e-9, abs=1e-9 * balls[5, 5])
    # and in the x-z plane, dz = u_z - c r_y
    on_end_z = np.array([[k_r, -k_r * c], [-k_r * c, k_t + k_r * c * c]])
    assert on_end_z == pytest.approx(balls[np.ix_([2, 4], [2, 4])], rel=1e-9, abs=1e-9 * balls[4, 4])
    again = machine_from_dict(machine_to_dict(m))
    assert again.bearing == m.bearing and again.source("bearing.centre") == "given"


def test_an_elastic_centre_past_the_nut_is_refused_naming_the_field() -> None:
    text = REFERENCE_TOML.replace("tilt = 5.0e4\n", "tilt = 5.0e4\ncentre = 18\n", 1)
    with pytest.raises(ConfigError) as info:
        machine_from_toml(text, source="axis.toml")
    assert str(info.value) == ("axis.toml:31: bearing.centre = 18: the elastic centre must lie within 0.15 m of its "
                               "end of the screw, short of the nut's travel (in mm? lengths are in metres, or say "
                               "'12 mm')")
    ok = machine_from_toml(text.replace("centre = 18", 'centre = "18 mm"'))
    assert ok.bearing.centre == pytest.approx(0.018) and ok.far_end_bearing.centre == ok.bearing.centre


def test_a_back_to_back_pair_is_wider_than_face_to_face() -> None:
    """DB spreads its load centres outward (w + 2 R tan alpha), DF inward (|w - 2 R tan alpha|),
    DT keeps the rows' own distance w: the O arrangement tilts stiffest."""
    from bs_pin.model.catalogue import load_centres

    alpha, w, r = math.radians(60.0), 0.015, 0.032
    lever = r * math.tan(alpha)
    for arrangement, spread in (("DB", w + 2 * lever), ("DF", abs(w - 2 * lever)), ("DT", w)):
        a, b = load_centres(arrangement, alpha, row_width=w, pitch_radius=r)
        assert abs(b - a) == pytest.approx(spread, rel=1e-12), arrangement
    tilts = {a: bearing_set(900e6, a, alpha, row_width=w, pitch_radius=r)[1] for a in ("DB", "DF", "DT")}
    assert tilts["DB"] > tilts["DF"] and tilts["DB"] > tilts["DT"]


@pytest.mark.parametrize("arrangement", sorted(ARRANGEMENT_ROWS))
@pytest.mark.parametrize("degrees", [15.0, 30.0, 45.0, 60.0, 75.0])
def test_a_bearing_set_is_its_rings_of_balls(arrangement: str, degrees: float) -> None:
    """Radial and tilt rigidity of every arrangement against the sum over its balls (the set's
    axial rigidity matched): K_r = K_a cot^2(alpha) / 2, tilt sum_i k_r x_i^2."""
    alpha, spread, axial = math.radians(degrees), 0.04, 900e6
    rows = ARRANGEMENT_ROWS[arrangement]
    radial, tilt, centre = bearing_set(axial, arrangement, alpha, spread)
    assert centre == pytest.approx(0.0, abs=1e-15)
    k = ball_by_ball(axial, rows, alpha, spread, same_way=arrangement.startswith("DT"))
    assert radial == pytest.approx(k[1, 1], rel=1e-12) and radial == pytest.approx(k[2, 2], rel=1e-12)
    assert tilt == pytest.approx(k[4, 4], rel=1e-12) and tilt == pytest.approx(k[5, 5], rel=1e-12)
    assert radial == pytest.approx(axial / math.tan(alpha) ** 2 / 2, rel=1e-12)


def test_a_db_pair_of_600_n_per_um_at_60_degrees_is_100_n_per_um_radial(capsys) -> None:
    text = (ROOT / "examples" / "machines" / "small-25x5.toml").read_text()
    text = text.replace('catalogue_axial = "750 N/um"', 'catalogue_axial = "600 N/um"').replace(
        'arrangement = "DF"', 'arrangement = "DB"')
    m = machine_from_toml(text)
    assert m.bearing.radial == pytest.approx(100e6, rel=1e-12)


def test_a_catalogue_bearing_set_and_guide_blocks() -> None:
    bearing = ('catalogue_axial = "900 N/um"\narrangement = "DB"\ncontact_angle = "60 deg"\n'
               'spread = "40 mm"\n')
    text = (edited("axial = 7.5e8\nradial = 3.0e8\ntilt = 5.0e4\n", bearing, "bearing")
            .replace("normal = 8.0e8", 'catalogue_radial = "500 N/um"\ncatalogue_reverse_radial = "300 N/um"')
            .replace("lateral = 6.0e8", 'catalogue_lateral = "450 N/um"'))
    m = machine_from_toml(text)
    assert m.bearing.axial == 900e6
    assert m.bearing.radial == pytest.approx(900e6 / 6.0, rel=1e-12)  # cot^2(60 deg) / 2 = 1/6
    # two rows of 75 N/um radial each, at +-20 mm: 2 x 7.5e7 x 0.02^2
    assert m.bearing.tilt == pytest.approx(2 * 7.5e7 * 0.02**2, rel=1e-12)
    assert m.guides.normal == 400e6 and m.guides.lateral == 450e6


def test_the_catalogue_critical_speed_and_buckling_load_on_a_textbook_screw() -> None:
    # 40 mm root, 1 m, steel: sqrt(EI/(rho A)) = d/4 sqrt(E/rho)
    d, span, e, rho = 0.04, 1.0, 2.06e11, 7850.0
    expected = 60 * 4.730**2 / (2 * math.pi) * (d / 4) * math.sqrt(e / rho)
    assert critical_speed_rpm("fixed-fixed", span, d, e, rho) == pytest.approx(expected, rel=1e-12)
    assert critical_speed_rpm("fixed-floating", span, d, e, rho) == pytest.approx(expected * (3.927 / 4.730) ** 2)
    assert buckling_load("fixed-fixed", span, d, e) == pytest.approx(4 * math.pi**2 * e * math.pi * d**4 / 64)


@pytest.mark.slow
def test_machine_check_puts_the_model_beside_the_catalogue(capsys) -> None:
    assert main(["machine", "check", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    ff, fl, free = rows
    assert ff["support"] == "fixed-fixed" and ff["permissible_speed_rpm"] == pytest.approx(0.8 * ff["critical_speed_rpm"])
    assert fl["buckling_load_n"] == pytest.approx(ff["buckling_load_n"] / 2)
    assert (fl["catalogue_name"], free["support"]) == ("fixed-supported", "fixed-free")
    assert free["critical_speed_rpm"] == pytest.approx(ff["critical_speed_rpm"] * (1.875 / 4.730) ** 2)
    assert free["buckling_load_n"] == pytest.approx(ff["buckling_load_n"] / 16)
    # the screw alone in the model lies between the catalogue's supported and fixed ends
    supported = ff["critical_speed_rpm"] * (math.pi / 4.730) ** 2
    assert supported < ff["model_screw_alone_rpm"] < ff["critical_speed_rpm"] * 1.05
    assert ff["model_with_nut_rpm"] > ff["model_screw_alone_rpm"]  # the nut holds the screw in the middle


def test_machine_show_and_check_take_machine_like_every_command(capsys) -> None:
    small = str(ROOT / "examples" / "machines" / "small-25x5.toml")
    assert main(["machine", "show", "--json", "--machine", small]) == 0
    by_flag = json.loads(capsys.readouterr().out)
    assert main(["machine", "show", "--json", small]) == 0
    assert json.loads(capsys.readouterr().out) == by_flag != {}
    assert main(["machine", "show", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) != by_flag  # not the reference machine
    assert main(["machine", "check", "--json", "--machine", small, "--support", "fixed-floating"]) == 0
    assert [r["support"] for r in json.loads(capsys.readouterr().out)] == ["fixed-floating"]
    assert main(["machine", "show", small, "--machine", "other.toml"]) == 2
    assert capsys.readouterr().err.strip() == (f"bs-pin: error: FILE = {small!r} and --machine = 'other.toml': "
                                               "give the machine once")


@pytest.mark.parametrize(("edit", "message"), [
    (('preload = "600 N" ', 'preload = "20 kN" '),
     ":20: nut.preload = 20000 N: must be below nut.dynamic_load_rating = 12000 N (preloads are 1-15 % of it)"),
    (('preload = "600 N" ', 'preload = "12 kN" '),
     ":20: nut.preload = 12000 N: must be below nut.dynamic_load_rating = 12000 N (preloads are 1-15 % of it)"),
    (('contact_angle = "60 deg"', "contact_angle = 60"),
     ':28: bearing.contact_angle = 60: must be an angle strictly between 0 and 90 deg (e.g. "60 deg"; a bare '
     "number is radians); in degrees? write '60 deg'"),
    (('contact_angle = "60 deg"', 'contact_angle = "120 deg"'),
     ":28: bearing.contact_angle = '120 deg': must be an angle strictly between 0 and 90 deg (e.g. \"60 deg\"; a "
     "bare number is radians)"),
    (('contact_angle = "60 deg"', 'contact_angle = "90 deg"'), ":28: bearing.contact_angle = '90 deg': must be"),
    (('contact_angle = "60 deg"', 'contact_angle = "0 deg"'), ":28: bearing.contact_angle = '0 deg': must be"),
])
def test_catalogue_values_that_cannot_be_are_refused_naming_the_field(tmp_path, capsys, edit, message) -> None:
    """A preload at or above the nut's rating, an angle read as radians that was meant in degrees,
    a contact angle of a radial or a thrust bearing: exit 2, one line naming the field (they
    gave 1,001 N/um, or a bearing 7,322 N/um radial, without a word)."""
    text = (ROOT / "examples" / "machines" / "small-25x5.toml").read_text()
    assert edit[0] in text
    path = tmp_path / "m.toml"
    path.write_text(text.replace(edit[0], edit[1]))
    assert main(["machine", "show", "--machine", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"bs-pin: error: {path}{message}") and "\n" not in err, err


@pytest.mark.parametrize(("written", "outcome"), [
    ('"df"', "DF"), ('" Df "', "DF"),
    ('"DFX"', "bearing.arrangement = 'DFX': must be one of DB, DF, DT, DBD, DFD, DTD, DBB, DFF, DTT; "
              "did you mean 'DF'?"),
    ('"QQ"', "bearing.arrangement = 'QQ': must be one of DB, DF, DT, DBD, DFD, DTD, DBB, DFF, DTT"),
])
def test_a_bearing_arrangement_in_any_case_or_a_near_miss_named(written: str, outcome: str) -> None:
    text = (ROOT / "examples" / "machines" / "small-25x5.toml").read_text()
    text = text.replace('arrangement = "DF"', f"arrangement = {written}")
    if len(outcome) <= 3:
        assert machine_from_toml(text).bearing.radial == pytest.approx(
            machine_from_toml(text.replace(f"arrangement = {written}", 'arrangement = "DF"')).bearing.radial, rel=1e-15)
    else:
        with pytest.raises(ConfigError) as info:
            machine_from_toml(text)
        assert str(info.value).endswith(outcome)


def test_a_contact_angle_within_the_quarter_is_taken_in_any_unit() -> None:
    text = (ROOT / "examples" / "machines" / "small-25x5.toml").read_text()
    a = machine_from_toml(text)
    b = machine_from_toml(text.replace('contact_angle = "60 deg"', f"contact_angle = {math.pi / 3!r}"))
    assert a.bearing.radial == pytest.approx(b.bearing.radial, rel=1e-12)


@pytest.mark.slow
def test_the_yield_limit_governs_the_small_axis_fixed_fixed(capsys) -> None:
    """THK's P_2 = 116 d_r^2 (d_r in mm): 55.6 kN for the 25 x 5 screw's 21.9 mm root, below
    half its fixed-fixed buckling load (71.7 kN); fixed-floating buckling still governs."""
    small = str(ROOT / "examples" / "machines" / "small-25x5.toml")
    assert main(["machine", "check", "--json", "--machine", small]) == 0
    ff, fl, _ = json.loads(capsys.readouterr().out)
    d_mm = machine_from_toml(Path(small).read_text()).screw.diameter * 1e3
    assert ff["yield_load_n"] == pytest.approx(116 * d_mm**2, rel=1e-12) == fl["yield_load_n"]
    assert ff["load_limit"] == "yield" and ff["permissible_load_n"] == ff["yield_load_n"] < 0.5 * ff["buckling_load_n"]
    assert fl["load_limit"] == "buckling" and fl["permissible_load_n"] == pytest.approx(0.5 * fl["buckling_load_n"])
    assert main(["machine", "check", "--machine", small]) == 0
    assert "55.6  yield" in capsys.readouterr().out


# ------------------------------------------------------------------- studies on any axis
def test_the_study_plan_is_the_papers_on_the_reference_machine() -> None:
    plan = study_plan(reference_machine())
    assert plan.stroke_m == 0.9
    assert plan.placements_m == ((0.0, 0.0), (0.25, 0.15), (0.25, -0.15), (-0.25, 0.15), (-0.25, -0.15))
    assert plan.masses_kg == (30.0, 60.0, 90.0, 120.0, 150.0) and plan.map_grid == (25, 19)


def test_the_study_plan_scales_and_clips_with_a_note() -> None:
    m = reference_machine()
    short = dataclasses.replace(m, stroke=dataclasses.replace(m.stroke, max=0.8))
    plan = study_plan(short)
    assert plan.stroke_m == 0.8 and "clipped into the stroke" in plan.notes[0]
    small = dataclasses.replace(m, table=dataclasses.replace(m.table, size=(0.4, 0.3, 0.1), mass=100.0),
                                guides=dataclasses.replace(m.guides, blocks=((0.1, 0.1), (0.1, -0.1), (-0.1, 0.1))))
    plan = study_plan(small)
    assert plan.placements_m[1] == (0.125, 0.075) and plan.masses_kg[0] == 10.0
    with pytest.raises(ConfigError, match="studies.stroke = 2.0: the mass, position and map studies' nut"):
        study_plan(m, stroke_m=2.0)


def test_a_studies_table_in_the_machine_file(tmp_path) -> None:
    text = REFERENCE_TOML + '\n[studies]\nstroke = "600 mm"\nmasses = [10, 20, 40]\nmap_grid = [5, 4]\n'
    plan = study_plan(machine_from_toml(text))
    assert plan.stroke_m == 0.6 and plan.masses_kg == (10.0, 20.0, 40.0) and plan.map_grid == (5, 4)
    with pytest.raises(ConfigError, match="studies.placements\\[1\\]"):
        study_plan(machine_from_toml(text + "placements = [[0, 0], [0.39, 0]]\n"))


# the reference example is the embedded reference machine (the next test): its main job, with
# FE and mode pages, is tests/report/test_report.py's fixture
OTHER_EXAMPLES = [p for p in MACHINES if p.stem != "reference-40x10"]


def test_the_reference_example_is_the_embedded_reference_machine() -> None:
    from bs_pin.model.machine import load_machine

    assert load_machine(ROOT / "examples" / "machines" / "reference-40x10.toml") == reference_machine()


@pytest.mark.slow
@pytest.mark.parametrize("path", OTHER_EXAMPLES, ids=[p.stem for p in OTHER_EXAMPLES])
def test_the_main_job_runs_on_every_example_machine(path: Path, tmp_path, capsys) -> None:
    # the mode pages (3-4 s a report) on one of them: the viewer's own tests hold the pages
    pages = path.stem.startswith("fixed-supported")
    out = tmp_path / "report"
    assert main(["report", "--machine", str(path), "--out", str(out), "--no-fe", *([] if pages else ["--no-viewer"])]) == 0
    findings = json.loads((out / "findings.json").read_text())
    assert [f["id"] for f in findings] == [1, 2, 3, 4, 5, 6, 7]
    assert (out / "index.html").exists() and any(out.glob("mode-feed-*.html")) == pages
    text = (out / "index.md").read_text()
    assert "## What the studies use" in text


@st.composite
def valid_machines(draw) -> str:
    """A machine file of random proportions (span, table, masses, stiffnesses), with units."""
    span = draw(st.floats(0.6, 3.0))
    nut = draw(st.floats(0.04, 0.15))
    a, b = draw(st.floats(0.3, 1.2)), draw(st.floats(0.25, 0.9))
    return f"""name = "random"
[screw]
span = {span}
diameter = "{draw(st.floats(16, 63)):.1f} mm"
lead = "{draw(st.sampled_from([5, 10, 16, 20]))} mm"
youngs_modulus = "206 GPa"
shear_modulus = "79.4 GPa"
density = 7850
[nut]
length = {nut}
model = "{draw(st.sampled_from(["lead", "diagonal"]))}"
axial = "{draw(st.floats(100, 2000)):.0f} N/um"
radial = "{draw(st.floats(100, 2000)):.0f} N/um"
tilt = {draw(st.floats(1e3, 1e5)):.0f}
torsion = 2000.0
[bearing]
axial = "{draw(st.floats(200, 3000)):.0f} N/um"
radial = "{draw(st.floats(100, 2000)):.0f} N/um"
tilt = {draw(st.floats(1e3, 1e6)):.0f}
[coupling]
torsion = {draw(st.floats(1e3, 1e5)):.0f}
motor = "locked"
[table]
mass = "{draw(st.floats(30, 2000)):.0f} kg"
size = [{a}, {b}, 0.1]
cog_height = {draw(st.floats(0.03, 0.3))}
nut_offset = [0.0, {round(draw(st.floats(-0.3, 0.3)) * b / 2, 4)}]
[guides]
normal = "{draw(st.floats(100, 2000)):.0f} N/um"
lateral = "{draw(st.floats(100, 2000)):.0f} N/um"
depth = {draw(st.floats(0.02, 0.2))}
blocks = [[{0.35 * a}, {0.4 * b}], [{0.35 * a}, {-0.4 * b}], [{-0.35 * a}, {0.4 * b}], [{-0.35 * a}, {-0.4 * b}]]
[stroke]
min = {nut / 2 + 0.05 * span}
max = {span - nut / 2 - 0.05 * span}
[workpiece]
side = {0.2 * min(a, b)}
mass = {draw(st.floats(1, 100))}
"""


@pytest.mark.slow
@settings(max_examples=2, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=valid_machines())
def test_the_main_job_runs_on_random_valid_machines(text: str, tmp_path_factory, capsys) -> None:
    folder = tmp_path_factory.mktemp("random")
    path = folder / "random.toml"
    path.write_text(text)
    code = main(["report", "--machine", str(path), "--out", str(folder / "report"), "--no-fe", "--no-viewer"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert len(json.loads((folder / "report" / "findings.json").read_text())) == 7


def test_the_documented_ranges_are_the_codes() -> None:
    from bs_pin.model.rules import unit_of
    from bs_pin.model.units import engineering

    doc = (ROOT / "docs" / "machine.md").read_text(encoding="utf-8")
    documented = dict(re.findall(r"^\| `([a-z_]+\.[a-z_]+)` \| [^|]+ \| ([^|]+ \| [^|]+) \|$", doc, re.M))
    expected = {key: f"{engineering(r.lo, unit_of(key))} | {engineering(r.hi, unit_of(key))}"
                for key, r in PLAUSIBLE.items()}
    assert {k: v.strip() for k, v in documented.items() if k in expected} == expected
    assert set(expected) <= set(documented)


# ------------------------------------------------------------------------ the motor side
def servo_machine(rotor: str = "12 kg*cm^2", servo: str = "2e4 N*m/rad", coupling: str = "0.5 kg*cm^2"):
    text = REFERENCE_TOML.replace('motor = "locked"', f'motor = "servo"\ninertia = "{coupling}"')
    return machine_from_toml(text + f'\n[motor]\nrotor_inertia = "{rotor}"\nservo_stiffness = "{servo}"\n')


def test_a_servo_motor_adds_a_rotor_body_with_its_inertia() -> None:
    from bs_pin.model.layout import ROTOR

    m = servo_machine()
    layout = build_layout(m, 0.75)
    rotor = layout.body(ROTOR)
    assert rotor.kind == "rotor"
    assert rotor.parts[0].inertia_about_centre[0][0] == pytest.approx(12.5e-4, rel=1e-12)  # rotor + coupling
    coupling = next(b for b in layout.bushings if b.name == "coupling")
    assert (coupling.body_a, coupling.body_b) == (ROTOR, "screw_left")
    servo = next(b for b in layout.bushings if b.name == "servo")
    assert servo.stiffness == (0.0, 0.0, 0.0, 2e4, 0.0, 0.0)
    # the feed mode sees the servo's compliance in series with the coupling through the lead
    assert analyse(layout).feed_mode_hz < analyse(build_layout(reference_machine(), 0.75)).feed_mode_hz


def test_a_stiff_servo_and_a_light_rotor_tend_to_the_locked_motor() -> None:
    locked = analyse(build_layout(reference_machine(), 0.75)).feed_mode_hz
    near = analyse(build_layout(servo_machine("1e-6 kg*m^2", "1e8 N*m/rad", "0 kg*m^2"), 0.75)).feed_mode_hz
    assert near == pytest.approx(locked, rel=1e-3)
    assert near < locked  # a finite servo stiffness can only soften it


@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(rotor=st.floats(1e-5, 1e-2), servo=st.floats(1e3, 1e6), stroke=st.floats(0.2, 1.3),
       support=st.sampled_from(["fixed-fixed", "fixed-floating"]))
def test_with_a_rotor_the_engines_still_agree(rotor, servo, stroke, support) -> None:
    from bs_pin import sweep
    from bs_pin.studies.crosscheck import compare_layout

    m = servo_machine(f"{rotor} kg*m^2", f"{servo} N*m/rad")
    assert compare_layout(build_layout(m, stroke, support)).worst < 1e-9
    fast, lumped = sweep(m, [stroke], support), sweep(m, [stroke], support, path="lumped")
    assert fast.frequencies_hz == pytest.approx(lumped.frequencies_hz, rel=1e-9)


def test_the_fe_model_carries_the_rotor() -> None:
    pytest.importorskip("openseespy.opensees")
    from bs_pin.engines import fe
    from bs_pin.studies.validation import diagonal_nut_machine

    m = diagonal_nut_machine(servo_machine())
    layout = build_layout(m, 0.75)
    result = fe.fe_modes(layout, m.screw, rigid_nut=True)
    lumped = analyse(layout, "lumped")
    assert result.feed_mode_hz == pytest.approx(lumped.feed_mode_hz, rel=5e-3)  # measured 0.3 %
    # the rotor's torsion on the servo is in both (the first torsion mode of each)
    torsion_lumped = next(f for j, f in enumerate(lumped.frequencies_hz) if lumped.mode_info(j).kind == "torsion")
    assert np.min(np.abs(result.frequencies_hz / torsion_lumped - 1.0)) < 0.01


def test_motor_keys_without_a_servo_are_refused() -> None:
    with pytest.raises(ConfigError, match="has no effect with coupling.motor = 'locked'"):
        machine_from_toml(REFERENCE_TOML + '\n[motor]\nrotor_inertia = "12 kg*cm^2"\n')
    with pytest.raises(ConfigError, match="motor.rotor_inertia = None: missing key in \\[motor\\]"):
        machine_from_toml(REFERENCE_TOML.replace('motor = "locked"', 'motor = "servo"'))


@pytest.mark.slow
# ------------------------------------------------------------------------ the nut contact
def test_the_schema_table_of_the_docs_is_the_codes() -> None:
    """docs/machine.md's schema table lists exactly the keys the machine file takes."""
    from bs_pin.model.machine import SCHEMA
    from bs_pin.model.rules import FAR_BEARING, MOTOR, OPTIONAL, STUDIES

    doc = (ROOT / "docs" / "machine.md").read_text(encoding="utf-8")
    table = doc[doc.index("## Schema"):doc.index("## Catalogue conventions")]
    documented = {key for line in table.splitlines() if line.startswith("| `")
                  for key in re.findall(r"`([a-z_]+(?:\.[a-z_]+)?)`", line.split("|")[1])}
    code = ({"name"} | {f"{s}.{k}" for s, (_, rules) in SCHEMA.items() for k in rules}
            | {f"{s}.{k}" for s, rules in OPTIONAL.items() for k in rules}
            | {f"motor.{k}" for k in MOTOR} | {f"studies.{k}" for k in STUDIES}
            | {f"far_bearing.{k}" for k in [*FAR_BEARING, *OPTIONAL["bearing"]]})
    assert documented == code


def test_the_nut_contact_is_optional_rigid_by_default_and_checked() -> None:
    assert reference_machine().nut.screw_contact == "rigid"
    m = machine_from_toml(REFERENCE_TOML.replace('model = "lead"', 'model = "lead"\nscrew_contact = "centre"'))
    assert m.nut.screw_contact == "centre"
    with pytest.raises(ConfigError) as err:
        machine_from_toml(REFERENCE_TOML.replace('model = "lead"', 'model = "lead"\nscrew_contact = "middle"'))
    assert err.value.field == "nut.screw_contact"
    assert "'rigid', 'centre', 'distributed'" in str(err.value) and "middle" in str(err.value)


def test_the_nut_contact_round_trips_and_the_default_stays_out_of_the_dict() -> None:
    from bs_pin.model.machine import machine_from_dict, machine_to_dict

    assert "screw_contact" not in machine_to_dict(reference_machine())["nut"]
    centre = dataclasses.replace(reference_machine(), nut=dataclasses.replace(reference_machine().nut,
                                                                              screw_contact="centre"))
    raw = machine_to_dict(centre)
    assert raw["nut"]["screw_contact"] == "centre"
    assert machine_from_dict(raw).nut == centre.nut


def test_every_rule_carries_the_unit_its_words_name() -> None:
    """A rule's unit is an attribute, not parsed from its words; where the words name a unit in
    brackets it is that one, and the unit of a few fields by name."""
    import re

    from bs_pin.model.machine import SCHEMA
    from bs_pin.model.rules import MOTOR, OPTIONAL, STUDIES, unit_of

    rules = {f"{section}.{key}": rule for section, (_, keys) in SCHEMA.items() for key, rule in keys.items()}
    rules |= {f"{section}.{key}": rule for section, keys in OPTIONAL.items() for key, rule in keys.items()}
    rules |= {f"motor.{key}": rule for key, rule in MOTOR.items()} | {f"studies.{key}": rule for key, rule in STUDIES.items()}
    for field, rule in rules.items():
        named = re.search(r"\[([^\]]+)\]\s*$", rule.allowed(field))
        if named and named.group(1) not in ("x, y", "u, v"):
            assert rule.unit == named.group(1), field
        assert unit_of(field) == rule.unit
    assert (unit_of("bearing.contact_angle"), unit_of("table.size[1]"), unit_of("nut.model"),
            unit_of("guides.blocks"), unit_of("no.such")) == ("rad", "m", "-", "m", "-")


def test_a_mass_diameter_below_the_root_is_refused() -> None:
    text = REFERENCE_TOML.replace("[screw]\n", '[screw]\nmass_diameter = "30 mm"\n', 1)
    with pytest.raises(ConfigError, match=r"^<machine>:11: screw.mass_diameter = 30 mm: the screw's metal cannot be thinner than "
                                          r"its root: at least screw.diameter = 0.034 m"):
        machine_from_toml(text)
