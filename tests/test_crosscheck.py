"""The two paths give one answer: on the reference machine and on random valid machines."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings

from bs_pin.analysis import analyse_system, build_system
from bs_pin.cli.main import main
from bs_pin.layout import build_layout
from bs_pin.machine import Machine
from bs_pin.studies.crosscheck import (
    TOLERANCE,
    compare_layout,
    crosscheck,
    relative_difference,
)

from .conftest import configurations


def test_reference_machine_agrees_everywhere(machine: Machine) -> None:
    rows = crosscheck(machine, points=5)
    assert len(rows) == 5 * 2 * 3
    assert max(r.worst for r in rows) <= TOLERANCE


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(configurations())
def test_random_machines_agree(config) -> None:
    m, stroke, support, workpiece = config
    layout = build_layout(m, stroke, support, workpiece)
    comparison = compare_layout(layout)
    assert comparison.worst <= TOLERANCE, comparison
    result = analyse_system(build_system(layout, "multibody"))
    f = result.modes.frequencies_hz
    assert np.all(np.isfinite(f)) and np.all(f >= 0) and np.all(np.diff(f) >= 0)
    assert result.static_stiffness_n_per_m > 0


def test_comparison_detects_a_difference(machine: Machine) -> None:
    """The check can fail: a 1e-6 change in one stiffness entry is seen."""
    layout = build_layout(machine, 0.9, "fixed-fixed")
    k = build_system(layout, "lumped").stiffness
    k2 = k.copy()
    k2[0, 0] *= 1 + 1e-6
    assert relative_difference(k2, k) > TOLERANCE


def test_crosscheck_command_passes_and_prints_a_table(capsys) -> None:
    assert main(["crosscheck", "--points", "3"]) == 0
    out = capsys.readouterr().out
    assert "PASS" in out and "fixed-floating" in out and "15.6 kg" in out


def test_crosscheck_command_fails_on_a_too_tight_tolerance(capsys) -> None:
    assert main(["crosscheck", "--points", "2", "--tolerance", "0"]) == 1
    assert "FAIL" in capsys.readouterr().out
