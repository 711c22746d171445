"""The meshcat server of the live viewer, run as ``python -m bs_pin.viewer.serve [--host ADDR]``.

meshcat 0.3.2's own server (``meshcat.servers.zmqserver``) lets tornado listen on every
address (``app.listen(port)`` with no address: 0.0.0.0 and [::]), so a mode viewer would be
reachable from the network. This is the same bridge with its web server bound to one address,
127.0.0.1 unless asked otherwise; the ZeroMQ socket, which only this machine's bs-pin talks to,
always binds 127.0.0.1. It prints ``zmq_url=...`` and ``web_url=...`` as meshcat's server does.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from meshcat.servers import zmqserver

LOOPBACK = "127.0.0.1"


class BoundBridge(zmqserver.ZMQWebSocketBridge):
    """meshcat's ZMQ <-> WebSocket bridge whose web server listens on ``web_host`` only."""

    def __init__(self, web_host: str = LOOPBACK, **kwargs: Any) -> None:
        self.web_host = web_host
        super().__init__(host=LOOPBACK, **kwargs)
        self.web_url = f"http://{_url_host(web_host)}:{self.fileserver_port}/static/"

    def make_app(self) -> Any:
        app = super().make_app()
        listen = app.listen
        app.listen = lambda port, **kw: listen(port, address=self.web_host, **kw)
        return app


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
