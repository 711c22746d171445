"""Writing output files safely: to a temporary name in the same folder, then renamed.

An interrupted run therefore never leaves a truncated file that looks valid.
"""

from __future__ import annotations

import csv
import io
import os
import tempfile
from pathlib import Path
from typing import Iterable, Sequence

from .errors import BsPinError


def check_output(path: str | Path, force: bool, flag: str, force_flag: str = "force=True") -> Path:
    """An output path that may be written: refuse to replace an existing file unless forced.

    ``flag`` names the path in a message, ``force_flag`` what would allow the replacement.
    """
    path = Path(path)
    if path.is_dir():
        raise BsPinError(f"{flag} = {str(path)!r}: is a folder; give a file name")
    if path.exists() and not force:
        raise BsPinError(f"{flag} = {str(path)!r}: the file exists; pass {force_flag} to overwrite it")
    return path


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; outputs are ordinary files
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_csv(path: str | Path, header: Sequence[str], rows: Iterable[Sequence[object]]) -> Path:
    """A CSV with a header line (units in the column names), written atomically."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([repr(float(v)) if isinstance(v, float) else v for v in row])  # round-trips exactly
    return atomic_write_text(path, buffer.getvalue())


def save_figure(fig, path: str | Path, dpi: int = 120) -> Path:
    """Save a matplotlib figure as PNG atomically."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    return atomic_write_bytes(path, buffer.getvalue())
