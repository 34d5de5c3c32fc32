"""Trajectory library: disk round trip and reuse, scene-hash invalidation, re-validation with
re-planning around a new obstacle, nearest grid pose + residual."""

from __future__ import annotations

import numpy as np
import pytest

from primitives.motion import CollisionChecker, Obstacle, RobotModel
from primitives.motion.library import (
    TrajectoryLibrary,
    concatenate,
    reverse_trajectory,
    scene_hash,
)
from primitives.motion.planner import JointPlanner
from primitives.motion.timing import limit_violation
from skiros.world.pose import Pose
from tests.primitives.motion.conftest import UR10_HOME

#: a floor under the arm's workspace
FLOOR = Obstacle("floor", (2.0, 2.0, 0.05), Pose((0.5, 0.0, -0.3)))
GRID = [
    Pose.from_xyz_rpy(0.7, 0.4, 0.3, roll=np.pi),
    Pose.from_xyz_rpy(0.7, -0.4, 0.3, roll=np.pi),
    Pose.from_xyz_rpy(0.8, 0.0, 0.5, roll=np.pi),
]
CONNECT = [("named", "grid"), ("grid", "grid")]


def build(ur10: RobotModel, obstacles: list[Obstacle] | None = None) -> TrajectoryLibrary:
    checker = CollisionChecker(ur10, obstacles if obstacles is not None else [FLOOR])
    return TrajectoryLibrary.build(ur10, checker, {"home": UR10_HOME}, {"grid": GRID}, connect=CONNECT)


@pytest.fixture(scope="module")
def library(ur10: RobotModel) -> TrajectoryLibrary:
    return build(ur10)


def test_build_plans_every_pair(library: TrajectoryLibrary) -> None:
    assert not library.skipped
    assert len(library.pairs()) == 6  # home ↔ 3 grid poses, 3 grid ↔ grid
    assert set(library.trajectories) == set(library.pairs())
    for entry in library.trajectories.values():
        assert np.allclose(entry.trajectory.positions[0], library.poses[entry.start].q)
        assert np.allclose(entry.trajectory.positions[-1], library.poses[entry.goal].q)
        assert library.checker.check_path(entry.trajectory.positions).ok


def test_round_trip_and_reuse_without_planning(library: TrajectoryLibrary, ur10, tmp_path, monkeypatch) -> None:
    path = library.save(tmp_path)
    assert path.is_file()

    def no_planning(*args, **kwargs):
        raise AssertionError("a reused library must not plan")

    monkeypatch.setattr(JointPlanner, "plan", no_planning)
    key = TrajectoryLibrary.key_for(ur10, [FLOOR], {"home": UR10_HOME}, {"grid": GRID}, CONNECT)
    assert key == library.key
    loaded = TrajectoryLibrary.load(tmp_path, key, ur10, CollisionChecker(ur10, [FLOOR]))
    assert loaded is not None and loaded.loaded
    assert set(loaded.trajectories) == set(library.trajectories)
    for pair, entry in library.trajectories.items():
        other = loaded.trajectories[pair]
        assert np.array_equal(entry.path, other.path)
        assert np.array_equal(entry.trajectory.times, other.trajectory.times)
        assert np.array_equal(entry.trajectory.positions, other.trajectory.positions)
    assert loaded.trajectory("home", "grid/0") is not None  # re-validation passes, nothing re-planned
    assert loaded.replanned == 0


def test_changed_scene_hash_invalidates(library: TrajectoryLibrary, ur10, tmp_path) -> None:
    library.save(tmp_path)
    moved = Obstacle("floor", FLOOR.size, Pose((0.5, 0.0, -0.35)))
    assert scene_hash([moved]) != scene_hash([FLOOR])
    key = TrajectoryLibrary.key_for(ur10, [moved], {"home": UR10_HOME}, {"grid": GRID}, CONNECT)
    assert key["scene"] != library.key["scene"] and key["robot"] == library.key["robot"]
    assert TrajectoryLibrary.load(tmp_path, key, ur10, CollisionChecker(ur10, [moved])) is None
    other_poses = TrajectoryLibrary.key_for(ur10, [FLOOR], {"home": UR10_HOME + 0.1}, {"grid": GRID}, CONNECT)
    assert TrajectoryLibrary.load(tmp_path, other_poses, ur10, CollisionChecker(ur10, [FLOOR])) is None


def test_obstacle_across_cached_trajectory_is_detected_and_replanned(ur10: RobotModel) -> None:
    lib = build(ur10)
    a, b = "grid/0", "grid/1"  # y = +0.4 → y = −0.4 in front of the robot
    entry = lib.trajectory(a, b)
    assert entry is not None
    old_path = entry.path.copy()
    middle = entry.trajectory.positions[len(entry.trajectory.positions) // 2]
    tool = ur10.fk(middle).position
    box = Obstacle("box", (0.15, 0.15, 0.15), Pose(tuple(tool)))
    checker = CollisionChecker(ur10, [FLOOR, box])
    assert not checker.check_path(entry.trajectory.positions).ok  # the box is across the cached trajectory
    assert checker.is_valid(lib.poses[a].q) and checker.is_valid(lib.poses[b].q)
    lib.checker.set_obstacles([FLOOR, box])
    assert not lib.revalidate(lib.trajectories[(a, b)])
    fresh = lib.trajectory(a, b)
    assert fresh is not None and lib.replanned == 1
    assert not np.array_equal(fresh.path, old_path)
    assert checker.check_path(fresh.path).ok and checker.check_path(fresh.trajectory.positions).ok
    again = lib.trajectory(b, a)  # the re-planned one is kept and stays valid
    assert again is not None and lib.replanned == 1
    assert np.allclose(again.trajectory.positions[0], lib.poses[b].q)


def test_nearest_grid_pose_and_residual_reach_target(library: TrajectoryLibrary, ur10: RobotModel) -> None:
    target = Pose.from_xyz_rpy(0.72, 0.35, 0.27, roll=np.pi, yaw=0.3)
    assert library.nearest(target).name == "grid/0"
    plan = library.plan_to(UR10_HOME, target)
    assert plan.ok, plan.message
    assert plan.trajectory is not None
    position_error, rotation_error = ur10.pose_error(plan.trajectory.positions[-1], target)
    assert position_error < 1e-3 and rotation_error < np.radians(0.5)
    assert np.allclose(plan.trajectory.positions[0], UR10_HOME)
    assert library.checker.check_path(plan.trajectory.positions).ok
    assert np.all(np.diff(plan.trajectory.times) > 0)
    # from the target on to another grid pose's neighbourhood: residual back, stored, residual
    nxt = Pose.from_xyz_rpy(0.68, -0.42, 0.32, roll=np.pi)
    plan2 = library.plan_to(plan.trajectory.positions[-1], nxt)
    assert plan2.ok and plan2.trajectory is not None
    assert ur10.pose_error(plan2.trajectory.positions[-1], nxt)[0] < 1e-3
    assert library.checker.check_path(plan2.trajectory.positions).ok


def test_unreachable_target_is_a_failure(library: TrajectoryLibrary) -> None:
    plan = library.plan_to(UR10_HOME, Pose.from_xyz_rpy(3.0, 0.0, 0.3, roll=np.pi))
    assert not plan.ok and plan.trajectory is None and "IK" in plan.message


def test_reverse_and_concatenate(library: TrajectoryLibrary) -> None:
    tr = library.trajectories[("grid/0", "home")].trajectory
    back = reverse_trajectory(tr)
    assert back.duration == pytest.approx(tr.duration)
    assert np.allclose(back.positions[0], tr.positions[-1]) and np.allclose(back.positions[-1], tr.positions[0])
    assert np.all(np.diff(back.times) >= 0)
    both = concatenate([tr, back])
    assert both.duration == pytest.approx(2 * tr.duration)
    assert len(both.times) == 2 * len(tr.times) - 1
    assert np.allclose(both.positions[-1], tr.positions[0])


def test_a_new_attached_box_triggers_a_full_recheck(ur10: RobotModel) -> None:
    lib = build(ur10)
    entry = lib.trajectories[("grid/0", "grid/1")]
    assert lib.revalidate(entry)
    # a long bar in the tool reaching down through the floor: every configuration collides
    lib.checker.attach([Obstacle("bar", (0.05, 0.05, 2.0), Pose((0.0, 0.0, 0.5)))])
    assert not lib.revalidate(entry)
    lib.checker.attach([])
    assert lib.revalidate(entry)


def test_lab_library_poses_come_from_the_world_model(lab) -> None:
    from primitives.motion.lab_library import lab_connect, lab_scene, lab_spec

    scene = lab_scene(lab)
    assert scene.arm.endswith("#ur10")
    assert len(scene.compartments) == 4 and len(scene.pallets) == 1
    named, grids = lab_spec(scene)
    assert {"home", "above_kit", "above_pallet"} <= set(named)
    assert len(grids["kit"]) == 4 and len(grids["pallet"]) == 18
    for (top, _), pose in zip(scene.compartments, grids["kit"], strict=True):
        assert pose.position[:2] == pytest.approx(top.position[:2])
        assert pose.position[2] > top.position[2]
    assert ("pallet", "kit") in lab_connect(grids)
    static_names = {o.name for o in scene.static}
    assert ":alternator_1" not in static_names and ":pallet" in static_names  # parts move: not in the hash
    assert len(scene.checker.obstacles) > len(scene.static)


def test_blended_moves_keep_start_and_goal_stay_free_and_within_limits(ur10: RobotModel) -> None:
    """Around the wall (the straight move is blocked): the joined legs flow through their
    corners — same ends as the stopped move, collision-free, within the limits, not slower."""
    wall = Obstacle("wall", (0.8, 0.05, 1.0), Pose((0.7, 0.0, 0.3)))
    lib = build(ur10, [FLOOR, wall])
    start = lib.poses["grid/0"].q + np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.1])
    target = Pose.from_xyz_rpy(0.68, -0.42, 0.32, roll=np.pi, yaw=0.2)
    assert lib.checker.is_valid(start)
    lib.blending = False
    stopped = lib.plan_to(start, target)
    lib.blending = True
    flowing = lib.plan_to(start, target)
    assert stopped.ok and flowing.ok, (stopped.message, flowing.message)
    assert flowing.message != "direct"  # the wall blocks the straight move
    tr, before = flowing.trajectory, stopped.trajectory
    assert tr is not None and before is not None
    assert np.array_equal(tr.positions[0], start) and np.allclose(tr.positions[-1], before.positions[-1])
    assert ur10.pose_error(tr.positions[-1], target)[0] < 1e-3
    assert lib.checker.check_path(tr.positions).ok
    assert all(ur10.within_limits(q) for q in tr.positions)
    assert max(limit_violation(tr, lib.limits)) <= 1.0 + 1e-3
    assert tr.duration <= before.duration
    assert flowing.info["stops"] + flowing.info["blends"] == len(flowing.path) - 2
