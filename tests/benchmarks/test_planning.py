"""``skiros bench planning`` on small worlds: the metrics the README lists, plans of the right
length, and a baseline that generates the same facts through SPARQL."""

from __future__ import annotations

import json
import re
from pathlib import Path

from rich.console import Console

from benchmarks.planning import baseline_problem, generate_world, rdflib_graph, run_planning_bench
from skiros.task.planning.pddl import build_problem


def test_the_bench_writes_its_metrics(tmp_path: Path) -> None:
    out = tmp_path / "planning.json"
    metrics = run_planning_bench([4, 12], repeats=1, json_out=out, pyperplan_max=4, console=Console(width=200))
    written = json.loads(out.read_text())["metrics"]
    assert written == metrics
    for n in (4, 12):
        for name in ("gen", "plan_fd", "total", "baseline_gen"):
            assert metrics[f"{name}_{n}_s"] > 0
        assert metrics[f"plan_len_{n}"] == 2 * n  # a pick and a place per part
        assert metrics[f"total_{n}_s"] >= metrics[f"plan_fd_{n}_s"]
    assert metrics["plan_len_pyperplan_4"] == 8 and "plan_pyperplan_12_s" not in metrics


def test_the_baseline_finds_the_facts_our_indexed_queries_find() -> None:
    world = generate_world(12)
    ours = build_problem(world.wm, world.skills, world.goal)
    ours_facts = {
        str(f).replace("(", " ").replace(")", "").replace(",", "").strip()
        for f, v in ours.problem.explicit_initial_values.items()
        if v.is_true()
    }
    text, queries = baseline_problem(world, rdflib_graph(world.wm))
    theirs = set(re.findall(r"^   \((contain [a-z0-9_]+ [a-z0-9_]+)\)$", text, re.M))
    assert queries > 1 and len(ours_facts) > 12
    assert theirs == ours_facts
