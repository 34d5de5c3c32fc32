"""The file interface (seed 003 §IV-2): prior knowledge in, the state out, as YAML.

The YAML state is the spatial tree written as it nests, one mapping per node::

    format: skiros-state/1
    namespace: http://skiros.dev/worlds/arches#
    prefixes: {aimm: http://skiros.dev/ontology/aimm.owl#, ...}
    tree:
      id: ":world"
      type: skiros:World
      children:
      - id: ":lander_site"
        type: skiros:Scene
        relation: skiros:contain          # the tree edge from the parent (default contain)
        pose: {position: [x, y, z], orientation: [x, y, z, w]}
        properties: {skiros:mass: 12.0}   # a list when a property has several values
        relations: {skiros:at: [":nav_1"]}
        children: [...]
    others: [...]                          # elements outside the tree (orders, hypotheses)

Names are written compact (prefixed) and read back through the same prefixes, values keep their
YAML type (float, int, bool, string), so load → dump → load gives the same statements: a loss-
free round trip. Turtle stays the format of scene files (:meth:`~skiros.world.WorldModel.save`);
YAML is the one a person reads and writes by hand.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from skiros.world import namespaces as ns
from skiros.world.errors import ParseError
from skiros.world.interfaces.calls import Interface
from skiros.world.interfaces.generic import pose_from_json, pose_json
from skiros.world.pose import IDENTITY

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel

FORMAT = "skiros-state/1"
_POSE = set(ns.POSE_PROPERTIES)


def dump_state(wm: WorldModel, root: str | None = None) -> dict[str, Any]:
    """The state (the subtree of ``root``, default the whole world) as the YAML document's data."""
    short = wm.ns.compact
    top = wm.iri(root) if root else wm.root
    if top is None:
        raise ParseError("the world has no skiros:World root to dump")
    in_tree: set[str] = set()

    def node(e: str, with_edge: bool) -> dict[str, Any]:
        in_tree.add(e)
        element = wm.element(e)
        data: dict[str, Any] = {"id": short(e)}
        types = sorted(short(t) for t in element.types)
        data["type"] = types[0] if len(types) == 1 else types
        if with_edge and element.parent_relation is not None and element.parent_relation != ns.CONTAIN:
            data["relation"] = short(element.parent_relation)
        if element.pose is not None and element.pose != IDENTITY:
            data["pose"] = pose_json(element.pose)
        properties = {
            short(p): (list(v) if len(v) != 1 else v[0])
            for p, v in sorted(element.properties.items())
            if p not in _POSE
        }
        if properties:
            data["properties"] = properties
        relations: dict[str, list[str]] = {}
        for r in element.relations:
            if r.predicate not in wm.ontology.tree_predicates:
                relations.setdefault(short(r.predicate), []).append(short(r.object))
        if relations:
            data["relations"] = {p: sorted(os) for p, os in sorted(relations.items())}
        kids = sorted(wm.children_of(e))
        if kids:
            data["children"] = [node(k, True) for k in kids]
        return data

    document: dict[str, Any] = {
        "format": FORMAT,
        "namespace": wm.namespace,
        "prefixes": {p: n for p, n in sorted(wm.ns.prefixes.items()) if p},
        "tree": node(top, root is not None),
    }
    if root is None:
        others = [e for e in sorted(wm.elements()) if e not in in_tree]
        if others:
            document["others"] = [node(e, False) for e in others]
    else:
        parent = wm.parent_of(top)
        document["parent"] = None if parent is None else short(parent)
    return document


def dump_yaml(wm: WorldModel, root: str | None = None) -> str:
    return yaml.safe_dump(dump_state(wm, root), sort_keys=False, allow_unicode=True, width=120)


def load_state(
    wm: WorldModel, document: Mapping[str, Any], *, parent: str | None = None, where: str = "state"
) -> list[str]:
    """Tell a state (or a part of one, under ``parent``) in one transaction; the ids added.

    A whole world (its tree's root is a ``skiros:World``) fills an empty world model: the
    existing root is replaced. A subtree goes under ``parent`` (default: the one the document
    names). Anything wrong is a :class:`~skiros.world.errors.ParseError` saying where, and
    nothing is told.
    """
    if not isinstance(document, Mapping) or document.get("format") != FORMAT:
        raise ParseError(f"not a skiros state (needs 'format: {FORMAT}')", where)
    for prefix, namespace in dict(document.get("prefixes") or {}).items():
        if prefix and prefix not in wm.ns.prefixes:
            wm.ns.bind(str(prefix), str(namespace))
    names = _Names(wm, document, where)
    tree = document.get("tree")
    if not isinstance(tree, Mapping):
        raise ParseError("'tree' must be a mapping (the root node)", where)
    added: list[str] = []
    with wm.transaction() as tx:
        root_types = _types(tree, names, f"{where}: tree")
        whole = ns.WORLD in root_types
        if whole:
            old = wm.root
            if old is not None:
                if len(wm) > 1:
                    raise ParseError("a whole world loads into an empty world model only", where)
                tx.remove_element(old)
            under = None
        else:
            under = names.iri(parent or document.get("parent"), f"{where}: parent")
            if under is None:
                raise ParseError("a subtree needs a parent (the document's 'parent' or parent=)", where)
        for item, parent_iri, path in _walk(tree, under, "tree"):
            added.append(_tell_node(tx, item, parent_iri, names, f"{where}: {path}"))
        for i, item in enumerate(document.get("others") or ()):
            added.append(_tell_node(tx, item, None, names, f"{where}: others[{i}]"))
    return added


def load_yaml(wm: WorldModel, text: str, *, parent: str | None = None, where: str = "state") -> list[str]:
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise ParseError(f"not YAML: {getattr(exc, 'problem', exc)}", where, mark.line + 1 if mark else None) from None
    return load_state(wm, document, parent=parent, where=where)


class _Names:
    def __init__(self, wm: WorldModel, document: Mapping[str, Any], where: str) -> None:
        self.wm, self.where = wm, where
        self.namespace = str(document.get("namespace") or wm.namespace)

    def need(self, name: object, what: str) -> str:
        iri = self.iri(name, what)
        if iri is None:
            raise ParseError(f"{what}: a name is missing", self.where)
        return iri

    def iri(self, name: object, what: str) -> str | None:
        if name is None:
            return None
        if not isinstance(name, str) or not name:
            raise ParseError(f"{what}: a name must be a string, not {name!r}", self.where)
        if name.startswith(":"):
            return self.namespace + name[1:]
        try:
            return self.wm.iri(name)
        except KeyError as exc:
            raise ParseError(f"{what}: {exc}", self.where) from None


def _types(item: Mapping[str, Any], names: _Names, what: str) -> list[str]:
    raw = item.get("type")
    listed = raw if isinstance(raw, list) else [raw]
    if not listed or raw is None:
        raise ParseError(f"{what}: a node needs a 'type'", names.where)
    return [names.iri(t, f"{what}.type") or "" for t in listed]


def _walk(item: Any, parent: str | None, path: str) -> Iterator[tuple[Mapping[str, Any], str | None, str]]:
    """Each node with its parent's IRI, parents before children."""
    if not isinstance(item, Mapping):
        raise ParseError(f"{path}: a node must be a mapping, not {type(item).__name__}")
    yield item, parent, path
    own = item.get("id")
    children = item.get("children") or []
    if not isinstance(children, list):
        raise ParseError(f"{path}.children must be a list")
    for i, child in enumerate(children):
        yield from _walk(child, _Pending(own), f"{path}.children[{i}]")


class _Pending(str):
    """A parent named by its (not yet resolved) id in the document."""

    __slots__ = ()


def _tell_node(tx: Any, item: Mapping[str, Any], parent: str | None, names: _Names, what: str) -> str:
    wm = names.wm
    known = {"id", "type", "relation", "pose", "properties", "relations", "children", "label"}
    unknown = sorted(set(item) - known)
    if unknown:
        raise ParseError(f"{what}: unknown key '{unknown[0]}' (known: {', '.join(sorted(known))})", names.where)
    element = names.iri(item.get("id"), f"{what}.id")
    if element is None:
        raise ParseError(f"{what}: a node needs an 'id'", names.where)
    parent_iri = names.iri(str(parent), f"{what}: parent") if isinstance(parent, _Pending) else parent
    types = _types(item, names, what)
    try:
        for t in types:
            tx.add_triple(element, ns.RDF_TYPE, t)
        if parent_iri is not None:
            relation = names.iri(item.get("relation") or "skiros:contain", f"{what}.relation") or ns.CONTAIN
            tx.add_triple(parent_iri, relation, element)
        if "pose" in item or wm.ontology.is_subclass(types[0], ns.SPATIAL_THING):
            pose = pose_from_json(item["pose"], f"{what}.pose") if "pose" in item else IDENTITY
            for p, v in zip(ns.POSE_PROPERTIES, (*pose.position, *pose.orientation), strict=True):
                tx.add_triple(element, p, float(v))
        for prop, value in dict(item.get("properties") or {}).items():
            p = names.need(prop, f"{what}.properties")
            for v in value if isinstance(value, list) else [value]:
                tx.add_triple(element, p, v)
        for prop, objects in dict(item.get("relations") or {}).items():
            p = names.need(prop, f"{what}.relations")
            for o in objects if isinstance(objects, list) else [objects]:
                tx.add_triple(element, p, names.iri(o, f"{what}.relations.{prop}"))
    except (ValueError, TypeError, KeyError) as exc:
        raise ParseError(f"{what}: {exc}", names.where) from None
    return element


class FileInterface(Interface):
    """Tells prior knowledge from YAML files and asks the state as YAML."""

    name = "file"

    def load(self, path: str | os.PathLike[str], *, parent: str | None = None) -> list[str]:
        """Tell the state (or subtree) of a YAML file; the ids added."""
        text = Path(path).read_text(encoding="utf-8")
        added = load_yaml(self.wm, text, parent=parent, where=str(path))
        self._record("load", "tell", {"path": str(path), "parent": parent}, added, {"nodes": len(added)})
        return added

    def load_text(self, text: str, *, parent: str | None = None) -> list[str]:
        added = load_yaml(self.wm, text, parent=parent)
        self._record("load", "tell", {"yaml": text, "parent": parent}, added, {"nodes": len(added)})
        return added

    def dump_text(self, root: str | None = None) -> str:
        """The state (or the subtree of ``root``) as YAML text."""
        text = dump_yaml(self.wm, root)
        self._record("dump", "ask", {"root": root}, facts={"bytes": len(text)})
        return text

    def dump(self, path: str | os.PathLike[str], root: str | None = None) -> Path:
        """Write the state as a YAML file (atomically: a temp file, then a rename)."""
        target = Path(path)
        tmp = target.with_name(target.name + ".tmp")
        tmp.write_text(dump_yaml(self.wm, root), encoding="utf-8")
        tmp.replace(target)
        self._record("dump", "ask", {"path": str(path), "root": root})
        return target
