"""Whether an open box holds something, from a depth frame looking into it (synthetic frames)."""

from __future__ import annotations

import math

import numpy as np

from primitives.perception.box_occupancy import MIN_POINTS, box_occupancy
from skiros.device.interfaces import CameraIntrinsics, RGBDFrame
from skiros.world.pose import Pose

K = CameraIntrinsics(160, 120, 150.0, 150.0, 80.0, 60.0, 0.1, 5.0)
#: a camera 1 m over the floor (z = 0), looking straight down
CAMERA = Pose.from_xyz_rpy(0.0, 0.0, 1.0, roll=math.pi)
BOX = (0.19, 0.14, 0.11)  # a kit compartment's outline
BOX_POSE = Pose((0.0, 0.0, BOX[2] / 2))  # standing on the floor under the camera


def _frame(top: float | None, noise: float = 0.003) -> RGBDFrame:
    """A frame of the floor, with a block ``top`` m high and 8 × 6 cm in the middle (None: no block)."""
    v, u = np.mgrid[0 : K.height, 0 : K.width]
    x, y = (u - K.cx) / K.fx, -(v - K.cy) / K.fy  # world x, y per metre of depth (the camera looks down)
    depth = np.ones((K.height, K.width))
    if top is not None:
        block = (np.abs(x * (1.0 - top)) < 0.04) & (np.abs(y * (1.0 - top)) < 0.03)
        depth[block] = 1.0 - top
    depth = depth + np.random.default_rng(0).normal(0.0, noise, depth.shape)
    return RGBDFrame(np.zeros((K.height, K.width, 3), np.uint8), depth.astype(np.float32), None, CAMERA, 0.0)


def test_an_empty_box_is_free_and_in_view() -> None:
    seen = box_occupancy(_frame(None), K, BOX_POSE, BOX)
    assert seen.in_view and not seen.occupied and len(seen.points) < MIN_POINTS


def test_a_part_lying_in_the_box_occupies_it_where_it_lies() -> None:
    seen = box_occupancy(_frame(0.08), K, BOX_POSE, BOX)
    assert seen.occupied and len(seen.points) > 2 * MIN_POINTS  # ≈ 12 × 9 pixels of block
    assert np.all(np.abs(seen.points[:, 0]) < 0.045) and np.all(np.abs(seen.points[:, 1]) < 0.035)


def test_a_box_out_of_view_says_nothing() -> None:
    seen = box_occupancy(_frame(0.08), K, Pose((3.0, 0.0, BOX[2] / 2)), BOX)
    assert not seen.in_view and not seen.occupied


def test_something_above_the_rim_is_not_in_the_box() -> None:
    # fingers or a held part over the box, not in it
    seen = box_occupancy(_frame(0.3), K, BOX_POSE, BOX)
    assert seen.in_view and not seen.occupied
