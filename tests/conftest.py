"""Shared fixtures: paths of the shipped ontology and scenes, and a fresh kitting-lab world."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from skiros.world import WorldModel

REPO = Path(__file__).resolve().parents[1]
SCENES = REPO / "ontology" / "scenes"
KITTING_LAB = SCENES / "kitting_lab.ttl"
TUTORIAL_PLUGIN = REPO / "examples" / "tutorial_plugin"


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


@pytest.fixture(scope="session")
def tutorial_plugin_site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tutorial plugin pip-installed into a folder of its own (offline: no build isolation)."""
    target = tmp_path_factory.mktemp("site")
    install = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(TUTORIAL_PLUGIN),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert install.returncode == 0, install.stderr
    return target
