"""The simulated gripper: a friction grasp that holds through a fast move, sensing, the weld switch."""

from __future__ import annotations

import numpy as np
import pytest

from devices.sim import SimRobot, build_sim, scoring
from skiros.device.interfaces import JointTrajectory, MotionStatus
from tests.devices.conftest import UR10_HOME_TCP, add_box, cell

BOX = 0.06


def _box_on_table(grasp_mode: str = "friction") -> tuple[SimRobot, str]:
    """A 1 kg box on a table, between the open fingers of the UR10 at its home pose."""
    top = UR10_HOME_TCP[2] - 0.025
    wm = cell(table_top=top)
    box = add_box(wm, "box", (UR10_HOME_TCP[0], UR10_HOME_TCP[1], top + BOX / 2), BOX, mass=1.0)
    sim = build_sim(wm, grasp_mode=grasp_mode)
    sim.clock.advance(0.2)
    return sim, box


def _fast_moves(sim: SimRobot) -> None:
    """Lift 0.5 rad in 0.4 s, swing 1.5 rad in 0.7 s (≈ 2 rad/s, abrupt starts), then tilt."""
    arm = sim.arm
    for dq, duration in (([0, -0.5, 0, 0, 0, 0], 0.4), ([1.5, 0, 0, 0, 0, 0], 0.7), ([0, 0.3, -0.4, 0.4, 0, 0], 0.5)):
        q0 = arm.joint_positions()
        q1 = q0 + np.array(dq)
        motion = arm.execute(
            JointTrajectory(arm.joint_names, np.linspace(0, duration, 5), np.linspace(q0, q1, 5)),
            tracking_tolerance=0.1,
        )
        sim.run_until(motion, timeout=3.0)
        assert motion.status is MotionStatus.SUCCEEDED, motion.message


@pytest.mark.parametrize("grasp_mode", ["friction", "weld"])
def test_grasp_holds_a_1kg_box_through_a_fast_move(grasp_mode: str) -> None:
    sim, box = _box_on_table(grasp_mode)
    motion = sim.gripper.close(force=40.0)
    sim.run_until(motion)
    assert motion.status is MotionStatus.SUCCEEDED and "grasped" in motion.message
    assert sim.gripper.grasp_detected()
    assert sim.gripper.width() == pytest.approx(BOX, abs=0.003)
    assert sim.gripper.force() == pytest.approx(40.0, rel=0.1)
    start_box = scoring.true_pose(sim.world, box)
    before = sim.tcp_pose().inverse() * start_box
    _fast_moves(sim)
    after = sim.tcp_pose().inverse() * scoring.true_pose(sim.world, box)
    moved, _ = start_box.distance_to(scoring.true_pose(sim.world, box))
    slip, turn = before.distance_to(after)
    assert moved > 0.5  # the box travelled with the gripper…
    assert slip < 0.01 and turn < 0.05  # …without slipping in the fingers
    assert scoring.touching_links(sim.world, ":arm", box) == {"gripper_finger_left", "gripper_finger_right"}
    assert sim.gripper.grasp_detected()
    # opening drops it
    sim.run_until(sim.gripper.open())
    sim.clock.advance(1.0)
    assert scoring.true_pose(sim.world, box).position[2] < 0.3
    sim.close()


def test_closing_on_nothing_detects_no_grasp(sim_cell) -> None:
    gripper = sim_cell.gripper
    assert gripper.width() == pytest.approx(gripper.max_width, abs=1e-3)
    assert not gripper.grasp_detected()
    motion = gripper.close()
    sim_cell.run_until(motion)
    assert motion.status is MotionStatus.SUCCEEDED and motion.message == "closed on nothing"
    assert gripper.width() < 0.002
    assert not gripper.grasp_detected()
    motion = gripper.open(0.1)
    sim_cell.run_until(motion)
    assert motion.status is MotionStatus.SUCCEEDED
    assert gripper.width() == pytest.approx(0.1, abs=0.002)


def test_bad_gripper_commands_fail(sim_cell) -> None:
    assert sim_cell.gripper.open(1.0).status is MotionStatus.FAILED
    assert sim_cell.gripper.close(force=-1.0).status is MotionStatus.FAILED
    with pytest.raises(ValueError, match="grasp_mode"):
        build_sim(cell(), grasp_mode="glue")
