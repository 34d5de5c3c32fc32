"""Fiducial markers in the PyBullet twin: AprilTag / ArUco textures on flat quads, and a camera
that renders them.

:func:`~devices.sim.fiducials.marker_image` draws a marker of an OpenCV ``aruco`` dictionary (``DICT_APRILTAG_36h11``,
``DICT_4X4_50``, …) with a white quiet zone; :class:`~devices.sim.fiducials.MarkerScene` puts each marker as a textured
quad (two triangles with texture coordinates) on a PyBullet client at a world pose — the marker
in its frame's x-y plane, facing +z, its black square ``size`` metres wide, as ``aimm:markerSize``
says — moves them, and renders RGB images from an optical-frame pose with TinyRenderer. Detecting
the markers in those images is perception's (:mod:`primitives.perception.fiducials`).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import cv2
import numpy as np
import pybullet as p
from PIL import Image

from devices.sim.camera import TINY_RENDERER_PIXEL_OFFSET, _gl, projection_matrix, view_matrix
from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose

#: white margin around the black square, as a fraction of the square's edge (on each side)
QUIET_ZONE = 0.25


def aruco_dictionary(family: str) -> cv2.aruco.Dictionary:
    """OpenCV's predefined dictionary named ``family`` (``DICT_APRILTAG_36h11``, …); a ValueError for an unknown name."""
    code = getattr(cv2.aruco, family, None)
    if not family.startswith("DICT_") or not isinstance(code, int):
        raise ValueError(
            f"unknown marker family '{family}' (OpenCV aruco names it, e.g. DICT_APRILTAG_36h11, DICT_4X4_50)"
        )
    return cv2.aruco.getPredefinedDictionary(code)


def marker_image(family: str, marker_id: int, pixels: int = 240) -> np.ndarray:
    """The marker as an RGB image (``pixels`` for the black square, plus the quiet zone)."""
    square = cv2.aruco.generateImageMarker(aruco_dictionary(family), int(marker_id), pixels)
    margin = round(pixels * QUIET_ZONE)
    framed = cv2.copyMakeBorder(square, margin, margin, margin, margin, cv2.BORDER_CONSTANT, value=255)
    return np.repeat(framed[:, :, None], 3, axis=2)


class MarkerScene:
    """Markers as textured quads on PyBullet client ``client`` (DIRECT mode by default: its own)."""

    def __init__(self, client: int | None = None) -> None:
        self.client = p.connect(p.DIRECT) if client is None else client
        self._owns = client is None
        self._dir = tempfile.TemporaryDirectory(prefix="skiros-markers-")
        self.bodies: dict[tuple[str, int], int] = {}

    def add(self, family: str, marker_id: int, size: float, pose: Pose) -> int:
        """A quad of ``family`` #``marker_id`` (square ``size`` m) at world ``pose``; its body id."""
        half = size * (0.5 + QUIET_ZONE)
        vertices = [[-half, -half, 0.0], [half, -half, 0.0], [half, half, 0.0], [-half, half, 0.0]]
        # TinyRenderer reads the image bottom row first: v = 0 is the image's last row, at the marker's -y edge
        uvs = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        shape = p.createVisualShape(
            p.GEOM_MESH,
            vertices=vertices,
            indices=[0, 1, 2, 0, 2, 3],
            uvs=uvs,
            normals=[[0.0, 0.0, 1.0]] * 4,
            physicsClientId=self.client,
        )
        body = p.createMultiBody(
            baseMass=0.0,
            baseVisualShapeIndex=shape,
            basePosition=pose.position,
            baseOrientation=pose.orientation,
            physicsClientId=self.client,
        )
        path = Path(self._dir.name) / f"{family}_{marker_id}.png"
        Image.fromarray(marker_image(family, marker_id)).save(path)
        texture = p.loadTexture(str(path), physicsClientId=self.client)
        p.changeVisualShape(body, -1, textureUniqueId=texture, rgbaColor=[1, 1, 1, 1], physicsClientId=self.client)
        self.bodies[(family, int(marker_id))] = body
        return body

    def move(self, family: str, marker_id: int, pose: Pose) -> None:
        p.resetBasePositionAndOrientation(
            self.bodies[(family, int(marker_id))], pose.position, pose.orientation, physicsClientId=self.client
        )

    def render(self, camera: Pose, intrinsics: CameraIntrinsics) -> np.ndarray:
        """The RGB image (H, W, 3) uint8 of a camera whose optical frame is at world pose ``camera``."""
        k = intrinsics
        _, _, rgba, _, _ = p.getCameraImage(
            k.width,
            k.height,
            viewMatrix=_gl(view_matrix(camera)),
            projectionMatrix=_gl(projection_matrix(k, TINY_RENDERER_PIXEL_OFFSET)),
            renderer=p.ER_TINY_RENDERER,
            physicsClientId=self.client,
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)[..., :3].copy()

    def close(self) -> None:
        if self._owns and p.isConnected(self.client):
            p.disconnect(self.client)
        self._dir.cleanup()
