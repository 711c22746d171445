"""Fuzzing: broken machine descriptions, TOML and URDF texts, and command lines give a
documented error (a BsPinError) or a sane result, never another exception.

Case counts (see docs/errors.md): FIELD_CASES + TOML_CASES + URDF_CASES + CLI_CASES per CI run.
"""

from __future__ import annotations

import math
import re
from importlib import resources

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bs_pin.cli.main import main
from bs_pin.errors import BsPinError, ConfigError
from bs_pin.model.layout import build_layout
from bs_pin.model.machine import (
    SCHEMA,
    machine_from_dict,
    machine_from_toml,
    machine_to_dict,
    reference_machine,
)
from bs_pin.model.urdf import layout_to_urdf
from bs_pin.solvers.analysis import analyse, analyse_system, multibody_system

from ..conftest import fuzz

FIELD_CASES, TOML_CASES, URDF_CASES, CLI_CASES = 300, 300, 200, 100
REFERENCE_TOML = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8")
REFERENCE_URDF = layout_to_urdf(build_layout(reference_machine(), 0.9, "fixed-floating"))

BAD_VALUES = st.one_of(
    st.sampled_from([0, 0.0, -1.0, -1e9, math.nan, math.inf, -math.inf, "x", "", True, [], [1.0], {}, 10**400]),
    st.floats(allow_nan=True, allow_infinity=True), st.integers(), st.text(max_size=5),
    st.lists(st.floats(-2, 2), max_size=4))


def sane(machine) -> None:
    """A machine that loaded: it analyses to finite, sorted, non-negative numbers, or says why not."""
    try:
        result = analyse(build_layout(machine, 0.5 * (machine.stroke.min + machine.stroke.max)), "lumped")
    except BsPinError:
        return
    f = result.modes.frequencies_hz
    assert np.all(np.isfinite(f)) and np.all(f >= 0) and np.all(np.diff(f) >= 0)
    assert math.isfinite(result.static_axial_stiffness_n_per_m) and result.static_axial_stiffness_n_per_m >= 0


# check_consistency's rules that span fields: a value that passes its own field's rule can make
# another field's value impossible, and the error then names that other field (its message
# names this one: "must be shorter than screw.span = ..."). Nothing else may be named.
NAMED_INSTEAD = {
    "screw.span": {"nut.length", "stroke.min", "stroke.max"},
    "nut.length": {"stroke.min", "stroke.max"},
    "stroke.max": {"stroke.min"},
    "table.size": {"table.nut_offset", "guides.blocks", "workpiece.side"},
}


@pytest.mark.slow
@fuzz(FIELD_CASES)
@given(st.sampled_from([(s, k) for s, (_, rules) in SCHEMA.items() for k in rules]), BAD_VALUES)
def test_any_bad_field_value_is_a_config_error_or_a_sane_machine(field, value) -> None:
    """The error names the field that was set (an element of it for a vector), or one of the
    fields a cross-field rule names instead; then the value itself passed its own rule."""
    section, key = field
    name = f"{section}.{key}"
    raw = machine_to_dict(reference_machine())
    raw[section][key] = value
    try:
        machine = machine_from_dict(raw)
    except ConfigError as err:
        base = err.field.split("[")[0]
        if base != name:
            assert base in NAMED_INSTEAD.get(name, set()), (name, value, str(err))
            SCHEMA[section][1][key](name, value)  # the value is fine for its own field
        return
    sane(machine)


def _mutate(text: str, data) -> str:
    """Truncate, delete a line, swap two numbers, garble a number or insert a character."""
    kind = data.draw(st.sampled_from(["truncate", "delete", "swap", "garble", "insert", "duplicate"]))
    lines = text.splitlines(keepends=True)
    if kind == "truncate":
        return text[:data.draw(st.integers(0, len(text)))]
    if kind == "delete":
        i = data.draw(st.integers(0, len(lines) - 1))
        return "".join(lines[:i] + lines[i + 1:])
    if kind == "duplicate":
        i = data.draw(st.integers(0, len(lines) - 1))
        return "".join(lines[:i + 1] + lines[i:])
    numbers = list(re.finditer(r"-?\d+\.?\d*(?:e-?\d+)?", text))
    if kind == "swap" and len(numbers) > 1:
        a, b = sorted(data.draw(st.lists(st.integers(0, len(numbers) - 1), min_size=2, max_size=2, unique=True)))
        na, nb = numbers[a], numbers[b]
        return text[:na.start()] + nb.group() + text[na.end():nb.start()] + na.group() + text[nb.end():]
    if kind == "garble" and numbers:
        n = numbers[data.draw(st.integers(0, len(numbers) - 1))]
        junk = data.draw(st.sampled_from(["-", "nan", "1e999", "0", "-0.5", "x", "", "1 2", "1e-300"]))
        return text[:n.start()] + junk + text[n.end():]
    i = data.draw(st.integers(0, len(text)))
    return text[:i] + data.draw(st.sampled_from(list("=[]\"<>/ x0.\n#"))) + text[i:]


@pytest.mark.slow
@fuzz(TOML_CASES)
@given(st.data())
def test_mutated_toml_never_escapes_as_another_exception(data) -> None:
    text = _mutate(REFERENCE_TOML, data)
    try:
        machine = machine_from_toml(text, source="fuzz.toml")
    except ConfigError as err:
        assert str(err).startswith("fuzz.toml")
        return
    sane(machine)


@pytest.mark.slow
@fuzz(URDF_CASES)
@given(st.data())
def test_mutated_urdf_never_escapes_as_another_exception(data) -> None:
    text = _mutate(REFERENCE_URDF, data)
    try:
        result = analyse_system(multibody_system(text))
    except BsPinError:
        return
    f = result.modes.frequencies_hz
    assert np.all(np.isfinite(f)) and np.all(f >= 0)


ARGS = st.lists(st.sampled_from(["modes", "urdf", "crosscheck", "study", "frf", "place", "--stroke", "0.9", "-3",
                                 "nan", "--support", "fixed-fixed", "bogus", "--workpiece-mass", "15", "--workpiece-at",
                                 "0.1", "9", "--count", "0", "--json", "--segments", "2", "5", "--zeta", "1.5",
                                 "--mass", "-o", "-", "--machine", "no-such-dir/machine.toml", "--points", "1"]),
                min_size=1, max_size=8)


@pytest.mark.slow
@fuzz(CLI_CASES)
@given(argv=ARGS)
def test_random_command_lines_end_with_a_code_not_a_traceback(argv, capsys) -> None:
    if "study" in argv or ("crosscheck" in argv and "--points" not in argv):
        argv = [a for a in argv if a not in ("study", "crosscheck")] or ["modes"]  # keep each case fast
    code = main(argv)
    assert code in (0, 1, 2)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if code == 2:
        assert "bs-pin: error:" in err


def test_the_mutator_does_mutate() -> None:
    """The fuzzer is not a no-op: its mutations change the text and most are refused."""
    refused = 0

    @settings(max_examples=50, deadline=None)
    @given(st.data())
    def probe(data) -> None:
        nonlocal refused
        text = _mutate(REFERENCE_TOML, data)
        try:
            machine_from_toml(text)
        except ConfigError:
            refused += 1

    probe()
    assert refused > 5


OUTPUT_COMMANDS = [
    ["urdf", "--stroke", "0.9", "-o"],
    ["frf", "--stroke", "0.9", "--points", "10", "--csv"],
    ["frf", "--stroke", "0.9", "--points", "10", "--png"],
    ["view", "--stroke", "0.9", "--no-browser", "--html"],
    ["study", "position", "--out"],
    # every section of the report, on the smallest studies: what is tested is where it writes
    ["report", "--no-fe", "--no-viewer", "--segments", "4", "--grid", "2", "2", "--masses", "20", "40", "--out"],
]


OUTPUT_PLACES = ["new", "nested/new", "a-file/below", "a-folder", "existing-file", "/proc/x", "no-such-dir/deeper/x", "",
                 "other-files"]


# every command at every kind of place (54 cases: drawn at random they repeated, and left some out)
@pytest.mark.slow
@pytest.mark.parametrize("where", OUTPUT_PLACES)
@pytest.mark.parametrize("command", OUTPUT_COMMANDS, ids=[f"{c[0]}-{c[-1].lstrip('-')}" for c in OUTPUT_COMMANDS])
def test_every_output_path_gives_a_result_or_one_line_and_leaves_no_trace(command, where, capsys, tmp_path_factory) -> None:
    """Any output path: exit 0 with the output written, or exit 2 with one line and the folder
    exactly as it was (no empty folders, no temporary files, nothing replaced)."""
    root = tmp_path_factory.mktemp("out")
    (root / "a-file").write_text("x")
    (root / "a-folder").mkdir()
    (root / "existing-file").write_text("old")
    (root / "other-files").mkdir()
    (root / "other-files" / "notes.txt").write_text("mine")
    before = sorted(str(p.relative_to(root)) for p in root.rglob("*"))
    target = where if where.startswith("/") or where == "" else str(root / where)
    code = main([*command, target])
    err = capsys.readouterr().err.strip()
    assert code in (0, 2), err
    assert "Traceback" not in err
    after = sorted(str(p.relative_to(root)) for p in root.rglob("*"))
    assert not any(".new-" in p or ".tmp" in p for p in after), after
    if code == 2:
        assert err.splitlines()[-1].startswith("bs-pin: error: ") and len(err.splitlines()) == 1, err
        assert after == before
        assert (root / "other-files" / "notes.txt").read_text() == "mine"
    else:
        assert set(before) <= set(after) | {"existing-file"}
