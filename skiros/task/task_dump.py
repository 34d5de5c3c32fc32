"""Write a :class:`~skiros.task.task_file.Task` back as task-file YAML.

:func:`dump_task` is the inverse of :func:`~skiros.task.task_file.parse_task` up to spelling: the
text it writes parses back to the same tree (the same skills, parameters, remaps, composites,
options and labels, in the same order), the same task variables and the same settings. It writes
one spelling of each thing — a tree as ``tree:`` (a ``sequence:`` list becomes the sequence it
stands for), a step's ``$variable`` parameters under ``remap:``, every composite's options in full,
a literal text starting with ``$`` escaped as ``$$`` — so a task built in Python can be saved as a
file too. A goal task's goal is written as its file had it (a goal built in Python has no text:
:class:`ValueError`). Comments and key order of the original file are not kept.
"""

from __future__ import annotations

from typing import Any

import yaml

from skiros.skill.tree_spec import Node, SkillNode
from skiros.task.task_file import Task
from skiros.task.task_schema import LIST_COMPOSITES


def _literal(value: Any) -> Any:
    """A parameter value as the file spells it (``"$x"`` is written ``"$$x"``: not a reference)."""
    return "$" + value if isinstance(value, str) and value.startswith("$") else value


def node_data(node: Node) -> dict[str, Any]:
    """The task-file mapping of one tree node (a skill step or a composite)."""
    if isinstance(node, SkillNode):
        data: dict[str, Any] = {"skill": node.skill}
        if node.label is not None:
            data["label"] = node.label
        if node.params:
            data["params"] = {name: _literal(value) for name, value in node.params.items()}
        if node.remap:
            data["remap"] = dict(node.remap)
        return data
    children = [node_data(child) for child in node.children]
    if node.kind in LIST_COMPOSITES:
        body: dict[str, Any] = {"children": children, **node.options}
    else:
        (child,) = children
        body = {"child": child, **node.options}
    data = {node.kind: body}
    if node.label is not None:
        data["label"] = node.label
    return data


def task_data(task: Task) -> dict[str, Any]:
    """The task-file mapping of ``task`` (what :func:`dump_task` writes)."""
    data: dict[str, Any] = {"name": task.name}
    if task.description:
        data["description"] = task.description
    if task.scene is not None:
        data["scene"] = str(task.scene)
    if task.robot is not None:
        data["robot"] = task.robot
    if task.subsystem != "robot":
        data["subsystem"] = task.subsystem
    data["clock"], data["rate"] = task.clock, task.rate
    if task.managers:
        data["managers"] = dict(task.managers)
    if task.simulation is not None:
        data["simulation"] = dict(task.simulation)
    variables = {name: _literal(value) for name, value in task.params.items()}
    variables.update({alias: "$" + target for alias, target in task.aliases.items()})
    if variables:
        data["params"] = variables
    if task.goal is not None:
        written = task.document.data if task.document is not None else None
        if not isinstance(written, dict) or "goal" not in written:
            raise ValueError(f"task '{task.name}': a goal built in Python has no task-file text to write")
        data["goal"] = written["goal"]
        if task.planning:
            data["planning"] = dict(task.planning)
    elif task.tree is not None:
        data["tree"] = node_data(task.tree)
    return data


def dump_task(task: Task) -> str:
    """``task`` as task-file YAML text (see the module doc); parse it back with
    :func:`~skiros.task.task_file.parse_task`. A parameter value YAML cannot write (a Python object)
    raises :class:`ValueError` naming it."""
    try:
        return yaml.safe_dump(task_data(task), sort_keys=False, allow_unicode=True)
    except yaml.representer.RepresenterError as exc:
        raise ValueError(f"task '{task.name}': {exc.args[-1] if exc.args else exc} is not a YAML value") from None


__all__ = ["dump_task", "node_data", "task_data"]
