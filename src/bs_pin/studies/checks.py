"""The catalogue checks of a machine's screw beside the model's own numbers."""

from __future__ import annotations

from dataclasses import replace

from ..model import catalogue
from ..solvers.analysis import first_screw_bending_hz
from ..model.machine import SUPPORTS, Machine


def screw_checks(machine: Machine) -> list[dict[str, float | str]]:
    """Per support: the catalogue critical speed [1/min] and buckling load [N] with their
    permissible values (:mod:`bs_pin.model.catalogue`), and 60 x the model's first bending frequency
    of the refined screw, alone and with the nut (``model_screw_alone_rpm``,
    ``model_with_nut_rpm``)."""
    s = machine.screw
    rows = catalogue.screw_limits(s.span, s.diameter, s.youngs_modulus, s.density, SUPPORTS)
    # the catalogue idealises the screw alone between its supports: the model's counterpart is the
    # screw with the nut's radial and tilt springs released; with the nut on, it is a middle support
    alone = replace(machine, nut=replace(machine.nut, radial=0.0, tilt=0.0))
    for row in rows:
        row["model_screw_alone_rpm"] = 60.0 * first_screw_bending_hz(alone, str(row["support"]))
        row["model_with_nut_rpm"] = 60.0 * first_screw_bending_hz(machine, str(row["support"]))
    return rows
