"""Fuzz target: the world-model server's Zenoh requests (payloads of :mod:`skiros.remote.payloads` through the
server's own queryable callback and handlers: asks, tell, log, snapshot, ontology).

The first byte of an input picks the key, the rest is the payload. A tell that was applied
changes the world: the next input gets a fresh one.
"""

from __future__ import annotations

from collections.abc import Callable

from fuzz.harness import Check, FakeQuery, Target, fuzz


def setup() -> Check:
    from skiros.remote.keys import ASK_KINDS, WorldKeys
    from skiros.remote.server import WorldServer
    from skiros.world import WorldModel
    from skiros.world.scene_io import scene_path

    scene = str(scene_path("kitting_lab.ttl"))
    keys = WorldKeys("lab")
    routes = [f"{keys.asks}/{kind}" for kind in ASK_KINDS] + [keys.tell, keys.log, keys.snapshot, keys.ontology]
    current: list[tuple[WorldServer, int, dict[str, Callable[[FakeQuery], None]]]] = []

    def served() -> tuple[WorldServer, dict[str, Callable[[FakeQuery], None]]]:
        """The server of an unchanged kitting lab, and its callback per key."""
        if not current or current[0][0].wm.revision != current[0][1]:
            wm = WorldModel.from_scene(scene)
            server = WorldServer(wm, None, "lab")  # type: ignore[arg-type]  # never started: no session needed
            ask = server._serving(server._ask)
            callbacks = {key: ask for key in routes[: len(ASK_KINDS)]}
            callbacks[keys.tell] = server._serving(server._tell)
            callbacks[keys.log] = server._serving(server._log)
            callbacks[keys.snapshot] = server._serving(server._snapshot)
            callbacks[keys.ontology] = server._serving(lambda _key, request: server._ontology(request))
            current[:] = [(server, wm.revision, callbacks)]  # type: ignore[list-item]
        return current[0][0], current[0][2]

    def check(data: bytes) -> None:
        if not data:
            return
        key = routes[data[0] % len(routes)]
        query = FakeQuery(key, data[1:] or None)
        served()[1][key](query)  # type: ignore[arg-type]
        query.check_answer()

    return check


TARGET = Target("wm_requests", setup)

if __name__ == "__main__":
    fuzz(TARGET)
