"""A robot in another process, on a monitor: its world from a replica, its runs from the network.

``skiros monitor --connect zenoh://HOST:PORT/WORLD`` holds a
:class:`~skiros.remote.RemoteWorldModel` of the world (the World model and 3D tabs follow its
commits, as a local run's do) and follows the runs that task processes announce there
(:mod:`skiros.remote.run_channel`: ``skiros run TASK --wm URL`` announces its run). The newest
run announced is shown (``run`` names one to wait for instead); a run that appears later takes
its place, a run whose process goes before its end is shown as lost. Pause, resume, preempt and
operator answers go to the run's process; what the pages see comes back as its events.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Mapping
from typing import Any

from skiros.monitor.hub import MonitorHub
from skiros.monitor.live_run import follow_world
from skiros.monitor.run_state import RunState
from skiros.remote import RemoteWorldModel
from skiros.remote.run_channel import Following, RunFollower


class RemoteRobot:
    """Feeds ``hub`` from the world ``wm`` replicates and the runs announced in it (see the module docstring)."""

    def __init__(self, hub: MonitorHub, wm: RemoteWorldModel, *, run: str | None = None) -> None:
        self.hub, self.wm, self.wanted = hub, wm, run
        self.follower = RunFollower(wm.client)
        self.run: str | None = None
        self._following: Following | None = None
        self._ended = False
        self._news: queue.Queue[tuple[str, bool] | None] = queue.Queue()
        self._worker = threading.Thread(target=self._work, name="remote-robot", daemon=True)
        self._worker.start()
        self._cancel_world: Callable[[], None] = follow_world(hub, wm)
        where = f"{wm.client.address}"
        waiting = f"run {run}" if run else "a run (skiros run TASK --wm URL announces one)"
        hub.post({"event": "run", "status": "idle", "message": f"connected to {where}: waiting for {waiting}"})
        self._watcher = self.follower.watch(self._on_run)

    # -- runs appearing and going ------------------------------------------------------------------
    def _on_run(self, run: str, alive: bool) -> None:
        """Zenoh's callback: hand the news to the worker (following a run asks for its history,
        which must not block one of Zenoh's threads)."""
        if self.wanted is None or run == self.wanted:
            self._news.put((run, alive))

    def _work(self) -> None:
        while True:
            news = self._news.get()
            if news is None:
                return
            run, alive = news
            if alive and run != self.run:
                self._show(run)
            elif not alive and run == self.run and not self._ended:
                self.hub.post(
                    {"event": "run", "status": "lost", "message": f"run {run}: its process went before the run ended"}
                )

    def _show(self, run: str) -> None:
        if self._following is not None:
            self._following.close()
        self.run, self._ended = run, False
        self.hub.post({"event": "replace", "state": RunState(world_from_trace=False)})
        self._cancel_world()
        self._cancel_world = follow_world(self.hub, self.wm)
        try:
            self._following = self.follower.follow(run, self._on_events)
        except Exception as exc:  # the run went while we asked for its history
            self._following = None
            self.hub.post({"event": "run", "status": "lost", "message": f"run {run}: {exc}"})

    def _on_events(self, events: list[dict[str, Any]]) -> None:
        for event in events:
            if event.get("event") == "task_end":
                self._ended = True
            self.hub.post(event)

    # -- control (the page's requests) ------------------------------------------------------------
    def control(self, request: Mapping[str, Any]) -> dict[str, Any]:
        """Send ``request`` to the shown run's process; its reply (``ValueError`` if no run is shown)."""
        run = self.run
        if run is None:
            raise ValueError("no remote run is shown yet: there is nothing to control")
        return self.follower.control(run, request)

    def close(self) -> None:
        try:
            self._watcher.undeclare()
        except Exception:  # the session closed already
            pass
        self._news.put(None)
        self._worker.join(10.0)
        if self._following is not None:
            self._following.close()
            self._following = None
        self._cancel_world()
