"""The kitting skills in the simulated lab: detect, localize and verify, pick (system test)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from devices.sim.pallet_load import part_inside, true_part_pose
from skiros.skill import sequence, skill
from skiros.task import Task
from skiros.task.task_manager import TaskManager
from skiros.world.pose import Pose
from tests.conftest import REPO

TASK = {
    "name": "detect, localize, pick",
    "scene": str(REPO / "ontology" / "scenes" / "kitting_experiment.ttl"),
    "robot": ":robot",
    "simulation": {
        "robot": "ur10",
        "pallet_load": [{"template": "kit:alternator_model", "count": 2}],
        "operator": "auto",
    },
    "rate": 20,
    "params": {"part": None},
    "sequence": [
        {"skill": "ks:DetectParts", "params": {"camera": ":camera_left", "pallet": ":pallet"}},
        {
            "skill": "ks:LocalizePart",
            "params": {"camera": ":wrist_camera", "pallet": ":pallet", "order": ":order"},
            "remap": {"part": "part"},
        },
        {"skill": "ks:PickPart", "remap": {"part": "part"}},
    ],
}


def test_the_robot_finds_localizes_and_picks_a_part_it_did_not_know(tmp_path: Path) -> None:
    path = tmp_path / "pick.yaml"
    path.write_text(yaml.safe_dump(TASK, sort_keys=False))
    tm, task = TaskManager.from_task_file(path, seed=2, trace=tmp_path / "trace.jsonl")
    try:
        report = tm.run(task)
        ends = {
            e["skill"]: e
            for e in map(json.loads, (tmp_path / "trace.jsonl").read_text().splitlines())
            if e["event"] == "skill_end"
        }
        assert report.ok, {k: v["message"] for k, v in ends.items()}
        assert ends["ks:DetectParts"]["message"].startswith("2 candidates")
        wm, sim = tm.wm, tm.simulation
        held = [p for p in wm.children_of(":gripper") if wm.is_a(p, "skiros:Part")]
        assert len(held) == 1 and wm.property(held[0], "skiros:fromPerception") is True
        assert wm.property(held[0], "common:graspDetected") is None  # on the gripper, not the part
        assert wm.property(":gripper", "common:graspDetected") is True
        pallet_top = wm.pose_of(":pallet").position[2] + 0.075
        lifted = [p for p in sim.pallet_parts if true_part_pose(sim.world, p).position[2] > pallet_top + 0.15]
        assert len(lifted) == 1  # the real part left the pallet with the gripper
        # the localized pose (before the pick) was within millimetres and a few degrees of the truth
        assert float(wm.property(held[0], "skiros:confidence")) > 0.84
        est, true = wm.pose_of(held[0]), true_part_pose(sim.world, lifted[0])
        assert np.linalg.norm(np.subtract(est.position, true.position)) < 0.02
        assert math.degrees(est.distance_to(true)[1]) < 10.0
    finally:
        tm.close()


@pytest.mark.parametrize(
    ("post", "why"),
    [
        # a tall post past the pulley end, in the way of the whole gripper
        ((0.095, 0.02, 0.16), "the grasp is in collision"),
        # a low one, clear of the (closed) planning model, in the way of the opened fingers only
        ((0.09, -0.015, 0.09), "the opened fingers would touch :post"),
    ],
)
def test_a_part_whose_side_is_blocked_is_picked_from_the_top_and_released_over_the_rim(
    tmp_path: Path, post: tuple[float, float, float], why: str
) -> None:
    task = {**TASK, "sequence": TASK["sequence"][:2]}  # detect, localize
    task["simulation"] = {**TASK["simulation"], "pallet_load": [{"template": "kit:alternator_model", "count": 1}]}
    path = tmp_path / "localize.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    tm, parsed = TaskManager.from_task_file(path, seed=2, trace=tmp_path / "trace.jsonl")
    try:
        assert tm.run(parsed).ok
        wm, sim = tm.wm, tm.simulation
        part = next(p for p in wm.children_of(":pallet") if wm.is_a(p, "skiros:Part"))
        # a post where the side grasp's fingers would go (past the pulley end): only the top grasp is left
        x, z, height = post
        at = wm.pose_of(part) * Pose((x, 0.0, z))
        with wm.transaction() as tx:
            tx.add_element(
                "skiros:Table",
                id=":post",
                pose=Pose(tuple(at.position)),
                properties={"skiros:sizeX": 0.01, "skiros:sizeY": 0.05, "skiros:sizeZ": height},
            )
        sim.world.sync_from_world_model()
        steps = sequence(skill("ks:PickPart", part=part), skill("ks:PlacePart", part=part, order=":order"))
        report = tm.run(Task("pick and place", tree=steps), trace=tmp_path / "pick.jsonl")
        ends = {
            e["skill"]: e
            for e in map(json.loads, (tmp_path / "pick.jsonl").read_text().splitlines())
            if e["event"] == "skill_end"
        }
        assert report.ok, {k: v["message"] for k, v in ends.items()}
        assert "alternator_grasp_top" in ends["ks:PickPart"]["message"]
        assert f"alternator_grasp_side: {why}" in ends["ks:PickPart"]["message"]
        # its fingers span the compartment's 14 cm: released higher, and the part lies in the compartment
        assert "released" in ends["ks:PlacePart"]["message"] and "higher" in ends["ks:PlacePart"]["message"]
        assert part_inside(sim.world, sim.pallet_parts[0], ":compartment_a")
    finally:
        tm.close()
