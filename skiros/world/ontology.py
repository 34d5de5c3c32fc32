"""The ontology: classes, properties and template individuals loaded from OWL files.

Only the parts of OWL a robot world model needs are interpreted, and they are
precomputed once at load: the named-class hierarchy (``rdfs:subClassOf``,
``owl:equivalentClass``), property kinds, domains, ranges, sub-properties, and the
characteristics functional / symmetric / transitive / inverse. Everything else in the
files is kept verbatim, so SPARQL and owlready2's reasoner still see it.
"""

from __future__ import annotations

import difflib
import os
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Literal

import pyoxigraph as ox

from skiros.world import namespaces as ns
from skiros.world.errors import ParseError
from skiros.world.namespaces import Namespaces
from skiros.world.rdf_io import ParsedFile, Value, read_rdf, to_python

PropertyKind = Literal["object", "data", "annotation"]

#: Predicates every world may use without declaring them.
BUILTIN_ANNOTATIONS = (ns.RDFS_LABEL, ns.RDFS_COMMENT, ns.RDFS + "seeAlso", ns.OWL + "versionInfo")
_SCHEMA_TYPES = {
    ns.OWL_CLASS,
    ns.RDFS + "Class",
    ns.OWL_OBJECT_PROPERTY,
    ns.OWL_DATATYPE_PROPERTY,
    ns.OWL_ANNOTATION_PROPERTY,
    ns.OWL_FUNCTIONAL_PROPERTY,
    ns.OWL_SYMMETRIC_PROPERTY,
    ns.OWL_TRANSITIVE_PROPERTY,
    ns.OWL + "InverseFunctionalProperty",
    ns.OWL + "AsymmetricProperty",
    ns.OWL + "ReflexiveProperty",
    ns.OWL + "IrreflexiveProperty",
    ns.RDF + "Property",
    ns.OWL_ONTOLOGY,
    ns.OWL + "Restriction",
    ns.OWL + "AllDisjointClasses",
    ns.RDFS + "Datatype",
}


def core_ontology_dir() -> Path:
    """The folder holding ``skiros.owl`` and the domain ontologies shipped with skiros."""
    return Path(str(resources.files("ontology")))


@dataclass(frozen=True)
class PropertyInfo:
    """What the ontology says about one property."""

    iri: str
    kind: PropertyKind
    domains: frozenset[str]
    ranges: frozenset[str]
    functional: bool
    symmetric: bool
    transitive: bool
    inverse: str | None
    superproperties: frozenset[str]
    label: str | None

    @property
    def datatype(self) -> str | None:
        """The single XSD range of a data property, if it declares one."""
        if self.kind == "object" or len(self.ranges) != 1:
            return None
        return next(iter(self.ranges))


@dataclass(frozen=True)
class ClassInfo:
    iri: str
    label: str | None
    comment: str | None


class OntologyCatalog:
    """Finds ontology files by their IRI in a list of folders (first match wins).

    An import ``http://x/kitting.owl`` is looked up as ``kitting.owl`` in each folder first;
    failing that, every ``.owl``/``.ttl``/``.rdf`` file of the folders is parsed once for its
    ``owl:Ontology`` IRI.
    """

    def __init__(self, directories: Sequence[str | os.PathLike[str]] = ()) -> None:
        self.directories = [Path(d) for d in directories]
        if core_ontology_dir() not in self.directories:
            self.directories.append(core_ontology_dir())
        self._by_iri: dict[str, Path] | None = None

    def add_directory(self, directory: str | os.PathLike[str]) -> None:
        path = Path(directory)
        if path not in self.directories:
            self.directories.insert(0, path)
            self._by_iri = None

    def resolve(self, iri: str, relative_to: str | None = None) -> Path | None:
        """The file that declares ontology ``iri``, or ``None``."""
        if iri.startswith("file:"):
            path = Path(iri[len("file://") :] if iri.startswith("file://") else iri[len("file:") :])
            return path if path.exists() else None
        name = iri.rstrip("/#").rsplit("/", 1)[-1]
        folders = ([Path(relative_to).parent] if relative_to else []) + self.directories
        for folder in folders:
            candidate = folder / name
            if name and candidate.is_file() and self._declares(candidate, iri):
                return candidate
        return self._index().get(iri)

    def known(self) -> dict[str, Path]:
        """Every ontology IRI the folders declare, with its file."""
        return dict(self._index())

    @staticmethod
    def _declares(path: Path, iri: str) -> bool:
        try:
            return read_rdf(path).ontology_iri == iri
        except ParseError:
            return False

    def _index(self) -> dict[str, Path]:
        if self._by_iri is None:
            self._by_iri = {}
            for folder in reversed(self.directories):
                if not folder.is_dir():
                    continue
                for path in sorted(folder.iterdir()):
                    if path.suffix.lower() in (".owl", ".ttl", ".rdf") and path.is_file():
                        try:
                            parsed = read_rdf(path)
                        except ParseError:
                            continue
                        if parsed.ontology_iri:
                            self._by_iri[parsed.ontology_iri] = path
        return self._by_iri


class Ontology:
    """Classes, properties and template individuals of a set of ontology files.

    Build it with :meth:`load` (files and their ``owl:imports``) or :meth:`from_triples`.
    Immutable after construction: a world model never changes its ontology.
    """

    def __init__(
        self, triples: Iterable[ox.Triple], prefixes: dict[str, str] | None = None, files: Sequence[ParsedFile] = ()
    ) -> None:
        self.triples: list[ox.Triple] = list(triples)
        self.prefixes: dict[str, str] = dict(prefixes or {})
        self.files: list[ParsedFile] = list(files)
        #: ontology IRI -> the file it was read from
        self.sources: dict[str, str] = {f.ontology_iri: f.path for f in self.files if f.ontology_iri}
        self._subject_files: dict[str, ParsedFile] | None = None
        self._build()

    # -- construction -----------------------------------------------------------------
    @classmethod
    def load(
        cls,
        paths: Iterable[str | os.PathLike[str]] = (),
        catalog: OntologyCatalog | None = None,
        include_core: bool = True,
    ) -> Ontology:
        """Load ontology files and, transitively, everything they import.

        ``skiros.owl`` is always included unless ``include_core`` is false.
        """
        catalog = catalog or OntologyCatalog()
        files = [ParsedFileRef(str(p), None) for p in paths]
        if include_core:
            files.insert(0, ParsedFileRef(str(core_ontology_dir() / "skiros.owl"), ns.SKIROS_ONTOLOGY))
        return cls.from_files(load_with_imports(files, catalog))

    @classmethod
    def from_files(cls, files: Sequence[ParsedFile]) -> Ontology:
        """An ontology of already parsed files (imports must be among them)."""
        triples: list[ox.Triple] = []
        prefixes: dict[str, str] = {}
        for f in files:
            triples.extend(f.triples)  # type: ignore[arg-type]  # quads of the default graph, read as triples
            for prefix, namespace in f.prefixes.items():
                if prefix:
                    prefixes.setdefault(prefix, namespace)
        return cls(triples, prefixes, files)

    @classmethod
    def from_triples(cls, triples: Iterable[ox.Triple], prefixes: dict[str, str] | None = None) -> Ontology:
        return cls(triples, prefixes)

    def _build(self) -> None:
        types: dict[str, set[str]] = defaultdict(set)
        subclass: dict[str, set[str]] = defaultdict(set)
        subprop: dict[str, set[str]] = defaultdict(set)
        domains: dict[str, set[str]] = defaultdict(set)
        ranges: dict[str, set[str]] = defaultdict(set)
        inverse: dict[str, str] = {}
        labels: dict[str, str] = {}
        comments: dict[str, str] = {}
        for t in self.triples:
            if not isinstance(t.subject, ox.NamedNode):
                continue
            s, p, o = t.subject.value, t.predicate.value, t.object
            if p == ns.RDF_TYPE and isinstance(o, ox.NamedNode):
                types[s].add(o.value)
            elif p == ns.RDFS_SUBCLASS_OF and isinstance(o, ox.NamedNode):
                subclass[s].add(o.value)
            elif p == ns.OWL_EQUIVALENT_CLASS and isinstance(o, ox.NamedNode):
                subclass[s].add(o.value)
                subclass[o.value].add(s)
            elif p == ns.RDFS_SUBPROPERTY_OF and isinstance(o, ox.NamedNode):
                subprop[s].add(o.value)
            elif p == ns.RDFS_DOMAIN and isinstance(o, ox.NamedNode):
                domains[s].add(o.value)
            elif p == ns.RDFS_RANGE and isinstance(o, ox.NamedNode):
                ranges[s].add(o.value)
            elif p == ns.OWL_INVERSE_OF and isinstance(o, ox.NamedNode):
                inverse[s] = o.value
                inverse.setdefault(o.value, s)
            elif p == ns.RDFS_LABEL and isinstance(o, ox.Literal):
                labels.setdefault(s, o.value)
            elif p == ns.RDFS_COMMENT and isinstance(o, ox.Literal):
                comments.setdefault(s, o.value)

        class_iris = {s for s, ts in types.items() if ns.OWL_CLASS in ts or ns.RDFS + "Class" in ts}
        class_iris |= set(subclass) | {c for cs in subclass.values() for c in cs}
        class_iris.add(ns.OWL_THING)
        self.classes: dict[str, ClassInfo] = {c: ClassInfo(c, labels.get(c), comments.get(c)) for c in class_iris}
        self._superclasses = _closure(class_iris, subclass, top=ns.OWL_THING)
        subs: dict[str, set[str]] = defaultdict(set)
        for c, supers in self._superclasses.items():
            for sup in supers:
                subs[sup].add(c)
        # sorted tuples: results built from them come out in the same order in every run
        self._subclasses = {c: tuple(sorted(subs[c])) for c in class_iris}

        kinds: dict[str, PropertyKind] = {}
        for s, ts in types.items():
            if ns.OWL_OBJECT_PROPERTY in ts:
                kinds[s] = "object"
            elif ns.OWL_DATATYPE_PROPERTY in ts:
                kinds[s] = "data"
            elif ns.OWL_ANNOTATION_PROPERTY in ts:
                kinds[s] = "annotation"
        for p in BUILTIN_ANNOTATIONS:
            kinds.setdefault(p, "annotation")
        prop_iris = set(kinds)
        super_props = _closure(prop_iris, subprop, top=None)
        self.properties: dict[str, PropertyInfo] = {}
        for p, kind in kinds.items():
            ts = types.get(p, set())
            # a sub-property inherits the domains and ranges of its super-properties
            self.properties[p] = PropertyInfo(
                iri=p,
                kind=kind,
                domains=frozenset(d for sup in super_props[p] for d in domains.get(sup, ())),
                ranges=frozenset(r for sup in super_props[p] for r in ranges.get(sup, ())),
                functional=ns.OWL_FUNCTIONAL_PROPERTY in ts,
                symmetric=ns.OWL_SYMMETRIC_PROPERTY in ts,
                transitive=ns.OWL_TRANSITIVE_PROPERTY in ts,
                inverse=inverse.get(p),
                superproperties=super_props[p],
                label=labels.get(p),
            )
        subp: dict[str, set[str]] = defaultdict(set)
        for p, supers in super_props.items():
            for sup in supers:
                subp[sup].add(p)
        self._subproperties = {p: frozenset(subp[p]) for p in prop_iris}
        self.tree_predicates: frozenset[str] = self._subproperties.get(ns.FRAME_PARENT_OF, frozenset())

        # Template individuals: named subjects typed with a class that is not schema vocabulary.
        self.individual_types: dict[str, tuple[str, ...]] = {}
        for s, ts in types.items():
            classes = tuple(sorted(t for t in ts if t in self.classes and t not in _SCHEMA_TYPES and t != ns.OWL_THING))
            if classes and not (ts & _SCHEMA_TYPES):
                self.individual_types[s] = classes
        # every named subject's statements (types excluded), for templates and skill descriptions
        self._statements: dict[str, list[tuple[str, Value, bool]]] = defaultdict(list)
        for t in self.triples:
            if isinstance(t.subject, ox.NamedNode) and t.predicate.value != ns.RDF_TYPE:
                if isinstance(t.object, ox.NamedNode):
                    self._statements[t.subject.value].append((t.predicate.value, t.object.value, True))
                elif isinstance(t.object, ox.Literal):
                    self._statements[t.subject.value].append((t.predicate.value, to_python(t.object), False))
        self._individual_triples = {i: self._statements.get(i, []) for i in self.individual_types}
        self.asserted_types: dict[str, frozenset[str]] = {s: frozenset(ts) for s, ts in types.items()}

    # -- classes ----------------------------------------------------------------------
    def is_class(self, iri: str) -> bool:
        return iri in self.classes

    def superclasses(self, iri: str) -> frozenset[str]:
        """All superclasses of a class, itself and owl:Thing included."""
        return self._superclasses.get(iri, frozenset((iri, ns.OWL_THING)))

    def subclasses(self, iri: str) -> tuple[str, ...]:
        """All subclasses of a class, itself included, in a stable order."""
        return self._subclasses.get(iri, (iri,))

    def is_subclass(self, sub: str, sup: str) -> bool:
        return sup in self.superclasses(sub)

    def most_specific(self, classes: Iterable[str]) -> list[str]:
        """The classes of ``classes`` that no other one of them specializes."""
        cs = [c for c in classes if c != ns.OWL_NAMED_INDIVIDUAL]
        return [c for c in cs if not any(o != c and c in self.superclasses(o) for o in cs)]

    # -- properties -------------------------------------------------------------------
    def property(self, iri: str) -> PropertyInfo | None:
        return self.properties.get(iri)

    def subproperties(self, iri: str) -> frozenset[str]:
        """All sub-properties of a property, itself included."""
        return self._subproperties.get(iri, frozenset((iri,)))

    # -- individuals ------------------------------------------------------------------
    def is_individual(self, iri: str) -> bool:
        return iri in self.individual_types

    def individual_statements(self, iri: str) -> list[tuple[str, Value, bool]]:
        """(predicate, object, object-is-IRI) of a template individual, types excluded."""
        return list(self._individual_triples.get(iri, ()))

    def statements(self, iri: str) -> list[tuple[str, Value, bool]]:
        """(predicate, object, object-is-IRI) of any named subject (a class, property or
        individual), types excluded: how classes carry annotations such as skill parameters."""
        return list(self._statements.get(iri, ()))

    def template_children(self, iri: str) -> list[tuple[str, str]]:
        """(edge predicate, child) of a template individual's spatial-tree children."""
        return [
            (p, o)
            for p, o, is_iri in self._individual_triples.get(iri, ())
            if is_iri and isinstance(o, str) and p in self.tree_predicates
        ]

    # -- help for error messages ------------------------------------------------------
    def locate(self, iri: str) -> tuple[str | None, int | None]:
        """(file, line) where ``iri`` is first described as a subject, as well as it can be found."""
        if self._subject_files is None:
            self._subject_files = {}
            for f in reversed(self.files):  # the first file that describes a subject wins
                for t in f.triples:
                    if isinstance(t.subject, ox.NamedNode):
                        self._subject_files[t.subject.value] = f
        found = self._subject_files.get(iri)
        if found is None:
            return None, None
        return found.path, found.subject_line_of(iri) or found.line_of(iri)

    def suggest(self, iri: str, kind: str = "class") -> str:
        """' (did you mean X?)' for the closest known class or property name, or ''."""
        pool = self.classes if kind == "class" else self.properties
        local = iri.rsplit("#", 1)[-1].rsplit("/", 1)[-1]
        by_local = {c.rsplit("#", 1)[-1].rsplit("/", 1)[-1]: c for c in pool}
        match = difflib.get_close_matches(local, by_local, n=1, cutoff=0.75)
        return f" (did you mean {Namespaces(self.prefixes).compact(by_local[match[0]])}?)" if match else ""


@dataclass
class ParsedFileRef:
    path: str
    iri: str | None


def load_with_imports(files: Sequence[ParsedFileRef], catalog: OntologyCatalog) -> list[ParsedFile]:
    """Parse ``files`` and everything they import (each ontology once, imports before importers)."""
    done: dict[str, ParsedFile] = {}
    seen_iris: set[str] = set()
    order: list[ParsedFile] = []

    def visit(path: str, importer: ParsedFile | None, import_iri: str | None) -> None:
        key = str(Path(path).resolve())
        if key in done:
            return
        parsed = read_rdf(path)
        done[key] = parsed
        if parsed.ontology_iri:
            if parsed.ontology_iri in seen_iris:
                return
            seen_iris.add(parsed.ontology_iri)
        for iri in parsed.imports:
            if iri in seen_iris:
                continue
            target = catalog.resolve(iri, relative_to=parsed.path)
            if target is None:
                known = ", ".join(sorted(catalog.known())) or "none"
                raise ParseError(
                    f"imports <{iri}>, which no ontology in {[str(d) for d in catalog.directories]} declares "
                    f"(known: {known})",
                    parsed.path,
                    parsed.line_of(iri),
                )
            visit(str(target), parsed, iri)
        order.append(parsed)

    for ref in files:
        visit(ref.path, None, ref.iri)
    return order


def _closure(nodes: set[str], parents: dict[str, set[str]], top: str | None) -> dict[str, frozenset[str]]:
    """Reflexive-transitive closure of ``parents`` for every node (cycles tolerated)."""
    result: dict[str, frozenset[str]] = {}
    for node in nodes:
        seen = {node}
        stack = [node]
        while stack:
            for parent in parents.get(stack.pop(), ()):
                if parent not in seen:
                    seen.add(parent)
                    stack.append(parent)
        if top is not None:
            seen.add(top)
        result[node] = frozenset(seen)
    return result
