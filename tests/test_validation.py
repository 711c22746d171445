"""Three-way validation: the paper's lumped model, the refined multibody screw and the FE model."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("openseespy.opensees", reason="OpenSeesPy is not installed (make test installs it)")

from bs_pin.cli.main import main  # noqa: E402
from bs_pin.machine import Machine  # noqa: E402
from bs_pin.studies.validation import (  # noqa: E402
    FEED_CRITERION,
    REFINED_CRITERION,
    diagonal_nut_machine,
    pair_modes,
    validate,
    validation_json,
)


@pytest.fixture(scope="module")
def result(machine: Machine):
    return validate(machine, np.array([0.3, 0.75, 1.2]))


def test_feed_mode_meets_the_paper_criterion_and_refined_modes_meet_two_percent(result) -> None:
    assert result.max_feed_error_lumped_vs_fe < FEED_CRITERION
    assert result.max_error_refined_vs_fe_first10 < REFINED_CRITERION
    assert len(result.rows) == 3 * 2 * 2


def test_three_block_lateral_modes_are_reported_as_far_off(result) -> None:
    """The paper's model is not a beam: its lateral screw modes are far from FE, and that shows."""
    assert result.max_error_lumped_vs_fe_first10 > 0.5
    assert min(r.lumped_mac.min() for r in result.rows) < 0.5


def test_refinement_was_chosen_by_convergence(result) -> None:
    ns = [n for n, _ in result.convergence]
    assert ns[-1] == result.segments and ns == sorted(ns)
    last, before = result.convergence[-1][1], result.convergence[-2][1]
    assert np.max(np.abs(last / before - 1)) < 1e-2


def test_mac_pairing_is_one_to_one_and_finds_a_permutation() -> None:
    rng = np.random.default_rng(3)
    shapes = np.linalg.qr(rng.normal(size=(12, 12)))[0]
    order = rng.permutation(12)
    index, mac = pair_modes(shapes, shapes[:, order], 6)
    np.testing.assert_array_equal(order[index], np.arange(6))
    np.testing.assert_allclose(mac, 1.0)


def test_validation_uses_the_diagonal_nut_and_says_so(machine: Machine, result) -> None:
    assert diagonal_nut_machine(machine).nut.model == "diagonal"
    data = validation_json(result)
    assert "diagonal" in data["nut_model"] and data["feed_holds"] and data["refined_holds"]
    assert {"rows", "max_feed_error_lumped_vs_fe", "max_error_refined_vs_fe_first10"} <= set(data)


def test_validate_command_json_is_alone_on_stdout(capsys, tmp_path) -> None:
    png = tmp_path / "conv.png"
    assert main(["validate", "--points", "3", "--json", "--png", str(png)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["max_feed_error_lumped_vs_fe"] < FEED_CRITERION and png.stat().st_size > 1000
