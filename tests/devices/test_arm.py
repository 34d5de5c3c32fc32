"""The simulated arm: following trajectories, stopping on collisions, refusing bad input."""

from __future__ import annotations

import numpy as np
import pytest

from devices.sim import build_sim
from skiros.device.interfaces import JointTrajectory, MotionStatus
from tests.devices.conftest import UR10_HOME_TCP, add_box, cell


def _trajectory(names, q0, q1, duration, n=5) -> JointTrajectory:
    return JointTrajectory(tuple(names), np.linspace(0.0, duration, n), np.linspace(q0, q1, n))


def test_arm_follows_a_trajectory_within_tolerance(sim_cell) -> None:
    arm = sim_cell.arm
    assert arm.joint_names[0] == "shoulder_pan_joint" and len(arm.joint_names) == 6
    assert arm.model_path.endswith(".urdf")
    q0 = arm.joint_positions()
    q1 = q0 + np.array([0.6, -0.4, 0.5, 0.3, -0.3, 1.0])
    motion = arm.execute(_trajectory(arm.joint_names, q0, q1, 2.0), tracking_tolerance=0.05)
    sim_cell.run_until(motion, timeout=5.0)
    assert motion.status is MotionStatus.SUCCEEDED, motion.message
    assert motion.progress == 1.0
    assert 0.0 < motion.max_tracking_error < 0.05
    assert np.abs(arm.joint_positions() - q1).max() < 0.01


def test_trajectory_through_an_obstacle_fails_and_the_arm_stops() -> None:
    wm = cell()
    sim = build_sim(wm)
    # a crate in the gripper's way when the shoulder pans by +45°
    r = np.hypot(UR10_HOME_TCP[0], UR10_HOME_TCP[1])
    angle = np.arctan2(UR10_HOME_TCP[1], UR10_HOME_TCP[0]) + np.radians(45)
    add_box(wm, "crate", (r * np.cos(angle), r * np.sin(angle), UR10_HOME_TCP[2]), 0.15, cls="skiros:Table")
    sim.world.sync_from_world_model()
    arm = sim.arm
    q0 = arm.joint_positions()
    q1 = q0 + np.array([1.5, 0, 0, 0, 0, 0])
    motion = arm.execute(_trajectory(arm.joint_names, q0, q1, 2.0))
    sim.run_until(motion, timeout=5.0)
    assert motion.status is MotionStatus.FAILED
    assert "collision" in motion.message and ":crate" in motion.message
    stopped_at = arm.joint_positions()
    assert stopped_at[0] < q0[0] + np.radians(45)
    sim.clock.advance(0.5)
    assert np.abs(arm.joint_velocities()).max() < 0.05
    assert np.abs(arm.joint_positions() - stopped_at).max() < 0.05
    sim.close()


def test_a_move_away_from_the_obstacle_the_arm_stopped_at_runs_one_pressing_deeper_stops() -> None:
    """Stopped in contact (or with a released part leaning on a finger), the arm can leave: a
    contact it starts in is no collision unless it presses deeper (seed 105 of the kitting bench:
    every way home, the escape upwards first, stopped at once on the part touching a finger)."""
    wm = cell()
    sim = build_sim(wm)
    r = np.hypot(UR10_HOME_TCP[0], UR10_HOME_TCP[1])
    angle = np.arctan2(UR10_HOME_TCP[1], UR10_HOME_TCP[0]) + np.radians(45)
    add_box(wm, "crate", (r * np.cos(angle), r * np.sin(angle), UR10_HOME_TCP[2]), 0.15, cls="skiros:Table")
    sim.world.sync_from_world_model()
    arm = sim.arm
    q0 = arm.joint_positions()
    into = arm.execute(_trajectory(arm.joint_names, q0, q0 + np.array([1.5, 0, 0, 0, 0, 0]), 2.0))
    sim.run_until(into, timeout=5.0)
    assert into.status is MotionStatus.FAILED and ":crate" in into.message
    stopped_at = arm.joint_positions()
    assert arm._contacts(), "the arm stopped touching the crate"  # the situation this test is about
    deeper = arm.execute(_trajectory(arm.joint_names, stopped_at, stopped_at + np.array([0.3, 0, 0, 0, 0, 0]), 1.0))
    sim.run_until(deeper, timeout=5.0)
    # pressing on stops it: the contact deepens, or the crate holds the arm back beyond its tolerance
    assert deeper.status is MotionStatus.FAILED, deeper.message
    assert ":crate" in deeper.message or "tracking error" in deeper.message
    assert arm.joint_positions()[0] < stopped_at[0] + 0.05  # not pushed on through
    here = arm.joint_positions()
    away = arm.execute(_trajectory(arm.joint_names, here, q0, 2.0))
    sim.run_until(away, timeout=5.0)
    assert away.status is MotionStatus.SUCCEEDED, away.message
    assert not arm._contacts() and np.abs(arm.joint_positions() - q0).max() < 0.01
    sim.close()


def test_targets_outside_the_joint_limits_fail_without_moving(sim_cell) -> None:
    arm = sim_cell.arm
    q0 = arm.joint_positions()
    q1 = q0.copy()
    q1[2] = 4.0  # the elbow turns ±π
    motion = arm.execute(_trajectory(arm.joint_names, q0, q1, 1.0))
    assert motion.status is MotionStatus.FAILED and "elbow_joint" in motion.message and "limits" in motion.message


def test_a_trajectory_not_starting_at_the_arm_fails(sim_cell) -> None:
    arm = sim_cell.arm
    q0 = arm.joint_positions() + 0.3
    motion = arm.execute(_trajectory(arm.joint_names, q0, q0, 1.0))
    assert motion.status is MotionStatus.FAILED and "starts" in motion.message


def test_malformed_trajectories_raise(sim_cell) -> None:
    arm = sim_cell.arm
    q0 = arm.joint_positions()
    with pytest.raises(ValueError, match="lacks joints"):
        arm.execute(_trajectory(arm.joint_names[:5], q0[:5], q0[:5], 1.0))
    with pytest.raises(ValueError, match="increase"):
        arm.execute(JointTrajectory(arm.joint_names, np.array([0.0, 0.0]), np.array([q0, q0])))


def test_stop_holds_the_arm(sim_cell) -> None:
    arm = sim_cell.arm
    q0 = arm.joint_positions()
    motion = arm.execute(_trajectory(arm.joint_names, q0, q0 + 0.8, 2.0))
    sim_cell.clock.advance(0.5)
    arm.stop()
    assert motion.status is MotionStatus.STOPPED
    held = arm.joint_positions()
    sim_cell.clock.advance(0.5)
    assert np.abs(arm.joint_positions() - held).max() < 0.02


def test_a_trajectory_too_fast_to_follow_fails_on_tracking_error(sim_cell) -> None:
    arm = sim_cell.arm
    q0 = arm.joint_positions()
    q1 = q0 + np.array([1.0, 0, 0, 0, 0, 0])
    motion = arm.execute(_trajectory(arm.joint_names, q0, q1, 0.05, n=2), tracking_tolerance=0.05)
    sim_cell.run_until(motion, timeout=2.0)
    assert motion.status is MotionStatus.FAILED
    assert "tracking error" in motion.message and "shoulder_pan_joint" in motion.message
    assert motion.max_tracking_error > 0.05
