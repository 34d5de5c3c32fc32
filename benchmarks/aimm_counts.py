"""Table II of seed 003 counted from a mission log, the way the paper counts (:func:`~benchmarks.aimm_counts.count`, one replay).

- **1. central WM vs distributed states** (:class:`~benchmarks.aimm_counts.Couplings`): the data couplings with the world
  model — an edge component → WM for a component that tells, WM → component for one that asks
  — against those without it: an edge A → B when B asked about an element whose last change A
  told, or told something in a frame (a pose seen from a camera, a re-parenting that keeps the
  world pose) whose chain A told (B would have had to get it from A). The paper's random removal (:func:`~benchmarks.aimm_counts.removal_study`),
  its bounds and the fitted growth (linear with, quadratic without).
- **2. single vs multiple WMs** (:attr:`~benchmarks.aimm_counts.Counts.sync_calls`): with five world models, one per
  interface, every tell must be sent on to the other four.
- **3. tree vs list** (:class:`~benchmarks.aimm_counts.TreeCounts`): at every pose update and re-parenting, the nodes a
  list of global poses would rewrite — the moved node and everything below it — where the tree
  rewrites one transform.
- **4. scene vs no scene** (:class:`~benchmarks.aimm_counts.SceneCounts`): at every motion-planner query, the nodes
  under the current scene against the whole state.
"""

from __future__ import annotations

import random
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from missions.aimm.replay import MOVES, REPARENTS, replay
from skiros.world.interfaces import Call
from skiros.world.world_model import WorldModel

#: the paper's Table II and the counts beside it (seed 003 §VI)
PAPER = {
    "coupling": 2.60,
    "sync": 4.05,
    "tree": 22.05,
    "scene": 2.97,
    "components": 12,
    "c_with": 15,
    "c_without": 39,
    "direct_writes": 396,
    "sync_calls": 1604,
    "pose_updates": 23,
    "reparents": 182,
    "planner_queries": 143,
    "scene_nodes": 109.89,
    "state_nodes": 325.90,
    "slope": 1.25,
    "quadratic": 0.27,
}


@dataclass
class Couplings:
    components: list[str]
    with_wm: set[tuple[str, str]]
    without_wm: set[tuple[str, str]]

    @property
    def factor(self) -> float:
        return len(self.without_wm) / len(self.with_wm)


@dataclass
class TreeCounts:
    pose_updates: int = 0
    reparents: int = 0
    #: nodes a list rewrites per move: the moved node and its descendants
    nodes: list[int] = field(default_factory=list)

    @property
    def factor(self) -> float:
        return float(np.mean(self.nodes)) if self.nodes else float("nan")


@dataclass
class SceneCounts:
    scene_nodes: list[int] = field(default_factory=list)
    state_nodes: list[int] = field(default_factory=list)

    @property
    def factor(self) -> float:
        return float(np.mean(self.state_nodes) / np.mean(self.scene_nodes)) if self.scene_nodes else float("nan")


@dataclass
class Counts:
    couplings: Couplings
    tree: TreeCounts
    scene: SceneCounts
    direct_writes: int
    sync_calls: int
    calls: int
    state_nodes_mean: float
    state_nodes_final: int

    @property
    def sync_factor(self) -> float:
        return self.sync_calls / self.direct_writes


def _read_set(wm: WorldModel, call: Call) -> set[str]:
    """What an ask read: the elements it named or returned and every transform above them
    (a pose resolves through the tree); a subtree for the physical asks."""
    found: set[str] = set()
    for e in call.elements:
        if not wm.exists(e):
            continue
        found.add(e)
        found.update(wm.ancestors(e))
        if call.operation == "mass_properties":
            found.update(wm.descendants(e))
    return found


def _tell_read_set(wm: WorldModel, call: Call) -> set[str]:
    """What a tell read to be resolved: a pose told in another frame than the node's parent reads
    that frame's chain and the node's parent's; a re-parenting that keeps the world pose reads the
    node's chain and the new parent's. Without the world model the teller would get those poses
    from whoever told them."""
    a, key = call.args, (call.interface, call.operation)
    chains: list[str] = []
    if key in (("generic", "set_pose"), ("perception", "tell_body_pose")) and a.get("frame"):
        parent = wm.parent_of(a["node"]) if wm.exists(a["node"]) else None
        chains = [a["frame"], *([parent] if parent is not None else [])]
    elif key in REPARENTS:
        chains = [a["node"], a["parent"]]
    found: set[str] = set()
    for e in chains:
        if wm.exists(e):
            found.add(e)
            found.update(wm.ancestors(e))
    return found


def count(calls: Iterable[Call], *, world_models: int = 5, planner: str = "motion_planner") -> Counts:
    """Every count of Table II from one replay of the log."""
    calls = list(calls)
    writer: dict[str, str] = {}
    with_wm: set[tuple[str, str]] = set()
    without: set[tuple[str, str]] = set()
    tree, scene = TreeCounts(), SceneCounts()
    sizes: list[int] = []
    tells = 0

    def before(call: Call, wm: WorldModel) -> None:
        nonlocal tells
        caller = call.caller
        if call.kind == "tell":
            with_wm.add((caller, "WM"))
            tells += 1
            for e in _tell_read_set(wm, call):
                source = writer.get(e)
                if source is not None and source != caller:
                    without.add((source, caller))
            for e in call.elements:  # what it changes is its own from now on (the asks come after)
                writer[e] = caller
            key = (call.interface, call.operation)
            if key in MOVES:
                node = call.args["node"]
                tree.nodes.append(1 + len(wm.descendants(node)))
                if key in REPARENTS:
                    tree.reparents += 1
                else:
                    tree.pose_updates += 1
        else:
            with_wm.add(("WM", caller))
            for e in _read_set(wm, call):
                source = writer.get(e)
                if source is not None and source != caller:
                    without.add((source, caller))
            if caller == planner and call.operation == "collision_world":
                scene_root = call.args.get("scene")
                scene.scene_nodes.append(1 + len(wm.descendants(scene_root)) if scene_root else len(wm))
                scene.state_nodes.append(len(wm))
        sizes.append(len(wm))

    wm = replay(calls, before)
    components = sorted({c.caller for c in calls})
    return Counts(
        Couplings(components, with_wm, set(without)),
        tree,
        scene,
        tells,
        tells * (world_models - 1),
        len(calls),
        float(np.mean(sizes)) if sizes else 0.0,
        len(wm),
    )


@dataclass(frozen=True)
class Removal:
    """The random-removal study: per number of components n, the mean couplings with and without the WM."""

    n: list[int]
    with_wm: list[float]
    without_wm: list[float]
    slope: float
    quadratic: float
    break_even: int | None


def _wm_edges(component: str, edges: set[tuple[str, str]]) -> int:
    return sum(1 for a, b in edges if component in (a, b))


def removal_study(couplings: Couplings, *, samples: int = 200, seed: int = 0) -> Removal:
    """Remove n_r random components (1 … n-2), 200 samples each, keeping none isolated (a sample
    that isolates one is drawn again, at most 100 times, then the isolated are dropped); fit c = s·n
    with the WM and c = a·n² without (least squares through the origin)."""
    rng = random.Random(seed)
    comps = couplings.components
    n_all = len(comps)
    ns, with_means, without_means = [], [], []
    for removed in range(0, n_all - 1):
        w_samples, wo_samples = [], []
        for _ in range(samples if removed else 1):
            for _attempt in range(100):
                kept = set(rng.sample(comps, n_all - removed))
                edges = {(a, b) for a, b in couplings.without_wm if a in kept and b in kept}
                isolated = {c for c in kept if not any(c in e for e in edges)}
                if not isolated:
                    break
            kept -= isolated
            edges = {(a, b) for a, b in couplings.without_wm if a in kept and b in kept}
            w_samples.append(sum(_wm_edges(c, couplings.with_wm) for c in kept))
            wo_samples.append(len(edges))
        ns.append(n_all - removed)
        with_means.append(float(np.mean(w_samples)))
        without_means.append(float(np.mean(wo_samples)))
    x = np.array(ns, dtype=float)
    slope = float(np.dot(x, with_means) / np.dot(x, x))
    quadratic = float(np.dot(x**2, without_means) / np.dot(x**2, x**2))
    break_even = next((n for n, w, wo in sorted(zip(ns, with_means, without_means, strict=True)) if wo > w), None)
    return Removal(ns, with_means, without_means, slope, quadratic, break_even)
