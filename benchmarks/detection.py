"""``skiros bench detection``: initial part detection against its Open3D peer, on the same frames.

:func:`simulated_frames` renders the workspace camera's view of freshly loaded pallets in the
simulated lab (seed 002's kitting experiment: right parts and one of each wrong part, where only
the simulator knows them) with their ground truth read through ``devices.sim`` (for scoring only).
:func:`run_detection_bench` takes such frames (or any with their truth), runs
:func:`~primitives.perception.part_detection.detect_parts` and
:func:`~primitives.perception.open3d_detection.detect_parts_open3d` alternately on each frame,
and returns medians and spread of the wall time of both plus detection scores (parts found,
missed and spurious after a one-to-one assignment within ``match_radius``; centroid errors;
pallet pose errors).

One core, one thread: numpy's OpenBLAS pool and open3d's TBB pool (open3d 0.20 here links TBB,
not OpenMP, so ``OMP_NUM_THREADS`` alone would not limit it) are sized when they load and cannot
be resized afterwards, and pinning an already-started pool to one CPU makes OpenBLAS's spinning
threads fight for it (measured: a 300 000-point transform went from 8 to 100 ms). So by default
the timing runs in a fresh process (``multiprocessing`` "spawn") started with
``OMP_NUM_THREADS = OPENBLAS_NUM_THREADS = MKL_NUM_THREADS = 1`` and a CPU affinity of one core,
which its thread pools see when they load. ``metrics["single_core"]`` is 1 when that process saw
one CPU. ``isolate=False`` runs in the calling process instead (for debugging; not one core).
Wall times on a loaded machine are noisy: the spread (p10/p90, min/max) is reported beside the
median, and so is the CPU time of the process (``time.process_time``: the time the detector
really ran, without the time it waited for the core — on a shared machine the better estimate
of what one free core would take).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rich.console import Console
from scipy.optimize import linear_sum_assignment

from benchmarks.common import (
    THREAD_VARS,
    BenchError,
    Stat,
    bench_console,
    format_seconds,
    median,
    one_core_pool,
    table,
    verdict,
    write_metrics,
)
from primitives.perception.open3d_detection import detect_parts_open3d
from primitives.perception.part_detection import DetectionParams, PalletRegion, PartDetection, detect_parts
from skiros.device.interfaces import CameraIntrinsics
from skiros.world import namespaces as ns
from skiros.world.pose import Pose

#: the parts of a pallet: ``right_count`` of the right template and one of each wrong one (as ``skiros bench kitting``)
RIGHT_TEMPLATE = "kit:alternator_model"
WRONG_TEMPLATES = ("kit:alternator_b_model", "kit:compressor_model")
PALLET_CLASS = "http://skiros.dev/ontology/kitting.owl#Pallet"
#: seed 002, Fig. 7(b), initial part detection: mean, std, min, max (s) and successes / frames
PAPER = (0.0263, 0.0103, 0.0152, 0.0385, "120 / 120")
#: the goals of the kitting issue: median time on one core, speed-up over the Open3D peer
GOAL_MEDIAN_S = 0.015
GOAL_SPEEDUP = 3.0
#: the next bar (performance issue 20): median on one core
GOAL_NEXT_MEDIAN_S = 0.005

Detector = Callable[[np.ndarray, CameraIntrinsics, Pose, PalletRegion, DetectionParams], PartDetection]


@dataclass(frozen=True)
class BenchFrame:
    """One workspace-camera frame and its ground truth: the true world positions of the parts on
    the pallet (for scoring only) and, optionally, the true pose of the pallet top's centre."""

    depth: np.ndarray
    intrinsics: CameraIntrinsics
    camera_pose: Pose
    region: PalletRegion
    parts: tuple[tuple[float, float, float], ...] = ()
    pallet_pose: Pose | None = None


@dataclass
class _Scores:
    times: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)
    stages: dict[str, list[float]] = field(default_factory=dict)
    found: int = 0
    matched: int = 0
    spurious: int = 0
    missed: int = 0
    exact_frames: int = 0
    errors: list[float] = field(default_factory=list)
    centre_errors: list[float] = field(default_factory=list)
    pallet_xy: list[float] = field(default_factory=list)
    pallet_z: list[float] = field(default_factory=list)
    status: dict[str, int] = field(default_factory=dict)


def _score(det: PartDetection, frame: BenchFrame, radius: float, s: _Scores) -> None:
    s.status[det.status] = s.status.get(det.status, 0) + 1
    truth = np.asarray(frame.parts, dtype=np.float64).reshape(-1, 3)
    cents = np.array([c.centroid for c in det.candidates]).reshape(-1, 3)
    s.found += len(cents)
    matched = 0
    if len(truth) and len(cents):
        cost = np.linalg.norm(truth[:, None, :2] - cents[None, :, :2], axis=2)
        rows, cols = linear_sum_assignment(cost)
        ok = cost[rows, cols] <= radius
        matched = int(ok.sum())
        s.errors.extend(float(e) for e in cost[rows, cols][ok])
        centres = np.array([c.centre for c in det.candidates])
        s.centre_errors.extend(
            float(np.hypot(*(truth[r, :2] - centres[c, :2]))) for r, c in zip(rows[ok], cols[ok], strict=True)
        )
    s.matched += matched
    s.spurious += len(cents) - matched
    s.missed += len(truth) - matched
    s.exact_frames += int(matched == len(truth) == len(cents))
    if frame.pallet_pose is not None and det.pallet_pose is not None:
        got, want = det.pallet_pose.position, frame.pallet_pose.position
        s.pallet_xy.append(float(np.hypot(got[0] - want[0], got[1] - want[1])))
        s.pallet_z.append(abs(got[2] - want[2]))


def _summary(prefix: str, s: _Scores, frames: int) -> dict[str, float]:
    t, cpu = Stat.of(s.times), Stat.of(s.cpu)
    nan = float("nan")
    out: dict[str, float] = {
        f"{prefix}detect_median_s": t.median,
        f"{prefix}detect_mean_s": t.mean,
        f"{prefix}detect_std_s": t.std,
        f"{prefix}detect_p10_s": t.p10,
        f"{prefix}detect_p90_s": t.p90,
        f"{prefix}detect_min_s": t.min,
        f"{prefix}detect_max_s": t.max,
        f"{prefix}detect_cpu_median_s": cpu.median,
        f"{prefix}detect_cpu_p90_s": cpu.p90,
        f"{prefix}detect_found": s.found,
        f"{prefix}detect_matched": s.matched,
        f"{prefix}detect_spurious": s.spurious,
        f"{prefix}detect_missed": s.missed,
        f"{prefix}detect_exact_frames": s.exact_frames,
        f"{prefix}detect_frames": frames,
        f"{prefix}detect_centroid_err_median_m": median(s.errors),
        f"{prefix}detect_centroid_err_max_m": max(s.errors) if s.errors else nan,
        f"{prefix}detect_centre_err_median_m": median(s.centre_errors),
        f"{prefix}detect_centre_err_max_m": max(s.centre_errors) if s.centre_errors else nan,
        f"{prefix}detect_pallet_xy_err_median_m": median(s.pallet_xy),
        f"{prefix}detect_pallet_height_err_median_m": median(s.pallet_z),
    }
    for status, n in sorted(s.status.items()):
        out[f"{prefix}detect_status_{status}"] = n
    for stage, values in sorted(s.stages.items()):
        out[f"{prefix}detect_stage_{stage}_median_s"] = median(values)
    return out


def run_detection_bench(
    frames: Sequence[BenchFrame],
    *,
    params: DetectionParams = DetectionParams(),  # noqa: B008 - frozen, immutable default
    repeats: int = 3,
    match_radius: float = 0.05,
    isolate: bool = True,
    detector: Detector = detect_parts,
    peer: Detector | None = detect_parts_open3d,
) -> dict[str, float]:
    """Time ``detector`` and ``peer`` on every frame ``repeats`` times (alternating, after one
    untimed warm-up call each, which is also the one scored against the ground truth).

    Returns flat metrics: ``detect_*`` for the detector and ``peer_detect_*`` for the peer —
    wall time in seconds (median, mean, std, p10, p90, min, max), CPU time (median, p90), parts
    found / matched within ``match_radius`` (horizontal, one-to-one by centroid) / spurious /
    missed, frames with exactly the true parts, horizontal errors of the matched candidates'
    ``centroid`` and ``centre`` and of the pallet pose, statuses, median time per stage — plus
    ``detect_speedup`` (peer median / detector median, wall) and ``detect_cpu_speedup`` (CPU),
    ``detect_parts_true`` and ``single_core``. With ``isolate`` (the default) the work runs in a
    one-core, one-thread child process (module docstring); the detectors must then be
    importable module-level functions, and a calling script needs the usual
    ``if __name__ == "__main__":`` guard (the child imports the main module).
    """
    if not frames:
        raise BenchError("run_detection_bench: no frames")
    if repeats < 1:
        raise BenchError(f"run_detection_bench: repeats must be ≥ 1, got {repeats}")
    args = (list(frames), params, repeats, match_radius, detector, peer)
    if not isolate:
        return _run(*args)
    pool = one_core_pool()
    with pool:
        return pool.apply(_run, args)


def _run(
    frames: list[BenchFrame],
    params: DetectionParams,
    repeats: int,
    match_radius: float,
    detector: Detector,
    peer: Detector | None,
) -> dict[str, float]:
    methods: list[tuple[str, Detector]] = [("", detector)] + ([("peer_", peer)] if peer is not None else [])
    scores = {prefix: _Scores() for prefix, _ in methods}
    for frame in frames:
        args = (frame.depth, frame.intrinsics, frame.camera_pose, frame.region, params)
        for prefix, fn in methods:
            _score(fn(*args), frame, match_radius, scores[prefix])  # warm-up + scoring
        for _ in range(repeats):
            for prefix, fn in methods:
                t, c = time.perf_counter(), time.process_time()
                det = fn(*args)
                scores[prefix].times.append(time.perf_counter() - t)
                scores[prefix].cpu.append(time.process_time() - c)
                for stage, v in det.timings.items():
                    scores[prefix].stages.setdefault(stage, []).append(v)
    one_cpu = hasattr(os, "sched_getaffinity") and len(os.sched_getaffinity(0)) == 1
    single = one_cpu and all(os.environ.get(k) == "1" for k in THREAD_VARS)
    metrics: dict[str, float] = {"single_core": float(single), "detect_parts_true": sum(len(f.parts) for f in frames)}
    for prefix, _ in methods:
        metrics.update(_summary(prefix, scores[prefix], len(frames)))
    if peer is not None:
        metrics["detect_speedup"] = metrics["peer_detect_median_s"] / metrics["detect_median_s"]
        metrics["detect_cpu_speedup"] = metrics["peer_detect_cpu_median_s"] / metrics["detect_cpu_median_s"]
    return metrics


def simulated_frames(
    scene: str,
    frames: int,
    *,
    seed: int = 0,
    right_count: int = 10,
    camera: str = "camera_left",
    console: Console | None = None,
) -> list[BenchFrame]:
    """``frames`` workspace-camera frames of ``scene``, frame k of a pallet loaded with seed
    ``seed + k``, each with the true positions of the parts on the pallet and the true pose of the
    pallet's top; the region the detector searches is where the world model expects the pallet."""
    from devices.sim import build_sim
    from devices.sim.pallet_load import on_pallet, true_part_pose
    from devices.sim.scoring import true_pose
    from skiros.cli.common import load_world

    load = [{"template": RIGHT_TEMPLATE, "count": right_count, "right": True}]
    load += [{"template": w, "count": 1, "right": False} for w in WRONG_TEMPLATES]
    out: list[BenchFrame] = []
    for k in range(frames):
        wm = load_world(scene)
        try:
            pallets = wm.instances_of(PALLET_CLASS)
            if not pallets:
                raise BenchError(f"{scene}: no kit:Pallet to load parts on")
            pallet = pallets[0]
            size = [wm.property(pallet, p) for p in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)]
            if any(not isinstance(v, int | float) for v in size):
                raise BenchError(f"{scene}: {wm.ns.compact(pallet)} has no size")
            sx, sy, sz = (float(v) for v in size)  # type: ignore[arg-type]
            sim = build_sim(wm, seed=seed + k, pallet_load=load)
            try:
                if camera not in sim.cameras:
                    raise BenchError(f"{scene}: no camera {camera!r} (cameras: {', '.join(sorted(sim.cameras))})")
                device = sim.cameras[camera]
                frame = device.capture()
                parts = on_pallet(sim.world, sim.pallet_parts, pallet)
                out.append(
                    BenchFrame(
                        frame.depth,
                        device.intrinsics,
                        frame.camera_pose,
                        PalletRegion(wm.pose_of(pallet) * Pose((0.0, 0.0, sz / 2)), (sx, sy)),
                        tuple(
                            (float(x), float(y), float(z))
                            for x, y, z in (true_part_pose(sim.world, p).position for p in parts)
                        ),
                        true_pose(sim.world, pallet) * Pose((0.0, 0.0, sz / 2)),
                    )
                )
            finally:
                sim.close()
        finally:
            wm.close()
        if console is not None:
            console.print(f"[dim]frame {k + 1}/{frames}: {len(out[-1].parts)} parts on the pallet[/dim]")
    return out


def run_detection_command(
    *,
    frames: int = 20,
    scene: str = "kitting_experiment.ttl",
    seed: int = 0,
    right_count: int = 10,
    repeats: int = 3,
    camera: str = "camera_left",
    peer: bool = True,
    json_out: Path | None = None,
    console: Console | None = None,
) -> dict[str, float]:
    """Render the frames, time and score both detectors on one core, print the table beside the
    paper's row and the goals, write ``{"metrics": ...}`` to ``json_out``; returns the metrics."""
    if frames < 1:
        raise BenchError(f"--frames must be at least 1, got {frames}")
    if repeats < 1:
        raise BenchError(f"--repeats must be at least 1, got {repeats}")
    if right_count < 0:
        raise BenchError(f"--right must be 0 or more, got {right_count}")
    console = console or bench_console(min_width=160)
    rendered = simulated_frames(scene, frames, seed=seed, right_count=right_count, camera=camera, console=console)
    m = run_detection_bench(rendered, repeats=repeats, peer=detect_parts_open3d if peer else None)
    t = table(
        f"initial part detection: {frames} frames of {camera}, {right_count} right + {len(WRONG_TEMPLATES)} wrong parts "
        f"(seed 002, Fig. 7); wall time on {'one core' if m['single_core'] else 'all cores'}",
        [
            "detector",
            "median",
            "p10 – p90",
            "mean",
            "std",
            "min",
            "max",
            "CPU median",
            "exact frames",
            "missed",
            "spurious",
        ],
    )
    for label, pre in (("ours (integral images)", ""), ("Open3D (RANSAC + DBSCAN)", "peer_")):
        if f"{pre}detect_median_s" not in m:
            continue
        t.add_row(
            label,
            format_seconds(m[f"{pre}detect_median_s"]),
            f"{format_seconds(m[f'{pre}detect_p10_s'])} – {format_seconds(m[f'{pre}detect_p90_s'])}",
            format_seconds(m[f"{pre}detect_mean_s"]),
            format_seconds(m[f"{pre}detect_std_s"]),
            format_seconds(m[f"{pre}detect_min_s"]),
            format_seconds(m[f"{pre}detect_max_s"]),
            format_seconds(m[f"{pre}detect_cpu_median_s"]),
            f"{int(m[f'{pre}detect_exact_frames'])} / {frames}",
            str(int(m[f"{pre}detect_missed"])),
            str(int(m[f"{pre}detect_spurious"])),
        )
    mean, std, lo, hi, success = PAPER
    t.add_row("paper (Fig. 7b)", "", "", *(format_seconds(v) for v in (mean, std, lo, hi)), "", success, "", "")
    console.print(t)
    console.print(
        f"goal: median ≤ {GOAL_MEDIAN_S * 1e3:g} ms: {verdict(m['detect_median_s'] <= GOAL_MEDIAN_S, 'met', 'missed')}"
        f"; next bar ≤ {GOAL_NEXT_MEDIAN_S * 1e3:g} ms: "
        f"{verdict(m['detect_median_s'] <= GOAL_NEXT_MEDIAN_S, 'met', 'missed')}"
        + (
            f"; ≥ {GOAL_SPEEDUP:g}× faster than Open3D: ×{m['detect_speedup']:.1f} wall, "
            f"×{m['detect_cpu_speedup']:.1f} CPU: {verdict(m['detect_speedup'] >= GOAL_SPEEDUP, 'met', 'missed')}"
            if peer
            else ""
        )
    )
    if json_out is not None:
        write_metrics(m, json_out, console)
    return m


__all__ = ["BenchFrame", "Detector", "run_detection_bench", "run_detection_command", "simulated_frames"]
