"""See the modes: a meshcat animation of one mode shape of the feed axis at a time.

The picture is built from the same URDF text the multibody path analyses (``urdf.layout_to_urdf``
-> ``multibody.load_multibody`` + ``pin.buildGeomFromUrdfString(..., VISUAL)``), so what moves on
screen is the Pinocchio model whose modes are reported. A mode j is shown as the looping motion

    q(t) = pin.integrate(model, q0, a sin(2 pi t / T) phi_j),

phi_j mass-normalised (phi^T M phi = 1), T the *display* period (slow motion: a 140 Hz mode is
shown at 0.5 Hz). The amplitude a [kg^0.5 m] is chosen so the largest displacement, in the drawn
motion, of any probe point of any body (cylinder end centres, box corners) is ``fraction`` x the
screw span; a given amplitude is used as it is. Each bushing is a marker at its point, coloured
by its share of the mode's strain energy, 1/2 (J_rel phi)^T diag(k) (J_rel phi) / (1/2 phi^T K phi).

Pure functions come first (amplitude, shares, colours, trajectory, camera); the meshcat side
(scene, animation, static page, live loop) is at the end. Units: m, kg, s, Hz.
"""

from __future__ import annotations

import contextlib
import html
import io
import itertools
import math
import os
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import numpy as np
import pinocchio as pin

from ..analysis import Analysis, analyse_system, system_of_multibody
from ..engines.multibody import MultibodyModel, load_multibody, relative_jacobians
from ..errors import BsPinError
from ..io_files import atomic_write_text
from ..layout import Layout, marker_radius
from ..modal import energy_shares, spring_energies
from ..rigid import skew
from ..urdf import layout_to_urdf

DEFAULT_FRACTION = 0.05  # peak displacement / screw span of the automatic amplitude
DEFAULT_PERIOD_S = 2.0  # [s] one oscillation on screen
FPS = 30  # animation key frames per second
ROOT = "bs_pin"  # meshcat node of everything bs_pin draws
SPRINGS = f"{ROOT}/springs"
LEGEND = f"{ROOT}/legend"
REPETITIONS = 1_000_000  # browser-side loops of the clip: "forever" (1e6 x 2 s = 23 days)
VIEW_DIRECTION = (0.55, -0.80, 0.50)  # camera offset from the scene centre: three-quarter view
CAMERA_FOV_DEG = 40.0
BACKGROUND = ((1.0, 1.0, 1.0), (0.85, 0.85, 0.85))  # top, bottom: neutral, unlike any part
# Strain-energy colour scale, share 0 -> the mode's largest share: dark grey -> violet -> magenta
# (relative, because the largest share is often 20-50 %: an absolute 0-100 % scale would leave
# every marker dark). No body uses these hues (screw grey is lighter, table blue, nut orange,
# workpiece red), so a marker never hides.
SCALE_STOPS = ((0.0, (0.22, 0.22, 0.25)), (0.5, (0.50, 0.15, 0.70)), (1.0, (1.00, 0.05, 0.75)))


# ---------------------------------------------------------------------------- pure side
@dataclass(frozen=True)
class SpringShare:
    """One bushing's part of a mode's strain energy and the colour it is drawn in."""

    name: str
    kind: str
    point_world: tuple[float, float, float]
    energy: float  # [J] at unit modal amplitude: 1/2 (J_rel phi)^T diag(k) (J_rel phi)
    share: float  # energy / total, in [0, 1] (0 for every spring of a rigid mode)
    rgb: tuple[float, float, float]  # share_rgb(share, the mode's largest share)


@dataclass(frozen=True)
class ModeView:
    """What is shown of one mode and how it is scaled.

    Attributes:
        index: 0-based mode index (printed 1-based).
        amplitude: a [kg^0.5 m] multiplying the mass-normalised shape.
        amplitude_given: True when the user set a, False when it came from ``fraction``.
        peak_displacement_m: [m] the largest probe-point displacement at amplitude a.
        span_m: [m] screw span, the length the fraction refers to.
    """

    index: int
    frequency_hz: float
    kind: str
    rigid: bool
    feed: bool
    shape: np.ndarray
    amplitude: float
    amplitude_given: bool
    peak_displacement_m: float
    span_m: float
    shares: tuple[SpringShare, ...]

    @property
    def scale_max(self) -> float:
        """The share at the top of the colour scale: the largest one (1 for a rigid mode)."""
        return max((s.share for s in self.shares), default=0.0) or 1.0

    @property
    def fraction(self) -> float:
        """Peak displacement / span [-]."""
        return self.peak_displacement_m / self.span_m

    def title(self) -> str:
        feed = ", feed mode" if self.feed else ""
        rigid = " (rigid)" if self.rigid else ""
        return f"mode {self.index + 1}: {self.frequency_hz:.2f} Hz, {self.kind}{rigid}{feed}"

    def amplitude_text(self) -> str:
        peak = f"peak displacement {1e3 * self.peak_displacement_m:.1f} mm = " \
               f"{100 * self.fraction:.2f} % of the {self.span_m:g} m span"
        if self.amplitude_given:
            return f"amplitude a = {self.amplitude:.4g} kg^0.5 m on the mass-normalised shape " \
                   f"(given: --amplitude); {peak}"
        return f"amplitude a = {self.amplitude:.4g} kg^0.5 m on the mass-normalised shape, " \
               f"chosen so that the {peak}"


def probe_points(layout: Layout) -> dict[str, np.ndarray]:
    """Points of each body's geometry whose motion sets the amplitude [m], world frame.

    A cylinder along x gives its two end centres, a box its eight corners. A cylinder's rim is
    left out on purpose: the screw spins about its own axis in the lead-coupled modes (whole
    radians), a motion a plain cylinder does not show, which would otherwise set the scale.
    """
    out: dict[str, np.ndarray] = {}
    for body in layout.bodies:
        points: list[np.ndarray] = []
        for part in body.parts:
            c = np.asarray(part.centre_world)
            if part.shape == "cylinder_x":
                half = part.dims[1] / 2.0
                points += [c + (-half, 0.0, 0.0), c + (half, 0.0, 0.0)]
            else:
                half_sides = np.asarray(part.dims) / 2.0
                points += [c + half_sides * (sx, sy, sz)
                           for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
        out[body.name] = np.array(points, dtype=float)
    return out


def body_motion(labels: Sequence[tuple[str, str]], shape: np.ndarray, body: str
                ) -> tuple[np.ndarray, np.ndarray]:
    """(u, theta) of ``body`` in a coordinate vector ordered by ``labels`` (world axes)."""
    index = {label: i for i, label in enumerate(labels)}
    u = np.array([shape[index[(body, c)]] for c in ("x", "y", "z")])
    theta = np.array([shape[index[(body, c)]] for c in ("rx", "ry", "rz")])
    return u, theta


def peak_displacement(layout: Layout, labels: Sequence[tuple[str, str]], shape: np.ndarray,
                      amplitude: float) -> float:
    """Largest displacement [m] of any probe point at the extremes s = +-1 of the drawn motion.

    Exactly what is drawn: each body's frame (world-aligned at its reference point c) moves by
    exp6(s a phi_body), as ``pin.integrate`` moves a free-flyer, so a point c + r goes to
    c + R r + t.
    """
    peak, points = 0.0, probe_points(layout)
    for body in layout.bodies:
        u, theta = body_motion(labels, shape, body.name)
        arms = points[body.name] - np.asarray(body.reference_world)
        for s in (1.0, -1.0):
            rotation, translation = exp6(s * amplitude * u, s * amplitude * theta)
            moved = arms @ rotation.T + translation
            peak = max(peak, float(np.linalg.norm(moved - arms, axis=1).max()))
    return peak


SERIES_BELOW_RAD = 1e-4  # [rad] below it exp6 uses Taylor series (next terms < 1e-27)


def exp6(u: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) of the SE(3) exponential of the twist (linear u [m], angular theta [rad]), world
    axes: R = I + A W + B W^2, t = (I + B W + C W^2) u with W = [theta]x, A = sin x / x,
    B = (1 - cos x) / x^2, C = (x - sin x) / x^3, x = |theta| (what ``pin.exp6`` gives).

    B is evaluated as 2 sin^2(x/2) / x^2 and small angles by series: no cancellation, so the
    amplitude search does not depend on where Pinocchio switches formulas.
    """
    w = skew(theta)
    x2 = float(np.dot(theta, theta))
    x = math.sqrt(x2)
    if x < SERIES_BELOW_RAD:
        a = 1.0 - x2 / 6.0 + x2 * x2 / 120.0
        b = 0.5 - x2 / 24.0 + x2 * x2 / 720.0
        c = 1.0 / 6.0 - x2 / 120.0 + x2 * x2 / 5040.0
    else:
        a, b, c = math.sin(x) / x, 2.0 * math.sin(x / 2.0) ** 2 / x2, (x - math.sin(x)) / (x2 * x)
    w2 = w @ w
    return np.eye(3) + a * w + b * w2, (np.eye(3) + b * w + c * w2) @ np.asarray(u, dtype=float)


def auto_amplitude(layout: Layout, labels: Sequence[tuple[str, str]], shape: np.ndarray,
                   fraction: float = DEFAULT_FRACTION) -> float:
    """a [kg^0.5 m] such that the peak probe-point displacement is fraction x span.

    The drawn motion is not linear in a (rotations), so a is found by bracketing and bisection
    from the small-motion guess, to 1e-14 relative.
    """
    target = fraction * span_of(layout)
    unit = peak_displacement(layout, labels, shape, 1e-9) / 1e-9  # small-motion peak per unit a
    if not unit > 0.0:
        raise BsPinError("the mode shape moves no probe point: there is nothing to animate")
    lo, hi = 0.0, target / unit
    for _ in range(60):
        if peak_displacement(layout, labels, shape, hi) >= target:
            break
        lo, hi = hi, 2.0 * hi
    else:
        raise BsPinError(f"no amplitude moves any probe point by {target!r} m")
    while hi - lo > 1e-14 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if peak_displacement(layout, labels, shape, mid) >= target else (mid, hi)
    return hi


def span_of(layout: Layout) -> float:
    """Screw span [m]: the x extent of the screw bodies."""
    ends = [p.centre_world[0] + s * p.dims[1] / 2.0 for b in layout.bodies if b.kind == "screw"
            for p in b.parts for s in (-1.0, 1.0)]
    return max(ends) - min(ends)


def share_rgb(share: float, scale_max: float = 1.0) -> tuple[float, float, float]:
    """Colour of a strain-energy share on the scale ``SCALE_STOPS`` from 0 to ``scale_max``
    (piecewise linear, clipped)."""
    s = min(max(float(share) / scale_max, 0.0), 1.0)
    for (s0, c0), (s1, c1) in zip(SCALE_STOPS, SCALE_STOPS[1:]):
        if s <= s1:
            w = (s - s0) / (s1 - s0)
            return tuple(float((1 - w) * a + w * b) for a, b in zip(c0, c1))  # type: ignore[return-value]
    return SCALE_STOPS[-1][1]


def rgb_hex(rgb: Sequence[float]) -> str:
    return "#" + "".join(f"{round(255 * c):02x}" for c in rgb)


def rgb_int(rgb: Sequence[float]) -> int:
    """0xRRGGBB, the colour meshcat materials take."""
    r, g, b = (round(255 * c) for c in rgb)
    return (r << 16) | (g << 8) | b


def frames_per_period(period_s: float, fps: int = FPS) -> int:
    """Key frames n in one period (at least 8). The clip has n + 1 keys, the closing one equal
    to the first (a seamless loop), and plays at n / period_s keys per second."""
    return max(8, round(fps * period_s))


def phase(frame: int, n: int) -> float:
    """sin(2 pi t / T) at key frame ``frame`` of ``n`` per period."""
    return math.sin(2.0 * math.pi * frame / n)


def configuration(model: pin.Model, q0: np.ndarray, shape: np.ndarray, amplitude: float,
                  s: float) -> np.ndarray:
    """q = pin.integrate(model, q0, amplitude * s * shape): the exponential map, not q0 + v."""
    return pin.integrate(model, q0, amplitude * s * shape)


def scene_bounds(layout: Layout) -> tuple[np.ndarray, np.ndarray]:
    """(lowest, highest) corner of every body and spring point at rest [m]."""
    points = np.vstack(list(probe_points(layout).values())
                       + [np.array([b.point_world for b in layout.bushings])])
    return points.min(axis=0), points.max(axis=0)


def camera_framing(layout: Layout) -> tuple[np.ndarray, np.ndarray]:
    """(target, camera offset from it) [m] framing the whole axis, span and table.

    The offset is along ``VIEW_DIRECTION`` at the distance where the bounding sphere of the
    scene would fill the vertical field of view ``CAMERA_FOV_DEG`` 1.05 times: the axis is long
    and flat, a landscape window shows all of it. The target is the scene centre moved a little
    to the screen's left, so the scene sits right of a static page's information box.
    """
    low, high = scene_bounds(layout)
    radius = float(np.linalg.norm(high - low)) / 2.0
    direction = np.asarray(VIEW_DIRECTION) / np.linalg.norm(VIEW_DIRECTION)
    right = np.cross(-direction, (0.0, 0.0, 1.0))
    target = (low + high) / 2.0 - 0.15 * radius * right / np.linalg.norm(right)
    distance = 0.95 * radius / math.sin(math.radians(CAMERA_FOV_DEG) / 2.0)
    return target, distance * direction


def marker_offsets(layout: Layout, radius: float) -> dict[str, np.ndarray]:
    """Where to draw each spring marker relative to its point [m].

    Springs sharing a point (bearing 1 and the coupling at x = 0) are stacked upwards so that
    each stays visible.
    """
    seen: dict[tuple[float, float, float], int] = {}
    out = {}
    for b in layout.bushings:
        key = tuple(round(v, 9) for v in b.point_world)
        n = seen.get(key, 0)  # type: ignore[arg-type]
        seen[key] = n + 1  # type: ignore[index]
        out[b.name] = np.array([0.0, 0.0, 2.2 * radius * n])
    return out


# --------------------------------------------------------------------------- the model
@dataclass
class ViewModel:
    """A configuration ready to be drawn: layout, its URDF, Pinocchio model, visuals, modes."""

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


def _solid_visuals(model: pin.Model, urdf_text: str) -> pin.GeometryModel:
    """The URDF's visuals without its fixed-colour spring markers (drawn here by energy share)."""
    full = pin.buildGeomFromUrdfString(model, urdf_text, pin.GeometryType.VISUAL)
    names = _visual_names(urdf_text)
    solids = pin.GeometryModel()
    for obj in full.geometryObjects:
        if not names.get(obj.name, "").startswith("marker_"):
            solids.addGeometryObject(obj)
    return solids


def build_view_model(layout: Layout) -> ViewModel:
    """Everything drawn about one configuration, from its URDF text through Pinocchio."""
    text = layout_to_urdf(layout)
    mb = load_multibody(text)
    # the modes come from this very model (not a second one built from the same text), so the
    # shapes index the velocity vector the animation integrates
    kinds = {b.name: b.kind for b in layout.bodies}
    result = analyse_system(system_of_multibody(mb), kinds)
    return ViewModel(layout, text, mb, _solid_visuals(mb.model, text), result, relative_jacobians(mb))


def mode_view(vm: ViewModel, index: int, amplitude: float | None = None,
              fraction: float = DEFAULT_FRACTION) -> ModeView:
    """Scale, shares and colours of mode ``index`` (0-based)."""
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


def share_table(view: ModeView) -> str:
    """The printed table: spring -> share of the strain energy -> marker colour."""
    w = max(len("spring"), *(len(s.name) for s in view.shares))
    lines = [f"{'spring':<{w}} {'kind':<9} {'share':>8}  colour (scale 0 .. {100 * view.scale_max:.3g} %)",
             *(f"{s.name:<{w}} {s.kind:<9} {100 * s.share:>7.2f}%  {rgb_hex(s.rgb)}" for s in view.shares)]
    if view.rigid:
        lines.append("(rigid mode: no strain energy, every share is 0)")
    return "\n".join(lines)


# ------------------------------------------------------------------------- meshcat side
def _root_path() -> Any:
    """Stand-in visualiser for ``Animation.at_frame``, which only reads ``.path``: /meshcat."""
    from types import SimpleNamespace

    from meshcat.path import Path as MeshcatPath

    return SimpleNamespace(path=MeshcatPath(("meshcat",)))


def _spring_positions(vm: ViewModel, data: pin.Data, offsets: dict[str, np.ndarray]
                      ) -> dict[str, np.ndarray]:
    """Marker centres [m]: the midpoint of the two ends of each spring (a grounded end stays)."""
    out = {}
    for b, ends in zip(vm.multibody.springs.bushings, vm.multibody.bushing_frames):
        points = [np.asarray(b.point_world) if f is None else data.oMf[f].translation.copy() for f in ends]
        out[b.name] = (points[0] + points[1]) / 2.0 + offsets[b.name]
    return out


def mode_animation(vm: ViewModel, view: ModeView, node_names: dict[str, str],
                   period_s: float = DEFAULT_PERIOD_S, fps: int = FPS):
    """The meshcat Animation of one period: every visual and spring marker, a key per frame.

    ``node_names``: Pinocchio geometry name -> its meshcat node (below /meshcat).
    """
    from meshcat.animation import Animation
    from meshcat.transformations import translation_matrix

    model, data = vm.multibody.model, vm.multibody.model.createData()
    offsets = marker_offsets(vm.layout, marker_radius(vm.layout))
    gdata = pin.GeometryData(vm.visual_model)
    n = frames_per_period(period_s, fps)
    animation, root = Animation(default_framerate=n / period_s), _root_path()
    for k in range(n + 1):
        q = configuration(model, vm.multibody.q0, view.shape, view.amplitude, phase(k, n))
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.updateGeometryPlacements(model, data, vm.visual_model, gdata)
        frame = animation.at_frame(root, k)
        for gid, obj in enumerate(vm.visual_model.geometryObjects):
            frame[node_names[obj.name]].set_transform(gdata.oMg[gid].homogeneous)
        for name, centre in _spring_positions(vm, data, offsets).items():
            frame[f"{SPRINGS}/{name}"].set_transform(translation_matrix(centre))
    return animation


def legend_png(scale_max: float, width: int = 512, height: int = 128) -> bytes:
    """A colour-bar image of the strain-energy scale 0 .. ``scale_max`` with labels (PNG bytes)."""
    from PIL import Image, ImageDraw, ImageFont

    img = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    try:
        font = ImageFont.load_default(size=height // 6)
    except TypeError:  # Pillow < 10.1: the fixed bitmap font
        font = ImageFont.load_default()
    x0, x1, y0, y1 = width // 16, width - width // 16, height * 3 // 8, height * 5 // 8
    for x in range(x0, x1):
        draw.line([(x, y0), (x, y1)], fill=tuple(round(255 * c) for c in share_rgb((x - x0) / (x1 - x0 - 1))))
    draw.text((x0, height // 16), "spring share of the strain energy", fill=(0, 0, 0), font=font)
    for s in (0.0, 0.5, 1.0):
        x, label = x0 + s * (x1 - x0), f"{100 * s * scale_max:.3g} %"
        draw.line([(x, y1), (x, y1 + height // 16)], fill=(0, 0, 0), width=2)
        draw.text((x, y1 + height // 12), label, fill=(0, 0, 0), font=font,
                  anchor="ma" if hasattr(font, "getbbox") else None)
    buffer = io.BytesIO()
    img.save(buffer, format="PNG")
    return buffer.getvalue()


def _set_camera(vis, target: np.ndarray, offset: np.ndarray) -> None:
    """Camera at target + offset looking at the target [m].

    meshcat 0.3.2's orbit target is fixed at the world origin (it has no set_cam_target), so the
    scene is shifted by -target instead. The camera node sits in a frame rotated +90 deg about
    x (three.js is y-up), where world (x, y, z) is (x, z, -y).
    """
    from meshcat.geometry import PerspectiveCamera
    from meshcat.transformations import translation_matrix

    vis[ROOT].set_transform(translation_matrix(-target))
    camera = vis["/Cameras/default/rotated/<object>"]
    camera.set_object(PerspectiveCamera(fov=CAMERA_FOV_DEG, aspect=1.0, near=0.01, far=100.0))
    camera.set_property("position", [float(offset[0]), float(offset[2]), float(-offset[1])])


def load_scene(vis, vm: ViewModel) -> dict[str, str]:
    """Draw the machine at rest, floor, background and camera; return Pinocchio geometry
    name -> meshcat node."""
    from meshcat.geometry import LineBasicMaterial, LineSegments, PointsGeometry
    from meshcat.transformations import translation_matrix
    from pinocchio.visualize import MeshcatVisualizer

    viz = MeshcatVisualizer(vm.multibody.model, None, vm.visual_model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROOT)
    viz.display(vm.multibody.q0)
    names = {obj.name: viz.getViewerNodeName(obj, pin.GeometryType.VISUAL)
             for obj in vm.visual_model.geometryObjects}
    top, bottom = BACKGROUND
    vis["/Background"].set_property("top_color", list(top))
    vis["/Background"].set_property("bottom_color", list(bottom))
    target, offset = camera_framing(vm.layout)
    low, high = scene_bounds(vm.layout)
    _set_camera(vis, target, offset)
    # meshcat's 20 m grid lies at z = 0, through the screw; a floor of the machine's size under
    # its lowest part reads better (and software WebGL drops lines that end behind the camera)
    vis["/Grid"].set_property("visible", False)
    vis[f"{ROOT}/floor"].set_object(LineSegments(PointsGeometry(floor_lines(low, high)),
                                                 LineBasicMaterial(color=0x9A9A9A)))
    vis["/Axes"].set_transform(translation_matrix(-target))  # the machine frame at bearing 1
    return names


def _legend_panel(vis, layout: Layout, scale_max: float) -> None:
    """The colour scale as a textured panel on the floor in front of the motor end, leaning
    back and turned so that its face looks at the camera."""
    from meshcat.geometry import Box, ImageTexture, MeshBasicMaterial, PngImage
    from meshcat.transformations import rotation_matrix, translation_matrix

    low, high = scene_bounds(layout)
    width = 0.3 * (high[0] - low[0])
    turn = math.atan2(VIEW_DIRECTION[0], -VIEW_DIRECTION[1])  # the -y face towards the camera
    place = (translation_matrix([low[0] + width / 2.0, low[1] - 0.15, low[2] - 0.05 + width / 8.0])
             @ rotation_matrix(turn, [0.0, 0.0, 1.0]) @ rotation_matrix(-0.5, [1.0, 0.0, 0.0]))
    panel = vis[f"{LEGEND}/scale"]
    panel.set_object(Box([width, 0.002, width / 4.0]),
                     MeshBasicMaterial(map=ImageTexture(PngImage(legend_png(scale_max)))))
    panel.set_transform(place)


def floor_lines(low: np.ndarray, high: np.ndarray, step: float = 0.1, margin: float = 0.2) -> np.ndarray:
    """3 x 2n end points [m] of a floor grid under the scene's bounding box, ``step`` apart."""
    z = low[2] - 0.05
    x0, x1 = math.floor((low[0] - margin) / step) * step, math.ceil((high[0] + margin) / step) * step
    y0, y1 = math.floor((low[1] - margin) / step) * step, math.ceil((high[1] + margin) / step) * step
    ends = [((x, y0, z), (x, y1, z)) for x in np.arange(x0, x1 + step / 2, step)]
    ends += [((x0, y, z), (x1, y, z)) for y in np.arange(y0, y1 + step / 2, step)]
    return np.array([p for pair in ends for p in pair], dtype=np.float32).T


def show_mode(vis, vm: ViewModel, view: ModeView, node_names: dict[str, str],
              period_s: float = DEFAULT_PERIOD_S, legend_panel: bool = True) -> None:
    """Colour the spring markers for ``view``, draw its colour scale as a panel in the scene
    (``legend_panel``; a static page has it in its information box) and start the looping
    animation."""
    from meshcat.geometry import MeshLambertMaterial, Sphere
    from meshcat.transformations import translation_matrix

    radius = marker_radius(vm.layout)
    offsets = marker_offsets(vm.layout, radius)
    for s in view.shares:
        node = vis[f"{SPRINGS}/{s.name}"]
        # x-ray markers: drawn after the opaque solids (transparent pass) without a depth test,
        # so the nut, the screw segments and the guides show through the table above them
        node.set_object(Sphere(radius), MeshLambertMaterial(color=rgb_int(s.rgb), transparent=True,
                                                            opacity=1.0, depthTest=False))
        node.set_transform(translation_matrix(np.asarray(s.point_world) + offsets[s.name]))
    if legend_panel:
        _legend_panel(vis, vm.layout, view.scale_max)
    vis.set_animation(mode_animation(vm, view, node_names, period_s), play=True, repetitions=REPETITIONS)


# --------------------------------------------------------------------------- servers, pages
@contextlib.contextmanager
def meshcat_server(zmq_url: str | None = None) -> Iterator[Any]:
    """A meshcat Visualizer: a new server on 127.0.0.1 (ended on exit) or the one at ``zmq_url``."""
    import meshcat

    if zmq_url is not None:
        _check_server(zmq_url)
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL itself: we print ours
        vis = meshcat.Visualizer(zmq_url=zmq_url)
    try:
        yield vis
    finally:
        proc = getattr(vis.window, "server_proc", None)
        if proc is not None:  # only the server this process started
            proc.kill()
            proc.wait()


def _check_server(zmq_url: str, timeout_s: float = 3.0) -> None:
    """Ask the server at ``zmq_url`` for its URL, with a timeout: meshcat's own client would wait
    for an answer forever."""
    import zmq

    sock = zmq.Context.instance().socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, round(1000 * timeout_s))
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        sock.recv()
    except zmq.ZMQError as err:
        raise BsPinError(f"--zmq-url = {zmq_url!r}: no meshcat server answers there within "
                         f"{timeout_s:g} s ({err})") from None
    finally:
        sock.close()


def _timing_text(view: ModeView, period_s: float) -> str:
    if view.rigid or view.frequency_hz <= 0.0:
        return f"a rigid-body mode (0 Hz), shown with a period of {period_s:g} s"
    return f"slow motion: one period shown in {period_s:g} s (the real one is " \
           f"{1e3 / view.frequency_hz:.3g} ms)"


def _overlay(vm: ViewModel, view: ModeView, period_s: float, links: str) -> str:
    """The HTML box over a static page: title, scaling, springs with their colours, links."""
    wp = vm.layout.workpiece
    work = f"workpiece {wp.mass:g} kg at ({wp.at[0]:g}, {wp.at[1]:g}) m" if wp else "no workpiece"
    rows = "".join(
        f'<tr><td><span class="sw" style="background:{rgb_hex(s.rgb)}"></span>{html.escape(s.name)}</td>'
        f"<td>{html.escape(s.kind)}</td><td class=n>{100 * s.share:.2f} %</td></tr>" for s in view.shares)
    gradient = ", ".join(f"{rgb_hex(c)} {100 * s:g}%" for s, c in SCALE_STOPS)
    ticks = "".join(f"<span>{100 * s * view.scale_max:.3g} %</span>" for s in (0.0, 0.5, 1.0))
    return f"""
<style>
#bs-pin-info {{position: absolute; left: 8px; top: 8px; max-width: 27em; padding: 4px 8px;
  background: rgba(255,255,255,0.85); font: 11px sans-serif; color: #111; border-radius: 4px}}
#bs-pin-info h1 {{font-size: 14px; margin: 2px 0 4px}} #bs-pin-info table {{border-collapse: collapse}}
#bs-pin-info td {{padding: 0 6px 0 0}} #bs-pin-info td.n {{text-align: right}}
#bs-pin-info .sw {{display: inline-block; width: 10px; height: 10px; margin-right: 4px; border: 1px solid #444}}
#bs-pin-scale {{height: 10px; margin: 4px 0 0; border: 1px solid #444; background: linear-gradient(to right, {gradient})}}
</style>
<div id="bs-pin-info">
<h1>{html.escape(view.title())}</h1>
<div>{html.escape(vm.layout.machine_name)}, stroke {vm.layout.stroke:g} m, {html.escape(vm.layout.support)}, {html.escape(work)}</div>
<div>{html.escape(view.amplitude_text())}</div>
<div>{html.escape(_timing_text(view, period_s))}</div>
<div>springs, coloured by their share of the mode's strain energy (scale up to the largest):</div>
<div id="bs-pin-scale"></div><div style="display:flex; justify-content:space-between">{ticks}</div>
<details open><summary>spring shares</summary><table>{rows}</table></details>
<div>{links}</div>
</div>
"""


def static_page(vis, vm: ViewModel, view: ModeView, node_names: dict[str, str],
                period_s: float = DEFAULT_PERIOD_S, links: str = "") -> str:
    """A self-contained HTML page of one mode: meshcat's static_html + the information box.

    The page inlines meshcat's JavaScript and the scene as data: URLs, so it opens from a
    file with no server and no network.
    """
    show_mode(vis, vm, view, node_names, period_s, legend_panel=False)
    page = vis.static_html()
    cut = page.rfind("</body>")
    return page[:cut] + _overlay(vm, view, period_s, links) + page[cut:]


def page_names(html_path: Path, indices: Sequence[int]) -> dict[int, Path]:
    """One page per mode beside the index page: ``<stem>-mode-<NN>.html``."""
    return {j: html_path.with_name(f"{html_path.stem}-mode-{j + 1:02d}.html") for j in indices}


def index_page(vm: ViewModel, views: Sequence[ModeView], pages: dict[int, Path]) -> str:
    """The page linking one static page per mode, with frequency and kind."""
    rows = "".join(
        f'<tr><td>{v.index + 1}</td><td><a href="{html.escape(pages[v.index].name)}">{v.frequency_hz:.2f} Hz</a></td>'
        f"<td>{html.escape(v.kind)}{' (rigid)' if v.rigid else ''}</td><td>{'feed mode' if v.feed else ''}</td></tr>"
        for v in views)
    layout = vm.layout
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>bs_pin modes: {html.escape(layout.machine_name)}</title>
<style>body {{font: 14px sans-serif; margin: 2em}} td, th {{padding: 2px 12px 2px 0; text-align: left}}</style>
</head><body>
<h1>Mode shapes of {html.escape(layout.machine_name)}</h1>
<p>stroke {layout.stroke:g} m, {html.escape(layout.support)}. Each page animates one mode
(slow motion) and colours the springs by their share of its strain energy.</p>
<table><tr><th>#</th><th>frequency</th><th>kind</th><th></th></tr>{rows}</table>
</body></html>
"""


def _nav_links(views: Sequence[ModeView], pages: dict[int, Path], at: int, index_name: str) -> str:
    parts = [f'<a href="{html.escape(index_name)}">all modes</a>']
    if at > 0:
        parts.append(f'<a href="{html.escape(pages[views[at - 1].index].name)}">previous</a>')
    if at + 1 < len(views):
        parts.append(f'<a href="{html.escape(pages[views[at + 1].index].name)}">next</a>')
    return " | ".join(parts)


def write_pages(vm: ViewModel, views: Sequence[ModeView], html_path: str | Path, all_modes: bool,
                period_s: float = DEFAULT_PERIOD_S, zmq_url: str | None = None) -> list[Path]:
    """Write the static page of one mode to ``html_path``, or with ``all_modes`` an index page
    there and one page per mode beside it. Returns the files written (the index first)."""
    html_path = Path(html_path)
    with meshcat_server(zmq_url) as vis:
        names = load_scene(vis, vm)
        if not all_modes:
            return [atomic_write_text(html_path, static_page(vis, vm, views[0], names, period_s))]
        pages = page_names(html_path, [v.index for v in views])
        written = [atomic_write_text(html_path, index_page(vm, views, pages))]
        for at, view in enumerate(views):
            links = _nav_links(views, pages, at, html_path.name)
            written.append(atomic_write_text(pages[view.index],
                                             static_page(vis, vm, view, names, period_s, links)))
    return written


def can_open_browser() -> bool:
    """Whether a browser window can appear here (no display on Linux: no)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM ends the live loop like Ctrl-C, so the server started here is still ended."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_live(vm: ViewModel, views: Sequence[ModeView], zmq_url: str | None = None,
             open_browser: bool = False, duration_s: float | None = None,
             period_s: float = DEFAULT_PERIOD_S, periods_per_mode: int = 3,
             say: Callable[[str], None] = print) -> int:
    """Serve the animation until Ctrl-C (or ``duration_s``); with several modes, show each in
    turn for ``periods_per_mode`` display periods, round and round. Returns 0."""
    try:
        with _sigterm_as_interrupt(), meshcat_server(zmq_url) as vis:
            names = load_scene(vis, vm)
            say(f"meshcat viewer: {vis.url()}   (Ctrl-C to stop)")
            if open_browser:
                import webbrowser

                webbrowser.open(vis.url(), new=2)
            stop = math.inf if duration_s is None else time.monotonic() + duration_s
            for view in itertools.cycle(views):
                show_mode(vis, vm, view, names, period_s)
                say(f"{view.title()}\n{view.amplitude_text()}\n{share_table(view)}")
                # the browser loops the clip by itself: here we only wait for the next mode
                hold = periods_per_mode * period_s if len(views) > 1 else math.inf
                until = min(time.monotonic() + hold, stop)
                while time.monotonic() < until:
                    time.sleep(min(0.05, max(until - time.monotonic(), 0.0)))
                if time.monotonic() >= stop:
                    break
    except KeyboardInterrupt:  # the server is already ended by meshcat_server's exit
        say("stopped")
    return 0
