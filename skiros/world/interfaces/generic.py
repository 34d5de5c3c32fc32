"""The generic interface (seed 003 §IV-1): nodes and edges, and pair/triplet queries.

Add, remove, change and get nodes and the tree edges between them; pairs and triplets of
parent and child nodes of given classes that satisfy a condition (Fig. 5's queries are built
on them). Every call is logged with its caller when the interface has a log.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from skiros.world import namespaces as ns
from skiros.world.interfaces.calls import Interface
from skiros.world.pose import Pose
from skiros.world.rdf_io import Value

#: a condition on a node: property -> required value (``None``: the node has no value for it)
Where = Mapping[str, Value | None]


def pose_json(pose: Pose) -> dict[str, list[float]]:
    """A pose as JSON values (what logs and Zenoh payloads carry)."""
    return {"position": list(pose.position), "orientation": list(pose.orientation)}


def pose_from_json(data: Any, what: str) -> Pose:
    """The :class:`~skiros.world.Pose` of :func:`~skiros.world.interfaces.generic.pose_json`'s form; a ValueError saying what is wrong."""
    try:
        position, orientation = data["position"], data.get("orientation", (0.0, 0.0, 0.0, 1.0))
        if len(position) != 3 or len(orientation) != 4:
            raise ValueError("needs 3 position and 4 orientation values")
        return Pose(
            (float(position[0]), float(position[1]), float(position[2])),
            (float(orientation[0]), float(orientation[1]), float(orientation[2]), float(orientation[3])),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{what}: not a pose {{position: [x, y, z], orientation: [x, y, z, w]}} ({exc})") from None


class GenericInterface(Interface):
    """Nodes, edges and tree-structure queries of one world model."""

    name = "generic"

    # -- tell -----------------------------------------------------------------------------
    def add_node(
        self,
        type: str,
        parent: str,
        *,
        pose: Pose | None = None,
        id: str | None = None,
        label: str | None = None,
        properties: Mapping[str, Value] | None = None,
    ) -> str:
        """Add a node under ``parent`` (pose relative to it); its IRI."""
        with self.wm.transaction() as tx:
            node = tx.add_element(type, parent=parent, pose=pose, id=id, label=label, properties=properties)
        self._record(
            "add_node",
            "tell",
            {"type": type, "parent": parent, "id": node, "pose": pose_json(pose or Pose()), "label": label},
            (node, self.wm.iri(parent)),
        )
        return node

    def remove_node(self, node: str, *, recursive: bool = False) -> None:
        iri = self.wm.iri(node)
        removed = [iri, *self.wm.descendants(iri)] if recursive else [iri]
        with self.wm.transaction() as tx:
            tx.remove_element(iri, recursive=recursive)
        self._record("remove_node", "tell", {"node": iri, "recursive": recursive}, removed)

    def set_pose(self, node: str, pose: Pose, *, frame: str | None = None) -> None:
        """Change the transform from ``node``'s parent to it (or set it as seen from ``frame``)."""
        iri = self.wm.iri(node)
        with self.wm.transaction() as tx:
            tx.set_pose(iri, pose, frame=frame)
        args = {"node": iri, "pose": pose_json(self.wm.local_pose(iri))}  # the transform it left (a replay sets it)
        if frame is not None:
            args["frame"] = self.wm.iri(frame)  # the frame it was told in (its chain was read to resolve it)
        self._record("set_pose", "tell", args, (iri,))

    def reparent(self, node: str, new_parent: str, *, keep_world_pose: bool = True) -> None:
        """Reassign ``node`` (with its subtree) to a new parent: a pick, a place, a dock."""
        iri, target = self.wm.iri(node), self.wm.iri(new_parent)
        old = self.wm.parent_of(iri)
        with self.wm.transaction() as tx:
            tx.reparent(iri, target, keep_world_pose=keep_world_pose)
        self._record(
            "reparent",
            "tell",
            {"node": iri, "parent": target, "pose": pose_json(self.wm.local_pose(iri))},
            (iri, target, *(() if old is None else (old,))),
        )

    def set_property(self, node: str, prop: str, value: Value | None) -> None:
        iri = self.wm.iri(node)
        with self.wm.transaction() as tx:
            tx.set_property(iri, prop, value)
        self._record("set_property", "tell", {"node": iri, "property": self.wm.iri(prop), "value": value}, (iri,))

    # -- ask ------------------------------------------------------------------------------
    def get_node(self, node: str) -> dict[str, Any]:
        """One node as JSON values: type, label, parent, local pose, properties."""
        wm = self.wm
        element = wm.element(node)
        result = {
            "id": element.id,
            "type": element.type,
            "label": element.label,
            "parent": element.parent,
            "pose": None if element.pose is None else pose_json(element.pose),
            "properties": {p: list(v) for p, v in element.properties.items() if p not in ns.POSE_PROPERTIES},
        }
        self._record("get_node", "ask", {"node": element.id}, (element.id,))
        return result

    def children(self, node: str) -> list[str]:
        iri = self.wm.iri(node)
        result = self.wm.children_of(iri)
        self._record("children", "ask", {"node": iri}, (iri, *result), {"results": len(result)})
        return result

    def pose(self, node: str, frame: str | None = None) -> Pose:
        """``node``'s pose in ``frame`` (default: the world root), resolved through the tree."""
        iri = self.wm.iri(node)
        result = self.wm.pose_of(iri, frame)
        self._record(
            "pose", "ask", {"node": iri, "frame": frame}, (iri,) if frame is None else (iri, self.wm.iri(frame))
        )
        return result

    def pairs(
        self,
        parent_class: str,
        child_class: str,
        *,
        scene: str | None = None,
        parent_where: Where | None = None,
        child_where: Where | None = None,
    ) -> list[tuple[str, str]]:
        """(parent, child) with the parent of ``parent_class``, the child of ``child_class``,
        each satisfying its condition, inside ``scene`` when given."""
        found = tree_pairs(self.wm, parent_class, child_class, scene, parent_where, child_where)
        self._record(
            "pairs",
            "ask",
            {"parent_class": parent_class, "child_class": child_class, "scene": scene},
            [e for pair in found for e in pair],
            {"results": len(found)},
        )
        return found

    def triplets(
        self,
        classes: Sequence[str],
        *,
        scene: str | None = None,
        where: Sequence[Where | None] = (),
    ) -> list[tuple[str, str, str]]:
        """(grandparent, parent, child) of the three ``classes``, each satisfying its ``where``."""
        found = tree_triplets(self.wm, classes, scene, where)
        self._record(
            "triplets",
            "ask",
            {"classes": list(classes), "scene": scene},
            [e for t in found for e in t],
            {"results": len(found)},
        )
        return found


def satisfies(wm: Any, node: str, where: Where | None) -> bool:
    """True if ``node`` has every property value ``where`` asks for (``None``: no value)."""
    if not where:
        return True
    for prop, wanted in where.items():
        values = wm.property_values(node, prop)
        if wanted is None:
            if values:
                return False
        elif wanted not in values:
            return False
    return True


def tree_pairs(
    wm: Any,
    parent_class: str,
    child_class: str,
    scene: str | None = None,
    parent_where: Where | None = None,
    child_where: Where | None = None,
) -> list[tuple[str, str]]:
    """The pair query of :meth:`~skiros.world.interfaces.generic.GenericInterface.pairs`, unlogged (other interfaces build on it)."""
    child_cls = wm.iri(child_class)
    result = []
    for parent in wm.instances_of(parent_class, scene=scene):
        if not satisfies(wm, parent, parent_where):
            continue
        for child in wm.children_of(parent):
            if wm.is_a(child, child_cls) and satisfies(wm, child, child_where):
                result.append((parent, child))
    return sorted(result)


def tree_triplets(
    wm: Any, classes: Sequence[str], scene: str | None = None, where: Sequence[Where | None] = ()
) -> list[tuple[str, str, str]]:
    """The triplet query of :meth:`~skiros.world.interfaces.generic.GenericInterface.triplets`, unlogged."""
    if len(classes) != 3:
        raise ValueError(f"a triplet query names three classes (grandparent, parent, child), not {len(classes)}")
    conditions = [*where, None, None, None][:3]
    result = []
    for top, middle in tree_pairs(wm, classes[0], classes[1], scene, conditions[0], conditions[1]):
        for child in wm.children_of(middle):
            if wm.is_a(child, classes[2]) and satisfies(wm, child, conditions[2]):
                result.append((top, middle, child))
    return sorted(result)
