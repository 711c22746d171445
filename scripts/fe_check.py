"""FE (OpenSeesPy beam screw) vs lumped feed-mode frequency over the stroke, and the FE modes.

Both sides use nut.model = "diagonal" (the paper's literal nut) with nut.torsion =
k_ax (p/2 pi)^2; the lead-coupled nut's FE (thread springs, engines.fe.lead_nut_springs) is the
primary validation of `bs-pin validate`. "FE rigid nut" makes the screw rigid over the nut length, as the lumped model
does, to separate that assumption from the cantilever idealisation.

Usage: python scripts/fe_check.py [--machine FILE] [--stroke 0.9]
"""

from __future__ import annotations

import argparse

import numpy as np

from bs_pin.solvers import analysis
from bs_pin.engines import fe
from bs_pin.model.layout import build_layout
from bs_pin.model.machine import SUPPORTS, Machine, load_machine, reference_machine
from bs_pin.studies import validation
from bs_pin.studies.validation import diagonal_nut_machine


def stroke_table(machine: Machine, strokes: np.ndarray) -> None:
    print(f"feed-mode frequency [Hz], nut.model = diagonal, nut.torsion = {machine.nut.torsion:.4g} N*m/rad")
    print(f"{'support':15s} {'s [m]':>6s} {'lumped':>8s} {'FE':>8s} {'err':>7s} {'FE rigid nut':>12s} {'err':>7s}")
    for support in SUPPORTS:
        for s in strokes:
            layout = build_layout(machine, float(s), support)
            f_lumped = analysis.analyse(layout, "lumped").feed_mode_hz
            f_fe = fe.fe_modes(layout, machine.screw).feed_mode_hz
            f_rigid = fe.fe_modes(layout, machine.screw, rigid_nut=True).feed_mode_hz
            print(f"{support:15s} {s:6.2f} {f_lumped:8.2f} {f_fe:8.2f} {f_fe / f_lumped - 1:+7.2%} "
                  f"{f_rigid:12.2f} {f_rigid / f_lumped - 1:+7.2%}")


def mode_table(machine: Machine, stroke: float, support: str, n: int = 10) -> None:
    """The first FE modes, each paired with the lumped mode of highest MAC at the shared points."""
    layout = build_layout(machine, stroke, support)
    result = fe.fe_modes(layout, machine.screw, n_modes=max(n, 12))
    lumped = analysis.analyse(layout, "lumped")
    at_points = validation.shapes_at_points(layout, lumped.modes.shapes, lumped.system.labels,
                                       result.points)
    mac = validation.mac_matrix(result.shapes, at_points)
    print(f"\nFE modes at s = {stroke} m, {support} ({result.n_elements} beam elements, "
          f"{result.n_dofs} equations, eigen residual {result.eigen_residual:.1e})")
    print(f"{'#':>2s} {'FE [Hz]':>9s} {'|table x|':>9s} {'dominant':>22s}  "
          f"{'best lumped':>11s} {'[Hz]':>8s} {'MAC':>5s} {'kind':>13s}")
    for j in range(n):
        shape = result.shapes[:, j]
        k = int(np.argmax(mac[j]))
        dominant = result.labels[int(np.argmax(np.abs(shape)))]
        feed = " <- feed" if j == result.feed_mode else ""
        print(f"{j:2d} {result.frequencies_hz[j]:9.2f} {abs(result.load_response[j]):9.4f} "
              f"{'/'.join(dominant):>22s}  {k:11d} {lumped.modes.frequencies_hz[k]:8.2f} "
              f"{mac[j, k]:5.2f} {lumped.mode_info(k).kind:>13s}{feed}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--machine", help="machine TOML (default: the reference machine)")
    parser.add_argument("--stroke", type=float, default=0.9, help="stroke of the mode table [m]")
    parser.add_argument("--points", type=int, default=12, help="strokes of the feed-mode table (>= 2)")
    args = parser.parse_args()
    if args.points < 2:
        parser.error(f"--points = {args.points}: give at least 2 (both ends of the stroke)")
    machine = diagonal_nut_machine(load_machine(args.machine) if args.machine else reference_machine())
    stroke_table(machine, np.linspace(machine.stroke.min, machine.stroke.max, args.points))
    for support in SUPPORTS:
        mode_table(machine, args.stroke, support)


if __name__ == "__main__":
    main()
