"""The cell plugin's tasks run to their end: the skill sequence and the goal."""

from pathlib import Path

import pytest

from skiros.task import TaskManager

TASKS = Path(__file__).resolve().parents[1] / "cell" / "tasks"
INSPECTED = "http://example.org/skiros/cell.owl#inspected"


@pytest.mark.parametrize("task_file", ["inspect.yaml", "inspect_goal.yaml"])
def test_every_part_ends_inspected(task_file: str, tmp_path: Path) -> None:
    tm, task = TaskManager.from_task_file(TASKS / task_file, seed=0, trace=tmp_path / "trace.jsonl")
    report = tm.run(task)
    assert report.ok, report.failure
    parts = tm.wm.instances_of("skiros:Part")
    assert len(parts) == 2
    assert all(tm.wm.property(part, INSPECTED) is True for part in parts)
