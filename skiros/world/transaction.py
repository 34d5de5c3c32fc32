"""Transactions: the only way to change a world model (its *tell* interface).

Inside ``with wm.transaction() as tx:`` every change applies to the indexes at once,
so reads in the block see it; on leaving the block the sanity checks run over the
touched elements, and either the change commits (store write, one change event) or
it is undone triple by triple and the error propagates. ``wm.tell(*changes)`` runs
:class:`Change` records through the same path.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from skiros.world import namespaces as ns
from skiros.world.errors import CycleError, SanityCheckError, UnknownElementError
from skiros.world.pose import IDENTITY, Pose, PoseError
from skiros.world.rdf_io import Value, coerce

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel


class Transaction:
    """A change in progress. Obtain it from :meth:`skiros.world.world_model.WorldModel.transaction`."""

    def __init__(self, wm: WorldModel) -> None:
        self._wm = wm
        self._index = wm._index
        self._undo: list[tuple[bool, str, str, object]] = []
        self.touched: set[str] = set()

    # -- triple level -----------------------------------------------------------------
    def add_triple(self, s: str, p: str, o: object) -> None:
        """Assert one statement (names may be prefixed); the value is checked against the ontology."""
        s, p, o = self._resolve(s, p, o)
        if self._index.add(s, p, o):
            self._undo.append((True, s, p, o))
            self._touch(s, p, o)

    def add_resolved(self, s: str, p: str, o: object) -> None:
        """``add_triple`` for statements already in full IRIs and checked values (bulk loading)."""
        if self._index.add(s, p, o):
            self._undo.append((True, s, p, o))
            self._touch(s, p, o)

    def add_all_resolved(self, triples: Iterable[tuple[str, str, object]]) -> None:
        """``add_resolved`` of many statements (a scene being loaded), with the lookups hoisted."""
        add, undo, touch = self._index.add, self._undo.append, self.touched.add
        relations = self._wm._object_predicates
        for s, p, o in triples:
            if add(s, p, o):
                undo((True, s, p, o))
                touch(s)
                if p in relations:
                    touch(o)  # type: ignore[arg-type]

    def remove_triple(self, s: str, p: str, o: object) -> None:
        """Retract one statement if present."""
        s, p, o = self._resolve(s, p, o)
        self._remove_resolved(s, p, o)

    def _remove_resolved(self, s: str, p: str, o: object) -> None:
        """``remove_triple`` of a statement in full IRIs, as the index holds it."""
        if self._index.remove(s, p, o):
            self._undo.append((False, s, p, o))
            self._touch(s, p, o)

    def _touch(self, s: str, p: str, o: object) -> None:
        self.touched.add(s)
        if p in self._wm._object_predicates:
            self.touched.add(o)  # type: ignore[arg-type]  # the object of an object predicate is an IRI

    def _resolve(self, s: str, p: str, o: object) -> tuple[str, str, object]:
        wm = self._wm
        s, p = wm.iri(s), wm.iri(p)
        if p == ns.RDF_TYPE:
            return s, p, wm.iri(o)  # type: ignore[arg-type]  # a class name; iri() refuses a non-string
        info = wm.ontology.property(p)
        if info is None:
            raise SanityCheckError(
                "type", wm.ns.compact(s), f"unknown property {wm.ns.compact(p)}{wm.ontology.suggest(p, 'property')}"
            )
        if info.kind == "object":
            if not isinstance(o, str):
                raise SanityCheckError(
                    "range", wm.ns.compact(s), f"{wm.ns.compact(p)} relates elements, got the value {o!r}"
                )
            return s, p, wm.iri(o)
        try:
            return s, p, coerce(o, info.datatype)
        except ValueError as exc:
            raise SanityCheckError(
                "range", wm.ns.compact(s), f"{wm.ns.compact(p)}: {exc} (range {info.datatype})"
            ) from None

    def rollback(self) -> None:
        """Undo every change of this transaction, newest first."""
        for added, s, p, o in reversed(self._undo):
            if added:
                self._index.remove(s, p, o)
            else:
                self._index.add(s, p, o)
        self._undo.clear()

    def net_changes(self) -> tuple[list[tuple[str, str, object]], list[tuple[str, str, object]]]:
        """(added, removed) triples of the transaction, with add-then-remove pairs cancelled."""
        if all(entry[0] for entry in self._undo):  # only additions: each one a triple that was not there
            return [(s, p, o) for _, s, p, o in self._undo], []
        state: dict[tuple[str, str, type, object], tuple[bool, tuple[str, str, object]]] = {}
        for added, s, p, o in self._undo:
            key = (s, p, type(o), o)
            previous = state.get(key)
            if previous is not None and previous[0] != added:
                del state[key]
            else:
                state[key] = (added, (s, p, o))
        adds = [t for a, t in state.values() if a]
        removes = [t for a, t in state.values() if not a]
        return adds, removes

    # -- elements ---------------------------------------------------------------------
    def add_element(
        self,
        type: str,
        *,
        label: str | None = None,
        parent: str | None = None,
        pose: Pose | None = None,
        relation: str = ns.CONTAIN,
        id: str | None = None,
        properties: Mapping[str, Value | Iterable[Value]] | None = None,
        relations: Iterable[tuple[str, str]] = (),
    ) -> str:
        """Create an element and return its IRI.

        A spatial element (a ``skiros:SpatialThing``) goes under ``parent`` (default: the world
        root) through ``relation`` with ``pose`` relative to it (default: identity).
        ``relations`` are extra outgoing (predicate, object) edges.
        """
        wm = self._wm
        cls = wm.iri(type)
        if not wm.ontology.is_class(cls):
            raise SanityCheckError(
                "type", id or "new element", f"unknown class {wm.ns.compact(cls)}{wm.ontology.suggest(cls)}"
            )
        element = wm.iri(id) if id else wm._new_id(cls)
        if self._index.exists(element):
            raise SanityCheckError("reference", wm.ns.compact(element), "an element with this id already exists")
        self.add_triple(element, ns.RDF_TYPE, cls)
        if label is not None:
            self.add_triple(element, ns.RDFS_LABEL, label)
        if wm.ontology.is_subclass(cls, ns.SPATIAL_THING) and not wm.ontology.is_subclass(cls, ns.WORLD):
            parent_iri = wm.iri(parent) if parent else wm.root
            if parent_iri is None:
                raise SanityCheckError(
                    "tree", wm.ns.compact(element), "no parent given and the world has no skiros:World root yet"
                )
            self.add_triple(parent_iri, relation, element)
            self._write_pose(element, pose or IDENTITY)
        elif parent is not None:
            raise SanityCheckError(
                "tree",
                wm.ns.compact(element),
                f"{wm.ns.compact(cls)} is not a skiros:SpatialThing and has no parent frame",
            )
        elif wm.ontology.is_subclass(cls, ns.WORLD):
            self._write_pose(element, pose or IDENTITY)
        for prop, value in (properties or {}).items():
            self.set_property(element, prop, value)
        for prop, obj in relations:
            self.add_triple(element, prop, obj)
        return element

    def remove_element(self, element: str, *, recursive: bool = False) -> None:
        """Delete an element, its statements and every edge pointing to it.

        Children in the spatial tree are deleted too when ``recursive``; otherwise an element
        with children is refused.
        """
        wm = self._wm
        e = wm._require(element)
        children = list(self._index.children.get(e, {}))
        if children and not recursive:
            raise SanityCheckError(
                "tree",
                wm.ns.compact(e),
                f"has {len(children)} children ({wm.ns.compact(children[0])} …); pass recursive=True",
            )
        for child in children:
            self.remove_element(child, recursive=True)
        for p, subjects in list(self._index.inn.get(e, {}).items()):
            for s in list(subjects):
                self.remove_triple(s, p, e)
        for p, values in list(self._index.out.get(e, {}).items()):
            for o in list(values):
                self.remove_triple(e, p, o)
        for t in list(self._index.types.get(e, ())):
            self.remove_triple(e, ns.RDF_TYPE, t)

    def set_property(self, element: str, prop: str, value: Value | Iterable[Value] | None) -> None:
        """Replace every value of a data property (``None`` or ``[]`` removes it)."""
        e, p = self._wm._require(element), self._wm.iri(prop)
        for old in list(self._index.values(e, p)):
            self.remove_triple(e, p, old)
        if value is None:
            return
        values = [value] if isinstance(value, (str, int, float, bool)) else list(value)
        for v in values:
            self.add_triple(e, p, v)

    def add_property(self, element: str, prop: str, value: Value) -> None:
        """Add one more value to a (non-functional) data property."""
        self.add_triple(self._wm._require(element), prop, value)

    def set_label(self, element: str, label: str) -> None:
        self.set_property(element, ns.RDFS_LABEL, label)

    def relate(self, subject: str, predicate: str, obj: str) -> None:
        """Add the edge ``subject predicate obj``; spatial-tree edges go through :meth:`reparent`."""
        p = self._wm.iri(predicate)
        if p in self._wm.ontology.tree_predicates:
            raise SanityCheckError("tree", subject, f"{self._wm.ns.compact(p)} is a spatial-tree edge: use reparent()")
        self.add_triple(self._wm._require(subject), p, self._wm.iri(obj))

    def unrelate(self, subject: str, predicate: str, obj: str | None = None) -> None:
        """Remove ``subject predicate obj`` (or every ``predicate`` edge of ``subject`` when ``obj`` is None)."""
        s, p = self._wm._require(subject), self._wm.iri(predicate)
        targets = list(self._index.values(s, p)) if obj is None else [self._wm.iri(obj)]
        for o in targets:
            self.remove_triple(s, p, o)

    # -- the spatial tree ---------------------------------------------------------------
    def set_pose(self, element: str, pose: Pose, frame: str | None = None) -> None:
        """Set an element's pose, relative to its parent or, with ``frame``, expressed in that frame.

        Moving an element moves its whole subtree: one write, whatever the subtree's size.
        """
        wm = self._wm
        e = wm._require(element)
        if frame is not None:
            parent = self._index.parent(e)
            pose = (wm.pose_of(parent) if parent else IDENTITY).inverse() * wm.pose_of(wm.iri(frame)) * pose
        self._write_pose(e, pose)

    def reparent(
        self, element: str, new_parent: str, *, relation: str | None = None, keep_world_pose: bool = True
    ) -> None:
        """Move ``element`` (with its subtree) under ``new_parent``, as a pick or a place does.

        With ``keep_world_pose`` the element stays where it is in the world and its pose is
        re-expressed in the new parent; otherwise its local pose is kept. ``relation`` is the
        tree edge to use (default: the one it had). Refuses to make an element its own ancestor.
        """
        wm = self._wm
        e, target = wm._require(element), wm._require(new_parent)
        edge = self._index.parent_edge(e)
        if edge is None:
            raise SanityCheckError(
                "tree", wm.ns.compact(e), "has no parent to move away from (the World root cannot move)"
            )
        node: str | None = target
        while node is not None:
            if node == e:
                raise CycleError(
                    wm.ns.compact(e), f"cannot move it under {wm.ns.compact(target)}, which is inside its own subtree"
                )
            node = self._index.parent(node)
        old_parent, old_relation = edge
        pose = wm.pose_of(e, target) if keep_world_pose else self._index.local_pose(e)
        self._remove_resolved(old_parent, old_relation, e)
        if relation:
            self.add_triple(target, wm.iri(relation), e)  # checked: a known object property
        else:
            self.add_resolved(target, old_relation, e)
        self._write_pose(e, pose)

    def _write_pose(self, e: str, pose: Pose) -> None:
        try:
            # lists from a caller become tuples; validated() checks their lengths
            pose = Pose(tuple(pose.position), tuple(pose.orientation)).validated()  # type: ignore[arg-type]
        except (PoseError, TypeError, ValueError) as exc:
            raise SanityCheckError("pose", self._wm.ns.compact(e), str(exc)) from None
        index, undo = self._index, self._undo
        changed = False
        for p, v in zip(ns.POSE_PROPERTIES, (*pose.position, *pose.orientation), strict=True):
            v = 0.0 if v == 0 else float(v)  # the values as the ontology types them (xsd:double)
            current = index.values(e, p)
            if any(c == v and type(c) is float for c in current):
                if len(current) == 1:
                    continue
                for old in list(current):
                    if index.remove(e, p, old):
                        undo.append((False, e, p, old))
                index.add(e, p, v)
                undo.append((True, e, p, v))
            else:
                for replaced in index.replace_value(e, p, v):
                    undo.append((False, e, p, replaced))
                undo.append((True, e, p, v))
            changed = True
        if changed:
            self.touched.add(e)

    # -- templates --------------------------------------------------------------------
    def instantiate(
        self,
        template: str,
        *,
        parent: str | None = None,
        pose: Pose | None = None,
        id: str | None = None,
        label: str | None = None,
        relation: str = ns.CONTAIN,
    ) -> str:
        """Copy an ontology individual and its spatial subtree into the world; return the new root.

        Each copy gets a fresh id and ``skiros:fromTemplate`` pointing to its template; the
        subtree keeps the template's relative poses, the root goes at ``pose`` under ``parent``.
        """
        wm, onto = self._wm, self._wm.ontology
        t = wm.iri(template)
        if not onto.is_individual(t):
            raise UnknownElementError(t, " (not an individual of the loaded ontologies)")
        return self._copy_template(t, parent, pose, id, label, relation)

    def _copy_template(
        self, t: str, parent: str | None, pose: Pose | None, id: str | None, label: str | None, relation: str
    ) -> str:
        onto = self._wm.ontology
        types = onto.most_specific(onto.individual_types[t])
        statements = onto.individual_statements(t)
        template_pose = pose_from_statements(statements)
        template_label = next(
            (o for p, o, is_iri in statements if p == ns.RDFS_LABEL and not is_iri and isinstance(o, str)), None
        )
        element = self.add_element(
            types[0], label=label or template_label, parent=parent, pose=pose or template_pose, relation=relation, id=id
        )
        for extra in types[1:]:
            self.add_triple(element, ns.RDF_TYPE, extra)
        self.add_triple(element, ns.FROM_TEMPLATE, t)
        skip = set(ns.POSE_PROPERTIES) | {ns.RDFS_LABEL}
        for p, o, _ in statements:
            if p in skip or p in onto.tree_predicates or p == ns.FROM_TEMPLATE:
                continue
            if onto.property(p) is None:
                continue  # annotation of the template itself, not a world statement
            self.add_triple(element, p, o)
        for edge, child in onto.template_children(t):
            if onto.is_individual(child):
                self._copy_template(child, element, None, None, None, edge)
        return element


def pose_from_statements(statements: Iterable[tuple[str, object, bool]]) -> Pose:
    """The pose written by a subject's ``skiros:position*`` / ``orientation*`` statements
    (identity for the missing ones), e.g. of a template individual."""
    v = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    for p, o, _ in statements:
        if p in ns.POSE_PROPERTIES and isinstance(o, (int, float)):
            v[ns.POSE_PROPERTIES.index(p)] = float(o)
    return Pose((v[0], v[1], v[2]), (v[3], v[4], v[5], v[6]))


# -- change records for tell() -------------------------------------------------------------
class Change:
    """A change record; ``wm.tell(*changes)`` applies a list of them in one transaction."""

    def apply(self, tx: Transaction) -> str | None:
        """Make the change in ``tx``; the id of a new element, else None."""
        raise NotImplementedError


@dataclass(frozen=True)
class AddElement(Change):
    type: str
    label: str | None = None
    parent: str | None = None
    pose: Pose | None = None
    id: str | None = None
    properties: Mapping[str, Value | Iterable[Value]] | None = None

    def apply(self, tx: Transaction) -> str:
        return tx.add_element(
            self.type, label=self.label, parent=self.parent, pose=self.pose, id=self.id, properties=self.properties
        )


@dataclass(frozen=True)
class RemoveElement(Change):
    element: str
    recursive: bool = False

    def apply(self, tx: Transaction) -> None:
        tx.remove_element(self.element, recursive=self.recursive)


@dataclass(frozen=True)
class SetProperty(Change):
    element: str
    property: str
    value: Value | Iterable[Value] | None

    def apply(self, tx: Transaction) -> None:
        tx.set_property(self.element, self.property, self.value)


@dataclass(frozen=True)
class Relate(Change):
    subject: str
    predicate: str
    object: str

    def apply(self, tx: Transaction) -> None:
        tx.relate(self.subject, self.predicate, self.object)


@dataclass(frozen=True)
class Unrelate(Change):
    subject: str
    predicate: str
    object: str | None = None

    def apply(self, tx: Transaction) -> None:
        tx.unrelate(self.subject, self.predicate, self.object)


@dataclass(frozen=True)
class SetPose(Change):
    element: str
    pose: Pose
    frame: str | None = None

    def apply(self, tx: Transaction) -> None:
        tx.set_pose(self.element, self.pose, self.frame)


@dataclass(frozen=True)
class Reparent(Change):
    element: str
    new_parent: str
    relation: str | None = None
    keep_world_pose: bool = True

    def apply(self, tx: Transaction) -> None:
        tx.reparent(self.element, self.new_parent, relation=self.relation, keep_world_pose=self.keep_world_pose)
