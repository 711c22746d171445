"""docs/model.md findings 1-3 on the reference machine, decided by the code's own rules."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bs_pin.model.machine import Machine
from bs_pin.studies.findings import (
    everywhere_greater,
    has_interior_minimum,
    strictly_decreasing,
)
from bs_pin.studies.paper import stroke_sweep


@pytest.fixture(scope="module")
def sweeps(machine: Machine):
    return {s: stroke_sweep(machine, s) for s in ("fixed-fixed", "fixed-floating")}


def test_fixed_fixed_is_u_shaped(sweeps) -> None:
    ff = sweeps["fixed-fixed"]
    assert has_interior_minimum(ff.static_axial_stiffness_n_per_m)
    assert has_interior_minimum(ff.feed_mode_hz)
    # the minimum lies near mid-span
    i = int(np.argmin(ff.static_axial_stiffness_n_per_m))
    assert 0.5 < ff.strokes_m[i] < 1.0


def test_fixed_floating_falls_monotonically(sweeps) -> None:
    fl = sweeps["fixed-floating"]
    assert strictly_decreasing(fl.static_axial_stiffness_n_per_m)
    assert strictly_decreasing(fl.feed_mode_hz)


def test_fixed_fixed_is_stiffer_everywhere(sweeps) -> None:
    ff, fl = sweeps["fixed-fixed"], sweeps["fixed-floating"]
    assert everywhere_greater(ff.static_axial_stiffness_n_per_m, fl.static_axial_stiffness_n_per_m)
    assert everywhere_greater(ff.feed_mode_hz, fl.feed_mode_hz)


def test_rules_can_say_no(machine: Machine) -> None:
    """A fixed-fixed machine with a very soft bearing 1 loses its interior minimum: the rule sees it."""
    soft = dataclasses.replace(machine, bearing=dataclasses.replace(machine.bearing, axial=1e6))
    ff = stroke_sweep(soft, "fixed-fixed", np.linspace(0.2, 1.3, 12))
    assert not has_interior_minimum(ff.static_axial_stiffness_n_per_m)
    assert not strictly_decreasing(np.array([3.0, 2.0, 2.0]))
    assert has_interior_minimum(np.array([3.0, 1.0, 2.0])) and not has_interior_minimum(np.array([1.0, 2.0, 3.0]))
