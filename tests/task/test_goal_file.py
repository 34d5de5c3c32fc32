"""The ``goal:`` section of task files: its shape checked when the file is read, its names
checked against the world when it is planned, every error at the goal's own line."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from skiros.task import TaskFileError, TaskManager, load_task, parse_task
from skiros.task.planning.goal import Conjunction, Fact, GoalError, Negation, Quantified, Term
from tests.task.conftest import TASKS, line_of

GOAL_TASK = """\
name: goal task
scene: kitting_lab.ttl
robot: ":robot"
goal:
  - some: {alt: kit:Alternator}
    all:
      - relation: skiros:contain
        subject: ":compartment_a"
        object: $alt
  - relation: skiros:contain
    subject: ":compartment_b"
    object: ":compressor_1"
planning:
  skills: [common:WmPick, common:WmPlace]
"""


def test_the_example_goal_task_parses_into_goal_nodes() -> None:
    task = load_task(TASKS / "wm_goal.yaml")
    assert task.is_goal and task.tree is None and task.steps() == []
    assert task.planning == {
        "planner": "auto",
        "timeout": 10,
        "max_replans": 3,
        "skills": ["common:WmPick", "common:WmPlace"],
    }
    root = task.goal.root
    assert isinstance(root, Conjunction) and len(root.operands) == 3
    some, fact, negation = root.operands
    assert isinstance(some, Quantified) and some.quantifier == "some" and some.variables == (("alt", "kit:Alternator"),)
    inner = some.body.operands[0]
    assert inner == Fact("skiros:contain", "relation", Term(":compartment_a"), Term("alt", True))
    assert isinstance(fact, Fact) and fact.object == Term(":compressor_1")
    assert isinstance(negation, Negation) and isinstance(negation.operand, Quantified)
    assert inner.source.line == line_of((TASKS / "wm_goal.yaml").read_text(), 'subject: ":compartment_a"')


def parse_error(text: str) -> TaskFileError:
    with pytest.raises(TaskFileError) as info:
        parse_task(text, TASKS / "goal_test.yaml")
    return info.value


@pytest.mark.parametrize(
    ("old", "new", "needle", "words"),
    [
        (
            "      - relation: skiros:contain\n",
            "      - relations: skiros:contain\n",
            "relations:",
            "unknown key 'relations'",
        ),
        ("    all:\n", "    any:\n", "some: {alt", "some: binds variables of an all: list"),
        (
            "  - relation: skiros:contain\n    subject",
            "  - relation: skiros:contain\n    not: {}\n    subject",
            "not: {}",
            "exactly one of",
        ),
        ("some: {alt: kit:Alternator}", "some: {alt: 3}", "some: {alt", "must be text"),
    ],
    ids=["unknown key", "some without all", "two kinds", "class not text"],
)
def test_a_badly_shaped_goal_is_an_error_at_its_line(old: str, new: str, needle: str, words: str) -> None:
    text = GOAL_TASK.replace(old, new, 1)
    assert text != GOAL_TASK
    error = parse_error(text)
    assert error.line == line_of(text, needle), str(error)
    assert words in str(error) and str(error).startswith(f"{TASKS / 'goal_test.yaml'}:{error.line}: ")


def test_a_goal_with_a_sequence_or_planning_without_a_goal_is_refused() -> None:
    error = parse_error(GOAL_TASK + "sequence:\n  - skill: common:Wait\n")
    assert error.line == line_of(GOAL_TASK + "sequence:", "sequence:") and "not both" in str(error)
    text = "scene: kitting_lab.ttl\nsequence:\n  - skill: common:Wait\nplanning: {timeout: 3}\n"
    error = parse_error(text)
    assert error.line == 4 and "planning: options belong to a goal: task" in str(error)
    error = parse_error(GOAL_TASK.replace("planning:\n", "planning:\n  timeout: 0\n"))
    assert "timeout" in str(error) and "> 0" in str(error)


# -- names checked against the world (at planning time) ------------------------------------------
BAD_GOALS = [
    (
        "unknown relation",
        '    object: ":compressor_1"',
        '    object: ":compressor_1"',
        'relation: skiros:contain\n    subject: ":compartment_b"',
        'relation: skiros:containz\n    subject: ":compartment_b"',
        "skiros:containz",
        "unknown relation",
    ),
    (
        "wrong arity",
        '    object: ":compressor_1"\n',
        "",
        'relation: skiros:contain\n    subject: ":compartment_b"',
        None,
        'subject: ":compartment_b"',
        "takes 2 arguments",
    ),
    ("unknown object", "", "", 'object: ":compressor_1"', 'object: ":compressor_9"', "compressor_9", "no such element"),
    (
        "type mismatch",
        "",
        "",
        "some: {alt: kit:Alternator}",
        "some: {alt: skiros:Parameter}",
        "object: $alt",
        "type mismatch",
    ),
    ("unbound variable", "", "", "object: $alt", "object: $alternator", "object: $alternator", "not a bound variable"),
    (
        "unknown class",
        "",
        "",
        "some: {alt: kit:Alternator}",
        "some: {alt: kit:Alternatorr}",
        "some: {alt",
        "unknown class",
    ),
]


@pytest.mark.parametrize(("case", "o1", "n1", "o2", "n2", "needle", "words"), BAD_GOALS, ids=[b[0] for b in BAD_GOALS])
def test_a_goal_naming_unknown_or_mismatched_things_is_an_error_at_its_line(
    write_task: Callable[..., Path], case: str, o1: str, n1: str, o2: str, n2: str | None, needle: str, words: str
) -> None:
    text = GOAL_TASK
    if o1:
        text = text.replace(o1, n1, 1)
    if n2 is not None:
        text = text.replace(o2, n2, 1)
    assert text != GOAL_TASK
    path = write_task(text)
    tm, task = TaskManager.from_task_file(path, trace=False)
    with pytest.raises(GoalError) as info:
        tm.plan(task)
    error = info.value
    assert error.path == str(path)
    expected = line_of(text, needle)
    if case in ("unknown relation", "wrong arity"):  # a fact's errors point at the fact's first line
        expected = line_of(text, 'subject: ":compartment_b"') - 1
    assert error.line == expected, str(error)
    assert words in str(error) and str(error).startswith(f"{path}:{expected}: goal")
    with pytest.raises(GoalError):  # the same check guards a run: nothing runs
        tm.run(task)
    assert tm.wm.children_of(":compartment_a") == []


def test_planning_skills_that_no_manager_offers_are_an_error_at_their_line(write_task: Callable[..., Path]) -> None:
    text = GOAL_TASK.replace("[common:WmPick, common:WmPlace]", "[common:WmPick, common:WmPlacez]")
    path = write_task(text)
    tm, task = TaskManager.from_task_file(path, trace=False)
    with pytest.raises(TaskFileError) as info:
        tm.plan(task)
    assert info.value.line == line_of(text, "skills:") and "no skill manager offers the skill common:WmPlacez" in str(
        info.value
    )
