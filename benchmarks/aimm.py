"""``skiros bench aimm``: seed 003's Table II from the logged mission, counted and measured.

The mission (:mod:`missions.aimm.mission`) runs once against a world-model server with its five
interfaces served over Zenoh, the server and every component in a process of its own (:mod:`missions.aimm.processes`;
``--mode served``: in this process, each on its own session; ``--mode local``: no network); the
server logs every tell and ask with its caller. From that log:

- **counted** as the paper counts (:mod:`benchmarks.aimm_counts`): couplings with and without
  the world model and the random-removal study, the synchronization calls five world models
  would need, the nodes a global-pose list rewrites per move, the nodes under the scene at each
  motion-planner query;
- **measured**:
  2. five world-model servers that synchronize over Zenoh replay the log's tells (each tell to
     the server of its interface, then as the same call to the other four) against one server
     replaying it once: messages and wall time;
  3. a list of global poses (:class:`~benchmarks.aimm.GlobalPoseList`) against a tree of local transforms
     (:class:`~benchmarks.aimm.LocalPoseTree`), both plain dictionaries of :class:`~skiros.world.Pose`, replaying
     the log's moves: wall time per move (and the world model's own time per move beside it);
  4. at every motion-planner query of the replay: the collision world built from the scene and
     from the whole state (the physical interface), a coal collision checker of the UR10 set up
     with it, and validity checks of random configurations (what a sampling planner spends its
     time on);
- ``aimm_bad_writes`` / ``aimm_inconsistent``: 1000 generated bad tells (wrong parent types,
  cycles, second parents, NaN and other broken poses) against the server; a bad tell that is not
  refused, or that leaves the state changed or inconsistent (a full sanity check of every
  element), counts as inconsistent.

Wall times are medians of this machine's ``perf_counter``, noisy on a shared machine.
"""

from __future__ import annotations

import math
import random
import time
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.aimm_counts import PAPER, Counts, Removal, count, removal_study
from benchmarks.common import (
    BenchError,
    Stat,
    bench_console,
    format_seconds,
    machine_summary,
    progress_printer,
    table,
    verdict,
    write_metrics,
)
from missions.aimm.mission import CAMERAS, MissionResult, empty_world, run_mission, run_served_mission
from missions.aimm.processes import run_process_mission
from missions.aimm.replay import MOVES, REPARENTS, apply_tell, as_interface_call, replay
from skiros.remote.errors import RemoteError
from skiros.remote.in_process import served_in_process
from skiros.remote.interface_services import CLIENTS, GenericClient, InterfaceClient, InterfaceServices, to_json
from skiros.remote.replica import fingerprint
from skiros.world.errors import WorldModelError
from skiros.world.interfaces import Call
from skiros.world.interfaces.generic import pose_from_json
from skiros.world.interfaces.physical import PhysicalInterface, collision_objects
from skiros.world.pose import Pose
from skiros.world.sanity import check_elements
from skiros.world.world_model import WorldModel

ARM, ROVER = ":ur10", ":rover"
#: how the mission runs: ``--mode`` -> what the progress line says
MODES = {
    "processes": "the world model and every component in a process of its own, over Zenoh",
    "served": "components in this process, each on its own Zenoh session",
    "local": "in one process, no network",
}
INTERFACE_NAMES = ("generic", "file", "physical", "perception", "decision")


# -- 3. tree vs list --------------------------------------------------------------------------
class LocalPoseTree:
    """The tree: each node's transform to its parent. A move rewrites one transform; a
    re-parenting keeping the world pose re-expresses it in the new parent."""

    def __init__(self, wm: WorldModel) -> None:
        self.local = {e: wm.local_pose(e) for e in wm.elements() if wm.is_spatial(e)}
        self.parent = {e: wm.parent_of(e) for e in self.local}

    def world(self, e: str) -> Pose:
        pose = self.local[e]
        node = self.parent[e]
        while node is not None:
            pose = self.local[node] * pose
            node = self.parent[node]
        return pose

    def add(self, e: str, parent: str | None, local: Pose) -> None:
        self.local[e], self.parent[e] = local, parent

    def set_pose(self, e: str, local: Pose) -> None:
        self.local[e] = local

    def reparent(self, e: str, parent: str) -> None:
        self.local[e] = self.world(parent).inverse() * self.world(e)
        self.parent[e] = parent


class GlobalPoseList:
    """The list: each object's pose in the world, and which objects rest on which (so that a
    move knows what moves with it). A move rewrites the global pose of the node and of every
    object below it; a re-parenting keeps every pose and only changes the bookkeeping."""

    def __init__(self, wm: WorldModel) -> None:
        self.poses = {e: wm.pose_of(e) for e in wm.elements() if wm.is_spatial(e)}
        self.parent = {e: wm.parent_of(e) for e in self.poses}
        self.children: dict[str, list[str]] = {e: [] for e in self.poses}
        for e, p in self.parent.items():
            if p is not None:
                self.children[p].append(e)

    def add(self, e: str, parent: str | None, local: Pose) -> None:
        self.poses[e] = local if parent is None else self.poses[parent] * local
        self.parent[e] = parent
        self.children[e] = []
        if parent is not None:
            self.children[parent].append(e)

    def set_pose(self, e: str, local: Pose) -> None:
        parent = self.parent[e]
        new = local if parent is None else self.poses[parent] * local
        delta = new * self.poses[e].inverse()
        self.poses[e] = new
        stack = list(self.children[e])
        poses, children = self.poses, self.children
        while stack:
            d = stack.pop()
            poses[d] = delta * poses[d]
            stack.extend(children[d])

    def reparent(self, e: str, parent: str) -> None:
        self.children[self.parent[e]].remove(e)  # type: ignore[index]
        self.parent[e] = parent
        self.children[parent].append(e)


@dataclass
class TreeTiming:
    tree: Stat
    list: Stat
    wm: Stat
    moves: int

    @property
    def speedup(self) -> float:
        return self.list.median / self.tree.median


def _sync_backend(backend: LocalPoseTree | GlobalPoseList, wm: WorldModel) -> None:
    """Add what the world has and the backend has not (nodes a file or add tell brought)."""
    known = backend.parent
    for e in wm.elements():
        if e not in known and wm.is_spatial(e):
            chain = [e]
            while (
                chain[-1] not in known and wm.parent_of(chain[-1]) is not None and wm.parent_of(chain[-1]) not in known
            ):
                chain.append(wm.parent_of(chain[-1]))  # type: ignore[arg-type]
            for node in reversed(chain):
                if node not in known:
                    backend.add(node, wm.parent_of(node), wm.local_pose(node))


def time_tree_vs_list(calls: list[Call]) -> TreeTiming:
    """Replay the log; time each move on the tree, the list and the world model (median of the
    per-move times over the mission; each move timed on its own)."""
    wm = empty_world()
    tree: LocalPoseTree | None = None
    listed: GlobalPoseList | None = None
    t_tree, t_list, t_wm = [], [], []
    perf = time.perf_counter
    for call in calls:
        if call.kind != "tell":
            continue
        key = (call.interface, call.operation)
        if key not in MOVES or tree is None or listed is None:
            apply_tell(wm, call)
            if tree is None:
                tree, listed = LocalPoseTree(wm), GlobalPoseList(wm)
            else:
                _sync_backend(tree, wm)
                _sync_backend(listed, wm)  # type: ignore[arg-type]
            continue
        node = wm.iri(call.args["node"])
        t0 = perf()
        apply_tell(wm, call)
        t_wm.append(perf() - t0)
        if key in REPARENTS:
            parent = wm.iri(call.args["parent"])
            t0 = perf()
            tree.reparent(node, parent)
            t_tree.append(perf() - t0)
            t0 = perf()
            listed.reparent(node, parent)
            t_list.append(perf() - t0)
        else:
            local = pose_from_json(call.args["pose"], "pose")
            t0 = perf()
            tree.set_pose(node, local)
            t_tree.append(perf() - t0)
            t0 = perf()
            listed.set_pose(node, local)
            t_list.append(perf() - t0)
    if tree is None or listed is None:
        raise BenchError("the log has no tells to replay")
    for e in list(listed.poses)[:50]:  # both backends agree with the world model at the end
        if wm.exists(e) and wm.pose_of(e).distance_to(listed.poses[e])[0] > 1e-6:
            raise BenchError(f"the list backend lost track of {wm.ns.compact(e)}")
    return TreeTiming(Stat.of(t_tree), Stat.of(t_list), Stat.of(t_wm), len(t_tree))


# -- 4. scene vs no scene ---------------------------------------------------------------------
@dataclass
class SceneTiming:
    """At the motion-planner queries, for the scene and for the whole state: the world model's
    work for the planner's ask of the collision world (``query_*``: the physical interface's
    search and its reply encoded, as the server runs it), the same ask over Zenoh from another
    session (``served_*``: plus the round trip), and the planner's use of it (``plan_*``: the
    objects built in-process, a coal checker of the UR10 set with them, validity checks)."""

    query_scene: Stat
    query_state: Stat
    served_scene: Stat
    served_state: Stat
    plan_scene: Stat
    plan_state: Stat
    objects_scene: float
    objects_state: float

    @property
    def speedup(self) -> float:
        """What the factor counts, in time: the world model's search for the planner's query."""
        return self.query_state.median / self.query_scene.median

    @property
    def served_speedup(self) -> float:
        return self.served_state.median / self.served_scene.median

    @property
    def plan_speedup(self) -> float:
        return self.plan_state.median / self.plan_scene.median


def time_scene_vs_state(calls: list[Call], *, checks: int = 100, seed: int = 0, repeats: int = 3) -> SceneTiming:
    """At each motion-planner query of the replay (the replayed world served over Zenoh with its
    interfaces), for the scene and for the whole state alternately (in the arm's frame, the rover
    left out), ``repeats`` times each, the fastest kept (the machine's other load only ever adds):
    the physical interface's collision-world ask as the server answers it, the same ask over
    Zenoh, and the planner's setup with the objects — a coal checker of the UR10 and ``checks``
    validity checks of random configurations, whose cost hardly depends on far obstacles (the
    broad phase prunes them)."""
    from primitives.motion.collision import CollisionChecker, obstacles_from_collision_objects
    from primitives.motion.kinematics import ur10_model

    robot = ur10_model()
    checker = CollisionChecker(robot)
    rng = np.random.default_rng(seed)
    configurations = [robot.random_configuration(rng) for _ in range(checks)]
    samples: dict[str, list[float]] = {f"{k}{t}": [] for k in "qvp" for t in "sw"}
    n_scene: list[int] = []
    n_state: list[int] = []
    perf = time.perf_counter
    wm = empty_world()
    local = PhysicalInterface(wm, caller="motion_planner")

    def measure(served: Any, scene: str | None) -> tuple[float, float, float, int]:
        t0 = perf()
        to_json(local.collision_world(scene=scene, frame=ARM, exclude=[ROVER]))
        t1 = perf()
        served.collision_world(scene=scene, frame=ARM, exclude=[ROVER])
        t2 = perf()
        objects, _ = collision_objects(wm, scene=scene, frame=ARM, exclude=[ROVER])
        checker.set_obstacles(obstacles_from_collision_objects(objects))
        for q in configurations:
            checker.collision_free(q)
        t3 = perf()
        return t1 - t0, t2 - t1, t3 - t2, len(objects)

    with served_in_process(wm, "aimm_scene", services=[InterfaceServices()]) as (_server, url):
        served = CLIENTS["physical"](url, "motion_planner")

        def before(call: Call, _wm: WorldModel) -> None:
            if call.kind == "ask" and call.caller == "motion_planner" and call.operation == "collision_world":
                runs: dict[str, list[tuple[float, float, float, int]]] = {"s": [], "w": []}
                for _ in range(repeats):
                    runs["s"].append(measure(served, call.args.get("scene")))
                    runs["w"].append(measure(served, None))
                for tag, rows in runs.items():
                    for k, kind in enumerate("qvp"):
                        samples[kind + tag].append(min(r[k] for r in rows))
                n_scene.append(runs["s"][0][3])
                n_state.append(runs["w"][0][3])

        try:
            replay(calls, before, wm=wm)
        finally:
            served.close()
    if not n_scene:
        raise BenchError("the log has no motion-planner query")
    q = {k: Stat.of(v) for k, v in samples.items()}
    return SceneTiming(
        q["qs"], q["qw"], q["vs"], q["vw"], q["ps"], q["pw"], float(np.mean(n_scene)), float(np.mean(n_state))
    )


# -- 2. single vs multiple world models -----------------------------------------------------
@dataclass
class SyncTiming:
    """One world model against five synchronizing, over ``repeats`` alternating runs after a warm-up:
    per run the single server's replay time, the five's, and within the five's the time of the
    direct writes (each tell to its interface's server) and of the synchronization calls (the same
    tell to the other four)."""

    messages_single: int
    messages_multi: int
    single: Stat
    multi: Stat
    direct: Stat
    sync: Stat
    #: per run, the synchronization calls' time over the direct writes'
    ratios: Stat
    consistent: bool

    @property
    def seconds_single(self) -> float:
        return self.single.median

    @property
    def seconds_multi(self) -> float:
        return self.multi.median

    @property
    def wall_ratio(self) -> float:
        """Five synchronizing against one, end to end."""
        return self.multi.median / self.single.median

    @property
    def sync_factor(self) -> float:
        """What the paper's factor counts, in time: the synchronization calls against the direct
        writes, both of the same five-server runs (each tell's direct write and its four
        synchronizations follow one another, so the machine's load weighs on both alike; a direct
        write is the single server's write, the same call on the same state)."""
        return self.ratios.median


def time_sync(calls: list[Call], world_models: int = 5, *, repeats: int = 3) -> SyncTiming:
    """One served world replaying the tells, against ``world_models`` served worlds on one Zenoh
    network where each tell goes to the world model of its interface and is then synchronized to
    the others as the same call (messages counted at the senders; every message timed). A warm-up
    replay first (imports, caches), then ``repeats`` runs of each, alternating, so that the
    machine's load drifts over both alike."""
    tells = [(call.interface, *as_interface_call(call)) for call in calls if call.kind == "tell"]
    perf = time.perf_counter

    def run(servers: int) -> tuple[int, float, float, float, list[str]]:
        worlds = [empty_world() for _ in range(servers)]
        messages, direct, synced = 0, 0.0, 0.0
        with ExitStack() as stack:
            urls = []
            for k, wm in enumerate(worlds):
                _server, url = stack.enter_context(served_in_process(wm, f"aimm{k}", services=[InterfaceServices()]))
                urls.append(url)
            clients: list[dict[str, InterfaceClient]] = []
            for url in urls:
                shared = CLIENTS["generic"](url, "replay")
                per = {name: CLIENTS[name](shared.client, "replay") for name in INTERFACE_NAMES}
                stack.callback(shared.close)
                clients.append(per)
            owner = {name: (i % servers) for i, name in enumerate(INTERFACE_NAMES)}
            t0 = perf()
            for source, interface, op, args in tells:
                first = owner.get(source, 0)
                for k in [first, *(k for k in range(servers) if k != first)]:
                    t1 = perf()
                    clients[k][interface].call(op, **args)
                    if k == first:
                        direct += perf() - t1
                    else:
                        synced += perf() - t1
                    messages += 1
            seconds = perf() - t0
            prints = [fingerprint(wm) for wm in worlds]
        return messages, seconds, direct, synced, prints

    run(1)  # warm-up
    singles, multis, directs, syncs, ratios = [], [], [], [], []
    consistent = True
    m1 = m5 = 0
    for _ in range(repeats):
        m1, s1, _d1, _s, p1 = run(1)
        m5, s5, d5, y5, p5 = run(world_models)
        singles.append(s1)
        multis.append(s5)
        directs.append(d5)
        syncs.append(y5)
        ratios.append(y5 / d5)
        consistent = consistent and all(p == p1[0] for p in p5)
    return SyncTiming(
        m1, m5, Stat.of(singles), Stat.of(multis), Stat.of(directs), Stat.of(syncs), Stat.of(ratios), consistent
    )


# -- bad writes -------------------------------------------------------------------------------
@dataclass
class BadWrites:
    sent: int
    refused: int
    inconsistent: int
    kinds: dict[str, int] = field(default_factory=dict)


def _full_check(wm: WorldModel) -> bool:
    """Every sanity check over every element, as if the whole world were one new write."""
    try:
        check_elements(wm, set(wm.elements()), list(wm._index.triples()), [])
    except WorldModelError:
        return False
    return True


def bad_writes(prior_calls: list[Call], count_: int = 1000, seed: int = 0) -> BadWrites:
    """``count_`` generated bad tells against a served world (the mission's state after its
    first tells): each must be refused and leave the state as it was."""
    from skiros.remote.client import WorldClient
    from skiros.remote.payloads import pack_triples
    from skiros.world import namespaces as ns

    wm = empty_world()
    for call in prior_calls:
        apply_tell(wm, call)
    rng = random.Random(seed)
    grasps, storages = wm.instances_of("skiros:Grasp"), wm.instances_of("skiros:Storage")
    approaches, bodies = wm.instances_of("skiros:ManipulatorApproach"), wm.instances_of("aimm:PhysicalBody")
    markers, robots = wm.instances_of("skiros:FiducialMarker"), wm.instances_of("skiros:Robot")
    with_kids = [e for e in wm.elements() if wm.is_spatial(e) and wm.descendants(e) and wm.parent_of(e) is not None]
    spatial = [e for e in wm.elements() if wm.is_spatial(e) and wm.parent_of(e) is not None]
    result = BadWrites(0, 0, 0)
    iri_predicates = frozenset(wm._object_predicates | {ns.RDF_TYPE})
    with served_in_process(wm, "aimm_bad", services=[InterfaceServices()]) as (_server, url):
        client = WorldClient(url, timeout=5.0)
        generic = GenericClient(client, "fuzzer")
        before = fingerprint(wm)
        kinds = ("wrong_parent", "cycle", "second_parent", "bad_pose")
        try:
            for k in range(count_):
                kind = kinds[k % len(kinds)]
                try:
                    if kind == "wrong_parent":
                        child, parent = rng.choice(
                            [
                                (rng.choice(grasps), rng.choice(storages)),
                                (rng.choice(approaches), rng.choice(bodies)),
                                (rng.choice(markers), rng.choice(robots)),
                                (rng.choice(storages), rng.choice(approaches)),
                            ]
                        )
                        if rng.random() < 0.5:
                            generic.reparent(child, parent)
                        else:
                            generic.add_node(wm.type_of(child), parent, id=f":bad_{k}")
                    elif kind == "cycle":
                        node = rng.choice(with_kids)
                        generic.reparent(node, rng.choice(wm.descendants(node)))
                    elif kind == "second_parent":
                        node = rng.choice(spatial)
                        other = rng.choice([e for e in rng.sample(spatial, 5) if e != wm.parent_of(node) and e != node])
                        version = client.ask("version")
                        client.request(
                            client.keys.tell,
                            {
                                "epoch": version["epoch"],
                                "base": version["version"],
                                "added": pack_triples([(other, ns.CONTAIN, node)], iri_predicates),
                                "removed": pack_triples([], iri_predicates),
                                "touched": [node, other],
                                "client": "fuzzer",
                            },
                            what="tell",
                        )
                    else:
                        value = rng.choice([math.nan, math.inf, -math.inf])
                        position = [0.0, 0.0, 0.0]
                        orientation = [0.0, 0.0, 0.0, 1.0]
                        if rng.random() < 0.5:
                            position[rng.randrange(3)] = value
                        elif rng.random() < 0.5:
                            orientation[rng.randrange(4)] = value
                        else:
                            orientation = [0.0, 0.0, 0.0, rng.choice([0.0, 2.0, 0.5])]
                        generic.call(
                            "set_pose",
                            node=rng.choice(spatial),
                            pose={"position": position, "orientation": orientation},
                        )
                    accepted = True
                except (WorldModelError, RemoteError):
                    accepted = False
                result.sent += 1
                result.kinds[kind] = result.kinds.get(kind, 0) + 1
                if not accepted:
                    result.refused += 1
                now = fingerprint(wm)
                if accepted or now != before:
                    result.inconsistent += 1
                    before = now
            if not _full_check(wm):
                result.inconsistent += 1
        finally:
            client.close()
    return result


# -- the command ------------------------------------------------------------------------------
def run_aimm_bench(
    *,
    rounds: int = 1,
    seed: int = 0,
    mode: str = "processes",
    bad: int = 1000,
    checks: int = 100,
    repeats: int = 3,
    log_out: Path | None = None,
    json_out: Path | None = None,
    camera: str = "model",
) -> dict[str, float]:
    console = bench_console(120)
    progress = progress_printer(console)
    if rounds < 1:
        raise BenchError("--rounds must be at least 1")
    if repeats < 1:
        raise BenchError("--repeats must be at least 1")
    if camera not in CAMERAS:
        raise BenchError(f"--camera must be one of {', '.join(CAMERAS)}, not '{camera}'")
    if mode not in MODES:
        raise BenchError(f"--mode must be one of {', '.join(MODES)}, not '{mode}'")
    progress(f"mission ({rounds} round(s), {MODES[mode]})")
    if mode == "processes":
        result, pids = run_process_mission(seed=seed, rounds=rounds, camera=camera)
        progress(
            f"the world model's process and {len(pids) - 1} component processes (pids {min(pids.values())}–{max(pids.values())}) stopped"
        )
    elif mode == "served":
        result = run_served_mission(seed=seed, rounds=rounds, camera=camera)
    else:
        result = run_mission(seed=seed, rounds=rounds, camera=camera)
    calls = list(result.log)
    if log_out is not None:
        result.log.save(log_out)
        progress(f"log written to {log_out}")
    progress(f"{len(calls)} calls by {len({c.caller for c in calls})} components; counting")
    counts = count(calls)
    removal = removal_study(counts.couplings)
    progress("3. tree vs list: replaying the moves")
    tree = time_tree_vs_list(calls)
    progress("4. scene vs whole state at each motion-planner query")
    scene = time_scene_vs_state(calls, checks=checks, seed=seed, repeats=repeats)
    progress("2. one world model against five synchronizing over Zenoh")
    sync = time_sync(calls, repeats=repeats)
    progress(f"{bad} bad tells against the server")
    first_tells = [c for c in calls if c.kind == "tell"][:2]
    bad_result = bad_writes(first_tells, bad, seed)
    metrics = _metrics(counts, removal, tree, scene, sync, bad_result, result)
    _print(console, checks, counts, removal, tree, scene, sync, bad_result, result, metrics)
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics


def _metrics(
    counts: Counts,
    removal: Removal,
    tree: TreeTiming,
    scene: SceneTiming,
    sync: SyncTiming,
    bad: BadWrites,
    result: MissionResult,
) -> dict[str, float]:
    return {
        "aimm_components": float(len(counts.couplings.components)),
        "aimm_calls": float(counts.calls),
        "aimm_state_nodes_mean": counts.state_nodes_mean,
        "aimm_state_nodes_final": float(counts.state_nodes_final),
        "aimm_coupling_with_wm": float(len(counts.couplings.with_wm)),
        "aimm_coupling_without_wm": float(len(counts.couplings.without_wm)),
        "aimm_coupling_factor": counts.couplings.factor,
        "aimm_coupling_slope": removal.slope,
        "aimm_coupling_quadratic": removal.quadratic,
        "aimm_coupling_break_even": float(removal.break_even or 0),
        "aimm_direct_writes": float(counts.direct_writes),
        "aimm_sync_calls": float(counts.sync_calls),
        "aimm_sync_factor": counts.sync_factor,
        "aimm_sync_messages_single": float(sync.messages_single),
        "aimm_sync_messages_multi": float(sync.messages_multi),
        "aimm_sync_wall_single_s": sync.seconds_single,
        "aimm_sync_wall_multi_s": sync.seconds_multi,
        "aimm_sync_wall_ratio": sync.wall_ratio,
        "aimm_sync_direct_s": sync.direct.median,
        "aimm_sync_sync_s": sync.sync.median,
        "aimm_sync_time_factor": sync.sync_factor,
        "aimm_sync_consistent": float(sync.consistent),
        "aimm_pose_updates": float(counts.tree.pose_updates),
        "aimm_reparents": float(counts.tree.reparents),
        "aimm_tree_factor": counts.tree.factor,
        "aimm_tree_move_tree_s": tree.tree.median,
        "aimm_tree_move_list_s": tree.list.median,
        "aimm_tree_move_wm_s": tree.wm.median,
        "aimm_tree_speedup": tree.speedup,
        "aimm_planner_queries": float(len(counts.scene.scene_nodes)),
        "aimm_scene_nodes_mean": float(np.mean(counts.scene.scene_nodes)),
        "aimm_scene_state_nodes_mean": float(np.mean(counts.scene.state_nodes)),
        "aimm_scene_factor": counts.scene.factor,
        "aimm_scene_query_scene_s": scene.query_scene.median,
        "aimm_scene_query_state_s": scene.query_state.median,
        "aimm_scene_served_speedup": scene.served_speedup,
        "aimm_scene_plan_speedup": scene.plan_speedup,
        "aimm_scene_speedup": scene.speedup,
        "aimm_bad_writes": float(bad.sent),
        "aimm_bad_writes_refused": float(bad.refused),
        "aimm_inconsistent": float(bad.inconsistent),
        "aimm_rover_error_m": result.rover_error,
    }


def _print(
    console: Any,
    checks: int,
    counts: Counts,
    removal: Removal,
    tree: TreeTiming,
    scene: SceneTiming,
    sync: SyncTiming,
    bad: BadWrites,
    result: MissionResult,
    metrics: dict[str, float],
) -> None:
    c = counts
    t = table(
        "Table II — improvement factors of AIMM-WM (seed 003), counted as the paper counts and measured",
        ["experiment / feature", "benchmark method", "paper", "ours (counted)", "goal", "measured", "goal"],
    )
    t.add_row(
        "1. central WM",
        "distributed states",
        f"{PAPER['coupling']:.2f}",
        f"{c.couplings.factor:.2f}",
        verdict(c.couplings.factor >= PAPER["coupling"]),
        "—",
        "",
    )
    t.add_row(
        "2. single WM",
        "multiple WMs",
        f"{PAPER['sync']:.2f}",
        f"{c.sync_factor:.2f}",
        verdict(c.sync_factor >= PAPER["sync"]),
        f"{sync.messages_multi / sync.messages_single:.2f}× msgs; sync calls {sync.sync_factor:.2f}× the direct writes' time"
        f" ({sync.wall_ratio:.2f}× end to end)",
        verdict(sync.sync_factor >= c.sync_factor),
    )
    t.add_row(
        "3. tree representation",
        "list representation",
        f"{PAPER['tree']:.2f}",
        f"{c.tree.factor:.2f}",
        verdict(c.tree.factor >= PAPER["tree"]),
        f"{tree.speedup:.2f}× per move",
        verdict(tree.speedup >= c.tree.factor),
    )
    t.add_row(
        "4. scene concept",
        "no scene concept",
        f"{PAPER['scene']:.2f}",
        f"{c.scene.factor:.2f}",
        verdict(c.scene.factor >= PAPER["scene"]),
        f"{scene.speedup:.2f}× the WM's search for the query ({scene.served_speedup:.2f}× with the Zenoh round trip,"
        f" {scene.plan_speedup:.2f}× with {checks} checks)",
        verdict(scene.speedup >= c.scene.factor),
    )
    console.print(t)
    n = table("The counts beside the factors", ["count", "paper", "ours"])
    n.add_row("components talking to the WM", str(PAPER["components"]), str(len(c.couplings.components)))
    n.add_row(
        "couplings with / without the WM",
        f"{PAPER['c_with']} / {PAPER['c_without']}",
        f"{len(c.couplings.with_wm)} / {len(c.couplings.without_wm)}",
    )
    n.add_row(
        "fitted slope (with) / quadratic coefficient (without)",
        f"{PAPER['slope']} / {PAPER['quadratic']}",
        f"{removal.slope:.2f} / {removal.quadratic:.2f}",
    )
    n.add_row("smallest n where the WM pays", "5", str(removal.break_even))
    n.add_row(
        "tells written directly / sync calls of 5 WMs",
        f"{PAPER['direct_writes']} / {PAPER['sync_calls']}",
        f"{c.direct_writes} / {c.sync_calls}",
    )
    n.add_row(
        "pose updates / re-parentings",
        f"{PAPER['pose_updates']} / {PAPER['reparents']}",
        f"{c.tree.pose_updates} / {c.tree.reparents}",
    )
    n.add_row("motion-planner queries", str(PAPER["planner_queries"]), str(len(c.scene.scene_nodes)))
    n.add_row(
        "nodes under the scene / in the state (at the queries)",
        f"{PAPER['scene_nodes']} / {PAPER['state_nodes']}",
        f"{np.mean(c.scene.scene_nodes):.2f} / {np.mean(c.scene.state_nodes):.2f}",
    )
    n.add_row(
        "state nodes (mean over the calls / at the end)",
        "325.90 / —",
        f"{c.state_nodes_mean:.1f} / {c.state_nodes_final}",
    )
    console.print(n)
    m = table("Measured (wall time, this machine, noisy)", ["what", "median", "mean", "p10 – p90"])
    for name, stat in (
        ("move on the tree (local transforms)", tree.tree),
        ("move on the list (global poses)", tree.list),
        ("move through the world model (transaction, checks)", tree.wm),
        ("the WM's search for the planner's query: the scene", scene.query_scene),
        ("… the whole state", scene.query_state),
        ("the same query over Zenoh: the scene", scene.served_scene),
        ("… the whole state", scene.served_state),
        (f"objects + UR10 checker + {checks} validity checks, scene", scene.plan_scene),
        ("… the same, whole state", scene.plan_state),
    ):
        m.add_row(
            name,
            format_seconds(stat.median),
            format_seconds(stat.mean),
            f"{format_seconds(stat.p10)} – {format_seconds(stat.p90)}",
        )
    for name, stat in (
        (f"replay of the tells, 1 server ({sync.messages_single} messages)", sync.single),
        (f"replay of the tells, 5 synchronizing ({sync.messages_multi} messages)", sync.multi),
        ("… of which the direct writes", sync.direct),
        ("… of which the synchronization calls", sync.sync),
    ):
        m.add_row(
            name, f"{stat.median:.2f} s", f"{stat.mean:.2f} s", f"{stat.min:.2f} s – {stat.max:.2f} s ({stat.n} runs)"
        )
    console.print(m)
    console.print(
        f"bad tells: {bad.sent} sent ({', '.join(f'{k} {v}' for k, v in sorted(bad.kinds.items()))}), {bad.refused} refused, "
        f"{bad.inconsistent} inconsistent states {verdict(bad.inconsistent == 0)}; five WMs end {'identical' if sync.consistent else 'DIFFERENT'}; "
        f"rover localized to {result.rover_error * 100:.1f} cm of the truth"
    )
    console.print(f"[dim]{machine_summary('eclipse-zenoh', 'coal')}[/dim]")
