"""Segmenting one part in a close-range (wrist-camera) RGB-D frame.

Input: the frame, the camera intrinsics, the support plane (the pallet or table top found by the
initial part detection, in the world frame) and the candidate's expected centroid (from the
same detection). The part is the connected cluster of points above the plane nearest to the
expected centroid: points higher than ``min_height`` above the plane within ``search_radius``
(horizontal) of the expected centroid are grouped into voxels (``np.unique`` of voxel keys),
the voxel centroids are clustered (Euclidean clustering: connected components of the pairs
closer than ``tolerance``, scipy KD-tree + csgraph), and the points of the voxels of the cluster
nearest to the expected centroid form the segment. Clustering a few hundred voxels instead of
20 000 points keeps it at a few milliseconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from primitives.perception.clouds import pixel_rays
from primitives.perception.planes import Plane
from primitives.perception.voxel_groups import unique_codes, voxel_codes
from skiros.device.interfaces import CameraIntrinsics, RGBDFrame


class PartNotFoundError(RuntimeError):
    """No cluster above the support plane near the expected centroid."""


@dataclass(frozen=True)
class PartSegment:
    """The points of one part (world frame), their colours in [0, 1] and pixels (row, col),
    the camera position they were seen from, and the support plane (normal up)."""

    points: np.ndarray
    colors: np.ndarray
    pixels: np.ndarray
    camera_position: np.ndarray
    plane: Plane

    @property
    def centroid(self) -> np.ndarray:
        return self.points.mean(axis=0)

    def __len__(self) -> int:
        return len(self.points)


def _window(
    k: CameraIntrinsics, pose: np.ndarray, centre: np.ndarray, up: Plane, radius: float, max_height: float
) -> tuple[int, int, int, int]:
    """Pixel rows and columns (start, stop) covering the search cylinder (the whole image when
    part of it is behind the camera), so that only that window is lifted to 3D."""
    base = centre - (centre @ up.normal + up.offset) * up.normal
    corners = np.array(
        [
            base + dx * np.array([1.0, 0, 0]) + dy * np.array([0, 1.0, 0]) + dz * up.normal
            for dx in (-radius, radius)
            for dy in (-radius, radius)
            for dz in (0.0, max_height)
        ]
    )
    cam = (corners - pose[:3, 3]) @ pose[:3, :3]
    if np.any(cam[:, 2] <= 1e-3):
        return 0, k.height, 0, k.width
    u = k.fx * cam[:, 0] / cam[:, 2] + k.cx
    v = k.fy * cam[:, 1] / cam[:, 2] + k.cy
    c0, c1 = int(np.clip(np.floor(u.min()), 0, k.width)), int(np.clip(np.ceil(u.max()) + 1, 0, k.width))
    r0, r1 = int(np.clip(np.floor(v.min()), 0, k.height)), int(np.clip(np.ceil(v.max()) + 1, 0, k.height))
    return r0, r1, c0, c1


#: a pixel is lifted exactly when its height and horizontal distance, computed in image form,
#: are within the limits widened by this margin (m): far more than float32 rounding at a few metres
_PREFILTER_MARGIN = 1e-3


def _near_pixels(
    depth: np.ndarray,
    rays: np.ndarray,
    pose: np.ndarray,
    expected: np.ndarray,
    up: Plane,
    heights: tuple[float, float],
    radius: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the window's pixels whose point may lie in the search cylinder (the
    limits widened by :data:`_PREFILTER_MARGIN`; the caller applies the exact test to these).

    A pixel's ray is separable — x depends on the column, y on the row — so every world
    coordinate is the depth times a row term plus a column term: three products over the
    window in image form instead of lifting every pixel to 3D and gathering it first."""
    xr = rays[0, :, 0] if rays.shape[0] else np.zeros(rays.shape[1], np.float32)
    yr = rays[:, 0, 1] if rays.shape[1] else np.zeros(rays.shape[0], np.float32)
    rot, t = pose[:3, :3], pose[:3, 3]

    def coordinate(direction: np.ndarray, offset: float) -> np.ndarray:
        a = rot.T @ direction  # the coordinate along ``direction`` of a unit-depth ray, per pixel
        coef = np.float32(a[0]) * xr[None, :] + (np.float32(a[1]) * yr + np.float32(a[2]))[:, None]
        return depth * coef + np.float32(offset)

    m = _PREFILTER_MARGIN
    with np.errstate(invalid="ignore"):
        height = coordinate(up.normal, float(up.normal @ t + up.offset))
        near = (depth > 0) & (height >= heights[0] - m) & (height <= heights[1] + m)
        dx = coordinate(np.array([1.0, 0.0, 0.0]), float(t[0] - expected[0]))
        dy = coordinate(np.array([0.0, 1.0, 0.0]), float(t[1] - expected[1]))
        near &= dx * dx + dy * dy <= np.float32((radius + m) ** 2)
    rows, cols = np.nonzero(near)
    return rows, cols


def segment_part(
    frame: RGBDFrame,
    intrinsics: CameraIntrinsics,
    plane: Plane,
    expected_centroid: np.ndarray | tuple[float, float, float],
    *,
    min_height: float = 0.006,
    max_height: float = 0.25,
    search_radius: float = 0.15,
    voxel: float = 0.005,
    tolerance: float = 0.015,
    min_points: int = 150,
) -> PartSegment:
    """The segment of the part nearest to ``expected_centroid`` (world frame) in ``frame``.

    Raises :class:`PartNotFoundError` when no cluster of at least ``min_points`` points lies
    above ``plane`` within ``search_radius`` of the expected centroid."""
    up = plane.facing((0.0, 0.0, 1.0))
    expected = np.asarray(expected_centroid, dtype=np.float64).reshape(3)
    depth = np.asarray(frame.depth, dtype=np.float32)
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(f"segment_part: depth of shape {depth.shape} does not match the intrinsics")
    w = intrinsics.width
    pose = frame.camera_pose.as_matrix()
    r0, r1, c0, c1 = _window(intrinsics, pose, expected, up, search_radius, max_height)
    sub = depth[r0:r1, c0:c1]
    rays_window = pixel_rays(intrinsics)[r0:r1, c0:c1]
    vr, vc = _near_pixels(sub, rays_window, pose, expected, up, (min_height, max_height), search_radius)
    valid = (vr + r0) * w + (vc + c0)
    rays = rays_window[vr, vc]
    rot = pose[:3, :3].astype(np.float32)
    pts_all = (rays * sub[vr, vc, None]) @ rot.T + pose[:3, 3].astype(np.float32)
    height = pts_all @ up.normal.astype(np.float32) + np.float32(up.offset)
    horizontal = np.hypot(pts_all[:, 0] - expected[0], pts_all[:, 1] - expected[1])
    keep = (height >= min_height) & (height <= max_height) & (horizontal <= search_radius)
    idx = valid[keep]
    if len(idx) < min_points:
        raise PartNotFoundError(
            f"segment_part: {len(idx)} points above the support plane within {search_radius} m of "
            f"{tuple(np.round(expected, 3))} (need {min_points})"
        )
    pts = pts_all[keep].astype(np.float64)
    code, _, _, cells = voxel_codes(np.floor(pts / voxel).astype(np.int64))
    _, inverse, counts = unique_codes(code, cells)
    centres = np.stack([np.bincount(inverse, weights=pts[:, j]) for j in range(3)], 1) / counts[:, None]
    # Euclidean clustering of the voxel centroids: connected components of the graph of pairs
    # closer than the tolerance (scipy; a few hundred voxels, where open3d's threaded DBSCAN
    # costs more in start-up than it saves)
    pairs = cKDTree(centres).query_pairs(tolerance, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(centres), len(centres)))
    _, labels = connected_components(graph, directed=False)
    n_points = np.bincount(labels, weights=counts)
    sums = np.stack([np.bincount(labels, weights=centres[:, j] * counts) for j in range(3)], 1)
    centroids = sums / np.maximum(n_points, 1)[:, None]
    dist = np.linalg.norm(centroids[:, :2] - expected[:2], axis=1)
    dist[n_points < min_points] = np.inf
    best = int(np.argmin(dist)) if len(dist) else -1
    if best < 0 or not np.isfinite(dist[best]):
        raise PartNotFoundError(
            f"segment_part: no cluster of {min_points}+ points above the support plane near {tuple(np.round(expected, 3))}"
        )
    chosen = labels == best
    members = idx[chosen[inverse]]
    rows, cols = np.divmod(members, w)
    colors = frame.rgb.reshape(-1, 3)[members].astype(np.float64) / 255.0
    return PartSegment(
        pts[chosen[inverse]],
        colors,
        np.stack([rows, cols], 1),
        np.asarray(frame.camera_pose.position, dtype=np.float64),
        up,
    )


__all__ = ["PartNotFoundError", "PartSegment", "segment_part"]
