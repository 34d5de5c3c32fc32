"""The decision-making interface (seed 003 §IV-5, Fig. 5): lists of objects and conditions,
and tells of the expected result of an action.

The lists are specialised pair and triplet queries: the empty storages of a scene (1), the
storages on the robot (2), the storages on bodies that carry markers (3), the grasps of an
object and their approaches; the condition "what does the target stand on". The tells write
what a decision expects an action to achieve — an object placed on a storage, a tool docked
— as one transaction (the re-parenting and the storages' availability together).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from skiros.world.interfaces.calls import Interface
from skiros.world.interfaces.generic import pose_json, tree_pairs, tree_triplets
from skiros.world.interfaces.vocabulary import (
    APPROACH,
    FIDUCIAL_MARKER,
    GRASP,
    OCCUPIED,
    PHYSICAL_BODY,
    PHYSICAL_OBJECT,
    ROBOT,
    STORAGE,
)

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel


def is_empty(wm: WorldModel, storage: str) -> bool:
    """A storage is empty when no concrete object hangs below it and it is not marked occupied."""
    if wm.property(storage, OCCUPIED) is True:
        return False
    return not any(wm.is_a(c, PHYSICAL_OBJECT) for c in wm.children_of(storage))


class DecisionInterface(Interface):
    """What a decision-making component asks to choose its next action, and tells it expects."""

    name = "decision"

    def empty_storages(self, *, scene: str | None = None) -> list[str]:
        """Fig. 5 (1): the storages under ``scene`` that hold nothing."""
        wm = self.wm
        found = sorted(s for s in wm.instances_of(STORAGE, scene=scene) if is_empty(wm, s))
        self._record("empty_storages", "ask", {"scene": scene}, found, {"results": len(found)})
        return found

    def robot_storages(self, robot: str, *, empty: bool | None = None) -> list[str]:
        """Fig. 5 (2): the storages on ``robot`` (pairs robot → storage); only empty or only full ones with ``empty``."""
        wm = self.wm
        iri = wm.iri(robot)
        found = [s for p, s in tree_pairs(wm, ROBOT, STORAGE) if p == iri]
        if empty is not None:
            found = [s for s in found if is_empty(wm, s) == empty]
        self._record("robot_storages", "ask", {"robot": iri, "empty": empty}, (iri, *found), {"results": len(found)})
        return found

    def marked_storages(self, *, scene: str | None = None, empty: bool | None = None) -> list[str]:
        """Fig. 5 (3): storages on physical bodies that carry fiducial markers (a pair storage ← body → marker)."""
        wm = self.wm
        marked = {body for body, _ in tree_pairs(wm, PHYSICAL_BODY, FIDUCIAL_MARKER, scene)}
        found = sorted(s for body, s in tree_pairs(wm, PHYSICAL_BODY, STORAGE, scene) if body in marked)
        if empty is not None:
            found = [s for s in found if is_empty(wm, s) == empty]
        self._record("marked_storages", "ask", {"scene": scene, "empty": empty}, found, {"results": len(found)})
        return found

    def grasp_approaches(self, body: str) -> list[tuple[str, str]]:
        """(grasp, approach) of ``body``: triplets body → grasp → approach, for trying the next grasp after a failure."""
        wm = self.wm
        iri = wm.iri(body)
        found = [(g, a) for b, g, a in tree_triplets(wm, (PHYSICAL_OBJECT, GRASP, APPROACH)) if b == iri]
        self._record(
            "grasp_approaches", "ask", {"body": iri}, (iri, *(e for p in found for e in p)), {"results": len(found)}
        )
        return found

    def storage_approaches(self, storage: str) -> list[str]:
        wm = self.wm
        iri = wm.iri(storage)
        found = sorted(c for c in wm.children_of(iri) if wm.is_a(c, APPROACH))
        self._record("storage_approaches", "ask", {"storage": iri}, (iri, *found), {"results": len(found)})
        return found

    def support_of(self, target: str) -> tuple[str | None, str | None]:
        """What ``target`` stands on: (the storage it sits in, the body or robot that storage
        belongs to); the storage is None when the target hangs directly below a body."""
        wm = self.wm
        iri = wm.iri(target)
        parent = wm.parent_of(iri)
        storage, holder = None, parent
        if parent is not None and wm.is_a(parent, STORAGE):
            storage, holder = parent, wm.parent_of(parent)
        self._record("support_of", "ask", {"target": iri}, [e for e in (iri, storage, holder) if e is not None])
        return storage, holder

    def expect_placed(self, body: str, storage: str) -> None:
        """Tell the expected result of a pick-and-place (or a tool dock): ``body`` sits on
        ``storage``; the storage it left is free again, the new one occupied. One transaction."""
        wm = self.wm
        iri, target = wm.iri(body), wm.iri(storage)
        old = wm.parent_of(iri)
        with wm.transaction() as tx:
            tx.reparent(iri, target)
            tx.set_pose(iri, wm.local_pose(iri))
            if old is not None and wm.is_a(old, STORAGE):
                tx.set_property(old, OCCUPIED, False)
            if wm.is_a(target, STORAGE):
                tx.set_property(target, OCCUPIED, True)
        self._record(
            "expect_placed",
            "tell",
            {"node": iri, "parent": target, "pose": pose_json(wm.local_pose(iri))},
            (iri, target, *(() if old is None else (old,))),
        )

    def set_occupied(self, storage: str, occupied: bool) -> None:
        iri = self.wm.iri(storage)
        with self.wm.transaction() as tx:
            tx.set_property(iri, OCCUPIED, occupied)
        self._record("set_occupied", "tell", {"storage": iri, "occupied": occupied}, (iri,))
