"""Reservations: the elements a running skill uses are taken for its robot, so another robot leaves them alone.

A parameter marked ``skiros:parameterReserved true`` in a skill's description names an element
the skill takes for its robot while it runs (the part a pick is picking). When the skill starts,
the framework grounds its parameters and writes ``element skiros:reservedBy robot`` in one
transaction — the one that decides. On a world served to several processes that transaction is
one tell, and the server refuses the second of two tells that reserve the same element (it
changed since the version the second was computed on): of two robots racing for the last part
exactly one gets it; the other's start fails as a pre-condition, and its planner plans again
from a world in which the part is taken. The reservation is removed when the skill ends
(success, failure or preempt). While it holds:

* an element reserved by another robot is no candidate for a reserved parameter: each reserved
  parameter has the implicit pre-condition :class:`NotReservedByAnother`;
* the planner leaves it out of other robots' plans (:mod:`skiros.task.planning.pddl`).

A skill run by a manager without a robot reserves nothing. ``skiros:reservedBy`` is functional,
so the world model's sanity checks refuse an element reserved by two robots even in one process.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from skiros.skill.conditions import ConditionCheck, Params, SubjectCondition
from skiros.skill.description import SkillDescription
from skiros.world import WorldModel
from skiros.world import namespaces as ns
from skiros.world.errors import WorldModelError
from skiros.world.transaction import Transaction

log = logging.getLogger(__name__)

RESERVED_BY = ns.SKIROS + "reservedBy"


def reserver(wm: WorldModel, element: str) -> str | None:
    """The robot that has reserved ``element``, or None."""
    holders = wm.related(element, RESERVED_BY) if wm.exists(element) else []
    return holders[0] if holders else None


@dataclass(frozen=True)
class NotReservedByAnother(SubjectCondition):
    """The element bound to ``subject`` is free or reserved by ``robot`` itself."""

    robot: str | None = None

    def _holds_for(self, wm: WorldModel, subject: Any, params: Params) -> bool:
        holder = reserver(wm, subject) if isinstance(subject, str) else None
        return holder is None or holder == self.robot

    def _explain_for(self, wm: WorldModel, subject: Any, params: Params) -> ConditionCheck:
        holder = reserver(wm, subject)
        return self._fail(
            f"{wm.ns.compact(subject)} is reserved by {wm.ns.compact(holder or '')} (skiros:reservedBy)",
            subject,
            holder,
        )

    def describe(self) -> str:
        return self.label or f"{self.subject} is not reserved by another robot"


@dataclass(frozen=True)
class Reservation:
    """What one skill reserves, for which robot: its reserved parameters and their conditions."""

    robot: str
    parameters: tuple[str, ...]
    conditions: tuple[NotReservedByAnother, ...]

    @classmethod
    def of(cls, description: SkillDescription, robot: str | None) -> Reservation | None:
        """The reservation of a skill run for ``robot``; None when it reserves nothing."""
        names = tuple(name for name, spec in description.parameters.items() if spec.reserved)
        if robot is None or not names:
            return None
        return cls(robot, names, tuple(NotReservedByAnother(name, robot) for name in names))

    def take(self, wm: WorldModel, tx: Transaction, params: Mapping[str, Any]) -> tuple[str, ...]:
        """Reserve the elements of ``params`` not yet reserved by the robot, in ``tx`` (a transaction
        of ``wm``); the ones it took."""
        taken = []
        for name in self.parameters:
            element = params.get(name)
            if isinstance(element, str) and reserver(wm, element) != self.robot:
                tx.relate(element, RESERVED_BY, self.robot)
                taken.append(element)
        return tuple(taken)


def release(wm: WorldModel, robot: str, elements: Iterable[str]) -> bool:
    """Remove ``robot``'s reservations of ``elements`` in one transaction; False (logged) when the
    world refused it (a server gone: the reservations stay until someone releases them)."""
    try:
        with wm.transaction() as tx:
            for element in elements:
                if wm.exists(element) and wm.holds(element, RESERVED_BY, robot):
                    tx.unrelate(element, RESERVED_BY, robot)
    except WorldModelError as exc:
        log.warning("cannot release the reservations of %s on %s: %s", robot, ", ".join(elements), exc)
        return False
    return True


__all__ = ["RESERVED_BY", "NotReservedByAnother", "Reservation", "release", "reserver"]
