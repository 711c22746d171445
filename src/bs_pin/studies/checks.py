"""The catalogue checks of a machine's screw beside the model's own numbers."""

from __future__ import annotations

from dataclasses import replace

from ..model import catalogue
from ..model.machine import Machine
from ..model.rules import CATALOGUE_NAMES
from ..solvers.analysis import first_screw_bending_hz

PLAIN_NUT_OF_SPAN = 1e-3  # "model alone": the nut block shrunk to this share of the span (a plain screw)


def plain_screw(machine: Machine) -> Machine:
    """The catalogue's case on the machine's own bearings: the screw alone, plain over its whole
    span (the nut's radial and tilt springs released, its rigid block over the screw shrunk to
    PLAIN_NUT_OF_SPAN of the span)."""
    nut = replace(machine.nut, radial=0.0, tilt=0.0, length=PLAIN_NUT_OF_SPAN * machine.screw.span)
    return replace(machine, nut=nut)


def screw_checks(machine: Machine, supports: tuple[str, ...] | None = None) -> list[dict[str, float | str]]:
    """Per mounting (default every one the machine can take, :attr:`Machine.mountings`): the catalogue critical speed [1/min] and
    buckling load [N] with their permissible values (:mod:`bs_pin.model.catalogue`) and the
    catalogue's name of the mounting (``catalogue_name``), and 60 x the model's first bending
    frequency of the refined screw: the plain screw on the machine's bearings
    (``model_screw_alone_rpm``, :func:`plain_screw`) and the screw with the nut, which holds it
    in the middle (``model_with_nut_rpm``)."""
    s = machine.screw
    supports = supports if supports is not None else machine.mountings
    rows = catalogue.screw_limits(s.span, s.diameter, s.youngs_modulus, s.density, supports, s.dn_limit, s.nominal_d)
    alone = plain_screw(machine)
    for row in rows:
        support = str(row["support"])
        row["catalogue_name"] = CATALOGUE_NAMES[support]
        row["model_screw_alone_rpm"] = 60.0 * first_screw_bending_hz(alone, support)
        row["model_with_nut_rpm"] = 60.0 * first_screw_bending_hz(machine, support)
    return rows
