"""``skiros bench wm``: the generated world, the baseline's answers and the metrics JSON (no timings asserted)."""

from __future__ import annotations

import json
import math
import random
from pathlib import Path

import pytest

from benchmarks import wm as bench
from benchmarks.wm import RdflibBaseline, generate_world, run_wm_bench, size_suffix

OPS = ("instances_of", "relations_of", "pose_of", "reparent_10_desc", "reparent_30_desc", "small_tx", "save", "load")


def expected_names(suffix: str, adds: int, baseline: bool) -> set[str]:
    names = set()
    for op in (*OPS, f"add_{adds}_tx"):
        for prefix in ("", "baseline_") if baseline else ("",):
            base = f"{prefix}{op}_{suffix}"
            names |= {base, f"{base}_p10", f"{base}_p90"}
    return names


def check_metrics(metrics: dict[str, float], suffix: str, adds: int, baseline: bool) -> None:
    assert set(metrics) == expected_names(suffix, adds, baseline)
    for name, value in metrics.items():
        assert isinstance(value, float), name
        assert value > 0 and math.isfinite(value), name
    for name in [n for n in metrics if not n.endswith(("_p10", "_p90"))]:
        assert metrics[f"{name}_p10"] <= metrics[name] <= metrics[f"{name}_p90"], name


def test_size_suffix() -> None:
    assert size_suffix(1000) == "1k"
    assert size_suffix(10_000) == "10k"
    assert size_suffix(300) == "300"
    assert size_suffix(2500) == "2500"


def test_generated_world_has_the_promised_shape() -> None:
    world = generate_world(300)
    wm = world.wm
    assert len(wm) == 300
    assert world.depth_of_probe == 5
    assert wm.is_a(world.probe, "skiros:Part")
    assert max(len(wm.ancestors(e)) for e in wm.elements()) == 5
    assert len(wm.descendants(world.small)) == 10
    assert len(wm.descendants(world.big)) == bench.big_descendants(300) == 30
    assert wm.parent_of(world.small) == world.small_parents[0]
    assert wm.parent_of(world.big) == world.big_parents[0]
    assert len(wm.relations_of(world.probe)) >= 5
    assert len(wm.instances_of(bench.INSTANCES_CLASS)) > 250
    # neither moved node is inside the other's parents, so moving never changes a descendant count
    for node, parents in ((world.small, world.small_parents), (world.big, world.big_parents)):
        assert not any(wm.is_inside(p, node) for p in parents)
    assert not wm.is_inside(world.small, world.big)
    assert not any(wm.is_inside(p, world.big) for p in world.small_parents)


def test_generated_world_is_deterministic() -> None:
    a, b = generate_world(200).wm, generate_world(200).wm
    assert sorted(a.world_triples(), key=str) == sorted(b.world_triples(), key=str)


def test_big_node_sizes() -> None:
    assert bench.big_descendants(10_000) == 1000
    assert bench.big_descendants(1000) == 100
    world = generate_world(10_000)
    assert len(world.wm) == 10_000
    assert len(world.wm.descendants(world.big)) == 1000


def test_too_small_world_is_refused() -> None:
    with pytest.raises(ValueError):
        generate_world(50)


def ask(base: RdflibBaseline, sparql: str) -> bool:
    return bool(base.graph.query(base.prefixes + sparql).askAnswer)


def test_baseline_answers_like_ours() -> None:
    world = generate_world(300)
    wm = world.wm
    base = RdflibBaseline(wm)
    assert set(base.instances_of(bench.INSTANCES_CLASS)) == set(wm.instances_of(bench.INSTANCES_CLASS))
    assert set(base.relations_of(world.probe)) == {(r.predicate, r.object) for r in wm.relations_of(world.probe)}
    assert base.pose_of(world.probe).distance_to(wm.pose_of(world.probe))[0] < 1e-9
    # re-parent keeps the world pose on both sides and moves the edge
    target = world.big_parents[1]
    base.reparent(world.big, target)
    with wm.transaction() as tx:
        tx.reparent(world.big, target)
    d, a = base.pose_of(world.big).distance_to(wm.pose_of(world.big))
    assert d < 1e-9 and a < 1e-6
    assert ask(base, f"ASK {{ <{target}> skiros:contain <{world.big}> }}")
    assert not ask(base, f"ASK {{ <{world.big_parents[0]}> skiros:contain <{world.big}> }}")
    # adds put the same triples in both
    items = bench._new_parts(world, random.Random(1))[:12]
    base.add_parts(world.add_parent, items)
    with wm.transaction() as tx:
        for element, label, pose in items:
            tx.add_element("skiros:Part", id=element, label=label, parent=world.add_parent, pose=pose)
    for element, _, _ in items:
        assert base.pose_of(element).distance_to(wm.pose_of(element))[0] < 1e-9
    base.remove_elements([e for e, _, _ in items])
    assert ask(base, f"ASK {{ <{world.add_parent}> skiros:contain ?x }}")
    assert not ask(base, f"ASK {{ <{items[0][0]}> ?p ?o }}")


def test_bench_writes_metrics(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bench, "ADDS", 50)  # rdflib needs ~7 s for the real 1000 adds
    out = tmp_path / "m.json"
    metrics = run_wm_bench([300], repeats=5, json_out=out, baseline=True)
    data = json.loads(out.read_text())
    assert set(data) == {"metrics"}
    assert data["metrics"] == metrics
    check_metrics(data["metrics"], "300", 50, baseline=True)
    assert "reparent_10_desc_300" in metrics and "reparent_30_desc_300" in metrics
    assert "baseline_reparent_10_desc_300" in metrics and "baseline_reparent_30_desc_300" in metrics


def test_bench_without_baseline(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bench, "ADDS", 20)
    metrics = run_wm_bench([300], repeats=2, json_out=None, baseline=False)
    check_metrics(metrics, "300", 20, baseline=False)


@pytest.mark.slow
def test_bench_full(tmp_path: Path) -> None:
    out = tmp_path / "m.json"
    run_wm_bench([300], repeats=5, json_out=out, baseline=True)
    check_metrics(json.loads(out.read_text())["metrics"], "300", 1000, baseline=True)
