"""A planning problem from the ontology: the domain from skill descriptions, the problem from
the world model, built with unified-planning's model API (so it exports as PDDL).

- **Types**: the OWL classes of the skills' parameters, of the goal's variables and of the
  objects, with their superclasses up to ``owl:Thing``, as a type tree (a class with several
  superclasses keeps the one on the way to a class the planner needs).
- **Predicates**: each relation a condition or the goal names is a fluent ``r(?s, ?o)``;
  each boolean data property ``p(?s)``; each property a ``HasPropertyCondition`` asks for
  ``has_p(?s)``.
- **Actions**: one per planning skill (:mod:`skiros.task.planning.domain`): its element
  parameters; pre-conditions as the precondition (a relation condition with an object class
  and no object is "some element of that class": an existential); post-conditions as effects;
  hold-conditions are not part of the model — the skill layer checks them on every tick and a
  violation makes the task manager plan again. Pre-conditions the planner cannot express
  (a comparison of a number, say) are checked when the skill starts and listed in
  :attr:`PlanningProblem.runtime_only`.
- **Reservations**: a parameter the skill reserves (``skiros:parameterReserved``) gets the
  precondition ``not reserved_by_another_robot(?p)``, true in the initial state of every element
  another robot has reserved (:mod:`skiros.skill.reservations`): a plan for one robot never uses
  what another one has taken.
- **Other robots' things**: a plan for a robot uses its own devices and kits and the world's
  elements, never what is below another ``skiros:Robot`` in the spatial tree (its gripper, its
  kit, the part in its gripper) unless the goal names it.
- **Objects and initial state**: the elements of the needed classes (``instances_of``), the
  facts between them from ``relations_of`` (one indexed read per object, sub-properties,
  symmetric and inverse relations followed as the world model does), properties by
  ``property`` reads. No SPARQL: the world model's indexes answer every question.

Written by hand because no library maps OWL skill descriptions to a planning model; the
model, the PDDL text and the parsing back are unified-planning's.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import unified_planning.model as upm
from unified_planning.environment import Environment, get_environment
from unified_planning.io import PDDLWriter

from skiros.skill.conditions import (
    AllOf,
    AnyOf,
    Condition,
    HasPropertyCondition,
    Not,
    ParameterSpecifiedCondition,
    PropertyCondition,
    RelationCondition,
    TypeCondition,
)
from skiros.skill.description import ParameterSpec
from skiros.skill.reservations import RESERVED_BY, reserver
from skiros.task.planning.domain import PlanningSkill, PlanningSkills, effect_literals, is_boolean_test
from skiros.task.planning.goal import (
    Resolved,
    ResolvedAnd,
    ResolvedFact,
    ResolvedNot,
    ResolvedOr,
    ResolvedQuantified,
)
from skiros.world import WorldModel
from skiros.world import namespaces as ns

THING = ns.OWL_THING
ROBOT = ns.SKIROS + "Robot"


def pddl_name(text: str) -> str:
    """A PDDL identifier from an IRI's local name (letters, digits, ``_``; starts with a letter)."""
    local = text.rsplit("#", 1)[-1].rsplit("/", 1)[-1]
    name = re.sub(r"[^A-Za-z0-9_]", "_", local).lower().strip("_") or "x"
    return name if name[0].isalpha() else "e_" + name


class ClosedWorldProblem(upm.Problem):
    """A unified-planning problem whose fluents are all boolean and false unless set.

    unified-planning's ``initial_values`` grounds every fluent over all objects (for a
    relation: objects squared, 17 000 fluent expressions at 100 parts) although its PDDL
    writer then prints only the true ones; here, where every fluent defaults to false, the
    explicitly set values are the same state, so they are returned as they are (what its
    simulator and validator read anyway)."""

    @property
    def initial_values(self) -> dict[Any, Any]:
        defaults = self.fluents_defaults
        if all(f.type.is_bool_type() and defaults.get(f) is not None and defaults[f].is_false() for f in self.fluents):
            return dict(self.explicit_initial_values)
        return super().initial_values


@dataclass
class PlanningProblem:
    """A unified-planning problem and the ways back to the world: ``objects`` (object name ->
    element IRI), ``skills`` (action name -> planning skill), ``runtime_only`` (action name ->
    pre-conditions checked only when the skill starts), ``holdconditions`` (action name ->
    hold-conditions, monitored while it runs)."""

    problem: upm.Problem
    skills: PlanningSkills
    objects: dict[str, str]
    runtime_only: dict[str, list[str]] = field(default_factory=dict)
    holdconditions: dict[str, tuple[Condition, ...]] = field(default_factory=dict)
    #: true facts of the initial state
    facts: int = 0

    @property
    def environment(self) -> Environment:
        return self.problem.environment

    def write_pddl(self, directory: str | Path) -> tuple[Path, Path]:
        """Write ``domain.pddl`` and ``problem.pddl`` into ``directory`` (created if missing)."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        writer = PDDLWriter(self.problem)
        domain, problem = out / "domain.pddl", out / "problem.pddl"
        writer.write_domain(str(domain))
        writer.write_problem(str(problem))
        return domain, problem


class _Builder:
    def __init__(
        self, wm: WorldModel, skills: PlanningSkills, env: Environment, name: str, robot: str | None = None
    ) -> None:
        self.wm, self.onto, self.skills, self.env = wm, wm.ontology, skills, env
        self.robot = robot  # whose reservations do not count
        self.em = env.expression_manager
        self.problem = ClosedWorldProblem(name, environment=env)
        self.types: dict[str, upm.Type] = {}
        self.fluents: dict[tuple[str, str], upm.Fluent] = {}  # (kind, IRI) -> fluent
        self.objects: dict[str, upm.Object] = {}  # element IRI -> object
        self.needed: set[str] = set()
        self.var_count = 0
        self.facts = 0
        self.constants: list[str] = []  # elements the goal names
        self.object_names: dict[str, str] = {}  # element IRI -> reserved object name
        self.names: set[str] = set(skills.skills)  # one namespace for types, fluents, objects, actions

    def unique(self, base: str) -> str:
        name, n = base, 2
        while name in self.names:
            name, n = f"{base}_{n}", n + 1
        self.names.add(name)
        return name

    # -- what the model needs ------------------------------------------------------------------
    def collect(self, goal: Resolved | None) -> None:
        for skill in self.skills.skills.values():
            for spec in skill.parameters:
                self.needed.add(self.param_class(skill, spec))
            desc = skill.entry.description
            for cond in (*desc.preconditions, *desc.postconditions):
                self._collect_condition(cond)
            if any(spec.reserved for spec in skill.parameters):
                self.fluent("reserved", RESERVED_BY)
        if goal is not None:
            self._collect_goal(goal)

    def _collect_condition(self, cond: Condition) -> None:
        if isinstance(cond, RelationCondition):
            self.fluent("relation", cond.relation)
            if cond.object is None and cond.object_class is not None:
                self.needed.add(cond.object_class)
        elif isinstance(cond, PropertyCondition) and is_boolean_test(cond, self.onto):
            self.fluent("property", cond.property)
        elif isinstance(cond, HasPropertyCondition):
            self.fluent("has", cond.property)
        elif isinstance(cond, (AllOf, AnyOf)):
            for c in cond.operands:
                self._collect_condition(c)
        elif isinstance(cond, Not):
            self._collect_condition(cond.operand)

    def _collect_goal(self, node: Resolved) -> None:
        if isinstance(node, ResolvedFact):
            self.fluent(node.kind, node.predicate)
            for value, var in ((node.subject, node.subject_var), (node.object, node.object_var)):
                if value is not None and not var:
                    self.constants.append(value)
        elif isinstance(node, ResolvedQuantified):
            for _name, cls in node.variables:
                self.needed.add(cls)
            self._collect_goal(node.body)
        elif isinstance(node, ResolvedNot):
            self._collect_goal(node.operand)
        else:
            for o in node.operands:
                self._collect_goal(o)

    def param_class(self, skill: PlanningSkill, spec: ParameterSpec) -> str:
        """A parameter's class, narrowed by the skill's top-level pre-conditions (``x is a C``,
        ``s r x`` with ``x`` of class C) when they name a subclass."""
        cls = spec.type
        for cond in skill.entry.description.preconditions:
            narrower = None
            if isinstance(cond, TypeCondition) and cond.subject == spec.name:
                narrower = cond.cls
            elif isinstance(cond, RelationCondition) and cond.holds and cond.object == spec.name:
                narrower = cond.object_class
            if narrower is not None and narrower != cls and self.onto.is_subclass(narrower, cls):
                cls = narrower
        return cls

    def usable(self, element: str) -> bool:
        """Whether a plan for the robot may use ``element``: not below another robot in the spatial tree."""
        if self.robot is None:
            return True
        owner = next((a for a in self.wm.ancestors(element) if self.wm.is_a(a, ROBOT)), None)
        return owner is None or owner == self.robot

    # -- types, fluents, objects -----------------------------------------------------------------
    def parent(self, cls: str) -> str | None:
        if cls == THING:
            return None
        supers = [c for c in self.onto.superclasses(cls) if c != cls]
        direct = sorted(self.onto.most_specific(supers)) or [THING]
        toward = [d for d in direct if any(self.onto.is_subclass(n, d) for n in self.needed)]
        return (toward or direct)[0]

    def type(self, cls: str) -> upm.Type:
        found = self.types.get(cls)
        if found is None:
            parent = self.parent(cls)
            father = self.type(parent) if parent is not None else None
            base = pddl_name(cls)
            found = self.env.type_manager.UserType(self.unique(base + "_type" if base in self.names else base), father)
            self.types[cls] = found
        return found

    def fluent(self, kind: str, iri: str) -> upm.Fluent:
        key = (kind, iri)
        found = self.fluents.get(key)
        if found is None:
            base = {"has": "has_" + pddl_name(iri), "reserved": "reserved_by_another_robot"}.get(kind, pddl_name(iri))
            name = self.unique(base)
            thing = self.type(THING)
            bool_type = self.env.type_manager.BoolType()
            if kind == "relation":
                found = upm.Fluent(name, bool_type, s=thing, o=thing, environment=self.env)
            else:
                found = upm.Fluent(name, bool_type, s=thing, environment=self.env)
            self.fluents[key] = found
        return found

    def add_object(self, element: str) -> upm.Object:
        found = self.objects.get(element)
        if found is None:
            name = self.object_names.get(element) or self.unique(pddl_name(self.wm.ns.compact(element)))
            found = upm.Object(name, self.type(self.wm.type_of(element)), environment=self.env)
            self.objects[element] = found
        return found

    def build_objects(self) -> None:
        """The objects: the goal's elements and every instance of a needed class (their names
        are reserved before the types are named, so an element keeps its own name)."""
        elements = dict.fromkeys(self.constants)
        for cls in sorted(self.needed):
            elements.update(dict.fromkeys(e for e in self.wm.instances_of(cls) if self.usable(e)))
        for element in elements:
            self.object_names[element] = self.unique(pddl_name(self.wm.ns.compact(element)))
        for cls in sorted(self.needed):
            self.type(cls)
        for element in elements:
            self.add_object(element)

    # -- the initial state ------------------------------------------------------------------------
    def initial_state(self) -> None:
        problem, onto = self.problem, self.onto
        relations = {iri: f for (kind, iri), f in self.fluents.items() if kind == "relation"}
        # raw predicate -> [(fluent, flipped)]: r(s, o) holds when (s p o) is stated with p a
        # sub-property of r, or (o p s) with p the symmetric or inverse form of one
        targets: dict[str, list[tuple[upm.Fluent, bool]]] = {}
        for r, fluent in relations.items():
            for p in onto.subproperties(r):
                targets.setdefault(p, []).append((fluent, False))
                info = onto.property(p)
                mirror = None if info is None else p if info.symmetric else info.inverse
                if mirror:
                    targets.setdefault(mirror, []).append((fluent, True))
        facts: set[tuple[upm.Fluent, str, str]] = set()
        objects = self.objects
        for element in list(objects):
            for rel in self.wm.relations_of(element):
                for fluent, flipped in targets.get(rel.predicate, ()):
                    s, o = (rel.object, rel.subject) if flipped else (rel.subject, rel.object)
                    if s in objects and o in objects:
                        facts.add((fluent, s, o))
        em = self.em
        for fluent, s, o in sorted(facts, key=lambda f: (f[0].name, f[1], f[2])):
            problem.set_initial_value(em.FluentExp(fluent, (objects[s], objects[o])), True)
        self.facts = len(facts)
        for (kind, iri), fluent in self.fluents.items():
            if kind == "relation":
                continue
            if kind == "reserved":
                for element, obj in objects.items():
                    holder = reserver(self.wm, element)
                    if holder is not None and holder != self.robot:
                        problem.set_initial_value(em.FluentExp(fluent, (obj,)), True)
                        self.facts += 1
                continue
            for element, obj in objects.items():
                value = self.wm.property(element, iri)
                if (kind == "has" and value is not None) or (kind == "property" and value is True):
                    problem.set_initial_value(em.FluentExp(fluent, (obj,)), True)
                    self.facts += 1

    # -- conditions -> expressions ---------------------------------------------------------------
    def variable(self, cls: str) -> upm.Variable:
        self.var_count += 1
        return upm.Variable(f"v{self.var_count}", self.type(cls), environment=self.env)

    def expression(self, cond: Condition, params: dict[str, Any], *, weaken: bool) -> Any:
        """``cond`` as an expression over the action's ``params``; None when it cannot be said.
        With ``weaken`` (a conjunction of pre-conditions) a part that cannot be said is left
        out — checked at run time instead; under ``not``/``any`` it makes the whole unsayable."""
        em = self.em
        if isinstance(cond, RelationCondition):
            s = params.get(cond.subject)
            if s is None:
                return None
            fluent = self.fluent("relation", cond.relation)
            if cond.object is not None:
                o = params.get(cond.object)
                if o is None:
                    return None
                atom = em.FluentExp(fluent, (s, o))
            else:
                v = self.variable(cond.object_class or THING)
                atom = em.Exists(em.FluentExp(fluent, (s, v)), v)
            return atom if cond.holds else em.Not(atom)
        if isinstance(cond, PropertyCondition):
            s = params.get(cond.subject)
            if s is None or not is_boolean_test(cond, self.onto):
                return None
            atom = em.FluentExp(self.fluent("property", cond.property), (s,))
            positive = cond.values[0] is (cond.operator == "=")
            return atom if positive else em.Not(atom)
        if isinstance(cond, HasPropertyCondition):
            s = params.get(cond.subject)
            return None if s is None else em.FluentExp(self.fluent("has", cond.property), (s,))
        if isinstance(cond, ParameterSpecifiedCondition):
            return em.TRUE()
        if isinstance(cond, TypeCondition):
            p = params.get(cond.subject)
            if p is not None and self.onto.is_subclass(self._type_class(p.type), cond.cls):
                return em.TRUE()
            return None
        if isinstance(cond, AllOf):
            parts = [self.expression(c, params, weaken=weaken) for c in cond.operands]
            if any(p is None for p in parts) and not weaken:
                return None
            kept = [p for p in parts if p is not None]
            return em.And(kept) if kept else (em.TRUE() if weaken else None)
        if isinstance(cond, AnyOf):
            parts = [self.expression(c, params, weaken=False) for c in cond.operands]
            return None if any(p is None for p in parts) else em.Or(parts)
        if isinstance(cond, Not):
            inner = self.expression(cond.operand, params, weaken=False)
            return None if inner is None else em.Not(inner)
        return None

    def _type_class(self, t: upm.Type) -> str:
        return next((c for c, ty in self.types.items() if ty == t), THING)

    def effects(self, action: upm.InstantaneousAction, cond: Condition, params: dict[str, Any]) -> None:
        em = self.em
        for lit in effect_literals(cond, self.onto):
            if isinstance(lit, RelationCondition):
                s, o = params.get(lit.subject), params.get(lit.object or "")
                if s is not None and o is not None:
                    action.add_effect(em.FluentExp(self.fluent("relation", lit.relation), (s, o)), lit.holds)
            elif isinstance(lit, HasPropertyCondition):
                s = params.get(lit.subject)
                if s is not None:
                    action.add_effect(em.FluentExp(self.fluent("has", lit.property), (s,)), True)
            elif isinstance(lit, PropertyCondition):
                s = params.get(lit.subject)
                if s is not None:
                    positive = lit.values[0] is (lit.operator == "=")
                    action.add_effect(em.FluentExp(self.fluent("property", lit.property), (s,)), positive)

    def actions(self) -> tuple[dict[str, list[str]], dict[str, tuple[Condition, ...]]]:
        runtime: dict[str, list[str]] = {}
        holds: dict[str, tuple[Condition, ...]] = {}
        for name, skill in self.skills.skills.items():
            desc = skill.entry.description
            signature = {pddl_name(spec.name): self.type(self.param_class(skill, spec)) for spec in skill.parameters}
            action = upm.InstantaneousAction(name, _parameters=signature, _env=self.env)
            params = {spec.name: action.parameter(pddl_name(spec.name)) for spec in skill.parameters}
            for cond in desc.preconditions:
                expr = self.expression(cond, params, weaken=True)
                exact = self.expression(cond, params, weaken=False)
                if expr is None or exact is None:
                    runtime.setdefault(name, []).append(cond.describe())
                if expr is not None and not expr.is_true():
                    action.add_precondition(expr)
            reserved = self.fluents.get(("reserved", RESERVED_BY))
            for spec in skill.parameters:
                if spec.reserved and reserved is not None:
                    action.add_precondition(self.em.Not(self.em.FluentExp(reserved, (params[spec.name],))))
            for cond in desc.postconditions:
                self.effects(action, cond, params)
            holds[name] = desc.holdconditions
            self.problem.add_action(action)
        return runtime, holds

    # -- the goal ---------------------------------------------------------------------------------
    def goal(self, node: Resolved, scope: dict[str, upm.Variable]) -> Any:
        em = self.em
        if isinstance(node, ResolvedFact):
            args = [scope[node.subject] if node.subject_var else self.objects[node.subject]]
            if node.kind == "relation":
                assert node.object is not None
                args.append(scope[node.object] if node.object_var else self.objects[node.object])
                return em.FluentExp(self.fluent("relation", node.predicate), args)
            atom = em.FluentExp(self.fluent("property", node.predicate), args)
            return atom if node.value else em.Not(atom)
        if isinstance(node, ResolvedNot):
            return em.Not(self.goal(node.operand, scope))
        if isinstance(node, ResolvedAnd):
            return em.And([self.goal(o, scope) for o in node.operands])
        if isinstance(node, ResolvedOr):
            return em.Or([self.goal(o, scope) for o in node.operands])
        inner = dict(scope)
        variables = []
        for name, cls in node.variables:
            v = upm.Variable(f"{pddl_name(name)}_{len(inner)}", self.type(cls), environment=self.env)
            inner[name] = v
            variables.append(v)
        body = self.goal(node.body, inner)
        return em.Exists(body, *variables) if node.quantifier == "some" else em.Forall(body, *variables)


def build_problem(
    wm: WorldModel,
    skills: PlanningSkills,
    goal: Resolved | None = None,
    *,
    env: Environment | None = None,
    name: str = "skiros",
    robot: str | None = None,
) -> PlanningProblem:
    """The planning problem of reaching ``goal`` (None: no goal, the domain alone) from the
    current state of ``wm`` with ``skills``, for ``robot`` (the elements other robots reserved
    are not for it; without a robot every reservation counts).

    ``env``: unified-planning's environment, by default its shared one — its plan validator
    grounds actions in the shared environment whatever the problem's (unified-planning 1.3),
    so a private one breaks validation. The problem itself holds no state between calls."""
    env = env or get_environment()
    env.credits_stream = None  # engines would print their credits into `skiros plan`'s output
    builder = _Builder(wm, skills, env, pddl_name(name), robot)
    builder.collect(goal)
    builder.build_objects()
    runtime, holds = builder.actions()
    problem = builder.problem
    for fluent in builder.fluents.values():
        problem.add_fluent(fluent, default_initial_value=False)
    problem.add_objects(sorted(builder.objects.values(), key=lambda o: o.name))
    builder.initial_state()
    if goal is not None:
        problem.add_goal(builder.goal(goal, {}))
    objects = {obj.name: iri for iri, obj in builder.objects.items()}
    return PlanningProblem(problem, skills, objects, runtime, holds, builder.facts)
