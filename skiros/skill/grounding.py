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
        if self.gave_up:
            reason = f"gave up after {self.limit} candidates"
        elif self.last is not None:
            reason = self.last.message
        else:
            reason = f"no candidates of the right type for {what}"
        return Grounding(None, self.last, f"no values for {what} satisfy the pre-conditions: {reason}", self.tried)

    def consistent(self, assignment: dict[str, Any], newly: str | None) -> bool:
        """Every pre-condition that reads ``newly`` (any, if None) and is fully bound holds."""
        for condition, names in zip(self.conditions, self.names, strict=True):
            if (newly is None or newly in names) and all(p in assignment for p in names):
                check = condition.evaluate(self.wm, assignment)
                if not check.holds:
                    self.last = check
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
        for condition, names in zip(self.conditions, self.names, strict=True):
            if name not in names:
                continue
            proposal = condition.candidates(wm, assignment, name)
            if proposal is None:
                continue
            if pool is None:
                pool = list(dict.fromkeys(proposal))
            else:
                keep = set(proposal)
                pool = [c for c in pool if c in keep]
            if not pool:  # this condition leaves nothing: it is the one that fails
                self.last = self._empty(condition, name, assignment)
                return []
        if pool is None and spec.is_element:
            pool = wm.instances_of(spec.type)
        elif pool is None:
            pool = [spec.default] if spec.default is not None else []
        if spec.is_element:
            pool = [c for c in pool if isinstance(c, str) and wm.exists(c) and wm.is_a(c, spec.type)]
        return pool

    def _empty(self, condition: Condition, name: str, assignment: dict[str, Any]) -> ConditionCheck:
        bound = [p for p in condition.parameters() if p != name and p in assignment]
        given = ", ".join(f"{p} = {self.wm.ns.compact(str(assignment[p]))}" for p in bound)
        message = f"no candidate for '{name}' such that {condition.describe()}" + (f" ({given})" if given else "")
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
