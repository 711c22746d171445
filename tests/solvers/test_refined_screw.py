"""The refinable screw (rigid finite elements): exact where it must be, convergent elsewhere."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bs_pin.cli.main import main
from bs_pin.errors import ConfigError
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import Machine
from bs_pin.model.urdf import layout_to_urdf, read_springs
from bs_pin.solvers.analysis import analyse
from bs_pin.studies.crosscheck import TOLERANCE, compare_layout

from ..test_physics import NETWORK, axial_only, series


@pytest.mark.parametrize("segments", [4, 7, 20])
def test_screw_mass_and_length_are_conserved(machine: Machine, segments: int) -> None:
    layout = build_layout(machine, 0.63, "fixed-fixed", segments=segments)
    screws = [b for b in layout.bodies if b.kind == "screw"]
    assert len(screws) == segments
    lengths = [b.parts[0].dims[1] for b in screws]
    assert sum(lengths) == pytest.approx(machine.screw.span, rel=1e-14)
    area = math.pi * machine.screw.diameter**2 / 4
    assert sum(b.mass for b in screws) == pytest.approx(machine.screw.density * area * machine.screw.span)
    # bodies tile the screw without gaps, in order
    ends = [(b.parts[0].centre_world[0] - b.parts[0].dims[1] / 2, b.parts[0].centre_world[0] + b.parts[0].dims[1] / 2)
            for b in screws]
    assert all(a[1] == pytest.approx(b[0]) for a, b in zip(ends, ends[1:]))


@pytest.mark.parametrize("segments", [5, 12])
@pytest.mark.parametrize("support", ["fixed-fixed", "fixed-floating"])
def test_refined_axial_stiffness_is_exact(machine: Machine, segments: int, support: str) -> None:
    """Springs EA/D in series over n steps are exactly EA/l: the network formula holds for every N."""
    m = axial_only(machine)
    stroke = 0.8
    ea = m.screw.youngs_modulus * math.pi * m.screw.diameter**2 / 4
    l1, l2 = stroke - m.nut.length / 2, m.screw.span - stroke - m.nut.length / 2
    right = series(ea / l2, m.bearing.axial) if support == "fixed-fixed" else 0.0
    expected = series(m.nut.axial, series(ea / l1, m.bearing.axial) + right)
    got = analyse(build_layout(m, stroke, support, segments=segments)).static_axial_stiffness_n_per_m
    assert got == pytest.approx(expected, rel=NETWORK)  # measured 1.2e-9


@pytest.mark.parametrize("segments", [4, 9, 16])
def test_two_paths_agree_on_refined_screws(machine: Machine, segments: int) -> None:
    layout = build_layout(machine, 1.1, "fixed-floating", Workpiece(40.0, (0.1, -0.1), 0.15), segments)
    assert compare_layout(layout).worst <= TOLERANCE


def test_lateral_screw_modes_converge(machine: Machine) -> None:
    """The lowest bending mode converges as O(1/N^2) (rigid elements): each doubling of N cuts
    the step by 4 (measured ratios 0.243 and 0.248), and at N = 65 the step is 1.1e-3 relative."""
    f = [analyse(build_layout(machine, 0.9, "fixed-fixed", segments=n), "lumped").modes.frequencies_hz[0]
         for n in (9, 17, 33, 65)]
    steps = np.abs(np.diff(f))
    assert 0.2 < steps[1] / steps[0] < 0.3 and 0.2 < steps[2] / steps[1] < 0.3
    assert steps[-1] / f[-1] < 2e-3


def test_paper_model_is_the_default_and_unchanged(machine: Machine) -> None:
    assert build_layout(machine, 0.9) == build_layout(machine, 0.9, segments=3)
    names = [b.name for b in build_layout(machine, 0.9).bodies]
    assert names == ["screw_left", "screw_nut", "screw_right", "table"]


@pytest.mark.parametrize("bad", [2, 0, -5, 1001, 3.5, True])
def test_bad_segment_counts_are_refused(machine: Machine, bad) -> None:
    with pytest.raises(ConfigError, match=r"segments = .*must be an integer in \[3, 1000\]"):
        build_layout(machine, 0.9, segments=bad)


def test_urdf_command_takes_segments(tmp_path, machine: Machine) -> None:
    out = tmp_path / "refined.urdf"
    assert main(["urdf", "--stroke", "0.9", "--segments", "8", "-o", str(out)]) == 0
    springs = read_springs(out.read_text())
    assert out.read_text() == layout_to_urdf(build_layout(machine, 0.9, segments=8))
    assert sum(b.kind == "segment" for b in springs.bushings) == 7
    assert main(["urdf", "--stroke", "0.9", "--segments", "2", "-o", str(out)]) == 2
