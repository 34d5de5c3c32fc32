"""build_sim on the kitting lab: the devices, their names, camera mounts that follow the robot."""

from __future__ import annotations

import pytest

from devices.sim import build_sim
from skiros.world import WorldModel
from skiros.world.pose import Pose


def test_lab_devices_are_named_after_their_elements(lab: WorldModel) -> None:
    sim = build_sim(lab)
    try:
        names = set(sim.devices.names())
        assert {"ur10", "gripper", "mobile_base"} <= names
        assert sim.devices.get("ur10") is sim.arm
        assert sim.devices.of_kind("base") == [sim.base]
    finally:
        sim.close()


def test_camera_mounts_follow_the_gripper_and_the_base(lab: WorldModel) -> None:
    pytest.importorskip("devices.sim.camera")
    sim = build_sim(lab)
    try:
        assert set(sim.cameras) == {"wrist_camera", "camera_left", "camera_right", "camera_kit"}
        wrist, left = sim.cameras["wrist_camera"], sim.cameras["camera_left"]
        offset = lab.pose_of(":wrist_camera", ":gripper")
        d, a = wrist.extrinsics().distance_to(sim.gripper_pose() * offset)
        assert d < 1e-6 and a < 2e-3  # float32 quaternions from PyBullet
        assert left.extrinsics().distance_to(lab.pose_of(":camera_left"))[0] < 1e-9
        sim.run_until(sim.base.go_to(Pose((-0.4, 0.0, 0.0))), timeout=5.0)
        assert left.extrinsics().position == pytest.approx((-0.4, 0.45, 1.6))
        d, _ = wrist.extrinsics().distance_to(sim.gripper_pose() * offset)
        assert d < 1e-6
        assert sim.gripper_pose().position[0] == pytest.approx(lab.pose_of(":ur10").position[0] - 0.4 + 0.688, abs=0.01)
    finally:
        sim.close()
