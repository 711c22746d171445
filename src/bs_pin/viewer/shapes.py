"""What the animation shows of a mode, as pure functions: amplitude, spring shares, colours,
key frames, camera framing and marker places.

Everything here works on a :class:`~bs_pin.model.layout.Layout`, plain arrays and the frozen
:class:`SpringShare` / :class:`ModeView`; nothing imports Pinocchio or meshcat (the SE(3)
exponential the amplitude search needs is :func:`exp6`, in numpy). Units: m, kg, s, rad; a mode
shape is mass-normalised (phi^T M phi = 1 [kg^-0.5]), so an amplitude is in kg^0.5 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import BsPinError
from ..model.layout import Layout
from ..model.rigid import skew

DEFAULT_FRACTION = 0.05  # peak displacement / screw span of the automatic amplitude
DEFAULT_PERIOD_S = 2.0  # [s] one oscillation on screen
FPS = 30  # animation key frames per second
VIEW_DIRECTION = (0.55, -0.80, 0.50)  # camera offset from the scene centre: three-quarter view
CAMERA_FOV_DEG = 40.0
# Strain-energy colour scale, share 0+ -> the mode's largest share: matplotlib's viridis (van der
# Walt & Smith, 2015), sampled here at 33 evenly spaced points and linear between them (within
# 3/255 of its 256-entry table). Viridis is perceptually uniform and its lightness L* rises
# monotonically (15 -> 92), so a larger share always reads as a lighter marker, in grey print too.
# The scale is relative, because the largest share is often 20-50 %: an absolute 0-100 % scale
# would leave every marker dark.
VIRIDIS = (
    (0.2670, 0.0049, 0.3294), (0.2770, 0.0503, 0.3757), (0.2823, 0.0950, 0.4173), (0.2829, 0.1359, 0.4534),
    (0.2788, 0.1755, 0.4834), (0.2706, 0.2141, 0.5071), (0.2590, 0.2515, 0.5247), (0.2450, 0.2877, 0.5373),
    (0.2297, 0.3224, 0.5457), (0.2143, 0.3556, 0.5512), (0.1994, 0.3876, 0.5546), (0.1856, 0.4186, 0.5568),
    (0.1727, 0.4488, 0.5579), (0.1607, 0.4785, 0.5581), (0.1490, 0.5081, 0.5573), (0.1378, 0.5375, 0.5549),
    (0.1276, 0.5669, 0.5506), (0.1206, 0.5964, 0.5436), (0.1206, 0.6258, 0.5335), (0.1323, 0.6550, 0.5197),
    (0.1579, 0.6838, 0.5017), (0.1966, 0.7118, 0.4792), (0.2461, 0.7389, 0.4520), (0.3041, 0.7647, 0.4199),
    (0.3692, 0.7889, 0.3829), (0.4401, 0.8111, 0.3410), (0.5160, 0.8312, 0.2943), (0.5958, 0.8487, 0.2433),
    (0.6785, 0.8637, 0.1895), (0.7624, 0.8764, 0.1371), (0.8456, 0.8873, 0.0997), (0.9261, 0.8973, 0.1041),
    (0.9932, 0.9062, 0.1439),
)
SCALE_STOPS = tuple((i / (len(VIRIDIS) - 1), c) for i, c in enumerate(VIRIDIS))  # (share / largest, rgb)
# A spring with no part in the mode gets a neutral light grey instead of the scale's dark end, so
# "none" and "a little" never look alike (delta-E > 40 from every scale colour). "None" is a share
# below 0.005 %: what the printed table rounds to 0.00 %, and a floor above round-off (a spring
# the mode does not load, such as the coupling in a lateral mode, comes out near 1e-12).
ZERO_SHARE = 5e-5
ZERO_RGB = (0.80, 0.80, 0.80)
# The table and its workpiece are drawn see-through: the screw and the nut run under the table,
# and in a lateral screw mode an opaque table hid the very motion shown (only the markers, drawn
# on top of everything, were seen moving). The screw, the nut and the rotor stay opaque.
SEE_THROUGH_KINDS = frozenset({"table"})
SEE_THROUGH_OPACITY = 0.35
SERIES_BELOW_RAD = 1e-4  # [rad] below it exp6 uses Taylor series (next terms < 1e-27)


@dataclass(frozen=True)
class SpringShare:
    """One bushing's part of a mode's strain energy and the colour it is drawn in."""

    name: str
    kind: str
    point_world: tuple[float, float, float]  # [m]
    energy: float  # [J] at unit modal amplitude: 1/2 (J_rel phi)^T diag(k) (J_rel phi)
    share: float  # energy / total, in [0, 1] (0 for every spring of a rigid mode)
    rgb: tuple[float, float, float]  # share_rgb(share, the mode's largest share)


@dataclass(frozen=True)
class ModeView:
    """What is shown of one mode and how it is scaled.

    Attributes:
        index: 0-based mode index (printed 1-based).
        frequency_hz: [Hz] the mode's natural frequency.
        kind: the mode's kind (``modal.classify``), e.g. "axial".
        rigid, feed: a rigid-body mode; the feed mode of the configuration.
        shape: mass-normalised mode shape phi over the velocity coordinates [kg^-0.5].
        amplitude: a [kg^0.5 m] multiplying the mass-normalised shape.
        amplitude_given: True when the user set a, False when it came from ``fraction``.
        peak_displacement_m: [m] the largest probe-point displacement at amplitude a.
        span_m: [m] screw span, the length the fraction refers to.
        shares: each bushing's part of the strain energy, in the layout's bushing order.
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
        """One line: number, frequency [Hz], kind, rigid and feed marks."""
        feed = ", feed mode" if self.feed else ""
        rigid = " (rigid)" if self.rigid else ""
        return f"mode {self.index + 1}: {self.frequency_hz:.2f} Hz, {self.kind}{rigid}{feed}"

    def amplitude_text(self) -> str:
        """One line: the amplitude a [kg^0.5 m], where it came from and the peak it gives [mm]."""
        peak = f"peak displacement {1e3 * self.peak_displacement_m:.1f} mm = " \
               f"{100 * self.fraction:.2f} % of the {self.span_m:g} m span"
        if self.amplitude_given:
            return f"amplitude a = {self.amplitude:.4g} kg^0.5 m on the mass-normalised shape " \
                   f"(given: --amplitude); {peak}"
        return f"amplitude a = {self.amplitude:.4g} kg^0.5 m on the mass-normalised shape, " \
               f"chosen so that the {peak}"


def share_table(view: ModeView) -> str:
    """The printed table: spring -> share of the strain energy [%] -> marker colour."""
    w = max(len("spring"), *(len(s.name) for s in view.shares))
    lines = [f"{'spring':<{w}} {'kind':<9} {'share':>8}  colour ({rgb_hex(ZERO_RGB)}: none; "
             f"viridis up to {100 * view.scale_max:.3g} %)",
             *(f"{s.name:<{w}} {s.kind:<9} {100 * s.share:>7.2f}%  {rgb_hex(s.rgb)}" for s in view.shares)]
    if view.rigid:
        lines.append("(rigid mode: no strain energy, every share is 0)")
    return "\n".join(lines)


# ------------------------------------------------------------------------------ amplitude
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


def label_index(labels: Sequence[tuple[str, str]]) -> dict[tuple[str, str], int]:
    """Label -> its position in a coordinate vector ordered by ``labels``."""
    return {label: i for i, label in enumerate(labels)}


def body_motion(labels: Sequence[tuple[str, str]], shape: np.ndarray, body: str,
                index: dict[tuple[str, str], int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(u, theta) of ``body`` in a coordinate vector ordered by ``labels`` (world axes);
    ``index``: :func:`label_index` of the labels, when the caller has it (a refined screw:
    building it per call is O(N))."""
    index = index if index is not None else label_index(labels)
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
    index = label_index(labels)
    for body in layout.bodies:
        u, theta = body_motion(labels, shape, body.name, index)
        arms = points[body.name] - np.asarray(body.reference_world)
        for s in (1.0, -1.0):
            rotation, translation = exp6(s * amplitude * u, s * amplitude * theta)
            moved = arms @ rotation.T + translation
            peak = max(peak, float(np.linalg.norm(moved - arms, axis=1).max()))
    return peak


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


# -------------------------------------------------------------------------------- colours
def share_rgb(share: float, scale_max: float = 1.0) -> tuple[float, float, float]:
    """Colour (r, g, b in [0, 1]) of a strain-energy share: ``ZERO_RGB`` below ``ZERO_SHARE`` (and
    for NaN), else the scale ``SCALE_STOPS`` from 0 to ``scale_max`` (piecewise linear, clipped)."""
    if not float(share) >= ZERO_SHARE:
        return ZERO_RGB
    return scale_rgb(float(share) / scale_max)


def scale_rgb(fraction: float) -> tuple[float, float, float]:
    """Colour of the scale ``SCALE_STOPS`` at ``fraction`` of its top (clipped to [0, 1]): what a
    legend's colour bar shows; :func:`share_rgb` is what a spring is drawn in."""
    s = min(max(float(fraction), 0.0), 1.0)
    for (s0, c0), (s1, c1) in zip(SCALE_STOPS, SCALE_STOPS[1:]):
        if s <= s1:
            w = (s - s0) / (s1 - s0)
            return tuple(float((1 - w) * a + w * b) for a, b in zip(c0, c1))  # type: ignore[return-value]
    return SCALE_STOPS[-1][1]


def drawn_rgba(rgba: Sequence[float], kind: str) -> tuple[float, float, float, float]:
    """The colour a solid of a body of ``kind`` (``layout.body_kind``) is drawn in: its own
    (r, g, b), with opacity ``SEE_THROUGH_OPACITY`` for the kinds in ``SEE_THROUGH_KINDS``."""
    r, g, b, a = (float(c) for c in rgba)
    return (r, g, b, SEE_THROUGH_OPACITY if kind in SEE_THROUGH_KINDS else a)


def rgb_hex(rgb: Sequence[float]) -> str:
    """#rrggbb of (r, g, b) in [0, 1], the colour HTML and the printed table take."""
    return "#" + "".join(f"{round(255 * c):02x}" for c in rgb)


def rgb_int(rgb: Sequence[float]) -> int:
    """0xRRGGBB, the colour meshcat materials take."""
    r, g, b = (round(255 * c) for c in rgb)
    return (r << 16) | (g << 8) | b


# ------------------------------------------------------------------------- frames, camera
def frames_per_period(period_s: float, fps: int = FPS) -> int:
    """Key frames n in one period (at least 8). The clip has n + 1 keys, the closing one equal
    to the first (a seamless loop), and plays at n / period_s keys per second."""
    return max(8, round(fps * period_s))


def phase(frame: int, n: int) -> float:
    """sin(2 pi t / T) at key frame ``frame`` of ``n`` per period."""
    return math.sin(2.0 * math.pi * frame / n)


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
    """Where to draw each spring marker relative to its point [m], for markers of ``radius`` [m].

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
