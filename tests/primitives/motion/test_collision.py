from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin
import pytest

from primitives.motion import CollisionChecker, ModelError, Obstacle, RobotModel, densify, obstacles_from_world
from skiros.world import WorldModel
from skiros.world.pose import Pose
from tests.primitives.motion.conftest import PANDA_HOME, UR10_HOME


def test_home_pose_is_valid_without_obstacles(robot_and_home) -> None:
    robot, home = robot_and_home
    checker = CollisionChecker(robot)
    assert checker.is_valid(home), checker.explain(home)
    distance, pair = checker.min_distance(home)
    assert distance > 0 and pair is not None


def test_adjacent_link_pairs_are_not_checked(ur10: RobotModel, panda: RobotModel) -> None:
    for robot in (ur10, panda):
        checker = CollisionChecker(robot)
        objs = checker.geom.geometryObjects
        model = robot.model
        for pair in checker.geom.collisionPairs:
            a, b = objs[pair.first].parentJoint, objs[pair.second].parentJoint
            assert a != b and model.parents[a] != b and model.parents[b] != a
        assert ("panda_link6_0", "panda_hand_0") not in checker.pair_names
    assert ("base_link_0", "shoulder_link_0") not in CollisionChecker(ur10).pair_names


def test_links_are_convex_hulls(panda: RobotModel) -> None:
    checker = CollisionChecker(panda)
    assert all(isinstance(g.geometry, coal.ConvexBase) for g in checker.geom.geometryObjects)


def test_box_through_the_arm_is_a_collision_and_says_which(ur10: RobotModel) -> None:
    tool = ur10.fk(UR10_HOME).position
    checker = CollisionChecker(ur10, [Obstacle("block", (0.2, 0.2, 0.2), Pose(tool))])
    assert not checker.is_valid(UR10_HOME)
    assert any(c.second == "obstacle:block" for c in checker.contacts(UR10_HOME))
    assert "obstacle:block" in checker.explain(UR10_HOME)
    assert checker.min_distance(UR10_HOME)[0] <= 0
    far = CollisionChecker(ur10, [Obstacle("block", (0.2, 0.2, 0.2), Pose((2.0, 2.0, 0.0)))])
    assert far.is_valid(UR10_HOME)


def test_self_collision_and_joint_limits(panda: RobotModel) -> None:
    checker = CollisionChecker(panda)
    folded = panda.neutral()  # joints 4 and 6 at their limits fold the hand onto link 5
    assert not checker.is_valid(folded) and "panda_link5" in checker.explain(folded)
    outside = PANDA_HOME.copy()
    outside[0] = 4.0
    assert not checker.is_valid(outside) and "joint limits" in checker.explain(outside)


def test_dense_path_check_finds_the_wall(ur10: RobotModel, wall_problem) -> None:
    checker, a, b = wall_problem
    direct = checker.check_path(np.vstack([a, b]))
    assert not direct.ok and direct.first_invalid is not None and "obstacle:wall" in direct.message
    dense = densify(np.vstack([a, b]))
    assert np.max(np.abs(np.diff(dense, axis=0))) <= math.radians(1.0) + 1e-12
    assert np.allclose(dense[0], a) and np.allclose(dense[-1], b)


def _scene(empty: WorldModel) -> tuple[WorldModel, str, str, str]:
    with empty.transaction() as tx:
        robot = tx.add_element("skiros:Robot", pose=Pose((1.0, 0.0, 0.0)))
        arm = tx.add_element("skiros:Arm", parent=robot, pose=Pose.from_xyz_rpy(0.0, 0.0, 0.8, yaw=math.pi / 2))
        tx.add_element(
            "skiros:Gripper",
            parent=arm,
            pose=Pose((0.0, 0.0, 1.2)),
            properties={"skiros:sizeX": 0.15, "skiros:sizeY": 0.15, "skiros:sizeZ": 0.15},
        )
        size = {"skiros:sizeX": 1.0, "skiros:sizeY": 0.6, "skiros:sizeZ": 0.8}
        table = tx.add_element("skiros:Table", pose=Pose((1.0, 0.8, 0.4)), properties=size)
        part = tx.add_element(
            "skiros:Part",
            parent=table,
            pose=Pose((0.0, 0.0, 0.45)),
            properties={"skiros:sizeX": 0.1, "skiros:sizeY": 0.1, "skiros:sizeZ": 0.1},
        )
        tx.add_element("skiros:Part", pose=Pose((5.0, 0.0, 0.0)))  # no size: not an obstacle
    return empty, arm, table, part


def test_obstacles_come_from_the_world_model_in_the_arm_frame(empty: WorldModel) -> None:
    wm, arm, table, part = _scene(empty)
    obstacles = {o.name: o for o in obstacles_from_world(wm, arm)}
    assert set(obstacles) == {wm.ns.compact(table), wm.ns.compact(part)}  # not the arm's gripper
    t = obstacles[wm.ns.compact(table)]
    # the table at world (1.0, 0.8, 0.4) seen from the arm at (1.0, 0.0, 0.8) turned 90° left
    assert np.allclose(t.pose.position, (0.8, 0.0, -0.4), atol=1e-9) and t.size == (1.0, 0.6, 0.8)
    ignored = obstacles_from_world(wm, arm, ignore=[part])
    assert [o.name for o in ignored] == [wm.ns.compact(table)]


def test_world_obstacles_block_the_arm(empty: WorldModel, ur10: RobotModel) -> None:
    wm, arm, table, _ = _scene(empty)
    checker = CollisionChecker(ur10, obstacles_from_world(wm, arm))
    reach_down = ur10.ik(Pose.from_xyz_rpy(0.8, 0.0, -0.1, roll=math.pi), UR10_HOME)  # inside the table
    assert reach_down.ok
    assert not checker.is_valid(reach_down.q) and wm.ns.compact(table) in checker.explain(reach_down.q)
    assert checker.is_valid(UR10_HOME)


def test_missing_mesh_names_the_file(tmp_path) -> None:
    urdf = tmp_path / "broken.urdf"
    urdf.write_text(
        """<robot name="broken">
  <link name="base"><collision><geometry><mesh filename="meshes/missing_mesh.stl"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>"""
    )
    robot = RobotModel.from_urdf(urdf, "tip", package_dirs=[str(tmp_path)])
    with pytest.raises(ModelError, match=r"missing_mesh\.stl"):
        CollisionChecker(robot)


def test_a_box_carried_by_the_tool_collides_with_the_scene(ur10: RobotModel) -> None:
    tool = ur10.fk(UR10_HOME)
    below = tool.transform_point((0.0, 0.0, 0.25))  # 25 cm ahead of the tool along its z
    checker = CollisionChecker(ur10, [Obstacle("shelf", (0.1, 0.1, 0.1), Pose(below))])
    assert checker.is_valid(UR10_HOME)
    checker.attach([Obstacle("part", (0.05, 0.05, 0.3), Pose((0.0, 0.0, 0.15)))])
    assert not checker.is_valid(UR10_HOME) and "attached:part" in checker.explain(UR10_HOME)
    checker.attach([])
    assert checker.is_valid(UR10_HOME)


def test_lab_scene_boxes_and_open_trays(lab: WorldModel, ur10: RobotModel) -> None:
    obstacles = obstacles_from_world(lab, ":ur10")
    names = {o.name for o in obstacles}
    assert ":pallet" in names and ":table" in names and ":mobile_base" in names  # solid boxes
    assert ":gripper" not in names and ":ur10" not in names and ":robot" not in names  # the arm's own
    assert {f":compartment_a/{p}" for p in ("bottom", "wall-x+", "wall-x-", "wall-y+", "wall-y-")} <= names
    assert ":compartment_a" not in names and ":kitting_box" not in names  # open at the top, not solid
    centre = np.asarray((lab.pose_of(":ur10").inverse() * lab.pose_of(":compartment_a")).position)
    for o in obstacles:  # the middle of a compartment is free space
        local = np.asarray(o.pose.inverse().transform_point(tuple(centre)))
        assert np.any(np.abs(local) > np.asarray(o.size) / 2), o.name
    solid = {o.name for o in obstacles_from_world(lab, ":ur10", open_containers=False)}
    assert ":compartment_a" in solid
    without = {o.name for o in obstacles_from_world(lab, ":ur10", ignore=[":compartment_a"])}
    assert not any(n.startswith(":compartment_a") for n in without)
    home = CollisionChecker(ur10, obstacles)  # the arm at home is clear of every box and tray wall of the lab
    assert home.is_valid(UR10_HOME), home.explain(UR10_HOME)


def _exact_collision(checker: CollisionChecker, q: np.ndarray) -> bool:
    """Every checked pair through coal's own ``collide`` with a default request (no early exit)."""
    model, geom = checker.robot.model, checker.geom
    data = pin.GeometryData(geom)
    pin.updateGeometryPlacements(model, model.createData(), geom, data, q)

    def placed(k: int) -> coal.Transform3s:
        return coal.Transform3s(data.oMg[k].rotation, data.oMg[k].translation)

    objs = geom.geometryObjects
    return any(
        coal.collide(
            objs[p.first].geometry,
            placed(p.first),
            objs[p.second].geometry,
            placed(p.second),
            coal.CollisionRequest(),
            coal.CollisionResult(),
        )
        for p in geom.collisionPairs
    )


def test_broad_phase_agrees_with_exact_pairwise_checks(lab: WorldModel, ur10: RobotModel) -> None:
    """The AABB-tree broad phase keeps the pair list (adjacent links stay unchecked) and answers
    like testing every pair exactly, with a part carried by the tool too. pinocchio forces
    ``distance_upper_bound = 1e-6`` on coal's requests, and GJK then misses a few deep convex
    penetrations depending on its warm start (≈ 0.1 % of random configurations, the same with
    and without the broad phase): allowed up to 1 %."""
    checker = CollisionChecker(ur10, obstacles_from_world(lab, ":ur10"))
    checker.attach([Obstacle("part", (0.12, 0.12, 0.14), Pose((0.0, 0.0, 0.12)))])
    rng = np.random.default_rng(3)
    configurations = [ur10.random_configuration(rng) for _ in range(300)]
    answers = [(not checker.collision_free(q), _exact_collision(checker, q)) for q in configurations]
    assert sum(fast != exact for fast, exact in answers) <= 3
    assert 20 < sum(exact for _, exact in answers) < len(answers) - 20  # both kinds were seen


def test_batch_checks_answer_like_one_configuration_at_a_time(lab: WorldModel, ur10: RobotModel) -> None:
    """``none_collide`` / ``all_valid`` (one batch call) and ``segment_free`` (coarse to fine)
    agree with ``collision_free`` / ``check_path``; a clearance only ever rejects more."""
    checker = CollisionChecker(ur10, obstacles_from_world(lab, ":ur10"))
    rng = np.random.default_rng(5)
    configurations = np.array([ur10.random_configuration(rng) for _ in range(120)])
    for q in configurations:
        assert checker.none_collide(q[None]) == checker.collision_free(q)
    free = [q for q in configurations if checker.collision_free(q)]
    assert checker.none_collide(np.array(free)) and checker.all_valid(np.array(free))
    assert not checker.none_collide(configurations)  # some collide
    assert not checker.all_valid(np.array([ur10.upper + 0.1]))  # outside the joint limits
    for a, b in zip(free[:-1:2], free[1::2], strict=False):
        assert checker.segment_free(a, b) == checker.check_path(np.vstack([a, b])).ok
        if checker.segment_free(a, b, clearance=0.05):
            assert checker.segment_free(a, b)
    assert sum(checker.segment_free(a, b) for a, b in zip(free[:-1:2], free[1::2], strict=False)) > 0
