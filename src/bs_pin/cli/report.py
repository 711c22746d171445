"""``bs-pin report``: the main job, every study of the paper with its findings, in one folder."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from ..engines import fe
from ..errors import BsPinError
from ..model.layout import check_segments
from ..report.files import staged_folder
from ..model.machine import Machine
from ..studies import paper
from ..studies.checks import screw_checks
from ..studies.crosscheck import crosscheck, crosscheck_configurations
from ..studies.validation import ValidationSet, validate_all, validation_steps
from . import interrupts, options

VERDICTS = {True: "holds", False: "DOES NOT HOLD", None: "not evaluated"}
CONVERGENCE_PNG = "validation-convergence.png"


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("report", help="the main job: every study, statistics, findings, cross-check")
    options.add_machine(p)
    options.add_out(p, "report")
    p.add_argument("--no-fe", action="store_true", help="skip the FE validation (finding 7 not evaluated)")
    p.add_argument("--no-viewer", action="store_true", help="skip the animated mode pages")
    options.add_study_plan(p)
    options.add_sweep_options(p, segments=False)
    p.add_argument("--segments", type=options.segments_value, default=options.AUTO, metavar="N",
                   help="the refined screw of the summary and of every study again beside the paper's "
                        "three-block ones: auto = refined until the first ten frequencies move less than "
                        "0.5 %% from N to 2N (default), or N >= 4 bodies")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from ..report import build  # matplotlib and the viewer: only when a report is made

    out = options.out_folder(args)
    if args.segments != options.AUTO and args.segments < 4:
        raise BsPinError(f"--segments = {args.segments}: the report's refined screw needs N >= 4 or auto (the "
                         "paper's three-block studies are in the report whatever N)")
    segments = args.segments
    args.segments = 3  # the paper's studies and findings: the three-block screw
    machine, how = options.machine_from_args(args), options.study_options_from_args(args)
    plan = options.plan_from_args(args, machine)
    segments = options.stroke_refinement(args, machine) if segments == options.AUTO else check_segments(segments)
    # the report is written into a fresh sibling folder and swapped in at the end: the folder
    # is the complete old report or the complete new one, never a mix
    supports = machine.paper_mountings  # both, or fixed-floating alone (a radial-only far bearing)
    with staged_folder(out) as stage:
        total = paper.count_configurations(23, 31, plan, len(supports))
        bar, tick = options.progress_bar(total, "report: studies")
        with bar:
            results = paper.run_paper_studies(machine, plan=plan, how=how, progress=tick)
        bar, tick = options.progress_bar(len(crosscheck_configurations(machine)), "report: cross-check")
        with bar:
            rows = crosscheck(machine, progress=tick)
        extra, fe_error = [build.catalogue_section(machine, screw_checks(machine))], None
        if not args.no_viewer:
            bar, tick = options.progress_bar(len(supports) * 3, "report: mode pages", unit="page")
            with bar:
                extra.append(build.mode_pages_section(build.write_mode_pages(stage, machine, progress=tick)))
        validation = _validation(machine, stage) if not args.no_fe else None
        if validation is not None:
            extra.append(build.validation_section(validation, CONVERGENCE_PNG))
            fe_error = validation.max_feed_error_lumped_vs_fe
        bar, tick = options.progress_bar(sum(len(sw.strokes_m) for sw in results.stroke.values()), "report: summary")
        with bar:
            refined = paper.refined_sweeps(machine, results.stroke, how, segments, progress=tick)
            heads = paper.headline(machine, results.stroke, how, refined=refined)
        # the refined stroke sweeps are the summary's: the other studies again beside the paper's
        bar, tick = options.progress_bar(paper.count_configurations(0, 31, plan, len(supports)),
                                         f"report: studies, N = {segments}")
        with bar:
            beside = paper.refined_studies(machine, plan, segments, how, progress=tick, stroke=refined)
        extra[1:1] = [build.frf_section(stage, machine, heads), build.placement_section(machine, plan),
                      build.refined_section(stage, results, beside, paper.differences(results, beside), segments)]
        if machine.uncertainty:
            extra.append(build.uncertainty_section(stage, _uncertainty(machine, args)))
        made = options.provenance(args, how.segments)  # the paper's studies: three blocks
        rule = made.pop("segments_rule", None)
        made["refined_segments"] = str(segments)  # the summary's and the studies beside them
        if rule:
            made["refined_segments_rule"] = rule
        build.write_report(stage, machine, results, rows, extra, fe_error, heads, made, refined=refined)
        interrupts.raise_kept()  # interrupted in a callback: the old report stays
    findings = json.loads((out / "findings.json").read_text())
    for f in findings:
        print(f"finding {f['id']}: {VERDICTS[f['holds']]} - {f['statement']}")
    print(f"report: {(out / 'index.html').resolve()}")
    return 0


UNCERTAINTY_SAMPLES = 256  # base samples of the report's uncertainty section (bs-pin uncertainty for more)


def _uncertainty(machine: Machine, args: argparse.Namespace) -> dict:
    """The machine file's [uncertainty] over the paper's mountings the machine can take, 23 stroke points."""
    from ..studies import uncertainty

    strokes = tuple(float(s) for s in paper.even_points(machine.stroke.min, machine.stroke.max, 23))
    setup = uncertainty.Setup(machine.uncertainty, UNCERTAINTY_SAMPLES, 0, machine.paper_mountings, strokes)
    bar, _ = options.progress_bar(setup.samples, "report: uncertainty", unit="sample")
    with bar:
        result = uncertainty.run(machine, setup, options.machine_table(args), progress=bar.update)
    return uncertainty.summarize(result)


def _validation(machine: Machine, out: Path) -> ValidationSet | None:
    """The FE validation for the report, or None (with a note) when OpenSeesPy is missing."""
    try:
        fe.opensees()
    except ImportError as err:
        print(f"note: no FE validation in the report (OpenSeesPy unavailable: {err}); "
              "finding 7 stays not evaluated", file=sys.stderr)
        return None
    strokes = paper.even_points(machine.stroke.min, machine.stroke.max, 5)
    bar, tick = options.progress_bar(validation_steps(len(strokes), len(machine.paper_mountings)),
                                     "report: FE validation")
    with bar:
        result = validate_all(machine, strokes, progress=tick)
    from ..report import build

    build.write_convergence_png(result, out / CONVERGENCE_PNG)
    return result
