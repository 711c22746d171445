"""bs_pin: a ball-screw feed axis of a machine tool as a parametric multibody model.

How stiff is the axis, statically and dynamically, at every nut position, with each bearing
arrangement, with a workpiece clamped here? ::

    import bs_pin

    machine = bs_pin.reference_machine()             # or bs_pin.load_machine("my-axis.toml")
    layout = bs_pin.build_layout(machine, stroke=0.75, support="fixed-fixed")
    result = bs_pin.analyse(layout)                  # Pinocchio: CRBA mass matrix, Jacobian stiffness
    result.feed_mode_hz                              # [Hz] the axial mode of the table
    result.static_axial_stiffness_n_per_m            # [N/m] at the table

Units are SI throughout: m, kg, s, N, rad; stiffnesses in N/m and N*m/rad, frequencies in Hz.
Mode *indices* count from 0 (they index arrays); mode *numbers* count from 1 (what the
``bs-pin`` command prints and takes): ``result.feed_mode`` is an index,
``result.feed_mode_number`` its number.

Every error bs_pin raises on purpose is a :class:`BsPinError` that names the field, the value
and what is allowed.
"""

from __future__ import annotations

from .analysis import Analysis, ModeInfo, analyse, analyse_urdf
from .api import SweepResult, sweep
from .errors import (
    BsPinError,
    ConfigError,
    ModelError,
    StrokeError,
    UrdfError,
    WorkpieceError,
)
from .layout import Layout, Workpiece, build_layout, dof_labels
from .machine import (
    SUPPORTS,
    Machine,
    load_machine,
    machine_from_toml,
    reference_machine,
)
from .studies.crosscheck import Comparison, crosscheck
from .version import VERSION as __version__

__all__ = [
    "__version__",
    # machines and configurations
    "Machine", "Workpiece", "Layout", "SUPPORTS",
    "load_machine", "machine_from_toml", "reference_machine", "build_layout", "dof_labels",
    # results
    "Analysis", "ModeInfo", "SweepResult", "Comparison",
    "analyse", "analyse_urdf", "sweep", "crosscheck",
    # errors
    "BsPinError", "ConfigError", "StrokeError", "WorkpieceError", "UrdfError", "ModelError",
]
