"""The generated URDF: loads unchanged in Pinocchio and yourdfpy, carries every spring, matches models/."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from bs_pin.cli.main import main
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import Machine
from bs_pin.model.urdf import layout_to_urdf, read_springs
from bs_pin.solvers.analysis import lumped_system, multibody_system

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("generate_urdf_models", ROOT / "scripts" / "generate_urdf_models.py")
generate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(generate)  # type: ignore[union-attr]


@pytest.fixture(scope="module")
def layout(machine: Machine):
    return build_layout(machine, 0.9, "fixed-fixed", Workpiece(15.6, (0.25, -0.15), 0.15))


def test_committed_models_match_the_generator() -> None:
    files = generate.model_files()
    assert len(files) >= 8
    for name, text in files.items():
        path = ROOT / "models" / "urdf" / name
        assert path.exists(), f"missing {path}: run `make urdf-models`"
        assert path.read_text(encoding="utf-8") == text, f"{name} drifted from the generator: run `make urdf-models`"


def test_committed_models_rebuild_the_same_system_from_the_file_alone(machine: Machine) -> None:
    text = (ROOT / "models" / "urdf" / "feed_axis_fixed-floating_s0.90_workpiece.urdf").read_text()
    from_file = multibody_system(text)
    expected = lumped_system(build_layout(machine, 0.9, "fixed-floating", Workpiece(15.6, (0.25, 0.15), 0.15)))
    from_file = from_file.permuted_to(expected.labels)
    np.testing.assert_allclose(from_file.mass, expected.mass, rtol=0, atol=1e-12 * np.abs(expected.mass).max())
    np.testing.assert_allclose(from_file.stiffness, expected.stiffness, rtol=0,
                               atol=1e-12 * np.abs(expected.stiffness).max())


def test_bushings_round_trip_exactly(layout) -> None:
    springs = read_springs(layout_to_urdf(layout))
    assert springs.bushings == layout.bushings
    assert springs.load == layout.load


def test_loads_in_yourdfpy_with_the_bodies_of_the_model(layout, tmp_path: Path) -> None:
    path = tmp_path / "axis.urdf"
    path.write_text(layout_to_urdf(layout))
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    assert robot.validate()
    assert set(robot.link_map) == {"world", "screw_left", "screw_nut", "screw_right", "table", "workpiece"}
    kinds = {name: j.type for name, j in robot.joint_map.items()}
    assert kinds == {"screw_left_float": "floating", "screw_nut_float": "floating",
                     "screw_right_float": "floating", "table_float": "floating", "workpiece_fixed": "fixed"}
    # yourdfpy's forward kinematics put the workpiece where the layout says.
    wp = layout.body("table").parts[1]
    np.testing.assert_allclose(robot.get_transform("workpiece", "world")[:3, 3], wp.centre_world, atol=1e-12)
    geometries = {v.name: v.geometry for link in robot.robot.links for v in link.visuals}
    assert geometries["screw_nut_shape"].cylinder is not None
    assert geometries["table_shape"].box is not None and geometries["workpiece_shape"].box is not None
    assert geometries["marker_bearing_2"].sphere is not None and geometries["marker_guide_3"].sphere is not None


def test_loads_in_pinocchio_as_free_flyers(layout) -> None:
    model = pin.buildModelFromXML(layout_to_urdf(layout))
    assert model.nv == 24 and model.njoints == 5
    assert all(model.joints[j].shortname() == "JointModelFreeFlyer" for j in range(1, 5))
    geometry = pin.buildGeomFromUrdfString(model, layout_to_urdf(layout), pin.GeometryType.VISUAL)
    assert geometry.ngeoms >= 4 + 1 + 3 + 4 + 1


def test_urdf_command_writes_the_generator_text(tmp_path: Path, machine: Machine) -> None:
    out = tmp_path / "x.urdf"
    assert main(["urdf", "--stroke", "0.5", "--support", "fixed-floating", "--workpiece-mass", "30",
                 "--workpiece-at", "0.1", "0.05", "-o", str(out)]) == 0
    expected = layout_to_urdf(build_layout(machine, 0.5, "fixed-floating", Workpiece(30.0, (0.1, 0.05), 0.15)))
    assert out.read_text() == expected
