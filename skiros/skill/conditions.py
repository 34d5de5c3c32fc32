"""Conditions on skill parameters, evaluated by the framework against the world model.

A condition names parameters by their key in the skill's parameter map. Evaluation
returns a :class:`ConditionCheck` that says whether it holds, why not, and which
element ids were involved, so a failure can be reported and acted on. Conditions
also propose candidates for inferred parameters (:meth:`Condition.candidates`),
which is how grounding finds, say, the part that is on a given pallet.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from skiros.world import WorldModel

Params = Mapping[str, Any]


@dataclass(frozen=True)
class ConditionCheck:
    """The outcome of evaluating one condition."""

    holds: bool
    condition: Condition
    message: str = ""
    elements: tuple[str, ...] = ()


class Condition:
    """Base class: ``iri`` identifies it in the ontology (for messages), ``label`` reads well."""

    iri: str = ""
    label: str = ""

    def evaluate(self, wm: WorldModel, params: Params) -> ConditionCheck:
        raise NotImplementedError

    def parameters(self) -> tuple[str, ...]:
        """The parameter keys this condition reads."""
        raise NotImplementedError

    def candidates(self, wm: WorldModel, params: Params, name: str) -> list[str] | None:
        """Elements that would make this condition hold for the unbound parameter ``name``,
        given the bound ones; None when the condition cannot propose any."""
        return None

    def describe(self) -> str:
        return self.label or type(self).__name__

    def _check(self, holds: bool, message: str, *elements: Any) -> ConditionCheck:
        return ConditionCheck(holds, self, "" if holds else message, tuple(str(e) for e in elements if e is not None))


def _short(wm: WorldModel, value: Any) -> str:
    return wm.ns.compact(value) if isinstance(value, str) else repr(value)


@dataclass(frozen=True)
class RelationCondition(Condition):
    """``subject relation object`` holds (or does not, with ``holds=False``).

    Without an ``object`` parameter, ``object_class`` makes it existential: *some* element
    of that class is related ("the gripper contains some part").
    """

    subject: str
    relation: str
    object: str | None = None
    object_class: str | None = None
    holds: bool = True
    iri: str = ""
    label: str = ""

    def parameters(self) -> tuple[str, ...]:
        return (self.subject,) if self.object is None else (self.subject, self.object)

    def _related(self, wm: WorldModel, subject: str) -> list[str]:
        related = wm.related(subject, self.relation)
        if self.object_class is not None:
            related = [o for o in related if wm.is_a(o, self.object_class)]
        return related

    def evaluate(self, wm: WorldModel, params: Params) -> ConditionCheck:
        s = params.get(self.subject)
        if s is None:
            return self._check(False, f"parameter '{self.subject}' has no value")
        if self.object is None:
            related = self._related(wm, s)
            found = bool(related)
            what = _short(wm, self.object_class) if self.object_class else "anything"
            msg = f"{_short(wm, s)} {_short(wm, self.relation)} {what}: " + (
                "expected none, found " + ", ".join(_short(wm, r) for r in related) if found else "found none"
            )
            return self._check(found == self.holds, msg, s, *related)
        o = params.get(self.object)
        if o is None:
            return self._check(False, f"parameter '{self.object}' has no value")
        found = wm.holds(s, self.relation, o)
        expected = "" if self.holds else "not "
        msg = f"expected {expected}{_short(wm, s)} {_short(wm, self.relation)} {_short(wm, o)}"
        return self._check(found == self.holds, msg, s, o)

    def candidates(self, wm: WorldModel, params: Params, name: str) -> list[str] | None:
        if not self.holds:
            return None
        if name == self.object and params.get(self.subject) is not None:
            return self._related(wm, params[self.subject])
        if name == self.subject and self.object is not None and params.get(self.object) is not None:
            return wm.related_to(self.relation, params[self.object])
        return None

    def describe(self) -> str:
        target = self.object or f"some {self.object_class}"
        return self.label or f"{'' if self.holds else 'not '}{self.subject} {self.relation} {target}"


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
class PropertyCondition(Condition):
    """``subject.property OP value``; OP is one of ``= != < > <= >= in`` (``in``: one of ``values``)."""

    subject: str
    property: str
    operator: str
    values: tuple[Any, ...]
    iri: str = ""
    label: str = ""

    def __post_init__(self) -> None:
        if self.operator not in OPERATORS:
            raise ValueError(f"unknown operator '{self.operator}' (use one of {' '.join(OPERATORS)})")

    def parameters(self) -> tuple[str, ...]:
        return (self.subject,)

    def evaluate(self, wm: WorldModel, params: Params) -> ConditionCheck:
        s = params.get(self.subject)
        if s is None:
            return self._check(False, f"parameter '{self.subject}' has no value")
        actual = wm.property(s, self.property)
        if actual is None:
            return self._check(False, f"{_short(wm, s)} has no {_short(wm, self.property)}", s)
        if self.operator == "in":
            ok = actual in self.values
        else:
            try:
                ok = _OPERATORS[self.operator](actual, self.values[0])
            except TypeError:
                ok = False
        expected = " ".join(repr(v) for v in self.values)
        return self._check(
            ok, f"{_short(wm, s)} {_short(wm, self.property)} is {actual!r}, expected {self.operator} {expected}", s
        )

    def describe(self) -> str:
        return self.label or f"{self.subject}.{self.property} {self.operator} {', '.join(map(repr, self.values))}"


@dataclass(frozen=True)
class HasPropertyCondition(Condition):
    subject: str
    property: str
    iri: str = ""
    label: str = ""

    def parameters(self) -> tuple[str, ...]:
        return (self.subject,)

    def evaluate(self, wm: WorldModel, params: Params) -> ConditionCheck:
        s = params.get(self.subject)
        if s is None:
            return self._check(False, f"parameter '{self.subject}' has no value")
        ok = wm.property(s, self.property) is not None
        return self._check(ok, f"{_short(wm, s)} has no {_short(wm, self.property)}", s)


@dataclass(frozen=True)
class ParameterSpecifiedCondition(Condition):
    subject: str
    iri: str = ""
    label: str = ""

    def parameters(self) -> tuple[str, ...]:
        return (self.subject,)

    def evaluate(self, wm: WorldModel, params: Params) -> ConditionCheck:
        return self._check(params.get(self.subject) is not None, f"parameter '{self.subject}' is not specified")


@dataclass(frozen=True)
class TypeCondition(Condition):
    subject: str
    cls: str
    iri: str = ""
    label: str = ""

    def parameters(self) -> tuple[str, ...]:
        return (self.subject,)

    def evaluate(self, wm: WorldModel, params: Params) -> ConditionCheck:
        s = params.get(self.subject)
        if s is None:
            return self._check(False, f"parameter '{self.subject}' has no value")
        ok = wm.exists(s) and wm.is_a(s, self.cls)
        actual = _short(wm, wm.type_of(s)) if wm.exists(s) else "not an element"
        return self._check(ok, f"{_short(wm, s)} is {actual}, expected a {_short(wm, self.cls)}", s)

    def candidates(self, wm: WorldModel, params: Params, name: str) -> list[str] | None:
        return wm.instances_of(self.cls) if name == self.subject else None


@dataclass(frozen=True)
class AllOf(Condition):
    operands: tuple[Condition, ...] = field(default_factory=tuple)
    iri: str = ""
    label: str = ""

    def parameters(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(p for c in self.operands for p in c.parameters()))

    def evaluate(self, wm: WorldModel, params: Params) -> ConditionCheck:
        for c in self.operands:
            check = c.evaluate(wm, params)
            if not check.holds:
                return ConditionCheck(False, self, check.message, check.elements)
        return ConditionCheck(True, self)

    def candidates(self, wm: WorldModel, params: Params, name: str) -> list[str] | None:
        for c in self.operands:
            found = c.candidates(wm, params, name)
            if found is not None:
                return found
        return None


@dataclass(frozen=True)
class AnyOf(Condition):
    operands: tuple[Condition, ...] = field(default_factory=tuple)
    iri: str = ""
    label: str = ""

    def parameters(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(p for c in self.operands for p in c.parameters()))

    def evaluate(self, wm: WorldModel, params: Params) -> ConditionCheck:
        messages = []
        for c in self.operands:
            check = c.evaluate(wm, params)
            if check.holds:
                return ConditionCheck(True, self)
            messages.append(check.message)
        return ConditionCheck(False, self, "none holds: " + "; ".join(messages))


@dataclass(frozen=True)
class Not(Condition):
    operand: Condition
    iri: str = ""
    label: str = ""

    def parameters(self) -> tuple[str, ...]:
        return self.operand.parameters()

    def evaluate(self, wm: WorldModel, params: Params) -> ConditionCheck:
        check = self.operand.evaluate(wm, params)
        return ConditionCheck(
            not check.holds, self, "" if not check.holds else f"expected not: {self.operand.describe()}"
        )


def first_failure(conditions: Sequence[Condition], wm: WorldModel, params: Params) -> ConditionCheck | None:
    """The first condition of ``conditions`` that does not hold, or None."""
    for condition in conditions:
        check = condition.evaluate(wm, params)
        if not check.holds:
            return check
    return None
