"""py_trees behaviours that run skills under the framework's contract.

:class:`LeafSkillBehaviour` and :class:`CompoundSkillBehaviour` ground parameters and
check pre-conditions when they start, hold-conditions on every tick (before the work),
and post-conditions after success; every outcome is a typed
:class:`~skiros.skill.result.SkillResult` handed to a recorder. :class:`ClockTimeout` and
:class:`RepeatUntil` are decorators that py_trees does not have in this form (py_trees'
Timeout reads the wall clock; ours reads the manager's clock, simulated or not).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from typing import Any, Protocol

import py_trees
from py_trees.common import Status as PtStatus

from skiros.skill.conditions import first_failure
from skiros.skill.description import ParameterUsage, SkillDescription
from skiros.skill.grounding import ground
from skiros.skill.result import FailureKind, Outcome, SkillResult, Status
from skiros.skill.scope import Scope
from skiros.skill.skill import CompoundSkill, Skill, SkillContext


class Recorder(Protocol):
    """Receives skill starts and results (the task layer writes them to the trace)."""

    def skill_started(self, node: SkillRunner, params: dict[str, Any]) -> None: ...

    def skill_finished(self, node: SkillRunner, result: SkillResult) -> None: ...


class NullRecorder:
    def skill_started(self, node: SkillRunner, params: dict[str, Any]) -> None:
        pass

    def skill_finished(self, node: SkillRunner, result: SkillResult) -> None:
        pass


class SkillRunner:
    """The parameter and condition handling shared by leaf and compound behaviours."""

    description: SkillDescription
    ctx: SkillContext
    given: dict[str, Any]
    remap: dict[str, str]
    scope: Scope
    recorder: Recorder
    result: SkillResult | None
    params: dict[str, Any]

    def _setup(
        self,
        description: SkillDescription,
        ctx: SkillContext,
        given: dict[str, Any],
        remap: dict[str, str],
        scope: Scope,
        recorder: Recorder,
    ) -> None:
        self.description, self.ctx, self.given, self.remap = description, ctx, given, remap
        self.scope, self.recorder = scope, recorder
        self.result, self.params = None, {}
        self.last_result: SkillResult | None = None
        self._started_with: dict[str, Any] = {}

    @property
    def skill_name(self) -> str:
        return self.ctx.wm.ns.compact(self.description.iri)

    def _inputs(self) -> dict[str, Any]:
        values: dict[str, Any] = {}
        for name, spec in self.description.parameters.items():
            if name in self.given:
                values[name] = self.given[name]
            elif name in self.remap:
                asker = id(self) if spec.usage is ParameterUsage.INFERRED else None
                value = self.scope.get(self.remap[name], asker)
                if value is not None:
                    values[name] = value
            if name not in values and spec.default is not None and spec.usage is not ParameterUsage.INFERRED:
                values[name] = spec.default
        return values

    def _start(self) -> bool:
        """Ground and check pre-conditions; False (with ``self.result`` set) on failure."""
        self.result = None
        inputs = self._inputs()
        self._started_with = dict(inputs)
        grounding = ground(self.description, self.ctx.wm, inputs)
        if grounding.params is None:
            check = grounding.failure
            self._finish(
                FailureKind.PRECONDITION,
                grounding.message,
                check.condition if check else None,
                check.elements if check else (),
                inputs,
            )
            return False
        self.params = grounding.params
        self.recorder.skill_started(self, dict(self.params))
        return True

    def _hold_violated(self) -> bool:
        check = first_failure(self.description.holdconditions, self.ctx.wm, self.params)
        if check is None:
            return False
        self._finish(FailureKind.HOLD, f"hold-condition failed: {check.message}", check.condition, check.elements)
        return True

    def _succeed(self, message: str = "") -> bool:
        """Check post-conditions; write parameters back through the remaps. False on failure."""
        check = first_failure(self.description.postconditions, self.ctx.wm, self.params)
        if check is not None:
            self._finish(
                FailureKind.POSTCONDITION, f"post-condition failed: {check.message}", check.condition, check.elements
            )
            return False
        for name, key in self.remap.items():
            if name not in self.params:
                continue
            value = self.params[name]
            if name in self._started_with and self._started_with[name] == value:
                continue  # read from the scope and unchanged: leave its provenance alone
            spec = self.description.parameters.get(name)
            inferred = spec is not None and spec.usage is ParameterUsage.INFERRED and name not in self._started_with
            self.scope.set(key, value, inferred_by=id(self) if inferred else None)
        self.result = SkillResult(
            self.skill_name, Status.SUCCESS, None, message, params=dict(self.params), progress=1.0
        )
        self.last_result = self.result
        self.recorder.skill_finished(self, self.result)
        return True

    def _finish(
        self,
        kind: FailureKind,
        message: str,
        condition: Any = None,
        elements: tuple[str, ...] = (),
        params: dict[str, Any] | None = None,
    ) -> None:
        self.result = SkillResult(
            self.skill_name,
            Status.FAILURE,
            kind,
            message,
            condition,
            tuple(elements),
            dict(params if params is not None else self.params),
        )
        self.last_result = self.result
        self.recorder.skill_finished(self, self.result)


class LeafSkillBehaviour(SkillRunner, py_trees.behaviour.Behaviour):
    """Runs one leaf :class:`~skiros.skill.skill.Skill`."""

    def __init__(
        self,
        name: str,
        impl: type[Skill],
        description: SkillDescription,
        ctx: SkillContext,
        given: dict[str, Any],
        remap: dict[str, str],
        scope: Scope,
        recorder: Recorder,
    ) -> None:
        py_trees.behaviour.Behaviour.__init__(self, name)
        self._setup(description, ctx, given, remap, scope, recorder)
        self.impl = impl
        self.instance: Skill | None = None
        self.progress: float | None = None
        self._worker: threading.Thread | None = None
        self._worker_outcome: Outcome | BaseException | None = None

    def initialise(self) -> None:
        self.instance, self.progress = None, None
        if not self._start():
            return
        self.instance = self.impl(self.ctx, self.params)
        try:
            outcome = self.instance.on_start()
        except Exception as exc:  # a crashing skill is a typed failure, not a crashed tree
            self._finish(FailureKind.EXECUTION, f"on_start raised {type(exc).__name__}: {exc}")
            return
        if outcome is not None and outcome.status is Status.FAILURE:
            self._finish(FailureKind.EXECUTION, outcome.message)

    def update(self) -> PtStatus:
        if self.result is not None:
            return PtStatus.FAILURE if self.result.status is Status.FAILURE else PtStatus.SUCCESS
        if self._hold_violated():
            return PtStatus.FAILURE
        outcome = self._tick()
        if outcome is None:
            return PtStatus.RUNNING
        if isinstance(outcome, BaseException):
            self._finish(FailureKind.EXECUTION, f"tick raised {type(outcome).__name__}: {outcome}")
            return PtStatus.FAILURE
        self.progress = outcome.progress
        self.feedback_message = outcome.message
        if outcome.status is Status.RUNNING:
            return PtStatus.RUNNING
        if outcome.status is Status.FAILURE:
            self._finish(FailureKind.EXECUTION, outcome.message)
            return PtStatus.FAILURE
        return PtStatus.SUCCESS if self._succeed(outcome.message) else PtStatus.FAILURE

    def _tick(self) -> Outcome | BaseException | None:
        assert self.instance is not None
        if not self.impl.blocking:
            try:
                return self.instance.tick()
            except Exception as exc:
                return exc
        if self._worker is None:
            instance = self.instance

            def work() -> None:
                try:
                    self._worker_outcome = instance.tick()
                except BaseException as exc:  # handed back to the ticking thread
                    self._worker_outcome = exc

            self._worker_outcome = None
            self._worker = threading.Thread(target=work, name=f"skill-{self.name}", daemon=True)
            self._worker.start()
            return None
        if self._worker.is_alive():
            return None
        self._worker = None
        outcome = self._worker_outcome
        if isinstance(outcome, Outcome) and outcome.status is Status.RUNNING:
            return outcome  # next tick starts the worker again
        return outcome

    def terminate(self, new_status: PtStatus) -> None:
        if self.instance is None:
            return
        instance, self.instance = self.instance, None
        if new_status == PtStatus.INVALID:
            instance.preempt_requested = True
            if self.result is None:
                self._finish(FailureKind.PREEMPTED, "preempted")
            try:
                instance.on_preempt()
            except Exception as exc:
                self.ctx.log.exception("on_preempt of %s raised: %s", self.skill_name, exc)
            return
        try:
            instance.on_end(self.result or SkillResult(self.skill_name, Status.SUCCESS))
        except Exception as exc:
            self.ctx.log.exception("on_end of %s raised: %s", self.skill_name, exc)


class CompoundSkillBehaviour(SkillRunner, py_trees.decorators.Decorator):
    """Runs a :class:`~skiros.skill.skill.CompoundSkill`: its own conditions around its subtree."""

    def __init__(
        self,
        name: str,
        child: py_trees.behaviour.Behaviour,
        impl: type[CompoundSkill],
        description: SkillDescription,
        ctx: SkillContext,
        given: dict[str, Any],
        remap: dict[str, str],
        scope: Scope,
        inner: Scope,
        recorder: Recorder,
    ) -> None:
        py_trees.decorators.Decorator.__init__(self, name=name, child=child)
        self._setup(description, ctx, given, remap, scope, recorder)
        self.impl, self.inner = impl, inner

    def initialise(self) -> None:
        if self._start():
            for key, value in self.params.items():
                self.inner.set(key, value)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.status != PtStatus.RUNNING:
            self.initialise()
        if self.result is None and self._hold_violated():
            pass
        if self.result is not None:
            self.stop(PtStatus.FAILURE)
            yield self
            return
        yield from self.decorated.tick()
        new_status = self.update()
        if new_status != PtStatus.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def update(self) -> PtStatus:
        status = self.decorated.status
        if status == PtStatus.FAILURE:
            child = _last_failure(self.decorated)
            kind = child.kind if child and child.kind else FailureKind.EXECUTION
            self._finish(
                kind,
                f"child failed: {child}" if child else "child failed",
                child.condition if child else None,
                child.elements if child else (),
            )
            return PtStatus.FAILURE
        if status == PtStatus.SUCCESS:
            for key in self.params:
                value = self.inner.get(key)
                if value is not None:
                    self.params[key] = value
            return PtStatus.SUCCESS if self._succeed() else PtStatus.FAILURE
        return PtStatus.RUNNING

    def terminate(self, new_status: PtStatus) -> None:
        if new_status == PtStatus.INVALID and self.result is None and self.params:
            self._finish(FailureKind.PREEMPTED, "preempted")


def _last_failure(root: py_trees.behaviour.Behaviour) -> SkillResult | None:
    """The most specific failed skill result below ``root`` (depth first, last wins)."""
    found = None
    for node in root.iterate():
        result = node.last_result if isinstance(node, SkillRunner) and node is not root else None
        if result is not None and result.status is Status.FAILURE and node.status == PtStatus.FAILURE:
            found = result
    return found


class ClockTimeout(py_trees.decorators.Decorator):
    """Fails (and preempts the child) when the child runs longer than ``seconds`` of the clock."""

    def __init__(
        self, name: str, child: py_trees.behaviour.Behaviour, seconds: float, ctx: SkillContext, recorder: Recorder
    ) -> None:
        super().__init__(name=name, child=child)
        self.seconds, self.ctx, self.recorder = seconds, ctx, recorder
        self.deadline = 0.0
        self.timed_out = False

    def initialise(self) -> None:
        self.deadline = self.ctx.clock.now() + self.seconds
        self.timed_out = False

    def update(self) -> PtStatus:
        if self.decorated.status == PtStatus.RUNNING and self.ctx.clock.now() >= self.deadline:
            self.timed_out = True
            self.feedback_message = f"timed out after {self.seconds} s"
            self.decorated.stop(PtStatus.INVALID)
            return PtStatus.FAILURE
        return self.decorated.status


class RepeatUntil(py_trees.decorators.Decorator):
    """Re-runs the child until it ends with ``until``; then SUCCESS. FAILURE after ``max_repeats``."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, until: str, max_repeats: int | None) -> None:
        super().__init__(name=name, child=child)
        self.until = PtStatus.SUCCESS if until == "success" else PtStatus.FAILURE
        self.max_repeats = max_repeats
        self.count = 0

    def initialise(self) -> None:
        self.count = 0

    def update(self) -> PtStatus:
        status = self.decorated.status
        if status == PtStatus.RUNNING:
            return PtStatus.RUNNING
        if status == self.until:
            return PtStatus.SUCCESS
        self.count += 1
        if self.max_repeats is not None and self.count >= self.max_repeats:
            self.feedback_message = f"gave up after {self.count} repeats"
            return PtStatus.FAILURE
        return PtStatus.RUNNING
