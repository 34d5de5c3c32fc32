"""Scene files (Turtle world instances) and the on-disk world store.

A scene file holds individuals that Protégé can open: an ``owl:Ontology`` header
that imports the domain ontologies, then one block per element. Loading checks every
statement against the ontology and reports the file and line of what is wrong;
saving writes through a temporary file and a rename.
"""

from __future__ import annotations

import gc
import os
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import cast

import pyoxigraph as ox

from skiros.world import namespaces as ns
from skiros.world.errors import ParseError, SanityCheckError
from skiros.world.ontology import Ontology, OntologyCatalog, ParsedFileRef, load_with_imports
from skiros.world.rdf_io import (
    ParsedFile,
    literal_value,
    read_rdf,
    serialize_turtle,
    term_value,
    to_python,
    write_atomically,
)
from skiros.world.store import HEADER_GRAPH, ONTOLOGY_GRAPH, WORLD_GRAPH, OxigraphStore, TripleStore
from skiros.world.world_model import DEFAULT_WORLD_NAMESPACE, WorldModel

_META = "urn:skiros:meta"
_META_PREFIX = "urn:skiros:meta#prefix"
_META_NAMESPACE = "urn:skiros:meta#namespace"


def load_ontology_for(
    parsed: ParsedFile, extra: Iterable[str | os.PathLike[str]], catalog: OntologyCatalog
) -> Ontology:
    """The ontology a scene needs: the core, ``extra`` files and everything the scene imports."""
    from skiros.world.ontology import core_ontology_dir

    refs = [ParsedFileRef(str(core_ontology_dir() / "skiros.owl"), ns.SKIROS_ONTOLOGY)]
    refs += [ParsedFileRef(str(p), None) for p in extra]
    for iri in parsed.imports:
        target = catalog.resolve(iri, relative_to=parsed.path)
        if target is None:
            known = ", ".join(sorted(catalog.known())) or "none"
            raise ParseError(
                f"imports <{iri}>, which no known ontology declares (known: {known})", parsed.path, parsed.line_of(iri)
            )
        refs.append(ParsedFileRef(str(target), iri))
    return Ontology.from_files(load_with_imports(refs, catalog))


def load_scene(
    path: str | os.PathLike[str],
    *,
    ontologies: Iterable[str | os.PathLike[str]] = (),
    store: TripleStore | None = None,
    catalog: OntologyCatalog | None = None,
) -> WorldModel:
    """A world model holding the scene in ``path`` (see the module docstring)."""
    with collector_paused():
        return _load_scene(path, ontologies, store, catalog)


def _load_scene(
    path: str | os.PathLike[str],
    ontologies: Iterable[str | os.PathLike[str]],
    store: TripleStore | None,
    catalog: OntologyCatalog | None,
) -> WorldModel:
    parsed = read_rdf(path)
    catalog = catalog or OntologyCatalog()
    ontology = load_ontology_for(parsed, ontologies, catalog)
    namespace = parsed.prefixes.get("") or (
        parsed.ontology_iri + "#" if parsed.ontology_iri else DEFAULT_WORLD_NAMESPACE
    )
    wm = WorldModel(ontology, store=store, namespace=namespace, create_root=False)
    for prefix, iri in parsed.prefixes.items():
        if prefix:
            wm.ns.bind(prefix, iri)
    try:
        wm._ingest(_scene_triples(wm, parsed))  # checked and indexed in one pass
    except SanityCheckError as exc:
        iri = wm.iri(exc.element) if ":" in exc.element else exc.element
        has_world = any(
            t.predicate.value == ns.RDF_TYPE
            and type(t.object) is ox.NamedNode
            and wm.ontology.is_subclass(t.object.value, ns.WORLD)
            for t in parsed.triples
        )
        needs_root = exc.check == "tree" and not has_world
        hint = " (a scene needs one skiros:World individual as the root)" if needs_root else ""
        line = parsed.subject_line_of(iri) or parsed.line_of(iri)
        raise ParseError(f"[{exc.check}] {exc.element}: {exc.reason}{hint}", parsed.path, line) from None
    _write_meta(wm)
    wm.source = Path(parsed.path)
    return wm


def _check_world(wm: WorldModel, parsed: ParsedFile, typed: bool, worlds: list[str]) -> None:
    """A scene has elements, and exactly one of them is a ``skiros:World`` (the root of its tree):
    ``typed`` says whether any element has a type, ``worlds`` are the ``skiros:World`` ones."""
    if not typed:
        raise ParseError(
            "the scene is empty: it has no elements (a scene holds one skiros:World individual, the root of its "
            "spatial tree, and the elements below it)",
            parsed.path,
            1,
        )
    worlds = sorted(set(worlds))
    if not worlds:
        raise ParseError(
            "the scene has no skiros:World individual (a scene needs exactly one, the root of its spatial tree: "
            ":world a owl:NamedIndividual, skiros:World .)",
            parsed.path,
            1,
        )
    if len(worlds) > 1:
        second = worlds[1]
        raise ParseError(
            f"the scene has {len(worlds)} skiros:World individuals ({', '.join(wm.ns.compact(w) for w in worlds)}); "
            "a scene has exactly one, the root of its spatial tree",
            parsed.path,
            parsed.subject_line_of(second) or parsed.line_of(second),
        )


def _scene_triples(wm: WorldModel, parsed: ParsedFile) -> Iterator[tuple[str, str, object]]:
    """Scene statements as (s, p, value), each checked against the ontology as it comes (what a
    predicate is — a type, a relation or a data property of some datatype — is looked up once);
    at the end, the scene's single ``skiros:World`` is checked."""
    onto, short = wm.ontology, wm.ns.compact
    header = parsed.ontology_iri
    named, literal = ox.NamedNode, ox.Literal
    kinds: dict[str, object] = {}  # predicate -> _TYPE, _RELATION or the data property's datatype (str)
    is_world: dict[str, bool] = {}  # class -> whether it is skiros:World or below
    typed, worlds = False, []

    def fail(message: str, iri: str) -> ParseError:
        return ParseError(message, parsed.path, parsed.line_of(iri))

    for t in parsed.triples:
        s_term, o_term = t.subject, t.object
        if type(s_term) is not named:
            raise ParseError("blank nodes are not supported in scenes: give every element an IRI", parsed.path)
        s = s_term.value
        if s == header:
            wm.header.append(ox.Triple(s_term, t.predicate, o_term))
            continue
        p = t.predicate.value
        kind = kinds.get(p)
        if kind is None:
            if p == ns.RDF_TYPE:
                kind = _TYPE
            else:
                info = onto.property(p)
                if info is None:
                    raise fail(f"unknown property {short(p)}{onto.suggest(p, 'property')} on {short(s)}", p)
                kind = _RELATION if info.kind == "object" else (info.datatype or "")
            kinds[p] = kind
        if kind is _TYPE:
            if type(o_term) is not named:
                raise fail(f"rdf:type of {short(s)} must be a class", s)
            cls = o_term.value
            if cls == ns.OWL_NAMED_INDIVIDUAL:
                continue
            if not onto.is_class(cls):
                raise fail(f"unknown class {short(cls)}{onto.suggest(cls)} for {short(s)}", cls)
            typed = True
            world = is_world.get(cls)
            if world is None:
                world = is_world[cls] = onto.is_subclass(cls, ns.WORLD)
            if world:
                worlds.append(s)
            yield s, p, cls
        elif kind is _RELATION:
            if type(o_term) is not named:
                raise fail(f"{short(p)} of {short(s)} must point to an element, not a literal", s)
            yield s, p, o_term.value
        else:
            if type(o_term) is not literal:
                raise fail(f"{short(p)} of {short(s)} must be a literal value, not {o_term}", s)
            try:
                value = literal_value(o_term, cast(str, kind) or None)
            except ValueError as exc:
                raise fail(f"{short(p)} of {short(s)}: {exc} (range {short(cast(str, kind))})", s) from None
            yield s, p, value
    _check_world(wm, parsed, typed, worlds)


_TYPE, _RELATION = object(), object()


@contextmanager
def collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector off for a bulk load: loading makes no reference cycles
    to collect, but every collection would walk the growing indexes again (a third of the time
    to load 10 000 elements). It is turned back on, if it was on, at the end."""
    was_on = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_on:
            gc.enable()


def skill_registrations(wm: WorldModel) -> set[str]:
    """The elements that register a skill (instances of ``skiros:Skill`` subclasses, which skill
    managers add with ``robot skiros:hasSkill element`` when they load their skills)."""
    return set(wm.instances_of(ns.SKIROS + "Skill"))


def scene_triples_for_saving(wm: WorldModel, *, skills: bool = False) -> list[ox.Triple]:
    """Header, then each element's statements (types first), in a stable order.

    Skill registrations (:func:`skill_registrations`) and the relations to them are left out
    unless ``skills``: they belong to the skill managers of a run, not to the scene — loading
    the saved scene with skill managers registers them afresh."""
    header = list(wm.header) or _default_header(wm)
    hidden = set() if skills else skill_registrations(wm)
    body = sorted(
        (t for t in wm.world_triples() if term_value(t.subject) not in hidden and term_value(t.object) not in hidden),
        key=lambda t: (term_value(t.subject), t.predicate.value != ns.RDF_TYPE, t.predicate.value, str(t.object)),
    )
    declared = [
        ox.Triple(ox.NamedNode(e), ox.NamedNode(ns.RDF_TYPE), ox.NamedNode(ns.OWL_NAMED_INDIVIDUAL))
        for e in sorted(wm.elements())
        if e not in hidden
    ]
    return header + declared + body


def _default_header(wm: WorldModel) -> list[ox.Triple]:
    subject = ox.NamedNode(wm.namespace.rstrip("#/") or DEFAULT_WORLD_NAMESPACE.rstrip("#"))
    triples = [ox.Triple(subject, ox.NamedNode(ns.RDF_TYPE), ox.NamedNode(ns.OWL_ONTOLOGY))]
    imported = {i for f in wm.ontology.files for i in f.imports}
    for iri in sorted(wm.ontology.sources):
        if iri not in imported:
            triples.append(ox.Triple(subject, ox.NamedNode(ns.OWL_IMPORTS), ox.NamedNode(iri)))
    return triples


def save_scene(wm: WorldModel, path: str | os.PathLike[str], *, skills: bool = False) -> None:
    """Write ``wm`` as a Turtle scene file, atomically (skill registrations only with ``skills``)."""
    triples = scene_triples_for_saving(wm, skills=skills)
    used = "\n".join(str(t) for t in triples)
    prefixes = {p: iri for p, iri in wm.ns.prefixes.items() if f"<{iri}" in used}
    write_atomically(path, serialize_turtle(triples, prefixes))


def _write_meta(wm: WorldModel) -> None:
    meta = ox.NamedNode(_META)
    triples = [ox.Triple(meta, ox.NamedNode(_META_NAMESPACE), ox.Literal(wm.namespace))]
    triples += [
        ox.Triple(meta, ox.NamedNode(_META_PREFIX), ox.Literal(f"{p}={iri}")) for p, iri in wm.ns.prefixes.items()
    ]
    wm._raw_store.replace_graph(HEADER_GRAPH, list(wm.header) + triples)  # a graph of its own: no sync


def open_persistent(
    path: str | os.PathLike[str], *, scene: str | None = None, ontologies: Iterable[str | os.PathLike[str]] = ()
) -> WorldModel:
    """A world model on an on-disk store: reopened as last committed, or created from ``scene``."""
    store = OxigraphStore(path)
    onto_triples = list(store.triples(ONTOLOGY_GRAPH))
    if not onto_triples:
        if scene is not None:
            return load_scene(scene, ontologies=ontologies, store=store)
        wm = WorldModel(Ontology.load(ontologies), store=store)
        _write_meta(wm)
        return wm
    header: list[ox.Triple] = []
    namespace, prefixes = DEFAULT_WORLD_NAMESPACE, {}
    for t in store.triples(HEADER_GRAPH):
        subject = term_value(t.subject)
        if subject == _META and t.predicate.value == _META_NAMESPACE:
            namespace = term_value(t.object)
        elif subject == _META and t.predicate.value == _META_PREFIX:
            prefix, _, iri = term_value(t.object).partition("=")
            prefixes[prefix] = iri
        else:
            header.append(t)
    ontology = Ontology.from_triples(onto_triples, prefixes)
    wm = _reopen(ontology, store, namespace, header)
    for prefix, iri in prefixes.items():
        wm.ns.bind(prefix, iri)
    return wm


def _reopen(ontology: Ontology, store: TripleStore, namespace: str, header: list[ox.Triple]) -> WorldModel:
    wm = WorldModel(ontology, store=store, namespace=namespace, create_root=False)
    wm.header = header
    index, objects = wm._index, wm._object_predicates
    for t in store.triples(WORLD_GRAPH):
        p, obj = t.predicate.value, t.object
        o = to_python(obj) if isinstance(obj, ox.Literal) and p != ns.RDF_TYPE and p not in objects else term_value(obj)
        index.add(term_value(t.subject), p, o)
    return wm


def scene_path(name: str) -> Path:
    """A scene shipped with skiros by file name (``kitting_lab.ttl``), or ``name`` as a path."""
    from skiros.world.ontology import core_ontology_dir

    candidate = core_ontology_dir() / "scenes" / name
    return candidate if not Path(name).exists() and candidate.exists() else Path(name)
