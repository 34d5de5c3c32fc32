"""Perception services on RGB-D frames (numpy and open3d; never pybullet).

* :mod:`~primitives.perception.clouds` — depth → organized cloud with cached pixel rays (numpy),
  frame transforms by a :class:`~skiros.world.pose.Pose` (e.g. ``wm.pose_of(camera, frame)``),
  voxel downsampling and normals (open3d).
* :mod:`~primitives.perception.planes` — RANSAC (seeded, vectorized numpy by default for
  reproducibility; open3d ``segment_plane`` on request), least-squares refinement (numpy SVD),
  horizontal planes by the normal vs gravity.
* :mod:`~primitives.perception.clusters` — Euclidean clustering (open3d ``cluster_dbscan`` with
  ``min_points = 1``).
* :mod:`~primitives.perception.snapshot` — PNG snapshots with overlays (numpy + zlib).

They work on the images a camera returns (RGB, metric depth with NaN); the segmentation image
is for scoring only and is never read here.
"""

from primitives.perception.clouds import (
    depth_to_cloud,
    estimate_normals,
    pixel_rays,
    to_open3d,
    transform_cloud,
    valid_mask,
    valid_points,
    voxel_downsample,
)
from primitives.perception.clusters import Cluster, euclidean_clusters
from primitives.perception.planes import (
    GRAVITY,
    Plane,
    PlaneFitError,
    fit_plane,
    fit_plane_ransac,
    horizontal_planes,
    plane_height,
    points_above,
    refine_plane,
)
from primitives.perception.snapshot import PALETTE, Snapshot, depth_image, project_points, save_snapshot, write_png

__all__ = [
    "GRAVITY",
    "PALETTE",
    "Cluster",
    "Plane",
    "PlaneFitError",
    "Snapshot",
    "depth_image",
    "depth_to_cloud",
    "estimate_normals",
    "euclidean_clusters",
    "fit_plane",
    "fit_plane_ransac",
    "horizontal_planes",
    "pixel_rays",
    "plane_height",
    "points_above",
    "project_points",
    "refine_plane",
    "save_snapshot",
    "to_open3d",
    "transform_cloud",
    "valid_mask",
    "valid_points",
    "voxel_downsample",
    "write_png",
]
