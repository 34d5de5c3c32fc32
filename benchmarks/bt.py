"""``skiros bench bt``: the skill layer's overhead per tick against raw py_trees on the same shapes.

Shapes (ours: skills built by :class:`~skiros.skill.TreeBuilder`; raw: plain
``py_trees.behaviour.Behaviour`` leaves doing the same trivial work):

- ``tick_N``: a flat ``Sequence`` *without memory* of N leaves; the first N-1 succeed at
  once and the last one keeps running, so every tick visits all N leaves and runs N-1 of
  them from start to end. For us that is N-1 complete skill runs per tick (parameters,
  grounding, pre-, hold- and post-condition checks, a typed result for the recorder,
  ``on_start``/``tick``/``on_end``) plus one running tick: the worst case of the framework's
  per-leaf cost. Raw: leaves whose ``update`` returns SUCCESS (the last RUNNING).
- ``tick_params_N`` (extra): the same with skills that take two given parameters (a
  string and an element, whose existence is checked at every start).
- ``tick_parallel_N`` (extra): a ``Parallel`` of N skills that all keep running: the
  per-tick cost of a running skill (hold-condition check, ``tick``, progress).
- ``tick_skillK``: one running skill whose K hold-conditions (relations, types, property
  comparisons, has-property, parameter-specified, not / or / and) are checked on every tick
  against the kitting lab world. Raw: a leaf whose ``update`` evaluates the same K checks
  by hand with direct world-model calls (``wm.holds``, ``wm.is_a``, ``wm.property`` ...).
- ``hz_200``: ticks per second of the ``tick_N`` shape with 200 nodes (the root and 199 leaves).

Every metric is in microseconds per tick of compute (wall) time (``time.perf_counter``),
the median of the samples, with ``_p90``. Ours and raw are timed in alternating samples
(after a warm-up), each sample a batch of ticks lasting at least a millisecond, with the
garbage collector on. ``overhead_*`` = ours / raw; the goal is ≤ 2. A skill's leaf
behaviour bypasses py_trees' per-call debug logging and status validation in ``tick`` and
``stop`` (our hot path), which the raw leaves pay: that is part of what is measured.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import ParallelPolicy
from py_trees.common import Status as PtStatus
from rich.console import Console
from rich.table import Table

from benchmarks.common import (
    BenchError,
    Stat,
    batch_size,
    bench_console,
    machine_summary,
    table,
    time_batch,
    verdict,
    write_metrics,
)
from skiros.skill import (
    Outcome,
    ParameterSpec,
    ParameterUsage,
    SimClock,
    Skill,
    SkillContext,
    SkillDescription,
    SkillEntry,
    TreeBuilder,
    parallel,
    sequence,
    skill,
)
from skiros.skill.conditions import (
    AllOf,
    AnyOf,
    Condition,
    HasPropertyCondition,
    Not,
    ParameterSpecifiedCondition,
    PropertyCondition,
    RelationCondition,
    TypeCondition,
)
from skiros.skill.scope import Scope
from skiros.world import WorldModel
from skiros.world import namespaces as ns
from skiros.world.ontology import core_ontology_dir

SIZES = (10, 100, 1000)
CONDITION_COUNTS = (5, 20)
#: hold-conditions of :func:`conditions` (the most a ``tick_skillK`` shape can check)
CONDITIONS = 20
HZ_NODES = 200
PARALLEL_SIZE = 100
PARAMS_SIZE = 100

GOAL_OVERHEAD = 2.0
GOAL_HZ = 100.0
#: the largest batch of ticks in one sample
_BATCH_LIMIT = 1 << 16

BENCH = "http://skiros.dev/ontology/bench.owl#"
LAB = "http://skiros.dev/scenes/kitting_lab#"
_S = ns.SKIROS
_KIT = "http://skiros.dev/ontology/kitting.owl#"


# -- skills and raw leaves -------------------------------------------------------------------------
class BenchSucceed(Skill):
    """Succeeds on its first tick."""

    description = BENCH + "Succeed"

    def tick(self) -> Outcome:
        return self.success()


class BenchSucceedWithParams(Skill):
    """Succeeds on its first tick; takes a tag and a part."""

    description = BENCH + "SucceedWithParams"

    def tick(self) -> Outcome:
        return self.success()


class BenchRun(Skill):
    """Runs for ever."""

    description = BENCH + "Run"

    def tick(self) -> Outcome:
        return self.running()


class BenchChecked(Skill):
    """Runs for ever; its description carries the hold-conditions under test."""

    description = BENCH + "Checked"

    def tick(self) -> Outcome:
        return self.running()


class RawSucceed(py_trees.behaviour.Behaviour):
    def update(self) -> PtStatus:
        return PtStatus.SUCCESS


class RawRun(py_trees.behaviour.Behaviour):
    def update(self) -> PtStatus:
        return PtStatus.RUNNING


class RawChecked(py_trees.behaviour.Behaviour):
    """Evaluates hand-written world-model checks on every tick, then runs."""

    def __init__(self, name: str, checks: Sequence[Callable[[], bool]]) -> None:
        super().__init__(name)
        self.checks = list(checks)

    def update(self) -> PtStatus:
        for check in self.checks:
            if not check():
                return PtStatus.FAILURE
        return PtStatus.RUNNING


# -- the conditions: ours and the same check by hand ---------------------------------------------------
PARAMS: dict[str, Any] = {
    "part": LAB + "alternator_1",
    "pallet": LAB + "pallet",
    "gripper": LAB + "gripper",
    "robot": LAB + "robot",
    "arm": LAB + "ur10",
    "nav": LAB + "nav_pallet",
    "box": LAB + "compartment_a",
}
_PARAM_TYPES = {
    "part": _S + "Part",
    "pallet": _S + "Container",
    "gripper": _S + "Gripper",
    "robot": _S + "Robot",
    "arm": _S + "Arm",
    "nav": _S + "NavigationLocation",
    "box": _S + "Container",
}


def conditions(wm: WorldModel) -> list[tuple[Condition, Callable[[], bool]]]:
    """Twenty hold-conditions that are true in the kitting lab, each with its hand-written twin."""
    p = PARAMS
    part, pallet, gripper, robot, arm, nav, box = (p[k] for k in PARAMS)
    contain, has_a, at = _S + "contain", _S + "hasA", _S + "at"
    mass, size_x, size_z, model = _S + "mass", _S + "sizeX", _S + "sizeZ", _S + "modelUri"

    def number(e: str, prop: str) -> float:
        value = wm.property(e, prop)
        return float(value) if isinstance(value, (int, float)) else math.nan

    pairs: list[tuple[Condition, Callable[[], bool]]] = [
        (RelationCondition("pallet", contain, "part"), lambda: wm.holds(pallet, contain, part)),
        (TypeCondition("part", _S + "Part"), lambda: wm.exists(part) and wm.is_a(part, _S + "Part")),
        (PropertyCondition("part", mass, ">", (1.0,)), lambda: number(part, mass) > 1.0),
        (HasPropertyCondition("part", size_x), lambda: wm.property(part, size_x) is not None),
        (
            RelationCondition("gripper", contain, object_class=_S + "Part", holds=False),
            lambda: not any(wm.is_a(o, _S + "Part") for o in wm.related(gripper, contain)),
        ),
        (RelationCondition("robot", at, "nav"), lambda: wm.holds(robot, at, nav)),
        (TypeCondition("pallet", _S + "Container"), lambda: wm.exists(pallet) and wm.is_a(pallet, _S + "Container")),
        (PropertyCondition("part", mass, "<=", (5.0,)), lambda: number(part, mass) <= 5.0),
        (PropertyCondition("pallet", size_x, ">=", (1.0,)), lambda: number(pallet, size_x) >= 1.0),
        (ParameterSpecifiedCondition("part"), lambda: part is not None),
        (RelationCondition("robot", has_a, "arm"), lambda: wm.holds(robot, has_a, arm)),
        (TypeCondition("gripper", _S + "Gripper"), lambda: wm.exists(gripper) and wm.is_a(gripper, _S + "Gripper")),
        (Not(RelationCondition("box", contain, "part")), lambda: not wm.holds(box, contain, part)),
        (PropertyCondition("part", size_z, "<", (0.5,)), lambda: number(part, size_z) < 0.5),
        (HasPropertyCondition("pallet", mass), lambda: wm.property(pallet, mass) is not None),
        (RelationCondition("arm", has_a, "gripper"), lambda: wm.holds(arm, has_a, gripper)),
        (TypeCondition("robot", _S + "Robot"), lambda: wm.exists(robot) and wm.is_a(robot, _S + "Robot")),
        (
            PropertyCondition("arm", model, "in", ("ur10.urdf", "ur5.urdf")),
            lambda: wm.property(arm, model) in ("ur10.urdf", "ur5.urdf"),
        ),
        (
            AnyOf((TypeCondition("part", _KIT + "Alternator"), TypeCondition("part", _KIT + "Compressor"))),
            lambda: wm.is_a(part, _KIT + "Alternator") or wm.is_a(part, _KIT + "Compressor"),
        ),
        (
            AllOf((HasPropertyCondition("gripper", size_x), PropertyCondition("gripper", size_x, "<", (0.5,)))),
            lambda: wm.property(gripper, size_x) is not None and number(gripper, size_x) < 0.5,
        ),
    ]
    return pairs


# -- trees -------------------------------------------------------------------------------------------
class Bench:
    """The kitting lab world, the bench skills and a builder for their trees."""

    def __init__(self) -> None:
        self.wm = WorldModel.from_scene(str(core_ontology_dir() / "scenes" / "kitting_lab.ttl"))
        self.pairs = conditions(self.wm)
        self.entries: dict[str, SkillEntry] = {
            BENCH + "Succeed": SkillEntry(BenchSucceed, SkillDescription(BENCH + "Succeed", "succeed")),
            BENCH + "Run": SkillEntry(BenchRun, SkillDescription(BENCH + "Run", "run")),
        }
        specs = {
            "tag": ParameterSpec("tag", ns.XSD + "string", ParameterUsage.REQUIRED),
            "part": ParameterSpec("part", _S + "Part", ParameterUsage.REQUIRED),
        }
        with_params = SkillDescription(BENCH + "SucceedWithParams", "succeed with parameters", parameters=specs)
        self.entries[with_params.iri] = SkillEntry(BenchSucceedWithParams, with_params)
        self.ctx = SkillContext(self.wm, SimClock())
        self.builder = TreeBuilder(self.entries.get, self.ctx)

    def checked(self, k: int) -> str:
        """The name of a skill with the first ``k`` hold-conditions (registered on first use)."""
        iri = f"{BENCH}Checked{k}"
        if iri not in self.entries:
            specs = {n: ParameterSpec(n, t, ParameterUsage.REQUIRED) for n, t in _PARAM_TYPES.items()}
            holds = tuple(c for c, _ in self.pairs[:k])
            desc = SkillDescription(iri, f"checked {k}", parameters=specs, holdconditions=holds)
            self.entries[iri] = SkillEntry(BenchChecked, desc)
        return iri

    def build(self, node: Any) -> py_trees.behaviour.Behaviour:
        return self.builder.build(node, Scope())

    def flat(self, n: int, params: bool = False) -> tuple[py_trees.behaviour.Behaviour, py_trees.behaviour.Behaviour]:
        leaf = skill(BENCH + "SucceedWithParams", tag="t", part=PARAMS["part"]) if params else skill(BENCH + "Succeed")
        ours = self.build(sequence(*[leaf] * (n - 1), skill(BENCH + "Run"), memory=False))
        raw = py_trees.composites.Sequence(
            "raw", memory=False, children=[*(RawSucceed(f"s{i}") for i in range(n - 1)), RawRun("run")]
        )
        return ours, raw

    def parallel(self, n: int) -> tuple[py_trees.behaviour.Behaviour, py_trees.behaviour.Behaviour]:
        ours = self.build(parallel(*[skill(BENCH + "Run")] * n, policy="all"))
        raw = py_trees.composites.Parallel(
            "raw", policy=ParallelPolicy.SuccessOnAll(synchronise=True), children=[RawRun(f"r{i}") for i in range(n)]
        )
        return ours, raw

    def skill_with(self, k: int) -> tuple[py_trees.behaviour.Behaviour, py_trees.behaviour.Behaviour]:
        ours = self.build(skill(self.checked(k), **PARAMS))
        raw = RawChecked("raw", [check for _, check in self.pairs[:k]])
        return ours, raw


def _ensure_running(name: str, *roots: py_trees.behaviour.Behaviour) -> None:
    """The measured trees must keep running (a failing condition would measure nothing)."""
    for root in roots:
        root.tick_once()
        if root.status != PtStatus.RUNNING:
            raise RuntimeError(f"bench tree {name} did not keep running ({root.status}): {root.feedback_message}")


# -- timing ------------------------------------------------------------------------------------------
def time_pair(ours: py_trees.behaviour.Behaviour, raw: py_trees.behaviour.Behaviour, samples: int) -> tuple[Stat, Stat]:
    """Microseconds per ``tick_once`` of both trees, timed in alternating samples."""
    ticks = (ours.tick_once, raw.tick_once)
    batches = [batch_size(t, limit=_BATCH_LIMIT) for t in ticks]
    gc.collect()
    per_tick: list[list[float]] = [[], []]
    for _ in range(samples):
        for i, (tick, batch) in enumerate(zip(ticks, batches, strict=True)):
            per_tick[i].append(time_batch(tick, batch) * 1e6)
    o, r = (Stat.of(v, batch=b) for v, b in zip(per_tick, batches, strict=True))
    return o, r


# -- the run -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Row:
    metric: str
    raw_metric: str
    what: str
    ours: Stat
    raw: Stat

    @property
    def ratio(self) -> float:
        return self.ours.median / self.raw.median


def _table(rows: list[Row], hz_name: str, hz: float) -> Table:
    t = table(
        "skiros bench bt — µs per tick (median), compute (wall) time",
        ["shape", "ours", "ours p90", "samples", "raw py_trees", "raw p90", "ratio", ("goal", "left")],
        caption=(
            f"p90 = 90th percentile of the samples; samples = count × ticks per sample; ratio = ours / raw py_trees; "
            f"goal: ratio ≤ {GOAL_OVERHEAD:g}. {hz_name} = ticks per second of the flat shape with "
            f"{hz_name.split('_')[1]} nodes; goal ≥ {GOAL_HZ:g} Hz."
        ),
    )
    for row in rows:
        t.add_row(
            f"{row.metric}\n[dim]{row.what}[/dim]",
            f"{row.ours.median:,.1f}",
            f"{row.ours.p90:,.1f}",
            f"{row.ours.n}×{row.ours.batch}",
            f"{row.raw.median:,.1f}",
            f"{row.raw.p90:,.1f}",
            f"×{row.ratio:.2f}",
            f"≤ ×{GOAL_OVERHEAD:g} {verdict(row.ratio <= GOAL_OVERHEAD)}",
        )
    t.add_row(hz_name, f"{hz:,.0f} Hz", "", "", "", "", "", f"≥ {GOAL_HZ:g} Hz {verdict(hz >= GOAL_HZ)}")
    return t


def run_bt_bench(
    sizes: Sequence[int] = SIZES,
    condition_counts: Sequence[int] = CONDITION_COUNTS,
    *,
    repeats: int = 60,
    hz_nodes: int = HZ_NODES,
    parallel_size: int | None = PARALLEL_SIZE,
    params_size: int | None = PARAMS_SIZE,
    json_out: Path | None = None,
    console: Console | None = None,
) -> dict[str, float]:
    """Run the benchmark, print its table and goals, and return (and, with ``json_out``, write
    as ``{"metrics": ...}``) the metrics: µs per tick (median, ``_p90``), ratios, and ticks
    per second of an ``hz_nodes``-node tree."""
    if repeats < 1:
        raise BenchError(f"--repeats must be at least 1, got {repeats}")
    if any(n < 2 for n in (*sizes, hz_nodes - 1)):
        raise BenchError(f"trees need at least 2 leaves, got sizes {', '.join(map(str, sizes))}")
    if any(k < 1 or k > CONDITIONS for k in condition_counts):
        raise BenchError(
            f"condition counts must be between 1 and {CONDITIONS}, got {', '.join(map(str, condition_counts))}"
        )
    bench = Bench()
    try:
        return _run(bench, sizes, condition_counts, repeats, hz_nodes, parallel_size, params_size, json_out, console)
    finally:
        bench.wm.close()


def _run(
    bench: Bench,
    sizes: Sequence[int],
    condition_counts: Sequence[int],
    repeats: int,
    hz_nodes: int,
    parallel_size: int | None,
    params_size: int | None,
    json_out: Path | None,
    console: Console | None,
) -> dict[str, float]:
    console = console or bench_console(min_width=140)
    start = time.perf_counter()
    rows: list[Row] = []

    def measure(metric: str, raw_metric: str, what: str, trees: tuple[Any, Any]) -> Row:
        _ensure_running(metric, *trees)
        ours, raw = time_pair(trees[0], trees[1], repeats)
        row = Row(metric, raw_metric, what, ours, raw)
        rows.append(row)
        console.print(f"[dim]{time.perf_counter() - start:6.1f} s[/dim]  {metric}: ×{row.ratio:.2f}")
        return row

    for n in sizes:
        what = f"sequence (no memory) of {n}: {n - 1} succeed, 1 runs"
        measure(f"tick_{n}_us", f"raw_pytrees_tick_{n}_us", what, bench.flat(n))
    if params_size:
        what = f"the same, {params_size} skills with 2 given parameters"
        measure(
            f"tick_params_{params_size}_us",
            f"raw_pytrees_params_{params_size}_us",
            what,
            bench.flat(params_size, params=True),
        )
    if parallel_size:
        what = f"parallel of {parallel_size} running skills"
        measure(
            f"tick_parallel_{parallel_size}_us",
            f"raw_pytrees_parallel_{parallel_size}_us",
            what,
            bench.parallel(parallel_size),
        )
    for k in condition_counts:
        what = f"1 running skill, {k} hold-conditions (raw: the same checks by hand)"
        measure(f"tick_skill{k}_us", f"raw_pytrees_skill{k}_us", what, bench.skill_with(k))
    hz_row = next((r for r in rows if r.metric == f"tick_{hz_nodes - 1}_us"), None)
    if hz_row is None:
        hz_row = measure(f"tick_{hz_nodes - 1}_us", f"raw_pytrees_tick_{hz_nodes - 1}_us", "", bench.flat(hz_nodes - 1))
        rows.pop()
    hz_name, hz = f"hz_{hz_nodes}", 1e6 / hz_row.ours.median

    metrics: dict[str, float] = {}
    for row in rows:
        metrics[row.metric] = row.ours.median
        metrics[f"{row.metric}_p90"] = row.ours.p90
        metrics[row.raw_metric] = row.raw.median
        metrics[f"{row.raw_metric}_p90"] = row.raw.p90
        suffix = row.metric.removeprefix("tick_").removesuffix("_us")
        metrics[f"overhead_{suffix}"] = row.ratio
    metrics[hz_name] = hz

    console.print(_table(rows, hz_name, hz))
    worst = max(rows, key=lambda r: r.ratio)
    console.print(
        f"goal overhead ≤ ×{GOAL_OVERHEAD:g} raw py_trees: {verdict(worst.ratio <= GOAL_OVERHEAD)} "
        f"(worst ×{worst.ratio:.2f}, {worst.metric})"
        + (f"; overhead_100 = ×{metrics['overhead_100']:.2f}" if "overhead_100" in metrics else "")
    )
    console.print(f"goal {hz_nodes}-node tree ≥ {GOAL_HZ:g} Hz: {verdict(hz >= GOAL_HZ)} ({hz:,.0f} Hz)")
    console.print(
        f"compute (wall) time on this machine: {time.perf_counter() - start:.1f} s — " + machine_summary("py_trees")
    )
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics
