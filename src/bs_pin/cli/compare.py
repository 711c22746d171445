"""``bs-pin compare A.toml B.toml [...]``: the summary and the stroke curves of several machines side by side."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..report.files import save_figure, staged_folder, write_csv
from ..model.machine import SUPPORTS
from ..studies import paper
from . import interrupts, options


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "compare", help="several machines side by side: how stiff, how fast, where weakest, and the differences",
        description="The report's summary (lowest and highest static stiffness and feed mode over the stroke "
                    "and where, the lowest lateral and torsional modes) of each machine, for both supports "
                    "(a machine whose far bearing is radial-only: fixed-floating alone, fixed-fixed shown as "
                    "not mounted), with the differences from the first machine in absolute and relative terms, "
                    "and the stroke curves overlaid. 'reference' names the embedded reference machine.")
    p.add_argument("machines", nargs="+", metavar="MACHINE", help="machine TOML files (or 'reference')")
    options.add_out(p, "compare")
    p.add_argument("--points", type=int, default=23, metavar="N", help="strokes per sweep (default 23)")
    p.add_argument("--allow-implausible", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(func=run)
    return p


QUANTITIES = (("stiffness_min", "lowest stiffness", 1e6, "N/um"), ("stiffness_max", "highest stiffness", 1e6, "N/um"),
              ("feed_min", "lowest feed mode", 1.0, "Hz"), ("feed_max", "highest feed mode", 1.0, "Hz"),
              ("first_lateral", "lowest lateral mode", 1.0, "Hz"), ("first_torsion", "lowest torsional mode", 1.0, "Hz"))


def run(args: argparse.Namespace) -> int:
    from ..report import build, plots  # matplotlib: only when a page is made

    options.check_option_count(args.points, "--points", 3)
    out = options.out_folder(args)
    loaded = []
    for given in args.machines:
        args.machine = None if given == "reference" else given
        loaded.append((given, options.machine_from_args(args)))
    # each machine by the name its file declares; where two share one (a machine and its
    # calibrated copy), the file as given beside it
    names = [m.name for _, m in loaded]
    machines = [(m.name if names.count(m.name) == 1 else f"{m.name} ({given})", m) for given, m in loaded]
    curves, heads = {}, {}
    mounted = {name: machine.paper_mountings for name, machine in machines}
    bar, tick = options.progress_bar(sum(map(len, mounted.values())) * args.points * 2, "compare")
    with bar:
        for name, machine in machines:
            strokes = paper.even_points(machine.stroke.min, machine.stroke.max, args.points)
            sweeps = {s: paper.stroke_sweep(machine, s, strokes, progress=tick) for s in mounted[name]}
            curves[name] = sweeps
            refined = paper.refined_sweeps(machine, sweeps, progress=tick)  # ticks as it goes
            heads[name] = paper.headline(machine, sweeps, refined=refined)
    first = machines[0][0]
    header = ["machine", "support"] + [f"{key}_{'n_per_m' if unit == 'N/um' else 'hz'}" for key, _, _, unit in QUANTITIES] \
        + [f"{key}_at_m" for key, _, _, _ in QUANTITIES] + [f"{key}_change_from_first" for key, _, _, _ in QUANTITIES]
    rows, table = [], []
    for name, _ in machines:
        for support in SUPPORTS:
            if support not in heads[name]:  # a radial-only far bearing: no row in the CSV, "not mounted" on the page
                table.append([name, support, *(["not mounted"] * len(QUANTITIES))])
                continue
            h, h0 = heads[name][support], heads[first].get(support)
            values = [getattr(h, key)[0] for key, _, _, _ in QUANTITIES]
            where = [getattr(h, key)[1] for key, _, _, _ in QUANTITIES]
            # no change where the first machine has not this mounting: empty, not NaN
            change = ["" if h0 is None else v / getattr(h0, key)[0] - 1.0 for v, (key, _, _, _) in zip(values, QUANTITIES)]
            rows.append([name, support, *values, *where, *change])
            cells = []
            for (key, _, scale, unit), v, w, c in zip(QUANTITIES, values, where, change):
                diff = ("" if name == first or h0 is None else
                        f" ({(v - getattr(h0, key)[0]) / scale:+.3g} {unit}, {100 * c:+.1f} %)")
                cells.append(f"{v / scale:.4g} at {w:.3g} m{diff}")
            table.append([name, support, *cells])
    unmounted = [name for name in mounted if len(mounted[name]) < len(SUPPORTS)]
    note = ("" if not unmounted else
            f" Not mounted fixed-fixed: {', '.join(f'`{n}`' for n in unmounted)} ({paper.NOT_FIXED_FIXED}); "
            "the fixed-floating rows compare as usual.")
    with staged_folder(out) as stage:
        write_csv(stage / "compare.csv", header, rows)
        save_figure(plots.compare_figure(curves), stage / "compare.png")
        provenance = options.provenance(args)
        provenance["machine"] = ", ".join(args.machines)
        body = (f"Each machine over its whole stroke, {'the supports it takes' if unmounted else 'both supports'}; "
                "in brackets the difference from "
                f"`{first}`, absolute and relative. Stiffness along x at the table, frequencies of the "
                f"three-block screw except the lateral and torsional modes (refined screw, N chosen by "
                f"convergence: {', '.join(f'{n} {next(iter(h.values())).segments}' for n, h in heads.items())} "
                f"bodies).{note} Data: [compare.csv](compare.csv).\n\n"
                + build.markdown_table(["machine", "support", *[label for _, label, _, _ in QUANTITIES]], table)
                + "\n\n![the stroke curves](compare.png)")
        sections = [("Side by side", body), build.provenance_section(provenance)]
        title = "bs_pin comparison — " + " vs ".join(label for label, _ in machines)
        (stage / "index.md").write_text(build.markdown_document(title, sections))
        (stage / "index.html").write_text(build.html_document(title, sections))
        (stage / "provenance.json").write_text(json.dumps(provenance, indent=2) + "\n")
        interrupts.raise_kept()  # interrupted in a callback: the old folder stays
    print(f"compare: {(out / 'index.html').resolve()}")
    return 0
