"""A world-model server in a thread of this process, on a loopback port: for missions, benchmarks
and tests that want a served world (and its interfaces) without starting ``skiros wm serve``."""

from __future__ import annotations

import socket
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from skiros.remote.keys import WorldKeys
from skiros.remote.server import ServerLimits, ServiceProvider, WorldServer
from skiros.remote.session import open_session, server_config
from skiros.world.world_model import WorldModel


def free_port() -> int:
    """A loopback TCP port nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def served_in_process(
    wm: WorldModel,
    world: str,
    *,
    port: int | None = None,
    services: Sequence[ServiceProvider] = (),
    limits: ServerLimits | None = None,
    connect: Sequence[str] = (),
) -> Iterator[tuple[WorldServer, str]]:
    """Serve ``wm`` as ``world`` on ``tcp/127.0.0.1:PORT`` while the block runs: (the server, its
    ``zenoh://`` address). ``connect`` links it to other servers' endpoints (one Zenoh network)."""
    port = port or free_port()
    keys = WorldKeys(world)
    session = open_session(
        server_config(keys, listen=[f"tcp/127.0.0.1:{port}"], connect=connect), f"world '{world}' on port {port}"
    )
    server = WorldServer(wm, session, world, limits=limits, services=services)
    try:
        server.start()
        yield server, f"zenoh://127.0.0.1:{port}/{world}"
    finally:
        server.close()
        session.close()
