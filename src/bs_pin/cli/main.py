"""The ``bs-pin`` command line: the registry of commands and the one error path.

Each command is a module of this package with ``register(subparsers)`` (its arguments, with
the shared ones from :mod:`bs_pin.cli.options`) and ``run(args) -> exit code``. Commands do not
import each other (only :mod:`~bs_pin.cli.options` and :mod:`~bs_pin.cli.interrupts`), and
nothing outside ``cli`` imports it.

Bad input of any kind ends with one line ``bs-pin: error: ...`` on stderr and exit code 2,
never a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import re
import signal
import sys
import threading
import warnings
from types import ModuleType
from typing import Callable, Sequence

from ..errors import BsPinError
from . import interrupts

EXIT_OK = 0
EXIT_CHECK_FAILED = 1  # a check that ran and failed (crosscheck.EXIT_CHECK_FAILED)
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 128 + signal.SIGINT  # 130, as a shell reports a process ended by Ctrl-C
EXIT_TERMINATED = 128 + signal.SIGTERM  # 143

COMMANDS = ("urdf", "modes", "crosscheck", "study", "report", "validate", "frf", "place", "view", "machine",
            "compare", "ema", "calibrate", "uncertainty")  # --help order


def command_modules() -> list[ModuleType]:
    """The command modules, imported when the parser is built: inside :func:`main`'s guard, so
    that Ctrl-C or SIGTERM while numpy, Pinocchio and the rest load (about a second) ends as it
    does later, with one line and 130 (143), not with a traceback."""
    return [importlib.import_module(f"{__package__}.{name}") for name in COMMANDS]


class Terminated(BaseException):
    """SIGTERM, raised where the program is, so that every ``finally`` runs (temporary files
    removed, pools shut down) as for Ctrl-C."""


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated()


class UsageError(BsPinError):
    """A command line argparse could not parse (bad flag, bad number, bad choice)."""


# a negative number as argparse should see it: with an exponent too (-1e-05), which argparse's
# own pattern (-1, -.5, -0.5) takes for an option (`--workpiece-at 0 -1e-05` was refused)
# and with a unit (-50mm, "-50 mm": --workpiece-at takes lengths with units)
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(\s*[A-Za-zµμ][\w/*^.µμ]*)?$")


class Parser(argparse.ArgumentParser):
    """argparse, but its errors go through the one error path of :func:`main`, and a negative
    number in exponent notation is a value, not an option."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER  # argparse's own attribute, set per parser

    def error(self, message: str):  # type: ignore[override]
        raise UsageError(f"{message} (see '{self.prog} --help')")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="bs-pin",
        description="Ball-screw feed axis: parametric URDF, Pinocchio modes and static "
                    "stiffness, cross-checked by a hand-derived lumped model.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in command_modules():
        command.register(sub)
    return parser


def given_options(parser: argparse.ArgumentParser, command: str, argv: Sequence[str]) -> dict[str, str]:
    """{dest: the flag as typed} of every option given on the command line (a default is not
    given): what lets a command refuse a flag that would have no effect."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
    strings = sub._option_string_actions
    out: dict[str, str] = {}
    for token in argv[argv.index(command) + 1:] if command in argv else ():
        if not token.startswith("--") or token == "--":
            continue
        name = token.split("=", 1)[0]
        matches = [name] if name in strings else [o for o in strings if o.startswith(name)]
        if len(matches) == 1:  # argparse itself refuses an ambiguous prefix
            out.setdefault(strings[matches[0]].dest, matches[0])
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns its exit code: 0, 1 (a check failed), 2 (bad input, one line on
    stderr), 130 (interrupted by Ctrl-C) or 143 (SIGTERM)."""
    previous = signal.getsignal(signal.SIGTERM)
    in_main_thread = threading.current_thread() is threading.main_thread()
    if in_main_thread:
        signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        parser = build_parser()
        argv = list(sys.argv[1:] if argv is None else argv)
        args = parser.parse_args(argv)
        args.given = given_options(parser, args.command, argv)
        args.argv = argv
        func: Callable[[argparse.Namespace], int] = args.func
        with warnings.catch_warnings(), interrupts.keeping((KeyboardInterrupt, Terminated)):
            # numpy's overflow notes on absurd inputs: every result is checked for finiteness and
            # such input ends in a clear error, so the notes are noise on the terminal
            warnings.simplefilter("ignore", RuntimeWarning)
            code = func(args)
            interrupts.raise_kept()  # one a garbage-collector callback swallowed: the command was interrupted
            return code
    except BsPinError as err:
        print(f"bs-pin: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # the reader went away (| head): nothing more to say, and no traceback
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except KeyboardInterrupt:
        print("\nbs-pin: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print("bs-pin: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
