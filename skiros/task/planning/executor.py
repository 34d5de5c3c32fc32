"""Reaching a goal: plan, run the plan as a behaviour tree, and on a failure plan again.

:func:`achieve` is what :meth:`TaskManager.achieve <skiros.task.TaskManager.achieve>` runs (any
:class:`TaskRunner` will do):

1. check the goal against the world model (:func:`~skiros.task.planning.goal.resolve_goal`);
   when it already holds, nothing runs;
2. write the planning problem from the skills of every skill manager and the world model
   *as it is now* (:mod:`~skiros.task.planning.pddl`), and plan (:class:`~skiros.task.planning.planner.Planner`; the plan
   is validated);
3. turn the plan into a sequence of skill steps with grounded parameters, each run by the
   skill manager that offers the skill, and run it with the task manager (pre-conditions
   are checked when each skill starts, hold-conditions on every tick, post-conditions when
   it ends: the skill layer's typed failures);
4. on a failure — any of those, or the goal not holding after a plan that ran to its end —
   let ``observe`` bring what was seen into the world model (skills write their own
   observations; the hook is for anything else), and go back to 2 from the new state, at
   most ``max_replans`` times;
5. end with a :class:`GoalReport`: reached, or why not (unreachable from the current state,
   planner timeout, bound exhausted), with every attempt's failure.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any, Protocol

from skiros.skill.builder import SkillEntry, TreeError
from skiros.skill.result import FailureKind, SkillResult
from skiros.skill.result import Status as SkillStatus
from skiros.skill.tree_spec import CompositeNode, Node, SkillNode, Source
from skiros.task.planning.diagnosis import explain_unreachable
from skiros.task.planning.domain import PlanningSkills, planning_skills
from skiros.task.planning.goal import Goal, GoalData, Resolved, describe, goal_holds, parse_goal, resolve_goal
from skiros.task.planning.pddl import PlanningDomain, PlanningProblem, build_problem
from skiros.task.planning.planner import DEFAULT_TIMEOUT, Planner, PlanResult, PlanStatus, PlanStep
from skiros.task.planning.search import DEFAULT_SEARCH, search_named
from skiros.task.run_report import TaskProgress, TaskReport
from skiros.task.task_file import Task
from skiros.task.trace import Listener, failure_record
from skiros.task.yaml_document import TaskFileError
from skiros.world import WorldModel

DEFAULT_MAX_REPLANS = 3

#: unified-planning's environment belongs to the process (its validator grounds actions in the shared
#: one, see :func:`~skiros.task.planning.pddl.build_problem`), and two problems built or solved in it at
#: once break each other: two task managers of one process (two robots) plan one at a time
_PLANNING = threading.Lock()


class TaskRunner(Protocol):
    """What reaching a goal needs of a task manager: its world, its skills, and running a task.

    :class:`~skiros.task.TaskManager` is one; the executor depends on this, not on it."""

    @property
    def wm(self) -> WorldModel: ...

    def skills(self) -> list[SkillEntry]:
        """Every loaded skill, per skill manager (``entry.manager`` runs it)."""
        ...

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
        """Run a sequence task to its end (building and checking it first); ``append_trace`` adds
        its trace to the end of the file."""
        ...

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
        """Write the trace of an attempt that ran nothing (no plan, or the goal already holds)."""
        ...


#: called after a failed attempt, before planning again: bring observations into the world model
Observer = Callable[[WorldModel, SkillResult], None]


class GoalStatus(StrEnum):
    PENDING = "pending"
    REACHED = "reached"
    UNREACHABLE = "unreachable"  # the planner says no plan exists from the current state
    TIMEOUT = "timeout"  # the planner found no plan within its timeout
    GAVE_UP = "gave_up"  # failures went on after max_replans re-plans


@dataclass
class Attempt:
    """One plan and what running it did (``report`` is None when nothing ran)."""

    plan: PlanResult
    report: TaskReport | None = None
    failure: SkillResult | None = None
    problem_seconds: float = 0.0


@dataclass
class GoalReport:
    """How a goal ended: ``message`` says what failed and why when it was not reached."""

    status: GoalStatus
    message: str
    replans: int
    failures: list[SkillResult] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status is GoalStatus.REACHED


@dataclass
class GoalHandle:
    """A goal request: its ``status``, the current (or last) ``plan``, and the ``result``."""

    goal: Goal
    text: str = ""
    status: GoalStatus = GoalStatus.PENDING
    attempts: list[Attempt] = field(default_factory=list)
    result: GoalReport | None = None
    excluded: dict[str, str] = field(default_factory=dict)
    #: the one trace file of the request (every attempt, one after the other), None without one
    trace: Path | None = None

    @property
    def plan(self) -> list[PlanStep]:
        return self.attempts[-1].plan.steps if self.attempts else []

    @property
    def ok(self) -> bool:
        return self.status is GoalStatus.REACHED

    @property
    def reports(self) -> list[TaskReport]:
        return [a.report for a in self.attempts if a.report is not None]


@dataclass
class PlanningOptions:
    """How to plan: ``planner`` (auto, fast-downward, pyperplan), ``timeout`` (s, per planner
    call, validation included), ``max_replans``, ``skills`` (IRIs or prefixed names the plan
    may use; None: all), ``search`` (Fast Downward's: ``first``, ``anytime``, ``optimal`` or a
    search configuration, see :mod:`~skiros.task.planning.search`), ``optimal`` (the same as
    ``search: optimal``), ``manager_wait`` (s: how long a goal whose plan needs the skills of a
    skill manager that went away waits for it to come back before it reports the goal unreachable;
    0: it reports at once)."""

    planner: str = "auto"
    timeout: float = DEFAULT_TIMEOUT
    max_replans: int = DEFAULT_MAX_REPLANS
    skills: list[str] | None = None
    search: str = DEFAULT_SEARCH
    optimal: bool = False
    manager_wait: float = 0.0

    def __post_init__(self) -> None:
        if self.optimal:
            if self.search not in (DEFAULT_SEARCH, "optimal"):
                raise ValueError(f"optimal: true asks for the optimal search, but search: is {self.search}")
            self.search = "optimal"
        search_named(self.search)  # ValueError for an unknown one

    @classmethod
    def of(cls, task: Task | None, **overrides: Any) -> PlanningOptions:
        options = dict(task.planning) if task is not None else {}
        options.update({k: v for k, v in overrides.items() if v is not None})
        try:
            return cls(**options)
        except ValueError as exc:
            if task is None:
                raise
            key = "planning.search" if "search" in options else "planning.optimal"
            line, where = task.locate(key)
            raise TaskFileError(f"{where}: {exc}", str(task.path) if task.path else None, line, where) from None


def as_goal(goal: Goal | GoalData) -> Goal:
    """A :class:`~skiros.task.planning.goal.Goal`, or goal data (the ``goal:`` structure) parsed into one."""
    return goal if isinstance(goal, Goal) else parse_goal(goal)


def goal_skills(
    tm: TaskRunner, options: PlanningOptions, task: Task | None = None, *, strict: bool = True
) -> PlanningSkills:
    """The planning actions of every skill manager of ``tm``; the task's ``managers:`` choose
    who runs a skill several managers offer. A planning skill no manager offers is an error, or
    with ``strict=False`` (a re-plan after a skill manager went away) left out."""
    wm = tm.wm
    only = None
    if options.skills is not None:
        offered = {e.description.iri for e in tm.skills()}
        only = []
        for name in options.skills:
            try:
                iri = wm.iri(name)
            except KeyError as exc:
                raise _skills_error(task, f"{name}: {exc.args[0] if exc.args else exc}") from None
            if iri not in offered and strict:
                raise _skills_error(task, f"no skill manager offers the skill {name}")
            only.append(iri)
    owners = {wm.iri(k): v for k, v in (task.managers if task is not None else {}).items()}
    return planning_skills(tm.skills(), wm.ontology, only=only, owners=owners)


def _skills_error(task: Task | None, message: str) -> TaskFileError:
    if task is None:
        return TaskFileError(f"planning skills: {message}")
    line, where = task.locate("planning.skills")
    return TaskFileError(f"{where}: {message}", str(task.path) if task.path else None, line, where)


def plan_goal(
    tm: TaskRunner, goal: Goal, options: PlanningOptions, task: Task | None = None
) -> tuple[Resolved, PlanningProblem, PlanResult]:
    """Check the goal, write the problem from the current world, and plan (no execution)."""
    resolved = resolve_goal(goal, tm.wm)
    with _PLANNING:
        pp = build_problem(
            tm.wm,
            goal_skills(tm, options, task),
            resolved,
            name=task.name if task else "goal",
            robot=plan_robot(tm.wm, task),
        )
        return resolved, pp, planner_of(options).solve(pp)


def planner_of(options: PlanningOptions) -> Planner:
    """The planner the options ask for."""
    return Planner(options.planner, options.timeout, search=options.search)


def plan_robot(wm: WorldModel, task: Task | None) -> str | None:
    """The robot a plan is for (its own reservations do not keep it from an element)."""
    if task is None or task.robot is None:
        return None
    try:
        return wm.iri(task.robot)
    except KeyError:
        return None


def plan_tree(steps: list[PlanStep], wm: WorldModel, name: str = "plan") -> CompositeNode:
    """The behaviour tree of a plan: a sequence of its skills with their grounded parameters."""
    children: list[Node] = [
        SkillNode(
            wm.ns.compact(step.skill.iri),
            dict(step.params),
            label=f"{i + 1}. {step.text}",
            source=Source(f"plan step {i + 1}: {step.text}"),
        )
        for i, step in enumerate(steps)
    ]
    return CompositeNode("sequence", children, {"memory": True}, name)


def plan_task(task: Task, steps: list[PlanStep], wm: WorldModel, plan: dict[str, Any] | None = None) -> Task:
    """The sequence task that runs a plan: the goal task's settings, its skills' managers;
    ``plan`` describes the plan for the trace (see :func:`plan_record`)."""
    managers = dict(task.managers)
    for step in steps:
        managers[wm.ns.compact(step.skill.iri)] = step.manager
    return Task(
        name=task.name,
        tree=plan_tree(steps, wm, task.name),
        params=dict(task.params),
        scene=task.scene,
        robot=task.robot,
        subsystem=task.subsystem,
        clock=task.clock,
        rate=task.rate,
        managers=managers,
        simulation=task.simulation,
        description=task.description,
        path=task.path,
        aliases=dict(task.aliases),
        lines=dict(task.lines),
        document=task.document,
        plan=plan,
    )


def plan_record(
    handle: GoalHandle, plan: PlanResult | None, wm: WorldModel, after: SkillResult | None = None
) -> dict[str, Any]:
    """A plan as the trace records it: the goal, which attempt (1: the first plan), the steps,
    the planner and its time, the failure this plan answers (a re-plan, else None), and its
    ``status``: ``solved``, ``unsolvable`` or ``timeout`` (with the planner's ``message``), or
    ``holds`` (``plan`` None: the goal held, nothing was planned)."""
    return {
        "goal": handle.text,
        "attempt": max(1, len(handle.attempts)),
        "steps": [step.text for step in plan.steps] if plan is not None else [],
        "planner": plan.planner if plan is not None else None,
        "seconds": round(plan.seconds, 6) if plan is not None else 0.0,
        "replanned_after": failure_record(after, wm.ns.compact),
        "status": plan.status.value if plan is not None else "holds",
        "message": plan.message if plan is not None else "",
    }


def achieve(
    tm: TaskRunner,
    goal: Goal | GoalData,
    *,
    task: Task | None = None,
    options: PlanningOptions | None = None,
    observe: Observer | None = None,
    trace: str | Path | bool | None = None,
    on_plan: Callable[[PlanResult], None] | None = None,
    **run_options: Any,
) -> GoalHandle:
    """Reach ``goal`` (see the module doc). ``task`` gives the run's settings (clock, rate,
    managers) — a goal alone runs as a task named "goal" on a simulated clock; ``trace``: as
    :meth:`skiros.task.task_manager.TaskManager.run`: one file for every attempt, one after the
    other (``True`` is the task manager's to resolve to a path first); an attempt that ran
    nothing — no plan, the goal already held — is in it too (:meth:`TaskRunner.record`).
    ``run_options`` go to every :meth:`skiros.task.task_manager.TaskManager.run` (``on_event``,
    ``max_ticks``...)."""
    goal = as_goal(goal)
    options = options or PlanningOptions.of(task)
    base = task or Task("goal", goal=goal)
    wm = tm.wm
    resolved = resolve_goal(goal, wm)
    handle = GoalHandle(goal, describe(resolved, wm.ns.compact))
    skills = goal_skills(tm, options, task)
    handle.excluded = skills.excluded
    planned_with = {ps.iri for ps in skills.skills.values()}
    first_offered = {iri: m for iri, m in _offered(tm).items() if iri in planned_with}  # to name the lost ones
    planner = planner_of(options)
    robot = plan_robot(wm, task)
    domain = PlanningDomain(skills, resolved, name=base.name, robot=robot)  # kept for the re-plans
    failures: list[SkillResult] = []
    run_options.pop("append_trace", None)  # the attempts decide: the first starts the file
    wait_until: float | None = None  # when waiting for lost skill managers to come back ends

    def record(plan: PlanResult | None, failure: SkillResult | None) -> None:
        """The trace of an attempt that ran nothing, appended to the run's file."""
        nothing = plan_task(base, [], wm, plan_record(handle, plan, wm, failures[-1] if failures else None))
        handle.trace = tm.record(
            nothing,
            failure,
            seed=run_options.get("seed"),
            trace=trace,
            on_event=run_options.get("on_event"),
            append_trace=handle.trace is not None,
        )

    for attempt_no in range(options.max_replans + 1):
        if goal_holds(resolved, wm):
            record(None, None)
            return _finish(handle, GoalStatus.REACHED, _reached(handle, attempt_no), failures)
        if attempt_no:  # a skill manager may have gone (its skills with it) or come back
            offered_now = goal_skills(tm, options, task, strict=False)
            if _offers(offered_now) != _offers(skills):
                skills = offered_now
                domain = PlanningDomain(skills, resolved, name=base.name, robot=robot)
        with _PLANNING:
            started = time.perf_counter()
            pp = domain.problem(wm)
            problem_seconds = time.perf_counter() - started
            plan = planner.solve(pp)
        attempt = Attempt(plan, problem_seconds=problem_seconds)
        handle.attempts.append(attempt)
        if on_plan is not None:
            on_plan(plan)
        if plan.status is not PlanStatus.SOLVED:
            status = GoalStatus.UNREACHABLE if plan.status is PlanStatus.UNSOLVABLE else GoalStatus.TIMEOUT
            offering = _offered(tm)
            gone = {iri: ", ".join(m) for iri, m in first_offered.items() if iri not in offering}
            why = explain_unreachable(resolved, skills, wm) if status is GoalStatus.UNREACHABLE else ""
            message = _unreached(handle, plan, failures, wm, gone, why)
            kind = failures[-1].kind if failures and failures[-1].kind else FailureKind.EXECUTION
            if gone and options.manager_wait > 0 and attempt_no < options.max_replans:
                wait_until = wait_until or time.monotonic() + options.manager_wait
                if _came_back(tm, set(gone), wait_until):  # plan again with them
                    record(plan, SkillResult(f"goal of {base.name}", SkillStatus.FAILURE, kind, message))
                    continue
            record(plan, SkillResult(f"goal of {base.name}", SkillStatus.FAILURE, kind, message))
            return _finish(handle, status, message, failures)
        lost = _lost_step(plan, _offered(tm), wm)
        if lost is not None:  # its skill manager went away while the plan was made: plan again without it
            attempt.failure = lost
            failures.append(lost)
            record(plan, lost)
            continue
        run = plan_task(base, plan.steps, wm, plan_record(handle, plan, wm, failures[-1] if failures else None))
        try:
            report = tm.run(run, trace=trace, append_trace=handle.trace is not None, **run_options)
        except (TaskFileError, TreeError):
            lost = _lost_step(plan, _offered(tm), wm)
            if lost is None:
                raise
            attempt.failure = lost  # a manager went away just now, between the check above and the tree's
            failures.append(lost)
            record(plan, lost)
            continue
        handle.trace = handle.trace or report.trace
        attempt.report = report
        if report.ok and goal_holds(resolved, wm):
            return _finish(handle, GoalStatus.REACHED, _reached(handle, attempt_no), failures)
        failure = report.failure or SkillResult(
            f"task {base.name}",
            SkillStatus.FAILURE,
            FailureKind.POSTCONDITION,
            f"the plan ran to its end but the goal does not hold: {handle.text}",
        )
        attempt.failure = failure
        failures.append(failure)
        if failure.kind is FailureKind.PREEMPTED:  # stopped from outside (Ctrl-C, max_ticks): no re-plan
            return _finish(handle, GoalStatus.GAVE_UP, f"stopped: {failure}", failures)
        if observe is not None:
            observe(wm, failure)
    message = (
        f"gave up after {options.max_replans} re-plan(s): every plan failed; the last failure: {failures[-1]}"
        if failures
        else "gave up"
    )
    return _finish(handle, GoalStatus.GAVE_UP, message, failures)


def _reached(handle: GoalHandle, attempt: int) -> str:
    if not handle.attempts:
        return f"the goal already holds: {handle.text}"
    return f"reached after {attempt} re-plan(s): {handle.text}"


def _offers(skills: PlanningSkills) -> dict[str, tuple[str, str]]:
    """Planning action -> (skill IRI, the skill manager that runs it): what a domain was built from."""
    return {name: (ps.iri, ps.manager) for name, ps in skills.skills.items()}


def _offered(tm: TaskRunner) -> dict[str, list[str]]:
    """Skill IRI -> the skill managers that offer it now."""
    offered: dict[str, list[str]] = {}
    for entry in tm.skills():
        offered.setdefault(entry.description.iri, []).append(entry.manager)
    return offered


def _came_back(tm: TaskRunner, skills: set[str], until: float) -> bool:
    """Wait (until ``time.monotonic()`` reaches ``until``) for every skill of ``skills`` to be offered again."""
    while not skills <= set(_offered(tm)):
        if time.monotonic() >= until:
            return False
        time.sleep(0.1)
    return True


def _lost_step(plan: PlanResult, offered: dict[str, list[str]], wm: WorldModel) -> SkillResult | None:
    """The failure of a plan whose step's skill manager no longer offers the skill (it went away)."""
    for number, step in enumerate(plan.steps, start=1):
        if step.manager not in offered.get(step.skill.iri, []):
            return SkillResult(
                wm.ns.compact(step.skill.iri),
                SkillStatus.FAILURE,
                FailureKind.EXECUTION,
                f"skill manager lost: '{step.manager}' no longer offers {wm.ns.compact(step.skill.iri)} "
                f"(step {number} of the plan, {step.text})",
                params=dict(step.params),
            )
    return None


def _unreached(
    handle: GoalHandle,
    plan: PlanResult,
    failures: list[SkillResult],
    wm: WorldModel,
    gone: dict[str, str] | None = None,
    why: str = "",
) -> str:
    """What the planner said, in the goal's terms when ``why`` has them (see
    :mod:`skiros.task.planning.diagnosis`), and the skills whose managers are ``gone``."""
    said = plan.message or plan.status.value
    text = (
        f"the goal cannot be reached from the current world: {why} ({said})"
        if why
        else (f"the goal cannot be reached from the current world ({said}): {handle.text}")
    )
    if failures:
        text += "; after the failure(s): " + "; ".join(str(f) for f in failures)
    if gone:
        lost = ", ".join(f"{wm.ns.compact(iri)} (of the skill manager {m})" for iri, m in sorted(gone.items()))
        text += f"; the goal may need skills that no skill manager offers any more: {lost}"
    if handle.excluded:
        text += f" ({len(handle.excluded)} skills left out of planning: `skiros plan --why` lists them)"
    return text


def _finish(handle: GoalHandle, status: GoalStatus, message: str, failures: list[SkillResult]) -> GoalHandle:
    handle.status = status
    handle.result = GoalReport(status, message, max(0, len(handle.attempts) - 1), list(failures))
    return handle
