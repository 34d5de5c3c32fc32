"""Typed skill results: what happened, which condition failed, which elements were involved."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from skiros.skill.conditions import Condition


class Status(StrEnum):
    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"


class FailureKind(StrEnum):
    """Why a skill failed, so the task manager can act on it."""

    PRECONDITION = "precondition"  # a pre-condition was false at start (or no grounding satisfied them)
    HOLD = "hold"  # a hold-condition became false while running
    POSTCONDITION = "postcondition"  # the skill said success but a post-condition is false
    EXECUTION = "execution"  # the skill itself reported failure or raised
    PREEMPTED = "preempted"  # stopped from outside
    TIMEOUT = "timeout"  # a timeout decorator stopped it


@dataclass(frozen=True)
class Outcome:
    """What a leaf skill's ``tick`` returns."""

    status: Status
    message: str = ""
    progress: float | None = None


@dataclass(frozen=True)
class SkillResult:
    """The result of one skill run, as the framework reports it."""

    skill: str
    status: Status
    kind: FailureKind | None = None
    message: str = ""
    condition: Condition | None = None
    elements: tuple[str, ...] = ()
    params: dict[str, Any] = field(default_factory=dict)
    progress: float | None = None

    @property
    def ok(self) -> bool:
        return self.status is Status.SUCCESS

    def __str__(self) -> str:
        if self.status is Status.SUCCESS:
            return f"{self.skill}: success{f' ({self.message})' if self.message else ''}"
        kind = f" [{self.kind.value}]" if self.kind else ""
        return f"{self.skill}: {self.status.value}{kind} {self.message}".rstrip()
