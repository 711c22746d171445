"""Figures and the page of a calibration and of an EMA: matplotlib's object API (no pyplot), the
house style of :mod:`bs_pin.report.plots`; the page is written whole with ``io_files``."""

from __future__ import annotations

import html
import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .files import atomic_write_text, save_figure, staged_folder
from ..measured.calibration import Calibration, calibration_json
from ..measured.ema import EmaResult
from .plots import subplots


# -------------------------------------------------------------------------------- EMA
def stability_figure(result: EmaResult) -> Figure:
    """The stability diagram: every physical pole by model order (stable ones filled), the picked
    modes as vertical lines, over the sum of the measured |FRF|."""
    fig, ax = subplots(figsize=(9, 5))
    for o in result.orders:
        ax.plot(o.frequencies_hz[~o.stable], np.full((~o.stable).sum(), o.order), "x", color="0.6", ms=4)
        ax.plot(o.frequencies_hz[o.stable], np.full(o.stable.sum(), o.order), "o", color="tab:blue", ms=4)
    for f in result.frequencies_hz:
        ax.axvline(f, color="tab:red", lw=0.8, alpha=0.7)
    ax.plot([], [], "x", color="0.6", label="pole")
    ax.plot([], [], "o", color="tab:blue", label="stable (frequency and damping)")
    ax.plot([], [], "-", color="tab:red", label="picked mode")
    ax.set(xlabel="frequency [Hz]", ylabel="model order", xlim=result.band_hz,
           title="Stability diagram (LSCF)")
    twin = ax.twinx()
    f = result.measured.frequencies_hz[result.band_lines]
    twin.semilogy(f, np.sum(np.abs(result.measured.frf[:, result.band_lines]), axis=0), color="0.3", lw=0.8)
    twin.set_ylabel(f"sum of |FRF| ({result.measured.form})")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


def reconstruction_figure(result: EmaResult, labels: list[str] | None = None, most: int = 4) -> Figure:
    """Measured and reconstructed (LSFD) FRFs of the strongest responses, magnitude and phase."""
    f = result.measured.frequencies_hz[result.band_lines]
    h = result.measured.frf[:, result.band_lines]
    strongest = np.argsort(-np.max(np.abs(h), axis=1))[:most]
    fig, axes = subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for k, i in enumerate(strongest):
        color = f"C{k}"
        name = labels[i] if labels else f"response {i + 1}"
        axes[0].semilogy(f, np.abs(h[i]), color=color, lw=1.2, label=f"{name} measured")
        axes[0].semilogy(f, np.abs(result.reconstructed[i]), "--", color=color, lw=1.0, label=f"{name} reconstructed")
        axes[1].plot(f, np.degrees(np.angle(h[i])), color=color, lw=1.2)
        axes[1].plot(f, np.degrees(np.angle(result.reconstructed[i])), "--", color=color, lw=1.0)
    for fn in result.frequencies_hz:
        for ax in axes:
            ax.axvline(fn, color="0.5", lw=0.6, alpha=0.6)
    axes[0].set(ylabel=f"|FRF| ({result.measured.form})", title="Measured vs reconstructed FRFs (LSFD)")
    axes[1].set(xlabel="frequency [Hz]", ylabel="phase [deg]")
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------ calibration
def residual_figure(result: Calibration) -> Figure:
    """Relative frequency error of every measured mode before and after the fit."""
    fig, ax = subplots(figsize=(9, 4.4))
    x = np.arange(len(result.residuals))
    ax.bar(x - 0.2, [r.initial_error_pct for r in result.residuals], 0.4, color="0.6",
           label=f"initial (rms {result.rms_before_pct:.3g} %)")
    ax.bar(x + 0.2, [r.error_pct for r in result.residuals], 0.4, color="tab:blue",
           label=f"updated (rms {result.rms_after_pct:.3g} %)")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set(xlabel="measured mode (modal-table row)", ylabel="model / measured - 1 [%]",
           title="Frequency residuals before and after calibration")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def correlation_figure(result: Calibration) -> Figure:
    """The parameter correlation matrix, values written in the cells."""
    n = len(result.names)
    fig, ax = subplots(figsize=(1.0 + 0.75 * n, 0.6 + 0.65 * n))
    ax.grid(False)
    image = ax.imshow(np.nan_to_num(result.correlation), vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(n), result.names, rotation=60, ha="right", fontsize=8)
    ax.set_yticks(range(n), result.names, fontsize=8)
    for i in range(n):
        for j in range(n):
            value = result.correlation[i, j]
            ax.text(j, i, "-" if not math.isfinite(value) else f"{value:.2f}", ha="center", va="center",
                    fontsize=7, color="white" if abs(np.nan_to_num(value)) > 0.6 else "black")
    fig.colorbar(image, ax=ax, label="correlation")
    ax.set_title("Parameter correlation")
    fig.tight_layout()
    return fig


def mac_figure(result: Calibration, most: int = 4) -> Figure | None:
    """MAC of the measured shapes against the updated model's modes, per configuration."""
    tables = result.mac[:most]
    if not tables:
        return None
    fig, axes = subplots(1, len(tables), figsize=(4.2 * len(tables), 4.0), squeeze=False)
    for ax, (config, measured, model, mac) in zip(axes[0], tables):
        ax.grid(False)
        ax.imshow(mac, vmin=0, vmax=1, cmap="viridis", aspect="auto")
        ax.set_xticks(range(len(model)), [f"{f:.0f}" for f in model], rotation=90, fontsize=7)
        ax.set_yticks(range(len(measured)), [f"{f:.0f}" for f in measured], fontsize=7)
        ax.set(xlabel="model mode [Hz]", ylabel="measured mode [Hz]")
        ax.set_title(config.describe(), fontsize=8)
    fig.tight_layout()
    return fig


def _table(header: list[str], rows: list[list[str]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def report_html(result: Calibration, measured_from: str, has_mac: bool) -> str:
    params = [[p.name, p.unit, f"{p.initial:.4g}", f"{p.value:.4g}", f"{p.value / p.initial:.3f}",
               f"{p.ci95[0]:.4g} .. {p.ci95[1]:.4g}", p.verdict] for p in result.parameters]
    combos = [[c.description, f"x{c.factor95:.3g}", f"{c.separate_by} (|r| -> {c.correlation_after:.2f})"]
              for c in result.combinations]
    pairs = [[a, b, f"{r:+.3f}"] for a, b, r in result.correlated_pairs]
    residuals = [[r.row.configuration.describe(), r.row.mode or "-", f"{r.measured_hz:.3f}", f"{r.initial_hz:.3f}",
                  f"{r.updated_hz:.3f}", f"{r.error_pct:+.3f}", f"#{r.model_mode}",
                  "-" if r.mac is None else f"{r.mac:.3f}"] for r in result.residuals]
    sv = ", ".join(f"{s:.3g}" for s in result.singular_values)
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>bs-pin calibration</title>",
        "<style>body{font-family:sans-serif;max-width:72em;margin:2em auto}table{border-collapse:collapse;"
        "margin:1em 0}td,th{border:1px solid #bbb;padding:2px 8px;font-size:90%}th{background:#eee}</style>",
        "</head><body>",
        f"<h1>Calibration of {html.escape(result.machine.name)}</h1>",
        f"<p>Measured modes: {html.escape(measured_from)} ({len(result.residuals)} modes, "
        f"{len({r.row.configuration for r in result.residuals})} configurations). RMS frequency error "
        f"{result.rms_before_pct:.3g} % before, {result.rms_after_pct:.3g} % after; residual standard "
        f"deviation {result.sigma_pct:.3g} % with {result.dof} degrees of freedom. "
        f"{result.agreeing_starts} of {len(result.starts)} starts reached the best fit.</p>",
        "<h2>Identified values against the catalogue values</h2>",
        _table(["parameter", "unit", "catalogue", "identified", "ratio", "95 % interval", "verdict"], params),
    ]
    if combos:
        parts += ["<h2>What the data determine instead</h2>",
                  _table(["combination", "95 % interval (factor)", "what would separate them"], combos)]
    if pairs:
        parts += ["<h2>Strongly correlated pairs (|r| &gt; 0.8)</h2>", _table(["parameter", "parameter", "r"], pairs)]
    parts += [f"<p>Singular values of the scaled Jacobian (d residual / d ln p): {sv}.</p>",
              "<h2>Residuals</h2><img src='residuals.png' alt='residuals'>",
              "<h2>Correlation matrix</h2><img src='correlation.png' alt='correlation'>"]
    if has_mac:
        parts.append("<h2>MAC of the measured shapes</h2><img src='mac.png' alt='MAC'>")
    parts += ["<h2>Every measured mode</h2>",
              _table(["configuration", "label", "measured [Hz]", "initial [Hz]", "updated [Hz]", "error [%]",
                      "model mode", "MAC"], residuals),
              "<p>Files: <a href='calibration.json'>calibration.json</a>, "
              "<a href='updated.toml'>updated.toml</a>.</p></body></html>"]
    return "\n".join(parts)


def write_calibration_report(folder: str | Path, result: Calibration, measured_from: str, toml_text: str) -> Path:
    """The report folder (replaced whole): index.html, the figures, calibration.json, updated.toml."""
    import json

    folder = Path(folder)
    with staged_folder(folder) as stage:
        save_figure(residual_figure(result), stage / "residuals.png")
        save_figure(correlation_figure(result), stage / "correlation.png")
        mac = mac_figure(result)
        if mac is not None:
            save_figure(mac, stage / "mac.png")
        atomic_write_text(stage / "calibration.json", json.dumps(calibration_json(result), indent=2))
        atomic_write_text(stage / "updated.toml", toml_text)
        atomic_write_text(stage / "index.html", report_html(result, measured_from, mac is not None))
    return folder / "index.html"


__all__ = ["stability_figure", "reconstruction_figure", "residual_figure", "correlation_figure", "mac_figure",
           "report_html", "write_calibration_report"]
