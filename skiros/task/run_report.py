"""What a task run reports: the result at its end (:class:`TaskReport`) and a live view while it
runs (:class:`TaskProgress`, handed to ``on_tick`` callbacks)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from py_trees.common import Status as PtStatus

from skiros.skill.behaviour import SkillRunner
from skiros.skill.result import SkillResult, Status
from skiros.task.task_tree import BuiltTask
from skiros.task.trace import TraceRecorder

if TYPE_CHECKING:
    from skiros.task.planning.executor import GoalHandle


@dataclass
class TaskReport:
    """What a run did: its status, the failure that ended it, and how long it took."""

    task: str
    status: Status
    failure: SkillResult | None
    ticks: int
    sim_seconds: float
    wall_seconds: float
    trace: Path | None
    seed: int | None = None
    #: the task variables at the end (what the skills filled in)
    params: dict[str, Any] = field(default_factory=dict)
    #: skill runs: started, succeeded, failed, preempted
    skills: dict[str, int] = field(default_factory=dict)
    #: a goal-state task's request: its plans, their runs and how it ended (else None)
    goal: GoalHandle | None = None

    @property
    def ok(self) -> bool:
        return self.status is Status.SUCCESS


@dataclass(frozen=True)
class RunningSkill:
    skill: str
    node: str
    progress: float | None
    message: str


class TaskProgress:
    """A live view of a run, handed to ``on_tick`` callbacks (computed on demand: cheap if unused)."""

    def __init__(self, built: BuiltTask, recorder: TraceRecorder) -> None:
        self.built, self.recorder = built, recorder
        self.ticks = 0

    @property
    def sim_time(self) -> float:
        return self.recorder.sim_time()

    @property
    def wall_time(self) -> float:
        return self.recorder.wall_time()

    def running(self) -> list[RunningSkill]:
        """The skills running now, outermost first."""
        return [
            RunningSkill(n.skill_name, n.name, getattr(n, "progress", None), n.feedback_message or "")
            for n in self.built.root.iterate()
            if isinstance(n, SkillRunner) and n.status == PtStatus.RUNNING
        ]
