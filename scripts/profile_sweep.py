"""Where the fast path's time goes: cProfile of one stroke sweep, per configuration.

    python scripts/profile_sweep.py [--segments 3] [--strokes 2000]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

import numpy as np

from bs_pin.solvers.sweep import sweep
from bs_pin.model.machine import reference_machine


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, default=3)
    parser.add_argument("--strokes", type=int, default=2000)
    args = parser.parse_args()
    machine = reference_machine()
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, args.strokes)
    sweep(machine, strokes[:10], segments=args.segments)  # build the model first
    profile = cProfile.Profile()
    profile.enable()
    sweep(machine, strokes, segments=args.segments)
    profile.disable()
    stats = pstats.Stats(profile)
    total = stats.total_tt
    print(f"N = {args.segments}: {1e6 * total / args.strokes:.1f} us per configuration in all")
    rows = sorted(stats.stats.items(), key=lambda kv: -kv[1][2])  # by own time
    for (file, line, name), (_, _, own, _, _) in rows[:10]:
        where = "numpy " + name if "numpy" in file else f"{file.rsplit('/', 1)[-1]}:{name}"
        print(f"  {1e6 * own / args.strokes:8.2f} us  {100 * own / total:5.1f} %  {where}")


if __name__ == "__main__":
    main()
