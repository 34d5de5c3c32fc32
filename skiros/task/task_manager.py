"""The task manager (sequence part): run a task's skill tree over the skills of all managers.

A :class:`TaskManager` holds a world model and one or more skill managers
(:class:`~skiros.skill.SkillManager`, one per subsystem). It merges their skills into one
lookup, builds a task's tree with one :class:`~skiros.skill.TreeBuilder` (every skill runs
with the context of the manager that offers it, on the task's clock), checks everything
before anything runs, ticks the tree until it ends, and writes a trace of the run.

Two managers offering the same skill (the common skills load into every manager) is fine
until a task uses that skill: then the task must say which manager runs it
(``managers: {common:Wait: arm}``), except inside a compound skill, whose children come from
its own manager when that one has them.

Goal-state tasks (``goal:``) and :meth:`TaskManager.achieve` plan a skill sequence over the
merged skills, run it, and re-plan on failures (:mod:`skiros.task.planning.executor`); each
step runs on the skill manager that offers its skill.
"""

from __future__ import annotations

import datetime as dt
import importlib
import random
import re
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import py_trees
from py_trees.common import Status as PtStatus

from skiros.plugins import ontology_dirs, ontology_files, plugin_manager, reasoners
from skiros.primitive.manager import PrimitiveManager
from skiros.skill.behaviour import NullRecorder, Recorder, RepeatUntil, SkillRunner, latest_failure, next_seq
from skiros.skill.builder import SkillEntry, TreeBuilder, TreeError
from skiros.skill.clock import Clock, SimClock, WallClock
from skiros.skill.manager import SkillManager
from skiros.skill.result import FailureKind, SkillResult, Status
from skiros.skill.scope import Scope
from skiros.skill.skill import SkillContext
from skiros.skill.tree_spec import Node, SkillNode, Source
from skiros.task.task_file import Task, TaskFileError, TaskSource, load_task
from skiros.task.trace import Listener, TraceRecorder
from skiros.world import OntologyCatalog, WorldModel
from skiros.world import namespaces as ns

if TYPE_CHECKING:
    from skiros.task.planning.executor import GoalHandle, Observer, PlanningOptions
    from skiros.task.planning.goal import Goal
    from skiros.task.planning.pddl import PlanningProblem
    from skiros.task.planning.planner import PlanResult

DEFAULT_TRACE_DIR = Path("out") / "traces"


@dataclass
class TaskReport:
    """What a run did: its status, the failure that ended it, and how long it took."""

    task: str
    status: Status
    failure: SkillResult | None
    ticks: int
    sim_seconds: float
    wall_seconds: float
    trace: Path | None
    seed: int | None = None
    #: the task variables at the end (what the skills filled in)
    params: dict[str, Any] = field(default_factory=dict)
    #: skill runs: started, succeeded, failed, preempted
    skills: dict[str, int] = field(default_factory=dict)
    #: a goal-state task's request: its plans, their runs and how it ended (else None)
    goal: GoalHandle | None = None

    @property
    def ok(self) -> bool:
        return self.status is Status.SUCCESS


@dataclass
class BuiltTask:
    """A task's tree, built and checked, ready to tick."""

    task: Task
    root: py_trees.behaviour.Behaviour
    scope: Scope
    clock: Clock
    period: float


@dataclass(frozen=True)
class RunningSkill:
    skill: str
    node: str
    progress: float | None
    message: str


class TaskProgress:
    """A live view of a run, handed to ``on_tick`` callbacks (computed on demand: cheap if unused)."""

    def __init__(self, built: BuiltTask, recorder: TraceRecorder) -> None:
        self.built, self.recorder = built, recorder
        self.ticks = 0

    @property
    def sim_time(self) -> float:
        return self.recorder.sim_time()

    @property
    def wall_time(self) -> float:
        return self.recorder.wall_time()

    def running(self) -> list[RunningSkill]:
        """The skills running now, outermost first."""
        return [
            RunningSkill(n.skill_name, n.name, getattr(n, "progress", None), n.feedback_message or "")
            for n in self.built.root.iterate()
            if isinstance(n, SkillRunner) and n.status == PtStatus.RUNNING
        ]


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
    ``simulation``: the simulated robot (:func:`devices.sim.build_sim`'s result) when the
    task file asked for one; the caller closes it (:meth:`close`).
    """

    #: the simulated robot of a ``simulation:`` task (its world, clock and devices), else None
    simulation: Any = None

    def __init__(
        self,
        wm: WorldModel,
        managers: Iterable[SkillManager] = (),
        *,
        seed: int | None = None,
        trace: str | Path | bool | None = None,
        clock: Clock | None = None,
    ) -> None:
        self.wm = wm
        self.clock = clock
        self.managers: list[SkillManager] = []
        self.seed = seed
        self.trace: str | Path | bool = True if trace is None else trace
        for manager in managers:
            self.add_manager(manager)

    def add_manager(self, manager: SkillManager) -> None:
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
        pm: Any = None,
        wm: WorldModel | None = None,
    ) -> tuple[TaskManager, Task]:
        """Parse a task file, load its scene with the plugins' ontologies, and one skill manager
        (the file's ``subsystem``, default ``robot``) with every plugin skill.

        The file is checked before anything is loaded; the tree is checked by :meth:`build`
        (which :meth:`run` calls first). ``pm`` is a plugin manager (default: the entry points).
        ``wm``: a world to run on instead of loading the file's scene (e.g. a remote one).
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
        if task.simulation is None:
            manager = SkillManager(wm, task.subsystem, robot=robot, clock=make_clock(task.clock), rate_hz=task.rate)
            manager.load_plugins(pm)
            return cls(wm, [manager], seed=seed, trace=trace), task
        sim = build_simulation(wm, task, seed)
        try:
            primitives = PrimitiveManager(sim.devices)
            primitives.load_plugins(pm)
            manager = SkillManager(
                wm, task.subsystem, robot=robot, clock=sim.clock, rate_hz=task.rate, primitives=primitives
            )
            manager.load_plugins(pm)
        except BaseException:
            sim.close()
            raise
        tm = cls(wm, [manager], seed=seed, trace=trace, clock=sim.clock)
        tm.simulation = sim
        return tm, task

    def simulation_info(self) -> dict[str, Any] | None:
        """What is simulated (``robot``, ``seed``, ``grasp_mode``), for the trace; None without a simulation."""
        sim = self.simulation
        if sim is None:
            return None
        spec = getattr(sim, "spec", None)
        return {
            "robot": getattr(spec, "name", None),
            "seed": getattr(sim.world, "seed", None),
            "grasp_mode": getattr(sim.gripper, "grasp_mode", None),
        }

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
        """The one skill ``name`` refers to: None if unknown; a :class:`TreeError` if several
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
        self._check_managers(task)
        clock = clock or make_clock(task.clock)
        scope = Scope(dict(task.params), name="task")
        builder = _TaskTreeBuilder(self, task, clock, recorder or NullRecorder())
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
        self, task_or_goal: Task | Goal | Any, options: PlanningOptions | None = None
    ) -> tuple[PlanningProblem, PlanResult]:
        """Plan for a goal-state task (or a goal) from the current world without running anything:
        the planning problem (``.write_pddl(dir)`` exports it) and the validated plan."""
        from skiros.task.planning.executor import PlanningOptions, as_goal, plan_goal

        task = task_or_goal if isinstance(task_or_goal, Task) else None
        if task is None:
            goal = as_goal(task_or_goal)
        elif task.goal is None:
            raise TaskFileError("the task has no goal: to plan for", _path(task))
        else:
            goal = task.goal
        _resolved, problem, result = plan_goal(self, goal, options or PlanningOptions.of(task), task)
        return problem, result

    def achieve(
        self,
        goal: Goal | Any,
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

        return achieve(
            self,
            goal,
            task=task,
            options=options,
            observe=observe,
            trace=self.trace if trace is None else trace,
            **run_options,
        )

    def _planned(self, task: Task) -> Task:
        from skiros.task.planning.executor import plan_task
        from skiros.task.planning.planner import PlanStatus

        _problem, result = self.plan(task)
        if result.status is not PlanStatus.SOLVED:
            line, where = task.locate("goal")
            raise TaskFileError(f"goal: no plan: {result.message}", _path(task), line, where)
        return plan_task(task, result.steps, self.wm)

    def _run_goal(self, task: Task, **options: Any) -> TaskReport:
        """A goal-state task's run: :meth:`achieve`, summed up as one report."""
        from skiros.task.planning.executor import GoalStatus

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
            reports[-1].trace if reports else None,
            options.get("seed", self.seed),
            reports[-1].params if reports else {},
            counts,
            handle,
        )

    # -- running ------------------------------------------------------------------------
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
    ) -> TaskReport:
        """Build (checking everything), then tick the task's tree on its clock until it ends.

        ``seed`` (default: the manager's) seeds Python's ``random`` and numpy's global RNG
        and is written to the trace. ``trace`` overrides the manager's default. ``on_tick``
        is called after every tick, ``on_event`` with every trace event. ``max_ticks`` and
        ``timeout`` (seconds of the task's clock) stop the tree: the run fails as PREEMPTED.
        Ctrl-C stops it the same way. A bad task raises before anything runs or is written.
        A goal-state task runs :meth:`achieve` (plan, run, re-plan) and is summed up as one
        report whose ``goal`` is the request's handle.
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
        try:
            recorder.open(
                path,
                {
                    "task": task.name,
                    "file": _display(task.path),
                    "scene": _display(task.scene),
                    "robot": task.robot,
                    "seed": seed,
                    "clock": task.clock,
                    "rate": task.rate,
                    "skill_managers": [m.subsystem for m in self.managers],
                    "simulation": self.simulation_info(),
                    "params": {k: built.scope.values.get(k) for k in task.params},
                },
            )
        except OSError as exc:
            where = f": {exc.filename}" if exc.filename and str(exc.filename) != str(path) else ""
            raise TaskFileError(f"cannot write the trace: {exc.strerror or exc}{where}", str(path)) from None
        progress = TaskProgress(built, recorder)
        root, start, wall0, since = built.root, clock.now(), time.perf_counter(), next_seq()
        status, failure, ticks = Status.RUNNING, None, 0
        try:
            while True:
                began = clock.now()
                recorder.tick = ticks
                root.tick_once()
                ticks += 1
                progress.ticks = ticks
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
                if isinstance(clock, SimClock):
                    clock.advance(built.period)
                else:
                    clock.wait(built.period - (clock.now() - began))
                if on_tick is not None:
                    on_tick(progress)
        except KeyboardInterrupt:
            root.stop(PtStatus.INVALID)
            status, failure = Status.FAILURE, _failed(task, "interrupted (Ctrl-C)", FailureKind.PREEMPTED)
        except BaseException as exc:
            recorder.close(Status.FAILURE, _failed(task, f"the run crashed: {type(exc).__name__}: {exc}"), ticks)
            raise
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


class _LocatedTreeError(TreeError):
    """A TreeError already pointed at its line in the task file."""


class _TaskTreeBuilder(TreeBuilder):
    """The skill layer's builder with three additions for tasks: each skill runs with the
    context of the manager that offers it (its primitives, its robot) on the task's clock;
    ambiguous skills are resolved by the task; and errors point at the line of the key."""

    def __init__(self, tm: TaskManager, task: Task, clock: Clock, recorder: Recorder) -> None:
        self.tm, self.task = tm, task
        self.contexts = {m.subsystem: SkillContext(tm.wm, clock, m.ctx.primitives, m.robot) for m in tm.managers}
        first = tm.managers[0]
        default = SkillContext(tm.wm, clock, None, first.robot)
        super().__init__(
            self._lookup, default, recorder, tm.names, context_for=lambda e: self.contexts.get(e.manager, default)
        )
        self._owners: list[str] = []

    def _lookup(self, name: str) -> SkillEntry | None:
        return self.tm.resolve(name, self.task, self._owners[-1] if self._owners else None)

    def build(self, node: Node, scope: Scope) -> py_trees.behaviour.Behaviour:
        try:
            return super().build(node, scope)
        except _LocatedTreeError:
            raise
        except TreeError as exc:
            raise _locate(exc, node, self.task) from None

    def _skill(self, node: SkillNode, scope: Scope) -> py_trees.behaviour.Behaviour:
        entry = self._lookup(node.skill)  # compound skills' children resolve ambiguity like their parent
        if entry is not None:
            self._owners.append(entry.manager)
        try:
            return super()._skill(node, scope)
        finally:
            if entry is not None:
                self._owners.pop()


def _locate(exc: TreeError, node: Node, task: Task) -> TreeError:
    """``exc`` pointed at the line of its key in the task file (``sequence[1].params.target``)."""
    source = node.source
    if exc.source is None or exc.source is source:
        if isinstance(source, TaskSource):
            line, where = source.locate(exc.key)
            reason = exc.reason
            variable = node.remap.get(exc.key) if isinstance(node, SkillNode) and exc.key else None
            if variable is not None and task.params.get(variable) is not None:
                var_line, _ = task.locate(f"params.{variable}")
                at = f", line {var_line}" if var_line else ""
                reason += f" (task variable '{variable}' = {task.params[variable]!r} is set under params:{at})"
            return _LocatedTreeError(f"{where}: {reason}", Source(source.path, line), exc.key)
        return _LocatedTreeError(exc.reason, source, exc.key)
    label = node.skill if isinstance(node, SkillNode) else node.kind
    if isinstance(source, TaskSource):
        return _LocatedTreeError(
            f"{source.where}: in the expansion of {label}: {exc.reason}", Source(source.path, source.line), exc.key
        )
    return _LocatedTreeError(f"in the expansion of {label}: {exc}", source, exc.key)


def diagnose(root: py_trees.behaviour.Behaviour, since: int = 0) -> SkillResult | None:
    """Why a failed tree failed: a ``repeat_until`` that gave up, else the skill layer's
    explanation (the latest failed skill run since ``since``, a child's cause before its
    compound skill, timeouts as TIMEOUT)."""
    for node in root.iterate():
        if isinstance(node, RepeatUntil) and node.status == PtStatus.FAILURE:
            last = latest_failure(node.decorated, since) if node.decorated.status == PtStatus.FAILURE else None
            message = node.feedback_message or "gave up"
            return SkillResult(
                node.name,
                Status.FAILURE,
                last.kind if last else FailureKind.EXECUTION,
                f"{message}; the last run failed: {last}" if last else message,
                last.condition if last else None,
                last.elements if last else (),
            )
    return latest_failure(root, since)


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


def _where(step: SkillNode) -> str:
    source = step.source
    if isinstance(source, TaskSource):
        return f"{source.where}, line {source.line}"
    return str(source) or step.skill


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


#: the module that builds simulations (the devices plugin library); see :func:`build_simulation`
SIMULATOR_MODULE = "devices.sim"


def build_simulation(wm: WorldModel, task: Task, seed: int | None = None) -> Any:
    """The simulated robot a task's ``simulation:`` section asks for, built from ``wm``.

    ``devices.sim`` is imported by name here: the framework may not import a concrete device
    library statically (import-linter checks static imports only, and this is the single
    dynamic entry), and no plugin hook can hand over a simulation — its clock must drive the
    skill manager, which a list of devices cannot. The seed: the section's ``seed``, else the
    run's, else 0.
    """
    options = dict(task.simulation or {})
    line, where = task.locate("simulation")
    try:
        sim_module = importlib.import_module(SIMULATOR_MODULE)
    except ImportError as exc:
        raise TaskFileError(
            f"simulation: needs the devices plugin library ({SIMULATOR_MODULE}): {exc}", _path(task), line, where
        ) from None
    sim_seed = options.pop("seed", None)
    sim_seed = sim_seed if sim_seed is not None else (seed if seed is not None else 0)
    robot = options.pop("robot", None)
    try:
        return sim_module.build_sim(wm, robot, seed=int(sim_seed), **options)
    except (OSError, RuntimeError, ValueError, KeyError) as exc:
        raise TaskFileError(
            f"simulation: cannot simulate the scene {task.scene}: {exc}", _path(task), line, where
        ) from None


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
