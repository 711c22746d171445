"""The meshcat side: draw a :class:`~bs_pin.viewer.model.ViewModel` and animate one mode.

:func:`load_scene` draws the machine at rest (Pinocchio's MeshcatVisualizer on the view model's
visuals), a floor, the background and the camera; :func:`show_mode` colours the spring markers
by strain-energy share, adds the colour-scale panel and starts the looping clip of
:func:`mode_animation`, whose key k is q_k = q0 (+) a sin(2 pi k / n) phi: each free-flyer body at
``oMi(q0) exp6(a sin(2 pi k / n) phi_body)``, as ``pin.integrate`` moves it, in closed form (no
Pinocchio Data, whose ~66 nv^3 bytes rule out a refined screw).
``vis`` is any ``meshcat.Visualizer``: of a live server or one whose scene becomes a static page.
Units: m, s; colours r, g, b in [0, 1].
"""

from __future__ import annotations

import io
import math
from types import SimpleNamespace

import meshcat
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from meshcat.geometry import (
    Box,
    ImageTexture,
    LineBasicMaterial,
    LineSegments,
    Mesh,
    MeshBasicMaterial,
    MeshLambertMaterial,
    PerspectiveCamera,
    PngImage,
    PointsGeometry,
    Sphere,
)
from meshcat.path import Path as MeshcatPath
from meshcat.transformations import rotation_matrix, translation_matrix
from PIL import Image, ImageDraw, ImageFont
from pinocchio.visualize import MeshcatVisualizer

from ..model.layout import Layout, marker_radius
from .model import ViewModel
from .shapes import (
    CAMERA_FOV_DEG,
    DEFAULT_PERIOD_S,
    FPS,
    VIEW_DIRECTION,
    ZERO_RGB,
    ModeView,
    body_motion,
    camera_framing,
    exp6,
    frames_per_period,
    label_index,
    marker_offsets,
    phase,
    rgb_int,
    scale_rgb,
    scene_bounds,
)

ROOT = "bs_pin"  # meshcat node of everything bs_pin draws
SPRINGS = f"{ROOT}/springs"
LEGEND = f"{ROOT}/legend"
REPETITIONS = 1_000_000  # browser-side loops of the clip: "forever" (1e6 x 2 s = 23 days)
BACKGROUND = ((1.0, 1.0, 1.0), (0.85, 0.85, 0.85))  # top, bottom: neutral, unlike any part
MARKER_RENDER_ORDER = 1  # the solids' is three.js's default 0


class _MarkerMesh(Mesh):
    """A spring marker's mesh, drawn after every see-through solid (three.js renderOrder 1 > 0):
    drawn before the table, a marker under it would be tinted by the table's blue, and its
    colour is what it says."""

    def lower(self) -> dict:
        data = super().lower()
        data["object"]["renderOrder"] = MARKER_RENDER_ORDER
        return data


def body_poses(vm: ViewModel, index: dict[tuple[str, str], int], shape: np.ndarray, amplitude: float,
               s: float) -> dict[int, pin.SE3]:
    """oMi of every moving joint at phase ``s``: ``oMi(q0) exp6(s a phi_body)``, phi_body the
    body's six coordinates in ``shape`` (``index``: label -> position, :func:`shapes.label_index`)."""
    labels = vm.analysis.system.labels
    out = {}
    for joint, body in vm.joint_body.items():
        u, theta = body_motion(labels, shape, body, index)
        rotation, translation = exp6(s * amplitude * u, s * amplitude * theta)
        out[joint] = vm.rest[joint] * pin.SE3(rotation, translation)
    return out


def _root_path() -> SimpleNamespace:
    """Stand-in visualiser for ``Animation.at_frame``, which only reads ``.path``: /meshcat."""
    return SimpleNamespace(path=MeshcatPath(("meshcat",)))


def _spring_positions(vm: ViewModel, poses: dict[int, pin.SE3], offsets: dict[str, np.ndarray]
                      ) -> dict[str, np.ndarray]:
    """Marker centres [m]: the midpoint of the two ends of each spring (a grounded end stays)."""
    joint_of = {body: joint for joint, body in vm.joint_body.items()}
    out = {}
    for b in vm.layout.bushings:
        point = np.asarray(b.point_world, dtype=float)
        ends = []
        for body in (b.body_a, b.body_b):
            joint = joint_of.get(body)
            ends.append(point if joint is None else poses[joint].act(vm.rest[joint].actInv(point)))
        out[b.name] = (ends[0] + ends[1]) / 2.0 + offsets[b.name]
    return out


def mode_animation(vm: ViewModel, view: ModeView, node_names: dict[str, str],
                   period_s: float = DEFAULT_PERIOD_S, fps: int = FPS) -> Animation:
    """The meshcat Animation of one period [s]: every visual and spring marker, a key per frame.

    ``node_names``: Pinocchio geometry name -> its meshcat node (below /meshcat).
    """
    offsets = marker_offsets(vm.layout, marker_radius(vm.layout))
    index = label_index(vm.analysis.system.labels)
    n = frames_per_period(period_s, fps)
    animation, root = Animation(default_framerate=n / period_s), _root_path()
    for k in range(n + 1):
        poses = body_poses(vm, index, view.shape, view.amplitude, phase(k, n))
        frame = animation.at_frame(root, k)
        for obj in vm.visual_model.geometryObjects:
            frame[node_names[obj.name]].set_transform((poses[obj.parentJoint] * obj.placement).homogeneous)
        for name, centre in _spring_positions(vm, poses, offsets).items():
            frame[f"{SPRINGS}/{name}"].set_transform(translation_matrix(centre))
    return animation


def legend_png(scale_max: float, width: int = 512, height: int = 128) -> bytes:
    """A colour-bar image of the strain-energy scale 0 .. ``scale_max`` with labels, and the zero
    colour's swatch left of it (PNG bytes, ``width`` x ``height`` pixels)."""
    img = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    try:
        font = ImageFont.load_default(size=height // 6)
    except TypeError:  # Pillow < 10.1: the fixed bitmap font
        font = ImageFont.load_default()
    anchor = "ma" if hasattr(font, "getbbox") else None
    y0, y1 = height * 3 // 8, height * 5 // 8
    z0, z1 = width // 16, width // 16 + (y1 - y0)  # the zero swatch: a square
    x0, x1 = z1 + width // 10, width - width // 16
    draw.rectangle([(z0, y0), (z1, y1)], fill=tuple(round(255 * c) for c in ZERO_RGB), outline=(0, 0, 0))
    draw.text(((z0 + z1) / 2, y1 + height // 12), "none", fill=(0, 0, 0), font=font, anchor=anchor)
    for x in range(x0, x1):
        draw.line([(x, y0), (x, y1)], fill=tuple(round(255 * c) for c in scale_rgb((x - x0) / (x1 - x0 - 1))))
    draw.text((z0, height // 16), "spring share of the strain energy", fill=(0, 0, 0), font=font)
    for s in (0.0, 0.5, 1.0):
        x, label = x0 + s * (x1 - x0), f"{100 * s * scale_max:.3g} %"
        draw.line([(x, y1), (x, y1 + height // 16)], fill=(0, 0, 0), width=2)
        draw.text((x, y1 + height // 12), label, fill=(0, 0, 0), font=font, anchor=anchor)
    buffer = io.BytesIO()
    img.save(buffer, format="PNG")
    return buffer.getvalue()


def _set_camera(vis: meshcat.Visualizer, target: np.ndarray, offset: np.ndarray) -> None:
    """Camera at target + offset looking at the target [m].

    meshcat 0.3.2's orbit target is fixed at the world origin (it has no set_cam_target), so the
    scene is shifted by -target instead. The camera node sits in a frame rotated +90 deg about
    x (three.js is y-up), where world (x, y, z) is (x, z, -y).
    """
    vis[ROOT].set_transform(translation_matrix(-target))
    camera = vis["/Cameras/default/rotated/<object>"]
    camera.set_object(PerspectiveCamera(fov=CAMERA_FOV_DEG, aspect=1.0, near=0.01, far=100.0))
    camera.set_property("position", [float(offset[0]), float(offset[2]), float(-offset[1])])


class _RestVisualizer(MeshcatVisualizer):
    """Pinocchio's meshcat visualiser with the visuals placed at rest without a Pinocchio Data:
    the stock one builds a Data (~66 nv^3 bytes: 115 GB at N = 200) only to place them."""

    def __init__(self, vm: ViewModel) -> None:
        super().__init__(vm.model, None, vm.visual_model, data=False)  # not None: no Data built
        self._rest = vm.rest

    def updatePlacements(self, geometry_type) -> None:  # noqa: N802 (Pinocchio's name)
        for obj in self.visual_model.geometryObjects:
            self.viewer[self.getViewerNodeName(obj, geometry_type)].set_transform(
                (self._rest[obj.parentJoint] * obj.placement).homogeneous)


def load_scene(vis: meshcat.Visualizer, vm: ViewModel) -> dict[str, str]:
    """Draw the machine at rest, floor, background and camera; return Pinocchio geometry
    name -> meshcat node."""
    viz = _RestVisualizer(vm)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROOT)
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


def _legend_panel(vis: meshcat.Visualizer, layout: Layout, scale_max: float) -> None:
    """The colour scale as a textured panel on the floor in front of the motor end, leaning
    back and turned so that its face looks at the camera."""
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


def show_mode(vis: meshcat.Visualizer, vm: ViewModel, view: ModeView, node_names: dict[str, str],
              period_s: float = DEFAULT_PERIOD_S, legend_panel: bool = True) -> None:
    """Colour the spring markers for ``view``, draw its colour scale as a panel in the scene
    (``legend_panel``: for a page without ``info.info_box``, which has the legend) and start
    the looping animation of one ``period_s`` [s]."""
    radius = marker_radius(vm.layout)
    offsets = marker_offsets(vm.layout, radius)
    for s in view.shares:
        node = vis[f"{SPRINGS}/{s.name}"]
        # x-ray markers: in three.js's transparent pass, after the see-through table (render
        # order), without a depth test: the markers of the nut, the screw segments and the
        # guides show whole and in their own colour through the table above them
        node.set_object(_MarkerMesh(Sphere(radius), MeshLambertMaterial(
            color=rgb_int(s.rgb), transparent=True, opacity=1.0, depthTest=False)))
        node.set_transform(translation_matrix(np.asarray(s.point_world) + offsets[s.name]))
    if legend_panel:
        _legend_panel(vis, vm.layout, view.scale_max)
    vis.set_animation(mode_animation(vm, view, node_names, period_s), play=True, repetitions=REPETITIONS)
