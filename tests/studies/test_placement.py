"""Workpiece placement (placement.py, cli_place.py): optimum, worst case over stroke, bounds."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from bs_pin.cli.main import main
from bs_pin.errors import BsPinError, WorkpieceError
from bs_pin.model.machine import SUPPORTS, Machine
from bs_pin.studies import placement

from ..solvers.test_frf import run_cli

MASS, SIDE = 15.6, 0.15


@pytest.mark.parametrize("objective", placement.OBJECTIVES)
def test_optimum_is_no_worse_than_any_grid_point_or_the_centre(machine: Machine, objective: str) -> None:
    result = placement.best_placement(machine, MASS, (0.9,), objective=objective, grid=5)
    assert result.best_value >= result.grid_values.max()
    assert result.best_value >= result.centre_value and result.margin >= 0.0
    assert result.margin_percent == pytest.approx(100 * result.margin / result.centre_value)
    # the reported value is the objective at the reported position
    again = placement.objective_value(machine, result.best_at_m, (0.9,), "fixed-fixed", MASS, SIDE, objective)
    assert again == pytest.approx(result.best_value, rel=1e-12)


def test_refinement_improves_on_the_grid(machine: Machine) -> None:
    """The frequency peaks near u = 0 on a 4-point grid that has no u = 0: refinement finds it."""
    coarse = placement.best_placement(machine, MASS, (0.9,), grid=4, refine=False)
    refined = placement.best_placement(machine, MASS, (0.9,), grid=4)
    assert refined.best_value > coarse.best_value
    assert abs(refined.best_at_m[0]) < abs(coarse.best_at_m[0])


@pytest.mark.parametrize("support", SUPPORTS)
def test_optimum_is_on_the_nuts_side_and_mirrors_with_it(machine: Machine, support: str) -> None:
    """The nut sits at +nut_offset[1] = +0.05 m in y from the table centre: the best v is > 0;
    with the nut on the other side the best v changes sign."""
    assert machine.table.nut_offset[1] > 0
    best_v = placement.best_placement(machine, MASS, (0.9,), support, grid=5).best_at_m[1]
    mirrored = dataclasses.replace(machine, table=dataclasses.replace(
        machine.table, nut_offset=(machine.table.nut_offset[0], -machine.table.nut_offset[1])))
    mirrored_v = placement.best_placement(mirrored, MASS, (0.9,), support, grid=5).best_at_m[1]
    # measured exactly -best_v: the grid and the refinement are mirror-symmetric in v
    assert best_v > 0.0 and mirrored_v == pytest.approx(-best_v, abs=1e-9)


def test_dynamic_stiffness_optimum_is_on_the_nuts_side(machine: Machine) -> None:
    result = placement.best_placement(machine, MASS, (0.9,), objective="dynamic-stiffness", grid=5)
    assert result.best_at_m[1] > 0.0 and result.unit == "N/m"


@pytest.mark.slow
@pytest.mark.parametrize("objective", placement.OBJECTIVES)
def test_whole_stroke_value_is_the_worst_stroke_at_the_optimum(machine: Machine, objective: str) -> None:
    strokes = placement.whole_stroke(machine, 3)
    assert strokes == (machine.stroke.min, (machine.stroke.min + machine.stroke.max) / 2, machine.stroke.max)
    result = placement.best_placement(machine, MASS, strokes, objective=objective, grid=3)
    each = [placement.objective_value(machine, result.best_at_m, (s,), "fixed-fixed", MASS, SIDE, objective)
            for s in strokes]
    assert result.best_value == pytest.approx(min(each), rel=1e-12)
    assert result.grid_values.max() <= result.best_value


@pytest.mark.parametrize("side", [0.05, 0.15, 0.4])
def test_search_stays_on_the_table(machine: Machine, side: float) -> None:
    length, width = machine.table.size[:2]
    (u_lo, u_hi), (v_lo, v_hi) = placement.placement_bounds(machine, side)
    assert (u_hi, v_hi) == pytest.approx(((length - side) / 2, (width - side) / 2))
    assert (u_lo, v_lo) == (-u_hi, -v_hi)
    result = placement.best_placement(machine, MASS, (0.5,), side_m=side, grid=3)
    u, v = result.best_at_m
    assert u_lo <= u <= u_hi and v_lo <= v <= v_hi
    corners = (result.grid_u_m[0], result.grid_u_m[-1], result.grid_v_m[0], result.grid_v_m[-1])
    assert corners == (u_lo, u_hi, v_lo, v_hi)
    with pytest.raises(WorkpieceError, match="must stay on the table"):
        placement.objective_value(machine, (0.0, v_hi + 1e-6), (0.5,), "fixed-fixed", MASS, side, "frequency")


@pytest.mark.parametrize("kwargs, match", [({"objective": "speed"}, "objective = 'speed'"),
                                           ({"grid": 1}, "grid = 1"),
                                           ({"side_m": 0.7}, "side = 0.7"),
                                           ({"zeta": 0.0}, "zeta = 0.0")])
def test_bad_arguments_name_the_value(machine: Machine, kwargs: dict, match: str) -> None:
    with pytest.raises(BsPinError, match=match):
        placement.best_placement(machine, MASS, (0.9,), **kwargs)


# ------------------------------------------------------------------------------ the CLI
def test_place_cli_json_matches_the_library(capsys, machine: Machine) -> None:
    assert run_cli(["place", "--mass", "15.6", "--stroke", "0.9", "--grid", "5", "--json", "--segments", "3"]) == 0
    data = json.loads(capsys.readouterr().out)
    expected = placement.best_placement(machine, MASS, (0.9,), grid=5)
    np.testing.assert_allclose(data["best_at_m"], expected.best_at_m, rtol=1e-12)
    assert data["best_value"] == pytest.approx(expected.best_value, rel=1e-12)
    assert data["margin_percent"] == pytest.approx(expected.margin_percent, rel=1e-9)


@pytest.mark.slow
def test_place_refines_the_screw_by_default(capsys, machine: Machine) -> None:
    from bs_pin.solvers.analysis import auto_segments
    from bs_pin.model.layout import Workpiece

    assert run_cli(["place", "--mass", "15.6", "--stroke", "0.9", "--grid", "3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    n = auto_segments(machine, 0.9, "fixed-fixed", Workpiece(MASS, (0.0, 0.0), machine.workpiece.side)).segments
    assert data["provenance"]["segments"] == str(n) and n > 3
    expected = placement.best_placement(machine, MASS, (0.9,), grid=3, segments=n)
    assert data["best_value"] == pytest.approx(expected.best_value, rel=1e-9)


@pytest.mark.slow
def test_place_cli_whole_stroke_prints_the_margin(capsys) -> None:
    # the three-block screw: the subject is the worst case and its margin, not the refinement
    # (tested below); on the default refined screw this one command took half a minute
    assert run_cli(["place", "--mass", "15.6", "--whole-stroke", "--stroke-points", "3", "--grid", "3",
                    "--objective", "dynamic-stiffness", "--segments", "3"]) == 0
    out = capsys.readouterr().out
    assert "worst case over 3 strokes" in out and "margin over the centre" in out and "N/um" in out


@pytest.mark.parametrize("argv, needle", [(["--grid", "1"], "--grid = 1"),
                                          (["--zeta", "1.5"], "--zeta = 1.5"),
                                          (["--stroke", "5"], "stroke = 5.0"),
                                          (["--stroke-points", "1"], "--stroke-points = 1"),
                                          (["--mass", "-3"], "mass = -3.0")])
def test_place_cli_bad_flag_exits_2(capsys, argv: list[str], needle: str) -> None:
    assert run_cli(["place", "--mass", "15.6", "--grid", "3", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bs-pin: error: ") and needle in err and err.count("\n") == 1


@pytest.mark.slow
def test_auto_refinement_over_the_whole_stroke_takes_the_finest_n(machine: Machine, monkeypatch, capsys) -> None:
    """``place --segments auto`` over several strokes: N by convergence at both ends and the middle,
    the finest of the three (a converged N at mid-span need not be converged with the nut at an
    end); the output names the rule and the strokes."""
    import argparse

    import bs_pin.solvers.analysis
    from bs_pin.solvers.analysis import Refinement
    from bs_pin.cli import options

    asked = []

    def fake(m, stroke, support, workpiece):  # N by stroke: 16 at the ends but one, 64 at s = 1.3
        asked.append(stroke)
        return Refinement(64 if stroke == 1.3 else 16, ((8, (1.0,)),), True)

    monkeypatch.setattr(bs_pin.solvers.analysis, "auto_segments", fake)
    args = argparse.Namespace(segments=options.AUTO)
    assert options.resolve_segments(args, machine, [0.2, 0.75, 1.3], "fixed-fixed", None) == 64
    assert asked == [0.2, 0.75, 1.3] and args.refinement.segments == 64
    assert options.resolve_segments(args, machine, 0.75, "fixed-fixed", None) == 16
    monkeypatch.undo()
    assert main(["place", "--workpiece-mass", "20", "--stroke-points", "3", "--grid", "3"]) == 0
    assert capsys.readouterr().out.rstrip().endswith(
        "screw: 32 bodies (auto: N = 32, the first 10 frequencies move less than 0.5 % from N to 2N; "
        "the finest of s = 0.2, 0.75, 1.3 m)")
