"""Which skills the planner may use, with which parameters, run by which skill manager.

The task manager merges the skills of all its skill managers; :func:`planning_skills`
keeps those a plan can contain: marked available for planning in their OWL description
(``skiros:availableForPlanning false`` keeps one out), with every required parameter an
element (a planner grounds objects, not numbers or strings; a data parameter needs a
default or must be optional), and with at least one post-condition the planner can use as
an effect. A skill offered by several managers is run by the one the task names
(``managers:``), else by the first that offers it. Every skill left out gets a reason, so
``skiros plan`` can say why a skill was not considered.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from skiros.skill.builder import SkillEntry
from skiros.skill.conditions import AllOf, Condition, HasPropertyCondition, PropertyCondition, RelationCondition
from skiros.skill.description import ParameterSpec, ParameterUsage
from skiros.world import Ontology
from skiros.world import namespaces as ns

BOOLEAN = ns.XSD + "boolean"


@dataclass(frozen=True)
class PlanningSkill:
    """A skill as a planning action: ``name`` is its PDDL action name, ``parameters`` the element
    parameters the planner grounds (in order), ``manager`` the skill manager that runs it."""

    name: str
    entry: SkillEntry
    parameters: tuple[ParameterSpec, ...]
    manager: str

    @property
    def iri(self) -> str:
        return self.entry.description.iri


#: why a skill is left out of planning, in a few words that follow "N skills": the groups ``skiros
#: plan`` prints one line each
NOT_AMONG_TASK_SKILLS = "not in the task's planning.skills"
NOT_FOR_PLANNING = "marked skiros:availableForPlanning false"
DATA_PARAMETER = "with a required data parameter (a planner grounds elements, not values)"
NO_EFFECT = "without a post-condition the planner can use as an effect"
NOT_OFFERED = "in the task's planning.skills but offered by no skill manager"


@dataclass
class PlanningSkills:
    """The skills a plan may use, by action name, and the ones left out with the reason
    (``excluded``: the reason in full; ``groups``: the kind of reason, one of the constants above)."""

    skills: dict[str, PlanningSkill] = field(default_factory=dict)
    excluded: dict[str, str] = field(default_factory=dict)  # skill IRI -> why
    groups: dict[str, str] = field(default_factory=dict)  # skill IRI -> the kind of reason

    def leave_out(self, iri: str, group: str, reason: str | None = None) -> None:
        """Record that the skill ``iri`` is left out, for a reason of kind ``group``."""
        self.excluded[iri] = reason or group
        self.groups[iri] = group

    def left_out_by_group(self) -> dict[str, list[str]]:
        """Skill IRIs left out, per kind of reason (in the order of the constants, names sorted)."""
        order = [NOT_FOR_PLANNING, DATA_PARAMETER, NO_EFFECT, NOT_AMONG_TASK_SKILLS, NOT_OFFERED]
        found: dict[str, list[str]] = {}
        for iri in self.excluded:
            found.setdefault(self.groups.get(iri, self.excluded[iri]), []).append(iri)
        return dict(sorted(found.items(), key=lambda item: order.index(item[0]) if item[0] in order else len(order)))


def action_name(iri: str) -> str:
    """A PDDL-safe action name from a skill IRI (its local name, lower case)."""
    local = iri.rsplit("#", 1)[-1].rsplit("/", 1)[-1]
    return re.sub(r"[^A-Za-z0-9_]", "_", local).lower() or "skill"


def effect_literals(condition: Condition, onto: Ontology) -> list[Condition]:
    """The parts of a post-condition the planner can use as effects: relations between two
    parameters (made true or false), boolean properties compared with ``=``, ``has property``."""
    if isinstance(condition, AllOf):
        return [lit for c in condition.operands for lit in effect_literals(c, onto)]
    if isinstance(condition, RelationCondition) and condition.object is not None:
        return [condition]
    if isinstance(condition, HasPropertyCondition):
        return [condition]
    if isinstance(condition, PropertyCondition) and is_boolean_test(condition, onto):
        return [condition]
    return []


def is_boolean_test(condition: PropertyCondition, onto: Ontology) -> bool:
    """``subject.property = true/false`` (or ``!=``) on a boolean data property."""
    info = onto.property(condition.property)
    return (
        info is not None
        and info.datatype == BOOLEAN
        and condition.operator in ("=", "!=")
        and len(condition.values) == 1
        and isinstance(condition.values[0], bool)
    )


def planning_skills(
    entries: Iterable[SkillEntry],
    onto: Ontology,
    *,
    only: Iterable[str] | None = None,
    owners: Mapping[str, str] | None = None,
) -> PlanningSkills:
    """The planning actions of ``entries`` (see the module doc). ``only``: skill IRIs to keep
    (a task's ``planning: skills:``); ``owners``: skill IRI -> manager for skills several
    managers offer."""
    wanted = set(only) if only is not None else None
    owners = dict(owners or {})
    result = PlanningSkills()
    by_iri: dict[str, list[SkillEntry]] = {}
    for entry in entries:
        by_iri.setdefault(entry.description.iri, []).append(entry)
    used_names: set[str] = set()
    for iri, offered in by_iri.items():
        desc = offered[0].description
        if wanted is not None and iri not in wanted:
            result.leave_out(iri, NOT_AMONG_TASK_SKILLS)
            continue
        if not desc.available_for_planning:
            result.leave_out(iri, NOT_FOR_PLANNING)
            continue
        reason = _unplannable(desc.parameters.values())
        if reason is not None:
            result.leave_out(iri, DATA_PARAMETER, reason)
            continue
        if not any(effect_literals(c, onto) for c in desc.postconditions):
            result.leave_out(iri, NO_EFFECT)
            continue
        chosen = owners.get(iri)
        entry = next((e for e in offered if e.manager == chosen), offered[0])
        name = action_name(iri)
        base, n = name, 2
        while name in used_names:
            name, n = f"{base}_{n}", n + 1
        used_names.add(name)
        params = tuple(spec for spec in desc.parameters.values() if spec.is_element)
        result.skills[name] = PlanningSkill(name, entry, params, entry.manager)
    if wanted is not None:
        for iri in wanted - set(by_iri):
            result.leave_out(iri, NOT_OFFERED, "no skill manager offers it")
    return result


def _unplannable(specs: Iterable[ParameterSpec]) -> str | None:
    for spec in specs:
        if not spec.is_element and spec.usage is ParameterUsage.REQUIRED and spec.default is None:
            return f"its required parameter '{spec.name}' is data ({spec.type.rsplit('#', 1)[-1]}), not an element"
    return None
