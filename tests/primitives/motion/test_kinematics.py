from __future__ import annotations

import numpy as np
import pytest

from primitives.motion import ModelError, RobotModel, model_from_path, panda_urdf_path, ur10_urdf_path
from primitives.motion.kinematics import IK_POSITION_TOLERANCE, IK_ROTATION_TOLERANCE
from skiros.world.pose import Pose


def test_models_keep_only_the_arm_chain(ur10: RobotModel, panda: RobotModel) -> None:
    assert ur10.dof == 6 and ur10.joint_names[0] == "shoulder_pan_joint" and ur10.tool_frame == "tool0"
    assert panda.dof == 7 and "panda_finger_joint1" in panda.locked_joints
    assert np.all(ur10.velocity_limits > 0) and np.all(panda.upper > panda.lower)


def test_ik_reaches_fk_of_random_configurations(robot_and_home) -> None:
    robot, _ = robot_and_home
    rng = np.random.default_rng(7)
    solved = 0
    for _ in range(30):
        target = robot.fk(robot.random_configuration(rng))
        result = robot.ik(target, robot.random_configuration(rng), rng=rng)
        if result.ok:
            solved += 1
            assert robot.within_limits(result.q)
            pos, rot = robot.fk(result.q).distance_to(target)  # independent FK verification
            assert pos < IK_POSITION_TOLERANCE and rot < IK_ROTATION_TOLERANCE
            assert result.position_error == pytest.approx(pos, abs=1e-9)
    assert solved >= 28, f"{solved}/30 reachable poses solved"


def test_ik_from_a_nearby_seed_needs_one_seed_and_stays_close(ur10: RobotModel) -> None:
    q = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2])
    target = ur10.fk(q)
    result = ur10.ik(target, q + 0.05)
    assert result.ok and result.seeds_tried == 1 and np.max(np.abs(result.q - q)) < 0.1


def test_unreachable_pose_is_a_result_not_an_exception(robot_and_home) -> None:
    robot, home = robot_and_home
    result = robot.ik(Pose((3.0, 0.0, 0.5)), home, seeds=4)
    assert not result.ok
    assert "unreachable" in result.message and result.position_error > 1.0 and result.seeds_tried == 4


def test_invalid_target_is_a_failed_result(ur10: RobotModel) -> None:
    result = ur10.ik(Pose((0.5, 0.0, 0.5), (0.0, 0.0, 0.0, 2.0)))
    assert not result.ok and "invalid target" in result.message


def test_fk_and_jacobian_agree_with_finite_differences(panda: RobotModel) -> None:
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.1, 1.5, 0.5])
    jac = panda.jacobian(q)
    eps = 1e-6
    for j in range(panda.dof):
        dq = np.zeros(panda.dof)
        dq[j] = eps
        dp = (np.asarray(panda.fk(q + dq).position) - np.asarray(panda.fk(q - dq).position)) / (2 * eps)
        assert np.allclose(dp, jac[:3, j], atol=1e-5)
    m = panda.fk_matrix(q)
    assert np.allclose(m[:3, 3], panda.fk(q).position)


def test_missing_urdf_names_the_file(tmp_path) -> None:
    missing = tmp_path / "nowhere" / "robot.urdf"
    with pytest.raises(ModelError, match=r"nowhere/robot\.urdf"):
        RobotModel.from_urdf(missing, "tool0")
    with pytest.raises(ModelError, match="no frame 'no_such_frame'"):
        RobotModel.from_urdf(ur10_urdf_path(), "no_such_frame")


def test_shipped_urdfs_are_found_without_importing_pybullet() -> None:
    assert ur10_urdf_path().is_file() and panda_urdf_path().is_file()
    assert model_from_path("ur10.urdf").dof == 6  # a device's model name resolves to the shipped model
    assert model_from_path(panda_urdf_path()).tool_frame == "panda_hand"
