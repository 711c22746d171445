"""How the Sobol' indices of an uncertainty run converge as the base samples N grow.

The minimum feed mode over the stroke (fixed-fixed) with ``nut.axial ±30 %`` and ``table.mass
±30 %`` (uniform), as ``bs-pin uncertainty`` computes it (the same design, evaluation and SALib
estimator), at N = 64, 128, ... ``--max``: first-order and total indices with their bootstrap
95 % intervals, and the reference the tests hold the first-order ones to, the variance
decomposition of the same model by 10 x 10 Gauss-Legendre quadrature.

    python scripts/sobol_convergence.py [--max 4096] [--json] [--plot docs/uncertainty-convergence.png]
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from bs_pin.model.machine import reference_machine
from bs_pin.model.uncertainty import parse_spec
from bs_pin.studies import uncertainty as unc

FIELDS = ("nut.axial", "table.mass")


def setup_for(n: int, points: int = 9) -> tuple[object, unc.Setup]:
    m = reference_machine()
    specs = (parse_spec("nut.axial", "±30 %", m.nut.axial), parse_spec("table.mass", "±30 %", m.table.mass))
    strokes = tuple(np.linspace(m.stroke.min, m.stroke.max, points))
    return m, unc.Setup(specs, n, 0, ("fixed-fixed",), strokes)


def quadrature(points: int = 9) -> dict[str, float]:
    """S1 of the minimum feed mode by 10 x 10 Gauss-Legendre quadrature of the same model."""
    m, setup = setup_for(2, points)
    nodes, weights = np.polynomial.legendre.leggauss(10)
    u, w = 0.5 * (nodes + 1.0), 0.5 * weights
    grid = np.array([[a, b] for a in u for b in u])
    values = np.column_stack([d.ppf(grid[:, i]) for i, d in enumerate(setup.distributions)])
    y = unc.evaluate_chunk(unc.ChunkTask(m, None, setup, 0, values))["feed"][:, 0].min(axis=1).reshape(10, 10)
    mean = w @ y @ w
    var = w @ (y - mean) ** 2 @ w
    return {FIELDS[0]: float(w @ (y @ w - mean) ** 2) / var, FIELDS[1]: float(w @ (w @ y - mean) ** 2) / var}


def rows(largest: int) -> list[dict]:
    out = []
    n = 64
    while n <= largest:
        m, setup = setup_for(n)
        s = unc.summarize(unc.run(m, setup))["supports"]["fixed-fixed"]["sobol"]["min_feed_mode_hz"]
        out.append({"base_samples": n, "evaluations": setup.samples, **{k: s[k] for k in ("S1", "ST", "S1_conf", "ST_conf")}})
        n *= 2
    return out


def plot(data: list[dict], reference: dict[str, float], path: str) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.2))
    axes = fig.subplots(1, 2, sharey=True)
    n = np.array([r["base_samples"] for r in data])
    for ax, key, title in ((axes[0], "S1", "first-order S1"), (axes[1], "ST", "total ST")):
        for i, field in enumerate(FIELDS):
            value = np.array([r[key][field] for r in data])
            conf = np.array([r[f"{key}_conf"][field] for r in data])
            ax.errorbar(n * (1.0 + 0.04 * i), value, yerr=conf, marker="o", capsize=3, label=field)
            if key == "S1":
                ax.axhline(reference[field], color=f"C{i}", ls=":", lw=1)
        ax.set(xscale="log", xlabel="base samples N (N (D + 2) evaluations)", title=f"{title} of the minimum feed mode")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("index (bars: bootstrap 95 %)")
    axes[0].legend(title="dotted: 10 x 10 quadrature", fontsize=8, title_fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max", type=int, default=4096, help="the largest N (a power of two, default 4096)")
    parser.add_argument("--json", action="store_true", help="print one JSON object only")
    parser.add_argument("--plot", metavar="FILE.png")
    args = parser.parse_args()
    data, reference = rows(args.max), quadrature()
    if args.plot:
        plot(data, reference, args.plot)
    if args.json:
        print(json.dumps({"rows": data, "quadrature_S1": reference}))
        return 0
    print(f"{'N':>6} " + " ".join(f"{k + ' ' + f:>26}" for k in ("S1", "ST") for f in FIELDS))
    for r in data:
        print(f"{r['base_samples']:>6} " + " ".join(f"{r[k][f]:>17.3f} ± {r[k + '_conf'][f]:.3f}"
                                                for k in ("S1", "ST") for f in FIELDS))
    print("quadrature S1: " + ", ".join(f"{f} {v:.3f}" for f, v in reference.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
