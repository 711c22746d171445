"""The multibody engine on a model it was not written for: a UR arm from example-robot-data.

A bushing per revolute joint (parent link to child link, at the joint origin) turns the arm
into a spring-mass system. The Pinocchio result (CRBA mass, frame-Jacobian stiffness) is
compared with a computation that uses no Pinocchio (``robots.reference_system``: central finite
differences of yourdfpy forward kinematics, inertias from yourdfpy's inertial elements) and
with the analytic stiffness: a point on a revolute axis has no relative translation and a
relative rotation axis * q_j, so K = diag(a_j^T diag(k_rot) a_j), and k_rot * I if isotropic.
"""

from __future__ import annotations

import importlib.metadata
import re
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg

from bs_pin.solvers import analysis
from bs_pin.engines import robots
from bs_pin.errors import BsPinError, UrdfError
from bs_pin.model.urdf import read_springs

ARMS = {"ur5": "ur_description/urdf/ur5_robot.urdf", "ur10": "ur_description/urdf/ur10_robot.urdf"}
K_ROT, K_TRANS = 1.0e5, 1.0e8  # [N*m/rad], [N/m]: k_trans >> k_rot shows any off-axis bushing
K_ROT_XYZ = (1.0e5, 2.0e5, 3.0e5)  # [N*m/rad] anisotropic rotational stiffness, world axes
# Central differences with step h = robots.FD_STEP = 1e-5: a Jacobian column is off by h^2/6
# relative (sin h / h), doubled in the quadratic forms M and K, so h^2/3 = 3.3e-11 plus round-off
# eps/h ~ 2e-11 (measured 3.3e-11 on M and K, 1.7e-11 on the load); 1e-8 leaves a margin of 300.
RTOL = 1.0e-8

try:
    importlib.metadata.distribution(robots.DISTRIBUTION)
    MISSING = ""
except importlib.metadata.PackageNotFoundError:
    MISSING = "example-robot-data is not installed (pip install bs_pin[robots]): no UR arm URDF"
needs_robot_data = pytest.mark.skipif(bool(MISSING), reason=MISSING)


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def anisotropic(urdf_text: str) -> str:
    """The same bushings with rotational stiffness K_ROT_XYZ."""
    return re.sub(r'rotational="[^"]*"', f'rotational="{" ".join(map(str, K_ROT_XYZ))}"', urdf_text)


@pytest.fixture(scope="module", params=sorted(ARMS))
def arm(request) -> SimpleNamespace:
    if MISSING:
        pytest.skip(MISSING)
    original = robots.find_robot_urdf(ARMS[request.param]).read_text()
    text = robots.add_joint_bushings(original, K_ROT, K_TRANS)
    ref = robots.reference_system(text)
    return SimpleNamespace(name=request.param, original=original, text=text, ref=ref,
                           system=analysis.multibody_system(text).permuted_to(ref.labels),
                           robot=robots.load_yourdfpy(text))


@needs_robot_data
def test_urdf_with_bushings_still_loads_in_yourdfpy(arm):
    before = robots.load_yourdfpy(arm.original)
    assert list(arm.robot.link_map) == list(before.link_map)
    assert list(arm.robot.joint_map) == list(before.joint_map)
    assert arm.robot.actuated_joint_names == before.actuated_joint_names
    springs = read_springs(arm.text)
    revolute = [j.name for j in before.robot.joints if j.type == "revolute"]
    assert [b.name for b in springs.bushings] == revolute and len(revolute) == 6
    assert springs.load is not None and springs.load.body == "tool0"
    for b in springs.bushings:  # at the origin of the joint's child link, zero configuration
        np.testing.assert_allclose(b.point_world, before.get_transform(b.body_b)[:3, 3], atol=1e-15)


@needs_robot_data
def test_mass_matrix_matches_finite_difference_kinematics(arm):
    assert relative_difference(arm.system.mass, arm.ref.mass) < RTOL
    np.linalg.cholesky(arm.system.mass)


@needs_robot_data
def test_isotropic_joint_stiffness_is_k_identity(arm):
    identity = K_ROT * np.eye(len(arm.ref.labels))
    np.testing.assert_allclose(arm.system.stiffness, identity, rtol=0, atol=1e-9 * K_ROT)
    assert relative_difference(arm.ref.stiffness, identity) < RTOL


@needs_robot_data
def test_anisotropic_joint_stiffness_is_diagonal_in_the_joint_axes(arm):
    text = anisotropic(arm.text)
    system = analysis.multibody_system(text).permuted_to(arm.ref.labels)
    axes = [arm.robot.get_transform(arm.robot.joint_map[j].child)[:3, :3] @ arm.robot.joint_map[j].axis
            for j in arm.robot.actuated_joint_names]
    analytic = np.diag([a @ (np.asarray(K_ROT_XYZ) * a) for a in axes])
    np.testing.assert_allclose(system.stiffness, analytic, rtol=0, atol=1e-9 * max(K_ROT_XYZ))
    assert relative_difference(system.stiffness, robots.reference_system(text).stiffness) < RTOL


@needs_robot_data
def test_load_vector_and_frequencies_match_the_reference(arm):
    assert relative_difference(arm.system.load, arm.ref.load) < RTOL
    result = analysis.analyse_system(arm.system)
    reference_hz = np.sqrt(scipy.linalg.eigh(arm.ref.stiffness, arm.ref.mass, eigvals_only=True)) / (2 * np.pi)
    assert not result.modes.rigid.any()
    np.testing.assert_allclose(result.modes.frequencies_hz, reference_hz, rtol=RTOL)
    assert result.static_axial_stiffness_n_per_m > 0


def test_find_robot_urdf_errors_are_bs_pin_errors(monkeypatch):
    with pytest.raises(BsPinError, match="no file robots/none/nothing.urdf|not installed"):
        robots.find_robot_urdf("none/nothing.urdf")

    def absent(name: str):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", absent)
    with pytest.raises(robots.RobotDataError, match="example-robot-data is not installed"):
        robots.find_robot_urdf(ARMS["ur5"])


def test_add_joint_bushings_refuses_what_it_cannot_write():
    fixed_only = '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="fixed">' \
                 '<parent link="a"/><child link="b"/></joint></robot>'
    with pytest.raises(UrdfError, match="no revolute joint"):
        robots.add_joint_bushings(fixed_only, K_ROT, K_TRANS)
    hinge = fixed_only.replace('type="fixed">', 'type="revolute"><axis xyz="0 0 1"/>'
                               '<limit lower="-1" upper="1" effort="1" velocity="1"/>')
    with pytest.raises(UrdfError, match="must be >= 0"):
        robots.add_joint_bushings(hinge, -1.0, K_TRANS)
    with pytest.raises(UrdfError, match="not a link"):
        robots.add_joint_bushings(hinge, K_ROT, K_TRANS, load_link="nowhere")
