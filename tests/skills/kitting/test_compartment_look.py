"""A compartment the world model believes free but that holds a part (one that dropped out of
the fingers into it): the placement looks into it first, records what it saw and places into the
next one — it does not lower a part onto another (system test in the simulated lab)."""

from __future__ import annotations

import json
from pathlib import Path

from devices.sim.pallet_load import part_inside
from skiros.task.task_manager import TaskManager
from skiros.world.pose import Pose
from tests.skills.kitting.lab_task import write_lab_task


def test_a_part_lying_in_a_compartment_it_believes_free_is_seen_and_that_compartment_skipped(
    tmp_path: Path,
) -> None:
    path = write_lab_task(tmp_path, [{"template": "kit:alternator_model", "count": 3}], max_cycles=8, snapshot=False)
    tm, parsed = TaskManager.from_task_file(path, seed=5, trace=tmp_path / "trace.jsonl")
    try:
        sim, wm = tm.simulation, tm.wm
        dropped = sim.pallet_parts[0]  # fell into compartment a: only the simulator knows
        a = wm.pose_of(":compartment_a")
        floor = a.position[2] - float(wm.property(":compartment_a", "skiros:sizeZ")) / 2
        sim.world.set_body_pose(dropped.body, Pose((a.position[0], a.position[1], floor + dropped.size[2] / 2 + 0.01)))
        sim.clock.advance(1.0)
        assert part_inside(sim.world, dropped, ":compartment_a")
        report = tm.run(parsed)
        ends = [
            e for e in map(json.loads, (tmp_path / "trace.jsonl").read_text().splitlines()) if e["event"] == "skill_end"
        ]
        places = [e for e in ends if e["skill"] == "ks:PlacePart"]
        assert report.ok, [(e["skill"], e["message"]) for e in ends if e["status"] != "success"][-5:]
        # no placement went to compartment a; the first one looked into it and recorded what lay there
        assert [e["status"] for e in places] == ["success", "success"], [e["message"] for e in places]
        assert ":compartment_a holds something already" in places[0]["message"]
        assert all(e["params"].get("compartment") != ":compartment_a" for e in places)
        seen = [p for p in wm.children_of(":compartment_a") if wm.is_a(p, "skiros:Part")]
        assert len(seen) == 1 and wm.property(seen[0], "skiros:fromPerception") is True
        assert abs(wm.pose_of(seen[0]).position[0] - a.position[0]) < 0.05  # where it lies
        others = [p for p in sim.pallet_parts if p is not dropped]
        where = [[c for c in (":compartment_b", ":compartment_c") if part_inside(sim.world, p, c)] for p in others]
        assert sorted(w[0] for w in where if len(w) == 1) == [":compartment_b", ":compartment_c"], where
    finally:
        tm.close()
