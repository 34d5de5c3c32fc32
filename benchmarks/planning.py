"""``skiros bench planning``: world → PDDL → validated plan, ours beside SkiROS2's way.

For each size N (parts) a deterministic world is generated from the ``kitting_lab`` scene
(robot, gripper, a kitting box with four compartments, a pallet): N parts (alternators and
compressors, alternately) on pallets of at most 25 parts, and a kitting box of four
compartments per pallet (at 100 parts: 4 pallets, 4 boxes, 16 compartments; at 1000: 40 of
each, 160 compartments). The goal needs every part moved: part *i* in compartment *i mod C*.
The planning skills are the world-model-only pick and place (``common:WmPick``,
``common:WmPlace``) of the skills plugin, loaded through the entry points.

Timed (seconds of compute on this machine, median of ``repeats`` samples; ``_min``/``_max``
give the spread):

- ``gen_N_s``: world model → planning problem (:func:`~skiros.task.planning.pddl.build_problem`, its domain included; the
  indexed queries ``instances_of`` and ``relations_of``);
- ``replan_gen_N_s``: the same from a kept :class:`~skiros.task.planning.pddl.PlanningDomain` (what each re-plan costs);
- ``plan_fd_N_s`` / ``plan_pyperplan_N_s``: planning, plan validation included (for Fast
  Downward: relevance analysis, the PDDL text, its translator and search as subprocesses;
  pyperplan runs in process after compiling quantifiers and negative conditions away);
- ``validate_N_s``: of ``plan_fd``, the validation of the last plan;
- ``actions_N``: action instances in the sub-problem Fast Downward solved (relevance analysis;
  0 when it solved the whole problem);
- ``total_N_s``: ``gen`` + ``plan_fd``: a goal request to a validated plan, end to end;
- ``baseline_gen_N_s``: the same problem written SkiROS2's way: the world in an rdflib
  graph, one SPARQL query per type for the objects and one per predicate and type pair for
  the facts, PDDL text assembled from the rows;
- ``plan_len_N``: steps of the Fast Downward plan (2 N: a pick and a place per part).

Goals (issue [PERF] 20): ``total_32_s`` ≤ 0.2 s, ``total_100_s`` ≤ 1 s, ``total_1000_s`` ≤ 5 s
(issue [PLANNING] had 0.5 s and 2 s).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from rich.console import Console

from benchmarks.common import BenchError, Stat, bench_console, table, time_each, write_metrics
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.skill.manager import SkillManager
from skiros.task.planning.domain import PlanningSkills, planning_skills
from skiros.task.planning.goal import Resolved, parse_goal, resolve_goal
from skiros.task.planning.pddl import PlanningDomain, build_problem, pddl_name
from skiros.task.planning.planner import FAST_DOWNWARD, PYPERPLAN, Planner, PlanStatus
from skiros.world import OntologyCatalog, WorldModel
from skiros.world import namespaces as ns
from skiros.world.scene_io import scene_path

SIZES = (10, 32, 100, 1000)
SKILLS = ("common:WmPick", "common:WmPlace")
PARTS_PER_PALLET = 25
PARTS_PER_KIT = 25
#: pyperplan (pure Python, blind to the problem's structure) is skipped above this many parts
PYPERPLAN_MAX_PARTS = 10
GOALS = {"total_32_s": 0.2, "total_100_s": 1.0, "total_1000_s": 5.0}
#: what SkiROS2 took for its problem generation at 800 predicate/type pairs (issue [PLANNING])
SKIROS2_GEN_800_PAIRS_S = 27.7

_S = ns.SKIROS
_KIT = "http://skiros.dev/ontology/kitting.owl#"


@dataclass
class BenchWorld:
    wm: WorldModel
    skills: PlanningSkills
    goal: Resolved
    parts: int


def generate_world(parts: int) -> BenchWorld:
    """The world of N parts and its all-parts-moved goal (see the module doc)."""
    pm = plugin_manager()
    wm = WorldModel.from_scene(
        str(scene_path("kitting_lab.ttl")), ontologies=ontology_files(pm), catalog=OntologyCatalog(ontology_dirs(pm))
    )
    manager = SkillManager(wm, "robot")
    manager.load_plugins(pm)
    skills = planning_skills(manager.skills(), wm.ontology, only=[wm.iri(s) for s in SKILLS])
    existing = [p for p in wm.instances_of(_S + "Part")]
    compartments = list(wm.instances_of(_KIT + "KitCompartment"))
    cell = wm.parent_of(wm.iri(":pallet"))
    with wm.transaction() as tx:
        for p in existing:  # start from the generated parts only
            tx.remove_element(p, recursive=True)
        pallets = [wm.iri(":pallet")]
        for k in range(1, -(-parts // PARTS_PER_KIT)):
            box = tx.add_element(_KIT + "KittingBox", id=f":bench_box_{k}", parent=cell)
            for c in "abcd":
                compartments.append(tx.add_element(_KIT + "KitCompartment", id=f":bench_box_{k}_{c}", parent=box))
        for k in range(1, -(-parts // PARTS_PER_PALLET)):
            pallets.append(tx.add_element(_KIT + "Pallet", id=f":bench_pallet_{k}", parent=cell))
        names = []
        for i in range(parts):
            cls = _KIT + ("Alternator" if i % 2 == 0 else "Compressor")
            names.append(tx.add_element(cls, id=f":part_{i}", parent=pallets[i // PARTS_PER_PALLET]))
    facts = [
        {"relation": "skiros:contain", "subject": wm.ns.compact(compartments[i % len(compartments)]), "object": n}
        for i, n in enumerate(wm.ns.compact(x) for x in names)
    ]
    return BenchWorld(wm, skills, resolve_goal(parse_goal(facts), wm), parts)


# -- the baseline: SkiROS2's problem generation ------------------------------------------------
def baseline_problem(world: BenchWorld, graph: Any) -> tuple[str, int]:
    """The problem text made SkiROS2's way: SPARQL through rdflib for the objects of each
    type and for the facts of each predicate and (subject type, object type) pair; returns
    the text and the number of queries."""
    types: list[str] = []
    predicates: set[str] = set()
    for skill in world.skills.skills.values():
        types.extend(spec.type for spec in skill.parameters)
        for cond in (*skill.entry.description.preconditions, *skill.entry.description.postconditions):
            relation = getattr(cond, "relation", None)
            if relation is not None:
                predicates.add(relation)
            object_class = getattr(cond, "object_class", None)
            if object_class:
                types.append(object_class)
    types = sorted(set(types))
    prefix = f"PREFIX rdf: <{ns.RDF}> PREFIX rdfs: <{ns.RDFS}> "
    queries = 0
    objects: dict[str, list[str]] = {}
    for t in types:
        rows = graph.query(prefix + f"SELECT ?x WHERE {{ ?x rdf:type/rdfs:subClassOf* <{t}> . }}")
        queries += 1
        objects[t] = sorted(str(r[0]) for r in rows)
    facts: set[str] = set()
    for p in sorted(predicates):
        for a in types:
            for b in types:
                rows = graph.query(
                    prefix + f"SELECT ?s ?o WHERE {{ ?s rdf:type/rdfs:subClassOf* <{a}> . "
                    f"?o rdf:type/rdfs:subClassOf* <{b}> . ?s <{p}> ?o . }}"
                )
                queries += 1
                facts.update(f"({pddl_name(p)} {pddl_name(str(r[0]))} {pddl_name(str(r[1]))})" for r in rows)
    lines = ["(define (problem baseline) (:domain skiros)", " (:objects"]
    seen: set[str] = set()
    for t, members in objects.items():
        new = [m for m in members if m not in seen]
        seen.update(new)
        if new:
            lines.append("   " + " ".join(pddl_name(m) for m in new) + f" - {pddl_name(t)}")
    lines += [" )", " (:init", *(f"   {f}" for f in sorted(facts)), " )", " (:goal (and"]
    lines += [f"   ({pddl_name(p)} ...)" for p in predicates]
    lines.append(")))")
    return "\n".join(lines), queries


def rdflib_graph(wm: WorldModel) -> Any:
    """The world and its class hierarchy in an rdflib graph (what SkiROS2's world model
    queries; the ontology's template individuals are left out, so both find the same facts)."""
    import rdflib

    from skiros.world.store import to_rdflib

    graph = rdflib.Graph()
    for t in wm.ontology.triples:
        if t.predicate.value == ns.RDFS_SUBCLASS_OF:
            graph.add((to_rdflib(t.subject), to_rdflib(t.predicate), to_rdflib(t.object)))
    for t in wm.world_triples():
        graph.add((to_rdflib(t.subject), to_rdflib(t.predicate), to_rdflib(t.object)))
    return graph


# -- timing ------------------------------------------------------------------------------------
def _put(metrics: dict[str, float], name: str, times: Sequence[float]) -> None:
    """``name`` (a ``…_s`` metric) = the median of ``times``; ``…_min_s`` / ``…_max_s`` their spread."""
    stat = Stat.of(times)
    metrics[name] = stat.median
    metrics[name.removesuffix("_s") + "_min_s"] = stat.min
    metrics[name.removesuffix("_s") + "_max_s"] = stat.max


def run_planning_bench(
    sizes: Sequence[int] = SIZES,
    *,
    repeats: int = 5,
    json_out: Path | None = None,
    baseline: bool = True,
    pyperplan_max: int = PYPERPLAN_MAX_PARTS,
    timeout: float = 60.0,
    console: Console | None = None,
) -> dict[str, float]:
    """Run the bench, print its table, write ``{"metrics": ...}`` to ``json_out``."""
    if repeats < 1:
        raise BenchError(f"--repeats must be at least 1, got {repeats}")
    if not sizes or any(n < 1 for n in sizes):
        raise BenchError(f"--sizes must be part counts of at least 1, got {', '.join(map(str, sizes)) or 'none'}")
    console = console or bench_console()
    metrics: dict[str, float] = {}
    notes: list[str] = []
    fd, pyperplan = Planner(FAST_DOWNWARD, timeout), Planner(PYPERPLAN, timeout)
    warm = generate_world(2)  # imports, engine discovery and the first subprocess start, not timed
    fd.solve(build_problem(warm.wm, warm.skills, warm.goal))
    for n in sizes:
        world = generate_world(n)
        gen_times, pp = time_each(partial(build_problem, world.wm, world.skills, world.goal, name=f"bench{n}"), repeats)
        _put(metrics, f"gen_{n}_s", gen_times)
        domain = PlanningDomain(world.skills, world.goal, name=f"bench{n}")
        domain.problem(world.wm)
        replan_times, _ = time_each(partial(domain.problem, world.wm), repeats)
        _put(metrics, f"replan_gen_{n}_s", replan_times)
        fd_times, fd_result = time_each(partial(fd.solve, pp), repeats)
        if fd_result.status is not PlanStatus.SOLVED:
            notes.append(f"{n} parts: Fast Downward: {fd_result.message}")
        _put(metrics, f"plan_fd_{n}_s", fd_times)
        metrics[f"validate_{n}_s"] = fd_result.validate_seconds
        metrics[f"plan_len_{n}"] = float(len(fd_result.steps))
        metrics[f"actions_{n}"] = float(fd_result.instances or 0)
        notes.extend(f"{n} parts: {note}" for note in fd_result.notes)
        total = [g + p for g, p in zip(gen_times, fd_times, strict=True)]
        _put(metrics, f"total_{n}_s", total)
        if n <= pyperplan_max:
            py_times, py_result = time_each(partial(pyperplan.solve, pp), max(1, repeats // 2))
            _put(metrics, f"plan_pyperplan_{n}_s", py_times)
            metrics[f"plan_len_pyperplan_{n}"] = float(len(py_result.steps))
            if py_result.status is not PlanStatus.SOLVED:
                notes.append(f"{n} parts: pyperplan: {py_result.message}")
        else:
            notes.append(
                f"{n} parts: pyperplan skipped (above {pyperplan_max} parts its blind breadth-first search "
                "over the compiled problem takes minutes)"
            )
        if baseline:
            graph = rdflib_graph(world.wm)
            base_times, (_text, queries) = time_each(partial(baseline_problem, world, graph), max(1, repeats // 2))
            _put(metrics, f"baseline_gen_{n}_s", base_times)
            metrics[f"baseline_queries_{n}"] = float(queries)
    _print(console, sizes, metrics, notes, baseline, pyperplan_max)
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics


def _print(
    console: Console, sizes: Sequence[int], m: dict[str, float], notes: list[str], baseline: bool, py_max: int
) -> None:
    t = table(
        "goal → validated plan (seconds, median; min–max)",
        [("parts", "right"), "gen", "plan FD", "total", "goal", "plan pyperplan", "steps", "SkiROS2-style gen"],
        show_edge=False,
    )

    def cell(name: str) -> str:
        if name not in m:
            return "—"
        stem = name.removesuffix("_s")
        return f"{m[name]:.3f} ({m[stem + '_min_s']:.3f}–{m[stem + '_max_s']:.3f})"

    for n in sizes:
        goal = GOALS.get(f"total_{n}_s")
        verdict = "—" if goal is None else (f"≤ {goal:g} " + ("met" if m[f"total_{n}_s"] <= goal else "MISSED"))
        base = cell(f"baseline_gen_{n}_s") if baseline else "—"
        if baseline:
            base += f" [{int(m[f'baseline_queries_{n}'])} queries]"
        t.add_row(
            str(n),
            cell(f"gen_{n}_s"),
            cell(f"plan_fd_{n}_s"),
            cell(f"total_{n}_s"),
            verdict,
            cell(f"plan_pyperplan_{n}_s") if n <= py_max else "skipped",
            str(int(m[f"plan_len_{n}"])),
            base,
        )
    console.print(t)
    console.print(
        f"[dim]SkiROS2 (issue [PLANNING]): {SKIROS2_GEN_800_PAIRS_S} s problem generation at 800 predicate/type "
        "pairs; it never re-plans. Compute time on this machine (shared cores: noisy).[/dim]"
    )
    for note in notes:
        console.print(f"[dim]note: {note}[/dim]")
