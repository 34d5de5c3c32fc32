"""Fuzz target: the fleet's skill requests and reports (payloads of :mod:`skiros.remote.skill_payloads`):
``describe``, ``start`` and ``control`` through a skill server's own queryable callback (its tick loop
running, no network), and a report read back by a task manager (:func:`decode_report`).

The first byte of an input picks what, the rest is the payload. Calls an input started are
preempted before the next. The world is loaded once (loading the skill plugins takes seconds): a
start that ran a world-model skill leaves its change for the next inputs, so replay a failing input
on its own (``python -m fuzz.skill_requests INPUT``) before reading much into it.
"""

from __future__ import annotations

import threading
from typing import Any

from fuzz.harness import Check, FakeQuery, Target, fuzz, refused


def setup() -> Check:
    from skiros.core.clock import SimClock
    from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
    from skiros.remote.payloads import loads
    from skiros.remote.skill_payloads import decode_report
    from skiros.remote.skill_server import SkillServer
    from skiros.skill import SkillManager
    from skiros.world import WorldModel
    from skiros.world.ontology import OntologyCatalog
    from skiros.world.scene_io import scene_path

    pm = plugin_manager()
    ontologies, catalog = ontology_files(pm), OntologyCatalog(ontology_dirs(pm))
    scene = str(scene_path("kitting_lab.ttl"))
    wm = WorldModel.from_scene(scene, ontologies=ontologies, catalog=catalog)
    manager = SkillManager(wm, "arm", robot=":robot", clock=SimClock(), rate_hz=50)
    manager.load_plugins(pm)  # the slow part (seconds): once per process
    server = SkillServer(manager, None, "lab")  # type: ignore[arg-type]  # never started: no session needed
    server._thread = threading.Thread(target=server._loop, daemon=True)
    server._thread.start()

    def check(data: bytes) -> None:
        if not data:
            return
        keys = server.keys
        routes: dict[int, tuple[str, Any]] = {
            0: (keys.describe, lambda request: server._describe(request)),
            1: (keys.start, server._start),
            2: (keys.control, server._control),
        }
        which = data[0] % 4
        if which == 3:  # a report a task manager reads back
            try:
                decode_report(loads(data[1:], "report"), None, "report")
            except Exception as exc:
                refused(exc, "report")
            return
        key, handler = routes[which]
        query = FakeQuery(key, data[1:] or None)
        server._serving(key, handler)(query)  # type: ignore[arg-type]
        query.check_answer()
        with server._lock:
            running = list(server._calls.values())
        for call in running:
            server.manager.preempt(call.run)

    return check


TARGET = Target("skill_requests", setup)

if __name__ == "__main__":
    fuzz(TARGET)
