"""``bs-pin view``: mode shapes animated in the browser (meshcat). I/O only; the scene is ``viewer``."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from ..errors import BsPinError
from . import options

DEFAULT_COUNT = 10
# viewer.DEFAULT_FRACTION and viewer.DEFAULT_PERIOD_S, as the help says them: the viewer (and
# Pinocchio) is imported only when the command runs, not whenever the parser is built
FRACTION_HELP, PERIOD_HELP = "0.05", "2"


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "view", help="animate a mode shape in the browser (meshcat), live or as a static page",
        description="Animates q(t) = q0 (+) a sin(2 pi t / T) phi of a mode of the multibody model, "
                    "in slow motion, with each spring drawn as a marker coloured by its share of the "
                    "mode's strain energy. Live: serves it on 127.0.0.1 until Ctrl-C. --html: writes a "
                    "self-contained page that works offline.")
    options.add_configuration(p, segments=options.AUTO)
    p.add_argument("--mode", default="feed", metavar="feed|N|all",
                   help="which mode: the feed mode (default), number N (1 = lowest), or all of the "
                        "first --count modes (an index page with --html; in turn when live)")
    p.add_argument("--count", type=int, default=DEFAULT_COUNT, metavar="N",
                   help=f"modes shown by --mode all (default {DEFAULT_COUNT})")
    scale = p.add_mutually_exclusive_group()
    scale.add_argument("--amplitude", type=float, metavar="A",
                       help="the factor a [kg^0.5 m] on the mass-normalised mode shape "
                            "(phi^T M phi = 1); default: set by --fraction")
    scale.add_argument("--fraction", type=float, metavar="F",
                       help="largest displacement of any body point (cylinder ends, box corners) as "
                            f"a fraction of the screw span, 0 < F <= 1 (default {FRACTION_HELP})")
    p.add_argument("--html", metavar="FILE",
                   help="write a static page instead of serving (with --mode all: FILE is an index "
                        "page, one page per mode is written beside it)")
    p.add_argument("--no-browser", action="store_true",
                   help="do not open a browser (the default when there is no display)")
    p.add_argument("--duration-s", type=float, metavar="S",
                   help="live: stop after S seconds (default: run until Ctrl-C)")
    p.add_argument("--period-s", type=float, metavar="S",
                   help=f"one oscillation on screen lasts S seconds (default {PERIOD_HELP}: slow motion)")
    p.add_argument("--host", metavar="ADDR",
                   help="live: serve the page on this address instead of 127.0.0.1 (e.g. 0.0.0.0: every "
                        "address; the mode viewer is then reachable from the network)")
    p.add_argument("--zmq-url", metavar="URL",
                   help="use the meshcat server at this ZMQ URL (e.g. tcp://127.0.0.1:6000) instead "
                        "of starting one on 127.0.0.1")
    p.set_defaults(func=run)
    return p


def _positive(value: float | None, flag: str, unit: str, upper: float = math.inf) -> None:
    if value is None:
        return
    if not (math.isfinite(value) and 0.0 < value <= upper):
        bound = f" and at most {upper:g}" if math.isfinite(upper) else ""
        raise BsPinError(f"{flag} = {value!r}: must be a finite number above 0{bound} {unit}".rstrip())


def select_modes(spec: str, n: int, feed: int, count: int) -> list[int]:
    """0-based mode indices of ``--mode`` = feed | N (1..n) | all (the first ``count``)."""
    allowed = f"must be feed, all or a mode number 1..{n}"
    text = spec.strip().lower()
    if text == "feed":
        return [feed]
    if text == "all":
        return list(range(min(count, n)))
    try:
        number = int(text)
    except ValueError:
        raise BsPinError(f"--mode = {spec!r}: {allowed}") from None
    if not 1 <= number <= n:
        raise BsPinError(f"--mode = {number}: {allowed}")
    return [number - 1]


def run(args: argparse.Namespace) -> int:
    from .. import viewer  # Pinocchio and meshcat: only when the command runs

    # flags first, so a bad one is reported before any model is built or server started
    if args.mode.strip().lower() != "all":
        options.refuse(args, ["count"], "without --mode all: one mode is shown")
    if args.html is not None:
        options.refuse(args, ["duration_s"], "with --html FILE: a page has no server to stop")
    options.check_option_count(args.count, "--count", 1)
    _positive(args.amplitude, "--amplitude", "[kg^0.5 m]")
    _positive(args.fraction, "--fraction", "[-]", upper=1.0)
    _positive(args.duration_s, "--duration-s", "[s]")
    _positive(args.period_s, "--period-s", "[s]")
    if args.html is not None and Path(args.html).is_dir():
        raise BsPinError(f"--html = {args.html!r}: must be a file name (a folder of that name exists)")
    options.output_file(args.html, "--html")
    if args.html is not None:
        options.refuse(args, ["host"], "with --html FILE: a page is a file, served by nobody")
    if args.zmq_url is not None:
        options.refuse(args, ["host"], "with --zmq-url URL: that server was started elsewhere")
    if args.host is not None:
        print(f"bs-pin: warning: the live viewer is served on {args.host}, not only on this machine: "
              "anyone who can reach that address can see it", file=sys.stderr)
    if args.zmq_url is not None:
        from ..viewer.server import check_server

        check_server(args.zmq_url, "--zmq-url")
    layout = options.layout_from_args(args)
    vm = viewer.build_view_model(layout)
    n = vm.analysis.modes.frequencies_hz.size
    indices = select_modes(args.mode, n, vm.analysis.feed_mode, args.count)
    fraction = viewer.DEFAULT_FRACTION if args.fraction is None else args.fraction
    period_s = viewer.DEFAULT_PERIOD_S if args.period_s is None else args.period_s
    views = [viewer.mode_view(vm, j, args.amplitude, fraction) for j in indices]
    open_browser = not args.no_browser and viewer.can_open_browser()
    if args.html is None:
        return viewer.run_live(vm, views, args.zmq_url, open_browser, args.duration_s, period_s,
                               host=args.host or "127.0.0.1")
    all_modes = args.mode.strip().lower() == "all"
    written = viewer.write_pages(vm, views, args.html, all_modes, period_s, args.zmq_url)
    if all_modes:  # the pages have the details
        print("\n".join(view.title() for view in views))
    else:
        print(f"{views[0].title()}\n{views[0].amplitude_text()}\n{viewer.share_table(views[0])}")
    for path in written:
        print(f"wrote {path}")
    if open_browser:
        import webbrowser

        webbrowser.open(Path(written[0]).resolve().as_uri(), new=2)
    return 0
