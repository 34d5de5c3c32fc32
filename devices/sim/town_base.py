"""A Husky-class differential-drive base, kinematic, for the town (:mod:`devices.sim.town_sim`).

It follows a path of waypoints as a unicycle: it turns on the spot toward the next waypoint when
the heading error exceeds ``turn_in_place`` (rad), else drives at up to ``max_speed`` (scaled by
the cosine of the heading error) while steering proportionally, within ``max_turn_rate``. A waypoint
is passed when the base is within ``waypoint_tolerance``. Each integration step the footprint (a
disc of ``radius``) is checked against the town's obstacles (ground truth of the simulator): on
contact the motion fails naming the obstacle, and the base stays where it touched. The pose is
what the base reports (perfect localization, as a GPS/INS would give outdoors); :attr:`SimDiffDriveBase.trail` is
the driven path, for scoring.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from skiros.device.interfaces import MobileBase, Motion, MotionStatus
from skiros.world.pose import Pose


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclass
class _Drive:
    motion: Motion
    waypoints: list[tuple[float, float]]
    final_yaw: float | None
    index: int = 0
    length: float = 0.0
    done_length: float = 0.0


@dataclass
class BaseState:
    x: float
    y: float
    yaw: float
    odometer: float = 0.0
    trail: list[tuple[float, float, float, float]] = field(default_factory=list)  # (t, x, y, yaw)


class SimDiffDriveBase(MobileBase):
    """A kinematic differential-drive base; :meth:`step` integrates it (the town clock calls it)."""

    def __init__(
        self,
        name: str,
        start: tuple[float, float, float],
        collision: Callable[[float, float, float], str],
        *,
        radius: float = 0.5,
        max_speed: float = 1.0,
        max_turn_rate: float = 1.2,
        turn_in_place: float = 0.8,
        waypoint_tolerance: float = 0.35,
        z: float = 0.0,
    ) -> None:
        super().__init__(name)
        self.state = BaseState(*start)
        self.state.trail.append((0.0, *start))
        self.collision = collision
        self.radius = radius
        self.max_speed = max_speed
        self.max_turn_rate = max_turn_rate
        self.turn_in_place = turn_in_place
        self.waypoint_tolerance = waypoint_tolerance
        self.z = z
        self.time = 0.0
        self._drive: _Drive | None = None

    # -- MobileBase -------------------------------------------------------------------
    def pose(self) -> Pose:
        s = self.state
        return Pose.from_xyz_rpy(s.x, s.y, self.z, 0.0, 0.0, s.yaw)

    def go_to(self, pose: Pose) -> Motion:
        return self.follow_path([pose])

    def follow_path(self, poses: list[Pose]) -> Motion:
        """Drive through the positions of ``poses``; at the end turn on the spot to the last one's heading."""
        if self._drive is not None and not self._drive.motion.done:
            self._drive.motion.status = MotionStatus.STOPPED
            self._drive.motion.message = "preempted by a new path"
        if not poses:
            return Motion(MotionStatus.SUCCEEDED, "empty path", progress=1.0)
        points = [(float(q.position[0]), float(q.position[1])) for q in poses]
        final_yaw = float(poses[-1].rpy()[2])
        if not all(math.isfinite(v) for xy in points for v in xy):
            return Motion(MotionStatus.FAILED, "path with a non-finite pose")
        prev = (self.state.x, self.state.y)
        length = 0.0
        for xy in points:
            length += math.dist(prev, xy)
            prev = xy
        motion = Motion()
        self._drive = _Drive(motion, points, final_yaw, 0, length)
        return motion

    def stop(self) -> None:
        if self._drive is not None and not self._drive.motion.done:
            self._drive.motion.status = MotionStatus.STOPPED
            self._drive.motion.message = "stopped"

    # -- integration ------------------------------------------------------------------
    def step(self, dt: float) -> None:
        self.time += dt
        drive = self._drive
        s = self.state
        if drive is None or drive.motion.done:
            return
        while drive.index < len(drive.waypoints) and math.dist((s.x, s.y), drive.waypoints[drive.index]) < (
            self.waypoint_tolerance if drive.index < len(drive.waypoints) - 1 else 0.1
        ):
            drive.index += 1
        if drive.index >= len(drive.waypoints):
            error = _wrap(drive.final_yaw - s.yaw) if drive.final_yaw is not None else 0.0
            if abs(error) > 0.05:  # turn on the spot to the last pose's heading
                s.yaw = _wrap(s.yaw + max(-self.max_turn_rate * dt, min(self.max_turn_rate * dt, error)))
                s.trail.append((self.time, s.x, s.y, s.yaw))
                return
            drive.motion.status = MotionStatus.SUCCEEDED
            drive.motion.message = "arrived"
            drive.motion.progress = 1.0
            return
        tx, ty = drive.waypoints[drive.index]
        error = _wrap(math.atan2(ty - s.y, tx - s.x) - s.yaw)
        omega = max(-self.max_turn_rate, min(self.max_turn_rate, 2.5 * error))
        v = 0.0 if abs(error) > self.turn_in_place else self.max_speed * max(0.0, math.cos(error))
        v = min(v, math.dist((s.x, s.y), (tx, ty)) / dt)
        yaw = _wrap(s.yaw + omega * dt)
        x = s.x + v * dt * math.cos(s.yaw + omega * dt / 2)
        y = s.y + v * dt * math.sin(s.yaw + omega * dt / 2)
        hit = self.collision(x, y, self.radius)
        if hit:
            drive.motion.status = MotionStatus.FAILED
            drive.motion.message = f"base collided with {hit}"
            return
        moved = math.hypot(x - s.x, y - s.y)
        s.x, s.y, s.yaw = x, y, yaw
        s.odometer += moved
        drive.done_length += moved
        s.trail.append((self.time, x, y, yaw))
        drive.motion.progress = min(1.0, drive.done_length / drive.length) if drive.length > 0 else 1.0

    @property
    def trail(self) -> list[tuple[float, float, float, float]]:
        """(time, x, y, yaw) of every integration step that moved the base (ground truth)."""
        return self.state.trail


__all__ = ["SimDiffDriveBase"]
