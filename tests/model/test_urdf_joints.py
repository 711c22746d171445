"""The generic engine on hand-written URDFs of every joint type, links named screw* included.

A body on a revolute joint has one coordinate, on a planar three, on a prismatic one: the mode
kinds come from what each coordinate moves in world axes (``modal.motion_component``), so a
screw link on a revolute about world x is in torsion, and a joint along or about no world axis
is an honest ``other``, never a crash (``KeyError: 'v0'`` before).
"""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from bs_pin import analyse_urdf, modal
from bs_pin.cli.main import main

NS = "https://github.com/bs-pin/bs_pin/urdf"
STIFF = 1.0e7  # [N/m], [N*m/rad] every component of every test spring


def link(name: str, mass: float = 2.0) -> str:
    """A link of ``mass`` [kg] with a unit-ish diagonal inertia, centre at its origin."""
    i = 0.1 * mass
    return (f'<link name="{name}"><inertial><origin xyz="0 0 0"/><mass value="{mass}"/>'
            f'<inertia ixx="{i}" ixy="0" ixz="0" iyy="{1.5 * i}" iyz="0" izz="{2 * i}"/></inertial></link>')


def joint(name: str, kind: str, parent: str, child: str, xyz: str = "0 0 0", rpy: str = "0 0 0",
          axis: str = "1 0 0") -> str:
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if kind in ("revolute", "prismatic") else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}</joint>')


def bushing(name: str, body_a: str, body_b: str, xyz: str, k: float = STIFF) -> str:
    return (f'<bs_pin:bushing name="{name}" kind="joint" body_a="{body_a}" body_b="{body_b}">'
            f'<bs_pin:point xyz="{xyz}" frame="world" unit="m"/>'
            f'<bs_pin:stiffness translational="{k} {2 * k} {3 * k}" translational_unit="N/m" '
            f'rotational="{k} {2 * k} {3 * k}" rotational_unit="N*m/rad"/></bs_pin:bushing>')


def robot(*elements: str, load: str | None = None) -> str:
    body = "".join(elements)
    if load is not None:
        body += f'<bs_pin:load body="{load}" xyz="0.5 0.2 0.3" direction="1 1 1" frame="world" unit="m"/>'
    return f'<?xml version="1.0"?><robot name="r" xmlns:bs_pin="{NS}"><link name="world"/>{body}</robot>'


def one_joint(kind: str, axis: str = "1 0 0", rpy: str = "0 0 0", name: str = "screw_a") -> str:
    """One link ``name`` on a joint of ``kind`` at (0.5, 0, 0), held to the ground by a spring."""
    return robot(link(name), joint("j", kind, "world", name, "0.5 0 0", rpy, axis),
                 bushing("hold", "world", name, "0.5 0 0"), load=name)


CASES = {  # kind, axis, rpy -> the components the joint's coordinates move
    "revolute x": ("revolute", "1 0 0", "0 0 0", ["rx"]),
    "revolute -z": ("revolute", "0 0 -1", "0 0 0", ["-rz"]),
    "revolute tilted": ("revolute", "1 1 0", "0 0 0", ["about (0.7071 0.7071 0)"]),
    "continuous y": ("continuous", "0 1 0", "0 0 0", ["ry"]),
    "prismatic x": ("prismatic", "1 0 0", "0 0 0", ["x"]),
    "prismatic turned": ("prismatic", "0 0 1", "0.3 0 0", ["along (0 -0.2955 0.9553)"]),
    "planar": ("planar", "0 0 1", "0 0 0", ["x", "y", "rz"]),
    "planar on its side": ("planar", "0 0 1", f"0 {math.pi / 2} 0", ["-z", "y", "rx"]),
    "floating": ("floating", "1 0 0", "0 0 0", ["x", "y", "z", "rx", "ry", "rz"]),
    "floating turned": ("floating", "1 0 0", "0 0 0.7", ["along (0.7648 0.6442 0)", "along (-0.6442 0.7648 0)",
                                                        "z", "about (0.7648 0.6442 0)",
                                                        "about (-0.6442 0.7648 0)", "rz"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("name", ["screw_a", "carriage"])
def test_every_joint_type_is_labelled_and_classified(case: str, name: str) -> None:
    kind, axis, rpy, components = CASES[case]
    result = analyse_urdf(one_joint(kind, axis, rpy, name))
    assert result.labels == [(name, c) for c in components]
    body_kind = "screw" if name.startswith("screw") else "table"
    expected = [modal.kind_of_coordinate(body_kind, c) for c in components]
    for j in range(len(components)):
        info = result.mode_info(j)
        assert info.kind in expected and info.frequency_hz > 0
        assert sum(info.energy_by_kind.values()) == pytest.approx(1.0)
        assert set(info.energy_by_kind) == set(modal.kinds_present(expected))


def test_a_screw_on_a_revolute_about_x_is_in_torsion_and_tilted_axes_are_other() -> None:
    assert analyse_urdf(one_joint("revolute", "1 0 0")).mode_info(0).kind == "torsion"
    assert analyse_urdf(one_joint("revolute", "0 0 1")).mode_info(0).kind == "lateral y"  # bends in y
    assert analyse_urdf(one_joint("revolute", "0 0 1", name="table")).mode_info(0).kind == "table rocking"
    assert analyse_urdf(one_joint("prismatic", "0 0 -1")).mode_info(0).kind == "lateral z"
    assert analyse_urdf(one_joint("revolute", "1 1 0")).mode_info(0).kind == "other"


def test_a_revolute_has_the_frequency_of_its_spring_about_the_axis() -> None:
    """A revolute about world y through the spring point: omega^2 = k_ry / I_yy."""
    result = analyse_urdf(one_joint("revolute", "0 1 0"))
    i_yy = 1.5 * 0.1 * 2.0
    assert result.frequencies_hz[0] == pytest.approx(math.sqrt(2 * STIFF / i_yy) / (2 * math.pi), rel=1e-12)


def test_a_fixed_joint_adds_no_coordinate_and_a_chain_of_mixed_joints_works(tmp_path: Path, capsys) -> None:
    text = robot(link("base", 5.0), joint("to_base", "prismatic", "world", "base", "0.5 0 0", axis="1 0 0"),
                 link("screw_shaft", 1.0), joint("spin", "revolute", "base", "screw_shaft", "0 0 0.1", axis="1 0 0"),
                 link("screw_cap", 0.5), joint("cap", "fixed", "screw_shaft", "screw_cap", "0.2 0 0"),
                 link("slide", 3.0), joint("plane", "planar", "base", "slide", "0 0.3 0"),
                 link("free", 1.0), joint("fly", "floating", "world", "free", "1 1 1"),
                 bushing("b1", "world", "base", "0.5 0 0"), bushing("b2", "base", "screw_shaft", "0.5 0 0.1"),
                 bushing("b3", "base", "slide", "0.5 0.3 0"), bushing("b4", "world", "free", "1 1 1"),
                 bushing("b5", "screw_cap", "free", "0.7 0 0.1"), load="screw_cap")
    result = analyse_urdf(text)
    assert sorted(result.labels) == sorted([("base", "x"), ("screw_shaft", "rx"), ("slide", "x"), ("slide", "y"),
                                            ("slide", "rz"), ("free", "x"), ("free", "y"), ("free", "z"),
                                            ("free", "rx"), ("free", "ry"), ("free", "rz")])
    kinds = {result.mode_info(j).kind for j in range(len(result.labels))}
    assert kinds <= set(modal.MODE_KINDS) and not result.modes.rigid.any()
    path = tmp_path / "chain.urdf"
    path.write_text(text)
    assert main(["modes", "--urdf", str(path)]) == 0
    out = capsys.readouterr()
    assert "torsion" in out.out and out.err == ""
    assert main(["modes", "--urdf", str(path), "--json", "--shapes", str(tmp_path / "s.csv")]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["modes"]) == 10 and all(m["kind"] for m in data["modes"])
    rows = (tmp_path / "s.csv").read_text().splitlines()[1:]
    units = {tuple(r.split(",")[:2]): r.split(",")[2] for r in rows}
    assert units[("screw_shaft", "rx")] == "rad/sqrt(kg)" and units[("base", "x")] == "m/sqrt(kg)"


def test_other_coordinates_get_their_own_kind_in_the_batched_classifier() -> None:
    kinds = ["axial", modal.OTHER_KIND, modal.OTHER_KIND]
    energy = np.array([[0.4, 0.9], [0.3, 0.05], [0.3, 0.05]])
    assert list(modal.mode_kinds(energy, kinds)) == ["other", "axial"]
    assert modal.kind_energies(energy, kinds).shape == (len(modal.MODE_KINDS) + 1, 2)
    assert modal.classify(energy[:, 0], [("a", "x"), ("a", "v0"), ("a", "mixed")], {})[0] == "other"


@pytest.mark.parametrize("twist, component", [
    ((1, 0, 0, 0, 0, 0), "x"), ((0, -2, 0, 0, 0, 0), "-y"), ((0, 0, 0, 0, 0, 3), "rz"),
    ((0, 0, 0, -1, 0, 0), "-rx"), ((1, 1, 0, 0, 0, 0), "along (0.7071 0.7071 0)"),
    ((0, 0, 0, 0, 1, 1), "about (0 0.7071 0.7071)"), ((1, 0, 0, 1, 0, 0), "mixed"),
    ((1, 1e-12, 0, 0, 0, 0), "x"),
    ((-1, -1, -0.0, 0, 0, 0), "along (-0.7071 -0.7071 0)"),  # a signed zero prints as 0, not -0
    # the tolerance is relative to the largest entry, and a part of exactly tol still counts as none
    ((0, 0, 5e-10, 0, 0, 5), "rz"), ((5, 0, 0, 0, 0, 5e-10), "x"), ((1, 0, 0, 1e-9, 0, 0), "x")])
def test_motion_component_names_the_world_axis_or_says_what_it_is(twist, component) -> None:
    assert modal.motion_component(twist) == component
    assert modal.is_translation(component) == (component.lstrip("-") in "xyz" or component.startswith("along"))


def test_motion_component_takes_six_values_of_any_shape_and_warns_of_nothing() -> None:
    twist = np.array([0.0, 0.0, 0.0, 0.0, -2.0, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a deprecation today is an error in a later numpy
        for shape in ((6,), (6, 1), (1, 6), (2, 3)):  # a Jacobian's column, a row
            assert modal.motion_component(twist.reshape(shape)) == "-ry", shape


# ------------------------------------------------------------------ without a bs_pin:load
def test_modes_need_no_load_and_the_load_results_are_not_available(tmp_path: Path, capsys) -> None:
    text = robot(link("screw_a"), joint("j", "revolute", "world", "screw_a", "0.5 0 0", axis="1 0 0"),
                 link("slide"), joint("s", "prismatic", "world", "slide", "0 1 0", axis="1 0 0"),
                 bushing("hold", "world", "screw_a", "0.5 0 0"), bushing("rail", "world", "slide", "0 1 0"))
    result = analyse_urdf(text)
    with_load = analyse_urdf(text.replace("</robot>", '<bs_pin:load body="slide" xyz="0 1 0" direction="1 0 0" '
                                                      'frame="world" unit="m"/></robot>'))
    np.testing.assert_array_equal(result.frequencies_hz, with_load.frequencies_hz)
    assert result.system.load is None and not result.has_load and with_load.has_load
    assert (result.feed_mode, result.feed_mode_number, result.feed_mode_hz) == (None, None, None)
    assert result.static_axial_stiffness_n_per_m is None and result.static_axial_stiffness_n_per_m is None
    assert [result.mode_info(j).kind for j in range(2)] == [with_load.mode_info(j).kind for j in range(2)]
    assert result.system.permuted_to(result.labels[::-1]).load is None
    path = tmp_path / "no-load.urdf"
    path.write_text(text)
    assert main(["modes", "--urdf", str(path)]) == 0
    out = capsys.readouterr()
    assert out.err == "" and "n/a" in out.out and "<bs_pin:load>" in out.out and not re.search(r"\bnan\b", out.out, re.I)
    assert "<- feed" not in out.out
    assert main(["modes", "--urdf", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert "static_axial_stiffness_n_per_m" not in data and "feed_mode_hz" not in data
    assert "bs_pin:load" in data["note"] and len(data["frequencies_hz"]) == 2
    assert not any(m["feed"] for m in data["modes"])


def test_what_needs_the_load_says_which_element_is_missing() -> None:
    from bs_pin.engines import multibody
    from bs_pin.errors import UrdfError

    text = robot(link("slide"), joint("s", "prismatic", "world", "slide", "0 1 0", axis="1 0 0"),
                 bushing("rail", "world", "slide", "0 1 0"))
    with pytest.raises(UrdfError, match=r"^URDF has no <bs_pin:load> element: the static stiffness"):
        multibody.load_vector(multibody.load_multibody(text))


# ------------------------------------------------------------------ ill-conditioning
def two_sliders(k_soft: float, k_stiff: float) -> str:
    """A 1 kg slider on a spring k_soft and a 1 t slider on k_stiff, each on a prismatic x."""
    def held(name: str, mass: float, y: float, spring: str, k: float) -> str:
        return (link(name, mass) + joint(f"{name}_x", "prismatic", "world", name, f"0 {y} 0", axis="1 0 0")
                + f'<bs_pin:bushing name="{spring}" kind="joint" body_a="world" body_b="{name}">'
                  f'<bs_pin:point xyz="0 {y} 0" frame="world" unit="m"/>'
                  f'<bs_pin:stiffness translational="{k} 0 0" translational_unit="N/m" rotational="0 0 0" '
                  f'rotational_unit="N*m/rad"/></bs_pin:bushing>')
    return robot(held("light", 1.0, 0.0, "soft", k_soft), held("heavy", 1000.0, 1.0, "stiff", k_stiff), load="light")


def test_an_ill_conditioned_urdf_warns_naming_its_springs(tmp_path: Path, capsys) -> None:
    """Springs 1e12 apart (1e3 and 1e15 N/m), masses 1 and 1000 kg: eigenvalue spread 1e9."""
    result = analyse_urdf(two_sliders(1.0e3, 1.0e15))
    np.testing.assert_allclose(result.frequencies_hz, np.sqrt([1.0e3, 1.0e12]) / (2 * math.pi), rtol=1e-6)
    assert len(result.warnings) == 1
    warning = result.warnings[0]
    assert warning.startswith("ill-conditioned model: eigenvalue spread 1.00e+09 > 1e+08")
    assert warning.endswith("the highest mode is held by stiff k_x = 1e+15, the lowest by soft k_x = 1e+03: "
                            "their stiffness ratio causes it")
    assert analyse_urdf(two_sliders(1.0e3, 1.0e9)).warnings == ()  # spread 1e3
    path = tmp_path / "spread.urdf"
    path.write_text(two_sliders(1.0e3, 1.0e15))
    assert main(["modes", "--urdf", str(path)]) == 0
    err = capsys.readouterr().err
    assert err == f"bs-pin: warning: {warning}\n"


def test_the_warning_names_the_spring_component_in_its_own_frame() -> None:
    """The stiff spring turned 90 deg about z: its k_y is world x, and the warning says k_y."""
    text = two_sliders(1.0e3, 1.0e15)
    assert 'translational="1000000000000000.0 0 0"' in text
    text = text.replace('translational="1000000000000000.0 0 0"', 'translational="0 1e15 0"')
    text = text.replace('body_b="heavy">', f'body_b="heavy" rpy="0 0 {math.pi / 2}">')
    assert "held by stiff k_y = 1e+15, the lowest by soft k_x = 1e+03" in analyse_urdf(text).warnings[0]
