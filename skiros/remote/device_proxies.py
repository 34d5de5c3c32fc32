"""Device proxies: the devices of a simulation served in another process, behind the same interfaces.

:class:`RemoteSimulation` connects to a device server (``skiros sim serve``, :mod:`skiros.remote.device_server`)
and is a :class:`~skiros.device.simulation.Simulation` like a local one: a clock to tick on and a
:class:`~skiros.device.manager.DeviceManager` of proxies — :class:`ArmProxy`, :class:`GripperProxy`,
:class:`CameraProxy`, :class:`BaseProxy`, :class:`OperatorProxy` — that implement
:mod:`skiros.device.interfaces`, so the primitives of this process drive them exactly as they drive
a real robot's drivers.

* **Commands** (execute a trajectory, open or close, drive, capture, ask the operator) are
  requests; a command returns its :class:`~skiros.device.interfaces.Motion` handle at once, and
  the proxies update it in place from the states that follow, as a local device does while the
  physics steps.
* **Readings** (joint positions, gripper width, force and sensed grasp, base pose, camera pose)
  are answered from the robot's last state, which every reply carries — the state right after
  that request, so a reading here is the reading an in-process device would give at that moment.
* **Time**: the clock (:class:`RemoteSimClock`) is a proxy of the served clock. The process that
  ticks *drives* it: each ``advance`` is one request that steps the server's physics and brings
  back the new time and every robot's state. Other processes *follow* it (``drive=False``): their
  clock reads the published time, and ``wait`` blocks until the served time has moved that far.

Every request has a timeout: a server that is gone, hangs or is unreachable is a
:class:`~skiros.remote.errors.SimulationUnavailableError` (a ``DeviceError``), and the motions in
progress fail with "the simulation server went away" when its liveliness token disappears.
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
import threading
import time
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import zenoh

from skiros.core.clock import SimClock
from skiros.device.interfaces import (
    Arm,
    CameraIntrinsics,
    Gripper,
    JointTrajectory,
    MobileBase,
    Motion,
    MotionStatus,
    Operator,
    OperatorReport,
    RGBDCamera,
    RGBDFrame,
)
from skiros.device.manager import Device, DeviceError, DeviceManager
from skiros.remote.device_payloads import Message, build, decode, encode, fields_of, pose_from, pose_to_list, read_error
from skiros.remote.errors import (
    ConfigurationError,
    DeviceAccessError,
    DeviceLinkError,
    DeviceRequestError,
    ServerUnavailableError,
    SimulationUnavailableError,
)
from skiros.remote.keys import SimKeys, WorldAddress
from skiros.remote.replica import RemoteWorldModel
from skiros.remote.session import client_config, open_session
from skiros.task.task_file import Task
from skiros.world import namespaces as ns
from skiros.world.pose import Pose
from skiros.world.world_model import WorldModel

log = logging.getLogger(__name__)

#: seconds any device request may take (captures and the operator have their own)
DEFAULT_TIMEOUT = 5.0
DEFAULT_CAPTURE_TIMEOUT = 30.0
#: a person may take a while to answer; the robot waits that long at most
DEFAULT_OPERATOR_TIMEOUT = 600.0
#: an advance may take this many wall seconds per simulated second on top of the timeout
ADVANCE_WALL_PER_SIM_SECOND = 20.0
#: how long an advance of a shared clock may wait for the other drivers, on top (s; longer than the
#: device server waits for a silent driver, DeviceServerLimits.driver_silence)
LOCKSTEP_WAIT = 10.0
GONE = "the simulation server went away"


class DeviceLink:
    """One Zenoh session to the device server of a world: requests with timeouts, typed errors."""

    def __init__(
        self,
        address: WorldAddress | str,
        *,
        timeout: float = DEFAULT_TIMEOUT,
        zenoh_config: str | os.PathLike[str] | None = None,
    ) -> None:
        self.address = address if isinstance(address, WorldAddress) else WorldAddress.parse(address)
        self.keys = SimKeys(self.address.world)
        self.timeout = timeout
        try:
            self.session = open_session(client_config(self.address, extra=zenoh_config), self._where)
        except ServerUnavailableError as exc:
            raise SimulationUnavailableError(str(exc)) from None

    @property
    def _where(self) -> str:
        return f"the simulation of world '{self.address.world}' at {self.address.endpoint}"

    def request(
        self,
        key: str,
        header: Mapping[str, Any] | None = None,
        arrays: Mapping[str, np.ndarray] | None = None,
        *,
        what: str,
        timeout: float | None = None,
    ) -> Message:
        """Send one request; the reply, or the server's error raised as the device would raise it."""
        timeout = self.timeout if timeout is None else timeout
        attachment, payload = encode(header or {}, arrays)
        start = time.monotonic()
        try:
            replies = self.session.get(key, payload=payload, attachment=attachment, timeout=timeout)
        except zenoh.ZError as exc:
            raise SimulationUnavailableError(f"{what}: cannot send to {self._where}: {exc}") from None
        for reply in replies:
            if reply.ok is not None:
                sample = reply.ok
                extra = sample.attachment
                return decode(
                    extra.to_bytes() if extra is not None else None, sample.payload.to_bytes(), f"reply to {what}"
                )
            error = reply.err.payload.to_bytes()  # type: ignore[union-attr]
            if error == b"Timeout":  # Zenoh's own reply when the timeout expires
                break
            _raise(error, what)
        if time.monotonic() - start >= timeout * 0.9:
            raise SimulationUnavailableError(
                f"{what}: no answer from {self._where} within {timeout:g} s (the server is gone, hangs or is overloaded)"
            )
        if key != self.keys.info and self._answers_info():
            user = f"user '{self.address.user}'" if self.address.user else "this client"
            raise DeviceAccessError(
                f"{what}: the server's access control refused it: {user} has read-only access to {self._where} "
                "(nothing was driven)"
            )
        raise SimulationUnavailableError(f"{what}: no simulation answers for {self._where} (not running, or gone)")

    def _answers_info(self) -> bool:
        """True if the server answers ``info``: then a request it left unanswered was dropped by its access control."""
        try:
            self.request(self.keys.info, what="info", timeout=min(self.timeout, 1.0))
        except DeviceLinkError:
            return False
        return True

    def watch(self, callback: Callable[[bool], None]) -> Any:
        """Call ``callback(True)`` when the server's token appears (now, if it is there) and ``False`` when it goes."""

        def on_token(sample: zenoh.Sample) -> None:
            try:
                callback(sample.kind == zenoh.SampleKind.PUT)
            except Exception:  # a callback must not kill Zenoh's thread
                log.exception("device server watcher failed")

        return self.session.liveliness().declare_subscriber(self.keys.alive, on_token, history=True)

    def subscribe(self, key: str, callback: Callable[[Message], None]) -> Any:
        """Receive the server's publications on ``key`` (their headers, decoded)."""

        def on_sample(sample: zenoh.Sample) -> None:
            try:
                extra = sample.attachment
                callback(decode(extra.to_bytes() if extra is not None else None, sample.payload.to_bytes(), key))
            except Exception:
                log.exception("cannot read a publication on %s", key)

        return self.session.declare_subscriber(key, on_sample)

    def close(self) -> None:
        if not self.session.is_closed():
            self.session.close()


def _raise(error: bytes, what: str) -> None:
    kind, message = read_error(error)
    if kind == "request":
        raise DeviceRequestError(f"{what}: {message}")
    if kind == "device":
        raise DeviceError(message)
    if kind == "value":
        raise ValueError(message)
    raise DeviceLinkError(f"{what}: the simulation failed: {message}")


class RobotLink:
    """The link of one robot's proxies: its requests, and its last state (readings and motions in progress)."""

    def __init__(self, link: DeviceLink, robot: str, state: Mapping[str, Any]) -> None:
        self.link, self.robot = link, robot
        self._lock = threading.Lock()
        self._readings: dict[str, dict[str, Any]] = {}
        self._motions: dict[int, Motion] = {}
        self.apply(state)

    def reading(self, device: str, name: str) -> Any:
        with self._lock:
            try:
                return self._readings[device][name]
            except KeyError:
                raise DeviceLinkError(f"the simulation sent no '{name}' of device '{device}'") from None

    def apply(self, state: Mapping[str, Any]) -> None:
        """Take a state from a reply or a publication: readings replaced, tracked motions updated in place."""
        with self._lock:
            devices = state.get("devices", {})
            if isinstance(devices, dict):
                self._readings.update(devices)
            for key, update in (state.get("motions") or {}).items():
                motion = self._motions.get(int(key))
                if motion is None or not isinstance(update, dict):
                    continue
                _update(motion, update)
                if motion.done:
                    del self._motions[int(key)]

    def command(
        self,
        device: str,
        operation: str,
        header: Mapping[str, Any] | None = None,
        arrays: Mapping[str, np.ndarray] | None = None,
        *,
        timeout: float | None = None,
    ) -> Message:
        """One device request; the robot's state in the reply is applied before it returns."""
        key = self.link.keys.device(self.robot, device, operation)
        reply = self.link.request(key, header, arrays, what=f"{operation} on {self.robot}/{device}", timeout=timeout)
        state = reply.header.get("state")
        if isinstance(state, dict):
            self.apply(state)
        return reply

    def motion(self, reply: Message) -> Motion:
        """The motion a command started: tracked until it is done."""
        described = dict(reply.header.get("motion") or {})
        motion_id = described.pop("id", None)
        motion = build(Motion, described, {}, "motion")
        if motion_id is not None and not motion.done:
            with self._lock:
                self._motions[int(motion_id)] = motion
        return motion

    def lost(self, message: str = GONE) -> None:
        """The server went away: every motion in progress fails."""
        with self._lock:
            for motion in self._motions.values():
                motion.status, motion.message = MotionStatus.FAILED, message
            self._motions.clear()


def _update(motion: Motion, update: Mapping[str, Any]) -> None:
    fresh = build(Motion, dict(update), {}, "motion")
    motion.status, motion.message = fresh.status, fresh.message
    motion.progress, motion.max_tracking_error = fresh.progress, fresh.max_tracking_error


# -- the proxies ---------------------------------------------------------------------------------
class ArmProxy(Arm):
    """An Arm served by a device server; ``model_path`` is a local copy of the served URDF (meshes included
    when this machine lacks them), fetched on first use."""

    def __init__(
        self, name: str, robot: RobotLink, description: Mapping[str, Any], *, cache_dir: Path | None = None
    ) -> None:
        super().__init__(name)
        self._robot = robot
        self._joint_names = tuple(str(n) for n in description.get("joint_names", ()))
        self._model = dict(description.get("model") or {})
        self._model_path: str | None = None
        self._cache_dir = cache_dir

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._joint_names

    @property
    def model_path(self) -> str:
        if self._model_path is None:
            self._model_path = str(fetch_model(self._robot, self.name, self._cache_dir))
        return self._model_path

    def joint_positions(self) -> np.ndarray:
        return np.array(self._robot.reading(self.name, "positions"), dtype=float)

    def execute(self, trajectory: JointTrajectory, *, tracking_tolerance: float = 0.05) -> Motion:
        arrays: dict[str, np.ndarray] = {}
        sent = JointTrajectory(
            tuple(trajectory.joint_names),
            np.asarray(trajectory.times, dtype=float),
            np.asarray(trajectory.positions, dtype=float),
            None if trajectory.velocities is None else np.asarray(trajectory.velocities, dtype=float),
            None if trajectory.accelerations is None else np.asarray(trajectory.accelerations, dtype=float),
        )
        header = {"trajectory": fields_of(sent, arrays, "trajectory."), "tracking_tolerance": float(tracking_tolerance)}
        return self._robot.motion(self._robot.command(self.name, "execute", header, arrays))

    def stop(self) -> None:
        self._robot.command(self.name, "stop")


class GripperProxy(Gripper):
    """A Gripper served by a device server."""

    def __init__(self, name: str, robot: RobotLink) -> None:
        super().__init__(name)
        self._robot = robot

    def open(self, width: float | None = None) -> Motion:
        header = {} if width is None else {"width": float(width)}
        return self._robot.motion(self._robot.command(self.name, "open", header))

    def close(self, force: float = 40.0) -> Motion:
        return self._robot.motion(self._robot.command(self.name, "close", {"force": float(force)}))

    def width(self) -> float:
        return float(self._robot.reading(self.name, "width"))

    def force(self) -> float:
        return float(self._robot.reading(self.name, "force"))

    def grasp_detected(self) -> bool:
        return bool(self._robot.reading(self.name, "grasp"))


class CameraProxy(RGBDCamera):
    """An RGB-D camera served by a device server: captures arrive as raw image bytes."""

    def __init__(
        self, name: str, robot: RobotLink, description: Mapping[str, Any], *, timeout: float = DEFAULT_CAPTURE_TIMEOUT
    ) -> None:
        super().__init__(name)
        self._robot = robot
        self._intrinsics = build(CameraIntrinsics, description.get("intrinsics"), {}, f"intrinsics of {name}")
        self.timeout = timeout

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intrinsics

    def extrinsics(self) -> Pose:
        return pose_from(self._robot.reading(self.name, "extrinsics"), f"extrinsics of {self.name}")

    def capture(self) -> RGBDFrame:
        reply = self._robot.command(self.name, "capture", timeout=self.timeout)
        return build(RGBDFrame, reply.header.get("frame"), reply.arrays, f"frame of {self.name}")


class BaseProxy(MobileBase):
    """A mobile base served by a device server."""

    def __init__(self, name: str, robot: RobotLink) -> None:
        super().__init__(name)
        self._robot = robot

    def pose(self) -> Pose:
        return pose_from(self._robot.reading(self.name, "pose"), f"pose of {self.name}")

    def go_to(self, pose: Pose) -> Motion:
        return self._robot.motion(self._robot.command(self.name, "go_to", {"pose": pose_to_list(pose)}))

    def follow_path(self, poses: list[Pose]) -> Motion:
        header = {"poses": [pose_to_list(p) for p in poses]}
        return self._robot.motion(self._robot.command(self.name, "follow_path", header))

    def stop(self) -> None:
        self._robot.command(self.name, "stop")


class OperatorProxy(Operator):
    """The operator of a served simulation (a simulated person, or one at the server's console)."""

    def __init__(self, name: str, robot: RobotLink, *, timeout: float = DEFAULT_OPERATOR_TIMEOUT) -> None:
        super().__init__(name)
        self._robot = robot
        self.timeout = timeout
        #: every report made through this proxy (for the task's summary, as local operators keep them)
        self.reports: list[OperatorReport] = []

    def ask(self, report: OperatorReport) -> str:
        self.reports.append(report)
        reply = self._robot.command(self.name, "ask", {"report": fields_of(report, {})}, timeout=self.timeout)
        answer = reply.header.get("answer")
        if answer not in self.ANSWERS:
            raise DeviceLinkError(f"the operator's answer {answer!r} is not one of {', '.join(self.ANSWERS)}")
        return str(answer)


def fetch_model(robot: RobotLink, arm: str, cache_dir: Path | None = None) -> Path:
    """A local path of the served arm's URDF: the server's own file when this machine has it (same content),
    else a copy in ``cache_dir`` whose missing mesh files are fetched too."""
    reply = robot.command(arm, "model")
    f = reply.header
    data = reply.arrays["bytes"].tobytes() if "bytes" in reply.arrays else b""
    if hashlib.sha256(data).hexdigest() != f.get("sha256"):
        raise DeviceLinkError(f"the model of '{arm}' arrived damaged (its sha256 differs)")
    served = Path(str(f.get("path", "")))
    if served.is_file() and hashlib.sha256(served.read_bytes()).hexdigest() == f["sha256"]:
        return served
    folder = (cache_dir or Path(tempfile.gettempdir()) / "skiros_sim_models" / "remote") / str(f["sha256"])[:16]
    folder.mkdir(parents=True, exist_ok=True)
    root = ET.fromstring(data)
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename", "").removeprefix("file://")
        if not filename or Path(filename).is_file() or filename not in f.get("meshes", []):
            continue
        local = folder / "meshes" / f"{hashlib.sha1(filename.encode()).hexdigest()[:12]}_{Path(filename).name}"
        if not local.is_file():
            mesh_reply = robot.command(arm, "model", {"file": filename})
            local.parent.mkdir(parents=True, exist_ok=True)
            _write_atomically(local, mesh_reply.arrays["bytes"].tobytes())
        mesh.set("filename", str(local))
    out = folder / str(f.get("file") or f"{arm}.urdf")
    _write_atomically(out, ET.tostring(root, encoding="unicode").encode())
    return out


def _write_atomically(path: Path, data: bytes) -> None:
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


# -- the clock -------------------------------------------------------------------------------------
class RemoteSimClock(SimClock):
    """The served simulation's clock, as this process sees it (see the module docstring).

    Driving, ``advance(dt)`` is one request: the server steps its physics by ``dt`` and replies with
    the new time and the robots' states (passed to ``on_states``). With ``world`` (the replica the
    task runs on) the request names the world version this process holds, so a simulation that follows
    the same world applies this process's changes before it steps. ``shared`` lets other processes
    drive the same clock in lockstep (``skiros skills serve`` drives it so): the request names this
    clock as a driver and asks for the time it read plus ``dt``; the server answers once every active
    driver has asked (:mod:`skiros.remote.clock_drivers`), so no driver's computation costs simulated
    time; :meth:`idle` says this driver is done for now. Unshared (the default), an advance steps
    ``dt`` at once. Following, ``advance(dt)`` waits (at most
    ``follow_timeout`` wall seconds) until the published time has moved ``dt``.
    """

    def __init__(
        self,
        link: DeviceLink,
        start: float,
        *,
        drive: bool = True,
        world: RemoteWorldModel | None = None,
        on_states: Callable[[Mapping[str, Any]], None] = lambda states: None,
        follow_timeout: float = 30.0,
        shared: bool = False,
    ) -> None:
        super().__init__(start)
        self.link, self.drive, self.world = link, drive, world
        self.shared = shared
        #: this clock's name among the drivers of the served clock
        self.driver = uuid.uuid4().hex[:16]
        self.on_states = on_states
        self.follow_timeout = follow_timeout
        self._moved = threading.Condition()
        #: advance requests sent, and the wall seconds they took (round trip and stepping)
        self.advances = 0
        self.advance_wall_seconds = 0.0

    def now(self) -> float:
        return self._now

    def advance(self, seconds: float) -> None:
        if not seconds >= 0:
            raise ValueError(f"a clock advances by a non-negative time, not {seconds}")
        if not self.drive:
            self._follow(seconds)
            return
        header: dict[str, Any] = {"seconds": float(seconds)}
        timeout = self.link.timeout + ADVANCE_WALL_PER_SIM_SECOND * seconds
        if self.shared:  # the lockstep clock: answered once every active driver asked (or was silent too long)
            header.update(driver=self.driver, since=self._now)
            timeout += LOCKSTEP_WAIT
        world = self.world
        if world is not None and world.epoch is not None:
            header["world"] = {"epoch": world.epoch, "revision": world.revision}
        start = time.perf_counter()
        reply = self.link.request(
            self.link.keys.advance,
            header,
            what="advance the simulated clock",
            timeout=timeout,
        )
        self.advance_wall_seconds += time.perf_counter() - start
        self.advances += 1
        self._moved_to(float(reply.header["time"]))
        self.on_states(reply.header.get("robots") or {})

    def join(self) -> None:
        """Take part in a shared clock from now on (a manager about to tick a skill): the others wait for
        this driver's next advance, so its first tick's computation costs no simulated time either."""
        if self.drive and self.shared:
            self.advance(0.0)

    def idle(self) -> None:
        """Say this driver runs nothing for now, so the other drivers of a shared clock do not wait for it
        (it takes part again with its next advance); errors are logged, not raised."""
        if not (self.drive and self.shared):
            return
        try:
            self.link.request(
                self.link.keys.advance,
                {"seconds": 0.0, "driver": self.driver, "since": self._now, "idle": True},
                what="say the clock's driver is idle",
            )
        except (DeviceLinkError, DeviceError) as exc:
            log.debug("cannot say the driver %s is idle: %s", self.driver, exc)

    def _moved_to(self, now: float) -> None:
        with self._moved:
            self._now = max(self._now, now)
            self._moved.notify_all()

    def published(self, message: Message) -> None:
        """A publication of the served clock (followers only)."""
        now = message.header.get("time")
        if isinstance(now, int | float) and not isinstance(now, bool):
            self._moved_to(float(now))

    def _follow(self, seconds: float) -> None:
        target = self._now + seconds - 1e-9
        deadline = time.monotonic() + self.follow_timeout
        with self._moved:
            while self._now < target:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise SimulationUnavailableError(
                        f"the simulated clock of world '{self.link.address.world}' did not reach {target:.3f} s within "
                        f"{self.follow_timeout:g} s (it stands at {self._now:.3f} s: does a process drive it?)"
                    )
                self._moved.wait(remaining)

    def wait(self, seconds: float, stop: threading.Event | None = None) -> None:
        self.advance(seconds)


# -- the simulation --------------------------------------------------------------------------------
class RemoteSimulation:
    """A :class:`~skiros.device.simulation.Simulation` served by another process (see the module docstring).

    Build one with :meth:`connect`; :meth:`close` it when done (the server keeps running).
    """

    def __init__(
        self,
        link: DeviceLink,
        info: Mapping[str, Any],
        robot: str,
        *,
        drive: bool = True,
        world: RemoteWorldModel | None = None,
        capture_timeout: float = DEFAULT_CAPTURE_TIMEOUT,
        operator_timeout: float = DEFAULT_OPERATOR_TIMEOUT,
        cache_dir: Path | None = None,
        shared: bool = False,
    ) -> None:
        self.link = link
        self.robot = robot
        self.served = dict(info)
        described = info["robots"][robot]
        self._robot = RobotLink(link, robot, described.get("state") or {})
        self._clock = RemoteSimClock(
            link, float(info.get("time", 0.0)), drive=drive, world=world, on_states=self._states, shared=shared
        )
        devices: list[Device] = []
        for device in described.get("devices", []):
            proxy = _proxy(device, self._robot, capture_timeout, operator_timeout, cache_dir)
            if proxy is not None:
                devices.append(proxy)
        self._devices = DeviceManager(devices)
        self._entities: list[Any] = []
        if not drive:
            self._entities.append(link.subscribe(link.keys.clock, self._clock.published))
            self._entities.append(link.subscribe(link.keys.state(robot), self._published_state))
        self._entities.append(link.watch(self._presence))
        self._closed = False

    @classmethod
    def for_task(cls, address: WorldAddress | str, wm: WorldModel, task: Task, **options: Any) -> RemoteSimulation:
        """The served simulation a task runs on: the devices of the task's robot, the world's version sent
        with every advance when the simulation follows the same served world. A simulation of another
        scene, or following another world, is a ConfigurationError (nothing runs)."""
        world = wm if isinstance(wm, RemoteWorldModel) else None
        sim = cls.connect(address, robot=robot_name(wm, task), world=world, **options)
        scene = sim.source.get("scene_name")
        if not sim.served.get("follows") and task.scene is not None and scene and scene != Path(task.scene).name:
            sim.close()
            raise ConfigurationError(
                f"the simulation at {sim.link.address} simulates the scene {scene}, not the task's {Path(task.scene).name}"
            )
        return sim

    @classmethod
    def connect(
        cls,
        address: WorldAddress | str,
        *,
        robot: str | None = None,
        world: RemoteWorldModel | None = None,
        drive: bool = True,
        timeout: float = DEFAULT_TIMEOUT,
        zenoh_config: str | os.PathLike[str] | None = None,
        capture_timeout: float = DEFAULT_CAPTURE_TIMEOUT,
        operator_timeout: float = DEFAULT_OPERATOR_TIMEOUT,
        cache_dir: Path | None = None,
        shared: bool = False,
    ) -> RemoteSimulation:
        """The simulation served at ``zenoh://HOST:PORT/WORLD``, with the devices of ``robot`` (default: the
        only robot served). ``world``: the replica the task runs on (its version goes with every advance);
        ``drive=False`` follows a clock another process drives; ``shared``: drives it in lockstep with the
        other processes that do (:class:`RemoteSimClock`)."""
        link = DeviceLink(address, timeout=timeout, zenoh_config=zenoh_config)
        try:
            info = link.request(link.keys.info, what="info").header
            robots = list(info.get("robots") or {})
            if robot is None:
                if len(robots) != 1:
                    raise ConfigurationError(
                        f"{link.address}: the simulation serves robots {', '.join(robots) or '(none)'}: say which"
                    )
                robot = robots[0]
            if robot not in robots:
                raise DeviceError(
                    f"the simulation at {link.address} has no robot '{robot}' (robots: {', '.join(robots) or 'none'})"
                )
            if world is not None and info.get("follows"):
                followed = info["follows"]
                if followed.get("epoch") != world.epoch:
                    raise ConfigurationError(
                        f"the simulation at {link.address} follows the world at {followed.get('address')} "
                        f"(epoch {followed.get('epoch')}), not the one this task runs on ({world.client.address}, "
                        f"epoch {world.epoch})"
                    )
            elif world is not None:
                world = None  # the simulation has its own copy of the scene: nothing to wait for
            return cls(
                link,
                info,
                robot,
                drive=drive,
                world=world,
                capture_timeout=capture_timeout,
                operator_timeout=operator_timeout,
                cache_dir=cache_dir,
                shared=shared,
            )
        except BaseException:
            link.close()
            raise

    @property
    def clock(self) -> RemoteSimClock:
        return self._clock

    @property
    def devices(self) -> DeviceManager:
        return self._devices

    @property
    def source(self) -> dict[str, Any]:
        """What the server simulates: its scene, task file and options (to check a task agrees)."""
        return dict(self.served.get("source") or {})

    def info(self) -> dict[str, Any]:
        """The served simulation's own info (robot model, seed, …) and where it is served."""
        info = dict(self.served.get("simulation") or {})
        info.update(served=str(self.link.address), robot_element=self.robot)
        return info

    def close(self) -> None:
        """Stop following the server and close the session (the server keeps running)."""
        if self._closed:
            return
        self._closed = True
        self._clock.idle()  # the other drivers of the clock go on without this one
        for entity in self._entities:
            try:
                entity.undeclare()
            except zenoh.ZError:
                pass
        self.link.close()

    def _states(self, states: Mapping[str, Any]) -> None:
        state = states.get(self.robot)
        if isinstance(state, dict):
            self._robot.apply(state)

    def _published_state(self, message: Message) -> None:
        state = message.header.get("state")
        if isinstance(state, dict):
            self._robot.apply(state)

    def _presence(self, alive: bool) -> None:
        if not alive:
            self._robot.lost()


def robot_name(wm: WorldModel, task: Task) -> str:
    """The name a task's robot's devices are served under: the local name of the task's ``robot:``, else of
    the scene's only ``skiros:Robot``, else ``robot``."""
    if task.robot is not None:
        iri = wm.iri(task.robot)
        if not wm.exists(iri):
            raise ConfigurationError(f"robot: no element {task.robot!r} in the scene {task.scene}")
        return local_name(wm, iri)
    robots = wm.instances_of(ns.SKIROS + "Robot")
    if len(robots) > 1:
        names = ", ".join(wm.ns.compact(r) for r in robots)
        raise ConfigurationError(f"the scene has several robots ({names}): the task must name its robot:")
    return local_name(wm, robots[0]) if robots else "robot"


def local_name(wm: WorldModel, iri: str) -> str:
    """An element's name without its prefix (``:robot`` → ``robot``), as devices and robots are named."""
    return wm.ns.compact(iri).split(":", 1)[-1]


def _proxy(
    description: Mapping[str, Any],
    robot: RobotLink,
    capture_timeout: float,
    operator_timeout: float,
    cache_dir: Path | None,
) -> Device | None:
    name, interface = str(description.get("name")), description.get("interface")
    if interface == "arm":
        return ArmProxy(name, robot, description, cache_dir=cache_dir)
    if interface == "gripper":
        return GripperProxy(name, robot)
    if interface == "camera":
        return CameraProxy(name, robot, description, timeout=capture_timeout)
    if interface == "base":
        return BaseProxy(name, robot)
    if interface == "operator":
        return OperatorProxy(name, robot, timeout=operator_timeout)
    log.warning("device %s: unknown interface %r, left out", name, interface)
    return None
