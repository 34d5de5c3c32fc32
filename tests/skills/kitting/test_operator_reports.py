"""Reports to the operator name what the robot found: the rejected candidate, whatever its rank."""

from __future__ import annotations

from pathlib import Path

import yaml

from devices.sim.pallet_load import on_pallet, part_inside, true_part_pose
from skiros.skill import skill
from skiros.task import Task, TaskManager
from skiros.world.pose import Pose
from tests.conftest import REPO

KS = "http://skiros.dev/ontology/skills/kitting.owl#"


def _lab(tmp_path: Path) -> TaskManager:
    task = {
        "name": "operator reports",
        "scene": str(REPO / "ontology" / "scenes" / "kitting_experiment.ttl"),
        "robot": ":robot",
        "simulation": {
            "robot": "ur10",
            "cameras": False,
            "operator": "auto",
            "pallet_load": [
                {"template": "kit:alternator_model", "count": 1},
                {"template": "kit:compressor_model", "count": 1, "right": False},
            ],
        },
        "sequence": [{"skill": "common:Wait", "params": {"duration": 0.0}}],
    }
    path = tmp_path / "reports.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    tm, _ = TaskManager.from_task_file(path, seed=0, trace=False)
    return tm


def test_the_wrong_part_reported_is_the_rejected_candidate_not_the_first(tmp_path: Path) -> None:
    tm = _lab(tmp_path)
    try:
        wm, sim = tm.wm, tm.simulation
        right = next(p for p in sim.pallet_parts if p.right)
        wrong = next(p for p in sim.pallet_parts if not p.right)
        pallet = wm.iri(":pallet")
        inverse = wm.pose_of(pallet).inverse()
        # what DetectParts and a LocalizePart that rejected the second candidate leave: the
        # right part ranked first (localized earlier, or a fetch bound to another candidate)
        with wm.transaction() as tx:
            for rank, part in enumerate((right, wrong)):
                centre = (inverse * true_part_pose(sim.world, part)).position
                candidate = tx.add_element(
                    "skiros:Measurement",
                    label=f"candidate {rank}",
                    parent=pallet,
                    pose=Pose(tuple(centre)),
                    properties={KS + "candidateRank": rank},
                )
                if part is wrong:
                    rejected = candidate
                    tx.set_property(candidate, "skiros:confidence", 0.5)
                    tx.set_property(candidate, KS + "wrongPart", True)
            tx.set_property(pallet, KS + "wrongPartFound", True)
        report = tm.run(
            Task("report", tree=skill(KS + "ReportToOperator", kind="wrong_part", pallet=":pallet")), trace=False
        )
        assert report.ok, report.failure
        # the operator took the wrong part away, not the right one ranked before it
        assert [(kind, p.name) for kind, p in sim.operator.removed] == [("wrong_part", wrong.name)]
        assert on_pallet(sim.world, sim.pallet_parts, ":pallet") == [right]
        assert not wm.exists(rejected) and wm.property(pallet, KS + "wrongPartFound") is False
    finally:
        tm.close()


def test_emptying_the_kit_takes_a_part_resting_askew_on_a_divider_too(tmp_path: Path) -> None:
    tm = _lab(tmp_path)
    try:
        wm, sim = tm.wm, tm.simulation
        part = next(p for p in sim.pallet_parts if p.right)
        # dropped across the divider of compartments A and C, tilted: in the kit, in no compartment
        a, c = (wm.pose_of(x).position for x in (":compartment_a", ":compartment_c"))
        on_divider = Pose(((a[0] + c[0]) / 2, (a[1] + c[1]) / 2, a[2] + 0.1)) * Pose.from_xyz_rpy(0, 0, 0, roll=0.4)
        sim.world.bc.resetBasePositionAndOrientation(part.body, on_divider.position, on_divider.orientation)
        sim.clock.advance(1.0)
        assert not any(part_inside(sim.world, part, x) for x in (":compartment_a", ":compartment_c"))
        assert sim.operator.empty_kit() == 1
        assert part.removed and [(kind, p.name) for kind, p in sim.operator.removed] == [("kit_full", part.name)]
    finally:
        tm.close()
