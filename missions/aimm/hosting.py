"""The mission's components in processes of their own: what crosses between them.

A component process (:mod:`missions.aimm.host`) holds one component of
:mod:`missions.aimm.components` on one interface client and serves its actions on
``skiros/<world>/aimm/components/<name>/<action>``; the mission process calls them through a
:class:`~missions.aimm.hosting.ComponentProxy` with the component's own method names, so
:class:`~missions.aimm.mission.Mission` runs unchanged. The simulated site is the hardware of the
mission process: navigation drives the base through ``skiros/<world>/aimm/site/drive``
(:class:`~missions.aimm.hosting.SiteService` there, :class:`~missions.aimm.hosting.RemoteBase`
in the navigation process) and reads odometry back.

Arguments and results travel as JSON (:func:`~missions.aimm.hosting.encode`,
:func:`~missions.aimm.hosting.decode`): poses, marker sightings, camera intrinsics and images
(lossless PNG) tagged, tuples and sets as lists. Python's JSON writes floats exactly, so a
component computes in its process what it would compute in the mission's, and the two runs make
the same tells and asks.
"""

from __future__ import annotations

import base64
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict
from typing import Any

import numpy as np

from devices.sim.marker_site import MarkerSighting, MarkerSite
from skiros.device.interfaces import CameraIntrinsics
from skiros.remote.client import WorldClient
from skiros.remote.errors import ServerUnavailableError
from skiros.remote.keys import WorldKeys
from skiros.remote.payloads import dumps
from skiros.remote.queryables import Handler
from skiros.world.interfaces.generic import pose_from_json, pose_json
from skiros.world.pose import Pose

#: component -> the actions the mission calls on it (its public methods)
ACTIONS: dict[str, tuple[str, ...]] = {
    "file_system": ("load_prior", "dump"),
    "mission_control": ("add_scene",),
    "object_localizer": ("tell_stones",),
    "marker_detector": ("update", "update_from_image"),
    "environment_map": ("known_objects",),
    "motion_planner": ("prepare",),
    "arm_controller": ("payload",),
    "localization": ("observe", "observe_image", "localize"),
    "navigation": ("drive",),
    "pan_tilt": ("look_at",),
    "sampling_point_generator": ("generate",),
    "executive": ("move_effector", "home"),
    "decision": (
        "loaded_lander_storages",
        "free_marked_storages",
        "free_robot_storage",
        "full_robot_storages",
        "grasp_of",
        "approach_of",
        "support_of",
        "picked",
        "placed",
        "empty_storages",
    ),
}
#: how long the mission waits for one action (a drive tells dozens of poses)
ACTION_TIMEOUT = 120.0
#: how long a call waits for a component's queryable to be routed to this session: a process that
#: has just declared it (and said it is ready) is known to the router a moment before to the caller
ROUTE_WAIT = 3.0
#: the tag a site passed to a component becomes: the process's :class:`RemoteBase`
BASE_TAG = "$base"


def component_key(world: str, component: str, action: str) -> str:
    return f"{WorldKeys(world).root}/aimm/components/{component}/{action}"


def site_key(world: str, operation: str) -> str:
    return f"{WorldKeys(world).root}/aimm/site/{operation}"


# -- the codec ----------------------------------------------------------------------------------
def encode(value: Any) -> Any:
    """``value`` as JSON values (see the module docstring)."""
    if isinstance(value, Pose):
        return {"$pose": pose_json(value)}
    if isinstance(value, MarkerSighting):
        return {"$sighting": {"family": value.family, "id": value.id, "pose": pose_json(value.pose)}}
    if isinstance(value, CameraIntrinsics):
        return {"$intrinsics": asdict(value)}
    if isinstance(value, np.ndarray):
        return {"$image": _png(value)}
    if isinstance(value, MarkerSite):
        return {BASE_TAG: True}
    if isinstance(value, set | frozenset):
        return [encode(v) for v in sorted(value)]
    if isinstance(value, list | tuple):
        return [encode(v) for v in value]
    if isinstance(value, dict):
        return {str(k): encode(v) for k, v in value.items()}
    if isinstance(value, np.generic):
        return value.item()
    return value


def decode(value: Any, base: Callable[[], Any] | None = None) -> Any:
    """JSON values back as what :func:`encode` was given; a site becomes ``base()``."""
    if isinstance(value, list):
        return [decode(v, base) for v in value]
    if not isinstance(value, dict):
        return value
    if len(value) == 1:
        (tag, data), *_ = value.items()
        if tag == "$pose":
            return pose_from_json(data, "component payload")
        if tag == "$sighting":
            return MarkerSighting(str(data["family"]), int(data["id"]), pose_from_json(data["pose"], "sighting"))
        if tag == "$intrinsics":
            return CameraIntrinsics(**data)
        if tag == "$image":
            return _unpng(data)
        if tag == BASE_TAG:
            if base is None:
                raise ValueError("a site was passed where no base is served")
            return base()
    return {k: decode(v, base) for k, v in value.items()}


def _png(image: np.ndarray) -> str:
    import cv2

    ok, data = cv2.imencode(".png", np.ascontiguousarray(image))  # lossless: the channels' order does not matter
    if not ok:
        raise ValueError("cannot encode the image as PNG")
    return base64.b64encode(data.tobytes()).decode("ascii")


def _unpng(text: str) -> np.ndarray:
    import cv2

    image = cv2.imdecode(np.frombuffer(base64.b64decode(text), np.uint8), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ValueError("not a PNG image")
    return np.asarray(image)


# -- serving a component ------------------------------------------------------------------------
def component_handlers(
    world: str, name: str, component: Any, base: Callable[[], Any] | None = None
) -> dict[str, Handler]:
    """The handlers serving ``component``'s actions: a request ``{"args": [...], "kwargs": {...}}``,
    the reply ``{"result": ...}``."""

    def handler(action: str) -> Handler:
        method = getattr(component, action)

        def handle(_key: str, request: Mapping[str, Any]) -> bytes:
            args = decode(request.get("args", []), base)
            kwargs = decode(request.get("kwargs", {}), base)
            return dumps({"result": encode(method(*args, **kwargs))})

        return handle

    return {component_key(world, name, action): handler(action) for action in ACTIONS[name]}


class ComponentProxy:
    """A component of another process, called with its own methods' names and arguments."""

    def __init__(self, client: WorldClient, name: str, *, timeout: float = ACTION_TIMEOUT) -> None:
        self.client, self.name, self.timeout = client, name, timeout
        world = client.address.world
        for action in ACTIONS[name]:
            setattr(self, action, self._caller(component_key(world, name, action), action))

    def _caller(self, key: str, action: str) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            what = f"{self.name} {action}"
            request = {"args": encode(list(args)), "kwargs": encode(kwargs)}
            routed_by = time.monotonic() + ROUTE_WAIT
            while True:
                try:
                    reply = self.client.request(key, request, what=what, timeout=self.timeout)
                    return decode(reply["result"])
                except ServerUnavailableError:  # nothing serves the key (yet, or any more)
                    if time.monotonic() > routed_by:
                        raise ServerUnavailableError(
                            f"{what}: component '{self.name}' does not answer (its process is gone, or was never "
                            "started)"
                        ) from None
                    time.sleep(0.05)

        return call


# -- the site as hardware -----------------------------------------------------------------------
class SiteService:
    """The mission process's simulated base, driven by navigation's process: ``drive`` takes a
    waypoint and answers the odometry's estimate."""

    def __init__(self, world: str, site: Callable[[], MarkerSite | None]) -> None:
        self.world, self.site = world, site

    def handlers(self) -> dict[str, Handler]:
        def drive(_key: str, request: Mapping[str, Any]) -> bytes:
            site = self.site()
            if site is None:
                raise ValueError("the site is not set up yet")
            return dumps({"result": pose_json(site.drive(pose_from_json(request["goal"], "drive goal")))})

        return {site_key(self.world, "drive"): drive}


class RemoteBase:
    """The base as navigation's process sees it: ``drive(goal)`` returns the odometry."""

    def __init__(self, client: WorldClient) -> None:
        self.client = client
        self.key = site_key(client.address.world, "drive")

    def drive(self, goal: Pose) -> Pose:
        reply = self.client.request(self.key, {"goal": pose_json(goal)}, what="site drive")
        return pose_from_json(reply["result"], "odometry")
