"""docs/errors.md is a contract: every row's command, run as written, prints that message.

A row's "machine change" column edits the reference machine TOML (``[section] old → new``,
several joined by ``; ``); ``{machine}`` is that edited file, ``{tmp}`` a scratch folder holding
the broken URDF files that :func:`write_fixtures` makes.
"""

from __future__ import annotations

import re
import shlex
from importlib import resources
from pathlib import Path

import pytest

from bs_pin.cli.main import main
from bs_pin.model.layout import build_layout
from bs_pin.model.machine import reference_machine
from bs_pin.model.urdf import layout_to_urdf

DOC = Path(__file__).resolve().parents[2] / "docs" / "errors.md"
REFERENCE_TOML = resources.files("bs_pin").joinpath("data/reference-machine.toml").read_text("utf-8")


def patch(text: str, change: str) -> str:
    """Apply ``[section] old → new`` edits (``(deleted)`` removes the text)."""
    for one in filter(None, change.split("; ")):
        section, old, new = re.match(r"^\[(\w+)\] (.*) → (.*)$", one).groups()
        start = text.index(old) if old == f"[{section}]" else text.index(f"[{section}]")
        i = text.index(old, start)
        new = "" if new == "(deleted)" else new.replace("\\n", "\n")  # a cell's \n: a new line
        text = text[:i] + new + text[i + len(old):]
    return text


def write_fixtures(tmp: Path) -> None:
    """The broken URDF files and the existing output file the table's rows use."""
    urdf = layout_to_urdf(build_layout(reference_machine(), 0.9))
    (tmp / "no-bushing.urdf").write_text(re.sub(r"\s*<bs_pin:bushing .*?</bs_pin:bushing>", "", urdf, flags=re.S))
    (tmp / "broken.urdf").write_text(urdf[:500])
    (tmp / "missing-link.urdf").write_text(urdf.replace('body_a="screw_nut" body_b="table"',
                                                        'body_a="screw_nut" body_b="carriage"'))
    (tmp / "bad-number.urdf").write_text(urdf.replace('translational="800000000.0 ', 'translational="8e8x ', 1))
    (tmp / "bad-rpy.urdf").write_text(urdf.replace('body_a="screw_nut" body_b="table">',
                                                   'body_a="screw_nut" body_b="table" rpy="0 0.5">'))
    (tmp / "large.urdf").write_text(layout_to_urdf(build_layout(reference_machine(), 0.9, segments=120)))
    (tmp / "existing.urdf").write_text("an existing file")


MEMORY_LIMIT = "16e9"  # [B] BS_PIN_MEMORY_LIMIT while the rows run
HEADER = "| error | machine change | command | exit | message |"
SECTION = "## Every error, with the message the user gets"


def table_lines() -> list[str]:
    """Every row of the table under SECTION (header and separator left out), as written."""
    text = DOC.read_text(encoding="utf-8")
    section = text.split(SECTION, 1)[1].split("\n## ", 1)[0]
    lines = [line.strip() for line in section.splitlines() if line.strip().startswith("|")]
    assert lines[0] == HEADER and set(lines[1]) <= set("|-: "), lines[:2]
    return lines[2:]


def parse(line: str) -> tuple[str, str, str, int, str]:
    """(what, machine change, command after 'bs-pin ', exit code, message) of one row; a row of
    another shape is an error naming it (a silently dropped row would be an untested one)."""
    cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
    if len(cells) != 5:
        raise ValueError(f"{len(cells)} cells, not 5, in: {line}")
    what, change, command, code, message = cells
    if not (command.startswith("`bs-pin ") and command.endswith("`")):
        raise ValueError(f"the command cell is not `bs-pin ...`: {line}")
    if not code.isdigit():
        raise ValueError(f"the exit cell is not a number: {line}")
    if not (message.startswith("`") and message.endswith("`")) or (change and not change.startswith("`")):
        raise ValueError(f"the message (and a machine change) must be in backticks: {line}")
    return what, change.strip("`"), command.strip("`")[len("bs-pin "):], int(code), message.strip("`")


def rows() -> list[tuple[str, str, str, int, str]]:
    out = []
    for line in table_lines():
        try:
            out.append(parse(line))
        except ValueError:
            continue  # reported by test_every_row_of_the_table_is_well_formed
    return out


def run(command: str, change: str, tmp: Path, capsys) -> tuple[int, str]:
    write_fixtures(tmp)
    machine = tmp / "machine.toml"
    machine.write_text(patch(REFERENCE_TOML, change))
    code = main(shlex.split(command.format(machine=machine, tmp=tmp)))
    err = capsys.readouterr().err.strip()
    return code, err.replace(str(machine), "{machine}").replace(str(tmp), "{tmp}")


def test_every_row_of_the_table_is_well_formed() -> None:
    """No row is dropped: every line of the table parses, so every row is executed below."""
    for line in table_lines():
        parse(line)
    assert len(rows()) == len(table_lines()) >= 30


@pytest.mark.parametrize("line", ["| a | | `bs-pin modes` | 2 |", "| a | | `modes` | 2 | `x` |",
                                  "| a | | `bs-pin modes` | two | `x` |", "| a | | `bs-pin modes` | 2 | x |",
                                  "| a | | `bs-pin modes` | 2 | `x` | extra |"])
def test_a_malformed_row_is_refused_not_dropped(line: str) -> None:
    with pytest.raises(ValueError, match="in|cell|backticks"):
        parse(line)


def test_an_escaped_bar_stays_inside_its_cell() -> None:
    assert parse(r"| a | | `bs-pin modes` | 2 | `x \| y` |")[4] == r"x \| y"


@pytest.mark.parametrize("what, change, command, code, message", rows(), ids=[r[0] for r in rows()])
def test_each_documented_message_is_what_the_user_gets(what, change, command, code, message, tmp_path, capsys,
                                                       monkeypatch) -> None:
    monkeypatch.setenv("BS_PIN_MEMORY_LIMIT", MEMORY_LIMIT)  # the memory row's message, on any machine
    got_code, got = run(command, change, tmp_path, capsys)
    assert (got_code, got) == (code, message.replace("\\|", "|"))
