"""The meshcat server of the live viewer, run as ``python -m bs_pin.viewer.serve [--host ADDR]``.

meshcat 0.3.2's own server (``meshcat.servers.zmqserver``) lets tornado listen on every
address (``app.listen(port)`` with no address: 0.0.0.0 and [::]), so a mode viewer would be
reachable from the network. This is the same bridge with its web server bound to one address,
127.0.0.1 unless asked otherwise; the ZeroMQ socket, which only this machine's bs-pin talks to,
always binds 127.0.0.1. It prints ``zmq_url=...`` and ``web_url=...`` as meshcat's server does.

It also carries the page's information box (``info.info_box``: title, legend, spring table),
which meshcat's protocol has no command for: the ZeroMQ command ``INFO_COMMAND`` (frames: the
command, the page title, the box's HTML) stores it, ``INFO_PATH`` serves it as JSON with a
version number, and the viewer page at /static/ is meshcat's own with a script that fetches it
twice a second and puts it over the scene when the version changes (the mode changes in turn).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import tornado.web
from meshcat.servers import zmqserver

LOOPBACK = "127.0.0.1"
INFO_COMMAND = b"bs_pin_info"
INFO_PATH = "/bs-pin/info"
LIVE_BOX_ID = "bs-pin-live"  # the element the fetched box goes into
POLL_MS = 500  # how often the page asks for the box [ms]: a mode is shown for seconds
# put before meshcat's </body>: the box over the scene, replaced when its version changes; a
# failed fetch (the server ended) leaves the last box
LIVE_SCRIPT = f"""<div id="{LIVE_BOX_ID}"></div>
<script>
(function () {{
  var shown = -1;
  function poll() {{
    fetch("{INFO_PATH}", {{cache: "no-store"}})
      .then(function (r) {{ return r.json(); }})
      .then(function (info) {{
        if (info.version !== shown) {{
          shown = info.version;
          document.getElementById("{LIVE_BOX_ID}").innerHTML = info.html;
          if (info.title) document.title = info.title;
        }}
      }})
      .catch(function () {{}})
      .finally(function () {{ setTimeout(poll, {POLL_MS}); }});
  }}
  poll();
}})();
</script>
"""


def live_page() -> str:
    """meshcat's viewer page with the live box's script added before its </body>."""
    page = (Path(zmqserver.VIEWER_ROOT) / zmqserver.VIEWER_HTML).read_text(encoding="utf-8")
    cut = page.rfind("</body>")
    return page[:cut] + LIVE_SCRIPT + page[cut:]


class _LivePageHandler(tornado.web.RequestHandler):
    def initialize(self, page: str) -> None:
        self.page = page

    def get(self) -> None:
        self.set_header("Content-Type", "text/html; charset=utf-8")
        self.set_header("Cache-Control", "no-store")
        self.write(self.page)


class _InfoHandler(tornado.web.RequestHandler):
    def initialize(self, bridge: "BoundBridge") -> None:
        self.bridge = bridge

    def get(self) -> None:
        self.set_header("Content-Type", "application/json")
        self.set_header("Cache-Control", "no-store")
        self.write(json.dumps(self.bridge.info))


class BoundBridge(zmqserver.ZMQWebSocketBridge):
    """meshcat's ZMQ <-> WebSocket bridge whose web server listens on ``web_host`` only."""

    def __init__(self, web_host: str = LOOPBACK, **kwargs: Any) -> None:
        self.web_host = web_host
        super().__init__(host=LOOPBACK, **kwargs)
        self.web_url = f"http://{_url_host(web_host)}:{self.fileserver_port}/static/"

    def make_app(self) -> Any:
        self.info = {"version": 0, "title": "", "html": ""}
        app = super().make_app()
        # checked before meshcat's own rules: our page at /static/ (its files stay meshcat's)
        app.add_handlers(r".*", [(r"/static/(?:index\.html)?", _LivePageHandler, {"page": live_page()}),
                                 (INFO_PATH, _InfoHandler, {"bridge": self})])
        listen = app.listen
        app.listen = lambda port, **kw: listen(port, address=self.web_host, **kw)
        return app

    def handle_zmq(self, frames: list[bytes]) -> None:
        """meshcat's commands, and ``INFO_COMMAND`` [title, html]: the box the page shows."""
        if frames[0] != INFO_COMMAND:
            super().handle_zmq(frames)
        elif len(frames) != 3:
            self.zmq_socket.send(b"error: expected 3 frames")
        else:
            self.info = {"version": self.info["version"] + 1, "title": frames[1].decode("utf-8"),
                         "html": frames[2].decode("utf-8")}
            self.zmq_socket.send(b"ok")


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host else host


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default=LOOPBACK, help="address of the web server (default 127.0.0.1)")
    args = parser.parse_args(argv)
    bridge = BoundBridge(web_host=args.host)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
