"""The kitting skills in the simulated lab: detect, localize and verify, pick (system test)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import yaml

from devices.sim.pallet_load import true_part_pose
from skiros.task.task_manager import TaskManager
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


def test_the_robot_finds_localizes_and_picks_a_part_it_did_not_know(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # the trajectory library and the part models go to ./out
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
