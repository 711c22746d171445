"""The live viewer: a meshcat server on 127.0.0.1 (or a given one), the animation and the page's
information box served until Ctrl-C, SIGTERM or a set duration, and whether a browser window can
be opened here.

Only :func:`run_live` prints (through ``say``): the viewer's URL, each mode as it is shown and
"stopped". A server this process started is always ended on the way out. Units: s.
"""

from __future__ import annotations

import contextlib
import io
import itertools
import math
import os
import signal
import subprocess
import sys
import threading
import time
import webbrowser
from types import FrameType
from typing import Callable, Iterator, NoReturn, Sequence

import meshcat
import zmq

from ..errors import BsPinError
from .info import info_box, page_title
from .model import ViewModel
from .scene import load_scene, show_mode
from .serve import INFO_COMMAND, LOOPBACK
from .shapes import DEFAULT_PERIOD_S, ModeView, share_table


# meshcat's client waits for each answer of its server forever: a server that died or froze
# would hang a report's mode pages for good; no scene command takes a live server this long
SERVER_ANSWER_S = 120.0


@contextlib.contextmanager
def meshcat_server(zmq_url: str | None = None, host: str = LOOPBACK) -> Iterator[meshcat.Visualizer]:
    """A meshcat Visualizer: the one at ``zmq_url``, or a new server (ended on exit) whose web
    page is served on ``host`` only (default 127.0.0.1: not reachable from the network).

    Raises:
        BsPinError: the server gave no answer to a command within SERVER_ANSWER_S seconds.
    """
    proc = None
    if zmq_url is not None:
        check_server(zmq_url)
    else:
        proc, zmq_url = _start_server(host)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL itself: we print ours
            vis = meshcat.Visualizer(zmq_url=zmq_url)
        vis.window.server_proc = proc  # as meshcat's own servers are found: the one to end
        vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, round(1000 * SERVER_ANSWER_S))
        try:
            yield vis
        except zmq.Again:
            raise BsPinError(f"the meshcat server at {zmq_url} gave no answer within {SERVER_ANSWER_S:g} s "
                             "(it ended or froze)") from None
    finally:
        if proc is not None:  # only the server this process started
            proc.kill()
            proc.wait()
            for stream in (proc.stdout, proc.stderr):
                if stream is not None:
                    stream.close()


def _end_with_parent() -> None:
    """In the server's process, before it runs: on Linux, be sent SIGTERM when bs-pin dies, even
    by SIGKILL, so that no server outlives the command that started it."""
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _start_server(host: str, timeout_s: float = 30.0) -> tuple[subprocess.Popen, str]:
    """``python -m bs_pin.viewer.serve --host HOST`` in its own session; its ZeroMQ URL."""
    proc = subprocess.Popen([sys.executable, "-u", "-m", "bs_pin.viewer.serve", "--host", host],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,  # Ctrl-C in the terminal reaches bs-pin, which ends it
                            preexec_fn=_end_with_parent)
    deadline = time.monotonic() + timeout_s
    line = ""
    while not line.startswith("zmq_url=") and time.monotonic() < deadline:
        line = proc.stdout.readline().strip() if proc.stdout else ""
        if proc.poll() is not None:
            err = proc.stderr.read().strip().splitlines() if proc.stderr else []
            raise BsPinError(f"host = {host!r}: the meshcat server did not start "
                             f"({err[-1] if err else f'exit {proc.returncode}'})")
    if not line.startswith("zmq_url="):
        proc.kill()
        proc.wait()
        raise BsPinError(f"the meshcat server did not start within {timeout_s:g} s")
    if proc.stdout:
        proc.stdout.readline()  # web_url=...: the client asks the server for it
    return proc, line[len("zmq_url="):]


def check_server(zmq_url: str, name: str = "zmq_url", timeout_s: float = 3.0) -> None:
    """Ask the server at ``zmq_url`` for its URL, with a timeout [s]: meshcat's own client would
    wait for an answer forever. ``name`` is how a message calls the URL."""
    sock = zmq.Context.instance().socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, round(1000 * timeout_s))
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        sock.recv()
    except zmq.ZMQError as err:
        raise BsPinError(f"{name} = {zmq_url!r}: no meshcat server answers there within "
                         f"{timeout_s:g} s ({err})") from None
    finally:
        sock.close()


def can_open_browser() -> bool:
    """Whether a browser window can appear here (no display on Linux: no)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def show_info(vis: meshcat.Visualizer, title: str, box_html: str) -> bool:
    """Put ``box_html`` (``info.info_box``) over the live page and ``title`` on its tab. True
    when the server shows it: bs_pin's (``serve``) does; meshcat's own answers that it does not
    know the command, and its page then has no box."""
    vis.window.zmq_socket.send_multipart([INFO_COMMAND, title.encode("utf-8"), box_html.encode("utf-8")])
    return vis.window.zmq_socket.recv() == b"ok"


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM ends the live loop like Ctrl-C, so the server started here is still ended."""
    if threading.current_thread() is not threading.main_thread():  # signal.signal would raise
        yield
        return

    def interrupt(signum: int, frame: FrameType | None) -> NoReturn:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_live(vm: ViewModel, views: Sequence[ModeView], zmq_url: str | None = None,
             open_browser: bool = False, duration_s: float | None = None,
             period_s: float = DEFAULT_PERIOD_S, periods_per_mode: int = 3,
             say: Callable[[str], None] = print, host: str = LOOPBACK) -> int:
    """Serve the animation until Ctrl-C (or ``duration_s`` [s]), with the page's information box
    of a static page (title, legend, spring table); with several modes, show each in turn for
    ``periods_per_mode`` display periods of ``period_s`` [s], round and round.
    A server started here serves its page on ``host`` only. Returns 0."""
    try:
        with _sigterm_as_interrupt(), meshcat_server(zmq_url, host) as vis:
            names = load_scene(vis, vm)
            say(f"meshcat viewer: {vis.url()}   (Ctrl-C to stop)")
            if open_browser:
                webbrowser.open(vis.url(), new=2)
            stop = math.inf if duration_s is None else time.monotonic() + duration_s
            for view in itertools.cycle(views):
                # the page's box as on a static page; the legend goes into the scene only where
                # the server cannot show the box
                boxed = show_info(vis, page_title(view), info_box(vm.layout, view, period_s))
                show_mode(vis, vm, view, names, period_s, legend_panel=not boxed)
                say(f"{view.title()}\n{view.amplitude_text()}\n{share_table(view)}")
                # the browser loops the clip by itself: here we only wait for the next mode
                hold = periods_per_mode * period_s if len(views) > 1 else math.inf
                until = min(time.monotonic() + hold, stop)
                while time.monotonic() < until:
                    time.sleep(min(0.05, max(until - time.monotonic(), 0.0)))
                if time.monotonic() >= stop:
                    break
    except KeyboardInterrupt:  # the server is already ended by meshcat_server's exit
        say("stopped")
    return 0
