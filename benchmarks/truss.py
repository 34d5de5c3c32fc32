"""``skiros bench truss``: seed 000's Table I and Fig. 9 on the simulated mock plant, MHT beside GNN.

Per situation and test a fresh world model is loaded from the prior-knowledge scene, a mock plant
is drawn (``devices.sim.plant``, seeded by ``--seed`` and the test number) and the task's query
machine (``ghskills:LocalizeTrusses``) runs on the simulated clock, once with the multi-hypothesis
association (``mode mht``) and once with the global-nearest-neighbour baseline (``mode gnn``).
Scoring reads the plant's ground truth (never seen by the skills): a truss measurement within
6 cm of a real truss (one-to-one, the neighbour plant's included) is correct; precision and recall
are pooled over the tests, after skill A (the first association) and after A&B (the end).
Conclusions: **True** — resolved, every anchored measurement on its own truss; **Undetermined** —
not resolved, and some open hypothesis has every association right; **False** — otherwise.
Robot time (simulated seconds) and compute time (wall seconds) are reported apart.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console

from benchmarks.common import BenchError, bench_console, median, pyplot, save_figure, table, write_metrics
from devices.sim import build_sim
from skills.greenhouse.queries import GH
from skills.greenhouse.tasking import SK
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.primitive.manager import PrimitiveManager
from skiros.skill import SkillManager, skill
from skiros.task.task_file import resolve_scene
from skiros.world.ontology import OntologyCatalog
from skiros.world.world_model import WorldModel

SITUATIONS = ("1", "2.1", "2.2", "2.3", "3.1", "3.2", "3.3")
#: seed 000, Table I (percent; None where the paper prints nothing)
PAPER: dict[str, dict[str, Any]] = {
    "tests": dict(zip(SITUATIONS, (60, 20, 20, 20, 20, 20, 20), strict=True)),
    "precision_A": dict(zip(SITUATIONS, (97, 98, 100, 91, 90, 90, 98), strict=True)),
    "precision_AB": dict(zip(SITUATIONS, (97, 98, 98, 86, 90, 90, 99), strict=True)),
    "recall_A": dict(zip(SITUATIONS, (97, 67, 67, 33, 88, 86, 75), strict=True)),
    "recall_AB": dict(zip(SITUATIONS, (97, 97, 90, 85, 88, 86, 90), strict=True)),
    "viewpoints_mean": dict(zip(SITUATIONS, (5.6, 7.6, None, 9.1, 5.4, 5.0, 7.3), strict=True)),
    "viewpoints_std": dict(zip(SITUATIONS, (0.8, 1.3, None, None, 1.6, 0.0, 2.1), strict=True)),
}
#: Fig. 9 has bars without printed values; what the paper's text says of them
PAPER_FIG9 = {
    "1": "True or False only",
    "2.1": "mostly True",
    "2.2": "True, some Undetermined",
    "2.3": "True / Undetermined",
    "3.1": "mostly Undetermined",
    "3.2": "mostly Undetermined",
    "3.3": "mostly Undetermined",
}
#: a truss measurement within this distance (m) of a real truss is correct
CORRECT = 0.06


@dataclass
class TestResult:
    """One test of one situation with one association mode."""

    situation: str
    seed: int
    mode: str
    matched_a: int
    detections_a: int
    matched_ab: int
    detections_ab: int
    truths: int
    viewpoints: int
    conclusion: str  # true / undetermined / false
    robot_s: float
    compute_s: float
    ok: bool
    message: str = ""


def _match(detections: Sequence[Sequence[float]], truths: Sequence[Sequence[float]]) -> int:
    """One-to-one matches within :data:`CORRECT` (optimal assignment on distance)."""
    if not detections or not truths:
        return 0
    from scipy.optimize import linear_sum_assignment

    cost = [[math.dist(d, t) for t in truths] for d in detections]
    rows, cols = linear_sum_assignment(cost)
    return sum(1 for r, c in zip(rows, cols, strict=True) if cost[r][c] <= CORRECT)


def _truss_measurements(wm: WorldModel) -> list[tuple[float, float, float]]:
    return [wm.pose_of(m).position for m in wm.instances_of(GH + "TrussMeasurement")]


def _right(wm: WorldModel, measurement: str, truss: str, truth_by_order: dict[int, Sequence[float]]) -> bool:
    order = wm.property(truss, GH + "trussOrder")
    true = truth_by_order.get(int(order)) if order is not None else None
    return true is not None and math.dist(wm.pose_of(measurement).position, true) <= CORRECT


def _conclusion(wm: WorldModel, plant: str, truth_by_order: dict[int, Sequence[float]]) -> str:
    if wm.property(plant, GH + "conclusion") == "resolved":
        anchored = [
            (m, t) for m in wm.instances_of(GH + "TrussMeasurement") for t in wm.related(m, "skiros:measurementOf")
        ]
        return "true" if anchored and all(_right(wm, m, t, truth_by_order) for m, t in anchored) else "false"
    for h in wm.hypotheses.all("open"):
        pairs = wm.hypotheses.associations(h)
        if all(_right(wm, m, t, truth_by_order) for m, t in pairs):
            return "undetermined"
    return "false"


class _Setup:
    """Plugins, loaded once: the plugin manager and the ontologies."""

    def __init__(self) -> None:
        self.pm = plugin_manager()
        self.ontologies = ontology_files(self.pm)
        self.dirs = ontology_dirs(self.pm)

    def world(self, scene: str) -> WorldModel:
        path = resolve_scene(scene, None)
        if path is None:
            raise BenchError(f"no scene {scene!r} (a path, or a file of ontology/scenes)")
        return WorldModel.from_scene(str(path), ontologies=self.ontologies, catalog=OntologyCatalog(self.dirs))


def run_one(setup: _Setup, scene: str, situation: str, seed: int, mode: str, robot: str = "ur10") -> TestResult:
    """One scan of one drawn plant; the metrics of :class:`TestResult`."""
    wm = setup.world(scene)
    plant = wm.instances_of(GH + "Plant")[0]
    robot_el = wm.instances_of("skiros:Robot")[0]
    wall0 = time.perf_counter()
    sim = build_sim(wm, robot, seed=seed, plant={"situation": situation})
    try:
        primitives = PrimitiveManager(sim.devices)
        primitives.load_plugins(setup.pm)
        manager = SkillManager(wm, "robot", robot=robot_el, clock=sim.clock, rate_hz=50, primitives=primitives)
        manager.load_plugins(setup.pm)
        after_a: list[tuple[float, float, float]] | None = None

        def first_association(_change: object) -> None:
            nonlocal after_a
            if after_a is None and wm.hypotheses.all("open"):
                after_a = _truss_measurements(wm)

        subscription = wm.subscribe(first_association)
        t0 = sim.clock.now()
        run = manager.run(skill(SK + "LocalizeTrusses", plant=plant, mode=mode), timeout=600.0)
        subscription.cancel()
        robot_s = sim.clock.now() - t0
        truth = sim.plant.truth()
        truths = [t.centre for t in truth]
        by_order = {t.index: t.centre for t in truth if t.index > 0}
        final = _truss_measurements(wm)
        after_a = after_a if after_a is not None else final
        result = TestResult(
            situation,
            seed,
            mode,
            _match(after_a, truths),
            len(after_a),
            _match(final, truths),
            len(final),
            len(truths),
            int(wm.property(plant, GH + "viewpointsTaken") or 0),
            _conclusion(wm, plant, by_order),
            robot_s,
            time.perf_counter() - wall0,
            run.status.value == "success" if hasattr(run.status, "value") else bool(run.status),
        )
    finally:
        sim.close()
    return result


@dataclass
class SituationStats:
    results: list[TestResult] = field(default_factory=list)

    def ratio(self, num: str, den: str) -> float:
        n = sum(getattr(r, num) for r in self.results)
        d = sum(getattr(r, den) for r in self.results)
        return 100.0 * n / d if d else float("nan")

    def share(self, conclusion: str) -> float:
        return 100.0 * sum(r.conclusion == conclusion for r in self.results) / len(self.results)

    def stat(self, name: str, fn: Callable[[list[float]], float]) -> float:
        values = [float(getattr(r, name)) for r in self.results]
        return fn(values) if len(values) > 1 or fn is statistics.mean else 0.0


def _metrics(stats: dict[tuple[str, str], SituationStats]) -> dict[str, float]:
    out: dict[str, float] = {}
    for (situation, mode), s in stats.items():
        pre = "" if mode == "mht" else "gnn_"
        out[f"{pre}precision_A_{situation}"] = s.ratio("matched_a", "detections_a")
        out[f"{pre}recall_A_{situation}"] = s.ratio("matched_a", "truths")
        out[f"{pre}precision_AB_{situation}"] = s.ratio("matched_ab", "detections_ab")
        out[f"{pre}recall_AB_{situation}"] = s.ratio("matched_ab", "truths")
        if pre:  # the baseline's headline rows (after A&B) under the short names
            out[f"gnn_recall_{situation}"] = out[f"gnn_recall_AB_{situation}"]
            out[f"gnn_precision_{situation}"] = out[f"gnn_precision_AB_{situation}"]
        out[f"{pre}viewpoints_mean_{situation}"] = s.stat("viewpoints", statistics.mean)
        out[f"{pre}viewpoints_std_{situation}"] = s.stat("viewpoints", statistics.stdev)
        for c in ("true", "undetermined", "false"):
            out[f"{pre}{c}_{situation}"] = s.share(c)
        out[f"{pre}robot_s_median_{situation}"] = median(r.robot_s for r in s.results)
        out[f"{pre}compute_s_median_{situation}"] = median(r.compute_s for r in s.results)
        out[f"{pre}tests_{situation}"] = float(len(s.results))
    return out


def _fmt(v: float | None, digits: int = 0) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return f"{v:.{digits}f}"


def _print_tables(console: Console, metrics: dict[str, float], situations: Sequence[str], gnn: bool) -> None:
    t = table("Table I — precision, recall (%) and viewpoints: ours (MHT) | GNN | paper", ["", *situations])
    t.add_row("tests", *(_fmt(metrics[f"tests_{s}"]) + f" | {PAPER['tests'][s]}" for s in situations))
    for key, label in (
        ("precision_A", "precision A"),
        ("precision_AB", "precision A&B"),
        ("recall_A", "recall A"),
        ("recall_AB", "recall A&B"),
    ):
        row = []
        for s in situations:
            ours = _fmt(metrics[f"{key}_{s}"])
            g = f" | {_fmt(metrics[f'gnn_{key}_{s}'])}" if gnn else ""
            row.append(f"{ours}{g} | {PAPER[key][s]}")
        t.add_row(label, *row)
    t.add_row(
        "gain recall",
        *(
            f"{_fmt(metrics[f'recall_AB_{s}'] - metrics[f'recall_A_{s}'])} | "
            f"{PAPER['recall_AB'][s] - PAPER['recall_A'][s]}"
            for s in situations
        ),
    )
    for key, label, digits in (("viewpoints_mean", "viewpoints μ", 1), ("viewpoints_std", "viewpoints σ", 1)):
        row = []
        for s in situations:
            g = f" | {_fmt(metrics[f'gnn_{key}_{s}'], digits)}" if gnn else ""
            row.append(f"{_fmt(metrics[f'{key}_{s}'], digits)}{g} | {_fmt(PAPER[key][s], digits)}")
        t.add_row(label, *row)
    t.add_row("robot s (median)", *(_fmt(metrics[f"robot_s_median_{s}"], 1) for s in situations))
    t.add_row("compute s (median)", *(_fmt(metrics[f"compute_s_median_{s}"], 2) for s in situations))
    console.print(t)
    fig = table(
        "Fig. 9 — conclusions (%): True / Undetermined / False",
        ["situation", "ours (MHT)", *(["GNN"] if gnn else []), ("paper (Fig. 9, as its text reads)", "left")],
    )
    for s in situations:
        ours = " / ".join(_fmt(metrics[f"{c}_{s}"]) for c in ("true", "undetermined", "false"))
        cells = [s, ours]
        if gnn:
            cells.append(" / ".join(_fmt(metrics[f"gnn_{c}_{s}"]) for c in ("true", "undetermined", "false")))
        cells.append(PAPER_FIG9[s])
        fig.add_row(*cells)
    console.print(fig)


def run_truss_bench(
    *,
    tests: int | None = None,
    situations: Sequence[str] = SITUATIONS,
    seed: int = 0,
    json_out: Path | None = None,
    plot: Path | None = None,
    gnn: bool = True,
    scene: str = "greenhouse_3truss.ttl",
    console: Console | None = None,
) -> dict[str, float]:
    """Run the bench; ``tests`` per situation (default: the paper's counts). Returns the metrics."""
    console = console or bench_console(min_width=132)  # the tables need ~130 columns
    unknown = [s for s in situations if s not in SITUATIONS]
    if unknown:
        raise BenchError(f"unknown situations {', '.join(unknown)} (situations: {', '.join(SITUATIONS)})")
    if not situations:
        raise BenchError(f"--situations names none (situations: {', '.join(SITUATIONS)})")
    if tests is not None and tests < 1:
        raise BenchError(f"--tests must be ≥ 1, got {tests}")
    setup = _Setup()
    modes = ("mht", "gnn") if gnn else ("mht",)
    stats: dict[tuple[str, str], SituationStats] = {}
    wall0 = time.perf_counter()
    for s in situations:
        n = tests if tests is not None else PAPER["tests"][s]
        for i in range(n):
            for mode in modes:
                r = run_one(setup, scene, s, seed * 10_000 + i, mode)
                stats.setdefault((s, mode), SituationStats()).results.append(r)
                console.print(
                    f"[dim]{s} test {i + 1}/{n} {mode}: {r.matched_ab}/{r.detections_ab} right of {r.truths} trusses, "
                    f"{r.viewpoints} views, {r.conclusion}, robot {r.robot_s:.1f} s, compute {r.compute_s:.2f} s[/dim]"
                )
    metrics = _metrics(stats)
    metrics["compute_s_total"] = time.perf_counter() - wall0
    _print_tables(console, metrics, situations, gnn)
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    if plot is not None:
        _plot(metrics, situations, gnn, plot)
    return metrics


def _plot(metrics: dict[str, float], situations: Sequence[str], gnn: bool, path: Path) -> None:
    """Fig. 9 as stacked bars (True / Undetermined / False) per situation (matplotlib, Agg)."""
    plt = pyplot()
    modes = ("", "gnn_") if gnn else ("",)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    width = 0.8 / len(modes)
    colors = {"true": "tab:green", "undetermined": "tab:orange", "false": "tab:red"}
    for k, pre in enumerate(modes):
        xs = [i + k * width for i in range(len(situations))]
        bottom = [0.0] * len(situations)
        for c in ("true", "undetermined", "false"):
            vals = [metrics[f"{pre}{c}_{s}"] for s in situations]
            ax.bar(
                xs,
                vals,
                width,
                bottom=bottom,
                color=colors[c],
                label=f"{c} ({'GNN' if pre else 'MHT'})",
                alpha=1.0 if not pre else 0.55,
            )
            bottom = [b + v for b, v in zip(bottom, vals, strict=True)]
    ax.set_xticks([i + width * (len(modes) - 1) / 2 for i in range(len(situations))], list(situations))
    ax.set_ylabel("% of tests")
    ax.set_title("Conclusions per situation (Fig. 9)")
    ax.legend(fontsize=7, ncol=2)
    save_figure(fig, path)
