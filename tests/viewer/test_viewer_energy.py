"""The viewer's strain-energy shares against the springs' energies computed here, not by the
function that made them (``modal.spring_energies``): each spring's 1/2 delta^T diag(k) delta,
delta from docs/model.md's point motion (tests/springs.py), in the viewer's own mode shape.

The colours are checked here against the scale's stops, interpolated independently, and the zero
colour below the threshold; tests/viewer/test_viewer_colours.py judges how they look.
"""

from __future__ import annotations

import numpy as np
import pytest

from bs_pin import viewer
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import Machine
from bs_pin.viewer import shapes

from .. import springs

CASES = [(0.9, "fixed-fixed", None, 3), (0.5, "fixed-floating", Workpiece(40.0, (0.2, -0.1), 0.15), 3),
         (1.2, "fixed-fixed", None, 8)]


def scale_colour(share: float, top: float) -> np.ndarray:
    """The zero colour below the threshold, else the piecewise-linear colour between the scale's
    stops (evenly spaced from 0 to the largest share)."""
    if share < shapes.ZERO_SHARE:
        return np.array(shapes.ZERO_RGB)
    stops = np.array([s for s, _ in shapes.SCALE_STOPS])
    colours = np.array([c for _, c in shapes.SCALE_STOPS])
    x = min(max(share / top, 0.0), 1.0)
    return np.array([np.interp(x, stops, colours[:, i]) for i in range(3)])


@pytest.mark.parametrize("stroke, support, workpiece, segments", CASES)
def test_each_share_is_the_springs_own_strain_energy(machine: Machine, stroke: float, support: str,
                                                      workpiece: Workpiece | None, segments: int) -> None:
    layout = build_layout(machine, stroke, support, workpiece, segments)
    vm = viewer.build_view_model(layout)
    labels = vm.analysis.system.labels
    for j in range(6):
        view = viewer.mode_view(vm, j)
        expected = springs.strain_energies(layout, labels, view.shape)
        total = sum(expected.values())
        omega = 2 * np.pi * view.frequency_hz
        assert total == pytest.approx(0.5 * omega**2, rel=1e-9)  # 1/2 phi^T K phi with phi^T M phi = 1
        assert [s.name for s in view.shares] == [b.name for b in layout.bushings]
        top = max(expected.values()) / total
        for s in view.shares:
            assert s.energy == pytest.approx(expected[s.name], rel=1e-9, abs=1e-12 * total), (j, s.name)
            assert s.share == pytest.approx(expected[s.name] / total, abs=1e-12), (j, s.name)
            np.testing.assert_allclose(s.rgb, scale_colour(expected[s.name] / total, top), atol=1e-12)
        assert view.scale_max == pytest.approx(top, rel=1e-12)


def test_the_feed_mode_loads_the_axial_path_and_a_bending_mode_does_not(machine: Machine) -> None:
    """Physics of the shares: the feed mode stretches the nut, the screw and the bearings; the
    lowest mode (a lateral screw mode) stores almost nothing in the axial rows."""
    layout = build_layout(machine, 0.9, "fixed-fixed")
    vm = viewer.build_view_model(layout)
    labels = vm.analysis.system.labels
    feed = viewer.mode_view(vm, vm.analysis.feed_mode)
    by_name = {s.name: s.share for s in feed.shares}
    assert by_name["nut"] + by_name["segment_1"] + by_name["segment_2"] + by_name["bearing_1"] + by_name["bearing_2"] > 0.8
    low = viewer.mode_view(vm, 0)
    assert low.kind.startswith("lateral")
    axial = sum(0.5 * s.stiffness[0] * (springs.deflection(layout, labels, s)[0] @ low.shape) ** 2
                for s in layout.bushings)
    assert axial < 1e-3 * sum(s.energy for s in low.shares)
