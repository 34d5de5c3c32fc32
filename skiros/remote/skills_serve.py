"""``skiros skills serve``: one skill manager in its own process, serving its skills to task managers.

The command line declares the options (:mod:`skiros.cli.skills_commands`); this module does the
work, so tests and launch files can run a served manager in-process too:

1. the world: a replica of the world served at ``--wm`` (default ``zenoh://127.0.0.1:7447/<world>``,
   the world named after the scene of ``--task-or-scene``);
2. the devices: none (world-model-only skills), or the simulation a task file's ``simulation:``
   section describes, built here from the replica, or the proxies of a simulation served by
   ``skiros sim serve`` (``--sim zenoh://HOST:PORT/WORLD``: the robot's devices, :func:`open_devices`);
   the simulation's clock becomes the manager's (a served one is driven by this manager's ticks);
3. the manager: every plugin skill for the subsystem, registered as the robot's;
4. the :class:`~skiros.remote.skill_server.SkillServer` on a session of its own, whose Zenoh lease
   (default 0.8 s) bounds how long a cut network goes unnoticed; then ``serving skills …`` once ready.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from skiros.core.clock import Clock, WallClock
from skiros.device.simulation import Simulation
from skiros.plugins import plugin_manager, reasoners
from skiros.primitive.manager import PrimitiveManager
from skiros.remote.device_proxies import RemoteSimulation, local_name
from skiros.remote.errors import ConfigurationError, ConflictError
from skiros.remote.keys import DEFAULT_PORT, WorldAddress, robot_key
from skiros.remote.replica import RemoteWorldModel
from skiros.remote.serve import default_world_name, stop_on_sigterm
from skiros.remote.session import client_config, open_session
from skiros.remote.skill_server import SkillServer
from skiros.skill.manager import SkillManager
from skiros.skill.result import Status
from skiros.task.simulators import build_simulation, offered_simulators
from skiros.task.task_file import Task, load_task
from skiros.task.trace import TraceRecorder

#: the Zenoh lease of a served skill manager's session, in milliseconds: a manager whose link is
#: silent this long (a cut network, a frozen process) is dropped, and its token with it
DEFAULT_LEASE_MS = 800
TASK_SUFFIXES = (".yaml", ".yml")


@dataclass
class ServedManager:
    """A skill manager ready to serve: its world, its simulation (if it has devices here), its server."""

    manager: SkillManager
    wm: RemoteWorldModel
    server: SkillServer
    simulation: Simulation | None = None
    #: where the simulation is served (``--sim``), None when it runs here or there is none
    sim_url: str | None = None
    #: the trace of the skills it runs (``--trace``), None when it writes none
    trace: TraceRecorder | None = None

    def close(self) -> None:
        """Stop serving (token first, running calls preempted), end the trace, then the simulation and the world."""
        self.server.close()
        self.server.session.close()
        if self.trace is not None:
            self.trace.close(Status.SUCCESS, None, 0)
        if self.simulation is not None:
            self.simulation.close()
        self.wm.close()


def world_address(wm_url: str | None, task_or_scene: str | None) -> WorldAddress:
    """``--wm``, or the default address of the world named after the scene of ``--task-or-scene``."""
    if wm_url is not None:
        return WorldAddress.parse(wm_url)
    if task_or_scene is None:
        raise ConfigurationError(
            "say which world: --wm zenoh://HOST:PORT/WORLD (or --task-or-scene FILE, whose scene names the world)"
        )
    scene = str(load_task(task_or_scene).scene) if _is_task(task_or_scene) else task_or_scene
    return WorldAddress("127.0.0.1", DEFAULT_PORT, default_world_name(scene))


def _is_task(path: str) -> bool:
    return Path(path).suffix.lower() in TASK_SUFFIXES


def open_devices(
    wm: RemoteWorldModel,
    task: Task | None,
    sim_url: str | None,
    pm: Any,
    seed: int | None,
    robot: str | None = None,
    timeout: float = 2.0,
) -> Simulation | None:
    """The devices of a served manager: the device proxies of the simulation served at ``sim_url``
    (``skiros sim serve``; ``robot``'s devices, this manager driving its clock), or a simulation
    built here from a task's ``simulation:`` section, or none."""
    if sim_url is not None:  # other managers may drive the same simulation: in lockstep
        if task is not None and (robot is None or task.robot is None or wm.iri(task.robot) == robot):
            return RemoteSimulation.for_task(sim_url, wm, task, timeout=timeout, shared=True)
        name = local_name(wm, robot) if robot is not None else None
        return RemoteSimulation.connect(sim_url, robot=name, world=wm, timeout=timeout, shared=True)
    if task is None or task.simulation is None:
        return None
    return build_simulation(wm, task, offered_simulators(pm), seed)


def open_served_manager(
    robot: str | None,
    subsystem: str | None,
    *,
    wm_url: str | None = None,
    task_or_scene: str | None = None,
    sim_url: str | None = None,
    rate: float | None = None,
    lease_ms: int = DEFAULT_LEASE_MS,
    timeout: float = 2.0,
    seed: int | None = None,
    pm: Any = None,
    zenoh_config: str | os.PathLike[str] | None = None,
    offer: list[str] | None = None,
    trace: str | os.PathLike[str] | None = None,
) -> ServedManager:
    """Connect, build the devices and the manager, and declare the server (not started yet).

    ``offer``: the skills it offers task managers (names or IRIs; default: all it has). It keeps the
    others for the compound skills it runs; a name it does not have is a ConfigurationError. ``trace``:
    a file for the trace of every skill it runs, sub-skills included (:func:`manager_trace`)."""
    task = load_task(task_or_scene) if task_or_scene is not None and _is_task(task_or_scene) else None
    robot = robot or (task.robot if task is not None else None)
    if robot is None:
        raise ConfigurationError("a served skill manager belongs to a robot: give --robot (e.g. --robot :robot)")
    subsystem = subsystem or (task.subsystem if task is not None else "robot")
    if lease_ms < 100:
        raise ConfigurationError(f"--lease must be at least 100 ms, got {lease_ms}")
    address = world_address(wm_url, task_or_scene)
    pm = pm if pm is not None else plugin_manager()
    wm = RemoteWorldModel.connect(address, timeout=timeout, zenoh_config=zenoh_config)
    simulation: Simulation | None = None
    try:
        for reasoner in reasoners(pm):
            wm.add_reasoner(reasoner)
        robot_iri = wm.iri(robot)
        if not wm.exists(robot_iri):
            raise ConfigurationError(f"--robot {robot}: no such element in the world '{address.world}'")
        robot_key(robot_iri)
        simulation = open_devices(wm, task, sim_url, pm, seed, robot_iri, timeout)
        clock: Clock = simulation.clock if simulation is not None else WallClock()
        primitives = None
        if simulation is not None:
            primitives = PrimitiveManager(simulation.devices)
            primitives.load_plugins(pm)
        hz = rate if rate is not None else (task.rate if task is not None else 50.0)
        manager = _loaded_manager(wm, subsystem, robot_iri, clock, hz, primitives, pm)
        offered = _offered(manager, offer) if offer is not None else None
        config = client_config(address, extra=zenoh_config)
        config.insert_json5("transport/link/tx/lease", str(int(lease_ms)))
        session = open_session(config, f"the world '{address.world}' at {address.endpoint}")
        recorder = manager_trace(manager, trace, simulation) if trace is not None else None
        server = SkillServer(manager, session, address.world, offer=offered)  # wraps the manager's recorder
        return ServedManager(manager, wm, server, simulation, sim_url, recorder)
    except BaseException:
        if simulation is not None:
            simulation.close()
        wm.close()
        raise


#: how many times a manager registers its skills again when another process changed its robot at once
REGISTER_RETRIES = 5


def _loaded_manager(
    wm: RemoteWorldModel, subsystem: str, robot: str, clock: Clock, hz: float, primitives: Any, pm: Any
) -> SkillManager:
    """The manager with every plugin skill, registered under its robot. The robot's other managers
    (arm and base, started together) register theirs at the same time: a registration the server refused
    for that (a conflict on the robot) is made again on the fresher replica."""
    for attempt in range(REGISTER_RETRIES + 1):
        manager = SkillManager(wm, subsystem, robot=robot, clock=clock, rate_hz=hz, primitives=primitives)
        try:
            manager.load_plugins(pm)
            return manager
        except ConflictError:
            if attempt == REGISTER_RETRIES:
                raise
            wm.sync()
            time.sleep(0.05 * (attempt + 1))
    raise AssertionError("unreachable")


def manager_trace(manager: SkillManager, path: str | os.PathLike[str], simulation: Simulation | None) -> TraceRecorder:
    """Record every skill ``manager`` runs to ``path``: a trace as a task's (``skill_start`` and ``skill_end``
    of each skill, compound ones' children below them, the world-model changes made while one runs), on the
    manager's clock, with a ``task_start`` naming the manager. Changes other processes make while one of its
    skills runs are that skill's too (as in a task's trace of a dispatched step)."""
    recorder = TraceRecorder(manager.wm, manager.clock)
    robot = manager.wm.ns.compact(manager.robot or "")
    header = {
        "task": f"skill manager {robot}/{manager.subsystem}",
        "robot": manager.robot,
        "subsystem": manager.subsystem,
        "clock": "simulated" if manager.clock.simulated else "wall",
        "rate": 1.0 / manager.period,
        "skill_managers": [manager.subsystem],
        "simulation": simulation.info() if simulation is not None else None,
        "params": {},
    }
    recorder.open(Path(path), header)
    manager.recorder = recorder
    return recorder


def _offered(manager: SkillManager, names: list[str]) -> list[str]:
    """The IRIs of the skills ``names`` (prefixed names or IRIs) among the manager's; an unknown one is named."""
    if not names:
        raise ConfigurationError("--offer: name at least one skill (e.g. --offer ks:FetchPart)")
    found = []
    for name in names:
        entry = manager.lookup(name)
        if entry is None:
            raise ConfigurationError(
                f"--offer {name}: the skill manager '{manager.subsystem}' has no such skill "
                f"(it has: {', '.join(manager.names()) or 'none'})"
            )
        found.append(entry.description.iri)
    return found


def serve_skills(
    served: ServedManager, *, say: Callable[[str], None] = print, stop: threading.Event | None = None
) -> None:
    """Serve until ``stop`` is set, SIGTERM or Ctrl-C; then close everything (running calls preempted)."""
    stop = stop if stop is not None else threading.Event()
    restore = stop_on_sigterm(stop)
    manager = served.manager
    try:
        served.server.start()
        names = served.server.offered_names()
        robot = manager.wm.ns.compact(manager.robot or "")
        devices = "no devices"
        if served.simulation is not None:
            devices = f"the devices served at {served.sim_url}" if served.sim_url else "simulated devices"
        say(
            f"serving skills of {robot}/{manager.subsystem} on world '{served.server.keys.world}' "
            f"({len(names)} skills, {devices}): {', '.join(names) or 'none'}"
        )
        while not stop.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        restore()
        served.close()


__all__ = [
    "DEFAULT_LEASE_MS",
    "ServedManager",
    "manager_trace",
    "open_devices",
    "open_served_manager",
    "serve_skills",
    "world_address",
]
