"""In-memory indexes over the world's triples: the fast path for frequent queries.

Every triple of the world graph passes through :meth:`GraphIndex.add` and
:meth:`GraphIndex.remove`, which keep these views consistent with each other:

* types per element and members per class (``instances_of``),
* outgoing values per subject and predicate, incoming subjects per object (relations),
* the spatial tree (parents and children through the ``frameParentOf`` edges),
* a cache of each element's local pose, rebuilt from its seven pose properties.

Objects of object properties and ``rdf:type`` are IRI strings, kept in insertion-ordered
dicts so that adding or removing one edge of a node with thousands costs O(1); values of
data and annotation properties are Python values in short lists. Which is which comes
from the ontology.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from typing import Any

from skiros.world import namespaces as ns
from skiros.world.pose import IDENTITY, Pose
from skiros.world.rdf_io import Value

_POSE_INDEX = {p: i for i, p in enumerate(ns.POSE_PROPERTIES)}
_RDF_TYPE = ns.RDF_TYPE


class GraphIndex:
    """Indexed triples of one graph (the world, or an ontology's template individuals)."""

    def __init__(self, object_predicates: frozenset[str] | set[str], tree_predicates: frozenset[str]) -> None:
        self._object_predicates = object_predicates
        self._tree_predicates = tree_predicates
        self.types: dict[str, list[str]] = {}
        self.members: dict[str, dict[str, None]] = {}
        self.out: dict[str, dict[str, Any]] = {}  # s -> p -> dict of IRIs, or list of values
        self.inn: dict[str, dict[str, dict[str, None]]] = {}
        self.parents: dict[str, list[tuple[str, str]]] = {}
        self.children: dict[str, dict[str, str]] = {}
        self._pose_cache: dict[str, Pose] = {}
        self.triple_count = 0

    # -- writes -----------------------------------------------------------------------
    # The object ``o`` of rdf:type and of an object predicate is an IRI (a str): the ignores of
    # arg-type, index and call-overload in add and remove below rest on that.
    def add(self, s: str, p: str, o: object) -> bool:
        """Add a triple; False if it was already there."""
        if p == _RDF_TYPE:
            types = self.types.get(s)
            if types is None:
                types = self.types[s] = []
            elif o in types:
                return False
            types.append(o)  # type: ignore[arg-type]
            members = self.members.get(o)  # type: ignore[call-overload]  # o: a class IRI
            if members is None:
                members = self.members[o] = {}  # type: ignore[index]
            members[s] = None
            self.triple_count += 1
            return True
        by_p = self.out.get(s)
        if by_p is None:
            by_p = self.out[s] = {}
        if p in self._object_predicates:
            targets = by_p.get(p)
            if targets is None:
                targets = by_p[p] = {}
            elif o in targets:
                return False
            targets[o] = None
            self.triple_count += 1
            incoming = self.inn.get(o)  # type: ignore[call-overload]  # o: an element IRI
            if incoming is None:
                incoming = self.inn[o] = {}  # type: ignore[index]
            subjects = incoming.get(p)
            if subjects is None:
                subjects = incoming[p] = {}
            subjects[s] = None
            if p in self._tree_predicates:
                self.parents.setdefault(o, []).append((s, p))  # type: ignore[arg-type]
                self.children.setdefault(s, {})[o] = p  # type: ignore[index]
            return True
        values = by_p.get(p)
        if values is None:
            values = by_p[p] = []
        elif o in values and _same(values, o):
            return False
        values.append(o)
        self.triple_count += 1
        if p in _POSE_INDEX:
            self._pose_cache.pop(s, None)
        return True

    def remove(self, s: str, p: str, o: object) -> bool:
        """Remove a triple; False if it was not there."""
        if p == ns.RDF_TYPE:
            types = self.types.get(s)
            if not types or o not in types:
                return False
            types.remove(o)
            if not types:
                del self.types[s]
            members = self.members.get(o)
            if members is not None:
                members.pop(s, None)
                if not members:
                    del self.members[o]
            self.triple_count -= 1
            return True
        by_p = self.out.get(s)
        values = by_p.get(p) if by_p else None
        if not values:
            return False
        if p in self._object_predicates:
            if o not in values:
                return False
            del values[o]
        elif _same(values, o):
            _remove_same(values, o)
        else:
            return False
        if not values:
            del by_p[p]  # type: ignore[union-attr]
            if not by_p:
                del self.out[s]
        self.triple_count -= 1
        if p in self._object_predicates:
            subjects = self.inn[o][p]  # type: ignore[index]
            del subjects[s]
            if not subjects:
                del self.inn[o][p]  # type: ignore[index]
                if not self.inn[o]:  # type: ignore[index]
                    del self.inn[o]  # type: ignore[arg-type]
            if p in self._tree_predicates:
                parents = self.parents[o]  # type: ignore[index]
                parents.remove((s, p))
                if not parents:
                    del self.parents[o]  # type: ignore[arg-type]
                kids = self.children[s]
                if kids.get(o) == p:  # type: ignore[call-overload]
                    del kids[o]  # type: ignore[arg-type]
                    # another edge predicate may still link the pair
                    for other_parent, other_p in self.parents.get(o, ()):  # type: ignore[call-overload]
                        if other_parent == s:
                            kids[o] = other_p  # type: ignore[index]
                if not kids:
                    del self.children[s]
        elif p in _POSE_INDEX:
            self._pose_cache.pop(s, None)
        return True

    def replace_value(self, s: str, p: str, value: object) -> list[object]:
        """Make ``value`` the only value of the data property ``p`` of ``s`` and return the values
        it replaced (a pose write: seven of these, where a remove and an add would be fourteen)."""
        by_p = self.out.get(s)
        if by_p is None:
            by_p = self.out[s] = {}
        old = by_p.get(p) or []
        by_p[p] = [value]
        self.triple_count += 1 - len(old)
        if p in _POSE_INDEX:
            self._pose_cache.pop(s, None)
        return old

    # -- reads ------------------------------------------------------------------------
    def exists(self, element: str) -> bool:
        return element in self.types

    def values(self, s: str, p: str) -> Collection[Value]:
        """Objects (an ordered dict of IRIs) or values (a list) of ``s p ?``; empty if none."""
        by_p = self.out.get(s)
        if not by_p:
            return ()
        found: Collection[Value] = by_p.get(p, ())
        return found

    def objects(self, s: str, p: str) -> Collection[str]:
        """``values`` of an object predicate ``p``: the IRIs ``s`` relates to, in insertion order."""
        by_p = self.out.get(s)
        if not by_p:
            return ()
        found: Collection[str] = by_p.get(p, ())
        return found

    def first(self, s: str, p: str) -> Value | None:
        """The first object or value of ``s p ?``, or None."""
        for v in self.values(s, p):
            return v
        return None

    def subjects(self, p: str, o: str) -> Collection[str]:
        by_p = self.inn.get(o)
        if not by_p:
            return ()
        return by_p.get(p, ())

    def parent(self, element: str) -> str | None:
        parents = self.parents.get(element)
        return parents[0][0] if parents else None

    def parent_edge(self, element: str) -> tuple[str, str] | None:
        parents = self.parents.get(element)
        return parents[0] if parents else None

    def local_pose(self, element: str) -> Pose:
        """The pose relative to the parent (identity where the element states none)."""
        pose = self._pose_cache.get(element)
        if pose is not None:
            return pose
        by_p = self.out.get(element)
        if not by_p:
            return IDENTITY
        v = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
        found = False
        for p, i in _POSE_INDEX.items():
            vals = by_p.get(p)
            if vals:
                v[i] = float(vals[0])
                found = True
        pose = Pose((v[0], v[1], v[2]), (v[3], v[4], v[5], v[6])) if found else IDENTITY
        self._pose_cache[element] = pose
        return pose

    def triples(self) -> Iterator[tuple[str, str, object]]:
        """Every triple as (subject, predicate, object)."""
        for s, types in self.types.items():
            for t in types:
                yield s, ns.RDF_TYPE, t
        for s, by_p in self.out.items():
            for p, values in by_p.items():
                for o in values:
                    yield s, p, o


def _same(values: list[Value], o: object) -> bool:
    """Membership that keeps 1, 1.0 and True apart (Python equates them)."""
    return any(v == o and type(v) is type(o) for v in values)


def _remove_same(values: list[Value], o: object) -> None:
    for i, v in enumerate(values):
        if v == o and type(v) is type(o):
            del values[i]
            return
