"""Fiducial markers rendered in the PyBullet twin and found with OpenCV's aruco: the id, and a
pose in the camera's optical frame within millimetres to a few centimetres of the truth, from the
marker size alone; unknown families and refinements are refused by name."""

from __future__ import annotations

import math

import pytest

from devices.sim.camera import intrinsics_from_fov, look_at
from devices.sim.fiducials import MarkerScene, marker_image
from primitives.perception.fiducials import find_markers, marker_poses
from skiros.world.pose import Pose

FAMILY = "DICT_APRILTAG_36h11"


@pytest.fixture
def scene():
    s = MarkerScene()
    yield s
    s.close()


@pytest.mark.parametrize(("distance", "tilt", "yaw"), [(1.0, 0.0, 0.0), (1.5, 0.3, -0.3), (2.0, 0.2, 0.4)])
def test_a_rendered_marker_is_found_where_it_is(scene: MarkerScene, distance: float, tilt: float, yaw: float) -> None:
    truth = Pose.from_xyz_rpy(distance, 0.1, 1.05, pitch=-math.pi / 2 + tilt, yaw=yaw)  # facing the camera
    scene.add(FAMILY, 3, 0.16, truth)
    scene.add(FAMILY, 9, 0.16, Pose.from_xyz_rpy(distance, -0.3, 1.0, pitch=math.pi / 2))  # facing away: not seen
    k = intrinsics_from_fov(640, 480, 60.0)
    camera = look_at((0.0, 0.0, 1.0), (2.0, 0.0, 1.0))
    found = marker_poses(scene.render(camera, k), FAMILY, k, lambda marker: 0.16)
    assert [m.id for m in found] == [3]
    position_error, angle_error = found[0].pose.distance_to(camera.inverse() * truth)
    assert position_error < 0.01 * distance**2
    assert angle_error < 0.05


def test_a_marker_of_unknown_size_gets_no_pose_and_a_moved_one_is_seen_moved(scene: MarkerScene) -> None:
    scene.add(FAMILY, 3, 0.16, Pose.from_xyz_rpy(1.2, 0.0, 1.0, pitch=-math.pi / 2))
    k = intrinsics_from_fov(640, 480, 60.0)
    camera = look_at((0.0, 0.0, 1.0), (2.0, 0.0, 1.0))
    assert marker_poses(scene.render(camera, k), FAMILY, k, lambda marker: None) == []
    scene.move(FAMILY, 3, Pose.from_xyz_rpy(1.2, 0.2, 1.0, pitch=-math.pi / 2))
    [seen] = marker_poses(scene.render(camera, k), FAMILY, k, lambda marker: 0.16)
    assert seen.pose.position[0] == pytest.approx(-0.2, abs=0.01)  # the camera's x points right: world -y


def test_unknown_names_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown marker family 'DICT_NOPE'"):
        marker_image("DICT_NOPE", 1)
    with pytest.raises(ValueError, match="refine must be one of"):
        find_markers(marker_image(FAMILY, 1), FAMILY, refine="best")
    assert [m.id for m in find_markers(marker_image(FAMILY, 1), FAMILY)] == [1]
