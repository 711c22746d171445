"""Writing the studies out: CSV (units in the header), PNG figures, JSON, Markdown and HTML.

``write_report`` is the main job (``bs-pin report``): every study of the paper, the
sensitivity statistics, the seven findings decided by rule, and the cross-check summary.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..solvers.frf import FrequencyResponse
from .files import atomic_write_text, save_figure, write_csv
from ..model.machine import SUPPORTS, Machine, resolved_values
from ..model.rules import unit_of
from ..studies.crosscheck import TOLERANCE, Comparison
from ..studies.findings import decide_findings
from ..studies.paper import (
    NOT_FIXED_FIXED,
    REFINED_BESIDE,
    Difference,
    Headline,
    MassSweep,
    PaperStudies,
    PositionStudy,
    StrokeSweep,
    StudyPlan,
    SurfaceMap,
)
from ..studies.validation import (
    FEED_CRITERION,
    REFINED_CRITERION,
    ContactSpread,
    Validation,
    ValidationSet,
)
from ..model.units import engineering
from . import plots
from .text import MICRO


# ------------------------------------------------------------------------- CSV files
def write_stroke_csv(path: Path, sweeps: list[StrokeSweep]) -> Path:
    n_low = sweeps[0].lowest_frequencies_hz.shape[1]
    header = (["support", "stroke_m", "static_axial_stiffness_n_per_um", "feed_mode_hz", "feed_mode_number"]
              + [f"mode{j + 1}_hz" for j in range(n_low)] + [f"mode{j + 1}_kind" for j in range(n_low)])
    rows = [[sw.support, float(s), float(k / 1e6), float(f), _number(sw, i), *map(float, low), *kinds]
            for sw in sweeps
            for i, (s, k, f, low, kinds) in enumerate(zip(sw.strokes_m, sw.static_axial_stiffness_n_per_m,
                                                          sw.feed_mode_hz, sw.lowest_frequencies_hz, sw.lowest_kinds))]
    return write_csv(path, header, rows)


def _number(sweep: StrokeSweep | MassSweep, i: int) -> int | str:
    """The feed mode's number at point i (empty where a sweep did not keep it)."""
    return "" if sweep.feed_mode_number is None else int(sweep.feed_mode_number[i])


def feed_switch_text(sweep: StrokeSweep | MassSweep, axis: np.ndarray, what: str, unit: str) -> str:
    """Where a sweep's feed mode becomes another mode, in words (empty: nowhere)."""
    lead = f"{what} " if what else ""
    parts = [f"between {lead}{axis[s['index'] - 1]:.4g} and {axis[s['index']]:.4g} {unit} the feed mode changes from "
             f"mode {s['from_number']} ({s['from_hz']:.1f} Hz) to mode {s['to_number']} ({s['to_hz']:.1f} Hz), "
             f"MAC {s['mac']:.2f}" for s in sweep.feed_switches]
    return (f"{sweep.support}: " + "; ".join(parts) + " (another mode, not a crossing: the curve jumps there)") if parts else ""


def write_mass_csv(path: Path, sweeps: list[MassSweep]) -> Path:
    rows = [[sw.support, sw.stroke_m, float(m), float(f), _number(sw, i)]
            for sw in sweeps for i, (m, f) in enumerate(zip(sw.masses_kg, sw.feed_mode_hz))]
    return write_csv(path, ["support", "stroke_m", "workpiece_mass_kg", "feed_mode_hz", "feed_mode_number"], rows)


def write_position_csv(path: Path, studies: list[PositionStudy]) -> Path:
    rows = [[st.support, st.stroke_m, float(u), float(v), float(f)]
            for st in studies for (u, v), f in zip(st.positions_m, st.feed_mode_hz)]
    return write_csv(path, ["support", "stroke_m", "workpiece_u_m", "workpiece_v_m", "feed_mode_hz"], rows)


def write_map_csv(path: Path, maps: list[SurfaceMap]) -> Path:
    rows = [[mp.support, mp.stroke_m, float(u), float(v), float(mp.feed_mode_hz[i, j])]
            for mp in maps for i, v in enumerate(mp.v_m) for j, u in enumerate(mp.u_m)]
    return write_csv(path, ["support", "stroke_m", "workpiece_u_m", "workpiece_v_m", "feed_mode_hz"], rows)


def write_crosscheck_csv(path: Path, rows: list[Comparison]) -> Path:
    return write_csv(path, ["support", "stroke_m", "workpiece", "rel_diff_mass", "rel_diff_stiffness",
                            "rel_diff_frequencies", "rel_diff_static_stiffness", "feed_mode_hz",
                            "static_axial_stiffness_n_per_um"],
                     [[r.support, r.stroke, r.workpiece, r.mass, r.stiffness, r.frequencies,
                       r.static_stiffness, r.feed_mode_hz, r.static_axial_stiffness_n_per_m / 1e6]
                      for r in rows])


# ------------------------------------------------------------------------ JSON files
def write_frf_csv(path: Path, responses: list[FrequencyResponse]) -> Path:
    """One row per frequency: f [Hz], then per direction |X/F| [m/N], phase [deg], |F/X| [N/m]."""
    header = ["frequency_hz"]
    columns: list[np.ndarray] = [responses[0].frequencies_hz]
    for r in responses:
        header += [f"receptance_m_per_n_{r.direction}", f"phase_deg_{r.direction}",
                   f"dynamic_stiffness_n_per_m_{r.direction}"]
        columns += [np.abs(r.receptance_m_per_n), np.degrees(np.angle(r.receptance_m_per_n)),
                    r.dynamic_stiffness_n_per_m]
    return write_csv(path, header, ([float(v) for v in row] for row in np.column_stack(columns)))


def sensitivity_json(studies: PaperStudies) -> dict:
    """The contents of ``sensitivity.json`` (paper Tables 8-11)."""
    ms = studies.mass_sensitivity
    # without fixed-fixed (a radial-only far bearing) its values and the test are null, and say why
    pa, pb = studies.position.get("fixed-fixed"), studies.position["fixed-floating"]
    out = {
        "mass": {"stroke_m": next(iter(studies.mass.values())).stroke_m,
                 "masses_kg": ms.masses_kg.tolist(), "H_a": _listed(ms.h_a), "H_b": _listed(ms.h_b),
                 "mean_H_a": ms.mean_h_a, "mean_H_b": ms.mean_h_b, "t": ms.t, "df": ms.df, "p": ms.p,
                 "test": "paired t-test, one-tailed, alternative mean(H_a - H_b) < 0"},
        "position": {"stroke_m": pb.stroke_m, "positions_m": [list(p) for p in pb.positions_m],
                     "f_a_hz": None if pa is None else pa.feed_mode_hz.tolist(), "f_b_hz": pb.feed_mode_hz.tolist(),
                     "L_a": None if pa is None else pa.spread_hz, "L_b": pb.spread_hz, "unit_L": "Hz"},
    }
    if pa is None:
        out["not_evaluated"] = {"fixed-fixed": NOT_FIXED_FIXED}
    return out


def _listed(values: np.ndarray | None) -> list[float] | None:
    return None if values is None else values.tolist()


# ---------------------------------------------------------------------- the report
@dataclass
class ReportFiles:
    """What a report wrote, relative to its folder."""

    out_dir: Path
    figures: dict[str, tuple[str, str]] = field(default_factory=dict)  # key -> (file, caption)
    tables: dict[str, str] = field(default_factory=dict)  # key -> csv file


def write_study_files(out: Path, studies: PaperStudies, machine: Machine,
                      refined: dict[str, StrokeSweep] | None = None) -> ReportFiles:
    """CSV and PNG of every study; the stroke figure's mode-kind panel from ``refined`` (the
    refined screw's stroke sweeps) when given."""
    files = ReportFiles(out)
    both = studies.supports  # both, or fixed-floating alone
    which = "both supports" if len(both) == len(SUPPORTS) else f"{both[0]} only"
    write_stroke_csv(out / "stroke.csv", [studies.stroke[s] for s in both])
    write_mass_csv(out / "mass.csv", [studies.mass[s] for s in both])
    write_position_csv(out / "position.csv", [studies.position[s] for s in both])
    write_map_csv(out / "map.csv", [studies.surface[s] for s in both])
    files.tables.update(stroke="stroke.csv", mass="mass.csv", position="position.csv", map="map.csv")
    figures = {
        "stroke": (plots.stroke_figure([studies.stroke[s] for s in both],
                                       [refined[s] for s in both] if refined else None),
                   "Static axial stiffness at the table, feed-mode frequency and the lowest modes "
                   f"(by kind) as the nut travels, {which}."),
        "mass": (plots.mass_figure([studies.mass[s] for s in both], tuple(studies.mass_sensitivity.masses_kg)),
                 "Feed-mode frequency against workpiece mass, cube at the table centre; dotted "
                 "lines: the masses of the sensitivity table."),
        "position": (plots.position_figure([studies.position[s] for s in both]),
                     f"Feed-mode frequency with the {machine.workpiece.mass:g} kg cube at five "
                     "placements; L is the spread."),
        "map": (plots.map_figure([studies.surface[s] for s in both], machine),
                f"Feed-mode frequency over the table surface with the {machine.workpiece.mass:g} kg "
                "cube centred at each point; black: table outline, red: nut, star: highest."),
    }
    switches = {"stroke": [feed_switch_text(studies.stroke[s], studies.stroke[s].strokes_m, "s =", "m") for s in both],
                "mass": [feed_switch_text(studies.mass[s], studies.mass[s].masses_kg, "", "kg") for s in both]}
    for key, (fig, caption) in figures.items():
        save_figure(fig, out / f"{key}.png")
        said = [t for t in switches.get(key, []) if t]
        files.figures[key] = (f"{key}.png", caption + (" **The feed mode changes identity**: " + "; ".join(said) + "."
                                                       if said else ""))
    return files


def _fmt(x: float, digits: int = 4) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}g}"


def _value_text(value) -> str:
    """A machine value as a reader wants it: 2.06e+11, not 206000000000.0."""
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "[" + ", ".join(_value_text(v) for v in value) + "]"
    return str(value)


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown pipe table (``|`` inside a cell escaped)."""
    return _markdown_table(header, rows)


def _markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A pipe table; a "|" inside a cell (|H_a|) is escaped so it does not split the cell."""
    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    return "\n".join([line(header), "|" + "---|" * len(header)] + [line(r) for r in rows])


def _cells(line: str) -> list[str]:
    """The cells of a pipe-table line, honouring escaped pipes."""
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]


def headline_section(heads: dict[str, Headline], findings: list[dict]) -> tuple[str, str]:
    """The first screen: how stiff, how fast, where weakest, per support; the findings in a line each."""
    def at(pair: tuple[float, float], scale: float = 1.0, digits: int = 1) -> str:
        value, stroke = pair
        return "–" if not math.isfinite(value) else f"{value / scale:.{digits}f} at s = {stroke:.3g} m"

    rows = []
    for support, h in heads.items():
        rows.append([support, at(h.stiffness_min, 1e6), at(h.stiffness_max, 1e6), at(h.feed_min, 1.0, 2),
                     at(h.feed_max, 1.0, 2), at(h.first_lateral, 1.0, 1), at(h.first_torsion, 1.0, 1)])
    segments = next(iter(heads.values())).segments
    verdict = {True: "holds", False: "does not hold", None: "not evaluated"}
    def small(f: dict) -> str:
        return " *(the effect is negligible: below 1 %)*" if f.get("practically_significant") is False else ""

    lines = [f"- **{verdict[f['holds']]}** — {f['statement']}{small(f)}" for f in findings]
    return ("Summary", "Over the whole stroke, per support. Static stiffness along x at the table in N/µm, "
            "natural frequencies in Hz, s the nut position where each occurs (the weakest place is the "
            f"minimum). The lowest lateral and torsional modes use a refined screw of {segments} bodies "
            "(the paper's three-block screw misses them, see the validation).\n\n"
            + _markdown_table(["support", "lowest stiffness [N/µm]", "highest stiffness [N/µm]",
                               "lowest feed mode [Hz]", "highest feed mode [Hz]", "lowest lateral mode [Hz]",
                               "lowest torsional mode [Hz]"], rows)
            + "\n\nThe paper's findings on this machine:\n\n" + "\n".join(lines))


def machine_section(machine: Machine) -> tuple[str, str]:
    """The machine's values as people read them (N/µm, mm, kg), grouped by component, with their source."""
    rows = []
    for key, value in resolved_values(machine).items():
        base = key.split("[")[0]
        unit = unit_of(base)
        shown = engineering(float(value), unit) if isinstance(value, float) and unit != "-" else str(value)
        rows.append([key, shown, machine.source(base)])
    return ("Machine", f"Machine `{machine.name}`, in engineering units (SI values in `bs-pin machine show "
            "--json`).\n\n" + _markdown_table(["value", "", "source"], rows))


def provenance_section(provenance: dict[str, str]) -> tuple[str, str]:
    return ("Provenance", _markdown_table(["", ""], [[k, f"`{v}`" if k in ("command", "sha256") else str(v)]
                                                     for k, v in provenance.items()]))


def report_sections(machine: Machine, studies: PaperStudies, findings: list[dict],
                    crosscheck_rows: list[Comparison], files: ReportFiles,
                    extra_sections: list[tuple[str, str]] = (),
                    heads: dict[str, Headline] | None = None) -> list[tuple[str, str]]:
    """(title, Markdown body) of every report section."""
    sections: list[tuple[str, str]] = []
    if heads:
        sections.append(headline_section(heads, findings))
    sections.append(machine_section(machine))
    supports = studies.supports
    if studies.plan is not None:
        # said once, here: the one mounting an axis with a radial-only far bearing takes
        mounted = ([] if len(supports) == len(SUPPORTS) else
                   [f"mountings: {supports[0]} (fixed-supported) only, not the paper's two: {NOT_FIXED_FIXED}"])
        sections.append(("What the studies use", "The paper's studies on this machine, each value from the "
                         "machine's `[studies]` table, the command line or the paper's proportions:\n\n"
                         + "\n".join(f"- {note}" for note in mounted + list(studies.plan.notes))))
    body = []
    for key, (png, caption) in files.figures.items():
        body.append(f"![{key}]({png})\n\n*{caption}* Data: [{files.tables[key]}]({files.tables[key]})")
    sections.append(("Figures", "\n\n".join(body)))
    ms = studies.mass_sensitivity
    f0 = {s: studies.mass[s].feed_mode_hz[0] for s in studies.mass}
    # the tables' columns of the mountings computed: H_a / f_a are fixed-fixed's, H_b / f_b fixed-floating's
    h = {s: v for s, v in (("fixed-fixed", ms.h_a), ("fixed-floating", ms.h_b)) if v is not None}
    mean = {s: float(v.mean()) for s, v in h.items()}
    sens_rows = [[f"{m:g}", f"{m / machine.table.mass:.3f}", *(_fmt(float(h[s][i])) for s in h)]
                 for i, m in enumerate(ms.masses_kg)]
    sens_rows.append(["mean", "", *(_fmt(mean[s]) for s in h)])
    letter = {"fixed-fixed": "a", "fixed-floating": "b"}
    test = (f"Paired t-test, one-tailed, alternative mean(H_a − H_b) < 0: t = {ms.t:.4f}, df = {ms.df}, "
            f"p = {ms.p:.3e}." if ms.p is not None else f"No paired t-test of H_a against H_b: {NOT_FIXED_FIXED}.")
    sections.append(("Sensitivity to workpiece mass (paper Tables 8–10)",
                     f"Nut at s = {next(iter(studies.mass.values())).stroke_m:g} m, cube at the table centre; "
                     "f₀ = " + ", ".join(f"{f0[s]:.3f} Hz ({s})" for s in supports)
                     + ". Δm = m/m_table, H = ((f − f₀)/f₀)/Δm.\n\n"
                     + _markdown_table(["m_w [kg]", "Δm", *(f"H_{letter[s]} ({s})" for s in h)], sens_rows)
                     + f"\n\n{test}"))
    placed = [studies.position[s] for s in supports]
    pos_rows = [[f"({u:+.2f}, {v:+.2f})", *(f"{st.feed_mode_hz[i]:.4f}" for st in placed)]
                for i, (u, v) in enumerate(placed[0].positions_m)]
    pos_rows.append(["L = f_max − f_min", *(f"{st.spread_hz:.4f}" for st in placed)])
    sections.append(("Sensitivity to workpiece position (paper Table 11)",
                     _markdown_table(["(u, v) [m]", *(f"f_{letter[s]} [Hz] {s}" for s in supports)], pos_rows)))
    for title, text in extra_sections:
        sections.append((title, text))
    worst = max(r.worst for r in crosscheck_rows)
    sections.append(("Cross-check: multibody vs lumped",
                     f"{len(crosscheck_rows)} configurations (stroke × support × workpiece); largest relative "
                     f"difference on M, K, every frequency and the static stiffness: {worst:.2e} "
                     f"(tolerance {TOLERANCE:.0e}: {'PASS' if worst <= TOLERANCE else 'FAIL'}). "
                     "Data: [crosscheck.csv](crosscheck.csv)"))
    finding_rows = [[str(f["id"]), f["statement"],
                     {True: "holds", False: "does not hold", None: "not evaluated"}[f["holds"]], f["evidence"]]
                    for f in findings]
    sections.append(("Findings", "Each decided from the data above by the stated rule "
                     "([findings.json](findings.json)).\n\n"
                     + _markdown_table(["#", "finding", "verdict", "evidence"], finding_rows)))
    return sections


def markdown_document(title: str, sections: list[tuple[str, str]]) -> str:
    return f"# {title}\n\n" + "\n\n".join(f"## {t}\n\n{body}" for t, body in sections) + "\n"


def html_document(title: str, sections: list[tuple[str, str]]) -> str:
    """A self-contained HTML rendering of the Markdown sections (tables, images, links, text)."""
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;"
             "color:#222}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;"
             "padding:3px 8px;text-align:left;vertical-align:top}th{background:#eee}img{max-width:100%}"
             "figcaption{font-style:italic;color:#444}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>"]
    for heading, body in sections:
        parts.append(f"<h2>{html.escape(heading)}</h2>")
        parts.append(_markdown_to_html(body))
    parts.append("</body></html>")
    return "\n".join(parts)


def _inline(text: str) -> str:
    text = html.escape(text, quote=False)
    text = re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r"<a href='\2'>\1</a>", text)
    text = re.sub(r"`([^`]+)`", r"<code>\1</code>", text)
    text = re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", text)  # before the single stars
    return re.sub(r"\*([^*]+)\*", r"<em>\1</em>", text)


def _markdown_to_html(body: str) -> str:
    """The small Markdown subset the report uses: paragraphs, pipe tables, images, lists."""
    out = []
    for block in body.split("\n\n"):
        lines = block.strip().splitlines()
        if not lines:
            continue
        if lines[0].startswith("|"):
            header = _cells(lines[0])
            rows = [_cells(line) for line in lines[2:]]
            out.append("<table><tr>" + "".join(f"<th>{_inline(h)}</th>" for h in header) + "</tr>"
                       + "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in rows)
                       + "</table>")
        elif all(line.startswith("- ") for line in lines):
            out.append("<ul>" + "".join(f"<li>{_inline(line[2:])}</li>" for line in lines) + "</ul>")
        elif (image := re.fullmatch(r"!\[([^\]]*)\]\(([^)]+)\)", lines[0])):
            src, alt = (html.escape(x, quote=True) for x in (image.group(2), image.group(1)))
            out.append(f"<figure><img src='{src}' alt='{alt}'></figure>")
        else:
            out.append("<p>" + _inline(" ".join(lines)) + "</p>")
    return "\n".join(out)


def write_report(out: Path, machine: Machine, studies: PaperStudies, crosscheck_rows: list[Comparison],
                 extra_sections: list[tuple[str, str]] = (), fe_feed_error: float | None = None,
                 heads: dict[str, Headline] | None = None,
                 provenance: dict[str, str] | None = None,
                 refined: dict[str, StrokeSweep] | None = None) -> ReportFiles:
    """Write the whole report into ``out``: CSV, PNG, findings.json, sensitivity.json,
    provenance.json, headline.json, index.md/html. ``provenance`` (version, machine file and its
    SHA-256, screw refinement, date, command line) goes into the page and every JSON object."""
    out.mkdir(parents=True, exist_ok=True)
    files = write_study_files(out, studies, machine, refined)
    write_crosscheck_csv(out / "crosscheck.csv", crosscheck_rows)
    findings = decide_findings(studies, machine.table.nut_offset, fe_feed_error=fe_feed_error)
    atomic_write_text(out / "findings.json", json.dumps(findings, indent=2) + "\n")
    sensitivity = sensitivity_json(studies)
    if provenance:
        sensitivity["provenance"] = provenance
        atomic_write_text(out / "provenance.json", json.dumps(provenance, indent=2) + "\n")
    atomic_write_text(out / "sensitivity.json", json.dumps(sensitivity, indent=2) + "\n")
    if heads:
        atomic_write_text(out / "headline.json", json.dumps(
            {"units": {"stiffness": "N/m", "frequency": "Hz", "stroke": "m"},
             **({"provenance": provenance} if provenance else {}),
             "supports": {s: dataclasses.asdict(h) for s, h in heads.items()}}, indent=2) + "\n")
    sections = report_sections(machine, studies, findings, crosscheck_rows, files, list(extra_sections), heads)
    if provenance:
        sections.append(provenance_section(provenance))
    title = f"bs_pin report — {machine.name}"
    atomic_write_text(out / "index.md", markdown_document(title, sections))
    atomic_write_text(out / "index.html", html_document(title, sections))
    return files


def write_convergence_png(v: Validation | ValidationSet, path: str | Path) -> Path:
    """The convergence plot of a validation (error vs N, the paper's N = 3 marked), as PNG: of
    the primary (lead-nut) validation for a set, against the FE frequencies of its table's row at
    the middle stroke (its ``convergence_support``, no workpiece)."""
    if isinstance(v, ValidationSet):
        v = v.primary
    return save_figure(plots.convergence_figure(v.convergence, v.fe_reference_hz, v.lumped_reference_hz,
                                                REFINED_CRITERION, v.segments), path)


NUT_TITLES = {"lead": "lead-coupled nut (the studies' nut)", "diagonal": "diagonal nut (the paper's literal K_n)"}


def _validation_table(v: Validation) -> str:
    rows = [[r.support, f"{r.stroke_m:.2f}", f"{r.workpiece_kg:g}", f"{r.fe_feed_hz:.2f}", f"{r.lumped_feed_hz:.2f}",
             f"{100 * r.feed_error_lumped:.2f} %", f"{r.refined_feed_hz:.2f}", f"{r.fe_flexible_nut_feed_hz:.2f}",
             f"{100 * r.refined_errors.max():.2f} %", f"{100 * r.lumped_errors.max():.0f} %"] for r in v.rows]
    return _markdown_table(["support", "s [m]", "workpiece [kg]", "feed FE [Hz]", "feed lumped [Hz]", "error",
                            f"feed refined N={v.segments} [Hz]", "feed FE, flexible nut [Hz]",
                            "10 modes: refined vs FE", "10 modes: 3-block vs FE"], rows)


def _contact_table(c: ContactSpread) -> str:
    rows = [[r.support, f"{r.stroke_m:.2f}", *(f"{r.feed_hz[k]:.2f}" for k in ("rigid", "centre", "distributed")),
             f"{100 * r.feed_spread:.2f} %", *(f"{r.fe_feed_hz[k]:.2f}" for k in ("rigid", "centre", "distributed")),
             *(f"{r.lateral_hz[k]:.1f}" for k in ("rigid", "centre", "distributed")), f"{100 * r.lateral_spread:.1f} %"]
            for r in c.rows]
    return _markdown_table(["support", "s [m]", "feed rigid [Hz]", "feed centre", "feed distributed", "spread",
                            "FE feed rigid", "FE centre", "FE distributed", "1st lateral rigid [Hz]",
                            "1st lateral centre", "1st lateral distributed", "spread"], rows)


def validation_section(v: Validation | ValidationSet, png: str | None) -> tuple[str, str]:
    """The report's validation section (Markdown): the lead nut's table first (the primary
    validation, which decides finding 7), then the diagonal nut's and the nut-contact spread."""
    primary = v.primary if isinstance(v, ValidationSet) else v
    feed, refined = primary.max_feed_error_lumped_vs_fe, primary.max_error_refined_vs_fe_first10
    text = (f"The paper's three-block lumped model, the refined multibody screw (N = {primary.segments} rigid "
            f"bodies, chosen by convergence as `--segments auto` chooses it: {primary.segments_rule}) and an independent OpenSees finite-element model (beam "
            "screw, zeroLength springs, rigid table) of the same axis, with the "
            f"{NUT_TITLES[primary.nut_model]} on all three. In the FE the lead coupling is built from the "
            "thread's geometry: springs on the ball circle along the thread normal, which turn the screw's "
            "rotation into the nut's axial stretch δx + (p/2π) δθ. The FE reference keeps the screw rigid "
            "over the nut like the lumped models (the flexible-nut FE column is the sensitivity to that "
            "choice). Modes are paired by MAC at the bearings, screw block centres, nut point and table.\n\n"
            f"Feed mode, lumped vs FE: worst {100 * feed:.2f} % "
            f"({'within' if feed < FEED_CRITERION else 'outside'} the paper's {100 * FEED_CRITERION:g} %). "
            f"First ten paired modes, refined vs FE: worst {100 * refined:.2f} % "
            f"({'within' if refined < REFINED_CRITERION else 'outside'} {100 * REFINED_CRITERION:g} %). "
            f"First ten modes, three-block vs FE: worst {100 * primary.max_error_lumped_vs_fe_first10:.0f} % — "
            "**the three-block model does not describe the screw's lateral modes** (rigid blocks rocking on "
            "cantilever springs, low MAC); use it for the feed mode, and `--segments N` for the rest.\n\n"
            + _validation_table(primary))
    if png:
        text += f"\n\n![convergence]({png})\n\n*Refined multibody vs FE ({NUT_TITLES[primary.nut_model]}): " \
                "error of the first ten frequencies against the number of screw bodies N, at the table's middle " \
                f"stroke ({primary.convergence_support}, no workpiece).*"
    if isinstance(v, ValidationSet):
        d = v.diagonal
        text += (f"\n\n**Secondary: the {NUT_TITLES['diagonal']}**, k_rx = k_ax (p/2π)² and no coupling, on all "
                 f"three models. Feed mode, lumped vs FE: worst {100 * d.max_feed_error_lumped_vs_fe:.2f} %; first "
                 f"ten paired modes, refined (N = {d.segments}) vs FE: worst "
                 f"{100 * d.max_error_refined_vs_fe_first10:.2f} %.\n\n" + _validation_table(d))
        c = v.contacts
        text += ("\n\n**Modelling uncertainty: the nut contact** (`nut.screw_contact`), refined screw "
                 f"N = {c.segments}, lead nut, no workpiece: rigid (the screw rigid over the nut), centre (the "
                 "screw flexible through the nut, contact at its centre) and distributed (the nut's axial and "
                 "radial stiffness shared by contact points over its length, tilt from their spread). Which "
                 "one the real nut is, the model cannot tell: the spread is an uncertainty of the model, up to "
                 f"{100 * c.max_feed_spread:.2f} % on the feed mode and {100 * c.max_lateral_spread:.1f} % on the "
                 "first lateral mode. The FE columns are the same idealisations in the FE.\n\n"
                 + _contact_table(c))
    return "Validation against finite elements (finding 7)", text


MODE_PAGE_STROKES = ("min", "mid", "max")


def write_mode_pages(out: Path, machine: Machine,
                     progress: Callable[[], None] | None = None) -> list[tuple[str, float, str, float]]:
    """Self-contained meshcat pages of the feed mode at three strokes, on each of the paper's
    supports the machine can take.

    Returns (support, stroke [m], page file, feed frequency [Hz]) of each page written;
    ``progress`` is called after each page.
    """
    from .. import viewer
    from ..model.layout import build_layout

    strokes = (machine.stroke.min, 0.5 * (machine.stroke.min + machine.stroke.max), machine.stroke.max)
    written = []
    with viewer.meshcat_server() as vis:  # one server for every page
        for support in machine.paper_mountings:
            for stroke in strokes:
                vm = viewer.build_view_model(build_layout(machine, stroke, support))
                view = viewer.mode_view(vm, vm.analysis.feed_mode)
                vis.delete()
                names = viewer.load_scene(vis, vm)
                name = f"mode-feed-{support}-s{stroke:.2f}.html"
                atomic_write_text(out / name, viewer.static_page(vis, vm, view, names))
                written.append((support, stroke, name, view.frequency_hz))
                if progress is not None:
                    progress()
    return written


def catalogue_section(machine: Machine, rows: list[dict[str, float | str]]) -> tuple[str, str]:
    """The screw's catalogue critical speed and buckling load beside the model's bending."""
    table = [[str(r["support"]), f"{r['critical_speed_rpm']:.0f}", f"{r['permissible_speed_rpm']:.0f}",
              f"{r['model_screw_alone_rpm']:.0f}", f"{r['model_with_nut_rpm']:.0f}",
              f"{float(r['buckling_load_n']) / 1e3:.1f}", f"{float(r['permissible_load_n']) / 1e3:.1f}"] for r in rows]
    return ("Catalogue checks of the screw",
            f"Root diameter {machine.screw.diameter * 1e3:.4g} mm over {machine.screw.span:g} m between the "
            "supports. Critical speed n_c = 60 λ²/(2π L²) √(E I/(ρ A)) (λ = 4.730 fixed-fixed, 3.927 "
            "fixed-supported (the paper's fixed-floating), 1.875 fixed-free), permissible 0.8 n_c; buckling load "
            "P_k = η π² E I/L² (η = 4, 2, 0.25), permissible 0.5 P_k or the yield limit, the lower "
            "(docs/machine.md). Beside them the model's own first bending of the refined screw × 60: alone (a "
            "plain screw on the machine's own bearings, the catalogue's case) and with the nut, which holds the "
            "screw in the middle.\n\n"
            + _markdown_table(["support", "n_c [1/min]", "permissible", "model, screw alone", "model, with nut",
                               "P_k [kN]", "permissible [kN]"], table))


def uncertainty_section(out: Path, data: dict) -> tuple[str, str]:
    """The machine file's [uncertainty]: the bands of the static stiffness and the feed mode over
    the stroke, the Sobol' indices of their minima and how often findings 1-3 hold
    (``uncertainty.json``, ``uncertainty-bands.png``, ``uncertainty-sobol.png``)."""
    atomic_write_text(out / "uncertainty.json", json.dumps(data, indent=2))
    save_figure(plots.uncertainty_bands_figure(data), out / "uncertainty-bands.png")
    save_figure(plots.sobol_figure(data), out / "uncertainty-sobol.png")
    inputs = ", ".join(f"{name} {d['spec']}" for name, d in data["parameters"].items())
    rows = []
    for support, d in data["supports"].items():
        for key, label, scale, unit in (("min_static_axial_stiffness_n_per_m", "min static stiffness", 1e-6, "N/µm"),
                                        ("min_feed_mode_hz", "min feed mode", 1.0, "Hz")):
            b, s = d[key], d["sobol"][key]["ST"]
            top = max(s, key=s.get)
            rows.append([support, f"{label} [{unit}]", f"{scale * b['nominal']:.1f}", f"{scale * b['p5']:.1f}",
                         f"{scale * b['p50']:.1f}", f"{scale * b['p95']:.1f}", f"{top} ({s[top]:.2f})"])
    findings = "; ".join(f"finding {f['id']}: {100 * f['holds_fraction']:.1f} %" for f in data["findings"])
    # an axis without fixed-fixed: findings 1 and 3 need it
    left = [str(i) for i in (1, 2, 3) if i not in {f["id"] for f in data["findings"]}]
    robust = f"How often the paper's findings hold over the samples: {findings}." + (
        f" Findings {' and '.join(left)} are not evaluated: {NOT_FIXED_FIXED}." if left else "")
    return ("Uncertainty",
            f"The machine file's uncertain inputs ({inputs}): {data['samples']} samples of a Saltelli design "
            f"({data['base_samples']} base samples, seed {data['seed']}), each swept over the stroke "
            "(docs/uncertainty.md). Bands over the samples and the input with the largest total Sobol' index "
            "(`uncertainty.json` has every index with its 95 % interval):\n\n"
            + _markdown_table(["support", "output", "nominal", "p5", "p50", "p95", "matters most (S_T)"], rows)
            + f"\n\n{robust}\n\n"
            "![bands](uncertainty-bands.png)\n\n![Sobol' indices](uncertainty-sobol.png)")


def frf_section(out: Path, machine: Machine, heads: dict[str, Headline], zeta: float = 0.03) -> tuple[str, str]:
    """The dynamic stiffness at the table at each support's weakest stroke (x, y, z), its minimum
    and frequency, and the plot (axis and legend in N/um)."""
    from ..solvers import frf
    from ..model.layout import build_layout

    rows, names = [], []
    for support, h in heads.items():
        stroke = h.feed_min[1]
        # the refined screw of the summary: y and z are lateral, where three blocks are wrong
        layout = build_layout(machine, stroke, support, None, h.segments)
        result, f_max = frf.response_analysis(layout, frf.default_path(h.segments, dense="lumped"))
        grid = frf.frequency_grid(result.modes, zeta, f_max)
        responses = [frf.frequency_response(result, layout, d, zeta, frequencies_hz=grid) for d in frf.DIRECTIONS]
        name = f"frf-{support}.png"
        save_figure(plots.frf_figure(responses, result, layout), out / name)
        names.append(name)
        for r in responses:
            rows.append([support, f"{stroke:.3g}", r.direction, f"{r.static_stiffness_in_direction_n_per_m / 1e6:.1f}",
                         f"{r.min_dynamic_stiffness_n_per_m / 1e6:.2f}", f"{r.min_frequency_hz:.1f}",
                         f"{r.min_dynamic_stiffness_n_per_m / r.static_stiffness_in_direction_n_per_m:.3f}"])
    segments = next(iter(heads.values())).segments
    text = (f"Receptance and dynamic stiffness |F/X| at the table's centre of gravity, modal damping ζ = {zeta:g} "
            f"for every mode, at each support's weakest stroke (its lowest feed mode), with the refined screw of "
            f"{segments} bodies (its lateral modes are the beam's; the three-block screw's are not). `bs-pin frf` "
            "for any other configuration.\n\n"
            + _markdown_table(["support", "s [m]", "direction", "static [N/µm]", "min dynamic [N/µm]", "at [Hz]",
                               "min / static"], rows)
            + "\n\n" + "\n\n".join(f"![{n}]({n})" for n in names))
    return "Dynamic stiffness at the table", text


def refined_section(out: Path, three: PaperStudies, refined: PaperStudies, rows: list[Difference],
                    segments: int) -> tuple[str, str]:
    """Every study again on the refined screw of ``segments`` bodies beside the paper's
    three-block one: the largest difference per study, support and quantity, the refined
    values where they differ by more than REFINED_BESIDE, and the figure (``refined.png``,
    ``refined.csv``)."""
    write_csv(out / "refined.csv", ["study", "support", "quantity", "largest_relative_difference", "at",
                                    "three_block", "refined"],
              [[r.study, r.support, r.quantity, r.largest, r.at, r.three_block, r.refined] for r in rows])
    save_figure(plots.refined_figure(three, refined, segments), out / "refined.png")
    unit = {"feed mode": (1.0, "Hz"), "static stiffness": (MICRO, "N/µm")}
    table = []
    for r in rows:
        scale, name = unit[r.quantity]
        mark = "**" if r.beside else ""
        table.append([r.study, r.support, r.quantity, f"{mark}{100 * r.largest:.3g} %{mark}", r.at,
                      f"{r.three_block / scale:.4g} {name}", f"{r.refined / scale:.4g} {name}" if r.beside else "—"])
    wide = [r for r in rows if r.beside]
    verdict = (f"{len(wide)} of {len(rows)} differ by more than {100 * REFINED_BESIDE:g} %: the refined value is shown "
               "beside them (bold), and the figure draws both." if wide else
               f"None differs by more than {100 * REFINED_BESIDE:g} %: the three-block studies hold for this axis.")
    text = (f"The paper's studies decide the findings on its three-block screw. Here every study again on the refined "
            f"screw of {segments} bodies (the mass, placement and map studies on the study backend, which proves each "
            f"point's feed mode: docs/performance.md), at the same points; the largest relative difference of each. "
            f"{verdict}\n\n"
            + _markdown_table(["study", "support", "quantity", "largest difference", "where", "three blocks",
                               f"N = {segments}"], table)
            + "\n\n![the studies on the three-block and the refined screw](refined.png)\n\n"
            "Solid: three blocks; dashed: the refined screw. Table: [refined.csv](refined.csv).")
    return (f"The refined screw beside the three-block studies (N = {segments})", text)


def placement_section(machine: Machine, plan: StudyPlan) -> tuple[str, str]:
    """Where to clamp each study mass (feed-mode frequency, worst case at the study stroke), with
    the gain over the centre and whether it matters in practice."""
    from ..studies.findings import significance_text
    from ..studies.placement import best_placement

    rows = []
    for support in machine.paper_mountings:
        for mass in plan.masses_kg:
            r = best_placement(machine, mass, (plan.stroke_m,), support=support, grid=7)
            rows.append([support, f"{mass:g}", f"({r.best_at_m[0]:+.3f}, {r.best_at_m[1]:+.3f})",
                         f"{r.best_value:.3f}", f"{r.centre_value:.3f}",
                         f"{r.margin:+.3f} Hz, {significance_text(r.margin_percent / 100.0)}"])
    return ("Where to clamp the workpiece",
            f"The cube of side {machine.workpiece.side:g} m centred where the feed-mode frequency is highest "
            f"(7 x 7 grid and a local refinement), nut at s = {plan.stroke_m:g} m. `bs-pin place` for the "
            "worst case over the stroke or the dynamic stiffness.\n\n"
            + _markdown_table(["support", "mass [kg]", "best (u, v) [m]", "there [Hz]", "centre [Hz]",
                               "gain over the centre"], rows))


def mode_pages_section(pages: list[tuple[str, float, str, float]]) -> tuple[str, str]:
    rows = [[support, f"{stroke:.2f}", f"[{freq:.2f} Hz]({name})"] for support, stroke, name, freq in pages]
    return ("Mode shapes in the browser",
            "The feed mode animated (meshcat, slow motion; springs coloured by their share of the mode's "
            "strain energy). Each page is self-contained and works offline. Any other mode: "
            "`bs-pin view --stroke S --support X --mode N --html FILE`.\n\n"
            + _markdown_table(["support", "stroke [m]", "feed mode"], rows))
