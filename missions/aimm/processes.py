"""The mission with each of its thirteen components in a process of its own.

:func:`~missions.aimm.processes.run_process_mission` serves the world model with its five
interfaces (in this process, on a loopback port), starts one :mod:`missions.aimm.host` process per
component, waits until each says it is ready, and runs :class:`~missions.aimm.mission.Mission`
with a :class:`~missions.aimm.hosting.ComponentProxy` for each: the mission script (the
executive's state machine, as RAFCON is on LRU2) calls a component's action, the component's
process makes its tells and asks through its own interface client, the server logs them with its
caller. The simulated site stays here as the hardware (navigation drives it over Zenoh). Every
process is stopped at the end, whatever happened: SIGTERM, then SIGKILL after a few seconds.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from missions.aimm.hosting import ComponentProxy, SiteService
from missions.aimm.mission import COMPONENTS, Mission, MissionResult, empty_world
from skiros.remote.client import WorldClient
from skiros.remote.in_process import served_in_process
from skiros.remote.interface_services import InterfaceServices
from skiros.remote.queryables import HandlerServer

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
    ready: threading.Event = field(default_factory=threading.Event)
    tail: deque[str] = field(default_factory=lambda: deque(maxlen=20))

    def read(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            self.tail.append(line.rstrip("\n"))
            if line.startswith(READY):
                self.ready.set()

    @property
    def pid(self) -> int:
        return self.popen.pid


@contextmanager
def component_processes(
    url: str, names: list[str], *, start_timeout: float = START_TIMEOUT
) -> Iterator[list[ComponentProcess]]:
    """One :mod:`missions.aimm.host` process per component of ``names``, all ready; stopped at the end."""
    started: list[ComponentProcess] = []
    try:
        for name in names:
            popen = subprocess.Popen(
                [sys.executable, "-m", "missions.aimm.host", name, url],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
            )
            process = ComponentProcess(name, popen)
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
    """The mission with every component in its own process; the result and each component's pid."""
    wm = empty_world()
    services = InterfaceServices()
    with served_in_process(wm, world, services=[services]) as (_server, url):
        client = WorldClient(url, timeout=10.0)
        try:
            with component_processes(url, list(COMPONENTS)) as processes:
                mission = Mission(
                    wm, components={name: ComponentProxy(client, name) for name in COMPONENTS}, seed=seed, camera=camera
                )
                site = HandlerServer(client, SiteService(world, lambda: mission.site).handlers())
                try:
                    mission.log = services.log  # type: ignore[attr-defined]
                    result = mission.run(rounds)
                finally:
                    site.close()
                return result, {p.name: p.pid for p in processes}
        finally:
            client.close()
