"""The perception interface (marker geometry, the owner of a detected marker, detected poses told
back) and the decision-making interface (Fig. 5's lists, what a target stands on, expected results)."""

from __future__ import annotations

import pytest

from skiros.world import Pose, WorldModel
from skiros.world.errors import UnknownElementError
from skiros.world.interfaces import CallLog, DecisionInterface, PerceptionInterface


def test_marker_geometry_and_a_detection_told_back(site: WorldModel, log: CallLog) -> None:
    p = PerceptionInterface(site, caller="marker_detector", log=log)
    [tag] = p.marker_geometry(":box")
    assert (tag.family, tag.id, tag.size) == ("DICT_APRILTAG_36h11", 3, 0.08)
    assert tag.pose.position == pytest.approx((0.1, 0.0, 0.0))
    assert p.marker_owner("DICT_APRILTAG_36h11", 7).body == site.iri(":lander")
    with pytest.raises(UnknownElementError):
        p.marker_owner("DICT_APRILTAG_36h11", 99)
    assert {m.marker for m in p.markers(scene=":lander_site")} == {site.iri(":box_tag"), site.iri(":lander_tag")}
    p.tell_body_pose(":box", Pose((0.0, 0.0, 1.0)), ":rover")  # seen 1 m above the rover's origin
    assert site.pose_of(":box").position == pytest.approx((12.0, 0.0, 1.0))
    assert site.pose_of(":box_grasp").position == pytest.approx((12.0, 0.0, 1.1))  # what it carries moved with it
    assert log.tells()[-1].caller == "marker_detector"


def test_fig5_lists_and_an_expected_result(site: WorldModel, log: CallLog) -> None:
    d = DecisionInterface(site, caller="decision", log=log)
    iri = site.iri
    assert d.empty_storages(scene=":lander_site") == [iri(":rover_slot"), iri(":slot_1")]
    assert d.robot_storages(":rover") == [iri(":rover_slot")]
    assert d.marked_storages(empty=False) == [iri(":slot_0")]
    assert d.grasp_approaches(":box") == [(iri(":box_grasp"), iri(":box_grasp_approach"))]
    assert d.support_of(":box") == (iri(":slot_0"), iri(":lander"))
    d.expect_placed(":box", ":rover_slot")
    assert site.parent_of(":box") == iri(":rover_slot")
    assert site.property(":slot_0", "skiros:occupied") is False
    assert site.property(":rover_slot", "skiros:occupied") is True
    assert d.robot_storages(":rover", empty=True) == []
    assert d.support_of(":box") == (iri(":rover_slot"), iri(":rover"))
    assert [c.operation for c in log.tells()] == ["expect_placed"]
