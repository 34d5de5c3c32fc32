"""``skiros bench twin``: seed 004's experiment — simulate before you act — in simulation.

Three tasks × N trials (24 by default), each a freshly drawn tabletop (seed = base seed + trial):
the robot perceives the scene with its wrist camera, builds a twin in its own physics sandbox,
grasps, re-estimates the object in its hand with the base camera, samples N = 9 placements,
simulates them in the twin, labels each from a rendered image, ranks them with the Gaussian
process and executes the best in the world. The baselines run on the same trials: *no-sim*
(the interaction area's centroid plus the margin, default orientation) and *random* (one
reachable sample, not simulated). Ground truth only scores: the world's outcome predicates
(:mod:`devices.sim.tabletop_scoring`) for success, the twin's own final poses for the checker's
precision/recall/F1 (Table 4.5), true object poses for alignment (Table 4.1).

Tables printed: 4.3 (success per task), 4.5 (checker), 4.1 (alignment, ours vs direct), 4.4
(failure stages, counts; a bar plot with ``--plot``). Metrics: ``twin_success_banana``,
``twin_success_stack``, ``twin_success_cup``, ``twin_checker_f1_<task>``,
``twin_success_<task>_nosim``, ``twin_success_<task>_random``, ``twin_align_success``,
``twin_trial_s``.
"""

from __future__ import annotations

import math
import multiprocessing
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rich.console import Console
from scipy.spatial.transform import Rotation

from benchmarks.common import (
    BenchError,
    Stat,
    bench_console,
    one_core_pool,
    progress_printer,
    pyplot,
    save_figure,
    table,
    verdict,
    write_metrics,
)
from devices.sim.sandbox import SimPhysicsSandbox
from devices.sim.tabletop import TabletopWorld
from devices.sim.tabletop_scoring import task_success
from primitives.motion.kinematics import ur10_model
from primitives.perception.mesh_alignment import Observation, align_direct
from primitives.twin.arm_motion import TCP_OFFSET
from primitives.twin.reachability import ReachabilityMap
from primitives.twin.tabletop import PlacementGoal, Trial, TwinObject, TwinPipeline
from skiros.device.interfaces import CameraIntrinsics
from skiros.device.manager import DeviceManager
from skiros.world.pose import Pose


@dataclass(frozen=True)
class TaskSpec:
    """One of the three tasks: the instruction, what is moved onto or into what."""

    key: str
    instruction: str
    moved: tuple[str, str, str]  # noun, colour, world object name
    target: tuple[str, str, str]
    relation: str
    upside_down: bool = False

    @property
    def goal(self) -> PlacementGoal:
        return PlacementGoal(self.moved[:2], self.target[:2], self.relation, self.upside_down)


TASKS = {
    "banana": TaskSpec(
        "banana", "put the banana into the basket", ("banana", "yellow", "banana"), ("basket", "red", "basket"), "in"
    ),
    "stack": TaskSpec(
        "stack",
        "stack the green cube onto the yellow cube",
        ("cube", "green", "green_cube"),
        ("cube", "yellow", "yellow_cube"),
        "on",
    ),
    "cup": TaskSpec(
        "cup",
        "put the blue cup upside down on the wooden box",
        ("cup", "blue", "blue_cup"),
        ("box", "brown", "wooden_box"),
        "on",
        True,
    ),
}
PAPER_SUCCESS = {"banana": 0.625, "stack": 0.167, "cup": 0.125}
PAPER_F1 = {"banana": 0.984, "stack": 0.699, "cup": 0.600}
GOAL_COUNT = {"banana": 20, "stack": 8, "cup": 7}
STAGES = ("perception", "grasp", "alignment", "sampling", "checker", "execution", "success", "error")
#: rotational symmetries of the library's shapes, for the alignment error
#: the camera that renders a whole library mesh for the direct alignment
SURFACE_INTRINSICS = CameraIntrinsics(320, 240, 300.0, 300.0, 159.5, 119.5, 0.05, 4.0)
SYMMETRY = {"cube": "cube", "box": "square", "basket": "box", "cup": "axis", "banana": "banana"}


@dataclass
class TrialResult:
    task: str
    seed: int
    stage: str  # the first stage that failed, or "success"
    success: bool
    nosim: bool | None = None
    random: bool | None = None
    checker: list[tuple[bool, bool]] = field(default_factory=list)  # (label, twin truth)
    align: list[tuple[str, bool, float, bool, float]] = field(default_factory=list)
    wall_s: float = 0.0
    message: str = ""


def rotation_error(noun: str, estimate: np.ndarray, truth: np.ndarray) -> float:
    """Angle (rad) between two rotation matrices up to the shape's symmetries."""
    kind = SYMMETRY[noun]
    if kind == "axis":
        return float(math.acos(np.clip(estimate[:, 2] @ truth[:, 2], -1.0, 1.0)))
    rel = Rotation.from_matrix(estimate.T @ truth)
    if kind == "cube":
        group = Rotation.create_group("O")
    elif kind == "box":  # a box of three different sides: the half turns
        group = Rotation.from_euler("xyz", [(0, 0, 0), (math.pi, 0, 0), (0, math.pi, 0), (0, 0, math.pi)])
    elif kind == "square":  # the wooden box's top is square: quarter turns about z, and flips
        turns = [(0, 0, k * math.pi / 2) for k in range(4)] + [(math.pi, 0, k * math.pi / 2) for k in range(4)]
        group = Rotation.from_euler("xyz", turns)
    else:  # banana: its arc is symmetric under a half turn about its y
        group = Rotation.from_euler("xyz", [(0, 0, 0), (0, math.pi, 0)])
    return float(min((g * rel).magnitude() for g in group))


def aligned(
    noun: str, pose_est: Pose, pose_true: Pose, *, position: float = 0.02, angle: float = math.radians(20)
) -> tuple[bool, float]:
    pos = float(np.linalg.norm(np.asarray(pose_est.position) - np.asarray(pose_true.position)))
    rot = rotation_error(noun, pose_est.as_matrix()[:3, :3], pose_true.as_matrix()[:3, :3])
    return pos < position and rot < angle, pos


class _Robot:
    """A world, the robot's sandbox next to it, and the pipeline driving both."""

    def __init__(self, seed: int, reach: ReachabilityMap) -> None:
        self.world = TabletopWorld(seed)
        #: the objects' true poses when the robot looks (scoring only: the alignment's reference)
        self.initial = {name: self.world.true_pose(name) for name in self.world.objects}
        self.sandbox = SimPhysicsSandbox()
        devices = DeviceManager([*(self.world.devices.get(n) for n in self.world.devices.names()), self.sandbox])
        self.pipeline = TwinPipeline(
            devices, ur10_model("tool0"), self.world.run_until, self.world.wait, seed=seed, reachability=reach
        )

    def close(self) -> None:
        self.sandbox.release()
        self.world.close()


def run_trial(spec: TaskSpec, seed: int, reach: ReachabilityMap, *, baselines: bool = True) -> TrialResult:
    """One trial of one task: ours, then no-sim and random from the same moment of the trial
    (the object in the hand, re-estimated)."""
    t0 = time.perf_counter()
    result = TrialResult(spec.key, seed, "perception", False)
    robot = _Robot(seed, reach)
    try:
        pipe = robot.pipeline
        trial = pipe.prepare(spec.goal)
        for obj, name in ((trial.moved, spec.moved), (trial.target, spec.target)):
            if obj is not None:
                result.align.append(_alignment_row(robot, obj, name[2]))
        if trial.failed:
            result.stage, result.message = trial.failed, trial.message
            return result
        assert trial.moved is not None and trial.target is not None and trial.in_hand is not None
        if not all(a[1] for a in result.align):
            result.stage = "alignment"  # counted, but the trial goes on: the twin may still do
        held = robot.world.save_state()  # every method goes on from this moment of the trial
        pipe.place(trial)
        for r in trial.ranked:
            o = r.observation
            truth = task_success(spec.key, o.moved_pose, o.target_pose, trial.moved.mesh.size, trial.target.mesh.size)
            result.checker.append((r.label, truth))
        if trial.failed == "sampling":
            result.stage = result.stage if result.stage == "alignment" else "sampling"
            result.message = trial.message
        else:
            result.success = not trial.failed and _world_success(robot.world, spec)
            result.stage = _stage(result)
        if baselines:
            result.nosim = _baseline(robot, spec, trial, held, "nosim")
            result.random = _baseline(robot, spec, trial, held, "random")
        return result
    finally:
        robot.close()
        result.wall_s = time.perf_counter() - t0


#: a trial's far-off wall-clock net (s): a child still running then is stopped and counted an error
TRIAL_WALL_LIMIT = 1800.0


def run_trial_isolated(spec: TaskSpec, seed: int, *, baselines: bool = True) -> TrialResult:
    """:func:`run_trial` in a fresh process of one CPU and one thread (:func:`benchmarks.common.one_core_pool`).
    OMPL's sampling is seeded once per process, before its first plan, and open3d's parallel
    RANSAC repeats only in a pool of one thread: so a trial's outcome is the same alone or
    among others, twice, and on an idle or a loaded machine."""
    with one_core_pool(preload=["benchmarks.twin"]) as pool:
        pending = pool.apply_async(_trial_child, (spec, seed, baselines))
        try:
            result: TrialResult = pending.get(TRIAL_WALL_LIMIT)
            return result
        except multiprocessing.TimeoutError:
            return TrialResult(spec.key, seed, "error", False, message=f"no result within {TRIAL_WALL_LIMIT:.0f} s")


def _trial_child(spec: TaskSpec, seed: int, baselines: bool) -> TrialResult:
    try:
        reach = ReachabilityMap.cached(ur10_model("tool0"), "ur10", tcp=TCP_OFFSET)
        return run_trial(spec, seed, reach, baselines=baselines)
    except Exception as exc:  # a bug in one trial is reported, counted, and the bench goes on
        return TrialResult(spec.key, seed, "error", False, message=f"{type(exc).__name__}: {exc}")


def _alignment_row(robot: _Robot, obj: TwinObject, name: str) -> tuple[str, bool, float, bool, float]:
    """Table 4.1's row of one object: ours and direct alignment against the true pose."""
    truth = robot.initial[name]
    ok, _ = aligned(obj.noun, obj.pose, truth)
    frame = robot.pipeline.frame
    obs = Observation(obj.segment.mask, frame.rgb, frame.depth, frame.camera_pose, robot.pipeline.wrist.intrinsics)
    direct = align_direct(robot.sandbox, robot.pipeline.library.generate(obj.noun, obj.colour), obs, SURFACE_INTRINSICS)
    ok_direct, _ = aligned(obj.noun, direct.pose, truth)
    return (obj.noun, ok, obj.alignment.rmse, ok_direct, direct.rmse)


def _stage(result: TrialResult) -> str:
    """Table 4.4's stage of a trial that got to execution (the checker list is in ranked order)."""
    if result.success:
        return "success"
    if result.stage == "alignment":
        return "alignment"
    if not any(truth for _, truth in result.checker):
        return "sampling"
    if not result.checker[0][1]:
        return "checker"
    return "execution"


def _world_success(world: TabletopWorld, spec: TaskSpec) -> bool:
    moved = world.true_pose(spec.moved[2])
    target = world.true_pose(spec.target[2])
    return task_success(spec.key, moved, target, world.objects[spec.moved[2]].size, world.objects[spec.target[2]].size)


def _baseline(robot: _Robot, spec: TaskSpec, trial: Trial, held: int, kind: str) -> bool:
    """A baseline from the same moment of the trial (object in the hand, re-estimated): no-sim
    places at the centroid plus the margin in the default orientation; random executes one
    reachable sample without simulating it."""
    robot.world.restore_state(held)
    pipe = robot.pipeline
    moved, target, in_hand = trial.moved, trial.target, trial.in_hand
    assert moved is not None and target is not None and in_hand is not None
    if kind == "nosim":
        candidate = pipe.default_candidate(moved, target, spec.relation, in_hand)
    else:
        found = pipe.sample(moved, target, spec.relation, in_hand, n=1, upside_down=spec.upside_down)
        candidate = found[0] if found else None
    if candidate is None:
        return False
    ok, _ = pipe.execute(candidate)
    return ok and _world_success(robot.world, spec)


def f1(pairs: list[tuple[bool, bool]]) -> tuple[float, float, float]:
    """Precision, recall and F1 of labels against truths (NaN where undefined)."""
    tp = sum(1 for label, truth in pairs if label and truth)
    fp = sum(1 for label, truth in pairs if label and not truth)
    fn = sum(1 for label, truth in pairs if not label and truth)
    precision = tp / (tp + fp) if tp + fp else math.nan
    recall = tp / (tp + fn) if tp + fn else math.nan
    score = 2 * precision * recall / (precision + recall) if tp else (math.nan if tp + fp + fn == 0 else 0.0)
    return precision, recall, score


def run_twin_bench(
    *,
    trials: int = 24,
    tasks: list[str] | None = None,
    seed: int = 0,
    json_out: Path | None = None,
    plot: Path | None = None,
    baselines: bool = True,
) -> dict[str, float]:
    """Run the experiment and print Tables 4.3, 4.5, 4.1 and 4.4; returns the metrics."""
    tasks = tasks or list(TASKS)
    unknown = [t for t in tasks if t not in TASKS]
    if unknown:
        raise BenchError(f"--tasks: unknown task {', '.join(unknown)} (tasks: {', '.join(TASKS)})")
    if trials < 1:
        raise BenchError(f"--trials must be at least 1, got {trials}")
    console = bench_console(110)
    progress = progress_printer(console)
    progress("reachability map (Algorithm 1): stored under out/reachability")
    ReachabilityMap.cached(ur10_model("tool0"), "ur10", tcp=TCP_OFFSET)  # built once, here, if not stored
    results: dict[str, list[TrialResult]] = {t: [] for t in tasks}
    for key in tasks:
        for k in range(trials):
            r = run_trial_isolated(TASKS[key], seed + k, baselines=baselines)
            results[key].append(r)
            progress(
                f"{key} trial {k + 1}/{trials}: {r.stage}{' ✓' if r.success else ''} (no-sim {r.nosim}, random {r.random}) {r.wall_s:.1f} s {r.message}"
            )
    metrics = _report(console, results, trials, baselines)
    if plot is not None:
        _plot(results, plot)
        console.print(f"failure stages plotted to {plot}")
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics


def _report(console: Console, results: dict[str, list[TrialResult]], trials: int, baselines: bool) -> dict[str, float]:
    metrics: dict[str, float] = {}
    t43 = table(
        "Table 4.3 — task success (simulation; the thesis: a real robot)",
        ["task", "ours", "no-sim", "random", "thesis", "goal"],
    )
    for key, rs in results.items():
        n = len(rs)
        ours = sum(r.success for r in rs)
        nosim = sum(bool(r.nosim) for r in rs)
        rnd = sum(bool(r.random) for r in rs)
        metrics[f"twin_success_{key}"] = ours / n
        if baselines:
            metrics[f"twin_success_{key}_nosim"] = nosim / n
            metrics[f"twin_success_{key}_random"] = rnd / n
        goal = GOAL_COUNT[key] * n / 24
        t43.add_row(
            TASKS[key].instruction,
            f"{ours}/{n}",
            f"{nosim}/{n}" if baselines else "—",
            f"{rnd}/{n}" if baselines else "—",
            f"{PAPER_SUCCESS[key]:.1%}",
            verdict(ours >= goal and (not baselines or ours > nosim)),
        )
    console.print(t43)
    t45 = table(
        "Table 4.5 — checker vs the twin's outcome predicates",
        ["task", "precision", "recall", "F1", "labels", "thesis F1"],
    )
    for key, rs in results.items():
        pairs = [p for r in rs for p in r.checker]
        pr, rc, score = f1(pairs)
        metrics[f"twin_checker_f1_{key}"] = score
        t45.add_row(key, f"{pr:.3f}", f"{rc:.3f}", f"{score:.3f}", str(len(pairs)), f"{PAPER_F1[key]:.3f}")
    console.print(t45)
    t41 = table(
        "Table 4.1 — mesh alignment (pose within 2 cm and 20° up to symmetry)",
        ["object", "samples", "ours", "RMSE", "direct", "RMSE"],
    )
    per: dict[str, list[tuple[str, bool, float, bool, float]]] = {}
    for rs in results.values():
        for r in rs:
            for a in r.align:
                per.setdefault(a[0], []).append(a)
    all_ok: list[bool] = []
    for noun, rows in sorted(per.items()):
        ours_ok = [a[1] for a in rows]
        all_ok.extend(ours_ok)
        rm = [a[2] for a in rows if a[1] and math.isfinite(a[2])]
        rd = [a[4] for a in rows if a[3] and math.isfinite(a[4])]
        t41.add_row(
            noun,
            str(len(rows)),
            f"{np.mean(ours_ok):.1%}",
            f"{np.mean(rm):.4f}" if rm else "—",
            f"{np.mean([a[3] for a in rows]):.1%}",
            f"{np.mean(rd):.4f}" if rd else "—",
        )
    metrics["twin_align_success"] = float(np.mean(all_ok)) if all_ok else math.nan
    console.print(t41)
    t44 = table("Table 4.4 — where trials ended (first failed stage)", ["task", *STAGES])
    for key, rs in results.items():
        t44.add_row(key, *(str(sum(r.stage == s for r in rs)) for s in STAGES))
    console.print(t44)
    walls = Stat.of(r.wall_s for rs in results.values() for r in rs)
    metrics["twin_trial_s"] = walls.median
    console.print(
        f"wall time per trial (all methods; 2 shared cores, noisy): median {walls.median:.1f} s, p10 {walls.p10:.1f} s, p90 {walls.p90:.1f} s"
    )
    return metrics


def _plot(results: dict[str, list[TrialResult]], path: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.5))
    width = 0.8 / max(1, len(results))
    x = np.arange(len(STAGES))
    for i, (key, rs) in enumerate(results.items()):
        ax.bar(x + i * width, [sum(r.stage == s for r in rs) for s in STAGES], width, label=key)
    ax.set_xticks(x + width * (len(results) - 1) / 2, STAGES)
    ax.set_ylabel("trials")
    ax.set_title("Where the trials ended (Table 4.4's stages)")
    ax.legend()
    save_figure(fig, path)


__all__ = ["TASKS", "f1", "rotation_error", "run_trial", "run_trial_isolated", "run_twin_bench"]
