"""Oriented bushings: ``rpy`` on a ``bs_pin:bushing`` turns its spring frame from world.

The stiffness (k_x .. k_rz) and the lead coupling are then in the spring frame's axes:
K = J_rel^T R6 diag(k) R6^T J_rel, R6 = blockdiag(R, R), R = Rz(y) Ry(p) Rx(r) (URDF).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bs_pin import analyse_urdf
from bs_pin.engines import lumped
from bs_pin.errors import UrdfError
from bs_pin.model.layout import (
    GROUND,
    Body,
    Bushing,
    Layout,
    LoadPoint,
    Part,
    Workpiece,
    build_layout,
)
from bs_pin.model.machine import reference_machine
from bs_pin.model.rigid import rotation_from_rpy, spring_frame_rotation
from bs_pin.model.urdf import NAMESPACE, layout_to_urdf, read_springs
from bs_pin.solvers.analysis import analyse, lumped_system, multibody_system

K = (3.0e8, 2.0e7, 5.0e7, 4.0e4, 6.0e4, 9.0e4)  # [N/m] x3, [N*m/rad] x3, in the spring frame


def block(rpy: tuple[float, float, float], k=K, point=(0.3, -0.2, 0.5), lead: float = 0.0) -> Layout:
    """One 12 kg box centred at (0.3, -0.2, 0.5) m on one grounded bushing at ``point``."""
    centre = (0.3, -0.2, 0.5)
    part = Part("block", 12.0, centre, ((0.3, 0.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.0, 0.7)), "box",
                (0.1, 0.1, 0.1), (1, 0, 0, 1))
    return Layout("single", 0.0, "none", (Body("block", "table", centre, (part,)),),
                  (Bushing("member", "bushing", GROUND, "block", point, k, lead, rpy),),
                  LoadPoint("block", centre, (1.0, 0.0, 0.0)), None)


def test_urdf_rotation_is_rz_ry_rx_and_scipy_agrees() -> None:
    rpy = (0.3, -0.5, 1.1)
    np.testing.assert_allclose(rotation_from_rpy(rpy), Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-15)
    np.testing.assert_allclose(rotation_from_rpy((0, 0, math.pi / 2)) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    r6 = spring_frame_rotation(rpy)
    np.testing.assert_array_equal(r6[:3, :3], r6[3:, 3:])
    assert not r6[:3, 3:].any() and not r6[3:, :3].any()


def test_a_spring_along_a_45_degree_member_is_the_stiffness_turned_by_hand() -> None:
    """Member along (1, 1, 0)/sqrt 2 (yaw 45 deg) at the centre: the translational block is
    [[(ka + kt)/2, (ka - kt)/2, 0], [(ka - kt)/2, (ka + kt)/2, 0], [0, 0, kz]], written out."""
    ka, kt, kz, kra, krt, krz = K
    system = multibody_system(layout_to_urdf(block((0.0, 0.0, math.pi / 4), point=(0.3, -0.2, 0.5))))
    expected = np.zeros((6, 6))
    expected[:3, :3] = [[(ka + kt) / 2, (ka - kt) / 2, 0], [(ka - kt) / 2, (ka + kt) / 2, 0], [0, 0, kz]]
    expected[3:, 3:] = [[(kra + krt) / 2, (kra - krt) / 2, 0], [(kra - krt) / 2, (kra + krt) / 2, 0], [0, 0, krz]]
    np.testing.assert_allclose(system.stiffness, expected, rtol=0, atol=1e-9 * ka)


def test_a_member_in_the_xz_plane_with_a_lever_arm_matches_d_transpose_k_d() -> None:
    """Member along n = (1, 0, 1)/sqrt 2 (pitch -45 deg), the spring 0.4 m off the centre, with
    a lead coupling along the member: K = D^T diag(k) D, D = R6^T T(P), D[0] += lead D[3]."""
    rpy, point, lead = (0.7, -math.pi / 4, 0.0), (0.5, 0.1, 0.3), 0.01 / (2 * math.pi)
    r = rotation_from_rpy(rpy)
    np.testing.assert_allclose(r[:, 0], np.array([1, 0, 1]) / math.sqrt(2), atol=1e-15)
    arm = np.subtract(point, (0.3, -0.2, 0.5))
    transfer = np.eye(6)
    transfer[:3, 3:] = -np.array([[0, -arm[2], arm[1]], [arm[2], 0, -arm[0]], [-arm[1], arm[0], 0]])
    r6 = np.block([[r, np.zeros((3, 3))], [np.zeros((3, 3)), r]])
    d = r6.T @ transfer
    d[0] += lead * d[3]
    expected = d.T @ np.diag(K) @ d
    layout = block(rpy, point=point, lead=lead)
    for system in (multibody_system(layout_to_urdf(layout)), lumped_system(layout)):
        np.testing.assert_allclose(system.stiffness, expected, rtol=0, atol=1e-9 * max(K))
    # the deflection the analysis reads for the spring's force and energy share: in its own frame
    np.testing.assert_allclose(lumped.deflection_matrices(layout)[0], d, rtol=0, atol=1e-15)


def test_a_spring_turned_about_its_own_isotropic_axis_changes_nothing() -> None:
    iso = (1e8, 1e8, 1e8, 1e4, 1e4, 1e4)
    turned = multibody_system(layout_to_urdf(block((0.4, -1.2, 2.5), k=iso)))
    plain = multibody_system(layout_to_urdf(block((0.0, 0.0, 0.0), k=iso)))
    np.testing.assert_allclose(turned.stiffness, plain.stiffness, rtol=0, atol=1e-7)


def _rotated_text(text: str, rotation: np.ndarray) -> str:
    """The whole model turned by ``rotation`` about the world origin: every floating joint's
    origin, every bushing (point and spring frame) and the load. Links, inertials and fixed
    joints are in their parent link's frame and turn with it."""
    ET.register_namespace("bs_pin", NAMESPACE)
    root = ET.fromstring(text)

    def turn(element: ET.Element, attribute: str) -> None:
        element.set(attribute, " ".join(repr(float(v)) for v in rotation @ np.array(element.get(attribute).split(), float)))

    def rpy_of(matrix: np.ndarray) -> str:
        return " ".join(repr(float(v)) for v in Rotation.from_matrix(matrix).as_euler("xyz"))

    for element in root:
        tag = element.tag.rsplit("}", 1)[-1]
        if tag == "joint" and element.get("type") == "floating":
            origin = element.find("origin")
            turn(origin, "xyz")
            origin.set("rpy", rpy_of(rotation @ rotation_from_rpy(np.array(origin.get("rpy").split(), float))))
        elif tag == "bushing":
            turn(element.find(f"{{{NAMESPACE}}}point"), "xyz")
            element.set("rpy", rpy_of(rotation @ rotation_from_rpy(np.array(element.get("rpy", "0 0 0").split(), float))))
        elif tag == "load":
            turn(element, "xyz")
            turn(element, "direction")
    return ET.tostring(root, encoding="unicode")


@pytest.mark.parametrize("rpy", [(0.0, 0.0, math.pi / 2), (0.3, -0.5, 1.1), (2.0, 0.9, -2.6)])
def test_turning_the_whole_model_leaves_the_frequencies_and_the_stiffness_unchanged(rpy) -> None:
    """Metamorphic: the reference axis with a workpiece, bodies and springs turned together."""
    layout = build_layout(reference_machine(), 0.9, "fixed-floating", Workpiece(15.6, (0.25, -0.15), 0.15))
    text = layout_to_urdf(layout)
    plain, turned = analyse_urdf(text), analyse_urdf(_rotated_text(text, rotation_from_rpy(rpy)))
    assert {b.rpy for b in read_springs(_rotated_text(text, rotation_from_rpy(rpy))).bushings} != {(0.0, 0.0, 0.0)}
    np.testing.assert_allclose(turned.frequencies_hz, plain.frequencies_hz, rtol=1e-9)
    assert turned.static_axial_stiffness_n_per_m == pytest.approx(plain.static_axial_stiffness_n_per_m, rel=1e-9)
    assert turned.feed_mode == plain.feed_mode
    assert np.allclose(analyse(layout, "lumped").frequencies_hz, plain.frequencies_hz, rtol=1e-9)


def test_rpy_round_trips_and_a_file_without_it_reads_as_world() -> None:
    layout = block((0.1, -0.2, 0.3))
    text = layout_to_urdf(layout)
    assert 'rpy="0.1 -0.2 0.3"' in text
    assert read_springs(text).bushings == layout.bushings
    plain = layout_to_urdf(block((0.0, 0.0, 0.0)))
    assert 'rpy="0' not in plain.split("<bs_pin:bushing", 1)[1]  # nothing written for the identity
    assert read_springs(plain).bushings[0].rpy == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("rpy, why", [("0 0", "found 2"), ("0 0 0 0", "found 4"), ("0 nan 0", "not all finite"),
                                      ("0 inf 0", "not all finite")])
def test_a_bad_rpy_is_an_error_naming_the_bushing_and_the_attribute(rpy: str, why: str) -> None:
    text = layout_to_urdf(block((0.0, 0.0, 0.0))).replace('body_b="block">', f'body_b="block" rpy="{rpy}">')
    with pytest.raises(UrdfError) as err:
        read_springs(text)
    assert str(err.value) == (f"URDF bushing 'member': rpy={rpy!r} must be 3 finite numbers separated by "
                              f"spaces ({why})")


def test_a_word_in_rpy_and_an_rpy_on_the_point_are_errors() -> None:
    text = layout_to_urdf(block((0.0, 0.0, 0.0)))
    with pytest.raises(UrdfError, match=r"^URDF bushing 'member': rpy='0 x 0' must be 3 finite numbers"):
        read_springs(text.replace('body_b="block">', 'body_b="block" rpy="0 x 0">'))
    with pytest.raises(UrdfError, match=r"^URDF bushing 'member' <point>: attribute 'rpy' belongs on the "
                                        r"<bs_pin:bushing> element"):
        read_springs(text.replace('frame="world" unit="m"/>\n    <bs_pin:stiffness',
                                  'frame="world" unit="m" rpy="0 0 1"/>\n    <bs_pin:stiffness', 1))
