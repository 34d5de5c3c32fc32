"""Shared fixtures: paths of the shipped ontology and scenes, and a fresh kitting-lab world."""

from __future__ import annotations

from pathlib import Path

import pytest

from skiros.world import WorldModel

REPO = Path(__file__).resolve().parents[1]
SCENES = REPO / "ontology" / "scenes"
KITTING_LAB = SCENES / "kitting_lab.ttl"


@pytest.fixture
def lab() -> WorldModel:
    """The kitting lab scene, loaded fresh for each test."""
    return WorldModel.from_scene(str(KITTING_LAB))


@pytest.fixture
def empty() -> WorldModel:
    """A world with only its root, on the core ontology plus kitting."""
    from skiros.world import Ontology

    return WorldModel(Ontology.load([REPO / "ontology" / "kitting.owl"]))


@pytest.fixture
def pick_place_trace(tmp_path: Path) -> list[dict]:
    """The trace events of ``tasks/wm_pick_place.yaml`` run with seed 3."""
    from skiros.task import TaskManager, read_trace

    tm, task = TaskManager.from_task_file(REPO / "tasks" / "wm_pick_place.yaml", seed=3, trace=tmp_path / "t.jsonl")
    report = tm.run(task)
    assert report.ok
    return read_trace(report.trace)
