"""Replaying a mission's log: the world at every step, rebuilt from the logged tells.

Every tell the interfaces log carries what it changed (a pose as the local transform it left,
a re-parenting with its new parent, a file's YAML text), so applying the tells in order to an
empty world model reconstructs the state at each call — as seed 003 §VI does with its ROS
service log. :func:`~missions.aimm.replay.replay` calls ``before(call, wm)`` with the state a call saw, then applies it
if it is a tell; :func:`~missions.aimm.replay.as_interface_call` turns a logged tell into the interface call that
repeats it against a server.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from missions.aimm.mission import empty_world
from skiros.world.interfaces import Call, DecisionInterface
from skiros.world.interfaces.file import load_yaml
from skiros.world.interfaces.generic import pose_from_json
from skiros.world.world_model import WorldModel

#: (interface, operation) of the tells that move a node (a new transform or a new parent)
MOVES = {
    ("generic", "set_pose"),
    ("perception", "tell_body_pose"),
    ("generic", "reparent"),
    ("decision", "expect_placed"),
}
REPARENTS = {("generic", "reparent"), ("decision", "expect_placed")}


class ReplayError(ValueError):
    """A logged tell that cannot be replayed (a log of another kind, or cut)."""


def apply_tell(wm: WorldModel, call: Call) -> None:
    """Apply one logged tell to ``wm``."""
    a, key = call.args, (call.interface, call.operation)
    if key == ("file", "load"):
        if "yaml" not in a:
            raise ReplayError(f"call {call.seq}: a file tell without its YAML text cannot be replayed")
        load_yaml(wm, a["yaml"], parent=a.get("parent"), where=f"call {call.seq}")
    elif key == ("generic", "add_node"):
        with wm.transaction() as tx:
            tx.add_element(
                a["type"], parent=a["parent"], id=a["id"], label=a.get("label"), pose=pose_from_json(a["pose"], "pose")
            )
    elif key == ("generic", "remove_node"):
        with wm.transaction() as tx:
            tx.remove_element(a["node"], recursive=bool(a.get("recursive")))
    elif key in (("generic", "set_pose"), ("perception", "tell_body_pose")):
        with wm.transaction() as tx:
            tx.set_pose(a["node"], pose_from_json(a["pose"], "pose"))
    elif key == ("generic", "reparent"):
        with wm.transaction() as tx:
            tx.reparent(a["node"], a["parent"])
            tx.set_pose(a["node"], pose_from_json(a["pose"], "pose"))
    elif key == ("decision", "expect_placed"):
        with wm.transaction():
            DecisionInterface(wm).expect_placed(a["node"], a["parent"])
            with wm.transaction() as tx:
                tx.set_pose(a["node"], pose_from_json(a["pose"], "pose"))
    elif key == ("generic", "set_property"):
        with wm.transaction() as tx:
            tx.set_property(a["node"], a["property"], a["value"])
    elif key == ("decision", "set_occupied"):
        DecisionInterface(wm).set_occupied(a["storage"], bool(a["occupied"]))
    else:
        raise ReplayError(f"call {call.seq}: no replay for the tell {call.interface} {call.operation}")


def replay(
    calls: Iterable[Call], before: Callable[[Call, WorldModel], None] | None = None, wm: WorldModel | None = None
) -> WorldModel:
    """Rebuild the mission's world from its log; ``before(call, wm)`` sees the state each call met."""
    wm = wm if wm is not None else empty_world()
    for call in calls:
        if before is not None:
            before(call, wm)
        if call.kind == "tell":
            apply_tell(wm, call)
    return wm


def as_interface_call(call: Call) -> tuple[str, str, dict[str, Any]]:
    """The served interface call (interface, operation, arguments) that repeats a logged tell."""
    a, key = call.args, (call.interface, call.operation)
    if key == ("file", "load"):
        return "file", "load_text", {"text": a["yaml"], "parent": a.get("parent")}
    if key == ("generic", "add_node"):
        return (
            "generic",
            "add_node",
            {"type": a["type"], "parent": a["parent"], "id": a["id"], "pose": a["pose"], "label": a.get("label")},
        )
    if key in (("generic", "set_pose"), ("perception", "tell_body_pose")):
        return "generic", "set_pose", {"node": a["node"], "pose": a["pose"]}
    if key == ("generic", "reparent"):
        return "generic", "reparent", {"node": a["node"], "new_parent": a["parent"]}
    if key == ("decision", "expect_placed"):
        return "decision", "expect_placed", {"body": a["node"], "storage": a["parent"]}
    if key == ("generic", "set_property"):
        return "generic", "set_property", {"node": a["node"], "prop": a["property"], "value": a["value"]}
    if key == ("generic", "remove_node"):
        return "generic", "remove_node", {"node": a["node"], "recursive": bool(a.get("recursive"))}
    if key == ("decision", "set_occupied"):
        return "decision", "set_occupied", {"storage": a["storage"], "occupied": bool(a["occupied"])}
    raise ReplayError(f"call {call.seq}: no served call for the tell {call.interface} {call.operation}")
