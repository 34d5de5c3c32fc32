"""Turn a tree spec (:mod:`skiros.skill.tree_spec`) into py_trees behaviours, checking it first.

Everything that can be wrong with a tree is found here, before anything runs: unknown
skills, unknown parameters, remaps from or to unknown keys, missing required parameters,
values of the wrong type. Each :class:`TreeError` names the node's file and line when the
tree came from a file.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import py_trees
from py_trees.common import ParallelPolicy

from skiros.skill.behaviour import CompoundSkillBehaviour, LeafSkillBehaviour, NullRecorder, Recorder
from skiros.skill.decorators import ClockTimeout, RepeatUntil
from skiros.skill.description import ParameterSpec, ParameterUsage, SkillDescription
from skiros.skill.errors import SkillError
from skiros.skill.scope import Scope
from skiros.skill.skill import CompoundSkill, Skill, SkillContext
from skiros.skill.tree_spec import COMPOSITES, CompositeNode, Node, SkillNode, Source
from skiros.world import Ontology, UnknownNameError
from skiros.world import namespaces as ns
from skiros.world.rdf_io import coerce


class TreeError(SkillError):
    """A tree that cannot run, with the place it was written."""

    def __init__(self, message: str, source: Source | None = None, key: str | None = None):
        self.source, self.key, self.reason = source, key, message
        where = str(source) if source and (source.path or source.line) else ""
        super().__init__(f"{where}: {message}" if where else message)


@dataclass(frozen=True)
class SkillEntry:
    """A loaded skill: implementation, description and the manager that runs it.

    ``impl`` is None for a skill whose implementation lives in another process: a proxy of a
    skill manager offers it, and a task's tree starts it there (see :meth:`TreeBuilder.dispatched`)."""

    impl: type[Skill] | type[CompoundSkill] | None
    description: SkillDescription
    manager: str = ""


Lookup = Callable[[str], SkillEntry | None]


class TreeBuilder:
    """Builds behaviours for one world model and skill context."""

    def __init__(
        self,
        lookup: Lookup,
        ctx: SkillContext,
        recorder: Recorder | None = None,
        known: Callable[[], list[str]] | None = None,
        context_for: Callable[[SkillEntry], SkillContext] | None = None,
    ) -> None:
        """``context_for`` gives each skill the context of the manager that offers it (its
        primitives, its robot); by default every skill gets ``ctx``."""
        self.lookup, self.ctx = lookup, ctx
        self.context_for = context_for
        self.recorder = recorder or NullRecorder()
        self.known = known or (lambda: [])
        self._expanding: list[str] = []  # compound skills being expanded, outermost first

    def build(self, node: Node, scope: Scope) -> py_trees.behaviour.Behaviour:
        """The behaviour tree of ``node``, its remaps pointing into ``scope``; raises :class:`~skiros.skill.builder.TreeError`."""
        if isinstance(node, SkillNode):
            return self._skill(node, scope)
        if isinstance(node, CompositeNode):
            return self._composite(node, scope)
        raise TreeError(f"a tree node must be a skill or a composite, not {node!r}")

    def _name(self, base: str) -> str:
        return base

    def _composite(self, node: CompositeNode, scope: Scope) -> py_trees.behaviour.Behaviour:
        if node.kind not in COMPOSITES:
            raise TreeError(f"unknown composite '{node.kind}' (use one of {', '.join(COMPOSITES)})", node.source)
        if not node.children:
            raise TreeError(f"{node.kind} needs at least one child", node.source)
        children = [self.build(c, scope) for c in node.children]
        name = self._name(node.label or node.kind)
        opts = node.options
        if node.kind in ("retry", "timeout", "no_fail", "repeat_until") and len(children) != 1:
            raise TreeError(f"{node.kind} takes exactly one child, got {len(children)}", node.source)
        if node.kind == "sequence":
            return py_trees.composites.Sequence(name, memory=bool(opts.get("memory", True)), children=children)
        if node.kind == "selector":
            return py_trees.composites.Selector(name, memory=bool(opts.get("memory", False)), children=children)
        if node.kind == "parallel":
            policy = opts.get("policy", "all")
            if policy not in ("all", "one"):
                raise TreeError(f"parallel policy must be 'all' or 'one', not '{policy}'", node.source, "policy")
            # synchronise: a child that succeeded waits for its siblings instead of running again
            chosen = ParallelPolicy.SuccessOnAll(synchronise=True) if policy == "all" else ParallelPolicy.SuccessOnOne()
            return py_trees.composites.Parallel(name, policy=chosen, children=children)
        if node.kind == "retry":
            attempts = _positive_int(opts.get("attempts", 3), node, "attempts")
            return py_trees.decorators.Retry(name, children[0], num_failures=attempts)
        if node.kind == "timeout":
            seconds = opts.get("seconds")
            if not isinstance(seconds, (int, float)) or isinstance(seconds, bool) or seconds <= 0:
                raise TreeError(f"timeout needs 'seconds' > 0, got {seconds!r}", node.source, "seconds")
            return ClockTimeout(name, children[0], float(seconds), self.ctx, self.recorder)
        if node.kind == "no_fail":
            return py_trees.decorators.FailureIsSuccess(name, children[0])
        until = opts.get("until", "failure")
        if until not in ("success", "failure"):
            raise TreeError(f"repeat_until 'until' must be success or failure, not '{until}'", node.source, "until")
        max_repeats = opts.get("max_repeats")
        if max_repeats is not None:
            max_repeats = _positive_int(max_repeats, node, "max_repeats")
        return RepeatUntil(name, children[0], until, max_repeats)

    def _skill(self, node: SkillNode, scope: Scope) -> py_trees.behaviour.Behaviour:
        entry = self.lookup(node.skill)
        if entry is None:
            close = difflib.get_close_matches(node.skill, self.known(), n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise TreeError(f"unknown skill '{node.skill}'{hint}", node.source, "skill")
        if self.context_for is None:
            return self._build_skill(node, entry, scope)
        saved, self.ctx = self.ctx, self.context_for(entry)
        try:
            return self._build_skill(node, entry, scope)
        finally:
            self.ctx = saved

    def _build_skill(self, node: SkillNode, entry: SkillEntry, scope: Scope) -> py_trees.behaviour.Behaviour:
        desc = entry.description
        specs = desc.parameters
        short = self.ctx.wm.ns.compact
        label = node.label or short(desc.iri)
        for key in node.params:
            if key not in specs:
                raise TreeError(
                    f"skill {label} has no parameter '{key}' (it has: {', '.join(specs) or 'none'})", node.source, key
                )
        for child_key, target in node.remap.items():
            if child_key not in specs:
                raise TreeError(
                    f"remap of unknown parameter '{child_key}' of skill {label} (it has: {', '.join(specs) or 'none'})",
                    node.source,
                    child_key,
                )
            if target not in scope.declared:
                raise TreeError(
                    f"remap {child_key} -> '{target}': no key '{target}' in the enclosing {scope.name} "
                    f"(known: {', '.join(sorted(scope.declared)) or 'none'})",
                    node.source,
                    child_key,
                )
            self._check_remap_type(specs[child_key], target, scope, node, label)
        given = {k: self._check_value(specs[k], v, node, label) for k, v in node.params.items()}
        for name, spec in specs.items():
            if (
                spec.usage is ParameterUsage.REQUIRED
                and name not in given
                and name not in node.remap
                and spec.default is None
            ):
                raise TreeError(
                    f"skill {label} needs its required parameter '{name}' ({short(spec.type)})", node.source, name
                )
        name = self._name(label)
        step = self.dispatched(entry, name, given, dict(node.remap), scope)
        if step is not None:
            return step
        if entry.impl is None:
            raise TreeError(
                f"skill {label} runs in the skill manager '{entry.manager}' of another process, "
                "and this tree cannot start skills there",
                node.source,
                "skill",
            )
        if issubclass(entry.impl, CompoundSkill):
            if desc.iri in self._expanding:
                chain = " -> ".join(short(i) for i in [*self._expanding[self._expanding.index(desc.iri) :], desc.iri])
                raise TreeError(f"compound skill {label} expands into itself ({chain})", node.source, "skill")
            inner = Scope(
                {k: given.get(k) for k in specs}, name=f"skill {label}", types={k: s.type for k, s in specs.items()}
            )
            self._expanding.append(desc.iri)
            try:
                child = self.build(self._expand(entry.impl, given, node, label), inner)
            finally:
                self._expanding.pop()
            return CompoundSkillBehaviour(
                name, child, entry.impl, desc, self.ctx, given, dict(node.remap), scope, inner, self.recorder
            )
        return LeafSkillBehaviour(name, entry.impl, desc, self.ctx, given, dict(node.remap), scope, self.recorder)

    def dispatched(
        self, entry: SkillEntry, name: str, given: dict[str, Any], remap: dict[str, str], scope: Scope
    ) -> py_trees.behaviour.Behaviour | None:
        """The behaviour that starts a checked skill node on a skill manager of another process, or
        None to run it here. A task's builder dispatches the skills of such managers; this one runs
        everything in its own process."""
        return None

    def _expand(self, impl: type[CompoundSkill], given: dict[str, Any], node: SkillNode, label: str) -> Node:
        try:
            child = impl(self.ctx, dict(given)).expand()
        except TreeError:
            raise
        except Exception as exc:
            raise TreeError(
                f"expand() of {label} ({impl.__module__}.{impl.__qualname__}) raised {type(exc).__name__}: {exc}",
                node.source,
                "skill",
            ) from exc
        if not isinstance(child, (SkillNode, CompositeNode)):
            raise TreeError(f"expand() of {label} returned {child!r}, not a tree node", node.source, "skill")
        return child

    def _check_remap_type(self, spec: ParameterSpec, target: str, scope: Scope, node: SkillNode, label: str) -> None:
        """A remap must not mix values of unrelated types under one key; a value already in the
        scope must fit the parameter."""
        onto = self.ctx.wm.ontology
        short = self.ctx.wm.ns.compact
        known = scope.types.get(target)
        if known is not None and not _compatible(onto, known, spec.type):
            raise TreeError(
                f"remap {spec.name} -> '{target}': '{target}' holds a {short(known)}, but parameter "
                f"'{spec.name}' of {label} is a {short(spec.type)}",
                node.source,
                spec.name,
            )
        if known is None or (spec.is_element and onto.is_subclass(spec.type, known)):
            scope.types[target] = spec.type  # keep the most specific type seen
        value = scope.values.get(target)
        if value is not None:
            try:
                scope.values[target] = self._check_value(spec, value, node, label)
            except TreeError as exc:
                raise TreeError(f"remap {spec.name} -> '{target}': {exc.reason}", node.source, spec.name) from None

    def _check_value(self, spec: ParameterSpec, value: Any, node: SkillNode, label: str) -> Any:
        wm = self.ctx.wm
        if spec.is_element:
            if not isinstance(value, str):
                raise TreeError(
                    f"parameter '{spec.name}' of {label} must be an element id, got {value!r}", node.source, spec.name
                )
            try:
                iri = wm.iri(value)
            except UnknownNameError as exc:
                raise TreeError(f"parameter '{spec.name}' of {label}: {exc.args[0]}", node.source, spec.name) from None
            if not wm.exists(iri):
                raise TreeError(
                    f"parameter '{spec.name}' of {label}: no element '{value}' in the world", node.source, spec.name
                )
            if not wm.is_a(iri, spec.type):
                raise TreeError(
                    f"parameter '{spec.name}' of {label} must be a {wm.ns.compact(spec.type)}, "
                    f"but {value} is a {wm.ns.compact(wm.type_of(iri))}",
                    node.source,
                    spec.name,
                )
            return iri
        try:
            return coerce(value, spec.type if spec.type.startswith(ns.XSD) else None)
        except ValueError as exc:
            raise TreeError(
                f"parameter '{spec.name}' of {label}: {exc} (type {wm.ns.compact(spec.type)})", node.source, spec.name
            ) from None


_NUMBERS = frozenset(
    ns.XSD + t
    for t in (
        "double",
        "float",
        "decimal",
        "integer",
        "int",
        "long",
        "short",
        "byte",
        "nonNegativeInteger",
        "positiveInteger",
        "nonPositiveInteger",
        "negativeInteger",
        "unsignedInt",
        "unsignedLong",
        "unsignedShort",
        "unsignedByte",
    )
)


def _compatible(onto: Ontology, a: str, b: str) -> bool:
    """Whether values of parameter types ``a`` and ``b`` can share a scope key."""
    a_element, b_element = not a.startswith(ns.XSD), not b.startswith(ns.XSD)
    if a_element != b_element:
        return False
    if a_element:
        return bool(onto.is_subclass(a, b) or onto.is_subclass(b, a))
    return a == b or (a in _NUMBERS and b in _NUMBERS)


def _positive_int(value: Any, node: CompositeNode, key: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise TreeError(f"{node.kind} needs '{key}' as a whole number ≥ 1, got {value!r}", node.source, key)
    return value
