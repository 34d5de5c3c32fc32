"""The world model: ontology + world instance, asked and told through one object.

Reads (*ask*) come from in-memory indexes (:mod:`skiros.world.graph_index`); writes
(*tell*) go through transactions (:mod:`skiros.world.transaction`) with sanity checks
and rollback; committed triples land in an RDF store (:mod:`skiros.world.store`) for
SPARQL and persistence. Several world models can live in one process.

A durable store (on disk) gets every commit as it happens. An in-memory store only serves
SPARQL, so it follows the indexes lazily: a commit records its net changes, and the next
SPARQL query (or anything else that reads the store) applies what was recorded first —
turning every changed triple into RDF terms and writing it costs more than the rest of a
small transaction, and more than parsing, checking and indexing a whole scene.
"""

from __future__ import annotations

import itertools
import logging
import os
import threading
from collections.abc import Iterable, Iterator
from contextlib import AbstractContextManager, contextmanager
from itertools import chain
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import pyoxigraph as ox

from skiros.world import namespaces as ns
from skiros.world.changes import ChangeSet, Subscriber, Subscription, Triple
from skiros.world.element import Element, Relation
from skiros.world.errors import UnknownElementError, UnknownNameError
from skiros.world.graph_index import GraphIndex
from skiros.world.ontology import Ontology, OntologyCatalog
from skiros.world.pose import Pose
from skiros.world.rdf_io import Value, to_literal, to_python
from skiros.world.sanity import OntologyFacts, check_elements
from skiros.world.store import ONTOLOGY_GRAPH, WORLD_GRAPH, OxigraphStore, Term, TripleStore
from skiros.world.transaction import Change, Transaction

if TYPE_CHECKING:
    from skiros.world.hypotheses import Hypotheses
    from skiros.world.reasoner import Reasoner

log = logging.getLogger(__name__)

DEFAULT_WORLD_NAMESPACE = "http://skiros.dev/worlds/world#"

#: what :meth:`WorldModel.sparql` gives: ASK a bool, SELECT rows, CONSTRUCT/DESCRIBE (s, p, o) tuples
SparqlResult = bool | list[dict[str, Value | None]] | list[tuple[Value | None, Value | None, Value | None]]


class WorldModel:
    """An OWL world model with a spatial tree, hypotheses, transactions and a store.

    Names given to methods may be full IRIs or prefixed names (``kit:pallet``); results
    are full IRIs (``wm.ns.compact`` shortens them).
    """

    def __init__(
        self,
        ontology: Ontology | None = None,
        *,
        store: TripleStore | None = None,
        namespace: str = DEFAULT_WORLD_NAMESPACE,
        create_root: bool = True,
    ) -> None:
        self.ontology = ontology if ontology is not None else Ontology.load()
        self.ns = ns.Namespaces(self.ontology.prefixes)
        self.namespace = namespace
        self.ns.bind("", namespace)
        self._object_predicates = frozenset(p for p, info in self.ontology.properties.items() if info.kind == "object")
        self._index = GraphIndex(self._object_predicates, self.ontology.tree_predicates)
        self._datatypes = {p: info.datatype for p, info in self.ontology.properties.items() if info.kind != "object"}
        self._ontology_facts = OntologyFacts(self.ontology)
        self._nodes: dict[str, ox.NamedNode] = {}
        self._raw_store: TripleStore = store if store is not None else OxigraphStore()
        #: a store on disk takes each commit at once; an in-memory one is brought up to date when read
        self._durable = bool(getattr(self._raw_store, "durable", True))
        # commits not yet in an in-memory store: the first as it came (a loaded scene, say), the
        # later ones merged into their net effect (a triple added and removed again cancels out)
        self._pending_first: tuple[list[Triple], list[Triple]] | None = None
        self._pending_net: dict[tuple[str, str, type, object], tuple[bool, Triple]] = {}
        self._pending_ontology = False
        self._lock = threading.RLock()
        self._tx: Transaction | None = None
        self._tx_owner: int | None = None
        self._subscribers: list[Subscriber] = []
        self._counters: dict[str, Iterator[int]] = {}
        self._reasoners: dict[str, Reasoner] = {}
        self.revision = 0
        #: statements about the scene file itself (its owl:Ontology header), kept for saving
        self.header: list[ox.Triple] = []
        #: the scene file the world was loaded from (None: built in Python), for files it names
        self.source: Path | None = None
        if self._durable:
            self._raw_store.replace_graph(ONTOLOGY_GRAPH, self.ontology.triples)
        else:
            self._pending_ontology = True
        if create_root:
            with self.transaction() as tx:
                tx.add_element(ns.WORLD, id=namespace + "world", label="world")

    # -- names ------------------------------------------------------------------------
    def iri(self, name: str) -> str:
        """The full IRI of a prefixed name or IRI.

        Raises :class:`~skiros.world.errors.UnknownNameError` (a ``KeyError``) for an unbound prefix."""
        return self.ns.expand(name)

    def _require(self, name: str) -> str:
        iri = self.ns.expand(name)
        if iri not in self._index.types:
            raise UnknownElementError(self.ns.compact(iri))
        return iri

    def _new_id(self, cls: str) -> str:
        local = cls.rsplit("#", 1)[-1].rsplit("/", 1)[-1]
        counter = self._counters.setdefault(local, itertools.count(1))
        while True:
            candidate = f"{self.namespace}{local}-{next(counter)}"
            if candidate not in self._index.types and candidate not in self._index.out:
                return candidate

    # -- tell -------------------------------------------------------------------------
    def transaction(self) -> AbstractContextManager[Transaction]:
        """A block of changes that commits as a whole or not at all.

        Nested blocks join the outer one. Writers from other threads wait for the lock; so do
        readers inside :meth:`reading`. Plain queries do not lock, so a query from another
        thread may observe a transaction in progress.
        """
        return _Commit(self)

    def _commit(self, tx: Transaction) -> ChangeSet | None:
        """Check a finished transaction and commit it (the caller holds the lock); the change
        to announce, if any. A failed check rolls it back and raises."""
        try:
            added, removed = tx.net_changes()
            check_elements(self, tx.touched, added, removed)
            if self._durable:
                self._raw_store.apply(WORLD_GRAPH, [self._to_ox(t) for t in added], [self._to_ox(t) for t in removed])
            elif added or removed:
                self._defer(added, removed)
        except BaseException:
            tx.rollback()
            raise
        if not (added or removed):
            return None
        self.revision += 1
        return ChangeSet(tuple(added), tuple(removed), self.revision)

    @contextmanager
    def reading(self) -> Iterator[WorldModel]:
        """Hold off writers of other threads while a block reads several things that must agree.

        Single queries need no lock; a group of them that must see one state (all conditions of
        a skill, a grounding search) takes this lock, which transactions also hold until they
        commit or roll back. Re-entrant, so it is safe inside a transaction of the same thread.
        """
        with self._lock:
            yield self

    def tell(self, *changes: Change) -> list[str | None]:
        """Apply change records in one transaction; returns what each returned (new ids)."""
        with self.transaction() as tx:
            return [change.apply(tx) for change in changes]

    def subscribe(self, callback: Subscriber) -> Subscription:
        """Call ``callback(change_set)`` after every committed change."""
        self._subscribers.append(callback)
        return Subscription(self._subscribers, callback)

    def _notify(self, change: ChangeSet) -> None:
        for callback in list(self._subscribers):
            try:
                callback(change)
            except Exception:  # a monitor's bug must not undo a committed change
                log.exception("world-model subscriber %r failed", callback)

    # -- the store ---------------------------------------------------------------------
    @property
    def _store(self) -> TripleStore:
        """The RDF store, up to date with every commit."""
        if self._pending_first is not None or self._pending_ontology:
            self._sync_store()
        return self._raw_store

    @_store.setter
    def _store(self, store: TripleStore) -> None:
        """Swap the store (what is pending goes to the old one first)."""
        if getattr(self, "_raw_store", None) is not None:
            self._sync_store()
        self._raw_store = store
        self._durable = bool(getattr(store, "durable", True))

    def _defer(self, added: list[Triple], removed: list[Triple]) -> None:
        """Record a commit's changes for the in-memory store, in time proportional to them."""
        if self._pending_first is None:
            self._pending_first = (added, removed)
            return
        net = self._pending_net
        for flag, triples in ((False, removed), (True, added)):
            for t in triples:
                key = (t[0], t[1], type(t[2]), t[2])
                previous = net.get(key)
                if previous is not None and previous[0] != flag:
                    del net[key]
                else:
                    net[key] = (flag, t)

    def _sync_store(self) -> None:
        with self._lock:
            store, to_ox = self._raw_store, self._to_ox
            if self._pending_ontology:
                store.replace_graph(ONTOLOGY_GRAPH, self.ontology.triples)
                self._pending_ontology = False
            if self._pending_first is not None:
                added, removed = self._pending_first
                store.apply(WORLD_GRAPH, [to_ox(t) for t in added], [to_ox(t) for t in removed])
                net = self._pending_net.values()
                adds, removes = [to_ox(t) for a, t in net if a], [to_ox(t) for a, t in net if not a]
                if adds or removes:
                    store.apply(WORLD_GRAPH, adds, removes)
                self._pending_first, self._pending_net = None, {}

    def _to_ox(self, triple: tuple[str, str, object]) -> ox.Triple:
        s, p, o = triple
        node = self._node
        if p == ns.RDF_TYPE or p in self._object_predicates:
            obj: ox.NamedNode | ox.Literal = node(o)  # type: ignore[arg-type]  # an IRI
        else:
            obj = to_literal(o, self._datatypes.get(p))  # type: ignore[arg-type]  # a Value, checked when told
        return ox.Triple(node(s), node(p), obj)

    def _node(self, iri: str) -> ox.NamedNode:
        """A cached NamedNode: commits and saves turn the same few IRIs into terms over and over."""
        term = self._nodes.get(iri)
        if term is None:
            term = self._nodes[iri] = ox.NamedNode(iri)
        return term

    # -- ask: elements ----------------------------------------------------------------
    @property
    def root(self) -> str | None:
        """The skiros:World element at the root of the spatial tree."""
        worlds = self._index.members.get(ns.WORLD)
        return next(iter(worlds)) if worlds else None

    def exists(self, name: str) -> bool:
        return self.ns.expand(name) in self._index.types

    def __contains__(self, name: str) -> bool:
        return self.exists(name)

    def __len__(self) -> int:
        """Number of elements."""
        return len(self._index.types)

    def element(self, name: str) -> Element:
        """A snapshot of one element."""
        e = self._require(name)
        index = self._index
        types = tuple(index.types[e])
        specific = self.ontology.most_specific(types) or list(types)
        properties: dict[str, tuple[Value, ...]] = {}
        relations: list[Relation] = []
        for p, values in index.out.get(e, {}).items():
            if p in self._object_predicates:
                relations.extend(Relation(e, p, o) for o in values)
            else:
                properties[p] = tuple(values)
        edge = index.parent_edge(e)
        spatial = self.is_spatial(e)
        label = properties.get(ns.RDFS_LABEL, (None,))[0]
        return Element(
            id=e,
            type=specific[0],
            types=types,
            label=label if isinstance(label, str) else None,
            properties=properties,
            relations=tuple(relations),
            parent=edge[0] if edge else None,
            parent_relation=edge[1] if edge else None,
            pose=index.local_pose(e) if spatial else None,
        )

    def type_of(self, name: str) -> str:
        """The most specific asserted class of an element."""
        types = self._index.types.get(self.ns.expand(name))
        if not types:
            raise UnknownElementError(name)
        return types[0] if len(types) == 1 else self.ontology.most_specific(types)[0]

    def label(self, name: str) -> str | None:
        label = self._index.first(self._require(name), ns.RDFS_LABEL)
        return label if isinstance(label, str) else None

    def is_a(self, name: str, cls: str) -> bool:
        """True if the element is an instance of ``cls`` or one of its subclasses."""
        target = self.ns.expand(cls)
        return any(target in self.ontology.superclasses(t) for t in self._index.types.get(self.ns.expand(name), ()))

    def is_spatial(self, name: str) -> bool:
        return self.is_a(name, ns.SPATIAL_THING)

    def instances_of(self, cls: str, *, scene: str | None = None, direct: bool = False) -> list[str]:
        """Elements of ``cls`` or (unless ``direct``) any subclass; limited to the subtree of
        ``scene`` when given."""
        c = self.ns.expand(cls)
        members = self._index.members
        classes = (c,) if direct else self.ontology.subclasses(c)
        if len(classes) == 1:
            result = list(members.get(c, ()))
        else:  # an element typed with two of the classes appears once
            result = list(dict.fromkeys(chain.from_iterable(members[k] for k in classes if k in members)))
        if scene is not None:
            root = self._require(scene)
            result = [e for e in result if self.is_inside(e, root)]
        return result

    def elements(self) -> list[str]:
        """Every element id."""
        return list(self._index.types)

    # -- ask: properties and relations --------------------------------------------------
    def property_values(self, name: str, prop: str) -> list[Value]:
        return list(self._index.values(self.ns.expand(name), self.ns.expand(prop)))

    def relations_of(self, name: str, predicate: str | None = None, *, direction: str = "out") -> list[Relation]:
        """Edges of an element: ``out`` (it is the subject), ``in`` (the object) or ``both``.

        A ``predicate`` includes its sub-properties; symmetric and inverse properties are
        followed both ways, so ``leftOf`` finds a stated ``rightOf``.
        """
        e = self.ns.expand(name)
        index = self._index
        result: list[Relation] = []
        if predicate is None:
            if direction in ("out", "both"):
                for p, values in index.out.get(e, {}).items():
                    if p in self._object_predicates:
                        result.extend(Relation(e, p, o) for o in values)
            if direction in ("in", "both"):
                for p, subjects in index.inn.get(e, {}).items():
                    result.extend(Relation(s, p, e) for s in subjects)
            return result
        onto = self.ontology
        for p in onto.subproperties(self.ns.expand(predicate)):
            info = onto.properties.get(p)
            if direction in ("out", "both"):
                result.extend(Relation(e, p, o) for o in index.objects(e, p))
            if direction in ("in", "both"):
                result.extend(Relation(s, p, e) for s in index.subjects(p, e))
            mirror = None if info is None else p if info.symmetric else info.inverse
            if mirror:
                if direction in ("out", "both"):
                    result.extend(Relation(e, p, s) for s in index.subjects(mirror, e))
                if direction in ("in", "both"):
                    result.extend(Relation(o, p, e) for o in index.objects(e, mirror))
        return result

    def related(self, name: str, predicate: str) -> list[str]:
        """Objects of ``name predicate ?o`` (sub-properties, symmetry and inverses included)."""
        seen: dict[str, None] = {}
        for r in self.relations_of(name, predicate):
            seen.setdefault(r.object, None)
        return list(seen)

    def related_to(self, predicate: str, name: str) -> list[str]:
        """Subjects of ``?s predicate name``."""
        seen: dict[str, None] = {}
        for r in self.relations_of(name, predicate, direction="in"):
            seen.setdefault(r.subject, None)
        return list(seen)

    def holds(self, subject: str, predicate: str, obj: str) -> bool:
        """True if the edge (or a sub-, symmetric or inverse form of it) is in the world."""
        o = self.ns.expand(obj)
        return any(r.object == o for r in self.relations_of(subject, predicate))

    # -- ask: the spatial tree --------------------------------------------------------
    def parent_of(self, name: str) -> str | None:
        return self._index.parent(self.ns.expand(name))

    def children_of(self, name: str) -> list[str]:
        return list(self._index.children.get(self.ns.expand(name), ()))

    def ancestors(self, name: str) -> list[str]:
        """Parent, grandparent, … up to the root."""
        result = []
        node = self._index.parent(self.ns.expand(name))
        while node is not None:
            result.append(node)
            node = self._index.parent(node)
        return result

    def descendants(self, name: str) -> list[str]:
        """Every element below ``name`` in the spatial tree, depth first."""
        result: list[str] = []
        stack = list(reversed(list(self._index.children.get(self.ns.expand(name), ()))))
        children = self._index.children
        while stack:
            node = stack.pop()
            result.append(node)
            kids = children.get(node)
            if kids:
                stack.extend(reversed(list(kids)))
        return result

    def is_inside(self, name: str, ancestor: str) -> bool:
        """True if ``ancestor`` is ``name`` or above it in the spatial tree."""
        target = self.ns.expand(ancestor)
        node: str | None = self.ns.expand(name)
        parent = self._index.parent
        while node is not None:
            if node == target:
                return True
            node = parent(node)
        return False

    def local_pose(self, name: str) -> Pose:
        """The pose relative to the parent."""
        return self._index.local_pose(self._require(name))

    def pose_of(self, name: str, frame: str | None = None) -> Pose:
        """The pose of ``name`` expressed in ``frame`` (default: the world root)."""
        index = self._index
        e = self.ns.expand(name)
        if e not in index.types:
            raise UnknownElementError(self.ns.compact(e))
        pose = index.local_pose(e)
        node = index.parent(e)
        while node is not None:
            pose = index.local_pose(node) * pose
            node = index.parent(node)
        if frame is None:
            return pose
        f = self.ns.expand(frame)
        if f not in index.types:
            raise UnknownElementError(self.ns.compact(f))
        return self.pose_of(f).inverse() * pose

    def scenes(self) -> list[str]:
        return self.instances_of(ns.SCENE)

    def scene_of(self, name: str) -> str | None:
        """The innermost skiros:Scene that contains ``name``."""
        for a in [self.ns.expand(name), *self.ancestors(name)]:
            if self.is_a(a, ns.SCENE):
                return a
        return None

    # -- ask: SPARQL ------------------------------------------------------------------
    def sparql(self, query: str) -> SparqlResult:
        """Run a SPARQL query over the committed world and its ontology.

        SELECT gives a list of dicts (variable -> IRI string or Python value, None if
        unbound), ASK a bool, CONSTRUCT/DESCRIBE a list of (s, p, o) tuples. The world's
        prefixes are predefined. Changes of a transaction still open are not visible.
        """
        result = self._store.query(query, self.ns.prefixes)
        if isinstance(result, bool):
            return result
        rows = [{k: _term_value(v) for k, v in row.items()} for row in result if isinstance(row, dict)]
        if len(rows) == len(result):
            return rows
        return [
            (_term_value(t.subject), _term_value(t.predicate), _term_value(t.object))
            for t in result
            if isinstance(t, ox.Triple)
        ]

    # -- facades ----------------------------------------------------------------------
    @property
    def hypotheses(self) -> Hypotheses:
        """Queries and changes of measurement hypotheses (seed 000's MHT in the graph)."""
        from skiros.world.hypotheses import Hypotheses

        return Hypotheses(self)

    def add_reasoner(self, reasoner: Reasoner) -> None:
        self._reasoners[reasoner.name] = reasoner

    def reasoner(self, name: str) -> Reasoner:
        """A registered discrete reasoner by name (``spatial`` is always there)."""
        if name not in self._reasoners and name == "spatial":
            from skiros.world.spatial_reasoner import SpatialReasoner

            self.add_reasoner(SpatialReasoner())
        try:
            return self._reasoners[name]
        except KeyError:
            raise UnknownNameError(
                f"no reasoner '{name}' (registered: {', '.join(sorted(self._reasoners)) or 'none'})"
            ) from None

    # -- persistence ------------------------------------------------------------------
    def world_triples(self) -> Iterable[ox.Triple]:
        """The world graph as RDF terms."""
        return (self._to_ox(t) for t in self._index.triples())

    def save(self, path: str | os.PathLike[str], *, skills: bool = False) -> None:
        """Write the world as a Turtle scene (atomically: a crash leaves the old file). The skill
        managers' registrations (``robot skiros:hasSkill`` elements) are left out unless ``skills``."""
        from skiros.world.scene_io import save_scene

        save_scene(self, path, skills=skills)

    @classmethod
    def from_scene(
        cls,
        path: str,
        *,
        ontologies: Iterable[str] = (),
        store: TripleStore | None = None,
        catalog: OntologyCatalog | None = None,
    ) -> WorldModel:
        """Load a scene file and the ontologies it imports (plus ``ontologies``)."""
        from skiros.world.scene_io import load_scene

        return load_scene(path, ontologies=ontologies, store=store, catalog=catalog)

    @classmethod
    def open(cls, path: str, *, scene: str | None = None, ontologies: Iterable[str] = ()) -> WorldModel:
        """A world kept on disk at ``path``: restarts with its last committed state, or starts
        from ``scene`` when the store is new."""
        from skiros.world.scene_io import open_persistent

        return open_persistent(path, scene=scene, ontologies=ontologies)

    def _ingest(self, triples: Iterable[tuple[str, str, object]]) -> None:
        """Add triples that a loader already checked against the ontology (full IRIs, values of
        the right type), in one transaction; the sanity checks still run at its end."""
        with self.transaction() as tx:
            tx.add_all_resolved(triples)

    def close(self) -> None:
        self._raw_store.close()  # a durable store is up to date; an in-memory one is dropped

    # defined last: inside the class body the name would shadow the builtin decorator
    def property(self, name: str, prop: str, default: Value | None = None) -> Value | None:
        """The first value of a property (for an object property: the first object), or ``default``."""
        value = self._index.first(self.ns.expand(name), self.ns.expand(prop))
        return default if value is None else value


class _Commit:
    """The context of :meth:`WorldModel.transaction` (a class rather than a generator: it is
    entered for every change a skill makes)."""

    __slots__ = ("nested", "tx", "wm")

    def __init__(self, wm: WorldModel) -> None:
        self.wm = wm

    def __enter__(self) -> Transaction:
        wm = self.wm
        me = threading.get_ident()
        if wm._tx is not None and wm._tx_owner == me:
            self.nested = True
            return wm._tx
        self.nested = False
        wm._lock.acquire()
        tx = self.tx = Transaction(wm)
        wm._tx, wm._tx_owner = tx, me
        return tx

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: Any) -> Literal[False]:
        if self.nested:
            return False
        wm = self.wm
        change = None
        try:
            if kind is not None:
                self.tx.rollback()
                return False
            change = wm._commit(self.tx)
        finally:
            wm._tx, wm._tx_owner = None, None
            wm._lock.release()
        if change is not None:
            wm._notify(change)
        return False


def _term_value(term: Term | None) -> Value | None:
    if term is None:
        return None
    if isinstance(term, ox.NamedNode):
        return term.value
    if isinstance(term, ox.Literal):
        return to_python(term)
    return str(term)
