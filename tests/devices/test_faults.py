"""The fault catalogue: each fault does what it says to the devices' outputs, once, and bad names are refused."""

from __future__ import annotations

import numpy as np
import pytest

from devices.plugin import FAULT_NAMES, PYBULLET_OPTIONS
from devices.sim import build_sim
from devices.sim.faults import CATALOGUE, FAULTS, inject
from devices.sim.pallet_load import on_pallet, true_part_pose
from devices.sim.robot import SimModelError
from skiros.cli.common import load_world
from skiros.device.interfaces import JointTrajectory, MotionStatus

LOAD = [{"template": "kit:alternator_model", "count": 2}]


@pytest.fixture
def lab():
    wm = load_world("kitting_experiment.ttl")
    sim = build_sim(wm, "ur10", seed=3, camera_noise=None, pallet_load=LOAD, operator="auto")
    yield wm, sim
    sim.close()


def _still(sim, seconds: float = 1.0) -> JointTrajectory:
    q = sim.arm.joint_positions()
    return JointTrajectory(sim.arm.joint_names, np.array([0.0, seconds]), np.array([q, q]))


def _move(sim, dq: float = 0.4, seconds: float = 2.0) -> JointTrajectory:
    q = sim.arm.joint_positions()
    goal = q.copy()
    goal[0] += dq
    times = np.linspace(0.0, seconds, 50)
    return JointTrajectory(sim.arm.joint_names, times, np.array([q + (goal - q) * (t / seconds) for t in times]))


def test_the_task_file_schema_accepts_exactly_the_catalogue() -> None:
    assert FAULT_NAMES == FAULTS == tuple(CATALOGUE)
    assert PYBULLET_OPTIONS["properties"]["faults"]["items"]["enum"] == list(FAULTS)
    assert all(f.summary for f in CATALOGUE.values())


def test_an_unknown_fault_is_refused_by_name(lab) -> None:
    _, sim = lab
    with pytest.raises(SimModelError, match=r"unknown fault 'slip_twice'.*slip_once"):
        inject(sim, ["slip_twice"])


@pytest.mark.parametrize("fault", ["black_frame_once", "nan_depth_once", "dropped_frame_once"])
def test_a_camera_fault_spoils_the_second_frame_only(lab, fault: str) -> None:
    _, sim = lab
    (listener,) = inject(sim, [fault])
    camera = sim.cameras["wrist_camera"]
    first = sim.cameras["camera_left"].capture()
    assert np.isfinite(first.depth).any() and first.rgb.any() and not listener.fired
    if fault == "dropped_frame_once":
        with pytest.raises(TimeoutError, match=r"wrist_camera.*dropped"):
            camera.capture()
    else:
        second = camera.capture()
        if fault == "black_frame_once":
            assert not second.rgb.any() and not second.depth.any()
        else:
            assert second.rgb.any() and np.isnan(second.depth).all()
    assert listener.fired and listener.camera == "wrist_camera"
    third = camera.capture()
    assert third.rgb.any() and np.isfinite(third.depth).any()


def test_a_silent_arm_accepts_a_trajectory_and_never_answers(lab) -> None:
    _, sim = lab
    inject(sim, ["arm_silent_once"])
    assert sim.run_until(sim.arm.execute(_still(sim)), timeout=3.0).status is MotionStatus.SUCCEEDED
    q0 = sim.arm.joint_positions()
    lost = sim.run_until(sim.arm.execute(_move(sim)), timeout=5.0)
    assert lost.status is MotionStatus.RUNNING and lost.progress == 0.0
    assert np.allclose(sim.arm.joint_positions(), q0, atol=1e-3)  # it did not move
    assert sim.run_until(sim.arm.execute(_move(sim)), timeout=5.0).status is MotionStatus.SUCCEEDED


def test_a_driver_error_raises_from_the_second_trajectory(lab) -> None:
    _, sim = lab
    inject(sim, ["skill_exception_once"])
    sim.run_until(sim.arm.execute(_still(sim)), timeout=3.0)
    with pytest.raises(RuntimeError, match="driver: connection reset"):
        sim.arm.execute(_still(sim))
    assert sim.run_until(sim.arm.execute(_still(sim)), timeout=3.0).status is MotionStatus.SUCCEEDED


def test_a_tracking_error_fails_the_motion_by_the_arms_own_check_and_the_drives_recover(lab) -> None:
    _, sim = lab
    (listener,) = inject(sim, ["tracking_error_once"])
    effort = sim.arm.effort.copy()
    failed = sim.run_until(sim.arm.execute(_move(sim, 0.6, 3.0)), timeout=6.0)
    assert listener.fired and failed.status is MotionStatus.FAILED and "tracking error" in failed.message
    sim.clock.advance(1.5)
    assert np.array_equal(sim.arm.effort, effort)
    assert sim.run_until(sim.arm.execute(_still(sim)), timeout=3.0).status is MotionStatus.SUCCEEDED


def test_an_obstacle_drops_onto_a_long_motion_and_the_operator_takes_it_away(lab) -> None:
    _, sim = lab
    (listener,) = inject(sim, ["obstacle_on_path_once"])
    hit = sim.run_until(sim.arm.execute(_move(sim, 1.2, 3.0)), timeout=6.0)
    assert listener.fired and hit.status is MotionStatus.FAILED and "collision" in hit.message
    from skiros.device.interfaces import OperatorReport

    assert sim.operator.ask(OperatorReport("failure", "stopped")) == "continue"
    assert listener.removed and "dropped_obstacle" not in sim.world.unmodeled


def test_a_part_is_knocked_off_the_pallet_when_the_open_gripper_comes_near(lab) -> None:
    _, sim = lab
    (listener,) = inject(sim, ["part_knocked_off_once"])
    part = sim.pallet_parts[0]
    listener._knock_off(part)  # as when the tool point comes within reach of it
    sim.clock.advance(1.0)
    assert listener.fired and part not in on_pallet(sim.world, sim.pallet_parts, ":pallet")
    z = true_part_pose(sim.world, part).position[2]
    assert 0.0 < z < 0.2  # on the floor beside the pallet, not falling for ever
