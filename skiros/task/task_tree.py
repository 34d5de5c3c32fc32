"""A task's behaviour tree: built from its spec with the task's rules, and explained when it fails.

:class:`TaskTreeBuilder` is the skill layer's :class:`~skiros.skill.TreeBuilder` adapted to
tasks: each skill runs with the context of the skill manager that offers it (its primitives,
its robot) on the task's clock, a skill several managers offer is resolved by the task (or
by the compound skill it expands in), and every error points at the line of its key in the
task file (:func:`locate_tree_error`). :func:`diagnose` says why a failed tree failed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import py_trees
from py_trees.common import Status as PtStatus

from skiros.core.clock import Clock
from skiros.skill.behaviour import Recorder, latest_failure
from skiros.skill.builder import SkillEntry, TreeBuilder, TreeError
from skiros.skill.decorators import RepeatUntil
from skiros.skill.result import FailureKind, SkillResult, Status
from skiros.skill.scope import Scope
from skiros.skill.skill import SkillContext
from skiros.skill.tree_spec import Node, SkillNode, Source
from skiros.task.dispatched_step import DispatchedSkillBehaviour
from skiros.task.skill_managers import DispatchingSkillManager, SkillManagerHandle
from skiros.task.task_file import Task, TaskSource
from skiros.world import WorldModel

#: ``resolve(name, task, prefer)``: the one skill ``name`` refers to, None if unknown
Resolve = Callable[[str, Task | None, str | None], SkillEntry | None]


@dataclass
class BuiltTask:
    """A task's tree, built and checked, ready to tick."""

    task: Task
    root: py_trees.behaviour.Behaviour
    scope: Scope
    clock: Clock
    period: float


class _LocatedTreeError(TreeError):
    """A TreeError already pointed at its line in the task file."""


class TaskTreeBuilder(TreeBuilder):
    """The skill layer's builder with four additions for tasks: each skill runs with the
    context of the manager that offers it (its primitives, its robot) on the task's clock; a
    skill of a manager in another process is a step that dispatches it there
    (:class:`~skiros.task.dispatched_step.DispatchedSkillBehaviour`); ambiguous skills are
    resolved by the task; and errors point at the line of the key."""

    def __init__(
        self,
        wm: WorldModel,
        managers: Sequence[SkillManagerHandle],
        resolve: Resolve,
        known: Callable[[], list[str]],
        task: Task,
        clock: Clock,
        recorder: Recorder,
    ) -> None:
        """``resolve(name, task, prefer)`` finds the one skill a name refers to (see
        :meth:`TaskManager.resolve <skiros.task.TaskManager.resolve>`); ``known`` lists every
        skill name, for hints."""
        self.resolve, self.task = resolve, task
        #: plugin name -> why a skill manager left its skills out (named when a task uses an unknown skill)
        self.left_out = {name: why for m in managers for name, why in getattr(m, "left_out", {}).items()}
        self.contexts = {m.subsystem: SkillContext(wm, clock, m.ctx.primitives, m.robot) for m in managers}
        self.dispatchers = {m.subsystem: m for m in managers if isinstance(m, DispatchingSkillManager)}
        default = SkillContext(wm, clock, None, managers[0].robot)
        super().__init__(
            self._lookup, default, recorder, known, context_for=lambda e: self.contexts.get(e.manager, default)
        )
        self._owners: list[str] = []

    def _lookup(self, name: str) -> SkillEntry | None:
        return self.resolve(name, self.task, self._owners[-1] if self._owners else None)

    def dispatched(
        self, entry: SkillEntry, name: str, given: dict[str, Any], remap: dict[str, str], scope: Scope
    ) -> py_trees.behaviour.Behaviour | None:
        manager = self.dispatchers.get(entry.manager)
        if manager is None:
            return None
        return DispatchedSkillBehaviour(name, manager, entry.description, self.ctx, given, remap, scope, self.recorder)

    def build(self, node: Node, scope: Scope) -> py_trees.behaviour.Behaviour:
        try:
            return super().build(node, scope)
        except _LocatedTreeError:
            raise
        except TreeError as exc:
            raise locate_tree_error(exc, node, self.task) from None

    def _skill(self, node: SkillNode, scope: Scope) -> py_trees.behaviour.Behaviour:
        entry = self._lookup(node.skill)  # compound skills' children resolve ambiguity like their parent
        if entry is None and self.left_out:
            why = "; ".join(f"plugin {name!r}: {reason}" for name, reason in self.left_out.items())
            raise TreeError(
                f"unknown skill '{node.skill}' (plugins left out because they failed to load: {why})",
                node.source,
                "skill",
            )
        if entry is not None:
            self._owners.append(entry.manager)
        try:
            return super()._skill(node, scope)
        finally:
            if entry is not None:
                self._owners.pop()


def locate_tree_error(exc: TreeError, node: Node, task: Task) -> TreeError:
    """``exc`` pointed at the line of its key in the task file (``sequence[1].params.target``)."""
    source = node.source
    if exc.source is None or exc.source is source:
        if isinstance(source, TaskSource):
            line, where = source.locate(exc.key)
            reason = exc.reason
            variable = node.remap.get(exc.key) if isinstance(node, SkillNode) and exc.key else None
            if variable is not None and task.params.get(variable) is not None:
                var_line, _ = task.locate(f"params.{variable}")
                at = f", line {var_line}" if var_line else ""
                reason += f" (task variable '{variable}' = {task.params[variable]!r} is set under params:{at})"
            return _LocatedTreeError(f"{where}: {reason}", Source(source.path, line), exc.key)
        return _LocatedTreeError(exc.reason, source, exc.key)
    label = node.skill if isinstance(node, SkillNode) else node.kind
    if isinstance(source, TaskSource):
        return _LocatedTreeError(
            f"{source.where}: in the expansion of {label}: {exc.reason}", Source(source.path, source.line), exc.key
        )
    return _LocatedTreeError(f"in the expansion of {label}: {exc}", source, exc.key)


def diagnose(root: py_trees.behaviour.Behaviour, since: int = 0) -> SkillResult | None:
    """Why a failed tree failed: a ``repeat_until`` that gave up, else the skill layer's
    explanation (the latest failed skill run since ``since``, a child's cause before its
    compound skill, timeouts as TIMEOUT)."""
    for node in root.iterate():
        if isinstance(node, RepeatUntil) and node.status == PtStatus.FAILURE:
            last = latest_failure(node.decorated, since) if node.decorated.status == PtStatus.FAILURE else None
            message = node.feedback_message or "gave up"
            return SkillResult(
                node.name,
                Status.FAILURE,
                last.kind if last else FailureKind.EXECUTION,
                f"{message}; the last run failed: {last}" if last else message,
                last.condition if last else None,
                last.elements if last else (),
            )
    return latest_failure(root, since)
