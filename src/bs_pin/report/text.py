"""Text and JSON renderings of results for the command line (no computing here)."""

from __future__ import annotations

import re
from typing import Any

from ..solvers import frf
from ..solvers.analysis import Analysis
from ..model.layout import NUT_CONTACT_POINTS, Layout
from ..studies import placement
from ..studies.crosscheck import Comparison
from ..studies.findings import significance_text
from ..studies.validation import (
    FEED_CRITERION,
    REFINED_CRITERION,
    ContactSpread,
    Validation,
    ValidationSet,
)

MICRO = 1e6  # [N/m] per [N/um]: stiffnesses are printed in N/um, the catalogue unit
NO_LOAD = "the URDF has no <bs_pin:load> element"  # the load that defines both


def _dominant(by_body: dict[str, float], share: float = 0.2) -> str:
    grouped: dict[str, float] = {}
    for name, fraction in by_body.items():  # screw_left_3 -> screw_left (refined screws)
        key = re.sub(r"_\d+$", "", name)
        grouped[key] = grouped.get(key, 0.0) + fraction
    ranked = sorted(grouped.items(), key=lambda kv: -kv[1])
    names = [f"{name} {100 * frac:.0f}%" for name, frac in ranked if frac >= share]
    return ", ".join(names or [f"{ranked[0][0]} {100 * ranked[0][1]:.0f}%"])


def describe(layout: Layout) -> str:
    """One line naming the configuration."""
    wp = layout.workpiece
    work = f"workpiece {wp.mass:g} kg at ({wp.at[0]:g}, {wp.at[1]:g}) m" if wp else "no workpiece"
    return f"{layout.machine_name}, stroke {layout.stroke:g} m, {layout.support}, {work}"


def modes_table(title: str, result: Analysis, count: int) -> str:
    """A readable table of the first ``count`` modes, feed mode marked."""
    if result.feed_mode is None or result.static_axial_stiffness_n_per_m is None:
        head = [f"static axial stiffness: n/a ({NO_LOAD})", f"feed mode: n/a ({NO_LOAD})"]
    else:
        head = [f"static axial stiffness at the table: {result.static_axial_stiffness_n_per_m / 1e6:.2f} N/um",
                f"feed mode: #{result.feed_mode + 1} at {result.feed_mode_hz:.2f} Hz"]
    lines = [title, *head,
             "",
             f"{'#':>3}  {'f [Hz]':>10}  {'kind':<14} dominant bodies (kinetic energy)"]
    n = len(result.modes.frequencies_hz)
    reasons = []
    for j in range(min(count, n)):
        info = result.mode_info(j)
        mark = "  <- feed" if j == result.feed_mode else ""
        rigid = " (rigid)" if info.rigid else ""
        reason = result.outside_validity(j)
        reasons += [reason] if reason else []
        lines.append(f"{j + 1:>3}  {info.frequency_hz:>10.2f}{'* ' if reason else '  '}{info.kind + rigid:<14} "
                     f"{_dominant(info.energy_by_body)}{mark}")
    if result.feed_mode is not None and result.feed_mode >= count:
        info = result.mode_info(result.feed_mode)
        lines.append(f"...\n{result.feed_mode + 1:>3}  {info.frequency_hz:>10.2f}  {info.kind:<14} "
                     f"{_dominant(info.energy_by_body)}  <- feed")
    if reasons:
        lines.append(f"\n* {reasons[0]}")
    if not result.complete and count > n:
        lines.append(f"\n(the banded path computed the lowest {n} modes)")
    return "\n".join(lines)


def configuration_json(layout: Layout) -> dict[str, Any]:
    """What a layout is, for JSON outputs."""
    wp = layout.workpiece
    return {"machine": layout.machine_name, "stroke_m": layout.stroke, "support": layout.support,
            "segments": layout.segments,
            "workpiece": ({"mass_kg": wp.mass, "at_m": list(wp.at), "side_m": wp.side} if wp else None)}


def modes_json(meta: dict[str, Any], result: Analysis, count: int) -> dict[str, Any]:
    """The JSON object of ``bs-pin modes --json``: ``meta`` and the modal results."""
    modes = []
    for j in range(min(count, len(result.modes.frequencies_hz))):
        info = result.mode_info(j)
        reason = result.outside_validity(j)
        modes.append({"index": j + 1, "number": j + 1, "frequency_hz": info.frequency_hz, "kind": info.kind,
                      "rigid": info.rigid, "feed": j == result.feed_mode,
                      "valid": reason is None, "validity": reason,
                      "energy_fractions": info.energy_by_body,
                      "energy_fractions_by_kind": info.energy_by_kind})
    if result.feed_mode is None:  # no load: no feed mode, no static stiffness (omitted, not NaN)
        return {**meta, "frequencies_hz": [float(f) for f in result.modes.frequencies_hz],
                "note": f"no feed mode and no static stiffness: {NO_LOAD}", "modes": modes}
    return {
        **meta,
        "frequencies_hz": [float(f) for f in result.modes.frequencies_hz],
        "feed_mode_index": result.feed_mode + 1,  # a number (from 1), as "index" of each mode: kept as it was
        "feed_mode_number": result.feed_mode_number,
        "feed_mode_hz": result.feed_mode_hz,
        "static_axial_stiffness_n_per_m": result.static_axial_stiffness_n_per_m,
        "modes": modes,
    }


def crosscheck_table(rows: list[Comparison], tolerance: float) -> str:
    """Compact table of the relative differences, one line per configuration."""
    head = (f"{'support':<15}{'stroke[m]':>9}  {'workpiece':<22}{'M':>9}{'K':>9}{'f':>9}"
            f"{'k_static':>9}  {'f_feed[Hz]':>10}{'k[N/um]':>9}")
    lines = ["multibody (URDF -> Pinocchio) vs lumped (hand-derived): relative differences", head]
    for r in rows:
        lines.append(f"{r.support:<15}{r.stroke:>9.3f}  {r.workpiece:<22}{r.mass:>9.1e}"
                     f"{r.stiffness:>9.1e}{r.frequencies:>9.1e}{r.static_stiffness:>9.1e}  "
                     f"{r.feed_mode_hz:>10.2f}{r.static_axial_stiffness_n_per_m / 1e6:>9.2f}")
    worst = max(r.worst for r in rows)
    verdict = "PASS" if worst <= tolerance else "FAIL"
    lines.append(f"{verdict}: largest relative difference {worst:.2e} over {len(rows)} "
                 f"configurations (tolerance {tolerance:.0e})")
    return "\n".join(lines)


NUT_LINES = {
    "lead": "Nut: nut.model = lead on all three models (the studies' nut): the axial spring sees dx + p/2pi "
            "dtheta_x; in the FE the thread is springs on the ball circle, normal to the thread.",
    "diagonal": "Nut: nut.model = diagonal on all three models, with nut.torsion = k_ax (p/2pi)^2 (the "
                "paper's literal K_n).",
}


def validation_table(v: Validation) -> str:
    """`bs-pin validate`: each configuration's feed mode, and the first ten paired modes."""
    lines = ["Validation: paper's 3-block lumped model and the refined multibody screw vs the OpenSees "
             "FE beam model.",
             NUT_LINES[v.nut_model],
             f"Refined screw: N = {v.segments} bodies ({v.segments_rule}). "
             "Modes paired by MAC at bearings, screw block centres, nut point and table.", "",
             f"{'support':<15}{'s[m]':>5}{'wp[kg]':>7} | {'feed: FE':>8}{'lumped':>8}{'err':>7}{'refined':>9}"
             f"{'FE flex':>9} | {'10 modes: refined err':>21}{'minMAC':>7}{'lumped err':>11}{'minMAC':>7}"]
    for r in v.rows:
        lines.append(f"{r.support:<15}{r.stroke_m:>5.2f}{r.workpiece_kg:>7.1f} | {r.fe_feed_hz:>8.2f}"
                     f"{r.lumped_feed_hz:>8.2f}{100 * r.feed_error_lumped:>6.2f}%{r.refined_feed_hz:>9.2f}"
                     f"{r.fe_flexible_nut_feed_hz:>9.2f} | {100 * r.refined_errors.max():>20.2f}%"
                     f"{r.refined_mac.min():>7.2f}{100 * r.lumped_errors.max():>10.0f}%{r.lumped_mac.min():>7.2f}")
    feed, refined = v.max_feed_error_lumped_vs_fe, v.max_error_refined_vs_fe_first10
    lines += ["",
              f"feed mode, paper's lumped vs FE: worst {100 * feed:.2f} % "
              f"({'PASS' if feed < FEED_CRITERION else 'FAIL'}, criterion {100 * FEED_CRITERION:g} %)",
              f"first ten modes, refined multibody vs FE: worst {100 * refined:.2f} % "
              f"({'PASS' if refined < REFINED_CRITERION else 'FAIL'}, criterion {100 * REFINED_CRITERION:g} %)",
              f"first ten modes, paper's 3-block lumped vs FE: worst {100 * v.max_error_lumped_vs_fe_first10:.0f} % "
              "- the three-block model does NOT describe the screw's lateral (bending) modes: its lowest "
              "modes are rigid screw blocks rocking on the bearing tilt springs and the 3EI/l^3 cantilever "
              "springs, far from the beam's bending modes (low MAC). Use it for the feed mode only; use "
              "--segments N for the lateral modes."]
    return "\n".join(lines)


def contact_table(c: ContactSpread) -> str:
    """The nut-contact choices side by side: the modelling uncertainty of the nut."""
    lines = [f"Nut contact (nut.screw_contact), refined screw N = {c.segments}, nut.model = {c.nut_model}, no "
             "workpiece: rigid = screw rigid over the nut, centre = flexible screw, contact at the nut "
             f"centre, distributed = {NUT_CONTACT_POINTS} contact points over the nut length.", "",
             f"{'support':<15}{'s[m]':>5} | {'feed rigid':>10}{'centre':>8}{'distr.':>8}{'spread':>8} | "
             f"{'FE rigid':>8}{'centre':>8}{'distr.':>8} | {'1st lateral rigid':>17}{'centre':>8}{'distr.':>8}{'spread':>8}"]
    for r in c.rows:
        f, fe_, lat = r.feed_hz, r.fe_feed_hz, r.lateral_hz
        lines.append(f"{r.support:<15}{r.stroke_m:>5.2f} | {f['rigid']:>10.2f}{f['centre']:>8.2f}{f['distributed']:>8.2f}"
                     f"{100 * r.feed_spread:>7.2f}% | {fe_['rigid']:>8.2f}{fe_['centre']:>8.2f}{fe_['distributed']:>8.2f} | "
                     f"{lat['rigid']:>17.2f}{lat['centre']:>8.2f}{lat['distributed']:>8.2f}{100 * r.lateral_spread:>7.1f}%")
    lines += ["", f"modelling uncertainty of the nut contact: feed mode up to {100 * c.max_feed_spread:.2f} %, "
              f"first lateral mode up to {100 * c.max_lateral_spread:.1f} % (max - min over the three, / min)"]
    return "\n".join(lines)


def validation_report(v: ValidationSet) -> str:
    """`bs-pin validate`: the lead nut (primary), the diagonal nut (secondary), the nut contact."""
    return "\n".join(["PRIMARY - the lead-coupled nut", validation_table(v.lead), "",
                      "SECONDARY - the diagonal nut", validation_table(v.diagonal), "",
                      "NUT CONTACT", contact_table(v.contacts)])


# ------------------------------------------------------------------------------ frf
def _mode_text(result: Analysis, j: int) -> str:
    return f"#{j + 1} {result.modes.frequencies_hz[j]:.2f} Hz {result.mode_info(j).kind}"


def _dominant_mode(result: Analysis, layout: Layout, r: frf.FrequencyResponse) -> int:
    load = frf.table_load_vector(result.system, layout, r.direction)
    return frf.dominant_mode(result.modes, load, r.min_frequency_hz, r.zeta)


def frf_summary(layout: Layout, result: Analysis, responses: list[frf.FrequencyResponse]) -> str:
    """A readable table: per direction static stiffness, |H(0)| check, minimum and where."""
    f = responses[0].frequencies_hz
    lines = [describe(layout),
             f"modal damping zeta = {responses[0].zeta:g}, {len(f)} frequencies "
             f"{f[0]:.3g}-{f[-1]:.4g} Hz, feed mode {_mode_text(result, result.feed_mode)}",
             *([] if result.complete else [
                 f"modal sum of the {responses[0].modes_in_sum} lowest modes (up to "
                 f"{result.modes.frequencies_hz.max():.0f} Hz, banded path) and the static part of the rest; "
                 "|H(0)|k-1 is the share of the static compliance in the modes not computed"]),
             "",
             f"{'dir':<4}{'static [N/um]':>14}{'|H(0)|k-1':>11}{'min |F/X| [N/um]':>18}"
             f"{'at [Hz]':>10}{'min/static':>11}  dominant mode there"]
    for r in responses:
        lines.append(f"{r.direction:<4}{r.static_stiffness_in_direction_n_per_m / MICRO:>14.2f}"
                     f"{r.static_check_relative_difference:>11.1e}"
                     f"{r.min_dynamic_stiffness_n_per_m / MICRO:>18.3f}{r.min_frequency_hz:>10.2f}"
                     f"{r.min_dynamic_stiffness_n_per_m / r.static_stiffness_in_direction_n_per_m:>11.4f}  "
                     f"{_mode_text(result, _dominant_mode(result, layout, r))}")
    return "\n".join(lines)


def frf_json(layout: Layout, result: Analysis, responses: list[frf.FrequencyResponse]) -> dict[str, Any]:
    """The JSON object of ``bs-pin frf --json`` (summary numbers; curves go to --csv)."""
    wp = layout.workpiece
    f = responses[0].frequencies_hz
    return {
        "machine": layout.machine_name, "stroke_m": layout.stroke, "support": layout.support,
        "workpiece": ({"mass_kg": wp.mass, "at_m": list(wp.at), "side_m": wp.side} if wp else None),
        "zeta": responses[0].zeta,
        "f_min_hz": float(f[0]), "f_max_hz": float(f[-1]), "points": len(f),
        "natural_frequencies_hz": [float(v) for v in result.modes.frequencies_hz],
        "feed_mode_index": result.feed_mode + 1,
        "feed_mode_number": result.feed_mode_number,
        "feed_mode_hz": result.feed_mode_hz,
        "modes_in_sum": responses[0].modes_in_sum,
        "all_modes": result.complete,  # False: the lowest modes and the static residual of the rest
        "directions": {r.direction: {
            "static_stiffness_in_direction_n_per_m": r.static_stiffness_in_direction_n_per_m,
            "residual_m_per_n": r.residual_m_per_n,
            "receptance_at_zero_m_per_n": r.receptance_at_zero_m_per_n,
            "static_check_relative_difference": r.static_check_relative_difference,
            "min_dynamic_stiffness_n_per_m": r.min_dynamic_stiffness_n_per_m,
            "min_at_hz": r.min_frequency_hz,
            "min_over_static": r.min_dynamic_stiffness_n_per_m / r.static_stiffness_in_direction_n_per_m,
            "dominant_mode_index": _dominant_mode(result, layout, r) + 1,
            "dominant_mode_number": _dominant_mode(result, layout, r) + 1,
        } for r in responses},
    }


# ---------------------------------------------------------------------------- place
def _format(value: float, unit: str) -> str:
    # frequencies in Hz, stiffnesses in the catalogue unit N/um
    return f"{value:.3f} Hz" if unit == "Hz" else f"{value / 1e6:.3f} N/um"


def place_summary(result: placement.Placement) -> str:
    """The best position, its value and its margin over the table centre."""
    strokes = (f"stroke {result.strokes_m[0]:g} m" if len(result.strokes_m) == 1 else
               f"worst case over {len(result.strokes_m)} strokes "
               f"{result.strokes_m[0]:g}-{result.strokes_m[-1]:g} m")
    (u_lo, u_hi), (v_lo, v_hi) = result.bounds_m
    what = {"frequency": "feed-mode frequency",
            "dynamic-stiffness": "minimum dynamic stiffness along x"}[result.objective]
    u, v = result.best_at_m
    return "\n".join([
        f"{result.mass_kg:g} kg cube of side {result.side_m:g} m, {result.support}, {strokes}",
        f"maximising the {what}; centres searched: u in [{u_lo:g}, {u_hi:g}] m, "
        f"v in [{v_lo:g}, {v_hi:g}] m ({len(result.grid_u_m)} x {len(result.grid_v_m)} grid + refinement)",
        f"  best   (u, v) = ({u:+.4f}, {v:+.4f}) m   {_format(result.best_value, result.unit)}",
        f"  centre (u, v) = ({0.0:+.4f}, {0.0:+.4f}) m   {_format(result.centre_value, result.unit)}",
        f"  margin over the centre: {_format(result.margin, result.unit)} "
        f"({result.margin_percent:+.3f} %): {significance_text(result.margin_percent / 100.0)}",
    ])


def place_json(result: placement.Placement) -> dict[str, Any]:
    """The JSON object of ``bs-pin place --json``; values in SI ([Hz] or [N/m])."""
    return {
        "objective": result.objective, "unit": result.unit, "support": result.support,
        "strokes_m": list(result.strokes_m), "mass_kg": result.mass_kg, "side_m": result.side_m,
        "bounds_m": {"u": list(result.bounds_m[0]), "v": list(result.bounds_m[1])},
        "best_at_m": list(result.best_at_m), "best_value": result.best_value,
        "centre_value": result.centre_value, "margin": result.margin,
        "margin_percent": result.margin_percent,
        "grid_points": [len(result.grid_u_m), len(result.grid_v_m)],
    }
