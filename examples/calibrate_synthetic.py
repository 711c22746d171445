"""Calibrate the model to a (synthetic) measured axis: FRFs -> EMA -> modal table -> fit.

The "measured" axis is the reference machine with a softer nut (x0.6), stiffer bearings (x1.4)
and softer guides (x0.8). Its FRFs at two configurations go through the EMA (sdypy-EMA, LSCF
poles picked from the stability diagram) into a modal table; the six lowest modes of eight more
configurations (as a modal test would list them) are added; then the catalogue machine is fitted
to all of them and the statistics say what the data determine.

    python examples/calibrate_synthetic.py        (writes ema-stability.png in the working folder)
"""

from __future__ import annotations

import numpy as np

from bs_pin.report.files import save_figure
from bs_pin.model.machine import reference_machine
from bs_pin.measured.measurements import Configuration
from bs_pin.report.calibration import stability_figure
from bs_pin.measured import calibration, ema, synthetic

catalogue = reference_machine()
true = calibration.with_values(catalogue, {"nut.axial": 0.6 * catalogue.nut.axial,
                                           "bearing.axial": 1.4 * catalogue.bearing.axial,
                                           "guides.normal": 0.8 * catalogue.guides.normal})
configs = [Configuration("fixed-fixed", s, w) for s in (0.3, 0.5, 0.75, 1.0, 1.25) for w in (0.0, 60.0)]

# 1. EMA of the FRFs of two configurations (table accelerometers, hammer along x at the table)
table_sensors = tuple(s for s in synthetic.DEFAULT_SENSORS if s.body == "table")
lines = np.arange(0.0, 700.0001, 0.5)
rows = []
for config in configs[:2]:
    frfs = synthetic.synthetic_frfs(true, config, table_sensors, lines, damping_ratio=0.02, noise=0.001)
    result = ema.identify(frfs, 5.0, 600.0)
    feed = ema.feed_mode_of(result, 0)  # the table sensor along x sees the feed mode most
    print(f"EMA {config.describe()}: " + ", ".join(f"{f:.2f} Hz" for f in result.frequencies_hz))
    rows += [synthetic.MeasuredMode(config, "feed" if j == feed else "", float(f), float(z))
             for j, (f, z) in enumerate(zip(result.frequencies_hz, result.damping))]
save_figure(stability_figure(result), "ema-stability.png")

# 2. the other configurations' six lowest modes, 0.2 % frequency noise
rows += synthetic.synthetic_modes(true, configs[2:], count=6, noise=0.002, seed=1)

# 3. the fit: the default joint stiffnesses, multi-start, 95 % intervals
fit = calibration.calibrate(catalogue, rows)
print(f"rms frequency error {fit.rms_before_pct:.2f} % -> {fit.rms_after_pct:.3f} %")
for p in fit.parameters:
    truth = calibration.parameter_value(true, p.name)
    print(f"{p.name:18s} true {truth:10.4g}  fitted {p.value:10.4g}  95 % [{p.ci95[0]:.4g}, {p.ci95[1]:.4g}]  "
          f"{p.verdict}")
for c in fit.combinations:
    print(f"determined: {c.description}; to separate them: {c.separate_by}")
