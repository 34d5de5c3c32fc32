"""``skiros bench wm``: world-model operations on generated worlds, ours beside rdflib + SPARQL.

For each world size N (elements, the skiros:World root included) a deterministic world is
generated (seed 0): a tree five levels deep below the root — Scene → Table/Shelf → Container →
Compartment → Part — with random poses and labels, plus ``skiros:near`` edges between parts.
Then the same operations are timed on our :class:`~skiros.world.WorldModel` and on a *naive
baseline*: the same triples in an ``rdflib.Graph`` (memory store) asked and told through
plain-string SPARQL, as SkiROS2 does.

Every metric is the median of several samples in seconds of compute (wall) time on this
machine (``time.perf_counter``); ``NAME_p10``/``NAME_p90`` give the spread. Operations faster
than a millisecond are timed in batches (sample = batch time / batch size). The metric
names are listed in ``docs/benchmarks.md``.
"""

from __future__ import annotations

import gc
import math
import random
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.table import Table

from benchmarks.common import (
    BenchError,
    Stat,
    bench_console,
    format_seconds,
    machine_summary,
    progress_printer,
    table,
    time_batched,
    verdict,
    write_metrics,
)
from skiros.world import Pose, WorldModel
from skiros.world import namespaces as ns
from skiros.world.store import to_rdflib

#: depth of the generated trees below the World root (Parts are the leaves at this depth)
DEPTH = 5
#: descendants of the "small" re-parented node
SMALL_DESCENDANTS = 10
#: elements added by the add-in-one-transaction operation
ADDS = 1000
#: class queried by instances_of: has many members, all through subclasses
INSTANCES_CLASS = ns.SKIROS + "PhysicalObject"
SEED = 0
#: the smallest world the generator builds (three scenes, the big and the small node)
MIN_SIZE = 100

#: a slow operation gets about this many seconds of samples (within the limits below)
_SLOW_BUDGET = 1.5
_SLOW_MAX_SAMPLES = 25
#: slow operations get at least 5 samples, or 3 when a single call takes longer than this
_VERY_SLOW = 1.0
#: elements per INSERT DATA update of the baseline (see RdflibBaseline.add_parts)
_INSERT_CHUNK = 5

_S = ns.SKIROS
_LEVEL_CLASSES = {1: _S + "Scene", 2: _S + "Table", 3: _S + "Container", 4: _S + "Compartment", 5: _S + "Part"}

_GOAL_INSTANCES = 1e-3
_GOAL_RELATIONS = 50e-6
_GOAL_POSE = 50e-6
_GOAL_REPARENT_RATIO = 2.0
#: a single small transaction (issue [PERF] 20: ~190 µs before), and loading the 10k scene (~2 s before)
_GOAL_SMALL_TX = 50e-6
_GOAL_LOAD = 0.5


# -- names --------------------------------------------------------------------------------
def size_suffix(n: int) -> str:
    """Metric-name suffix of a world size: 1000 → ``1k``, 10000 → ``10k``, 300 → ``300``."""
    return f"{n // 1000}k" if n >= 1000 and n % 1000 == 0 else str(n)


def big_descendants(n: int) -> int:
    """Descendants of the "big" re-parented node: 1000 in worlds of 10k elements or more, 100 from
    1k on, a tenth of the world (at least 20) below that."""
    if n >= 10_000:
        return 1000
    if n >= 1000:
        return 100
    return max(20, n // 10)


# -- the generated world ----------------------------------------------------------------------
@dataclass
class GeneratedWorld:
    """A generated world and the elements the benchmark operates on."""

    wm: WorldModel
    size: int
    #: a Part at depth 5 with several non-tree relations (relations_of, pose_of)
    probe: str
    #: Container with SMALL_DESCENDANTS descendants, moved between two Tables
    small: str
    small_parents: tuple[str, str]
    #: Table with big_descendants(size) descendants, moved between two Scenes
    big: str
    big_parents: tuple[str, str]
    #: Container that receives the ADDS new Parts
    add_parent: str
    depth_of_probe: int = 0
    descendants: dict[str, int] = field(default_factory=dict)


class _Builder:
    def __init__(self, wm: WorldModel, tx: Any, rng: random.Random) -> None:
        self.wm, self.tx, self.rng = wm, tx, rng
        self.count = 0
        self.parts: list[str] = []

    def pose(self) -> Pose:
        r = self.rng
        return Pose.from_xyz_rpy(
            r.uniform(-1.0, 1.0),
            r.uniform(-1.0, 1.0),
            r.uniform(0.0, 0.5),
            r.uniform(-0.1, 0.1),
            r.uniform(-0.1, 0.1),
            r.uniform(-math.pi, math.pi),
        )

    def add(self, parent: str, depth: int, index: int = 0) -> str:
        cls = _LEVEL_CLASSES[depth]
        if depth == 2 and index % 4 == 3:
            cls = _S + "Shelf"  # a second subclass of Furniture, for instances_of
        self.count += 1
        local = cls.rsplit("#", 1)[1].lower()
        element = self.tx.add_element(cls, parent=parent, pose=self.pose(), label=f"{local} {self.count}")
        if depth == DEPTH:
            self.parts.append(element)
        return element

    def fill(self, parent: str, depth: int, budget: int) -> None:
        """Create exactly ``budget`` descendants below ``parent`` (which is at ``depth``), as
        balanced a tree as fits in the remaining levels."""
        if budget <= 0:
            return
        if depth == DEPTH - 1:
            for i in range(budget):
                self.add(parent, DEPTH, i)
            return
        levels = DEPTH - depth
        k = max(1, min(budget, round(budget ** (1 / levels))))
        rest = budget - k
        for i in range(k):
            share = rest // k + (1 if i < rest % k else 0)
            child = self.add(parent, depth + 1, i)
            self.fill(child, depth + 1, share)


def generate_world(n: int, seed: int = SEED) -> GeneratedWorld:
    """A deterministic world of exactly ``n`` elements (see the module docstring).

    Layout: S ≥ 3 scenes. Scene 0 holds the *big* Table (``big_descendants(n)`` descendants);
    scene 1 a Table holding the *small* Container (10 descendants); the rest of the budget is
    spread over the scenes as balanced trees. The big Table moves between scenes 0 and 1, the
    small Container between the Table of scene 1 and the first Table of scene 2, so neither
    move changes any node's number of descendants. The probe is a Part of scene 2.
    """
    if n < MIN_SIZE:
        raise BenchError(f"world size {n} is too small: use at least {MIN_SIZE} elements")
    rng = random.Random(seed)
    wm = WorldModel()
    root = wm.root
    assert root is not None
    big = big_descendants(n)
    budget = n - 1
    scenes_n = max(3, round(budget ** (1 / DEPTH)))
    rest = budget - scenes_n - (1 + big) - 1 - (1 + SMALL_DESCENDANTS)
    with wm.transaction() as tx:
        b = _Builder(wm, tx, rng)
        scenes = [b.add(root, 1, i) for i in range(scenes_n)]
        big_table = b.add(scenes[0], 2)
        b.fill(big_table, 2, big)
        table_a = b.add(scenes[1], 2)
        small = b.add(table_a, 3)
        b.fill(small, 3, SMALL_DESCENDANTS)
        for i, scene in enumerate(scenes):
            b.fill(scene, 1, rest // scenes_n + (1 if i < rest % scenes_n else 0))
    scene2_kids = wm.children_of(scenes[2])
    table_b = scene2_kids[0]
    add_parent = wm.children_of(table_b)[0]
    scene2_parts = [p for p in b.parts if wm.is_inside(p, scenes[2])]
    probe = scene2_parts[len(scene2_parts) // 2]
    # non-tree relations: near edges between random parts, and a handful on the probe
    with wm.transaction() as tx:
        parts = b.parts
        for _ in range(max(10, n // 10)):
            a, c = rng.sample(parts, 2)
            tx.relate(a, _S + "near", c)
        for other in rng.sample([p for p in parts if p != probe], 4):
            tx.relate(probe, _S + "near", other)
        compartment = wm.parent_of(probe)
        assert compartment is not None
        tx.relate(probe, _S + "insideOf", compartment)
        tx.relate(probe, _S + "onTopOf", wm.ancestors(probe)[2])
    world = GeneratedWorld(
        wm=wm,
        size=n,
        probe=probe,
        small=small,
        small_parents=(table_a, table_b),
        big=big_table,
        big_parents=(scenes[0], scenes[1]),
        add_parent=add_parent,
        depth_of_probe=len(wm.ancestors(probe)),
        descendants={small: len(wm.descendants(small)), big_table: len(wm.descendants(big_table))},
    )
    if len(wm) != n or world.depth_of_probe != DEPTH or world.descendants != {small: SMALL_DESCENDANTS, big_table: big}:
        raise AssertionError(f"world generator is off: {len(wm)} elements, {world.descendants}")
    return world


# -- timing ---------------------------------------------------------------------------------
def time_slow(fn: Callable[[], object], repeats: int, *, teardown: Callable[[], object] | None = None) -> Stat:
    """Time an operation that takes a millisecond or more, one call per sample.

    A warm-up call sets the number of samples: about ``_SLOW_BUDGET`` seconds' worth, at least 5,
    at most 25, never more than ``repeats``. When that call takes over ``_VERY_SLOW`` s it counts
    as the first of 3 samples (one-off costs are noise there, and it keeps the run short).
    ``teardown`` runs untimed after each call.
    """
    perf = time.perf_counter

    def once() -> float:
        t0 = perf()
        fn()
        elapsed = perf() - t0
        if teardown is not None:
            teardown()
        return elapsed

    t0 = perf()
    first = once()
    cost = perf() - t0  # teardown included: it counts against the time budget too
    if first > _VERY_SLOW:  # one-off costs are noise at this scale: the first call counts
        per_call = [first] + [once() for _ in range(min(repeats, 3) - 1)]
    else:
        n = max(min(repeats, 5), min(_SLOW_MAX_SAMPLES, repeats, int(_SLOW_BUDGET / max(cost, 1e-9))))
        gc.collect()
        per_call = [once() for _ in range(n)]
    return Stat.of(per_call)


# -- ours -----------------------------------------------------------------------------------
def _new_parts(world: GeneratedWorld, rng: random.Random) -> list[tuple[str, str, Pose]]:
    """Ids, labels and poses of the ADDS Parts added in one transaction (same for both sides)."""
    base = world.wm.namespace + "bench-part-"
    out = []
    for i in range(ADDS):
        pose = Pose.from_xyz_rpy(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0, 0.5), 0, 0, rng.uniform(-3, 3))
        out.append((f"{base}{i}", f"new part {i}", pose))
    return out


def _toggler(move: Callable[[str, str], object], node: str, parents: tuple[str, str]) -> Callable[[], None]:
    """Each call moves ``node`` to the other of its two parents (it starts under ``parents[0]``)."""
    state = [0]

    def op() -> None:
        state[0] ^= 1
        move(node, parents[state[0]])

    return op


def bench_ours(world: GeneratedWorld, repeats: int, tmp: Path, progress: Callable[[str], None]) -> dict[str, Stat]:
    wm = world.wm
    results: dict[str, Stat] = {}
    progress("ours: queries")
    results["instances_of"] = time_batched(lambda: wm.instances_of(INSTANCES_CLASS), repeats)
    results["relations_of"] = time_batched(lambda: wm.relations_of(world.probe), repeats)
    results["pose_of"] = time_batched(lambda: wm.pose_of(world.probe), repeats)

    def move(node: str, parent: str) -> None:
        with wm.transaction() as tx:
            tx.reparent(node, parent)

    progress("ours: re-parent")
    for node, parents in ((world.small, world.small_parents), (world.big, world.big_parents)):
        name = f"reparent_{world.descendants[node]}_desc"
        results[name] = time_batched(_toggler(move, node, parents), repeats)
        if wm.parent_of(node) != parents[0]:
            move(node, parents[0])

    progress("ours: a small transaction")
    labels = ("probe", "probe, relabelled")
    state = [0]

    def relabel() -> None:
        state[0] ^= 1
        with wm.transaction() as tx:
            tx.set_label(world.probe, labels[state[0]])

    results["small_tx"] = time_batched(relabel, repeats)

    progress(f"ours: {ADDS} adds in one transaction")
    items = _new_parts(world, random.Random(SEED + 1))

    def add_all() -> None:
        with wm.transaction() as tx:
            for element, label, pose in items:
                tx.add_element(_S + "Part", id=element, label=label, parent=world.add_parent, pose=pose)

    def remove_all() -> None:
        with wm.transaction() as tx:
            for element, _, _ in items:
                tx.remove_element(element)

    results[f"add_{ADDS}_tx"] = time_slow(add_all, repeats, teardown=remove_all)

    progress("ours: save and load")
    path = tmp / f"ours_{world.size}.ttl"
    results["save"] = time_slow(lambda: wm.save(str(path)), repeats)
    results["load"] = time_slow(lambda: WorldModel.from_scene(str(path)).close(), repeats)
    return results


# -- the rdflib + SPARQL baseline -------------------------------------------------------------
class RdflibBaseline:
    """The same world in an rdflib memory ``Graph``, asked and told with plain-string SPARQL
    (parsed anew on every call, as SkiROS2 does)."""

    def __init__(self, wm: WorldModel) -> None:
        import rdflib

        self.rdflib = rdflib
        self.graph = rdflib.Graph()
        self.namespace = wm.namespace
        for prefix, iri in (("skiros", ns.SKIROS), ("", wm.namespace)):
            self.graph.bind(prefix, iri)
        add = self.graph.add
        term = to_rdflib
        for t in (*wm.ontology.triples, *wm.world_triples()):
            add((term(t.subject), term(t.predicate), term(t.object)))
        self.prefixes = (
            f"PREFIX rdf: <{ns.RDF}>\nPREFIX rdfs: <{ns.RDFS}>\nPREFIX owl: <{ns.OWL}>\n"
            f"PREFIX xsd: <{ns.XSD}>\nPREFIX skiros: <{ns.SKIROS}>\n"
        )

    def query(self, sparql: str) -> list[Any]:
        return list(self.graph.query(self.prefixes + sparql))

    def update(self, sparql: str) -> None:
        self.graph.update(self.prefixes + sparql)

    # the operations
    def instances_of(self, cls: str) -> list[str]:
        return [str(row[0]) for row in self.query(f"SELECT ?x WHERE {{ ?x rdf:type/rdfs:subClassOf* <{cls}> }}")]

    def relations_of(self, element: str) -> list[tuple[str, str]]:
        rows = self.query(f"SELECT ?p ?o WHERE {{ <{element}> ?p ?o . ?p a owl:ObjectProperty }}")
        return [(str(p), str(o)) for p, o in rows]

    def pose_of(self, element: str) -> Pose:
        """One query per tree level (its local pose and its parent), composed in Python."""
        pose = Pose()
        node: str | None = element
        while node is not None:
            rows = self.query(
                "SELECT ?parent ?x ?y ?z ?qx ?qy ?qz ?qw WHERE { "
                f"<{node}> skiros:positionX ?x ; skiros:positionY ?y ; skiros:positionZ ?z ; "
                "skiros:orientationX ?qx ; skiros:orientationY ?qy ; skiros:orientationZ ?qz ; "
                f"skiros:orientationW ?qw . OPTIONAL {{ ?parent skiros:contain|skiros:hasA <{node}> }} }}"
            )
            if not rows:
                raise KeyError(f"{node} has no pose")
            parent, *v = rows[0]
            f = [float(x) for x in v]
            pose = Pose((f[0], f[1], f[2]), (f[3], f[4], f[5], f[6])) * pose
            node = None if parent is None else str(parent)
        return pose

    def reparent(self, element: str, new_parent: str) -> None:
        """Keep the world pose (as ours does): two pose_of walks, then one DELETE/INSERT update
        of the tree edge and the seven pose values."""
        local = self.pose_of(new_parent).inverse() * self.pose_of(element)
        names = ("x", "y", "z", "qx", "qy", "qz", "qw")
        preds = [f"skiros:{p.rsplit('#', 1)[1]}" for p in ns.POSE_PROPERTIES]
        old = " ; ".join(f"{p} ?{v}" for p, v in zip(preds, names, strict=True))
        new = " ; ".join(
            f'{p} "{v!r}"^^xsd:double' for p, v in zip(preds, (*local.position, *local.orientation), strict=True)
        )
        self.update(
            f"DELETE {{ ?old ?edge <{element}> . <{element}> {old} }}\n"
            f"INSERT {{ <{new_parent}> ?edge <{element}> . <{element}> {new} }}\n"
            f"WHERE {{ VALUES ?edge {{ skiros:contain skiros:hasA }} ?old ?edge <{element}> . <{element}> {old} }}"
        )

    def relabel(self, element: str, label: str) -> None:
        """One DELETE/INSERT update of the element's label."""
        self.update(
            f'DELETE {{ <{element}> rdfs:label ?old }} INSERT {{ <{element}> rdfs:label "{label}" }} '
            f"WHERE {{ <{element}> rdfs:label ?old }}"
        )

    def add_parts(self, parent: str, items: list[tuple[str, str, Pose]]) -> None:
        """INSERT DATA updates with the same triples as ours, ``_INSERT_CHUNK`` elements per update.

        Not one update: rdflib's ``reorderTriples`` (run on every INSERT DATA block) is quadratic
        in the block's triples (100 parts: 2.7 s, 200: 8.4 s, so minutes for 1000), and one request
        of many ``INSERT DATA {…} ;`` operations overflows its parser's recursion limit.
        """
        preds = [f"skiros:{p.rsplit('#', 1)[1]}" for p in ns.POSE_PROPERTIES]
        for start in range(0, len(items), _INSERT_CHUNK):
            blocks = []
            for element, label, pose in items[start : start + _INSERT_CHUNK]:
                values = " ; ".join(
                    f'{p} "{v!r}"^^xsd:double' for p, v in zip(preds, (*pose.position, *pose.orientation), strict=True)
                )
                blocks.append(
                    f'<{element}> a skiros:Part ; rdfs:label "{label}" ; {values} .\n'
                    f"<{parent}> skiros:contain <{element}> ."
                )
            self.update("INSERT DATA {\n" + "\n".join(blocks) + "\n}")

    def remove_elements(self, elements: list[str]) -> None:
        g, uri = self.graph, self.rdflib.URIRef
        for e in elements:
            g.remove((uri(e), None, None))
            g.remove((None, None, uri(e)))

    def save(self, path: Path) -> None:
        self.graph.serialize(destination=str(path), format="turtle")

    @staticmethod
    def load(path: Path) -> Any:
        import rdflib

        return rdflib.Graph().parse(str(path), format="turtle")


def _check_baseline(world: GeneratedWorld, base: RdflibBaseline) -> None:
    """The baseline must answer what ours answers (checked once, untimed)."""
    wm = world.wm
    problems = []
    if set(base.instances_of(INSTANCES_CLASS)) != set(wm.instances_of(INSTANCES_CLASS)):
        problems.append("instances_of")
    if set(base.relations_of(world.probe)) != {(r.predicate, r.object) for r in wm.relations_of(world.probe)}:
        problems.append("relations_of")
    for e in (world.probe, world.big, world.small):
        d, a = base.pose_of(e).distance_to(wm.pose_of(e))
        if d > 1e-6 or a > 1e-6:
            problems.append(f"pose_of {e}")
    if problems:
        raise AssertionError(f"the rdflib baseline disagrees with the world model on: {', '.join(problems)}")


def bench_baseline(world: GeneratedWorld, repeats: int, tmp: Path, progress: Callable[[str], None]) -> dict[str, Stat]:
    progress("baseline: building the rdflib graph")
    t0 = time.perf_counter()
    base = RdflibBaseline(world.wm)
    progress(f"baseline: {len(base.graph):,} triples in {time.perf_counter() - t0:.1f} s; checking its answers")
    base.query("ASK { ?s ?p ?o }")  # rdflib's one-off SPARQL parser start-up (~80 ms), not timed
    _check_baseline(world, base)
    results: dict[str, Stat] = {}
    progress("baseline: queries")
    results["instances_of"] = time_slow(lambda: base.instances_of(INSTANCES_CLASS), repeats)
    results["relations_of"] = time_slow(lambda: base.relations_of(world.probe), repeats)
    results["pose_of"] = time_slow(lambda: base.pose_of(world.probe), repeats)

    progress("baseline: re-parent")
    for node, parents in ((world.small, world.small_parents), (world.big, world.big_parents)):
        name = f"reparent_{world.descendants[node]}_desc"
        toggle = _toggler(base.reparent, node, parents)
        results[name] = time_slow(toggle, repeats)
        if len(base.query(f"SELECT ?x WHERE {{ <{parents[0]}> skiros:contain <{node}> }}")) == 0:
            toggle()

    labels, state = ("probe", "probe, relabelled"), [0]

    def relabel() -> None:
        state[0] ^= 1
        base.relabel(world.probe, labels[state[0]])

    results["small_tx"] = time_slow(relabel, repeats)

    progress(f"baseline: {ADDS} adds ({_INSERT_CHUNK} per INSERT DATA update)")
    items = _new_parts(world, random.Random(SEED + 1))
    ids = [e for e, _, _ in items]
    results[f"add_{ADDS}_tx"] = time_slow(
        lambda: base.add_parts(world.add_parent, items), repeats, teardown=lambda: base.remove_elements(ids)
    )

    progress("baseline: save and load")
    path = tmp / f"baseline_{world.size}.ttl"
    results["save"] = time_slow(lambda: base.save(path), repeats)
    results["load"] = time_slow(lambda: base.load(path), repeats)
    return results


# -- report -----------------------------------------------------------------------------------
def _spread(s: Stat | None) -> str:
    if s is None:
        return "—"
    return f"{format_seconds(s.p10)} – {format_seconds(s.p90)}"


def _goal(op: str, ours: dict[str, Stat], small_name: str) -> str:
    m = ours[op].median
    if op == "instances_of":
        return f"< 1 ms {verdict(m < _GOAL_INSTANCES)}"
    if op == "relations_of":
        return f"< 50 µs {verdict(m < _GOAL_RELATIONS)}"
    if op == "pose_of":
        return f"< 50 µs {verdict(m < _GOAL_POSE)}"
    if op.startswith("reparent_") and op != small_name:
        ratio = m / ours[small_name].median
        return f"×{ratio:.2f} of {SMALL_DESCENDANTS}-desc (< ×2) {verdict(ratio < _GOAL_REPARENT_RATIO)}"
    if op in (small_name, "small_tx"):
        return f"< 50 µs {verdict(m < _GOAL_SMALL_TX)}"
    if op == "load":
        return f"< 0.5 s {verdict(m < _GOAL_LOAD)}"
    return ""


def _table(world: GeneratedWorld, ours: dict[str, Stat], base: dict[str, Stat] | None) -> Table:
    sfx = size_suffix(world.size)
    small_name = f"reparent_{SMALL_DESCENDANTS}_desc"
    t = table(
        f"skiros bench wm — {world.size:,} elements (suffix {sfx}); median seconds, compute (wall) time",
        [
            "operation",
            "ours",
            "ours p10 – p90",
            "samples",
            "baseline (rdflib)",
            "baseline p10 – p90",
            "ratio",
            ("goal", "left"),
        ],
        caption=(
            f"spread = p10 – p90 of the samples; samples = count × batch size; ratio = baseline / ours; "
            f"goals are set for 10k worlds. instances_of {INSTANCES_CLASS.rsplit('#', 1)[1]} "
            f"({len(world.wm.instances_of(INSTANCES_CLASS)):,} hits), relations_of / pose_of a Part at depth "
            f"{world.depth_of_probe} ({len(world.wm.relations_of(world.probe))} edges)."
        ),
    )
    for op, s in ours.items():
        b = base.get(op) if base else None
        t.add_row(
            f"{op}_{sfx}",
            format_seconds(s.median),
            _spread(s),
            f"{s.n}×{s.batch}",
            format_seconds(b.median if b else None),
            _spread(b),
            f"×{b.median / s.median:,.1f}" if b else "—",
            _goal(op, ours, small_name),
        )
    return t


def _metrics(sfx: str, prefix: str, stats: dict[str, Stat]) -> dict[str, float]:
    out: dict[str, float] = {}
    for op, s in stats.items():
        name = f"{prefix}{op}_{sfx}"
        out[name] = s.median
        out[f"{name}_p10"] = s.p10
        out[f"{name}_p90"] = s.p90
    return out


def run_wm_bench(sizes: list[int], repeats: int, json_out: Path | None, baseline: bool) -> dict[str, float]:
    """Run the benchmark for each world size, print a table per size and return (and, with
    ``json_out``, write as ``{"metrics": ...}``) the metrics: median seconds per operation, with
    ``_p10``/``_p90`` spread keys, and ``baseline_``-prefixed ones for the rdflib baseline."""
    if repeats < 1:
        raise BenchError(f"--repeats must be at least 1, got {repeats}")
    if not sizes:
        raise BenchError("--sizes names no world size")
    for n in sizes:
        if n < MIN_SIZE:
            raise BenchError(f"world size {n} is too small: use at least {MIN_SIZE} elements")
    console = bench_console(min_width=160)
    start = time.perf_counter()
    progress = progress_printer(console, start)

    metrics: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="skiros-bench-wm-") as tmpdir:
        tmp = Path(tmpdir)
        for n in sizes:
            sfx = size_suffix(n)
            progress(f"[bold]{sfx}[/bold]: generating a world of {n:,} elements (seed {SEED})")
            t0 = time.perf_counter()
            world = generate_world(n)
            progress(f"{sfx}: generated in {time.perf_counter() - t0:.1f} s")
            say = _prefixed(progress, sfx)
            ours = bench_ours(world, repeats, tmp, say)
            base = bench_baseline(world, repeats, tmp, say) if baseline else None
            metrics.update(_metrics(sfx, "", ours))
            if base is not None:
                metrics.update(_metrics(sfx, "baseline_", base))
            console.print(_table(world, ours, base))
            world.wm.close()
            del world, base
            gc.collect()
    console.print(
        f"compute (wall) time on this machine: {time.perf_counter() - start:.1f} s — "
        + machine_summary("pyoxigraph", "rdflib")
    )
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics


def _prefixed(progress: Callable[[str], None], prefix: str) -> Callable[[str], None]:
    """``progress`` with each message led by ``prefix``."""
    return lambda message: progress(f"{prefix}: {message}")
