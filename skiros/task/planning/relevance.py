"""Relevance analysis: the part of a planning problem that can matter for its goal.

Fast Downward's translator grounds every action over every combination of objects that its
reachability analysis allows: a pick and a place over every part × location, 480 000 actions
for 1000 parts, most of which no plan would take. :func:`restrictions` gives smaller
problems to try first, each a sub-problem of the one after it:

1. **relevant, with symmetry**: the action instances found by chaining backwards from the
   goal (``_Relevance``), with objects that are interchangeable for the goal (same
   type, same facts, not named by the goal: 100 identical announced alternators on one
   pallet) represented by as many of them as the goal has quantified variables;
2. **relevant**: the same without the symmetry reduction;
3. **full**: every action instance.

In each, a fact that no condition can read is left out (it cannot change what a plan does),
and in the first two an object that no kept instance names and that no quantifier can tell
apart from an absent one (its facts make the quantifier's body false, for ``exists``, or
true, for ``forall``, whatever else holds). Restricting action instances and leaving out such
objects only removes plans, never adds one, so every plan of a sub-problem is a plan of the
full problem — the planner validates it against the full model all the same — and a
sub-problem without a plan sends the planner to the next one.

The backward chaining: a needed literal (an atom that must become true, or false) that does
not already hold in the initial state is achieved by the action schemas with a matching
effect; the effect binds some parameters, the others are bound by the action's positive
pre-conditions matched against the initial facts, else against the facts its instances found
so far make true (the atom with the most bound arguments first, a static one of equal ones),
then by its other effects matched against the needed literals (those that do not hold yet
first: put the part where it is needed, not back where it was), and the rest range over their
type. The found instances' pre-conditions are needed in turn. A literal that holds initially
is needed again once a found instance undoes it for another (the gripper must be empty for the
second pick; a pick taking its own part off the pallet does not count). Like a relaxed plan,
this can miss instances a plan needs (a detour the goal does not hint at); the next
sub-problem has them.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

from skiros.task.planning.model import (
    And,
    Atom,
    Const,
    Fact,
    Formula,
    Model,
    Not,
    Or,
    Quantified,
    Schema,
    Var,
    atoms,
    conjuncts,
)
from skiros.task.planning.state import DeadlineExceeded, State


@dataclass(frozen=True)
class Wild:
    """An atom argument that any object of ``type`` fills (a quantified variable); ``every``:
    all of them are needed (a ``forall``, or an ``exists`` under ``not``)."""

    type: str
    every: bool = False


#: a needed literal: (value, fluent, argument...) with arguments object names or Wild
Literal = tuple


@dataclass(frozen=True)
class Restriction:
    """A sub-problem: ``allowed`` ground instances per action (None: every instance),
    the ``objects`` and the initial ``facts`` it keeps."""

    level: str
    allowed: dict[str, frozenset[tuple[str, ...]]] | None
    objects: frozenset[str]
    facts: frozenset[Fact]

    @property
    def instances(self) -> int | None:
        return None if self.allowed is None else sum(len(v) for v in self.allowed.values())

    def describe(self) -> str:
        what = "every action instance" if self.allowed is None else f"{self.instances} action instances"
        return f"{self.level}: {what}, {len(self.objects)} objects, {len(self.facts)} facts"


def restrictions(model: Model, deadline: float | None = None) -> Iterator[Restriction]:
    """The sub-problems to plan for, smallest first (see the module doc); each differs from
    the one before it. Computed one at a time: a plan of the first spares the others.
    ``deadline`` (a ``time.perf_counter`` value) bounds the analysis
    (:class:`~skiros.task.planning.state.DeadlineExceeded`)."""
    seen: list[Restriction] = []
    for level, symmetry in (("relevant, with symmetry", True), ("relevant", False)):
        allowed = _Relevance(model, symmetry, deadline).run()
        found = _restricted(model, level, allowed)
        if any(found.allowed == s.allowed and found.objects == s.objects for s in seen):
            continue
        seen.append(found)
        yield found
    yield full(model)


def full(model: Model) -> Restriction:
    """The whole problem, without the facts no condition can read."""
    readers = _Readers(model, None)
    return Restriction("full", None, frozenset(model.objects), frozenset(f for f in model.init if readers.reads(f)))


def _restricted(model: Model, level: str, allowed: dict[str, frozenset[tuple[str, ...]]]) -> Restriction:
    keep = set(_goal_constants(model))
    for instances in allowed.values():
        for instance in instances:
            keep.update(instance)
    # each quantifier with the values its formula's parameters take: none in the goal, each
    # allowed instance's (as far as the quantifier names them) in a pre-condition
    contexts: list[tuple[Quantified, list[dict[Var, str]]]] = [(q, [{}]) for q in _quantifiers([model.goal])]
    for name, instances in allowed.items():
        schema = model.schemas[name]
        for q in _quantifiers([schema.precondition]):
            named = [k for k, p in enumerate(schema.parameters) if p in _parameters_in(q, schema.parameters)]
            seen = {tuple(i[k] for k in named) for i in instances}
            contexts.append(
                (q, [{schema.parameters[k]: v for k, v in zip(named, values, strict=True)} for values in seen])
            )
    for q, envs in contexts:
        for v in q.variables:
            for o in model.objects_of(v.type):
                if o not in keep and not all(_indifferent(model, q, {**env, v: o}, o) for env in envs):
                    keep.add(o)
    readers = _Readers(model, allowed)
    facts = frozenset(f for f in model.init if all(o in keep for o in f[1:]) and readers.reads(f))
    return Restriction(level, allowed, frozenset(keep), facts)


# -- backward chaining -------------------------------------------------------------------------
#: where candidate facts for a binding come from, tried in order: the first that has some wins
_Sources = tuple[Callable[[str, dict[int, str]], Iterable[Fact]], ...]


@dataclass(frozen=True)
class _Parts:
    """What the chaining reads of a schema: its positive pre-condition atoms, its effects."""

    schema: Schema
    pre: tuple[Atom, ...]
    adds: tuple[Atom, ...]
    deletes: tuple[Atom, ...]

    @classmethod
    def of(cls, schema: Schema) -> _Parts:
        pre = tuple(c for c in conjuncts(schema.precondition) if isinstance(c, Atom))
        adds = tuple(e.atom for e in schema.effects if e.value)
        deletes = tuple(e.atom for e in schema.effects if not e.value)
        return cls(schema, pre, adds, deletes)


class _Relevance:
    def __init__(self, model: Model, symmetry: bool, deadline: float | None = None) -> None:
        self.model, self.deadline = model, deadline
        self.init = State(model.init)
        self.reached = State(model.init)
        self.achievers: dict[tuple[str, bool], list[tuple[_Parts, Atom]]] = {}
        changing: set[str] = set()
        for schema in model.schemas.values():
            parts = _Parts.of(schema)
            for e in schema.effects:
                self.achievers.setdefault((e.atom.fluent, e.value), []).append((parts, e.atom))
                changing.add(e.atom.fluent)
        self.static = frozenset(model.fluents) - changing
        self.reps = _representatives(model) if symmetry else None
        self.instances: dict[str, set[tuple[str, ...]]] = {name: set() for name in model.schemas}
        self.needed: set[Literal] = set()
        self.needed_facts = {True: State(), False: State()}  # ground needed literals, by value
        self.queue: deque[Literal] = deque()
        self.waiting: set[Literal] = set()  # needed, holding initially, not undone for another
        self.waiting_patterns: dict[str, list[Literal]] = {}
        self.negative_patterns: dict[str, list[Literal]] = {}
        # who needs a literal, who undoes it (instances as (action, arguments); the goal as None)
        self.needers: dict[Literal, set[Any]] = {}
        self.undoers: dict[Literal, set[Any]] = {}
        # rule 1: initial facts first (they cost nothing), else those reached so far
        self.from_facts: _Sources = (self.init.matching, self.reached.matching)
        # rule 2: needed facts that do not hold yet first (putting a part where it is is no progress)
        true, false = self.needed_facts[True], self.needed_facts[False]
        self.to_true: _Sources = (
            lambda f, b: [x for x in true.matching(f, b) if x not in self.init],
            true.matching,
        )
        self.to_false: _Sources = (lambda f, b: [x for x in false.matching(f, b) if x in self.init], false.matching)

    def run(self) -> dict[str, frozenset[tuple[str, ...]]]:
        for literal in _literals(self.model.goal, {}, True):
            self.need(literal, None)
        done = 0
        while self.queue:
            self.process(self.queue.popleft())
            done += 1
            if self.deadline is not None and done % 256 == 0 and time.perf_counter() > self.deadline:
                raise DeadlineExceeded()
        return {name: frozenset(found) for name, found in self.instances.items()}

    def need(self, literal: Literal, by: Any) -> None:
        self.needers.setdefault(literal, set()).add(by)
        if literal in self.needed:
            if literal in self.waiting and self._undone(literal):
                self.waiting.discard(literal)
                self.queue.append(literal)
            return
        self.needed.add(literal)
        if not any(isinstance(a, Wild) for a in literal[2:]):
            self.needed_facts[literal[0]].add(literal[1:])
        self.queue.append(literal)

    def process(self, literal: Literal) -> None:
        value, fluent, args = literal[0], literal[1], literal[2:]
        if not any(isinstance(a, Wild) for a in args):
            if ((literal[1:] in self.init) == value) and not self._undone(literal):
                self.waiting.add(literal)
                return
        elif value:
            if any(_fits(args, f[1:], self.model) for f in self.init.matching(fluent, _fixed(args))):
                self.waiting_patterns.setdefault(fluent, []).append(literal)
                return
        else:  # no fact may match: each one that holds must be made false
            self.negative_patterns.setdefault(fluent, []).append(literal)
            for fact in list(self.reached.matching(fluent, _fixed(args))):
                if _fits(args, fact[1:], self.model):
                    self.need((False, *fact), literal)
            return
        self.expand(literal)

    def expand(self, literal: Literal) -> None:
        value, fluent, args = literal[0], literal[1], literal[2:]
        achieved = None if any(isinstance(a, Wild) for a in args) else literal[1:]
        for parts, effect in self.achievers.get((fluent, value), ()):
            unified = self.unify(parts.schema, effect, args)
            if unified is not None:
                env, types, every = unified
                for instance in self.complete(parts, env, types, every, achieved):
                    self.add(parts.schema, instance)

    def unify(
        self, schema: Schema, effect: Atom, args: tuple
    ) -> tuple[dict[Var, str], dict[Var, str], set[Var]] | None:
        """The parameter values (and narrowed types) with which ``effect`` gives ``args``."""
        model = self.model
        env: dict[Var, str] = {}
        types: dict[Var, str] = {}
        every: set[Var] = set()
        for ea, la in zip(effect.args, args, strict=True):
            if isinstance(ea, Var):
                if isinstance(la, Wild):
                    narrowed = model.narrower(types.get(ea, ea.type), la.type)
                    if narrowed is None:
                        return None
                    types[ea] = narrowed
                    if la.every:
                        every.add(ea)
                elif env.get(ea, la) != la:
                    return None
                else:
                    env[ea] = la
            elif isinstance(la, Wild):
                if not model.is_a(ea, la.type):
                    return None
            elif ea != la:
                return None
        for p in schema.parameters:
            types.setdefault(p, p.type)
        for p, o in env.items():
            if not model.is_a(o, types[p]):
                return None
        return env, types, every

    def complete(
        self, parts: _Parts, env: dict[Var, str], types: dict[Var, str], every: set[Var], achieved: Fact | None
    ) -> Iterator[tuple[str, ...]]:
        """Instances of the schema extending ``env``: free parameters bound by its positive
        pre-conditions over the initial, then the reached facts; then by its effects over the
        needed literals; then by their type (see the module doc)."""
        params = parts.schema.parameters
        for env1 in self._bind(list(parts.pre), env, types, every, self.from_facts, achieved):
            if len(env1) == len(params):
                yield tuple(env1[p] for p in params)
                continue
            for env2 in self._bind(list(parts.adds), env1, types, every, self.to_true, None):
                for env3 in self._bind(list(parts.deletes), env2, types, every, self.to_false, None):
                    yield from self._enumerate([p for p in params if p not in env3], env3, types, every, params)

    def _bind(
        self,
        todo: list[Atom],
        env: dict[Var, str],
        types: dict[Var, str],
        every: set[Var],
        sources: _Sources,
        skip: Fact | None,
    ) -> Iterator[dict[Var, str]]:
        """``env`` extended by candidate facts for the atoms of ``todo``: the atom with the most
        bound arguments first (of equal ones a static one), its candidates from the first of
        ``sources`` that has some (never ``skip``, the fact being achieved); an atom without
        candidates is passed over."""
        best, best_rank = None, None
        for atom in todo:
            free = bound = 0
            for x in atom.args:
                if isinstance(x, Var) and x in types and x not in env:
                    free += 1
                else:
                    bound += 1
            if free:
                rank = (-bound, atom.fluent not in self.static)
                if best_rank is None or rank < best_rank:
                    best, best_rank = atom, rank
        if best is None:
            yield env
            return
        rest = [a for a in todo if a is not best]
        fixed = {}
        for i, x in enumerate(best.args):
            if not isinstance(x, Var):
                fixed[i] = x
            elif x in env:
                fixed[i] = env[x]
        for source in sources:
            candidates = [
                b
                for fact in sorted(source(best.fluent, fixed))
                if fact != skip and (b := self._match(best, fact, env, types, every)) is not None
            ]
            if candidates:
                for bound_env in candidates:
                    yield from self._bind(rest, bound_env, types, every, sources, skip)
                return
        yield from self._bind(rest, env, types, every, sources, skip)

    def _match(
        self, atom: Atom, fact: Fact, env: dict[Var, str], types: dict[Var, str], every: set[Var]
    ) -> dict[Var, str] | None:
        """``env`` with ``atom``'s parameters bound to ``fact``'s arguments, or None."""
        bound = dict(env)
        for x, o in zip(atom.args, fact[1:], strict=True):
            if isinstance(x, Var):
                if x not in types:
                    continue  # a quantified variable inside the pre-condition, not a parameter
                have = bound.get(x)
                if have is None:
                    if not self.model.is_a(o, types[x]) or not self._usable(o, x, every):
                        return None
                    bound[x] = o
                elif have != o:
                    return None
            elif x != o:
                return None
        return bound

    def _usable(self, o: str, param: Var, every: set[Var]) -> bool:
        """Whether ``o`` may fill ``param`` (with symmetry: a representative, unless all are needed)."""
        return self.reps is None or param in every or o in self.reps

    def _enumerate(
        self, free: list[Var], env: dict[Var, str], types: dict[Var, str], every: set[Var], params: tuple[Var, ...]
    ) -> Iterator[tuple[str, ...]]:
        if not free:
            yield tuple(env[p] for p in params)
            return
        p, rest = free[0], free[1:]
        for o in self.model.objects_of(types[p]):
            if self._usable(o, p, every):
                yield from self._enumerate(rest, {**env, p: o}, types, every, params)

    def add(self, schema: Schema, instance: tuple[str, ...]) -> None:
        found = self.instances[schema.name]
        if instance in found:
            return
        found.add(instance)
        key = (schema.name, instance)
        env = dict(zip(schema.parameters, instance, strict=True))
        for literal in _literals(schema.precondition, env, True):
            self.need(literal, key)
        for e in schema.effects:
            fact = e.atom.ground(env)
            if e.value:
                self.reached.add(fact)
                self._undo((False, *fact), key)
                for pattern in self.negative_patterns.get(fact[0], ()):
                    if _fits(pattern[2:], fact[1:], self.model):
                        self.need((False, *fact), pattern)
            else:
                self._undo((True, *fact), key)
                for pattern in list(self.waiting_patterns.get(fact[0], ())):
                    if _fits(pattern[2:], fact[1:], self.model):
                        self.waiting_patterns[fact[0]].remove(pattern)
                        self.expand(pattern)

    def _undo(self, literal: Literal, by: Any) -> None:
        """``by`` makes ``literal`` false: if another needs it and it held initially, achieve it too."""
        self.undoers.setdefault(literal, set()).add(by)
        if literal in self.waiting and self._undone(literal):
            self.waiting.discard(literal)
            self.queue.append(literal)

    def _undone(self, literal: Literal) -> bool:
        """Whether an instance undoes ``literal`` that someone else needs (an instance consuming
        its own pre-condition, as a pick takes the part off the pallet, does not count)."""
        undoers = self.undoers.get(literal)
        if not undoers:
            return False
        needers = self.needers.get(literal, set())
        return any(n != u for n in needers for u in undoers)


def _fixed(args: tuple) -> dict[int, str]:
    return {i: a for i, a in enumerate(args) if not isinstance(a, Wild)}


def _fits(args: tuple, values: tuple[str, ...], model: Model) -> bool:
    return all(model.is_a(v, a.type) if isinstance(a, Wild) else a == v for a, v in zip(args, values, strict=True))


def _literals(f: Formula, env: dict[Var, str], value: bool, every: bool = False) -> Iterator[Literal]:
    """The literals ``f`` (with ``env``'s parameter values) can need: atoms with the value
    they must take, quantified variables as :class:`Wild` arguments."""
    if isinstance(f, Atom):
        args = []
        for a in f.args:
            if isinstance(a, Var):
                args.append(env[a] if a in env else Wild(a.type, every))
            else:
                args.append(a)
        yield (value, f.fluent, *args)
    elif isinstance(f, Not):
        yield from _literals(f.operand, env, not value, every)
    elif isinstance(f, (And, Or)):
        for o in f.operands:
            yield from _literals(o, env, value, every)
    elif isinstance(f, Quantified):
        universal = (f.kind == "forall") == value
        yield from _literals(f.body, env, value, every or universal)


# -- symmetry ------------------------------------------------------------------------------------
def _goal_constants(model: Model) -> set[str]:
    named = {a for atom in atoms(model.goal) for a in atom.args if isinstance(a, str)}
    for schema in model.schemas.values():
        named.update(a for atom in atoms(schema.precondition) for a in atom.args if isinstance(a, str))
        named.update(a for e in schema.effects for a in e.atom.args if isinstance(a, str))
    return named


def _representatives(model: Model) -> set[str]:
    """Objects standing for their symmetry class: of objects with the same type and the same
    facts (up to themselves) that the goal and the actions do not name, the first few (as
    many as the goal has quantified variables); every named object stands for itself."""
    named = _goal_constants(model)
    per_object: dict[str, list[tuple]] = {o: [] for o in model.objects}
    for fact in model.init:
        for o in set(fact[1:]):
            if o in per_object:
                per_object[o].append(tuple(None if x == o else x for x in fact))
    classes: dict[tuple, list[str]] = {}
    for o in sorted(model.objects):
        key = ("named", o) if o in named else (model.objects[o], frozenset(per_object[o]))
        classes.setdefault(key, []).append(o)
    k = max(1, sum(len(q.variables) for q in _quantifiers([model.goal])))
    return {o for members in classes.values() for o in members[:k]}


def _quantifiers(formulas: list[Formula]) -> Iterator[Quantified]:
    for f in formulas:
        if isinstance(f, Quantified):
            yield f
            yield from _quantifiers([f.body])
        elif isinstance(f, Not):
            yield from _quantifiers([f.operand])
        elif isinstance(f, (And, Or)):
            yield from _quantifiers(list(f.operands))


def _indifferent(model: Model, q: Quantified, env: dict[Var, str], o: str) -> bool:
    """Whether ``o`` (bound in ``env``), which no kept action instance names, cannot change
    ``q``'s truth: its facts (fixed at their initial values) make ``q``'s body false for
    ``exists``, true for ``forall``, whatever the facts of other objects are."""
    return _three_valued(q.body, env, o, model.init) is (q.kind == "forall")


def _parameters_in(f: Formula, parameters: tuple[Var, ...]) -> set[Var]:
    """The parameters among ``parameters`` that ``f`` names."""
    return {a for atom in atoms(f) for a in atom.args if isinstance(a, Var) and a in parameters}


def _three_valued(f: Formula, env: dict[Var, str], o: str, init: frozenset[Fact]) -> bool | None:
    """``f`` in Kleene logic: atoms about ``o`` with every argument known take their initial
    value, everything else is unknown (None)."""
    if isinstance(f, Atom):
        args = [env.get(a) if isinstance(a, Var) else a for a in f.args]
        if any(a is None for a in args) or o not in args:
            return None
        return (f.fluent, *args) in init
    if isinstance(f, Not):
        inner = _three_valued(f.operand, env, o, init)
        return None if inner is None else not inner
    if isinstance(f, And):
        values = [_three_valued(x, env, o, init) for x in f.operands]
        return False if False in values else (True if all(x is True for x in values) else None)
    if isinstance(f, Or):
        values = [_three_valued(x, env, o, init) for x in f.operands]
        return True if True in values else (False if all(x is False for x in values) else None)
    if isinstance(f, Const):
        return f.value
    return None


# -- facts no condition reads --------------------------------------------------------------------
class _Readers:
    """The atoms of the goal and of the pre-conditions, as patterns a fact can match: an object,
    a parameter (any value it takes in ``allowed``, or any object of its type) or a quantified
    variable (any object of its type)."""

    def __init__(self, model: Model, allowed: dict[str, frozenset[tuple[str, ...]]] | None) -> None:
        self.model = model
        self.ground: set[Fact] = set()
        self.patterns: dict[str, list[tuple]] = {}
        sources: list[tuple[Formula, dict[Var, frozenset[str]]]] = [(model.goal, {})]
        for schema in model.schemas.values():
            values: dict[Var, frozenset[str]] = {}
            if allowed is not None:
                instances = allowed.get(schema.name, frozenset())
                if not instances:
                    continue
                values = {p: frozenset(i[k] for i in instances) for k, p in enumerate(schema.parameters)}
            sources.append((schema.precondition, values))
        for formula, values in sources:
            for atom in atoms(formula):
                if all(isinstance(a, str) for a in atom.args):
                    self.ground.add((atom.fluent, *atom.args))  # type: ignore[arg-type]
                    continue
                pattern = tuple(values.get(a, a.type) if isinstance(a, Var) else frozenset([a]) for a in atom.args)
                self.patterns.setdefault(atom.fluent, []).append(pattern)
        for fluent, found in self.patterns.items():
            self.patterns[fluent] = list(dict.fromkeys(found))

    def reads(self, fact: Fact) -> bool:
        if fact in self.ground:
            return True
        model = self.model
        for pattern in self.patterns.get(fact[0], ()):
            if all(
                (o in accept) if isinstance(accept, frozenset) else model.is_a(o, accept)
                for accept, o in zip(pattern, fact[1:], strict=True)
            ):
                return True
        return False
