"""``skiros bench motion``: random pick-like moves in the lab, from scratch vs with the trajectory library.

Targets alternate between a random point above a pallet (0.2–0.5 m over its top, inside 70 %
of its area) and a random point in a kit compartment's opening (0.05–0.12 m over its top),
tool pointing down with a random yaw (±45°). Both methods plan every move from the same start
(the library's previous end, from ``home``) to the same target:

* **scratch**: verified IK seeded from the start (collision-free), OMPL RRTConnect (2 s budget,
  simplified) and toppra (stopping at the planner's waypoints);
* **library**: :meth:`primitives.motion.library.TrajectoryLibrary.plan_to` — the straight move
  when it is free, else residual to the nearest library configuration, the stored trajectory
  (re-validated against the current scene), residual to the target from the nearest grid pose's
  IK; joined, shortcut and blended through its corners, timed once by toppra. The same move
  planned with the stops at the joined poses (``blending`` off) gives
  ``exec_library_stopped_over_scratch``, the robot time before blending.

Robot time: ``exec_library_over_scratch`` is the library's total trajectory duration over the
scratch one's, on the moves both planned (same start, same target pose; the IK solutions may
differ). The planning goal compares the mean and the median time per move. Scratch times are
bimodal — a free straight move needs no search, a blocked one an RRTConnect search — so their
median moves with the share of direct moves (``scratch_direct_fraction``); the table gives both
modes' medians.

Every planned trajectory is then re-checked densely (all its samples, ≤ 1° apart) against
the whole scene: ``collisions`` counts the library's failures (``collisions_scratch`` the
scratch ones). Times are wall-clock seconds of compute on this machine; the library's
precomputation (or loading) is reported apart (``precompute_s``, ``library_reused``).

Beside the moves, the simulated twin's first workspace camera is timed (:func:`camera_metrics`):
a 640×480 RGB-D capture with depth noise, and depth → point cloud in the world frame.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console

from benchmarks.common import BenchError, Stat, bench_console, median, table, verdict, write_metrics
from devices.sim import build_sim
from primitives.motion.lab_library import DEFAULT_DIR, HOMES, LabScene, lab_scene, open_library
from primitives.motion.planner import JointPlanner
from primitives.motion.timing import Limits, TimingError, time_parametrize
from primitives.perception import depth_to_cloud, transform_cloud, valid_points
from skiros.device.interfaces import JointTrajectory
from skiros.world.pose import Pose
from skiros.world.world_model import WorldModel

GOAL_REDUCTION = 0.90
#: library moves execute within this factor of the scratch moves' robot time (issue 20)
GOAL_EXEC_RATIO = 1.1
#: library planning time per move at p90 (s, issue 20)
GOAL_LIBRARY_P90_S = 0.003


def random_targets(scene: LabScene, n: int, rng: np.random.Generator) -> list[tuple[str, Pose]]:
    """``n`` pick-like targets alternating pallet / kit compartment (tool down, random yaw)."""
    targets = []
    for k in range(n):
        yaw = float(rng.uniform(-math.pi / 4, math.pi / 4))
        if k % 2 == 0 and scene.pallets:
            top, size = scene.pallets[int(rng.integers(len(scene.pallets)))]
            x = top.position[0] + rng.uniform(-0.35, 0.35) * size[0]
            y = top.position[1] + rng.uniform(-0.35, 0.35) * size[1]
            z = top.position[2] + rng.uniform(0.2, 0.5)
            targets.append(("pallet", Pose.from_xyz_rpy(float(x), float(y), float(z), roll=math.pi, yaw=yaw)))
        else:
            top, size = scene.compartments[int(rng.integers(len(scene.compartments)))]
            x = top.position[0] + rng.uniform(-0.02, 0.02)
            y = top.position[1] + rng.uniform(-0.02, 0.02)
            z = top.position[2] + rng.uniform(0.05, 0.12)
            targets.append(("kit", Pose.from_xyz_rpy(float(x), float(y), float(z), roll=math.pi, yaw=yaw)))
    return targets


def plan_scratch(
    scene: LabScene, start: np.ndarray, target: Pose, limits: Limits, rng: np.random.Generator, timeout: float
) -> tuple[bool, JointTrajectory | None, float, np.ndarray]:
    """IK + RRTConnect + toppra from scratch; returns ok, trajectory, seconds, final configuration."""
    t0 = time.perf_counter()
    robot, checker = scene.robot, scene.checker
    ik = robot.ik(target, start, seeds=8, rng=rng)
    tries = 0
    while ik.ok and not checker.is_valid(ik.q) and tries < 3:
        ik = robot.ik(target, robot.random_configuration(rng), seeds=8, rng=rng)
        tries += 1
    if not ik.ok or not checker.is_valid(ik.q):
        return False, None, time.perf_counter() - t0, start
    result = JointPlanner(checker).plan(start, ik.q, timeout=timeout)
    if not result.ok:
        return False, None, time.perf_counter() - t0, start
    try:
        trajectory = time_parametrize(result.path, limits, robot.joint_names)
    except TimingError:
        return False, None, time.perf_counter() - t0, start
    return True, trajectory, time.perf_counter() - t0, ik.q


def camera_metrics(
    wm: WorldModel, *, robot: str = "ur10", seed: int = 0, frames: int = 15, console: Console | None = None
) -> dict[str, float]:
    """Capture and point-cloud times (median, p90) of the scene's first workspace camera in the
    simulated twin (the wrist camera when there is no other); none for ``frames`` ≤ 0 or no camera."""
    if frames <= 0:
        return {}
    sim = build_sim(wm, robot=robot, seed=seed)
    try:
        name = next((n for n in sim.cameras if n != "wrist_camera"), None) or next(iter(sim.cameras), None)
        if name is None:
            return {}
        camera = sim.cameras[name]
        camera.capture()  # warm-up: the first render builds the renderer's caches
        capture, cloud = [], []
        for _ in range(frames):
            t0 = time.perf_counter()
            frame = camera.capture()
            t1 = time.perf_counter()
            organized = depth_to_cloud(frame.depth, camera.intrinsics)
            valid_points(transform_cloud(organized, frame.camera_pose))
            t2 = time.perf_counter()
            capture.append(t1 - t0)
            cloud.append(t2 - t1)
    finally:
        sim.close()
    cap, pc = Stat.of(capture), Stat.of(cloud)
    intr = camera.intrinsics
    (console or bench_console()).print(
        f"camera {name} ({intr.width}×{intr.height}, depth noise on): capture {cap.median * 1e3:.1f} ms median "
        f"(p90 {cap.p90 * 1e3:.1f} ms); depth → point cloud in the world frame {pc.median * 1e3:.1f} ms median "
        f"(p90 {pc.p90 * 1e3:.1f} ms), {frames} frames"
    )
    return {
        "camera_capture_median_s": cap.median,
        "camera_capture_p90_s": cap.p90,
        "point_cloud_median_s": pc.median,
        "point_cloud_p90_s": pc.p90,
    }


def run_motion_bench(
    wm: WorldModel,
    *,
    moves: int = 200,
    json_out: Path | None = None,
    robot: str = "ur10",
    library_dir: str | Path = DEFAULT_DIR,
    seed: int = 0,
    timeout: float = 2.0,
    camera_frames: int = 15,
    console: Console | None = None,
    grid: int = 3,
    heights: tuple[float, ...] | None = None,
) -> dict[str, float]:
    """Run the benchmark on ``wm`` (the lab scene): print the table and the goal, time the camera
    (``camera_frames`` frames), return the metrics and write them to ``json_out``. ``grid`` and
    ``heights`` make a smaller library (tests)."""
    if moves < 1:
        raise BenchError(f"--moves must be at least 1, got {moves}")
    console = console or bench_console()
    t_start = time.perf_counter()
    scene = lab_scene(wm, robot)
    console.print(f"library: {library_dir} …")
    options: dict[str, Any] = {"grid": grid} if heights is None else {"grid": grid, "heights": tuple(heights)}
    lib, stats = open_library(scene, robot, library_dir, timeout=timeout, **options)
    console.print(
        f"  {'reused' if stats['reused'] else 'precomputed'} {len(lib.trajectories)} trajectories "
        f"between {len(lib.poses)} poses in {stats['seconds']:.2f} s"
    )
    rng = np.random.default_rng(seed)
    targets = random_targets(scene, moves, rng)
    limits = lib.limits
    home = HOMES[robot]
    checker = scene.checker
    rows: dict[str, dict[str, list[float]]] = {
        m: {"time": [], "duration": [], "ok": [], "collision": []} for m in ("scratch", "library")
    }
    paired: list[tuple[float, float, float]] = []  # robot time of the moves both planned: library, stopped, scratch
    scratch_direct: list[bool] = []
    q = home.copy()
    ik_rng = np.random.default_rng(seed + 1)
    for k, (_, target) in enumerate(targets):
        ok, tr, dt, q_end = plan_scratch(scene, q, target, limits, ik_rng, timeout)
        _record(rows["scratch"], ok, tr, dt, checker)
        scratch_direct.append(ok and checker.check_path(np.vstack([q, q_end])).ok)  # the planner's "direct move"
        plan = lib.plan_to(q, target, timeout=timeout)
        _record(rows["library"], plan.ok, plan.trajectory, plan.planning_time, checker)
        if plan.ok and plan.trajectory is not None:
            if scene.robot.pose_error(plan.trajectory.positions[-1], target)[0] > 1e-3:  # the residual must reach it
                rows["library"]["ok"][-1] = 0.0
            elif ok and tr is not None:
                lib.blending = False  # the same move with its stops, for the robot time before blending
                stopped = lib.plan_to(q, target, timeout=timeout)
                lib.blending = True
                if stopped.ok and stopped.trajectory is not None:
                    paired.append((plan.trajectory.duration, stopped.trajectory.duration, tr.duration))
            q = plan.trajectory.positions[-1].copy()
        elif ok and tr is not None:
            q = tr.positions[-1].copy()
        if (k + 1) % 50 == 0:
            console.print(f"[dim]{time.perf_counter() - t_start:7.1f} s[/dim]  {k + 1}/{moves} moves")
    s, lb = rows["scratch"], rows["library"]
    scratch, library = Stat.of(s["time"]), Stat.of(lb["time"])
    robot_time = np.asarray(paired, dtype=float).reshape(-1, 3)
    scratch_total = float(robot_time[:, 2].sum())
    direct_times = [t for t, d in zip(s["time"], scratch_direct, strict=True) if d]
    searched_times = [t for t, d in zip(s["time"], scratch_direct, strict=True) if not d]
    metrics = {
        "moves": float(moves),
        "plan_scratch_median_s": scratch.median,
        "plan_scratch_p90_s": scratch.p90,
        "plan_library_median_s": library.median,
        "plan_library_p90_s": library.p90,
        "scratch_success_rate": float(np.mean(s["ok"])),
        "library_success_rate": float(np.mean(lb["ok"])),
        "collisions": float(sum(lb["collision"])),
        "collisions_scratch": float(sum(s["collision"])),
        "duration_scratch_median_s": median(s["duration"]),
        "duration_library_median_s": median(lb["duration"]),
        "plan_scratch_mean_s": scratch.mean,
        "plan_library_mean_s": library.mean,
        "planning_time_reduction": 1.0 - library.mean / scratch.mean if scratch.mean > 0 else math.nan,
        "planning_time_reduction_median": 1.0 - library.median / scratch.median if scratch.median > 0 else math.nan,
        "exec_library_over_scratch": float(robot_time[:, 0].sum()) / scratch_total if scratch_total > 0 else math.nan,
        "exec_library_stopped_over_scratch": (
            float(robot_time[:, 1].sum()) / scratch_total if scratch_total > 0 else math.nan
        ),
        "exec_moves_compared": float(len(robot_time)),
        "scratch_direct_fraction": float(np.mean(scratch_direct)),
        "library_trajectories": float(len(lib.trajectories)),
        "library_reused": stats["reused"],
        "precompute_s": stats["seconds"],
        "library_replanned": float(lib.replanned),
    }
    t = table(
        f"motion: {moves} pick-like moves in the lab ({robot})",
        [("metric", "left"), "scratch (RRTConnect + toppra)", "library + residual"],
    )
    t.add_row("planning time per move, mean", f"{scratch.mean * 1e3:.1f} ms", f"{library.mean * 1e3:.2f} ms")
    t.add_row("planning time, median", f"{scratch.median * 1e3:.1f} ms", f"{library.median * 1e3:.2f} ms")
    t.add_row("planning time, p90", f"{scratch.p90 * 1e3:.1f} ms", f"{library.p90 * 1e3:.2f} ms")
    t.add_row("success rate", f"{metrics['scratch_success_rate']:.1%}", f"{metrics['library_success_rate']:.1%}")
    t.add_row("collisions (dense re-check)", f"{int(metrics['collisions_scratch'])}", f"{int(metrics['collisions'])}")
    t.add_row(
        "trajectory duration, median",
        f"{metrics['duration_scratch_median_s']:.2f} s",
        f"{metrics['duration_library_median_s']:.2f} s",
    )
    t.add_row(
        "robot time, same moves (library / scratch)",
        f"{scratch_total:.1f} s ({len(robot_time)} moves)",
        f"× {metrics['exec_library_over_scratch']:.2f} (with stops: × {metrics['exec_library_stopped_over_scratch']:.2f})",
    )
    console.print(t)
    console.print(
        f"scratch: {len(direct_times)} straight moves (median {median(direct_times) * 1e3:.1f} ms), "
        f"{len(searched_times)} searched (median {median(searched_times) * 1e3:.1f} ms)"
    )
    reduction, reduction_median = metrics["planning_time_reduction"], metrics["planning_time_reduction_median"]
    exec_ratio, p90 = metrics["exec_library_over_scratch"], metrics["plan_library_p90_s"]
    passed = reduction >= GOAL_REDUCTION and reduction_median >= GOAL_REDUCTION and metrics["collisions"] == 0
    console.print(
        f"goal: library cuts planning time per move by ≥ {GOAL_REDUCTION:.0%} on the mean and the median with 0 "
        f"collisions — {reduction:.1%} (mean), {reduction_median:.1%} (median), "
        f"{int(metrics['collisions'])} collisions: " + verdict(passed)
    )
    console.print(
        f"goal: library moves take ≤ {GOAL_EXEC_RATIO:.1f}× the robot time of scratch moves — × {exec_ratio:.2f}: "
        + verdict(exec_ratio <= GOAL_EXEC_RATIO)
    )
    console.print(
        f"goal: library planning ≤ {GOAL_LIBRARY_P90_S * 1e3:.0f} ms per move at p90 — {p90 * 1e3:.2f} ms: "
        + verdict(p90 <= GOAL_LIBRARY_P90_S)
    )
    console.print(f"[dim]moves planned and checked in {time.perf_counter() - t_start:.1f} s[/dim]")
    metrics.update(camera_metrics(wm, robot=robot, seed=seed, frames=camera_frames, console=console))
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics


def _record(row: dict[str, list[float]], ok: bool, tr: JointTrajectory | None, dt: float, checker: Any) -> None:
    row["time"].append(dt)
    row["ok"].append(float(ok))
    if ok and tr is not None:
        row["duration"].append(tr.duration)
        row["collision"].append(float(not checker.check_path(tr.positions).ok))
