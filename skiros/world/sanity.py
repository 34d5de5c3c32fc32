"""Invariants checked after every write, on the elements the write touched.

A failure raises :class:`~skiros.world.errors.SanityCheckError` naming the check and
the element; the transaction then rolls the whole change back. Checks run only on
touched elements, so their cost follows the size of the change, not of the world.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING

from skiros.world import namespaces as ns
from skiros.world.errors import CycleError, SanityCheckError
from skiros.world.pose import UNIT_QUATERNION_TOLERANCE

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel

_POSE_PROPS = set(ns.POSE_PROPERTIES)


def check_elements(
    wm: WorldModel,
    touched: set[str],
    added: Iterable[tuple[str, str, object]] = (),
    removed: Iterable[tuple[str, str, object]] = (),
) -> None:
    """Run every check on the ``touched`` elements and the ``added`` statements; raise on the first failure.

    Ranges are checked per added edge (and for the incoming edges of re-typed elements), so
    moving an element under a parent with thousands of children costs no more than under one.
    """
    index, onto, short = wm._index, wm.ontology, wm.ns.compact
    worlds = index.members.get(ns.WORLD, {})
    if len(worlds) > 1:
        extra = sorted(worlds)[1]
        raise SanityCheckError(
            "tree", short(extra), f"a world has one root, but there are {len(worlds)} skiros:World elements"
        )
    for e in sorted(touched):
        types = index.types.get(e)
        if not types:
            _check_absent(wm, e)
            continue
        for t in types:
            if not onto.is_class(t):
                raise SanityCheckError("type", short(e), f"unknown class {short(t)}{onto.suggest(t)}")
        supers: set[str] = set()
        for t in types:
            supers |= onto.superclasses(t)
        _check_statements(wm, e, supers)
        if ns.SPATIAL_THING in supers:
            _check_tree(wm, e, ns.WORLD in supers)
        elif index.parents.get(e):
            parent = index.parents[e][0][0]
            raise SanityCheckError(
                "domain",
                short(e),
                f"{short(e)} is not a skiros:SpatialThing, so it cannot be a child of {short(parent)}",
            )

    object_predicates = wm._object_predicates
    for s, p, o in added:
        if p in object_predicates and s in index.types:
            _check_object(wm, s, p, o, onto.properties[p].ranges)  # type: ignore[arg-type]
    retyped = {s for s, p, _ in (*added, *removed) if p == ns.RDF_TYPE and s in index.types}
    for e in retyped:
        for p, subjects in index.inn.get(e, {}).items():
            for s in subjects:
                _check_object(wm, s, p, e, onto.properties[p].ranges)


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


def _check_statements(wm: WorldModel, e: str, supers: set[str]) -> None:
    index, onto, short = wm._index, wm.ontology, wm.ns.compact
    by_p = index.out.get(e, {})
    for p, values in by_p.items():
        info = onto.property(p)
        if info is None:  # writes refuse unknown properties; this guards raw index use
            raise SanityCheckError("type", short(e), f"unknown property {short(p)}")
        if info.functional and len(values) > 1:
            raise SanityCheckError(
                "cardinality", short(e), f"{short(p)} is functional but has {len(values)} values {values}"
            )
        for d in info.domains:
            if d not in supers and d != ns.OWL_THING:
                raise SanityCheckError(
                    "domain",
                    short(e),
                    f"{short(p)} needs a subject of class {short(d)}, but {short(e)} is a {short(index.types[e][0])}",
                )
    if _POSE_PROPS.intersection(by_p):
        pose = index.local_pose(e)
        values = (*pose.position, *pose.orientation)
        if not all(math.isfinite(v) for v in values):
            raise SanityCheckError("pose", short(e), f"pose has non-finite values {pose.position} {pose.orientation}")
        norm = math.sqrt(sum(v * v for v in pose.orientation))
        if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
            raise SanityCheckError(
                "pose", short(e), f"orientation {pose.orientation} is not a unit quaternion (norm {norm:.6g})"
            )


def _check_object(wm: WorldModel, e: str, p: str, o: str, ranges: frozenset[str]) -> None:
    index, onto, short = wm._index, wm.ontology, wm.ns.compact
    types = index.types.get(o)
    if types is None:
        types = onto.individual_types.get(o)
        if types is None:
            if onto.is_class(o):
                return
            raise SanityCheckError("reference", short(e), f"{short(p)} points to {short(o)}, which is not an element")
    supers: set[str] = set()
    for t in types:
        supers |= onto.superclasses(t)
    for r in ranges:
        if r not in supers and r != ns.OWL_THING:
            raise SanityCheckError(
                "range",
                short(e),
                f"{short(p)} needs an object of class {short(r)}, but {short(o)} is a {short(types[0])}",
            )


def _check_tree(wm: WorldModel, e: str, is_root: bool) -> None:
    index, short = wm._index, wm.ns.compact
    parents = index.parents.get(e, [])
    if is_root:
        if parents:
            raise SanityCheckError("tree", short(e), f"the World root cannot have a parent ({short(parents[0][0])})")
        return
    if len(parents) != 1:
        if not parents:
            raise SanityCheckError("tree", short(e), "a spatial element needs exactly one parent, it has none")
        names = ", ".join(short(p) for p, _ in parents)
        raise SanityCheckError(
            "tree", short(e), f"a spatial element needs exactly one parent, it has {len(parents)}: {names}"
        )
    parent = parents[0][0]
    if not wm.is_spatial(parent):
        raise SanityCheckError("tree", short(e), f"its parent {short(parent)} is not a skiros:SpatialThing")
    seen = {e}
    node = parent
    while node is not None:
        if node in seen:
            raise CycleError(short(e), f"the spatial tree would contain a cycle through {short(node)}")
        seen.add(node)
        node = index.parent(node)
