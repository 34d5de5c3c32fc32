"""Fiducial markers found in RGB images with OpenCV's ``aruco`` module, and their poses.

:func:`~primitives.perception.fiducials.find_markers` finds the markers of one dictionary (``DICT_APRILTAG_36h11``, …) and their
four corners in pixels; :func:`~primitives.perception.fiducials.marker_pose` solves a marker's pose in the camera's optical frame
(x right, y down, z forward) from its corners, its edge length (what the world model's perception
interface gives, ``aimm:markerSize``) and the camera's intrinsics — ``cv2.solvePnP`` with
``SOLVEPNP_IPPE_SQUARE``, the solver for a square of known size. The marker's frame is the one of
the world model: centred, in the x-y plane, z out of the marker's face, x to the right of the
printed image and y up it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose


@dataclass(frozen=True)
class FoundMarker:
    """A marker in an image: its ``id`` and its four corners (4×2 pixels, OpenCV's order:
    top-left, top-right, bottom-right, bottom-left of the printed image)."""

    id: int
    corners: np.ndarray


@dataclass(frozen=True)
class MarkerPose:
    """A marker's pose in the camera's optical frame, and the mean reprojection error (px)."""

    family: str
    id: int
    pose: Pose
    error_px: float


def find_markers(rgb: np.ndarray, family: str, *, refine: str = "subpix") -> list[FoundMarker]:
    """The markers of ``family`` in an RGB image (H, W, 3) uint8, their corners refined to
    sub-pixel (``refine``: ``subpix``, ``apriltag``, ``contour`` or ``none``) — unrefined corners
    sit about half a pixel inside the square, which shows as a depth error growing with the
    distance squared (4 cm at 2 m in a 640×480 image of 60°; 4 mm refined)."""
    code = getattr(cv2.aruco, family, None)
    if not family.startswith("DICT_") or not isinstance(code, int):
        raise ValueError(f"unknown marker family '{family}' (OpenCV aruco names it, e.g. DICT_APRILTAG_36h11)")
    methods = {
        "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
        "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
        "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
        "none": cv2.aruco.CORNER_REFINE_NONE,
    }
    if refine not in methods:
        raise ValueError(f"refine must be one of {', '.join(methods)}, not '{refine}'")
    parameters = cv2.aruco.DetectorParameters()
    parameters.cornerRefinementMethod = methods[refine]
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(code), parameters)
    gray = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY)
    corners, ids, _ = detector.detectMarkers(gray)
    if ids is None:
        return []
    return [
        FoundMarker(int(i), np.asarray(c, dtype=np.float64).reshape(4, 2))
        for c, i in zip(corners, ids.flatten(), strict=True)
    ]


def marker_pose(found: FoundMarker, size: float, intrinsics: CameraIntrinsics, family: str = "") -> MarkerPose:
    """The pose of a found marker with edge ``size`` (m), from its corners."""
    h = size / 2.0
    # the corners in the marker's frame (x right, y up the printed image), in OpenCV's corner order
    points = np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
    k = intrinsics.matrix()
    ok, rvec, tvec = cv2.solvePnP(points, found.corners, k, None, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if not ok:
        raise ValueError(f"marker {found.id}: no pose from its corners")
    projected, _ = cv2.projectPoints(points, rvec, tvec, k, None)
    error = float(np.mean(np.linalg.norm(projected.reshape(4, 2) - found.corners, axis=1)))
    m = np.eye(4)
    m[:3, :3] = cv2.Rodrigues(rvec)[0]
    m[:3, 3] = tvec.flatten()
    return MarkerPose(family, found.id, Pose.from_matrix(m), error)


def marker_poses(
    rgb: np.ndarray, family: str, intrinsics: CameraIntrinsics, size_of: Callable[[int], float | None]
) -> list[MarkerPose]:
    """Every marker of ``family`` in the image whose size ``size_of(id)`` knows, with its pose."""
    result = []
    for found in find_markers(rgb, family):
        size = size_of(found.id)
        if size is not None:
            result.append(marker_pose(found, size, intrinsics, family))
    return result
