"""Generic decorators of skill trees that py_trees does not have in this form.

:class:`ClockTimeout` reads the manager's clock (simulated or not; py_trees' ``Timeout`` reads
the wall clock) and gives the skills it stops a TIMEOUT result; :class:`RepeatUntil` re-runs its
child until it ends one way (``repeat_until`` of a task file).
"""

from __future__ import annotations

from collections.abc import Iterator

import py_trees
from py_trees.common import Status as PtStatus

from skiros.skill.behaviour import Recorder, mark_stop
from skiros.skill.result import FailureKind
from skiros.skill.skill import SkillContext

_RUNNING, _SUCCESS, _FAILURE, _INVALID = PtStatus.RUNNING, PtStatus.SUCCESS, PtStatus.FAILURE, PtStatus.INVALID


class ClockTimeout(py_trees.decorators.Decorator):
    """Fails when the child runs ``seconds`` or longer by the manager's clock.

    The running skills below get ``on_preempt`` and a TIMEOUT result (not PREEMPTED:
    the task manager can tell a timeout from a stop from outside).
    """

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

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.status is not _RUNNING:
            self.initialise()
        if not self._expired():  # past the deadline a running child is not ticked again
            yield from self.decorated.tick()
        new_status = self.update()
        if new_status is not _RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def _expired(self) -> bool:
        return self.decorated.status is _RUNNING and self.ctx.clock.now() >= self.deadline

    def update(self) -> PtStatus:
        if self._expired():
            self.timed_out = True
            self.feedback_message = f"timed out after {self.seconds:g} s"
            mark_stop(self.decorated, FailureKind.TIMEOUT, self.feedback_message)
            self.decorated.stop(_INVALID)
            return _FAILURE
        return self.decorated.status


class RepeatUntil(py_trees.decorators.Decorator):
    """Re-runs the child until it ends with ``until``; then SUCCESS. FAILURE after ``max_repeats``
    runs that ended otherwise. Each new run starts on the next tick."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, until: str, max_repeats: int | None) -> None:
        super().__init__(name=name, child=child)
        self.until = _SUCCESS if until == "success" else _FAILURE
        self.max_repeats = max_repeats
        self.count = 0

    def initialise(self) -> None:
        self.count = 0

    def update(self) -> PtStatus:
        status = self.decorated.status
        if status is _RUNNING:
            return _RUNNING
        if status is self.until:
            return _SUCCESS
        self.count += 1
        if self.max_repeats is not None and self.count >= self.max_repeats:
            self.feedback_message = f"gave up after {self.count} repeats"
            return _FAILURE
        return _RUNNING
