"""The device server: a simulation's devices and clock, served under ``skiros/<world>/sim/…``.

:class:`DeviceServer` serves what a :class:`~skiros.device.simulation.Simulation` gives the
framework — its clock and the devices of each robot (Arm, Gripper, RGBDCamera, MobileBase,
Operator) — to device proxies in other processes (:mod:`skiros.remote.device_proxies`):

* ``…/sim/clock/advance`` steps the simulation: this process owns the physics, and only a
  request moves it. The reply carries the new time and every robot's state (joint positions,
  gripper width, force and sensed grasp, base pose, camera poses, the motions in progress), so
  the proxies of the process that ticks read exactly what an in-process device would report.
  Several processes may drive one clock (the skill managers of two robots in one hall): an
  advance that names its ``driver`` and says ``since`` (the time it last read) asks for the clock
  to stand at ``since + seconds``, and is answered once the clock is there — which it moves to when
  every active driver has asked (a lockstep clock, :mod:`skiros.remote.clock_drivers`): a robot's
  computation costs no simulated time, and a driver that is done says ``idle``;
* the same states and the time are published on ``…/sim/robots/<robot>/state`` and
  ``…/sim/clock`` after every advance, for processes that follow the clock without driving it;
* commands and captures are requests to ``…/robots/<robot>/devices/<device>/<operation>``: a
  trajectory to execute, a gripper to open or close, a base path, a camera capture (the images
  as raw bytes, :mod:`skiros.remote.device_payloads`), a report to the operator. A command's
  reply has the motion it started (polled through the states from then on) and the robot's state.

Requests are served one at a time, in arrival order, by one thread: the physics never steps
while a device command runs, as in one process. When the simulation follows a served world
(``world`` is a :class:`~skiros.remote.replica.RemoteWorldModel`), an advance that names the
world-model version its client read waits until the replica holds it, so the twin sees every
change its client made before the physics steps again — as in-process, where it sees them at
once. A bad request — unknown keys, robots, devices or operations, a payload that does not read,
a malformed trajectory — gets an error reply naming what is wrong, and the server keeps serving.
"""

from __future__ import annotations

import hashlib
import logging
import math
import queue
import re
import threading
import time
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import zenoh

from skiros.core.errors import SkirosError
from skiros.device.interfaces import (
    Arm,
    Gripper,
    JointTrajectory,
    MobileBase,
    Motion,
    Operator,
    OperatorReport,
    RGBDCamera,
)
from skiros.device.manager import Device, DeviceError, DeviceManager
from skiros.device.simulation import Simulation
from skiros.remote.clock_drivers import ClockDrivers
from skiros.remote.device_payloads import (
    Message,
    build,
    decode,
    encode,
    error_reply,
    fields_of,
    pose_from,
    pose_to_list,
)
from skiros.remote.errors import DeviceRequestError, RequestError
from skiros.remote.keys import SimKeys, check_name
from skiros.remote.payloads import fields
from skiros.remote.replica import RemoteWorldModel

log = logging.getLogger(__name__)

#: the interfaces served, by the name the proxies know them under
INTERFACES: dict[str, type[Device]] = {
    "arm": Arm,
    "gripper": Gripper,
    "camera": RGBDCamera,
    "base": MobileBase,
    "operator": Operator,
}
#: the operations of each interface (a device request names one)
OPERATIONS: dict[str, tuple[str, ...]] = {
    "arm": ("execute", "stop", "model"),
    "gripper": ("open", "close"),
    "camera": ("capture",),
    "base": ("go_to", "follow_path", "stop"),
    "operator": ("ask",),
}


@dataclass(frozen=True)
class DeviceServerLimits:
    """What one request may ask of the device server."""

    #: a request larger than this gets an error reply without being read
    max_request_bytes: int = 16 * 2**20
    #: the most simulated time one advance may step (s)
    max_advance: float = 600.0
    #: how long an advance waits for the simulation's replica to reach its client's world version (s)
    world_wait: float = 5.0
    #: requests waiting to be served; more get a "busy" error reply
    queue: int = 1000
    #: wall seconds an active driver of the lockstep clock may stay silent before the others go on without it
    driver_silence: float = 5.0


def interface_of(device: Device) -> str | None:
    """The served interface a device implements (``arm``, ``gripper``, …), or None."""
    return next((name for name, cls in INTERFACES.items() if isinstance(device, cls)), None)


class DeviceServer:
    """Serves ``simulation``'s clock and the devices of ``robots`` (robot name → its devices) on
    ``session`` as the simulation of ``world`` (see the module docstring).

    ``source`` describes what is simulated (scene, task, options) for clients that check they
    agree with their own task; ``world_model``: the world the simulation follows, if it is a
    replica of a served one (enables the version barrier of advances).
    """

    def __init__(
        self,
        simulation: Simulation,
        robots: Mapping[str, DeviceManager],
        session: zenoh.Session,
        world: str,
        *,
        source: Mapping[str, Any] | None = None,
        world_model: Any = None,
        limits: DeviceServerLimits | None = None,
    ) -> None:
        self.simulation = simulation
        self.keys = SimKeys(world)
        self.session = session
        self.limits = limits or DeviceServerLimits()
        self.source = dict(source or {})
        self.follows = world_model if isinstance(world_model, RemoteWorldModel) else None
        self.robots: dict[str, dict[str, tuple[str, Device]]] = {}
        for robot, devices in robots.items():
            check_name(robot, "robot")
            served = {}
            for name in devices.names():
                device = devices.get(name)
                interface = interface_of(device)
                if interface is None:
                    log.info("device %s (%s) implements no served interface: not served", name, device.kind)
                    continue
                served[check_name(name, "device")] = (interface, device)
            self.robots[robot] = served
        self._models: dict[tuple[str, str], _ArmModel] = {}
        self._motions: dict[int, tuple[str, Motion]] = {}
        self._done_at: dict[int, int] = {}
        self._next_motion = 1
        self._drivers = ClockDrivers(self.limits.driver_silence)
        self._queue: queue.Queue[zenoh.Query] = queue.Queue(self.limits.queue)
        self._stopping = threading.Event()
        self._thread: threading.Thread | None = None
        self._entities: list[Any] = []
        self._clock_publisher: zenoh.Publisher | None = None
        self._state_publishers: dict[str, zenoh.Publisher] = {}
        self._operations: dict[str, Callable[[str, Any, Message, str], tuple[dict[str, Any], dict[str, Any]]]] = {
            "execute": self._execute,
            "stop": self._stop,
            "model": self._model,
            "open": self._open,
            "close": self._close,
            "capture": self._capture,
            "go_to": self._go_to,
            "follow_path": self._follow_path,
            "ask": self._ask,
        }
        #: advances served, simulated seconds stepped, and wall seconds spent serving (for the summary)
        self.advances = 0
        self.stepped = 0.0
        self.requests = 0
        self.busy_seconds = 0.0
        #: requests served per operation (``advance``, ``capture``, …), and the bytes of their replies' arrays
        self.served: Counter[str] = Counter()
        self.bytes_sent = 0

    # -- lifecycle ----------------------------------------------------------------------
    def start(self) -> None:
        """Declare the queryable and the streams, start serving; the liveliness token last (it means ready)."""
        keys, session = self.keys, self.session
        self._clock_publisher = session.declare_publisher(keys.clock, congestion_control=zenoh.CongestionControl.DROP)
        for robot in self.robots:
            self._state_publishers[robot] = session.declare_publisher(
                keys.state(robot), congestion_control=zenoh.CongestionControl.DROP
            )
        self._thread = threading.Thread(target=self._serve_loop, name=f"sim-{keys.world}", daemon=True)
        self._thread.start()
        self._entities.append(session.declare_queryable(keys.served, self._enqueue))
        self._entities.append(session.liveliness().declare_token(keys.alive))

    def close(self) -> None:
        """Withdraw the token first (proxies see the server go), then stop serving."""
        for entity in reversed(self._entities):
            try:
                entity.undeclare()
            except zenoh.ZError:
                pass
        self._entities.clear()
        self._stopping.set()
        if self._thread is not None:
            self._thread.join(10.0)
            self._thread = None
        while True:  # requests that came in as it stopped: told so, not left to time out
            try:
                query = self._queue.get_nowait()
            except queue.Empty:
                break
            with query:
                self._answer(query, None, error_reply("device", "the simulation is stopping"))
        for publisher in [self._clock_publisher, *self._state_publishers.values()]:
            if publisher is not None:
                publisher.undeclare()
        self._clock_publisher, self._state_publishers = None, {}

    # -- serving ------------------------------------------------------------------------
    def _enqueue(self, query: zenoh.Query) -> None:
        try:
            self._queue.put_nowait(query)
        except queue.Full:
            self._answer(query, None, error_reply("device", "the simulation is busy: too many requests waiting"))

    def _serve_loop(self) -> None:
        while not self._stopping.is_set():
            try:
                query = self._queue.get(timeout=0.1)
            except queue.Empty:
                self._settle()  # a silent driver may hold nobody back any more
                continue
            start = time.perf_counter()
            if not self._serve(query):
                query.drop()  # answered: the querier's get ends
            self._settle()
            self.requests += 1
            self.busy_seconds += time.perf_counter() - start
        for waiting in self._drivers.all_waiting():
            self._answer(waiting.request, None, error_reply("device", "the simulation is stopping"))
            waiting.request.drop()

    def _serve(self, query: zenoh.Query) -> bool:
        """Answer ``query``; True if it waits for the lockstep clock (answered once the clock is there)."""
        key = str(query.key_expr)
        try:
            reply = self._handle(key, query)
        except Exception as exc:  # every request gets an answer; the server keeps serving
            kind, message = _error_kind(exc)
            if kind == "internal":
                log.exception("error serving %s", key)
            else:
                log.debug("refused %s: %s", key, message)
            self._answer(query, None, error_reply(kind, message))
            return False
        if reply is None:
            return True
        self._answer(query, reply, None)
        return False

    def _settle(self) -> None:
        """Move the lockstep clock as far as every active driver asked, and answer those it reached."""
        drivers = self._drivers
        goal = drivers.goal()
        while drivers.dropped:
            log.warning("clock driver %s silent for %g s: not waited for", drivers.dropped.pop(0), drivers.silence)
        if goal is None:
            return
        if goal > self._now():
            self._step(goal - self._now())
        reached = drivers.reached(self._now())
        if reached:
            reply = encode(self._advanced())
            for waiting in reached:
                self._answer(waiting.request, reply, None)
                waiting.request.drop()

    def _answer(self, query: zenoh.Query, reply: tuple[bytes, bytes] | None, error: bytes | None) -> None:
        try:
            if reply is not None:
                attachment, payload = reply
                self.bytes_sent += len(payload)
                query.reply(query.key_expr, payload, attachment=attachment)
            else:
                query.reply_err(error)
        except zenoh.ZError as exc:  # the querier went away; nothing to tell it
            log.debug("cannot answer %s: %s", query.key_expr, exc)

    def _handle(self, key: str, query: zenoh.Query) -> tuple[bytes, bytes] | None:
        if "*" in key or "$" in key:
            raise DeviceRequestError(f"{key}: wildcard queries are not served; ask one key of {self.keys.root}/…")
        payload = query.payload
        size = len(payload) if payload is not None else 0
        attachment = query.attachment
        size += len(attachment) if attachment is not None else 0
        if size > self.limits.max_request_bytes:
            raise DeviceRequestError(
                f"{key}: a request of {size} bytes is more than the limit of {self.limits.max_request_bytes}"
            )
        data = payload.to_bytes() if payload is not None else b""
        if data and attachment is None:
            raise DeviceRequestError(f"{key}: a payload without its header (a JSON object in the attachment)")
        message = decode(attachment.to_bytes(), data, key) if attachment is not None else Message({})
        rest = key.removeprefix(self.keys.root + "/")
        if rest == "info":
            _take(message, key)
            return encode(self._info())
        if rest == "clock":
            _take(message, key)
            return encode({"time": self._now()})
        if rest == "clock/advance":
            self.served["advance"] += 1
            if "driver" in message.header:
                self._lockstep(message, key, query)
                return None
            return encode(self._advance(message, key))
        match = re.fullmatch(r"robots/([^/]+)/(?:state|devices/([^/]+)/([^/]+))", rest)
        if match is None:
            raise DeviceRequestError(
                f"{key}: no such key (served: {self.keys.info}, {self.keys.advance}, "
                f"{self.keys.root}/robots/<robot>/state, {self.keys.root}/robots/<robot>/devices/<device>/<operation>)"
            )
        robot, device, operation = match.groups()
        if robot not in self.robots:
            raise DeviceError(f"no robot '{robot}' in this simulation (robots: {', '.join(self.robots) or 'none'})")
        if device is None:
            _take(message, key)
            return encode({"time": self._now(), "state": self._state(robot)})
        served = self.robots[robot]
        if device not in served:
            raise DeviceError(f"robot '{robot}' has no device '{device}' (devices: {', '.join(served) or 'none'})")
        interface, instance = served[device]
        if operation not in OPERATIONS[interface]:
            raise DeviceRequestError(
                f"{key}: the {interface} '{device}' has no operation '{operation}' "
                f"(operations: {', '.join(OPERATIONS[interface])})"
            )
        result, arrays = self._operations[operation](robot, instance, message, key)
        self.served[operation] += 1
        return encode({**result, "time": self._now(), "state": self._state(robot)}, arrays)

    # -- what is served -----------------------------------------------------------------
    def _now(self) -> float:
        return float(self.simulation.clock.now())

    def _info(self) -> dict[str, Any]:
        robots = {
            robot: {
                "devices": [
                    self._describe(robot, name, interface, device) for name, (interface, device) in served.items()
                ],
                "state": self._state(robot),
            }
            for robot, served in self.robots.items()
        }
        world = None
        if self.follows is not None:
            world = {"address": str(self.follows.client.address), "epoch": self.follows.epoch}
        return {
            "world": self.keys.world,
            "time": self._now(),
            "simulation": self.simulation.info(),
            "source": self.source,
            "follows": world,
            "robots": robots,
        }

    def _describe(self, robot: str, name: str, interface: str, device: Device) -> dict[str, Any]:
        described: dict[str, Any] = {"name": name, "interface": interface, "kind": device.kind}
        if isinstance(device, Arm):
            model = self._arm_model(robot, name, device)
            described.update(joint_names=list(device.joint_names), model={"file": model.name, "sha256": model.sha256})
        elif isinstance(device, RGBDCamera):
            described["intrinsics"] = fields_of(device.intrinsics, {})
        return described

    def _state(self, robot: str) -> dict[str, Any]:
        """What the proxies of ``robot`` read between requests: every device's readings and its motions."""
        devices: dict[str, Any] = {}
        for name, (interface, device) in self.robots[robot].items():
            if interface == "arm":
                devices[name] = {"positions": [float(v) for v in device.joint_positions()]}  # type: ignore[attr-defined]
            elif interface == "gripper":
                gripper: Gripper = device  # type: ignore[assignment]
                devices[name] = {
                    "width": float(gripper.width()),
                    "force": float(gripper.force()),
                    "grasp": bool(gripper.grasp_detected()),
                }
            elif interface == "base":
                devices[name] = {"pose": pose_to_list(device.pose())}  # type: ignore[attr-defined]
            elif interface == "camera":
                devices[name] = {"extrinsics": pose_to_list(device.extrinsics())}  # type: ignore[attr-defined]
        motions = {}
        for motion_id, (owner, motion) in list(self._motions.items()):
            if owner != robot:
                continue
            motions[str(motion_id)] = _motion_fields(motion)
            if motion.done:  # reported as done in two advances' states, then forgotten
                done_at = self._done_at.setdefault(motion_id, self.advances)
                if self.advances - done_at >= 2:
                    del self._motions[motion_id], self._done_at[motion_id]
        return {"devices": devices, "motions": motions}

    def _started(self, robot: str, motion: Motion) -> dict[str, Any]:
        """A command's motion, tracked (its states follow in every reply and publication) while it runs."""
        described = _motion_fields(motion)
        if not motion.done:
            motion_id = self._next_motion
            self._next_motion += 1
            if len(self._motions) >= 10_000:  # motions nobody steps to an end: forget the oldest
                oldest = next(iter(self._motions))
                self._motions.pop(oldest)
                self._done_at.pop(oldest, None)
            self._motions[motion_id] = (robot, motion)
            described["id"] = motion_id
        return {"motion": described}

    # -- the clock ----------------------------------------------------------------------
    def _advance(self, message: Message, key: str) -> dict[str, Any]:
        f = _take(message, key, {"seconds": (int, float)}, {"world": dict})
        seconds = _seconds(f, key, self.limits.max_advance)
        if "world" in f:
            self._wait_for_world(f["world"], key)
        self._step(seconds)
        return self._advanced()

    def _lockstep(self, message: Message, key: str, query: zenoh.Query) -> None:
        """An advance of a driver of the lockstep clock: held until every active driver asked (or is idle)."""
        f = _take(
            message,
            key,
            {"seconds": (int, float), "driver": str, "since": (int, float)},
            {"world": dict, "idle": bool},
        )
        seconds, since = _seconds(f, key, self.limits.max_advance), float(f["since"])
        if not math.isfinite(since) or since < 0.0:
            raise DeviceRequestError(f"{key}: 'since' must be a simulated time (s, ≥ 0), not {since}")
        if not f["driver"]:
            raise DeviceRequestError(f"{key}: 'driver' must name the driver")
        if f.get("idle"):  # done for now: answered at once, holds nobody back
            self._drivers.idle(f["driver"])
            self._answer(query, encode({"time": self._now(), "robots": {}}), None)
            query.drop()
            return
        if "world" in f:
            self._wait_for_world(f["world"], key)
        self._drivers.ask(f["driver"], since + seconds, query)

    def _step(self, seconds: float) -> None:
        if seconds > 0.0:
            self.simulation.clock.advance(seconds)
            self.stepped += seconds

    def _advanced(self) -> dict[str, Any]:
        """The reply to an advance (the time and every robot's state), also published for followers."""
        self.advances += 1
        now = self._now()
        states = {robot: self._state(robot) for robot in self.robots}
        clock = self._clock_publisher
        if clock is not None and clock.matching_status:  # encoded only when someone follows
            clock.put(b"", attachment=encode({"time": now})[0])
        for robot, state in states.items():
            publisher = self._state_publishers.get(robot)
            if publisher is not None and publisher.matching_status:
                publisher.put(b"", attachment=encode({"time": now, "state": state})[0])
        return {"time": now, "robots": states}

    def _wait_for_world(self, world: dict[str, Any], key: str) -> None:
        """Wait until the followed world holds the version the client read (see the module docstring)."""
        f = fields(world, f"{key} 'world'", {"epoch": str, "revision": int})
        replica = self.follows
        if replica is None:
            raise DeviceRequestError(
                f"{key}: this simulation follows no world-model server, so it cannot wait for world version "
                f"{f['revision']} (serve it with --wm, or run the task without --wm)"
            )
        if f["epoch"] != replica.epoch:
            raise DeviceRequestError(
                f"{key}: the task's world (epoch {f['epoch']}) is not the world this simulation follows "
                f"({replica.client.address}, epoch {replica.epoch})"
            )
        if replica.revision < f["revision"]:
            replica._wait_for(f["epoch"], f["revision"])
        if replica.revision < f["revision"]:
            deadline = time.monotonic() + self.limits.world_wait
            while replica.revision < f["revision"] and time.monotonic() < deadline:
                replica.sync()
                time.sleep(0.01)
        if replica.revision < f["revision"]:
            raise DeviceError(
                f"the simulation's world model is at version {replica.revision}, behind the task's "
                f"{f['revision']}, after {self.limits.world_wait:g} s"
            )

    # -- device operations: ``(robot, device, message, key)`` → (reply fields, reply arrays) ---------
    def _execute(self, robot: str, arm: Arm, message: Message, key: str) -> tuple[dict[str, Any], dict]:
        f = _take(message, key, {"trajectory": dict}, {"tracking_tolerance": (int, float)})
        trajectory = build(JointTrajectory, f["trajectory"], message.arrays, f"{key} trajectory")
        tolerance = float(f.get("tracking_tolerance", 0.05))
        return self._started(robot, arm.execute(trajectory, tracking_tolerance=tolerance)), {}

    def _stop(self, robot: str, device: Device, message: Message, key: str) -> tuple[dict[str, Any], dict]:
        _take(message, key)
        stop = getattr(device, "stop", None)
        if stop is None:
            raise DeviceError(f"the {device.kind} '{device.name}' cannot stop")
        stop()
        return {}, {}

    def _open(self, robot: str, gripper: Gripper, message: Message, key: str) -> tuple[dict[str, Any], dict]:
        f = _take(message, key, optional={"width": (int, float)})
        width = f.get("width")
        return self._started(robot, gripper.open(None if width is None else float(width))), {}

    def _close(self, robot: str, gripper: Gripper, message: Message, key: str) -> tuple[dict[str, Any], dict]:
        f = _take(message, key, optional={"force": (int, float)})
        return self._started(robot, gripper.close(float(f.get("force", 40.0)))), {}

    def _go_to(self, robot: str, base: MobileBase, message: Message, key: str) -> tuple[dict[str, Any], dict]:
        f = _take(message, key, {"pose": list})
        return self._started(robot, base.go_to(pose_from(f["pose"], f"{key} 'pose'"))), {}

    def _follow_path(self, robot: str, base: MobileBase, message: Message, key: str) -> tuple[dict[str, Any], dict]:
        f = _take(message, key, {"poses": list})
        poses = [pose_from(p, f"{key} 'poses'[{i}]") for i, p in enumerate(f["poses"])]
        return self._started(robot, base.follow_path(poses)), {}

    def _capture(self, robot: str, camera: RGBDCamera, message: Message, key: str) -> tuple[dict[str, Any], dict]:
        _take(message, key)
        arrays: dict[str, Any] = {}
        frame = fields_of(camera.capture(), arrays, "frame.")
        return {"frame": frame}, arrays

    def _ask(self, robot: str, operator: Operator, message: Message, key: str) -> tuple[dict[str, Any], dict]:
        f = _take(message, key, {"report": dict})
        report = build(OperatorReport, f["report"], {}, f"{key} report")
        answer = operator.ask(report)
        if answer not in Operator.ANSWERS:
            raise DeviceError(f"the operator '{operator.name}' answered {answer!r}, not one of {Operator.ANSWERS}")
        return {"answer": answer}, {}

    def _model(self, robot: str, arm: Arm, message: Message, key: str) -> tuple[dict[str, Any], dict]:
        """The arm's URDF (``{}``) or one of the mesh files it references (``{"file": path}``), as bytes."""
        f = _take(message, key, optional={"file": str})
        model = self._arm_model(robot, arm.name, arm)
        if "file" not in f:
            return {"file": model.name, "path": str(model.path), "sha256": model.sha256, "meshes": model.meshes}, {
                "bytes": _bytes_array(model.path.read_bytes())
            }
        if f["file"] not in model.meshes:
            raise DeviceRequestError(f"{key}: '{f['file']}' is not a file the model of '{arm.name}' references")
        return {"file": f["file"]}, {"bytes": _bytes_array(Path(f["file"]).read_bytes())}

    def _arm_model(self, robot: str, name: str, arm: Arm) -> _ArmModel:
        found = self._models.get((robot, name))
        if found is None:
            found = self._models[(robot, name)] = _ArmModel.of(Path(arm.model_path))
        return found


@dataclass(frozen=True)
class _ArmModel:
    """An arm's URDF as served: its path, content hash, and the mesh files it references."""

    path: Path
    name: str
    sha256: str
    meshes: list[str]

    @classmethod
    def of(cls, path: Path) -> _ArmModel:
        data = path.read_bytes()
        meshes = []
        try:
            for mesh in ET.fromstring(data).iter("mesh"):
                filename = mesh.get("filename", "").removeprefix("file://")
                if filename and Path(filename).is_absolute() and Path(filename).is_file() and filename not in meshes:
                    meshes.append(filename)
        except ET.ParseError as exc:
            raise DeviceError(f"the arm model {path} is not valid XML: {exc}") from None
        return cls(path, path.name, hashlib.sha256(data).hexdigest(), meshes)


def _seconds(f: Mapping[str, Any], key: str, most: float) -> float:
    seconds = float(f["seconds"])
    if not math.isfinite(seconds) or not 0.0 <= seconds <= most:
        raise DeviceRequestError(f"{key}: 'seconds' must be in [0, {most:g}], not {seconds}")
    return seconds


def _bytes_array(data: bytes) -> np.ndarray:
    return np.frombuffer(data, dtype=np.uint8)


def _motion_fields(motion: Motion) -> dict[str, Any]:
    return fields_of(motion, {})


def _take(
    message: Message,
    key: str,
    required: Mapping[str, type | tuple[type, ...]] | None = None,
    optional: Mapping[str, type | tuple[type, ...]] | None = None,
) -> dict[str, Any]:
    """The header's fields, checked (unknown, missing and mistyped ones named); no arrays unless asked for."""
    try:
        return fields({"format": 1, **message.header}, key, required, optional)
    except RequestError as exc:
        raise DeviceRequestError(str(exc)) from None


def _error_kind(exc: BaseException) -> tuple[str, str]:
    """The error reply's ``(type, message)`` for an exception raised while serving."""
    if isinstance(exc, DeviceRequestError | RequestError):
        return "request", str(exc)
    if isinstance(exc, SkirosError):  # a DeviceError, or what the simulation raised of its own (world, …)
        return "device", str(exc)
    if isinstance(exc, ValueError):  # a device refused its input (a malformed trajectory): as a driver raises it
        return "value", str(exc)
    return "internal", f"{type(exc).__name__}: {exc}"
