from __future__ import annotations

import math

import pytest

from skiros.world import Pose, WorldModel
from skiros.world.spatial_reasoner import (
    ABOVE,
    BEHIND,
    IN_FRONT_OF,
    INSIDE_OF,
    LEFT_OF,
    NEAR,
    ON_TOP_OF,
    RIGHT_OF,
    SpatialReasoner,
)


@pytest.fixture
def table_world(empty: WorldModel):
    size = {"skiros:sizeX": 1.0, "skiros:sizeY": 0.6, "skiros:sizeZ": 0.8}
    box = {"skiros:sizeX": 0.1, "skiros:sizeY": 0.1, "skiros:sizeZ": 0.1}
    with empty.transaction() as tx:
        table = tx.add_element("skiros:Table", pose=Pose((1.0, 0.0, 0.4)), properties=size)
        on = tx.add_element("skiros:Part", parent=table, pose=Pose((0.0, 0.2, 0.45)), properties=box)
        left = tx.add_element("skiros:Part", parent=table, pose=Pose((0.0, -0.2, 0.45)), properties=box)
        crate = tx.add_element(
            "skiros:Container",
            pose=Pose((3.0, 0.0, 0.25)),
            properties={"skiros:sizeX": 0.5, "skiros:sizeY": 0.5, "skiros:sizeZ": 0.5},
        )
        inside = tx.add_element("skiros:Part", parent=crate, pose=Pose((0.0, 0.0, -0.1)), properties=box)
        floating = tx.add_element("skiros:Part", pose=Pose((1.0, 0.0, 1.5)), properties=box)
    return empty, table, on, left, crate, inside, floating


def test_relations_from_poses_and_sizes(table_world) -> None:
    wm, table, on, left, crate, inside, floating = table_world
    r = SpatialReasoner()
    assert ON_TOP_OF in r.relations(wm, on, table) and ABOVE in r.relations(wm, on, table)
    assert INSIDE_OF in r.relations(wm, inside, crate) and ON_TOP_OF not in r.relations(wm, inside, crate)
    assert LEFT_OF in r.relations(wm, on, left) and RIGHT_OF in r.relations(wm, left, on)
    assert ABOVE in r.relations(wm, floating, table) and ON_TOP_OF not in r.relations(wm, floating, table)
    assert IN_FRONT_OF in r.relations(wm, table, crate) and BEHIND in r.relations(wm, crate, table)
    assert NEAR not in r.relations(wm, table, crate)
    assert NEAR in r.relations(wm, on, left) or math.dist(wm.pose_of(on).position, wm.pose_of(left).position) > 0.2


def test_rotated_elements_use_their_rotated_bounding_box(table_world) -> None:
    wm, table, *_ = table_world
    with wm.transaction() as tx:
        tx.set_pose(table, Pose.from_xyz_rpy(1.0, 0.0, 0.4, yaw=math.pi / 2))
    box = SpatialReasoner().box(wm, table)
    assert box.high[0] - box.low[0] == pytest.approx(0.6) and box.high[1] - box.low[1] == pytest.approx(1.0)


def test_asserting_replaces_previous_conclusions(table_world) -> None:
    wm, table, on, left, *_ = table_world
    spatial = wm.reasoner("spatial")
    spatial.assert_relations(wm, [table, on, left])
    assert wm.holds(on, "skiros:onTopOf", table)
    assert wm.holds(left, "skiros:rightOf", on)  # asserted as leftOf, found through the inverse
    with wm.transaction() as tx:
        tx.reparent(on, wm.root)
        tx.set_pose(on, Pose((5.0, 5.0, 0.05)))
    spatial.assert_relations(wm, [table, on, left])
    assert not wm.holds(on, "skiros:onTopOf", table)


def test_unknown_reasoner_is_named(lab: WorldModel) -> None:
    with pytest.raises(KeyError, match="registered: spatial"):
        lab.reasoner("spatial")
        lab.reasoner("temporal")
