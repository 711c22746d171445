"""Figures of the studies. Each function returns a matplotlib Figure; the caller saves it
(``io_files.save_figure``). Axes carry units, every curve has a legend entry.

The figures are made with matplotlib's object API (``Figure``, no pyplot): no backend is chosen
and no global style is set, so importing this module changes nothing for the user's own plots,
and the figures never need a display.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from matplotlib.ticker import FuncFormatter, MaxNLocator, ScalarFormatter

from ..solvers.analysis import AUTO_TOL, Analysis
from ..solvers.frf import FrequencyResponse
from ..model.layout import Layout
from ..model.machine import Machine
from ..studies.paper import MassSweep, PositionStudy, StrokeSweep, SurfaceMap
from .text import MICRO, describe

SUPPORT_STYLE = {"fixed-fixed": dict(color="tab:blue", marker="o"),
                 "fixed-floating": dict(color="tab:orange", marker="s")}
KIND_MARKERS = {"axial": "o", "lateral y": "^", "lateral z": "v", "torsion": "D", "table rocking": "s"}
GRID_ALPHA = 0.3


def subplots(nrows: int = 1, ncols: int = 1, figsize: tuple[float, float] = (7, 4.4),
             constrained_layout: bool = False, **kwargs: Any) -> tuple[Figure, Any]:
    """A Figure and its axes, the house style (a light grid) set on each axes, not globally."""
    fig = Figure(figsize=figsize, constrained_layout=constrained_layout)
    axes = fig.subplots(nrows, ncols, **kwargs)
    for ax in np.atleast_1d(axes).ravel():
        ax.grid(True, alpha=GRID_ALPHA)
    return fig, axes


def stroke_figure(sweeps: list[StrokeSweep], modes_of: list[StrokeSweep] | None = None) -> Figure:
    """Static axial stiffness, feed-mode frequency and the lowest modes over the stroke; the
    mode-kind panel from ``modes_of`` (the refined screw's sweeps) when given, else from
    ``sweeps`` (the three-block screw: its lateral and torsional modes are outside its validity,
    which the panel's title says)."""
    kinds_from = modes_of or sweeps
    fig, axes = subplots(1, 3, figsize=(15, 4.4))
    for sw in sweeps:
        style = SUPPORT_STYLE.get(sw.support, {})
        axes[0].plot(sw.strokes_m, sw.static_axial_stiffness_n_per_m / 1e6, label=sw.support, ms=4, **style)
        axes[1].plot(sw.strokes_m, sw.feed_mode_hz, label=sw.support, ms=4, **style)
    axes[0].set(xlabel="nut position s [m]", ylabel="static axial stiffness [N/µm]",
                title="Static stiffness at the table (paper Fig. 3)")
    axes[1].set(xlabel="nut position s [m]", ylabel="feed-mode frequency [Hz]",
                title="Feed-mode frequency (paper Figs 6, 9)")
    kinds_seen: set[str] = set()
    n_low = 4
    # the supports' markers set a little apart along s: their lateral modes often coincide (the
    # bearing arrangement is an axial choice), and one colour would hide the other
    span = max(float(np.ptp(sw.strokes_m)) for sw in kinds_from)
    for k, sw in enumerate(kinds_from):
        color = SUPPORT_STYLE.get(sw.support, {}).get("color")
        dodge = (k - (len(kinds_from) - 1) / 2.0) * 0.012 * span
        for i, s in enumerate(sw.strokes_m):
            for f, kind in zip(sw.lowest_frequencies_hz[i][:n_low], sw.lowest_kinds[i][:n_low]):
                axes[2].plot(s + dodge, f, KIND_MARKERS.get(kind, "x"), color=color, ms=5, mfc="none")
                kinds_seen.add(kind)
    n_shown = min(n_low, kinds_from[0].lowest_frequencies_hz.shape[1])
    screw = (f"refined screw, N = {kinds_from[0].segments}" if kinds_from[0].segments != 3 else
             "three-block screw: lateral/torsion\noutside its validity")
    axes[2].set(xlabel="nut position s [m]", ylabel="frequency [Hz]",
                title=f"Lowest {n_shown} modes by kind ({screw})")
    # Two legends: colour = support, marker = kind of mode.
    support_handles = [Line2D([], [], color=SUPPORT_STYLE[sw.support]["color"], lw=3, label=sw.support)
                       for sw in sweeps if sw.support in SUPPORT_STYLE]
    kind_handles = [Line2D([], [], ls="", marker=KIND_MARKERS.get(k, "x"), color="0.2", mfc="none", label=k)
                    for k in KIND_MARKERS if k in kinds_seen]
    # one legend (a second one added with add_artist escapes the tight bounding box)
    axes[2].legend(handles=support_handles + kind_handles, fontsize=8, loc="upper left",
                   bbox_to_anchor=(1.01, 1.0), title="support (colour),\nmode kind (marker)",
                   title_fontsize=8)
    for ax in axes[:2]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def mass_figure(sweeps: list[MassSweep], sensitivity_masses: tuple[float, ...] = ()) -> Figure:
    """Feed-mode frequency vs workpiece mass, both supports (paper Fig. 10)."""
    fig, ax = subplots(figsize=(7, 4.4))
    for sw in sweeps:
        ax.plot(sw.masses_kg, sw.feed_mode_hz, label=sw.support, ms=3,
                **SUPPORT_STYLE.get(sw.support, {}))
    for m in sensitivity_masses:
        ax.axvline(m, color="0.6", lw=0.8, ls=":")
    ax.set(xlabel="workpiece mass [kg]", ylabel="feed-mode frequency [Hz]",
           title=f"Workpiece at the table centre, nut at s = {sweeps[0].stroke_m:g} m (paper Fig. 10)")
    ax.legend()
    fig.tight_layout()
    return fig


def position_figure(studies: list[PositionStudy], significance: float = 0.01) -> Figure:
    """The change of the feed-mode frequency from the first placement (the table centre) at each
    placement, in % — drawn from zero, with the threshold of practical significance (paper
    Table 11; the absolute values are in the table and the CSV)."""
    fig, axes = subplots(1, len(studies), figsize=(6 * len(studies), 4.2), squeeze=False)
    for ax, st in zip(axes[0], studies):
        labels = [f"({u:+.2f}, {v:+.2f})" for u, v in st.positions_m]
        color = SUPPORT_STYLE.get(st.support, {}).get("color")
        f0 = st.feed_mode_hz[0]
        change = 100.0 * (st.feed_mode_hz / f0 - 1.0)
        ax.bar(range(len(labels)), change, color=color, label=f"{st.support} (f = {f0:.2f} Hz at the centre)")
        ax.axhline(0.0, color="black", lw=0.8)
        for sign in (1, -1):
            ax.axhline(sign * 100 * significance, color="tab:red", ls=":", lw=1,
                       label=f"+-{100 * significance:g} %: practical significance" if sign == 1 else None)
        top = max(1.3 * 100 * significance, 1.3 * float(np.abs(change).max()))
        ax.set_ylim(-top, top)
        ax.set_xticks(range(len(labels)), labels, rotation=15)
        ax.set(xlabel="workpiece centre (u, v) from the table centre [m]",
               ylabel="feed-mode frequency change from the centre [%]",
               title=f"{st.support}: L = {st.spread_hz:.4f} Hz = {100 * st.spread_hz / f0:.2f} % of f")
        ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig


def map_figure(maps: list[SurfaceMap], machine: Machine) -> Figure:
    """Feed-mode frequency over the table surface with the table outline and the nut (Fig. 11)."""
    fig, axes = subplots(1, len(maps), figsize=(6.6 * len(maps), 4.8), squeeze=False)
    length, width = machine.table.size[0], machine.table.size[1]
    ox, oy = machine.table.nut_offset
    for ax, mp in zip(axes[0], maps):
        mesh = ax.pcolormesh(mp.u_m, mp.v_m, mp.feed_mode_hz, shading="auto", cmap="viridis")
        ax.contour(mp.u_m, mp.v_m, mp.feed_mode_hz, levels=8, colors="white", linewidths=0.6)
        bar = fig.colorbar(mesh, ax=ax, label="feed-mode frequency [Hz]")
        bar.formatter = ScalarFormatter(useOffset=False)  # absolute Hz, not "+1.019e2"
        bar.update_ticks()
        ax.add_patch(Rectangle((-length / 2, -width / 2), length, width, fill=False, ec="black",
                               lw=2, label="table outline"))
        ax.plot(ox, oy, "P", color="red", ms=12, mec="white", label="nut (under the table)")
        i, j = np.unravel_index(int(np.argmax(mp.feed_mode_hz)), mp.feed_mode_hz.shape)
        ax.plot(mp.u_m[j], mp.v_m[i], "*", color="gold", ms=14, mec="black", label="highest")
        f = mp.feed_mode_hz
        span = 100.0 * (f.max() - f.min()) / f.max()
        ax.set(xlabel="workpiece centre u (along x) [m]", ylabel="workpiece centre v (along y) [m]",
               title=f"{mp.support}, nut at s = {mp.stroke_m:g} m\ncolours span {f.max() - f.min():.3g} Hz "
                     f"= {span:.2f} % of f" + (" (negligible: < 1 %)" if span < 1.0 else ""),
               xlim=(-length / 2 - 0.03, length / 2 + 0.03), ylim=(-width / 2 - 0.03, width / 2 + 0.12))
        ax.set_aspect("equal")
        ax.legend(loc="upper center", ncol=3, fontsize=8, framealpha=0.9)
    fig.tight_layout()
    return fig


def convergence_figure(convergence: list[tuple[int, np.ndarray]], fe_hz: np.ndarray,
                       lumped_hz: np.ndarray, criterion: float, chosen: int | None = None) -> Figure:
    """Refined multibody vs FE: relative error of the first frequencies against N (log-log),
    the N chosen by convergence (``chosen``) marked."""
    fig, ax = subplots(figsize=(7, 4.4))
    n = np.array([c[0] for c in convergence])
    count = len(fe_hz)
    errors = np.array([np.abs(f[:count] / fe_hz - 1.0) for _, f in convergence])
    ax.loglog(n, errors.max(axis=1), "o-", color="tab:blue", label="refined multibody: worst of the first ten")
    ax.loglog(n, np.median(errors, axis=1), "s--", color="tab:green", label="refined multibody: median of the first ten")
    ax.axhline(criterion, color="tab:red", ls=":", label=f"criterion {100 * criterion:g} %")
    if chosen is not None:
        ax.axvline(chosen, color="0.4", ls="-.", lw=1.0,
                   label=f"chosen N = {chosen} (--segments auto: < {100 * AUTO_TOL:g} % from N to 2N)")
    paper = float(np.abs(lumped_hz[:count] / fe_hz - 1.0).max())
    ax.plot([3], [paper], "X", color="tab:orange", ms=10, label=f"paper's 3 blocks: {100 * paper:.0f} %")
    ax.set(xlabel="screw bodies N", ylabel="relative frequency error vs FE [-]",
           title="Convergence of the refined screw to the FE beam (ranked frequencies)")
    ticks = sorted({3, *n.tolist()})
    ax.set_xticks(ticks, [str(t) for t in ticks])
    ax.minorticks_off()
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def frf_figure(responses: list[FrequencyResponse], result: Analysis, layout: Layout) -> Figure:
    """|X/F| [m/N] and |F/X| [N/m] over f [Hz] on two log-log panels, natural frequencies marked."""
    fig = Figure(figsize=(9.0, 7.5), constrained_layout=True)
    top, bottom = fig.subplots(2, 1, sharex=True)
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
        # the stiffness axis in N/um, the unit of the legend and of the catalogues
        bottom.loglog(f, r.dynamic_stiffness_n_per_m / MICRO, color=colour, lw=1.5,
                      label=f"|F/X| along {r.direction}")
        bottom.axhline(r.static_stiffness_in_direction_n_per_m / MICRO, color=colour, lw=0.8, ls="-.",
                       label=f"static {r.direction}: {r.static_stiffness_in_direction_n_per_m / MICRO:.1f} N/um")
        bottom.plot([r.min_frequency_hz], [r.min_dynamic_stiffness_n_per_m / MICRO], "o", color=colour, ms=6,
                    label=f"min {r.direction}: {r.min_dynamic_stiffness_n_per_m / MICRO:.2f} N/um "
                          f"at {r.min_frequency_hz:.1f} Hz")
    top.set_ylabel("receptance |X/F| [m/N]")
    bottom.set_ylabel("dynamic stiffness |F/X| [N/um]")
    bottom.set_xlabel("frequency f [Hz]")
    bottom.set_xlim(f[0], f[-1])
    # plain hertz on the frequency axis, the minor ticks named at 2 and 5 only: matplotlib's own
    # "2x10^1 3x10^1 4x10^1" labels run into each other
    bottom.xaxis.set_major_formatter(FuncFormatter(_hertz_label))
    bottom.xaxis.set_minor_formatter(FuncFormatter(lambda x, _: _hertz_label(x) if _leading_digit(x) in (2, 5) else ""))
    # the corners left empty by the curves: below the receptance plateau, above the static stiffness
    for ax, corner in ((top, "lower left"), (bottom, "upper left")):
        ax.grid(True, which="major", lw=0.4, alpha=0.6)
        ax.grid(True, which="minor", lw=0.3, alpha=0.2)
        ax.legend(fontsize=8, loc=corner, framealpha=0.9)
    top.set_title(f"{describe(layout)}\nat the table's centre of gravity, modal damping "
                  f"zeta = {responses[0].zeta:g}", fontsize=10)
    return fig


def _leading_digit(x: float) -> int:
    return int(round(x / 10.0 ** np.floor(np.log10(x)))) if x > 0 else 0


def _hertz_label(x: float, _: object = None) -> str:
    """A frequency tick [Hz] as a plain number: 20, 500, 1000, 2e+04 (from 10 kHz, short)."""
    return f"{x:g}" if x > 0 else ""


def compare_figure(curves: dict[str, dict[str, StrokeSweep]]) -> Figure:
    """Static axial stiffness [N/um] and feed-mode frequency [Hz] over the stroke of several
    machines (colour) and both supports (line style)."""
    fig, (left, right) = subplots(1, 2, figsize=(13, 4.6))
    styles = {"fixed-fixed": "-", "fixed-floating": "--"}
    for i, (name, sweeps) in enumerate(curves.items()):
        colour = f"C{i}"
        for support, sw in sweeps.items():
            label = f"{name}, {support}"
            left.plot(sw.strokes_m, sw.static_axial_stiffness_n_per_m / MICRO, styles.get(support, "-"), color=colour,
                      label=label)
            right.plot(sw.strokes_m, sw.feed_mode_hz, styles.get(support, "-"), color=colour, label=label)
    left.set(xlabel="nut position s [m]", ylabel="static axial stiffness at the table [N/um]", ylim=(0, None))
    right.set(xlabel="nut position s [m]", ylabel="feed-mode frequency [Hz]", ylim=(0, None))
    right.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    return fig


def refined_figure(three, refined, segments: int) -> Figure:
    """The paper's studies on the three-block screw (solid) and on the refined screw of
    ``segments`` bodies (dashed), each support computed (colour): static stiffness and feed mode
    over the stroke, the feed mode against workpiece mass and at the placements (two PaperStudies)."""
    fig, axes = subplots(2, 2, figsize=(13, 8.4))
    for support, style in SUPPORT_STYLE.items():
        if support not in three.stroke:  # an axis without fixed-fixed: no curve, no legend entry
            continue
        colour = style["color"]
        for studies, line, label in ((three, "-", f"{support}, three blocks"),
                                     (refined, "--", f"{support}, N = {segments}")):
            sw, ms = studies.stroke[support], studies.mass[support]
            axes[0, 0].plot(sw.strokes_m, sw.static_axial_stiffness_n_per_m / MICRO, line, color=colour, label=label)
            axes[0, 1].plot(sw.strokes_m, sw.feed_mode_hz, line, color=colour, label=label)
            axes[1, 0].plot(ms.masses_kg, ms.feed_mode_hz, line, color=colour, label=label)
            ps = studies.position[support]
            axes[1, 1].plot(np.arange(1, len(ps.feed_mode_hz) + 1), ps.feed_mode_hz, line, color=colour,
                            marker=style["marker"], mfc="none" if line == "--" else colour, label=label)
    axes[0, 0].set(xlabel="nut position s [m]", ylabel="static axial stiffness [N/µm]", title="Stroke: static stiffness")
    axes[0, 1].set(xlabel="nut position s [m]", ylabel="feed-mode frequency [Hz]", title="Stroke: feed mode")
    axes[1, 0].set(xlabel="workpiece mass [kg]", ylabel="feed-mode frequency [Hz]", title="Workpiece mass")
    axes[1, 1].set(xlabel="placement (1: the table centre)", ylabel="feed-mode frequency [Hz]",
                   title="Workpiece placements")
    axes[1, 1].xaxis.set_major_locator(MaxNLocator(integer=True))
    axes[0, 1].legend(fontsize=8)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------ uncertainty
def uncertainty_bands_figure(data: dict) -> Figure:
    """Per mounting, the nominal static stiffness and feed mode over the stroke in their p5-p95
    band (``bs-pin uncertainty``'s JSON)."""
    supports = list(data["supports"])
    fig, axes = subplots(2, len(supports), figsize=(5.2 * len(supports), 6.4), constrained_layout=True, squeeze=False)
    for j, support in enumerate(supports):
        d = data["supports"][support]
        s = np.asarray(d["stroke_m"])
        style = SUPPORT_STYLE.get(support, dict(color="tab:green", marker="^"))
        for i, (key, scale, label) in enumerate((("static_axial_stiffness_n_per_m", 1.0 / MICRO, "static axial stiffness [N/µm]"),
                                                 ("feed_mode_hz", 1.0, "feed-mode frequency [Hz]"))):
            ax = axes[i, j]
            band = d[key]
            ax.fill_between(s, scale * np.asarray(band["p5"]), scale * np.asarray(band["p95"]), color=style["color"],
                            alpha=0.25, label="p5 - p95")
            ax.plot(s, scale * np.asarray(band["p50"]), color=style["color"], ls="--", lw=1, label="median")
            ax.plot(s, scale * np.asarray(band["nominal"]), color=style["color"], marker=style["marker"], ms=3,
                    lw=1.5, label="nominal")
            ax.set_ylabel(label)
            ax.set_xlabel("nut position s [m]")
            ax.set_title(f"{support}", fontsize=10)
            ax.legend(fontsize=8)
    fig.suptitle(f"Uncertainty bands over the stroke ({data['samples']} samples)")
    return fig


def sobol_figure(data: dict) -> Figure:
    """First-order and total Sobol' indices, with their 95 % intervals, of the minimum static
    stiffness and the minimum feed mode over the stroke, per mounting."""
    supports = list(data["supports"])
    keys = (("min_static_axial_stiffness_n_per_m", "minimum static stiffness"), ("min_feed_mode_hz", "minimum feed mode"))
    fig, axes = subplots(len(supports), 2, figsize=(10, 2.8 + 1.6 * len(supports)), constrained_layout=True, squeeze=False)
    for i, support in enumerate(supports):
        for j, (key, label) in enumerate(keys):
            s = data["supports"][support]["sobol"][key]
            names = list(s["S1"])
            x = np.arange(len(names))
            ax = axes[i, j]
            ax.bar(x - 0.2, [s["S1"][n] for n in names], 0.4, yerr=[s["S1_conf"][n] for n in names], capsize=3,
                   color="tab:blue", label="first order S1")
            ax.bar(x + 0.2, [s["ST"][n] for n in names], 0.4, yerr=[s["ST_conf"][n] for n in names], capsize=3,
                   color="tab:orange", label="total ST")
            ax.set_xticks(x, names, rotation=20, fontsize=8)
            top = max([s["ST"][n] + s["ST_conf"][n] for n in names] + [s["S1"][n] + s["S1_conf"][n] for n in names])
            ax.set_ylim(0.0, max(1.05, 1.05 * top))
            ax.set_ylabel("Sobol' index [-]")
            ax.set_title(f"{support}: {label}", fontsize=10)
            ax.legend(fontsize=8)
    fig.suptitle("What matters: Sobol' indices with bootstrap 95 % intervals")
    return fig
