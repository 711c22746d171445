"""Each end its own bearing, and the catalogues' mountings: fixed-fixed, fixed-supported (the
paper's fixed-floating) and fixed-free, read by every engine through the layout."""

from __future__ import annotations

import dataclasses
import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from bs_pin import analyse, build_layout
from bs_pin.cli.main import main
from bs_pin.errors import ConfigError, ImplausibleValue
from bs_pin.model import catalogue
from bs_pin.model.machine import MOUNTINGS, check_support, machine_from_toml, reference_machine
from bs_pin.studies.checks import plain_screw, screw_checks

ROOT_MACHINES = Path(__file__).resolve().parents[2] / "examples" / "machines"
REFERENCE_TOML = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8")
DEEP_GROOVE = "\n[far_bearing]\nradial = \"200 N/um\"\n"  # radial only: no axial, no tilt


def springs(machine, support: str) -> dict[str, tuple[float, ...]]:
    layout = build_layout(machine, 0.75, support)
    return {b.name: b.stiffness for b in layout.bushings if b.name.startswith("bearing")}


def test_without_a_far_bearing_the_far_end_carries_the_motor_ends() -> None:
    m = reference_machine()
    b = m.bearing
    assert m.far_bearing is None and m.far_end_bearing is b
    assert springs(m, "fixed-fixed")["bearing_2"] == (b.axial, b.radial, b.radial, 0.0, b.tilt, b.tilt)
    assert springs(m, "fixed-floating")["bearing_2"] == (0.0, b.radial, b.radial, 0.0, b.tilt, b.tilt)
    assert springs(m, "fixed-free")["bearing_2"] == (0.0,) * 6
    for support in MOUNTINGS:
        assert springs(m, support)["bearing_1"] == (b.axial, b.radial, b.radial, 0.0, b.tilt, b.tilt)


def test_a_radial_only_far_bearing_is_read_and_shown_and_refuses_fixed_fixed(capsys, tmp_path) -> None:
    m = machine_from_toml(REFERENCE_TOML + DEEP_GROOVE)
    assert m.far_bearing == dataclasses.replace(m.bearing, axial=0.0, radial=200e6, tilt=0.0)
    assert m.source("far_bearing.axial") == "default" and m.source("far_bearing.radial") == "given"
    assert springs(m, "fixed-floating")["bearing_2"] == (0.0, 200e6, 200e6, 0.0, 0.0, 0.0)
    with pytest.raises(ConfigError) as info:
        build_layout(m, 0.75, "fixed-fixed")
    assert str(info.value) == ("support = 'fixed-fixed': the far bearing carries no axial load (far_bearing.axial "
                               "= 0, a radial-only bearing): mount it fixed-floating (fixed-supported)")
    assert m.mountings == ("fixed-floating", "fixed-free")
    path = tmp_path / "axis.toml"
    path.write_text(REFERENCE_TOML + DEEP_GROOVE, encoding="utf-8")
    assert main(["machine", "show", "--machine", str(path)]) == 0
    out = capsys.readouterr().out
    assert "far end (x = 1.5 m), [far_bearing]:" in out
    assert "fixed-fixed                        not possible (the far bearing takes no axial load)" in out
    assert "fixed-floating (fixed-supported)   radial 200 N/um" in out
    assert main(["machine", "check", "--machine", str(path), "--json"]) == 0
    assert [r["support"] for r in json.loads(capsys.readouterr().out)] == ["fixed-floating", "fixed-free"]
    assert main(["modes", "--machine", str(path), "--stroke", "0.75", "--support", "fixed-fixed"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


@pytest.mark.slow
@pytest.mark.parametrize("study", ["stroke", "mass", "position", "map"])
def test_a_study_of_an_axis_with_a_radial_only_far_bearing_takes_the_mounting_it_can(study: str, capsys,
                                                                                     tmp_path) -> None:
    """`bs-pin study` on a deep-groove far bearing: the fixed-floating rows alone, and a note
    that fixed-fixed is not studied (it was a refusal)."""
    path = tmp_path / "axis.toml"
    path.write_text(REFERENCE_TOML + DEEP_GROOVE, encoding="utf-8")
    assert main(["study", study, "--machine", str(path), "--out", str(tmp_path / "s")]) == 0
    assert "note: fixed-fixed not studied: the far bearing carries no axial load" in capsys.readouterr().err
    rows = (tmp_path / "s" / f"{study}.csv").read_text().splitlines()[1:]
    assert rows and all(r.startswith("fixed-floating,") for r in rows)


def test_a_far_bearing_from_catalogue_values() -> None:
    m = machine_from_toml(REFERENCE_TOML + '\n[far_bearing]\ncatalogue_axial = "600 N/um"\narrangement = "db"\n'
                                           'spread = "40 mm"\n')
    radial, tilt, _ = catalogue.bearing_set(600e6, "DB", catalogue.SUPPORT_BEARING_ANGLE_RAD, 0.04)
    assert (m.far_bearing.axial, m.far_bearing.radial, m.far_bearing.tilt) == pytest.approx((600e6, radial, tilt))
    assert m.far_bearing.radial == pytest.approx(100e6)
    assert m.source("far_bearing.radial").startswith("catalogue_axial x cot^2")


@pytest.mark.parametrize("text, message", [
    ('\n[far_bearing]\nradial = "200 N/um"\nwidth = 1\n', "far_bearing.width = 1: unknown key"),
    ('\n[far_bearing]\naxial = "200 N/um"\n', "far_bearing.radial = None: missing key in [far_bearing]"),
    ('\n[far_bearing]\nradial = -1.0\n', "far_bearing.radial = -1.0: must be a finite number > 0 [N/m]"),
    ('\n[far_bearing]\nradial = 2.0e8\narrangement = "DB"\n',
     "far_bearing.arrangement = 'DB': has no effect without far_bearing.catalogue_axial"),
])
def test_a_bad_far_bearing_is_refused_naming_its_field(text: str, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        machine_from_toml(REFERENCE_TOML + text, "axis.toml")
    assert message in str(info.value)


def test_the_catalogue_name_fixed_supported_is_the_papers_fixed_floating(capsys) -> None:
    assert check_support("fixed-supported") == "fixed-floating"
    assert [check_support(s) for s in MOUNTINGS] == list(MOUNTINGS)
    with pytest.raises(ConfigError) as info:
        check_support("fixed-fre")
    assert str(info.value) == ("support = 'fixed-fre': must be one of 'fixed-fixed', 'fixed-floating', 'fixed-free' "
                               "('fixed-supported' is 'fixed-floating'); did you mean 'fixed-free'?")
    assert main(["modes", "--stroke", "0.75", "--support", "fixed-supported", "--json", "--segments", "3"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["support"] == "fixed-floating"
    ref = analyse(build_layout(reference_machine(), 0.75, "fixed-floating"))
    assert data["static_axial_stiffness_n_per_m"] == pytest.approx(ref.static_axial_stiffness_n_per_m, rel=1e-9)


RIGID = dict(axial=1e12, radial=1e12, tilt=1e10)  # ~1000 x a support bearing: rigid, not ill-conditioned


@pytest.mark.slow
@pytest.mark.parametrize("support", MOUNTINGS)
def test_the_plain_screw_on_rigid_bearings_is_the_catalogues_critical_speed(support: str) -> None:
    """The catalogue's case: a plain screw between rigid supports (the far end rigid for
    fixed-fixed, radially rigid with tilt free for fixed-supported, absent for fixed-free): the
    model's first bending within 2 % of 60 lambda^2/(2 pi L^2) sqrt(EI/(rho A))."""
    m = reference_machine()
    rigid = dataclasses.replace(m.bearing, **RIGID)
    far = dataclasses.replace(rigid, tilt=0.0) if support == "fixed-floating" else rigid
    machine = dataclasses.replace(m, bearing=rigid, far_bearing=far)
    row = screw_checks(machine, (support,))[0]
    assert row["model_screw_alone_rpm"] == pytest.approx(row["critical_speed_rpm"], rel=0.02)
    # and "alone" is the plain screw: no rigid block over the nut, no nut springs
    assert plain_screw(machine).nut.length == pytest.approx(1e-3 * m.screw.span)
    assert plain_screw(machine).nut.radial == plain_screw(machine).nut.tilt == 0.0


def test_fixed_free_on_every_engine_is_one_answer() -> None:
    """A fixed-free axis (no far bearing): the multibody, lumped and banded paths agree."""
    m = reference_machine()
    layout = build_layout(m, 0.6, "fixed-free", segments=30)
    multibody, banded = analyse(layout, "multibody"), analyse(layout, "banded")
    k = len(banded.frequencies_hz)
    np.testing.assert_allclose(banded.frequencies_hz, multibody.frequencies_hz[:k], rtol=1e-9)
    lumped = analyse(layout, "lumped")
    np.testing.assert_allclose(lumped.frequencies_hz, multibody.frequencies_hz, rtol=1e-9,
                               atol=1e-9 * multibody.frequencies_hz.max())
    # the cantilevered screw: its first bending far below the supported screw's
    supported = analyse(build_layout(m, 0.6, "fixed-floating", segments=30), "banded")
    assert banded.frequencies_hz[0] < 0.5 * supported.frequencies_hz[0]


@pytest.mark.slow
def test_a_dn_limit_caps_the_permitted_speed_and_says_so(capsys, tmp_path) -> None:
    text = (ROOT_MACHINES / "small-25x5.toml").read_text(encoding="utf-8").replace("[screw]", '[screw]\ndn_limit = "70000 mm/min"')
    m = machine_from_toml(text)
    assert m.screw.dn_limit == pytest.approx(70.0 / 60.0) and m.screw.nominal_d == pytest.approx(0.025)
    rows = {r["support"]: r for r in screw_checks(m)}
    assert rows["fixed-fixed"]["dn_speed_rpm"] == pytest.approx(70000 / 25)
    assert rows["fixed-fixed"]["permissible_speed_rpm"] == pytest.approx(2800) and rows["fixed-fixed"]["speed_limit"] == "DN"
    free = rows["fixed-free"]
    assert free["speed_limit"] == "critical speed" and free["permissible_speed_rpm"] == pytest.approx(0.8 * free["critical_speed_rpm"])
    without = {r["support"]: r for r in screw_checks(machine_from_toml(text.replace('dn_limit = "70000 mm/min"\n', "")))}
    assert "dn_speed_rpm" not in without["fixed-fixed"] and without["fixed-fixed"]["speed_limit"] == "critical speed"


def test_a_preload_outside_its_share_of_the_rating_is_implausible_and_values_are_quoted_as_written() -> None:
    catalogue_nut = REFERENCE_TOML.replace("axial = 8.0e8\n", 'catalogue_rigidity = "980 N/um"\npreload = "2 kN"\n'
                                                                'dynamic_load_rating = "12 kN"\n', 1)
    with pytest.raises(ConfigError) as info:
        machine_from_toml(catalogue_nut, "axis.toml")
    assert str(info.value) == ("axis.toml:23: nut.preload = 2 kN: is 16.7 % of nut.dynamic_load_rating = 12000 N; "
                               "ball-nut preloads are 1-15 % of it (a research case: load it with plausibility='warn')")
    with pytest.warns(ImplausibleValue, match="16.7 % of nut.dynamic_load_rating"):
        machine_from_toml(catalogue_nut, plausibility="warn")
    assert machine_from_toml(catalogue_nut.replace('preload = "2 kN"', 'preload = "1.2 kN"')).nut.axial > 0
    with pytest.raises(ConfigError) as info:
        machine_from_toml(REFERENCE_TOML.replace("length = 0.10", 'length = "2 m"', 1), "axis.toml")
    assert str(info.value) == "axis.toml:19: nut.length = 2 m: must be shorter than screw.span = 1.5 m"
