"""How sure is the answer: the static stiffness and feed mode of an axis whose nut and support
bearings are known to ±20 % and ±30 %, as bands over the stroke and Sobol' indices.

Prints, for each mounting, the minimum static stiffness and feed mode over the stroke (nominal,
and the 5 % and 95 % quantiles over the samples), which input matters most for each, and the
probability that the axis keeps 200 N/um everywhere; writes ``uncertainty_bands.png``.

    python examples/uncertainty.py [--machine my-axis.toml] [--samples 256]
"""
from __future__ import annotations

import argparse

import numpy as np

import bs_pin
from bs_pin.model.machine import uncertain_inputs
from bs_pin.report.files import save_figure
from bs_pin.report.plots import uncertainty_bands_figure
from bs_pin.studies import uncertainty


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--machine", help="machine TOML (default: the reference machine)")
    parser.add_argument("--samples", type=int, default=256, help="base samples N (N (D + 2) evaluations)")
    args = parser.parse_args(argv)
    machine = bs_pin.load_machine(args.machine) if args.machine else bs_pin.reference_machine()
    inputs = uncertain_inputs(machine, {}, {"nut.axial": "±20 %", "bearing.axial": "±30 %", "bearing.tilt": "±30 %"})
    strokes = tuple(np.linspace(machine.stroke.min, machine.stroke.max, 23))
    setup = uncertainty.Setup(inputs, args.samples, 0, ("fixed-fixed", "fixed-floating"), strokes)
    need = uncertainty.parse_requirement("static_axial_stiffness >= 200 N/um")
    data = uncertainty.summarize(uncertainty.run(machine, setup, requirements=[need]))
    for support, d in data["supports"].items():
        k, f = d["min_static_axial_stiffness_n_per_m"], d["min_feed_mode_hz"]
        st_k = d["sobol"]["min_static_axial_stiffness_n_per_m"]["ST"]
        st_f = d["sobol"]["min_feed_mode_hz"]["ST"]
        print(f"{support}: min stiffness {k['nominal'] / 1e6:.1f} N/um (p5 {k['p5'] / 1e6:.1f}, p95 {k['p95'] / 1e6:.1f}), "
              f"mostly {max(st_k, key=st_k.get)}; min feed mode {f['nominal']:.1f} Hz (p5 {f['p5']:.1f}, "
              f"p95 {f['p95']:.1f}), mostly {max(st_f, key=st_f.get)}; "
              f"P(>= 200 N/um everywhere) = {d['requirements'][0]['probability']:.2f}")
    save_figure(uncertainty_bands_figure(data), "uncertainty_bands.png")
    return data


if __name__ == "__main__":
    main()
