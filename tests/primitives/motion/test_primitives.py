from __future__ import annotations

import math

import numpy as np
import pytest

from primitives.motion import MOTION_PRIMITIVES, CartesianMove, PlanJointMotion, PlanToPose, ur10_urdf_path
from skiros.device.interfaces import Arm, JointTrajectory, Motion, MotionStatus
from skiros.device.manager import DeviceManager
from skiros.primitive.manager import PrimitiveError, PrimitiveManager
from skiros.world import WorldModel
from skiros.world.pose import Pose
from tests.primitives.motion.conftest import UR10_HOME


class FakeArm(Arm):
    """An arm that reports a fixed state and records what it is asked to execute."""

    def __init__(self, q: np.ndarray) -> None:
        super().__init__("arm")
        self.q = np.asarray(q, dtype=float)
        self.executed: list[JointTrajectory] = []

    @property
    def joint_names(self) -> tuple[str, ...]:
        return (
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        )

    @property
    def model_path(self) -> str:
        return str(ur10_urdf_path())

    def joint_positions(self) -> np.ndarray:
        return self.q.copy()

    def execute(self, trajectory: JointTrajectory, *, tracking_tolerance: float = 0.05) -> Motion:
        self.executed.append(trajectory)
        return Motion(MotionStatus.SUCCEEDED)

    def stop(self) -> None:
        pass


@pytest.fixture
def manager() -> PrimitiveManager:
    return PrimitiveManager(DeviceManager([FakeArm(UR10_HOME)]), MOTION_PRIMITIVES)


def _wall_world(empty: WorldModel) -> tuple[WorldModel, str]:
    with empty.transaction() as tx:
        robot = tx.add_element("skiros:Robot", pose=Pose((0.0, 0.0, 0.0)))
        arm = tx.add_element("skiros:Arm", parent=robot, pose=Pose((0.0, 0.0, 0.5)))
        tx.add_element(
            "skiros:Furniture",
            pose=Pose((0.7, 0.0, 0.8)),
            properties={"skiros:sizeX": 0.8, "skiros:sizeY": 0.05, "skiros:sizeZ": 1.0},
        )
    return empty, arm


def test_primitives_register_by_name(manager: PrimitiveManager) -> None:
    assert {"plan_joint_motion", "plan_to_pose", "cartesian_move"} <= set(manager.names())
    p = manager.get("plan_joint_motion")
    assert isinstance(p, PlanJointMotion) and p.robot.dof == 6  # the model from the arm's model_path


def test_plan_to_pose_around_a_world_wall_and_execute(manager: PrimitiveManager, empty: WorldModel) -> None:
    wm, arm = _wall_world(empty)
    prim = manager.get("plan_to_pose")
    assert isinstance(prim, PlanToPose)
    assert prim.set_scene(wm, arm) == 1
    start = prim.robot.ik(Pose.from_xyz_rpy(0.7, 0.4, 0.3, roll=math.pi), UR10_HOME).q
    plan = prim.plan(Pose.from_xyz_rpy(0.7, -0.4, 0.3, roll=math.pi), start=start, timeout=5.0)
    assert plan.ok, plan.message
    assert plan.trajectory is not None and prim.checker.check_path(plan.trajectory.positions).ok
    assert {"ik", "planning"} <= set(plan.times)
    assert prim.execute(plan).status is MotionStatus.SUCCEEDED
    assert prim.arm.executed[-1] is plan.trajectory


def test_unreachable_pose_is_a_typed_failure(manager: PrimitiveManager) -> None:
    plan = manager.get("plan_to_pose").plan(Pose((4.0, 0.0, 0.0)))
    assert not plan.ok and plan.failure == "unreachable" and plan.trajectory is None
    motion = manager.get("plan_to_pose").execute(plan)
    assert motion.status is MotionStatus.FAILED and "not executed" in motion.message


def test_joint_motion_from_the_arm_state(manager: PrimitiveManager) -> None:
    plan = manager.get("plan_joint_motion").plan(UR10_HOME + 0.3)
    assert plan.ok and np.allclose(plan.trajectory.positions[0], UR10_HOME)
    assert np.allclose(plan.trajectory.positions[-1], UR10_HOME + 0.3)


def test_cartesian_move_primitive(manager: PrimitiveManager) -> None:
    prim = manager.get("cartesian_move")
    assert isinstance(prim, CartesianMove)
    plan = prim.plan(0.1)
    assert plan.ok and plan.trajectory is not None and plan.failure == "none"


def test_without_an_arm_the_error_says_so() -> None:
    prim = PlanJointMotion(DeviceManager())
    with pytest.raises(PrimitiveError, match="no Arm device"):
        prim.plan(UR10_HOME)
