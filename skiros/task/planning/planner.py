"""The planner adapter: Fast Downward or pyperplan, with one timeout for planning and
validation, and every plan validated against the whole problem before anything runs.

``fast-downward`` (its search binary ships in the ``up-fast-downward`` wheel) is the default;
``pyperplan`` is the pure-Python fallback. ``auto`` takes Fast Downward when it is installed
(it takes every problem skiros writes), else pyperplan.

**Fast Downward** runs on the PDDL text of :mod:`~skiros.task.planning.pddl_text` with the
search the task asks for (:mod:`~skiros.task.planning.search`), its translator in a forked
child and its search binary started directly (:mod:`~skiros.task.planning.fast_downward`). With the default search any
plan will do, so it plans first for the sub-problems of
:mod:`~skiros.task.planning.relevance` — the action instances that can matter for the goal,
interchangeable objects represented by a few — and goes on to a larger one only when a
smaller one has no plan: at 1000 parts its translator grounds a few thousand actions
instead of 480 000. Its translator's invariant synthesis is off
(``--invariant-generation-max-candidates 0``): the ``contain`` tree makes it merge each part's
"where is it" into one multi-valued variable, and a negated fact of such a variable (``the
gripper holds no part``) becomes a disjunction over its other values, which grows
exponentially with the parts (no plan for 32 parts within 20 s, here, with the default).

**Pyperplan** takes only STRIPS with types: quantifiers, disjunctions and negative conditions
are compiled away first with unified-planning's compilers, and its plan is mapped back to the
original actions. It has no timeout of its own, so it runs in a forked child process that is
killed when the time is up.

**Validation** simulates the plan over the whole problem (:mod:`~skiros.task.planning.validator`,
linear in the plan's length) within the same timeout: a plan whose validation does not end in
time is a timeout, not a plan.

A planner that is not installed raises :class:`PlannerMissing`, one that crashes or reports
an internal error :class:`PlannerCrashed`; both name it. An unsolvable goal or a timeout is
not an exception: :class:`PlanResult` says so.
"""

from __future__ import annotations

import multiprocessing
import threading
import time
import warnings
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from unified_planning.engines import CompilationKind, PlanGenerationResultStatus
from unified_planning.plans import ActionInstance, SequentialPlan

from skiros.task.errors import TaskError
from skiros.task.planning import fast_downward
from skiros.task.planning.domain import PlanningSkill
from skiros.task.planning.pddl import PlanningProblem
from skiros.task.planning.pddl_text import pddl_text
from skiros.task.planning.relevance import Restriction, full, restrictions
from skiros.task.planning.search import DEFAULT_SEARCH, Search, alias_named, search_named
from skiros.task.planning.state import DeadlineExceeded
from skiros.task.planning.validator import Step, validate

FAST_DOWNWARD = "fast-downward"
PYPERPLAN = "pyperplan"
PLANNERS = (FAST_DOWNWARD, PYPERPLAN)
DEFAULT_TIMEOUT = 10.0
FD_TRANSLATE_OPTIONS = list(fast_downward.TRANSLATE_OPTIONS)


class PlannerError(TaskError):
    """A planner that could not be used; ``planner`` names it."""

    def __init__(self, planner: str, message: str) -> None:
        self.planner, self.reason = planner, message
        super().__init__(f"planner {planner}: {message}")


class PlannerMissing(PlannerError):
    """The planner is not installed (or not known to unified-planning)."""


class PlannerCrashed(PlannerError):
    """The planner raised, reported an internal error, or returned a plan that is not valid."""


class PlanStatus(StrEnum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"  # the planner proved (or its search exhausted) that no plan exists
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class PlanStep:
    """One step: a skill with its element parameters grounded (parameter name -> element IRI)."""

    skill: PlanningSkill
    params: dict[str, str]
    text: str

    @property
    def manager(self) -> str:
        return self.skill.manager


@dataclass
class PlanResult:
    """What the planner said: ``steps`` when solved, else why not (``message``).

    ``seconds`` is the whole call (sub-problems, planner runs and validation), of which
    ``validate_seconds`` validation; ``restriction`` names the sub-problem the plan was found
    in and ``notes`` why smaller ones gave none."""

    status: PlanStatus
    planner: str
    steps: list[PlanStep] = field(default_factory=list)
    seconds: float = 0.0
    validated: bool = False
    message: str = ""
    validate_seconds: float = 0.0
    search: str = ""
    restriction: str = ""
    #: action instances of that sub-problem (None: every instance)
    instances: int | None = None
    notes: list[str] = field(default_factory=list)
    #: the plan as (action, object names), as validated
    actions: list[Step] = field(default_factory=list)
    source: PlanningProblem | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.status is PlanStatus.SOLVED

    @property
    def plan(self) -> SequentialPlan | None:
        """The plan as a unified-planning plan of the problem (for its own tools), or None."""
        if not self.ok or self.source is None:
            return None
        p = self.source.problem
        actions = [ActionInstance(p.action(a), tuple(p.object(o) for o in args)) for a, args in self.actions]
        return SequentialPlan(actions, environment=p.environment)


class Planner:
    """Plans for :class:`~skiros.task.planning.pddl.PlanningProblem` s: ``name`` is ``auto``, ``fast-downward`` or
    ``pyperplan``; ``timeout`` in seconds of wall time for planning and validation together;
    ``search`` the Fast Downward search (:mod:`~skiros.task.planning.search`); ``params`` go to
    pyperplan's engine, or for Fast Downward name a search or translator options as
    unified-planning's engine took them (``fast_downward_search_config``,
    ``fast_downward_alias``, ``fast_downward_translate_options``)."""

    def __init__(
        self,
        name: str = "auto",
        timeout: float = DEFAULT_TIMEOUT,
        params: dict[str, Any] | None = None,
        search: str = DEFAULT_SEARCH,
    ):
        if timeout <= 0:
            raise ValueError(f"the planner timeout must be > 0 s, got {timeout}")
        self.name, self.timeout, self.params = name, timeout, dict(params or {})
        self.search = search_named(search)
        self.translate_options = tuple(self.params.pop("fast_downward_translate_options", FD_TRANSLATE_OPTIONS))
        config = self.params.pop("fast_downward_search_config", None)
        alias = self.params.pop("fast_downward_alias", None)
        if config is not None:
            self.search = Search(config, ("--search", config))
        elif alias is not None:
            self.search = alias_named(alias)

    def choose(self, pp: PlanningProblem) -> str:
        """The engine to use: the one named, or for ``auto`` the first installed one (Fast
        Downward takes every problem skiros writes; pyperplan after compilation)."""
        engines = pp.environment.factory.engines
        if self.name != "auto":
            if self.name not in engines:
                raise PlannerMissing(
                    self.name, f"not installed (installed planners: {', '.join(p for p in PLANNERS if p in engines)})"
                )
            return self.name
        if FAST_DOWNWARD in engines:
            return FAST_DOWNWARD
        if PYPERPLAN in engines:
            return PYPERPLAN
        raise PlannerMissing("auto", f"none of {', '.join(PLANNERS)} is installed (pip install up-fast-downward)")

    def solve(self, pp: PlanningProblem) -> PlanResult:
        """Plan, validate the plan against the whole problem, and ground it into steps, all
        within the timeout."""
        name = self.choose(pp)
        started = time.perf_counter()
        attempt = _Attempt(self, pp, name, started, started + self.timeout)
        try:
            if name.startswith(FAST_DOWNWARD):
                return attempt.fast_downward()
            return attempt.pyperplan()
        except DeadlineExceeded:
            return attempt.timed_out("validating its plan did not end in time" if attempt.validation_ran_out else "")

    def _run(self, engine: Any, name: str, problem: Any, timeout: float) -> Any:
        """``engine.solve`` for an engine without a timeout of its own (pyperplan): in a forked
        child process that is killed when the time is up (where ``fork`` is missing: in a
        thread that is abandoned)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "cannot establish whether X can solve this"
            if "fork" in multiprocessing.get_all_start_methods():
                return self._run_forked(engine, name, problem, timeout)
            return self._run_thread(engine, name, problem, timeout)

    def _run_forked(self, engine: Any, name: str, problem: Any, timeout: float) -> Any:
        ctx = multiprocessing.get_context("fork")
        receiver, sender = ctx.Pipe(duplex=False)
        child = ctx.Process(target=_solve_in_child, args=(engine, problem, sender), name=f"planner-{name}", daemon=True)
        child.start()
        sender.close()
        try:
            if not receiver.poll(timeout):
                return _Outcome(PlanGenerationResultStatus.TIMEOUT)
            try:
                kind, status, steps, logs = receiver.recv()
            except EOFError:
                raise PlannerCrashed(name, f"its process died (exit code {child.exitcode})") from None
        finally:
            if child.is_alive():
                child.kill()
            child.join()
            receiver.close()
        if kind == "error":
            raise PlannerCrashed(name, status)
        plan = None
        if steps is not None:
            actions = [ActionInstance(problem.action(a), tuple(problem.object(o) for o in args)) for a, args in steps]
            plan = SequentialPlan(actions, environment=problem.environment)
        return _Outcome(PlanGenerationResultStatus(status), plan, tuple(logs))

    def _run_thread(self, engine: Any, name: str, problem: Any, timeout: float) -> Any:
        box: dict[str, Any] = {}

        def work() -> None:
            try:
                box["result"] = engine.solve(problem)
            except BaseException as exc:  # reported in the caller's thread
                box["error"] = exc

        worker = threading.Thread(target=work, name=f"planner-{name}", daemon=True)
        worker.start()
        worker.join(timeout)
        if worker.is_alive():
            return _Outcome(PlanGenerationResultStatus.TIMEOUT)
        if "error" in box:
            exc = box["error"]
            raise PlannerCrashed(name, f"{type(exc).__name__}: {exc}") from exc
        return box["result"]

    @staticmethod
    def ground(pp: PlanningProblem, steps: list[Step]) -> list[PlanStep]:
        """The plan's steps as skills with element parameters."""
        grounded = []
        for action, args in steps:
            skill = pp.skills.skills[action]
            values = [pp.objects[o] for o in args]
            params = {spec.name: value for spec, value in zip(skill.parameters, values, strict=True)}
            grounded.append(PlanStep(skill, params, f"{action}({', '.join(args)})"))
        return grounded


class _Attempt:
    """One :meth:`Planner.solve` call: its deadline, the time spent validating, the notes."""

    def __init__(self, planner: Planner, pp: PlanningProblem, name: str, started: float, deadline: float) -> None:
        self.planner, self.pp, self.name = planner, pp, name
        self.started, self.deadline = started, deadline
        self.validate_seconds = 0.0
        self.validation_ran_out = False
        self.notes: list[str] = []

    def left(self) -> float:
        return self.deadline - time.perf_counter()

    def result(self, status: PlanStatus, message: str = "", **fields: Any) -> PlanResult:
        return PlanResult(
            status,
            self.name,
            seconds=time.perf_counter() - self.started,
            message=message,
            validate_seconds=self.validate_seconds,
            search=self.planner.search.name if self.name.startswith(FAST_DOWNWARD) else "",
            notes=list(self.notes),
            source=self.pp,
            **fields,
        )

    def timed_out(self, why: str = "") -> PlanResult:
        text = f"{self.name} found no {'validated ' if why else ''}plan in {self.planner.timeout:g} s"
        return self.result(PlanStatus.TIMEOUT, f"{text} ({why})" if why else text)

    def solved(self, steps: list[Step], level: Restriction) -> PlanResult:
        return self.result(
            PlanStatus.SOLVED,
            steps=Planner.ground(self.pp, steps),
            validated=True,
            restriction=level.describe(),
            instances=level.instances,
            actions=steps,
        )

    def check(self, steps: list[Step]) -> str | None:
        """None if ``steps`` are a valid plan of the whole problem, else why not."""
        started = time.perf_counter()
        try:
            verdict = validate(self.pp.model, steps, self.deadline)
        except DeadlineExceeded:
            self.validation_ran_out = True
            raise
        finally:
            self.validate_seconds += time.perf_counter() - started
        return None if verdict.valid else verdict.reason

    def fast_downward(self) -> PlanResult:
        search = self.planner.search
        if self.planner.params:
            unknown = ", ".join(sorted(self.planner.params))
            raise PlannerCrashed(
                self.name, f"unknown parameter(s) {unknown} (it takes a search and translator options)"
            )
        model = self.pp.model
        levels = restrictions(model, self.deadline) if search.restrict else iter([full(model)])
        for level in levels:
            if self.left() <= 0:
                return self.timed_out()
            run = fast_downward.run(
                pddl_text(model, level, without_axioms=not search.axioms, split_goal=True),
                list(search.arguments),
                self.left(),
                translate_options=self.planner.translate_options,
            )
            outcome = fast_downward.Outcome
            if run.outcome is outcome.SOLVED:
                reason = ""
                for steps in reversed(run.plans):  # an anytime search's best plan is its last
                    why = self.check(steps)
                    if why is None:
                        return self.solved(steps, level)
                    reason = why
                if level.allowed is None:
                    raise PlannerCrashed(self.name, f"returned a plan the validator rejects ({reason})")
                self.notes.append(f"{level.level}: its plan is not valid in the whole problem ({reason})")
                continue
            if run.outcome is outcome.TIMEOUT:
                return self.timed_out()
            if run.outcome in (outcome.UNSOLVABLE, outcome.EXHAUSTED):
                if level.allowed is None:
                    how = "proved" if run.outcome is outcome.UNSOLVABLE else "searched everything and found"
                    return self.result(PlanStatus.UNSOLVABLE, f"{self.name} {how} no plan")
                self.notes.append(f"{level.level}: no plan ({level.describe()})")
                continue
            detail = " ".join(run.log.split())[-400:]
            raise PlannerCrashed(self.name, f"ended with exit code {run.exit_code}{': ' + detail if detail else ''}")
        raise AssertionError("the last sub-problem is the whole problem")  # pragma: no cover

    def pyperplan(self) -> PlanResult:
        pp, name = self.pp, self.name
        problem, back = _compile_for_pyperplan(pp)
        try:
            engine = pp.environment.factory.OneshotPlanner(name=name, params=self.planner.params or None)
        except Exception as exc:  # an engine that cannot even be built
            raise PlannerCrashed(name, f"cannot start: {type(exc).__name__}: {exc}") from exc
        with engine:
            result = self.planner._run(engine, name, problem, max(self.left(), 0.001))
        status = result.status
        if status in (PlanGenerationResultStatus.SOLVED_SATISFICING, PlanGenerationResultStatus.SOLVED_OPTIMALLY):
            plan = result.plan
            for compiled in reversed(back):
                plan = plan.replace_action_instances(compiled.map_back_action_instance)
            steps = [(ai.action.name, tuple(a.object().name for a in ai.actual_parameters)) for ai in plan.actions]
            why = self.check(steps)
            if why is not None:
                raise PlannerCrashed(name, f"returned a plan the validator rejects ({why})")
            return self.solved(steps, full(pp.model))
        if status in (PlanGenerationResultStatus.UNSOLVABLE_PROVEN, PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY):
            how = (
                "proved" if status is PlanGenerationResultStatus.UNSOLVABLE_PROVEN else "searched everything and found"
            )
            return self.result(PlanStatus.UNSOLVABLE, f"{name} {how} no plan")
        if status is PlanGenerationResultStatus.TIMEOUT:
            return self.timed_out()
        logs = " ".join(getattr(m, "message", str(m)) for m in (result.log_messages or ()))[-400:]
        raise PlannerCrashed(name, f"ended with {status.name}{': ' + logs if logs else ''}")


@dataclass
class _Outcome:
    """What an engine run in a child process returned (its plan rebuilt on this side)."""

    status: PlanGenerationResultStatus
    plan: SequentialPlan | None = None
    log_messages: tuple[Any, ...] = ()


def _solve_in_child(engine: Any, problem: Any, sender: Any) -> None:
    """Solve in a forked process and send back the status and the plan as names."""
    try:
        result = engine.solve(problem)
        steps = None
        if result.plan is not None:
            steps = [
                (ai.action.name, [arg.object().name for arg in ai.actual_parameters]) for ai in result.plan.actions
            ]
        logs = [getattr(m, "message", str(m)) for m in (result.log_messages or ())]
        sender.send(("ok", result.status.value, steps, logs))
    except BaseException as exc:  # the parent reports it as a crash naming the planner
        sender.send(("error", f"{type(exc).__name__}: {exc}", None, []))
    finally:
        sender.close()


def _compile_for_pyperplan(pp: PlanningProblem) -> tuple[Any, list[Any]]:
    """The problem without quantifiers, disjunctions and negative conditions (what pyperplan
    cannot read), and the compilation results to map its plan back."""
    problem, results = pp.problem, []
    for kind, features in (
        (CompilationKind.QUANTIFIERS_REMOVING, ("EXISTENTIAL_CONDITIONS", "UNIVERSAL_CONDITIONS")),
        (CompilationKind.DISJUNCTIVE_CONDITIONS_REMOVING, ("DISJUNCTIVE_CONDITIONS",)),
        (CompilationKind.NEGATIVE_CONDITIONS_REMOVING, ("NEGATIVE_CONDITIONS",)),
    ):
        kind_now = problem.kind
        if not any(getattr(kind_now, "has_" + f.lower())() for f in features):
            continue
        try:
            with pp.environment.factory.Compiler(problem_kind=problem.kind, compilation_kind=kind) as compiler:
                compiled = compiler.compile(problem, kind)
        except Exception as exc:
            raise PlannerCrashed(PYPERPLAN, f"cannot compile the problem for it ({kind.name}): {exc}") from exc
        results.append(compiled)
        problem = compiled.problem
    return problem, results
