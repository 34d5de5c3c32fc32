"""The mission's world model in a process of its own: ``python -m missions.aimm.world_host WORLD PORT``.

An empty world model of the AIMM ontology (the file system component tells the prior), served as
``WORLD`` on ``tcp/127.0.0.1:PORT`` with its five interfaces and the call log
(:class:`~skiros.remote.interface_services.InterfaceServices`; ``…/wm/calls`` answers the log).
It prints ``serving world WORLD …`` once ready and runs until SIGTERM, or until its standard
input closes (the mission process that started it is gone). Bad arguments are one line on stderr
and exit code 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading

from missions.aimm.host import watch_stdin
from missions.aimm.mission import empty_world
from skiros.remote.errors import RemoteError
from skiros.remote.in_process import served_in_process
from skiros.remote.interface_services import InterfaceServices
from skiros.remote.keys import check_world_name
from skiros.remote.serve import stop_on_sigterm

READY = "serving world "


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m missions.aimm.world_host", description=__doc__.splitlines()[0])
    parser.add_argument("world", help="the world's name (its key space skiros/<world>/…)")
    parser.add_argument("port", type=int, help="the loopback TCP port to listen on")
    options = parser.parse_args(argv)
    try:
        check_world_name(options.world)
        if not 0 < options.port < 65536:
            raise ValueError(f"port must be in 1–65535, not {options.port}")
    except (RemoteError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    stop = threading.Event()
    undo = stop_on_sigterm(stop)
    try:
        with served_in_process(empty_world(), options.world, port=options.port, services=[InterfaceServices()]) as (
            _server,
            url,
        ):
            print(f"{READY}{options.world} with its five interfaces at {url}, pid {os.getpid()}", flush=True)
            threading.Thread(target=watch_stdin, args=(stop,), daemon=True).start()
            stop.wait()
    except (RemoteError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        pass
    finally:
        undo()
    return 0


if __name__ == "__main__":
    sys.exit(main())
