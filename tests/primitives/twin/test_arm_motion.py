"""The tabletop arm's IK and collision model: whole turns towards the seed, and the gripper as
palm and fingers as far apart as they hold."""

from __future__ import annotations

import math

import numpy as np

from primitives.motion.collision import CollisionChecker, Obstacle
from primitives.motion.kinematics import ur10_model
from primitives.twin.arm_motion import GRIPPER_BOX, TCP_OFFSET, down_pose, gripper_boxes, nearest_turn
from skiros.world.pose import Pose


def test_a_joint_a_whole_turn_away_comes_back_to_the_seed():
    robot = ur10_model("tool0")
    seed = np.array([0.3, -1.2, 1.0, -1.4, -1.57, 0.2])
    far = seed + np.array([2 * math.pi, 0.0, 0.0, -2 * math.pi, 0.0, 2 * math.pi]) + 0.05
    near = nearest_turn(far, seed, robot.lower, robot.upper)
    assert np.allclose(near, seed + 0.05)
    assert np.allclose(robot.fk(near).as_matrix(), robot.fk(far).as_matrix(), atol=1e-9)  # the same pose


def test_a_turn_beyond_the_limits_is_not_taken():
    robot = ur10_model("tool0")
    seed = np.zeros(robot.dof)
    q = np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0])  # the elbow may not turn a whole turn (±π)
    assert np.allclose(nearest_turn(q, seed + np.array([0, 0, -2.0, 0, 0, 0]), robot.lower, robot.upper), q)


def test_fingers_holding_a_cube_clear_a_neighbour_the_open_gripper_box_hits():
    robot = ur10_model("tool0")
    checker = CollisionChecker(robot)
    tcp = down_pose(0.7, 0.0, 0.3, yaw=0.0)  # fingers close along the world's y
    ik = robot.ik(tcp * TCP_OFFSET.inverse(), robot.neutral(), seeds=20)
    assert ik.ok
    q = ik.q
    # a box beside the fingers, 6 cm from the TCP along the closing direction, below the palm
    neighbour = Obstacle("neighbour", (0.1, 0.04, 0.1), Pose((0.7, 0.08, 0.24)))
    checker.set_obstacles([neighbour])
    checker.attach([GRIPPER_BOX])
    assert not checker.is_valid(q)
    checker.attach(gripper_boxes(0.05))
    assert checker.is_valid(q)
    checker.attach(gripper_boxes(0.17))  # the fingers open wide reach it again
    assert not checker.is_valid(q)
