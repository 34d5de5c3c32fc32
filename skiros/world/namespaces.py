"""IRIs of the vocabularies the world model uses, and CURIE expansion.

The world model keeps every identifier as a full IRI string. Users write compact
names (``skiros:Part``, ``kit:pallet``); :class:`Namespaces` turns them into IRIs and
back, with a cache so the hot query paths pay one dict lookup per call.
"""

from __future__ import annotations

from skiros.world.errors import UnknownNameError

RDF = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"
RDFS = "http://www.w3.org/2000/01/rdf-schema#"
OWL = "http://www.w3.org/2002/07/owl#"
XSD = "http://www.w3.org/2001/XMLSchema#"
SKIROS = "http://skiros.dev/ontology/skiros.owl#"
SKIROS_ONTOLOGY = "http://skiros.dev/ontology/skiros.owl"

RDF_TYPE = RDF + "type"
RDFS_LABEL = RDFS + "label"
RDFS_COMMENT = RDFS + "comment"
RDFS_SUBCLASS_OF = RDFS + "subClassOf"
RDFS_SUBPROPERTY_OF = RDFS + "subPropertyOf"
RDFS_DOMAIN = RDFS + "domain"
RDFS_RANGE = RDFS + "range"
OWL_CLASS = OWL + "Class"
OWL_THING = OWL + "Thing"
OWL_NAMED_INDIVIDUAL = OWL + "NamedIndividual"
OWL_ONTOLOGY = OWL + "Ontology"
OWL_IMPORTS = OWL + "imports"
OWL_OBJECT_PROPERTY = OWL + "ObjectProperty"
OWL_DATATYPE_PROPERTY = OWL + "DatatypeProperty"
OWL_ANNOTATION_PROPERTY = OWL + "AnnotationProperty"
OWL_FUNCTIONAL_PROPERTY = OWL + "FunctionalProperty"
OWL_SYMMETRIC_PROPERTY = OWL + "SymmetricProperty"
OWL_TRANSITIVE_PROPERTY = OWL + "TransitiveProperty"
OWL_INVERSE_OF = OWL + "inverseOf"
OWL_EQUIVALENT_CLASS = OWL + "equivalentClass"

XSD_DOUBLE = XSD + "double"
XSD_FLOAT = XSD + "float"
XSD_DECIMAL = XSD + "decimal"
XSD_INTEGER = XSD + "integer"
XSD_INT = XSD + "int"
XSD_BOOLEAN = XSD + "boolean"
XSD_STRING = XSD + "string"

# Core classes and properties the framework itself relies on.
SPATIAL_THING = SKIROS + "SpatialThing"
WORLD = SKIROS + "World"
SCENE = SKIROS + "Scene"
MEASUREMENT = SKIROS + "Measurement"
HYPOTHESIS = SKIROS + "Hypothesis"
ASSOCIATION = SKIROS + "Association"
FRAME_PARENT_OF = SKIROS + "frameParentOf"
CONTAIN = SKIROS + "contain"
HAS_A = SKIROS + "hasA"
FROM_TEMPLATE = SKIROS + "fromTemplate"
ASSOCIATED_MEASUREMENT = SKIROS + "associatedMeasurement"
ASSOCIATED_OBJECT = SKIROS + "associatedObject"
UNDER_HYPOTHESIS = SKIROS + "underHypothesis"
ALTERNATIVE_OF = SKIROS + "alternativeOf"
HYPOTHESIS_ABOUT = SKIROS + "hypothesisAbout"
MEASUREMENT_OF = SKIROS + "measurementOf"
HYPOTHESIS_STATE = SKIROS + "hypothesisState"
CONFIDENCE = SKIROS + "confidence"
QUALITATIVE_RELATION = SKIROS + "qualitativeRelation"
SIZE_X, SIZE_Y, SIZE_Z = SKIROS + "sizeX", SKIROS + "sizeY", SKIROS + "sizeZ"
POSE_PROPERTIES = tuple(
    SKIROS + name
    for name in (
        "positionX",
        "positionY",
        "positionZ",
        "orientationX",
        "orientationY",
        "orientationZ",
        "orientationW",
    )
)

DEFAULT_PREFIXES: dict[str, str] = {
    "rdf": RDF,
    "rdfs": RDFS,
    "owl": OWL,
    "xsd": XSD,
    "skiros": SKIROS,
}


def is_full_iri(name: str) -> bool:
    """True for an absolute IRI (``http://...``, ``urn:...``, ``file:...``), not a CURIE."""
    return "://" in name or name.startswith(("urn:", "file:"))


class Namespaces:
    """Prefix table with cached CURIE <-> IRI conversion.

    Each world model owns one, so two worlds with different prefixes live side by side.
    """

    def __init__(self, prefixes: dict[str, str] | None = None) -> None:
        self._prefixes: dict[str, str] = dict(DEFAULT_PREFIXES)
        if prefixes:
            self._prefixes.update(prefixes)
        self._expanded: dict[str, str] = {}
        self._compacted: dict[str, str] = {}

    @property
    def prefixes(self) -> dict[str, str]:
        """A copy of the prefix table (prefix -> namespace IRI)."""
        return dict(self._prefixes)

    def bind(self, prefix: str, namespace: str) -> None:
        """Add or replace a prefix; the empty prefix is kept only if not yet bound."""
        if prefix == "" and "" in self._prefixes:
            return
        if self._prefixes.get(prefix) != namespace:
            self._prefixes[prefix] = namespace
            self._expanded.clear()
            self._compacted.clear()

    def expand(self, name: str) -> str:
        """Turn ``prefix:local`` (or an IRI, returned unchanged) into a full IRI.

        Raises :class:`~skiros.world.errors.UnknownNameError` (a ``KeyError``) naming the prefix when it is not bound.
        """
        cached = self._expanded.get(name)
        if cached is not None:
            return cached
        if name.startswith("<") and name.endswith(">"):
            iri = name[1:-1]
        elif is_full_iri(name):
            iri = name
        else:
            prefix, sep, local = name.partition(":")
            if not sep:
                raise UnknownNameError(f"'{name}' is neither an IRI nor a prefixed name (prefix:name)")
            try:
                iri = self._prefixes[prefix] + local
            except KeyError:
                known = ", ".join(sorted(p for p in self._prefixes if p)) or "none"
                raise UnknownNameError(f"unknown prefix '{prefix}:' in '{name}' (known: {known})") from None
        self._expanded[name] = iri
        return iri

    def compact(self, iri: str) -> str:
        """The shortest ``prefix:local`` form of an IRI, or the IRI itself if no prefix fits."""
        cached = self._compacted.get(iri)
        if cached is not None:
            return cached
        if len(self._compacted) > 100_000:  # bound the cache in long runs that mint many ids
            self._compacted.clear()
        self._compacted[iri] = result = self._compact(iri)
        return result

    def _compact(self, iri: str) -> str:
        best = ""
        best_prefix = None
        for prefix, namespace in self._prefixes.items():
            if iri.startswith(namespace) and len(namespace) > len(best):
                local = iri[len(namespace) :]
                if local and all(c.isalnum() or c in "_-." for c in local):
                    best, best_prefix = namespace, prefix
        if best_prefix is None:
            return iri
        return f"{best_prefix}:{iri[len(best) :]}"
