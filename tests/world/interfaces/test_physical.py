"""The physical interface: the collision world of a scene's concrete objects (the robot left
out on request), and the mass and centre of gravity of a subtree."""

from __future__ import annotations

import pytest

from skiros.world import Pose, WorldModel
from skiros.world.interfaces import CallLog, PhysicalInterface


def test_the_collision_world_holds_the_scenes_concrete_objects(site: WorldModel, log: CallLog) -> None:
    p = PhysicalInterface(site, caller="motion_planner", log=log)
    scene = {o.name: o for o in p.collision_world(scene=":lander_site", exclude=[":rover"])}
    assert set(scene) == {":lander_body", ":box"}  # the lander through its shape, the box as its own box
    assert scene[":lander_body"].body == site.iri(":lander")
    assert scene[":lander_body"].pose.position == pytest.approx((10.0, 0.0, 0.4))
    whole = {o.name for o in p.collision_world()}
    assert whole == {":lander_body", ":box", ":rock"}
    in_rover = {o.name: o for o in p.collision_world(scene=":lander_site", frame=":rover")}
    assert in_rover[":box"].pose.position == pytest.approx((-2.0, 0.0, 0.9))
    facts = [c.facts for c in log]
    assert facts[0]["searched_nodes"] < facts[1]["searched_nodes"] == facts[1]["state_nodes"]


def test_mass_and_centre_of_gravity_of_what_the_effector_carries(site: WorldModel) -> None:
    p = PhysicalInterface(site)
    assert p.mass_properties(":effector").mass == 0.0
    with site.transaction() as tx:
        tx.reparent(":box", ":effector", keep_world_pose=False)  # the box 0.1 m below the flange… as it was on the slot
        tx.add_element(
            "aimm:Tool", id=":shovel", parent=":effector", pose=Pose((0.0, 0.0, 0.3)), properties={"skiros:mass": 2.0}
        )
    m = p.mass_properties(":effector")
    assert m.mass == pytest.approx(4.0) and m.bodies == 2
    assert m.center == pytest.approx((0.0, 0.0, 0.2))  # (2 kg at z 0.1 + 2 kg at z 0.3) / 4 kg
    assert p.mass_properties(":effector", include_root=True).mass == pytest.approx(5.0)
