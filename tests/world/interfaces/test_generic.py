"""The generic interface: nodes and edges told and asked, pair and triplet queries, every call logged with its caller."""

from __future__ import annotations

import pytest

from skiros.world import Pose, SanityCheckError, WorldModel
from skiros.world.interfaces import CallLog, GenericInterface


def test_nodes_are_added_moved_reparented_and_removed(site: WorldModel, log: CallLog) -> None:
    g = GenericInterface(site, caller="executive", log=log)
    node = g.add_node("aimm:PhysicalBody", ":lander_site", pose=Pose((1.0, 2.0, 0.0)), id=":crate")
    g.set_pose(node, Pose((1.5, 2.0, 0.0)))
    assert g.pose(node).position == pytest.approx((11.5, 2.0, 0.0))
    g.reparent(node, ":rover")
    assert site.parent_of(node) == site.iri(":rover")
    assert g.pose(node).position == pytest.approx((11.5, 2.0, 0.0))  # the world pose is kept
    assert g.get_node(node)["parent"] == site.iri(":rover")
    g.remove_node(node)
    assert not site.exists(node)
    assert [(c.caller, c.operation, c.kind) for c in log][:3] == [
        ("executive", "add_node", "tell"),
        ("executive", "set_pose", "tell"),
        ("executive", "pose", "ask"),
    ]


def test_a_refused_tell_is_not_logged_and_changes_nothing(site: WorldModel, log: CallLog) -> None:
    g = GenericInterface(site, caller="executive", log=log)
    with pytest.raises(SanityCheckError):
        g.reparent(":box_grasp", ":slot_1")
    assert len(log) == 0
    assert site.parent_of(":box_grasp") == site.iri(":box")


def test_pairs_and_triplets_follow_the_tree_and_their_conditions(site: WorldModel) -> None:
    g = GenericInterface(site)
    iri = site.iri
    assert g.pairs("skiros:Storage", "aimm:PayloadBox") == [(iri(":slot_0"), iri(":box"))]
    assert g.pairs("skiros:Robot", "skiros:Storage") == [(iri(":rover"), iri(":rover_slot"))]
    assert g.pairs("aimm:Lander", "skiros:Storage", child_where={"skiros:occupied": False}) == [
        (iri(":lander"), iri(":slot_1"))
    ]
    assert g.pairs("skiros:PhysicalObject", "skiros:FiducialMarker", scene=":far_site") == []
    assert g.triplets(("aimm:PhysicalBody", "skiros:Grasp", "skiros:ManipulatorApproach")) == [
        (iri(":box"), iri(":box_grasp"), iri(":box_grasp_approach"))
    ]
    with pytest.raises(ValueError, match="three classes"):
        g.triplets(("skiros:Storage", "skiros:Grasp"))
