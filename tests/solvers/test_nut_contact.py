"""The nut contact (``nut.screw_contact``): rigid, centre, distributed, on every path.

The layout itself is checked against the docs in tests/model/test_layout_spec.py; here the paths that
read it (hand-derived, URDF/Pinocchio, the fast path, the FE) and the issue's "done when": the
default ``bs-pin modes`` with the centre contact agrees with an independent FE of the same
idealisation (the screw a beam through the nut, the nut spring at its centre) within 2 % on
the first eight modes over the stroke.
"""

from __future__ import annotations

import dataclasses
import json
from importlib import resources

import numpy as np
import pytest

from bs_pin.cli.main import main
from bs_pin.engines import fe
from bs_pin.model.layout import build_layout
from bs_pin.model.machine import SUPPORTS, Machine
from bs_pin.solvers.analysis import analyse
from bs_pin.solvers.sweep import sweep

REFERENCE_TOML = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8")
SEGMENTS = 33
DONE_WHEN = 0.02  # the criterion; measured 0.59 % worst of the first eight (below)


def with_contact(machine: Machine, contact: str) -> Machine:
    return dataclasses.replace(machine, nut=dataclasses.replace(machine.nut, screw_contact=contact))


@pytest.mark.parametrize("contact", ["centre", "distributed"])
def test_both_paths_and_the_fast_path_agree_on_every_contact(machine: Machine, contact: str) -> None:
    """Hand-derived vs URDF/Pinocchio (the URDF writer reads the layout generically) vs the fast
    path, with the nut spring(s) on the screw bodies the layout names: to round-off (measured
    ~5e-12)."""
    m = with_contact(machine, contact)
    strokes = [0.3, 0.75, 1.2]
    fast = sweep(m, strokes, "fixed-floating", None, 13).frequencies_hz
    for i, s in enumerate(strokes):
        layout = build_layout(m, s, "fixed-floating", None, 13)
        lumped, multibody = analyse(layout, "lumped"), analyse(layout, "multibody")
        np.testing.assert_allclose(multibody.modes.frequencies_hz, lumped.modes.frequencies_hz, rtol=1e-9)
        np.testing.assert_allclose(fast[i], lumped.modes.frequencies_hz, rtol=1e-9)
        assert multibody.feed_mode_hz == pytest.approx(lumped.feed_mode_hz, rel=1e-9)


def test_the_contacts_differ_where_they_should(machine: Machine) -> None:
    """The centre contact is softer axially than the rigid block (the screw is flexible up to the
    nut centre); the distributed contact lies between them on the feed mode, and its tilt from the
    spread (2.4e5 N*m/rad, against the catalogue's 1e4) stiffens the screw's lateral modes."""
    feed, first = {}, {}
    for contact in ("rigid", "centre", "distributed"):
        result = analyse(build_layout(with_contact(machine, contact), 0.75, "fixed-fixed", None, SEGMENTS), "lumped")
        feed[contact], first[contact] = result.feed_mode_hz, result.modes.frequencies_hz[:3]
    assert feed["centre"] < feed["distributed"] < feed["rigid"]
    assert first["distributed"][1] > 1.1 * first["centre"][1]


@pytest.mark.slow
@pytest.mark.usefixtures("opensees")
@pytest.mark.parametrize("support, strokes", [("fixed-fixed", (0.2, 0.55, 0.9, 1.3)), ("fixed-floating", (0.2, 1.0))])
def test_done_when_centre_contact_modes_agree_with_fe(machine: Machine, tmp_path, capsys, support: str,
                                                       strokes) -> None:
    """The issue's criterion: the default ``bs-pin modes`` (``--segments auto``: N by convergence,
    on the banded path) with ``screw_contact = "centre"`` against the FE with the screw a beam through the nut
    and the lead nut at its centre node: the first eight frequencies within 2 % at each stroke
    (measured 0.59 % worst over these strokes)."""
    path = tmp_path / "centre.toml"
    path.write_text(REFERENCE_TOML.replace('model = "lead"', 'model = "lead"\nscrew_contact = "centre"'))
    m = with_contact(machine, "centre")
    worst = 0.0
    for s in strokes:
        assert main(["modes", "--machine", str(path), "--stroke", str(s), "--support", support,
                     "--count", "8", "--json"]) == 0
        data = json.loads(capsys.readouterr().out)
        assert data["refinement"]["converged"] and data["path"] == "banded"
        cli = np.array(data["frequencies_hz"][:8])
        result = fe.fe_modes(build_layout(m, s, support, None, data["segments"]), m.screw, n_modes=12)
        assert result.nut_model == "lead"
        error = np.abs(cli / result.frequencies_hz[:8] - 1.0)
        worst = max(worst, float(error.max()))
        assert error.max() < DONE_WHEN, (s, error)
    assert worst < 0.015  # above the measured 0.59 %: a regression shows before 2 %


@pytest.mark.slow
@pytest.mark.usefixtures("opensees")
def test_distributed_contact_agrees_with_its_fe(machine: Machine) -> None:
    """The distributed contact in the FE (5 lead nut springs at beam nodes, no tilt spring) and
    on the refined screw: the first eight frequencies within 2 % (measured 0.31 %)."""
    m = with_contact(machine, "distributed")
    for support in SUPPORTS:
        for s in (0.3, 1.1):
            layout = build_layout(m, s, support, None, SEGMENTS)
            lumped = analyse(layout, "lumped").modes.frequencies_hz[:8]
            result = fe.fe_modes(layout, m.screw, n_modes=12)
            assert np.abs(lumped / result.frequencies_hz[:8] - 1.0).max() < DONE_WHEN
