"""`bs-pin report`, the main job: files, findings decided by rule, statistics recomputed from CSV."""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from bs_pin.cli.main import main
from bs_pin.model.machine import Machine
from bs_pin.studies.findings import decide_findings
from bs_pin.studies.paper import run_paper_studies, study_plan


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--out", str(out)]) == 0
    return out


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


@pytest.mark.slow
def test_report_writes_every_file(report_dir: Path) -> None:
    for name in ("index.html", "index.md", "findings.json", "sensitivity.json", "crosscheck.csv",
                 *(f"{s}.{ext}" for s in ("stroke", "mass", "position", "map") for ext in ("csv", "png"))):
        assert (report_dir / name).stat().st_size > 100, name
    page = (report_dir / "index.html").read_text()
    for png in ("stroke.png", "mass.png", "position.png", "map.png"):
        assert f"src='{png}'" in page
    assert "Findings" in page and "paired t-test" in page.lower()
    pages = sorted(report_dir.glob("mode-feed-*.html"))
    assert len(pages) == 6 and all(f"href='{p.name}'" in page for p in pages)
    assert "Validation against finite elements" in page and "validation-convergence.png" in page
    # the reference machine has no [uncertainty]: no Uncertainty section, no uncertainty files
    assert "Uncertainty" not in page and not list(report_dir.glob("uncertainty*"))


def test_findings_one_to_six_hold_and_seven_is_not_hard_coded(report_dir: Path) -> None:
    findings = json.loads((report_dir / "findings.json").read_text())
    assert [f["id"] for f in findings] == list(range(1, 8))
    assert all(set(f) >= {"id", "statement", "holds", "evidence"} for f in findings)
    assert all(f["holds"] is True for f in findings[:6])


def validation_errors(report_dir: Path) -> list[float]:
    """The "error" column [%] of the report's validation table, one row per FE configuration."""
    lines = (report_dir / "index.md").read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| support | s [m] | workpiece [kg] | feed FE"))
    header = [c.strip() for c in lines[start].strip("|").split("|")]
    column = header.index("error")
    rows = [[c.strip() for c in line.strip("|").split("|")]
            for line in itertools.takewhile(lambda line: line.startswith("|"), lines[start + 2:])]
    return [float(row[column].rstrip(" %")) for row in rows]


def test_finding_seven_is_decided_by_the_fe_run_of_the_report(report_dir: Path, opensees) -> None:
    """With OpenSees (always under CI) the report runs the FE validation, and finding 7 is
    decided by its worst row: evaluated, true, and its measured error is the largest of the
    validation table's twenty rows (5 strokes x 2 supports x with/without workpiece), itself
    a few times below the paper's 10 % (measured 0.37 %)."""
    finding = json.loads((report_dir / "findings.json").read_text())[6]
    assert finding["evaluated"] is True and finding["holds"] is True
    measured = float(re.search(r"measured ([0-9.]+) %", finding["evidence"]).group(1))
    errors = validation_errors(report_dir)
    assert len(errors) == 5 * 2 * 2
    assert measured == pytest.approx(max(errors), abs=0.005) and measured < 1.5


def test_sensitivity_equals_an_independent_recomputation_from_the_csv(report_dir: Path, machine: Machine) -> None:
    sens = json.loads((report_dir / "sensitivity.json").read_text())
    rows = read_csv(report_dir / "mass.csv")
    f = {(r["support"], float(r["workpiece_mass_kg"])): float(r["feed_mode_hz"]) for r in rows}
    masses = sens["mass"]["masses_kg"]
    assert masses == [30.0, 60.0, 90.0, 120.0, 150.0]
    h = {}
    for support in ("fixed-fixed", "fixed-floating"):
        f0 = f[(support, 0.0)]
        h[support] = [((f[(support, m)] - f0) / f0) / (m / machine.table.mass) for m in masses]
    np.testing.assert_allclose(sens["mass"]["H_a"], h["fixed-fixed"], rtol=1e-8)
    np.testing.assert_allclose(sens["mass"]["H_b"], h["fixed-floating"], rtol=1e-8)
    assert sens["mass"]["mean_H_a"] == pytest.approx(np.mean(h["fixed-fixed"]), rel=1e-8)
    d = np.array(h["fixed-fixed"]) - np.array(h["fixed-floating"])
    t = d.mean() / (d.std(ddof=1) / np.sqrt(len(d)))
    assert sens["mass"]["t"] == pytest.approx(t, rel=1e-6) and sens["mass"]["df"] == len(d) - 1
    assert sens["mass"]["p"] == pytest.approx(scipy.stats.t.cdf(t, len(d) - 1), rel=1e-6)
    positions = read_csv(report_dir / "position.csv")
    for key, support in (("L_a", "fixed-fixed"), ("L_b", "fixed-floating")):
        fs = [float(r["feed_mode_hz"]) for r in positions if r["support"] == support]
        assert len(fs) == 5 and sens["position"][key] == pytest.approx(max(fs) - min(fs), rel=1e-8)
    assert sens["position"]["L_a"] > sens["position"]["L_b"]


def test_csv_headers_carry_units(report_dir: Path) -> None:
    header = (report_dir / "stroke.csv").read_text().splitlines()[0]
    assert "stroke_m" in header and "static_axial_stiffness_n_per_um" in header and "feed_mode_hz" in header
    assert "workpiece_u_m" in (report_dir / "map.csv").read_text().splitlines()[0]


def small_studies(machine: Machine):
    return run_paper_studies(machine, stroke_points=9, mass_points=6, plan=study_plan(machine, map_grid=(7, 5)))


def test_centred_nut_breaks_the_placement_finding(machine: Machine) -> None:
    """With the nut under the table centre the map is symmetric: finding 5 must turn false."""
    centred = dataclasses.replace(machine, table=dataclasses.replace(machine.table, nut_offset=(0.0, 0.0)))
    assert decide_findings(small_studies(machine), machine.table.nut_offset)[4]["holds"] is True
    assert decide_findings(small_studies(centred), centred.table.nut_offset)[4]["holds"] is False


def test_support_blind_machine_breaks_the_support_findings(machine: Machine) -> None:
    """Bearings with almost no axial stiffness (1e3 N/m against the nut's 8e8) make both supports
    alike: fixed-fixed is then no longer U-shaped (finding 1 false). Finding 3 cannot turn false
    on a real machine: fixed-fixed is fixed-floating plus bearing 2's axial spring, and adding a
    spring stiffens every stroke (its rule is strict, not "clearly"); what is left of it is that
    spring alone: margins of 1e3 N/m (0.001 N/um) and 0.12 Hz, against 37 N/um and 10 Hz on the
    reference machine."""
    soft = dataclasses.replace(machine, bearing=dataclasses.replace(machine.bearing, axial=1e3))
    findings = decide_findings(small_studies(soft), soft.table.nut_offset)
    assert findings[0]["holds"] is False
    assert findings[2]["holds"] is True
    margins = re.search(r"smallest margins ([0-9.]+) N/um and ([0-9.]+) Hz", findings[2]["evidence"])
    assert float(margins.group(1)) < 0.01 and float(margins.group(2)) < 0.5
    reference = re.search(r"smallest margins ([0-9.]+) N/um and ([0-9.]+) Hz",
                          decide_findings(small_studies(machine), machine.table.nut_offset)[2]["evidence"])
    assert float(reference.group(1)) > 1.0 and float(reference.group(2)) > 1.0


def test_swapped_supports_break_findings_one_two_and_three(machine: Machine) -> None:
    """The stroke rules have teeth: the same curves with the supports' names swapped make findings
    1, 2 and 3 false together (fixed-floating is monotone, not U-shaped, and lower everywhere)."""
    studies = small_studies(machine)
    swapped = dataclasses.replace(studies, stroke={"fixed-fixed": studies.stroke["fixed-floating"],
                                                   "fixed-floating": studies.stroke["fixed-fixed"]})
    findings = decide_findings(swapped, machine.table.nut_offset)
    assert [f["holds"] for f in findings[:3]] == [False, False, False]
    assert [f["holds"] for f in findings[3:6]] == [True, True, True]


def test_finding_seven_follows_the_fe_error(machine: Machine) -> None:
    studies = small_studies(machine)
    assert decide_findings(studies, machine.table.nut_offset)[6]["holds"] is None
    assert decide_findings(studies, machine.table.nut_offset, fe_feed_error=0.04)[6]["holds"] is True
    assert decide_findings(studies, machine.table.nut_offset, fe_feed_error=0.15)[6]["holds"] is False


def test_study_command_writes_csv_and_png(tmp_path: Path) -> None:
    assert main(["study", "map", "--out", str(tmp_path), "--grid", "4", "3"]) == 0
    rows = read_csv(tmp_path / "map.csv")
    assert len(rows) == 2 * 4 * 3 and (tmp_path / "map.png").stat().st_size > 1000
    assert main(["study", "map", "--out", str(tmp_path), "--grid", "1", "3"]) == 2


def test_every_html_table_row_has_as_many_cells_as_its_header(report_dir: Path) -> None:
    """Cells holding a "|" (|H_a| > |H_b|) must not split into extra columns."""
    page = (report_dir / "index.html").read_text()
    for table in re.findall(r"<table>(.*?)</table>", page, flags=re.S):
        rows = re.findall(r"<tr>(.*?)</tr>", table, flags=re.S)
        width = rows[0].count("<th>")
        assert all(row.count("<td>") == width for row in rows[1:]), table[:200]
    assert "|H_a| &gt; |H_b|" in page


@pytest.mark.slow
def test_the_report_opens_with_the_answers_and_says_what_made_it(report_dir: Path) -> None:
    """Summary first (how stiff, how fast, where weakest, per support, in N/um and Hz), checked
    against the stroke CSV it comes from; provenance in the page and the JSON."""
    import csv
    import hashlib
    from importlib import resources

    out = report_dir
    text = (out / "index.md").read_text()
    assert text.index("## Summary") < text.index("## Machine") < text.index("## Figures")
    rows = list(csv.DictReader((out / "stroke.csv").open()))
    head = json.loads((out / "headline.json").read_text())
    for support in ("fixed-fixed", "fixed-floating"):
        mine = [r for r in rows if r["support"] == support]
        k = [float(r["static_axial_stiffness_n_per_um"]) for r in mine]
        f = [float(r["feed_mode_hz"]) for r in mine]
        h = head["supports"][support]
        assert h["stiffness_min"][0] / 1e6 == pytest.approx(min(k), rel=1e-12)
        assert h["stiffness_min"][1] == float(mine[k.index(min(k))]["stroke_m"])
        assert h["feed_max"][0] == pytest.approx(max(f), rel=1e-12)
        assert f"| {support} | {min(k):.1f} at s = {h['stiffness_min'][1]:.3g} m |" in text
    # the lowest lateral mode of the refined screw: far above the three-block model's (issue 12)
    assert head["supports"]["fixed-fixed"]["first_lateral"][0] == pytest.approx(76.7, abs=0.1)
    # its N chosen by convergence (the first ten frequencies within 0.5 % from N to 2N)
    from bs_pin.solvers.analysis import auto_segments
    from bs_pin.model.machine import reference_machine

    auto = max(auto_segments(reference_machine(), 0.75, s).segments for s in ("fixed-fixed", "fixed-floating"))
    assert head["supports"]["fixed-fixed"]["segments"] == auto > 3
    assert f"Lowest 4 modes by kind (refined screw, N = {auto})" not in text  # (a figure title, not text)
    prov = json.loads((out / "provenance.json").read_text())
    reference = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_bytes()
    assert prov["sha256"] == hashlib.sha256(reference).hexdigest() and prov["segments"] == "3"
    assert prov["command"].startswith("bs-pin report --out ") and json.loads(
        (out / "sensitivity.json").read_text())["provenance"] == prov
    assert "## Provenance" in text and prov["sha256"] in text
    # the FRF and the clamping position, with their plots and their practical significance
    assert "## Dynamic stiffness at the table" in text and (out / "frf-fixed-fixed.png").stat().st_size > 10_000
    # on the summary's refined screw (y and z are lateral): the table's row is bs-pin frf's
    assert "with the refined screw of 32 bodies" in text
    from bs_pin.solvers import frf as frf_module
    from bs_pin.model.layout import build_layout
    from bs_pin.model.machine import reference_machine

    stroke = head["supports"]["fixed-floating"]["feed_min"][1]
    layout = build_layout(reference_machine(), stroke, "fixed-floating", None, 32)
    result, f_max = frf_module.response_analysis(layout, "lumped")
    y = frf_module.frequency_response(result, layout, "y", 0.03, frequencies_hz=frf_module.frequency_grid(
        result.modes, 0.03, f_max))
    assert (f"| fixed-floating | {stroke:.3g} | y | {y.static_stiffness_in_direction_n_per_m / 1e6:.1f} | "
            f"{y.min_dynamic_stiffness_n_per_m / 1e6:.2f} | {y.min_frequency_hz:.1f} |") in text
    assert "## Where to clamp the workpiece" in text and "negligible: below the 1 % threshold" in text


@pytest.mark.slow
def test_compare_puts_two_machines_side_by_side(tmp_path, monkeypatch) -> None:
    """... and its progress bar counts each configuration solved once, as it is solved: its
    total, the paper's and the refined sweeps' configurations, is reached and never passed."""
    import contextlib
    import csv

    from bs_pin.cli import options
    from bs_pin.cli.main import main

    bars = []

    def counting_bar(total: int, label: str):
        bars.append([total, 0])
        return contextlib.nullcontext(), lambda: bars[-1].__setitem__(1, bars[-1][1] + 1)

    monkeypatch.setattr(options, "progress_bar", counting_bar)
    from bs_pin.studies import paper

    at_headline, headline = [], paper.headline

    def counted_headline(*args, **kwargs):  # every sweep of the machine solved and counted by now
        at_headline.append(bars[-1][1])
        return headline(*args, **kwargs)

    monkeypatch.setattr(paper, "headline", counted_headline)
    small = Path(__file__).resolve().parents[2] / "examples" / "machines" / "small-25x5.toml"
    out = tmp_path / "cmp"
    assert main(["compare", "reference", str(small), "--out", str(out), "--points", "5"]) == 0
    assert bars == [[2 * 2 * 5 * 2, 2 * 2 * 5 * 2]] and at_headline == [20, 40]
    rows = list(csv.DictReader((out / "compare.csv").open()))
    # labelled by the names the machine files declare, not by their paths
    assert [(r["machine"], r["support"]) for r in rows] == [
        ("reference-40x10", "fixed-fixed"), ("reference-40x10", "fixed-floating"),
        ("small-25x5", "fixed-fixed"), ("small-25x5", "fixed-floating")]
    ref, other = rows[0], rows[2]
    change = float(other["stiffness_min_n_per_m"]) / float(ref["stiffness_min_n_per_m"]) - 1.0
    assert float(other["stiffness_min_change_from_first"]) == pytest.approx(change, rel=1e-12)
    assert float(ref["feed_min_change_from_first"]) == 0.0
    text = (out / "index.md").read_text()
    assert text.startswith("# bs_pin comparison — reference-40x10 vs small-25x5\n")
    assert f"{100 * change:+.1f} %" in text and (out / "compare.png").stat().st_size > 10_000


def test_the_stroke_figure_draws_the_sweeps_it_is_given(machine: Machine) -> None:
    """Panels 1 and 2 are the sweeps' static stiffness [N/um] and feed mode; panel 3 every one of
    the lowest four modes of each support at its stroke, the two supports 1.2 % of the stroke
    apart so that coinciding lateral modes of both stay visible."""
    from bs_pin.report.plots import stroke_figure
    from bs_pin.studies.paper import stroke_sweep

    strokes = np.array([0.2, 0.75, 1.3])
    sweeps = [stroke_sweep(machine, s, strokes, n_lowest=4) for s in ("fixed-fixed", "fixed-floating")]
    axes = stroke_figure(sweeps).axes
    for sw, stiffness, feed in zip(sweeps, axes[0].get_lines(), axes[1].get_lines()):
        np.testing.assert_allclose(stiffness.get_ydata(), sw.static_axial_stiffness_n_per_m / 1e6)
        np.testing.assert_allclose(feed.get_ydata(), sw.feed_mode_hz)
    markers = [(float(line.get_xdata()[0]), float(line.get_ydata()[0])) for line in axes[2].get_lines()]
    dodge = 0.006 * (1.3 - 0.2)
    expected = [(s + side * dodge, float(f)) for sw, side in zip(sweeps, (-1, 1))
                for s, freqs in zip(strokes, sw.lowest_frequencies_hz) for f in freqs[:4]]
    np.testing.assert_allclose(markers, expected, rtol=1e-12)


@pytest.mark.slow
def test_compare_tells_two_machines_of_one_name_apart_by_their_files(tmp_path) -> None:
    copy = tmp_path / "copy.toml"
    copy.write_text((Path(__file__).resolve().parents[2] / "examples" / "machines" / "reference-40x10.toml").read_text())
    assert main(["compare", "reference", str(copy), "--out", str(tmp_path / "cmp"), "--points", "3"]) == 0
    rows = list(csv.DictReader((tmp_path / "cmp" / "compare.csv").open()))
    assert sorted({r["machine"] for r in rows}) == [f"reference-40x10 ({copy})", "reference-40x10 (reference)"]


def test_the_report_carries_the_catalogue_checks(report_dir: Path) -> None:
    from bs_pin.model.machine import reference_machine
    from bs_pin.studies.checks import screw_checks

    text = (report_dir / "index.md").read_text()
    rows = screw_checks(reference_machine())
    assert "## Catalogue checks of the screw" in text and len(rows) == 3
    for r in rows:
        assert f"| {r['support']} | {r['critical_speed_rpm']:.0f} | {r['permissible_speed_rpm']:.0f} |" in text


@pytest.mark.slow
def test_the_report_shows_the_refined_studies_beside_the_three_block_ones(report_dir: Path) -> None:
    """Every study again on the refined screw of the summary: the largest difference per study,
    support and quantity, recomputed here from the refined studies themselves; the refined
    value printed only where it differs by more than 1 %."""
    from bs_pin.model.machine import reference_machine
    from bs_pin.studies import paper

    rows = read_csv(report_dir / "refined.csv")
    prov = json.loads((report_dir / "provenance.json").read_text())
    n = int(prov["refined_segments"])
    assert prov["segments"] == "3" and n > 3 and "refined_segments_rule" in prov
    assert {(r["study"], r["support"], r["quantity"]) for r in rows} == {
        (study, support, quantity) for support in ("fixed-fixed", "fixed-floating")
        for study, quantity in (("stroke", "static stiffness"), ("stroke", "feed mode"), ("mass", "feed mode"),
                                ("position", "feed mode"), ("map", "feed mode"))}
    m = reference_machine()
    plan = study_plan(m)
    three = run_paper_studies(m, plan=plan)
    expected = {(d.study, d.support, d.quantity): d for d in paper.differences(three, paper.refined_studies(m, plan, n))}
    for r in rows:
        d = expected[(r["study"], r["support"], r["quantity"])]
        assert float(r["largest_relative_difference"]) == pytest.approx(d.largest, rel=1e-6, abs=1e-12)
        assert r["at"] == d.at
    # on the reference axis the static stiffness barely moves with N (1.4e-7 measured), the
    # feed mode by up to 0.9 % (the screw's mass distributed along it)
    assert all(float(r["largest_relative_difference"]) < 1e-5 for r in rows if r["quantity"] == "static stiffness")
    assert any(float(r["largest_relative_difference"]) > 1e-3 for r in rows if r["quantity"] == "feed mode")
    page = (report_dir / "index.md").read_text()
    section = page.split("## The refined screw beside the three-block studies")[1].split("\n## ")[0]
    assert f"(N = {n})" in page and "refined.png" in section
    wide = [r for r in rows if float(r["largest_relative_difference"]) > 0.01]
    assert section.count("**") == 2 * len(wide)
    assert ("None differs by more than 1 %" in section) == (not wide)
