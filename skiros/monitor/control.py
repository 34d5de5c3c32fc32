"""What a page may do: start a task file or a single skill, pause, resume, preempt, answer the
operator, open a trace and seek in it; and the element details it asks for.

A :class:`Controller` holds the monitor's one task manager (a task file loaded by ``skiros
monitor TASK``, by ``start_task``, or handed over by ``skiros run --monitor``), runs tasks in a
worker thread (one at a time) under its :class:`~skiros.task.RunControl`, and the replay of
an opened trace. :meth:`Controller.handle` answers one checked request
(:mod:`skiros.monitor.messages`) with a reply message; a request that cannot be done now
(a run is going, no task is loaded, a bad parameter) raises :class:`ControlError`, which the
server sends back as an ``error`` message.
"""

from __future__ import annotations

import dataclasses
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from skiros.core.errors import SkirosError
from skiros.monitor.hub import MonitorHub
from skiros.monitor.images import ImageStore
from skiros.monitor.live_run import LiveRun
from skiros.monitor.messages import Request
from skiros.monitor.replay import TraceReplay
from skiros.monitor.run_state import RunState
from skiros.monitor.world_view import Vocabulary, WorldView
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.skill.manager import SkillManager
from skiros.skill.tree_spec import skill as skill_node
from skiros.task import RunControl, Task, TaskManager, read_trace
from skiros.task.trace import jsonable
from skiros.task.tree_structure import describe_tree
from skiros.world import Ontology, OntologyCatalog, WorldModel
from skiros.world.scene_io import scene_path

if TYPE_CHECKING:  # zenoh loads only for a monitor that connects to a robot of another process
    from skiros.monitor.remote_robot import RemoteRobot


class ControlError(SkirosError, ValueError):
    """A request that cannot be done (now)."""


def scene_view(header: dict[str, Any], pm: Any = None) -> WorldView:
    """The world a trace started from: its scene loaded with the plugins' ontologies, or, when
    the scene cannot be found, an empty world with the plugins' vocabulary."""
    pm = pm if pm is not None else plugin_manager()
    catalog = OntologyCatalog(ontology_dirs(pm))
    scene = header.get("scene")
    if scene:
        try:
            wm = WorldModel.from_scene(str(scene_path(str(scene))), ontologies=ontology_files(pm), catalog=catalog)
            robot = wm.iri(header["robot"]) if header.get("robot") else None
            for subsystem in header.get("skill_managers") or ["robot"]:  # as the run loaded them: skill elements
                SkillManager(wm, subsystem, robot=robot).load_plugins(pm)
            return WorldView.of_world(wm)
        except (SkirosError, OSError, KeyError):
            pass
    wm = WorldModel(Ontology.load(ontology_files(pm), catalog=catalog))
    return WorldView(Vocabulary.of_world(wm), [])


def load_replay(path: str | Path, pm: Any = None) -> TraceReplay:
    """A trace file indexed for replay (``TraceError`` names the line of a bad one)."""
    events = read_trace(path)
    return TraceReplay(events, scene_view(events[0], pm), name=Path(path).name)


class Controller:
    """The monitor's task manager, runs, replay and their requests (see the module docstring)."""

    def __init__(self, hub: MonitorHub, images: ImageStore, *, pm: Any = None, pace: float | None = None) -> None:
        self.hub, self.images, self.pm, self.pace = hub, images, pm, pace
        self.control = RunControl()
        self.tm: TaskManager | None = None
        self.task: Task | None = None
        self.live: LiveRun | None = None
        self.replay: TraceReplay | None = None
        self._worker: threading.Thread | None = None
        self._lock = threading.Lock()
        self.closed_by_owner = False
        #: the robot of another process this monitor follows (``skiros monitor --connect``), if any
        self.remote: RemoteRobot | None = None

    # -- what is loaded ---------------------------------------------------------------------
    @property
    def running(self) -> bool:
        return self._worker is not None and self._worker.is_alive()

    def attach(self, tm: TaskManager, task: Task | None = None) -> LiveRun:
        """Show ``tm``'s runs (``skiros run --monitor`` runs it itself; ``on_event``/``on_tick``
        of the returned :class:`~skiros.monitor.live_run.LiveRun` go to its run). The controller's RunControl is set on it."""
        if self.live is not None:
            self.live.close()
        self.replay = None
        self.hub.post({"event": "replace", "state": RunState(world_from_trace=False)})
        tm.control = self.control
        self.tm, self.task = tm, task
        self.live = LiveRun(self.hub, tm, self.images, pace=self.pace)
        if task is not None:
            self.hub.post(
                {"event": "run", "status": "ready", "task": task.name, "message": "loaded: start it from the page"}
            )
        return self.live

    def follow_remote(self, robot: RemoteRobot) -> None:
        """Show a robot of another process (its world, its announced runs); the page's pause,
        resume, preempt and answers go to its run, and tasks start where they run, not here."""
        self.remote = robot

    def load_task(self, path: str | Path) -> Task:
        """Load a task file (its scene, simulation and skills) as the monitor's task manager."""
        if self.running:
            raise ControlError("a task is running: preempt it first")
        if self.tm is not None and self.closed_by_owner is False:
            self.tm.close()
        tm, task = TaskManager.from_task_file(path, pm=self.pm)
        built = tm.build(task) if task.tree is not None else None  # every check before the page may start it
        self.attach(tm, task)
        if built is not None:  # the page shows the tree before it runs (a goal's tree comes with its plan)
            nodes, _ = describe_tree(built.root, tm.wm.ns.compact, lambda v: jsonable(v, tm.wm.ns.compact))
            self.hub.post({"event": "tree", "nodes": nodes})
        return task

    def open_replay(self, replay: TraceReplay) -> None:
        if self.running:
            raise ControlError("a task is running: a trace can be opened when it has ended")
        if self.live is not None:
            self.live.close()
            self.live = None
        self.replay = replay
        self.hub.post({"event": "replace", "state": replay.state_after(len(replay.events))})

    # -- running ------------------------------------------------------------------------------
    def start(self, task: Task) -> None:
        """Run ``task`` on the loaded task manager in the worker thread."""
        tm, live = self.tm, self.live
        if tm is None or live is None:
            raise ControlError("no task is loaded: start a task file first")
        with self._lock:
            if self.running:
                raise ControlError("a task is running: preempt it or wait for its end")
            self.control.resume()
            self.control.take_preempt()
            self._worker = threading.Thread(target=self._run, args=(tm, live, task), name="monitor-run", daemon=True)
            self._worker.start()

    def _run(self, tm: TaskManager, live: LiveRun, task: Task) -> None:
        try:
            tm.run(task, on_event=live.on_event, on_tick=live.on_tick)
        except (SkirosError, OSError, ValueError) as exc:  # a tree the world no longer allows
            self.hub.post({"event": "run", "status": "error", "message": str(exc)})
        except Exception as exc:  # the run crashed: its trace says so; the monitor goes on
            self.hub.post({"event": "run", "status": "error", "message": f"{type(exc).__name__}: {exc}"})

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the worker's run to end; True if it has."""
        worker = self._worker
        if worker is not None:
            worker.join(timeout)
        return not self.running

    def skill_task(self, name: str, params: dict[str, Any]) -> Task:
        """A one-step task of the loaded task's settings (scene, robot, clock, simulation)."""
        base = self.task or Task("skill")
        return dataclasses.replace(
            base, name=f"skill {name}", tree=skill_node(name, **params), params={}, goal=None, plan=None
        )

    def skills(self) -> list[dict[str, Any]]:
        """The loaded skills with their parameters, for the page's start-a-skill form."""
        if self.tm is None:
            return []
        c = self.tm.wm.ns.compact
        seen: dict[str, dict[str, Any]] = {}
        for entry in self.tm.skills():
            d = entry.description
            seen.setdefault(
                c(d.iri),
                {
                    "skill": c(d.iri),
                    "label": d.label,
                    "comment": d.comment,
                    "parameters": [
                        {"name": p.name, "type": c(p.type), "usage": p.usage.value, "default": p.default}
                        for p in d.parameters.values()
                    ],
                },
            )
        return sorted(seen.values(), key=lambda s: s["skill"])

    # -- requests -----------------------------------------------------------------------------
    def handle(self, request: Request) -> dict[str, Any]:
        """Do a checked request; the reply message (``ControlError`` when it cannot be done)."""
        kind, f = request.type, request.fields
        reply: dict[str, Any] = {"type": "reply", "to": kind, "request": request.request}
        if self.remote is not None:
            return self._handle_remote(self.remote, kind, f, reply)
        if kind == "pause":
            self._need_run()
            self.control.pause()
            self.hub.post({"event": "run", "paused": True, "status": "paused"})
        elif kind == "resume":
            self._need_run()
            self.control.resume()
            self.hub.post({"event": "run", "paused": False, "status": "running"})
        elif kind == "preempt":
            self._need_run()
            self.control.preempt("preempted from the monitor")
            for operator in self.live.operators if self.live else ():
                operator.cancel_all()
        elif kind == "answer":
            if self.live is None:
                raise ControlError("no run: there is no operator to answer for")
            try:
                self.live.answer(f["prompt"], f["answer"])
            except ValueError as exc:
                raise ControlError(str(exc)) from None
        elif kind == "start":
            if self.task is None:
                raise ControlError("no task is loaded: start a task file")
            self.start(self.task)
            reply["task"] = self.task.name
        elif kind == "start_task":
            try:
                task = self.load_task(f["file"])
            except (SkirosError, OSError) as exc:
                raise ControlError(f"cannot start {f['file']}: {exc}") from None
            self.start(task)
            reply["task"] = task.name
        elif kind == "start_skill":
            if self.tm is None:
                raise ControlError("no task is loaded: a skill runs in a task's world (start a task file first)")
            task = self.skill_task(f["skill"], dict(f.get("params") or {}))
            try:
                self.tm.build(task)  # unknown skill, parameters, element values: said before anything runs
            except (SkirosError, KeyError) as exc:
                raise ControlError(f"cannot run {f['skill']}: {exc}") from None
            self.start(task)
        elif kind == "skills":
            reply["skills"] = self.skills()
        elif kind == "seek":
            if self.replay is None:
                raise ControlError("no trace is open: seek works in a replay")
            state = (
                self.replay.state_after(f["events"]) if "events" in f else self.replay.state_at(float(f.get("t", 0.0)))
            )
            self.hub.post({"event": "replace", "state": state})
            reply["replay"] = state.run["replay"]
        else:
            raise ControlError(f"{kind} is not a control request")
        return reply

    def _handle_remote(self, robot: RemoteRobot, kind: str, f: dict[str, Any], reply: dict[str, Any]) -> dict[str, Any]:
        if kind == "skills":
            reply["skills"] = []
            return reply
        if kind not in ("pause", "resume", "preempt", "answer"):
            raise ControlError(
                f"{kind}: this monitor follows a robot of another process; its tasks start where they run "
                "(skiros run TASK --wm URL)"
            )
        request = {"type": kind, **({"prompt": f["prompt"], "answer": f["answer"]} if kind == "answer" else {})}
        try:
            robot.control(request)
        except (SkirosError, ValueError) as exc:
            raise ControlError(f"{kind}: {exc}") from None
        return reply

    def _need_run(self) -> None:
        if not self.running:
            raise ControlError("no task is running")

    def close(self) -> None:
        if self.remote is not None:
            self.remote.close()
            self.remote = None
        if self.running:
            self.control.preempt("the monitor stopped")
            self.wait(10.0)
        if self.live is not None:
            self.live.close()
            self.live = None
        if self.tm is not None and not self.closed_by_owner:
            self.tm.close()
