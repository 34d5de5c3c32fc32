"""System test: the query machine scans one occluded plant and skill B finds the hidden truss."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from skiros.task import TaskManager
from skiros.task.yaml_document import TaskFileError
from tests.conftest import REPO

GH = "http://skiros.dev/ontology/greenhouse.owl#"


@pytest.mark.parametrize("seed", [0, 18])  # 18: B's first view shows two tomatoes of the truss, its ends past the leaf
def test_skill_b_finds_the_truss_hidden_behind_a_leaf(tmp_path: Path, seed: int) -> None:
    task = (REPO / "tasks" / "truss_scan.yaml").read_text()
    assert 'situation: "2.1"' in task  # the lowest truss behind a leaf
    path = tmp_path / "truss_scan.yaml"
    path.write_text(
        task.replace("scene: greenhouse_3truss.ttl", f"scene: {REPO / 'ontology/scenes/greenhouse_3truss.ttl'}")
    )
    tm, parsed = TaskManager.from_task_file(path, seed=seed, trace=False)
    try:
        report = tm.run(parsed, trace=False, timeout=300.0)
        assert report.ok, report.failure
        wm, sim = tm.wm, tm.simulation
        truth = {t.index: t.centre for t in sim.plant.truth()}
        hidden = next(t for t in sim.plant.truth() if t.occluded)
        assert hidden.index == 1
        # the task concluded, with every model truss anchored to a measurement on the right real truss
        assert wm.property(":plant", GH + "conclusion") == "resolved"
        anchored = {
            int(wm.property(t, GH + "trussOrder")): wm.pose_of(m).position
            for m in wm.instances_of(GH + "TrussMeasurement")
            for t in wm.related(m, "skiros:measurementOf")
        }
        assert set(anchored) == {1, 2, 3}
        for order, position in anchored.items():
            assert math.dist(position, truth[order]) < 0.06
        # skill B searched for the hidden truss (the searched regions are in the graph) and took extra views
        searched_for = {
            wm.ns.compact(t) for s in wm.instances_of(GH + "SearchedRegion") for t in wm.related(s, GH + "searchedFor")
        }
        assert ":truss_1" in searched_for
        assert wm.property(":plant", GH + "viewpointsTaken") > 4  # skill A takes 4
    finally:
        tm.close()


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_four_truss_plant_needs_only_its_scene(tmp_path: Path, seed: int) -> None:
    """Situation 4: the same task file and skills, the 4-truss prior; one truss hidden behind a leaf."""
    task = (REPO / "tasks" / "truss_scan.yaml").read_text()
    path = tmp_path / "truss_scan_4.yaml"
    path.write_text(
        task.replace(
            "scene: greenhouse_3truss.ttl", f"scene: {REPO / 'ontology/scenes/greenhouse_4truss.ttl'}"
        ).replace('situation: "2.1"', 'situation: "4"')
    )
    tm, parsed = TaskManager.from_task_file(path, seed=seed, trace=False)
    try:
        report = tm.run(parsed, trace=False, timeout=300.0)
        assert report.ok, report.failure
        wm, sim = tm.wm, tm.simulation
        truth = {t.index: t.centre for t in sim.plant.truth()}
        assert len(truth) == 4 and wm.property(":plant", GH + "conclusion") == "resolved"
        anchored = {
            int(wm.property(t, GH + "trussOrder")): wm.pose_of(m).position
            for m in wm.instances_of(GH + "TrussMeasurement")
            for t in wm.related(m, "skiros:measurementOf")
        }
        assert set(anchored) == {1, 2, 3, 4}
        assert all(math.dist(p, truth[o]) < 0.06 for o, p in anchored.items())
    finally:
        tm.close()


def _task(tmp_path: Path, plant: str, scene: str = "greenhouse_3truss.ttl") -> Path:
    task = (REPO / "tasks" / "truss_scan.yaml").read_text()
    assert 'plant: {situation: "2.1", realism: clean}' in task
    path = tmp_path / "truss_scan.yaml"
    path.write_text(
        task.replace("scene: greenhouse_3truss.ttl", f"scene: {REPO / 'ontology/scenes' / scene}").replace(
            'plant: {situation: "2.1", realism: clean}', f"plant: {plant}"
        )
    )
    return path


def test_a_plant_its_scene_does_not_describe_says_so(tmp_path: Path) -> None:
    """A truss count the scene contradicts is refused at the task file's line; trusses 40 cm apart on a
    plant type whose trusses are 18 ± 9 cm apart end the scan "contradicted", a failure, not undetermined."""
    with pytest.raises(TaskFileError, match="has 4 trusses but the scene's plant expects 3") as info:
        TaskManager.from_task_file(_task(tmp_path, '{situation: "1", trusses: 4}'), seed=0, trace=False)
    assert info.value.line is not None
    with pytest.raises(TaskFileError, match=r"simulation\.plant\.colour"):
        TaskManager.from_task_file(_task(tmp_path, '{situation: "1", colour: red}'), seed=0, trace=False)
    tm, parsed = TaskManager.from_task_file(_task(tmp_path, '{situation: "1", spacing: 0.4}'), seed=0, trace=False)
    try:
        report = tm.run(parsed, trace=False, timeout=300.0)
        assert not report.ok and "contradicted" in str(report.failure)
        assert tm.wm.property(":plant", GH + "conclusion") == "contradicted"
    finally:
        tm.close()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("situation", "seed"),
    # 2.3 seed 10: B's first view for the middle truss shows more of the lowest one, half hidden
    # after A, inside the predicted interval; B must look on rather than take it for the missing truss
    [("2.1", 3), ("2.3", 10)],
)
def test_the_realistic_plant_is_scanned_by_the_same_task(tmp_path: Path, situation: str, seed: int) -> None:
    """Ripening trusses, red clips and labels, partial leaves, uneven light and camera-pose error:
    the same task file and skills still anchor every truss to a measurement on it."""
    tm, parsed = TaskManager.from_task_file(
        _task(tmp_path, f'{{situation: "{situation}", realism: realistic}}'), seed=seed, trace=False
    )
    try:
        report = tm.run(parsed, trace=False, timeout=300.0)
        assert report.ok, report.failure
        truth = {t.index: t.centre for t in tm.simulation.plant.truth()}
        anchored = {
            int(tm.wm.property(t, GH + "trussOrder")): tm.wm.pose_of(m).position
            for m in tm.wm.instances_of(GH + "TrussMeasurement")
            for t in tm.wm.related(m, "skiros:measurementOf")
        }
        assert set(anchored) == {1, 2, 3} and all(math.dist(p, truth[o]) < 0.06 for o, p in anchored.items())
    finally:
        tm.close()
