"""Blended joint paths: the path's geometry, one toppra pass through the corners within the
limits, and the fallbacks when a blend collides (a smaller blend, then a stop)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from primitives.motion import CollisionChecker, Obstacle, RobotModel
from primitives.motion.blending import BlendedPath, Blender
from primitives.motion.collision import densify
from primitives.motion.planner import JointPlanner
from primitives.motion.shortcut import shortcut
from primitives.motion.timing import Limits, TimingError, limit_violation, time_parametrize
from skiros.world.pose import Pose
from tests.primitives.motion.conftest import UR10_HOME

#: a corner: a long base rotation, then shoulder and elbow (free of self-collisions)
CORNER = UR10_HOME + np.array([[0.0, 0, 0, 0, 0, 0], [2.5, 0, 0, 0, 0, 0], [2.5, 1.2, -1.5, 0, 0, 0]])


def limits_of(robot: RobotModel) -> Limits:
    return Limits.from_velocity(robot.velocity_limits)


def off_polyline(q: np.ndarray, waypoints: np.ndarray) -> float:
    """The distance (rad) of ``q`` from the piecewise-linear path through ``waypoints``."""
    best = np.inf
    for a, b in itertools.pairwise(waypoints):
        d = b - a
        s = np.clip((q - a) @ d / (d @ d), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(q - (a + s * d))))
    return best


def test_blended_path_is_c1_and_stays_on_the_segments_outside_its_blends() -> None:
    path = BlendedPath(CORNER, np.array([0.4]))
    length = path.path_interval[1]
    assert np.allclose(path(0.0), CORNER[0]) and np.allclose(path(length), CORNER[-1])
    eps = 1e-7
    for s in path.breakpoints[1:-1]:  # position and direction continuous at every piece boundary
        assert np.allclose(path(s - eps), path(s + eps), atol=1e-6)
        assert np.allclose(path(s - eps, 1), path(s + eps, 1), atol=1e-6)
    corner_s = float(np.linalg.norm(CORNER[1] - CORNER[0]))
    for s in np.linspace(0.0, length, 200):
        q = path(float(s))
        if abs(s - corner_s) > 0.4:
            assert off_polyline(q, CORNER) < 1e-9  # the straight parts lie on the checked segments
        assert off_polyline(q, CORNER) <= 0.4 / 2 + 1e-9  # a blend leaves the corner by at most r / 2
        assert np.linalg.norm(path(float(s), 1)) <= 1 + 1e-9


def test_a_blended_move_flows_through_the_corner_within_the_limits(ur10: RobotModel) -> None:
    limits = limits_of(ur10)
    checker = CollisionChecker(ur10, [])
    result = Blender(limits, ur10.joint_names).blend(CORNER, checker.all_valid)
    tr = result.trajectory
    assert result.stops == 0 and result.blended == 1
    assert np.array_equal(tr.positions[0], CORNER[0]) and np.array_equal(tr.positions[-1], CORNER[-1])
    velocity, acceleration = limit_violation(tr, limits)
    assert velocity <= 1.0 + 1e-3 and acceleration <= 1.0 + 1e-3
    assert np.allclose(tr.velocities[0], 0.0) and np.allclose(tr.velocities[-1], 0.0)
    assert np.all(np.diff(tr.times) > 0)
    assert all(ur10.within_limits(q) for q in tr.positions)
    assert checker.check_path(tr.positions).ok
    near_corner = int(np.argmin(np.linalg.norm(tr.positions - CORNER[1], axis=1)))
    assert np.linalg.norm(tr.velocities[near_corner]) > 0.5  # no rest at the corner
    assert np.all(np.linalg.norm(tr.velocities[1:-1], axis=1) > 0)  # nor anywhere on the way
    stopped = time_parametrize(CORNER, limits, ur10.joint_names)
    assert tr.duration < stopped.duration


def test_a_blend_that_collides_shrinks_until_it_is_free(ur10: RobotModel) -> None:
    """A box inside the corner: the polyline passes it, the full and the half blend hit it."""
    full = BlendedPath(CORNER, np.array([float(np.linalg.norm(CORNER[2] - CORNER[1])) / 2]))
    deepest = full(float(np.linalg.norm(CORNER[1] - CORNER[0])))
    box = Obstacle("box", (0.05, 0.05, 0.05), Pose(tuple(ur10.fk(deepest).position)))
    checker = CollisionChecker(ur10, [box])
    assert checker.check_path(CORNER).ok and not checker.all_valid(full.blend_samples(0))
    blender = Blender(limits_of(ur10), ur10.joint_names, max_radius=2.0)
    result = blender.blend(CORNER, checker.all_valid)
    assert result.shrunk == 1 and result.stops == 0
    assert checker.check_path(result.trajectory.positions).ok
    assert np.array_equal(result.trajectory.positions[-1], CORNER[-1])


def test_a_blend_that_collides_at_every_radius_is_a_stop(ur10: RobotModel) -> None:
    """Anything off the segments counts as a collision (an obstacle hugging the corner): the
    move falls back to stopping at the corner, exactly on the checked segments."""

    def on_segments(qs: np.ndarray) -> bool:
        return all(off_polyline(q, CORNER) < 1e-6 for q in np.atleast_2d(qs))

    limits = limits_of(ur10)
    result = Blender(limits, ur10.joint_names).blend(CORNER, on_segments)
    tr = result.trajectory
    assert result.stops == 1 and result.blended == 0 and result.info["pieces"] == 2
    assert on_segments(tr.positions)
    at_corner = int(np.argmin(np.linalg.norm(tr.positions - CORNER[1], axis=1)))
    assert np.allclose(tr.positions[at_corner], CORNER[1]) and np.allclose(tr.velocities[at_corner], 0.0)
    assert max(limit_violation(tr, limits)) <= 1.0 + 1e-3


def test_bad_waypoints_are_a_timing_error(ur10: RobotModel) -> None:
    blender = Blender(limits_of(ur10), ur10.joint_names)
    with pytest.raises(TimingError, match="columns"):
        blender.blend(np.zeros((3, 2)), lambda qs: True)
    still = blender.blend(np.vstack([UR10_HOME, UR10_HOME]), lambda qs: True).trajectory
    assert still.duration == 0.0 and np.array_equal(still.positions[0], UR10_HOME)


def test_shortcut_keeps_the_ends_and_skips_only_free_segments(ur10: RobotModel) -> None:
    wall = Obstacle("wall", (0.8, 0.05, 1.0), Pose((0.7, 0.0, 0.3)))
    checker = CollisionChecker(ur10, [wall])
    a = ur10.ik(Pose.from_xyz_rpy(0.7, 0.4, 0.3, roll=np.pi), UR10_HOME).q
    b = ur10.ik(Pose.from_xyz_rpy(0.7, -0.4, 0.3, roll=np.pi), UR10_HOME).q
    assert not checker.segment_free(a, b)
    free_path = np.vstack([UR10_HOME, (UR10_HOME + a) / 2, a])
    assert len(shortcut(free_path, checker.segment_free)) == 2  # home → a is free: the middle goes
    planned = JointPlanner(checker).plan(a, b, simplify=False)
    assert planned.ok and len(planned.path) > 2
    detour = densify(planned.path, 0.2)  # the planner's way around the wall, with extra waypoints
    kept = shortcut(detour, checker.segment_free)
    assert 2 < len(kept) < len(detour)  # a → b crosses the wall: not all of the detour goes
    assert np.allclose(kept[0], a) and np.allclose(kept[-1], b)
    for p, q in itertools.pairwise(kept):
        assert checker.check_path(np.vstack([p, q])).ok
    three = np.vstack([UR10_HOME, (UR10_HOME + a) / 2, a])
    assert np.array_equal(shortcut(three, checker.segment_free, blocked={(0, 2)}), three)  # told it is blocked
