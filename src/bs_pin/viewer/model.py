"""The view model: one configuration's URDF, its Pinocchio model (built once), the visuals
drawn and the modes analysed on that same model; and the scaled view of one mode.

The chain is layout -> ``urdf.layout_to_urdf`` -> ``multibody.load_multibody`` (one Pinocchio
model) -> ``analysis.system_of_multibody`` -> ``analysis.analyse_system``: what moves on screen
is the model whose modes are reported, and the mode shapes index its velocity vector.
Units: m, kg, s, Hz.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..solvers.analysis import Analysis, analyse_system, check_memory, system_of_multibody
from ..engines.multibody import MultibodyModel, load_multibody, relative_jacobians
from ..model.layout import Layout
from ..engines.memory import dense_memory_bytes
from ..modal import energy_shares, spring_energies
from ..model.urdf import layout_to_urdf
from .shapes import (
    DEFAULT_FRACTION,
    ModeView,
    SpringShare,
    auto_amplitude,
    drawn_rgba,
    peak_displacement,
    share_rgb,
    span_of,
)


@dataclass
class ViewModel:
    """A configuration ready to be drawn.

    Attributes:
        layout: the configuration (positions [m], masses [kg], stiffnesses).
        urdf_text: its URDF, the text both the model and the visuals are read from.
        multibody: the Pinocchio model with its bushing frames, q0 = neutral.
        visual_model: the URDF's solids (spring markers left out: they are drawn by share), in
            the colours they are drawn in (the table and workpiece see-through).
        analysis: the modes of ``multibody`` (mass-normalised shapes, feed mode).
        j_rels: per bushing, J_rel (6 x nv) at q0: spring deflection per velocity coordinate.
    """

    layout: Layout
    urdf_text: str
    multibody: MultibodyModel
    visual_model: pin.GeometryModel
    analysis: Analysis
    j_rels: list[np.ndarray]


def _visual_names(urdf_text: str) -> dict[str, str]:
    """Pinocchio's geometry name (``<link>_<i>``) -> the URDF <visual name>."""
    out = {}
    for link in ET.fromstring(urdf_text).iter("link"):
        for i, visual in enumerate(link.iter("visual")):
            out[f"{link.get('name')}_{i}"] = visual.get("name", "")
    return out


def _solid_visuals(mb: MultibodyModel, urdf_text: str, kinds: dict[str, str]) -> pin.GeometryModel:
    """The URDF's visuals without its fixed-colour spring markers (drawn here by energy share),
    each in the colour ``shapes.drawn_rgba`` gives its body's kind (the table see-through).

    ``kinds``: body name -> its kind. A visual's body is the one its joint moves (the joint's
    first velocity coordinate is labelled with it); Pinocchio's meshcat visualiser reads the
    alpha of ``meshColor`` as the material's opacity.
    """
    full = pin.buildGeomFromUrdfString(mb.model, urdf_text, pin.GeometryType.VISUAL)
    names = _visual_names(urdf_text)
    solids = pin.GeometryModel()
    for obj in full.geometryObjects:
        if names.get(obj.name, "").startswith("marker_"):
            continue
        body = mb.dof_labels[mb.model.joints[obj.parentJoint].idx_v][0]
        obj.meshColor = np.array(drawn_rgba(obj.meshColor, kinds[body]))
        solids.addGeometryObject(obj)
    return solids


def build_view_model(layout: Layout) -> ViewModel:
    """Everything drawn about one configuration, from its URDF text through one Pinocchio model."""
    nv = 6 * len(layout.bodies)
    check_memory(dense_memory_bytes(nv), "the viewer (one Pinocchio model, every mode)", nv,
                 "use fewer screw segments (the viewer needs every mode of one Pinocchio model)")
    text = layout_to_urdf(layout)
    mb = load_multibody(text)
    # the modes come from this very model (not a second one built from the same text), so the
    # shapes index the velocity vector the animation integrates
    kinds = {b.name: b.kind for b in layout.bodies}
    result = analyse_system(system_of_multibody(mb), kinds)
    return ViewModel(layout, text, mb, _solid_visuals(mb, text, kinds), result, relative_jacobians(mb))


def mode_view(vm: ViewModel, index: int, amplitude: float | None = None,
              fraction: float = DEFAULT_FRACTION) -> ModeView:
    """Scale, shares and colours of mode ``index`` (0-based).

    ``amplitude`` [kg^0.5 m] is used as given; without it, the amplitude makes the peak
    probe-point displacement ``fraction`` [-] of the screw span.
    """
    labels, shape = vm.analysis.system.labels, vm.analysis.modes.shapes[:, index]
    a = auto_amplitude(vm.layout, labels, shape, fraction) if amplitude is None else float(amplitude)
    bushings = vm.multibody.springs.bushings
    energies = spring_energies(vm.j_rels, [b.stiffness for b in bushings], shape)
    fractions = energy_shares(energies)
    top = float(fractions.max()) or 1.0
    shares = tuple(SpringShare(b.name, b.kind, tuple(b.point_world), float(e), float(s), share_rgb(s, top))
                   for b, e, s in zip(bushings, energies, fractions))
    info = vm.analysis.mode_info(index)
    return ModeView(index, info.frequency_hz, info.kind, info.rigid, index == vm.analysis.feed_mode,
                    shape.copy(), a, amplitude is not None,
                    peak_displacement(vm.layout, labels, shape, a), span_of(vm.layout), shares)
