"""The outputs of every command on the reference machine, and their comparison: what a
restructuring must leave unchanged.

    python scripts/golden_outputs.py run DIR          # every command's stdout, stderr, exit code and files
    python scripts/golden_outputs.py compare OLD NEW  # the same numbers and text, or what differs

Run it on the code before a change (a worktree of the old commit, ``PYTHONPATH=its/src``) and
after. ``compare`` holds text exactly (dates, run times, the viewer's random ids and the output
folder's own path aside) and numbers printed with 15 or more significant digits to a relative
``--rtol`` (default 1e-12; numbers printed shorter must match as printed); it prints each
difference and the worst relative one, and exits 1 if any exceeds it.
"""

from __future__ import annotations

import argparse
import difflib
import re
import subprocess
import sys
from pathlib import Path

SMALL = "examples/machines/small-25x5.toml"
COMMANDS: dict[str, list[str]] = {
    "modes": ["modes", "--stroke", "0.75", "--json"],
    "modes_ff": ["modes", "--support", "fixed-floating", "--stroke", "0.3", "--json"],
    "modes_seg33": ["modes", "--stroke", "0.4", "--segments", "33", "--json"],
    "modes_seg12": ["modes", "--stroke", "1.1", "--segments", "12", "--json"],
    "modes_text": ["modes", "--stroke", "0.75", "--shapes"],
    "crosscheck": ["crosscheck"],
    "frf": ["frf", "--stroke", "0.75", "--json"],
    "place": ["place", "--stroke", "0.9", "--json"],
    "place_refined": ["place", "--whole-stroke", "--segments", "33", "--json"],
    "machine_show": ["machine", "show"],
    "machine_check": ["machine", "check"],
    "small_modes": ["modes", "--stroke", "0.3", "--machine", SMALL, "--json"],
}
FOLDERS: dict[str, list[str]] = {  # commands that write a folder: {out} is theirs
    **{f"study_{s}": ["study", s, "--out", "{out}"] for s in ("stroke", "mass", "position", "map")},
    "study_stroke33": ["study", "stroke", "--segments", "33", "--out", "{out}"],
    "study_stroke12": ["study", "stroke", "--segments", "12", "--out", "{out}"],
    "small_study": ["study", "stroke", "--machine", SMALL, "--out", "{out}"],
    "report": ["report", "--out", "{out}"],
}
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
VOLATILE = (r'"date": "[^"]*"', r"\| date \|[^|]*\|", r"<td>date</td><td>[^<]*</td>",
            r'"[a-z_]*seconds[a-z_]*": [0-9.e+-]+', r"base64,[A-Za-z0-9+/=]+")
BINARY = {".png", ".npz"}


def run(folder: Path) -> None:
    """Every command into ``folder``: NAME.out, NAME.err, NAME.rc, and the folders they write."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, args in {**COMMANDS, **FOLDERS}.items():
        args = [a.replace("{out}", str(folder / name)) for a in args]
        # this interpreter's bs_pin (PYTHONPATH chooses the sources), not whatever is on PATH
        done = subprocess.run([sys.executable, "-m", "bs_pin.cli", *args], capture_output=True, text=True)
        (folder / f"{name}.out").write_text(done.stdout)
        (folder / f"{name}.err").write_text(done.stderr)
        (folder / f"{name}.rc").write_text(f"{done.returncode}\n")


def _normalised(text: str, root: Path) -> str:
    for pattern in VOLATILE:
        text = re.sub(pattern, "X", text)
    return text.replace(str(root), "DIR")


def _digits(number: str) -> int:
    return len(re.sub(r"[eE].*", "", number).replace("-", "").replace("+", "").replace(".", "").lstrip("0"))


def compare_texts(old: str, new: str, rtol: float) -> tuple[list[str], float]:
    """(the differences beyond ``rtol`` or in the text, the worst relative difference of a number)."""
    if old == new:
        return [], 0.0
    a, b = NUMBER.findall(old), NUMBER.findall(new)
    if NUMBER.split(old) != NUMBER.split(new) or len(a) != len(b):
        diff = difflib.unified_diff(old.splitlines(), new.splitlines(), lineterm="", n=0)
        return [f"text: {line[:160]}" for line in list(diff)[2:10]], 0.0
    problems, worst = [], 0.0
    for x, y in zip(a, b):
        if x == y:
            continue
        fx, fy = float(x), float(y)
        rel = abs(fx - fy) / max(abs(fx), abs(fy), 1e-300)
        worst = max(worst, rel)
        if _digits(x) < 15 or rel > rtol:  # a short number must match as printed; a long one to rtol
            problems.append(f"number {x} -> {y} (relative {rel:.2e})")
    return problems, worst


def compare(old: Path, new: Path, rtol: float) -> int:
    for folder in (old, new):  # two empty folders would compare equal
        if not folder.is_dir() or not any(folder.iterdir()):
            print(f"{folder}: no outputs to compare (run `golden_outputs.py run {folder}` first)")
            return 1
    bad, worst = 0, 0.0
    for path in sorted(p for p in old.rglob("*") if p.is_file() and p.suffix not in BINARY):
        rel = path.relative_to(old)
        other = new / rel
        if not other.exists():
            print(f"{rel}: missing in {new}")
            bad += 1
            continue
        problems, w = compare_texts(_normalised(path.read_text(errors="replace"), old),
                                    _normalised(other.read_text(errors="replace"), new), rtol)
        worst = max(worst, w)
        for p in problems:
            print(f"{rel}: {p}")
        bad += bool(problems)
    for path in sorted(p for p in new.rglob("*") if p.is_file() and not (old / p.relative_to(new)).exists()):
        print(f"{path.relative_to(new)}: new in {new}")
    print(f"{bad} file(s) differ; the worst relative difference of a number: {worst:.2e}")
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    sub.add_parser("run").add_argument("folder", type=Path)
    c = sub.add_parser("compare")
    c.add_argument("old", type=Path)
    c.add_argument("new", type=Path)
    c.add_argument("--rtol", type=float, default=1e-12)
    args = parser.parse_args(argv)
    if args.what == "run":
        run(args.folder)
        return 0
    return compare(args.old, args.new, args.rtol)


if __name__ == "__main__":
    sys.exit(main())
