"""A declarative description of skill trees: what YAML task files and ``CompoundSkill.expand``
produce, and what the builder turns into py_trees behaviours.

``skill("common:Wait", duration=2.0)``, ``sequence(a, b)``, ``selector(a, b)``,
``parallel(a, b, policy="all")``, ``retry(a, attempts=3)``, ``timeout(a, seconds=5)``,
``no_fail(a)``, ``repeat_until(a, until="failure")``. ``remap={"child_param": "parent_key"}``
connects a child's parameter to a key of the enclosing scope.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

COMPOSITES = ("sequence", "selector", "parallel", "retry", "timeout", "no_fail", "repeat_until")


@dataclass
class Source:
    """Where a node was written (for error messages)."""

    path: str | None = None
    line: int | None = None

    def __str__(self) -> str:
        return f"{self.path}:{self.line}" if self.line else (self.path or "")


@dataclass
class SkillNode:
    skill: str
    params: dict[str, Any] = field(default_factory=dict)
    remap: dict[str, str] = field(default_factory=dict)
    label: str | None = None
    source: Source = field(default_factory=Source)


@dataclass
class CompositeNode:
    kind: str
    children: list[Node]
    options: dict[str, Any] = field(default_factory=dict)
    label: str | None = None
    source: Source = field(default_factory=Source)


Node = SkillNode | CompositeNode


def skill(name: str, *, remap: dict[str, str] | None = None, label: str | None = None, **params: Any) -> SkillNode:
    return SkillNode(name, dict(params), dict(remap or {}), label)


def sequence(*children: Node, memory: bool = True, label: str | None = None) -> CompositeNode:
    """Children in order; with ``memory`` a running child resumes, without it every tick starts over."""
    return CompositeNode("sequence", list(children), {"memory": memory}, label)


def selector(*children: Node, memory: bool = False, label: str | None = None) -> CompositeNode:
    """The first child that does not fail."""
    return CompositeNode("selector", list(children), {"memory": memory}, label)


def parallel(*children: Node, policy: str = "all", label: str | None = None) -> CompositeNode:
    """All children every tick; succeeds when ``all`` (or ``one``) succeeded, fails when any fails."""
    return CompositeNode("parallel", list(children), {"policy": policy}, label)


def retry(child: Node, attempts: int = 3, label: str | None = None) -> CompositeNode:
    return CompositeNode("retry", [child], {"attempts": attempts}, label)


def timeout(child: Node, seconds: float, label: str | None = None) -> CompositeNode:
    return CompositeNode("timeout", [child], {"seconds": seconds}, label)


def no_fail(child: Node, label: str | None = None) -> CompositeNode:
    return CompositeNode("no_fail", [child], {}, label)


def repeat_until(
    child: Node, until: str = "failure", max_repeats: int | None = None, label: str | None = None
) -> CompositeNode:
    """Run the child again and again until it ends with ``until`` (success or failure); then succeed."""
    return CompositeNode("repeat_until", [child], {"until": until, "max_repeats": max_repeats}, label)
