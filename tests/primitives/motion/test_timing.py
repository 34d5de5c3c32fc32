from __future__ import annotations

import numpy as np
import pytest

from primitives.motion import (
    JointPlanner,
    Limits,
    RobotModel,
    TimingError,
    limit_violation,
    point_to_point,
    time_parametrize,
)
from primitives.motion.timing import smooth_parametrize
from tests.primitives.motion.conftest import PANDA_HOME, UR10_HOME

TOL = 1e-3  # toppra's numerical slack on the limits


def _numeric(trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and accelerations by finite differences of the sampled positions."""
    dt = np.diff(trajectory.times)[:, None]
    v = np.diff(trajectory.positions, axis=0) / dt
    a = np.diff(v, axis=0) / dt[1:]
    return v, a


def test_planned_path_trajectory_stays_within_limits(ur10: RobotModel, wall_problem) -> None:
    checker, a, b = wall_problem
    plan = JointPlanner(checker).plan(a, b, timeout=5.0)
    assert plan.ok
    limits = Limits.from_velocity(ur10.velocity_limits, acceleration=3.0)
    trajectory = time_parametrize(plan.path, limits, ur10.joint_names)
    assert trajectory.joint_names == ur10.joint_names
    assert np.allclose(trajectory.positions[0], a) and np.allclose(trajectory.positions[-1], b)
    assert np.all(np.diff(trajectory.times) > 0) and trajectory.times[0] == 0.0
    v_ratio, a_ratio = limit_violation(trajectory, limits)
    assert v_ratio <= 1 + TOL and a_ratio <= 1 + TOL
    v, acc = _numeric(trajectory)  # numerically, not only what toppra reports
    assert np.max(np.abs(v) / limits.velocity) <= 1 + 1e-2
    assert np.max(np.abs(acc) / limits.acceleration) <= 1 + 5e-2
    assert np.allclose(trajectory.velocities[[0, -1]], 0.0, atol=1e-6)
    assert checker.check_path(trajectory.positions).ok  # stays on the checked segments


def test_timed_segments_stay_on_the_straight_segments(panda: RobotModel) -> None:
    path = np.vstack([PANDA_HOME, PANDA_HOME + 0.3, PANDA_HOME + np.array([0.5, 0, 0, 0, 0, 0, 0])])
    trajectory = time_parametrize(path, Limits.from_velocity(panda.velocity_limits), panda.joint_names)
    segment = trajectory.positions[
        trajectory.times <= trajectory.times[np.argmin(np.linalg.norm(trajectory.positions - path[1], axis=1))]
    ]
    d = path[1] - path[0]
    residual = (segment - path[0]) - np.outer((segment - path[0]) @ d / (d @ d), d)
    assert np.max(np.abs(residual)) < 1e-9


def test_smooth_parametrization_within_limits(panda: RobotModel) -> None:
    s = np.linspace(0, 1, 30)
    path = PANDA_HOME + np.column_stack([0.4 * np.sin(0.5 * np.pi * s), 0.3 * s, 0.2 * s**2, *([0.1 * s] * 4)])
    limits = Limits.from_velocity(panda.velocity_limits, acceleration=2.0)
    trajectory = smooth_parametrize(path, limits, panda.joint_names)
    v_ratio, a_ratio = limit_violation(trajectory, limits)
    assert v_ratio <= 1 + TOL and a_ratio <= 1 + TOL
    assert np.allclose(trajectory.positions[[0, -1]], path[[0, -1]])
    cusp = PANDA_HOME + np.outer(np.sin(np.pi * s), np.full(7, 0.4))  # out and back: a cusp
    try:
        back = smooth_parametrize(cusp, limits, panda.joint_names)
    except TimingError:
        return
    assert max(limit_violation(back, limits)) <= 1 + TOL  # never a silent violation


def test_ruckig_move_reaches_the_target_within_limits(ur10: RobotModel) -> None:
    limits = Limits.from_velocity(ur10.velocity_limits, acceleration=4.0, jerk=40.0)
    goal = UR10_HOME + np.array([0.8, -0.4, 0.3, 0.0, 0.5, -1.0])
    trajectory = point_to_point(UR10_HOME, goal, limits, ur10.joint_names)
    assert np.allclose(trajectory.positions[-1], goal, atol=1e-9) and np.allclose(
        trajectory.sample(trajectory.duration), goal
    )
    assert np.allclose(trajectory.velocities[-1], 0.0, atol=1e-6)
    v_ratio, a_ratio = limit_violation(trajectory, limits)
    assert v_ratio <= 1 + TOL and a_ratio <= 1 + TOL
    jerk = np.diff(trajectory.accelerations, axis=0) / np.diff(trajectory.times)[:, None]
    assert np.max(np.abs(jerk) / limits.jerk) <= 1.05


def test_bad_input_is_a_timing_error(ur10: RobotModel) -> None:
    limits = Limits.from_velocity(ur10.velocity_limits)
    with pytest.raises(TimingError, match="columns"):
        time_parametrize(np.zeros((3, 2)), limits, ur10.joint_names)
    with pytest.raises(TimingError, match="positive"):
        Limits.from_velocity(ur10.velocity_limits, acceleration=0.0)
    still = time_parametrize(np.vstack([UR10_HOME, UR10_HOME]), limits, ur10.joint_names)
    assert still.duration == 0.0 and len(still.times) == 1
