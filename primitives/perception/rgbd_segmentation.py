"""Segmentation of a tabletop RGB-D frame: colour classes, then depth clustering.

The thesis segments with Grounded-SAM prompted by object names. Without a downloadable model,
this segments by what an RGB-D camera gives: the table is the dominant horizontal plane
(RANSAC), points above it are classified by chromaticity into the named colours of
:data:`primitives.perception.mesh_library.COLOURS`, and each colour's points are split into
Euclidean clusters — so two yellow things (a banana and a yellow cube) are two segments, and
which one is "the banana" is decided by size against the noun's mesh (:func:`pick`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from primitives.perception.clouds import depth_to_cloud, transform_cloud
from primitives.perception.clusters import euclidean_clusters
from primitives.perception.mesh_library import COLOURS
from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose

#: a pixel's chromaticity must be this close (in normalised rgb) to a named colour to be it
COLOUR_DISTANCE = 0.09


@dataclass
class Segment:
    """One object's observation: its colour class, pixel mask, and points in the world frame."""

    colour: str
    mask: np.ndarray
    points: np.ndarray
    rgb_mean: tuple[float, float, float]

    @property
    def extent(self) -> np.ndarray:
        return self.points.max(axis=0) - self.points.min(axis=0)

    @property
    def centroid(self) -> np.ndarray:
        return self.points.mean(axis=0)


def chromaticity(rgb: np.ndarray) -> np.ndarray:
    """Normalised rgb (r, g, b)/(r + g + b) of an (…, 3) uint8 or float image."""
    x = np.asarray(rgb, dtype=np.float32)
    s = x.sum(axis=-1, keepdims=True)
    return x / np.maximum(s, 1e-6)


def classify_colours(rgb: np.ndarray, colours: dict[str, tuple[float, float, float]] = COLOURS) -> np.ndarray:
    """The index into ``list(colours)`` of each pixel's colour, −1 when none is close. Greys
    (low saturation) are told apart from each other by brightness only (wood and grey are not)."""
    names = list(colours)
    ref = chromaticity(np.asarray([colours[n] for n in names]))
    chroma = chromaticity(rgb)
    d = np.linalg.norm(chroma[..., None, :] - ref[None, None, :, :], axis=-1)
    best = d.argmin(axis=-1)
    best[d.min(axis=-1) > COLOUR_DISTANCE] = -1
    saturation = np.asarray(rgb, np.float32).max(axis=-1) - np.asarray(rgb, np.float32).min(axis=-1)
    best[saturation < 40] = -1  # the table and the robot: grey, white, black
    return best


def world_cloud(depth: np.ndarray, intrinsics: CameraIntrinsics, camera_pose: Pose) -> np.ndarray:
    """The organized (H, W, 3) cloud of a depth image in the world frame."""
    return transform_cloud(depth_to_cloud(depth, intrinsics), camera_pose)


def segment_frame(
    rgb: np.ndarray,
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    *,
    table_height: float | None = None,
    min_points: int = 40,
    cluster_tolerance: float = 0.012,
    region: tuple[float, float, float, float] | None = None,
) -> list[Segment]:
    """Segments of the objects on the table in one frame, largest first.

    ``table_height`` (world z) when known, else estimated as the commonest height of the
    low points (the table's plane); ``region`` (x0, x1, y0, y1) keeps only points over it."""
    cloud = world_cloud(depth, intrinsics, camera_pose)
    valid = np.isfinite(cloud).all(axis=-1)
    if table_height is None:
        z = cloud[..., 2][valid]
        hist, edges = np.histogram(z, bins=200)
        table_height = float(edges[hist.argmax()] + (edges[1] - edges[0]) / 2)
    above = valid & (cloud[..., 2] > table_height + 0.004)
    if region is not None:
        x, y = cloud[..., 0], cloud[..., 1]
        above &= (x > region[0]) & (x < region[1]) & (y > region[2]) & (y < region[3])
    classes = classify_colours(rgb)
    names = list(COLOURS)
    segments: list[Segment] = []
    rows, cols = np.indices(depth.shape)
    for k, name in enumerate(names):
        pick_mask = above & (classes == k)
        if pick_mask.sum() < min_points:
            continue
        pix = np.flatnonzero(pick_mask.reshape(-1))
        pts = cloud.reshape(-1, 3)[pix].astype(np.float64)
        for cluster in euclidean_clusters(pts, tolerance=cluster_tolerance, min_points=min_points):
            idx = pix[cluster.indices]
            mask = np.zeros(depth.shape, dtype=bool)
            mask.reshape(-1)[idx] = True
            mean = rgb.reshape(-1, 3)[idx].mean(axis=0) / 255.0
            segments.append(Segment(name, mask, cluster.points, (float(mean[0]), float(mean[1]), float(mean[2]))))
    del rows, cols
    return sorted(segments, key=lambda s: -len(s.points))


def pick(segments: list[Segment], colour: str, expected_size: float) -> Segment | None:
    """The segment of ``colour`` whose largest horizontal extent is closest to ``expected_size``
    (m): "the yellow banana" is the long yellow segment, "the yellow cube" the small one."""
    same = [s for s in segments if s.colour == colour]
    if not same:
        return None
    return min(same, key=lambda s: abs(float(np.max(s.extent[:2])) - expected_size))


__all__ = ["Segment", "chromaticity", "classify_colours", "pick", "segment_frame", "world_cloud"]
