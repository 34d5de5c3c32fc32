"""Goal states: what must hold in the world model when a goal-state task ends.

A goal is a formula over the world model's relations and boolean properties: facts
(``subject relation object``, ``subject property = true``), ``not``, ``all`` (and), ``any``
(or), and variables bound by ``some`` (there is an element of a class such that...) or
``forall`` (every element of a class...). The same structure is written in a task file's
``goal:`` section (see ``docs/planning.md``) and can be given to
:meth:`~skiros.task.TaskManager.achieve` as Python data.

:func:`parse_goal` turns that data into :class:`GoalNode` objects that remember where they
were written; :func:`resolve_goal` checks them against a world model (known relations and
properties, two arguments for a relation and a value for a property, known elements, types
that fit the relation's domain and range) and raises :class:`GoalError` with the goal's line.
This module needs no planner: it is what the task file parser uses.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from skiros.task.errors import TaskError
from skiros.world import WorldModel
from skiros.world import namespaces as ns

#: the keys a goal node may have, per kind
FACT_KEYS = ("relation", "property", "subject", "object", "value")
_VARIABLE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

#: A goal data path (keys and list indexes below ``goal``) -> 1-based line, when known.
LineOf = Callable[[tuple[str | int, ...]], int | None]


class GoalError(TaskError):
    """A goal that cannot be planned for: ``path``, ``line`` and ``key`` say where it was written."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None, key: str | None = None):
        self.path, self.line, self.key, self.reason = path, line, key, message
        where = f"{path}:{line}" if path and line else (path or "")
        super().__init__(f"{where}: {message}" if where else message)


@dataclass(frozen=True)
class GoalSource:
    """Where a goal node was written: the file, its line, and its key path (``goal.all[1]``)."""

    path: str | None = None
    line: int | None = None
    where: str = "goal"
    #: key of the node (``subject``, ``object``, a variable name) -> (line, key path)
    keys: dict[str, tuple[int | None, str]] = field(default_factory=dict, compare=False, hash=False)

    def error(self, message: str) -> GoalError:
        return GoalError(f"{self.where}: {message}", self.path, self.line, self.where)

    def at(self, key: str) -> GoalSource:
        """The source of one key of the node (the node's own when the key is not known)."""
        if key not in self.keys:
            return self
        line, where = self.keys[key]
        return GoalSource(self.path, line if line is not None else self.line, where)


@dataclass(frozen=True)
class Term:
    """An argument of a fact: an element name (``:compartment_a``) or a variable (``$part``)."""

    name: str
    variable: bool = False

    def __str__(self) -> str:
        return f"${self.name}" if self.variable else self.name


@dataclass(frozen=True)
class Fact:
    """``subject relation object`` or ``subject property = value`` (as written: names are not
    expanded until :func:`resolve_goal`)."""

    predicate: str
    kind: str  # "relation" or "property"
    subject: Term
    object: Term | None = None
    value: Any = None
    source: GoalSource = field(default_factory=GoalSource, compare=False)


@dataclass(frozen=True)
class Negation:
    operand: GoalNode
    source: GoalSource = field(default_factory=GoalSource, compare=False)


@dataclass(frozen=True)
class Conjunction:
    operands: tuple[GoalNode, ...]
    source: GoalSource = field(default_factory=GoalSource, compare=False)


@dataclass(frozen=True)
class Disjunction:
    operands: tuple[GoalNode, ...]
    source: GoalSource = field(default_factory=GoalSource, compare=False)


@dataclass(frozen=True)
class Quantified:
    """``some`` (exists) or ``forall`` over ``variables`` (name -> class), of ``body``."""

    quantifier: str
    variables: tuple[tuple[str, str], ...]
    body: GoalNode
    source: GoalSource = field(default_factory=GoalSource, compare=False)


GoalNode = Fact | Negation | Conjunction | Disjunction | Quantified


@dataclass(frozen=True)
class Goal:
    """A goal state: ``root`` must hold; ``path`` is the task file it came from (or None)."""

    root: GoalNode
    path: str | None = None

    def facts(self) -> Iterator[Fact]:
        """Every fact of the goal, in document order."""
        return _facts(self.root)


def _facts(node: GoalNode) -> Iterator[Fact]:
    if isinstance(node, Fact):
        yield node
    elif isinstance(node, Negation):
        yield from _facts(node.operand)
    elif isinstance(node, Quantified):
        yield from _facts(node.body)
    else:
        for operand in node.operands:
            yield from _facts(operand)


# -- the schema (a fragment of the task file's JSON schema) ------------------------------------
_NAME = {"type": "string", "minLength": 1}
_VARS = {"type": "object", "minProperties": 1, "additionalProperties": _NAME}
GOAL_NODE_SCHEMA: dict[str, Any] = {
    "title": "goal item",
    "type": "object",
    "properties": {
        "relation": _NAME,
        "property": _NAME,
        "subject": _NAME,
        "object": _NAME,
        "value": {"type": ["string", "number", "boolean"]},
        "not": {"$ref": "#/$defs/goal_node"},
        "all": {"type": "array", "minItems": 1, "items": {"$ref": "#/$defs/goal_node"}},
        "any": {"type": "array", "minItems": 1, "items": {"$ref": "#/$defs/goal_node"}},
        "some": _VARS,
        "forall": _VARS,
        "label": {"type": "string"},
    },
    "additionalProperties": False,
}
#: ``goal:`` is a list of items (all must hold) or one item
GOAL_SCHEMA: dict[str, Any] = {
    "title": "goal",
    "type": ["array", "object"],
    "if": {"type": "array"},
    "then": {"minItems": 1, "items": {"$ref": "#/$defs/goal_node"}},
    "else": {"$ref": "#/$defs/goal_node"},
}


#: ``goal:`` data as YAML or JSON gives it: one item (a mapping) or a list of items
GoalData = Mapping[str, Any] | Sequence[Mapping[str, Any]]


# -- data -> goal nodes ------------------------------------------------------------------------
def goal_key_path(path: tuple[str | int, ...]) -> str:
    text = "goal"
    for step in path:
        text += f"[{step}]" if isinstance(step, int) else f".{step}"
    return text


def parse_goal(data: Any, *, path: str | None = None, line_of: LineOf | None = None) -> Goal:
    """A :class:`Goal` from ``goal:`` data (a list of items, or one item; see the module doc).

    ``line_of`` maps a data path below ``goal`` to its line (the task file parser gives one);
    errors say the key path and, with it, the line."""
    return Goal(_Parser(path, line_of or (lambda _p: None)).node(data, ()), path)


class _Parser:
    def __init__(self, path: str | None, line_of: LineOf) -> None:
        self.path, self.line_of = path, line_of

    def source(self, at: tuple[str | int, ...], keys: Any = ()) -> GoalSource:
        located = {str(k[-1]): (self.line_of(k), goal_key_path(k)) for k in keys}
        return GoalSource(self.path, self.line_of(at), goal_key_path(at), located)

    def fail(self, message: str, at: tuple[str | int, ...]) -> GoalError:
        return self.source(at).error(message)

    def node(self, data: Any, at: tuple[str | int, ...]) -> GoalNode:
        if isinstance(data, list):
            if not data:
                raise self.fail("needs at least one item", at)
            return Conjunction(tuple(self.node(d, (*at, i)) for i, d in enumerate(data)), self.source(at))
        if not isinstance(data, dict) or not data:
            raise self.fail(
                "a goal item is a mapping such as {relation: skiros:contain, subject: ..., object: ...}, "
                f"got {data!r}",
                at,
            )
        unknown = [k for k in data if k not in (*FACT_KEYS, "not", "all", "any", "some", "forall", "label")]
        if unknown:
            allowed = [*FACT_KEYS, "not", "all", "any", "some", "forall"]
            close = difflib.get_close_matches(str(unknown[0]), allowed, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise self.fail(f"unknown key '{unknown[0]}' in a goal item{hint} (allowed: {', '.join(allowed)})", at)
        kinds = [k for k in ("relation", "property", "not", "all", "any") if k in data]
        quantifiers = [k for k in ("some", "forall") if k in data]
        if len(quantifiers) > 1:
            raise self.fail("give either some: or forall: in one goal item, not both", at)
        if len(kinds) != 1:
            what = " and ".join(kinds) if kinds else "none of them"
            extra = (*at, kinds[1]) if len(kinds) > 1 else at  # the second one written is too many
            raise self.fail(f"a goal item needs exactly one of relation, property, not, all, any (found {what})", extra)
        kind = kinds[0]
        if quantifiers and kind != "all":
            raise self.fail(f"{quantifiers[0]}: binds variables of an all: list, not of a {kind}: item", at)
        if kind in ("relation", "property"):
            return self.fact(data, kind, at)
        misplaced = [k for k in ("subject", "object", "value") if k in data]
        if misplaced:
            raise self.fail(f"'{misplaced[0]}' belongs to a relation or property fact, not to a {kind}: item", at)
        if kind == "not":
            return Negation(self.node(data["not"], (*at, "not")), self.source(at))
        items = data[kind]
        if not isinstance(items, list) or not items:
            raise self.fail(f"{kind}: needs a list of at least one goal item", (*at, kind))
        operands = tuple(self.node(d, (*at, kind, i)) for i, d in enumerate(items))
        if kind == "any":
            return Disjunction(operands, self.source(at))
        body = Conjunction(operands, self.source(at))
        if not quantifiers:
            return body
        q = quantifiers[0]
        variables = data[q]
        if not isinstance(variables, dict) or not variables:
            raise self.fail(f"{q}: maps variable names to classes ({q}: {{part: kit:Alternator}})", (*at, q))
        for name, cls in variables.items():
            if not _VARIABLE.match(str(name)):
                raise self.fail(f"'{name}' is not a valid variable name (letters, digits, _)", (*at, q, name))
            if not isinstance(cls, str) or not cls:
                raise self.fail(f"variable '{name}' needs a class (an OWL class name), got {cls!r}", (*at, q, name))
        keys = [(*at, q, name) for name in variables]
        return Quantified(q, tuple((str(k), v) for k, v in variables.items()), body, self.source(at, keys))

    def fact(self, data: dict[str, Any], kind: str, at: tuple[str | int, ...]) -> Fact:
        predicate = data[kind]
        if not isinstance(predicate, str) or not predicate:
            raise self.fail(f"{kind}: must name a {kind} (such as skiros:contain)", (*at, kind))
        if "subject" not in data:
            raise self.fail(f"the {kind} {predicate} needs a subject:", at)
        subject = self.term(data["subject"], (*at, "subject"))
        obj = self.term(data["object"], (*at, "object")) if "object" in data else None
        keys = [(*at, k) for k in (kind, "subject", "object", "value") if k in data]
        return Fact(predicate, kind, subject, obj, data.get("value"), self.source(at, keys))

    def term(self, value: Any, at: tuple[str | int, ...]) -> Term:
        if not isinstance(value, str) or not value:
            raise self.fail(f"must be an element name or a $variable, got {value!r}", at)
        if value.startswith("$"):
            if not _VARIABLE.match(value[1:]):
                raise self.fail(f"'{value}' is not a valid variable reference", at)
            return Term(value[1:], True)
        return Term(value)


# -- checking against a world model ------------------------------------------------------------
@dataclass(frozen=True)
class ResolvedFact:
    """A fact with full IRIs: ``subject``/``object`` are element IRIs, or variable names when
    ``subject_var``/``object_var``."""

    predicate: str
    kind: str
    subject: str
    subject_var: bool
    object: str | None = None
    object_var: bool = False
    value: bool = True
    source: GoalSource = field(default_factory=GoalSource, compare=False)


@dataclass(frozen=True)
class ResolvedQuantified:
    quantifier: str
    variables: tuple[tuple[str, str], ...]  # name -> class IRI
    body: Resolved
    source: GoalSource = field(default_factory=GoalSource, compare=False)


@dataclass(frozen=True)
class ResolvedNot:
    operand: Resolved
    source: GoalSource = field(default_factory=GoalSource, compare=False)


@dataclass(frozen=True)
class ResolvedAnd:
    operands: tuple[Resolved, ...]
    source: GoalSource = field(default_factory=GoalSource, compare=False)


@dataclass(frozen=True)
class ResolvedOr:
    operands: tuple[Resolved, ...]
    source: GoalSource = field(default_factory=GoalSource, compare=False)


Resolved = ResolvedFact | ResolvedQuantified | ResolvedNot | ResolvedAnd | ResolvedOr


def resolve_goal(goal: Goal, wm: WorldModel) -> Resolved:
    """``goal`` with full IRIs, checked against ``wm``; raises :class:`GoalError` at the goal's line,
    also for a goal that contradicts itself (a fact asked to hold and not to hold)."""
    resolved = _Resolver(wm).node(goal.root, {})
    _check_contradictions(resolved, wm.ns.compact)
    return resolved


def goal_items(node: Resolved) -> list[Resolved]:
    """The items of a goal as the task file lists them (``goal[0]``, ``goal[1]``...), or the goal
    itself when it is one item."""
    if isinstance(node, ResolvedAnd) and node.source.where == "goal":
        return list(node.operands)
    return [node]


def _literals(node: Resolved, positive: bool = True) -> Iterator[tuple[ResolvedFact, bool]]:
    """The facts every state reaching ``node`` must have, with their truth: the element facts of
    nested ``all`` and ``not`` (quantified and ``any`` items promise nothing fact by fact)."""
    if isinstance(node, ResolvedFact):
        if not node.subject_var and not node.object_var:
            yield node, positive
    elif isinstance(node, ResolvedNot):
        if isinstance(node.operand, (ResolvedFact, ResolvedNot)):
            yield from _literals(node.operand, not positive)
    elif isinstance(node, ResolvedAnd) and positive:
        for operand in node.operands:
            yield from _literals(operand, positive)


def _check_contradictions(resolved: Resolved, short: Callable[[str], str]) -> None:
    """Raise :class:`GoalError` for two goal facts that cannot both be true, at the second one's line."""
    seen: dict[tuple[str, str, str | None], tuple[bool, ResolvedFact]] = {}
    for fact, positive in _literals(resolved):
        wanted = positive if fact.kind == "relation" else positive == fact.value
        key = (fact.predicate, fact.subject, fact.object)
        if key in seen and seen[key][0] != wanted:
            first = seen[key][1]
            text = describe(ResolvedFact(fact.predicate, fact.kind, fact.subject, False, fact.object), short)
            line = f" (line {first.source.line})" if first.source.line else ""
            raise fact.source.error(
                f"the goal contradicts itself: {first.source.where}{line} asks for {'' if seen[key][0] else 'not '}"
                f"{text}, this asks for {'' if wanted else 'not '}{text}; no world has both"
            )
        seen.setdefault(key, (wanted, fact))


class _Resolver:
    def __init__(self, wm: WorldModel) -> None:
        self.wm, self.onto = wm, wm.ontology
        self.short = wm.ns.compact

    def iri(self, name: str, source: GoalSource, what: str) -> str:
        try:
            return self.wm.iri(name)
        except KeyError as exc:
            raise source.error(f"{what} {name}: {exc.args[0] if exc.args else exc}") from None

    def node(self, node: GoalNode, scope: dict[str, str]) -> Resolved:
        if isinstance(node, Fact):
            return self.fact(node, scope)
        if isinstance(node, Negation):
            return ResolvedNot(self.node(node.operand, scope), node.source)
        if isinstance(node, Conjunction):
            return ResolvedAnd(tuple(self.node(o, scope) for o in node.operands), node.source)
        if isinstance(node, Disjunction):
            return ResolvedOr(tuple(self.node(o, scope) for o in node.operands), node.source)
        variables = []
        inner = dict(scope)
        for name, cls in node.variables:
            if name in scope:
                raise node.source.error(f"variable '{name}' is already bound by an enclosing some:/forall:")
            src = node.source.at(name)
            iri = self.iri(cls, src, f"variable '{name}': class")
            if not self.onto.is_class(iri):
                raise src.error(
                    f"variable '{name}': unknown class {cls}{self.onto.suggest(iri)}",
                )
            variables.append((name, iri))
            inner[name] = iri
        return ResolvedQuantified(node.quantifier, tuple(variables), self.node(node.body, inner), node.source)

    def fact(self, fact: Fact, scope: dict[str, str]) -> ResolvedFact:
        src = fact.source
        predicate = self.iri(fact.predicate, src, fact.kind)
        info = self.onto.property(predicate)
        expected = "object" if fact.kind == "relation" else "data"
        if info is None or info.kind != expected:
            what = "relation (object property)" if fact.kind == "relation" else "property (data property)"
            actual = f"; it is a {'relation' if info.kind == 'object' else info.kind + ' property'}" if info else ""
            raise src.error(
                f"unknown {what} {fact.predicate}{actual}{self.onto.suggest(predicate, 'property') if not info else ''}"
            )
        subject, subject_var = self.term(fact.subject, scope, src.at("subject"), "subject")
        if fact.kind == "relation":
            if fact.object is None:
                raise src.error(
                    f"the relation {fact.predicate} takes 2 arguments (subject and object), got 1: add object:"
                )
            if fact.value is not None:
                raise src.error(
                    f"the relation {fact.predicate} takes a subject and an object, not a value: "
                    f"(value: is for properties)"
                )
            obj, obj_var = self.term(fact.object, scope, src.at("object"), "object")
            self.check_type(subject, subject_var, scope, info.domains, fact, "subject")
            self.check_type(obj, obj_var, scope, info.ranges, fact, "object")
            return ResolvedFact(predicate, "relation", subject, subject_var, obj, obj_var, True, src)
        if fact.object is not None:
            raise src.error(
                f"the property {fact.predicate} takes 2 arguments (subject and value), not an object: (use value:)"
            )
        if info.datatype != ns.XSD + "boolean":
            kind = self.short(info.datatype) if info.datatype else "an undeclared type"
            raise src.error(
                f"the property {fact.predicate} is of {kind}: goals can only ask for boolean properties "
                "(the planner's state is true/false facts)"
            )
        value = True if fact.value is None else fact.value
        if not isinstance(value, bool):
            raise src.at("value").error(
                f"the property {fact.predicate} is boolean: value: must be true or false, got {value!r}"
            )
        self.check_type(subject, subject_var, scope, info.domains, fact, "subject")
        return ResolvedFact(predicate, "property", subject, subject_var, None, False, value, src)

    def term(self, term: Term, scope: dict[str, str], src: GoalSource, role: str) -> tuple[str, bool]:
        if term.variable:
            if term.name not in scope:
                known = ", ".join(f"${v}" for v in scope) or "none: bind one with some: or forall:"
                raise src.error(f"{role} ${term.name} is not a bound variable (bound here: {known})")
            return term.name, True
        iri = self.iri(term.name, src, role)
        if not self.wm.exists(iri):
            close = difflib.get_close_matches(term.name, [self.short(e) for e in self.wm.elements()], n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise src.error(f"{role} {term.name}: no such element in the world{hint}")
        return iri, False

    def check_type(
        self, value: str, variable: bool, scope: dict[str, str], classes: frozenset[str], fact: Fact, role: str
    ) -> None:
        """The subject/object must fit the relation's declared domain/range (a variable's class
        must be a subclass of it, or a superclass: then only some of its elements fit)."""
        for cls in classes:
            if variable:
                var_cls = scope[value]
                if not (self.onto.is_subclass(var_cls, cls) or self.onto.is_subclass(cls, var_cls)):
                    raise fact.source.at(role).error(
                        f"type mismatch: {role} ${value} is a {self.short(var_cls)}, but {fact.predicate} "
                        f"needs a {self.short(cls)} as its {role}"
                    )
            elif not self.wm.is_a(value, cls):
                raise fact.source.at(role).error(
                    f"type mismatch: {role} {self.short(value)} is a {self.short(self.wm.type_of(value))}, "
                    f"but {fact.predicate} needs a {self.short(cls)} as its {role}"
                )


# -- evaluating against a world model -----------------------------------------------------------
def goal_holds(node: Resolved, wm: WorldModel, scope: dict[str, str] | None = None) -> bool:
    """Whether the (resolved) goal holds in ``wm`` now, read through its indexes (relations
    with sub-properties, symmetry and inverses as :meth:`skiros.world.world_model.WorldModel.holds` follows them)."""
    scope = scope or {}
    if isinstance(node, ResolvedFact):
        s = scope[node.subject] if node.subject_var else node.subject
        if node.kind == "relation":
            assert node.object is not None
            o = scope[node.object] if node.object_var else node.object
            return wm.holds(s, node.predicate, o)
        return (wm.property(s, node.predicate) is True) == node.value
    if isinstance(node, ResolvedNot):
        return not goal_holds(node.operand, wm, scope)
    if isinstance(node, ResolvedAnd):
        return all(goal_holds(o, wm, scope) for o in node.operands)
    if isinstance(node, ResolvedOr):
        return any(goal_holds(o, wm, scope) for o in node.operands)
    return _quantified(node, wm, scope, 0)


def _quantified(node: ResolvedQuantified, wm: WorldModel, scope: dict[str, str], i: int) -> bool:
    if node.quantifier == "some":
        return _some(node.variables, _conjuncts(node.body), wm, scope)
    if i == len(node.variables):
        return goal_holds(node.body, wm, scope)
    name, cls = node.variables[i]
    return all(_quantified(node, wm, {**scope, name: e}, i + 1) for e in wm.instances_of(cls))


def _some(variables: tuple[tuple[str, str], ...], parts: list[Resolved], wm: WorldModel, scope: dict[str, str]) -> bool:
    """Values for ``variables`` that make every part true: a join, not every combination — each
    part is checked once its variables are bound, and a variable that a relation ties to a
    bound element takes the elements related to it (``compartment_a contain $p``: its contents)."""
    for part in parts:
        if all(v in scope for v in _variables_of(part)) and not goal_holds(part, wm, scope):
            return False
    unbound = [(name, cls) for name, cls in variables if name not in scope]
    if not unbound:
        return True
    best: tuple[str, list[str]] | None = None
    for name, cls in unbound:
        found = _related_candidates(name, cls, parts, wm, scope)
        if found is not None and (best is None or len(found) < len(best[1])):
            best = (name, found)
    if best is None:
        name, cls = unbound[0]
        best = (name, wm.instances_of(cls))
    name, candidates = best
    return any(_some(variables, parts, wm, {**scope, name: e}) for e in candidates)


def _related_candidates(
    name: str, cls: str, parts: list[Resolved], wm: WorldModel, scope: dict[str, str]
) -> list[str] | None:
    """The elements of ``cls`` a relation part ties the variable ``name`` to, given what is
    bound; None when no part does."""
    found: list[str] | None = None
    for part in parts:
        if not isinstance(part, ResolvedFact) or part.kind != "relation" or part.object is None:
            continue
        subject = scope.get(part.subject) if part.subject_var else part.subject
        obj = scope.get(part.object) if part.object_var else part.object
        if part.object_var and part.object == name and subject is not None:
            values = wm.related(subject, part.predicate)
        elif part.subject_var and part.subject == name and obj is not None:
            values = wm.related_to(part.predicate, obj)
        else:
            continue
        values = [e for e in values if wm.exists(e) and wm.is_a(e, cls)]
        if found is None or len(values) < len(found):
            found = values
    return found


def _conjuncts(node: Resolved) -> list[Resolved]:
    if isinstance(node, ResolvedAnd):
        return [c for o in node.operands for c in _conjuncts(o)]
    return [node]


def _variables_of(node: Resolved) -> set[str]:
    """The variables a resolved node uses and does not bind itself."""
    if isinstance(node, ResolvedFact):
        return {v for v, is_var in ((node.subject, node.subject_var), (node.object, node.object_var)) if is_var and v}
    if isinstance(node, ResolvedNot):
        return _variables_of(node.operand)
    if isinstance(node, ResolvedQuantified):
        return _variables_of(node.body) - {name for name, _ in node.variables}
    return {v for o in node.operands for v in _variables_of(o)}


def describe(node: Resolved | GoalNode, short: Callable[[str], str] = str) -> str:
    """A one-line text of a goal, for reports (``some $a: Alternator. compartment_a contain $a``)."""
    if isinstance(node, ResolvedFact):
        s = f"${node.subject}" if node.subject_var else short(node.subject)
        if node.kind == "relation":
            o = f"${node.object}" if node.object_var else short(node.object or "")
            return f"{s} {short(node.predicate)} {o}"
        return f"{s}.{short(node.predicate)} = {str(node.value).lower()}"
    if isinstance(node, Fact):
        if node.kind == "relation":
            return f"{node.subject} {node.predicate} {node.object}"
        return f"{node.subject}.{node.predicate} = {node.value}"
    if isinstance(node, (ResolvedNot, Negation)):
        return f"not ({describe(node.operand, short)})"
    if isinstance(node, (ResolvedAnd, Conjunction)):
        return " and ".join(describe(o, short) for o in node.operands)
    if isinstance(node, (ResolvedOr, Disjunction)):
        return " or ".join(f"({describe(o, short)})" for o in node.operands)
    variables = ", ".join(f"${n}: {short(c)}" for n, c in node.variables)
    return f"{node.quantifier} {variables}: {describe(node.body, short)}"
