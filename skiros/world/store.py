"""RDF stores behind the world model: where committed triples live for SPARQL and persistence.

The world model answers its frequent queries from :mod:`skiros.world.graph_index`;
the store holds the same triples in named graphs so that ad-hoc SPARQL can join the
world with the ontology, and so that a world can outlive its process.

* :class:`OxigraphStore` — the default; in memory, or on disk (RocksDB) when given a path.
  Each commit is one atomic write, so a killed process restarts with its last commit.
* :class:`RdflibStore` — rdflib's memory store; slower, kept to show the store is swappable
  and as the baseline of ``skiros bench wm``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from typing import TYPE_CHECKING, Protocol

import pyoxigraph as ox

from skiros.world.errors import WorldModelError

if TYPE_CHECKING:
    import rdflib

#: an RDF term as pyoxigraph gives it
Term = ox.NamedNode | ox.BlankNode | ox.Literal | ox.Triple
#: what a query gives: ASK a bool, SELECT rows (variable -> term, None if unbound), CONSTRUCT triples
QueryResult = bool | list[dict[str, Term | None]] | list[ox.Triple]

ONTOLOGY_GRAPH = "urn:skiros:graph:ontology"
WORLD_GRAPH = "urn:skiros:graph:world"
HEADER_GRAPH = "urn:skiros:graph:header"


class QueryError(WorldModelError):
    """A SPARQL query that does not parse or fails to run."""


class TripleStore(Protocol):
    """What the world model needs from an RDF store. A store may say it is not ``durable``
    (in memory): the world model then brings it up to date only when it is read (a store
    that does not say is taken for durable and gets every commit at once)."""

    def apply(self, graph: str, added: Iterable[ox.Triple], removed: Iterable[ox.Triple]) -> None:
        """Remove then add triples in ``graph``, atomically."""

    def replace_graph(self, graph: str, triples: Iterable[ox.Triple]) -> None:
        """Make ``graph`` hold exactly ``triples``."""

    def triples(self, graph: str) -> Iterator[ox.Triple]:
        """The triples of ``graph``."""

    def query(self, sparql: str, prefixes: dict[str, str]) -> QueryResult:
        """Run SPARQL over the union of all graphs; rows as dicts, a bool, or triples."""

    def close(self) -> None: ...


def _rows(result: ox.QuerySolutions | ox.QueryBoolean | ox.QueryTriples) -> QueryResult:
    if isinstance(result, ox.QueryBoolean):
        return bool(result)
    if isinstance(result, ox.QuerySolutions):
        names = [v.value for v in result.variables]
        return [{name: solution[name] for name in names} for solution in result]
    return list(result)


class OxigraphStore:
    """pyoxigraph store, in memory (``path=None``) or persistent on disk."""

    def __init__(self, path: str | os.PathLike[str] | None = None) -> None:
        self.path = None if path is None else str(path)
        try:
            self._store = ox.Store(self.path)
        except OSError as exc:
            raise WorldModelError(f"cannot open the world store at {self.path}: {exc}") from None

    @property
    def durable(self) -> bool:
        """On disk: every commit is written at once."""
        return self.path is not None

    def apply(self, graph: str, added: Iterable[ox.Triple], removed: Iterable[ox.Triple]) -> None:
        g = ox.NamedNode(graph)
        removed = list(removed)
        added = list(added)
        if self.path is None:
            for t in removed:
                self._store.remove(ox.Quad(t.subject, t.predicate, t.object, g))
            self._store.extend(ox.Quad(t.subject, t.predicate, t.object, g) for t in added)
            return
        # One SPARQL update is one transaction on disk: all of the commit or none of it.
        parts = []
        for verb, triples in (("DELETE", removed), ("INSERT", added)):
            if triples:
                body = " ".join(f"{t.subject} {t.predicate} {t.object} ." for t in triples)
                parts.append(f"{verb} DATA {{ GRAPH {g} {{ {body} }} }}")
        if parts:
            self._store.update(" ; ".join(parts))
            self._store.flush()

    def replace_graph(self, graph: str, triples: Iterable[ox.Triple]) -> None:
        g = ox.NamedNode(graph)
        self._store.clear_graph(g) if self._store.contains_named_graph(g) else None
        self._store.extend(ox.Quad(t.subject, t.predicate, t.object, g) for t in triples)
        if self.path is not None:
            self._store.flush()

    def triples(self, graph: str) -> Iterator[ox.Triple]:
        for q in self._store.quads_for_pattern(None, None, None, ox.NamedNode(graph)):
            yield ox.Triple(q.subject, q.predicate, q.object)

    def query(self, sparql: str, prefixes: dict[str, str]) -> QueryResult:
        try:
            result = self._store.query(sparql, prefixes=prefixes, use_default_graph_as_union=True)
            return _rows(result)
        except (SyntaxError, ValueError, OSError) as exc:
            raise QueryError(f"SPARQL: {exc}") from None

    def close(self) -> None:
        if self.path is not None:
            self._store.flush()
        del self._store


def to_rdflib(term: Term) -> rdflib.term.Identifier:
    """The rdflib term of a pyoxigraph term."""
    import rdflib

    if isinstance(term, ox.NamedNode):
        return rdflib.URIRef(term.value)
    if isinstance(term, ox.BlankNode):
        return rdflib.BNode(term.value)
    if isinstance(term, ox.Triple):
        raise TypeError(f"RDF triple terms are not supported: {term}")
    if term.language:
        return rdflib.Literal(term.value, lang=term.language)
    return rdflib.Literal(term.value, datatype=rdflib.URIRef(term.datatype.value))


def from_rdflib(term: rdflib.term.Node) -> ox.NamedNode | ox.BlankNode | ox.Literal:
    """The pyoxigraph term of an rdflib term."""
    import rdflib

    if isinstance(term, rdflib.URIRef):
        return ox.NamedNode(str(term))
    if isinstance(term, rdflib.BNode):
        return ox.BlankNode(str(term))
    if not isinstance(term, rdflib.Literal):
        raise TypeError(f"not an RDF term: {term!r}")
    if term.language:
        return ox.Literal(str(term), language=term.language)
    if term.datatype is not None:
        return ox.Literal(str(term), datatype=ox.NamedNode(str(term.datatype)))
    return ox.Literal(str(term))


class RdflibStore:
    """rdflib ``Dataset`` in memory. Terms are converted at the boundary."""

    def __init__(self) -> None:
        import rdflib

        self._rdflib = rdflib
        self._dataset = rdflib.Dataset(default_union=True)

    durable = False

    def apply(self, graph: str, added: Iterable[ox.Triple], removed: Iterable[ox.Triple]) -> None:
        g = self._dataset.graph(self._rdflib.URIRef(graph))
        for t in removed:
            g.remove((to_rdflib(t.subject), to_rdflib(t.predicate), to_rdflib(t.object)))
        for t in added:
            g.add((to_rdflib(t.subject), to_rdflib(t.predicate), to_rdflib(t.object)))

    def replace_graph(self, graph: str, triples: Iterable[ox.Triple]) -> None:
        g = self._dataset.graph(self._rdflib.URIRef(graph))
        g.remove((None, None, None))
        self.apply(graph, triples, ())

    def triples(self, graph: str) -> Iterator[ox.Triple]:
        g = self._dataset.graph(self._rdflib.URIRef(graph))
        for s, p, o in g:
            yield _triple_from_rdflib(s, p, o)

    def query(self, sparql: str, prefixes: dict[str, str]) -> QueryResult:
        from rdflib.query import ResultRow

        try:
            result = self._dataset.query(sparql, initNs=prefixes)
        except Exception as exc:  # rdflib raises pyparsing and plain exceptions alike
            raise QueryError(f"SPARQL: {exc}") from None
        if result.type == "ASK":
            return bool(result.askAnswer)
        if result.type == "SELECT":
            names = [str(v) for v in result.vars or ()]
            rows: list[dict[str, Term | None]] = [
                {n: (None if row[i] is None else from_rdflib(row[i])) for i, n in enumerate(names)}
                for row in result
                if isinstance(row, ResultRow)
            ]
            return rows
        constructed = result.graph if result.graph is not None else ()
        return [_triple_from_rdflib(s, p, o) for s, p, o in constructed]

    def close(self) -> None:
        self._dataset = None  # type: ignore[assignment]  # a closed store holds no dataset


def _triple_from_rdflib(s: rdflib.term.Node, p: rdflib.term.Node, o: rdflib.term.Node) -> ox.Triple:
    subject, predicate = from_rdflib(s), from_rdflib(p)
    if isinstance(subject, ox.Literal) or not isinstance(predicate, ox.NamedNode):
        raise TypeError(f"not an RDF triple: {s!r} {p!r} {o!r}")
    return ox.Triple(subject, predicate, from_rdflib(o))
