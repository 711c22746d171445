"""Explicit rules that decide the paper's findings from computed curves (no hand-set answers)."""

from __future__ import annotations

import numpy as np

from .paper import NOT_FIXED_FIXED


def has_interior_minimum(y: np.ndarray) -> bool:
    """U-shaped: the minimum is at neither end and the curve falls to it, then rises."""
    y = np.asarray(y, dtype=float)
    i = int(np.argmin(y))
    if i == 0 or i == len(y) - 1:
        return False
    return bool(np.all(np.diff(y[: i + 1]) < 0) and np.all(np.diff(y[i:]) > 0))


def strictly_decreasing(y: np.ndarray) -> bool:
    """Every step lower than the one before."""
    return bool(np.all(np.diff(np.asarray(y, dtype=float)) < 0))


def everywhere_greater(a: np.ndarray, b: np.ndarray) -> bool:
    """a > b at every point."""
    return bool(np.all(np.asarray(a) > np.asarray(b)))


def map_peak_on_nut_side(u_m: np.ndarray, v_m: np.ndarray, f_hz: np.ndarray,
                         nut_offset_m: tuple[float, float]) -> tuple[bool, str]:
    """Finding 5's rule on a surface map f[i, j] at (u[j], v[i]).

    Holds when (a) the highest frequency lies on the nut's side of the table centre in y
    (same sign as the nut's y offset) and at the grid column nearest the nut's x, (b) the
    frequency falls away from the peak (the peak is the unique maximum and the lowest value
    is at least 1e-6 relative below it), and (c) the map is not mirror-symmetric about the
    table's x axis (max |f(u, v) - f(u, -v)| > 1e-9 relative), as an off-centre nut makes it.
    """
    f = np.asarray(f_hz, dtype=float)
    i, j = np.unravel_index(int(np.argmax(f)), f.shape)
    ox, oy = nut_offset_m
    on_nut_side = oy != 0 and np.sign(v_m[i]) == np.sign(oy)
    j_nut = int(np.argmin(np.abs(np.asarray(u_m) - ox)))  # grid column nearest the nut's x
    at_nut_x = bool(f[i, j_nut] >= f[i, j] * (1 - 1e-12))
    falls_away = (f.max() - f.min()) > 1e-6 * f.max()
    asymmetry = float(np.abs(f - f[::-1, :]).max() / f.max()) if np.allclose(v_m, -v_m[::-1]) else np.inf
    not_symmetric = asymmetry > 1e-9
    evidence = (f"peak {f[i, j]:.3f} Hz at (u, v) = ({u_m[j]:.3f}, {v_m[i]:.3f}) m; nut at "
                f"({ox:g}, {oy:g}) m from the table centre; min {f.min():.3f} Hz; mirror asymmetry "
                f"max|f(u,v) - f(u,-v)|/f_max = {asymmetry:.2e}")
    return bool(on_nut_side and at_nut_x and falls_away and not_symmetric), evidence


def _finding(number: int, statement: str, holds: bool | None, evidence: str,
             significant: bool | None = None) -> dict:
    out = {"id": number, "statement": statement, "holds": holds,
           "evaluated": holds is not None, "evidence": evidence}
    if significant is not None:  # an effect that holds but is too small to matter says so
        out["practically_significant"] = significant
    return out


SIGNIFICANCE = 0.01  # a relative effect below this is of no practical significance (1 %)


def significance_text(relative: float, threshold: float = SIGNIFICANCE) -> str:
    """How large a relative effect is, and whether it matters in practice."""
    verdict = ("negligible: below" if abs(relative) < threshold else "above")
    return f"{100 * abs(relative):.2f} % ({verdict} the {100 * threshold:g} % threshold of practical significance)"


def decide_findings(studies, nut_offset_m: tuple[float, float], p_threshold: float = 0.05,
                    fe_feed_error: float | None = None, significance: float = SIGNIFICANCE) -> list[dict]:
    """The seven findings of docs/model.md ("Findings"), each decided from the computed studies by its rule.

    ``studies`` is a :class:`bs_pin.studies.PaperStudies`. Without fixed-fixed (an axis whose far
    bearing is radial-only) findings 1, 3 and 6 are not evaluated (``holds`` = None) and say why;
    2, 4 and 5 are decided on fixed-floating. Finding 7 needs the FE comparison:
    without ``fe_feed_error`` (largest relative feed-frequency error, lumped vs FE) it is
    reported as not evaluated (``holds`` = None), never as true.
    """
    # an axis that cannot be mounted fixed-fixed (a radial-only far bearing): the findings about
    # fixed-fixed or comparing the two are not evaluated, those about fixed-floating as usual
    both = "fixed-fixed" in studies.stroke
    fl = studies.stroke["fixed-floating"]
    s = fl.strokes_m

    def where_min(y: np.ndarray) -> str:
        return f"min at s = {s[int(np.argmin(y))]:.3f} m of [{s[0]:.3f}, {s[-1]:.3f}] m"

    def unmounted(number: int, statement: str) -> dict:
        return _finding(number, statement, None, f"not evaluated: {NOT_FIXED_FIXED}")

    mass_curves = {k: v.feed_mode_hz for k, v in studies.mass.items()}
    f4 = all(strictly_decreasing(v) for v in mass_curves.values())
    mapped = "fixed-fixed" if both else "fixed-floating"  # the map finding 5 reads
    surface = studies.surface[mapped]
    f5, evidence5 = map_peak_on_nut_side(surface.u_m, surface.v_m, surface.feed_mode_hz, nut_offset_m)
    map_effect = float((surface.feed_mode_hz.max() - surface.feed_mode_hz.min())
                       / surface.feed_mode_hz.max())
    masses = next(iter(studies.mass.values())).masses_kg
    statements = {
        1: "Fixed-fixed: static stiffness and feed-mode frequency first fall then rise along the stroke "
           "(interior minimum).",
        3: "Fixed-fixed is stiffer and has the higher feed-mode frequency at every stroke position.",
        6: "Fixed-fixed is more sensitive to workpiece mass (|H_a| > |H_b|, one-tailed paired t-test "
           "p < 0.05) and to position (L_a > L_b).",
    }
    f2 = strictly_decreasing(fl.static_axial_stiffness_n_per_m) and strictly_decreasing(fl.feed_mode_hz)
    finding2 = _finding(2, "Fixed-floating: both fall monotonically as the nut moves away from the motor.", f2,
                        f"rule: strictly decreasing over {len(s)} strokes; stiffness {fl.static_axial_stiffness_n_per_m[0] / 1e6:.1f} -> "
                        f"{fl.static_axial_stiffness_n_per_m[-1] / 1e6:.1f} N/um, frequency {fl.feed_mode_hz[0]:.2f} -> "
                        f"{fl.feed_mode_hz[-1]:.2f} Hz")
    finding4 = _finding(4, "The feed-mode frequency falls as the workpiece mass grows.", f4,
                        f"rule: strictly decreasing over {masses[0]:g}-{masses[-1]:g} kg for "
                        + ("both supports" if both else "fixed-floating, the one mounting the axis takes") + "; "
                        + ", ".join(f"{k}: {v[0]:.2f} -> {v[-1]:.2f} Hz" for k, v in mass_curves.items()))
    finding5 = _finding(5, "Placement matters: the frequency is highest on the nut's side of the table and falls "
                        "away from it; the map is not symmetric because the nut is off-centre.", f5,
                        "rule: peak on the nut's side in y and at the nut's x, values fall away, mirror "
                        f"asymmetry > 1e-9 ({mapped} map); " + evidence5
                        + f"; the whole effect of placement over the table is {significance_text(map_effect, significance)}",
                        map_effect >= significance)
    if not both:
        findings = [unmounted(1, statements[1]), finding2, unmounted(3, statements[3]), finding4, finding5,
                    unmounted(6, statements[6])]
    else:
        ff = studies.stroke["fixed-fixed"]
        f1 = has_interior_minimum(ff.static_axial_stiffness_n_per_m) and has_interior_minimum(ff.feed_mode_hz)
        f3 = (everywhere_greater(ff.static_axial_stiffness_n_per_m, fl.static_axial_stiffness_n_per_m)
              and everywhere_greater(ff.feed_mode_hz, fl.feed_mode_hz))
        margin_k = float(np.min(ff.static_axial_stiffness_n_per_m - fl.static_axial_stiffness_n_per_m)) / 1e6
        margin_f = float(np.min(ff.feed_mode_hz - fl.feed_mode_hz))
        ms = studies.mass_sensitivity
        la, lb = studies.position["fixed-fixed"].spread_hz, studies.position["fixed-floating"].spread_hz
        pa = studies.position["fixed-fixed"]
        position_effect = la / float(pa.feed_mode_hz.max())
        f6 = bool(abs(ms.mean_h_a) > abs(ms.mean_h_b) and ms.p < p_threshold and la > lb)
        findings = [
            _finding(1, statements[1], f1,
                     f"rule: interior minimum, falling before and rising after; stiffness {where_min(ff.static_axial_stiffness_n_per_m)}, "
                     f"frequency {where_min(ff.feed_mode_hz)}"),
            finding2,
            _finding(3, statements[3], f3,
                     f"rule: greater at every stroke; smallest margins {margin_k:.2f} N/um and {margin_f:.2f} Hz"),
            finding4,
            finding5,
            _finding(6, statements[6], f6,
                     f"mean H_a = {ms.mean_h_a:.4f}, mean H_b = {ms.mean_h_b:.4f}, t = {ms.t:.3f}, df = {ms.df}, "
                     f"p = {ms.p:.2e} (threshold {p_threshold}); L_a = {la:.4f} Hz, L_b = {lb:.4f} Hz; the "
                     f"placement spread L_a is {significance_text(position_effect, significance)}",
                     position_effect >= significance),
        ]
    if fe_feed_error is None:
        findings.append(_finding(7, "The lumped model agrees with a finite-element model within 10 %.", None,
                                 "not evaluated: no finite-element cross-check has been run"))
    else:
        findings.append(_finding(7, "The lumped model agrees with a finite-element model within 10 %.",
                                 bool(fe_feed_error < 0.10),
                                 f"rule: largest feed-mode error lumped vs FE < 10 %; measured {100 * fe_feed_error:.2f} %"))
    return findings
