"""A step of a task's tree that runs its skill on a skill manager of another process.

:class:`DispatchedSkillBehaviour` stands in the task's tree where an in-process skill would
stand, and behaves like one for everything around it (composites, remaps, the trace, the
failure diagnosis): when it starts it reads its inputs from the task's scope and dispatches
the skill (:meth:`~skiros.task.skill_managers.DispatchingSkillManager.dispatch`); each tick it
reads the latest report — the grounded parameters, progress, the typed result at the end, its
inferred values written back through the remaps — and a stop from outside (a parent, a timeout,
a preempt of the task) preempts it over there.

The trace records the step as started when it is dispatched, with the parameters sent (its end
has the grounded ones): the world-model changes the skill makes over there reach this process's
replica while the step runs, and are the step's, as a local skill's are.

Where the conditions are evaluated: on the manager that runs the skill, on its replica of the
same world (grounding, pre-conditions and reservations when it starts, hold-conditions on
every tick of its loop, post-conditions after success); this side only checks what it sends
(a required input without a value fails here, as a pre-condition, as it does in-process).
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status as PtStatus

from skiros.skill.behaviour import LeanBehaviour, Recorder, SkillRunner, next_seq
from skiros.skill.description import SkillDescription
from skiros.skill.result import FailureKind, Status
from skiros.skill.scope import Scope
from skiros.skill.skill import SkillContext
from skiros.task.skill_managers import DispatchingSkillManager, SkillCall

_RUNNING, _SUCCESS, _FAILURE, _INVALID = PtStatus.RUNNING, PtStatus.SUCCESS, PtStatus.FAILURE, PtStatus.INVALID


class DispatchedSkillBehaviour(SkillRunner, LeanBehaviour):
    """Runs one skill (leaf or compound) on ``manager``, in its process (see the module docstring)."""

    def __init__(
        self,
        name: str,
        manager: DispatchingSkillManager,
        description: SkillDescription,
        ctx: SkillContext,
        given: dict[str, Any],
        remap: dict[str, str],
        scope: Scope,
        recorder: Recorder,
    ) -> None:
        py_trees.behaviour.Behaviour.__init__(self, name)
        self._setup(description, ctx, given, remap, scope, recorder)
        self._reservation = None  # the manager that runs it reserves, in the transaction that grounds it
        self.manager = manager
        self.call: SkillCall | None = None

    def initialise(self) -> None:
        self.result, self.cause, self._stop_reason = None, None, None
        self.started_seq = next_seq()
        self.progress, self.call = None, None
        inputs, bad = self._inputs()
        if bad is not None:
            self._finish(FailureKind.PRECONDITION, bad[0], None, bad[1], inputs)
            return
        self._started_with, self.params = dict(inputs), dict(inputs)
        self._active = True  # stopped before its manager reports: PREEMPTED, like a skill in this process
        self.recorder.skill_started(self, dict(inputs))
        self.call = self.manager.dispatch(self.description.iri, inputs)

    def update(self) -> PtStatus:
        result = self.result
        if result is not None:
            return _FAILURE if result.status is Status.FAILURE else _SUCCESS
        assert self.call is not None  # dispatched by initialise
        report = self.call.update()
        if report.started:
            self.params = dict(report.params)
        if report.progress is not None:
            self.progress = report.progress
        self.feedback_message = report.message
        if report.status is Status.RUNNING:
            return _RUNNING
        ended = report.result
        if report.status is Status.SUCCESS:
            if ended is not None and ended.params:
                self.params = dict(ended.params)
            self._complete(ended.message if ended is not None else report.message)
            return _SUCCESS
        self.cause = report.cause
        if ended is None:
            self._finish(FailureKind.EXECUTION, report.message or "failed")
        else:
            params = dict(ended.params) if ended.params else None
            self._finish(ended.kind or FailureKind.EXECUTION, ended.message, ended.condition, ended.elements, params)
        return _FAILURE

    def terminate(self, new_status: PtStatus) -> None:
        if new_status is _INVALID and self._active:
            if self.call is not None:
                self.call.preempt()
            self._stopped()

    def pause(self) -> None:
        """Pause it over there (the task's run is paused)."""
        if self._active and self.call is not None:
            self.call.pause()

    def resume(self) -> None:
        if self._active and self.call is not None:
            self.call.resume()


def running_steps(root: py_trees.behaviour.Behaviour) -> list[DispatchedSkillBehaviour]:
    """The dispatched steps below ``root`` whose skills run now."""
    return [n for n in root.iterate() if isinstance(n, DispatchedSkillBehaviour) and n._active]


__all__ = ["DispatchedSkillBehaviour", "running_steps"]
