"""Quickstart: the feed mode and static stiffness of the reference axis, then a stroke sweep."""
import matplotlib.pyplot as plt
import numpy as np

import bs_pin

machine = bs_pin.reference_machine()  # or bs_pin.load_machine("my-axis.toml")
result = bs_pin.analyse(bs_pin.build_layout(machine, stroke=0.75))
print(f"feed mode #{result.feed_mode_number}: {result.feed_mode_hz:.2f} Hz, "
      f"static stiffness {result.static_axial_stiffness_n_per_m / 1e6:.1f} N/um")

strokes = np.linspace(machine.stroke.min, machine.stroke.max, 23)
sweep = bs_pin.sweep(machine, strokes, support="fixed-fixed")
plt.plot(strokes, sweep.feed_mode_hz, "o-")
plt.xlabel("nut position [m]"), plt.ylabel("feed-mode frequency [Hz]")
plt.savefig("quickstart.png")
