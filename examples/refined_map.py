"""Where to clamp the workpiece, on a refined screw: the feed-mode map over the table.

The paper's map uses its three-block screw. This one sweeps the workpiece over the table on a
refined screw of N bodies (default 33) through ``bs_pin.sweep(..., modes=False)``: the study
backend, which finds only the static stiffness and the feed mode of each placement and proves
each one (a placement it cannot prove is solved by the full banded path). Prints the best and
the worst placement on both screws and how far the two maps lie apart, and writes
``refined_map.png`` (the refined map, and its difference from the three-block one).

    python examples/refined_map.py [--machine my-axis.toml] [--segments 33] [--grid 25 19]
"""
from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")  # this script only writes a file
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import bs_pin  # noqa: E402


def feed_map(machine: bs_pin.Machine, segments: int, stroke: float, u: np.ndarray, v: np.ndarray,
             support: str) -> bs_pin.SweepResult:
    """The machine's workpiece centred at every (u, v) [m] of the grid, nut at ``stroke`` [m]."""
    cube = machine.workpiece
    workpieces = [bs_pin.Workpiece(cube.mass, (float(x), float(y)), cube.side) for y in v for x in u]
    return bs_pin.sweep(machine, [stroke] * len(workpieces), support, workpieces, segments, modes=False)


def main(argv: list[str] | None = None) -> dict[str, np.ndarray]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--machine", help="machine TOML file (default: the reference machine)")
    parser.add_argument("--segments", type=int, default=33, help="screw bodies of the refined screw (default 33)")
    parser.add_argument("--grid", type=int, nargs=2, default=(25, 19), metavar=("NU", "NV"))
    parser.add_argument("--support", default="fixed-fixed")
    parser.add_argument("--png", default="refined_map.png")
    args = parser.parse_args(argv)
    machine = bs_pin.load_machine(args.machine) if args.machine else bs_pin.reference_machine()
    stroke = 0.6 * machine.stroke.min + 0.4 * machine.stroke.max
    half_u = machine.table.size[0] / 2 - machine.workpiece.side / 2
    half_v = machine.table.size[1] / 2 - machine.workpiece.side / 2
    u, v = np.linspace(-half_u, half_u, args.grid[0]), np.linspace(-half_v, half_v, args.grid[1])
    maps = {}
    for name, n in (("three blocks", 3), (f"N = {args.segments}", args.segments)):
        result = feed_map(machine, n, stroke, u, v, args.support)
        f = result.feed_mode_hz.reshape(len(v), len(u))
        maps[name] = f
        best, worst = np.unravel_index(np.argmax(f), f.shape), np.unravel_index(np.argmin(f), f.shape)
        print(f"{name:13s} best {f.max():7.2f} Hz at (u, v) = ({u[best[1]]:+.3f}, {v[best[0]]:+.3f}) m, "
              f"worst {f.min():7.2f} Hz at ({u[worst[1]]:+.3f}, {v[worst[0]]:+.3f}) m"
              + (f"; {int(result.fallback.sum())} of {result.fallback.size} placements needed the banded path"
                 if n > 3 and result.fallback is not None else ""))
    refined, three = maps[f"N = {args.segments}"], maps["three blocks"]
    print(f"the refined map lies {100 * np.max(np.abs(refined / three - 1)):.2f} % from the three-block one at most")
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.4))
    extent = (u[0], u[-1], v[0], v[-1])
    image = left.imshow(refined, origin="lower", extent=extent, aspect="equal", cmap="viridis")
    fig.colorbar(image, ax=left, label="feed-mode frequency [Hz]")
    left.set(title=f"Feed mode, refined screw (N = {args.segments}), {args.support}", xlabel="u [m]", ylabel="v [m]")
    diff = right.imshow(100 * (refined / three - 1), origin="lower", extent=extent, aspect="equal", cmap="cividis")
    fig.colorbar(diff, ax=right, label="refined / three-block - 1 [%]")
    right.set(title="Refined against the paper's three-block screw", xlabel="u [m]", ylabel="v [m]")
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.png}")
    return maps


if __name__ == "__main__":
    main()
