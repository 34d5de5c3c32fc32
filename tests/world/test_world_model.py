from __future__ import annotations

import pytest

from skiros.world import Pose, SanityCheckError, UnknownElementError, WorldModel
from skiros.world import namespaces as ns
from tests.conftest import KITTING_LAB


def test_scene_loads_with_types_labels_and_properties(lab: WorldModel) -> None:
    e = lab.element(":pallet")
    assert e.type == "http://skiros.dev/ontology/kitting.owl#Pallet"
    assert e.label == "pallet"
    assert e.property(ns.SKIROS + "mass") == 25.0
    assert e.parent == lab.iri(":lab_cell") and e.parent_relation == ns.CONTAIN
    assert lab.root == lab.iri(":world")


def test_instances_of_include_subclasses_and_can_be_limited_to_a_scene(lab: WorldModel) -> None:
    parts = set(lab.instances_of("skiros:Part"))
    assert parts == {lab.iri(f":alternator_{i}") for i in (1, 2, 3)} | {lab.iri(":compressor_1")}
    assert lab.instances_of("skiros:Part", direct=True) == []
    cameras = lab.instances_of("skiros:Camera", scene=":robot")
    assert len(cameras) == 4
    assert lab.instances_of("skiros:Camera", scene=":pallet") == []


def test_relations_follow_subproperties_symmetry_and_inverses(lab: WorldModel) -> None:
    children = {r.object for r in lab.relations_of(":robot", "skiros:frameParentOf")}
    assert lab.iri(":ur10") in children and lab.iri(":kitting_box") in children
    with lab.transaction() as tx:
        tx.relate(":alternator_1", "skiros:leftOf", ":alternator_2")
        tx.relate(":alternator_1", "skiros:near", ":alternator_2")
    assert lab.holds(":alternator_2", "skiros:rightOf", ":alternator_1")
    assert lab.holds(":alternator_2", "skiros:near", ":alternator_1")
    assert lab.related_to("skiros:leftOf", ":alternator_2") == [lab.iri(":alternator_1")]
    incoming = lab.relations_of(":alternator_2", direction="in")
    assert {r.predicate for r in incoming} == {ns.CONTAIN, ns.SKIROS + "leftOf", ns.SKIROS + "near"}


def test_add_element_defaults_to_the_root_and_gets_a_readable_id(empty: WorldModel) -> None:
    with empty.transaction() as tx:
        a = tx.add_element("kit:Alternator", label="a", pose=Pose((1.0, 2.0, 3.0)))
        b = tx.add_element("kit:Alternator")
    assert a.endswith("#Alternator-1") and b.endswith("#Alternator-2")
    assert empty.parent_of(a) == empty.root
    assert empty.pose_of(a).position == (1.0, 2.0, 3.0)


def test_non_spatial_elements_have_no_parent(empty: WorldModel) -> None:
    with empty.transaction() as tx:
        h = tx.add_element("skiros:Hypothesis")
    assert empty.parent_of(h) is None and empty.element(h).pose is None
    with pytest.raises(SanityCheckError, match="not a skiros:SpatialThing"):
        with empty.transaction() as tx:
            tx.add_element("skiros:Hypothesis", parent=empty.root)


def test_instantiate_copies_the_template_subtree(empty: WorldModel) -> None:
    with empty.transaction() as tx:
        part = tx.instantiate("kit:alternator_model", pose=Pose((0.5, 0.0, 0.1)))
    grasps = empty.children_of(part)
    assert len(grasps) == 2 and all(empty.is_a(g, "skiros:Grasp") for g in grasps)
    assert empty.related(part, "skiros:fromTemplate") == [empty.iri("kit:alternator_model")]
    assert empty.property(part, "skiros:mass") == 2.5
    top = next(g for g in grasps if "top" in empty.related(g, "skiros:fromTemplate")[0])
    assert empty.pose_of(top).position == pytest.approx((0.49, 0.0, 0.11))  # the grasp's offset in the part frame
    assert empty.property(top, "skiros:gripperWidth") == 0.13


def test_remove_element_detaches_and_refuses_orphans(lab: WorldModel) -> None:
    with lab.transaction() as tx:
        tx.relate(":alternator_1", "skiros:near", ":alternator_2")
    with pytest.raises(SanityCheckError, match="children"):
        with lab.transaction() as tx:
            tx.remove_element(":pallet")
    with lab.transaction() as tx:
        tx.remove_element(":alternator_2")
    assert not lab.exists(":alternator_2")
    assert lab.relations_of(":alternator_1", "skiros:near") == []
    with lab.transaction() as tx:
        tx.remove_element(":pallet", recursive=True)
    assert lab.instances_of("skiros:Part") == []


def test_unknown_names_are_reported(lab: WorldModel) -> None:
    with pytest.raises(UnknownElementError, match="nothing_here"):
        lab.element(":nothing_here")
    with pytest.raises(KeyError, match="unknown prefix 'nope:'"):
        lab.iri("nope:thing")
    with pytest.raises(SanityCheckError, match="did you mean"):
        with lab.transaction() as tx:
            tx.add_element("kit:Alternatr")
    with pytest.raises(SanityCheckError, match="unknown property"):
        with lab.transaction() as tx:
            tx.set_property(":pallet", "skiros:weight", 3.0)


def test_domain_and_range_are_enforced(lab: WorldModel) -> None:
    with pytest.raises(SanityCheckError) as info:
        with lab.transaction() as tx:
            tx.relate(":pallet", "skiros:hasSkill", ":robot")
    assert info.value.check in ("domain", "range")
    with pytest.raises(SanityCheckError, match="not a number"):
        with lab.transaction() as tx:
            tx.set_property(":pallet", "skiros:mass", "heavy")
    with pytest.raises(SanityCheckError, match="functional"):
        with lab.transaction() as tx:
            tx.add_property(":pallet", "skiros:mass", 3.0)


def test_sparql_sees_world_and_ontology(lab: WorldModel) -> None:
    # the union of all graphs includes the ontology's template individuals ...
    rows = lab.sparql("SELECT ?x WHERE { ?x a/rdfs:subClassOf* skiros:Part } ORDER BY ?x")
    assert lab.iri("kit:alternator_model") in [r["x"] for r in rows]
    # ... the world graph alone holds the scene
    rows = lab.sparql(
        "SELECT ?x WHERE { GRAPH <urn:skiros:graph:world> { ?x a ?c } ?c rdfs:subClassOf* skiros:Part } ORDER BY ?x"
    )
    assert [r["x"] for r in rows] == sorted(lab.instances_of("skiros:Part"))
    assert lab.sparql("ASK { :pallet skiros:mass ?m FILTER(?m > 20) }") is True
    from skiros.world import QueryError

    with pytest.raises(QueryError, match="SPARQL"):
        lab.sparql("SELECT WHERE {")


def test_two_world_models_live_side_by_side(lab: WorldModel) -> None:
    other = WorldModel.from_scene(str(KITTING_LAB))
    with lab.transaction() as tx:
        tx.remove_element(":table")
    assert other.exists(":table") and not lab.exists(":table")


def test_ranges_are_checked_for_new_edges_and_for_retyped_targets(lab: WorldModel) -> None:
    with pytest.raises(SanityCheckError) as info:
        with lab.transaction() as tx:
            tx.relate(":robot", "skiros:hasSkill", ":pallet")
    assert info.value.check == "range" and "skiros:Skill" in info.value.reason
    with lab.transaction() as tx:
        h = tx.add_element("skiros:Hypothesis")
        tx.add_element("skiros:Hypothesis", relations=[("skiros:alternativeOf", h)])
    with pytest.raises(SanityCheckError) as info:
        with lab.transaction() as tx:  # the edge pointing at h no longer fits its range
            tx.remove_triple(h, "rdf:type", "skiros:Hypothesis")
            tx.add_triple(h, "rdf:type", "skiros:Skill")
    assert info.value.check == "range"
