"""A leaf skill made of steps: motions planned and executed one after another, and actions.

Picking is "move to the pre-grasp, approach, close, lift" — one skill with one set of
conditions, but several motions. :class:`StepSkill` runs a list of :class:`Step` s: a step's
``start`` plans and starts a motion (or acts at once and returns None); ``tick`` polls the
motion; a failed plan or motion fails the skill with the step's name, and so does a motion whose
device stopped answering (no progress for 10 s: :class:`~primitives.motion.watchdog.MotionWatchdog`;
the arm is stopped). After every arm motion
the gripper element's pose follows FK of the measured joints (like the common motion skills).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from primitives.motion.watchdog import MotionWatchdog
from skiros.skill import Outcome, Skill
from skiros.world.pose import Pose


class StepFailed(RuntimeError):
    """A step could not start (no plan, no primitive); the message says why."""


@dataclass
class Step:
    """``start()`` returns a running motion handle (polled until done) or None (done at once)."""

    name: str
    start: Callable[[], Any]
    arm_motion: bool = True
    #: a failure of this step is noted (``self.notes``) and the skill goes on
    optional: bool = False


class Pause:
    """A motion-like handle that is done after ``seconds`` of the skill's clock (fingers
    settling on a part before the gripper's sensing is read)."""

    def __init__(self, clock: Any, seconds: float) -> None:
        self.clock, self.end, self.seconds = clock, clock.now() + seconds, seconds
        self.message, self.progress = "", 0.0

    @property
    def status(self) -> str:
        if self.clock.now() >= self.end:
            self.progress = 1.0
            return "succeeded"
        self.progress = 1.0 - (self.end - self.clock.now()) / self.seconds
        return "running"


def _status(motion: Any) -> str:
    return str(getattr(motion, "status", "failed"))


class StepSkill(Skill):
    """Runs the steps its :meth:`prepare` builds, in order (subclasses implement ``prepare``)."""

    def prim(self, name: str) -> Any:
        if self.ctx.primitives is None:
            raise StepFailed(f"no primitives: {type(self).__name__} needs a robot (run it with a simulation)")
        return self.ctx.primitives.get(name)

    def prepare(self) -> list[Step]:
        raise NotImplementedError

    def on_start(self) -> Outcome | None:
        self._motion: Any = None
        self._index = -1
        self.notes: list[str] = []
        self.robot_time0 = self.clock.now()
        self._watchdog = MotionWatchdog(self.clock.now)
        try:
            self._steps = self.prepare()
        except (LookupError, StepFailed, ValueError) as exc:
            return self.failure(str(exc))
        return None

    def tick(self) -> Outcome:
        while True:
            if self._motion is not None:
                status = _status(self._motion)
                step = self._steps[self._index]
                if status == "running":
                    silent = self._watchdog.silent(self._motion)
                    if silent is None:
                        return self.running(f"{step.name}: {self._motion.message}", progress=self._progress())
                    self.stop_motion()
                    return self.failure(f"{step.name}: {silent}")
                if step.arm_motion:
                    self.update_gripper_pose()
                if status != "succeeded":
                    if not step.optional:
                        return self.failure(f"{step.name}: motion {status}: {self._motion.message}")
                    self.notes.append(f"{step.name} stopped: {self._motion.message}")
                self._motion = None
            self._index += 1
            if self._index >= len(self._steps):
                return self.finish()
            step = self._steps[self._index]
            try:
                self._motion = step.start()
            except (LookupError, StepFailed, ValueError) as exc:
                if not step.optional:
                    return self.failure(f"{step.name}: {exc}")
                self.notes.append(f"{step.name} skipped: {exc}")
                self._motion = None

    def finish(self) -> Outcome:
        return self.success()

    def on_preempt(self) -> None:
        motion = getattr(self, "_motion", None)
        if motion is not None and _status(motion) == "running":
            self.stop_motion()

    def stop_motion(self) -> None:
        """Stop the arm where it is and put the gripper element where FK says it is."""
        arm = self.prim("library_motion").arm
        if arm is not None:
            arm.stop()
        self.update_gripper_pose()

    def _progress(self) -> float:
        n = max(1, len(self._steps))
        inner = float(getattr(self._motion, "progress", 0.0) or 0.0)
        return min(1.0, (self._index + inner) / n)

    # -- helpers shared by the kitting skills ------------------------------------------------
    def update_gripper_pose(self) -> None:
        """The gripper element's pose (in the arm's frame) from FK of the measured joints."""
        arm, gripper = self.params.get("arm"), self.params.get("gripper")
        if not arm or not gripper:
            return
        prim = self.prim("library_motion")
        pose = prim.robot.fk(prim.current(None))
        with self.wm.transaction() as tx:
            tx.set_pose(gripper, pose, frame=arm)

    def in_arm_frame(self, world_pose: Pose) -> Pose:
        return self.wm.pose_of(self.params["arm"]).inverse() * world_pose

    def execute(self, prim: Any, plan: Any, what: str, *, tracking_tolerance: float = 0.05) -> Any:
        """Start a planned motion or raise :class:`StepFailed` with the planner's reason."""
        if not plan.ok:
            raise StepFailed(f"no motion to {what} ({plan.failure}): {plan.message}")
        if plan.trajectory is None or len(plan.trajectory.times) < 2 or plan.trajectory.duration <= 0.0:
            return None
        return prim.execute(plan, tracking_tolerance=tracking_tolerance)
