"""Fixed-fixed against fixed-floating, with and without a workpiece, over the whole stroke.

Prints, for each case, where the axis is weakest (lowest static axial stiffness) and slowest
(lowest feed-mode frequency), and writes ``compare_supports.png`` with both curves.

    python examples/compare_supports.py [--machine my-axis.toml] [--workpiece-mass 60]
"""
from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")  # this script only writes a file
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import bs_pin  # noqa: E402


def weakest(machine: bs_pin.Machine, support: str, workpiece: bs_pin.Workpiece | None,
            strokes: np.ndarray) -> tuple[bs_pin.SweepResult, float, float]:
    """The sweep, the stroke [m] of the lowest stiffness and the stroke of the lowest feed mode."""
    result = bs_pin.sweep(machine, strokes, support=support, workpiece=workpiece)
    return (result, float(strokes[np.argmin(result.static_axial_stiffness_n_per_m)]),
            float(strokes[np.argmin(result.feed_mode_hz)]))


def main(argv: list[str] | None = None) -> dict[tuple[str, bool], bs_pin.SweepResult]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--machine", help="machine TOML file (default: the reference machine)")
    parser.add_argument("--workpiece-mass", type=float, default=60.0, help="[kg] (default 60)")
    parser.add_argument("--png", default="compare_supports.png")
    args = parser.parse_args(argv)
    machine = bs_pin.load_machine(args.machine) if args.machine else bs_pin.reference_machine()
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, 45)
    cube = bs_pin.Workpiece(args.workpiece_mass, (0.0, 0.0), machine.workpiece.side)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    results = {}
    for support in bs_pin.SUPPORTS:
        for workpiece in (None, cube):
            result, at_k, at_f = weakest(machine, support, workpiece, strokes)
            results[(support, workpiece is not None)] = result
            label = f"{support}, " + (f"{workpiece.mass:g} kg cube" if workpiece else "no workpiece")
            print(f"{label:32s} lowest stiffness {result.static_axial_stiffness_n_per_m.min() / 1e6:7.1f} "
                  f"N/um at s = {at_k:.3f} m, lowest feed mode {result.feed_mode_hz.min():7.2f} Hz "
                  f"at s = {at_f:.3f} m")
            style = "-" if workpiece is None else "--"
            left.plot(strokes, result.static_axial_stiffness_n_per_m / 1e6, style, label=label)
            right.plot(strokes, result.feed_mode_hz, style, label=label)
    left.set(xlabel="nut position s [m]", ylabel="static axial stiffness [N/um]")
    right.set(xlabel="nut position s [m]", ylabel="feed-mode frequency [Hz]")
    for ax in (left, right):
        ax.grid(alpha=0.3)
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.png}")
    return results


if __name__ == "__main__":
    main()
