"""A model too large for the memory is refused before Pinocchio's Data is built.

Building a Data costs ~66 bytes x nv^3 at its peak (``multibody.estimated_memory_bytes``,
measured in its docstring and docs/performance.md); a 774-coordinate URDF was killed by the OOM
killer without a word. Now nv is counted from the Model alone (cheap), and the estimate is held
against the available memory (MemAvailable, BS_PIN_MEMORY_LIMIT, or an argument).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from bs_pin import analyse_urdf
from bs_pin.engines import memory
from bs_pin.cli.main import main
from bs_pin.engines import multibody
from bs_pin.errors import ModelError
from bs_pin.model.layout import build_layout
from bs_pin.model.machine import reference_machine
from bs_pin.model.urdf import layout_to_urdf


@pytest.fixture(scope="module")
def urdf_text() -> str:
    return layout_to_urdf(build_layout(reference_machine(), 0.9))  # nv = 24


@pytest.fixture(scope="module")
def large_text() -> str:
    return layout_to_urdf(build_layout(reference_machine(), 0.9, segments=120))  # nv = 726


def test_the_estimate_is_66_bytes_per_nv_cubed() -> None:
    assert multibody.estimated_memory_bytes(100) == 66_000_000
    assert multibody.estimated_memory_bytes(294) == 66 * 294**3  # ~1.68 GB: measured 1.65 GB
    assert multibody.memory_text(1.6e9) == "1.6 GB" and multibody.memory_text(7.3e7) == "73 MB"


@pytest.mark.slow
def test_the_estimate_is_what_building_a_data_takes() -> None:
    """In a fresh process: the peak resident memory (VmHWM, reset through /proc/self/clear_refs
    just before) grows by the estimate (within 20 %) while the Data of the 24-segment screw
    (nv = 150) is built, and the Model costs next to nothing."""
    script = textwrap.dedent("""
        import sys
        import pinocchio as pin
        sys.path.insert(0, sys.argv[1])
        from bs_pin.model.layout import build_layout
        from bs_pin.model.machine import reference_machine
        from bs_pin.model.urdf import layout_to_urdf

        def status(key):
            with open("/proc/self/status") as f:
                return next(int(line.split()[1]) * 1024 for line in f if line.startswith(key))

        text = layout_to_urdf(build_layout(reference_machine(), 0.9, segments=24))
        before = status("VmRSS")
        model = pin.buildModelFromXML(text)
        after_model = status("VmRSS")
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")  # resets the peak (VmHWM) to the current resident memory
        start = status("VmRSS")
        data = model.createData()
        print(model.nv, after_model - before, status("VmHWM") - start)
    """)
    src = str(Path(__file__).resolve().parents[2] / "src")
    out = subprocess.run([sys.executable, "-c", script, src], capture_output=True, text=True, check=True).stdout
    nv, model_bytes, data_bytes = map(int, out.split())
    assert nv == 150 == multibody.degrees_of_freedom(layout_to_urdf(build_layout(reference_machine(), 0.9,
                                                                                  segments=24)))
    assert model_bytes < 10e6
    assert 0.8 < data_bytes / multibody.estimated_memory_bytes(nv) < 1.2  # measured 0.997


def test_degrees_of_freedom_counts_without_building_the_data(urdf_text: str, large_text: str) -> None:
    assert multibody.degrees_of_freedom(urdf_text) == multibody.load_multibody(urdf_text).model.nv == 24
    assert multibody.degrees_of_freedom(large_text) == 726  # 66 x 726^3 = 25 GB: never built here


def test_a_model_over_the_limit_is_refused_naming_nv_the_estimate_and_the_limit(urdf_text: str) -> None:
    with pytest.raises(ModelError) as err:
        multibody.load_multibody(urdf_text, memory_limit_bytes=900_000)
    assert str(err.value) == ("the model has nv = 24 degrees of freedom: building its Pinocchio data needs about "
                              "0.912 MB of memory, and the limit memory_limit_bytes is 0.9 MB; use fewer bodies "
                              "or more memory")
    with pytest.raises(ModelError, match="nv = 24"):
        analyse_urdf(urdf_text, memory_limit_bytes=900_000)
    assert analyse_urdf(urdf_text, memory_limit_bytes=913_000).frequencies_hz.size == 24
    assert multibody.check_data_memory(24, 10**9) == 912_384
    assert multibody.check_data_memory(24, 912_384) == 912_384  # a limit of exactly the estimate fits


def test_a_model_over_the_available_memory_says_that_is_what_the_machine_has(monkeypatch) -> None:
    monkeypatch.setattr(multibody, "available_memory_bytes", lambda: (500_000, "MemAvailable"))
    with pytest.raises(ModelError) as err:
        multibody.check_data_memory(24)
    assert str(err.value) == ("the model has nv = 24 degrees of freedom: building its Pinocchio data needs about "
                              "0.912 MB of memory, and 0.5 MB is available (MemAvailable in /proc/meminfo); use "
                              "fewer bodies or more memory")


def test_the_limit_comes_from_the_environment_or_the_machine(monkeypatch, urdf_text: str) -> None:
    monkeypatch.delenv(memory.MEMORY_LIMIT_VARIABLE, raising=False)
    available, source = multibody.available_memory_bytes()
    if Path("/proc/meminfo").exists():
        assert source == "MemAvailable" and available > 0
    monkeypatch.setenv(memory.MEMORY_LIMIT_VARIABLE, "5e5")
    assert multibody.available_memory_bytes() == (500_000, "BS_PIN_MEMORY_LIMIT")
    with pytest.raises(ModelError, match=r"and the limit BS_PIN_MEMORY_LIMIT is 0.5 MB"):
        analyse_urdf(urdf_text)
    for bad in ("lots", "-1", "nan", "inf"):
        monkeypatch.setenv(memory.MEMORY_LIMIT_VARIABLE, bad)
        with pytest.raises(ModelError, match=rf"^BS_PIN_MEMORY_LIMIT = '{bad}': must be a number of bytes >= 0"):
            multibody.check_data_memory(24)


def test_the_command_refuses_in_one_line_and_notes_a_large_model(monkeypatch, tmp_path: Path, capsys,
                                                                  urdf_text: str, large_text: str) -> None:
    from bs_pin.cli import modes

    large = tmp_path / "large.urdf"
    large.write_text(large_text)
    monkeypatch.setenv(memory.MEMORY_LIMIT_VARIABLE, "16e9")
    assert main(["modes", "--urdf", str(large)]) == 2
    assert capsys.readouterr().err == (
        "bs-pin: error: the model has nv = 726 degrees of freedom: building its Pinocchio data needs about 25.3 GB "
        "of memory, and the limit BS_PIN_MEMORY_LIMIT is 16 GB; use fewer bodies or more memory\n")
    small = tmp_path / "small.urdf"
    small.write_text(urdf_text)
    monkeypatch.setattr(modes, "LARGE_MODEL_BYTES", 1e5)
    assert main(["modes", "--urdf", str(small), "--count", "1"]) == 0
    assert capsys.readouterr().err == ("bs-pin: note: the URDF has 24 degrees of freedom: building its model "
                                       "needs about 0.912 MB of memory\n")
