"""A planning state (the set of true facts, indexed) and formula evaluation over it.

Quantifiers are evaluated as queries, not by enumerating every combination of objects:
``exists`` flattens its body into conjuncts and binds its variables from the facts that
match a positive atom (the index by fluent and argument gives them), choosing the most
selective atom first and checking each conjunct as soon as its variables are bound; only a
variable that no positive atom binds is enumerated over its type. ``forall x. φ`` is
``not exists x. not φ`` with the negation pushed inwards. A chain of seven ``some:``
variables over relations (``r1 connects r2``, ``r2 connects r3``…) costs what its matching
facts cost, where enumeration costs the product of the classes' sizes.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping

from skiros.task.errors import TaskError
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
    Var,
    conjuncts,
    negation,
)

#: how many search nodes pass between two looks at the clock (the first looks)
_CLOCK_EVERY = 2048


class DeadlineExceeded(TaskError):
    """The evaluation ran past its deadline (the planner reports it as a timeout)."""


class State:
    """True facts with indexes by fluent and by (fluent, argument position, object)."""

    def __init__(self, facts: Iterable[Fact] = ()) -> None:
        self.facts: set[Fact] = set()
        self._by_fluent: dict[str, set[Fact]] = {}
        self._by_arg: dict[tuple[str, int, str], set[Fact]] = {}
        for fact in facts:
            self.add(fact)

    def __contains__(self, fact: object) -> bool:
        return fact in self.facts

    def __len__(self) -> int:
        return len(self.facts)

    def add(self, fact: Fact) -> None:
        if fact in self.facts:
            return
        self.facts.add(fact)
        self._by_fluent.setdefault(fact[0], set()).add(fact)
        for i, o in enumerate(fact[1:]):
            self._by_arg.setdefault((fact[0], i, o), set()).add(fact)

    def remove(self, fact: Fact) -> None:
        if fact not in self.facts:
            return
        self.facts.discard(fact)
        self._by_fluent[fact[0]].discard(fact)
        for i, o in enumerate(fact[1:]):
            self._by_arg[(fact[0], i, o)].discard(fact)

    def matching(self, fluent: str, bound: Mapping[int, str]) -> set[Fact]:
        """A superset of the facts of ``fluent`` whose argument ``i`` is ``bound[i]`` (the
        smallest index set; callers check the rest)."""
        best = self._by_fluent.get(fluent, _EMPTY)
        for i, o in bound.items():
            found = self._by_arg.get((fluent, i, o), _EMPTY)
            if len(found) < len(best):
                best = found
        return best


_EMPTY: set[Fact] = set()


class Evaluator:
    """Evaluates formulas of ``model`` in ``state``; ``deadline`` (a ``time.perf_counter``
    value) bounds long quantifier searches (:class:`DeadlineExceeded`)."""

    def __init__(self, model: Model, state: State, deadline: float | None = None) -> None:
        self.model, self.state, self.deadline = model, state, deadline
        self._nodes = 0
        self._plans: dict[int, tuple[Quantified, list[Formula], list[Var], list[tuple[Var, ...]]]] = {}

    def holds(self, formula: Formula, env: Mapping[Var, str] | None = None) -> bool:
        return self._holds(formula, dict(env or {}))

    def _holds(self, f: Formula, env: dict[Var, str]) -> bool:
        if isinstance(f, Atom):
            return f.ground(env) in self.state.facts
        if isinstance(f, Not):
            return not self._holds(f.operand, env)
        if isinstance(f, And):
            return all(self._holds(o, env) for o in f.operands)
        if isinstance(f, Or):
            return any(self._holds(o, env) for o in f.operands)
        if isinstance(f, Quantified):
            witness = self._exists(f, env)
            return witness if f.kind == "exists" else not witness
        assert isinstance(f, Const)
        return f.value

    def _exists(self, f: Quantified, env: dict[Var, str]) -> bool:
        """``exists`` of ``f``: values that make its body true; of a ``forall``: a counterexample."""
        plan = self._plans.get(id(f))
        if plan is None or plan[0] is not f:
            search = f if f.kind == "exists" else Quantified("exists", f.variables, negation(f.body))
            plan = self._plans[id(f)] = (f, *_search_plan(search))
        return self._search(plan[1:], env, [False] * len(plan[1]))

    def _search(self, plan: _Plan, env: dict[Var, str], done: list[bool]) -> bool:
        """Whether values for the plan's unbound variables make all its conjuncts true."""
        parts, variables, part_vars = plan
        self._tick()
        checked: list[int] = []
        try:
            for i, part in enumerate(parts):
                if not done[i] and all(v in env for v in part_vars[i]):
                    done[i] = True
                    checked.append(i)
                    if not self._holds(part, env):
                        return False
            unbound = [v for v in variables if v not in env]
            if not unbound:
                return True
            best: tuple[Atom, set[Fact]] | None = None
            for i, part in enumerate(parts):
                if done[i] or not isinstance(part, Atom):
                    continue
                bound = {}
                for k, a in enumerate(part.args):
                    if not isinstance(a, Var):
                        bound[k] = a
                    elif a in env:
                        bound[k] = env[a]
                found = self.state.matching(part.fluent, bound)
                if not found:
                    return False  # a positive conjunct that no fact matches
                if best is None or len(found) < len(best[1]):
                    best = (part, found)
            if best is not None:
                atom, found = best
                for fact in found:
                    added = self._bind(atom, fact, env)
                    if added is None:
                        continue
                    try:
                        if self._search(plan, env, done):
                            return True
                    finally:
                        for v in added:
                            del env[v]
                return False
            var = unbound[0]  # no positive atom binds it: every object of its type
            for obj in self.model.objects_of(var.type):
                env[var] = obj
                try:
                    if self._search(plan, env, done):
                        return True
                finally:
                    del env[var]
            return False
        finally:
            for j in checked:
                done[j] = False

    def _bind(self, atom: Atom, fact: Fact, env: dict[Var, str]) -> list[Var] | None:
        """Bind ``atom``'s unbound variables to ``fact``'s arguments; None if they disagree
        (a bound value, a constant, a repeated variable, a type)."""
        added: list[Var] = []
        for a, o in zip(atom.args, fact[1:], strict=True):
            if isinstance(a, Var):
                have = env.get(a)
                if have is None:
                    if not self.model.is_a(o, a.type):
                        break
                    env[a] = o
                    added.append(a)
                    continue
                if have == o:
                    continue
            elif a == o:
                continue
            break
        else:
            return added
        for v in added:
            del env[v]
        return None

    def _tick(self) -> None:
        self._nodes += 1
        if self.deadline is not None and self._nodes % _CLOCK_EVERY == 1 and time.perf_counter() > self.deadline:
            raise DeadlineExceeded()


#: an existential as a search: its conjuncts, its variables, and each conjunct's free variables among them
_Plan = tuple[list[Formula], list[Var], list[tuple[Var, ...]]]


def _search_plan(f: Quantified) -> _Plan:
    """The conjuncts of an existential's body and its variables, nested existentials merged."""
    variables = list(f.variables)
    parts: list[Formula] = []
    stack = conjuncts(f.body)
    while stack:
        part = stack.pop(0)
        if isinstance(part, Quantified) and part.kind == "exists":
            variables.extend(part.variables)
            stack[:0] = conjuncts(part.body)
        else:
            parts.append(part)
    among = set(variables)
    return parts, variables, [tuple(dict.fromkeys(_free(p, among))) for p in parts]


def _free(f: Formula, among: set[Var]) -> list[Var]:
    """The variables of ``among`` that occur in ``f``."""
    if isinstance(f, Atom):
        return [a for a in f.args if isinstance(a, Var) and a in among]
    if isinstance(f, Not):
        return _free(f.operand, among)
    if isinstance(f, (And, Or)):
        return [v for o in f.operands for v in _free(o, among)]
    if isinstance(f, Quantified):
        return _free(f.body, among)
    return []
