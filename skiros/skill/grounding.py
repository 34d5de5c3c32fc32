"""Parameter grounding: find values for inferred parameters in the world model.

Written by hand (no library does this): a depth-first search over candidates with
backtracking. For each unbound inferred parameter, candidates come from the
pre-conditions that can propose them given what is already bound (``Condition.candidates``),
intersected when several do, else from the instances of the parameter's class. After
each assignment every pre-condition whose parameters are all bound is evaluated; a
false one rejects the candidate and the next is tried. The result is deterministic:
candidates are tried in world-model order.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from skiros.skill.conditions import ConditionCheck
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
    description: SkillDescription, wm: WorldModel, given: Mapping[str, Any], *, limit: int = 100_000
) -> Grounding:
    """Assign every inferred parameter not in ``given`` so that all pre-conditions hold."""
    params = {k: v for k, v in given.items() if v is not None}
    free = [
        spec.name
        for spec in description.parameters.values()
        if spec.usage is ParameterUsage.INFERRED and spec.name not in params
    ]
    conditions = description.preconditions
    last: list[ConditionCheck | None] = [None]
    tried = [0]

    def bound(cond_params: tuple[str, ...], assignment: Mapping[str, Any]) -> bool:
        return all(p in assignment for p in cond_params)

    def consistent(assignment: dict[str, Any], newly: str | None) -> bool:
        for condition in conditions:
            names = condition.parameters()
            if (newly is None or newly in names) and bound(names, assignment):
                check = condition.evaluate(wm, assignment)
                if not check.holds:
                    last[0] = check
                    return False
        return True

    def candidates(name: str, assignment: dict[str, Any]) -> list[Any]:
        spec = description.parameters[name]
        proposals = [c.candidates(wm, assignment, name) for c in conditions if name in c.parameters()]
        proposals = [p for p in proposals if p is not None]
        if proposals:
            pool = list(dict.fromkeys(proposals[0]))
            for other in proposals[1:]:
                keep = set(other)
                pool = [c for c in pool if c in keep]
        elif spec.is_element:
            pool = wm.instances_of(spec.type)
        else:
            pool = [spec.default] if spec.default is not None else []
        if spec.is_element:
            pool = [c for c in pool if isinstance(c, str) and wm.exists(c) and wm.is_a(c, spec.type)]
        return pool

    def search(i: int, assignment: dict[str, Any]) -> dict[str, Any] | None:
        if i == len(free):
            return assignment
        name = free[i]
        for candidate in candidates(name, assignment):
            tried[0] += 1
            if tried[0] > limit:
                return None
            assignment[name] = candidate
            if consistent(assignment, name):
                found = search(i + 1, assignment)
                if found is not None:
                    return found
            del assignment[name]
        return None

    if not consistent(params, None):  # the given values alone already break a pre-condition
        return Grounding(None, last[0], last[0].message if last[0] else "", 0)
    result = search(0, dict(params))
    if result is None:
        what = ", ".join(free)
        reason = last[0].message if last[0] else f"no candidates of the right type for {what}"
        return Grounding(None, last[0], f"no values for {what} satisfy the pre-conditions: {reason}", tried[0])
    return Grounding(result, None, "", tried[0])
