"""The findings' rules on curves drawn by hand, where the answer and every number are known.

``decide_findings`` turns the studies into docs/model.md's seven findings. The report's tests run it
on computed studies (slow, and on the reference machine every finding holds); here each rule
is fed small curves that hold it, then curves that break it one condition at a time, and each
finding's statement and evidence are asserted word for word: the numbers in the evidence are
the curves' own (minimum, ends, margins, peak, spread), typed here from the curves.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bs_pin.studies.findings import (
    SIGNIFICANCE,
    decide_findings,
    everywhere_greater,
    has_interior_minimum,
    map_peak_on_nut_side,
    significance_text,
    strictly_decreasing,
)
from bs_pin.studies.paper import (
    MassSensitivity,
    MassSweep,
    PaperStudies,
    PositionStudy,
    StrokeSweep,
    SurfaceMap,
)

NUT = (0.02, 0.04)  # the nut's (x, y) offset from the table centre [m]
S = np.array([0.2, 0.5, 0.8, 1.1])
U = np.array([-0.1, 0.0, 0.1])
V = np.array([-0.05, 0.0, 0.05])
# f[i, j] at (U[j], V[i]): highest at v = +0.05 (the nut's side), u = 0 (nearest the nut's x)
MAP = np.array([[100.0, 101.0, 100.0],
                [101.0, 102.0, 101.0],
                [102.0, 104.0, 102.0]])


def stroke(support: str, k, f) -> StrokeSweep:
    return StrokeSweep(support, S, np.array(k, dtype=float), np.array(f, dtype=float),
                       np.zeros((len(S), 1)), [["feed"]] * len(S))


def studies(**change) -> PaperStudies:
    """Curves for which findings 1 to 6 hold; ``change`` replaces a field of PaperStudies."""
    fields = dict(
        stroke={"fixed-fixed": stroke("fixed-fixed", [3e8, 162_345_001, 2.5e8, 3.5e8], [300, 260, 250, 310]),
                "fixed-floating": stroke("fixed-floating", [200_050_001, 1.5e8, 1.2e8, 100_050_001], [280, 245, 230, 200])},
        mass={"fixed-fixed": MassSweep("fixed-fixed", 0.9, np.array([0.0, 50.0, 100.0]), np.array([300.0, 290.0, 280.0])),
              "fixed-floating": MassSweep("fixed-floating", 0.9, np.array([0.0, 50.0, 100.0]),
                                          np.array([250.0, 245.0, 240.0]))},
        position={"fixed-fixed": PositionStudy("fixed-fixed", 0.9, ((0, 0), (0.1, 0), (0, 0.1)), np.array([300.0, 303.0, 306.0])),
                  "fixed-floating": PositionStudy("fixed-floating", 0.9, ((0, 0), (0.1, 0)), np.array([250.0, 251.0]))},
        surface={"fixed-fixed": SurfaceMap("fixed-fixed", 0.9, U, V, MAP)},
        mass_sensitivity=MassSensitivity(np.array([50.0, 100.0]), np.array([-0.3, -0.4]), np.array([-0.1, -0.2]),
                                         -5.0, 1, 0.01),
    )
    fields.update(change)
    return PaperStudies(**fields)


def holds(findings) -> list:
    return [f["holds"] for f in findings]


# ------------------------------------------------------------------ the curve rules
@pytest.mark.parametrize("y, expected", [
    ([3, 1, 2], True), ([3.0, 2.0, 1.0, 4.0], True), ([4, 1, 2, 3], True),
    ([1, 2, 3], False),        # minimum at the start
    ([3, 2, 1], False),        # minimum at the end
    ([3, 1, 1, 2], False),     # flat after the minimum
    ([3, 3, 1, 2], False),     # flat before it
    ([3, 1, 2, 1.5, 4], False),  # rises, then falls again after the minimum
    ([3, 2, 2.5, 1, 4], False),  # falls, rises and falls again before it
    ([2, 1, 3, 4, 5], True),   # the minimum at the second point
    ([5, 4, 3, 1, 2], True),   # ... and at the last but one
])
def test_interior_minimum(y, expected) -> None:
    assert has_interior_minimum(y) is expected
    assert has_interior_minimum(np.array(y, dtype=float)) is expected


@pytest.mark.parametrize("y, expected", [
    ([3, 2, 1], True), ([1.0], True), ([3, 2, 2], False), ([3, 4, 1], False), ([1, 2], False),
])
def test_strictly_decreasing(y, expected) -> None:
    assert strictly_decreasing(y) is expected


def test_everywhere_greater_is_strict_at_every_point() -> None:
    assert everywhere_greater([2, 3, 4], [1, 2, 3]) is True
    assert everywhere_greater([2, 3, 4], [1, 3, 3]) is False  # equal at one point
    assert everywhere_greater([2, 1, 4], [1, 2, 3]) is False


# ------------------------------------------------------------------ finding 5's rule
EVIDENCE_5 = ("peak 104.000 Hz at (u, v) = (0.000, 0.050) m; nut at (0.02, 0.04) m from the table "
              "centre; min 100.000 Hz; mirror asymmetry max|f(u,v) - f(u,-v)|/f_max = 2.88e-02")


def test_the_map_rule_holds_on_an_off_centre_nut_map_and_says_where() -> None:
    assert map_peak_on_nut_side(U, V, MAP, NUT) == (True, EVIDENCE_5)


def test_the_map_rule_needs_the_peak_on_the_nut_side_in_y() -> None:
    assert map_peak_on_nut_side(U, V, MAP, (0.02, -0.04))[0] is False
    assert map_peak_on_nut_side(U, V, MAP, (0.02, 0.0))[0] is False  # a centred nut has no side
    assert map_peak_on_nut_side(U, -V, MAP, NUT)[0] is False  # the same map, v measured the other way


def test_the_map_rule_needs_the_peak_at_the_column_nearest_the_nut_x() -> None:
    assert map_peak_on_nut_side(U, V, MAP, (0.08, 0.04))[0] is False   # nearest column u = 0.1
    assert map_peak_on_nut_side(U, V, MAP, (-0.04, 0.04))[0] is True   # still nearest u = 0
    assert map_peak_on_nut_side(U, V, MAP, (-0.06, 0.04))[0] is False  # nearest u = -0.1
    # a column equal to the peak within round-off counts as the peak's
    tied = MAP.copy()
    tied[2, 2] = 104.0 * (1 - 1e-13)
    assert map_peak_on_nut_side(U, V, tied, (0.08, 0.04))[0] is True
    tied[2, 2] = 104.0 * (1 - 1e-12)  # the tolerance itself still counts
    assert map_peak_on_nut_side(U, V, tied, (0.08, 0.04))[0] is True
    tied[2, 2] = 104.0 * (1 - 1e-11)
    assert map_peak_on_nut_side(U, V, tied, (0.08, 0.04))[0] is False


def test_the_map_rule_needs_the_frequency_to_fall_away() -> None:
    flat = np.full((3, 3), 100.0)
    flat[2, 1] += 100.0 * 1e-7  # the peak in the right place, but 1e-7 relative above the rest
    assert map_peak_on_nut_side(U, V, flat, NUT)[0] is False
    flat[2, 1] = 100.0 * (1 + 2e-6)
    assert map_peak_on_nut_side(U, V, flat, NUT)[0] is True


def test_the_map_rule_needs_a_map_that_is_not_mirror_symmetric() -> None:
    symmetric = np.array([[102.0, 104.0, 102.0], [101.0, 102.0, 101.0], [102.0, 104.0, 102.0]])
    held, evidence = map_peak_on_nut_side(U, V, symmetric, NUT)
    assert held is False and evidence.endswith("= 0.00e+00")
    nearly = symmetric.copy()
    nearly[0, 1] -= 104.0 * 1e-10  # 1e-10 relative: below the 1e-9 of the rule
    assert map_peak_on_nut_side(U, V, nearly, NUT)[0] is False
    nearly[0, 1] = 104.0 * (1 - 1e-8)
    assert map_peak_on_nut_side(U, V, nearly, NUT)[0] is True


def test_a_grid_not_mirrored_about_the_axis_cannot_be_called_symmetric() -> None:
    v = np.array([-0.05, 0.0, 0.06])
    held, evidence = map_peak_on_nut_side(U, v, MAP, NUT)
    assert held is True and evidence.endswith("f_max = inf")


def test_the_rules_compare_numbers_even_in_unsigned_integers() -> None:
    """Curves read as unsigned integers (counts, a file's uint16 column) must not wrap round
    when differenced: 1 - 3 is -2, not 65534."""
    assert has_interior_minimum(np.array([3, 1, 2], dtype=np.uint16)) is True
    assert strictly_decreasing(np.array([3, 2, 1], dtype=np.uint16)) is True
    assert map_peak_on_nut_side(U, V, MAP.astype(np.uint16), NUT) == (True, EVIDENCE_5)


def test_a_nut_one_metre_off_centre_still_has_a_side() -> None:
    assert map_peak_on_nut_side(U, 25 * V, MAP, (0.02, 1.0))[0] is True
    assert map_peak_on_nut_side(U, 25 * V, MAP, (0.02, -1.0))[0] is False


def test_the_map_thresholds_are_strict() -> None:
    """The rule is relative, so maps near 1e6 and 1e9 put its thresholds exactly in binary: a
    range of exactly 1e-6 of the peak does not fall away, an asymmetry of exactly 1e-9 is
    symmetric."""
    range_at_threshold = 1e6 + (MAP - 104.0) / 4  # peak 1e6, min 1e6 - 1: (max - min) == 1e-6 max
    assert map_peak_on_nut_side(U, V, range_at_threshold, NUT)[0] is False
    assert map_peak_on_nut_side(U, V, 1e6 + (MAP - 104.0) / 2, NUT)[0] is True
    g = 1e9
    asymmetric_at_threshold = np.array([[g - 5, g - 1, g - 5], [g - 2000, g - 2000, g - 2000], [g - 5, g, g - 5]])
    held, evidence = map_peak_on_nut_side(U, V, asymmetric_at_threshold, NUT)
    assert held is False and evidence.endswith("= 1.00e-09")
    asymmetric_at_threshold[0, 1] -= 1
    assert map_peak_on_nut_side(U, V, asymmetric_at_threshold, NUT)[0] is True


# ------------------------------------------------------------------ significance
def test_significance_text() -> None:
    assert SIGNIFICANCE == 0.01
    assert significance_text(0.005) == "0.50 % (negligible: below the 1 % threshold of practical significance)"
    assert significance_text(-0.02) == "2.00 % (above the 1 % threshold of practical significance)"
    assert significance_text(0.01) == "1.00 % (above the 1 % threshold of practical significance)"
    assert significance_text(0.04, 0.05) == "4.00 % (negligible: below the 5 % threshold of practical significance)"
    assert significance_text(-0.009) == "0.90 % (negligible: below the 1 % threshold of practical significance)"


# ------------------------------------------------------------------ the seven findings
STATEMENTS = [
    "Fixed-fixed: static stiffness and feed-mode frequency first fall then rise along the stroke "
    "(interior minimum).",
    "Fixed-floating: both fall monotonically as the nut moves away from the motor.",
    "Fixed-fixed is stiffer and has the higher feed-mode frequency at every stroke position.",
    "The feed-mode frequency falls as the workpiece mass grows.",
    "Placement matters: the frequency is highest on the nut's side of the table and falls away from "
    "it; the map is not symmetric because the nut is off-centre.",
    "Fixed-fixed is more sensitive to workpiece mass (|H_a| > |H_b|, one-tailed paired t-test "
    "p < 0.05) and to position (L_a > L_b).",
    "The lumped model agrees with a finite-element model within 10 %.",
]
EVIDENCE = [
    "rule: interior minimum, falling before and rising after; stiffness min at s = 0.500 m of "
    "[0.200, 1.100] m, frequency min at s = 0.800 m of [0.200, 1.100] m",
    "rule: strictly decreasing over 4 strokes; stiffness 200.1 -> 100.1 N/um, frequency "
    "280.00 -> 200.00 Hz",
    "rule: greater at every stroke; smallest margins 12.35 N/um and 15.00 Hz",
    "rule: strictly decreasing over 0-100 kg for both supports; fixed-fixed: 300.00 -> 280.00 Hz, "
    "fixed-floating: 250.00 -> 240.00 Hz",
    "rule: peak on the nut's side in y and at the nut's x, values fall away, mirror asymmetry > 1e-9 "
    "(fixed-fixed map); " + EVIDENCE_5 + "; the whole effect of placement over the table is "
    "3.85 % (above the 1 % threshold of practical significance)",
    "mean H_a = -0.3500, mean H_b = -0.1500, t = -5.000, df = 1, p = 1.00e-02 (threshold 0.05); "
    "L_a = 6.0000 Hz, L_b = 1.0000 Hz; the placement spread L_a is 1.96 % (above the 1 % threshold "
    "of practical significance)",
    "not evaluated: no finite-element cross-check has been run",
]


def test_the_findings_statements_and_evidence_word_for_word() -> None:
    findings = decide_findings(studies(), NUT)
    assert [f["id"] for f in findings] == [1, 2, 3, 4, 5, 6, 7]
    assert [f["statement"] for f in findings] == STATEMENTS
    assert [f["evidence"] for f in findings] == EVIDENCE
    assert holds(findings) == [True] * 6 + [None]
    assert [f["evaluated"] for f in findings] == [True] * 6 + [False]
    # only the placement findings say whether their effect matters: 3.85 % and 1.96 % do
    assert [f.get("practically_significant") for f in findings] == [None] * 4 + [True, True, None]
    assert [set(f) for f in findings] == (
        [{"id", "statement", "holds", "evaluated", "evidence"}] * 4
        + [{"id", "statement", "holds", "evaluated", "evidence", "practically_significant"}] * 2
        + [{"id", "statement", "holds", "evaluated", "evidence"}])


def test_finding_seven_is_decided_by_the_fe_error_below_ten_percent() -> None:
    for error, expected in ((0.04, True), (0.0999, True), (0.10, False), (0.15, False)):
        seventh = decide_findings(studies(), NUT, fe_feed_error=error)[6]
        assert seventh["id"] == 7 and seventh["statement"] == STATEMENTS[6]
        assert seventh["holds"] is expected and seventh["evaluated"] is True
        assert seventh["evidence"] == ("rule: largest feed-mode error lumped vs FE < 10 %; measured "
                                       f"{100 * error:.2f} %")
    assert decide_findings(studies(), NUT, fe_feed_error=0.04)[6]["evidence"].endswith("measured 4.00 %")


def replace_stroke(support: str, k=None, f=None) -> PaperStudies:
    base = studies().stroke
    sweep = base[support]
    new = stroke(support, sweep.static_axial_stiffness_n_per_m if k is None else k,
                 sweep.feed_mode_hz if f is None else f)
    return studies(stroke={**base, support: new})


def test_finding_one_needs_both_curves_u_shaped() -> None:
    assert holds(decide_findings(replace_stroke("fixed-fixed", k=[3e8, 2e8, 2e8, 3.5e8]), NUT))[0] is False
    assert holds(decide_findings(replace_stroke("fixed-fixed", f=[300, 290, 280, 270]), NUT))[0] is False


def test_finding_two_needs_both_curves_strictly_falling() -> None:
    assert holds(decide_findings(replace_stroke("fixed-floating", k=[2e8, 1.5e8, 1.5e8, 1e8]), NUT))[1] is False
    assert holds(decide_findings(replace_stroke("fixed-floating", f=[280, 245, 246, 200]), NUT))[1] is False


def test_finding_three_needs_both_curves_higher_at_every_stroke() -> None:
    equal_k = decide_findings(replace_stroke("fixed-floating", k=[2e8, 162_345_001, 1.2e8, 1e8]), NUT)
    assert holds(equal_k)[2] is False and equal_k[2]["evidence"].endswith("margins 0.00 N/um and 15.00 Hz")
    equal_f = decide_findings(replace_stroke("fixed-floating", f=[280, 245, 230, 200.0 + 110]), NUT)
    assert holds(equal_f)[2] is False and equal_f[2]["evidence"].endswith("12.35 N/um and 0.00 Hz")


def test_finding_four_needs_every_mass_curve_falling() -> None:
    base = studies().mass
    for support in base:
        flat = dataclasses.replace(base[support], feed_mode_hz=np.array([300.0, 290.0, 290.0]))
        assert holds(decide_findings(studies(mass={**base, support: flat}), NUT))[3] is False


def test_finding_five_follows_the_map_rule_and_its_significance_threshold() -> None:
    centred = decide_findings(studies(), (0.02, 0.0))
    assert centred[4]["holds"] is False
    effect = (104.0 - 100.0) / 104.0
    assert decide_findings(studies(), NUT, significance=effect)[4]["practically_significant"] is True
    above = decide_findings(studies(), NUT, significance=0.05)[4]
    assert above["holds"] is True and above["practically_significant"] is False
    assert above["evidence"].endswith("3.85 % (negligible: below the 5 % threshold of practical significance)")


def sensitivity(h_a, h_b, p=0.01) -> MassSensitivity:
    return MassSensitivity(np.array([50.0, 100.0]), np.array(h_a), np.array(h_b), -5.0, 1, p)


def test_finding_six_needs_larger_mass_sensitivity_a_small_p_and_a_larger_spread() -> None:
    assert holds(decide_findings(studies(mass_sensitivity=sensitivity([-0.1, -0.2], [-0.3, -0.4])), NUT))[5] is False
    # the magnitudes count, not the signed values: |-0.35| > |0.15|, and |0.15| < |-0.35|
    assert holds(decide_findings(studies(mass_sensitivity=sensitivity([-0.3, -0.4], [0.1, 0.2])), NUT))[5] is True
    assert holds(decide_findings(studies(mass_sensitivity=sensitivity([0.1, 0.2], [-0.3, -0.4])), NUT))[5] is False
    assert holds(decide_findings(studies(mass_sensitivity=sensitivity([-0.3, -0.4], [-0.3, -0.4])), NUT))[5] is False
    assert holds(decide_findings(studies(mass_sensitivity=sensitivity([-0.3, -0.4], [-0.1, -0.2], p=0.05)), NUT))[5] is False
    assert holds(decide_findings(studies(mass_sensitivity=sensitivity([-0.3, -0.4], [-0.1, -0.2], p=0.049)), NUT))[5] is True
    assert holds(decide_findings(studies(), NUT, p_threshold=0.01))[5] is False
    assert holds(decide_findings(studies(), NUT, p_threshold=0.011))[5] is True
    base = studies().position
    same = dataclasses.replace(base["fixed-floating"], feed_mode_hz=np.array([250.0, 256.0]))
    assert holds(decide_findings(studies(position={**base, "fixed-floating": same}), NUT))[5] is False
    wider = dataclasses.replace(base["fixed-floating"], feed_mode_hz=np.array([250.0, 255.0]))
    assert holds(decide_findings(studies(position={**base, "fixed-floating": wider}), NUT))[5] is True


def test_finding_six_significance_is_the_spread_over_the_highest_frequency() -> None:
    effect = 6.0 / 306.0
    at = decide_findings(studies(), NUT, significance=effect)[5]
    assert at["practically_significant"] is True
    below = decide_findings(studies(), NUT, significance=0.02)[5]
    assert below["practically_significant"] is False
    assert below["evidence"].endswith("1.96 % (negligible: below the 2 % threshold of practical significance)")
