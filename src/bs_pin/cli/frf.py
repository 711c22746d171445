"""``bs-pin frf``: dynamic stiffness at the table vs frequency. I/O only; numbers from ``frf``.

Wire-up in ``cli.build_parser``: ``add_frf_parser(sub, _add_configuration)``. The handler
imports ``cli._layout`` lazily, because ``cli`` imports this module.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .. import frf
from ..analysis import PATHS, Analysis
from ..layout import Layout

MICRO = 1e6  # [N/m] per [N/um]: stiffnesses are printed in N/um, the catalogue unit


def add_frf_parser(subparsers: Any, add_configuration: Callable[[argparse.ArgumentParser], None]
                   ) -> argparse.ArgumentParser:
    """Register ``frf`` on ``subparsers``; ``add_configuration`` adds --machine/--stroke/...."""
    p = subparsers.add_parser(
        "frf", help="dynamic stiffness |F/X| at the table vs frequency (modal damping)",
        description="Receptance X/F and dynamic stiffness F/X at the table's centre of gravity "
                    "by modal superposition with modal damping ratio zeta.")
    add_configuration(p)
    p.add_argument("--zeta", type=float, default=frf.DEFAULT_ZETA, metavar="ZETA",
                   help=f"modal damping ratio of every mode, 0 < zeta < 1 (default {frf.DEFAULT_ZETA})")
    p.add_argument("--direction", nargs="+", choices=frf.DIRECTIONS, default=["x"],
                   help="force and response direction(s) at the table (default: x, the feed axis)")
    p.add_argument("--f-max", type=float, metavar="HZ",
                   help=f"highest frequency [Hz] (default {frf.F_MAX_OVER_HIGHEST_MODE:g} x the "
                        "highest natural frequency)")
    p.add_argument("--points", type=int, default=frf.DEFAULT_POINTS, metavar="N",
                   help=f"log-spaced frequencies, >= 10 (default {frf.DEFAULT_POINTS}); the "
                        "resonance frequencies are always added")
    p.add_argument("--path", choices=PATHS, default="multibody",
                   help="which model computes (default: multibody, through the URDF)")
    p.add_argument("--csv", metavar="FILE", help="write the curves as CSV (units in the header)")
    p.add_argument("--png", metavar="FILE", help="write a plot of |X/F| and |F/X|")
    p.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    p.set_defaults(func=cmd_frf)
    return p


def cmd_frf(args: argparse.Namespace) -> int:
    from ..analysis import analyse
    from .main import _layout  # lazy: cli imports this module

    # flags first, so a bad one is reported before any model is built
    zeta = frf.check_damping_ratio(args.zeta, "--zeta")
    points = frf.check_points(args.points, "--points")
    f_max = None if args.f_max is None else frf.check_f_max(args.f_max, "--f-max")
    directions = list(dict.fromkeys(args.direction))  # each once, in the order given
    layout = _layout(args)
    result = analyse(layout, args.path)
    grid = frf.frequency_grid(result.modes, zeta, f_max, points)
    responses = [frf.frequency_response(result, layout, d, zeta, frequencies_hz=grid)
                 for d in directions]
    # with --json, stdout holds the JSON object only: notes about files go to stderr
    notes = sys.stderr if args.json else sys.stdout
    for flag, path in (("--csv", args.csv), ("--png", args.png)):
        if path and Path(path).exists():
            print(f"note: {flag} {path} exists and is replaced", file=notes)
    if args.csv:
        write_csv(Path(args.csv), responses)
        print(f"wrote {args.csv}", file=notes)
    if args.png:
        write_png(Path(args.png), responses, result, layout)
        print(f"wrote {args.png}", file=notes)
    if args.json:
        print(json.dumps(frf_json(layout, result, responses), indent=2))
    else:
        print(frf_summary(layout, result, responses))
    return 0


# -------------------------------------------------------------------------------- text
def _mode_text(result: Analysis, j: int) -> str:
    return f"#{j + 1} {result.modes.frequencies_hz[j]:.2f} Hz {result.mode_info(j).kind}"


def _dominant_mode(result: Analysis, layout: Layout, r: frf.FrequencyResponse) -> int:
    load = frf.table_load_vector(result.system, layout, r.direction)
    return frf.dominant_mode(result.modes, load, r.min_frequency_hz, r.zeta)


def frf_summary(layout: Layout, result: Analysis, responses: list[frf.FrequencyResponse]) -> str:
    """A readable table: per direction static stiffness, |H(0)| check, minimum and where."""
    from ..report.text import describe

    f = responses[0].frequencies_hz
    lines = [describe(layout),
             f"modal damping zeta = {responses[0].zeta:g}, {len(f)} frequencies "
             f"{f[0]:.3g}-{f[-1]:.4g} Hz, feed mode {_mode_text(result, result.feed_mode)}",
             "",
             f"{'dir':<4}{'static [N/um]':>14}{'|H(0)|k-1':>11}{'min |F/X| [N/um]':>18}"
             f"{'at [Hz]':>10}{'min/static':>11}  dominant mode there"]
    for r in responses:
        lines.append(f"{r.direction:<4}{r.static_stiffness_n_per_m / MICRO:>14.2f}"
                     f"{r.static_check_relative_difference:>11.1e}"
                     f"{r.min_dynamic_stiffness_n_per_m / MICRO:>18.3f}{r.min_frequency_hz:>10.2f}"
                     f"{r.min_dynamic_stiffness_n_per_m / r.static_stiffness_n_per_m:>11.4f}  "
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
        "feed_mode_hz": result.feed_frequency_hz,
        "directions": {r.direction: {
            "static_stiffness_n_per_m": r.static_stiffness_n_per_m,
            "receptance_at_zero_m_per_n": r.receptance_at_zero_m_per_n,
            "static_check_relative_difference": r.static_check_relative_difference,
            "min_dynamic_stiffness_n_per_m": r.min_dynamic_stiffness_n_per_m,
            "min_at_hz": r.min_frequency_hz,
            "min_over_static": r.min_dynamic_stiffness_n_per_m / r.static_stiffness_n_per_m,
            "dominant_mode_index": _dominant_mode(result, layout, r) + 1,
        } for r in responses},
    }


# ------------------------------------------------------------------------------- files
def write_csv(path: Path, responses: list[frf.FrequencyResponse]) -> None:
    """One row per frequency: f [Hz], then per direction |X/F| [m/N], phase [deg], |F/X| [N/m]."""
    header = ["frequency_hz"]
    columns: list[np.ndarray] = [responses[0].frequencies_hz]
    for r in responses:
        header += [f"receptance_m_per_n_{r.direction}", f"phase_deg_{r.direction}",
                   f"dynamic_stiffness_n_per_m_{r.direction}"]
        columns += [np.abs(r.receptance_m_per_n), np.degrees(np.angle(r.receptance_m_per_n)),
                    r.dynamic_stiffness_n_per_m]
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for row in np.column_stack(columns):
            writer.writerow([repr(float(v)) for v in row])


def write_png(path: Path, responses: list[frf.FrequencyResponse], result: Analysis,
              layout: Layout) -> None:
    """|X/F| [m/N] and |F/X| [N/m] over f [Hz] on two log-log panels, natural frequencies marked."""
    import matplotlib

    matplotlib.use("Agg")  # files only: never needs a display
    import matplotlib.pyplot as plt

    from ..report.text import describe

    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(9.0, 7.5), constrained_layout=True)
    f = responses[0].frequencies_hz
    labelled = False
    for j, fj in enumerate(result.modes.frequencies_hz):
        if not f[0] <= fj <= f[-1]:
            continue
        feed = j == result.feed_mode
        label = f"feed mode #{j + 1}: {fj:.1f} Hz" if feed else (None if labelled else "natural frequencies")
        labelled = labelled or not feed
        for ax in (top, bottom):
            ax.axvline(fj, color="tab:red" if feed else "0.45", lw=1.3 if feed else 0.7,
                       ls="--" if feed else ":", zorder=0, label=label if ax is top else None)
    for r, colour in zip(responses, ("tab:blue", "tab:green", "tab:purple")):
        top.loglog(f, np.abs(r.receptance_m_per_n), color=colour, lw=1.5, label=f"|X/F| along {r.direction}")
        bottom.loglog(f, r.dynamic_stiffness_n_per_m, color=colour, lw=1.5,
                      label=f"|F/X| along {r.direction}")
        bottom.axhline(r.static_stiffness_n_per_m, color=colour, lw=0.8, ls="-.",
                       label=f"static {r.direction}: {r.static_stiffness_n_per_m / MICRO:.1f} N/um")
        bottom.plot([r.min_frequency_hz], [r.min_dynamic_stiffness_n_per_m], "o", color=colour, ms=6,
                    label=f"min {r.direction}: {r.min_dynamic_stiffness_n_per_m / MICRO:.2f} N/um "
                          f"at {r.min_frequency_hz:.1f} Hz")
    top.set_ylabel("receptance |X/F| [m/N]")
    bottom.set_ylabel("dynamic stiffness |F/X| [N/m]")
    bottom.set_xlabel("frequency f [Hz]")
    bottom.set_xlim(f[0], f[-1])
    # the corners left empty by the curves: below the receptance plateau, below the mass line
    for ax, corner in ((top, "lower left"), (bottom, "lower right")):
        ax.grid(True, which="major", lw=0.4, alpha=0.6)
        ax.grid(True, which="minor", lw=0.3, alpha=0.2)
        ax.legend(fontsize=8, loc=corner, framealpha=0.9)
    top.set_title(f"{describe(layout)}\nat the table's centre of gravity, modal damping "
                  f"zeta = {responses[0].zeta:g}", fontsize=10)
    fig.savefig(path, dpi=120)
    plt.close(fig)
