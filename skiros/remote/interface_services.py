"""AIMM-WM's five interfaces as Zenoh services of a world-model server, and a client for each.

:class:`~skiros.remote.interface_services.InterfaceServices` is a service provider of :class:`~skiros.remote.server.WorldServer`:
it declares one queryable per operation of the five interfaces of
:mod:`skiros.world.interfaces` under ``skiros/<world>/wm/<interface>/<tell|ask>/<operation>``.
A request is a JSON object ``{"caller": NAME, "args": {...}}``; the reply ``{"result": ...}``.
Tells run under :meth:`~skiros.remote.server.WorldServer.ordered` (ordered with the other tells, each checked and
published once on ``…/wm/changes``), asks under the world model's read lock. Every call is recorded with its
caller in the provider's :class:`~skiros.world.interfaces.CallLog`, which
``…/wm/calls`` returns (``{"calls": [...]}``, from ``from`` on).

A component in its own process holds one client — :class:`~skiros.remote.interface_services.GenericClient`, :class:`~skiros.remote.interface_services.FileClient`,
:class:`~skiros.remote.interface_services.PhysicalClient`, :class:`~skiros.remote.interface_services.PerceptionClient` or :class:`~skiros.remote.interface_services.DecisionClient` — whose methods
are the Python API's, with the same arguments and results. ``docs/aimm.md`` lists the operations.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from skiros.remote.client import WorldClient
from skiros.remote.errors import RequestError
from skiros.remote.keys import WorldAddress
from skiros.remote.payloads import dumps, fields
from skiros.remote.server import Handler, WorldServer
from skiros.world.interfaces import (
    CallLog,
    CollisionObject,
    DecisionInterface,
    FileInterface,
    GenericInterface,
    Interface,
    MarkerGeometry,
    MassProperties,
    PerceptionInterface,
    PhysicalInterface,
)
from skiros.world.interfaces.generic import pose_from_json, pose_json
from skiros.world.pose import Pose


@dataclass(frozen=True)
class Operation:
    """One served operation: ``kind`` tell or ask; the names of its arguments (``poses``: those
    that are poses); ``required`` the ones a request must give."""

    kind: str
    required: tuple[str, ...]
    optional: tuple[str, ...] = ()
    poses: tuple[str, ...] = ()


#: interface -> operation -> its signature (the methods of the Python API of the same names)
OPERATIONS: dict[str, dict[str, Operation]] = {
    "generic": {
        "add_node": Operation("tell", ("type", "parent"), ("pose", "id", "label", "properties"), ("pose",)),
        "remove_node": Operation("tell", ("node",), ("recursive",)),
        "set_pose": Operation("tell", ("node", "pose"), ("frame",), ("pose",)),
        "reparent": Operation("tell", ("node", "new_parent"), ("keep_world_pose",)),
        "set_property": Operation("tell", ("node", "prop", "value")),
        "get_node": Operation("ask", ("node",)),
        "children": Operation("ask", ("node",)),
        "pose": Operation("ask", ("node",), ("frame",)),
        "pairs": Operation("ask", ("parent_class", "child_class"), ("scene", "parent_where", "child_where")),
        "triplets": Operation("ask", ("classes",), ("scene", "where")),
    },
    "file": {
        "load_text": Operation("tell", ("text",), ("parent",)),
        "dump_text": Operation("ask", (), ("root",)),
    },
    "physical": {
        "collision_world": Operation("ask", (), ("scene", "frame", "exclude")),
        "mass_properties": Operation("ask", ("root",), ("include_root",)),
    },
    "perception": {
        "marker_geometry": Operation("ask", ("body",)),
        "markers": Operation("ask", (), ("scene",)),
        "marker_owner": Operation("ask", ("family", "marker_id")),
        "features": Operation("ask", ("body",)),
        "tell_body_pose": Operation("tell", ("body", "pose", "frame"), (), ("pose",)),
    },
    "decision": {
        "empty_storages": Operation("ask", (), ("scene",)),
        "robot_storages": Operation("ask", ("robot",), ("empty",)),
        "marked_storages": Operation("ask", (), ("scene", "empty")),
        "grasp_approaches": Operation("ask", ("body",)),
        "storage_approaches": Operation("ask", ("storage",)),
        "support_of": Operation("ask", ("target",)),
        "expect_placed": Operation("tell", ("body", "storage")),
        "set_occupied": Operation("tell", ("storage", "occupied")),
    },
}
INTERFACE_CLASSES: dict[str, type[Interface]] = {
    "generic": GenericInterface,
    "file": FileInterface,
    "physical": PhysicalInterface,
    "perception": PerceptionInterface,
    "decision": DecisionInterface,
}


def to_json(value: Any) -> Any:
    """A result as JSON values: poses as {position, orientation}, the interfaces' records as objects."""
    if isinstance(value, Pose):
        return pose_json(value)
    if isinstance(value, CollisionObject | MarkerGeometry | MassProperties):
        return {k: to_json(v) for k, v in vars(value).items()}
    if isinstance(value, tuple | list):
        return [to_json(v) for v in value]
    if isinstance(value, dict):
        return {k: to_json(v) for k, v in value.items()}
    return value


class InterfaceServices:
    """The five interfaces served on a world-model server (see the module docstring)."""

    def __init__(self, log: CallLog | None = None, *, interfaces: tuple[str, ...] = tuple(OPERATIONS)) -> None:
        unknown = [i for i in interfaces if i not in OPERATIONS]
        if unknown:
            raise RequestError(f"unknown interface(s) {', '.join(unknown)} (known: {', '.join(OPERATIONS)})")
        self.log = log if log is not None else CallLog()
        self.interfaces = interfaces

    def handlers(self, server: WorldServer) -> Mapping[str, Handler]:
        keys = server.keys
        result: dict[str, Handler] = {f"{keys.wm}/calls": self._calls}
        for name in self.interfaces:
            for op, signature in OPERATIONS[name].items():
                result[keys.interface(name, signature.kind, op)] = self._handler(server, name, op, signature)
        return result

    def _handler(self, server: WorldServer, name: str, op: str, signature: Operation) -> Handler:
        cls = INTERFACE_CLASSES[name]
        what = f"{name} {op}"

        def handle(_key: str, request: Mapping[str, Any]) -> bytes:
            f = fields(request, what, {"caller": str}, {"args": dict})
            args = dict(f.get("args", {}))
            missing = [a for a in signature.required if a not in args]
            unknown = [a for a in args if a not in signature.required and a not in signature.optional]
            if missing or unknown:
                problem = f"needs {', '.join(missing)}" if missing else f"takes no argument {', '.join(unknown)}"
                raise RequestError(
                    f"{what}: {problem} (arguments: {', '.join(signature.required + signature.optional) or 'none'})"
                )
            for p in signature.poses:
                if args.get(p) is not None:
                    try:
                        args[p] = pose_from_json(args[p], f"{what} '{p}'")
                    except ValueError as exc:
                        raise RequestError(str(exc)) from None
            interface = cls(server.wm, caller=f["caller"], log=self.log)
            method: Callable[..., Any] = getattr(interface, op)
            try:
                if signature.kind == "tell":
                    with server.ordered():
                        result = method(**args)
                else:
                    with server.wm.reading():
                        result = method(**args)
            except (TypeError, ValueError) as exc:  # arguments of the wrong type
                raise RequestError(f"{what}: {exc}") from None
            return dumps({"result": to_json(result), "version": server.wm.revision})

        return handle

    def _calls(self, _key: str, request: Mapping[str, Any]) -> bytes:
        f = fields(request, "calls", {}, {"from": int})
        start = f.get("from", 1)
        return dumps({"calls": [c.to_json() for c in self.log if c.seq >= start]})


class InterfaceClient:
    """A component's connection to one interface of a served world; ``caller`` names it in the log."""

    interface = ""

    def __init__(self, address: WorldAddress | str | WorldClient, caller: str, *, timeout: float = 5.0) -> None:
        self.owns = not isinstance(address, WorldClient)
        self.client = address if isinstance(address, WorldClient) else WorldClient(address, timeout=timeout)
        self.caller = caller

    def call(self, op: str, **args: Any) -> Any:
        signature = OPERATIONS[self.interface][op]
        payload = {
            "caller": self.caller,
            "args": {k: (pose_json(v) if isinstance(v, Pose) else v) for k, v in args.items() if v is not None},
        }
        key = self.client.keys.interface(self.interface, signature.kind, op)
        reply = self.client.request(key, payload, what=f"{self.interface} {op}")
        self.version = reply.get("version")
        return reply["result"]

    def close(self) -> None:
        if self.owns:
            self.client.close()


def _pose(data: Any) -> Pose:
    return pose_from_json(data, "reply")


class GenericClient(InterfaceClient):
    """:class:`~skiros.world.interfaces.GenericInterface` across processes."""

    interface = "generic"

    def add_node(
        self,
        type: str,
        parent: str,
        *,
        pose: Pose | None = None,
        id: str | None = None,
        label: str | None = None,
        properties: Mapping[str, Any] | None = None,
    ) -> str:
        return str(
            self.call(
                "add_node",
                type=type,
                parent=parent,
                pose=pose,
                id=id,
                label=label,
                properties=None if properties is None else dict(properties),
            )
        )

    def remove_node(self, node: str, *, recursive: bool = False) -> None:
        self.call("remove_node", node=node, recursive=recursive)

    def set_pose(self, node: str, pose: Pose, *, frame: str | None = None) -> None:
        self.call("set_pose", node=node, pose=pose, frame=frame)

    def reparent(self, node: str, new_parent: str, *, keep_world_pose: bool = True) -> None:
        self.call("reparent", node=node, new_parent=new_parent, keep_world_pose=keep_world_pose)

    def set_property(self, node: str, prop: str, value: Any) -> None:
        self.call("set_property", node=node, prop=prop, value=value)

    def get_node(self, node: str) -> dict[str, Any]:
        return dict(self.call("get_node", node=node))

    def children(self, node: str) -> list[str]:
        return list(self.call("children", node=node))

    def pose(self, node: str, frame: str | None = None) -> Pose:
        return _pose(self.call("pose", node=node, frame=frame))

    def pairs(
        self,
        parent_class: str,
        child_class: str,
        *,
        scene: str | None = None,
        parent_where: Mapping[str, Any] | None = None,
        child_where: Mapping[str, Any] | None = None,
    ) -> list[tuple[str, str]]:
        found = self.call(
            "pairs",
            parent_class=parent_class,
            child_class=child_class,
            scene=scene,
            parent_where=parent_where,
            child_where=child_where,
        )
        return [(a, b) for a, b in found]

    def triplets(
        self, classes: list[str] | tuple[str, ...], *, scene: str | None = None, where: Any = ()
    ) -> list[tuple[str, str, str]]:
        found = self.call("triplets", classes=list(classes), scene=scene, where=list(where) or None)
        return [(a, b, c) for a, b, c in found]


class FileClient(InterfaceClient):
    """:class:`~skiros.world.interfaces.FileInterface` across processes (YAML text both ways)."""

    interface = "file"

    def load_text(self, text: str, *, parent: str | None = None) -> list[str]:
        return list(self.call("load_text", text=text, parent=parent))

    def dump_text(self, root: str | None = None) -> str:
        return str(self.call("dump_text", root=root))


class PhysicalClient(InterfaceClient):
    """:class:`~skiros.world.interfaces.PhysicalInterface` across processes."""

    interface = "physical"

    def collision_world(
        self, *, scene: str | None = None, frame: str | None = None, exclude: list[str] | tuple[str, ...] = ()
    ) -> list[CollisionObject]:
        found = self.call("collision_world", scene=scene, frame=frame, exclude=list(exclude) or None)
        return [
            CollisionObject(o["name"], o["body"], o["kind"], tuple(o["size"]), _pose(o["pose"]), o["uri"])
            for o in found
        ]

    def mass_properties(self, root: str, *, include_root: bool = False) -> MassProperties:
        m = self.call("mass_properties", root=root, include_root=include_root)
        x, y, z = (float(v) for v in m["center"])
        return MassProperties(float(m["mass"]), (x, y, z), int(m["bodies"]))


class PerceptionClient(InterfaceClient):
    """:class:`~skiros.world.interfaces.PerceptionInterface` across processes."""

    interface = "perception"

    @staticmethod
    def _marker(m: Mapping[str, Any]) -> MarkerGeometry:
        return MarkerGeometry(m["marker"], m["body"], m["family"], int(m["id"]), float(m["size"]), _pose(m["pose"]))

    def marker_geometry(self, body: str) -> list[MarkerGeometry]:
        return [self._marker(m) for m in self.call("marker_geometry", body=body)]

    def markers(self, *, scene: str | None = None) -> list[MarkerGeometry]:
        return [self._marker(m) for m in self.call("markers", scene=scene)]

    def marker_owner(self, family: str, marker_id: int) -> MarkerGeometry:
        return self._marker(self.call("marker_owner", family=family, marker_id=marker_id))

    def features(self, body: str) -> list[tuple[str, Pose]]:
        return [(name, _pose(p)) for name, p in self.call("features", body=body)]

    def tell_body_pose(self, body: str, pose: Pose, frame: str) -> None:
        self.call("tell_body_pose", body=body, pose=pose, frame=frame)


class DecisionClient(InterfaceClient):
    """:class:`~skiros.world.interfaces.DecisionInterface` across processes."""

    interface = "decision"

    def empty_storages(self, *, scene: str | None = None) -> list[str]:
        return list(self.call("empty_storages", scene=scene))

    def robot_storages(self, robot: str, *, empty: bool | None = None) -> list[str]:
        return list(self.call("robot_storages", robot=robot, empty=empty))

    def marked_storages(self, *, scene: str | None = None, empty: bool | None = None) -> list[str]:
        return list(self.call("marked_storages", scene=scene, empty=empty))

    def grasp_approaches(self, body: str) -> list[tuple[str, str]]:
        return [(g, a) for g, a in self.call("grasp_approaches", body=body)]

    def storage_approaches(self, storage: str) -> list[str]:
        return list(self.call("storage_approaches", storage=storage))

    def support_of(self, target: str) -> tuple[str | None, str | None]:
        storage, holder = self.call("support_of", target=target)
        return storage, holder

    def expect_placed(self, body: str, storage: str) -> None:
        self.call("expect_placed", body=body, storage=storage)

    def set_occupied(self, storage: str, occupied: bool) -> None:
        self.call("set_occupied", storage=storage, occupied=occupied)


CLIENTS: dict[str, type[InterfaceClient]] = {
    "generic": GenericClient,
    "file": FileClient,
    "physical": PhysicalClient,
    "perception": PerceptionClient,
    "decision": DecisionClient,
}


def fetch_calls(client: WorldClient, start: int = 1) -> CallLog:
    """The server's call log (from call ``start`` on)."""
    from skiros.world.interfaces.calls import Call

    reply = client.request(f"{client.keys.wm}/calls", {"from": start}, what="calls", timeout=max(client.timeout, 10.0))
    return CallLog(Call.from_json(c, "calls reply") for c in reply["calls"])
