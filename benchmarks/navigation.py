"""``skiros bench navigation``: seed 001's experiments (§8, Tables 1–3) in held-out simulated towns.

**Runs.** The commands are Table 3's templates expanded over their alternatives
(:data:`TEMPLATES`: 44 unique commands). Each run draws a test town (never used in training) and a
start pose for its command (:func:`scenario`): the command's innermost landmark in the camera's
view within 20 m (buildings 30 m), a goal that the evaluator's semantics finds in the town within
35 m, and the goal *not* visible at the start (outside the camera's field of view, beyond 15 m,
or hidden behind a building or car); the start is free. ``--runs`` scenarios (46 by default) cycle
through the commands, so every command runs at least once.

**Variants.** The same scenarios run four times: *ours* (predictions from building templates and
from the command), *noprediction* (no predicted object: explore along the start heading until
the landmarks are seen), *labels* (the goal grounded by its label only, the action constraint
ignored), and *oracle* (the true objects given to the world model as certain detections: an upper
bound).

**Judging.** :func:`skills.navigation.evaluator.judge` on ground truth (the town's footprints, the
base's driven trail): the final pose in the commanded region of a right object and the action
constraint kept along the path. A failure's kind comes from the run (collision, no path,
incomplete: the cycle bound or the time out) or from the judge (wrong goal, constraint violated,
not at goal).

**Tables.** Table 1 (unique commands, runs, successes, incomplete runs, distance per run, runs over
30 m) and Table 2 (detections and predictions in the world model at the end of a run) beside the
paper's, and the baselines. Robot time is simulated seconds; compute time wall seconds.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console

from benchmarks.common import BenchError, bench_console, median, table, verdict, write_metrics
from benchmarks.navigation_training import MODEL_DIR, SCENE, load_or_train
from devices.sim.town import Town, generate_town
from devices.sim.town_sim import build_town_sim
from skills.navigation.evaluator import TruthObject, judge, path_length, resolve
from skills.navigation.grammar import ObjectRef, parse_command
from skills.navigation.semantics import Footprint
from skills.navigation.skills import NS
from skills.navigation.town_model import CLASS_OF, DETECTION, NAV, TOWN_OBJECT, P, labels_text, points_text
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.primitive.manager import PrimitiveManager
from skiros.skill import SkillManager, skill
from skiros.world.ontology import OntologyCatalog
from skiros.world.pose import Pose
from skiros.world.world_model import WorldModel

#: seed 001, Table 1 (counts) and the figures given as mean ± std (Tables 1 and 2)
PAPER = {"unique": 30, "runs": 46, "successes": 35, "incomplete": 11, "over_30m": 11}
PAPER_MEAN_STD = {"distance": (21.0, 14.3), "detections": (8.3, 3.4), "predictions": (3.2, 3.3)}
VARIANTS = ("ours", "noprediction", "labels", "oracle")
#: the camera's half field of view (rad) and the range within which small objects count as seen at the start (m)
HALF_FOV = math.radians(45.0)
SEEN_RANGE = 15.0


def _expand(template: str, **choices: Sequence[str]) -> list[str]:
    out = [template]
    for key, values in choices.items():
        out = [t.replace("{" + key + "}", v) for t in out for v in values]
    return out


#: Table 3's commands, their alternatives expanded
TEMPLATES: list[str] = [
    *_expand(
        "Navigate to a traffic barrel that is {rel} the robot.",
        rel=("in front of", "behind", "to the left of", "to the right of"),
    ),
    *_expand(
        "Navigate {mode} to the {side} of the {obj}.",
        mode=("covertly", "quickly"),
        side=("left", "right"),
        obj=("building", "gas pump"),
    ),
    "Navigate quickly to a car that is near the fire hydrant.",
    *_expand(
        "Navigate {mode} to the building that is {rel} the {obj}.",
        mode=("covertly", "quickly"),
        rel=("to the left of", "behind"),
        obj=("car", "fire hydrant"),
    ),
    "Navigate quickly to the building that is near the traffic barrel.",
    "Navigate covertly to the back of the building that is to the right of the car.",
    *_expand(
        "Stay to the {side} of the building; navigate quickly to a traffic barrel that is {rel} the building.",
        side=("left", "right"),
        rel=("to the left of", "to the right of", "behind"),
    ),
    "Stay to the left of the car; navigate quickly to the building that is near the car.",
    "Stay to the right of the car; navigate quickly to a traffic barrel that is behind the car.",
    "Keep to the left of the gas pump; navigate quickly to a traffic barrel that is to the left of the gas pump.",
    "Stay around the traffic barrel; navigate quickly to the building that is to the left of the traffic barrel.",
    *_expand(
        "Keep to the {side} of the gas pump; navigate quickly to the building that is {rel} the gas pump.",
        side=("left", "right"),
        rel=("behind", "to the left of"),
    ),
    "Keep to the right of the traffic barrel; navigate quickly to the right of the building that is near the traffic barrel.",
    "Keep to the right of the fire hydrant; navigate covertly to the left of the building that is behind the fire hydrant.",
    "Stay to the left of the building; navigate quickly to a fire hydrant that is to the left of the building.",
    *_expand(
        "Stay to the right of the car; navigate covertly to the right of the {obj} that is behind the car.",
        obj=("car", "building"),
    ),
]


def truth_of(town: Town) -> list[TruthObject]:
    """The town's objects as the evaluator sees them."""
    out = [TruthObject(b.id, "building", Footprint(np.asarray(b.outline))) for b in town.buildings]
    out += [TruthObject(o.id, o.kind, Footprint(o.footprint.corners())) for o in town.objects]
    return out


def _anchor(ref: ObjectRef) -> ObjectRef:
    """The innermost landmark of a symbol (the one constrained by its label only)."""
    for rel in ref.constraints:
        return _anchor(rel.landmark)
    return ref


def _blocked(town: Town, a: np.ndarray, b: np.ndarray, ignore: str = "") -> bool:
    """Does any building or car stand between two points (2D ground truth)?"""
    n = max(2, int(np.linalg.norm(b - a) / 0.25))
    line = a + np.linspace(0.05, 0.95, n)[:, None] * (b - a)
    for bld in town.buildings:
        if bld.id != ignore and (bld.distance(line) < 0.05).any():
            return True
    return any(o.kind == "car" and o.id != ignore and (o.footprint.distance(line) < 0.05).any() for o in town.objects)


def _in_view(start: tuple[float, float, float], point: np.ndarray, max_range: float) -> bool:
    d = point - np.asarray(start[:2])
    dist = float(np.linalg.norm(d))
    bearing = math.atan2(d[1], d[0]) - start[2]
    return dist <= max_range and abs((bearing + math.pi) % (2 * math.pi) - math.pi) <= HALF_FOV


@dataclass(frozen=True)
class Scenario:
    index: int
    command: str
    town: int
    start: tuple[float, float, float]
    #: the object the command's innermost landmark label means (the one in view at the start)
    meant: tuple[tuple[str, str], ...] = ()


def scenario(index: int, command_text: str, seed: int, tries: int = 4000) -> Scenario:
    """A test town and a start pose for a command (see the module's docstring), drawn from ``seed``."""
    command = parse_command(command_text)
    rng = np.random.default_rng(seed * 7919 + index)
    anchor = _anchor(command.goal.target)
    for _ in range(tries):
        k = int(rng.integers(0, 40))
        town = generate_town("test", k)
        truth = truth_of(town)
        meant: dict[str, str] = {}
        if anchor.label == "robot":
            x, y = rng.uniform(-town.half_size + 3, town.half_size - 3, 2)
            start = (float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        else:
            landmarks = [o for o in truth if o.label == anchor.label]
            if not landmarks:
                continue
            lm = landmarks[int(rng.integers(0, len(landmarks)))]
            reach = 30.0 if anchor.label == "building" else 18.0
            dist = float(rng.uniform(8.0, reach))
            phi = float(rng.uniform(-math.pi, math.pi))
            c = lm.footprint.centre
            x, y = c[0] - dist * math.cos(phi), c[1] - dist * math.sin(phi)
            start = (float(x), float(y), phi + float(rng.normal(0.0, 0.15)))
            if _blocked(town, np.array([x, y]), c, ignore=lm.id):
                continue
            meant = {anchor.label: lm.id}
        if abs(start[0]) > town.half_size + 3 or abs(start[1]) > town.half_size + 3:
            continue
        if town.obstacle_distance(np.array([start[:2]]))[0] < 1.5:
            continue
        goals = resolve(command.goal.target, truth, start, meant)
        goals = [g for g in goals if np.linalg.norm(g.footprint.centre - start[:2]) <= 35.0]
        if not goals:
            continue
        for rel in command.action_constraints:  # the action constraint's landmark must exist near the way
            if not [
                o for o in resolve(rel.landmark, truth, start) if np.linalg.norm(o.footprint.centre - start[:2]) <= 25.0
            ]:
                goals = []
        if not goals:
            continue
        nearest = min(goals, key=lambda g: float(np.linalg.norm(g.footprint.centre - start[:2])))
        point = nearest.footprint.centre
        if command.goal.region is None and nearest.label != "building":
            visible = _in_view(start, point, SEEN_RANGE) and not _blocked(
                town, np.array(start[:2]), point, ignore=nearest.id
            )
        elif command.goal.region is None:  # a building is never seen whole from one place: only its near walls
            visible = False
        else:
            visible = False if command.goal.region in ("back",) else _in_view(start, point, 10.0)
        if visible:
            continue
        return Scenario(index, command_text, k, start, tuple(sorted(meant.items())))
    raise BenchError(f"no scenario found for '{command_text}' in {tries} tries")


@dataclass
class RunResult:
    scenario: Scenario
    variant: str
    success: bool
    kind: str
    message: str
    distance: float
    robot_s: float
    compute_s: float
    detections: int
    predictions: int
    confirmed: int
    dropped: int
    #: building predictions given another outline for the same walls (neither confirmed nor dropped)
    revised: int = 0
    #: command predictions removed because the goal was found elsewhere (farther than CONFIRM_RADIUS): wrong, unchecked
    superseded: int = 0


class _Setup:
    def __init__(self, models: Path) -> None:
        self.pm = plugin_manager()
        self.ontologies = ontology_files(self.pm)
        self.dirs = ontology_dirs(self.pm)
        self.models = models

    def world(self) -> WorldModel:
        return WorldModel.from_scene(str(SCENE), ontologies=self.ontologies, catalog=OntologyCatalog(self.dirs))


def _oracle(wm: WorldModel, town: Town) -> None:
    """The true objects as certain detections and confirmed buildings (the upper-bound baseline)."""
    scene = wm.parent_of(wm.instances_of("skiros:Robot")[0]) or wm.root
    classes = ("wall", "traffic_barrel", "car", "gas_pump", "fire_hydrant")
    with wm.transaction() as tx:
        for o in town.objects:
            d = tx.add_element(DETECTION, parent=scene, label=f"oracle {o.kind}")
            tx.set_pose(d, Pose((o.x, o.y, 0.0)), frame=wm.root)
            tx.set_property(d, P["labelDistribution"], labels_text({k: 1.0 if k == o.kind else 0.0 for k in classes}))
            tx.set_property(d, P["detections"], 1)
        for b in town.buildings:
            e = tx.add_element(CLASS_OF["building"], parent=scene, label=f"oracle {b.id}")
            cx, cy = b.centre
            tx.set_pose(e, Pose((cx, cy, 0.0)), frame=wm.root)
            tx.set_property(e, P["outline"], points_text(np.asarray(b.outline)))
            tx.set_property(e, P["labelDistribution"], "building 1")
            tx.set_property(e, P["origin"], "oracle")
            h = wm.hypotheses.create({}, about=[e], label="oracle")
            wm.hypotheses.resolve(h)


class _Log:
    """A recorder printing every skill's end (``--verbose``)."""

    def __init__(self, say: Callable[[str], None]) -> None:
        self.say = say

    def skill_started(self, node: Any, params: dict[str, Any]) -> None:
        pass

    def skill_finished(self, node: Any, result: Any) -> None:
        self.say(
            f"    {getattr(node, 'name', '?')}: {result.status.value if hasattr(result.status, 'value') else result.status} {result.message}"
        )


def run_one(
    setup: _Setup,
    sc: Scenario,
    variant: str,
    *,
    max_cycles: int = 45,
    timeout: float = 200.0,
    log: Callable[[str], None] | None = None,
    inspect: Callable[[WorldModel, Any], None] | None = None,
) -> RunResult:
    """One run of a scenario with a variant; ``inspect(wm, sim)`` sees the end state (tests, plots)."""
    wm = setup.world()
    t0 = time.perf_counter()
    sim = build_town_sim(wm, split="test", town=sc.town, start=list(sc.start), seed=sc.index)
    try:
        if variant == "oracle":
            _oracle(wm, sim.town)
        primitives = PrimitiveManager(sim.devices)
        primitives.load_plugins(setup.pm)
        robot = wm.instances_of("skiros:Robot")[0]
        manager = SkillManager(
            wm,
            "robot",
            robot=robot,
            clock=sim.clock,
            rate_hz=10,
            primitives=primitives,
            recorder=_Log(log) if log else None,
        )
        manager.load_plugins(setup.pm)
        strategy = {"ours": "predict", "noprediction": "explore", "labels": "labels", "oracle": "predict"}[variant]
        run = manager.run(
            skill(
                NS + "NavigateByCommand",
                command=sc.command,
                models=str(setup.models),
                strategy=strategy,
                max_cycles=max_cycles,
            ),
            timeout=timeout,
        )
        trail = [(x, y) for _, x, y, _ in sim.base.trail]
        judged = judge(parse_command(sc.command), truth_of(sim.town), sc.start, trail, dict(sc.meant))
        failure = run.failure()
        message = str(failure.message) if failure is not None else ""
        kind = _kind(judged.success, judged.kind, failure)
        commands = wm.instances_of(NAV + "Command")
        outcomes = str(wm.property(commands[-1], P["predictionOutcome"]) or "") if commands else ""
        confirmed = sum(part.startswith("confirmed") for part in outcomes.split(" | ") if part)
        dropped = sum(part.startswith("dropped") for part in outcomes.split(" | ") if part)
        revised = sum(part.startswith("revised") for part in outcomes.split(" | ") if part)
        superseded = sum(part.startswith("superseded") for part in outcomes.split(" | ") if part)
        detections = len(wm.instances_of(DETECTION)) + len(wm.instances_of(NAV + "WallDetection"))
        predicted = [
            o for o in wm.instances_of(TOWN_OBJECT) if wm.property(o, P["origin"]) in ("building template", "command")
        ]
        if variant == "oracle":
            detections -= len(sim.town.objects)
        if inspect is not None:
            inspect(wm, sim)
        return RunResult(
            sc,
            variant,
            judged.success,
            kind,
            judged.message if judged.success or not message else f"{judged.message}; {message}",
            path_length(trail),
            sim.clock.now(),
            time.perf_counter() - t0,
            detections,
            len(predicted) + dropped,
            confirmed,
            dropped,
            revised,
            superseded,
        )
    finally:
        sim.close()


def _kind(success: bool, judged: str, failure: Any) -> str:
    """A run's outcome by kind: success, or why not (the run's failure first, then the judge's)."""
    if success:
        return "success"
    if failure is not None:
        message, what = str(failure.message), str(getattr(failure, "kind", ""))
        if "collided" in message:
            return "collision"
        if "no path" in message:
            return "no path"
        if what.endswith(("PREEMPTED", "TIMEOUT", "preempted", "timeout")) or "repeat" in message:
            return "incomplete"
    return judged


@dataclass
class VariantStats:
    results: list[RunResult] = field(default_factory=list)

    @property
    def successes(self) -> int:
        return sum(r.success for r in self.results)

    def kinds(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for r in self.results:
            if not r.success:
                out[r.kind] = out.get(r.kind, 0) + 1
        return out


def _mean_std(values: Sequence[float]) -> tuple[float, float]:
    if not values:
        return math.nan, math.nan
    return statistics.fmean(values), statistics.pstdev(values)


def metrics_of(stats: dict[str, VariantStats], unique: int) -> dict[str, float]:
    ours = stats["ours"].results
    out: dict[str, float] = {
        "nav_success": float(stats["ours"].successes),
        "nav_runs": float(len(ours)),
        "nav_unique_commands": float(unique),
    }
    dist = [r.distance for r in ours]
    out["nav_distance_mean_m"], out["nav_distance_std_m"] = _mean_std(dist)
    out["nav_runs_over_30m"] = float(sum(d > 30.0 for d in dist))
    out["nav_detections_mean"], out["nav_detections_std"] = _mean_std([r.detections for r in ours])
    out["nav_predictions_mean"], out["nav_predictions_std"] = _mean_std([r.predictions for r in ours])
    confirmed = sum(r.confirmed for r in ours)
    dropped = sum(r.dropped for r in ours)
    out["nav_predictions_confirmed"] = float(confirmed)
    out["nav_predictions_dropped"] = float(dropped)
    out["nav_predictions_revised"] = float(sum(r.revised for r in ours))
    superseded = sum(r.superseded for r in ours)
    out["nav_predictions_superseded"] = float(superseded)
    out["nav_prediction_confirmed_rate"] = confirmed / (confirmed + dropped) if confirmed + dropped else math.nan
    # the strict rate: a prediction the goal turned up elsewhere than is counted as wrong too
    settled = confirmed + dropped + superseded
    out["nav_prediction_confirmed_rate_strict"] = confirmed / settled if settled else math.nan
    out["nav_incomplete"] = float(stats["ours"].kinds().get("incomplete", 0))
    for kind, n in stats["ours"].kinds().items():
        out[f"nav_failures_{kind.replace(' ', '_')}"] = float(n)
    for variant in VARIANTS[1:]:
        if variant in stats:
            out[f"nav_success_{variant}"] = float(stats[variant].successes)
    if "noprediction" in stats:
        pairs = [
            (a.robot_s, b.robot_s)
            for a, b in zip(ours, stats["noprediction"].results, strict=True)
            if a.success and b.success
        ]
        out["nav_time_to_goal_ratio_noprediction"] = (
            sum(a for a, _ in pairs) / sum(b for _, b in pairs) if pairs else math.nan
        )
        out["nav_time_to_goal_pairs_noprediction"] = float(len(pairs))
    out["nav_robot_s_median"] = median(r.robot_s for r in ours)
    out["nav_compute_s_median"] = median(r.compute_s for r in ours)
    out["nav_compute_s_p90"] = float(np.quantile([r.compute_s for r in ours], 0.9)) if ours else math.nan
    return out


def _print(console: Console, metrics: dict[str, float], stats: dict[str, VariantStats]) -> None:
    t1 = table("Table 1 — overall results: ours | paper", ["", "ours", "paper"])
    t1.add_row("unique TBS commands", f"{metrics['nav_unique_commands']:.0f}", str(PAPER["unique"]))
    t1.add_row("runs", f"{metrics['nav_runs']:.0f}", str(PAPER["runs"]))
    t1.add_row("successful runs", f"{metrics['nav_success']:.0f}", str(PAPER["successes"]))
    t1.add_row("incomplete runs", f"{metrics['nav_incomplete']:.0f}", str(PAPER["incomplete"]))
    t1.add_row(
        "distance per run (m)",
        f"{metrics['nav_distance_mean_m']:.1f} ± {metrics['nav_distance_std_m']:.1f}",
        "{:.1f} ± {:.1f}".format(*PAPER_MEAN_STD["distance"]),
    )
    t1.add_row("runs over 30 m", f"{metrics['nav_runs_over_30m']:.0f}", str(PAPER["over_30m"]))
    console.print(t1)
    t2 = table("Table 2 — objects in the world model at the end of a run: ours | paper", ["", "ours", "paper"])
    t2.add_row(
        "detections",
        f"{metrics['nav_detections_mean']:.1f} ± {metrics['nav_detections_std']:.1f}",
        "{:.1f} ± {:.1f}".format(*PAPER_MEAN_STD["detections"]),
    )
    t2.add_row(
        "predictions",
        f"{metrics['nav_predictions_mean']:.1f} ± {metrics['nav_predictions_std']:.1f}",
        "{:.1f} ± {:.1f}".format(*PAPER_MEAN_STD["predictions"]),
    )
    t2.add_row(
        "predictions confirmed / dropped / superseded (revised)",
        f"{metrics['nav_predictions_confirmed']:.0f} / {metrics['nav_predictions_dropped']:.0f}"
        f" / {metrics['nav_predictions_superseded']:.0f} ({metrics['nav_predictions_revised']:.0f})",
        "—",
    )
    console.print(t2)
    tb = table(
        "Baselines — the same runs",
        ["variant", "successes", "failures by kind", "robot s (median)", "compute s (median)"],
    )
    for variant, s in stats.items():
        kinds = ", ".join(f"{k} {n}" for k, n in sorted(s.kinds().items())) or "—"
        tb.add_row(
            variant,
            f"{s.successes}/{len(s.results)}",
            kinds,
            f"{median(r.robot_s for r in s.results):.1f}",
            f"{median(r.compute_s for r in s.results):.1f}",
        )
    console.print(tb)
    n = metrics["nav_runs"]
    goals = table("Goals of issue 18", ["goal", "ours", "verdict"])
    goals.add_row(
        "≥ 41 of 46 runs successful",
        f"{metrics['nav_success']:.0f}/{n:.0f}",
        verdict(metrics["nav_success"] >= 41 * n / 46),
    )
    ratio = metrics.get("nav_time_to_goal_ratio_noprediction", math.nan)
    goals.add_row("time to goal below the no-prediction baseline", f"ratio {ratio:.2f}", verdict(ratio < 1.0))
    rate = metrics["nav_prediction_confirmed_rate"]
    strict = metrics["nav_prediction_confirmed_rate_strict"]
    goals.add_row(
        "predictions confirmed more often than dropped",
        f"{rate:.0%} ({strict:.0%} counting superseded as wrong)" if rate == rate else "—",
        verdict(rate > 0.5),
    )
    console.print(goals)


def scenario_numbers(only: str, runs: int) -> list[int]:
    """The 0-based indices of the scenarios ``--only`` names (1-based numbers and ranges, ``2,18,24-25``;
    empty: all ``runs``); BenchError for a malformed list or a number outside 1..runs."""
    if not only.strip():
        return list(range(runs))
    chosen: set[int] = set()
    for part in only.split(","):
        lo, _, hi = part.strip().partition("-")
        try:
            a, b = int(lo), int(hi or lo)
        except ValueError:
            raise BenchError(f"--only: '{part.strip()}' is not a scenario number or range (like 2,18,24-25)") from None
        if not 1 <= a <= b <= runs:
            raise BenchError(f"--only: '{part.strip()}' is outside the scenarios 1..{runs}")
        chosen.update(range(a - 1, b))
    return sorted(chosen)


def run_navigation_bench(
    *,
    runs: int = 46,
    seed: int = 0,
    variants: Sequence[str] = VARIANTS,
    only: str = "",
    json_out: Path | None = None,
    models: Path = MODEL_DIR,
    console: Console | None = None,
    progress: Callable[[str], None] | None = None,
    verbose: bool = False,
) -> dict[str, float]:
    """Run the bench (see the module's docstring); returns the metrics."""
    console = console or bench_console(min_width=110)
    if runs < 1:
        raise BenchError(f"--runs must be ≥ 1, got {runs}")
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown or "ours" not in variants:
        raise BenchError(
            f"--variants must include ours and name only {', '.join(VARIANTS)} (got {', '.join(variants)})"
        )
    chosen = scenario_numbers(only, runs)
    say = progress or (lambda m: console.print(f"[dim]{m}[/dim]"))
    load_or_train(models, progress=say)
    setup = _Setup(models)
    scenarios = [scenario(i, TEMPLATES[i % len(TEMPLATES)], seed) for i in chosen]
    stats: dict[str, VariantStats] = {v: VariantStats() for v in variants}
    wall0 = time.perf_counter()
    for sc in scenarios:
        for variant in variants:
            r = run_one(setup, sc, variant, log=say if verbose else None)
            stats[variant].results.append(r)
            mark = "✓" if r.success else f"✗ {r.kind}"
            say(
                f"{sc.index + 1}/{runs} {variant}: {mark} — {sc.command} (town {sc.town}) {r.distance:.1f} m, "
                f"robot {r.robot_s:.0f} s, compute {r.compute_s:.1f} s, {r.detections} detections, {r.predictions} "
                f"predictions ({r.confirmed} confirmed, {r.dropped} dropped, {r.superseded} superseded, {r.revised} revised);"
                f" {r.message}"
            )
    unique = len({sc.command for sc in scenarios})
    metrics = metrics_of(stats, unique)
    metrics["nav_compute_s_total"] = time.perf_counter() - wall0
    _print(console, metrics, stats)
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics


__all__ = [
    "PAPER",
    "PAPER_MEAN_STD",
    "TEMPLATES",
    "VARIANTS",
    "Scenario",
    "run_navigation_bench",
    "run_one",
    "scenario",
    "scenario_numbers",
    "truth_of",
]
