"""Goals that contradict themselves or cannot be reached are explained in the task's own terms:
the goal item, its key path and its line — not the planner's internal exception."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from skiros.task import TaskFileError, TaskManager
from skiros.task.planning.diagnosis import unreachable_items
from skiros.task.planning.executor import GoalStatus, PlanningOptions, goal_skills
from skiros.task.planning.goal import GoalError, resolve_goal
from tests.task.conftest import line_of

HEADER = """\
name: diagnosis
scene: kitting_lab.ttl
robot: ":robot"
planning:
  skills: [common:WmPick, common:WmPlace]
goal:
"""


@pytest.mark.parametrize(
    ("items", "second", "where"),
    [
        (
            '  - {relation: skiros:contain, subject: ":compartment_a", object: ":alternator_1"}\n'
            '  - not: {relation: skiros:contain, subject: ":compartment_a", object: ":alternator_1"}\n',
            "not:",
            "goal[1].not",
        ),
        (
            '  - {property: skiros:fromPerception, subject: ":alternator_1", value: true}\n'
            '  - all:\n      - {property: skiros:fromPerception, subject: ":alternator_1", value: false}\n',
            "value: false",
            "goal[1].all[0]",
        ),
    ],
)
def test_a_goal_that_contradicts_itself_names_both_items_and_lines(
    write_task: Callable[..., Path], items: str, second: str, where: str
) -> None:
    text = HEADER + items
    tm, task = TaskManager.from_task_file(write_task(text), trace=False)
    with pytest.raises(GoalError) as caught:
        resolve_goal(task.goal, tm.wm)
    error = caught.value
    assert error.line == line_of(text, second) and error.key == where
    assert f"{where}: the goal contradicts itself: goal[0] (line {line_of(text, '  - ')}) asks for " in str(error)
    with pytest.raises(GoalError, match="contradicts itself"):  # before any planner is called
        tm.plan(task)


def test_an_item_no_skill_can_change_is_named_with_its_line(write_task: Callable[..., Path]) -> None:
    text = (
        HEADER
        + '  - {relation: skiros:contain, subject: ":compartment_a", object: ":alternator_1"}\n'
        + '  - {property: skiros:fromPerception, subject: ":alternator_2", value: true}\n'
    )
    tm, task = TaskManager.from_task_file(write_task(text), trace=False)
    resolved = resolve_goal(task.goal, tm.wm)
    found = unreachable_items(resolved, goal_skills(tm, PlanningOptions.of(task), task), tm.wm)
    assert [item.text(tm.wm.ns.compact) for item in found] == [
        f"goal[1] (line {line_of(text, 'fromPerception')}): :alternator_2.skiros:fromPerception = true does not "
        "hold, and no plannable skill makes skiros:fromPerception true"
    ]
    report = tm.run(task)
    assert report.goal is not None and report.goal.status is GoalStatus.UNREACHABLE
    assert report.goal.result is not None
    assert (
        f"the goal cannot be reached from the current world: goal[1] (line {line_of(text, 'fromPerception')}): "
        ":alternator_2.skiros:fromPerception = true does not hold" in report.goal.result.message
    )
    with pytest.raises(TaskFileError, match=r"goal: no plan \(.*\): goal\[1\] \(line 8\): :alternator_2"):
        tm.build(task)  # skiros tree / validate of a goal task


def test_items_each_changeable_but_not_together_say_so(write_task: Callable[..., Path]) -> None:
    text = HEADER + '  - {relation: skiros:contain, subject: ":compartment_b", object: ":kitting_box"}\n'
    tm, task = TaskManager.from_task_file(write_task(text), trace=False)
    resolved = resolve_goal(task.goal, tm.wm)
    skills = goal_skills(tm, PlanningOptions.of(task), task)
    assert unreachable_items(resolved, skills, tm.wm) == []  # WmPlace makes contain true: not provably stuck
    report = tm.run(task)
    assert report.goal is not None and report.goal.status is GoalStatus.UNREACHABLE
    assert report.goal.result is not None
    assert (
        f"goal[0] (line {line_of(text, 'kitting_box')}): no sequence of the plannable skills makes :compartment_b "
        "skiros:contain :kitting_box hold" in report.goal.result.message
    )
