"""Peers of the surfel registration: other ways to register a part model to its segment.

The peers register the same model to the same segment from the same initial guesses:

* ``icp_point_to_plane`` — Open3D ``registration_icp`` with ``TransformationEstimationPointToPlane``;
* ``colored_icp`` — Open3D ``registration_colored_icp`` (Park et al. 2017: geometry + photometric);
* ``small_gicp`` — small_gicp ``align`` with ``GICP`` (optional dependency ``skiros[peers]``;
  skipped with a printed reason when it is not installed).

The model cloud of a peer is the finest level of the part's surfel map (means, normals, colours:
the surface the training views saw, ≈ one point per 6 mm), the scene cloud the segment's points
voxel-downsampled to 3 mm with normals from open3d. With several initial guesses (the PCA yaw
hypotheses), a peer keeps the result with the best fitness (inlier fraction, then RMSE), as
ours keeps the best EM likelihood. ``benchmarks.localization`` compares them with ours.
"""

from __future__ import annotations

import importlib
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import open3d as o3d

from primitives.perception.part_segmentation import PartSegment
from primitives.perception.surfel_map import SurfelMap

#: voxel size (m) of the peers' scene cloud, and their correspondence distance
PEER_VOXEL = 0.003
PEER_MAX_DISTANCE = 0.02
PEER_MAX_ITERATIONS = 50
PEERS = ("icp_point_to_plane", "colored_icp", "small_gicp")


@dataclass(frozen=True)
class PeerResult:
    matrix: np.ndarray
    fitness: float
    rmse: float
    seconds: float


def model_cloud(model: SurfelMap) -> o3d.geometry.PointCloud:
    """The finest level of a surfel map as an open3d cloud with normals and colours."""
    lvl = model.levels[-1]
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(lvl.mean))
    pcd.normals = o3d.utility.Vector3dVector(lvl.normal)
    pcd.colors = o3d.utility.Vector3dVector(lvl.color.astype(np.float64))
    return pcd


def segment_cloud(segment: PartSegment, voxel: float = PEER_VOXEL) -> o3d.geometry.PointCloud:
    """The segment downsampled to ``voxel`` with normals (oriented to the camera) and colours."""
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(segment.points))
    pcd.colors = o3d.utility.Vector3dVector(np.clip(segment.colors, 0.0, 1.0))
    pcd = pcd.voxel_down_sample(voxel)
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=3 * voxel, max_nn=30))
    pcd.orient_normals_towards_camera_location(segment.camera_position)
    return pcd


def _open3d(kind: str, source: o3d.geometry.PointCloud, target: o3d.geometry.PointCloud, init: np.ndarray):
    reg = o3d.pipelines.registration
    criteria = reg.ICPConvergenceCriteria(relative_fitness=1e-6, relative_rmse=1e-6, max_iteration=PEER_MAX_ITERATIONS)
    if kind == "icp_point_to_plane":
        return reg.registration_icp(
            source, target, PEER_MAX_DISTANCE, init, reg.TransformationEstimationPointToPlane(), criteria
        )
    return reg.registration_colored_icp(
        source, target, PEER_MAX_DISTANCE, init, reg.TransformationEstimationForColoredICP(), criteria
    )


def small_gicp_available() -> tuple[bool, str]:
    """Whether small_gicp imports, and why not."""
    try:
        importlib.import_module("small_gicp")
    except ImportError as exc:
        return False, f"small_gicp is not installed ({exc}); pip install 'skiros[peers]'"
    return True, ""


def run_peer(kind: str, model: SurfelMap, segment: PartSegment, starts: Sequence[np.ndarray]) -> PeerResult:
    """Register ``model`` to ``segment`` with peer ``kind`` from each start; the best fit."""
    if kind not in PEERS:
        raise ValueError(f"unknown peer '{kind}' (known: {', '.join(PEERS)})")
    t0 = time.perf_counter()
    source = model_cloud(model)
    target = segment_cloud(segment)
    best: tuple[float, float, np.ndarray] | None = None
    for start in starts:
        init = np.asarray(start, dtype=np.float64)
        if kind == "small_gicp":
            sg = importlib.import_module("small_gicp")
            res = sg.align(
                np.asarray(target.points),
                np.asarray(source.points),
                init,
                registration_type="GICP",
                downsampling_resolution=PEER_VOXEL,
                max_correspondence_distance=PEER_MAX_DISTANCE,
                max_iterations=PEER_MAX_ITERATIONS,
            )
            matrix = np.asarray(res.T_target_source)
            fitness = res.num_inliers / max(1, len(source.points))
            rmse = math.sqrt(res.error / max(1, res.num_inliers))
        else:
            try:
                res = _open3d(kind, source, target, init)
            except RuntimeError:  # colored ICP raises when a start has no correspondences: a failed start
                continue
            matrix, fitness, rmse = np.asarray(res.transformation), res.fitness, res.inlier_rmse
        if best is None or (fitness, -rmse) > (best[0], -best[1]):
            best = (fitness, rmse, matrix)
    if best is None:  # no start converged: the peer stays at its first start, with no fit
        best = (0.0, math.inf, np.asarray(starts[0], dtype=np.float64))
    return PeerResult(best[2], best[0], best[1], time.perf_counter() - t0)


__all__ = ["PEERS", "PeerResult", "model_cloud", "run_peer", "segment_cloud", "small_gicp_available"]
