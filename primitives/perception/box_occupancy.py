"""Whether an open box (a kit compartment) holds something, from one depth frame looking into it.

A part that dropped out of the fingers may have fallen into a compartment the world model
believes free; placing another part there jams it. A fixed camera looking into the kit tells:
the frame's points that lie inside the box's outline (inset from its walls) and higher than its
floor by more than the sensor's noise are something lying in it. The box's walls and floor, and
the camera's noise, give none; a part gives hundreds.

:func:`box_occupancy` is the function; the ``box_occupancy`` primitive (:class:`BoxOccupancyService`)
runs it on a named camera's capture. Neither writes the world model: the skill does, from what it
returns.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from primitives.control import DevicePrimitive
from primitives.perception.rgbd_segmentation import world_cloud
from skiros.device.interfaces import CameraIntrinsics, RGBDCamera, RGBDFrame
from skiros.world.pose import Pose

#: points this far (m) above a box's floor are something in it (the depth noise at 0.5 m is a few mm)
FLOOR_MARGIN = 0.02
#: the box's outline inset by this much (m) on every side: its walls and their noise stay out
WALL_INSET = 0.015
#: this many points inside make a box occupied (a part seen from 0.5 m gives hundreds)
MIN_POINTS = 40


@dataclass(frozen=True)
class Occupancy:
    """What one frame showed of a box: the points inside it (world frame), whether the box was
    in the camera's view at all (then ``points`` says something), and the time it took."""

    points: np.ndarray
    in_view: bool
    seconds: float

    @property
    def occupied(self) -> bool:
        return self.in_view and len(self.points) >= MIN_POINTS


def box_occupancy(
    frame: RGBDFrame, intrinsics: CameraIntrinsics, box_pose: Pose, box_size: tuple[float, float, float]
) -> Occupancy:
    """The points of ``frame`` inside the open box of outline ``box_size`` at ``box_pose`` (its
    centre, world frame), above its floor by :data:`FLOOR_MARGIN` and below its rim (a part in
    it, not the fingers above it)."""
    t0 = time.perf_counter()
    cloud = world_cloud(frame.depth, intrinsics, frame.camera_pose).reshape(-1, 3)
    cloud = cloud[np.isfinite(cloud).all(axis=1)].astype(np.float64)
    local = (cloud - np.asarray(box_pose.position)) @ np.asarray(box_pose.as_matrix())[:3, :3]
    half = np.asarray(box_size, dtype=float) / 2
    inside_outline = (np.abs(local[:, 0]) <= half[0] - WALL_INSET) & (np.abs(local[:, 1]) <= half[1] - WALL_INSET)
    floor_seen = inside_outline & (local[:, 2] <= -half[2] + FLOOR_MARGIN)
    above = inside_outline & (local[:, 2] > -half[2] + FLOOR_MARGIN) & (local[:, 2] <= half[2])
    # in view: the camera saw into the box — its floor, or something on it
    in_view = bool(np.count_nonzero(floor_seen) + np.count_nonzero(above) >= MIN_POINTS)
    return Occupancy(cloud[above], in_view, time.perf_counter() - t0)


class BoxOccupancyService(DevicePrimitive):
    """:func:`box_occupancy` on a capture of a named camera."""

    name = "box_occupancy"
    kind = "camera"
    interface = RGBDCamera

    def look(self, camera: str | None, box_pose: Pose, box_size: tuple[float, float, float]) -> Occupancy:
        device = self.device(camera)
        return box_occupancy(device.capture(), device.intrinsics, box_pose, box_size)


__all__ = ["FLOOR_MARGIN", "MIN_POINTS", "WALL_INSET", "BoxOccupancyService", "Occupancy", "box_occupancy"]
