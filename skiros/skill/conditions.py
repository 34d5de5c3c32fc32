"""Conditions on skill parameters, evaluated by the framework against the world model.

A condition names parameters by their key in the skill's parameter map. Evaluation
returns a :class:`ConditionCheck` that says whether it holds, why not, and which
element ids were involved, so a failure can be reported and acted on. Conditions
also propose candidates for inferred parameters (:meth:`Condition.candidates`),
which is how grounding finds, say, the part that is on a given pallet.

Hold-conditions are evaluated on every tick, so a condition that holds costs only its
world-model reads: the check it returns is shared, and messages are written only when
the condition fails.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from skiros.world import WorldModel

Params = Mapping[str, Any]


@dataclass(frozen=True)
class ConditionCheck:
    """The outcome of evaluating one condition: ``message`` and ``elements`` say why it failed."""

    holds: bool
    condition: Condition
    message: str = ""
    elements: tuple[str, ...] = ()


class Condition:
    """Base class: ``iri`` identifies it in the ontology (for messages), ``label`` reads well."""

    iri: str = ""
    label: str = ""

    def evaluate(self, wm: WorldModel, params: Params) -> ConditionCheck:
        """Whether the condition holds for ``params`` (parameter key -> value) in ``wm``, and if
        not, why."""
        return self._holds if self.is_true(wm, params) else self._explain(wm, params)

    def is_true(self, wm: WorldModel, params: Params) -> bool:
        """Whether the condition holds, without a reason (the fast path of every tick).

        A subclass implements ``is_true`` and ``_explain``, or just ``evaluate``.
        """
        if type(self).evaluate is Condition.evaluate:
            raise NotImplementedError(f"{type(self).__name__} implements neither is_true nor evaluate")
        return self.evaluate(wm, params).holds

    def _explain(self, wm: WorldModel, params: Params) -> ConditionCheck:
        """The failed check, with its message and elements (called only when it does not hold)."""
        if type(self).evaluate is Condition.evaluate:
            raise NotImplementedError(f"{type(self).__name__} implements neither _explain nor evaluate")
        return self.evaluate(wm, params)

    def parameters(self) -> tuple[str, ...]:
        """The parameter keys this condition reads."""
        raise NotImplementedError

    def candidates(self, wm: WorldModel, params: Params, name: str) -> list[str] | None:
        """Elements that would make this condition hold for the unbound parameter ``name``,
        given the bound ones; None when the condition cannot propose any."""
        return None

    def describe(self) -> str:
        """A short text for messages: the label, or one made from the condition."""
        return self.label or type(self).__name__

    @cached_property
    def _holds(self) -> ConditionCheck:
        """The (shared) check of this condition holding."""
        return ConditionCheck(True, self)

    def _fail(self, message: str, *elements: Any) -> ConditionCheck:
        return ConditionCheck(False, self, message, tuple(str(e) for e in elements if e is not None))

    def _unbound(self, name: str) -> ConditionCheck:
        return ConditionCheck(False, self, f"parameter '{name}' has no value")


def _local(iri: str | None) -> str:
    """The local name of an IRI (for descriptions, which have no world model to compact with)."""
    return str(iri).rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def _short(wm: WorldModel, value: Any) -> str:
    return wm.ns.compact(value) if isinstance(value, str) else repr(value)


@dataclass(frozen=True)
class SubjectCondition(Condition):
    """A condition on the element bound to one parameter, ``subject``.

    The base does what every such condition does alike: it names ``subject`` as the parameter
    it reads, is false while ``subject`` has no value and then explains that. A subclass says
    only whether it holds for a bound subject (``_holds_for``) and, if not, why
    (``_explain_for``). ``iri`` and ``label`` are keyword-only, so a subclass's own fields
    follow ``subject`` in its constructor.
    """

    subject: str
    iri: str = field(default="", kw_only=True)
    label: str = field(default="", kw_only=True)

    def parameters(self) -> tuple[str, ...]:
        return (self.subject,)

    def is_true(self, wm: WorldModel, params: Params) -> bool:
        s = params.get(self.subject)
        return s is not None and self._holds_for(wm, s, params)

    def _explain(self, wm: WorldModel, params: Params) -> ConditionCheck:
        s = params.get(self.subject)
        if s is None:
            return self._unbound(self.subject)
        return self._explain_for(wm, s, params)

    def _holds_for(self, wm: WorldModel, subject: Any, params: Params) -> bool:
        """Whether the condition holds for the bound ``subject``."""
        raise NotImplementedError

    def _explain_for(self, wm: WorldModel, subject: Any, params: Params) -> ConditionCheck:
        """The failed check for the bound ``subject`` (called only when it does not hold)."""
        raise NotImplementedError


@dataclass(frozen=True)
class RelationCondition(SubjectCondition):
    """``subject relation object`` holds (or does not, with ``holds=False``).

    Without an ``object`` parameter, ``object_class`` makes it existential: *some* element
    of that class is related ("the gripper contains some part"); with an object, it also
    requires the object to be of that class.
    """

    relation: str
    object: str | None = None
    object_class: str | None = None
    holds: bool = True

    def parameters(self) -> tuple[str, ...]:
        return (self.subject,) if self.object is None else (self.subject, self.object)

    def _related(self, wm: WorldModel, subject: str) -> list[str]:
        related = wm.related(subject, self.relation)
        if self.object_class is not None:
            related = [o for o in related if wm.is_a(o, self.object_class)]
        return related

    def _holds_for(self, wm: WorldModel, subject: Any, params: Params) -> bool:
        if self.object is None:
            return bool(self._related(wm, subject)) == self.holds
        o = params.get(self.object)
        if o is None:
            return False
        found = wm.holds(subject, self.relation, o) and (self.object_class is None or wm.is_a(o, self.object_class))
        return found == self.holds

    def _explain_for(self, wm: WorldModel, subject: Any, params: Params) -> ConditionCheck:
        if self.object is None:
            related = self._related(wm, subject)
            what = _short(wm, self.object_class) if self.object_class else "anything"
            found = "expected none, found " + ", ".join(_short(wm, r) for r in related) if related else "found none"
            return self._fail(f"{_short(wm, subject)} {_short(wm, self.relation)} {what}: {found}", subject, *related)
        o = params.get(self.object)
        if o is None:
            return self._unbound(self.object)
        expected = "" if self.holds else "not "
        message = f"expected {expected}{_short(wm, subject)} {_short(wm, self.relation)} {_short(wm, o)}"
        if self.object_class is not None:
            message += f" (a {_short(wm, self.object_class)})"
        return self._fail(message, subject, o)

    def candidates(self, wm: WorldModel, params: Params, name: str) -> list[str] | None:
        if not self.holds:
            return None
        if name == self.object and params.get(self.subject) is not None:
            return self._related(wm, params[self.subject])
        if name == self.subject and self.object is not None and params.get(self.object) is not None:
            return wm.related_to(self.relation, params[self.object])
        return None

    def describe(self) -> str:
        target = self.object or f"some {_local(self.object_class)}"
        return self.label or f"{'' if self.holds else 'not '}{self.subject} {_local(self.relation)} {target}"


_OPERATORS: dict[str, Callable[[Any, Any], bool]] = {
    "=": operator.eq,
    "!=": operator.ne,
    "<": operator.lt,
    ">": operator.gt,
    "<=": operator.le,
    ">=": operator.ge,
}
OPERATORS = (*_OPERATORS, "in")


@dataclass(frozen=True)
class PropertyCondition(SubjectCondition):
    """``subject.property OP value``; OP is one of ``= != < > <= >= in`` (``in``: one of ``values``).

    ``absent`` is what a property the world does not state reads as: ``None`` (the default)
    makes the condition false, whatever it asks; the description reader sets ``False`` for
    boolean properties — the closed world the planner reasons in, where a fact not stated is
    false — so ``open = false`` holds for a door whose ``open`` the scene leaves out, in a plan
    and at run time alike.
    """

    property: str
    operator: str
    values: tuple[Any, ...]
    absent: Any = None

    def __post_init__(self) -> None:
        if self.operator not in OPERATORS:
            raise ValueError(f"unknown operator '{self.operator}' (use one of {' '.join(OPERATORS)})")

    @cached_property
    def _compare(self) -> Callable[[Any], bool]:
        if self.operator == "in":
            values = self.values
            return lambda actual: actual in values
        op, value = _OPERATORS[self.operator], self.values[0]
        return lambda actual: op(actual, value)

    def _holds_for(self, wm: WorldModel, subject: Any, params: Params) -> bool:
        actual = wm.property(subject, self.property)
        if actual is None:
            actual = self.absent
            if actual is None:
                return False
        try:
            return bool(self._compare(actual))
        except TypeError:  # a string compared with a number: false, not a crash
            return False

    def _explain_for(self, wm: WorldModel, subject: Any, params: Params) -> ConditionCheck:
        actual = wm.property(subject, self.property)
        expected = " ".join(repr(v) for v in self.values)
        if actual is None and self.absent is None:
            return self._fail(f"{_short(wm, subject)} has no {_short(wm, self.property)}", subject)
        stated = "" if actual is not None else " (not stated: a boolean the world does not state is false)"
        value = actual if actual is not None else self.absent
        return self._fail(
            f"{_short(wm, subject)} {_short(wm, self.property)} is {value!r}{stated}, expected {self.operator} "
            f"{expected}",
            subject,
        )

    def describe(self) -> str:
        values = ", ".join(map(repr, self.values))
        return self.label or f"{self.subject}.{_local(self.property)} {self.operator} {values}"


@dataclass(frozen=True)
class HasPropertyCondition(SubjectCondition):
    """``subject`` has a value for ``property``."""

    property: str

    def _holds_for(self, wm: WorldModel, subject: Any, params: Params) -> bool:
        return wm.property(subject, self.property) is not None

    def _explain_for(self, wm: WorldModel, subject: Any, params: Params) -> ConditionCheck:
        return self._fail(f"{_short(wm, subject)} has no {_short(wm, self.property)}", subject)

    def describe(self) -> str:
        return self.label or f"{self.subject} has {_local(self.property)}"


@dataclass(frozen=True)
class ParameterSpecifiedCondition(SubjectCondition):
    """The parameter ``subject`` has a value (whatever it is)."""

    def _holds_for(self, wm: WorldModel, subject: Any, params: Params) -> bool:
        return True

    def _unbound(self, name: str) -> ConditionCheck:
        return self._fail(f"parameter '{name}' is not specified")

    def describe(self) -> str:
        return self.label or f"{self.subject} is specified"


@dataclass(frozen=True)
class TypeCondition(SubjectCondition):
    """``subject`` is an element of class ``cls`` (or of a subclass)."""

    cls: str

    def _holds_for(self, wm: WorldModel, subject: Any, params: Params) -> bool:
        return wm.exists(subject) and wm.is_a(subject, self.cls)

    def _explain_for(self, wm: WorldModel, subject: Any, params: Params) -> ConditionCheck:
        actual = _short(wm, wm.type_of(subject)) if wm.exists(subject) else "not an element"
        return self._fail(f"{_short(wm, subject)} is {actual}, expected a {_short(wm, self.cls)}", subject)

    def candidates(self, wm: WorldModel, params: Params, name: str) -> list[str] | None:
        return wm.instances_of(self.cls) if name == self.subject else None

    def describe(self) -> str:
        return self.label or f"{self.subject} is a {_local(self.cls)}"


@dataclass(frozen=True)
class AllOf(Condition):
    """Every operand holds (the first that does not explains the failure)."""

    operands: tuple[Condition, ...] = field(default_factory=tuple)
    iri: str = ""
    label: str = ""

    def parameters(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(p for c in self.operands for p in c.parameters()))

    def is_true(self, wm: WorldModel, params: Params) -> bool:
        return all(c.is_true(wm, params) for c in self.operands)

    def _explain(self, wm: WorldModel, params: Params) -> ConditionCheck:
        for c in self.operands:
            check = c.evaluate(wm, params)
            if not check.holds:
                return ConditionCheck(False, self, check.message, check.elements)
        return self._holds  # pragma: no cover - only called when an operand fails

    def candidates(self, wm: WorldModel, params: Params, name: str) -> list[str] | None:
        for c in self.operands:
            found = c.candidates(wm, params, name)
            if found is not None:
                return found
        return None

    def describe(self) -> str:
        return self.label or " and ".join(f"({c.describe()})" for c in self.operands)


@dataclass(frozen=True)
class AnyOf(Condition):
    """At least one operand holds."""

    operands: tuple[Condition, ...] = field(default_factory=tuple)
    iri: str = ""
    label: str = ""

    def parameters(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(p for c in self.operands for p in c.parameters()))

    def is_true(self, wm: WorldModel, params: Params) -> bool:
        return any(c.is_true(wm, params) for c in self.operands)

    def _explain(self, wm: WorldModel, params: Params) -> ConditionCheck:
        checks = [c.evaluate(wm, params) for c in self.operands]
        elements = dict.fromkeys(e for check in checks for e in check.elements)
        return ConditionCheck(False, self, "none holds: " + "; ".join(c.message for c in checks), tuple(elements))

    def describe(self) -> str:
        return self.label or " or ".join(f"({c.describe()})" for c in self.operands)


@dataclass(frozen=True)
class Not(Condition):
    """The operand does not hold."""

    operand: Condition
    iri: str = ""
    label: str = ""

    def parameters(self) -> tuple[str, ...]:
        return self.operand.parameters()

    def is_true(self, wm: WorldModel, params: Params) -> bool:
        return not self.operand.is_true(wm, params)

    def _explain(self, wm: WorldModel, params: Params) -> ConditionCheck:
        bound = (params.get(p) for p in self.operand.parameters())
        return self._fail(f"expected not: {self.operand.describe()}", *bound)

    def describe(self) -> str:
        return self.label or f"not ({self.operand.describe()})"


def first_failure(conditions: Sequence[Condition], wm: WorldModel, params: Params) -> ConditionCheck | None:
    """The first condition of ``conditions`` that does not hold (its failed check), or None."""
    for condition in conditions:
        if not condition.is_true(wm, params):
            return condition._explain(wm, params)
    return None
