"""A fixed-supported axis (a deep-groove ball bearing at the far end): the report, compare and
uncertainty run the paper's studies on the one paper mounting it takes, fixed-floating, and leave
the findings about fixed-fixed not evaluated, saying why."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pytest

from bs_pin.cli.main import main
from bs_pin.studies.paper import NOT_FIXED_FIXED

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "machines" / "fixed-supported-32x10.toml"
COMPARING = {1, 3, 6}  # about fixed-fixed, or comparing it with fixed-floating
NOT_A_NUMBER = re.compile(r"\b(nan|inf|infinity)\b", re.IGNORECASE)


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("one-mounting")
    assert main(["report", "--machine", str(EXAMPLE), "--out", str(out), "--no-fe", "--no-viewer",
                 "--segments", "8"]) == 0
    return out


def test_the_findings_about_fixed_fixed_are_not_evaluated_and_say_why(report_dir: Path) -> None:
    findings = {f["id"]: f for f in json.loads((report_dir / "findings.json").read_text())}
    assert sorted(findings) == list(range(1, 8))
    for i in COMPARING:
        assert findings[i]["holds"] is None and not findings[i]["evaluated"]
        assert findings[i]["evidence"] == f"not evaluated: {NOT_FIXED_FIXED}"
    for i in (2, 4, 5):  # about fixed-floating alone, or about both as far as the axis goes
        assert isinstance(findings[i]["holds"], bool) and findings[i]["evidence"].startswith("rule: ")
    assert "for fixed-floating, the one mounting" in findings[4]["evidence"]
    assert "(fixed-floating map)" in findings[5]["evidence"]
    assert findings[2]["holds"] and findings[4]["holds"]
    assert findings[7]["holds"] is None  # --no-fe


def test_every_table_keeps_its_columns_and_holds_fixed_floating_alone(report_dir: Path) -> None:
    for name, first in (("stroke", "support,stroke_m,static_axial_stiffness_n_per_um,feed_mode_hz"),
                        ("mass", "support,stroke_m,workpiece_mass_kg,feed_mode_hz,feed_mode_number"),
                        ("position", "support,stroke_m,workpiece_u_m,workpiece_v_m,feed_mode_hz"),
                        ("map", "support,stroke_m,workpiece_u_m,workpiece_v_m,feed_mode_hz"),
                        ("refined", "study,support,quantity"), ("crosscheck", "support,stroke_m")):
        with (report_dir / f"{name}.csv").open() as handle:
            rows = list(csv.DictReader(handle))
        assert (report_dir / f"{name}.csv").read_text().startswith(first), name
        assert rows and {r["support"] for r in rows} == {"fixed-floating"}, name
    sensitivity = json.loads((report_dir / "sensitivity.json").read_text())
    assert sensitivity["mass"]["H_a"] is None and sensitivity["mass"]["p"] is None
    assert len(sensitivity["mass"]["H_b"]) == 5 and sensitivity["position"]["L_a"] is None
    assert sensitivity["not_evaluated"] == {"fixed-fixed": NOT_FIXED_FIXED}
    assert list(json.loads((report_dir / "headline.json").read_text())["supports"]) == ["fixed-floating"]


def test_no_file_holds_a_number_that_is_not_one(report_dir: Path) -> None:
    for path in report_dir.iterdir():
        if path.suffix in (".csv", ".json", ".md", ".html"):
            text = re.sub(r"base64,[A-Za-z0-9+/=]+", "", path.read_text(encoding="utf-8"))
            assert not NOT_A_NUMBER.search(text), (path.name, NOT_A_NUMBER.search(text))


def test_the_page_says_once_near_the_top_that_one_mounting_is_studied(report_dir: Path) -> None:
    text = (report_dir / "index.md").read_text(encoding="utf-8")
    said = "mountings: fixed-floating (fixed-supported) only"
    assert text.count(said) == 1 and text.index(said) < text.index("## Figures")
    assert "fixed-floating only" in text  # the stroke figure's caption
    assert "frf-fixed-fixed.png" not in text and not list(report_dir.glob("*fixed-fixed*"))
    assert f"No paired t-test of H_a against H_b: {NOT_FIXED_FIXED}." in text
    assert "H_a (fixed-fixed)" not in text and "f_a [Hz] fixed-fixed" not in text


@pytest.mark.slow
def test_compare_shows_the_missing_mounting_as_not_mounted(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    assert main(["compare", "reference", str(EXAMPLE), "--out", str(out), "--points", "3"]) == 0
    rows = list(csv.DictReader((out / "compare.csv").open()))
    assert [(r["machine"], r["support"]) for r in rows] == [
        ("reference-40x10", "fixed-fixed"), ("reference-40x10", "fixed-floating"),
        ("fixed-supported-32x10", "fixed-floating")]
    assert all(v not in ("", "nan") for r in rows for v in r.values())
    text = (out / "index.md").read_text(encoding="utf-8")
    assert "| fixed-supported-32x10 | fixed-fixed | not mounted |" in text and NOT_FIXED_FIXED in text
    assert not NOT_A_NUMBER.search(text)
    # the machine without fixed-fixed first: its rows have no change to compare against there
    assert main(["compare", str(EXAMPLE), "reference", "--out", str(out), "--points", "3"]) == 0
    rows = {(r["machine"], r["support"]): r for r in csv.DictReader((out / "compare.csv").open())}
    assert rows[("reference-40x10", "fixed-fixed")]["feed_min_change_from_first"] == ""
    assert float(rows[("reference-40x10", "fixed-floating")]["feed_min_change_from_first"]) != 0.0


def test_uncertainty_runs_on_the_mounting_the_axis_takes(capsys) -> None:
    assert main(["uncertainty", "--machine", str(EXAMPLE), "--uncertain", "nut.axial=±20 %", "--samples", "4",
                 "--points", "5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert list(data["supports"]) == ["fixed-floating"]
    assert [f["id"] for f in data["findings"]] == [2]  # 1 and 3 need fixed-fixed
    assert main(["uncertainty", "--machine", str(EXAMPLE), "--uncertain", "nut.axial=±20 %",
                 "--findings", "all"]) == 2
    err = capsys.readouterr().err
    assert err == f"bs-pin: error: --findings all: the findings compare the paper's two mountings, and {NOT_FIXED_FIXED}\n"
