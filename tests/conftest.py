"""Shared fixtures and strategies: the reference machine and random valid machines."""

from __future__ import annotations

import dataclasses
import math
import os

import pytest
from hypothesis import settings
from hypothesis import strategies as st

from bs_pin.layout import Workpiece
from bs_pin.machine import SUPPORTS, Machine, reference_machine

# CI runs the same examples every time (a red CI must be reproducible); locally each run explores
# new ones. CI=true is set by the CI runner.
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.load_profile("ci" if os.environ.get("CI") == "true" else "default")

STIFFNESS_FIELDS = {
    "nut": ("axial", "radial", "tilt", "torsion"),
    "bearing": ("axial", "radial", "tilt"),
    "coupling": ("torsion",),
    "guides": ("normal", "lateral"),
}


@pytest.fixture(scope="session")
def machine() -> Machine:
    return reference_machine()


def scale_stiffnesses(m: Machine, alpha: float) -> Machine:
    """Every spring of the machine (and the screw's moduli) times alpha."""
    parts = {section: dataclasses.replace(getattr(m, section),
                                          **{f: getattr(getattr(m, section), f) * alpha for f in names})
             for section, names in STIFFNESS_FIELDS.items()}
    screw = dataclasses.replace(m.screw, youngs_modulus=m.screw.youngs_modulus * alpha,
                                shear_modulus=m.screw.shear_modulus * alpha)
    return dataclasses.replace(m, screw=screw, **parts)


def scale_masses(m: Machine, beta: float) -> Machine:
    """Every mass of the machine times beta (screw density, table, workpiece)."""
    return dataclasses.replace(
        m, screw=dataclasses.replace(m.screw, density=m.screw.density * beta),
        table=dataclasses.replace(m.table, mass=m.table.mass * beta),
        workpiece=dataclasses.replace(m.workpiece, mass=m.workpiece.mass * beta))


def _factor(lo: float = 0.3, hi: float = 3.0) -> st.SearchStrategy[float]:
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


@st.composite
def configurations(draw) -> tuple[Machine, float, str, Workpiece | None]:
    """A random valid machine, a stroke inside its travel, a support and maybe a workpiece."""
    m = reference_machine()
    m = scale_stiffnesses(m, draw(_factor()))
    m = scale_masses(m, draw(_factor()))
    f = {name: draw(_factor(0.5, 2.0)) for name in ("nut", "bearing", "guides", "coupling", "d", "lead", "h")}
    m = dataclasses.replace(
        m,
        nut=dataclasses.replace(m.nut, axial=m.nut.axial * f["nut"], model=draw(st.sampled_from(("lead", "diagonal"))),
                                torsion=draw(st.sampled_from((0.0, 1e3)))),
        bearing=dataclasses.replace(m.bearing, tilt=m.bearing.tilt * f["bearing"]),
        guides=dataclasses.replace(m.guides, normal=m.guides.normal * f["guides"]),
        coupling=dataclasses.replace(m.coupling, torsion=m.coupling.torsion * f["coupling"]),
        screw=dataclasses.replace(m.screw, diameter=m.screw.diameter * f["d"], lead=m.screw.lead * f["lead"]),
        table=dataclasses.replace(
            m.table, cog_height=m.table.cog_height * f["h"],
            nut_offset=(draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.25, 0.25)))),
    )
    stroke = draw(st.floats(m.stroke.min, m.stroke.max))
    support = draw(st.sampled_from(SUPPORTS))
    workpiece = None
    if draw(st.booleans()):
        side = draw(st.floats(0.05, 0.3))
        half_l, half_w = m.table.size[0] / 2 - side / 2, m.table.size[1] / 2 - side / 2
        workpiece = Workpiece(draw(st.floats(0.5, 200.0)),
                              (draw(st.floats(-half_l, half_l)), draw(st.floats(-half_w, half_w))), side)
    return m, stroke, support, workpiece
