"""The world model as the monitor shows it: compacted statements that follow the change stream.

A :class:`WorldView` holds the world graph as ``subject → predicate → values`` with IRIs
compacted (``:pallet``, ``skiros:contain``), the same form the trace writes its changes in, so
one view follows a live world model (:meth:`WorldView.of_world`, then each committed
:class:`~skiros.world.ChangeSet`) and a replayed trace (its ``changes``) alike. A
:class:`Vocabulary` is what it needs of the ontology: which predicates make the spatial tree,
which relate elements, each class's superclasses, and the template individuals' shapes.

:meth:`WorldView.summary` is an element as the page's tree and 3D scene draw it (type, label,
parent, local pose, size, mesh, kind); :meth:`WorldView.detail` adds every property and
relation (incoming too); :meth:`WorldView.hypotheses` lists hypotheses with their alternatives
and associations.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from skiros.world import WorldModel
from skiros.world import namespaces as ns

Triple = tuple[str, str, Any]


@dataclass(frozen=True)
class Vocabulary:
    """What the view needs of the ontology, compacted."""

    tree_predicates: frozenset[str]
    object_predicates: frozenset[str]
    superclasses: dict[str, frozenset[str]] = field(default_factory=dict)
    class_labels: dict[str, str] = field(default_factory=dict)
    #: template individual → predicate → values (sizes, shape, mesh of parts made from it)
    templates: dict[str, dict[str, list[Any]]] = field(default_factory=dict)

    @classmethod
    def of_world(cls, wm: WorldModel) -> Vocabulary:
        c = wm.ns.compact
        onto = wm.ontology
        tree = {c(p) for p in onto.tree_predicates} | {c(ns.CONTAIN), c(ns.HAS_A)}
        objects = {c(p) for p, info in onto.properties.items() if info.kind == "object"}
        supers = {c(k): frozenset(c(s) for s in onto.superclasses(k)) for k in onto.classes}
        labels = {c(k): str(info.label) for k, info in onto.classes.items() if getattr(info, "label", None)}
        templates: dict[str, dict[str, list[Any]]] = {}
        for individual in onto.individual_types:
            values: dict[str, list[Any]] = {}
            for p, o, is_iri in onto.individual_statements(individual):
                values.setdefault(c(p), []).append(c(str(o)) if is_iri else _plain(o))
            templates[c(individual)] = values
        return cls(frozenset(tree), frozenset(objects | tree), supers, labels, templates)

    def is_a(self, types: Iterable[str], cls: str) -> bool:
        return any(cls in self.superclasses.get(t, (t,)) for t in types)

    def most_specific(self, types: list[str]) -> str | None:
        cs = [t for t in types if t != "owl:NamedIndividual"]
        best = [t for t in cs if not any(o != t and t in self.superclasses.get(o, ()) for o in cs)]
        return best[0] if best else (cs[0] if cs else None)


_POSE = ("skiros:positionX", "skiros:positionY", "skiros:positionZ")
_QUAT = ("skiros:orientationX", "skiros:orientationY", "skiros:orientationZ", "skiros:orientationW")
_SIZE = ("skiros:sizeX", "skiros:sizeY", "skiros:sizeZ")
_KINDS = (  # the first class that applies names the kind the page draws
    ("skiros:Camera", "camera"),
    ("skiros:RGBDCamera", "camera"),
    ("skiros:Hypothesis", "hypothesis"),
    ("skiros:Association", "association"),
    ("skiros:Measurement", "measurement"),
    ("skiros:Robot", "robot"),
    ("skiros:Arm", "arm"),
    ("skiros:Gripper", "gripper"),
    ("skiros:Part", "part"),
    ("skiros:Scene", "scene"),
    ("skiros:World", "world"),
)


def _key(triple: Iterable[Any]) -> Triple:
    s, p, o = triple
    return str(s), str(p), o if not isinstance(o, list) else tuple(o)


def _plain(value: Any) -> Any:
    return value if value is None or isinstance(value, (bool, int, float, str)) else str(value)


class WorldView:
    """The world graph, compacted; :meth:`apply` returns which elements a change touched."""

    def __init__(self, vocabulary: Vocabulary, triples: Iterable[Triple] = ()) -> None:
        self.vocabulary = vocabulary
        self.statements: dict[str, dict[str, list[Any]]] = {}
        self.parent: dict[str, tuple[str, str]] = {}
        self.revision = 0
        self.apply(list(triples), [])

    @classmethod
    def of_world(cls, wm: WorldModel) -> WorldView:
        """The view of ``wm`` as it is now (through its public ask interface)."""
        c = wm.ns.compact
        triples: list[Triple] = []
        for e in wm.elements():
            el = wm.element(e)
            s = c(e)
            triples.extend((s, "rdf:type", c(t)) for t in el.types)
            for p, values in el.properties.items():
                triples.extend((s, c(p), _plain(v)) for v in values)
            triples.extend((s, c(r.predicate), c(r.object)) for r in el.relations)
        view = cls(Vocabulary.of_world(wm), triples)
        view.revision = wm.revision
        return view

    def copy(self) -> WorldView:
        other = WorldView(self.vocabulary)
        other.statements = copy.deepcopy(self.statements)
        other.parent = dict(self.parent)
        other.revision = self.revision
        return other

    # -- changes ----------------------------------------------------------------------
    def apply(self, added: Iterable[Iterable[Any]], removed: Iterable[Iterable[Any]]) -> set[str]:
        """Apply compacted triples; the subjects (and children of tree edges) touched.

        A triple listed more often as added than removed is present afterwards, the other way
        round absent, as often in both left as it is: the net effect of a skill run's changes,
        whose lists keep each list's order but not how the commits interleaved."""
        count: dict[Triple, int] = {}
        for t in added:
            key = _key(t)
            count[key] = count.get(key, 0) + 1
        for t in removed:
            key = _key(t)
            count[key] = count.get(key, 0) - 1
        touched: set[str] = set()
        tree = self.vocabulary.tree_predicates
        for (s, p, o), n in count.items():
            if n < 0:
                values = self.statements.get(s, {}).get(p)
                if values is not None and o in values:
                    values.remove(o)
                    if not values:
                        del self.statements[s][p]
                    if not self.statements[s]:
                        del self.statements[s]
                if p in tree and self.parent.get(o) == (s, p):
                    del self.parent[o]
                    touched.add(o)
                touched.add(s)
        for (s, p, o), n in count.items():
            if n > 0:
                values = self.statements.setdefault(s, {}).setdefault(p, [])
                if o not in values:
                    values.append(o)
                if p in tree and isinstance(o, str):
                    self.parent[o] = (s, p)
                    touched.add(o)
                touched.add(s)
        self.revision += 1
        return touched

    def exists(self, element: str) -> bool:
        return bool(self.statements.get(element, {}).get("rdf:type"))

    def elements(self) -> list[str]:
        return [s for s, props in self.statements.items() if props.get("rdf:type")]

    # -- reading ----------------------------------------------------------------------
    def _value(self, element: str, predicate: str) -> Any:
        values = self.statements.get(element, {}).get(predicate)
        if values:
            return values[0]
        template = self.statements.get(element, {}).get("skiros:fromTemplate")
        if template:
            found = self.vocabulary.templates.get(str(template[0]), {}).get(predicate)
            return found[0] if found else None
        return None

    def summary(self, element: str) -> dict[str, Any] | None:
        """What the tree and the 3D scene need of one element (None if it is gone)."""
        props = self.statements.get(element)
        if not props or not props.get("rdf:type"):
            return None
        types = [str(t) for t in props["rdf:type"]]
        voc = self.vocabulary
        kind = next((k for cls, k in _KINDS if voc.is_a(types, cls)), "element")
        position = [self._value(element, p) for p in _POSE]
        quaternion = [self._value(element, p) for p in _QUAT]
        pose = None
        if all(isinstance(v, (int, float)) for v in position):
            q = quaternion if all(isinstance(v, (int, float)) for v in quaternion) else [0.0, 0.0, 0.0, 1.0]
            pose = [float(v) for v in (*position, *q)]
        size = [self._value(element, p) for p in _SIZE]
        parent = self.parent.get(element)
        label = self._value(element, "rdfs:label")
        record: dict[str, Any] = {
            "id": element,
            "label": label if isinstance(label, str) else None,
            "type": voc.most_specific(types),
            "kind": kind,
            "parent": parent[0] if parent else None,
            "relation": parent[1] if parent else None,
            "pose": pose,
            "size": [float(v) for v in size] if all(isinstance(v, (int, float)) for v in size) else None,
        }
        mesh = self._value(element, "skiros:meshUri")
        if mesh:
            record["mesh"] = str(mesh)
        shape = self._value(element, "skiros:shapeType")
        if shape:
            record["shape"] = str(shape)
        confidence = self._value(element, "skiros:confidence")
        if isinstance(confidence, (int, float)):
            record["confidence"] = float(confidence)
        return record

    def summaries(self) -> list[dict[str, Any]]:
        return [s for s in (self.summary(e) for e in self.elements()) if s is not None]

    def detail(self, element: str) -> dict[str, Any] | None:
        """An element with every property and relation, incoming ones and its class chain."""
        summary = self.summary(element)
        if summary is None:
            return None
        objects = self.vocabulary.object_predicates
        props = self.statements[element]
        properties = {p: list(v) for p, v in props.items() if p not in objects and p != "rdf:type"}
        relations = [[p, o] for p, values in props.items() if p in objects for o in values]
        incoming = [
            [s, p]
            for s, sp in self.statements.items()
            for p, values in sp.items()
            if p in objects and element in values
        ]
        types = [str(t) for t in props.get("rdf:type", [])]
        return {
            **summary,
            "types": types,
            "class_label": self.vocabulary.class_labels.get(summary["type"] or ""),
            "properties": properties,
            "relations": relations,
            "incoming": incoming,
            "template": self._value(element, "skiros:fromTemplate"),
        }

    def hypotheses(self) -> list[dict[str, Any]]:
        """Every hypothesis: state, confidence, the objects it is about, its alternatives and its
        (measurement, object) associations."""
        voc = self.vocabulary
        by_hypothesis: dict[str, list[list[str]]] = {}
        for s, props in self.statements.items():
            under = props.get("skiros:underHypothesis")
            if under and voc.is_a([str(t) for t in props.get("rdf:type", [])], "skiros:Association"):
                m = props.get("skiros:associatedMeasurement", [None])[0]
                o = props.get("skiros:associatedObject", [None])[0]
                for h in under:
                    by_hypothesis.setdefault(str(h), []).append([s, m, o])
        found = []
        for s, props in self.statements.items():
            if not voc.is_a([str(t) for t in props.get("rdf:type", [])], "skiros:Hypothesis"):
                continue
            found.append(
                {
                    "id": s,
                    "label": (props.get("rdfs:label") or [None])[0],
                    "state": (props.get("skiros:hypothesisState") or [None])[0],
                    "confidence": (props.get("skiros:confidence") or [None])[0],
                    "about": list(props.get("skiros:hypothesisAbout", [])),
                    "alternatives": list(props.get("skiros:alternativeOf", [])),
                    "associations": by_hypothesis.get(s, []),
                }
            )
        return found
