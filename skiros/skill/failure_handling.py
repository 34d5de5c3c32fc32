"""Who handles a failure in a behaviour tree: the composite or decorator that turns it into a choice.

A skill that fails is not always a failure of the task: a selector tries its next branch, a
``repeat_until {until: failure}`` ends its loop (the check "is there more to do?" said no), a
``no_fail`` carries on. :func:`failure_handler` walks up from a failed node through the
behaviours that pass a failure on (sequences, parallels, timeouts, compound skills) to the
first one that decides on it, so the trace and the CLI can tell "the tree asked and the answer
was no" from "something went wrong". A ``retry`` or a ``repeat_until {until: success}`` runs
the child again: the failure was real, it is not an answer, and nothing handles it here.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import py_trees
from py_trees.common import Status as PtStatus

from skiros.skill.behaviour import SkillRunner
from skiros.skill.decorators import RepeatUntil


class HandlerKind(StrEnum):
    SELECTOR = "selector"  # the selector moved past the failed branch to its next one
    REPEAT_UNTIL = "repeat_until"  # the loop's "until failure" condition was answered
    NO_FAIL = "no_fail"  # the failure was turned into success


@dataclass(frozen=True)
class Handler:
    """The behaviour that decides on a failure: its kind and its name in the tree."""

    kind: HandlerKind
    node: str

    def describe(self) -> str:
        """``the selector 'outcome'``, ``the repeat_until 'cycles'``, ``the no_fail 'kit full?'``."""
        return f"the {self.kind.value} '{self.node}'"


def failure_handler(node: py_trees.behaviour.Behaviour | SkillRunner) -> Handler | None:
    """The composite or decorator that handles a failure of ``node`` as a choice, or None when the
    failure goes up to the root (or is retried: a real failure run again)."""
    child, parent = node, node.parent
    while parent is not None:
        if isinstance(parent, py_trees.composites.Selector):
            if parent.children and parent.children[-1] is not child:
                return Handler(HandlerKind.SELECTOR, parent.name)
        elif isinstance(parent, py_trees.decorators.FailureIsSuccess):
            return Handler(HandlerKind.NO_FAIL, parent.name)
        elif isinstance(parent, RepeatUntil):
            return Handler(HandlerKind.REPEAT_UNTIL, parent.name) if parent.until is PtStatus.FAILURE else None
        elif isinstance(parent, py_trees.decorators.Retry):
            return None
        child, parent = parent, parent.parent
    return None
