"""Three-way validation: the paper's lumped model, the refined multibody screw and the FE model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bs_pin.solvers.analysis import AUTO_TOL, analyse
from bs_pin.model.layout import build_layout
from bs_pin.model.machine import Machine
from bs_pin.studies.validation import (
    COMPARED_MODES,
    FEED_CRITERION,
    REFINED_CRITERION,
    diagonal_nut_machine,
    pair_modes,
    validate_all,
    validation_json,
)

# Every test needs OpenSees: without it each one skips saying why (and fails under CI).
pytestmark = pytest.mark.usefixtures("opensees")


@pytest.fixture(scope="module")
def everything(machine: Machine, opensees):
    return validate_all(machine, np.array([0.3, 0.75, 1.2]))


@pytest.fixture(scope="module")
def result(everything):
    """The diagonal nut's validation (the secondary one), as it was before the lead nut's FE."""
    return everything.diagonal


@pytest.mark.slow
def test_feed_mode_meets_the_paper_criterion_and_refined_modes_meet_two_percent(result) -> None:
    """The paper's criteria (FEED_CRITERION 10 %, REFINED_CRITERION 2 %) are the findings; the
    regression bounds sit a few times above the measured errors: feed mode 0.37 %, refined
    model's first ten modes 0.97 %."""
    assert result.nut_model == "diagonal"
    assert result.max_feed_error_lumped_vs_fe < FEED_CRITERION
    assert result.max_feed_error_lumped_vs_fe < 0.015
    assert result.max_error_refined_vs_fe_first10 < REFINED_CRITERION
    assert len(result.rows) == 3 * 2 * 2


def test_the_lead_nut_is_the_primary_validation(machine: Machine, everything) -> None:
    """The studies' nut (lead) against the lead FE: feed mode within 1.5 % (measured 0.73 % at
    these strokes, 0.93 % at s = 1.3 m), the refined screw's first ten modes within 2 % (measured
    0.97 %); finding 7 is decided by it, and the JSON's top level is it."""
    lead = everything.lead
    assert lead.nut_model == "lead" == machine.nut.model and everything.primary is lead
    assert lead.max_feed_error_lumped_vs_fe < 0.015
    assert lead.max_error_refined_vs_fe_first10 < REFINED_CRITERION
    assert everything.max_feed_error_lumped_vs_fe == lead.max_feed_error_lumped_vs_fe
    assert lead.rows[0].fe_feed_hz != everything.diagonal.rows[0].fe_feed_hz  # another model
    data = validation_json(everything)
    assert data["nut_model"].startswith("lead") and data["diagonal"]["nut_model"].startswith("diagonal")
    assert data["max_feed_error_lumped_vs_fe"] == lead.max_feed_error_lumped_vs_fe
    assert [r["feed_hz"]["fe"] for r in data["rows"]] == [r.fe_feed_hz for r in lead.rows]


def test_the_convergence_plot_uses_the_tables_fe_numbers(everything) -> None:
    """The convergence plot's FE reference is the FE of its table's row at the middle stroke
    (fixed-fixed, no workpiece), for each nut model."""
    for v in (everything.lead, everything.diagonal):
        row = next(r for r in v.rows if r.stroke_m == 0.75 and r.support == "fixed-fixed" and r.workpiece_kg == 0)
        np.testing.assert_array_equal(v.fe_reference_hz, row.fe_hz)
    assert validation_json(everything)["convergence_fe_hz"] == everything.lead.fe_reference_hz.tolist()


def test_the_convergence_plot_marks_the_chosen_n(everything) -> None:
    """The plot's points are the N tried (8 ... 2N) and a line at the N chosen, named with its rule."""
    from bs_pin.report.plots import convergence_figure

    v = everything.lead
    ax = convergence_figure(v.convergence, v.fe_reference_hz, v.lumped_reference_hz, REFINED_CRITERION,
                            v.segments).axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    worst = lines["refined multibody: worst of the first ten"]
    assert list(worst.get_xdata()) == [n for n, _ in v.convergence]
    chosen = lines[f"chosen N = {v.segments} (--segments auto: < 0.5 % from N to 2N)"]
    assert list(chosen.get_xdata()) == [v.segments, v.segments]


def test_the_nut_contact_spread_is_reported(everything) -> None:
    """The three contacts on the refined screw and in the FE: the feed mode moves by a few per
    cent (measured up to 3.7 %), the first lateral mode by more (measured up to 25.6 %: the
    distributed contact's tilt from the spread); centre and distributed agree with their FE
    within 0.1 % on the feed mode (the same idealisation, measured < 0.01 %)."""
    c = everything.contacts
    assert c.segments == everything.lead.segments and len(c.rows) == 3 * 2
    assert 0.005 < c.max_feed_spread < 0.08
    assert 0.05 < c.max_lateral_spread < 0.5
    for r in c.rows:
        assert r.feed_hz["centre"] < r.feed_hz["rigid"]
        for contact in ("centre", "distributed"):
            assert r.fe_feed_hz[contact] == pytest.approx(r.feed_hz[contact], rel=1e-3)
    data = validation_json(everything)["screw_contact"]
    assert data["choices"] == ["rigid", "centre", "distributed"]
    assert data["max_feed_spread"] == c.max_feed_spread and len(data["rows"]) == 6


def test_three_block_lateral_modes_are_reported_as_far_off(result) -> None:
    """The paper's model is not a beam: its lateral screw modes are far from FE, and that shows."""
    assert result.max_error_lumped_vs_fe_first10 > 0.5
    assert min(r.lumped_mac.min() for r in result.rows) < 0.5


@pytest.mark.slow
def test_refinement_was_chosen_by_convergence(machine: Machine, result) -> None:
    """The history is what the refined screw gives at each N (recomputed here on the lumped path,
    not the banded one that made it), the chosen N is the first whose step to 2N falls below the
    tolerance (the rule of ``--segments auto``: one rule in the package), and the chosen model is
    converged: within 0.5 % of a model four times finer (N = 128; measured 0.32 % for N = 32)."""
    m = diagonal_nut_machine(machine)
    mid = 0.75  # the middle of the fixture's strokes, where validate() runs the convergence

    def first_ten(n: int) -> np.ndarray:
        return analyse(build_layout(m, mid, "fixed-fixed", segments=n), "lumped").modes.frequencies_hz[:COMPARED_MODES]

    ns = [n for n, _ in result.convergence]
    assert ns[-2] == result.segments and ns[-1] == 2 * result.segments and ns == sorted(ns) and ns[0] == 8
    for n, f in result.convergence:
        np.testing.assert_allclose(f, first_ten(n), rtol=1e-9)
    steps = [np.max(np.abs(b / a - 1)) for (_, a), (_, b) in zip(result.convergence, result.convergence[1:])]
    assert steps[-1] < AUTO_TOL and all(step >= AUTO_TOL for step in steps[:-1])
    assert np.max(np.abs(result.convergence[-2][1] / first_ten(4 * result.segments) - 1)) < AUTO_TOL
    assert result.segments_rule.startswith(f"auto: N = {result.segments}, ")


def test_mac_pairing_is_one_to_one_and_finds_a_permutation() -> None:
    rng = np.random.default_rng(3)
    shapes = np.linalg.qr(rng.normal(size=(12, 12)))[0]
    order = rng.permutation(12)
    index, mac = pair_modes(shapes, shapes[:, order], 6)
    np.testing.assert_array_equal(order[index], np.arange(6))
    np.testing.assert_allclose(mac, 1.0)


def test_nearly_repeated_modes_are_paired_as_a_subspace() -> None:
    """Three reference modes within 0.02 % of each other, their shapes mixed by a rotation (as the
    FE mixes the lateral pair with the axial mode at s = 0.75 m, diagonal nut, N = 32), and a far
    mode that resembles one of the mixtures (MAC 0.81): one-to-one MAC pairs that mixture with
    the far mode; the cluster is paired with the three modes in its span, in frequency order."""
    rng = np.random.default_rng(5)
    q = np.linalg.qr(rng.normal(size=(12, 12)))[0]
    rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    reference = np.column_stack([q[:, :3] @ rotation, q[:, 3:6]])
    reference_hz = np.array([100.0, 100.01, 100.02, 200.0, 300.0, 400.0])
    decoy = 0.9 * reference[:, 2] + np.sqrt(1 - 0.81) * q[:, 8]
    other = np.column_stack([q[:, [1, 0, 2]], q[:, 3:6], decoy])
    other_hz = np.array([100.2, 100.1, 100.3, 201.0, 302.0, 404.0, 2858.0])
    plain, plain_mac = pair_modes(reference, other, 6)
    assert plain[2] == 6 and plain_mac[2] > 0.8  # the failure the clusters prevent
    index, mac = pair_modes(reference, other, 6, reference_hz, other_hz)
    np.testing.assert_array_equal(index, [1, 0, 2, 3, 4, 5])
    np.testing.assert_allclose(mac, 1.0)


def test_the_secondary_validation_uses_the_diagonal_nut_and_says_so(machine: Machine, result) -> None:
    assert diagonal_nut_machine(machine).nut.model == "diagonal"
    data = validation_json(result)
    assert "diagonal" in data["nut_model"] and data["feed_holds"] and data["refined_holds"]
    assert {"rows", "max_feed_error_lumped_vs_fe", "max_error_refined_vs_fe_first10"} <= set(data)


EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples" / "machines").glob("*.toml"))


@pytest.mark.slow
@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_the_refined_screw_meets_two_percent_on_every_example_machine(path: Path) -> None:
    """The example axes give their screws' root and mass diameters apart (the reference machine
    does not): the FE beam then turns with the metal's inertia too, and the refined model's
    first ten modes meet the 2 % criterion (0.4-0.7 % measured; 6.5-8.8 % when the FE's
    torsional inertia was its root section's)."""
    from bs_pin.model.machine import load_machine
    from bs_pin.studies.validation import refined_analyses, validate_configuration

    machine = diagonal_nut_machine(load_machine(path))
    stroke = 0.5 * (machine.stroke.min + machine.stroke.max)
    support = "fixed-floating"  # every example can take it (one has a radial-only far bearing)
    refined = refined_analyses(machine, [stroke], support, None, 32)[0]
    row = validate_configuration(machine, stroke, support, None, refined)
    assert row.refined_errors.max() < REFINED_CRITERION and row.refined_mac.min() > 0.9
