"""A task written back as YAML (:func:`skiros.task.task_dump.dump_task`) parses to the same task
(issue 16 item 1): every shipped task file, and any tree of the shapes a task file has."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from skiros.skill.tree_spec import CompositeNode, Node, SkillNode
from skiros.task import Task, load_task, parse_task
from skiros.task.task_dump import dump_task
from skiros.world.scene_io import scene_path
from tests.task.conftest import TASKS

SCENE = scene_path("kitting_lab.ttl")
VARIABLES = ("part", "gripper", "place")


def shape(node: Node | None) -> Any:
    """A node without where it was written."""
    if node is None:
        return None
    if isinstance(node, SkillNode):
        return ("skill", node.skill, node.params, node.remap, node.label)
    return (node.kind, node.options, node.label, [shape(c) for c in node.children])


def unsourced(value: Any) -> Any:
    """A goal (dataclasses all the way down) without where its parts were written."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (
            type(value).__name__,
            *(unsourced(getattr(value, f.name)) for f in dataclasses.fields(value) if f.name not in ("source", "path")),
        )
    if isinstance(value, tuple | list):
        return tuple(unsourced(v) for v in value)
    return value


def same_task(a: Task, b: Task) -> None:
    assert shape(a.tree) == shape(b.tree)
    assert (a.params, a.aliases, a.planning) == (b.params, b.aliases, b.planning)
    assert unsourced(a.goal) == unsourced(b.goal)
    assert (a.name, a.description, a.scene, a.robot, a.subsystem, a.clock, a.rate) == (
        b.name,
        b.description,
        b.scene,
        b.robot,
        b.subsystem,
        b.clock,
        b.rate,
    )
    assert (a.managers, a.simulation) == (b.managers, b.simulation)


@pytest.mark.parametrize("path", sorted(TASKS.glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_task_file_is_the_same_task_after_dumping_and_reloading(path: Path, tmp_path: Path) -> None:
    task = load_task(path)
    again = parse_task(dump_task(task), tmp_path / path.name)
    same_task(task, again)


def test_a_goal_built_in_python_has_no_text_to_write() -> None:
    task = load_task(TASKS / "wm_goal.yaml")
    task.document = None
    with pytest.raises(ValueError, match="a goal built in Python"):
        dump_task(task)


text = st.text(st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")), max_size=8)
step_values = st.one_of(st.booleans(), st.integers(-1000, 1000), st.floats(allow_nan=False, allow_infinity=False), text)
values = st.one_of(st.none(), step_values)  # a task variable may be null ("a skill fills it in"); a step's value not
names = st.from_regex(r"[a-z][a-z0-9_]{0,6}", fullmatch=True)
labels = st.one_of(st.none(), text)


@st.composite
def skill_nodes(draw: st.DrawFn) -> SkillNode:
    params = draw(st.dictionaries(names, step_values, max_size=3))
    remap = draw(st.dictionaries(names.filter(lambda n: n not in params), st.sampled_from(VARIABLES), max_size=2))
    name = draw(st.sampled_from(["common:Wait", "common:WmPick", "ks:PickPart", "t:Anything"]))
    return SkillNode(name, params, remap, draw(labels))


def composites(children: st.SearchStrategy[Node]) -> st.SearchStrategy[Node]:
    many = st.lists(children, min_size=1, max_size=3)
    return st.one_of(
        st.builds(lambda c, m, lab: CompositeNode("sequence", c, {"memory": m}, lab), many, st.booleans(), labels),
        st.builds(lambda c, m, lab: CompositeNode("selector", c, {"memory": m}, lab), many, st.booleans(), labels),
        st.builds(
            lambda c, p, lab: CompositeNode("parallel", c, {"policy": p}, lab),
            many,
            st.sampled_from(["all", "one"]),
            labels,
        ),
        st.builds(
            lambda c, n, lab: CompositeNode("retry", [c], {"attempts": n}, lab), children, st.integers(1, 5), labels
        ),
        st.builds(
            lambda c, s, lab: CompositeNode("timeout", [c], {"seconds": s}, lab),
            children,
            st.floats(0.01, 100.0),
            labels,
        ),
        st.builds(lambda c, lab: CompositeNode("no_fail", [c], {}, lab), children, labels),
        st.builds(
            lambda c, u, m, lab: CompositeNode("repeat_until", [c], {"until": u, "max_repeats": m}, lab),
            children,
            st.sampled_from(["failure", "success"]),
            st.one_of(st.none(), st.integers(1, 50)),
            labels,
        ),
    )


trees = st.recursive(skill_nodes(), composites, max_leaves=8)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tree=trees, variables=st.fixed_dictionaries({v: values for v in VARIABLES}))
def test_any_tree_of_task_file_shapes_is_the_same_after_dumping_and_reloading(tree: Node, variables: dict) -> None:
    task = Task("prop", tree=tree, params=variables, scene=SCENE, robot=":robot", rate=20.0)
    again = parse_task(dump_task(task), "prop.yaml")
    assert shape(again.tree) == shape(tree)
    assert again.params == variables and again.scene == SCENE and again.rate == 20.0
