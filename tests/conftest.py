"""Shared fixtures and strategies: the reference machine and random valid machines.

Also the harness rule of the suite: under CI (``CI=true``, where every optional part is
installed) a skipped test is a failure, so a missing optional dependency cannot turn a red
run green; outside CI a skip prints its reason (``-ra``).
"""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Any, Iterator

# One BLAS thread per test process, the library's own pool rule: sweep.WORKER_ENV, written out
# because importing it would load numpy before the variables are set (test_harness.py holds the
# two equal). The xdist workers are the parallelism, and OpenBLAS's threads of two workers on two
# cores wait on each other (the solver and engine tests took twice as long). A worker inherits
# the variables from the controller, and the commands the tests start from both. A variable the
# caller set wins (a lane may ask for more).
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
for _name, _value in BLAS_THREADS.items():
    os.environ.setdefault(_name, _value)

import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from bs_pin.model.layout import Workpiece
from bs_pin.model.machine import Machine, machine_from_dict, reference_machine

# CI runs the same examples every time (a red CI must be reproducible); locally each run explores
# new ones. CI=true is set by the CI runner.
# BS_PIN_DERANDOMIZE=1 asks for the same without the rest of CI (make mutation: a mutant must be
# killed or survive by the same examples every time, not by chance).
settings.register_profile("ci", derandomize=True, print_blob=True)
IN_CI = os.environ.get("CI") == "true"
settings.load_profile("ci" if IN_CI or os.environ.get("BS_PIN_DERANDOMIZE") == "1" else "default")


MUTATION_CASES = 25  # at most this many examples per property under BS_PIN_DERANDOMIZE=1


def fuzz(cases: int) -> settings:
    """Hypothesis settings of a fuzz or property test: ``cases`` examples, no per-example
    deadline (a machine on two shared cores is no stopwatch), no too-slow health check. A
    mutation run (BS_PIN_DERANDOMIZE=1) runs each property on its first MUTATION_CASES fixed
    examples: thousands of mutants each rerun the suite."""
    if os.environ.get("BS_PIN_DERANDOMIZE") == "1" and not IN_CI:
        cases = min(cases, MUTATION_CASES)
    return settings(max_examples=cases, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[Any]:
    """In CI a skip is a failure: CI installs every optional part (``make test`` installs
    ``.[all]``, ``shared/`` lies beside the clone), so a test that skips there has lost the
    thing it checks, and a green run would hide it."""
    outcome = yield
    report = outcome.get_result()
    if IN_CI and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.outcome = "failed"
        report.longrepr = f"skipped under CI=true, where every optional part is installed: {reason}"


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector: pytest.Collector) -> Iterator[Any]:
    """The same for a whole module skipped at import (``pytest.skip(allow_module_level=True)``,
    a module-level ``importorskip``): under CI it is a collection error."""
    outcome = yield
    report = outcome.get_result()
    if IN_CI and report.outcome == "skipped":
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.outcome = "failed"
        report.longrepr = f"{collector.nodeid} skipped under CI=true, where every optional part is installed: {reason}"


@pytest.fixture(scope="session")
def opensees() -> Any:
    """``openseespy.opensees``, or a skip saying how to install it (a failure under CI)."""
    try:
        import openseespy.opensees as ops
    except (ImportError, OSError) as err:  # OSError: libblas3 / liblapack3 missing
        pytest.skip(f"openseespy unavailable ({err}); pip install openseespy and apt-get install "
                    "libblas3 liblapack3 (make test installs both)")
    return ops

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


def _elastic_centre(room: float) -> st.SearchStrategy[float]:
    """A bearing's elastic centre [m] from its end: at the end (the common case: a symmetric set),
    or anywhere within half the ``room`` to the nut's travel, short of 5 cm, beyond the end too."""
    reach = min(0.05, room / 2)
    return st.one_of(st.just(0.0), st.floats(-reach, reach).map(lambda v: 0.0 if abs(v) < 1e-9 else v))


@st.composite
def far_bearings(draw, m: Machine) -> Machine:
    """The machine as it is (the far end carries [bearing]'s), or with its own far bearing: an
    angular-contact set of other stiffnesses, or a radial-only one (no axial, maybe no tilt)."""
    kind = draw(st.sampled_from(("same", "own", "radial-only")))
    if kind == "same":
        return m
    b = m.bearing
    room = m.screw.span - m.stroke.max - m.nut.length / 2  # the elastic centre stays short of the nut
    far = dataclasses.replace(b, axial=0.0 if kind == "radial-only" else b.axial * draw(_factor(0.3, 3.0)),
                              radial=b.radial * draw(_factor(0.1, 3.0)),
                              tilt=draw(st.sampled_from((0.0, b.tilt * draw(_factor(0.1, 3.0))))),
                              centre=draw(_elastic_centre(room)))
    return dataclasses.replace(m, far_bearing=far)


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
        bearing=dataclasses.replace(m.bearing, tilt=m.bearing.tilt * f["bearing"],
                                    centre=draw(_elastic_centre(m.stroke.min - m.nut.length / 2))),
        guides=dataclasses.replace(m.guides, normal=m.guides.normal * f["guides"]),
        coupling=dataclasses.replace(m.coupling, torsion=m.coupling.torsion * f["coupling"]),
        screw=dataclasses.replace(m.screw, diameter=m.screw.diameter * f["d"], lead=m.screw.lead * f["lead"]),
        table=dataclasses.replace(
            m.table, cog_height=m.table.cog_height * f["h"],
            nut_offset=(draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.25, 0.25)))),
    )
    m = draw(far_bearings(m))
    stroke = draw(st.floats(m.stroke.min, m.stroke.max))
    support = draw(st.sampled_from(m.mountings))
    workpiece = None
    if draw(st.booleans()):
        side = draw(st.floats(0.05, 0.3))
        half_l, half_w = m.table.size[0] / 2 - side / 2, m.table.size[1] / 2 - side / 2
        workpiece = Workpiece(draw(st.floats(0.5, 200.0)),
                              (draw(st.floats(-half_l, half_l)), draw(st.floats(-half_w, half_w))), side)
    return m, stroke, support, workpiece


# ------------------------------------------------------------- machines varying every field
def _log(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Log-uniform on [lo, hi]: stiffnesses and sizes vary by factors, not by steps."""
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


def _signed(lo: float, hi: float) -> st.SearchStrategy[float]:
    """A real in [lo, hi], exactly 0 instead of a |value| below 1e-9 (the schema refuses a
    non-zero |value| < 1e-12 as outside what bs_pin computes with)."""
    return st.floats(lo, hi).map(lambda v: 0.0 if abs(v) < 1e-9 else v)


def _around(value: float, spread: float) -> st.SearchStrategy[float]:
    """``value`` times a log-uniform factor in [1/spread, spread]."""
    return _log(1.0 / spread, spread).map(lambda f: value * f)


@st.composite
def machines(draw: st.DrawFn, analysable: bool = True) -> Machine:
    """A random valid machine in which every field of the machine file varies on its own.

    Built as the TOML-shaped dict and validated by ``machine_from_dict``, so it is a machine a
    user could write. ``analysable=False`` also allows what the schema allows but a real axis
    would not have (zero radial, tilt and torsion stiffnesses, a guide set of three blocks
    anywhere under the table): good for the layout, which must place and size them anyway.
    ``analysable=True`` keeps every spring positive and the blocks on two rails, so the axis is
    held and reasonably conditioned (every stiffness within x10 of the reference machine's).
    """
    ref = reference_machine()
    spread = 10.0 if analysable else 100.0

    def stiffness(value: float, zero_allowed: bool) -> float:
        if zero_allowed and not analysable and draw(st.integers(0, 4)) == 0:
            return 0.0
        return draw(_around(value, spread))

    span = draw(_log(0.4, 4.0))
    nut_length = span * draw(st.floats(0.02, 0.3))
    travel = span - nut_length
    stroke_min = nut_length / 2 + travel * draw(st.floats(0.005, 0.4))
    stroke_max = span - nut_length / 2 - travel * draw(st.floats(0.005, 0.4))
    poisson = draw(st.floats(0.0, 0.49))
    youngs = draw(_around(ref.screw.youngs_modulus, 2.0))
    size = (draw(st.floats(0.15, 2.0)), draw(st.floats(0.15, 1.5)), draw(st.floats(0.02, 0.4)))
    half_l, half_w = size[0] / 2, size[1] / 2
    if analysable:  # two rails (y = +-w), two or three carriages each (x spread over the table)
        w = half_w * draw(st.floats(0.3, 1.0))
        xs = draw(st.lists(st.floats(-half_l, half_l), min_size=2, max_size=3, unique=True)
                  .filter(lambda v: max(v) - min(v) > 0.1 * half_l))
        blocks = [[x, y] for y in (w, -w) for x in xs]
    else:
        blocks = draw(st.lists(st.tuples(st.floats(-half_l, half_l), st.floats(-half_w, half_w)),
                               min_size=3, max_size=7)
                      .filter(lambda b: len({x for x, _ in b}) > 1 and len({y for _, y in b}) > 1))
        blocks = [list(b) for b in blocks]
    raw = {
        "name": "random",
        "screw": {"span": span, "diameter": draw(_log(0.008, 0.08)), "lead": draw(_log(0.002, 0.04)),
                  "youngs_modulus": youngs, "shear_modulus": youngs / (2.0 * (1.0 + poisson)),
                  "density": draw(_log(2000.0, 16000.0))},
        "nut": {"length": nut_length, "model": draw(st.sampled_from(("lead", "diagonal"))),
                "axial": draw(_around(ref.nut.axial, spread)),
                "radial": stiffness(ref.nut.radial, True), "tilt": stiffness(ref.nut.tilt, True),
                "torsion": stiffness(1e3, True)},
        "bearing": {"axial": draw(_around(ref.bearing.axial, spread)),
                    "radial": stiffness(ref.bearing.radial, True), "tilt": stiffness(ref.bearing.tilt, True),
                    "centre": draw(_elastic_centre(min(stroke_min, span - stroke_max) - nut_length / 2))},
        "coupling": {"torsion": draw(_around(ref.coupling.torsion, spread)), "motor": "locked"},
        "table": {"mass": draw(_log(20.0, 2000.0)), "size": list(size),
                  "cog_height": draw(_signed(-0.1, 0.4)),
                  "nut_offset": [draw(_signed(-half_l, half_l)), draw(_signed(-half_w, half_w))]},
        "guides": {"normal": draw(_around(ref.guides.normal, spread)),
                   "lateral": draw(_around(ref.guides.lateral, spread)),
                   "depth": draw(_signed(-0.2, 0.3)), "blocks": blocks},
        "stroke": {"min": stroke_min, "max": stroke_max},
        "workpiece": {"side": min(size[0], size[1]) * draw(st.floats(0.05, 1.0)),
                      "mass": draw(_log(0.5, 300.0))},
    }
    # research-range values on purpose (the engines must agree on any machine a user may force
    # through with --allow-implausible): the plausibility check is not what is tested here
    return machine_from_dict(raw, plausibility="off")


@st.composite
def workpieces(draw: st.DrawFn, m: Machine) -> Workpiece | None:
    """No workpiece, or a cube of any mass and side anywhere on the table top."""
    if draw(st.booleans()):
        return None
    side = min(m.table.size[:2]) * draw(st.floats(0.05, 1.0))
    half_l, half_w = m.table.size[0] / 2 - side / 2, m.table.size[1] / 2 - side / 2
    return Workpiece(draw(_log(0.1, 500.0)), (draw(st.floats(-half_l, half_l)), draw(st.floats(-half_w, half_w))),
                     side)


@st.composite
def any_configuration(draw: st.DrawFn, analysable: bool = True,
                      max_segments: int = 24) -> tuple[Machine, float, str, Workpiece | None, int]:
    """(machine, stroke, support, workpiece, segments): a :func:`machines` machine, any stroke
    of its travel (ends included), either support, maybe a workpiece, and the paper's three
    screw bodies or a refined screw of 4..``max_segments`` bodies (odd and even N alike)."""
    m = draw(far_bearings(draw(machines(analysable))))
    stroke = draw(st.one_of(st.sampled_from((m.stroke.min, m.stroke.max)), st.floats(m.stroke.min, m.stroke.max)))
    segments = draw(st.one_of(st.just(3), st.integers(4, max_segments)) if max_segments > 3 else st.just(3))
    return m, stroke, draw(st.sampled_from(m.mountings)), draw(workpieces(m)), segments


# module fixtures that take more than a few seconds to build (a whole report, the FE sweeps, the
# calibration fits): every test that uses one is slow, whatever its own call costs
SLOW_FIXTURES = {"report_dir", "everything", "result", "fits", "measured", "sweep"}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if SLOW_FIXTURES & set(getattr(item, "fixturenames", ())) and item.path.name in {
                "test_report.py", "test_one_mounting.py", "test_validation.py", "test_calibration.py", "test_fe.py"}:
            item.add_marker(pytest.mark.slow)
            # one xdist worker per such module (make test: --dist loadgroup): spread over two,
            # each would build the fixture (a whole report: 50 s) for itself
            item.add_marker(pytest.mark.xdist_group(item.path.name))
