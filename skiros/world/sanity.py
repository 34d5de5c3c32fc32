"""Invariants checked after every write, on what the write changed.

A failure raises :class:`~skiros.world.errors.SanityCheckError` naming the check and
the element; the transaction then rolls the whole change back. Checks run only on what
the change can break — the touched elements, and of those the statements that changed —
so their cost follows the size of the change, not of the world or of the element.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

from skiros.world import namespaces as ns
from skiros.world.errors import CycleError, SanityCheckError
from skiros.world.pose import UNIT_QUATERNION_TOLERANCE

if TYPE_CHECKING:
    from skiros.world.ontology import Ontology, PropertyInfo
    from skiros.world.world_model import WorldModel

Triple = tuple[str, str, object]

_POSE_PROPS = set(ns.POSE_PROPERTIES)


def check_elements(
    wm: WorldModel,
    touched: set[str],
    added: Iterable[tuple[str, str, object]] = (),
    removed: Iterable[tuple[str, str, object]] = (),
) -> None:
    """Run every check the change can break; raise on the first failure.

    ``touched`` are the elements the write went through, ``added``/``removed`` its net
    statements. An element that is new or got another type is checked whole (its classes, the
    domain and cardinality of every statement, its pose, its place in the tree); one that only
    changed some statements is checked for those (their domain and cardinality, its pose if it
    moved) and for its place in the tree if a tree edge to it changed; one that lost its last
    type must have no statements left and no element pointing to it. Ranges are checked per
    added edge (and for the incoming edges of re-typed elements), so moving an element under a
    parent with thousands of children costs no more than under one.
    """
    _Check(wm, wm._ontology_facts).run(touched, list(added), list(removed))


class OntologyFacts:
    """What the checks learn of an ontology, kept by its world model for every later check:
    the superclasses of each list of types, which properties fit subjects and objects of which
    classes (a scene of 10 000 elements has a handful of each)."""

    def __init__(self, onto: Ontology) -> None:
        self.onto = onto
        self.supers: dict[tuple[str, ...], frozenset[str]] = {}
        self.fits: dict[tuple[str, frozenset[str]], PropertyInfo] = {}  # (property, subject classes) checked
        self.ranges: set[tuple[str, frozenset[str]]] = set()  # (property, object classes) checked


class _Check:
    """One check of one change; ``rooted`` holds the elements whose chain of parents was seen
    to reach the root, so that a chain is walked once however many elements hang from it."""

    def __init__(self, wm: WorldModel, facts: OntologyFacts) -> None:
        self.wm, self.index, self.onto, self.short = wm, wm._index, wm.ontology, wm.ns.compact
        self.supers, self.fits, self.ranges = facts.supers, facts.fits, facts.ranges
        self.rooted: set[str] = set()

    def run(self, touched: set[str], added: list[Triple], removed: list[Triple]) -> None:
        index, onto, short = self.index, self.onto, self.short
        worlds = index.members.get(ns.WORLD, {})
        if len(worlds) > 1:
            extra = sorted(worlds)[1]
            raise SanityCheckError(
                "tree", short(extra), f"a world has one root, but there are {len(worlds)} skiros:World elements"
            )
        rdf_type, tree_predicates = ns.RDF_TYPE, onto.tree_predicates
        retyped = {s for s, p, _ in added if p == rdf_type} | {s for s, p, _ in removed if p == rdf_type}
        changed: dict[str, set[str]] = {}  # of the others: the predicates that changed
        moved: set[str] = set()  # objects of a changed tree edge
        relations = self.wm._object_predicates
        edges: list[Triple] = []  # added relations, for their ranges
        for triples in (added, removed):
            for s, p, o in triples:
                if p in relations:
                    if p in tree_predicates:
                        moved.add(o)  # type: ignore[arg-type]
                    if triples is added:
                        edges.append((s, p, o))
                if s not in retyped:
                    found = changed.get(s)
                    if found is None:
                        found = changed[s] = set()
                    found.add(p)
        for e in sorted(touched):
            types = index.types.get(e)
            if not types:
                _check_absent(self.wm, e)
                continue
            whole = e in retyped
            predicates = changed.get(e)
            if whole:
                for t in types:
                    if not onto.is_class(t):
                        raise SanityCheckError("type", short(e), f"unknown class {short(t)}{onto.suggest(t)}")
            elif predicates is None and e not in moved:
                continue  # only an edge pointing to it changed: checked with the edges below
            supers = self.supers_of(types)
            self.statements(e, supers, None if whole else predicates)
            if not whole and e not in moved:
                continue
            if ns.SPATIAL_THING in supers:
                self.tree(e, ns.WORLD in supers)
            elif index.parents.get(e):
                parent = index.parents[e][0][0]
                raise SanityCheckError(
                    "domain",
                    short(e),
                    f"{short(e)} is not a skiros:SpatialThing, so it cannot be a child of {short(parent)}",
                )
        properties = onto.properties
        for s, p, o in edges:
            if s in index.types:
                self.object(s, p, o, properties[p].ranges)  # type: ignore[arg-type]
        for e in retyped:
            if e in index.types:
                for p, subjects in index.inn.get(e, {}).items():
                    for s in subjects:
                        self.object(s, p, e, properties[p].ranges)

    def supers_of(self, types: Sequence[str] | frozenset[str]) -> frozenset[str]:
        key = tuple(types)
        found = self.supers.get(key)
        if found is None:
            onto = self.onto
            found = onto.superclasses(key[0]) if len(key) == 1 else frozenset().union(*map(onto.superclasses, key))
            self.supers[key] = found
        return found

    def statements(self, e: str, supers: frozenset[str], only: set[str] | None) -> None:
        """The domain and cardinality of ``e``'s statements (of the predicates ``only``, when
        given) and its pose."""
        by_p = self.index.out.get(e, {})
        fits = self.fits
        predicates = by_p.items() if only is None else ((p, by_p[p]) for p in only if p in by_p)
        for p, values in predicates:
            info = fits.get((p, supers))
            if info is None:
                info = self.domain(e, p, supers)
            if info.functional and len(values) > 1:
                raise SanityCheckError(
                    "cardinality", self.short(e), f"{self.short(p)} is functional but has {len(values)} values {values}"
                )
        if _POSE_PROPS.intersection(by_p if only is None else only):
            _check_pose(self.wm, e)

    def domain(self, e: str, p: str, supers: frozenset[str]) -> PropertyInfo:
        """The property ``p`` of a subject with ``supers``: raise if it is unknown or the subject
        is outside its domain."""
        short = self.short
        info = self.onto.property(p)
        if info is None:  # writes refuse unknown properties; this guards raw index use
            raise SanityCheckError("type", short(e), f"unknown property {short(p)}")
        for d in info.domains:
            if d not in supers and d != ns.OWL_THING:
                raise SanityCheckError(
                    "domain",
                    short(e),
                    f"{short(p)} needs a subject of class {short(d)}, but {short(e)} is a "
                    f"{short(self.index.types[e][0])}",
                )
        self.fits[(p, supers)] = info
        return info

    def object(self, e: str, p: str, o: str, ranges: frozenset[str]) -> None:
        index, onto, short = self.index, self.onto, self.short
        types: Sequence[str] | None = index.types.get(o)
        if types is None:
            types = onto.individual_types.get(o)
            if types is None:
                if onto.is_class(o):
                    return
                raise SanityCheckError(
                    "reference", short(e), f"{short(p)} points to {short(o)}, which is not an element"
                )
        if not ranges:
            return
        supers = self.supers_of(types)
        if (p, supers) in self.ranges:
            return
        for r in ranges:
            if r not in supers and r != ns.OWL_THING:
                raise SanityCheckError(
                    "range",
                    short(e),
                    f"{short(p)} needs an object of class {short(r)}, but {short(o)} is a {short(next(iter(types)))}",
                )
        self.ranges.add((p, supers))

    def tree(self, e: str, is_root: bool) -> None:
        """``e`` has exactly one parent, a spatial one, and its chain of parents reaches the root."""
        index, short = self.index, self.short
        parents = index.parents.get(e, [])
        if is_root:
            if parents:
                raise SanityCheckError(
                    "tree", short(e), f"the World root cannot have a parent ({short(parents[0][0])})"
                )
            return
        if len(parents) != 1:
            if not parents:
                raise SanityCheckError("tree", short(e), "a spatial element needs exactly one parent, it has none")
            names = ", ".join(short(p) for p, _ in parents)
            raise SanityCheckError(
                "tree", short(e), f"a spatial element needs exactly one parent, it has {len(parents)}: {names}"
            )
        parent = parents[0][0]
        parent_types = index.types.get(parent)
        if not parent_types or ns.SPATIAL_THING not in self.supers_of(parent_types):
            raise SanityCheckError("tree", short(e), f"its parent {short(parent)} is not a skiros:SpatialThing")
        rooted = self.rooted
        seen = [e]
        node: str | None = parent
        while node is not None and node not in rooted:  # a chain that reaches a rooted element is rooted
            if node in seen:
                raise CycleError(short(e), f"the spatial tree would contain a cycle through {short(node)}")
            seen.append(node)
            node = index.parent(node)
        rooted.update(seen)


def _check_absent(wm: WorldModel, e: str) -> None:
    index, short = wm._index, wm.ns.compact
    if index.out.get(e):
        p = next(iter(index.out[e]))
        raise SanityCheckError("type", short(e), f"has statements ({short(p)} …) but no type")
    incoming = index.inn.get(e)
    if incoming and not wm.ontology.is_individual(e) and not wm.ontology.is_class(e):
        p, subjects = next(iter(incoming.items()))
        raise SanityCheckError(
            "reference", short(e), f"{short(next(iter(subjects)))} {short(p)} {short(e)}, which is not an element"
        )


def _check_pose(wm: WorldModel, e: str) -> None:
    """``e``'s local pose is finite with a unit quaternion."""
    pose = wm._index.local_pose(e)
    x, y, z = pose.position
    qx, qy, qz, qw = pose.orientation
    isfinite = math.isfinite
    if not (isfinite(x) and isfinite(y) and isfinite(z) and isfinite(qx) and isfinite(qy) and isfinite(qz)):
        finite = False
    else:
        finite = isfinite(qw)
    if not finite:
        raise SanityCheckError(
            "pose", wm.ns.compact(e), f"pose has non-finite values {pose.position} {pose.orientation}"
        )
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
        raise SanityCheckError(
            "pose", wm.ns.compact(e), f"orientation {pose.orientation} is not a unit quaternion (norm {norm:.6g})"
        )
