"""The viewer's strain-energy colours, judged by how they look, not by the function that made them.

Lightness and colour distance are CIE 1976 L*a*b* (D65), computed here from the sRGB definition
(IEC 61966-2-1): the scale must grow lighter with the share, and a spring with no share must not
look like one with a little (the old dark-grey-to-magenta scale drew both dark, 0 % and 8 % of a
full scale within delta-E 16 of each other). The scale is held to matplotlib's viridis table.
"""

from __future__ import annotations

import math
import re

import matplotlib
import numpy as np
import pytest

from bs_pin import viewer
from bs_pin.model.layout import build_layout
from bs_pin.model.machine import reference_machine
from bs_pin.viewer import info, shapes

TOPS = (0.08, 0.2, 0.3, 0.524, 1.0)  # largest shares of a mode: a scale's top


def lab(rgb) -> np.ndarray:
    """CIE L*a*b* (D65 white) of an sRGB colour with components in [0, 1]."""
    c = np.asarray(rgb, dtype=float)
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    xyz = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]) @ linear
    t = xyz / np.array([0.95047, 1.0, 1.08883])
    d = 6.0 / 29.0
    f = np.where(t > d**3, np.cbrt(t), t / (3 * d * d) + 4.0 / 29.0)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def delta_e(a, b) -> float:
    """CIE76 colour difference: the Euclidean distance in L*a*b*."""
    return float(np.linalg.norm(lab(a) - lab(b)))


def test_the_lab_conversion_itself() -> None:
    """White, black and sRGB red as every reference gives them."""
    np.testing.assert_allclose(lab((1, 1, 1)), (100, 0, 0), atol=0.05)
    np.testing.assert_allclose(lab((0, 0, 0)), (0, 0, 0), atol=1e-9)
    np.testing.assert_allclose(lab((1, 0, 0)), (53.24, 80.09, 67.20), atol=0.1)


@pytest.mark.parametrize("top", TOPS)
def test_no_share_and_eight_percent_are_far_apart(top: float) -> None:
    assert delta_e(shapes.share_rgb(0.0, top), shapes.share_rgb(0.08, top)) > 20


def test_the_zero_colour_is_unlike_every_colour_of_the_scale() -> None:
    zero = shapes.share_rgb(0.0)
    assert abs(lab(zero)[1]) < 1 and abs(lab(zero)[2]) < 1  # a neutral grey
    assert lab(zero)[0] > 70  # light: it does not read as the scale's dark end
    closest = min(delta_e(zero, shapes.share_rgb(s)) for s in np.linspace(shapes.ZERO_SHARE, 1.0, 500))
    assert closest > 20


@pytest.mark.parametrize("top", TOPS)
def test_lightness_rises_with_the_share(top: float) -> None:
    shares = np.linspace(1.01 * shapes.ZERO_SHARE, top, 400)
    lightness = np.array([lab(shapes.share_rgb(s, top))[0] for s in shares])
    assert np.all(np.diff(lightness) > 0), "L* must rise with the share"
    assert lightness[-1] - lightness[0] > 70  # dark to light: the whole range is used
    assert lab(shapes.share_rgb(2 * top, top))[0] == pytest.approx(lightness[-1], abs=1e-9)  # clipped


@pytest.mark.parametrize("share", [0.0, -0.0, 1e-15, 7.2e-13, 4.9e-5, float("nan")])
def test_what_counts_as_no_share_gets_the_zero_colour(share: float) -> None:
    assert shapes.share_rgb(share, 0.3) == shapes.ZERO_RGB


def test_a_share_at_the_threshold_is_on_the_scale() -> None:
    just = shapes.share_rgb(shapes.ZERO_SHARE, 0.3)
    assert just != shapes.ZERO_RGB and delta_e(just, shapes.ZERO_RGB) > 20


def test_the_scale_is_viridis() -> None:
    viridis = matplotlib.colormaps["viridis"]
    for x in np.linspace(0.0, 1.0, 257):
        np.testing.assert_allclose(shapes.scale_rgb(x), viridis(x)[:3], atol=3.0 / 255)  # the legend
        if 0.4 * x >= shapes.ZERO_SHARE:  # a spring's marker, on a scale up to 40 %
            np.testing.assert_allclose(shapes.share_rgb(0.4 * x, 0.4), viridis(x)[:3], atol=3.0 / 255)


@pytest.fixture(scope="module")
def vm() -> viewer.ViewModel:
    return viewer.build_view_model(build_layout(reference_machine(), 0.9))


def test_springs_a_mode_does_not_load_are_drawn_as_none(vm) -> None:
    """The lowest mode bends the screw sideways: the coupling (axial and torsion only) carries
    nothing, the guides almost nothing; printed 0.00 % is drawn in the zero colour, the rest on
    the scale."""
    view = viewer.mode_view(vm, 0)
    by_name = {s.name: s for s in view.shares}
    assert by_name["coupling"].rgb == shapes.ZERO_RGB
    table = viewer.share_table(view)
    for s in view.shares:
        printed = float(re.search(rf"^{s.name}\s+\S+\s+(\S+)%", table, re.M).group(1))
        assert (s.rgb == shapes.ZERO_RGB) == (printed == 0.0), (s.name, printed)
    assert by_name["segment_1"].rgb == shapes.SCALE_STOPS[-1][1]  # the largest share: the top


def test_the_legend_shows_the_zero_colour_and_the_scale(vm) -> None:
    view = viewer.mode_view(vm, vm.analysis.feed_mode)
    box = info.info_box(vm.layout, view)
    zero = shapes.rgb_hex(shapes.ZERO_RGB)
    assert re.search(rf'class="bs-pin-zero"><span class="sw" style="background:{zero}"></span>none', box)
    gradient = re.search(r'id="bs-pin-scale" style="background: linear-gradient\(to right, ([^)]*)\)', box).group(1)
    stops = [(c, float(p.rstrip("%"))) for c, p in (s.split() for s in gradient.split(", "))]
    assert stops[0] == (shapes.rgb_hex(matplotlib.colormaps["viridis"](0.0)[:3]), 0.0)
    assert stops[-1] == (shapes.rgb_hex(matplotlib.colormaps["viridis"](1.0)[:3]), 100.0)
    assert [p for _, p in stops] == sorted(p for _, p in stops)
    ticks = re.search(r'class="bs-pin-ticks">(.*?)</div>', box).group(1)
    assert re.findall(r"<span>([^<]*)</span>", ticks) == ["0 %", f"{50 * view.scale_max:.3g} %",
                                                          f"{100 * view.scale_max:.3g} %"]
    assert zero not in gradient  # "none" is not a point of the scale
    assert math.isclose(view.scale_max, max(s.share for s in view.shares))
