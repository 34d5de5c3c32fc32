"""One component of the mission in a process of its own: ``python -m missions.aimm.host NAME URL``.

The process opens one Zenoh session to the world-model server at ``URL``
(``zenoh://HOST:PORT/WORLD``), holds the component ``NAME``'s one interface client on it (so
every tell and ask it makes is logged by the server under ``NAME``), and serves the component's
actions (:mod:`missions.aimm.hosting`). It prints ``serving component NAME …`` once ready and runs
until SIGTERM, or until its standard input closes (the mission process that started it is gone).
Bad arguments are one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading

from missions.aimm.hosting import RemoteBase, component_handlers
from missions.aimm.mission import COMPONENT_CLASSES, COMPONENTS
from skiros.remote.client import WorldClient
from skiros.remote.errors import RemoteError
from skiros.remote.interface_services import CLIENTS
from skiros.remote.queryables import HandlerServer
from skiros.remote.serve import stop_on_sigterm


def _parse(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m missions.aimm.host", description=__doc__.splitlines()[0])
    parser.add_argument("component", help=f"one of {', '.join(COMPONENTS)}")
    parser.add_argument("url", help="the world-model server, zenoh://HOST:PORT/WORLD")
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds per request to the server")
    return parser.parse_args(argv)


def watch_stdin(stop: threading.Event) -> None:
    """Stop when standard input closes: the parent that holds its other end has ended."""
    try:
        while sys.stdin.read(4096):
            pass
    except (OSError, ValueError):
        pass
    stop.set()


def main(argv: list[str] | None = None) -> int:
    options = _parse(argv)
    name = options.component
    if name not in COMPONENTS:
        print(f"error: unknown component '{name}' (known: {', '.join(COMPONENTS)})", file=sys.stderr)
        return 2
    interface = COMPONENTS[name]
    try:
        client = WorldClient(options.url, timeout=options.timeout)
    except (RemoteError, ValueError) as exc:
        print(f"error: {name}: {exc}", file=sys.stderr)
        return 2
    stop = threading.Event()
    undo = stop_on_sigterm(stop)
    server = None
    try:
        component = COMPONENT_CLASSES[name](CLIENTS[interface](client, name))
        server = HandlerServer(
            client, component_handlers(client.address.world, name, component, lambda: RemoteBase(client))
        )
        print(
            f"serving component {name} ({interface} interface) on world '{client.address.world}', pid {os.getpid()}",
            flush=True,
        )
        threading.Thread(target=watch_stdin, args=(stop,), daemon=True).start()
        stop.wait()
    except KeyboardInterrupt:
        pass
    finally:
        if server is not None:
            server.close()
        client.close()
        undo()
    return 0


if __name__ == "__main__":
    sys.exit(main())
