"""The two paths give one answer: on the reference machine and on random valid machines."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

from bs_pin.solvers.analysis import analyse_system, build_system
from bs_pin.cli.main import main
from bs_pin.model.layout import build_layout
from bs_pin.model.machine import Machine
from bs_pin.studies.crosscheck import (
    TOLERANCE,
    compare_layout,
    crosscheck,
    frequency_difference,
    relative_difference,
)

from ..conftest import any_configuration, fuzz


def test_reference_machine_agrees_everywhere(machine: Machine) -> None:
    rows = crosscheck(machine, points=5)
    assert len(rows) == 5 * 2 * 3
    assert max(r.worst for r in rows) <= TOLERANCE


@pytest.mark.slow
@fuzz(300)
@given(any_configuration(max_segments=3))
def test_random_machines_agree(config) -> None:
    """Every field of the machine varies (conftest.machines); refined screws: test_properties.py."""
    m, stroke, support, workpiece, segments = config
    layout = build_layout(m, stroke, support, workpiece, segments)
    comparison = compare_layout(layout)
    assert comparison.worst <= TOLERANCE, comparison
    result = analyse_system(build_system(layout, "multibody"))
    f = result.modes.frequencies_hz
    assert np.all(np.isfinite(f)) and np.all(f >= 0) and np.all(np.diff(f) >= 0)
    assert result.static_axial_stiffness_n_per_m > 0


def test_comparison_detects_a_difference(machine: Machine) -> None:
    """The check can fail: a 1e-6 change in one stiffness entry is seen."""
    layout = build_layout(machine, 0.9, "fixed-fixed")
    k = build_system(layout, "lumped").stiffness
    k2 = k.copy()
    k2[0, 0] *= 1 + 1e-6
    assert relative_difference(k2, k) > TOLERANCE


def test_frequencies_compare_relative_to_themselves_down_to_the_round_off_floor() -> None:
    """A 1e-6 change of the lowest of two modes 100 times apart is seen in full; a change of
    10 eps lambda_max in a mode 1e4 times below the largest (a spread of 1e8: the round-off a
    correct eigensolver may leave there, 1.1e-7 relative) is not a difference between the models."""
    assert frequency_difference(np.array([1.0 + 1e-6, 100.0]), np.array([1.0, 100.0])) == \
        pytest.approx(1e-6, rel=1e-3)
    f_max = 1e4
    low = np.sqrt(1.0 + 10 * np.finfo(float).eps * f_max**2)
    assert frequency_difference(np.array([low, f_max]), np.array([1.0, f_max])) < TOLERANCE
    assert frequency_difference(np.array([0.0, 5.0]), np.array([0.0, 5.0])) == 0.0


def test_crosscheck_command_passes_and_prints_a_table(capsys) -> None:
    assert main(["crosscheck", "--points", "3"]) == 0
    out = capsys.readouterr().out
    assert "PASS" in out and "fixed-floating" in out and "15.6 kg" in out


def test_crosscheck_command_fails_on_a_too_tight_tolerance(capsys) -> None:
    assert main(["crosscheck", "--points", "2", "--tolerance", "0"]) == 1
    assert "FAIL" in capsys.readouterr().out
