"""The task manager (sequence part): run a task's skill tree over the skills of all managers.

A :class:`TaskManager` holds a world model and one or more skill managers
(:class:`~skiros.skill.SkillManager`, one per subsystem, or proxies of skill managers in other
processes: anything of the :class:`~skiros.task.skill_managers.SkillManagerHandle` protocol, whose
skills then run over there, see :mod:`skiros.task.dispatched_step`). It merges their skills into one
lookup, builds a task's tree with one :class:`~skiros.skill.TreeBuilder` (every skill runs
with the context of the manager that offers it, on the task's clock), checks everything
before anything runs, ticks the tree until it ends, and writes a trace of the run.

Two managers offering the same skill (the common skills load into every manager) is fine
until a task uses that skill: then the task must say which manager runs it
(``managers: {common:Wait: arm}``), except inside a compound skill, whose children come from
its own manager when that one has them.

Goal-state tasks (``goal:``) and :meth:`TaskManager.achieve` plan a skill sequence over the
merged skills, run it, and re-plan on failures (:mod:`skiros.task.planning.executor`); each
step runs on the skill manager that offers its skill. A ``simulation:`` task runs on a plugin
simulator's clock and devices (:mod:`skiros.task.simulators`). The tree's building and
diagnosis are in :mod:`skiros.task.task_tree`, the reports in :mod:`skiros.task.run_report`.
"""

from __future__ import annotations

import datetime as dt
import random
import re
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from py_trees.common import Status as PtStatus

from skiros.core.clock import Clock, SimClock, WallClock
from skiros.device.manager import DeviceError
from skiros.device.simulation import Simulation
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager, reasoners
from skiros.primitive.feed import PrimitiveFeed
from skiros.primitive.manager import PrimitiveManager
from skiros.skill.behaviour import NullRecorder, Recorder, next_seq
from skiros.skill.builder import SkillEntry, TreeError
from skiros.skill.manager import SkillManager
from skiros.skill.result import FailureKind, SkillResult, Status
from skiros.skill.scope import Scope
from skiros.task.dispatched_step import running_steps
from skiros.task.run_control import RunControl
from skiros.task.run_report import TaskProgress, TaskReport
from skiros.task.simulators import build_simulation, offered_simulators
from skiros.task.skill_managers import SkillManagerHandle
from skiros.task.task_file import Task, load_task
from skiros.task.task_tree import BuiltTask, TaskTreeBuilder, diagnose
from skiros.task.trace import Listener, TraceRecorder
from skiros.task.yaml_document import TaskFileError
from skiros.world import OntologyCatalog, WorldModel
from skiros.world import namespaces as ns

if TYPE_CHECKING:  # the planning modules load unified-planning: imported where a goal is planned
    import pluggy

    from skiros.task.planning.executor import GoalHandle, Observer, PlanningOptions
    from skiros.task.planning.goal import Goal, GoalData
    from skiros.task.planning.pddl import PlanningProblem
    from skiros.task.planning.planner import PlanResult

DEFAULT_TRACE_DIR = Path("out") / "traces"


def make_clock(kind: str) -> Clock:
    """A fresh clock of a task's kind: ``simulated`` (starts at 0) or ``wall``."""
    if kind == "simulated":
        return SimClock()
    if kind == "wall":
        return WallClock()
    raise ValueError(f"unknown clock '{kind}' (use simulated or wall)")


def default_trace_path(task: Task, directory: Path = DEFAULT_TRACE_DIR) -> Path:
    """``out/traces/<task-name>-<timestamp>.jsonl`` (a new file: a suffix is added if taken)."""
    slug = re.sub(r"[^A-Za-z0-9]+", "-", task.name).strip("-").lower() or "task"
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    path = directory / f"{slug}-{stamp}.jsonl"
    n = 2
    while path.exists():
        path = directory / f"{slug}-{stamp}-{n}.jsonl"
        n += 1
    return path


class TaskManager:
    """Runs tasks over the skills of one or more skill managers (see the module docstring).

    ``seed`` and ``trace`` are the defaults of :meth:`run`: ``trace=None`` or ``True`` writes
    ``out/traces/<task>-<time>.jsonl``, a path writes there, ``False`` writes no file.
    ``clock``: the clock every run ticks on instead of a fresh one of the task's kind — a
    simulator's clock, whose time (and physics) carries over from run to run.
    ``simulation``: the simulated robot (a plugin simulator's
    :class:`~skiros.device.simulation.Simulation`) when the task file asked for one; the caller
    closes it (:meth:`close`).
    """

    #: the simulated robot of a ``simulation:`` task (its clock, devices, info), else None
    simulation: Simulation | None = None
    #: pause, resume and preempt requests the tick loop reads between ticks (None: none)
    control: RunControl | None = None

    def __init__(
        self,
        wm: WorldModel,
        managers: Iterable[SkillManagerHandle] = (),
        *,
        seed: int | None = None,
        trace: str | Path | bool | None = None,
        clock: Clock | None = None,
    ) -> None:
        self.wm = wm
        self.clock = clock
        self.managers: list[SkillManagerHandle] = []
        self.seed = seed
        self.trace: str | Path | bool = True if trace is None else trace
        for manager in managers:
            self.add_manager(manager)

    def add_manager(self, manager: SkillManagerHandle) -> None:
        """Add a skill manager (of this process, or a proxy of one in another)."""
        if manager.wm is not self.wm:
            raise ValueError(f"skill manager '{manager.subsystem}' works on another world model")
        if any(m.subsystem == manager.subsystem for m in self.managers):
            raise ValueError(f"two skill managers for the subsystem '{manager.subsystem}'")
        self.managers.append(manager)

    @classmethod
    def from_task_file(
        cls,
        path: str | Path,
        seed: int | None = None,
        trace: str | Path | bool | None = None,
        *,
        pm: pluggy.PluginManager | None = None,
        on_plugin_error: Callable[[str, Exception], None] | None = None,
        wm: WorldModel | None = None,
        managers: Callable[[WorldModel, str | None], Iterable[SkillManagerHandle]] | None = None,
        clock: Clock | None = None,
        simulator: Callable[[WorldModel, Task], Simulation] | None = None,
    ) -> tuple[TaskManager, Task]:
        """Parse a task file, load its scene with the plugins' ontologies, and one skill manager
        (the file's ``subsystem``, default ``robot``) with every plugin skill.

        The file is checked before anything is loaded; the tree is checked by :meth:`build`
        (which :meth:`run` calls first). ``pm`` is a plugin manager (default: the entry points).
        ``on_plugin_error(plugin, exception)``: a plugin whose skills are refused is left out and
        told there, instead of failing the task (a task that uses one of its skills then fails
        as an unknown skill, saying why the plugin was left out).
        ``wm``: a world to run on instead of loading the file's scene (e.g. a remote one).
        ``managers(wm, robot)``: the skill managers of the task's robot to use instead of loading
        the plugins' skills here (proxies of managers in other processes, which have their own
        devices: no simulation is built here); ``clock``: what every run then ticks on.
        ``simulator(wm, task)``: the simulation to run on instead of the one the file's
        ``simulation:`` section builds (e.g. one served by another process).
        """
        task = load_task(path)
        pm = pm if pm is not None else plugin_manager()
        if wm is None:
            wm = WorldModel.from_scene(
                str(task.scene), ontologies=ontology_files(pm), catalog=OntologyCatalog(ontology_dirs(pm))
            )
        for reasoner in reasoners(pm):
            wm.add_reasoner(reasoner)
        robot = _check_robot(wm, task)
        if managers is not None:
            if simulator is not None:
                raise TaskFileError("a task whose skills run on skill managers elsewhere has no simulation here")
            return cls(wm, managers(wm, robot), seed=seed, trace=trace, clock=clock), task
        if task.simulation is None and simulator is None:
            manager = SkillManager(wm, task.subsystem, robot=robot, clock=make_clock(task.clock), rate_hz=task.rate)
            manager.load_plugins(pm, on_plugin_error)
            return cls(wm, [manager], seed=seed, trace=trace), task
        sim = simulator(wm, task) if simulator is not None else build_simulation(wm, task, offered_simulators(pm), seed)
        given = (task.simulation or {}).get("seed", seed)  # a seed asked for: primitives search reproducibly
        try:
            primitives = PrimitiveManager(sim.devices, seed=None if given is None else int(given))
            primitives.load_plugins(pm)
            manager = SkillManager(
                wm, task.subsystem, robot=robot, clock=sim.clock, rate_hz=task.rate, primitives=primitives
            )
            manager.load_plugins(pm, on_plugin_error)
        except BaseException:
            sim.close()
            raise
        tm = cls(wm, [manager], seed=seed, trace=trace, clock=sim.clock)
        tm.simulation = sim
        return tm, task

    def _feeds(self) -> list[PrimitiveFeed]:
        """The primitive feeds of the skill managers (operator dialogs go into the trace)."""
        found: dict[int, PrimitiveFeed] = {}
        for manager in self.managers:
            feed = getattr(manager.ctx.primitives, "feed", None)
            if isinstance(feed, PrimitiveFeed):
                found.setdefault(id(feed), feed)
        return list(found.values())

    def simulation_info(self) -> dict[str, Any] | None:
        """What is simulated (the backend's :meth:`~skiros.device.simulation.Simulation.info`), for
        the trace; None without a simulation."""
        return self.simulation.info() if self.simulation is not None else None

    def close(self) -> None:
        """Release the simulation, if the task file built one."""
        if self.simulation is not None:
            self.simulation.close()
            self.simulation = None

    # -- skills -----------------------------------------------------------------------
    def skills(self) -> list[SkillEntry]:
        """Every loaded skill, per manager (a skill two managers offer appears twice)."""
        return [entry for manager in self.managers for entry in manager.skills()]

    def names(self) -> list[str]:
        return sorted({self.wm.ns.compact(e.description.iri) for e in self.skills()})

    def entries(self, name: str) -> list[SkillEntry]:
        """The skills of that name (IRI or prefixed), one per manager that offers it."""
        try:
            iri = self.wm.iri(name)
        except KeyError:
            return []
        return [e for e in self.skills() if e.description.iri == iri]

    def resolve(self, name: str, task: Task | None = None, prefer: str | None = None) -> SkillEntry | None:
        """The one skill ``name`` refers to: None if unknown; a :class:`~skiros.skill.builder.TreeError` if several
        managers offer it and neither the task's ``managers:`` nor ``prefer`` picks one."""
        found = self.entries(name)
        if len(found) <= 1:
            return found[0] if found else None
        chosen = _chosen_manager(self.wm, task, name) if task else None
        for pick in (chosen, prefer):
            for entry in found:
                if pick is not None and entry.manager == pick:
                    return entry
        offered = " and ".join(e.manager for e in found)
        raise TreeError(
            f"skill {name} is offered by the skill managers {offered}: say which one runs it in the task file "
            f"(managers: {{{name}: {found[0].manager}}})",
            None,
            "skill",
        )

    # -- building -----------------------------------------------------------------------
    def build(self, task: Task, *, recorder: Recorder | None = None, clock: Clock | None = None) -> BuiltTask:
        """Build and check a task's tree; raises (TreeError, TaskFileError) before anything runs.

        A goal-state task is planned from the current world first; its tree is the plan's."""
        if not self.managers:
            raise TaskFileError("the task manager has no skill managers: nothing can run", str(task.path or ""))
        if task.tree is None:
            task = self._planned(task)
        assert task.tree is not None  # a goal's tree is its plan
        self._check_managers(task)
        clock = clock or make_clock(task.clock)
        scope = Scope(dict(task.params), name="task")
        builder = TaskTreeBuilder(
            self.wm, self.managers, self.resolve, self.names, task, clock, recorder or NullRecorder()
        )
        root = builder.build(task.tree, scope)
        return BuiltTask(task, root, scope, clock, 1.0 / task.rate)

    def validate(self, task: Task) -> BuiltTask:
        """Check a task fully (schema, skills, parameters, remaps, types against the world)
        without running it."""
        return self.build(task)

    def _check_managers(self, task: Task) -> None:
        subsystems = [m.subsystem for m in self.managers]
        for skill_name, subsystem in task.managers.items():
            line, where = task.locate(f"managers.{skill_name}")
            if not self.entries(skill_name):
                raise TaskFileError(f"{where}: no skill '{skill_name}' is loaded", _path(task), line, where)
            if subsystem not in subsystems:
                raise TaskFileError(
                    f"{where}: no skill manager '{subsystem}' (managers: {', '.join(subsystems)})",
                    _path(task),
                    line,
                    where,
                )
            if not any(e.manager == subsystem for e in self.entries(skill_name)):
                raise TaskFileError(
                    f"{where}: the skill manager '{subsystem}' does not offer {skill_name}", _path(task), line, where
                )

    # -- goals ----------------------------------------------------------------------------
    def plan(
        self, task_or_goal: Task | Goal | GoalData, options: PlanningOptions | None = None
    ) -> tuple[PlanningProblem, PlanResult]:
        """Plan for a goal-state task (or a goal) from the current world without running anything:
        the planning problem (``.write_pddl(dir)`` exports it) and the validated plan."""
        from skiros.task.planning.executor import PlanningOptions, as_goal, plan_goal

        task = task_or_goal if isinstance(task_or_goal, Task) else None
        if not isinstance(task_or_goal, Task):
            goal = as_goal(task_or_goal)
        elif task_or_goal.goal is None:
            raise TaskFileError("the task has no goal: to plan for", _path(task_or_goal))
        else:
            goal = task_or_goal.goal
        _resolved, problem, result = plan_goal(self, goal, options or PlanningOptions.of(task), task)
        return problem, result

    def achieve(
        self,
        goal: Goal | GoalData,
        *,
        task: Task | None = None,
        options: PlanningOptions | None = None,
        observe: Observer | None = None,
        trace: str | Path | bool | None = None,
        **run_options: Any,
    ) -> GoalHandle:
        """Reach a goal state: plan, run, re-plan on failures (at most ``options.max_replans``
        times). ``goal``: a :class:`~skiros.task.planning.goal.Goal` or ``goal:`` data
        (``{"some": {"a": "kit:Alternator"}, "all": [...]}``). Returns the handle with the
        status, the plan and the result (what failed and why when it was not reached). A goal
        that names unknown things raises :class:`~skiros.task.planning.goal.GoalError`."""
        from skiros.task.planning.executor import achieve

        trace = self.trace if trace is None else trace
        if trace is True:  # one file for the whole run: every attempt goes into it
            trace = default_trace_path(task or Task("goal"))
        return achieve(self, goal, task=task, options=options, observe=observe, trace=trace, **run_options)

    def _planned(self, task: Task) -> Task:
        from skiros.task.planning.executor import plan_task
        from skiros.task.planning.planner import PlanStatus

        problem, result = self.plan(task)
        if result.status is not PlanStatus.SOLVED:
            line, where = task.locate("goal")
            why = ""
            if result.status is PlanStatus.UNSOLVABLE and task.goal is not None:
                from skiros.task.planning.diagnosis import explain_unreachable
                from skiros.task.planning.goal import resolve_goal

                why = f": {explain_unreachable(resolve_goal(task.goal, self.wm), problem.skills, self.wm)}"
            raise TaskFileError(f"goal: no plan ({result.message}){why}", _path(task), line, where)
        return plan_task(task, result.steps, self.wm)

    def _run_goal(self, task: Task, **options: Any) -> TaskReport:
        """A goal-state task's run: :meth:`achieve`, summed up as one report."""
        from skiros.task.planning.executor import GoalStatus

        if task.goal is None:
            raise TaskFileError("the task has neither a tree nor a goal: nothing to run", _path(task))
        wall0 = time.perf_counter()
        handle = self.achieve(task.goal, task=task, **options)
        reports = handle.reports
        counts: dict[str, int] = {}
        for report in reports:
            for key, n in report.skills.items():
                counts[key] = counts.get(key, 0) + n
        result = handle.result
        failure = None
        if handle.status is not GoalStatus.REACHED and result is not None:
            last = result.failures[-1] if result.failures else None
            kind = last.kind if last is not None and last.kind is not None else FailureKind.EXECUTION
            failure = SkillResult(f"goal of {task.name}", Status.FAILURE, kind, result.message)
        return TaskReport(
            task.name,
            Status.SUCCESS if handle.ok else Status.FAILURE,
            failure,
            sum(r.ticks for r in reports),
            sum(r.sim_seconds for r in reports),
            time.perf_counter() - wall0,
            handle.trace,
            options.get("seed", self.seed),
            reports[-1].params if reports else {},
            counts,
            handle,
        )

    # -- running ------------------------------------------------------------------------
    def _trace_header(
        self, task: Task, seed: int | None, params: dict[str, Any], clock: Clock | None = None
    ) -> dict[str, Any]:
        """The fields of a run's ``task_start`` (see ``docs/tasks.md``); ``clock``: what the run
        ticks on (a wall clock of managers elsewhere says so)."""
        return {
            "task": task.name,
            "file": _display(task.path),
            "scene": _display(task.scene),
            "robot": task.robot,
            "seed": seed,
            "clock": task.clock if clock is None or clock.simulated else "wall",
            "rate": task.rate,
            "skill_managers": [m.subsystem for m in self.managers],
            "simulation": self.simulation_info(),
            "params": params,
            **({"plan": task.plan} if task.plan is not None else {}),
        }

    def record(
        self,
        task: Task,
        failure: SkillResult | None,
        *,
        seed: int | None = None,
        trace: str | Path | bool | None = None,
        on_event: Listener | None = None,
        append_trace: bool = False,
    ) -> Path | None:
        """Write the trace of a task that ran nothing — a goal's attempt that found no plan
        (``failure``) or found the goal already holding (None) — as a ``task_start`` and a
        ``task_end``, to the trace file and to ``on_event``; returns the file (None: no file)."""
        seed = self.seed if seed is None else seed
        trace = self.trace if trace is None else trace
        path = default_trace_path(task) if trace is True else (Path(trace) if trace else None)
        recorder = TraceRecorder(self.wm, self.clock or make_clock(task.clock), on_event)
        _open_trace(recorder, path, self._trace_header(task, seed, dict(task.params)), append_trace)
        recorder.close(Status.FAILURE if failure is not None else Status.SUCCESS, failure, 0, {"params": task.params})
        return path

    def run(
        self,
        task: Task,
        *,
        seed: int | None = None,
        trace: str | Path | bool | None = None,
        on_tick: Callable[[TaskProgress], None] | None = None,
        on_event: Listener | None = None,
        max_ticks: int | None = None,
        timeout: float | None = None,
        append_trace: bool = False,
    ) -> TaskReport:
        """Build (checking everything), then tick the task's tree on its clock until it ends.

        ``seed`` (default: the manager's) seeds Python's ``random`` and numpy's global RNG
        and is written to the trace. ``trace`` overrides the manager's default. ``on_tick``
        is called after every tick, ``on_event`` with every trace event. ``max_ticks`` and
        ``timeout`` (seconds of the task's clock) stop the tree: the run fails as PREEMPTED.
        Ctrl-C stops it the same way, and so does a preempt of :attr:`control` (which also
        pauses and resumes the loop). A bad task raises before anything runs or is written.
        A goal-state task runs :meth:`achieve` (plan, run, re-plan) and is summed up as one
        report whose ``goal`` is the request's handle, and its one trace holds every attempt.
        ``append_trace`` adds this run to the end of the trace file (a goal's next attempt).
        """
        if task.tree is None:
            return self._run_goal(
                task, seed=seed, trace=trace, on_tick=on_tick, on_event=on_event, max_ticks=max_ticks, timeout=timeout
            )
        seed = self.seed if seed is None else seed
        trace = self.trace if trace is None else trace
        clock = self.clock or make_clock(task.clock)
        recorder = TraceRecorder(self.wm, clock, on_event)
        if seed is not None:  # before building: compound skills may draw while they expand
            random.seed(seed)
            np.random.seed(seed)
        built = self.build(task, recorder=recorder, clock=clock)
        path = default_trace_path(task) if trace is True else (Path(trace) if trace else None)
        params = {k: built.scope.values.get(k) for k in task.params}
        _open_trace(recorder, path, self._trace_header(task, seed, params, clock), append_trace)
        recorder.record_tree(built.root)
        feeds = [f.subscribe(recorder.observed) for f in self._feeds()]
        progress = TaskProgress(built, recorder)
        root, start, wall0, since = built.root, clock.now(), time.perf_counter(), next_seq()
        status, failure, ticks = Status.RUNNING, None, 0
        control = self.control
        try:
            while True:
                if control is not None:
                    if control.paused:  # skills of other processes pause over there too
                        elsewhere = running_steps(root)
                        for step in elsewhere:
                            step.pause()
                        control.wait_while_paused()
                        for step in elsewhere:
                            step.resume()
                    reason = control.take_preempt()
                    if reason is not None:
                        root.stop(PtStatus.INVALID)
                        status, failure = Status.FAILURE, _failed(task, reason, FailureKind.PREEMPTED)
                        break
                began = clock.now()
                recorder.tick = ticks
                root.tick_once()
                ticks += 1
                progress.ticks = ticks
                recorder.record_statuses()
                if root.status == PtStatus.SUCCESS:
                    status = Status.SUCCESS
                    break
                if root.status == PtStatus.FAILURE:
                    status, failure = Status.FAILURE, diagnose(root, since) or _failed(task, "the tree failed")
                    break
                stop = None
                if max_ticks is not None and ticks >= max_ticks:
                    stop = f"stopped after {ticks} ticks (max_ticks)"
                elif timeout is not None and clock.now() - start >= timeout:
                    stop = f"stopped after {timeout:g} s (timeout)"
                if stop:
                    root.stop(PtStatus.INVALID)
                    status, failure = Status.FAILURE, _failed(task, stop, FailureKind.PREEMPTED)
                    break
                # a simulated clock moves a whole period per tick; a wall clock waits out the rest of it
                try:
                    clock.wait(built.period if clock.simulated else built.period - (clock.now() - began))
                except DeviceError as exc:  # a simulation in another process that went away or hangs
                    root.stop(PtStatus.INVALID)
                    status, failure = Status.FAILURE, _failed(task, f"the clock stopped: {exc}")
                    break
                if on_tick is not None:
                    on_tick(progress)
        except KeyboardInterrupt:
            root.stop(PtStatus.INVALID)
            status, failure = Status.FAILURE, _failed(task, "interrupted (Ctrl-C)", FailureKind.PREEMPTED)
        except BaseException as exc:
            recorder.close(Status.FAILURE, _failed(task, f"the run crashed: {type(exc).__name__}: {exc}"), ticks)
            raise
        finally:
            for subscription in feeds:
                subscription.cancel()
        recorder.record_statuses()
        sim_seconds, wall_seconds = clock.now() - start, time.perf_counter() - wall0
        snapshot = built.scope.snapshot()
        params = {k: snapshot[k] for k in task.params if k in snapshot} | snapshot
        recorder.close(status, failure, ticks, {"params": params})
        return TaskReport(
            task.name,
            status,
            failure,
            ticks,
            sim_seconds,
            wall_seconds,
            path,
            seed,
            params,
            dict(recorder.counts),
        )


def _open_trace(recorder: TraceRecorder, path: Path | None, header: dict[str, Any], append: bool) -> None:
    """Open the trace file (a TaskFileError naming it when the system refuses)."""
    try:
        recorder.open(path, header, append=append)
    except OSError as exc:
        where = f": {exc.filename}" if exc.filename and str(exc.filename) != str(path) else ""
        raise TaskFileError(f"cannot write the trace: {exc.strerror or exc}{where}", str(path)) from None


def _failed(task: Task, message: str, kind: FailureKind = FailureKind.EXECUTION) -> SkillResult:
    return SkillResult(f"task {task.name}", Status.FAILURE, kind, message)


def _display(path: Path | None) -> str | None:
    """A path relative to the working directory when below it (traces stay short and portable)."""
    if path is None:
        return None
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _path(task: Task) -> str | None:
    return str(task.path) if task.path else None


def _element(wm: WorldModel, value: Any) -> str | None:
    if not isinstance(value, str):
        return None
    try:
        iri = wm.iri(value)
    except KeyError:
        return None
    return iri if wm.exists(iri) else None


def _chosen_manager(wm: WorldModel, task: Task, name: str) -> str | None:
    try:
        iri = wm.iri(name)
    except KeyError:
        return None
    for skill_name, subsystem in task.managers.items():
        try:
            if wm.iri(skill_name) == iri:
                return subsystem
        except KeyError:
            continue
    return None


def _check_robot(wm: WorldModel, task: Task) -> str | None:
    if task.robot is None:
        return None
    line, where = task.locate("robot")
    iri = _element(wm, task.robot)
    if iri is None:
        raise TaskFileError(f"robot: no element {task.robot!r} in the scene {task.scene}", _path(task), line, where)
    domains = wm.ontology.property(ns.SKIROS + "hasSkill")
    for domain in domains.domains if domains else ():
        if not wm.is_a(iri, domain):
            raise TaskFileError(
                f"robot: {task.robot} is a {wm.ns.compact(wm.type_of(iri))}, not a {wm.ns.compact(domain)}",
                _path(task),
                line,
                where,
            )
    return iri
