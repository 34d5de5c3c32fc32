"""The asks a world-model server answers: the frequent queries and SPARQL SELECT / ASK.

Each ask reads the fields of its request payload and returns the fields of its reply; names
may be prefixed (``kit:pallet``, ``:robot``) as in-process, results are full IRIs. These are
for programs that keep no replica (a monitor, a script, another language); a
:class:`~skiros.remote.replica.RemoteWorldModel` answers the same questions from its replica.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from typing import Any

from skiros.remote.errors import RequestError
from skiros.remote.payloads import fields
from skiros.world import namespaces as ns
from skiros.world.element import Element, Relation
from skiros.world.pose import Pose
from skiros.world.world_model import WorldModel

Ask = Callable[[WorldModel, Mapping[str, Any]], dict[str, Any]]

#: SPARQL SELECT rows beyond this are refused (add a LIMIT): a reply is one message
MAX_SPARQL_ROWS = 10_000


def pose_json(pose: Pose) -> list[float]:
    return [*pose.position, *pose.orientation]


def pose_from_json(values: list[float]) -> Pose:
    return Pose(tuple(values[:3]), tuple(values[3:]))  # type: ignore[arg-type]


def element_json(e: Element) -> dict[str, Any]:
    return {
        "id": e.id,
        "type": e.type,
        "types": list(e.types),
        "label": e.label,
        "properties": {p: list(v) for p, v in e.properties.items()},
        "relations": [list(r) for r in e.relations],
        "parent": e.parent,
        "parent_relation": e.parent_relation,
        "pose": None if e.pose is None else pose_json(e.pose),
    }


def element_from_json(d: Mapping[str, Any]) -> Element:
    return Element(
        id=d["id"],
        type=d["type"],
        types=tuple(d["types"]),
        label=d["label"],
        properties={p: tuple(v) for p, v in d["properties"].items()},
        relations=tuple(Relation(*r) for r in d["relations"]),
        parent=d["parent"],
        parent_relation=d["parent_relation"],
        pose=None if d["pose"] is None else pose_from_json(d["pose"]),
    )


def ask_element(wm: WorldModel, request: Mapping[str, Any]) -> dict[str, Any]:
    f = fields(request, "ask element", {"id": str})
    return {"element": element_json(wm.element(f["id"]))}


def ask_instances_of(wm: WorldModel, request: Mapping[str, Any]) -> dict[str, Any]:
    f = fields(request, "ask instances_of", {"class": str}, {"scene": str, "direct": bool})
    cls = wm.iri(f["class"])
    if not wm.ontology.is_class(cls):
        raise RequestError(f"ask instances_of: unknown class {wm.ns.compact(cls)}{wm.ontology.suggest(cls)}")
    return {"elements": wm.instances_of(cls, scene=f.get("scene"), direct=f.get("direct", False))}


def ask_relations_of(wm: WorldModel, request: Mapping[str, Any]) -> dict[str, Any]:
    f = fields(request, "ask relations_of", {"id": str}, {"predicate": str, "direction": str})
    direction = f.get("direction", "out")
    if direction not in ("out", "in", "both"):
        raise RequestError(f"ask relations_of: direction must be out, in or both, not '{direction}'")
    element = wm._require(f["id"])
    predicate = f.get("predicate")
    if predicate is not None and wm.ontology.property(wm.iri(predicate)) is None:
        raise RequestError(
            f"ask relations_of: unknown property {predicate}{wm.ontology.suggest(predicate, 'property')}"
        )
    return {"relations": [list(r) for r in wm.relations_of(element, predicate, direction=direction)]}


def ask_pose_of(wm: WorldModel, request: Mapping[str, Any]) -> dict[str, Any]:
    f = fields(request, "ask pose_of", {"id": str}, {"frame": str})
    return {"pose": pose_json(wm.pose_of(f["id"], f.get("frame")))}


def ask_children(wm: WorldModel, request: Mapping[str, Any]) -> dict[str, Any]:
    f = fields(request, "ask children", {"id": str}, {"recursive": bool})
    element = wm._require(f["id"])
    return {"children": wm.descendants(element) if f.get("recursive") else wm.children_of(element)}


def ask_hypotheses(wm: WorldModel, request: Mapping[str, Any]) -> dict[str, Any]:
    """Every hypothesis (optionally in one ``state``), or one ``hypothesis`` with its associations."""
    f = fields(request, "ask hypotheses", optional={"state": str, "hypothesis": str})
    hypotheses = wm.hypotheses
    if "hypothesis" not in f:
        return {"hypotheses": hypotheses.all(f.get("state"))}
    h = wm._require(f["hypothesis"])
    if not wm.is_a(h, ns.HYPOTHESIS):
        raise RequestError(f"ask hypotheses: {wm.ns.compact(h)} is a {wm.ns.compact(wm.type_of(h))}, not a hypothesis")
    return {
        "hypothesis": {
            "id": h,
            "state": wm.property(h, ns.HYPOTHESIS_STATE),
            "confidence": wm.property(h, ns.CONFIDENCE),
            "associations": [list(pair) for pair in hypotheses.associations(h)],
            "about": wm.related(h, ns.HYPOTHESIS_ABOUT),
            "detected": hypotheses.detected_under(h),
            "missing": hypotheses.missing_under(h),
            "alternatives": hypotheses.alternatives_of(h),
        }
    }


_PROLOGUE = re.compile(r"(?is)\A(?:\s+|#[^\n]*(?:\n|\Z)|PREFIX\s+[^\s:]*:\s*<[^>]*>|BASE\s*<[^>]*>)*")
_UPDATES = {"INSERT", "DELETE", "LOAD", "CLEAR", "DROP", "CREATE", "ADD", "MOVE", "COPY", "WITH"}


def query_form(query: str) -> str:
    """The first keyword after the prologue (prefixes, base, comments): SELECT, ASK, INSERT, …"""
    rest = query[_PROLOGUE.match(query).end() :]  # type: ignore[union-attr]
    word = re.match(r"[A-Za-z]+", rest)
    return word.group().upper() if word else ""


def ask_sparql(wm: WorldModel, request: Mapping[str, Any]) -> dict[str, Any]:
    """SPARQL SELECT (rows) or ASK (a boolean) over the committed world and its ontology; nothing else."""
    f = fields(request, "ask sparql", {"query": str})
    form = query_form(f["query"])
    if form in _UPDATES:
        raise RequestError("ask sparql: SPARQL updates are refused; change the world through a tell (…/wm/tell)")
    if form not in ("SELECT", "ASK"):
        raise RequestError(f"ask sparql: only SELECT and ASK queries are answered, not {form or 'this text'}")
    result = wm.sparql(f["query"])
    if isinstance(result, bool):
        return {"boolean": result}
    if len(result) > MAX_SPARQL_ROWS:
        raise RequestError(f"ask sparql: {len(result)} rows is more than {MAX_SPARQL_ROWS}; add a LIMIT")
    return {"rows": result}


ASKS: dict[str, Ask] = {
    "element": ask_element,
    "instances_of": ask_instances_of,
    "relations_of": ask_relations_of,
    "pose_of": ask_pose_of,
    "children": ask_children,
    "hypotheses": ask_hypotheses,
    "sparql": ask_sparql,
}
