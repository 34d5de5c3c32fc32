"""The monitor in one object: its hub, image store, controller and web server.

``Monitor(...).start()`` serves the page and returns its URL; :meth:`Monitor.attach` shows a
task manager's runs (``skiros run --monitor``), :meth:`Monitor.load_task` loads a task file for
the page to start, :meth:`Monitor.open_trace` replays a trace. Everything runs in this process
(the server in a thread of its own); :meth:`Monitor.connect` feeds the same hub from a robot of
another process over Zenoh (:mod:`skiros.monitor.remote_robot`).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from skiros.monitor.control import Controller, load_replay
from skiros.monitor.exposure import LOOPBACK
from skiros.monitor.hub import DEFAULT_INTERVAL, MonitorHub
from skiros.monitor.images import ImageStore
from skiros.monitor.live_run import LiveRun
from skiros.monitor.server import MonitorServer
from skiros.plugins import mesh_dirs, plugin_manager
from skiros.task import Task, TaskManager

if TYPE_CHECKING:  # zenoh loads only for a monitor that connects to a robot of another process
    from skiros.monitor.remote_robot import RemoteRobot
    from skiros.remote import RemoteWorldModel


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
        self._replica: RemoteWorldModel | None = None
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

    def connect(self, url: str, *, run: str | None = None) -> RemoteRobot:
        """Follow the robot whose world is served at ``url`` (``zenoh://HOST:PORT/WORLD``) and the
        runs announced there (``run``: that one only); the monitor closes the replica when it closes."""
        from skiros.monitor.remote_robot import RemoteRobot
        from skiros.remote import connect

        wm = connect(url)
        try:
            robot = RemoteRobot(self.hub, wm, run=run)
        except BaseException:
            wm.close()
            raise
        self._replica = wm
        self.controller.follow_remote(robot)
        return robot

    def open_trace(self, path: str | Path) -> None:
        self.controller.open_replay(load_replay(path, self.pm))

    def close(self) -> None:
        self.controller.close()
        self.server.stop()
        if self._replica is not None:
            self._replica.close()
            self._replica = None
