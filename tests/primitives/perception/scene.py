"""A table-top scene for the perception tests: floor, a table, two boxes on it, one camera."""

from __future__ import annotations

from dataclasses import dataclass

import pybullet as p

from devices.sim.camera import SimRGBDCamera, kinect_v1_intrinsics, look_at
from devices.sim.noise import DepthNoise
from skiros.device.interfaces import RGBDFrame
from skiros.world.pose import Pose

TABLE_TOP = 0.7
#: (half extents, centre) of the two boxes standing on the table
BOXES = (((0.05, 0.04, 0.06), (-0.15, 0.05, TABLE_TOP + 0.06)), ((0.04, 0.06, 0.04), (0.15, -0.02, TABLE_TOP + 0.04)))
INTRINSICS = kinect_v1_intrinsics()
CAMERA = look_at((0.0, -0.75, 1.35), (0.0, 0.0, TABLE_TOP))


@dataclass
class TableScene:
    client: int
    table: int
    boxes: list[int]
    camera_pose: Pose

    def capture(self, noise: DepthNoise | None = None, seed: int = 0) -> RGBDFrame:
        pose = self.camera_pose
        return SimRGBDCamera(self, "cam", lambda: pose, INTRINSICS, noise, seed).capture()


def box(client: int, half: tuple[float, float, float], centre: tuple[float, float, float], rgba: list[float]) -> int:
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=client)
    return p.createMultiBody(0, col, vis, basePosition=centre, physicsClientId=client)


def make_table_scene() -> TableScene:
    """Connect a DIRECT client and build the scene (the caller disconnects ``scene.client``)."""
    client = p.connect(p.DIRECT)
    p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client), -1, physicsClientId=client)
    table = box(client, (0.5, 0.4, TABLE_TOP / 2), (0.0, 0.0, TABLE_TOP / 2), [0.6, 0.5, 0.4, 1])
    boxes = [box(client, h, c, [0.2, 0.4, 0.8, 1]) for h, c in BOXES]
    return TableScene(client, table, boxes, CAMERA)
