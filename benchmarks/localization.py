"""Part localization and verification, ours beside the registration peers, on the same cases.

:func:`run_localization_bench` scores every method on a list of :class:`LocalizationCase`
(wrist-camera frames with the part's true pose, from the simulation's ground truth — for scoring
only): success rate (ADD error — the mean distance of the model's points between estimated and
true pose — below 10 % of the part's diameter), median translation and rotation error, median
time; for ours (segmentation, surfel EM, verification) also the verification outcome when the
case says whether the part is the right one. The peers
(:mod:`primitives.perception.icp_peers`) register the same model to the same segment from the
same starts. ``skiros bench kitting`` runs it on the cases of its runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from benchmarks.common import median
from primitives.perception.icp_peers import PEERS, run_peer, small_gicp_available
from primitives.perception.part_segmentation import segment_part
from primitives.perception.part_verification import DEFAULT_THRESHOLD, verify_part
from primitives.perception.planes import Plane
from primitives.perception.surfel_map import SurfelMap
from primitives.perception.surfel_registration import initial_poses, localize_segment
from skiros.device.interfaces import CameraIntrinsics, RGBDFrame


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
        f"{prefix}trans_err_median_m": median(te),
        f"{prefix}rot_err_median_deg": median(re),
        f"{prefix}time_median_s": median(dt),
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
        metrics["localize_registration_median_s"] = median(ours_reg)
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


__all__ = ["LocalizationCase", "pose_errors", "run_localization_bench"]
