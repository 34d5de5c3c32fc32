"""PDDL text of a planning model, whole or restricted to a sub-problem, and its plans read back.

Written here rather than with unified-planning's ``PDDLWriter``, which converts every
expression through a DAG walker: 0.4 s for the problem of 1000 parts, where this takes a
few milliseconds. The text is what Fast Downward reads and what ``skiros pddl`` exports; the
tests parse it back with unified-planning's reader.

A :class:`~skiros.task.planning.relevance.Restriction` keeps its objects and facts, and
limits each action to its allowed instances with a static predicate (``ok_ACTION``, true of
exactly those argument tuples): Fast Downward's translator then grounds only them. Names are
lower case (Fast Downward lowers them) and PDDL keywords get a suffix; :class:`PddlText`
maps the plan's names back.

For Fast Downward (``split_goal``) a goal with several quantified parts gets a derived predicate
per part: its translator pulls all of a goal's quantified variables into one axiom and grounds
it over the product of their classes (16 384 instances for seven variables over four
compartments and four parts), where each part alone is grounded over its own (44 in all).
``skiros pddl`` exports the goal as it is (unified-planning's reader takes no derived predicates).

``without_axioms`` is for searches whose heuristics take no axioms (A* with LM-cut): the
translator turns quantified conditions and a goal that is not a conjunction of facts into
axioms, so quantifiers are expanded over the objects (which then become the domain's
constants) and the goal becomes the pre-condition of a last action that marks it reached
(as unified-planning's optimal Fast Downward engine does), dropped from the plan read back.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import dataclass, field

from skiros.task.planning.model import And, Atom, Const, Formula, Model, Not, Or, Quantified, Var, conjuncts, miniscoped
from skiros.task.planning.relevance import Restriction
from skiros.task.planning.validator import Step

#: words PDDL gives a meaning to: names that are one get a suffix
KEYWORDS = frozenset(
    [
        "and",
        "or",
        "not",
        "imply",
        "exists",
        "forall",
        "when",
        "either",
        "object",
        "define",
        "domain",
        "problem",
        "action",
        "parameters",
        "precondition",
        "effect",
        "types",
        "predicates",
        "constants",
        "objects",
        "init",
        "goal",
        "requirements",
        "at",
        "over",
        "start",
        "end",
        "all",
        "number",
    ]
)


@dataclass
class PddlText:
    """The ``domain`` and ``problem`` texts; ``names`` maps PDDL names back to the model's."""

    domain: str
    problem: str
    names: dict[str, str] = field(default_factory=dict)
    #: the action that marks the goal reached (``without_axioms``), not part of the plan
    goal_action: str | None = None

    def plan(self, text: str) -> list[Step]:
        """The steps of a plan file (``(action arg ...)`` lines; ``;`` comments skipped)."""
        steps = []
        for line in text.splitlines():
            line = line.strip()
            if not line or line.startswith(";"):
                continue
            words = line.strip("()").split()
            if not words:
                continue
            if words[0].lower() == self.goal_action:
                continue
            name = self.names.get(words[0].lower(), words[0])
            steps.append((name, tuple(self.names.get(w.lower(), w) for w in words[1:])))
        return steps


def pddl_text(
    model: Model, restriction: Restriction | None = None, *, without_axioms: bool = False, split_goal: bool = False
) -> PddlText:
    """The PDDL of ``model``; with ``restriction``, of that sub-problem (its objects, facts and
    action instances); ``without_axioms``: nothing the translator would make axioms of;
    ``split_goal``: the goal's quantified parts as derived predicates (see the module doc)."""
    return _Writer(model, restriction, without_axioms, split_goal).write()


class _Writer:
    def __init__(
        self, model: Model, restriction: Restriction | None, without_axioms: bool = False, split_goal: bool = False
    ) -> None:
        self.model, self.restriction, self.without_axioms, self.split_goal = (
            model,
            restriction,
            without_axioms,
            split_goal,
        )
        self.objects = sorted(restriction.objects if restriction is not None else model.objects)
        self.to_pddl: dict[str, str] = {}
        self.used: set[str] = set()
        for name in (*model.types, *model.fluents, *model.schemas, *model.objects):
            self.name(name)

    def name(self, name: str) -> str:
        found = self.to_pddl.get(name)
        if found is None:
            base = name.lower()
            if base in KEYWORDS:
                base += "_"
            found, n = base, 2
            while found in self.used:
                found, n = f"{base}_{n}", n + 1
            self.used.add(found)
            self.to_pddl[name] = found
        return found

    def write(self) -> PddlText:
        model, r = self.model, self.restriction
        allowed = r.allowed if r is not None else None
        guards: dict[str, str] = {}
        if allowed is not None:
            for action in model.schemas:
                guard = self.name(f"ok_{action}")
                guards[action] = guard
        n = self.name
        goal = miniscoped(model.goal)
        goal_action = goal_fact = None
        derived: list[tuple[str, Formula]] = []
        if self.without_axioms:
            goal = self.expand(goal, {})
            goal_action, goal_fact = n("reach_goal"), n("goal_reached")
        elif self.split_goal:
            goal = self.split(goal, derived)
        constants = self.without_axioms or bool(derived)
        by_type: dict[str, list[str]] = {}
        for o in self.objects:
            by_type.setdefault(model.objects[o], []).append(n(o))
        domain_name = n(model.name + "_domain")
        out = [f"(define (domain {domain_name})", f" (:requirements {' '.join(self.requirements())})", " (:types"]
        for t, parent in self.model.types.items():
            out.append(f"   {n(t)} - {n(parent) if parent is not None else 'object'}")
        out.append(" )")
        if constants:  # conditions in the domain name objects: they are the domain's
            out.append(" (:constants")
            out.extend(f"   {' '.join(members)} - {n(t)}" for t, members in by_type.items())
            out.append(" )")
        out.append(" (:predicates")
        if goal_fact is not None:
            out.append(f"   ({goal_fact})")
        out.extend(f"   ({n(name)})" for name, _ in derived)
        for fluent, arg_types in model.fluents.items():
            params = " ".join(f"?a{i} - {n(t)}" for i, t in enumerate(arg_types))
            out.append(f"   ({n(fluent)}{' ' + params if params else ''})")
        for action, guard in guards.items():
            params = " ".join(f"?{p.name} - {n(p.type)}" for p in model.schemas[action].parameters)
            out.append(f"   ({guard}{' ' + params if params else ''})")
        out.append(" )")
        for name, body in derived:
            out.append(f" (:derived ({n(name)}) {self.formula(body)})")
        for action, schema in model.schemas.items():
            if allowed is not None and not allowed.get(action):
                continue  # no instance of it can matter
            params = " ".join(f"?{p.name} - {n(p.type)}" for p in schema.parameters)
            precondition = miniscoped(schema.precondition)
            if self.without_axioms:
                precondition = self.expand(precondition, {})
            pre = self.formula(precondition)
            if action in guards:
                guard = f"({guards[action]}{''.join(' ?' + p.name for p in schema.parameters)})"
                pre = f"(and {guard} {pre})"
            effects = " ".join(
                self.atom(e.atom) if e.value else f"(not {self.atom(e.atom)})"
                for e in sorted(schema.effects, key=lambda e: e.value)
            )
            out.append(f" (:action {n(action)}")
            out.append(f"  :parameters ({params})")
            out.append(f"  :precondition {pre}")
            out.append(f"  :effect (and {effects}))")
        if goal_action is not None:
            out.append(f" (:action {goal_action}")
            out.append("  :parameters ()")
            out.append(f"  :precondition {self.formula(goal)}")
            out.append(f"  :effect ({goal_fact}))")
        out.append(")")
        domain = "\n".join(out) + "\n"

        facts = sorted(r.facts if r is not None else model.init)
        out = [f"(define (problem {n(model.name)})", f" (:domain {domain_name})"]
        if not constants:
            out.append(" (:objects")
            out.extend(f"   {' '.join(members)} - {n(t)}" for t, members in by_type.items())
            out.append(" )")
        out.append(" (:init")
        out.extend(f"   ({' '.join(n(x) for x in fact)})" for fact in facts)
        for action, guard in guards.items():
            for instance in sorted(allowed.get(action, ())):  # type: ignore[union-attr]
                out.append(f"   ({guard}{''.join(' ' + n(o) for o in instance)})")
        out.append(" )")
        out.append(f" (:goal {f'({goal_fact})' if goal_fact is not None else self.formula(goal)})")
        out.append(")")
        problem = "\n".join(out) + "\n"
        return PddlText(domain, problem, {v: k for k, v in self.to_pddl.items()}, goal_action)

    def split(self, goal: Formula, derived: list[tuple[str, Formula]]) -> Formula:
        """``goal`` with each quantified conjunct (or its negation) replaced by a derived predicate
        of its own, when there are several: the translator grounds a derived predicate over its own
        variables, but the goal's quantifiers all together (the product of their classes)."""
        parts = conjuncts(goal)
        quantified = [p for p in parts if isinstance(p.operand if isinstance(p, Not) else p, Quantified)]
        if len(quantified) < 2:
            return goal
        out: list[Formula] = []
        for part in parts:
            inner = part.operand if isinstance(part, Not) else part
            if not isinstance(inner, Quantified):
                out.append(part)
                continue
            name = f"goal_part_{len(derived) + 1}"
            derived.append((name, inner))
            out.append(Not(Atom(name, ())) if isinstance(part, Not) else Atom(name, ()))
        return And(tuple(out))

    def expand(self, f: Formula, env: dict[Var, str]) -> Formula:
        """``f`` with its quantifiers expanded over the objects (their variables replaced)."""
        if isinstance(f, Atom):
            return Atom(f.fluent, tuple(env.get(a, a) if isinstance(a, Var) else a for a in f.args))
        if isinstance(f, Not):
            return Not(self.expand(f.operand, env))
        if isinstance(f, And):
            return And(tuple(self.expand(o, env) for o in f.operands))
        if isinstance(f, Or):
            return Or(tuple(self.expand(o, env) for o in f.operands))
        if isinstance(f, Quantified):
            kept = set(self.objects)
            parts: list[Formula] = []
            for values in itertools.product(
                *([o for o in self.model.objects_of(v.type) if o in kept] for v in f.variables)
            ):
                parts.append(self.expand(f.body, {**env, **dict(zip(f.variables, values, strict=True))}))
            return And(tuple(parts)) if f.kind == "forall" else Or(tuple(parts))
        return f

    def requirements(self) -> list[str]:
        found = {":strips", ":typing"}
        formulas: list[Formula] = [self.model.goal, *(s.precondition for s in self.model.schemas.values())]
        for f in _walk(formulas):
            if isinstance(f, Not):
                found.add(":negative-preconditions")
            elif isinstance(f, Or) or (isinstance(f, Quantified) and self.without_axioms):
                found.add(":disjunctive-preconditions")
            elif isinstance(f, Quantified):
                found.add(":existential-preconditions" if f.kind == "exists" else ":universal-preconditions")
        if self.split_goal and not self.without_axioms:
            found.add(":derived-predicates")  # harmless when the goal needs none
        order = [":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions"]
        order += [":existential-preconditions", ":universal-preconditions", ":derived-predicates"]
        return [r for r in order if r in found]

    def atom(self, atom: Atom) -> str:
        args = "".join(" ?" + a.name if isinstance(a, Var) else " " + self.name(a) for a in atom.args)
        return f"({self.name(atom.fluent)}{args})"

    def formula(self, f: Formula) -> str:
        if isinstance(f, Atom):
            return self.atom(f)
        if isinstance(f, Not):
            return f"(not {self.formula(f.operand)})"
        if isinstance(f, And):
            return f"(and {' '.join(self.formula(o) for o in f.operands)})"
        if isinstance(f, Or):
            return f"(or {' '.join(self.formula(o) for o in f.operands)})"
        if isinstance(f, Quantified):
            variables = " ".join(f"?{v.name} - {self.name(v.type)}" for v in f.variables)
            return f"({f.kind} ({variables}) {self.formula(f.body)})"
        assert isinstance(f, Const)
        return "(and)" if f.value else "(or)"


def _walk(formulas: Iterable[Formula]) -> Iterable[Formula]:
    for f in formulas:
        yield f
        if isinstance(f, Not):
            yield from _walk([f.operand])
        elif isinstance(f, (And, Or)):
            yield from _walk(f.operands)
        elif isinstance(f, Quantified):
            yield from _walk([f.body])
