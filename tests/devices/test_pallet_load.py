"""Pallet loads only the simulator knows, parts found by perception, the simulated operator."""

from __future__ import annotations

import numpy as np
import pytest

from devices.operators import CallbackOperator, ScriptedOperator
from devices.sim import build_sim
from devices.sim.pallet_load import LoadItem, load_pallet, nearest_part, on_pallet, remove_part, true_part_pose
from devices.sim.robot import SimModelError
from skiros.cli.common import load_world
from skiros.device.interfaces import OperatorReport

LOAD = [
    {"template": "kit:alternator_model", "count": 3},
    {"template": "kit:compressor_model", "count": 1, "right": False},
]


@pytest.fixture
def loaded():
    wm = load_world("kitting_experiment.ttl")
    sim = build_sim(wm, "ur10", seed=4, cameras=False, pallet_load=LOAD, operator="auto")
    yield wm, sim
    sim.close()


def test_loaded_parts_rest_on_the_pallet_apart_and_unknown_to_the_world_model(loaded) -> None:
    wm, sim = loaded
    parts = sim.pallet_parts
    assert [p.right for p in parts].count(True) == 3 and [p.right for p in parts].count(False) == 1
    assert not list(wm.instances_of("skiros:Part"))  # the robot has to find them
    assert len(on_pallet(sim.world, parts, ":pallet")) == 4
    centres = [np.asarray(true_part_pose(sim.world, p).position) for p in parts]
    for i, a in enumerate(centres):
        for b in centres[i + 1 :]:
            assert np.linalg.norm(a[:2] - b[:2]) > 0.1
    sim.world.sync_from_world_model()  # the sync leaves bodies the world model does not know alone
    assert all(sim.world.bc.getBasePositionAndOrientation(p.body) for p in parts)
    assert len(on_pallet(sim.world, parts, ":pallet")) == 4


def test_a_part_found_by_perception_gets_no_second_body(loaded) -> None:
    wm, sim = loaded
    bodies = sim.world.bc.getNumBodies()
    truth = true_part_pose(sim.world, sim.pallet_parts[0])
    with wm.transaction() as tx:
        tx.add_element(
            "kit:Alternator",
            parent=":pallet",
            pose=wm.pose_of(":pallet").inverse() * truth,
            properties={
                "skiros:fromPerception": True,
                "skiros:sizeX": 0.14,
                "skiros:sizeY": 0.12,
                "skiros:sizeZ": 0.12,
            },
        )
    sim.world.sync_from_world_model()
    assert sim.world.bc.getNumBodies() == bodies


def test_the_simulated_operator_takes_the_reported_wrong_part_away(loaded) -> None:
    _, sim = loaded
    wrong = next(p for p in sim.pallet_parts if not p.right)
    where = tuple(true_part_pose(sim.world, wrong).position)
    answer = sim.operator.ask(OperatorReport("wrong_part", "a wrong part", None, where))
    assert answer == "continue" and wrong.removed and sim.operator.removed == [("wrong_part", wrong)]
    assert len(on_pallet(sim.world, sim.pallet_parts, ":pallet")) == 3
    assert nearest_part(sim.world, sim.pallet_parts, where) is not wrong


def test_too_many_parts_for_the_pallet_is_an_error_naming_it() -> None:
    wm = load_world("kitting_experiment.ttl")
    sim = build_sim(wm, "ur10", seed=0, cameras=False)
    try:
        with pytest.raises(SimModelError, match="do not fit on :pallet"):
            load_pallet(sim.world, ":pallet", [LoadItem("kit:alternator_model", 200)])
        with pytest.raises(SimModelError, match="unknown part template"):
            load_pallet(sim.world, ":pallet", [LoadItem("kit:no_such_model", 1)])
    finally:
        sim.close()


def test_scripted_and_callback_operators_answer_and_keep_the_reports() -> None:
    seen = []
    op = ScriptedOperator(answers=["abort"], on_report=seen.append)
    report = OperatorReport("empty_pallet", "the pallet is empty")
    assert op.ask(report) == "abort" and op.ask(report) == "continue" and seen == [report, report]
    assert CallbackOperator(lambda r: "abort").ask(report) == "abort"
    with pytest.raises(ValueError, match="not one of continue, abort"):
        CallbackOperator(lambda r: "maybe").ask(report)


def test_removed_parts_leave_the_simulation(loaded) -> None:
    _, sim = loaded
    part = sim.pallet_parts[1]
    remove_part(sim.world, part)
    remove_part(sim.world, part)  # twice is harmless
    assert part.removed and part.name not in sim.world.unmodeled
    assert part not in on_pallet(sim.world, sim.pallet_parts, ":pallet")
