"""Parameter grounding: find values for inferred parameters in the world model.

Written by hand (no library does this): a depth-first search over candidates with
backtracking. For each unbound inferred parameter, candidates come from the
pre-conditions that can propose them given what is already bound (``Condition.candidates``),
intersected when several do, else from the instances of the parameter's class. After
each assignment every pre-condition whose parameters are all bound is evaluated; a
false one rejects the candidate and the next is tried. A complete assignment must
satisfy every pre-condition, those about parameters left without a value included
(they fail with "has no value", which is what ``ParameterSpecifiedCondition`` is for).
The result is deterministic: candidates are tried in world-model order.

When no assignment exists, the failure names the condition that could not be met, not the
last candidate tried: the conditions whose proposals have nothing in common ("the doors that
connect :room_a and those that connect :room_c have none in common"), or the condition that
rejected the most candidates, with the candidates it rejected.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from skiros.skill.conditions import Condition, ConditionCheck
from skiros.skill.description import ParameterUsage, SkillDescription
from skiros.world import WorldModel


@dataclass(frozen=True)
class Grounding:
    """A complete assignment, or the reason there is none."""

    params: dict[str, Any] | None
    failure: ConditionCheck | None = None
    message: str = ""
    tried: int = 0


def ground(
    description: SkillDescription,
    wm: WorldModel,
    given: Mapping[str, Any],
    *,
    limit: int = 100_000,
    extra: Sequence[Condition] = (),
) -> Grounding:
    """Assign every inferred parameter not in ``given`` so that all pre-conditions hold.

    ``extra``: conditions the framework adds to the description's (a reserved element must not
    be reserved by another robot, :mod:`skiros.skill.reservations`), checked and searched alike."""
    params = {k: v for k, v in given.items() if v is not None}
    conditions = (*description.preconditions, *extra) if extra else description.preconditions
    free = [
        spec.name
        for spec in description.parameters.values()
        if spec.usage is ParameterUsage.INFERRED and spec.name not in params
    ]
    if not free:  # the common case: nothing to search, just check
        for condition in conditions:
            check = condition.evaluate(wm, params)
            if not check.holds:
                return Grounding(None, check, check.message, 0)
        return Grounding(params)
    return _Search(description, wm, conditions, free, limit).run(params)


class _Search:
    """The backtracking search of :func:`ground` (state kept here, not in closures)."""

    def __init__(
        self,
        description: SkillDescription,
        wm: WorldModel,
        conditions: Sequence[Condition],
        free: list[str],
        limit: int,
    ) -> None:
        self.description, self.wm, self.conditions, self.free, self.limit = description, wm, conditions, free, limit
        self.names = [c.parameters() for c in conditions]
        self.last: ConditionCheck | None = None
        #: (parameter, index of the condition) -> the candidates for the parameter it rejected
        self.rejected: dict[tuple[str, int], list[Any]] = {}
        #: the given values when a rejection was recorded (for the message)
        self.context: dict[tuple[str, int], dict[str, Any]] = {}
        #: the message of the last rejection, per key of ``rejected``
        self.why: dict[tuple[str, int], str] = {}
        #: why a parameter had no candidates at all (a condition proposed none, or proposals disagree)
        self.empty: ConditionCheck | None = None
        self.tried = 0
        self.gave_up = False

    def run(self, params: dict[str, Any]) -> Grounding:
        if not self.consistent(params, None):  # the given values alone already break a pre-condition
            check = self.last
            return Grounding(None, check, check.message if check else "", 0)
        result = self.search(0, dict(params))
        if result is not None:
            return Grounding(result, None, "", self.tried)
        what = ", ".join(self.free)
        check = None if self.gave_up else self.unmet()
        if self.gave_up:
            reason = f"gave up after {self.limit} candidates"
        elif check is not None:
            reason = check.message
        else:
            reason = f"no candidates of the right type for {what}"
        return Grounding(None, check, f"no values for {what} satisfy the pre-conditions: {reason}", self.tried)

    def unmet(self) -> ConditionCheck | None:
        """The condition that could not be met: the one that rejected the most candidates (with
        them), else the proposals that left a parameter without candidates, else the last failure."""
        if self.rejected:
            (name, index), values = max(self.rejected.items(), key=lambda item: len(item[1]))
            condition = self.conditions[index]
            short = self.wm.ns.compact
            tried = ", ".join(short(str(v)) for v in dict.fromkeys(values))
            given = self._given(condition, name, self.context[name, index])
            others = sum(len(v) for k, v in self.rejected.items() if k[0] == name) - len(values)
            if len(set(values)) == 1 and not others:  # one candidate, one reason: the check says it all
                return ConditionCheck(False, condition, self.why[name, index], (str(values[0]),))
            more = f"; {others} more failed other conditions" if others else ""
            message = (
                f"no candidate for '{name}' such that {condition.describe()}{given}: tried {tried}{more} "
                f"(the last: {self.why[name, index]})"
            )
            elements = tuple(dict.fromkeys(str(v) for v in values))
            return ConditionCheck(False, condition, message, elements)
        return self.empty or self.last

    def consistent(self, assignment: dict[str, Any], newly: str | None) -> bool:
        """Every pre-condition that reads ``newly`` (any, if None) and is fully bound holds."""
        for index, (condition, names) in enumerate(zip(self.conditions, self.names, strict=True)):
            if (newly is None or newly in names) and all(p in assignment for p in names):
                check = condition.evaluate(self.wm, assignment)
                if not check.holds:
                    self.last = check
                    if newly is not None:
                        self.rejected.setdefault((newly, index), []).append(assignment[newly])
                        self.context.setdefault((newly, index), {k: v for k, v in assignment.items() if k != newly})
                        self.why[newly, index] = check.message
                    return False
        return True

    def complete(self, assignment: dict[str, Any]) -> bool:
        """The pre-conditions about parameters that stayed unbound hold too."""
        for condition, names in zip(self.conditions, self.names, strict=True):
            if not all(p in assignment for p in names):
                check = condition.evaluate(self.wm, assignment)
                if not check.holds:
                    self.last = check
                    return False
        return True

    def candidates(self, name: str, assignment: dict[str, Any]) -> list[Any]:
        wm = self.wm
        spec = self.description.parameters[name]
        pool: list[Any] | None = None
        proposers: list[tuple[Condition, list[Any]]] = []
        for condition, names in zip(self.conditions, self.names, strict=True):
            if name not in names:
                continue
            proposal = condition.candidates(wm, assignment, name)
            if proposal is None:
                continue
            proposers.append((condition, list(dict.fromkeys(proposal))))
            if pool is None:
                pool = list(dict.fromkeys(proposal))
            else:
                keep = set(proposal)
                pool = [c for c in pool if c in keep]
            if not pool:  # this condition leaves nothing: alone, or together with the earlier ones
                self.empty = self._empty(proposers, name, assignment)
                self.last = self.empty
                return []
        if pool is None and spec.is_element:
            pool = wm.instances_of(spec.type)
        elif pool is None:
            pool = [spec.default] if spec.default is not None else []
        if spec.is_element:
            pool = [c for c in pool if isinstance(c, str) and wm.exists(c) and wm.is_a(c, spec.type)]
        return pool

    def _given(self, condition: Condition, name: str, assignment: dict[str, Any]) -> str:
        """`` (from = :room_a, to = :room_c)``: the bound parameters the condition reads besides ``name``."""
        bound = [p for p in condition.parameters() if p != name and p in assignment]
        given = ", ".join(f"{p} = {self.wm.ns.compact(str(assignment[p]))}" for p in bound)
        return f" ({given})" if given else ""

    def _empty(
        self, proposers: list[tuple[Condition, list[Any]]], name: str, assignment: dict[str, Any]
    ) -> ConditionCheck:
        """Why ``name`` has no candidates: the last proposing condition found none, or the
        proposals of several conditions have none in common."""
        condition, proposal = proposers[-1]
        if not proposal:
            message = f"no candidate for '{name}' such that {condition.describe()}"
            bound = [p for p in condition.parameters() if p != name and p in assignment]
            message += self._given(condition, name, assignment)
        else:
            conditions = [c for c, _ in proposers]
            bound = list(dict.fromkeys(p for c in conditions for p in c.parameters() if p != name and p in assignment))
            short = self.wm.ns.compact
            lists = "; ".join(f"{c.describe()} ({', '.join(short(str(v)) for v in found)})" for c, found in proposers)
            given = ", ".join(f"{p} = {short(str(assignment[p]))}" for p in bound)
            message = f"no candidate for '{name}' meets all of: {lists} — no element is in every list"
            message += f" ({given})" if given else ""
        return ConditionCheck(False, condition, message, tuple(str(assignment[p]) for p in bound))

    def search(self, i: int, assignment: dict[str, Any]) -> dict[str, Any] | None:
        if i == len(self.free):
            return assignment if self.complete(assignment) else None
        name = self.free[i]
        for candidate in self.candidates(name, assignment):
            self.tried += 1
            if self.tried > self.limit:
                self.gave_up = True
                return None
            assignment[name] = candidate
            if self.consistent(assignment, name):
                found = self.search(i + 1, assignment)
                if found is not None:
                    return found
                if self.gave_up:
                    return None
            del assignment[name]
        return None
