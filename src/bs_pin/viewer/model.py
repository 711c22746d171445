"""The view model: one configuration's URDF, its Pinocchio model (without a Data), the visuals
drawn, the modes reported for it, and the scaled view of one mode.

The chain is layout -> ``urdf.layout_to_urdf`` -> ``multibody.build_model`` (the Pinocchio
model: joints, rest placements, visuals). The modes are what ``bs-pin modes`` reports: for the
three-block screw through that URDF and Pinocchio (``analysis.analyse_system``), for a refined
screw by the banded path (:func:`bs_pin.solvers.analysis.analyse_banded`, O(N)), whose
coordinates are the same free-flyer velocities (each body's centre of gravity, world axes),
named by the same labels. Nothing here builds a Pinocchio Data (~66 nv^3 bytes: 115 GB at
N = 200): the animation moves each body by the exponential map in closed form
(:func:`bs_pin.viewer.shapes.exp6`), and the springs' strain energies come from the sweep plan's
rigid transfers. Units: m, kg, s, Hz.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.sparse

from ..engines.multibody import build_model, load_multibody, rest_placements
from ..model.layout import COMPONENTS, Layout, as_batch
from ..model.urdf import layout_to_urdf
from ..modal import energy_shares, spring_energies
from ..solvers.analysis import Analysis, analyse_banded, analyse_system, system_of_multibody
from ..solvers.plan import assemble, plan_of
from .shapes import (
    DEFAULT_FRACTION,
    ModeView,
    SpringShare,
    auto_amplitude,
    drawn_rgba,
    label_index,
    peak_displacement,
    share_rgb,
    span_of,
)


@dataclass
class ViewModel:
    """A configuration ready to be drawn.

    Attributes:
        layout: the configuration (positions [m], masses [kg], stiffnesses).
        urdf_text: its URDF, the text the model and the visuals are read from.
        model: its Pinocchio model (no Data).
        rest: oMi of every joint at q0 (world-aligned at its body's centre of gravity).
        joint_body: joint id -> the body (link) it moves.
        visual_model: the URDF's solids (spring markers left out: they are drawn by share), in
            the colours they are drawn in (the table and workpiece see-through).
        analysis: the modes (mass-normalised shapes over ``analysis.system.labels``, feed mode).
        deflections: per bushing, its deflection rows (6 x nv, sparse) over those labels:
            the spring's deflection per velocity coordinate, lead coupling applied.
    """

    layout: Layout
    urdf_text: str
    model: pin.Model
    rest: list[pin.SE3]
    joint_body: dict[int, str]
    visual_model: pin.GeometryModel
    analysis: Analysis
    deflections: list[scipy.sparse.csr_matrix]


def _visual_names(urdf_text: str) -> dict[str, str]:
    """Pinocchio's geometry name (``<link>_<i>``) -> the URDF <visual name>."""
    out = {}
    for link in ET.fromstring(urdf_text).iter("link"):
        for i, visual in enumerate(link.iter("visual")):
            out[f"{link.get('name')}_{i}"] = visual.get("name", "")
    return out


def _solid_visuals(model: pin.Model, urdf_text: str, joint_body: dict[int, str],
                   kinds: dict[str, str]) -> pin.GeometryModel:
    """The URDF's visuals without its fixed-colour spring markers (drawn here by energy share),
    each in the colour ``shapes.drawn_rgba`` gives its body's kind (the table see-through).

    ``kinds``: body name -> its kind; a visual's body is the one its joint moves. Pinocchio's
    meshcat visualiser reads the alpha of ``meshColor`` as the material's opacity.
    """
    full = pin.buildGeomFromUrdfString(model, urdf_text, pin.GeometryType.VISUAL)
    names = _visual_names(urdf_text)
    solids = pin.GeometryModel()
    for obj in full.geometryObjects:
        if names.get(obj.name, "").startswith("marker_"):
            continue
        obj.meshColor = np.array(drawn_rgba(obj.meshColor, kinds[joint_body[obj.parentJoint]]))
        solids.addGeometryObject(obj)
    return solids


def _joint_bodies(model: pin.Model, bodies: set[str]) -> dict[int, str]:
    """Joint id -> the layout body it moves (each is one free-flyer link; links fixed to it, as
    the workpiece to the table, move with it)."""
    return {f.parentJoint: f.name for f in model.frames
            if f.type == pin.FrameType.BODY and f.parentJoint > 0 and f.name in bodies}


def _deflections(layout: Layout, labels: list[tuple[str, str]]) -> list[scipy.sparse.csr_matrix]:
    """Each bushing's deflection rows D (6 x nv, sparse) over ``labels``: the sweep plan's pieces
    of its ends (the rigid transfers, lead row and sign applied: :func:`bs_pin.solvers.plan.assemble`),
    taken back from the mass-reduced coordinates, ``J = (J L^-T) L^T``."""
    batch = as_batch(layout)
    plan = plan_of(batch, load=layout.load)
    asm = assemble(plan, batch)
    index = label_index(labels)
    nv = len(labels)
    rows: list[list[tuple[np.ndarray, np.ndarray]]] = [[] for _ in range(plan.n_springs)]
    l_t = np.swapaxes(np.linalg.inv(asm.l_inv[0]), 1, 2)  # L^T body by body
    for e, (spring, body) in enumerate(zip(plan.end_spring, plan.end_body)):
        name = plan.body_order[body]
        rows[spring].append((np.array([index[(name, c)] for c in COMPONENTS]), asm.ends[0, e] @ l_t[body]))
    six = np.repeat(np.arange(6), 6)  # row i of a piece's 36 entries, row-major
    out = []
    for ends in rows:  # a spring's ends: its 6 x 6 pieces at their bodies' columns, summed
        data = np.concatenate([piece.ravel() for _, piece in ends])
        cols = np.concatenate([np.tile(columns, 6) for columns, _ in ends])
        out.append(scipy.sparse.csr_matrix((data, (np.tile(six, len(ends)), cols)), shape=(6, nv)))
    return out


def build_view_model(layout: Layout) -> ViewModel:
    """Everything drawn about one configuration, from its URDF text, without a Pinocchio Data
    (the three-block screw's modes through one, memory-checked; a refined screw's by the
    banded path)."""
    text = layout_to_urdf(layout)
    kinds = {b.name: b.kind for b in layout.bodies}
    if layout.segments == 3:  # as bs-pin modes: the paper's model through the URDF and Pinocchio
        mb = load_multibody(text)
        model, analysis = mb.model, analyse_system(system_of_multibody(mb), kinds)
    else:
        model, analysis = build_model(text)[1], analyse_banded(layout)
    joint_body = _joint_bodies(model, set(kinds))
    return ViewModel(layout, text, model, rest_placements(model), joint_body,
                     _solid_visuals(model, text, joint_body, kinds), analysis,
                     _deflections(layout, list(analysis.system.labels)))


def mode_view(vm: ViewModel, index: int, amplitude: float | None = None,
              fraction: float = DEFAULT_FRACTION) -> ModeView:
    """Scale, shares and colours of mode ``index`` (0-based).

    ``amplitude`` [kg^0.5 m] is used as given; without it, the amplitude makes the peak
    probe-point displacement ``fraction`` [-] of the screw span.
    """
    labels, shape = vm.analysis.system.labels, vm.analysis.modes.shapes[:, index]
    a = auto_amplitude(vm.layout, labels, shape, fraction) if amplitude is None else float(amplitude)
    bushings = vm.layout.bushings
    energies = spring_energies(vm.deflections, [b.stiffness for b in bushings], shape)
    fractions = energy_shares(energies)
    top = float(fractions.max()) or 1.0
    shares = tuple(SpringShare(b.name, b.kind, tuple(b.point_world), float(e), float(s), share_rgb(s, top))
                   for b, e, s in zip(bushings, energies, fractions))
    info = vm.analysis.mode_info(index)
    return ModeView(index, info.frequency_hz, info.kind, info.rigid, index == vm.analysis.feed_mode,
                    shape.copy(), a, amplitude is not None,
                    peak_displacement(vm.layout, labels, shape, a), span_of(vm.layout), shares)
