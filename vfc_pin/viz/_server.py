"""A meshcat server that listens on 127.0.0.1 only (run as a script, not imported by vfc_pin).

meshcat 0.3.2's own ``meshcat-server`` binds its ZeroMQ socket to 127.0.0.1 but
lets tornado's ``Application.listen(port)`` bind the web server to every
interface (0.0.0.0 and ::). This script runs the same bridge with the web
server bound to 127.0.0.1, picks free ports (meshcat's search from 6000 for
ZeroMQ and 7000 for HTTP), prints ``zmq_url=...`` and ``web_url=...`` and exits
when its parent process dies, so no orphaned server keeps a port.

Usage: ``python _server.py [--parent-pid PID]``.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

HOST = "127.0.0.1"


def _bridge_class() -> Any:
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LocalBridge(ZMQWebSocketBridge):  # type: ignore[misc]
        """meshcat's bridge with the web server bound to ``HOST`` only."""

        def make_app(self) -> Any:
            app = super().make_app()
            listen = app.listen

            def listen_local(port: int, **kwargs: Any) -> Any:
                return listen(port, address=HOST, **kwargs)

            app.listen = listen_local
            return app

    return LocalBridge


def _parent_alive(pid: int) -> bool:
    if os.getppid() != pid:  # re-parented: the parent is gone
        return False
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    return True


def main(argv: list[str] | None = None) -> int:
    """Start the bridge, print its URLs, serve until killed or orphaned."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--parent-pid", type=int, default=None, help="exit when this process is gone")
    args = parser.parse_args(argv)
    import tornado.ioloop

    bridge = _bridge_class()(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    if args.parent_pid is not None:
        pid = args.parent_pid

        def check() -> None:
            if not _parent_alive(pid):
                bridge.ioloop.stop()

        tornado.ioloop.PeriodicCallback(check, 500).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
