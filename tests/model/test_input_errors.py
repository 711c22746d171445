"""Bad input of every kind: ONE error whose message names the field, the value and what is allowed.

Machine TOML cases are the reference file's text with one line changed; URDF cases are the
generated reference URDF with one element changed; CLI cases go through ``bs_pin.cli.main``.
Each case lists the pieces of text its message must contain.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path
from typing import Callable

import pytest

from bs_pin.cli.main import main
from bs_pin.errors import (
    BsPinError,
    ConfigError,
    StrokeError,
    UrdfError,
    WorkpieceError,
)
from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import Machine, load_machine, reference_machine
from bs_pin.model.urdf import layout_to_urdf, read_springs
from bs_pin.solvers.analysis import multibody_system

REF = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8")
REF_LINES = REF.splitlines(keepends=True)
SHARED = Path(__file__).resolve().parents[3] / "shared" / "reference-machine.toml"


def assert_message(err: object, fragments: tuple[str, ...]) -> str:
    """The error's message: one line, containing every fragment."""
    message = str(err)
    assert "\n" not in message, message
    missing = [f for f in fragments if f not in message]
    assert not missing, f"{missing} not in {message!r}"
    return message


# ------------------------------------------------------------------ TOML text mutations
Mutation = tuple[str, int | None]  # mutated TOML text, 1-based line the error must name


def _index(section: str, key: str | None) -> int:
    """0-based line of ``key = ...`` in ``[section]`` ('' = top level); of the header if key is None."""
    current = ""
    for i, line in enumerate(REF_LINES):
        stripped = line.strip()
        if stripped.startswith("["):
            current = stripped[1:stripped.index("]")]
            if key is None and current == section:
                return i
        elif key is not None and current == section and re.match(rf"{re.escape(key)}\s*=", stripped):
            return i
    raise LookupError(f"no {key!r} in [{section}] of the reference file")


def _splice(i: int, new: list[str], line: int | None) -> Mutation:
    lines = REF_LINES.copy()
    lines[i:i + 1] = [text + "\n" for text in new]
    return "".join(lines), line


def set_line(section: str, key: str | None, text: str) -> Mutation:
    """Replace the line of ``key`` (or the header) by ``text``; the error is on that line."""
    i = _index(section, key)
    return _splice(i, [text], i + 1)


def set_value(section: str, key: str, value: str) -> Mutation:
    return set_line(section, key, f"{key} = {value}")


def rename(section: str, key: str | None, new: str) -> Mutation:
    """Misspell a key (or, key None, a section header)."""
    i = _index(section, key)
    return _splice(i, [REF_LINES[i].rstrip("\n").replace(key or section, new, 1)], i + 1)


def drop(section: str, key: str) -> Mutation:
    """Remove one key: a section's error names its header line, a top-level one no line."""
    return _splice(_index(section, key), [], _index(section, None) + 1 if section else None)


def drop_section(section: str) -> Mutation:
    start = _index(section, None)
    end = next((i for i in range(start + 1, len(REF_LINES)) if REF_LINES[i].startswith("[")),
               len(REF_LINES))
    return "".join(REF_LINES[:start] + REF_LINES[end:]), None


def add_top(text: str, base: str = REF) -> Mutation:
    """Add a top-level line right after ``name`` of ``base``; the error is on the added line."""
    i = _index("", "name")
    lines = base.splitlines(keepends=True)
    lines.insert(i + 1, text + "\n")
    return "".join(lines), i + 2


BLOCKS = "[[0.25, 0.22], [0.25, -0.22], [-0.25, 0.22], [-0.25, -0.22]]"
POS_M, POS_KG, POS_K = "finite number > 0 [m]", "finite number > 0 [kg]", "finite number > 0 [N/m]"

MACHINE_CASES = [
    # unknown keys, with the closest valid key suggested
    pytest.param(rename("nut", "axial", "axail"), "nut.axail",
                 ("= 800000000.0", "unknown key", "did you mean 'axial'?", "Valid keys: length, model, axial"),
                 id="unknown-key-in-section"),
    pytest.param(rename("screw", "youngs_modulus", "young_modulus"), "screw.young_modulus",
                 ("unknown key", "did you mean 'youngs_modulus'?"), id="unknown-key-close-match"),
    pytest.param(add_top('nmae = "x"'), "nmae",
                 ("= 'x'", "did you mean 'name'?", "Valid keys: name, screw, nut"), id="unknown-top-level-key"),
    pytest.param(rename("screw", None, "scerw"), "[scerw]",
                 ("unknown key", "did you mean 'screw'?", "Valid keys: name, screw"), id="unknown-section"),
    # missing keys and sections
    pytest.param(drop("nut", "axial"), "nut.axial",
                 ("= None", "missing key in [nut]", POS_K), id="missing-key"),
    pytest.param(drop("table", "size"), "table.size",
                 ("missing key in [table]", "list of 3 numbers [m]"), id="missing-vector-key"),
    pytest.param(drop("", "name"), "name", ("= None", "missing key", "non-empty string"), id="missing-name"),
    pytest.param(drop_section("coupling"), "coupling",
                 ("= None", "missing table [coupling]", "torsion, motor"), id="missing-section"),
    pytest.param(add_top("coupling = 5", drop_section("coupling")[0]), "coupling",
                 ("= 5", "must be a table [coupling]"), id="section-not-a-table"),
    # not a number
    pytest.param(set_value("screw", "span", '"1.5"'), "screw.span", ("= '1.5'", POS_M), id="string"),
    pytest.param(set_value("nut", "axial", "true"), "nut.axial", ("= True", POS_K), id="bool"),
    pytest.param(set_value("table", "mass", "nan"), "table.mass", ("= nan", POS_KG), id="nan"),
    pytest.param(set_value("screw", "youngs_modulus", "inf"), "screw.youngs_modulus",
                 ("= inf", "finite number > 0 [Pa]"), id="inf"),
    pytest.param(set_value("guides", "depth", "-inf"), "guides.depth",
                 ("= -inf", "finite number [m]"), id="minus-inf-where-any-sign-is-allowed"),
    pytest.param(set_value("nut", "radial", "nan"), "nut.radial",
                 ("= nan", "finite number >= 0 [N/m]"), id="nan-where-zero-is-allowed"),
    pytest.param(set_value("screw", "span", "1" + "0" * 400), "screw.span", (POS_M,), id="int-too-large-for-float"),
    pytest.param(set_value("screw", "diameter", "[0.034]"), "screw.diameter", ("= [0.034]", POS_M), id="list-for-number"),
    pytest.param(set_value("", "name", "5"), "name", ("= 5", "non-empty string"), id="name-not-a-string"),
    # zero / negative where positive is required
    *[pytest.param(set_value(section, key, value), f"{section}.{key}", (f"= {value}:", allowed),
                   id=f"{section}.{key}={value}")
      for section, key, value, allowed in [
          ("table", "mass", "0", POS_KG), ("workpiece", "mass", "-15.6", POS_KG),
          ("screw", "span", "0", POS_M), ("nut", "length", "-0.1", POS_M),
          ("screw", "diameter", "0.0", POS_M), ("screw", "diameter", "-0.034", POS_M),
          ("screw", "lead", "0", POS_M), ("screw", "density", "-7850", "finite number > 0 [kg/m^3]"),
          ("nut", "axial", "0", POS_K), ("bearing", "axial", "-750000000.0", POS_K),
          ("coupling", "torsion", "0", "finite number > 0 [N*m/rad]"), ("guides", "normal", "-1.0", POS_K),
          ("guides", "lateral", "0", POS_K), ("workpiece", "side", "0", POS_M),
      ]],
    # negative where zero is allowed
    *[pytest.param(set_value(section, key, "-1.0"), f"{section}.{key}", ("= -1.0", f"finite number >= 0 [{unit}]"),
                   id=f"{section}.{key}=-1")
      for section, key, unit in [("nut", "radial", "N/m"), ("nut", "tilt", "N*m/rad"),
                                 ("nut", "torsion", "N*m/rad"), ("bearing", "radial", "N/m"),
                                 ("bearing", "tilt", "N*m/rad")]],
    # bad choices
    pytest.param(set_value("nut", "model", '"leed"'), "nut.model",
                 ("= 'leed'", "must be one of 'lead', 'diagonal'"), id="nut.model"),
    pytest.param(set_value("nut", "model", "1"), "nut.model", ("= 1", "'lead', 'diagonal'"), id="nut.model-number"),
    pytest.param(set_value("coupling", "motor", '"free"'), "coupling.motor",
                 ("= 'free'", "must be one of 'locked'"), id="coupling.motor"),
    # vectors
    pytest.param(set_value("table", "size", "[0.8, 0.6]"), "table.size",
                 ("= [0.8, 0.6]", "list of 3 numbers [m]"), id="table.size-length"),
    pytest.param(set_value("table", "size", "0.8"), "table.size", ("= 0.8", "list of 3 numbers [m]"), id="table.size-scalar"),
    pytest.param(set_value("table", "size", "[0.8, 0.6, -0.12]"), "table.size[2]",
                 ("= -0.12", POS_M), id="table.size-negative-item"),
    pytest.param(set_value("table", "nut_offset", "[0.0, 0.05, 0.0]"), "table.nut_offset",
                 ("= [0.0, 0.05, 0.0]", "list of 2 numbers [m]"), id="nut_offset-length"),
    pytest.param(set_value("table", "nut_offset", '[0.0, "a"]'), "table.nut_offset[1]",
                 ("= 'a'", "finite number [m]"), id="nut_offset-string-item"),
    pytest.param(set_value("table", "nut_offset", "[0.0, 0.5]"), "table.nut_offset[1]",
                 ("= 0.5", "|y| <= 0.3 m"), id="nut_offset-off-the-table"),
    pytest.param(set_value("table", "nut_offset", "[-0.45, 0.05]"), "table.nut_offset[0]",
                 ("= -0.45", "|x| <= 0.4 m"), id="nut_offset-off-the-table-in-x"),
    # guide blocks
    pytest.param(set_value("guides", "blocks", BLOCKS.replace("[-0.25, 0.22]", "[-0.25, 0.9]")), "guides.blocks[2]",
                 ("= [-0.25, 0.9]", "under the table", "|y| <= 0.3 m"), id="block-outside-in-y"),
    pytest.param(set_value("guides", "blocks", BLOCKS.replace("[0.25, -0.22]", "[0.5, -0.22]")), "guides.blocks[1]",
                 ("= [0.5, -0.22]", "|x| <= 0.4 m"), id="block-outside-in-x"),
    pytest.param(set_value("guides", "blocks", "[[0.25, 0.22], [-0.25, -0.22]]"), "guides.blocks",
                 ("= [[0.25, 0.22], [-0.25, -0.22]]", "at least 3 [x, y] pairs"), id="two-blocks"),
    pytest.param(set_value("guides", "blocks", "[[0.25, 0.22], [0.0, 0.22], [-0.25, 0.22]]"), "guides.blocks",
                 ("two distinct y", "free to rock"), id="blocks-in-a-line"),
    pytest.param(set_value("guides", "blocks", "[[0.25, 0.22], [0.25], [-0.25, 0.22]]"), "guides.blocks[1]",
                 ("= [0.25]", "list of 2 numbers [m]"), id="block-not-a-pair"),
    # geometry that does not fit together
    pytest.param(set_value("nut", "length", "1.5"), "nut.length",
                 ("= 1.5", "shorter than screw.span = 1.5 m"), id="nut-longer-than-span"),
    pytest.param(set_value("stroke", "min", "1.3"), "stroke.min",
                 ("= 1.3", "less than stroke.max = 1.3 m"), id="stroke-min-equals-max"),
    pytest.param(set_value("stroke", "min", "1.4"), "stroke.min",
                 ("= 1.4", "less than stroke.max = 1.3 m"), id="stroke-min-above-max"),
    pytest.param(set_value("stroke", "min", "0.05"), "stroke.min",
                 ("= 0.05", "exceed nut.length/2 = 0.05 m", "left screw segment"), id="stroke-no-left-segment"),
    pytest.param(set_value("stroke", "max", "1.45"), "stroke.max",
                 ("= 1.45", "below screw.span - nut.length/2 = 1.45 m", "right screw segment"),
                 id="stroke-no-right-segment"),
    pytest.param(set_value("workpiece", "side", "0.7"), "workpiece.side",
                 ("= 0.7", "fit on the table top", "side <= 0.6 m"), id="workpiece-larger-than-table"),
    # TOML syntax
    pytest.param(set_value("screw", "span", "= 1.5"), "TOML syntax",
                 ("'span = = 1.5'", "not valid TOML"), id="toml-syntax"),
    pytest.param(set_line("table", None, "[table"), "TOML syntax", ("'[table'", "not valid TOML"), id="toml-bad-header"),
]


def _load(tmp_path: Path, text: str) -> tuple[Path, ConfigError]:
    path = tmp_path / "machine.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_machine(path)
    return path, info.value


@pytest.mark.parametrize(("mutation", "field", "fragments"), MACHINE_CASES)
def test_bad_machine_file_names_field_value_allowed_and_place(
        tmp_path: Path, mutation: Mutation, field: str, fragments: tuple[str, ...]) -> None:
    text, line = mutation
    assert text != REF
    path, err = _load(tmp_path, text)
    assert err.field == field
    message = assert_message(err, (f"{field} = ",) + fragments)
    assert message.startswith(f"{path}:{line}: " if line else f"{path}: "), message


@pytest.mark.parametrize(("section", "key", "text", "expected"), [
    ("nut", "radial", "0.0", 0.0), ("nut", "tilt", "0", 0.0), ("nut", "torsion", "0.0", 0.0),
    ("bearing", "radial", "0", 0.0), ("bearing", "tilt", "0.0", 0.0), ("guides", "depth", "-0.07", -0.07),
    ("table", "cog_height", "-0.1", -0.1), ("table", "nut_offset", "[-0.1, -0.05]", (-0.1, -0.05)),
])
def test_zero_or_negative_where_allowed_is_accepted(tmp_path: Path, section: str, key: str, text: str,
                                                    expected: object) -> None:
    path = tmp_path / "machine.toml"
    path.write_text(set_value(section, key, text)[0], encoding="utf-8")
    assert getattr(getattr(load_machine(path), section), key) == expected


def test_text_source_is_named_with_the_line() -> None:
    from bs_pin.model.machine import machine_from_toml

    with pytest.raises(ConfigError) as info:
        machine_from_toml(rename("nut", "axial", "axail")[0], source="given text")
    assert str(info.value).startswith("given text:22: nut.axail = ")


def latin1_file(path: Path) -> Path:
    path.write_bytes(REF.replace("reference-40x10", "référence").encode("latin-1"))
    return path


@pytest.mark.parametrize(("make", "fragments"), [
    pytest.param(lambda d: d / "absent.toml", ("must be a readable file", "No such file"), id="missing-file"),
    pytest.param(lambda d: d, ("must be a readable file",), id="directory"),
    pytest.param(lambda d: latin1_file(d / "latin1.toml"), ("must be a UTF-8 text file",), id="not-utf8"),
])
def test_unreadable_machine_file(tmp_path: Path, make: Callable[[Path], Path],
                                 fragments: tuple[str, ...]) -> None:
    path = make(tmp_path)
    with pytest.raises(ConfigError) as info:
        load_machine(path, "--machine")  # the command line names the path by its flag
    assert info.value.field == "--machine"
    assert_message(info.value, (f"--machine = {str(path)!r}",) + fragments)


@pytest.mark.skipif(not SHARED.exists(), reason=f"{SHARED} is not present: this test compares the embedded "
                    "reference machine with shared/reference-machine.toml beside the clone (CI lays it "
                    "there, so under CI=true this skip is a failure: see conftest.py)")
def test_shared_reference_file_loads_unchanged() -> None:
    assert load_machine(SHARED) == reference_machine()


# ------------------------------------------------------------------------------ layout
@pytest.mark.parametrize(("stroke", "fragments"), [
    (0.1, ("stroke = 0.1 m", "must lie in [0.2, 1.3] m")),
    (1.30001, ("stroke = 1.30001 m", "[0.2, 1.3]")),
    (-1, ("stroke = -1.0 m", "[0.2, 1.3]")),
    (float("nan"), ("stroke = nan m", "[0.2, 1.3]", "finite number")),
    (float("inf"), ("stroke = inf m", "finite number")),
    (True, ("stroke = True m", "finite number")),
    ("0.5", ("stroke = '0.5' m", "finite number")),
])
def test_bad_stroke(machine: Machine, stroke: object, fragments: tuple[str, ...]) -> None:
    with pytest.raises(StrokeError) as info:
        build_layout(machine, stroke)  # type: ignore[arg-type]
    assert_message(info.value, fragments)


@pytest.mark.parametrize("stroke", [0.2, 0.75, 1.3])
def test_stroke_at_the_ends_is_accepted(machine: Machine, stroke: float) -> None:
    assert build_layout(machine, stroke).stroke == stroke


@pytest.mark.parametrize(("workpiece", "fragments"), [
    pytest.param(Workpiece(15.6, (0.4, 0.0)), ("workpiece at[0] (u) = 0.4", "|u| <= 0.325 m"), id="off-in-u"),
    pytest.param(Workpiece(15.6, (-0.33, 0.0)), ("at[0] (u) = -0.33", "|u| <= 0.325 m"), id="off-in-minus-u"),
    pytest.param(Workpiece(15.6, (0.0, -0.3)), ("workpiece at[1] (v) = -0.3", "|v| <= 0.225 m"), id="off-in-v"),
    pytest.param(Workpiece(15.6, (0.0, 0.2), 0.3), ("at[1] (v) = 0.2", "side 0.3 m", "|v| <= 0.15 m"),
                 id="large-cube-off-in-v"),
    pytest.param(Workpiece(15.6, (float("nan"), 0.0)), ("at[0] (u) = nan", "finite number [m]"), id="nan-u"),
    pytest.param(Workpiece(15.6, (0.1,)), ("workpiece at = (0.1,)", "(u, v)", "2 finite numbers"), id="one-coordinate"),
    pytest.param(Workpiece(0.0), ("workpiece mass = 0.0", "positive finite number [kg]"), id="zero-mass"),
    pytest.param(Workpiece(-15.6), ("workpiece mass = -15.6", "positive finite number [kg]"), id="negative-mass"),
    pytest.param(Workpiece(float("nan")), ("workpiece mass = nan", "[kg]"), id="nan-mass"),
    pytest.param(Workpiece(15.6, side=0.0), ("workpiece side = 0.0", "positive finite number [m]"), id="zero-side"),
    pytest.param(Workpiece(15.6, side=-0.15), ("workpiece side = -0.15", "positive finite number [m]"),
                 id="negative-side"),
    pytest.param(Workpiece(15.6, side=0.7), ("workpiece side = 0.7", "fit on the table top", "side <= 0.6 m"),
                 id="side-larger-than-table"),
])
def test_bad_workpiece(machine: Machine, workpiece: Workpiece, fragments: tuple[str, ...]) -> None:
    with pytest.raises(WorkpieceError) as info:
        build_layout(machine, 0.75, workpiece=workpiece)
    assert_message(info.value, fragments)


def test_bad_support(machine: Machine) -> None:
    with pytest.raises(ConfigError) as info:
        build_layout(machine, 0.75, "fixed-loose")
    assert_message(info.value, ("support = 'fixed-loose'", "'fixed-fixed', 'fixed-floating', 'fixed-free'"))


# -------------------------------------------------------------------------------- URDF
@pytest.fixture(scope="module")
def urdf_text() -> str:
    return layout_to_urdf(build_layout(reference_machine(), 0.75))


def swap(old: str, new: str) -> Callable[[str], str]:
    """A mutation replacing the one occurrence of ``old``."""
    def mutate(text: str) -> str:
        assert text.count(old) == 1, old
        return text.replace(old, new)

    return mutate


def no_bushings(text: str) -> str:
    return re.sub(r"\s*<bs_pin:bushing .*?</bs_pin:bushing>", "", text, flags=re.S)


NUT = 'name="nut" kind="nut" body_a="screw_nut" body_b="table"'
NUT_POINT = '<bs_pin:point xyz="0.75 0 0" frame="world" unit="m"/>'
NUT_K = 'translational="800000000.0 300000000.0 300000000.0"'
URDF_CASES = [
    pytest.param(swap("</robot>", ""), ("not well-formed XML", "line"), id="malformed-xml"),
    pytest.param(swap("<robot ", "<robo "), ("not well-formed XML", "mismatched tag"), id="mismatched-tag"),
    pytest.param(no_bushings, ("no <bs_pin:bushing> elements",), id="no-bushings"),
    pytest.param(swap(NUT, NUT.replace('"table"', '"tabel"')),
                 ("bushing 'nut'", "body_b='tabel'", "not a link", "links: world, screw_left"), id="missing-link"),
    pytest.param(swap(NUT, NUT.replace('body_a="screw_nut" ', "")), ("bushing 'nut'", "'body_a' is missing"),
                 id="no-body_a"),
    pytest.param(swap(NUT, NUT.replace('name="nut" ', "")), ("bushing #6", "'name' is missing"), id="no-name"),
    pytest.param(swap(NUT_POINT, NUT_POINT.replace("0.75 0 0", "0.75 zero 0")),
                 ("bushing 'nut' <point>", "xyz='0.75 zero 0'", "3 finite numbers"), id="malformed-number"),
    pytest.param(swap(NUT_POINT, NUT_POINT.replace("0.75 0 0", "0.75 0")),
                 ("bushing 'nut' <point>", "xyz='0.75 0'", "3 finite numbers", "found 2"), id="two-numbers"),
    pytest.param(swap(NUT_K, NUT_K.replace("800000000.0 ", "")),
                 ("<stiffness>", "translational='300000000.0 300000000.0'", "3 finite numbers"), id="short-stiffness"),
    pytest.param(swap(NUT_K, NUT_K.replace("800000000.0", "nan")),
                 ("translational='nan 300000000.0 300000000.0'", "finite"), id="nan-stiffness"),
    pytest.param(swap(NUT_K, NUT_K.replace("800000000.0", "-800000000.0")),
                 ("bushing 'nut' <stiffness>", "k_x = -800000000.0", ">= 0"), id="negative-stiffness"),
    pytest.param(swap('rotational="0 10000.0 10000.0"', 'rotational="0 -10000.0 10000.0"'),
                 ("bushing 'nut' <stiffness>", "k_ry = -10000.0", ">= 0"), id="negative-rotational"),
    pytest.param(swap('rotational="0 10000.0 10000.0" ', ""), ("'rotational' is missing", "3 finite numbers"),
                 id="missing-rotational"),
    pytest.param(swap('coefficient="0.0015915494309189536"', 'coefficient="1e-3 2e-3"'),
                 ("<lead_coupling>", "coefficient='1e-3 2e-3'", "1 finite number"), id="two-lead-coefficients"),
    pytest.param(swap('name="guide_2"', 'name="guide_1"'), ("'guide_1'", "2 times", "must be unique"),
                 id="duplicate-names"),
    pytest.param(swap(NUT_POINT, ""), ("bushing 'nut'", "<bs_pin:point> is missing"), id="missing-point"),
    pytest.param(swap('<bs_pin:load body="table"', '<bs_pin:load body="tabel"'),
                 ("<bs_pin:load>", "body='tabel'", "not a link"), id="load-on-missing-link"),
    pytest.param(swap('direction="1.0 0 0"', 'direction="0 0 0"'), ("<bs_pin:load>", "direction must not be zero"),
                 id="zero-load-direction"),
]


@pytest.mark.parametrize("reader", [read_springs, multibody_system], ids=["read_springs", "multibody_system"])
@pytest.mark.parametrize(("mutate", "fragments"), URDF_CASES)
def test_bad_urdf(urdf_text: str, reader: Callable[[str], object], mutate: Callable[[str], str],
                  fragments: tuple[str, ...]) -> None:
    with pytest.raises(UrdfError) as info:
        reader(mutate(urdf_text))
    assert_message(info.value, fragments)


def test_unmutated_urdf_reads(urdf_text: str) -> None:
    assert len(read_springs(urdf_text).bushings) == 10
    assert multibody_system(urdf_text).stiffness.shape == (24, 24)


# --------------------------------------------------------------------------------- CLI
S = ["--stroke", "0.75"]
CLI_CASES = [
    pytest.param(["modes", "--stroke", "5"], ("stroke = 5.0 m", "[0.2, 1.3]"), id="stroke-out-of-range"),
    pytest.param(["urdf", "--stroke", "nan", "-o", "-"], ("stroke = nan m", "finite number"), id="stroke-nan"),
    pytest.param(["modes", *S, "--machine", "{bad}"], ("{bad}:22: nut.axail = ", "did you mean 'axial'?"),
                 id="bad-machine-file"),
    pytest.param(["crosscheck", "--machine", "{absent}"], ("--machine = '{absent}'", "readable file"),
                 id="missing-machine-file"),
    pytest.param(["modes", *S, "--workpiece-mass", "10", "--workpiece-at", "0.5", "0"],
                 ("workpiece at[0] (u) = 0.5", "|u| <= 0.325 m"), id="workpiece-off-the-table"),
    pytest.param(["modes", *S, "--workpiece-mass", "10", "--workpiece-side", "0.9"],
                 ("workpiece side = 0.9", "side <= 0.6 m"), id="workpiece-too-large"),
    pytest.param(["modes", *S, "--workpiece-at", "0.1", "0"], ("--workpiece-at", "need --workpiece-mass"),
                 id="workpiece-at-without-mass"),
    pytest.param(["modes", *S, "--workpiece-mass", "-3"], ("workpiece mass = -3.0", "[kg]"), id="negative-mass"),
    pytest.param(["modes", *S, "--count", "0"], ("--count = 0", "positive integer"), id="count-0"),
    pytest.param(["crosscheck", "--points", "1"], ("--points = 1", "at least 2"), id="points-1"),
]


@pytest.mark.parametrize(("argv", "fragments"), CLI_CASES)
def test_cli_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str],
                       fragments: tuple[str, ...]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(rename("nut", "axial", "axail")[0], encoding="utf-8")
    names = {"{bad}": str(bad), "{absent}": str(tmp_path / "absent.toml")}

    def fill(text: str) -> str:
        for placeholder, value in names.items():
            text = text.replace(placeholder, value)
        return text

    assert main([fill(a) for a in argv]) == 2
    out, err = capsys.readouterr()
    assert err.startswith("bs-pin: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and out == ""
    assert_message(err.rstrip("\n"), tuple(fill(f) for f in fragments))


@pytest.mark.parametrize("argv, fragment", [
    (["modes", "--stroke", "abc"], "argument --stroke: 'abc' is not a length"),
    (["modes", "--stroke", "0.5", "--support", "fixed"], "invalid choice: 'fixed'"),
    (["modes"], "--stroke"),
    (["nosuchcommand"], "invalid choice"),
])
def test_cli_unparsable_input_uses_the_same_prefix(capsys: pytest.CaptureFixture[str], argv, fragment) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("bs-pin: error: ") and fragment in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_cli_subprocess_exit_code_and_no_traceback() -> None:
    script = shutil.which("bs-pin", path=str(Path(sys.executable).parent))
    command = [script] if script else [sys.executable, "-m", "bs_pin.cli"]
    run = subprocess.run([*command, "modes", "--stroke", "5"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    assert run.stderr.startswith("bs-pin: error: stroke = 5.0 m") and "Traceback" not in run.stderr
    assert run.stdout == ""


def test_every_error_is_a_bs_pin_error() -> None:
    for cls in (ConfigError, StrokeError, WorkpieceError, UrdfError):
        assert issubclass(cls, BsPinError)
