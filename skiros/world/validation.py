"""Structural checks of ontology and scene files, as ``skiros validate`` runs them.

A scene is validated by loading it (every statement and invariant is checked there).
An ontology is checked for names it uses but never declares, and each of its template
individuals is instantiated into a scratch world, which runs the world's sanity checks
on it. Problems come back with file and line.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import pyoxigraph as ox

from skiros.world import namespaces as ns
from skiros.world.errors import ParseError, SanityCheckError, WorldModelError
from skiros.world.ontology import Ontology, OntologyCatalog
from skiros.world.rdf_io import ParsedFile, read_rdf, term_value
from skiros.world.scene_io import load_scene, scene_triples_for_saving
from skiros.world.world_model import WorldModel

_CLASS_POSITIONS = {ns.RDFS_SUBCLASS_OF, ns.RDFS_DOMAIN, ns.OWL + "disjointWith", ns.OWL_EQUIVALENT_CLASS}
_DECLARATIONS = {
    ns.OWL_CLASS,
    ns.RDFS + "Class",
    ns.OWL_OBJECT_PROPERTY,
    ns.OWL_DATATYPE_PROPERTY,
    ns.OWL_ANNOTATION_PROPERTY,
}


@dataclass
class ValidationReport:
    path: str
    kind: str  # "ontology" or "scene"
    summary: str
    triples: list[ox.Triple]


def is_ontology_file(parsed: ParsedFile) -> bool:
    """True if the file declares classes or properties (an ontology), False for a scene."""
    return any(t.predicate.value == ns.RDF_TYPE and term_value(t.object) in _DECLARATIONS for t in parsed.triples)


def validate_file(path: str | os.PathLike[str], catalog: OntologyCatalog | None = None) -> ValidationReport:
    """Check an ontology or scene file; raise :class:`~skiros.world.errors.ParseError` (with file and line) on the first problem."""
    path = str(path)
    parsed = read_rdf(path)
    catalog = catalog or OntologyCatalog()
    catalog.add_directory(Path(path).parent)
    if not is_ontology_file(parsed):
        wm = load_scene(path, catalog=catalog)
        depth = max((len(wm.ancestors(e)) for e in wm.elements()), default=0)
        summary = f"scene: {len(wm)} elements, {len(wm.scenes())} scenes, tree depth {depth}"
        return ValidationReport(path, "scene", summary, wm.ontology.triples + scene_triples_for_saving(wm))
    onto = Ontology.load([path], catalog)
    _check_declared(onto, parsed)
    count = _check_templates(onto, parsed)
    summary = f"ontology: {len(onto.classes)} classes, {len(onto.properties)} properties, {count} template individuals"
    return ValidationReport(path, "ontology", summary, onto.triples)


def _check_declared(onto: Ontology, parsed: ParsedFile) -> None:
    for t in parsed.triples:
        p, o = t.predicate.value, t.object
        if not isinstance(o, ox.NamedNode):
            continue
        subject_info = onto.property(term_value(t.subject))
        names_class = p in _CLASS_POSITIONS or (p == ns.RDFS_RANGE and subject_info and subject_info.kind == "object")
        if names_class and not onto.is_class(o.value):
            raise ParseError(
                f"{p.rsplit('#', 1)[-1]} names {o.value}, which is not a declared class{onto.suggest(o.value)}",
                parsed.path,
                parsed.line_of(o.value),
            )
        if p == ns.RDFS_SUBPROPERTY_OF and onto.property(o.value) is None:
            raise ParseError(
                f"subPropertyOf names {o.value}, which is not a declared property", parsed.path, parsed.line_of(o.value)
            )


def _check_templates(onto: Ontology, parsed: ParsedFile) -> int:
    mine = {t.subject.value for t in parsed.triples if isinstance(t.subject, ox.NamedNode)}
    individuals = [i for i in onto.individual_types if i in mine]
    children = {c for i in individuals for _, c in onto.template_children(i)}
    for i in individuals:
        for p, _o, _ in onto.individual_statements(i):
            if onto.property(p) is None:
                raise ParseError(
                    f"unknown property {p}{onto.suggest(p, 'property')} on {i}", parsed.path, parsed.line_of(p)
                )
    scratch = WorldModel(onto)
    for i in individuals:
        if i in children:
            continue
        try:
            with scratch.transaction() as tx:
                if onto.is_subclass(onto.individual_types[i][0], ns.SPATIAL_THING):
                    tx.instantiate(i)
                else:
                    tx.add_element(onto.individual_types[i][0])
        except SanityCheckError as exc:
            raise ParseError(f"template {i}: [{exc.check}] {exc.reason}", parsed.path, parsed.line_of(i)) from None
        except WorldModelError as exc:
            raise ParseError(f"template {i}: {exc}", parsed.path, parsed.line_of(i)) from None
    return len(individuals)
