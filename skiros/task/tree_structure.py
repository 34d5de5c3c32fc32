"""A built behaviour tree as data: its nodes (ids, names, kinds, parameters, conditions) and
their statuses, for the trace's ``tree`` and ``status`` events (and so for monitors).

:func:`describe_tree` numbers the nodes in pre-order (the root is 0) and says for each its
parent, name, kind (``sequence``, ``selector``, ``parallel``, ``retry``, ``timeout``,
``no_fail``, ``repeat_until``, ``skill``, ``compound`` …), its options (memory, policy,
attempts…), and for a skill its class, given parameters, remaps, declared parameters and
pre-/hold-/post-conditions as sentences. :class:`StatusTracker` follows the nodes' statuses
tick by tick and returns only what changed (a list comparison per tick when nothing did).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import py_trees
from py_trees.common import Status as PtStatus

from skiros.skill.behaviour import CompoundSkillBehaviour, SkillRunner
from skiros.skill.decorators import ClockTimeout, RepeatUntil

#: the statuses of the trace: py_trees' INVALID is ``idle`` (not started, or reset)
STATUS_NAMES = {
    PtStatus.INVALID: "idle",
    PtStatus.RUNNING: "running",
    PtStatus.SUCCESS: "success",
    PtStatus.FAILURE: "failure",
}

Compact = Callable[[str], str]
ToJson = Callable[[Any], Any]


def preorder(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    """Every node of the tree, parents before their children, children in order."""
    nodes: list[py_trees.behaviour.Behaviour] = []
    stack = [root]
    while stack:
        node = stack.pop()
        nodes.append(node)
        stack.extend(reversed(node.children))
    return nodes


def _kind(node: py_trees.behaviour.Behaviour) -> tuple[str, dict[str, Any]]:
    if isinstance(node, CompoundSkillBehaviour):
        return "compound", {}
    if isinstance(node, SkillRunner):
        return "skill", {}
    if isinstance(node, py_trees.composites.Sequence):
        return "sequence", {"memory": bool(node.memory)}
    if isinstance(node, py_trees.composites.Selector):
        return "selector", {"memory": bool(node.memory)}
    if isinstance(node, py_trees.composites.Parallel):
        policy = "all" if isinstance(node.policy, py_trees.common.ParallelPolicy.SuccessOnAll) else "one"
        return "parallel", {"policy": policy}
    if isinstance(node, py_trees.decorators.Retry):
        return "retry", {"attempts": node.num_failures}
    if isinstance(node, ClockTimeout):
        return "timeout", {"seconds": node.seconds}
    if isinstance(node, RepeatUntil):
        until = "success" if node.until == PtStatus.SUCCESS else "failure"
        return "repeat_until", {"until": until, "max_repeats": node.max_repeats}
    if isinstance(node, py_trees.decorators.FailureIsSuccess):
        return "no_fail", {}
    return type(node).__name__.lower(), {}


def describe_node(
    node: py_trees.behaviour.Behaviour, index: int, parent: int | None, compact: Compact, to_json: ToJson
) -> dict[str, Any]:
    """One node as JSON (see the module docstring); ``to_json`` turns parameter values into JSON."""
    kind, options = _kind(node)
    record: dict[str, Any] = {"id": index, "parent": parent, "name": node.name, "kind": kind}
    if options:
        record["options"] = options
    if isinstance(node, SkillRunner):
        d = node.description
        record["skill"] = node.skill_name
        record["given"] = to_json(dict(node.given))
        record["remap"] = dict(node.remap)
        record["parameters"] = [
            {"name": p.name, "type": compact(p.type), "usage": p.usage.value} for p in d.parameters.values()
        ]
        record["conditions"] = {
            "pre": [c.describe() for c in d.preconditions],
            "hold": [c.describe() for c in d.holdconditions],
            "post": [c.describe() for c in d.postconditions],
        }
    return record


def describe_tree(
    root: py_trees.behaviour.Behaviour, compact: Compact, to_json: ToJson
) -> tuple[list[dict[str, Any]], list[py_trees.behaviour.Behaviour]]:
    """The nodes as JSON records (ids in pre-order) and the behaviours in the same order."""
    nodes = preorder(root)
    ids = {id(n): i for i, n in enumerate(nodes)}
    records = [
        describe_node(n, i, ids.get(id(n.parent)) if n.parent is not None else None, compact, to_json)
        for i, n in enumerate(nodes)
    ]
    return records, nodes


class StatusTracker:
    """The statuses of a tree's nodes, tick by tick: :meth:`changes` returns ``{id: status}`` for
    the nodes whose status changed since the last call (all non-idle ones on the first)."""

    def __init__(self, nodes: list[py_trees.behaviour.Behaviour]) -> None:
        self.nodes = nodes
        self._last = [PtStatus.INVALID] * len(nodes)

    def changes(self) -> dict[int, str]:
        now = [n.status for n in self.nodes]
        if now == self._last:
            return {}
        last, self._last = self._last, now
        return {i: STATUS_NAMES.get(s, "idle") for i, (s, t) in enumerate(zip(now, last, strict=True)) if s is not t}
