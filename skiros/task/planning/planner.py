"""The planner adapter: unified-planning engines chosen by name or by what the problem needs,
with a timeout, and every plan validated before anything runs.

``fast-downward`` (its binary ships in the ``up-fast-downward`` wheel) is the default;
``pyperplan`` is the pure-Python fallback. ``auto`` takes Fast Downward when it is installed
and supports the problem's kind, else pyperplan. Pyperplan takes only STRIPS with types:
quantifiers, disjunctions and negative conditions are compiled away first with
unified-planning's compilers, and its plan is mapped back to the original actions. It has
no timeout of its own, so it runs in a forked child process that is killed when the time is up.

Fast Downward runs with the translator's invariant synthesis off
(``--invariant-generation-max-candidates 0``): the ``contain`` tree makes the translator
merge each part's "where is it" into one multi-valued variable, and a negated fact of such
a variable (``the gripper holds no part``) becomes a disjunction over its other values,
which grows exponentially with the parts (no plan for 32 parts within 20 s, here, with the
default); with binary variables the same problem plans in a fraction of a second. Its
translator writes ``output.sas`` into the call's own temporary folder, not the working
directory, where two planners (two task managers started in one folder) would overwrite each
other's and read each other's plans.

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
from pathlib import Path
from typing import Any

from unified_planning.engines import CompilationKind, PlanGenerationResultStatus, ValidationResultStatus
from unified_planning.plans import ActionInstance, SequentialPlan

from skiros.task.errors import TaskError
from skiros.task.planning.domain import PlanningSkill
from skiros.task.planning.pddl import PlanningProblem

FAST_DOWNWARD = "fast-downward"
PYPERPLAN = "pyperplan"
PLANNERS = (FAST_DOWNWARD, PYPERPLAN)
DEFAULT_TIMEOUT = 10.0
FD_TRANSLATE_OPTIONS = ["--invariant-generation-max-candidates", "0"]
VALIDATOR = "sequential_plan_validator"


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
    """What the planner said: ``steps`` when solved, else why not (``message``)."""

    status: PlanStatus
    planner: str
    steps: list[PlanStep] = field(default_factory=list)
    seconds: float = 0.0
    validated: bool = False
    message: str = ""
    plan: SequentialPlan | None = None
    #: of ``seconds``: the time the validator took
    validate_seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status is PlanStatus.SOLVED


class Planner:
    """Plans for planning problems (:class:`~skiros.task.planning.pddl.PlanningProblem`): ``name`` is ``auto``, ``fast-downward`` or
    ``pyperplan``; ``timeout`` in seconds of wall time; ``params`` go to the engine."""

    def __init__(self, name: str = "auto", timeout: float = DEFAULT_TIMEOUT, params: dict[str, Any] | None = None):
        if timeout <= 0:
            raise ValueError(f"the planner timeout must be > 0 s, got {timeout}")
        self.name, self.timeout, self.params = name, timeout, dict(params or {})

    def choose(self, pp: PlanningProblem) -> str:
        """The engine to use: the one named, or for ``auto`` the first installed one that can
        take the problem (after compilation, for pyperplan)."""
        engines = pp.environment.factory.engines
        if self.name != "auto":
            if self.name not in engines:
                raise PlannerMissing(
                    self.name, f"not installed (installed planners: {', '.join(p for p in PLANNERS if p in engines)})"
                )
            return self.name
        kind = pp.problem.kind
        if FAST_DOWNWARD in engines and pp.environment.factory.engine(FAST_DOWNWARD).supports(kind):
            return FAST_DOWNWARD
        if PYPERPLAN in engines:
            return PYPERPLAN
        raise PlannerMissing("auto", f"none of {', '.join(PLANNERS)} is installed (pip install up-fast-downward)")

    def solve(self, pp: PlanningProblem) -> PlanResult:
        """Plan, validate the plan against the original problem, and ground it into steps."""
        name = self.choose(pp)
        factory = pp.environment.factory
        problem = pp.problem
        back: list[Any] = []
        started = time.perf_counter()
        if name.startswith(PYPERPLAN):
            problem, back = _compile_for_pyperplan(pp)
        params = dict(self.params)
        if name.startswith(FAST_DOWNWARD):
            params.setdefault("fast_downward_translate_options", FD_TRANSLATE_OPTIONS)
        try:
            if name == FAST_DOWNWARD:
                engine = _fast_downward_in_its_folder(params)
            else:
                engine = factory.OneshotPlanner(name=name, params=params or None)
        except Exception as exc:  # an engine that cannot even be built
            raise PlannerCrashed(name, f"cannot start: {type(exc).__name__}: {exc}") from exc
        with engine:
            result = self._run(engine, name, problem, started)
        status = result.status
        seconds = time.perf_counter() - started
        if status in (PlanGenerationResultStatus.SOLVED_SATISFICING, PlanGenerationResultStatus.SOLVED_OPTIMALLY):
            plan = result.plan
            for compiled in reversed(back):
                plan = plan.replace_action_instances(compiled.map_back_action_instance)
            validated = time.perf_counter()
            self.validate(pp, plan, name)
            seconds = time.perf_counter() - started
            return PlanResult(
                PlanStatus.SOLVED, name, self.ground(pp, plan), seconds, True, "", plan, seconds - (validated - started)
            )
        if status in (PlanGenerationResultStatus.UNSOLVABLE_PROVEN, PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY):
            how = (
                "proved" if status is PlanGenerationResultStatus.UNSOLVABLE_PROVEN else "searched everything and found"
            )
            return PlanResult(PlanStatus.UNSOLVABLE, name, seconds=seconds, message=f"{name} {how} no plan")
        if status is PlanGenerationResultStatus.TIMEOUT:
            return PlanResult(
                PlanStatus.TIMEOUT, name, seconds=seconds, message=f"{name} found no plan in {self.timeout:g} s"
            )
        logs = " ".join(getattr(m, "message", str(m)) for m in (result.log_messages or ()))[-400:]
        raise PlannerCrashed(name, f"ended with {status.name}{': ' + logs if logs else ''}")

    def _run(self, engine: Any, name: str, problem: Any, started: float) -> Any:
        """``engine.solve`` with the timeout. Fast Downward takes the timeout itself; an engine
        that does not (pyperplan) runs in a forked child process that is killed when the time
        is up (where ``fork`` is missing: in a thread that is abandoned)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "cannot establish whether X can solve this"
            if name.startswith(FAST_DOWNWARD):
                try:
                    return engine.solve(problem, timeout=self.timeout)
                except Exception as exc:
                    raise PlannerCrashed(name, f"{type(exc).__name__}: {exc}") from exc
            if "fork" in multiprocessing.get_all_start_methods():
                return self._run_forked(engine, name, problem)
            return self._run_thread(engine, name, problem)

    def _run_forked(self, engine: Any, name: str, problem: Any) -> Any:
        ctx = multiprocessing.get_context("fork")
        receiver, sender = ctx.Pipe(duplex=False)
        child = ctx.Process(target=_solve_in_child, args=(engine, problem, sender), name=f"planner-{name}", daemon=True)
        child.start()
        sender.close()
        try:
            if not receiver.poll(self.timeout):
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

    def _run_thread(self, engine: Any, name: str, problem: Any) -> Any:
        box: dict[str, Any] = {}

        def work() -> None:
            try:
                box["result"] = engine.solve(problem)
            except BaseException as exc:  # reported in the caller's thread
                box["error"] = exc

        worker = threading.Thread(target=work, name=f"planner-{name}", daemon=True)
        worker.start()
        worker.join(self.timeout)
        if worker.is_alive():
            return _Outcome(PlanGenerationResultStatus.TIMEOUT)
        if "error" in box:
            exc = box["error"]
            raise PlannerCrashed(name, f"{type(exc).__name__}: {exc}") from exc
        return box["result"]

    def validate(self, pp: PlanningProblem, plan: SequentialPlan, name: str) -> None:
        """Raise :class:`PlannerCrashed` unless unified-planning's validator accepts ``plan``."""
        with pp.environment.factory.PlanValidator(name=VALIDATOR) as validator:
            check = validator.validate(pp.problem, plan)
        if check.status is not ValidationResultStatus.VALID:
            reason = getattr(check, "reason", None) or check.status.name
            raise PlannerCrashed(name, f"returned a plan the validator rejects ({reason}): {plan}")

    @staticmethod
    def ground(pp: PlanningProblem, plan: SequentialPlan) -> list[PlanStep]:
        steps = []
        for ai in plan.actions:
            skill = pp.skills.skills[ai.action.name]
            values = [pp.objects[arg.object().name] for arg in ai.actual_parameters]
            params = {spec.name: value for spec, value in zip(skill.parameters, values, strict=True)}
            steps.append(PlanStep(skill, params, str(ai)))
        return steps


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


def _fast_downward_in_its_folder(params: dict[str, Any]) -> Any:
    """up-fast-downward's planner, its translator's ``output.sas`` next to the call's plan file (a
    temporary folder of its own) instead of in the working directory."""
    from up_fast_downward import FastDownwardPDDLPlanner  # type: ignore[import-untyped]

    class InItsFolder(FastDownwardPDDLPlanner):
        def _base_cmd(self, plan_filename: str) -> list[str]:
            command: list[str] = super()._base_cmd(plan_filename)
            sas = str(Path(plan_filename).with_name("output.sas"))
            return [*command[:2], "--sas-file", sas, *command[2:]]

    return InItsFolder(**params)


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
