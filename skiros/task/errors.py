"""The task layer's base error: a task file, a goal, a planner or a trace that cannot be
used, said with the file, line and key path where that is known."""

from __future__ import annotations

from skiros.core.errors import SkirosError


class TaskError(SkirosError):
    """Base class of the task layer's errors (``TaskFileError``, ``GoalError``,
    ``PlannerError``, ``TraceError``)."""
