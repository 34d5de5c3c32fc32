"""The monitor in one object: its hub, image store, controller and web server.

``Monitor(...).start()`` serves the page and returns its URL; :meth:`Monitor.attach` shows a
task manager's runs (``skiros run --monitor``), :meth:`Monitor.load_task` loads a task file for
the page to start, :meth:`Monitor.open_trace` replays a trace. Everything runs in this process
(the server in a thread of its own); over Zenoh the same hub will be fed remotely.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from skiros.monitor.control import Controller, load_replay
from skiros.monitor.exposure import LOOPBACK
from skiros.monitor.hub import DEFAULT_INTERVAL, MonitorHub
from skiros.monitor.images import ImageStore
from skiros.monitor.live_run import LiveRun
from skiros.monitor.server import MonitorServer
from skiros.plugins import mesh_dirs, plugin_manager
from skiros.task import Task, TaskManager


class Monitor:
    """A monitor server and what it shows (see the module docstring)."""

    def __init__(
        self,
        *,
        host: str = LOOPBACK,
        port: int = 8765,
        token: str | None = None,
        pace: float | None = None,
        pm: Any = None,
        interval: float = DEFAULT_INTERVAL,
        extra_mesh_dirs: Iterable[str | Path] = (),
    ) -> None:
        self.pm = pm if pm is not None else plugin_manager()
        self.hub = MonitorHub(interval=interval)
        self.images = ImageStore()
        self.controller = Controller(self.hub, self.images, pm=self.pm, pace=pace)
        folders = [*extra_mesh_dirs, Path.cwd(), *mesh_dirs(self.pm)]
        self.server = MonitorServer(self.controller, host=host, port=port, token=token, mesh_dirs=folders)

    @property
    def url(self) -> str:
        return self.server.url

    @property
    def token(self) -> str:
        return self.server.token

    def start(self) -> str:
        return self.server.start()

    def attach(self, tm: TaskManager, task: Task | None = None, *, owned: bool = False) -> LiveRun:
        """Show ``tm``'s runs; ``owned``: the monitor closes ``tm`` when it closes."""
        self.controller.closed_by_owner = not owned
        return self.controller.attach(tm, task)

    def load_task(self, path: str | Path) -> Task:
        self.controller.closed_by_owner = False
        return self.controller.load_task(path)

    def open_trace(self, path: str | Path) -> None:
        self.controller.open_replay(load_replay(path, self.pm))

    def close(self) -> None:
        self.controller.close()
        self.server.stop()
