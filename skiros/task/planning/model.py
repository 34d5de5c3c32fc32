"""The planning problem as plain data: objects by type, true facts, action schemas, formulas.

unified-planning's model is the problem that skiros writes (:mod:`skiros.task.planning.pddl`)
and exports; its expressions are walked by generic DAG walkers, which makes its plan
validator and PDDL writer slow on large problems (0.5 s to validate 200 steps at 100 parts,
0.4 s to write the problem at 1000). :func:`read_problem` copies a problem once into this
compact form — names for objects, types and fluents, facts as tuples, formulas as small
frozen dataclasses — on which relevance analysis (:mod:`~skiros.task.planning.relevance`),
the plan validator (:mod:`~skiros.task.planning.validator`) and the PDDL text for the
planner (:mod:`~skiros.task.planning.pddl_text`) work.

It holds what skiros writes: boolean fluents, instantaneous actions whose effects set
fluents of their parameters true or false, conditions and goals made of atoms, ``not``,
``and``, ``or``, ``exists`` and ``forall``. Anything else raises :class:`ModelError`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from unified_planning.model import OperatorKind

from skiros.world.errors import WorldModelError

#: a true fact: the fluent's name, then its arguments' object names
Fact = tuple[str, ...]


class ModelError(WorldModelError):
    """A unified-planning problem with something this package's planning model cannot hold."""


@dataclass(frozen=True, eq=False)
class Var:
    """A variable: an action parameter or a quantified variable (compared by identity)."""

    name: str
    type: str

    def __repr__(self) -> str:
        return f"?{self.name}"


#: an argument of an atom: an object name, or a variable
Term = str | Var


@dataclass(frozen=True)
class Atom:
    fluent: str
    args: tuple[Term, ...]

    def ground(self, env: Mapping[Var, str]) -> Fact:
        """The fact this atom names with ``env``'s values for its variables (all must be bound)."""
        return (self.fluent, *(env[a] if isinstance(a, Var) else a for a in self.args))

    def __str__(self) -> str:
        return f"({self.fluent}{''.join(' ' + str(a) for a in self.args)})"


@dataclass(frozen=True)
class Not:
    operand: Formula

    def __str__(self) -> str:
        return f"(not {self.operand})"


@dataclass(frozen=True)
class And:
    operands: tuple[Formula, ...]

    def __str__(self) -> str:
        return f"(and {' '.join(map(str, self.operands))})"


@dataclass(frozen=True)
class Or:
    operands: tuple[Formula, ...]

    def __str__(self) -> str:
        return f"(or {' '.join(map(str, self.operands))})"


@dataclass(frozen=True)
class Quantified:
    """``exists`` or ``forall`` ``variables`` (each ranging over the objects of its type) of ``body``."""

    kind: str
    variables: tuple[Var, ...]
    body: Formula

    def __str__(self) -> str:
        variables = " ".join(f"?{v.name} - {v.type}" for v in self.variables)
        return f"({self.kind} ({variables}) {self.body})"


@dataclass(frozen=True)
class Const:
    value: bool

    def __str__(self) -> str:
        return "(and)" if self.value else "(or)"


Formula = Atom | Not | And | Or | Quantified | Const
TRUE, FALSE = Const(True), Const(False)


@dataclass(frozen=True)
class Effect:
    """The action makes ``atom`` true (``value``) or false."""

    atom: Atom
    value: bool


@dataclass(frozen=True)
class Schema:
    """An action schema: its parameters, its precondition and its effects."""

    name: str
    parameters: tuple[Var, ...]
    precondition: Formula
    effects: tuple[Effect, ...]


@dataclass
class Model:
    """A planning problem: ``types`` (type -> parent type, None at the root), ``objects``
    (name -> type), ``fluents`` (name -> the types of its arguments), ``schemas`` (action
    name -> schema), ``init`` (the true facts; every other fact is false) and ``goal``."""

    name: str
    types: dict[str, str | None]
    objects: dict[str, str]
    fluents: dict[str, tuple[str, ...]]
    schemas: dict[str, Schema]
    init: frozenset[Fact]
    goal: Formula
    _ancestors: dict[str, frozenset[str]] = field(default_factory=dict, repr=False)
    _members: dict[str, tuple[str, ...]] = field(default_factory=dict, repr=False)

    def ancestors(self, t: str) -> frozenset[str]:
        """``t`` and every type above it."""
        found = self._ancestors.get(t)
        if found is None:
            chain: list[str] = []
            node: str | None = t
            while node is not None and node not in chain:
                chain.append(node)
                node = self.types.get(node)
            found = self._ancestors[t] = frozenset(chain)
        return found

    def is_subtype(self, t: str, of: str) -> bool:
        return of in self.ancestors(t)

    def is_a(self, obj: str, t: str) -> bool:
        """Whether the object ``obj`` is of type ``t`` (or of a subtype)."""
        own = self.objects.get(obj)
        return own is not None and t in self.ancestors(own)

    def objects_of(self, t: str) -> tuple[str, ...]:
        """The objects of type ``t`` or of a subtype, in name order."""
        found = self._members.get(t)
        if found is None:
            found = self._members[t] = tuple(sorted(o for o, ot in self.objects.items() if t in self.ancestors(ot)))
        return found

    def narrower(self, a: str, b: str) -> str | None:
        """The more specific of two types when one is below the other, else None (no object is both)."""
        if self.is_subtype(a, b):
            return a
        if self.is_subtype(b, a):
            return b
        return None


def atoms(formula: Formula) -> Iterator[Atom]:
    """Every atom of ``formula``."""
    if isinstance(formula, Atom):
        yield formula
    elif isinstance(formula, Not):
        yield from atoms(formula.operand)
    elif isinstance(formula, (And, Or)):
        for operand in formula.operands:
            yield from atoms(operand)
    elif isinstance(formula, Quantified):
        yield from atoms(formula.body)


def conjuncts(formula: Formula) -> list[Formula]:
    """The operands of a conjunction, nested ones flattened (a single formula otherwise)."""
    if isinstance(formula, And):
        return [c for operand in formula.operands for c in conjuncts(operand)]
    if formula == TRUE:
        return []
    return [formula]


def negation(formula: Formula) -> Formula:
    """``not formula`` with the negation pushed inwards (De Morgan, quantifier duality)."""
    if isinstance(formula, Not):
        return formula.operand
    if isinstance(formula, And):
        return Or(tuple(negation(o) for o in formula.operands))
    if isinstance(formula, Or):
        return And(tuple(negation(o) for o in formula.operands))
    if isinstance(formula, Quantified):
        dual = "forall" if formula.kind == "exists" else "exists"
        return Quantified(dual, formula.variables, negation(formula.body))
    if isinstance(formula, Const):
        return Const(not formula.value)
    return Not(formula)


def miniscoped(formula: Formula) -> Formula:
    """``formula`` with each ``exists`` over a conjunction split into the groups of conjuncts
    that share variables: ``exists c1 p1 c2 p2: A(c1, p1) and B(c2, p2)`` becomes ``(exists
    c1 p1: A) and (exists c2 p2: B)``, and a conjunct without any of its variables moves out.
    The same formula; but Fast Downward's translator grounds an existential goal as an axiom
    over every combination of its variables' objects, 16 384 for a goal of seven variables over
    four compartments and parts, where the groups need 44."""
    if isinstance(formula, Not):
        return Not(miniscoped(formula.operand))
    if isinstance(formula, And):
        return conjunction([miniscoped(o) for o in formula.operands])
    if isinstance(formula, Or):
        return Or(tuple(miniscoped(o) for o in formula.operands))
    if not isinstance(formula, Quantified):
        return formula
    body = miniscoped(formula.body)
    if formula.kind != "exists":
        return Quantified(formula.kind, formula.variables, body)
    parts = conjuncts(body)
    if isinstance(body, Quantified) and body.kind == "exists":
        variables, parts = (*formula.variables, *body.variables), conjuncts(body.body)
    else:
        variables = formula.variables
    groups: list[tuple[set[Var], list[Formula]]] = []
    outside: list[Formula] = []
    for part in parts:
        used = {v for v in variables if _mentions(part, v)}
        if not used:
            outside.append(part)
            continue
        joined = [g for g in groups if g[0] & used]
        merged = (used.union(*(g[0] for g in joined)), [f for g in joined for f in g[1]] + [part])
        groups = [g for g in groups if not any(g is j for j in joined)] + [merged]
    unused = [v for v in variables if not any(v in g[0] for g in groups)]
    if unused:  # still quantified (an empty class makes the existential false)
        if groups:
            groups[0] = (groups[0][0] | set(unused), groups[0][1])
        else:
            groups.append((set(unused), []))
    quantified = [
        Quantified("exists", tuple(v for v in variables if v in used), conjunction(members) if members else TRUE)
        for used, members in groups
    ]
    return conjunction([*outside, *quantified])


def _mentions(formula: Formula, v: Var) -> bool:
    return any(v in atom.args for atom in atoms(formula))


# -- reading unified-planning's model ------------------------------------------------------------
def read_problem(problem: Any, schemas: dict[Any, Schema] | None = None) -> Model:
    """The model of a unified-planning problem. ``schemas`` caches converted actions by the
    action object, so that re-plans with the same domain convert them once."""
    types: dict[str, str | None] = {}
    for t in problem.user_types:
        types[t.name] = t.father.name if t.father is not None else None
    objects = {o.name: o.type.name for o in problem.all_objects}
    fluents: dict[str, tuple[str, ...]] = {}
    for f in problem.fluents:
        if not f.type.is_bool_type():
            raise ModelError(f"fluent {f.name} is not boolean")
        fluents[f.name] = tuple(p.type.name for p in f.signature)
        default = problem.fluents_defaults.get(f)
        if default is None or not default.is_false():
            raise ModelError(f"fluent {f.name} has no default value false (the model is closed-world)")
    converted: dict[str, Schema] = {}
    for action in problem.actions:
        schema = schemas.get(action) if schemas is not None else None
        if schema is None:
            schema = read_action(action)
            if schemas is not None:
                schemas[action] = schema
        converted[schema.name] = schema
    init = set()
    for exp, value in problem.explicit_initial_values.items():
        if value.is_true():
            init.add((exp.fluent().name, *(_object_arg(a) for a in exp.args)))
        elif not value.is_false():
            raise ModelError(f"initial value of {exp} is not a boolean constant")
    goal = conjunction([_formula(g, {}) for g in problem.goals])
    return Model(problem.name, types, objects, fluents, converted, frozenset(init), goal)


def _object_arg(node: Any) -> str:
    if node.node_type is not OperatorKind.OBJECT_EXP:
        raise ModelError(f"initial fact argument {node} is not an object")
    return node.object().name


def read_action(action: Any) -> Schema:
    """The schema of a unified-planning instantaneous action."""
    if not hasattr(action, "preconditions") or not hasattr(action, "effects"):
        raise ModelError(f"action {action.name} is not an instantaneous action")
    params = {p.name: Var(p.name, p.type.name) for p in action.parameters}
    precondition = conjunction([_formula(c, params) for c in action.preconditions])
    effects = []
    for e in action.effects:
        if e.is_conditional() or e.is_forall() or not e.value.is_bool_constant():
            raise ModelError(f"action {action.name}: effect {e} is not a plain true/false assignment")
        atom = _formula(e.fluent, params)
        assert isinstance(atom, Atom)
        effects.append(Effect(atom, e.value.bool_constant_value()))
    return Schema(action.name, tuple(params.values()), precondition, tuple(effects))


def conjunction(parts: list[Formula]) -> Formula:
    """The conjunction of ``parts``, flattened (TRUE when empty, FALSE when one is)."""
    flat = [c for p in parts for c in conjuncts(p)]
    if any(c == FALSE for c in flat):
        return FALSE
    return TRUE if not flat else flat[0] if len(flat) == 1 else And(tuple(flat))


def _formula(node: Any, scope: Mapping[str, Var]) -> Formula:
    kind = node.node_type
    if kind is OperatorKind.FLUENT_EXP:
        return Atom(node.fluent().name, tuple(_term(a, scope) for a in node.args))
    if kind is OperatorKind.AND:
        return conjunction([_formula(a, scope) for a in node.args])
    if kind is OperatorKind.OR:
        return Or(tuple(_formula(a, scope) for a in node.args))
    if kind is OperatorKind.NOT:
        return Not(_formula(node.args[0], scope))
    if kind is OperatorKind.IMPLIES:
        return Or((negation(_formula(node.args[0], scope)), _formula(node.args[1], scope)))
    if kind in (OperatorKind.EXISTS, OperatorKind.FORALL):
        inner = dict(scope)
        variables = []
        for v in node.variables():
            var = Var(v.name, v.type.name)
            inner[v.name] = var
            variables.append(var)
        body = _formula(node.args[0], inner)
        return Quantified("exists" if kind is OperatorKind.EXISTS else "forall", tuple(variables), body)
    if kind is OperatorKind.BOOL_CONSTANT:
        return TRUE if node.bool_constant_value() else FALSE
    raise ModelError(f"unsupported expression {node} ({kind.name})")


def _term(node: Any, scope: Mapping[str, Var]) -> Term:
    kind = node.node_type
    if kind is OperatorKind.OBJECT_EXP:
        return node.object().name
    name = node.parameter().name if kind is OperatorKind.PARAM_EXP else None
    if kind is OperatorKind.VARIABLE_EXP:
        name = node.variable().name
    if name is None or name not in scope:
        raise ModelError(f"unsupported argument {node} ({kind.name})")
    return scope[name]
