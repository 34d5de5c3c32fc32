"""What the task manager needs of a skill manager, in this process or in another.

:class:`SkillManagerHandle` is what a :class:`~skiros.task.TaskManager` holds. A
:class:`~skiros.skill.SkillManager` of this process is one: its skills run inside the task's
tree, on the task's clock, with the manager's primitives. A proxy of a skill manager that runs in
another process (``skiros skills serve``) is one too, and also a :class:`DispatchingSkillManager`:
each of its skills becomes a step of the task's tree that starts the skill over there and follows
what its manager reports (:mod:`skiros.task.dispatched_step`) — the grounded parameters, progress,
and the typed result at the end — and that pauses, resumes and preempts it.

The task layer knows these protocols only, never the network: the proxies live in the remote
layer above it, which implements them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from skiros.skill.builder import SkillEntry
from skiros.skill.result import SkillResult, Status
from skiros.skill.skill import SkillContext
from skiros.world import WorldModel


class SkillManagerHandle(Protocol):
    """A skill manager as the task manager uses it."""

    @property
    def wm(self) -> WorldModel:
        """The world its skills work on (the task manager's own)."""
        ...

    @property
    def subsystem(self) -> str:
        """Its subsystem (``arm``, ``base``…), unique among a task manager's skill managers."""
        ...

    @property
    def robot(self) -> str | None:
        """The robot it belongs to (an IRI), if any."""
        ...

    @property
    def ctx(self) -> SkillContext:
        """Its skills' context here: the world, the clock, its primitives (None when they are elsewhere)."""
        ...

    def skills(self) -> list[SkillEntry]:
        """The skills it offers now (a manager that went away offers none)."""
        ...


@dataclass(frozen=True)
class SkillUpdate:
    """A dispatched skill as its manager last reported it.

    ``started``: grounded, its pre-conditions held, and running (``params`` are then the grounded
    values); ``result`` is its own typed result once ``status`` is no longer RUNNING, and
    ``cause`` the deepest failed skill below it (a compound skill's child), if that is another."""

    status: Status = Status.RUNNING
    started: bool = False
    params: dict[str, Any] = field(default_factory=dict)
    progress: float | None = None
    message: str = ""
    result: SkillResult | None = None
    cause: SkillResult | None = None


class SkillCall(Protocol):
    """One skill started on a skill manager of another process."""

    def update(self) -> SkillUpdate:
        """The latest report (does not wait)."""
        ...

    def pause(self) -> None:
        """Stop ticking it until :meth:`resume` (it stays running)."""
        ...

    def resume(self) -> None: ...

    def preempt(self) -> None:
        """Stop it: it ends PREEMPTED over there (its reservations released)."""
        ...


@runtime_checkable
class DispatchingSkillManager(SkillManagerHandle, Protocol):
    """A skill manager whose skills run in its own process: the task's tree dispatches them."""

    def dispatch(self, skill: str, params: Mapping[str, Any]) -> SkillCall:
        """Start ``skill`` (an IRI) with ``params``: the values given or read through remaps; the
        manager grounds the inferred ones and checks the conditions. Never raises: a manager that
        cannot start it returns a call that already failed, saying why."""
        ...


__all__ = ["DispatchingSkillManager", "SkillCall", "SkillManagerHandle", "SkillUpdate"]
