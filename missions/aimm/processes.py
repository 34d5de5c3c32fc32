"""The mission with each of its thirteen components in a process of its own, and the world model in one more.

:func:`~missions.aimm.processes.run_process_mission` starts the world-model server with its five
interfaces (:mod:`missions.aimm.world_host`, on a free loopback port), then one
:mod:`missions.aimm.host` process per component, waits until each says it is ready, and runs
:class:`~missions.aimm.mission.Mission` with a :class:`~missions.aimm.hosting.ComponentProxy` for
each: the mission script (the executive's state machine, as RAFCON is on LRU2) calls a
component's action, the component's process makes its tells and asks through its own interface
client, the server logs them with its caller. The mission process holds a replica of the world
only for the simulated hardware's kinematics (where the camera is, what the arm holds) and the
simulated site itself (navigation drives its base over Zenoh); the log is fetched from the server
at the end. Every process is stopped at the end, whatever happened: SIGTERM, then SIGKILL after a
few seconds.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass, field

from missions.aimm.hosting import ComponentProxy, SiteService
from missions.aimm.mission import COMPONENTS, Mission, MissionResult
from missions.aimm.world_host import READY as WORLD_READY
from skiros.remote.in_process import free_port
from skiros.remote.interface_services import fetch_calls
from skiros.remote.queryables import HandlerServer
from skiros.remote.replica import RemoteWorldModel

#: how long a component process may take to say it is ready (13 interpreters start on 2 cores)
START_TIMEOUT = 180.0
STOP_TIMEOUT = 5.0
READY = "serving component "


class ComponentStartError(RuntimeError):
    """A component process exited or stayed silent before it was ready."""


@dataclass
class ComponentProcess:
    """A started component process: its name, its process, its output's last lines."""

    name: str
    popen: subprocess.Popen[str]
    ready_line: str = "serving component "
    ready: threading.Event = field(default_factory=threading.Event)
    tail: deque[str] = field(default_factory=lambda: deque(maxlen=20))

    def read(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            self.tail.append(line.rstrip("\n"))
            if line.startswith(self.ready_line):
                self.ready.set()

    @property
    def pid(self) -> int:
        return self.popen.pid


@contextmanager
def started_processes(
    commands: dict[str, list[str]], *, ready: str = READY, start_timeout: float = START_TIMEOUT
) -> Iterator[list[ComponentProcess]]:
    """One process per ``name -> command`` (a Python module and its arguments), all started at once,
    each ready (it printed a line starting with ``ready``); all stopped at the end."""
    started: list[ComponentProcess] = []
    try:
        for name, command in commands.items():
            popen = subprocess.Popen(
                [sys.executable, "-m", *command],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
            )
            process = ComponentProcess(name, popen, ready)
            threading.Thread(target=process.read, daemon=True).start()
            started.append(process)
        deadline = time.monotonic() + start_timeout
        for process in started:
            while not process.ready.wait(0.1):
                code = process.popen.poll()
                if code is not None or time.monotonic() > deadline:
                    why = f"exited with code {code}" if code is not None else f"was not ready in {start_timeout:g} s"
                    lines = "\n    ".join(process.tail)
                    raise ComponentStartError(f"component '{process.name}' {why}:\n    {lines}")
        yield started
    finally:
        for process in reversed(started):
            _stop(process.popen)


def component_processes(
    url: str, names: list[str], *, start_timeout: float = START_TIMEOUT
) -> AbstractContextManager[list[ComponentProcess]]:
    """One :mod:`missions.aimm.host` process per component of ``names``, all ready; stopped at the end."""
    return started_processes({name: ["missions.aimm.host", name, url] for name in names}, start_timeout=start_timeout)


def world_process(
    world: str, port: int, *, start_timeout: float = START_TIMEOUT
) -> AbstractContextManager[list[ComponentProcess]]:
    """The :mod:`missions.aimm.world_host` process serving ``world`` on ``port``, ready; stopped at the end."""
    return started_processes(
        {"world_model": ["missions.aimm.world_host", world, str(port)]}, ready=WORLD_READY, start_timeout=start_timeout
    )


def _stop(popen: subprocess.Popen[str]) -> None:
    if popen.poll() is None:
        popen.terminate()
        try:
            popen.wait(STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            popen.kill()
            popen.wait(STOP_TIMEOUT)
    if popen.stdin is not None:
        popen.stdin.close()


def run_process_mission(
    *, seed: int = 0, rounds: int = 2, world: str = "arches", camera: str = "model"
) -> tuple[MissionResult, dict[str, int]]:
    """The mission with the world model and every component in a process of its own; the result
    (its log the server's) and each process's pid (``world_model`` the server's)."""
    port = free_port()
    url = f"zenoh://127.0.0.1:{port}/{world}"
    with world_process(world, port) as server:
        replica = RemoteWorldModel.connect(url, timeout=10.0)
        client = replica.client
        try:
            with component_processes(url, list(COMPONENTS)) as processes:
                mission = Mission(
                    replica,
                    components={name: ComponentProxy(client, name) for name in COMPONENTS},
                    seed=seed,
                    camera=camera,
                )
                site = HandlerServer(client, SiteService(world, lambda: mission.site).handlers())
                try:
                    result = mission.run(rounds)
                finally:
                    site.close()
                result.log = fetch_calls(client)
                return result, {p.name: p.pid for p in [*server, *processes]}
        finally:
            replica.close()
