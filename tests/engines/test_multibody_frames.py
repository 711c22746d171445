"""The multibody path's frames and coordinate labels (mutation run of engines/multibody.py).

A bushing's two ends are frames hung on their links at the spring's point; a free-flyer whose
joint frame is turned is described in its joint axes, and says so in its labels, while the
physics (frequencies, static stiffness) does not depend on the coordinates it is written in.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from bs_pin import modal
from bs_pin.solvers.analysis import multibody_system
from bs_pin.engines.multibody import (
    FRAME_PREFIX,
    load_multibody,
    load_vector,
    stiffness_matrix,
)
from bs_pin.errors import UrdfError
from bs_pin.model.layout import COMPONENTS, GROUND, build_layout
from bs_pin.model.machine import Machine
from bs_pin.model.urdf import layout_to_urdf

TABLE_JOINT = ('<child link="table"/>\n    <origin xyz="0.75 -0.05 0.1" rpy="0 0 0"/>')
TABLE_INERTIAL = ('<link name="table">\n    <inertial>\n      <origin xyz="0 0 0" rpy="0 0 0"/>')


@pytest.fixture(scope="module")
def urdf_text(machine: Machine) -> str:
    text = layout_to_urdf(build_layout(machine, 0.75))
    assert text.count(TABLE_JOINT) == 1 and text.count(TABLE_INERTIAL) == 1
    return text


def table_turned(text: str, angle: float) -> str:
    """The table's free-flyer frame turned by ``angle`` about z, its inertia turned back: the
    same machine in other coordinates (the springs' points are world points)."""
    text = text.replace(TABLE_JOINT, TABLE_JOINT.replace('rpy="0 0 0"', f'rpy="0 0 {angle!r}"'))
    return text.replace(TABLE_INERTIAL, TABLE_INERTIAL.replace('rpy="0 0 0"', f'rpy="0 0 {-angle!r}"'))


@pytest.mark.parametrize("joints_named_as_links", [False, True])
def test_each_bushing_end_is_a_frame_on_its_link_at_the_spring_point(urdf_text: str, joints_named_as_links) -> None:
    """Also when a joint has its child link's name (URDF allows it): the frame hangs on the link."""
    if joints_named_as_links:
        urdf_text = urdf_text.replace('_float" type="floating"', '" type="floating"')
    mb = load_multibody(urdf_text)
    data = mb.model.createData()
    pin.framesForwardKinematics(mb.model, data, mb.q0)
    assert len(mb.bushing_frames) == len(mb.springs.bushings) == 10
    for b, ends in zip(mb.springs.bushings, mb.bushing_frames):
        for side, link, frame_id in zip("ab", (b.body_a, b.body_b), ends):
            if link == GROUND:
                assert frame_id is None
                continue
            frame = mb.model.frames[frame_id]
            assert frame.name == f"{FRAME_PREFIX}_{b.name}_{side}"
            assert frame.parentFrame == mb.model.getFrameId(link, pin.FrameType.BODY)
            assert frame.parentJoint == mb.model.frames[frame.parentFrame].parentJoint
            np.testing.assert_allclose(data.oMf[frame_id].translation, b.point_world, rtol=0, atol=1e-15)
            np.testing.assert_allclose(data.oMf[frame_id].rotation, np.eye(3), rtol=0, atol=1e-15)


def test_a_turned_free_flyer_is_labelled_by_its_motion_in_world_axes(urdf_text: str) -> None:
    """Each coordinate is named by what it moves in world axes: a table frame turned 0.5 rad
    about z moves along and about (cos 0.5, sin 0.5, 0) and its normal; z and rz stay; a turn
    of a nanoradian moves along the world axes to round-off and keeps their names."""
    plain = load_multibody(urdf_text).dof_labels
    turned = load_multibody(table_turned(urdf_text, 0.5)).dof_labels
    assert [label for label in plain if label[0] == "table"] == [("table", c) for c in COMPONENTS]
    assert [label for label in turned if label[0] == "table"] == [
        ("table", "along (0.8776 0.4794 0)"), ("table", "along (-0.4794 0.8776 0)"), ("table", "z"),
        ("table", "about (0.8776 0.4794 0)"), ("table", "about (-0.4794 0.8776 0)"), ("table", "rz")]
    assert [lb for lb in turned if lb[0] != "table"] == [lb for lb in plain if lb[0] != "table"]
    nano = load_multibody(table_turned(urdf_text, 1e-9)).dof_labels
    assert [label for label in nano if label[0] == "table"] == [("table", c) for c in COMPONENTS]


def test_the_physics_does_not_depend_on_the_coordinates(urdf_text: str) -> None:
    plain, turned = multibody_system(urdf_text), multibody_system(table_turned(urdf_text, 0.5))
    f_plain = modal.solve_modes(plain.mass, plain.stiffness).frequencies_hz
    f_turned = modal.solve_modes(turned.mass, turned.stiffness).frequencies_hz
    np.testing.assert_allclose(f_turned, f_plain, rtol=1e-9)
    assert modal.static_stiffness(turned.stiffness, turned.load) == pytest.approx(
        modal.static_stiffness(plain.stiffness, plain.load), rel=1e-9)


@pytest.mark.parametrize("frame, owner", [("bs_pin_nut_b", "bushing 'nut'"), ("bs_pin_load", "<bs_pin:load>")])
def test_a_link_named_like_a_frame_bs_pin_adds_is_refused_by_name(urdf_text: str, frame: str, owner: str) -> None:
    clash = (f'<link name="{frame}"/>\n  <joint name="clash" type="fixed">'
             f'<parent link="table"/><child link="{frame}"/></joint>\n</robot>')
    with pytest.raises(UrdfError) as info:
        load_multibody(urdf_text.replace("</robot>", clash))
    assert str(info.value) == f"URDF {owner}: frame name '{frame}' already exists in the model"


def test_a_urdf_pinocchio_cannot_read_is_refused_with_pinocchio_reason(urdf_text: str) -> None:
    with pytest.raises(UrdfError) as info:
        load_multibody(urdf_text.replace('name="table_float" type="floating"', 'name="table_float" type="hinge"'))
    assert str(info.value).startswith("Pinocchio cannot build a model from the URDF (")
    assert str(info.value).endswith(")") and len(str(info.value)) > 50


def test_a_urdf_without_a_moving_joint_is_refused(urdf_text: str) -> None:
    with pytest.raises(UrdfError) as info:
        load_multibody(urdf_text.replace('type="floating"', 'type="fixed"'))
    assert str(info.value) == "URDF has no degrees of freedom (no moving joint)"


def test_a_urdf_without_a_load_has_no_load_vector(urdf_text: str) -> None:
    start = urdf_text.index("<bs_pin:load ")
    no_load = urdf_text[:start] + urdf_text[urdf_text.index("/>", start) + 2:]
    mb = load_multibody(no_load)
    assert mb.load_frame is None and mb.springs.load is None
    assert stiffness_matrix(mb).shape == (24, 24)  # the rest of the model is there
    with pytest.raises(UrdfError) as info:
        load_vector(mb)
    assert str(info.value) == ("URDF has no <bs_pin:load> element: the static stiffness and the frequency response "
                               "need one (the body, point and direction of a unit force)")


def test_a_load_on_the_ground_is_refused(urdf_text: str) -> None:
    assert urdf_text.count('<bs_pin:load body="table"') == 1
    with pytest.raises(UrdfError) as info:
        load_multibody(urdf_text.replace('<bs_pin:load body="table"', '<bs_pin:load body="world"'))
    assert str(info.value) == ("URDF <bs_pin:load>: body='world' is fixed to the ground, a load there moves "
                               "nothing; put it on a moving link")
