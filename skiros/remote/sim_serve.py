"""``skiros sim serve``: build a task's (or a scene's) simulation and serve its devices until stopped.

The simulation is built as ``skiros run`` builds it — by the backend the task's ``simulation:``
section names, among the plugins' simulators (``skiros_simulators`` hook), seeded by the section's
``seed``, else ``--seed``, else 0 — and served by a :class:`~skiros.remote.device_server.DeviceServer`
under ``skiros/<world>/sim/…``. A scene file is simulated with the default backend and options.

The simulation owns the ground truth of what only it knows (a pallet load, the physics) and writes
nothing to the world model: the world it is built from is read-only here. With ``--wm`` it is a
replica of the served world, followed as the task changes it (so the twin gains the bodies the task
adds, as in one process); without, it is this process's own copy of the scene.

The command line declares the options (:mod:`skiros.cli.sim`); this module does the work, so tests,
benchmarks and launch files can serve a simulation from their own process too.
"""

from __future__ import annotations

import dataclasses
import os
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from skiros.device.manager import DeviceManager
from skiros.device.prompt_operator import PromptOperator
from skiros.device.simulation import Simulation
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.remote.device_proxies import robot_name
from skiros.remote.device_server import DeviceServer, DeviceServerLimits
from skiros.remote.errors import AccessDeniedError, ConfigurationError
from skiros.remote.keys import SimKeys, WorldAddress, check_world_name
from skiros.remote.replica import RemoteWorldModel
from skiros.remote.serve import default_world_name, refuse_second, stop_on_sigterm, warn_if_exposed
from skiros.remote.session import open_session, server_config
from skiros.task.simulators import build_simulation, offered_simulators
from skiros.task.task_file import Task, load_task
from skiros.world.ontology import OntologyCatalog
from skiros.world.scene_io import scene_path
from skiros.world.world_model import WorldModel

#: where a device server listens unless told otherwise (a world-model server's default is 7447)
DEFAULT_SIM_LISTEN = "tcp/127.0.0.1:7448"
TASK_SUFFIXES = (".yaml", ".yml")


@dataclass
class ServedSimulation:
    """A simulation built for serving: the simulation, its world, the robot it simulates and where it came from."""

    simulation: Simulation
    wm: WorldModel
    robot: str
    world: str
    source: dict[str, Any] = field(default_factory=dict)

    def robots(self) -> dict[str, DeviceManager]:
        """The devices served per robot: the simulation's own split if it simulates several robots (a
        ``robot_devices()`` method: robot name → its devices), else all of them under :attr:`robot`."""
        split = getattr(self.simulation, "robot_devices", None)
        return dict(split()) if callable(split) else {self.robot: self.simulation.devices}

    def close(self) -> None:
        self.simulation.close()
        self.wm.close()


def open_simulation(
    task_or_scene: str | os.PathLike[str],
    *,
    seed: int | None = None,
    wm_url: str | None = None,
    world: str | None = None,
    timeout: float = 5.0,
    pm: Any = None,
) -> ServedSimulation:
    """Build the simulation a task file's ``simulation:`` section asks for (or a scene's, with the defaults).

    ``wm_url``: build it from the world served there (a replica this simulation follows), not from the
    scene file. ``world``: the name it is served under (default: ``wm_url``'s world, else the scene's name).
    """
    pm = pm if pm is not None else plugin_manager()
    path = Path(task_or_scene)
    if path.suffix.lower() in TASK_SUFFIXES:
        task = load_task(path)
        if task.simulation is None:
            task = dataclasses.replace(task, simulation={})
    else:
        scene = scene_path(str(task_or_scene))
        task = Task(scene.stem, scene=scene, simulation={})
    assert task.scene is not None and task.simulation is not None
    if wm_url is not None:
        wm: WorldModel = RemoteWorldModel.connect(wm_url, timeout=timeout)
        name = world or WorldAddress.parse(wm_url).world
    else:
        wm = WorldModel.from_scene(
            str(task.scene), ontologies=ontology_files(pm), catalog=OntologyCatalog(ontology_dirs(pm))
        )
        name = world or default_world_name(str(task.scene))
    check_world_name(name)
    try:
        robot = robot_name(wm, task)
        options = dict(task.simulation)
        sim_seed = options.get("seed", seed if seed is not None else 0)
        _refuse_writes(wm)
        simulation = build_simulation(wm, task, offered_simulators(pm), seed)
    except BaseException:
        wm.close()
        raise
    source = {
        "scene": str(task.scene),
        "scene_name": Path(task.scene).name,
        "task": str(task.path) if task.path else None,
        "options": options,
        "seed": sim_seed,
        "world_model": wm_url,
    }
    served = ServedSimulation(simulation, wm, robot, name, source)
    if any(isinstance(simulation.devices.get(d), PromptOperator) for d in simulation.devices.names()):
        served.close()
        raise ConfigurationError(
            "the simulation's operator answers on the monitor of the process that runs the task (operator: web), "
            "which a served simulation is not: use operator: auto or console"
        )
    return served


def _refuse_writes(wm: WorldModel) -> None:
    """Make every transaction on ``wm`` an error naming why (the simulation reads the world, never writes it)."""

    def refused(*args: Any, **kwargs: Any) -> Any:
        raise AccessDeniedError(
            "the served simulation writes nothing to the world model: what it knows (a pallet load, the "
            "physics) the task learns through its devices and skills"
        )

    wm.transaction = refused  # type: ignore[method-assign]


def serve_simulation(
    served: ServedSimulation,
    *,
    listen: Sequence[str] = (DEFAULT_SIM_LISTEN,),
    connect: Sequence[str] = (),
    auth: str | os.PathLike[str] | None = None,
    read_only: Sequence[str] = (),
    limits: DeviceServerLimits | None = None,
    zenoh_config: str | os.PathLike[str] | None = None,
    say: Callable[[str], None] = print,
    stop: threading.Event | None = None,
    ready: Callable[[DeviceServer], None] | None = None,
) -> DeviceServer:
    """Serve ``served`` until ``stop`` is set, SIGTERM or Ctrl-C; then close it. Returns the (closed) server.

    ``say`` gets the readiness line (``serving the simulation of world …``) once it answers, warnings, and a
    summary when it stops — simulated time and wall time apart. ``ready`` is called with the server once it serves.
    """
    keys = SimKeys(served.world)
    listen = list(listen) or [DEFAULT_SIM_LISTEN]
    try:
        config = server_config(keys, listen=listen, connect=connect, auth=auth, read_only=read_only, extra=zenoh_config)
        session = open_session(config, f"the simulation of world '{served.world}' on {', '.join(listen)}")
    except BaseException:
        served.close()
        raise
    server = DeviceServer(
        served.simulation,
        served.robots(),
        session,
        served.world,
        source=served.source,
        world_model=served.wm,
        limits=limits,
    )
    stop = stop if stop is not None else threading.Event()
    restore = stop_on_sigterm(stop)
    start_time, wall0 = served.simulation.clock.now(), time.perf_counter()
    try:
        refuse_second(session, keys.alive, f"the simulation of world '{served.world}'")
        warn_if_exposed(listen, auth, say, "drive the robot")
        server.start()
        robots = "; ".join(f"robot '{r}': {_devices_text(d)}" for r, d in served.robots().items())
        say(f"serving the simulation of world '{served.world}' ({robots}; {_info_text(served)}) on {', '.join(listen)}")
        if ready is not None:
            ready(server)
        while not stop.wait(0.2):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        restore()
        server.close()
        session.close()
        simulated, wall = served.simulation.clock.now() - start_time, time.perf_counter() - wall0
        say(
            f"stopped: {simulated:.3f} s of simulated time in {server.advances} advances; "
            f"{wall:.3f} s wall, {server.busy_seconds:.3f} s of it serving {server.requests} requests "
            f"({_served_text(server)}; {server.bytes_sent / 1e6:.1f} MB of arrays sent)"
        )
        served.close()
    return server


def _served_text(server: DeviceServer) -> str:
    return ", ".join(f"{n} {op}" for op, n in server.served.most_common()) or "none"


def _devices_text(devices: DeviceManager) -> str:
    return ", ".join(f"{devices.get(n).kind} {n}" for n in devices.names()) or "no devices"


def _info_text(served: ServedSimulation) -> str:
    info = served.simulation.info()
    parts = [f"{k} {v}" for k, v in info.items() if isinstance(v, str | int | float) and not isinstance(v, bool)]
    origin = f"following {served.source['world_model']}" if served.source.get("world_model") else "its own scene copy"
    return ", ".join([*parts, origin])
