"""The Franka Panda is a drop-in second robot: same devices, same interfaces."""

from __future__ import annotations

import numpy as np

from devices.sim import build_sim, scoring
from skiros.device.interfaces import Arm, Gripper, JointTrajectory, MotionStatus
from tests.devices.conftest import add_box, cell


def test_panda_arm_and_fingers_work() -> None:
    sim = build_sim(cell(), robot="panda")
    arm, gripper = sim.arm, sim.gripper
    assert isinstance(arm, Arm) and isinstance(gripper, Gripper)
    assert arm.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert "panda" in arm.model_path.rsplit("/", 1)[-1]
    q0 = arm.joint_positions()
    q1 = q0 + np.array([0.5, 0.2, -0.3, 0.3, 0.2, -0.2, 0.5])
    motion = arm.execute(JointTrajectory(arm.joint_names, np.linspace(0, 2.0, 6), np.linspace(q0, q1, 6)))
    sim.run_until(motion, timeout=5.0)
    assert motion.status is MotionStatus.SUCCEEDED, motion.message
    assert np.abs(arm.joint_positions() - q1).max() < 0.01
    assert gripper.width() > 0.07
    motion = gripper.close(20.0)
    sim.run_until(motion)
    assert motion.status is MotionStatus.SUCCEEDED and not gripper.grasp_detected()
    assert sim.devices.of_kind("base")
    sim.close()


def test_panda_holds_a_box_by_friction() -> None:
    probe = build_sim(cell(), robot="panda")
    tcp = probe.tcp_pose().position
    probe.close()
    size, top = 0.04, tcp[2] - 0.015
    wm = cell(table_top=top, table_xy=(tcp[0], tcp[1]))
    box = add_box(wm, "box", (tcp[0], tcp[1], top + size / 2), size, mass=0.5)
    sim = build_sim(wm, robot="panda")
    sim.clock.advance(0.2)
    motion = sim.run_until(sim.gripper.close(20.0))
    assert "grasped" in motion.message and sim.gripper.grasp_detected()
    before = sim.tcp_pose().inverse() * scoring.true_pose(sim.world, box)
    arm = sim.arm
    q0 = arm.joint_positions()
    q1 = q0 + np.array([1.0, -0.3, 0.0, 0.3, 0.0, 0.0, 0.0])
    motion = arm.execute(
        JointTrajectory(arm.joint_names, np.linspace(0, 0.8, 5), np.linspace(q0, q1, 5)), tracking_tolerance=0.1
    )
    sim.run_until(motion)
    assert motion.status is MotionStatus.SUCCEEDED, motion.message
    after = sim.tcp_pose().inverse() * scoring.true_pose(sim.world, box)
    assert before.distance_to(after)[0] < 0.005
    assert scoring.touching_links(sim.world, ":arm", box) == {"panda_leftfinger", "panda_rightfinger"}
    sim.close()
