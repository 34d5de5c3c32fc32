from __future__ import annotations

import numpy as np
import pytest

from primitives.motion import (
    CartesianFailure,
    CollisionChecker,
    Limits,
    Obstacle,
    cartesian_path,
    limit_violation,
    line_deviation,
)
from skiros.world.pose import Pose


@pytest.mark.parametrize("distance", [0.15, -0.1])
def test_approach_and_retreat_keep_the_tool_on_a_straight_line(robot_and_home, distance: float) -> None:
    robot, home = robot_and_home
    result = cartesian_path(robot, home, distance)
    assert result.ok, result.message
    assert result.fraction == 1.0 and result.trajectory is not None
    start, end = robot.fk(home), robot.fk(result.path[-1])
    travel = np.asarray(end.position) - np.asarray(start.position)
    z = np.asarray(start.rotate_vector((0.0, 0.0, 1.0)))
    assert np.allclose(travel, distance * z, atol=1e-3)  # along the tool's own z by the distance
    assert start.distance_to(end)[1] < np.radians(0.5)  # orientation kept
    assert line_deviation(robot, result.trajectory, start, end) < 2e-3
    steps = np.max(np.abs(np.diff(result.path, axis=0)), axis=1)
    assert np.all(steps < 0.15)  # continuity
    v_ratio, a_ratio = limit_violation(result.trajectory, Limits.from_velocity(robot.velocity_limits, scale=0.5))
    assert v_ratio <= 1.001 and a_ratio <= 1.001


def test_move_along_a_base_frame_direction(
    ur10,
) -> None:
    from tests.primitives.motion.conftest import UR10_HOME

    result = cartesian_path(ur10, UR10_HOME, 0.1, direction=(0.0, 0.0, 1.0), in_tool_frame=False)
    assert result.ok
    lift = np.asarray(ur10.fk(result.path[-1]).position) - np.asarray(ur10.fk(UR10_HOME).position)
    assert np.allclose(lift, (0.0, 0.0, 0.1), atol=1e-3)


def test_line_out_of_reach_fails_with_the_fraction_done(ur10) -> None:
    from tests.primitives.motion.conftest import UR10_HOME

    result = cartesian_path(ur10, UR10_HOME, 3.0, direction=(1.0, 0.0, 0.0), in_tool_frame=False)
    assert not result.ok and result.failure in (CartesianFailure.UNREACHABLE, CartesianFailure.DISCONTINUITY)
    assert 0.0 < result.fraction < 1.0 and result.trajectory is None and "mm" in result.message


def test_line_into_an_obstacle_is_a_collision_failure(ur10) -> None:
    from tests.primitives.motion.conftest import UR10_HOME

    tool = np.asarray(ur10.fk(UR10_HOME).position)
    block = Obstacle("block", (0.3, 0.3, 0.05), Pose(tuple(tool - np.array([0.0, 0.0, 0.2]))))
    checker = CollisionChecker(ur10, [block])
    assert checker.is_valid(UR10_HOME)
    result = cartesian_path(ur10, UR10_HOME, 0.3, direction=(0.0, 0.0, -1.0), in_tool_frame=False, checker=checker)
    assert not result.ok and result.failure is CartesianFailure.COLLISION and "obstacle:block" in result.message


def test_bad_direction_is_invalid_input(ur10) -> None:
    from tests.primitives.motion.conftest import UR10_HOME

    result = cartesian_path(ur10, UR10_HOME, 0.1, direction=(0.0, 0.0, 0.0))
    assert not result.ok and result.failure is CartesianFailure.INVALID_INPUT
