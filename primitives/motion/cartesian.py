"""Cartesian approach and retreat: the tool on a straight line, as a chain of close IK solutions.

The line is cut into short steps; each step's IK starts from the previous solution (one
seed, so the arm does not jump to another branch) and must stay within ``max_joint_step``
of it — a jump means a singularity or a branch change, and the move fails there with
the fraction of the line achieved. The joint path is then time-parametrized with toppra
along the tool's travelled distance, without stopping between steps.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from primitives.motion.collision import CollisionChecker
from primitives.motion.kinematics import RobotModel
from primitives.motion.timing import Limits, TimingError, smooth_parametrize
from skiros.device.interfaces import JointTrajectory
from skiros.world.pose import Pose


class CartesianFailure(StrEnum):
    NONE = "none"
    INVALID_INPUT = "invalid_input"
    UNREACHABLE = "unreachable"
    DISCONTINUITY = "discontinuity"
    COLLISION = "collision"
    TIMING = "timing"


@dataclass(frozen=True)
class CartesianResult:
    """Joint waypoints (K, dof) of the line, its trajectory when ``ok``, and the achieved fraction."""

    ok: bool
    path: np.ndarray
    trajectory: JointTrajectory | None
    fraction: float
    message: str = ""
    failure: CartesianFailure = CartesianFailure.NONE
    info: dict[str, float] = field(default_factory=dict)


def line_poses(start: Pose, direction: np.ndarray, distance: float, step: float) -> list[Pose]:
    """Poses from ``start`` along ``direction`` (base frame, unit) by ``distance``, every ≤ ``step``
    metres, with the start orientation."""
    n = max(1, math.ceil(abs(distance) / step))
    p0 = np.asarray(start.position, dtype=float)
    return [
        Pose(tuple(float(v) for v in p0 + direction * distance * k / n), start.orientation)  # type: ignore[arg-type]
        for k in range(n + 1)
    ]


def cartesian_path(
    robot: RobotModel,
    q_start: np.ndarray,
    distance: float,
    *,
    direction: tuple[float, float, float] | np.ndarray | None = None,
    in_tool_frame: bool = True,
    step: float = 0.005,
    max_joint_step: float = 0.15,
    checker: CollisionChecker | None = None,
    limits: Limits | None = None,
) -> CartesianResult:
    """Move the tool ``distance`` metres along ``direction`` (default: the tool's own z axis).

    ``direction`` is in the tool frame when ``in_tool_frame``, else in the base frame; a
    negative distance retreats. With a ``checker`` every step is also collision-checked.
    """
    t0 = time.perf_counter()
    q0 = np.asarray(q_start, dtype=float).reshape(-1)
    empty = np.zeros((0, robot.dof))
    d = np.array([0.0, 0.0, 1.0]) if direction is None else np.asarray(direction, dtype=float).reshape(-1)
    if (
        q0.shape != (robot.dof,)
        or d.shape != (3,)
        or not np.isfinite(distance)
        or np.linalg.norm(d) < 1e-9
        or step <= 0
    ):
        return CartesianResult(
            False,
            empty,
            None,
            0.0,
            "need a joint vector, a non-zero 3-vector direction and a finite distance",
            CartesianFailure.INVALID_INPUT,
        )
    start = robot.fk(q0)
    d = d / np.linalg.norm(d)
    if in_tool_frame:
        d = np.asarray(start.rotate_vector(tuple(d)))
    targets = line_poses(start, d, distance, step)
    path = [q0]
    for k, target in enumerate(targets[1:], start=1):
        r = robot.ik(target, path[-1], seeds=1)
        fraction = (k - 1) / (len(targets) - 1)
        if not r.ok:
            msg = f"Cartesian line unreachable after {fraction * abs(distance) * 1000:.0f} mm of {abs(distance) * 1000:.0f} mm: {r.message}"
            return CartesianResult(False, np.array(path), None, fraction, msg, CartesianFailure.UNREACHABLE)
        jump = float(np.max(np.abs(r.q - path[-1])))
        if jump > max_joint_step:
            msg = f"joint jump of {jump:.3f} rad (> {max_joint_step} rad) at {fraction * abs(distance) * 1000:.0f} mm: a singularity or branch change on the line"
            return CartesianResult(False, np.array(path), None, fraction, msg, CartesianFailure.DISCONTINUITY)
        if checker is not None and not checker.is_valid(r.q):
            msg = f"collision at {fraction * abs(distance) * 1000:.0f} mm of the line: {checker.explain(r.q)}"
            return CartesianResult(False, np.array(path), None, fraction, msg, CartesianFailure.COLLISION)
        path.append(r.q)
    joints = np.array(path)
    ik_time = time.perf_counter() - t0
    limits = limits or Limits.from_velocity(robot.velocity_limits, scale=0.5)
    s = np.linspace(0.0, abs(distance), len(joints))
    try:
        trajectory = smooth_parametrize(joints, limits, robot.joint_names, path_parameter=s)
    except TimingError as exc:
        return CartesianResult(False, joints, None, 1.0, str(exc), CartesianFailure.TIMING)
    info = {"ik_time": ik_time, "total_time": time.perf_counter() - t0, "steps": float(len(joints) - 1)}
    return CartesianResult(True, joints, trajectory, 1.0, "straight line solved", info=info)


def line_deviation(robot: RobotModel, trajectory: JointTrajectory, start: Pose, end: Pose) -> float:
    """The largest distance (m) of the tool from the segment ``start``–``end`` over the samples."""
    a, b = np.asarray(start.position), np.asarray(end.position)
    ab = b - a
    length2 = float(ab @ ab) or 1.0
    worst = 0.0
    for q in trajectory.positions:
        p = np.asarray(robot.fk(q).position)
        t = min(1.0, max(0.0, float((p - a) @ ab) / length2))
        worst = max(worst, float(np.linalg.norm(p - (a + t * ab))))
    return worst
