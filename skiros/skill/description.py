"""Skill descriptions: parameters and conditions, read from the ontology.

A skill is an OWL class under ``skiros:Skill``; its annotations ``skiros:hasParameter``,
``skiros:hasPreCondition``, ``skiros:hasHoldCondition`` and ``skiros:hasPostCondition`` point
to ``skiros:Parameter`` and ``skiros:Condition`` individuals (see ``ontology/README.md``).
:func:`load_descriptions` turns them into :class:`SkillDescription` objects and refuses,
with file, line and name, any description that names an unknown class, property,
parameter or operator.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from skiros.skill.conditions import (
    OPERATORS,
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
from skiros.skill.errors import SkillError
from skiros.world import Ontology
from skiros.world import namespaces as ns
from skiros.world.rdf_io import coerce

S = ns.SKIROS
SKILL = S + "Skill"


class SkillDescriptionError(SkillError):
    """A skill description (in OWL) or an implementation that does not match it."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None):
        self.path, self.line, self.reason = path, line, message
        where = f"{path}:{line}: " if path and line else (f"{path}: " if path else "")
        super().__init__(where + message)


class ParameterUsage(StrEnum):
    REQUIRED = "required"
    OPTIONAL = "optional"
    INFERRED = "inferred"


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: ``type`` is an OWL class (the value is an element id) or an XSD datatype."""

    name: str
    type: str
    usage: ParameterUsage
    default: Any = None
    iri: str = ""
    #: the element this parameter names is reserved for the skill's robot while it runs (``skiros:reservedBy``)
    reserved: bool = False

    @property
    def is_element(self) -> bool:
        return not self.type.startswith(ns.XSD)


@dataclass(frozen=True)
class SkillDescription:
    """What a skill needs and promises: the contract the framework enforces around it."""

    iri: str
    label: str
    comment: str = ""
    parameters: dict[str, ParameterSpec] = field(default_factory=dict)
    preconditions: tuple[Condition, ...] = ()
    holdconditions: tuple[Condition, ...] = ()
    postconditions: tuple[Condition, ...] = ()
    available_for_planning: bool = True
    path: str | None = None
    line: int | None = None

    @property
    def name(self) -> str:
        return self.iri.rsplit("#", 1)[-1]

    def conditions(self) -> tuple[Condition, ...]:
        return self.preconditions + self.holdconditions + self.postconditions


def skill_classes(onto: Ontology) -> list[str]:
    """Every skill class of the ontology that declares something (parameters or conditions)."""
    marks = {S + "hasParameter", S + "hasPreCondition", S + "hasHoldCondition", S + "hasPostCondition"}
    return sorted(c for c in onto.subclasses(SKILL) if c != SKILL and any(p in marks for p, _, _ in onto.statements(c)))


def skill_classes_in(onto: Ontology, path: str | os.PathLike[str]) -> list[str]:
    """The skill classes (subclasses of ``skiros:Skill``) that the file ``path`` describes."""
    target = os.path.realpath(path)
    found = []
    for c in sorted(onto.subclasses(SKILL)):
        where, _ = onto.locate(c)
        if c != SKILL and where is not None and os.path.realpath(where) == target:
            found.append(c)
    return found


def load_descriptions(onto: Ontology, only: Iterable[str] | None = None) -> dict[str, SkillDescription]:
    """The skill descriptions of an ontology (all, or the classes in ``only``), by class IRI."""
    wanted = skill_classes(onto) if only is None else list(only)
    return {iri: load_description(onto, iri) for iri in wanted}


def load_description(onto: Ontology, iri: str) -> SkillDescription:
    """One skill class's description; raises :class:`SkillDescriptionError` saying where."""
    return _Reader(onto, iri).read()


class _Reader:
    def __init__(self, onto: Ontology, iri: str) -> None:
        self.onto, self.iri = onto, iri
        self.short = ns.Namespaces(onto.prefixes).compact
        self.path, self.line = onto.locate(iri)
        self.params_by_iri: dict[str, ParameterSpec] = {}
        self.reading: list[str] = []  # conditions being read, to refuse one that contains itself

    def fail(self, message: str, subject: str | None = None) -> SkillDescriptionError:
        path, line = self.onto.locate(subject) if subject else (self.path, self.line)
        return SkillDescriptionError(f"skill {self.short(self.iri)}: {message}", path or self.path, line or self.line)

    def values(self, subject: str, prop: str) -> list[Any]:
        return [o for p, o, _ in self.onto.statements(subject) if p == S + prop]

    def one(self, subject: str, prop: str, required: bool = True) -> Any:
        values = self.values(subject, prop)
        if not values:
            if required:
                raise self.fail(f"{self.short(subject)} needs a skiros:{prop}", subject)
            return None
        if len(values) > 1:
            raise self.fail(f"{self.short(subject)} has {len(values)} values for skiros:{prop}, expected one", subject)
        return values[0]

    def read(self) -> SkillDescription:
        onto = self.onto
        if not onto.is_class(self.iri) or not onto.is_subclass(self.iri, SKILL):
            raise SkillDescriptionError(f"{self.short(self.iri)} is not a subclass of skiros:Skill in the ontology")
        statements = onto.statements(self.iri)
        label = next((o for p, o, _ in statements if p == ns.RDFS_LABEL), None) or self.short(self.iri)
        comment = next((o for p, o, _ in statements if p == ns.RDFS_COMMENT), "")
        params: dict[str, ParameterSpec] = {}
        for p_iri in self.values(self.iri, "hasParameter"):
            spec = self.parameter(p_iri)
            if spec.name in params:
                raise self.fail(f"two parameters are named '{spec.name}'", p_iri)
            params[spec.name] = spec
            self.params_by_iri[p_iri] = spec
        planning = self.values(self.iri, "availableForPlanning")
        return SkillDescription(
            iri=self.iri,
            label=str(label),
            comment=str(comment),
            parameters=params,
            preconditions=tuple(self.condition(c) for c in self.values(self.iri, "hasPreCondition")),
            holdconditions=tuple(self.condition(c) for c in self.values(self.iri, "hasHoldCondition")),
            postconditions=tuple(self.condition(c) for c in self.values(self.iri, "hasPostCondition")),
            available_for_planning=planning[0] is not False if planning else True,
            path=self.path,
            line=self.line,
        )

    def parameter(self, p_iri: str) -> ParameterSpec:
        types = self.onto.individual_types.get(p_iri, ())
        if not any(self.onto.is_subclass(t, S + "Parameter") for t in types):
            raise self.fail(f"parameter {self.short(p_iri)} is not a skiros:Parameter individual", p_iri)
        name = self.one(p_iri, "parameterName")
        ptype = self.one(p_iri, "parameterType")
        if not isinstance(ptype, str) or not (ptype.startswith(ns.XSD) or self.onto.is_class(ptype)):
            raise self.fail(
                f"parameter '{name}' has the unknown type {self.short(str(ptype))}{self.onto.suggest(str(ptype))}",
                p_iri,
            )
        usage_text = self.one(p_iri, "parameterUsage", required=False) or "required"
        try:
            usage = ParameterUsage(usage_text)
        except ValueError:
            raise self.fail(
                f"parameter '{name}' has usage '{usage_text}' (use required, optional or inferred)", p_iri
            ) from None
        default = self.one(p_iri, "defaultValue", required=False)
        if default is not None and ptype.startswith(ns.XSD):
            try:
                default = coerce(default, ptype)
            except ValueError as exc:
                raise self.fail(
                    f"parameter '{name}' has a default that is not a {self.short(ptype)}: {exc}", p_iri
                ) from None
        reserved = self.one(p_iri, "parameterReserved", required=False)
        if reserved is not None and not isinstance(reserved, bool):
            raise self.fail(f"parameter '{name}' has skiros:parameterReserved {reserved!r}, not true or false", p_iri)
        if reserved and ptype.startswith(ns.XSD):
            raise self.fail(
                f"parameter '{name}' is reserved (skiros:parameterReserved true) but is a {self.short(ptype)}, "
                "not an element: only elements can be reserved",
                p_iri,
            )
        return ParameterSpec(str(name), ptype, usage, default, p_iri, bool(reserved))

    def param_name(self, c_iri: str, prop: str) -> str:
        p_iri = self.one(c_iri, prop)
        spec = self.params_by_iri.get(p_iri)
        if spec is None:
            raise self.fail(
                f"condition {self.short(c_iri)} names {self.short(p_iri)}, which is not a parameter of this skill",
                c_iri,
            )
        return spec.name

    def known_property(self, c_iri: str, prop: str, kind: str | None) -> str:
        p = self.one(c_iri, prop)
        info = self.onto.property(p) if isinstance(p, str) else None
        if not isinstance(p, str) or info is None or (kind is not None and info.kind != kind):
            what = {"object": "object property", "data": "data property"}.get(kind or "", "property")
            raise self.fail(
                f"condition {self.short(c_iri)} names {self.short(str(p))}, which is not a known {what}"
                f"{self.onto.suggest(str(p), 'property')}",
                c_iri,
            )
        return p

    def known_class(self, c_iri: str, prop: str) -> str:
        cls = self.one(c_iri, prop)
        if not isinstance(cls, str) or not self.onto.is_class(cls):
            raise self.fail(
                f"condition {self.short(c_iri)} names the unknown class {self.short(str(cls))}{self.onto.suggest(str(cls))}",
                c_iri,
            )
        return cls

    def condition(self, c_iri: str) -> Condition:
        if c_iri in self.reading:
            cycle = " -> ".join(self.short(c) for c in [*self.reading[self.reading.index(c_iri) :], c_iri])
            raise self.fail(f"condition {self.short(c_iri)} contains itself ({cycle})", c_iri)
        self.reading.append(c_iri)
        try:
            return self._condition(c_iri)
        finally:
            self.reading.pop()

    def _condition(self, c_iri: str) -> Condition:
        onto = self.onto
        types = onto.individual_types.get(c_iri)
        if not types:
            raise self.fail(f"condition {self.short(c_iri)} is not a typed individual", c_iri)
        kind = onto.most_specific(types)[0]
        label = next((o for p, o, _ in onto.statements(c_iri) if p == ns.RDFS_LABEL), "")
        meta = {"iri": c_iri, "label": str(label)}

        def subject() -> str:
            return self.param_name(c_iri, "conditionSubject")

        if kind == S + "RelationCondition":
            obj = self.param_name(c_iri, "conditionObject") if self.values(c_iri, "conditionObject") else None
            obj_class = (
                self.known_class(c_iri, "conditionObjectClass") if self.values(c_iri, "conditionObjectClass") else None
            )
            if obj is None and obj_class is None:
                raise self.fail(
                    f"relation condition {self.short(c_iri)} needs a conditionObject or a conditionObjectClass", c_iri
                )
            holds = self.one(c_iri, "conditionHolds", required=False)
            return RelationCondition(
                subject(),
                self.known_property(c_iri, "conditionRelation", "object"),
                obj,
                obj_class,
                holds is not False,
                **meta,
            )
        if kind == S + "PropertyCondition":
            op = self.one(c_iri, "conditionOperator")
            if op not in OPERATORS:
                raise self.fail(
                    f"condition {self.short(c_iri)} has operator '{op}' (use one of {' '.join(OPERATORS)})", c_iri
                )
            values = tuple(self.values(c_iri, "conditionValue"))
            if not values:
                raise self.fail(f"condition {self.short(c_iri)} needs a skiros:conditionValue", c_iri)
            if op != "in" and len(values) != 1:
                raise self.fail(
                    f"condition {self.short(c_iri)} has {len(values)} values for operator '{op}', expected one"
                    " (several values need the operator 'in')",
                    c_iri,
                )
            prop = self.known_property(c_iri, "conditionProperty", None)
            info = onto.property(prop)
            datatype = info.datatype if info is not None and info.kind == "data" else None
            if datatype is not None:
                try:
                    values = tuple(coerce(v, datatype) for v in values)
                except ValueError as exc:
                    raise self.fail(
                        f"condition {self.short(c_iri)} compares {self.short(prop)} ({self.short(datatype)}) "
                        f"with a value of another type: {exc}",
                        c_iri,
                    ) from None
            absent = False if datatype == ns.XSD + "boolean" else None  # closed world, as the planner's
            return PropertyCondition(subject(), prop, op, values, absent, **meta)
        if kind == S + "HasPropertyCondition":
            return HasPropertyCondition(subject(), self.known_property(c_iri, "conditionProperty", None), **meta)
        if kind == S + "ParameterSpecifiedCondition":
            return ParameterSpecifiedCondition(subject(), **meta)
        if kind == S + "TypeCondition":
            return TypeCondition(subject(), self.known_class(c_iri, "conditionClass"), **meta)
        if kind not in (S + "AndCondition", S + "OrCondition", S + "NotCondition"):
            raise self.fail(f"{self.short(c_iri)} has the unknown condition type {self.short(kind)}", c_iri)
        operands = [self.condition(o) for o in self.values(c_iri, "conditionOperand")]
        if kind != S + "NotCondition" and not operands:
            raise self.fail(f"condition {self.short(c_iri)} needs at least one conditionOperand", c_iri)
        if kind == S + "AndCondition":
            return AllOf(tuple(operands), **meta)
        if kind == S + "OrCondition":
            return AnyOf(tuple(operands), **meta)
        if kind == S + "NotCondition":
            if len(operands) != 1:
                raise self.fail(f"not condition {self.short(c_iri)} needs exactly one conditionOperand", c_iri)
            return Not(operands[0], **meta)
        raise self.fail(f"{self.short(c_iri)} has the unknown condition type {self.short(kind)}", c_iri)
