"""Robots from ``example-robot-data`` on the multibody path: the engine is not feed-axis specific.

:func:`find_robot_urdf` locates one of the package's URDF files, :func:`add_joint_bushings`
puts a ``bs_pin:bushing`` on every revolute joint (between its parent and child link, at the
joint origin) and a ``bs_pin:load`` at the end link, so :func:`bs_pin.solvers.analysis.multibody_system`
can build (M, K, load) of the arm held by a torsion spring per joint.

:func:`reference_system` is a Pinocchio-free cross-check of that result: link Jacobians by
central finite differences of yourdfpy forward kinematics, M = sum_i J_i^T M_i J_i over the
links' inertial elements, K = sum J_rel^T diag(k) J_rel over the bushings, g = d^T J_lin(P_load).
Everything is at the zero (neutral) configuration; lengths [m], angles [rad], world frame = the
URDF's root link.
"""

from __future__ import annotations

import importlib.metadata
import io
import re
from pathlib import Path

import numpy as np
import yourdfpy

from ..errors import BsPinError, UrdfError
from ..model.layout import Bushing
from ..modal import System, motion_component
from ..model.rigid import spring_frame_rotation
from ..model.urdf import NAMESPACE, bushing_element, read_springs, vector_text

DISTRIBUTION = "example-robot-data"
ROBOTS_DIR = "share/example-robot-data/robots"
ROTARY = ("revolute", "continuous")
FD_STEP = 1e-5  # [rad] or [m]: relative error of M, K ~ FD_STEP^2 / 3 + eps / FD_STEP ~ 5e-11


class RobotDataError(BsPinError):
    """example-robot-data is not installed, or holds no URDF at the asked path."""


def find_robot_urdf(relpath: str) -> Path:
    """Path of ``robots/<relpath>`` of the installed example-robot-data, e.g.
    ``"ur_description/urdf/ur5_robot.urdf"``."""
    try:
        dist = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        raise RobotDataError(f"{DISTRIBUTION} is not installed: `pip install {DISTRIBUTION}` "
                             "(or `pip install bs_pin[robots]`)") from None
    suffix = f"/{ROBOTS_DIR}/{relpath.strip('/')}"
    for file in dist.files or ():
        if ("/" + file.as_posix()).endswith(suffix) and Path(dist.locate_file(file)).is_file():
            return Path(dist.locate_file(file))
    raise RobotDataError(f"{DISTRIBUTION} {dist.version} has no file robots/{relpath}")


def load_yourdfpy(urdf_text: str) -> yourdfpy.URDF:
    """yourdfpy model of a URDF text (no meshes), at the zero configuration."""
    robot = yourdfpy.URDF.load(io.BytesIO(urdf_text.encode()), load_meshes=False,
                               load_collision_meshes=False, build_collision_scene_graph=False)
    robot.update_cfg(np.zeros(len(robot.actuated_joint_names)))
    return robot


def _origin(element: yourdfpy.Joint | yourdfpy.Inertial) -> np.ndarray:
    """4 x 4 origin of a yourdfpy joint or inertial (a missing <origin> is the identity)."""
    return np.eye(4) if element.origin is None else element.origin


def _end_link(robot: yourdfpy.URDF) -> str:
    """The link the most joints away from the root (the last in the file on a tie)."""
    parent = {j.child: j.parent for j in robot.robot.joints}

    def depth(link: str) -> int:
        return 0 if link not in parent else 1 + depth(parent[link])

    return max(reversed([link.name for link in robot.robot.links]), key=depth)


def _with_elements(urdf_text: str, lines: list[str]) -> str:
    """The URDF text with ``lines`` appended inside <robot> and the bs_pin namespace declared."""
    for match in re.finditer(r"<robot(?=[\s/>])", urdf_text):
        before = urdf_text[:match.start()]
        if before.count("<!--") == before.count("-->"):  # not inside a comment
            break
    else:
        raise UrdfError("URDF has no <robot> element")
    start_tag = urdf_text[match.start():urdf_text.index(">", match.start())]
    declare = "" if "xmlns:bs_pin=" in start_tag else f' xmlns:bs_pin="{NAMESPACE}"'
    end = urdf_text.rindex("</robot>")
    return (urdf_text[:match.end()] + declare + urdf_text[match.end():end].rstrip() + "\n"
            + "\n".join(lines) + "\n" + urdf_text[end:])


def add_joint_bushings(urdf_text: str, k_rot: float, k_trans: float, load_link: str | None = None,
                       load_direction: tuple[float, float, float] = (0.0, 0.0, -1.0)) -> str:
    """The URDF text plus a bushing per revolute (or continuous) joint and a load element.

    Each bushing, named after its joint, joins the joint's child link (body_b) to its parent
    link (body_a) at the joint origin, world position at the zero configuration from the URDF
    joint origins (yourdfpy forward kinematics), stiffness (k_trans, k_trans, k_trans) [N/m] and
    (k_rot, k_rot, k_rot) [N*m/rad]. The load is a unit force along ``load_direction`` at the
    origin of ``load_link`` (default: the link the most joints from the root, e.g. ``tool0``).
    """
    robot = load_yourdfpy(urdf_text)
    k = (float(k_trans),) * 3 + (float(k_rot),) * 3
    lines: list[str] = []
    for joint in robot.robot.joints:
        if joint.type in ROTARY:
            origin = robot.get_transform(joint.parent) @ _origin(joint)
            lines += bushing_element(Bushing(joint.name, "joint", joint.parent, joint.child,
                                              tuple(origin[:3, 3]), k))  # type: ignore[arg-type]
    if not lines:
        raise UrdfError("URDF has no revolute joint: there is nowhere to put a joint bushing")
    link = load_link or _end_link(robot)
    if link not in robot.link_map:
        raise UrdfError(f"load_link={link!r} is not a link of the URDF")
    lines.append(f'  <bs_pin:load body="{link}" xyz="{vector_text(robot.get_transform(link)[:3, 3])}" '
                 f'direction="{vector_text(load_direction)}" frame="world" unit="m"/>')
    out = _with_elements(urdf_text, lines)
    read_springs(out)  # checks every value written (a negative stiffness, a zero direction)
    return out


# ------------------------------------------------------- Pinocchio-free reference (yourdfpy)
class _Motion:
    """First-order motion of every link about q = 0, by central differences of yourdfpy FK."""

    def __init__(self, robot: yourdfpy.URDF, step: float):
        n = len(robot.actuated_joint_names)
        self.step = step
        self.rest = self._poses(robot, np.zeros(n))
        self.plus = [self._poses(robot, step * e) for e in np.eye(n)]
        self.minus = [self._poses(robot, -step * e) for e in np.eye(n)]
        robot.update_cfg(np.zeros(n))

    @staticmethod
    def _poses(robot: yourdfpy.URDF, cfg: np.ndarray) -> dict[str, np.ndarray]:
        robot.update_cfg(cfg)
        return {name: robot.get_transform(name) for name in robot.link_map}

    def jacobian(self, link: str, point_world: np.ndarray) -> np.ndarray:
        """6 x n: (velocity of the point fixed to ``link`` [m/s], angular velocity), world axes."""
        rest = self.rest[link]
        local = np.linalg.solve(rest, np.append(point_world, 1.0))
        columns = []
        for plus, minus in zip(self.plus, self.minus):
            d = (plus[link] - minus[link]) / (2.0 * self.step)
            w = d[:3, :3] @ rest[:3, :3].T  # skew-symmetric to O(step^2)
            columns.append(np.concatenate([(d @ local)[:3],
                                           0.5 * np.array([w[2, 1] - w[1, 2], w[0, 2] - w[2, 0],
                                                           w[1, 0] - w[0, 1]])]))
        return np.column_stack(columns)


def _component(robot: yourdfpy.URDF, joint: yourdfpy.Joint) -> str:
    """What a revolute (continuous) or prismatic joint moves, from its axis in world axes."""
    axis = robot.get_transform(joint.child)[:3, :3] @ np.asarray(joint.axis, dtype=float)
    twist = np.concatenate([np.zeros(3), axis] if joint.type in ROTARY else [axis, np.zeros(3)])
    return motion_component(twist)


def reference_system(urdf_text: str, step: float = FD_STEP) -> System:
    """(M, K, load) of a URDF with bushings, without Pinocchio; labels (child link, component of
    the joint's axis in world axes, :func:`bs_pin.modal.motion_component`)."""
    robot = load_yourdfpy(urdf_text)
    springs = read_springs(urdf_text)
    motion = _Motion(robot, step)
    n = len(robot.actuated_joint_names)
    mass = np.zeros((n, n))
    for link in robot.robot.links:
        inertial = link.inertial
        if inertial is None or inertial.mass is None:
            continue
        centre = motion.rest[link.name] @ _origin(inertial)
        j = motion.jacobian(link.name, centre[:3, 3])
        inertia = centre[:3, :3] @ np.asarray(inertial.inertia) @ centre[:3, :3].T
        mass += inertial.mass * j[:3].T @ j[:3] + j[3:].T @ inertia @ j[3:]
    stiffness = np.zeros((n, n))
    for b in springs.bushings:
        point = np.asarray(b.point_world)
        j_rel = motion.jacobian(b.body_b, point) - motion.jacobian(b.body_a, point)
        j_rel = spring_frame_rotation(b.rpy).T @ j_rel  # the spring frame's axes
        j_rel[0] += b.lead * j_rel[3]
        stiffness += j_rel.T @ (np.asarray(b.stiffness)[:, None] * j_rel)
    load = np.zeros(n)
    if springs.load is not None:
        load = np.asarray(springs.load.direction) @ motion.jacobian(
            springs.load.body, np.asarray(springs.load.point_world))[:3]
    labels = [(robot.joint_map[name].child, _component(robot, robot.joint_map[name]))
              for name in robot.actuated_joint_names]
    return System(0.5 * (mass + mass.T), 0.5 * (stiffness + stiffness.T), load, labels)
