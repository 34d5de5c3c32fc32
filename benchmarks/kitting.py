"""``skiros bench kitting``: seed 002's lab experiment (Fig. 7) in the simulated twin.

Each run loads a freshly randomized pallet (``right_count`` right parts and one of each wrong
template, e.g. 10 alternators, the similar alternator B and a compressor) that only the
simulator knows, and runs ``ks:ClearPallet`` through the task manager with the simulated
operator (who removes reported wrong parts, empties full kits and says continue). The
benchmark is a harness: it observes the perception and motion primitives (their ``observer``
hooks) and scores what they returned against the simulator's ground truth; skills never see
it. Compute (wall) time and robot (simulated) time are kept apart:

* initial part detection — wall time per frame; success: every loaded part still on the
  pallet has a candidate within 5 cm and there is no other candidate (an empty pallet: none);
  the Open3D RANSAC + DBSCAN peer on the same frames;
* part localization & verification — wall time; success: a right part accepted with a
  translation error below 10 % of its diameter, or a wrong part rejected; translation and
  rotation errors of the right parts; the ICP peers from the same initial guesses on the same
  segments (:func:`benchmarks.localization.run_localization_bench`);
* grasping a found part — robot time of ``ks:PickPart``; success: the skill succeeded; an
  attempt is a PickPart that started (one whose pre-condition failed never tried to grasp);
* overall cycle incl. release — robot time of the ``ks:KittingCycle`` runs that kitted a part;
* wrong-part detections, false rejects of right parts, empty-pallet reports;
* planning per library move vs OMPL RRTConnect + toppra from scratch for the same start and
  target (:func:`benchmarks.motion.plan_scratch`).
"""

from __future__ import annotations

import math
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from benchmarks.common import Stat, bench_console, median, pyplot, save_figure, table, verdict, write_metrics

#: seed 002, Fig. 7(b): mean, std, min, max (seconds) and successes / total
PAPER = {
    "detect": (0.0263, 0.0103, 0.0152, 0.0385, "120 / 120"),
    "localize": (0.5327, 0.0982, 0.2970, 0.8001, "100 / 100"),
    "grasp": (7.80, 0.56, 6.90, 10.12, "99 / 100"),
    "cycle": (34.57, 3.01, 29.53, 49.52, "99 / 100"),
}
ROWS = {
    "detect": "Initial part detection",
    "localize": "Part localization & verification",
    "grasp": "Grasping a found part",
    "cycle": "Overall cycle time picking (incl. release)",
}
KS = "ks:"
DETECT_MATCH = 0.05


@dataclass
class RunRecord:
    """What one run measured."""

    detect_s: list[float] = field(default_factory=list)
    detect_ok: list[bool] = field(default_factory=list)
    peer_detect_s: list[float] = field(default_factory=list)
    peer_detect_ok: list[bool] = field(default_factory=list)
    localize_s: list[float] = field(default_factory=list)
    localize_ok: list[bool] = field(default_factory=list)
    trans_err: list[float] = field(default_factory=list)
    rot_err: list[float] = field(default_factory=list)
    wrong_detected: int = 0
    wrong_total: int = 0
    false_rejects: int = 0
    cases: list[Any] = field(default_factory=list)
    grasp_s: list[float] = field(default_factory=list)
    grasp_ok: list[bool] = field(default_factory=list)
    cycle_s: list[float] = field(default_factory=list)
    cycle_ok: list[bool] = field(default_factory=list)
    empty_reported: bool = False
    cleared: bool = False
    kitted: int = 0
    plans: list[tuple[np.ndarray, Any, float, bool]] = field(default_factory=list)
    #: (skill, message) of every failed step that is not a check (what went wrong, for the table)
    failures: list[tuple[str, str]] = field(default_factory=list)
    wall_s: float = 0.0
    robot_s: float = 0.0


def _task_yaml(scene: str, load: list[dict[str, Any]], camera: str) -> str:
    return yaml.safe_dump(
        {
            "name": "kitting benchmark run",
            "scene": scene,
            "robot": ":robot",
            "simulation": {"robot": "ur10", "pallet_load": load, "operator": "auto"},
            "rate": 20,
            "sequence": [
                {
                    "skill": KS + "ClearPallet",
                    "params": {
                        "workspace_camera": camera,
                        "wrist_camera": ":wrist_camera",
                        "pallet": ":pallet",
                        "order": ":order",
                        "max_cycles": 60,
                    },
                }
            ],
        },
        sort_keys=False,
    )


def _rotation_error(a: Any, b: Any) -> float:
    """Angle (deg) between two poses' orientations."""
    ra, rb = np.asarray(a.as_matrix())[:3, :3], np.asarray(b.as_matrix())[:3, :3]
    cos = (np.trace(ra.T @ rb) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def _gist(message: str) -> str:
    """A failure message without its numbers, so that like failures count together."""
    import re

    return re.sub(r"[-+]?\d+(\.\d+)?", "#", message)[:110]


def run_one(
    scene: str,
    load: list[dict[str, Any]],
    seed: int,
    *,
    camera: str = ":camera_left",
    peers: bool = True,
    keep_cases: bool = True,
) -> RunRecord:
    """One run: build the task, observe the primitives, run, score."""
    from devices.sim import SimRobot
    from devices.sim.pallet_load import nearest_part, on_pallet, true_part_pose
    from skiros.task.task_manager import TaskManager
    from skiros.task.trace import read_trace

    rec = RunRecord()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "kitting_run.yaml"
        path.write_text(_task_yaml(scene, load, camera))
        tm, task = TaskManager.from_task_file(path, seed=seed, trace=Path(tmp) / "trace.jsonl")
        sim = tm.simulation
        prims = tm.managers[0].ctx.primitives
        if not isinstance(sim, SimRobot) or prims is None:
            raise RuntimeError(f"the kitting task ran on {sim!r}, not on the pybullet simulation it asks for")
        world, truth = sim.world, sim.pallet_parts
        detection, localization, library = (
            prims.get("part_detection"),
            prims.get("part_localization"),
            prims.get("library_motion"),
        )
        pallet = tm.wm.iri(":pallet")
        wrist_intrinsics = prims.get("camera_capture").intrinsics("wrist_camera")

        def matched(det: Any, present: list[Any]) -> bool:
            if det is None or det.status == "no_pallet":
                return False
            cands = [np.asarray(getattr(c, "centre", c.centroid)) for c in det.candidates]
            if len(cands) != len(present):
                return False
            for part in present:
                p = np.asarray(true_part_pose(world, part).position)
                if not cands or min(float(np.linalg.norm(c[:2] - p[:2])) for c in cands) > DETECT_MATCH:
                    return False
            return True

        def on_detection(run: Any) -> None:
            present = on_pallet(world, truth, pallet)
            rec.detect_s.append(run.seconds)
            rec.detect_ok.append(matched(run.detection, present))
            if run.peer is not None:
                rec.peer_detect_s.append(run.peer_seconds)
                rec.peer_detect_ok.append(matched(run.peer, present))

        def on_localization(run: Any) -> None:
            rec.localize_s.append(run.seconds)
            if not run.found or run.pose is None:
                rec.localize_ok.append(False)
                return
            part = nearest_part(world, truth, run.pose.position)
            if part is None:
                rec.localize_ok.append(False)
                return
            true = true_part_pose(world, part)
            if part.right:
                err = float(np.linalg.norm(np.asarray(run.pose.position) - np.asarray(true.position)))
                diameter = math.sqrt(sum(s * s for s in part.size))
                rec.trans_err.append(err)
                rec.rot_err.append(_rotation_error(run.pose, true))
                rec.localize_ok.append(run.accepted and err < 0.1 * diameter)
                rec.false_rejects += int(not run.accepted)
            else:
                rec.wrong_total += 1
                rec.wrong_detected += int(not run.accepted)
                rec.localize_ok.append(not run.accepted)
            if keep_cases and run.localization is not None:  # wrong parts too: the verification's cases
                model = localization.model(run.part, tm.wm.ontology)
                rec.cases.append((run, wrist_intrinsics, np.asarray(true.as_matrix()), model, part.right))

        def on_plan(q0: np.ndarray, target: Any, plan: Any) -> None:
            rec.plans.append((q0.copy(), target, float(plan.times.get("planning", math.nan)), bool(plan.ok)))

        detection.peer = peers
        detection.observer = on_detection
        localization.observer = on_localization
        library.observer = on_plan
        t0 = time.perf_counter()
        try:
            report = tm.run(task)
        finally:
            rec.wall_s = time.perf_counter() - t0
        rec.cleared = bool(report.ok)
        rec.robot_s = float(sim.clock.now()) if hasattr(sim.clock, "now") else math.nan
        if report.trace is None:
            raise RuntimeError("the kitting run wrote no trace, though it was asked for one")
        count_skill_ends(read_trace(report.trace), rec)
        tm.close()
    return rec


def count_skill_ends(events: list[dict[str, Any]], rec: RunRecord) -> None:
    """Count a run's trace into ``rec``: the failed steps, the grasp attempts (a ``ks:PickPart``
    that started — its pre-conditions held; one that did not never tried to grasp), the kitted
    parts, the empty-pallet report and the cycles that tried to kit a part."""
    for e in events:
        if e.get("event") != "skill_end":
            continue
        skill, ok = e.get("skill"), e.get("status") == "success"
        if not ok and skill in (
            KS + "LocalizePart",
            KS + "PickPart",
            KS + "PlacePart",
            KS + "PutBackPart",
            KS + "ReturnHome",
            KS + "DetectParts",
        ):
            rec.failures.append((str(skill), str(e.get("message", ""))))
        if skill == KS + "PickPart" and e.get("started", True):  # a grasp attempt: its pre-conditions held
            rec.grasp_ok.append(ok)
            if ok:
                rec.grasp_s.append(float(e.get("sim_duration", math.nan)))
        elif skill == KS + "PlacePart" and ok:
            rec.kitted += 1
        elif skill == KS + "ReportToOperator" and ok and (e.get("params") or {}).get("kind") == "empty_pallet":
            rec.empty_reported = True
        elif skill == KS + "KittingCycle":
            children = [x for x in events if x.get("event") == "skill_end" and x.get("parent") == e.get("id")]
            placed = any(x.get("skill") == KS + "PlacePart" and x.get("status") == "success" for x in children)
            picked = any(x.get("skill") == KS + "PickPart" and x.get("started", True) for x in children)
            if placed:
                rec.cycle_s.append(float(e.get("sim_duration", math.nan)))
            if picked or placed:  # a cycle that tried to kit a part (not a wrong part, not the empty pallet)
                rec.cycle_ok.append(placed)


def run_kitting_bench(
    *,
    runs: int = 10,
    scene: str = "kitting_experiment.ttl",
    seed: int = 0,
    json_out: Path | None = None,
    plot: Path | None = None,
    right: str = "kit:alternator_model",
    right_count: int = 10,
    wrong: tuple[str, ...] = ("kit:alternator_b_model", "kit:compressor_model"),
    camera: str = ":camera_left",
    peers: bool = True,
    console: Any = None,
    load: list[dict[str, Any]] | None = None,
) -> dict[str, float]:
    """Run the experiment ``runs`` times, print the table beside the paper's, write JSON/plot.

    ``load``: the pallet of every run, as a task file's ``simulation: pallet_load:`` (a list of
    ``{template, count, right}``; see :func:`pallet_load_of`); default ``right_count`` parts of
    ``right`` and one of each ``wrong`` template."""
    from skiros.cli.common import scene_path

    console = console or bench_console()
    scene_file = str(scene_path(scene))
    if load is None:
        default: list[dict[str, Any]] = [{"template": right, "count": right_count, "right": True}]
        load = default + [{"template": w, "count": 1, "right": False} for w in wrong]
    right_count = sum(int(item.get("count", 1)) for item in load if item.get("right", True))
    wrong = tuple(str(item["template"]) for item in load if not item.get("right", True))
    records: list[RunRecord] = []
    t_start = time.perf_counter()
    for k in range(runs):
        rec = run_one(scene_file, load, seed + k, camera=camera, peers=peers)
        records.append(rec)
        console.print(
            f"[dim]{time.perf_counter() - t_start:7.1f} s[/dim]  run {k + 1}/{runs} (seed {seed + k}): "
            f"kitted {rec.kitted}, grasps {sum(rec.grasp_ok)}/{len(rec.grasp_ok)}, "
            f"wrong parts found {rec.wrong_detected}/{rec.wrong_total}, false rejects {rec.false_rejects}, "
            f"{'pallet empty reported' if rec.empty_reported else 'pallet NOT cleared'} "
            f"({rec.robot_s:.0f} s robot time, {rec.wall_s:.0f} s wall)"
        )

    def cat(name: str) -> list[Any]:
        return [v for r in records for v in getattr(r, name)]

    metrics: dict[str, float] = {"runs": float(runs)}
    t = table(
        f"kitting: {runs} runs of {right_count} right + {len(wrong)} wrong parts (seed 002, Fig. 7)",
        [
            "component",
            "mean",
            "std",
            "min",
            "max",
            "success",
            "paper mean",
            "paper std",
            "paper min–max",
            "paper success",
        ],
    )
    rows = {
        "detect": (cat("detect_s"), cat("detect_ok"), "ms", 1e3),
        "localize": (cat("localize_s"), cat("localize_ok"), "ms", 1e3),
        "grasp": (cat("grasp_s"), cat("grasp_ok"), "s", 1.0),
        "cycle": (cat("cycle_s"), cat("cycle_ok"), "s", 1.0),
    }
    for key, (values, oks, unit, scale) in rows.items():
        stat = Stat.of(values)
        mean, std, lo, hi = stat.mean, stat.std, stat.min, stat.max
        pm, ps, plo, phi, psucc = PAPER[key]

        def fmt(v: float, unit: str = unit, scale: float = scale) -> str:
            return f"{v * scale:.1f} {unit}" if unit == "ms" else f"{v:.2f} {unit}"

        t.add_row(
            ROWS[key],
            fmt(mean),
            fmt(std),
            fmt(lo),
            fmt(hi),
            f"{sum(oks)} / {len(oks)}",
            fmt(pm),
            fmt(ps),
            f"{fmt(plo)}–{fmt(phi)}",
            psucc,
        )
        metrics[f"{key}_mean_s"], metrics[f"{key}_std_s"] = mean, std
        metrics[f"{key}_min_s"], metrics[f"{key}_max_s"] = lo, hi
        metrics[f"{key}_median_s"] = stat.median
        metrics[f"{key}_success"], metrics[f"{key}_total"] = float(sum(oks)), float(len(oks))
    console.print(t)
    failures = Counter((skill, _gist(message)) for r in records for skill, message in r.failures)
    if failures:
        console.print("failed steps (wrong parts included):")
        for (skill, gist), n in failures.most_common(8):
            console.print(f"  {n:3d} × {skill}: {gist}")
    metrics["detect_median_s"] = metrics.pop("detect_median_s")
    metrics["localize_verify_median_s"] = metrics["localize_median_s"]
    metrics["localize_trans_err_median_m"] = median(cat("trans_err"))
    metrics["localize_rot_err_median_deg"] = median(cat("rot_err"))
    metrics["grasp_success"] = float(sum(cat("grasp_ok")))
    metrics["grasp_attempts"] = float(len(cat("grasp_ok")))
    metrics["wrong_detected"] = float(sum(r.wrong_detected for r in records))
    metrics["wrong_total"] = float(sum(r.wrong_total for r in records))
    metrics["false_rejects"] = float(sum(r.false_rejects for r in records))
    metrics["empty_reported"] = float(sum(r.empty_reported for r in records))
    metrics["pallets_cleared"] = float(sum(r.cleared for r in records))
    metrics["parts_kitted"] = float(sum(r.kitted for r in records))
    metrics["robot_time_total_s"] = float(sum(r.robot_s for r in records))
    metrics["wall_time_total_s"] = float(sum(r.wall_s for r in records))
    if peers and cat("peer_detect_s"):
        metrics["peer_detect_median_s"] = median(cat("peer_detect_s"))
        metrics["peer_detect_success"] = float(sum(cat("peer_detect_ok")))
        metrics["detect_speedup"] = metrics["peer_detect_median_s"] / metrics["detect_median_s"]
    if peers and cat("cases"):
        metrics.update(_localization_peers(cat("cases"), console))
    metrics.update(_planning_peers(records, scene_file, console))
    console.print(
        f"wrong parts detected {int(metrics['wrong_detected'])}/{int(metrics['wrong_total'])}, false rejects "
        f"{int(metrics['false_rejects'])}, grasps {int(metrics['grasp_success'])}/{int(metrics['grasp_attempts'])}, "
        f"empty pallet reported {int(metrics['empty_reported'])}/{runs}; compute {metrics['wall_time_total_s']:.0f} s "
        f"wall for {metrics['robot_time_total_s']:.0f} s of robot time"
    )
    _goals(metrics, runs, console)
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    if plot is not None:
        _plot(records, Path(plot))
        console.print(f"plot written to {plot}")
    return metrics


def parse_load(items: list[str], *, right: bool, option: str) -> list[dict[str, Any]]:
    """``TEMPLATE=COUNT`` (or ``TEMPLATE``: one) items of ``--load`` / ``--wrong`` as pallet-load
    entries; a :class:`~benchmarks.common.BenchError` naming the option for a bad one."""
    from benchmarks.common import BenchError

    entries = []
    for item in items:
        template, _, count = item.partition("=")
        if not template.strip():
            raise BenchError(f"{option} {item!r}: give TEMPLATE=COUNT, e.g. kit:alternator_model=10")
        try:
            n = int(count) if count else 1
        except ValueError:
            raise BenchError(f"{option} {item!r}: the count {count!r} is not a whole number") from None
        if n < 1:
            raise BenchError(f"{option} {item!r}: the count must be at least 1")
        entries.append({"template": template.strip(), "count": n, "right": right})
    return entries


def pallet_load_of(task_file: Path) -> tuple[str, list[dict[str, Any]]]:
    """The scene and the pallet load of a task file (its ``simulation: pallet_load:``): how a run
    of the experiment on one's own parts and scene is written down (``--task FILE``). The file is
    checked as ``skiros validate`` checks it (a :class:`~skiros.task.TaskFileError` at its line)."""
    from benchmarks.common import BenchError
    from skiros.task import load_task

    task = load_task(task_file)
    load = (task.simulation or {}).get("pallet_load")
    if not load:
        raise BenchError(f"{task_file}: the task has no simulation: pallet_load: (the parts of each run's pallet)")
    entries = [
        {"template": str(item["template"]), "count": int(item.get("count", 1)), "right": bool(item.get("right", True))}
        for item in load
    ]
    return str(task.scene), entries


def _localization_peers(cases: list[Any], console: Any) -> dict[str, float]:
    """Our localization vs the ICP peers, from the same initial guesses on the same segments."""
    from benchmarks.localization import LocalizationCase, run_localization_bench
    from primitives.perception.services import horizontal_plane

    built = []
    for run, intrinsics, truth, model, right in cases:
        if not right:
            continue
        seg = run.localization.segment
        plane = horizontal_plane(-seg.plane.offset / seg.plane.normal[2])
        built.append(LocalizationCase(run.frame, intrinsics, plane, seg.centroid, truth, model, None, True))
    try:
        out = run_localization_bench(built, log=None)
    except Exception as exc:  # a peer library that is not installed or fails: say so, keep our figures
        console.print(f"[yellow]localization peers skipped: {exc}[/yellow]")
        return {}
    return {k: float(v) for k, v in out.items() if k.startswith("peer_")}


def _planning_peers(records: list[RunRecord], scene: str, console: Any, limit: int = 60) -> dict[str, float]:
    """The library's planning time per move vs OMPL + toppra from scratch, same start and target."""
    from benchmarks.motion import plan_scratch
    from primitives.motion.lab_library import lab_scene
    from skiros.cli.common import load_world

    plans = [p for r in records for p in r.plans if p[3]]
    if not plans:
        return {}
    wm = load_world(scene)
    lab = lab_scene(wm, "ur10")
    from primitives.motion.timing import Limits

    limits = Limits.from_velocity(lab.robot.velocity_limits, acceleration=3.0)
    rng = np.random.default_rng(0)
    scratch = []
    for q0, target, _, _ in plans[:limit]:
        ok, _, seconds, _ = plan_scratch(lab, q0, target, limits, rng, 2.0)
        if ok:
            scratch.append(seconds)
    library = [p[2] for p in plans]
    lib_stat, scratch_stat = Stat.of(library), Stat.of(scratch)
    out = {
        "plan_library_median_s": lib_stat.median,
        "plan_library_mean_s": lib_stat.mean,
        "plan_library_moves": float(len(library)),
    }
    if scratch:
        out["plan_scratch_median_s"] = scratch_stat.median
        out["plan_scratch_mean_s"] = scratch_stat.mean
    console.print(
        f"planning per move: library {1e3 * out['plan_library_median_s']:.1f} ms median over {len(library)} moves"
        + (
            f", OMPL from scratch {1e3 * out['plan_scratch_median_s']:.1f} ms on {len(scratch)} of them"
            if scratch
            else ""
        )
    )
    return out


def _goals(m: dict[str, float], runs: int, console: Any) -> None:
    lines = [
        ("initial detection ≤ 15 ms median", m.get("detect_median_s", math.nan) <= 0.015),
        ("detection ≥ 3× faster than Open3D", m.get("detect_speedup", 0.0) >= 3.0),
        ("localization + verification ≤ 100 ms median", m.get("localize_verify_median_s", math.nan) <= 0.1),
        (
            "median error ≤ 5 mm and ≤ 2°",
            m["localize_trans_err_median_m"] <= 0.005 and m["localize_rot_err_median_deg"] <= 2.0,
        ),
        (
            f"{int(m['wrong_total'])}/{int(m['wrong_total'])} wrong parts, 0 false rejects",
            m["wrong_detected"] == m["wrong_total"] and m["false_rejects"] == 0,
        ),
        ("every grasp succeeds", m["grasp_success"] == m["grasp_attempts"] and m["grasp_attempts"] > 0),
        ("every run clears the pallet and reports it empty", m["empty_reported"] == runs),
    ]
    for text, ok in lines:
        console.print(f"goal: {text}: {verdict(ok, 'met', 'missed')}")


def _plot(records: list[RunRecord], path: Path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.2))
    data = [
        ([v * 1e3 for r in records for v in r.detect_s], "initial detection (ms, wall)"),
        ([v * 1e3 for r in records for v in r.localize_s], "localization & verification (ms, wall)"),
        ([v for r in records for v in r.grasp_s], "grasping (s, robot)"),
        ([v for r in records for v in r.cycle_s], "cycle incl. release (s, robot)"),
    ]
    for ax, (values, title) in zip(axes, data, strict=True):
        if values:
            ax.boxplot(values)
        ax.set_title(title, fontsize=9)
    save_figure(fig, path, dpi=110)
