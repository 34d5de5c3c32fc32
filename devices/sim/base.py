"""The simulated mobile base: kinematic, moves the robot and everything mounted on it.

The base drives along straight segments at a maximum speed and turn rate as the physics
steps: each step it moves its frame (the robot frame of the world model: the nearest
``skiros:Robot`` above the base element) and rigidly carries the bodies mounted on it (the arm
with its gripper, the chassis, the kitting box, and whatever rests on or is held by them).
Only the planar pose changes (x, y, yaw). Touching a static obstacle stops it with a failure.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from devices.sim.world import SimWorld
from skiros.device.interfaces import MobileBase, Motion, MotionStatus
from skiros.world.pose import Pose


def _yaw(pose: Pose) -> float:
    return pose.rpy()[2]


def _planar(x: float, y: float, yaw: float, z: float) -> Pose:
    return Pose.from_xyz_rpy(x, y, z, 0.0, 0.0, yaw)


@dataclass
class _Segment:
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    duration: float


@dataclass
class _Drive:
    motion: Motion
    segments: list[_Segment]
    t0: float
    total: float


class SimMobileBase(MobileBase):
    """A kinematic base for a :class:`~devices.sim.world.SimWorld`.

    ``frame_pose`` is the pose of the carried frame at build time; ``carried`` are the bodies
    that move rigidly with it (the sim adds bodies resting on or held by them as it goes).
    """

    def __init__(
        self,
        name: str,
        world: SimWorld,
        frame_pose: Pose,
        carried: set[int],
        *,
        max_speed: float = 0.5,
        max_turn_rate: float = 1.0,
        obstacles_check: bool = True,
    ) -> None:
        super().__init__(name)
        self.world = world
        self.max_speed = max_speed
        self.max_turn_rate = max_turn_rate
        self.carried = set(carried)
        self.obstacles_check = obstacles_check
        self._z = frame_pose.position[2]
        self._state = (frame_pose.position[0], frame_pose.position[1], _yaw(frame_pose))
        self._pose = frame_pose
        self._drive: _Drive | None = None
        world.add_listener(self)

    # -- MobileBase interface -----------------------------------------------------------
    def pose(self) -> Pose:
        """The pose of the robot frame in the world now."""
        return self._pose

    def go_to(self, pose: Pose) -> Motion:
        """Drive straight to ``pose`` (x, y, yaw; z, roll and pitch are ignored)."""
        return self.follow_path([pose])

    def follow_path(self, poses: list[Pose]) -> Motion:
        """Drive through ``poses`` along straight segments (position and heading interpolated)."""
        if not poses:
            return Motion(MotionStatus.SUCCEEDED, "empty path", progress=1.0)
        with self.world.lock:
            if self._drive is not None and not self._drive.motion.done:
                self._drive.motion.status = MotionStatus.STOPPED
                self._drive.motion.message = "preempted by a new path"
            segments = []
            current = self._state
            for target in poses:
                x, y = target.position[0], target.position[1]
                if not all(math.isfinite(v) for v in (*target.position, *target.orientation)):
                    return Motion(MotionStatus.FAILED, f"path pose {target} is not finite")
                yaw = current[2] + _wrap(_yaw(target) - current[2])
                dist = math.hypot(x - current[0], y - current[1])
                duration = max(dist / self.max_speed, abs(yaw - current[2]) / self.max_turn_rate)
                segments.append(_Segment(current, (x, y, yaw), duration))
                current = (x, y, yaw)
            motion = Motion()
            self._drive = _Drive(motion, segments, self.world.time, sum(s.duration for s in segments))
            return motion

    def stop(self) -> None:
        with self.world.lock:
            if self._drive is not None and not self._drive.motion.done:
                self._drive.motion.status = MotionStatus.STOPPED
                self._drive.motion.message = "stopped"

    # -- physics ----------------------------------------------------------------------
    def before_step(self, t: float) -> None:
        drive = self._drive
        if drive is None or drive.motion.done:
            return
        tau = t + self.world.time_step - drive.t0
        state, left = drive.segments[-1].end, tau
        for seg in drive.segments:
            if left <= seg.duration:
                s = left / seg.duration if seg.duration > 0 else 1.0
                state = tuple(a + s * (b - a) for a, b in zip(seg.start, seg.end, strict=True))  # type: ignore[assignment]
                break
            left -= seg.duration
        self._move_to(state)
        drive.motion.progress = min(1.0, tau / drive.total) if drive.total > 0 else 1.0
        if tau >= drive.total:
            drive.motion.status = MotionStatus.SUCCEEDED
            drive.motion.message = "arrived"

    def after_step(self, t: float) -> None:
        drive = self._drive
        if drive is None or drive.motion.done:
            return
        if self.obstacles_check and not drive.motion.done:
            hit = self._obstacle()
            if hit:
                drive.motion.status = MotionStatus.FAILED
                drive.motion.message = f"base collided with {hit}"

    # -- internals --------------------------------------------------------------------
    def _move_to(self, state: tuple[float, float, float]) -> None:
        new = _planar(state[0], state[1], state[2], self._z)
        delta = new * self._pose.inverse()
        world, bc = self.world, self.world.bc
        bodies = set(self.carried)
        for body in self.carried:  # what rests on or is held by the carried bodies moves too
            for c in bc.getContactPoints(bodyA=body):
                other = c[2]
                if other not in self.carried and bc.getDynamicsInfo(other, -1)[0] > 0:
                    bodies.add(other)
        for body in sorted(bodies):
            world.set_body_pose(body, delta * world.body_pose(body))
        self._state = state
        self._pose = new

    def _obstacle(self) -> str:
        """The first static obstacle a carried body penetrates, or '' (AABB test first)."""
        world, bc = self.world, self.world.bc
        boxes: list[tuple[int, tuple[Sequence[float], Sequence[float]]]] = []
        for mine in sorted(self.carried):
            links = range(-1, bc.getNumJoints(mine))
            boxes.extend((mine, bc.getAABB(mine, link)) for link in links)
        for element, body in world.bodies().items():
            if body in self.carried or bc.getDynamicsInfo(body, -1)[0] > 0:
                continue
            lo, hi = bc.getAABB(body, -1)
            near = {mine for mine, (a, b) in boxes if all(a[k] <= hi[k] and b[k] >= lo[k] for k in range(3))}
            for mine in sorted(near):
                if bc.getClosestPoints(mine, body, distance=-0.002):
                    return world.wm.ns.compact(element)
        return ""


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi
