"""The viewer of a refined screw: no Pinocchio Data (~66 nv^3 bytes), the banded path's modes,
the closed-form motion held to Pinocchio's own kinematics, and N = 200 in well under 2 GB."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from bs_pin import viewer
from bs_pin.engines.multibody import load_multibody, relative_jacobians
from bs_pin.model.layout import COMPONENTS, Workpiece, build_layout
from bs_pin.model.machine import reference_machine
from bs_pin.modal import energy_shares, spring_energies
from bs_pin.solvers.analysis import analyse_banded
from bs_pin.viewer import scene, shapes


@pytest.fixture(scope="module")
def refined():
    """A refined screw small enough for Pinocchio's Data: the independent reference."""
    layout = build_layout(reference_machine(), 0.7, "fixed-floating", Workpiece(30.0, (0.1, -0.05), 0.15), 8)
    return layout, viewer.build_view_model(layout), load_multibody(viewer.build_view_model(layout).urdf_text)


def _in_pinocchio_order(vm, mb, shape: np.ndarray) -> np.ndarray:
    index = {label: i for i, label in enumerate(vm.analysis.system.labels)}
    return np.array([shape[index[label]] for label in mb.dof_labels])


def test_a_refined_screw_shows_the_modes_bs_pin_modes_reports(refined) -> None:
    layout, vm, _ = refined
    banded = analyse_banded(layout)
    np.testing.assert_array_equal(vm.analysis.modes.frequencies_hz, banded.modes.frequencies_hz)
    assert vm.analysis.feed_mode == banded.feed_mode


def test_the_drawn_motion_is_pinocchios_integrate_and_forward_kinematics(refined) -> None:
    """Every visual and every spring end where Pinocchio puts it for q = integrate(q0, a s phi)."""
    layout, vm, mb = refined
    view = viewer.mode_view(vm, vm.analysis.feed_mode)
    index = shapes.label_index(vm.analysis.system.labels)
    data, gdata = mb.model.createData(), pin.GeometryData(vm.visual_model)
    phi = _in_pinocchio_order(vm, mb, view.shape)
    for s in (1.0, -0.6, 0.3):
        poses = scene.body_poses(vm, index, view.shape, view.amplitude, s)
        q = pin.integrate(mb.model, mb.q0, view.amplitude * s * phi)
        pin.forwardKinematics(mb.model, data, q)
        pin.updateFramePlacements(mb.model, data)
        pin.updateGeometryPlacements(mb.model, data, vm.visual_model, gdata)
        for gid, obj in enumerate(vm.visual_model.geometryObjects):
            np.testing.assert_allclose((poses[obj.parentJoint] * obj.placement).homogeneous, gdata.oMg[gid].homogeneous,
                                       atol=1e-12)
        ends = scene._spring_positions(vm, poses, {b.name: np.zeros(3) for b in layout.bushings})
        for b, frames in zip(mb.springs.bushings, mb.bushing_frames):
            points = [np.asarray(b.point_world) if f is None else data.oMf[f].translation for f in frames]
            np.testing.assert_allclose(ends[b.name], (points[0] + points[1]) / 2.0, atol=1e-12)


def test_the_spring_shares_are_pinocchios(refined) -> None:
    """The strain-energy shares from the sweep plan's rigid transfers equal those from
    Pinocchio's frame Jacobians, mode by mode."""
    _, vm, mb = refined
    rows = relative_jacobians(mb)
    stiffness = [b.stiffness for b in mb.springs.bushings]
    for j in range(len(vm.analysis.modes.frequencies_hz)):
        view = viewer.mode_view(vm, j)
        expected = energy_shares(spring_energies(rows, stiffness, _in_pinocchio_order(vm, mb, view.shape)))
        np.testing.assert_allclose([s.share for s in view.shares], expected, atol=1e-9)


def test_the_view_model_builds_no_pinocchio_data(monkeypatch) -> None:
    """A Data of a refined screw is what ruled the viewer out beyond ~64 bodies: none is made."""
    made = []
    real = pin.Model.createData

    def counting(model):
        made.append(model.nv)
        return real(model)

    monkeypatch.setattr(pin.Model, "createData", counting)
    vm = viewer.build_view_model(build_layout(reference_machine(), 0.9, segments=40))
    view = viewer.mode_view(vm, vm.analysis.feed_mode)
    scene.mode_animation(vm, view, {obj.name: f"bs_pin/visuals/{obj.name}" for obj in vm.visual_model.geometryObjects})
    assert made == []
    assert {c for _, c in vm.analysis.system.labels} == set(COMPONENTS)


@pytest.mark.slow
def test_a_page_of_two_hundred_segments_in_well_under_two_gigabytes(tmp_path) -> None:
    """`bs-pin view --segments 200 --html F`: the page, its peak memory (the child's VmHWM)
    measured at ~0.22 GB; the test holds 2 GB."""
    page = tmp_path / "v.html"
    # the command in a fresh interpreter that reports its own peak, VmHWM (getrusage's maxrss would
    # keep the forking test worker's resident set across the exec: ~2 GB measured under xdist)
    code = ("import re, sys; from bs_pin.cli.main import main; rc = main(sys.argv[1:]); "
            "print('peak_kb', re.search(r'VmHWM:\\s+(\\d+)', open('/proc/self/status').read()).group(1)); "
            "sys.exit(rc)")
    done = subprocess.run([sys.executable, "-c", code, "view", "--stroke", "0.9", "--segments", "200",
                           "--html", str(page), "--no-browser"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    peak_kb = int(done.stdout.split("peak_kb ")[1].split()[0])
    assert peak_kb < 2 * 2**20, f"{peak_kb / 2**20:.2f} GB"
    text = page.read_text(encoding="utf-8")
    assert "feed mode" in done.stdout and "segment_right_99" in text and page.stat().st_size > 1e6
