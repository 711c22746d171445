"""Interrupts that Python can only report: a Ctrl-C or SIGTERM that lands inside a weakref
callback or a ``__del__`` (the garbage collector runs them between any two lines) is printed as
"Exception ignored in ..." and lost, and the command goes on to the end as if nothing had
happened (exit 0, a traceback on stderr). :func:`keeping` keeps it instead, and
:func:`raise_kept` raises it where the command can end as interrupted: before a folder is
swapped in, and as the command returns."""

from __future__ import annotations

import contextlib
import sys
from typing import Iterator

_KEPT: list[BaseException] = []


@contextlib.contextmanager
def keeping(kinds: tuple[type[BaseException], ...]) -> Iterator[None]:
    """While the block runs, an exception of ``kinds`` that Python could only report is kept
    (and not printed); any other goes to the hook that was there."""
    previous = sys.unraisablehook

    def hook(unraisable) -> None:
        if isinstance(unraisable.exc_value, kinds):
            _KEPT.append(unraisable.exc_value)
        else:
            previous(unraisable)

    _KEPT.clear()
    sys.unraisablehook = hook
    try:
        yield
    finally:
        sys.unraisablehook = previous
        _KEPT.clear()


def raise_kept() -> None:
    """Raise the first interrupt kept since the command began, if any."""
    if _KEPT:
        kept = _KEPT[0]
        _KEPT.clear()
        raise kept
