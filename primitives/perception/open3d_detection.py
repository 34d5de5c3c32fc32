"""The Open3D baseline of initial part detection: RANSAC plane + DBSCAN on the full cloud.

Same inputs and outputs as :func:`~primitives.perception.part_detection.detect_parts`, with
the textbook library pipeline in place of the organized-image one, so the bench compares the
two on the same frames:

1. the full-resolution cloud (no voxel downsampling) in the world frame, cropped to the
   expected pallet region (up to ``max_height`` above it);
2. open3d ``segment_plane`` (RANSAC, ``ransac_n = 3``, ``params.ransac_iterations`` iterations —
   1000 by default —, inlier distance ``params.plane_distance``, seeded through
   ``open3d.utility.random.seed(params.seed)``); a plane tilted more than ``max_plane_tilt`` is
   removed and RANSAC runs again (at most three planes), so the first horizontal one is the
   support plane, refined by least squares on its inliers;
3. its inliers' convex hull and minimum-area rectangle (the same scipy + rotating-calipers code
   as the main pipeline), shrunk by ``margin``;
4. the points between ``min_height`` and ``max_height`` above it inside the rectangle, clustered
   by open3d ``cluster_dbscan`` (``eps = cluster_tolerance``, ``min_points = 3``); clusters of
   fewer than ``min_cluster_points`` are dropped, the rest ordered nearest the pallet centre.

open3d 0.20 parallelizes with TBB (it links no OpenMP here), so ``OMP_NUM_THREADS`` does not
limit it; the bench pins the process to one core instead (see ``benchmarks.detection``).
"""

from __future__ import annotations

import time

import numpy as np
import open3d as o3d

from primitives.perception.clouds import depth_to_cloud
from primitives.perception.part_detection import (
    DetectionParams,
    PalletRegion,
    PartDetection,
    check_depth,
    detection_result,
    in_region,
    make_candidates,
    min_area_rectangle,
    no_pallet,
    plane_from_points,
)
from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose

#: DBSCAN core-point threshold of the peer (a Euclidean-clustering-like setting).
DBSCAN_MIN_POINTS = 3
#: Planes RANSAC may extract before it finds a horizontal one.
MAX_PLANES = 3


def detect_parts_open3d(
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    region: PalletRegion,
    params: DetectionParams = DetectionParams(),  # noqa: B008 - frozen, immutable default
) -> PartDetection:
    """The pallet and object candidates by open3d RANSAC + DBSCAN (see the module docstring);
    the result has the same form as :func:`~primitives.perception.part_detection.detect_parts`."""
    start = time.perf_counter()
    timings: dict[str, float] = {}
    d = check_depth(depth, intrinsics, "detect_parts_open3d")

    t = time.perf_counter()
    cloud = depth_to_cloud(d, intrinsics).reshape(-1, 3)
    valid = np.flatnonzero(np.isfinite(cloud[:, 2]))
    m = camera_pose.as_matrix()
    world = cloud[valid].astype(np.float64) @ m[:3, :3].T + m[:3, 3]
    inside = in_region(region, world, above=params.max_height)
    pix, world = valid[inside], world[inside]
    timings["cloud"] = time.perf_counter() - t
    if len(world) < params.min_plane_points:
        return no_pallet(
            f"no points in the expected pallet region: {len(world)} (need {params.min_plane_points})", timings, start
        )

    t = time.perf_counter()
    o3d.utility.random.seed(params.seed)
    remaining = np.arange(len(world))
    plane = None
    for _ in range(MAX_PLANES):
        if len(remaining) < max(3, params.min_plane_points):
            break
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(world[remaining]))
        _, plane_inliers = pcd.segment_plane(
            distance_threshold=params.plane_distance, ransac_n=3, num_iterations=params.ransac_iterations
        )
        inl = np.asarray(plane_inliers, dtype=np.intp)
        if len(inl) < params.min_plane_points:
            break
        candidate = plane_from_points(world[remaining[inl]], pix[remaining[inl]])
        if candidate.tilt() <= params.max_plane_tilt:
            plane = candidate
            inliers = remaining[inl]
            break
        remaining = np.delete(remaining, inl)
    timings["plane"] = time.perf_counter() - t
    if plane is None:
        return no_pallet(
            f"RANSAC found no horizontal plane of ≥ {params.min_plane_points} points in the expected pallet region",
            timings,
            start,
        )

    t = time.perf_counter()
    try:
        rect = min_area_rectangle(world[inliers, :2])
    except ValueError as exc:
        return no_pallet(f"the support plane's region is degenerate: {exc}", timings, start)
    inner = rect.shrunk(params.margin)
    h = plane.distance(world)
    local = inner.local(world)
    sel = (
        (h >= params.min_height)
        & (h <= params.max_height)
        & (np.abs(local[:, 0]) <= inner.size[0] / 2)
        & (np.abs(local[:, 1]) <= inner.size[1] / 2)
    )
    pts, sel_pix, sel_local, sel_h = world[sel], pix[sel], local[sel], h[sel]
    pixels = np.c_[sel_pix % intrinsics.width, sel_pix // intrinsics.width]
    timings["support"] = time.perf_counter() - t

    t = time.perf_counter()
    if len(pts):
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
        labels = np.asarray(
            pcd.cluster_dbscan(eps=params.cluster_tolerance, min_points=DBSCAN_MIN_POINTS, print_progress=False)
        )
    else:
        labels = np.zeros(0, dtype=np.intp)
    candidates = make_candidates(pts, pixels, labels, sel_local, sel_h, rect, plane, params.min_cluster_points)
    timings["clusters"] = time.perf_counter() - t
    return detection_result(candidates, len(pts), rect, plane, timings, start)


__all__ = ["DBSCAN_MIN_POINTS", "MAX_PLANES", "detect_parts_open3d"]
