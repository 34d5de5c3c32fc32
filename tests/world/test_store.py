"""The store is swappable: the same world on Oxigraph and on rdflib answers the same."""

from __future__ import annotations

import pytest

from skiros.world import OxigraphStore, Pose, RdflibStore, WorldModel
from tests.conftest import KITTING_LAB
from tests.world.test_transactions import snapshot, store_snapshot

QUERY = """
SELECT ?part ?mass WHERE {
  GRAPH <urn:skiros:graph:world> { ?part a ?c ; skiros:mass ?m }
  ?c rdfs:subClassOf* skiros:Part
  BIND(?m AS ?mass)
} ORDER BY ?part
"""


@pytest.mark.parametrize("store_type", [OxigraphStore, RdflibStore])
def test_same_answers_on_every_store(store_type) -> None:
    wm = WorldModel.from_scene(str(KITTING_LAB), store=store_type())
    with wm.transaction() as tx:
        tx.reparent(":alternator_1", ":gripper")
        tx.set_pose(":robot", Pose((1.0, 0.0, 0.0)))
    rows = wm.sparql(QUERY)
    assert [(wm.ns.compact(r["part"]), r["mass"]) for r in rows] == [
        (":alternator_1", 2.5),
        (":alternator_2", 2.5),
        (":alternator_3", 2.5),
        (":compressor_1", 3.0),
    ]
    assert wm.sparql("ASK { :gripper skiros:contain :alternator_1 }") is True
    assert store_snapshot(wm) == snapshot(wm)
