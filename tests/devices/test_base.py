"""The kinematic mobile base carries the robot and what is mounted on it."""

from __future__ import annotations

import math

import pytest

from devices.sim import build_sim, scoring
from skiros.device.interfaces import MotionStatus
from skiros.world import WorldModel
from skiros.world.pose import Pose
from tests.devices.conftest import add_box, cell


def test_base_moves_the_arm_base_by_the_commanded_displacement(sim_cell) -> None:
    world, base = sim_cell.world, sim_cell.base
    assert base is not None and base.name == "base"
    arm_body = world.body_of(":arm")
    start = world.body_pose(arm_body)
    assert base.pose().position == pytest.approx((0.0, 0.0, 0.0))
    motion = base.go_to(Pose((1.0, 0.5, 0.0)))
    sim_cell.run_until(motion, timeout=10.0)
    assert motion.status is MotionStatus.SUCCEEDED, motion.message
    # 1.118 m at 0.5 m/s
    assert sim_cell.clock.now() == pytest.approx(math.hypot(1.0, 0.5) / 0.5, abs=0.05)
    end = world.body_pose(arm_body)
    assert [b - a for a, b in zip(start.position, end.position, strict=True)] == pytest.approx(
        [1.0, 0.5, 0.0], abs=1e-9
    )
    assert base.pose().position == pytest.approx((1.0, 0.5, 0.0))
    chassis = world.body_pose(world.body_of(":base"))
    assert chassis.position == pytest.approx((1.0, 0.5, 0.15))


def test_following_a_path_turns_the_robot_and_carries_the_kit(lab: WorldModel) -> None:
    sim = build_sim(lab)
    world = sim.world
    box_before = scoring.true_pose(world, ":kitting_box")
    # back off from the table, turn right, drive away from the pallet
    goal = Pose.from_xyz_rpy(-0.5, -1.0, 0.0, yaw=-math.pi / 2)
    path = [Pose((-0.5, 0.0, 0.0)), Pose.from_xyz_rpy(-0.5, 0.0, 0.0, yaw=-math.pi / 2), goal]
    motion = sim.base.follow_path(path)
    sim.run_until(motion, timeout=20.0)
    assert motion.status is MotionStatus.SUCCEEDED, motion.message
    assert sim.base.pose().rpy()[2] == pytest.approx(-math.pi / 2, abs=1e-6)
    expected = goal * box_before
    assert scoring.true_pose(world, ":kitting_box").distance_to(expected)[0] < 1e-6
    sim.close()


def test_base_stops_at_an_obstacle() -> None:
    wm = cell()
    add_box(wm, "wall", (1.5, 0.0, 0.5), 1.0, cls="skiros:Table")
    sim = build_sim(wm)
    motion = sim.base.go_to(Pose((3.0, 0.0, 0.0)))
    sim.run_until(motion, timeout=10.0)
    assert motion.status is MotionStatus.FAILED and ":wall" in motion.message
    assert sim.base.pose().position[0] < 1.0
    sim.close()


def test_a_part_in_the_kitting_box_rides_along(lab: WorldModel) -> None:
    sim = build_sim(lab)
    world = sim.world
    at = lab.pose_of(":compartment_a").position
    part = add_box(lab, "bolt_box", (at[0], at[1], at[2] - 0.055 + 0.03), 0.06, mass=0.5)
    world.sync_from_world_model()
    sim.clock.advance(0.3)
    assert scoring.is_inside(world, part, ":compartment_a")
    motion = sim.base.follow_path([Pose((-0.5, 0.0, 0.0)), Pose.from_xyz_rpy(-0.5, 0.0, 0.0, yaw=-1.0)])
    sim.run_until(motion, timeout=10.0)
    assert motion.status is MotionStatus.SUCCEEDED, motion.message
    sim.clock.advance(0.3)
    assert scoring.is_inside(world, part, ":compartment_a")
    assert scoring.containing(world, part, [":compartment_b", ":compartment_a"]) == ":compartment_a"
    sim.close()
