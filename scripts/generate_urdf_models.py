"""Regenerate the committed URDF files of models/urdf/ from the embedded reference machine.

    python scripts/generate_urdf_models.py [--check]

``--check`` writes nothing and exits 1 if a committed file differs from the generator
(the test suite runs the same comparison).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bs_pin.model.layout import Workpiece, build_layout
from bs_pin.model.machine import SUPPORTS, reference_machine
from bs_pin.model.urdf import layout_to_urdf

MODELS_DIR = Path(__file__).resolve().parent.parent / "models" / "urdf"
STROKES_M = (0.2, 0.75, 1.3)


def model_files() -> dict[str, str]:
    """File name -> URDF text for a few strokes, both supports, and one workpiece case."""
    machine = reference_machine()
    files = {}
    for support in SUPPORTS:
        for stroke in STROKES_M:
            files[f"feed_axis_{support}_s{stroke:.2f}.urdf"] = layout_to_urdf(
                build_layout(machine, stroke, support))
        workpiece = Workpiece(machine.workpiece.mass, (0.25, 0.15), machine.workpiece.side)
        files[f"feed_axis_{support}_s0.90_workpiece.urdf"] = layout_to_urdf(
            build_layout(machine, 0.9, support, workpiece))
    return files


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare only, write nothing")
    args = parser.parse_args()
    stale = []
    for name, text in model_files().items():
        path = MODELS_DIR / name
        if args.check:
            if not path.exists() or path.read_text(encoding="utf-8") != text:
                stale.append(name)
        else:
            MODELS_DIR.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
    for name in stale:
        print(f"stale: models/urdf/{name} (run `make urdf-models`)", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
