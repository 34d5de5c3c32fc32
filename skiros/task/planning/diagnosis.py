"""Why a goal cannot be reached, said in the task's own terms: its items and their lines.

When the planner proves a goal unreachable it says only that. :func:`unreachable_items` finds
the goal items that cannot come true, whatever the plan: an item that does not hold now and
none of whose facts any plannable skill changes in the direction the item needs (no skill's
post-condition makes ``lab:connects`` true, say). The check is sound — an item it names can
never hold — but not complete: when it names none, the items can each change, and only no
*sequence* of the skills reaches them all; :func:`explain_unreachable` then says so.

Direction is read from the goal in negation normal form: a fact under an even number of
``not`` needs a skill that makes it true, under an odd number one that makes it false. An
effect on a related relation (a sub- or super-property, the inverse) counts in both
directions, so no item is named that some skill might still reach.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from skiros.skill.conditions import PropertyCondition, RelationCondition
from skiros.task.planning.domain import PlanningSkills, effect_literals
from skiros.task.planning.goal import (
    Resolved,
    ResolvedAnd,
    ResolvedFact,
    ResolvedNot,
    ResolvedOr,
    ResolvedQuantified,
    describe,
    goal_holds,
    goal_items,
)
from skiros.world import Ontology, WorldModel


@dataclass(frozen=True)
class UnreachableItem:
    """A goal item that cannot come true: the item, and the predicates (with the direction each
    needed) that no plannable skill changes."""

    item: Resolved
    needs: tuple[tuple[str, bool], ...]

    def text(self, short: Callable[[str], str]) -> str:
        """``goal[0] (line 4): :door_ab lab:connects :room_c does not hold, and no plannable skill
        makes lab:connects true``."""
        source = getattr(self.item, "source", None)
        where = source.where if source is not None else "goal"
        line = f" (line {source.line})" if source is not None and source.line else ""
        changes = " or ".join(f"{short(p)} {'true' if v else 'false'}" for p, v in self.needs)
        return f"{where}{line}: {describe(self.item, short)} does not hold, and no plannable skill makes {changes}"


def _needed(node: Resolved, positive: bool = True) -> Iterator[tuple[str, bool]]:
    """(predicate, truth) of every fact of ``node`` in the direction that would help it hold."""
    if isinstance(node, ResolvedFact):
        yield node.predicate, positive if node.kind == "relation" else (positive == node.value)
    elif isinstance(node, ResolvedNot):
        yield from _needed(node.operand, not positive)
    elif isinstance(node, (ResolvedAnd, ResolvedOr)):
        for operand in node.operands:
            yield from _needed(operand, positive)
    elif isinstance(node, ResolvedQuantified):
        yield from _needed(node.body, positive)


def skill_effects(skills: PlanningSkills, onto: Ontology) -> set[tuple[str, bool]]:
    """(predicate, truth) of every effect the plannable skills have: relations made true or
    false, boolean properties set."""
    effects: set[tuple[str, bool]] = set()
    for skill in skills.skills.values():
        for condition in skill.entry.description.postconditions:
            for literal in effect_literals(condition, onto):
                if isinstance(literal, RelationCondition):
                    effects.add((literal.relation, literal.holds))
                elif isinstance(literal, PropertyCondition):
                    effects.add((literal.property, literal.values[0] is (literal.operator == "=")))
    return effects


def _related(predicate: str, onto: Ontology) -> set[str]:
    """``predicate``'s sub- and super-properties and its inverse's (effects on them may help it)."""
    info = onto.property(predicate)
    related = {predicate, *onto.subproperties(predicate)}
    if info is not None:
        related |= set(info.superproperties)
        if info.inverse is not None:
            related |= {info.inverse, *onto.subproperties(info.inverse)}
    return related


def unreachable_items(resolved: Resolved, skills: PlanningSkills, wm: WorldModel) -> list[UnreachableItem]:
    """The goal items that do not hold and that no plannable skill can change toward holding."""
    onto = wm.ontology
    effects = skill_effects(skills, onto)
    found = []
    for item in goal_items(resolved):
        if goal_holds(item, wm):
            continue
        needs = tuple(dict.fromkeys(_needed(item)))
        if not any(_helps(effects, predicate, truth, onto) for predicate, truth in needs):
            found.append(UnreachableItem(item, needs))
    return found


def _helps(effects: set[tuple[str, bool]], predicate: str, truth: bool, onto: Ontology) -> bool:
    if (predicate, truth) in effects:
        return True
    related = _related(predicate, onto) - {predicate}
    return any(p in related for p, _ in effects)


def explain_unreachable(resolved: Resolved, skills: PlanningSkills, wm: WorldModel) -> str:
    """Why the planner found the goal unreachable, in the goal's terms (see the module doc)."""
    items = unreachable_items(resolved, skills, wm)
    if items:
        return "; ".join(item.text(wm.ns.compact) for item in items)
    pending = [item for item in goal_items(resolved) if not goal_holds(item, wm)]
    if len(pending) == 1:
        item = pending[0]
        source = getattr(item, "source", None)
        where = f"{source.where} (line {source.line})" if source is not None and source.line else "the goal"
        return f"{where}: no sequence of the plannable skills makes {describe(item, wm.ns.compact)} hold"
    return (
        f"each of the {len(pending)} goal items that do not hold yet can be changed by some skill, but no "
        "sequence of the plannable skills reaches them all from the current world"
    )
