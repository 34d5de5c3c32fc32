"""Part localization and verification, ours beside the registration peers, on the same cases.

:func:`run_localization_bench` scores every method on a list of :class:`LocalizationCase`
(wrist-camera frames with the part's true pose, from the simulation's ground truth — for scoring
only): success rate (ADD error — the mean distance of the model's points between estimated and
true pose — below 10 % of the part's diameter), median translation and rotation error, median
time; for ours (segmentation, surfel EM, verification) also the verification outcome when the
case says whether the part is the right one. The peers
(:mod:`primitives.perception.icp_peers`) register the same model to the same segment from the
same starts. ``skiros bench kitting`` runs it on the cases of its runs.

``skiros bench localization`` times ours on the Fig. 7 frames: :func:`kitting_cases` runs the
kitting experiment (``benchmarks.kitting.run_one``, seeded) and keeps every wrist-camera frame
that ``ks:LocalizePart`` localized on — right and wrong parts, with what the skill asked (support
height, expected centroid) and the true pose (scoring only); :func:`save_cases` /
:func:`load_cases` store them (``.npz``) so that a later run, or another checkout, times the same
frames. :func:`time_localization` runs ours ``repeats`` times per case in a one-core, one-thread
worker (:func:`benchmarks.common.one_core_pool`) and reports the median and spread of the whole
and of every stage (segmentation, scene map, hypotheses, refinement, verification).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from benchmarks.common import BenchError, Stat, median, one_core_pool, single_core
from primitives.perception.icp_peers import PEERS, run_peer, small_gicp_available
from primitives.perception.part_segmentation import segment_part
from primitives.perception.part_verification import DEFAULT_THRESHOLD, verify_part
from primitives.perception.planes import Plane
from primitives.perception.surfel_map import SurfelMap
from primitives.perception.surfel_registration import initial_poses, localize_segment
from skiros.device.interfaces import CameraIntrinsics, RGBDFrame
from skiros.world.pose import Pose

#: version of the layout :func:`save_cases` writes
CASES_FORMAT = 1
#: the localization stages a :class:`~primitives.perception.surfel_registration.Localization` times
STAGES = ("segment", "scene_map", "hypotheses", "refine", "verify")
#: the goals of performance issue 20 (item 2): median wall time of localization + verification
#: on one core, median pose errors of the right parts
GOAL_MEDIAN_S = 0.060
GOAL_TRANS_M = 0.0005
GOAL_ROT_DEG = 1.0
#: the kitting issue's goal (``skiros bench kitting``)
GOAL_KITTING_MEDIAN_S = 0.100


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
    #: the name the model was loaded by (a template), to load it again with the saved case
    part: str = ""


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
        metrics.update(verification_metrics(right_conf, wrong_conf, threshold))
    return metrics


def verification_metrics(
    right_conf: Sequence[float], wrong_conf: Sequence[float], threshold: float
) -> dict[str, float]:
    """``verify_*``: right parts rejected (confidence below ``threshold``), wrong parts rejected,
    their totals and the closest confidences to the threshold on either side."""
    m = {
        "verify_threshold": threshold,
        "verify_false_rejects": float(sum(c < threshold for c in right_conf)),
        "verify_right_total": float(len(right_conf)),
        "verify_wrong_detected": float(sum(c < threshold for c in wrong_conf)),
        "verify_wrong_total": float(len(wrong_conf)),
    }
    if right_conf:
        m["verify_right_confidence_min"] = min(right_conf)
    if wrong_conf:
        m["verify_wrong_confidence_max"] = max(wrong_conf)
    return m


def kitting_cases(
    runs: int = 1,
    *,
    seed: int = 0,
    scene: str = "kitting_experiment.ttl",
    log: Callable[[str], None] | None = print,
) -> list[LocalizationCase]:
    """The wrist-camera frames of ``runs`` seeded runs of the kitting experiment (run k: seed
    ``seed + k``; ten alternators and one of each wrong part, as ``skiros bench kitting``), one
    case per localization that segmented a part, right and wrong parts alike."""
    from benchmarks.detection import RIGHT_TEMPLATE, WRONG_TEMPLATES
    from benchmarks.kitting import run_one
    from primitives.perception.services import horizontal_plane
    from skiros.cli.common import scene_path

    load: list[dict[str, Any]] = [{"template": RIGHT_TEMPLATE, "count": 10, "right": True}]
    load += [{"template": w, "count": 1, "right": False} for w in WRONG_TEMPLATES]
    cases: list[LocalizationCase] = []
    for k in range(runs):
        rec = run_one(str(scene_path(scene)), load, seed + k, peers=False, keep_cases=True)
        for run, intrinsics, truth, model, right in rec.cases:
            plane = horizontal_plane(run.support_height)
            cases.append(
                LocalizationCase(
                    run.frame, intrinsics, plane, run.expected_centroid, truth, model, None, right, run.part
                )
            )
        if log is not None:
            log(f"run {k + 1}/{runs} (seed {seed + k}): {len(cases)} cases so far")
    return cases


def save_cases(cases: Sequence[LocalizationCase], path: str | Path) -> Path:
    """Write ``cases`` (frames, planes, expected centroids, true poses, model names) to ``path``
    (.npz); the models themselves stay in their folder (``load_cases`` loads them by name)."""
    path = Path(path)
    arrays: dict[str, np.ndarray] = {}
    index = []
    for i, c in enumerate(cases):
        if not c.part:
            raise BenchError(f"save_cases: case {i} names no part model")
        k = c.intrinsics
        arrays[f"c{i}_depth"] = np.asarray(c.frame.depth, dtype=np.float32)
        arrays[f"c{i}_rgb"] = np.asarray(c.frame.rgb, dtype=np.uint8)
        arrays[f"c{i}_camera"] = c.frame.camera_pose.as_matrix()
        arrays[f"c{i}_plane"] = np.append(c.plane.normal, c.plane.offset)
        arrays[f"c{i}_expected"] = np.asarray(c.expected_centroid, dtype=np.float64)
        arrays[f"c{i}_truth"] = np.asarray(c.ground_truth, dtype=np.float64)
        if c.initial is not None:
            arrays[f"c{i}_initial"] = np.asarray(c.initial, dtype=np.float64)
        intr = [k.width, k.height, k.fx, k.fy, k.cx, k.cy, k.near, k.far]
        index.append({"part": c.part, "right": c.is_right_part, "intrinsics": intr})
    arrays["index"] = np.array(json.dumps({"format": CASES_FORMAT, "cases": index}))
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    with partial.open("wb") as fh:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
    partial.replace(path)  # nothing half-written at ``path``
    return path


def load_cases(path: str | Path, model_folder: str | Path | None = None) -> list[LocalizationCase]:
    """The cases :func:`save_cases` wrote, their models loaded (or trained) from ``model_folder``
    (default: ``out/part_models``). A missing or foreign file is a
    :class:`~benchmarks.common.BenchError`."""
    from primitives.perception.part_models import DEFAULT_FOLDER, load_part_model
    from primitives.perception.planes import Plane

    path = Path(path)
    if not path.is_file():
        raise BenchError(f"{path}: no such cases file (write one with skiros bench localization --save-cases)")
    try:
        data = np.load(path, allow_pickle=False)
        index = json.loads(str(data["index"]))
    except (OSError, ValueError, KeyError) as exc:
        raise BenchError(f"{path}: not a cases file of skiros bench localization ({exc})") from None
    if index.get("format") != CASES_FORMAT:
        raise BenchError(f"{path}: cases format {index.get('format')}, this code reads {CASES_FORMAT}")
    models: dict[str, SurfelMap] = {}
    cases = []
    with data:
        for i, entry in enumerate(index["cases"]):
            part = str(entry["part"])
            if part not in models:
                models[part] = load_part_model(part, model_folder or DEFAULT_FOLDER, progress=None)
            w, h, fx, fy, cx, cy, near, far = entry["intrinsics"]
            intrinsics = CameraIntrinsics(int(w), int(h), fx, fy, cx, cy, near, far)
            plane = data[f"c{i}_plane"]
            frame = RGBDFrame(
                data[f"c{i}_rgb"], data[f"c{i}_depth"], None, Pose.from_matrix(data[f"c{i}_camera"]), 0.0
            )  # fmt: skip
            initial = data.get(f"c{i}_initial", None)
            cases.append(
                LocalizationCase(
                    frame,
                    intrinsics,
                    Plane(plane[:3], float(plane[3]), np.zeros(0, dtype=np.int64), 0.0),
                    data[f"c{i}_expected"],
                    data[f"c{i}_truth"],
                    models[part],
                    initial,
                    entry["right"],
                    part,
                )
            )
    return cases


def _localize_once(case: LocalizationCase, threshold: float) -> tuple[np.ndarray, float, dict[str, float]]:
    """Ours on one case: the pose, the verification confidence and the seconds per stage."""
    t0 = time.perf_counter()
    segment = segment_part(case.frame, case.intrinsics, case.plane, case.expected_centroid)
    t1 = time.perf_counter()
    loc = localize_segment(segment, case.model, initial=case.initial)
    ver = verify_part(
        case.model, loc.scene, loc.matrix, case.frame.depth, case.intrinsics, case.frame.camera_pose,
        threshold=threshold,
    )  # fmt: skip
    t2 = time.perf_counter()
    stages = {"segment": t1 - t0, **{k.removesuffix("_s"): v for k, v in loc.times.items()}, "verify": ver.seconds}
    stages["total"] = t2 - t0
    return loc.matrix, ver.confidence, stages


def _time_cases(path: str, model_folder: str | None, repeats: int, threshold: float) -> dict[str, Any]:
    cases = load_cases(path, model_folder)
    return _time_loaded(cases, repeats, threshold)


def _time_loaded(cases: Sequence[LocalizationCase], repeats: int, threshold: float) -> dict[str, Any]:
    times: dict[str, list[float]] = {s: [] for s in (*STAGES, "total")}
    cpu: list[float] = []
    rows: list[dict[str, Any]] = []
    for case in cases:
        matrix, confidence, _ = _localize_once(case, threshold)  # warm-up, and the scored result
        te, re, add = pose_errors(matrix, case.ground_truth, case.model.levels[-1].mean)
        case_totals = []
        for _ in range(repeats):
            c0 = time.process_time()
            again, conf_again, stages = _localize_once(case, threshold)
            cpu.append(time.process_time() - c0)
            if not (np.array_equal(again, matrix) and conf_again == confidence):
                raise RuntimeError("localization is not deterministic: a repeat gave another pose or confidence")
            for stage in times:
                times[stage].append(stages.get(stage, 0.0))
            case_totals.append(stages["total"])
        limit = 0.1 * _diameter(case.model)
        rows.append(
            {
                "part": case.part,
                "right": case.is_right_part,
                "trans_err_m": te,
                "rot_err_deg": re,
                "add_m": add,
                "success": add < limit,
                "confidence": confidence,
                "time_median_s": median(case_totals),
            }
        )
    return {"times": times, "cpu": cpu, "rows": rows, "single_core": single_core()}


def time_localization(
    cases: Sequence[LocalizationCase] | str | Path,
    *,
    repeats: int = 3,
    threshold: float = DEFAULT_THRESHOLD,
    model_folder: str | Path | None = None,
    isolate: bool = True,
) -> tuple[dict[str, float], list[dict[str, Any]]]:
    """Time ours (segmentation, surfel EM, verification) ``repeats`` times per case after one
    untimed, scored run; a repeat that gives another pose or confidence is an error. ``cases``
    is a list, or the path of a cases file (with ``isolate``, the default, it must be a path: the
    one-core worker loads it). Returns the metrics and one row per case."""
    if repeats < 1:
        raise BenchError(f"time_localization: repeats must be ≥ 1, got {repeats}")
    if isinstance(cases, str | Path):
        folder = None if model_folder is None else str(model_folder)
        if isolate:
            with one_core_pool() as pool:
                out = pool.apply(_time_cases, (str(cases), folder, repeats, threshold))
        else:
            out = _time_cases(str(cases), folder, repeats, threshold)
    elif isolate:
        raise BenchError("time_localization: give the cases file's path to time in the one-core worker")
    else:
        out = _time_loaded(cases, repeats, threshold)
    rows: list[dict[str, Any]] = out["rows"]
    right = [r for r in rows if r["right"] is not False]
    total, cpu = Stat.of(out["times"]["total"]), Stat.of(out["cpu"])
    m: dict[str, float] = {
        "single_core": float(out["single_core"]),
        "localize_cases": float(len(right)),
        "localize_wrong_cases": float(len(rows) - len(right)),
        "localize_repeats": float(repeats),
        "localize_time_median_s": total.median,
        "localize_verify_median_s": total.median,
        "localize_time_mean_s": total.mean,
        "localize_time_p10_s": total.p10,
        "localize_time_p90_s": total.p90,
        "localize_time_min_s": total.min,
        "localize_time_max_s": total.max,
        "localize_cpu_median_s": cpu.median,
    }
    for stage in STAGES:
        m[f"localize_stage_{stage}_median_s"] = median(out["times"][stage])
    if right:
        m["localize_success_rate"] = sum(r["success"] for r in right) / len(right)
        m["localize_success"] = float(sum(r["success"] for r in right))
        m["localize_trans_err_median_m"] = median(r["trans_err_m"] for r in right)
        m["localize_rot_err_median_deg"] = median(r["rot_err_deg"] for r in right)
        m["localize_trans_err_max_m"] = max(r["trans_err_m"] for r in right)
        m["localize_rot_err_max_deg"] = max(r["rot_err_deg"] for r in right)
    right_conf = [r["confidence"] for r in rows if r["right"] is True]
    wrong_conf = [r["confidence"] for r in rows if r["right"] is False]
    m.update(verification_metrics(right_conf, wrong_conf, threshold))
    return m, rows


def run_localization_command(
    *,
    cases: Path | None = None,
    save: Path | None = None,
    runs: int = 2,
    seed: int = 0,
    repeats: int = 3,
    json_out: Path | None = None,
    models: Path | None = None,
    console: Any = None,
) -> dict[str, float]:
    """``skiros bench localization``: the cases of ``cases`` (a file :func:`save_cases` wrote;
    their models from ``models``, default ``out/part_models``), else of ``runs`` seeded kitting
    runs (written to ``save`` if given), timed on one core
    (:func:`time_localization`); prints the stages, the errors, the verdicts and the goals, writes
    ``{"metrics": ...}`` to ``json_out``; returns the metrics."""
    import tempfile

    from benchmarks.common import bench_console, format_seconds, table, verdict, write_metrics

    if runs < 1:
        raise BenchError(f"--runs must be at least 1, got {runs}")
    if repeats < 1:
        raise BenchError(f"--repeats must be at least 1, got {repeats}")
    console = console or bench_console(min_width=140)
    with tempfile.TemporaryDirectory() as tmp:
        path = cases
        if path is None:
            console.print(f"recording the wrist-camera frames of {runs} kitting run(s) from seed {seed}…")
            recorded = kitting_cases(runs, seed=seed, log=lambda line: console.print(f"[dim]{line}[/dim]"))
            if not recorded:
                raise BenchError("the kitting runs localized no part: no cases to time")
            path = save_cases(recorded, save if save is not None else Path(tmp) / "cases.npz")
            if save is not None:
                console.print(f"cases written to {save}")
        else:
            load_cases(path, models)  # a bad file is an error here, before the worker starts
        m, rows = time_localization(path, repeats=repeats, model_folder=models if cases is not None else None)
    t = table(
        f"part localization + verification: {len(rows)} wrist-camera frames of the kitting experiment "
        f"(seed 002, Fig. 7), {repeats} timed runs each, wall time on {'one core' if m['single_core'] else 'all cores'}",
        ["stage", "median"],
    )
    for stage in STAGES:
        t.add_row(stage, format_seconds(m[f"localize_stage_{stage}_median_s"]))
    t.add_row(
        "total",
        f"{format_seconds(m['localize_time_median_s'])} (p10–p90 {format_seconds(m['localize_time_p10_s'])}–"
        f"{format_seconds(m['localize_time_p90_s'])}, CPU {format_seconds(m['localize_cpu_median_s'])})",
    )
    console.print(t)
    err_ok = (
        m.get("localize_trans_err_median_m", math.inf) <= GOAL_TRANS_M
        and m.get("localize_rot_err_median_deg", math.inf) <= GOAL_ROT_DEG
    )
    verified = m["verify_wrong_detected"] == m["verify_wrong_total"] and m["verify_false_rejects"] == 0
    console.print(
        f"right parts {int(m['localize_cases'])}: median error {m.get('localize_trans_err_median_m', math.nan) * 1e3:.2f} mm"
        f" / {m.get('localize_rot_err_median_deg', math.nan):.2f}°, success {int(m.get('localize_success', 0))}; "
        f"wrong parts rejected {int(m['verify_wrong_detected'])}/{int(m['verify_wrong_total'])}, "
        f"false rejects {int(m['verify_false_rejects'])}"
    )
    median_s = m["localize_time_median_s"]
    console.print(
        f"goal: median ≤ {GOAL_MEDIAN_S * 1e3:g} ms: {verdict(median_s <= GOAL_MEDIAN_S, 'met', 'missed')}"
        f" (kitting issue ≤ {GOAL_KITTING_MEDIAN_S * 1e3:g} ms: "
        f"{verdict(median_s <= GOAL_KITTING_MEDIAN_S, 'met', 'missed')}); median error ≤ {GOAL_TRANS_M * 1e3:g} mm "
        f"and ≤ {GOAL_ROT_DEG:g}°: {verdict(err_ok, 'met', 'missed')}; every wrong part rejected, 0 false rejects: "
        f"{verdict(verified, 'met', 'missed')}"
    )
    if json_out is not None:
        write_metrics(m, json_out, console)
    return m


__all__ = [
    "LocalizationCase",
    "kitting_cases",
    "load_cases",
    "pose_errors",
    "run_localization_bench",
    "run_localization_command",
    "save_cases",
    "time_localization",
    "verification_metrics",
]
