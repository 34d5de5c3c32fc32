"""The simulation cell (``ontology/scenes/sim_cell.ttl``) with a UR10 in PyBullet, and a helper
that runs one skill (or a sequence) as a task on the simulator's clock."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from skiros.skill import sequence, skill
from skiros.task import Task, TaskManager, TaskReport

TASK = """\
name: skill test
scene: sim_cell.ttl
robot: ":robot"
simulation: {robot: ur10, seed: 0, cameras: false}
sequence:
  - skill: common:Wait
    params: {duration: 0.0}
"""


@pytest.fixture
def cell(tmp_path: Path) -> Iterator[TaskManager]:
    """A task manager over the simulated cell (``tm.simulation`` is the SimRobot)."""
    path = tmp_path / "skill_test.yaml"
    path.write_text(TASK)
    tm, _ = TaskManager.from_task_file(path, seed=0, trace=False)
    yield tm
    tm.close()


def run(tm: TaskManager, *steps: tuple[str, dict], timeout: float = 30.0) -> TaskReport:
    """Run ``steps`` (skill name, parameters) in sequence; a typed report, never a crash."""
    tree = sequence(*(skill(name, **params) for name, params in steps))
    return tm.run(Task("steps", tree=tree), trace=False, timeout=timeout)
