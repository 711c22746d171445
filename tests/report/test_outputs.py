"""Outputs and interrupts (issue "never wrong silently, round 2"): every output checked before
the work, a report folder that is the complete old one or the complete new one, no empty
folders after a failure, Ctrl-C and SIGTERM ending in one line, and flags that would have no
effect refused."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bs_pin.cli.main import main
from bs_pin.report.files import FOLDER_MARKER

BS_PIN = [sys.executable, "-m", "bs_pin.cli"]


def one_error_line(capsys, code: int) -> str:
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert code == 2, captured
    assert err.count("\n") == 0 and err.startswith("bs-pin: error: ") and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("argv, needle", [
    (["report", "--out", "/proc/nope"], "--out = '/proc/nope': cannot write in '/proc'"),
    (["frf", "--stroke", "0.9", "--csv", "/proc/x.csv"], "--csv = '/proc/x.csv': cannot write in '/proc'"),
    (["frf", "--stroke", "0.9", "--png", "{tmp}/no-such-dir/f.png"], "the folder '{tmp}/no-such-dir' does not exist"),
    (["view", "--stroke", "0.9", "--html", "/proc/v.html", "--no-browser"], "--html = '/proc/v.html'"),
    (["urdf", "--stroke", "0.9", "-o", "/proc/x.urdf"], "-o = '/proc/x.urdf'"),
    (["validate", "--png", "/proc/v.png"], "--png = '/proc/v.png'"),
])
def test_an_unwritable_output_is_one_line_before_any_work(argv, needle, capsys, tmp_path: Path,
                                                          monkeypatch) -> None:
    """Refused before the models: every command builds its configurations through
    build_layout_batch, whose first step is check_stroke; here that step fails the test, so an
    output checked only after the work shows (no stopwatch: a busy machine is no evidence). The
    missing folder is made under tmp_path: a fixed /nonexistent/... may exist on some machine."""
    import bs_pin.model.layout
    from bs_pin.cli.main import command_modules

    # every command module imported first: one imported under the patch (the first test of a
    # worker) would keep the patched check_stroke for the rest of the session
    command_modules()

    def no_work(*args, **kwargs):
        raise AssertionError("a layout was built before the output was checked")

    monkeypatch.setattr(bs_pin.model.layout, "check_stroke", no_work)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert needle.replace("{tmp}", str(tmp_path)) in one_error_line(capsys, main(argv))


def test_a_file_in_the_way_of_the_report_folder(tmp_path: Path, capsys) -> None:
    (tmp_path / "afile").write_text("x")
    err = one_error_line(capsys, main(["report", "--out", str(tmp_path / "afile" / "sub")]))
    assert "is a file, not a folder" in err


@pytest.mark.parametrize("argv", [
    ["study", "stroke", "--jobs", "0"],
    ["study", "stroke", "--points", "2"],
    ["study", "map", "--grid", "1", "5"],
    ["report", "--jobs", "0", "--no-fe", "--no-viewer"],
    ["report", "--machine", "{tmp}/no-such-machine.toml"],
])
def test_a_failed_run_leaves_no_folder(argv, tmp_path: Path, capsys) -> None:
    out = tmp_path / "deep" / "out"
    assert main([*[a.replace("{tmp}", str(tmp_path)) for a in argv], "--out", str(out)]) == 2
    capsys.readouterr()
    assert list(tmp_path.iterdir()) == [], list(tmp_path.rglob("*"))


# every section of the report on the smallest studies (the refined screw, the map, the masses):
# what these tests hold is the folder, not the numbers (the report's own are its fixture's,
# tests/report/test_report.py)
SMALL_STUDIES = ("--segments", "4", "--grid", "2", "2", "--masses", "20", "40")


@pytest.mark.slow
def test_a_report_replaces_an_earlier_report_whole(tmp_path: Path, capsys) -> None:
    out = tmp_path / "report"
    assert main(["report", "--out", str(out), "--no-fe", "--no-viewer", *SMALL_STUDIES]) == 0
    assert (out / FOLDER_MARKER).exists() and (out / "index.html").exists()
    (out / "from-the-first-run.txt").write_text("old")
    assert main(["report", "--out", str(out), "--no-fe", "--no-viewer", *SMALL_STUDIES]) == 0
    assert not (out / "from-the-first-run.txt").exists()  # nothing of the old run is mixed in
    assert "replaced whole" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # no staging folder left


def test_a_folder_of_other_files_is_not_replaced(tmp_path: Path, capsys) -> None:
    (tmp_path / "thesis.tex").write_text("months of work")
    err = one_error_line(capsys, main(["report", "--out", str(tmp_path), "--no-fe"]))
    assert "holds files bs_pin did not write" in err
    assert (tmp_path / "thesis.tex").read_text() == "months of work"


def test_an_existing_output_file_is_replaced_with_a_note(tmp_path: Path, capsys) -> None:
    target = tmp_path / "axis.urdf"
    target.write_text("old")
    assert main(["urdf", "--stroke", "0.9", "-o", str(target)]) == 0
    assert "exists and is replaced" in capsys.readouterr().err
    assert target.read_text().startswith("<?xml")
    assert main(["urdf", "--stroke", "0.9", "-o", str(target), "--force"]) == 0  # the old flag: accepted


def _interrupted_report(out: Path, delay_s: float, sig: int) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([*BS_PIN, "report", "--out", str(out), "--no-fe", *SMALL_STUDIES], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(delay_s)  # the moment of the interrupt is what is drawn at random: not a readiness wait
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)


@pytest.mark.slow
def test_an_interrupt_at_any_moment_leaves_the_old_report_or_the_new_one(tmp_path: Path) -> None:
    """Ctrl-C (and SIGTERM) at random moments of a report run into a folder holding an earlier
    report: exit 130 (143) and one line, or a finished run; the folder is always one whole run."""
    out = tmp_path / "report"
    assert main(["report", "--out", str(out), "--no-fe", *SMALL_STUDIES]) == 0  # as the interrupted runs below
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    rng = random.Random(20261215)
    for trial in range(5):
        sig = signal.SIGINT if trial % 2 == 0 else signal.SIGTERM
        run = _interrupted_report(out, rng.uniform(0.3, 5.0), sig)  # the run takes ~6 s
        names = sorted(p.name for p in out.iterdir())
        if run.returncode == 0 or "report: " in run.stdout:
            # finished before the signal (or the signal came as the process was exiting): the new
            # report, complete
            assert "index.html" in names and any(n.endswith(".html") and n != "index.html" for n in names)
            old = {p.name: p.read_bytes() for p in out.iterdir()}
            continue
        # exit 130 (143) as a shell reports it: the process exited with it, or ended by the signal
        # itself (-2, -15), which a shell reports as 130 (143) too; seen once in CI, after the one
        # line was printed, and not reproduced in some 40 interrupts near the end of a run since
        codes, line = {signal.SIGINT: ((130, -2), "bs-pin: interrupted"), signal.SIGTERM: ((143, -15), "bs-pin: terminated")}[sig]
        assert run.returncode in codes and run.stderr.strip().splitlines()[-1] == line, run.stderr
        assert "Traceback" not in run.stderr
        now = {p.name: p.read_bytes() for p in out.iterdir()}
        # the old report untouched, or (a signal during the final swap waits for it) the new one whole
        assert now == old or (set(now) == set(old) and now["provenance.json"] != old["provenance.json"])
        old = now
        assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # no staging folder left


@pytest.mark.slow
@pytest.mark.parametrize("argv, needle", [
    (["modes", "--urdf", "models/urdf/feed_axis_fixed-fixed_s0.75.urdf", "--stroke", "0.3"],
     "--stroke = 0.3: has no effect with --urdf FILE"),
    (["study", "stroke", "--path", "lumped", "--jobs", "2"], "--jobs = 2: has no effect with --path lumped"),
    (["place", "--workpiece-mass", "30", "--stroke", "0.5", "--stroke-points", "3"],
     "--stroke-points = 3: has no effect with --stroke S"),
    (["place", "--workpiece-mass", "30", "--stroke", "0.5", "--zeta", "0.1"],
     "--zeta = 0.1: has no effect with --objective frequency"),
    (["study", "stroke", "--stroke", "0.5"], "--stroke = 0.5: has no effect on the stroke study"),
    (["study", "position", "--grid", "3", "3"], "--grid = 3 3: has no effect on the position study"),
    (["view", "--stroke", "0.5", "--count", "3", "--no-browser"], "--count = 3: has no effect without --mode all"),
])
def test_a_flag_that_would_have_no_effect_is_refused(argv, needle, tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(Path(__file__).resolve().parents[2])
    if argv[0] == "study":
        argv = [*argv, "--out", str(tmp_path / "s")]
    assert needle in one_error_line(capsys, main(argv))


@pytest.mark.slow
def test_place_takes_the_shared_workpiece_flags_and_the_old_ones(capsys) -> None:
    common = ["place", "--stroke", "0.9", "--grid", "3", "--json"]
    assert main([*common, "--workpiece-mass", "40", "--workpiece-side", "0.2"]) == 0
    new = json.loads(capsys.readouterr().out)
    assert main([*common, "--mass", "40", "--side", "0.2"]) == 0
    old = json.loads(capsys.readouterr().out)
    assert old.pop("provenance")["command"] != new.pop("provenance")["command"]  # each says how it was called
    assert old == new
    assert new["grid_points"] == [3, 3]
    assert main(["place", "--stroke", "0.9", "--workpiece-mass", "40", "--grid", "3", "4", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["grid_points"] == [3, 4]


@pytest.mark.slow
def test_csv_cells_are_the_shortest_text_of_their_float(tmp_path: Path, capsys) -> None:
    assert main(["study", "stroke", "--points", "23", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    cells = [line.split(",") for line in (tmp_path / "stroke.csv").read_text().splitlines()[1:]]
    strokes = [c[1] for c in cells]
    assert "0.3" in strokes and not any("0000000000" in c for c in strokes), strokes
    for row in cells:
        for cell in row[1:]:
            if cell.isdigit():
                continue  # an integer: the feed mode's number
            try:
                value = float(cell)
            except ValueError:
                continue  # a mode kind
            assert repr(value) == cell  # reads back to the same float, and no longer than that


@pytest.mark.slow
@pytest.mark.skipif(not __import__("importlib.util").util.find_spec("openseespy"), reason="OpenSeesPy not installed")
def test_validate_json_is_alone_on_stdout_and_writes_only_what_it_was_asked_for(tmp_path: Path) -> None:
    """In a process of its own (OpenSees prints from C, past Python's streams): stdout is the JSON
    object and nothing else, OpenSees says nothing after it, and the folder holds the PNG asked
    for and no other file."""
    run = subprocess.run([*BS_PIN, "validate", "--points", "2", "--json", "--png", "conv.png"], capture_output=True,
                         text=True, timeout=600, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert "Terminating" not in run.stdout + run.stderr
    data = json.loads(run.stdout)
    assert data["max_feed_error_lumped_vs_fe"] < 0.015  # lead: measured 0.93 % over the stroke
    assert data["nut_model"].startswith("lead") and "diagonal" in data and "screw_contact" in data
    assert [p.name for p in tmp_path.iterdir()] == ["conv.png"] and (tmp_path / "conv.png").stat().st_size > 1000


# A signal to the process itself the moment numpy starts to load: the command's heavy imports
# (numpy, scipy, Pinocchio: about a second) run inside main's guard, so even then the end is one line.
INTERRUPT_WHILE_LOADING = """
import os, signal, sys

class SignalOnImport:
    def find_spec(self, name, path=None, target=None):
        if name == "numpy":
            sys.meta_path.remove(self)
            os.kill(os.getpid(), getattr(signal, sys.argv[1]))
        return None

sys.meta_path.insert(0, SignalOnImport())
from bs_pin.cli.main import main
sys.exit(main(["modes", "--stroke", "0.5", "--segments", "3"]))
"""


@pytest.mark.parametrize("sig, code, line", [("SIGINT", 130, "bs-pin: interrupted"),
                                             ("SIGTERM", 143, "bs-pin: terminated")])
def test_a_signal_while_the_command_loads_is_one_line_too(sig: str, code: int, line: str) -> None:
    run = subprocess.run([sys.executable, "-c", INTERRUPT_WHILE_LOADING, sig], capture_output=True, text=True,
                         timeout=120, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert (run.returncode, run.stderr.strip(), run.stdout) == (code, line, "")


def test_the_package_root_loads_its_modules_on_first_use() -> None:
    """``import bs_pin`` (and the command's entry module) load none of the physics; a public name
    loads its module when first used, and every name of ``__all__`` resolves."""
    code = ("import sys, bs_pin, bs_pin.cli.main; loaded = 'numpy' in sys.modules or 'bs_pin.solvers.analysis' in sys.modules;"
            "names = [getattr(bs_pin, n) for n in bs_pin.__all__]; print(loaded, 'bs_pin.solvers.analysis' in sys.modules, "
            "bs_pin.analyse.__module__, sorted(set(bs_pin.__all__) - set(dir(bs_pin))))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.stdout.split(maxsplit=3) == ["False", "True", "bs_pin.solvers.analysis", "[]\n"], run.stderr
    with pytest.raises(AttributeError, match="has no attribute 'analyze'"):
        import bs_pin

        bs_pin.analyze  # noqa: B018 - the typo a user makes


class _InterruptWhenCollected:
    def __del__(self) -> None:
        raise KeyboardInterrupt  # a Ctrl-C landing in a garbage-collector callback: Python only reports it


@pytest.mark.slow
def test_a_ctrl_c_a_callback_swallowed_still_ends_the_command_as_interrupted(tmp_path: Path, capsys, monkeypatch) -> None:
    """Python prints an interrupt raised inside a ``__del__`` or a weakref callback as "Exception
    ignored" and goes on: the report ran to the end (exit 0, a traceback on stderr; seen at one
    moment in twenty of a real Ctrl-C). It ends as interrupted instead, with one line, before the
    old report is replaced; any other command as it returns."""
    from bs_pin.cli import options
    from bs_pin.studies import paper

    out = tmp_path / "report"
    out.mkdir()
    (out / FOLDER_MARKER).write_text("an earlier run\n")
    (out / "index.html").write_text("the old report")
    real_studies, real_machine = paper.run_paper_studies, options.machine_from_args

    def studies(*args, **kwargs):
        _InterruptWhenCollected()  # dropped at once
        return real_studies(*args, **kwargs)

    monkeypatch.setattr(paper, "run_paper_studies", studies)
    assert main(["report", "--out", str(out), "--no-fe", "--no-viewer", *SMALL_STUDIES]) == 130
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1] == "bs-pin: interrupted" and "Exception ignored" not in err
    assert sorted(p.name for p in out.iterdir()) == sorted([FOLDER_MARKER, "index.html"])
    assert (out / "index.html").read_text() == "the old report" and sorted(p.name for p in tmp_path.iterdir()) == ["report"]

    def machine(*args, **kwargs):
        _InterruptWhenCollected()
        return real_machine(*args, **kwargs)

    monkeypatch.setattr(options, "machine_from_args", machine)
    assert main(["modes", "--stroke", "0.75"]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["bs-pin: interrupted"]
