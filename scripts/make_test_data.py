"""Make a synthetic modal test of the reference axis: the files of examples/calibrate/.

A "true" axis (the reference machine with nut.axial x0.6, bearing.axial x1.4, guides.normal x0.8
by default) is measured fixed-fixed at five strokes, without and with a 60 kg workpiece: the
six lowest modes of each configuration with relative frequency noise (modes.csv), their shapes
at ten sensors with noise (sensors.toml, shapes.csv), and the FRFs of two configurations as UFF
58 files (accelerance, modal damping, complex noise). With --segments N > 3 the data come from a
refined screw (rigid finite elements), so the three-block model fitted to them has a model-form
error, as a real axis would give it.

    python scripts/make_test_data.py [--out examples/calibrate] [--noise 0.002] [--segments 3]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from bs_pin.model.machine import reference_machine
from bs_pin.measured.measurements import (
    Configuration,
    sensors_toml,
)
from bs_pin.report.measured_files import write_frf_uff, write_modal_table, write_shapes_csv
from bs_pin.measured import calibration, synthetic

OFFSETS = {"nut.axial": 0.6, "bearing.axial": 1.4, "guides.normal": 0.8}
STROKES = (0.3, 0.5, 0.75, 1.0, 1.25)
FRF_CONFIGS = (Configuration("fixed-fixed", 0.5), Configuration("fixed-fixed", 1.0, 60.0))


def true_machine(offsets: dict[str, float] = OFFSETS):
    m = reference_machine()
    return calibration.with_values(m, {k: calibration.parameter_value(m, k) * f for k, f in offsets.items()})


def frf_name(config: Configuration) -> str:
    wp = f"-{config.workpiece_mass_kg:g}kg" if config.workpiece_mass_kg else ""
    return f"frf-{config.support}-s{config.stroke_m:g}{wp}.uff"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "examples" / "calibrate"))
    p.add_argument("--noise", type=float, default=0.002, help="relative frequency noise (default 0.002)")
    p.add_argument("--shape-noise", type=float, default=0.01, help="shape noise / largest value (default 0.01)")
    p.add_argument("--frf-noise", type=float, default=0.001, help="FRF noise / peak (default 0.001)")
    p.add_argument("--damping", type=float, default=0.02, help="modal damping ratio (default 0.02)")
    p.add_argument("--segments", type=int, default=3, help="screw bodies of the model measured (default 3)")
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    machine = true_machine()
    configs = [Configuration("fixed-fixed", s, w) for s in STROKES for w in (0.0, 60.0)]
    rows = synthetic.synthetic_modes(machine, configs, 6, args.noise, args.seed, args.damping,
                                     segments=args.segments)
    offsets = ", ".join(f"{k} x{v:g}" for k, v in OFFSETS.items())
    write_modal_table(out / "modes.csv", rows, comment=f"synthetic modal test (scripts/make_test_data.py): "
                      f"reference machine with {offsets}; {args.noise:g} relative frequency noise")
    sensors = synthetic.DEFAULT_SENSORS
    (out / "sensors.toml").write_text(sensors_toml(sensors), encoding="utf-8")
    write_shapes_csv(out / "shapes.csv", synthetic.synthetic_shapes(machine, rows, sensors, args.shape_noise,
                                                                     args.seed, args.segments), sensors)
    table = tuple(s for s in sensors if s.body == "table")
    lines = np.arange(0.0, 700.0001, 0.5)
    for k, config in enumerate(FRF_CONFIGS):
        frfs = synthetic.synthetic_frfs(machine, config, table, lines, args.damping, args.frf_noise,
                                        args.seed + k, segments=args.segments)
        write_frf_uff(out / frf_name(config), frfs, config)
    print(f"wrote {len(rows)} modes of {len(configs)} configurations, shapes at {len(sensors)} sensors and "
          f"{len(FRF_CONFIGS)} FRF files to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
