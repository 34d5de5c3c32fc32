"""Parent rules (``skiros:allowedParent``, declared in the ontology): a write that puts a node
under a parent its class does not allow is rolled back with a message naming the rule; the rules
are inherited, follow a parent that is re-typed, and hold only where the ontology declares them."""

from __future__ import annotations

import pytest

from skiros.world import Ontology, Pose, SanityCheckError, WorldModel
from skiros.world.ontology import core_ontology_dir


def test_a_grasp_under_a_storage_is_rolled_back_naming_the_rule(site: WorldModel) -> None:
    before = sorted(site._index.triples())
    with pytest.raises(SanityCheckError) as caught:
        with site.transaction() as tx:
            tx.reparent(":box_grasp", ":slot_1")
    assert caught.value.check == "parent"
    assert "parent rule of skiros:Grasp" in str(caught.value) and "aimm:PhysicalBody" in str(caught.value)
    assert ":slot_1" in str(caught.value)
    assert sorted(site._index.triples()) == before
    assert site.parent_of(":box_grasp") == site.iri(":box")


@pytest.mark.parametrize(
    ("cls", "parent"),
    [
        ("skiros:FiducialMarker", ":rover"),  # a marker belongs to a physical body
        ("skiros:Storage", ":slot_0_approach"),  # a storage to a body or a robot
        ("skiros:ManipulatorApproach", ":lander"),  # an approach to a grasp or a storage
        ("aimm:EndEffector", ":lander"),  # an end effector to the robot
        ("aimm:SamplingPoint", ":slot_1"),
    ],
)
def test_each_node_type_is_refused_under_a_parent_it_may_not_have(site: WorldModel, cls: str, parent: str) -> None:
    with pytest.raises(SanityCheckError, match="parent rule"):
        with site.transaction() as tx:
            tx.add_element(cls, id=":new", parent=parent)
    assert not site.exists(":new")


def test_allowed_parents_are_accepted(site: WorldModel) -> None:
    with site.transaction() as tx:
        tx.add_element("skiros:Storage", id=":on_rover", parent=":rover")  # a storage on a robot
        tx.add_element("skiros:ManipulatorApproach", id=":a", parent=":box_grasp")
        tx.add_element("skiros:FiducialMarker", id=":rock_tag", parent=":rock")  # Rock is a PhysicalBody
    assert site.parent_of(":rock_tag") == site.iri(":rock")


def test_retyping_a_parent_out_of_what_its_children_need_is_refused(site: WorldModel) -> None:
    with pytest.raises(SanityCheckError, match=r"parent rule of skiros:(Grasp|FiducialMarker)"):
        with site.transaction() as tx:
            tx.remove_triple(":box", "rdf:type", "aimm:PayloadBox")
            tx.add_triple(":box", "rdf:type", "skiros:Robot")
    assert site.is_a(":box", "aimm:PayloadBox")


def test_a_dependency_group_moves_bodies_with_cyclic_support_together(site: WorldModel) -> None:
    with site.transaction() as tx:
        tx.add_element("aimm:DependencyGroup", id=":bridge", parent=":lander_site", pose=Pose((3.0, 0.0, 0.0)))
        for name, x, z in (("left", -0.5, 0.15), ("right", 0.5, 0.15), ("board", 0.0, 0.32)):
            tx.add_element("aimm:PhysicalBody", id=f":{name}", parent=":bridge", pose=Pose((x, 0.0, z)))
    with site.transaction() as tx:
        tx.set_pose(":bridge", Pose((4.0, 0.0, 0.0)))
    assert site.pose_of(":board").position == pytest.approx((14.0, 0.0, 0.32))
    assert site.pose_of(":left").position == pytest.approx((13.5, 0.0, 0.15))


def test_without_the_aimm_ontology_no_rule_applies() -> None:
    wm = WorldModel(Ontology.load())
    with wm.transaction() as tx:
        tx.add_element("skiros:Storage", id=":s")
        tx.add_element("skiros:Grasp", id=":g", parent=":s")  # nothing forbids it in the core alone
    assert wm.parent_of(":g") == wm.iri(":s")
    assert Ontology.load([core_ontology_dir() / "aimm.owl"]).parent_rules  # the rules live in aimm.owl
