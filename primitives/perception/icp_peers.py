"""Peers of the surfel registration, and the localization benchmark that compares them.

The peers register the same model to the same segment from the same initial guesses:

* ``icp_point_to_plane`` — Open3D ``registration_icp`` with ``TransformationEstimationPointToPlane``;
* ``colored_icp`` — Open3D ``registration_colored_icp`` (Park et al. 2017: geometry + photometric);
* ``small_gicp`` — small_gicp ``align`` with ``GICP`` (optional dependency ``skiros[peers]``;
  skipped with a printed reason when it is not installed).

The model cloud of a peer is the finest level of the part's surfel map (means, normals, colours:
the surface the training views saw, ≈ one point per 6 mm), the scene cloud the segment's points
voxel-downsampled to 3 mm with normals from open3d. With several initial guesses (the PCA yaw
hypotheses), a peer keeps the result with the best fitness (inlier fraction, then RMSE), as
ours keeps the best EM likelihood.

:func:`run_localization_bench` scores every method on a list of :class:`LocalizationCase`:
success rate (ADD error — the mean distance of the model's points between estimated and true
pose — below 10 % of the part's diameter), median translation and rotation error, median time;
for ours also the verification outcome when the case says whether the part is the right one.
"""

from __future__ import annotations

import importlib
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import open3d as o3d
from scipy.spatial.transform import Rotation

from primitives.perception.part_segmentation import PartSegment, segment_part
from primitives.perception.part_verification import DEFAULT_THRESHOLD, verify_part
from primitives.perception.planes import Plane
from primitives.perception.surfel_map import SurfelMap
from primitives.perception.surfel_registration import initial_poses, localize_segment
from skiros.device.interfaces import CameraIntrinsics, RGBDFrame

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


# -- the benchmark ---------------------------------------------------------------------------
@dataclass
class LocalizationCase:
    """One localization problem: a wrist-camera frame, the support plane and the expected
    centroid from the initial detection, an optional initial guess (None: the PCA yaw
    hypotheses, for every method), the ground-truth part pose (4×4, scoring only), the model
    to localize, and whether the observed part is that model's part (None: unknown)."""

    frame: RGBDFrame
    intrinsics: CameraIntrinsics
    plane: Plane
    expected_centroid: np.ndarray
    ground_truth: np.ndarray
    model: SurfelMap
    initial: np.ndarray | None = None
    is_right_part: bool | None = True


def pose_errors(estimate: np.ndarray, truth: np.ndarray, points: np.ndarray) -> tuple[float, float, float]:
    """Translation error (m), rotation error (deg) and ADD (mean model-point distance, m)."""
    te = float(np.linalg.norm(estimate[:3, 3] - truth[:3, 3]))
    re = math.degrees(Rotation.from_matrix(estimate[:3, :3].T @ truth[:3, :3]).magnitude())
    a = points @ estimate[:3, :3].T + estimate[:3, 3]
    b = points @ truth[:3, :3].T + truth[:3, 3]
    return te, re, float(np.linalg.norm(a - b, axis=1).mean())


def _diameter(model: SurfelMap) -> float:
    d = model.meta.get("diameter")
    if d is not None and math.isfinite(float(d)):
        return float(d)
    pts = model.levels[-1].mean
    return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))


def _summary(prefix: str, rows: list[tuple[float, float, float, float, bool]]) -> dict[str, float]:
    if not rows:
        return {}
    te, re, _, dt, ok = zip(*rows, strict=True)
    return {
        f"{prefix}success_rate": sum(ok) / len(ok),
        f"{prefix}success": float(sum(ok)),
        f"{prefix}trans_err_median_m": statistics.median(te),
        f"{prefix}rot_err_median_deg": statistics.median(re),
        f"{prefix}time_median_s": statistics.median(dt),
        f"{prefix}time_max_s": max(dt),
    }


def run_localization_bench(
    cases: Sequence[LocalizationCase],
    *,
    peers: Sequence[str] = PEERS,
    threshold: float = DEFAULT_THRESHOLD,
    log: Callable[[str], None] | None = print,
    details: list[dict] | None = None,
) -> dict[str, float]:
    """Localize every case with ours (segmentation, surfel EM, verification) and the peers
    (same segment, same starts); returns flat metrics: ``localize_*`` / ``localize_verify_*``
    for ours, ``peer_<name>_*`` per peer, ``verify_*`` for the verification outcomes.
    ``details``, if given, receives one dict per case."""
    peers = list(peers)
    if "small_gicp" in peers:
        ok, why = small_gicp_available()
        if not ok:
            peers.remove("small_gicp")
            if log is not None:
                log(f"skipping peer small_gicp: {why}")
    ours: list[tuple[float, float, float, float, bool]] = []
    ours_reg: list[float] = []
    peer_rows: dict[str, list[tuple[float, float, float, float, bool]]] = {p: [] for p in peers}
    right_conf, wrong_conf = [], []
    for i, case in enumerate(cases):
        pts = case.model.levels[-1].mean
        limit = 0.1 * _diameter(case.model)
        t0 = time.perf_counter()
        segment = segment_part(case.frame, case.intrinsics, case.plane, case.expected_centroid)
        loc = localize_segment(segment, case.model, initial=case.initial)
        ver = verify_part(
            case.model, loc.scene, loc.matrix, case.frame.depth, case.intrinsics, case.frame.camera_pose,
            threshold=threshold,
        )  # fmt: skip
        dt = time.perf_counter() - t0
        te, re, add = pose_errors(loc.matrix, case.ground_truth, pts)
        record: dict = {"case": i, "ours": {"trans_err_m": te, "rot_err_deg": re, "add_m": add, "time_s": dt}}
        record["confidence"] = ver.confidence
        if case.is_right_part is not False:
            ours.append((te, re, add, dt, add < limit))
            ours_reg.append(loc.times["scene_map_s"] + loc.times["hypotheses_s"] + loc.times["refine_s"])
        if case.is_right_part is True:
            right_conf.append(ver.confidence)
        elif case.is_right_part is False:
            wrong_conf.append(ver.confidence)
        if case.is_right_part is not False:
            starts = [case.initial] if case.initial is not None else initial_poses(segment, case.model)
            for peer in peers:
                res = run_peer(peer, case.model, segment, starts)
                pte, pre, padd = pose_errors(res.matrix, case.ground_truth, pts)
                peer_rows[peer].append((pte, pre, padd, res.seconds, padd < limit))
                record[peer] = {"trans_err_m": pte, "rot_err_deg": pre, "add_m": padd, "time_s": res.seconds}
        if details is not None:
            details.append(record)
        if log is not None:
            log(
                f"case {i}: ours {te * 1000:.1f} mm {re:.2f}° {dt * 1000:.0f} ms conf {ver.confidence:.2f}"
                + "".join(
                    f", {p} {record[p]['trans_err_m'] * 1000:.1f} mm {record[p]['rot_err_deg']:.2f}°"
                    for p in peers
                    if p in record
                )
            )
    metrics: dict[str, float] = {"localize_cases": float(len(ours))}
    s = _summary("localize_", ours)
    metrics.update(s)
    if ours:
        metrics["localize_verify_median_s"] = s["localize_time_median_s"]
        metrics["localize_registration_median_s"] = statistics.median(ours_reg)
    for peer, rows in peer_rows.items():
        metrics.update(_summary(f"peer_{peer}_", rows))
    if right_conf or wrong_conf:
        metrics["verify_threshold"] = threshold
        metrics["verify_false_rejects"] = float(sum(c < threshold for c in right_conf))
        metrics["verify_right_total"] = float(len(right_conf))
        metrics["verify_wrong_detected"] = float(sum(c < threshold for c in wrong_conf))
        metrics["verify_wrong_total"] = float(len(wrong_conf))
        if right_conf:
            metrics["verify_right_confidence_min"] = min(right_conf)
        if wrong_conf:
            metrics["verify_wrong_confidence_max"] = max(wrong_conf)
    return metrics


__all__ = [
    "PEERS",
    "LocalizationCase",
    "PeerResult",
    "model_cloud",
    "pose_errors",
    "run_localization_bench",
    "run_peer",
    "segment_cloud",
    "small_gicp_available",
]
