"""The world model against the simulator's ground truth: what the robot holds, what is in the kit, where perceived parts are."""

from __future__ import annotations

import pytest

from devices.sim import build_sim
from devices.sim.agreement import disagreements
from devices.sim.pallet_load import true_part_pose
from skiros.cli.common import load_world
from skiros.world.pose import Pose

PERCEIVED = {"skiros:fromPerception": True, "skiros:sizeX": 0.1, "skiros:sizeY": 0.1, "skiros:sizeZ": 0.1}


@pytest.fixture
def lab():
    wm = load_world("kitting_experiment.ttl")
    sim = build_sim(wm, "ur10", seed=3, cameras=False, pallet_load=[{"template": "kit:alternator_model", "count": 2}])
    yield wm, sim
    sim.close()


def _perceive(wm, parent: str, pose: Pose, name: str) -> str:
    with wm.transaction() as tx:
        return tx.add_element("kit:Alternator", id=f":{name}", parent=parent, pose=pose, properties=PERCEIVED)


def test_a_world_model_that_claims_nothing_agrees(lab) -> None:
    wm, sim = lab
    assert disagreements(sim, wm) == []


def test_a_perceived_part_must_be_where_a_real_one_is(lab) -> None:
    wm, sim = lab
    pallet = wm.pose_of(":pallet")
    seen = _perceive(wm, ":pallet", pallet.inverse() * true_part_pose(sim.world, sim.pallet_parts[0]), "seen")
    assert disagreements(sim, wm) == []
    with wm.transaction() as tx:
        tx.set_pose(seen, pallet.inverse() * true_part_pose(sim.world, sim.pallet_parts[0]) * Pose((0.0, 0.3, 0.0)))
    (found,) = disagreements(sim, wm)
    assert ":seen is on :pallet by the world model" in found and "m away" in found


def test_what_the_gripper_holds_and_what_the_kit_holds_must_match(lab) -> None:
    wm, sim = lab
    _perceive(wm, ":gripper", Pose(), "held")
    (found,) = disagreements(sim, wm)
    assert "has :held in the gripper; it holds nothing" in found
    with wm.transaction() as tx:
        tx.remove_element(":held")
    part = sim.pallet_parts[1]
    top = wm.pose_of(":compartment_a") * Pose((0.0, 0.0, 0.0))
    sim.world.bc.resetBasePositionAndOrientation(part.body, top.position, true_part_pose(sim.world, part).orientation)
    sim.clock.advance(0.5)
    found = disagreements(sim, wm)
    assert any(":compartment_a holds 1 parts; the world model says 0" in f for f in found), found
