"""Time parametrization: toppra along joint paths, ruckig for single-target moves.

Both return a :class:`skiros.device.interfaces.JointTrajectory` sampled at a fixed rate
(positions, velocities, accelerations), the form the Arm device executes.

toppra parametrizes a planner's piecewise-linear path segment by segment (rest to rest at
each waypoint), so the trajectory stays exactly on the checked segments. ruckig is used
offline for a single target only (its intermediate waypoints call a cloud service).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import ruckig
import toppra
import toppra.algorithm as ta
import toppra.constraint as tc

from skiros.device.interfaces import JointTrajectory

toppra.setup_logging("WARNING")

#: Default sampling rate (Hz) of the trajectories handed to the Arm device.
DEFAULT_RATE = 250.0


class TimingError(ValueError):
    """A path or limits that cannot be time-parametrized (the message says why)."""


@dataclass(frozen=True)
class Limits:
    """Per-joint velocity (rad/s), acceleration (rad/s²) and jerk (rad/s³) limits."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray

    @classmethod
    def from_velocity(
        cls,
        velocity: np.ndarray,
        *,
        acceleration: float | np.ndarray = 3.0,
        jerk: float | np.ndarray = 30.0,
        scale: float = 1.0,
    ) -> Limits:
        """Limits from the URDF's velocity limits (scaled by ``scale``) and given acceleration and
        jerk limits (a number for every joint, or one per joint)."""
        v = np.asarray(velocity, dtype=float) * scale
        a = np.broadcast_to(np.asarray(acceleration, dtype=float), v.shape).copy()
        j = np.broadcast_to(np.asarray(jerk, dtype=float), v.shape).copy()
        if np.any(v <= 0) or np.any(a <= 0) or np.any(j <= 0):
            raise TimingError(f"limits must be positive: velocity {v}, acceleration {a}, jerk {j}")
        return cls(v, a, j)


def time_parametrize(
    waypoints: np.ndarray,
    limits: Limits,
    joint_names: tuple[str, ...],
    *,
    rate: float = DEFAULT_RATE,
    gridpoints: int = 100,
) -> JointTrajectory:
    """The fastest trajectory along ``waypoints`` (K, dof) within the velocity and acceleration
    limits, sampled at ``rate`` Hz.

    Each straight segment is parametrized by toppra from rest to rest, so the arm stops at
    every waypoint and never leaves the segments the planner and the dense re-check
    checked (a spline through the corners would cut them).
    """
    path = np.atleast_2d(np.asarray(waypoints, dtype=float))
    if path.ndim != 2 or path.shape[1] != len(limits.velocity) or not np.all(np.isfinite(path)):
        raise TimingError(f"waypoints must be finite with {len(limits.velocity)} columns, got shape {path.shape}")
    path = drop_repeats(path)
    if len(path) < 2:  # no motion: a single sample at rest
        zero = np.zeros_like(path[:1])
        return JointTrajectory(tuple(joint_names), np.zeros(1), path[:1].copy(), zero, zero.copy())
    constraints = [
        tc.JointVelocityConstraint(np.column_stack([-limits.velocity, limits.velocity])),
        tc.JointAccelerationConstraint(np.column_stack([-limits.acceleration, limits.acceleration])),
    ]
    grid = np.linspace(0.0, 1.0, gridpoints)
    times, pos, vel, acc = [np.zeros(1)], [path[:1]], [np.zeros_like(path[:1])], [np.zeros_like(path[:1])]
    offset = 0.0
    for a, b in itertools.pairwise(path):
        line = toppra.SplineInterpolator([0.0, 1.0], np.vstack([a, b]), bc_type="natural")  # exactly linear
        segment = ta.TOPPRA(
            constraints, line, gridpoints=grid, parametrizer="ParametrizeConstAccel"
        ).compute_trajectory(0.0, 0.0)
        if segment is None:
            raise TimingError(f"toppra found no feasible parametrization of the segment {a} → {b}")
        t = _sample_times(float(segment.duration), rate)[1:]
        p = np.asarray(segment(t), dtype=float)
        p[-1] = b
        times.append(offset + t)
        pos.append(p)
        vel.append(np.asarray(segment(t, 1), dtype=float))
        acc.append(np.asarray(segment(t, 2), dtype=float))
        vel[-1][-1] = 0.0
        offset += float(segment.duration)
    return JointTrajectory(tuple(joint_names), np.concatenate(times), np.vstack(pos), np.vstack(vel), np.vstack(acc))


def smooth_parametrize(
    waypoints: np.ndarray,
    limits: Limits,
    joint_names: tuple[str, ...],
    *,
    path_parameter: np.ndarray | None = None,
    rate: float = DEFAULT_RATE,
    gridpoints: int | None = None,
    margin: float = 0.95,
) -> JointTrajectory:
    """toppra along a cubic spline through closely spaced ``waypoints`` (K, dof), without
    stopping at them — for smooth joint paths such as a Cartesian line's IK solutions.

    ``path_parameter`` (K,) increasing, e.g. the tool's travelled distance; default: the
    joint-space arc length. Not for a planner's sparse corners (the spline would cut them).
    The limits are enforced at toppra's gridpoints; ``margin`` scales them so the samples
    between gridpoints stay within the real limits too.
    """
    path = np.atleast_2d(np.asarray(waypoints, dtype=float))
    if path.ndim != 2 or path.shape[1] != len(limits.velocity) or not np.all(np.isfinite(path)):
        raise TimingError(f"waypoints must be finite with {len(limits.velocity)} columns, got shape {path.shape}")
    if path_parameter is None:
        path = drop_repeats(path)
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    else:
        s = np.asarray(path_parameter, dtype=float)
        if s.shape != (len(path),) or np.any(np.diff(s) <= 0):
            raise TimingError("path_parameter must increase strictly, one value per waypoint")
    if len(path) < 2:
        zero = np.zeros_like(path[:1])
        return JointTrajectory(tuple(joint_names), np.zeros(1), path[:1].copy(), zero, zero.copy())
    if len(path) == 2:
        return time_parametrize(path, limits, joint_names, rate=rate)
    s = (s - s[0]) / (s[-1] - s[0])
    spline = toppra.SplineInterpolator(s, path, bc_type="natural")
    grid = np.linspace(0.0, 1.0, gridpoints or int(min(500, max(100, 3 * len(path)))))
    for _ in range(4):  # tighten the margin until the samples respect the real limits
        v, a = margin * limits.velocity, margin * limits.acceleration
        constraints = [
            tc.JointVelocityConstraint(np.column_stack([-v, v])),
            tc.JointAccelerationConstraint(np.column_stack([-a, a])),
        ]
        instance = ta.TOPPRA(constraints, spline, gridpoints=grid, parametrizer="ParametrizeConstAccel")
        trajectory = instance.compute_trajectory(0.0, 0.0)
        if trajectory is None:
            raise TimingError("toppra found no feasible parametrization of the path")
        times = _sample_times(float(trajectory.duration), rate)
        positions = np.asarray(trajectory(times), dtype=float)
        positions[0], positions[-1] = path[0], path[-1]
        result = JointTrajectory(
            tuple(joint_names),
            times,
            positions,
            np.asarray(trajectory(times, 1), dtype=float),
            np.asarray(trajectory(times, 2), dtype=float),
        )
        worst = max(limit_violation(result, limits))
        if worst <= 1.0 + 1e-3:
            return result
        margin *= 0.98 / worst
    raise TimingError(
        f"toppra's trajectory exceeds the limits by {100 * (worst - 1):.1f} % between gridpoints (path too curved)"
    )


def point_to_point(
    start: np.ndarray,
    goal: np.ndarray,
    limits: Limits,
    joint_names: tuple[str, ...],
    *,
    rate: float = DEFAULT_RATE,
) -> JointTrajectory:
    """A time-optimal jerk-limited move from rest at ``start`` to rest at ``goal`` (ruckig,
    offline, all joints synchronized), sampled at ``rate`` Hz. The joint path is the straight
    segment only when joints are time-synchronized; check it if obstacles are near."""
    start = np.asarray(start, dtype=float).reshape(-1)
    goal = np.asarray(goal, dtype=float).reshape(-1)
    dof = len(limits.velocity)
    if start.shape != (dof,) or goal.shape != (dof,):
        raise TimingError(f"start and goal need {dof} joint values, got {start.shape} and {goal.shape}")
    inp = ruckig.InputParameter(dof)
    inp.current_position = start.tolist()
    inp.current_velocity = [0.0] * dof
    inp.current_acceleration = [0.0] * dof
    inp.target_position = goal.tolist()
    inp.target_velocity = [0.0] * dof
    inp.target_acceleration = [0.0] * dof
    inp.max_velocity = limits.velocity.tolist()
    inp.max_acceleration = limits.acceleration.tolist()
    inp.max_jerk = limits.jerk.tolist()
    inp.synchronization = ruckig.Synchronization.Phase  # straight line in joint space when possible
    otg = ruckig.Ruckig(dof)
    traj = ruckig.Trajectory(dof)
    result = otg.calculate(inp, traj)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise TimingError(f"ruckig could not compute the move: {result}")
    times = _sample_times(float(traj.duration), rate)
    pos, vel, acc = (np.empty((len(times), dof)) for _ in range(3))
    for k, t in enumerate(times):
        p, v, a = traj.at_time(float(t))
        pos[k], vel[k], acc[k] = p, v, a
    pos[-1] = goal
    return JointTrajectory(tuple(joint_names), times, pos, vel, acc)


def limit_violation(trajectory: JointTrajectory, limits: Limits) -> tuple[float, float]:
    """The largest ratio of |velocity| and |acceleration| to its limit over the samples (≤ 1: within)."""
    v = trajectory.velocities if trajectory.velocities is not None else np.zeros((1, len(limits.velocity)))
    a = trajectory.accelerations if trajectory.accelerations is not None else np.zeros((1, len(limits.velocity)))
    return float(np.max(np.abs(v) / limits.velocity)), float(np.max(np.abs(a) / limits.acceleration))


def concatenate(parts: Sequence[JointTrajectory]) -> JointTrajectory:
    """Rest-to-rest trajectories one after the other (the first sample of each later part is dropped)."""
    first = parts[0]
    times, pos, vel, acc = (
        [first.times],
        [first.positions],
        [or_zero(first.velocities, first)],
        [or_zero(first.accelerations, first)],
    )
    offset = first.duration
    for tr in parts[1:]:
        times.append(offset + tr.times[1:])
        pos.append(tr.positions[1:])
        vel.append(or_zero(tr.velocities, tr)[1:])
        acc.append(or_zero(tr.accelerations, tr)[1:])
        offset += tr.duration
    return JointTrajectory(first.joint_names, np.concatenate(times), np.vstack(pos), np.vstack(vel), np.vstack(acc))


def or_zero(a: np.ndarray | None, tr: JointTrajectory) -> np.ndarray:
    """``a``, or zeros shaped like the trajectory's positions when it is None."""
    return np.zeros_like(tr.positions) if a is None else a


def _sample_times(duration: float, rate: float) -> np.ndarray:
    n = max(2, math.ceil(duration * rate) + 1)
    return np.linspace(0.0, duration, n)


def drop_repeats(path: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    """The waypoints without consecutive repeats (within ``eps``)."""
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > eps])
    return path[keep]


def slowed(trajectory: JointTrajectory, factor: float) -> JointTrajectory:
    """The same path ``factor`` (≥ 1) times slower: times × factor, velocities / factor,
    accelerations / factor² (a loaded arm keeps its torques within limits)."""
    if factor < 1.0:
        raise TimingError(f"slow-down factor {factor} must be at least 1")
    v = None if trajectory.velocities is None else trajectory.velocities / factor
    a = None if trajectory.accelerations is None else trajectory.accelerations / factor**2
    return JointTrajectory(trajectory.joint_names, trajectory.times * factor, trajectory.positions, v, a)
