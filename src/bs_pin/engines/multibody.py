"""The multibody path: URDF text -> Pinocchio model -> mass matrix (CRBA) and bushing stiffness.

Generic: any URDF whose springs are ``bs_pin:bushing`` elements works, whatever its joints.
Everything is evaluated at the neutral configuration q0 = ``pin.neutral(model)``.

Mass: M = CRBA(q0), the joint-space inertia.
Stiffness: for a bushing joining body B to body A at point P,
    J_rel = J_B(P) - J_A(P),   J = 6 x nv frame Jacobian of a frame placed at P, LOCAL_WORLD_ALIGNED
    D = R6^T J_rel in the spring frame's axes (R6 = blockdiag(R, R), R of the bushing's rpy,
    identity without one), the axial row optionally lead-coupled: D[0] += lead * D[3],
    K = sum_bushings D^T diag(k) D    [N/m], [N*m/rad].
Load: g = d^T J_lin(P_load), the generalised force of a unit force along d at P_load.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ModelError, UrdfError
from ..model.layout import GROUND
from .memory import available_memory_bytes, memory_text, pinocchio_data_bytes
from ..modal import motion_component
from ..model.rigid import spring_frame_rotation
from ..model.urdf import UrdfSprings, read_springs

FRAME_PREFIX = "bs_pin"


@dataclass
class MultibodyModel:
    """A Pinocchio model built from a URDF, with one frame per bushing end and the load frame.

    Attributes:
        model, data: Pinocchio model and its data.
        q0: Neutral configuration.
        springs: The bushing and load elements read from the URDF.
        bushing_frames: For each bushing, the frame ids of its (A, B) ends (None: ground).
        load_frame: Frame id of the static load point (None if the URDF has no load element).
        dof_labels: (body or joint name, component) of each velocity coordinate.
    """

    model: pin.Model
    data: pin.Data
    q0: np.ndarray
    springs: UrdfSprings
    bushing_frames: list[tuple[int | None, int | None]]
    load_frame: int | None
    dof_labels: list[tuple[str, str]]


def _link_frame(model: pin.Model, link: str, where: str) -> int:
    if not model.existFrame(link, pin.FrameType.BODY):
        raise UrdfError(f"{where}: link {link!r} is not a body of the Pinocchio model")
    return model.getFrameId(link, pin.FrameType.BODY)


def rest_placements(model: pin.Model) -> list[pin.SE3]:
    """oMi of every joint at the neutral configuration, without building a Data.

    At q0 = neutral every joint's own motion is the identity (zero angle, zero travel, unit
    quaternion), so oMi = oM(parent) * jointPlacement.
    """
    placements = [pin.SE3.Identity()]
    for j in range(1, model.njoints):
        placements.append(placements[model.parents[j]] * model.jointPlacements[j])
    return placements


def _add_point_frame(model: pin.Model, rest: list[pin.SE3], link: str, name: str,
                     point_world: np.ndarray, where: str) -> int | None:
    """Add a frame named ``name`` on ``link`` at a world point at rest; None for a grounded link."""
    parent_frame = model.frames[_link_frame(model, link, where)]
    joint = parent_frame.parentJoint
    if joint == 0:  # rigidly attached to the universe: its Jacobian is zero
        return None
    if model.existFrame(name):
        # addFrame would silently hand back the existing frame: refuse instead.
        raise UrdfError(f"{where}: frame name {name!r} already exists in the model")
    # jMf = (oMi)^-1 oMf with oMf = (I, P): world-aligned at rest, origin at P.
    placement = rest[joint].inverse() * pin.SE3(np.eye(3), np.asarray(point_world, dtype=float))
    frame = pin.Frame(name, joint, _link_frame(model, link, where), placement,
                      pin.FrameType.OP_FRAME)
    frame_id = model.addFrame(frame, False)
    if model.frames[frame_id].name != name:
        raise UrdfError(f"{where}: could not add frame {name!r}")
    return frame_id


def _dof_labels(model: pin.Model, data: pin.Data, q0: np.ndarray) -> list[tuple[str, str]]:
    """(body, component) of every velocity coordinate: the body is the joint's child link, the
    component what the coordinate moves, from the joint's own Jacobian columns at its origin,
    world axes (:func:`bs_pin.modal.motion_component`): a world-aligned free-flyer gives x .. rz,
    a revolute about world z ``rz``, a prismatic along a tilted axis ``along (a b c)``."""
    pin.computeJointJacobians(model, data, q0)
    labels: list[tuple[str, str]] = [("", "")] * model.nv
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nv == 0:
            continue
        body = next((f.name for f in model.frames
                     if f.type == pin.FrameType.BODY and f.parentJoint == j), model.names[j])
        columns = np.asarray(pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
        columns = columns.reshape(6, model.nv)[:, joint.idx_v:joint.idx_v + joint.nv]
        seen: set[str] = set()
        for i in range(joint.nv):
            comp = motion_component(columns[:, i])
            if comp in seen:  # a degenerate joint: keep the labels unique
                comp = f"{comp} v{i}"
            seen.add(comp)
            labels[joint.idx_v + i] = (body, comp)
    return labels


# ------------------------------------------------------------------------- memory
def estimated_memory_bytes(nv: int) -> int:
    """[B] the memory building a Pinocchio ``Data`` of a model with ``nv`` velocity coordinates
    takes at its peak: 66 nv^3. The Data holds dense nv x nv x nv tensors (second-order
    derivatives), so it grows as nv^3 whatever the joints; the ``Model`` itself is ~1 MB and
    built in ~2 ms at nv = 360.

    Measured (pin 4.1.0, x86_64, free-flyer chains; resident memory after ``createData`` and the
    process's peak, both above the ~85 MB of Python with Pinocchio imported)::

        nv     after createData   peak      peak / nv^3   createData time
        102      38 MB              71 MB   67 B          0.04 s
        150     115 MB             221 MB   65 B          0.17 s
        198     260 MB             507 MB   65 B          0.26 s
        294     829 MB            1652 MB   65 B          0.90 s
        360    1516 MB            3025 MB   65 B          1.69 s

    The peak is twice what stays (the tensors are built, then copied into place); a model of
    774 coordinates would need ~31 GB, which is how such a model was killed by the OOM killer.
    """
    return pinocchio_data_bytes(nv)


def check_data_memory(nv: int, limit_bytes: int | None = None) -> int:
    """The estimated memory of a model with ``nv`` coordinates (:func:`estimated_memory_bytes`),
    refused with a :class:`~bs_pin.errors.ModelError` when it exceeds ``limit_bytes`` (default:
    :func:`available_memory_bytes`; no check where that is unknown)."""
    need = estimated_memory_bytes(nv)
    source = "memory_limit_bytes"
    if limit_bytes is None:
        limit_bytes, source = available_memory_bytes()
    if limit_bytes is not None and need > limit_bytes:
        have = (f"{memory_text(limit_bytes)} is available (MemAvailable in /proc/meminfo)" if source == "MemAvailable"
                else f"the limit {source} is {memory_text(limit_bytes)}")
        raise ModelError(f"the model has nv = {nv} degrees of freedom: building its Pinocchio data needs about "
                         f"{memory_text(need)} of memory, and {have}; use fewer bodies or more memory")
    return need


def build_model(urdf_text: str) -> tuple[UrdfSprings, pin.Model]:
    """The springs and the Pinocchio Model (no Data: cheap) of a URDF text, every field checked."""
    springs = read_springs(urdf_text)
    try:
        model = pin.buildModelFromXML(urdf_text)
    except (RuntimeError, ValueError) as err:
        raise UrdfError(f"Pinocchio cannot build a model from the URDF ({err})") from None
    if model.nv == 0:
        raise UrdfError("URDF has no degrees of freedom (no moving joint)")
    return springs, model


def degrees_of_freedom(urdf_text: str) -> int:
    """nv, the number of velocity coordinates of a URDF's model, without building a Data (the
    URDF and its bs_pin elements are checked as :func:`load_multibody` checks them)."""
    return int(build_model(urdf_text)[1].nv)


def load_multibody(urdf_text: str, memory_limit_bytes: int | None = None) -> MultibodyModel:
    """Build the Pinocchio model, its bushing frames and load frame from a URDF text.

    Before Pinocchio's Data is built, its memory is checked (:func:`check_data_memory`): a model too
    large for ``memory_limit_bytes`` (default: what the machine has available) is refused.
    """
    springs, model = build_model(urdf_text)
    check_data_memory(model.nv, memory_limit_bytes)
    q0 = pin.neutral(model)
    rest = rest_placements(model)
    frames: list[tuple[int | None, int | None]] = []
    for b in springs.bushings:
        ends = []
        for side, link in (("a", b.body_a), ("b", b.body_b)):
            if link == GROUND and not model.existFrame(GROUND, pin.FrameType.BODY):
                ends.append(None)
                continue
            ends.append(_add_point_frame(model, rest, link, f"{FRAME_PREFIX}_{b.name}_{side}",
                                         np.asarray(b.point_world), f"URDF bushing {b.name!r}"))
        frames.append((ends[0], ends[1]))
    load_frame = None
    if springs.load is not None:
        load_frame = _add_point_frame(model, rest, springs.load.body, f"{FRAME_PREFIX}_load",
                                      np.asarray(springs.load.point_world), "URDF <bs_pin:load>")
        if load_frame is None:
            raise UrdfError(f"URDF <bs_pin:load>: body={springs.load.body!r} is fixed to the ground, "
                            "a load there moves nothing; put it on a moving link")
    data = model.createData()  # once, after the frames: Pinocchio's Data costs ~nv^3 to build
    return MultibodyModel(model, data, q0, springs, frames, load_frame, _dof_labels(model, data, q0))


def mass_matrix(mb: MultibodyModel) -> np.ndarray:
    """Joint-space mass matrix M(q0) from CRBA [kg, kg*m, kg*m^2], symmetric."""
    upper = np.triu(np.asarray(pin.crba(mb.model, mb.data, mb.q0)).reshape(mb.model.nv, mb.model.nv))  # CRBA guarantees the upper triangle
    return upper + np.triu(upper, 1).T


def _frame_jacobians(mb: MultibodyModel) -> None:
    pin.computeJointJacobians(mb.model, mb.data, mb.q0)
    pin.updateFramePlacements(mb.model, mb.data)


def _jacobian(mb: MultibodyModel, frame_id: int | None) -> np.ndarray:
    if frame_id is None:
        return np.zeros((6, mb.model.nv))
    jacobian = pin.getFrameJacobian(mb.model, mb.data, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return np.asarray(jacobian).reshape(6, mb.model.nv)  # eigenpy hands back a 6 x 1 as a vector


def relative_jacobians_by_end(mb: MultibodyModel) -> list[tuple[np.ndarray, np.ndarray]]:
    """(J_A(P), J_B(P)) of every bushing, 6 x nv each (zero for the ground), in URDF order."""
    _frame_jacobians(mb)
    return [(_jacobian(mb, fa), _jacobian(mb, fb)) for fa, fb in mb.bushing_frames]


def relative_jacobians(mb: MultibodyModel) -> list[np.ndarray]:
    """The deflection rows D of every bushing (6 x nv), in URDF order: J_rel in the spring
    frame's axes, R6^T J_rel (world axes for a bushing without ``rpy``), lead coupling applied
    along the spring frame's x."""
    out = []
    for b, (j_a, j_b) in zip(mb.springs.bushings, relative_jacobians_by_end(mb)):
        j_rel = j_b - j_a
        if any(b.rpy):
            j_rel = spring_frame_rotation(b.rpy).T @ j_rel
        if b.lead:
            j_rel[0] += b.lead * j_rel[3]
        out.append(j_rel)
    return out


def stiffness_matrix(mb: MultibodyModel) -> np.ndarray:
    """K = sum D^T diag(k) D over the bushings (D of :func:`relative_jacobians`) [N/m, N, N*m/rad]."""
    k_total = np.zeros((mb.model.nv, mb.model.nv))
    for b, j_rel in zip(mb.springs.bushings, relative_jacobians(mb)):
        k_total += j_rel.T @ (np.asarray(b.stiffness)[:, None] * j_rel)
    return 0.5 * (k_total + k_total.T)


def load_vector(mb: MultibodyModel) -> np.ndarray:
    """g: generalised force of a unit force along the load direction at the load point."""
    if mb.load_frame is None or mb.springs.load is None:
        raise UrdfError("URDF has no <bs_pin:load> element: the static stiffness and the frequency "
                        "response need one (the body, point and direction of a unit force)")
    _frame_jacobians(mb)
    return np.asarray(mb.springs.load.direction) @ _jacobian(mb, mb.load_frame)[:3]
