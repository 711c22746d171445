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

import importlib
from typing import TYPE_CHECKING, Any

from .version import VERSION as __version__

# The public names and the module each comes from. They are imported on first use (PEP 562),
# not with the package: `import bs_pin.cli.main` (the `bs-pin` command) then costs nothing
# before its Ctrl-C guard is in place, and a script that needs one module does not pay for all.
_EXPORTS: dict[str, str] = {
    "Analysis": "solvers.analysis", "ModeInfo": "solvers.analysis", "analyse": "solvers.analysis", "analyse_urdf": "solvers.analysis",
    "SweepResult": "solvers.plan", "sweep": "solvers.sweep",
    "ArgumentError": "errors", "BsPinError": "errors", "ConfigError": "errors", "FieldError": "errors",
    "MeasurementError": "errors", "ModelError": "errors", "StrokeError": "errors",
    "UrdfError": "errors", "WorkpieceError": "errors",
    "Layout": "model.layout", "Workpiece": "model.layout", "build_layout": "model.layout", "dof_labels": "model.layout",
    "SUPPORTS": "model.machine", "Machine": "model.machine", "load_machine": "model.machine", "machine_from_toml": "model.machine",
    "reference_machine": "model.machine",
    "Comparison": "studies.crosscheck", "crosscheck": "studies.crosscheck",
}

if TYPE_CHECKING:  # what type checkers and editors see: the same names, imported as usual
    from .solvers.analysis import Analysis, ModeInfo, analyse, analyse_urdf
    from .solvers.plan import SweepResult
    from .solvers.sweep import sweep
    from .errors import (
        ArgumentError,
        BsPinError,
        ConfigError,
        FieldError,
        MeasurementError,
        ModelError,
        StrokeError,
        UrdfError,
        WorkpieceError,
    )
    from .model.layout import Layout, Workpiece, build_layout, dof_labels
    from .model.machine import (
        SUPPORTS,
        Machine,
        load_machine,
        machine_from_toml,
        reference_machine,
    )
    from .studies.crosscheck import Comparison, crosscheck

__all__ = [
    "__version__",
    # machines and configurations
    "Machine", "Workpiece", "Layout", "SUPPORTS",
    "load_machine", "machine_from_toml", "reference_machine", "build_layout", "dof_labels",
    # results
    "Analysis", "ModeInfo", "SweepResult", "Comparison",
    "analyse", "analyse_urdf", "sweep", "crosscheck",
    # errors
    "BsPinError", "FieldError", "ConfigError", "MeasurementError", "StrokeError", "WorkpieceError", "UrdfError",
    "ModelError", "ArgumentError",
]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value  # once: later lookups are plain attribute reads
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
