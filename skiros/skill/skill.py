"""Skill implementations: leaf skills with a lifecycle, compound skills that expand.

An implementation names its OWL description by IRI (``description = "common:Wait"``).
The framework grounds its parameters, checks its conditions and reports typed
results; the implementation only does the work::

    class Wait(Skill):
        description = "common:Wait"

        def on_start(self):
            self.until = self.clock.now() + self.params["duration"]

        def tick(self):
            if self.clock.now() >= self.until:
                return self.success("waited")
            return self.running(progress=...)

A leaf skill whose ``tick`` blocks (a slow computation, a synchronous driver call) sets
``blocking = True``: each ``tick`` then runs in a worker thread and the tree sees RUNNING
until it returns, so neither its own tree nor any other tree stalls. A stopped skill's
worker is waited for (``stop_timeout``) before ``on_preempt`` or ``on_end`` runs.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, ClassVar, Protocol

from skiros.core.clock import Clock, WallClock
from skiros.skill.result import Outcome, SkillResult, Status
from skiros.skill.tree_spec import Node
from skiros.world import WorldModel


class Primitives(Protocol):
    """The robot's primitives as skills ask for them by name (a ``PrimitiveManager``).

    Skills see this protocol, not the primitive manager, which imports the device layer.
    """

    def get(self, name: str) -> Any:
        """The primitive registered as ``name``; its type is its plugin's, whose methods the skill calls.
        Raises ``PrimitiveError`` when there is none."""
        ...

    def names(self) -> list[str]:
        """The names of the primitives offered."""
        ...


@dataclass
class SkillContext:
    """What every skill of a manager can use: the world model, the clock, primitives, a logger."""

    wm: WorldModel
    clock: Clock = field(default_factory=WallClock)
    primitives: Primitives | None = None
    robot: str | None = None
    log: logging.Logger = field(default_factory=lambda: logging.getLogger("skiros.skill"))


class SkillBase:
    """Common to leaf and compound skills."""

    #: IRI or prefixed name of the skill class in the ontology
    description: ClassVar[str] = ""

    def __init__(self, ctx: SkillContext, params: dict[str, Any]) -> None:
        self.ctx = ctx
        self.wm = ctx.wm
        self.clock = ctx.clock
        self.params = params
        self.log = ctx.log


class Skill(SkillBase):
    """A leaf skill: ``on_start``, then ``tick`` until it returns success or failure,
    then ``on_end`` — or ``on_preempt`` when stopped from outside."""

    #: run each ``tick`` in a worker thread (for skills that block)
    blocking: ClassVar[bool] = False

    #: set when the skill is stopped from outside (or fails) while a blocking ``tick`` runs
    preempt_requested: bool = False

    #: seconds (wall time) a stopped skill's blocking ``tick`` is waited for before ``on_end`` or
    #: ``on_preempt`` runs; a ``tick`` that blocks should return soon after ``preempt_requested``
    stop_timeout: ClassVar[float] = 5.0

    def on_start(self) -> Outcome | None:
        """Called once when the skill starts, after grounding and pre-conditions."""
        return None

    def tick(self) -> Outcome:
        """One step of work: return :meth:`running`, :meth:`success` or :meth:`failure`."""
        return self.success()

    def on_end(self, result: SkillResult) -> None:
        """Called once when the skill finished (success or failure, hold violations included)."""

    def on_preempt(self) -> None:
        """Called instead of ``on_end`` when a parent, a timeout or the manager stops the skill."""

    # results
    def success(self, message: str = "") -> Outcome:
        """The skill did its job (the framework then checks the post-conditions)."""
        return Outcome(Status.SUCCESS, message, 1.0) if message else _SUCCESS

    def running(self, message: str = "", progress: float | None = None) -> Outcome:
        """Not done yet; ``progress`` in [0, 1] when the skill can tell."""
        return Outcome(Status.RUNNING, message, progress) if message or progress is not None else _RUNNING

    def failure(self, message: str) -> Outcome:
        """The skill could not do its job (an EXECUTION failure)."""
        return Outcome(Status.FAILURE, message)


_SUCCESS = Outcome(Status.SUCCESS, "", 1.0)
_RUNNING = Outcome(Status.RUNNING)


class CompoundSkill(SkillBase):
    """A skill made of other skills: :meth:`expand` returns the subtree (see ``tree_spec``).

    Children take their parameters from this skill's parameters through remaps; values a
    child infers are written back through the same remap, so the next sibling sees them.
    """

    def expand(self) -> Node:
        raise NotImplementedError


def skills_in(module: ModuleType) -> list[type[Skill] | type[CompoundSkill]]:
    """The skill classes ``module`` defines (not those it imports), in the order it writes them:
    what a plugin's ``skiros_skills`` hook returns, so that a class added to the module is offered
    without a list to keep up to date (``skiros new skill`` relies on it)."""
    found: list[type[Skill] | type[CompoundSkill]] = []
    for value in vars(module).values():
        if (
            isinstance(value, type)
            and issubclass(value, (Skill, CompoundSkill))
            and value not in (Skill, CompoundSkill)
            and value.__module__ == module.__name__
        ):
            found.append(value)
    return found
