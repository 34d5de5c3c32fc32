"""A full kit reported to the simulated operator: the operator takes the kit away in the simulation, and the
robot's report skill — not the simulation — drops the kitted parts from the world model."""

from __future__ import annotations

from pathlib import Path

import yaml

from skiros.task.task_manager import TaskManager
from skiros.world.pose import Pose
from tests.conftest import REPO

TASK = {
    "name": "kit full",
    "scene": str(REPO / "ontology" / "scenes" / "kitting_experiment.ttl"),
    "robot": ":robot",
    "simulation": {"robot": "ur10", "cameras": False, "operator": "auto"},
    "rate": 20,
    "sequence": [
        {"skill": "ks:ReportToOperator", "params": {"kind": "kit_full", "pallet": ":pallet", "order": ":order"}}
    ],
}


def test_the_report_skill_drops_the_kitted_parts_and_the_simulation_writes_no_world(tmp_path: Path) -> None:
    path = tmp_path / "kit_full.yaml"
    path.write_text(yaml.safe_dump(TASK, sort_keys=False))
    tm, task = TaskManager.from_task_file(path, seed=0, trace=False)
    try:
        wm, sim = tm.wm, tm.simulation
        with wm.transaction() as tx:  # what perception and placing left in the kit
            for compartment in (":compartment_a", ":compartment_b"):
                part = tx.add_element("kit:Alternator", parent=compartment, pose=Pose((0.0, 0.0, 0.02)))
                tx.set_property(part, "skiros:fromPerception", True)
        revision = wm.revision
        assert sim.operator.empty_kit() == 0 and wm.revision == revision  # the simulated person writes no world
        report = tm.run(task)
        assert report.ok, report.failure
        compartments = [":compartment_a", ":compartment_b", ":compartment_c", ":compartment_d"]
        assert not [p for c in compartments for p in wm.children_of(c) if wm.is_a(p, "skiros:Part")]
        assert [r.kind for r in sim.operator.reports] == ["kit_full"]
    finally:
        tm.close()
