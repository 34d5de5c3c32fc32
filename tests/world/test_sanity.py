"""The sanity checks look at what a change touched — and still refuse every broken change: a
second value of a functional property, a statement outside its domain, an element re-typed out
of what its statements need, a second parent, no parent, a cycle, an edge to nothing. The
in-memory store catches up when it is read, a durable one at every commit, and loading a
scene leaves Python's garbage collector as it found it."""

from __future__ import annotations

import gc
from pathlib import Path

import pyoxigraph as ox
import pytest

from skiros.world import CycleError, Pose, SanityCheckError, WorldModel
from skiros.world import namespaces as ns
from skiros.world.errors import ParseError
from skiros.world.rdf_io import to_python
from skiros.world.store import WORLD_GRAPH, OxigraphStore

LAB = "http://skiros.dev/scenes/kitting_lab#"


def key(t: ox.Triple) -> tuple:
    """A triple by value (the store may write a number's lexical form differently)."""
    o = t.object
    return t.subject.value, t.predicate.value, o.value if isinstance(o, ox.NamedNode) else to_python(o)


def refused(wm: WorldModel, change, check: str) -> None:
    before = set(wm.world_triples())
    with pytest.raises(SanityCheckError) as caught:
        with wm.transaction() as tx:
            change(tx)
    assert caught.value.check == check, caught.value
    assert set(wm.world_triples()) == before  # rolled back


def test_a_change_to_some_statements_is_checked_for_them(lab: WorldModel) -> None:
    part = LAB + "alternator_1"
    with lab.transaction() as tx:
        idea = tx.add_element("skiros:Parameter", id=":idea")  # not a spatial thing
    refused(lab, lambda tx: tx.add_triple(part, ns.POSE_PROPERTIES[0], 0.5), "cardinality")  # a second x
    refused(lab, lambda tx: tx.set_property(idea, ns.POSE_PROPERTIES[0], 0.5), "domain")
    refused(lab, lambda tx: tx.set_property(part, ns.POSE_PROPERTIES[6], 2.0), "pose")  # not a unit quaternion
    refused(lab, lambda tx: tx.relate(part, "skiros:near", LAB + "nothing"), "reference")
    refused(lab, lambda tx: tx.relate(part, "skiros:near", idea), "range")


def test_a_change_to_the_tree_is_checked_where_it_moves_things(lab: WorldModel) -> None:
    part, pallet = LAB + "alternator_1", LAB + "pallet"
    refused(lab, lambda tx: tx.add_triple(LAB + "kitting_box", ns.CONTAIN, part), "tree")  # two parents
    refused(lab, lambda tx: tx.remove_triple(pallet, ns.CONTAIN, part), "tree")  # none
    with pytest.raises(CycleError):
        with lab.transaction() as tx:
            tx.remove_triple(LAB + "lab_cell", ns.CONTAIN, pallet)
            tx.add_triple(part, ns.CONTAIN, pallet)  # the pallet under its own part
    assert lab.parent_of(pallet) == LAB + "lab_cell"


def test_an_element_re_typed_is_checked_whole(lab: WorldModel) -> None:
    part = LAB + "alternator_1"

    def untype(tx) -> None:
        for t in lab._index.types[part]:
            tx.remove_triple(part, ns.RDF_TYPE, t)
        tx.add_triple(part, ns.RDF_TYPE, ns.SKIROS + "Parameter")  # not spatial: its pose and parent no longer fit

    refused(lab, untype, "domain")


def test_the_in_memory_store_catches_up_when_read(lab: WorldModel) -> None:
    part = LAB + "alternator_1"
    for i in range(40):  # moves back and forth: most of the record cancels out
        with lab.transaction() as tx:
            tx.reparent(part, LAB + ("compartment_a" if i % 2 == 0 else "pallet"))
    with lab.transaction() as tx:
        tx.set_label(part, "moved around")
    rows = lab.sparql(f"SELECT ?parent WHERE {{ ?parent skiros:contain <{part}> }}")
    assert [r["parent"] for r in rows] == [LAB + "pallet"]
    assert lab.sparql(f'ASK {{ <{part}> rdfs:label "moved around" }}')
    assert {key(t) for t in lab._store.triples(WORLD_GRAPH)} == {key(t) for t in lab.world_triples()}


def test_a_durable_store_gets_every_commit(tmp_path: Path) -> None:
    store = OxigraphStore(tmp_path / "store")
    wm = WorldModel(store=store)
    with wm.transaction() as tx:
        element = tx.add_element("skiros:Location", id=":here", pose=Pose((1.0, 0.0, 0.0)))
    assert any(t.subject.value == element for t in store.triples(WORLD_GRAPH))  # without a read through wm
    wm.close()


def test_loading_a_scene_leaves_the_garbage_collector_as_it_was(tmp_path: Path, lab: WorldModel) -> None:
    path = tmp_path / "lab.ttl"
    lab.save(str(path))
    bad = tmp_path / "bad.ttl"
    bad.write_text(path.read_text().replace("skiros:contain", "skiros:nosuchrelation", 1))
    for enabled in (True, False):
        (gc.enable if enabled else gc.disable)()
        try:
            assert len(WorldModel.from_scene(str(path))) == len(lab)
            with pytest.raises(ParseError, match="unknown property"):
                WorldModel.from_scene(str(bad))
            assert gc.isenabled() is enabled
        finally:
            gc.enable()
