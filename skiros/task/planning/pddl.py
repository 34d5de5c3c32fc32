"""A planning problem from the ontology: the domain from skill descriptions, the problem from
the world model. The domain's actions are built with unified-planning's model API; each
problem is kept as plain data (:mod:`~skiros.task.planning.model`, what the planner, the
validator and the PDDL text work on) and as a unified-planning problem built on first use.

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

- **Re-plans**: :class:`PlanningDomain` keeps the domain of a goal between the problems of
  its re-plans.

Written by hand because no library maps OWL skill descriptions to a planning model; the
action model and the parsing back of exported PDDL are unified-planning's.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import unified_planning.model as upm
from unified_planning.environment import Environment, get_environment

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
from skiros.task.planning.model import TRUE, Atom, Formula, Model, Or, Quantified, Schema, Var, conjunction, read_action
from skiros.task.planning.model import Not as ModelNot
from skiros.task.planning.pddl_text import pddl_text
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
    """A planning problem and the ways back to the world: ``model`` (the problem as plain data,
    what the planner is given), ``objects`` (object name -> element IRI), ``skills`` (action
    name -> planning skill), ``runtime_only`` (action name -> pre-conditions checked only when
    the skill starts), ``holdconditions`` (action name -> hold-conditions, monitored while it
    runs). :attr:`problem` is the same problem in unified-planning's model, built when first
    asked for (pyperplan, unified-planning's own tools)."""

    model: Model
    skills: PlanningSkills
    objects: dict[str, str]
    runtime_only: dict[str, list[str]] = field(default_factory=dict)
    holdconditions: dict[str, tuple[Condition, ...]] = field(default_factory=dict)
    #: true facts of the initial state
    facts: int = 0
    environment: Environment = field(default_factory=get_environment, repr=False)
    unified: Callable[[], upm.Problem] | None = field(default=None, repr=False)
    _problem: upm.Problem | None = field(default=None, repr=False)

    @property
    def problem(self) -> upm.Problem:
        """The problem in unified-planning's model (built on first use)."""
        if self._problem is None:
            if self.unified is None:
                raise ValueError("this planning problem has no unified-planning form")
            self._problem = self.unified()
        return self._problem

    def write_pddl(self, directory: str | Path) -> tuple[Path, Path]:
        """Write ``domain.pddl`` and ``problem.pddl`` into ``directory`` (created if missing):
        the text Fast Downward is given for the whole problem, every fact included."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        text = pddl_text(self.model)
        domain, problem = out / "domain.pddl", out / "problem.pddl"
        domain.write_text(text.domain)
        problem.write_text(text.problem)
        return domain, problem


class PlanningDomain:
    """The planning domain of a goal — types, fluents and actions from the skill descriptions —
    built with the first problem and kept for the next ones: the task manager re-plans the same
    goal from the world as it is after each failure, and only the objects, the initial state
    and the goal's objects change between those problems. An element keeps its object name
    across the problems; a new one gets a name no type, fluent or action has."""

    def __init__(
        self,
        skills: PlanningSkills,
        goal: Resolved | None = None,
        *,
        env: Environment | None = None,
        name: str = "skiros",
        robot: str | None = None,
    ) -> None:
        self.skills, self.goal, self.robot = skills, goal, robot
        self.env = env or get_environment()
        self.env.credits_stream = None  # engines would print their credits into `skiros plan`'s output
        self.name = pddl_name(name)
        self._builder: _Builder | None = None

    def problem(self, wm: WorldModel) -> PlanningProblem:
        """The problem of reaching the goal from the current state of ``wm``."""
        builder = self._builder
        if builder is None or builder.onto is not wm.ontology:
            builder = self._builder = _Builder(wm, self.skills, self.env, self.name, self.robot)
            builder.collect(self.goal)
            builder.reserve_object_names()
            builder.actions()
        builder.wm = wm
        snapshot = builder.snapshot()
        objects = {name: iri for iri, name in snapshot.objects.items()}
        return PlanningProblem(
            builder.model(snapshot),
            self.skills,
            objects,
            builder.runtime,
            builder.holds,
            len(snapshot.facts),
            self.env,
            lambda: builder.unified(snapshot),
        )


@dataclass(frozen=True)
class _Snapshot:
    """What one problem takes from the world: its elements (IRI -> object name), their
    classes, and the true facts (a fluent and its elements)."""

    objects: dict[str, str]
    classes: dict[str, str]
    facts: list[tuple[upm.Fluent, tuple[str, ...]]]


class _Builder:
    def __init__(
        self, wm: WorldModel, skills: PlanningSkills, env: Environment, name: str, robot: str | None = None
    ) -> None:
        self.wm, self.onto, self.skills, self.env = wm, wm.ontology, skills, env
        self.robot = robot  # whose reservations do not count
        self.em = env.expression_manager
        self.name = name
        self.types: dict[str, upm.Type] = {}
        self.fluents: dict[tuple[str, str], upm.Fluent] = {}  # (kind, IRI) -> fluent
        self.needed: set[str] = set()
        self.var_count = 0
        self.constants: list[str] = []  # elements the goal names
        self.goal_node: Resolved | None = None
        self.object_names: dict[str, str] = {}  # element IRI -> reserved object name
        self.object_cache: dict[tuple[str, str], upm.Object] = {}  # (element, class) -> object
        self.schemas: dict[str, Schema] = {}  # the actions read into the planning model
        self.action_list: list[upm.InstantaneousAction] = []
        self.runtime: dict[str, list[str]] = {}
        self.holds: dict[str, tuple[Condition, ...]] = {}
        self.names: set[str] = set(skills.skills)  # one namespace for types, fluents, objects, actions

    def unique(self, base: str) -> str:
        name, n = base, 2
        while name in self.names:
            name, n = f"{base}_{n}", n + 1
        self.names.add(name)
        return name

    # -- what the model needs ------------------------------------------------------------------
    def collect(self, goal: Resolved | None) -> None:
        self.goal_node = goal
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

    def elements(self) -> list[str]:
        """The goal's elements and every instance of a needed class."""
        elements = dict.fromkeys(self.constants)
        for cls in sorted(self.needed):
            elements.update(dict.fromkeys(e for e in self.wm.instances_of(cls) if self.usable(e)))
        return list(elements)

    def reserve_object_names(self) -> None:
        """Names for the objects of the current world, reserved before the types are named, so
        that an element keeps its own name (the type gets a suffix)."""
        for element in self.elements():
            self.object_names[element] = self.unique(pddl_name(self.wm.ns.compact(element)))
        for cls in sorted(self.needed):
            self.type(cls)

    def object_name(self, element: str) -> str:
        name = self.object_names.get(element)
        if name is None:
            name = self.object_names[element] = self.unique(pddl_name(self.wm.ns.compact(element)))
        return name

    def snapshot(self) -> _Snapshot:
        """The objects and true facts of the current world."""
        objects, classes = {}, {}
        for element in self.elements():
            objects[element] = self.object_name(element)
            classes[element] = cls = self.wm.type_of(element)
            self.type(cls)
        return _Snapshot(objects, classes, self.true_facts(objects))

    def true_facts(self, objects: dict[str, str]) -> list[tuple[upm.Fluent, tuple[str, ...]]]:
        """The facts between ``objects`` (element IRIs) that hold in the world: relations (with
        their sub-properties, symmetric and inverse forms), boolean properties, properties present."""
        onto = self.onto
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
        facts: set[tuple[upm.Fluent, tuple[str, ...]]] = set()
        for element in objects:
            for rel in self.wm.relations_of(element):
                for fluent, flipped in targets.get(rel.predicate, ()):
                    s, o = (rel.object, rel.subject) if flipped else (rel.subject, rel.object)
                    if s in objects and o in objects:
                        facts.add((fluent, (s, o)))
        found = sorted(facts, key=lambda f: (f[0].name, f[1]))
        for (kind, iri), fluent in self.fluents.items():
            if kind == "relation":
                continue
            if kind == "reserved":
                for element in objects:
                    holder = reserver(self.wm, element)
                    if holder is not None and holder != self.robot:
                        found.append((fluent, (element,)))
                continue
            for element in objects:
                value = self.wm.property(element, iri)
                if (kind == "has" and value is not None) or (kind == "property" and value is True):
                    found.append((fluent, (element,)))
        return found

    def model(self, snapshot: _Snapshot) -> Model:
        """The problem as plain data, straight from the snapshot (unified-planning's model is
        built only when asked for: its objects set is quadratic to fill)."""
        types = {t.name: (t.father.name if t.father is not None else None) for t in self.types.values()}
        names = snapshot.objects
        objects = {names[e]: self.types[cls].name for e, cls in snapshot.classes.items()}
        fluents = {f.name: tuple(p.type.name for p in f.signature) for f in self.fluents.values()}
        schemas = {}
        for action in self.action_list:
            schema = self.schemas.get(action.name)
            if schema is None:
                schema = self.schemas[action.name] = read_action(action)
            schemas[action.name] = schema
        init = frozenset((f.name, *(names[e] for e in args)) for f, args in snapshot.facts)
        goal = self.goal_formula(self.goal_node, {}, names) if self.goal_node is not None else TRUE
        return Model(self.name, types, objects, fluents, schemas, init, goal)

    def unified(self, snapshot: _Snapshot) -> ClosedWorldProblem:
        """The problem in unified-planning's model."""
        problem = ClosedWorldProblem(self.name, environment=self.env)
        objects = {}
        for element, name in snapshot.objects.items():
            cls = snapshot.classes[element]
            found = self.object_cache.get((element, cls))
            if found is None or found.name != name:
                found = self.object_cache[(element, cls)] = upm.Object(name, self.type(cls), environment=self.env)
            objects[element] = found
        for fluent in self.fluents.values():
            problem.add_fluent(fluent, default_initial_value=False)
        for action in self.action_list:
            problem.add_action(action)
        problem.add_objects(sorted(objects.values(), key=lambda o: o.name))
        em = self.em
        for fluent, args in snapshot.facts:
            problem.set_initial_value(em.FluentExp(fluent, tuple(objects[e] for e in args)), True)
        if self.goal_node is not None:
            problem.add_goal(self.goal(self.goal_node, {}, objects))
        return problem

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

    def actions(self) -> None:
        """The actions of the planning skills, with the pre-conditions left to run time and the
        hold-conditions of each."""
        runtime, holds = self.runtime, self.holds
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
            self.action_list.append(action)

    # -- the goal ---------------------------------------------------------------------------------
    def goal(self, node: Resolved, scope: dict[str, upm.Variable], objects: dict[str, upm.Object]) -> Any:
        em = self.em
        if isinstance(node, ResolvedFact):
            args = [scope[node.subject] if node.subject_var else objects[node.subject]]
            if node.kind == "relation":
                assert node.object is not None
                args.append(scope[node.object] if node.object_var else objects[node.object])
                return em.FluentExp(self.fluent("relation", node.predicate), args)
            atom = em.FluentExp(self.fluent("property", node.predicate), args)
            return atom if node.value else em.Not(atom)
        if isinstance(node, ResolvedNot):
            return em.Not(self.goal(node.operand, scope, objects))
        if isinstance(node, ResolvedAnd):
            return em.And([self.goal(o, scope, objects) for o in node.operands])
        if isinstance(node, ResolvedOr):
            return em.Or([self.goal(o, scope, objects) for o in node.operands])
        inner = dict(scope)
        variables = []
        for name, cls in node.variables:
            v = upm.Variable(f"{pddl_name(name)}_{len(inner)}", self.type(cls), environment=self.env)
            inner[name] = v
            variables.append(v)
        body = self.goal(node.body, inner, objects)
        return em.Exists(body, *variables) if node.quantifier == "some" else em.Forall(body, *variables)

    def goal_formula(self, node: Resolved, scope: dict[str, Var], names: dict[str, str]) -> Formula:
        """The goal as a planning-model formula (the same as :meth:`goal`, without unified-planning)."""
        if isinstance(node, ResolvedFact):
            args: list[str | Var] = [scope[node.subject] if node.subject_var else names[node.subject]]
            if node.kind == "relation":
                assert node.object is not None
                args.append(scope[node.object] if node.object_var else names[node.object])
                return Atom(self.fluent("relation", node.predicate).name, tuple(args))
            atom = Atom(self.fluent("property", node.predicate).name, tuple(args))
            return atom if node.value else ModelNot(atom)
        if isinstance(node, ResolvedNot):
            return ModelNot(self.goal_formula(node.operand, scope, names))
        if isinstance(node, ResolvedAnd):
            return conjunction([self.goal_formula(o, scope, names) for o in node.operands])
        if isinstance(node, ResolvedOr):
            return Or(tuple(self.goal_formula(o, scope, names) for o in node.operands))
        inner = dict(scope)
        variables = []
        for name, cls in node.variables:
            v = Var(f"{pddl_name(name)}_{len(inner)}", self.type(cls).name)
            inner[name] = v
            variables.append(v)
        body = self.goal_formula(node.body, inner, names)
        return Quantified("exists" if node.quantifier == "some" else "forall", tuple(variables), body)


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
    are not for it; without a robot every reservation counts) — a :class:`PlanningDomain` of its
    own; re-plans of one goal share theirs.

    ``env``: unified-planning's environment, by default its shared one — its plan validator
    grounds actions in the shared environment whatever the problem's (unified-planning 1.3),
    so a private one breaks validation."""
    return PlanningDomain(skills, goal, env=env, name=name, robot=robot).problem(wm)
