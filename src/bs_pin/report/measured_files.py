"""Writing measured data (modal tables, shape tables, UFF 55 and 58 files), atomically.

The formats themselves (text builders and readers) are :mod:`bs_pin.measured.measurements`';
only the faces write files.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..measured.measurements import (
    FRF_FORMS,
    UFF_DIRECTION,
    Configuration,
    FrfSet,
    MeasuredMode,
    Sensor,
    config_tag,
    modal_table_from_text,
    modal_table_text,
    read_text_file,
    shapes_csv_text,
)
from .files import atomic_write_text


def write_modal_table(path: str | Path, modes: Sequence[MeasuredMode], append: bool = False,
                      comment: str = "", name: str = "path") -> Path:
    """Write the rows as a modal table (atomically); ``append`` adds them to an existing table
    (checked first: it must be one)."""
    path = Path(path)
    if append and path.exists():
        old = read_text_file(path, name)
        modal_table_from_text(old, str(path))
        text = old + ("" if old.endswith("\n") else "\n") + modal_table_text(modes, header=False)
    else:
        text = modal_table_text(modes, comment=comment)
    return atomic_write_text(path, text)


def write_shapes_csv(path: str | Path, rows: Sequence[tuple[MeasuredMode, Sequence[float]]],
                     sensors: Sequence[Sensor], append: bool = False) -> Path:
    """Write mode shapes in the long CSV format (atomically; ``append`` adds to a file)."""
    path = Path(path)
    if append and path.exists():
        old = path.read_text(encoding="utf-8")
        text = old + ("" if old.endswith("\n") else "\n") + shapes_csv_text(rows, sensors, header=False)
    else:
        text = shapes_csv_text(rows, sensors)
    return atomic_write_text(path, text)


def write_shapes_uff(path: str | Path, rows: Sequence[tuple[MeasuredMode, Sequence[float]]],
                     sensors: Sequence[Sensor]) -> Path:
    """UFF 55 sets (normal modes, one per row): each sensor a node whose r1..r3 hold its value
    along its direction."""
    import pyuff

    sets = []
    for k, (mode, vector) in enumerate(rows, start=1):
        r = np.zeros((len(sensors), 3))
        for j, (sensor, value) in enumerate(zip(sensors, vector)):
            r[j] = value * sensor.unit_vector
        sets.append(pyuff.prepare_55(
            id1="bs_pin measured mode shape", id2=config_tag(mode.configuration), id3="", id4="", id5="",
            model_type=1, analysis_type=2, data_ch=2, spec_data_type=8, data_type=2, n_data_per_node=3,
            r1=r[:, 0], r2=r[:, 1], r3=r[:, 2], load_case=1, mode_n=k, freq=float(mode.frequency_hz),
            modal_m=1.0, modal_damp_vis=0.0, modal_damp_his=0.0,
            node_nums=np.array([s.node for s in sensors])))
    return _write_uff(path, sets)


def _write_uff(path: str | Path, sets: list[dict[str, Any]]) -> Path:
    """pyuff writes a file in place: write into a temporary sibling, then rename (a fresh file
    and mode 'add': 'overwrite' keeps one set only)."""
    import os
    import tempfile

    import pyuff

    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.unlink(tmp)
    try:
        pyuff.UFF(tmp).write_sets(sets, mode="add")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_frf_uff(path: str | Path, frfs: FrfSet, configuration: Configuration | None = None) -> Path:
    """The FRFs as UFF 58 sets (complex double, one per response), written atomically."""
    import pyuff

    code = {v: k for k, v in FRF_FORMS.items()}[frfs.form]
    ref_node, ref_dir = frfs.reference
    sets = []
    for (node, direction), y in zip(frfs.responses, frfs.frf):
        sets.append(pyuff.prepare_58(
            id1=f"bs_pin FRF {node}{direction}/{ref_node}{ref_dir}",
            id2=config_tag(configuration) if configuration else "", id3="", id4="", id5="",
            func_type=4, rsp_node=node, rsp_dir=UFF_DIRECTION[direction], ref_node=ref_node,
            ref_dir=UFF_DIRECTION[ref_dir], data=np.asarray(y, dtype=complex),
            x=np.asarray(frfs.frequencies_hz, dtype=float), abscissa_spacing=1,
            abscissa_spec_data_type=18, ordinate_spec_data_type=code, orddenom_spec_data_type=13,
            ))
    return _write_uff(path, sets)


__all__ = ["write_modal_table", "write_shapes_csv", "write_shapes_uff", "write_frf_uff"]
