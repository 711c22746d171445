"""Writing outputs safely: checked before the work starts, written to a temporary sibling, renamed.

An interrupted or failed run therefore never leaves a truncated file that looks valid, a folder
that mixes two runs, or an empty folder: a file is either the old one or the complete new one,
and so is a folder written with :func:`staged_folder`.

``name`` arguments say how to call a path in a message (a command line passes its flag, e.g.
``"--out"``; the default is the parameter's name).
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import shutil
import signal
import tempfile
from pathlib import Path
from typing import Iterable, Iterator, Sequence

from ..errors import BsPinError

FOLDER_MARKER = ".bs-pin-output"  # in every folder bs_pin writes whole: it may be replaced whole


def _existing_ancestor(path: Path) -> Path:
    """The nearest ancestor of ``path`` that exists (``path`` itself if it does)."""
    path = Path(os.path.abspath(path))
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _probe_writable(folder: Path, name: str, shown: Path) -> None:
    """Create and remove a file in ``folder``: the one sure test that outputs can go there."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".bs-pin-probe-", dir=folder)
    except OSError as err:
        raise BsPinError(f"{name} = {str(shown)!r}: cannot write in {str(folder)!r} "
                         f"({err.strerror or err})") from None
    os.close(fd)
    Path(tmp).unlink(missing_ok=True)


def check_file_output(path: str | Path, name: str = "path", force: bool = True,
                      force_flag: str = "force=True") -> Path:
    """A file that may be written: its folder exists and is writable, it is not a folder, and
    an existing file is replaced only with ``force``. Checked before any work starts."""
    if not str(path).strip():
        raise BsPinError(f"{name} = {str(path)!r}: give a file name")
    path = Path(path)
    if path.is_dir():
        raise BsPinError(f"{name} = {str(path)!r}: is a folder; give a file name")
    if path.exists() and not force:
        raise BsPinError(f"{name} = {str(path)!r}: the file exists; pass {force_flag} to overwrite it")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        ancestor = _existing_ancestor(parent)
        why = "is a file" if ancestor.is_file() else "does not exist"
        raise BsPinError(f"{name} = {str(path)!r}: the folder {str(parent)!r} {why}")
    if not parent.is_dir():
        raise BsPinError(f"{name} = {str(path)!r}: {str(parent)!r} is not a folder")
    _probe_writable(parent, name, path)
    return path


def check_folder_output(path: str | Path, name: str = "path", force: bool = False,
                        force_flag: str | None = None) -> Path:
    """A folder that may be written whole (:func:`staged_folder`): not a file, no file in the way
    above it, its parent writable (it is created there), and if it exists it is empty, or a
    folder bs_pin wrote before (it holds ``FOLDER_MARKER``), or ``force`` is given."""
    if not str(path).strip():
        raise BsPinError(f"{name} = {str(path)!r}: give a folder name")
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise BsPinError(f"{name} = {str(path)!r}: must be a folder (a file of that name exists)")
    ancestor = _existing_ancestor(path)
    if ancestor != Path(os.path.abspath(path)) and not ancestor.is_dir():
        raise BsPinError(f"{name} = {str(path)!r}: {str(ancestor)!r} is a file, not a folder")
    if path.is_dir() and any(path.iterdir()) and not (path / FOLDER_MARKER).exists() and not force:
        hint = f", or pass {force_flag} to replace it whole" if force_flag else ""
        raise BsPinError(f"{name} = {str(path)!r}: the folder holds files bs_pin did not write; "
                         f"give a new or empty folder{hint}")
    # the folder is created (or replaced) beside its old place: its parent must take new entries
    _probe_writable(Path(os.path.abspath(path)).parent if path.exists() else ancestor, name, path)
    return path


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the block is done (a rename pair must not be cut)."""
    blocked = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def staged_folder(path: str | Path) -> Iterator[Path]:
    """Write a whole folder: yields a temporary sibling to write into; on success it replaces
    ``path`` (the old folder is removed), on any failure or interrupt it is removed and
    ``path`` is left as it was. The folder gets ``FOLDER_MARKER``."""
    path = Path(path)
    parent = Path(os.path.abspath(path)).parent
    missing = [p for p in [parent, *parent.parents] if not p.exists()]  # deepest first
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{path.name}.new-", dir=parent))
    try:
        (stage / FOLDER_MARKER).write_text("written by bs_pin; the folder is replaced whole on the next run\n")
        yield stage
        os.chmod(stage, 0o777 & ~_umask())
        with _signals_deferred():  # the swap and the removal of the old folder are not cut
            old = None
            if path.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{path.name}.old-", dir=parent))
                os.rename(path, old / "folder")
            os.rename(stage, path)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        for folder in missing:  # no empty folders left behind by a failed run
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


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
    """Write ``data`` to ``path`` atomically (temp file + rename); its folder must exist."""
    path = Path(path)
    if not path.parent.is_dir():
        raise BsPinError(f"path = {str(path)!r}: the folder {str(path.parent)!r} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs are ordinary files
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
    """Save a matplotlib figure as PNG atomically, drawn once.

    Every figure lays itself out when it is built (tight layout) or is given a constrained layout.
    matplotlib's savefig draws a figure that has a layout engine twice, and lays a constrained one
    out on each draw: here the layout is done once, at the PNG's dpi, and then frozen, so savefig
    draws once (the same pixels; 14 % of a small report's figure time). ``bbox_inches="tight"``
    would draw a third time."""
    engine = fig.get_layout_engine()
    if engine is not None:
        fig.set_dpi(dpi)  # the text extents the layout measures are those of the PNG
        engine.execute(fig)  # tight_layout() leaves a placeholder engine: its execute does nothing
        fig.set_layout_engine(None)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return atomic_write_bytes(path, buffer.getvalue())
