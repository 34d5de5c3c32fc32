"""The tabletop world of seed 004: the truth a robot acts in, in its own PyBullet client.

:func:`build_tabletop` lays a table, the six objects of :mod:`devices.sim.tabletop_objects`
(banana, open basket, green and yellow cubes, blue cup, wooden box) at random under a seed, a
UR10 (or the Panda) with the friction gripper of :mod:`devices.sim.gripper`, a wrist camera on
the gripper and a base camera low at the robot's front, looking up at about 25° to see what the
gripper holds — both with a depth-noise model. The world's physics (masses, friction,
restitution, hollow cubes) is what :mod:`devices.sim.tabletop_objects` says and nobody tells
the robot; the robot's own twin lives in a separate client (:mod:`devices.sim.sandbox`).

Skills and primitives reach this world only through its devices (``world.devices``); the true
poses are for scoring (:mod:`devices.sim.tabletop_scoring`), never for the robot.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from devices.sim.arm import SimArm
from devices.sim.camera import SimRGBDCamera, look_at
from devices.sim.gripper import SimGripper
from devices.sim.noise import DepthNoise
from devices.sim.quiet import quiet_output
from devices.sim.robot import RobotBody, build_urdf, robot_spec
from devices.sim.sandbox import body_origin_pose, create_compound
from devices.sim.tabletop_objects import OBJECTS, TrueObject, draw, placed, random_layout, table_spec
from devices.sim.world import PhysicsClock, StepListener, from_bullet
from skiros.device.interfaces import CameraIntrinsics, Motion
from skiros.device.manager import DeviceManager
from skiros.world.pose import Pose

#: the table top is the world's z = 0; the robot stands on it at the origin, facing +x
TABLE_TOP = 0.0
#: where objects are laid: x from, x to, y from, y to (m)
OBJECT_REGION = (0.42, 0.98, -0.46, 0.46)
#: the wrist camera on the gripper: beside the flange (off the fingers' closing axis), looking along the tool's z
WRIST_CAMERA_OFFSET = Pose((0.065, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
WRIST_INTRINSICS = CameraIntrinsics(640, 480, 460.0, 460.0, 319.5, 239.5, 0.05, 3.0)
#: the base camera: low at the robot's front, 25-odd degrees up towards the presentation pose
BASE_CAMERA_EYE = (0.24, 0.0, 0.07)
PRESENTATION_POINT = (0.60, 0.0, 0.25)
BASE_INTRINSICS = CameraIntrinsics(424, 240, 300.0, 300.0, 211.5, 119.5, 0.05, 3.0)


class _Client:
    """What a camera needs of a world: its pybullet client id and the time."""

    def __init__(self, world: TabletopWorld) -> None:
        self._world = world

    @property
    def client(self) -> int:
        return self._world.client

    @property
    def time(self) -> float:
        return self._world.time


class TabletopWorld:
    """A deterministic PyBullet world of a table, six objects and a robot with two cameras.

    It offers what :class:`devices.sim.arm.SimArm`, :class:`devices.sim.gripper.SimGripper`
    and :class:`devices.sim.world.PhysicsClock` need of a world (``bc``, ``lock``, ``time``,
    ``time_step``, ``step``, ``add_listener``, ``element_of``), without a world model: the robot
    knows this scene only from its cameras.
    """

    def __init__(
        self,
        seed: int = 0,
        *,
        robot: str = "ur10",
        noise: DepthNoise | None = None,
        time_step: float = 1.0 / 240.0,
        objects: tuple[str, ...] = tuple(OBJECTS),
        varied: bool = True,
    ) -> None:
        """``varied``: the objects' sizes and bounce drawn per seed
        (:data:`devices.sim.tabletop_objects.VARIATION`), else all as made (the scenes before
        2026-12-17's issue 19 work); the layout is the seed's either way."""
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.time_step = time_step
        with quiet_output():
            self.bc = BulletClient(connection_mode=p.DIRECT)
        self.client: int = self.bc._client
        self.bc.setPhysicsEngineParameter(
            fixedTimeStep=time_step, numSolverIterations=100, deterministicOverlappingPairs=1
        )
        self.bc.setGravity(0.0, 0.0, -9.81)
        self.steps = 0
        self.lock = threading.RLock()
        self._listeners: list[StepListener] = []
        self._saved: dict[int, tuple] = {}
        self.wm = None  # no world model: SimArm names unknown bodies by id
        table = table_spec((0.76, 0.0, TABLE_TOP - 0.03), (0.6, 0.9, 0.03))  # the robot stands beside it
        self.table = create_compound(self.bc, table)
        self._names: dict[int, str] = {self.table: "table"}
        #: the true objects (scoring only): name → (object, body id)
        self.objects: dict[str, TrueObject] = {}
        self.bodies: dict[str, int] = {}
        layout = random_layout(self.rng, OBJECT_REGION, objects)
        # a stream of its own, so that a seed's layout is the same with and without variation
        variation = np.random.default_rng((seed, 4)) if varied else None
        for name, (x, y, yaw, flip) in layout.items():
            obj = placed(draw(name, variation), x, y, yaw, TABLE_TOP, flip)
            body = create_compound(self.bc, obj.spec)
            self.objects[name], self.bodies[name] = obj, body
            self._names[body] = name
        spec = robot_spec(robot)
        self.robot = RobotBody(self.bc, spec, build_urdf(spec), ((0.0, 0.0, TABLE_TOP), (0.0, 0.0, 0.0, 1.0)))
        self._names[self.robot.id] = spec.name
        self.gripper = SimGripper("gripper", self, self.robot, grasp_mode="friction")  # type: ignore[arg-type]
        self.arm = SimArm(spec.name, self, self.robot, held_bodies=self.gripper.held_bodies)  # type: ignore[arg-type]
        noise = noise if noise is not None else DepthNoise.realsense_d435()
        view = _Client(self)
        self.wrist_camera = SimRGBDCamera(
            view, "wrist_camera", self._wrist_mount(), WRIST_INTRINSICS, noise, seed * 1000 + 1, clock=lambda: self.time
        )
        base_pose = look_at(BASE_CAMERA_EYE, PRESENTATION_POINT)
        self.base_camera = SimRGBDCamera(
            view, "base_camera", lambda: base_pose, BASE_INTRINSICS, noise, seed * 1000 + 2, clock=lambda: self.time
        )
        self.devices = DeviceManager([self.arm, self.gripper, self.wrist_camera, self.base_camera])
        self.clock = PhysicsClock(self)  # type: ignore[arg-type]
        self.step(round(0.5 / time_step))  # let everything settle on the table

    # -- what the devices need ------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.steps * self.time_step

    def add_listener(self, listener: StepListener) -> None:
        self._listeners.append(listener)

    def element_of(self, body: int) -> str | None:
        return None

    def body_name(self, body: int) -> str:
        return self._names.get(body, f"body {body}")

    def step(self, n: int = 1) -> None:
        with self.lock:
            for _ in range(n):
                t = self.time
                for listener in self._listeners:
                    listener.before_step(t)
                self.bc.stepSimulation()
                self.steps += 1
                t = self.time
                for listener in self._listeners:
                    listener.after_step(t)

    def run_until(self, motion: Motion, timeout: float = 15.0, dt: float = 1.0 / 60.0) -> Motion:
        """Advance the clock until ``motion`` is done or ``timeout`` simulated seconds passed."""
        t_end = self.clock.now() + timeout
        while not motion.done and self.clock.now() < t_end:
            self.clock.advance(dt)
        return motion

    def wait(self, seconds: float) -> None:
        self.clock.advance(seconds)

    def _wrist_mount(self) -> Callable[[], Pose]:
        link = self.robot.spec.gripper_link

        def on_gripper() -> Pose:
            return from_bullet(*self.robot.link_pose(link)) * WRIST_CAMERA_OFFSET

        return on_gripper

    # -- ground truth, for scoring only -------------------------------------------------
    def true_pose(self, name: str) -> Pose:
        """The true pose of an object's frame (scoring and tests only)."""
        return body_origin_pose(self.bc, self.bodies[name], self.objects[name].spec)

    def robot_base(self) -> Pose:
        pos, orn = self.bc.getBasePositionAndOrientation(self.robot.id)
        return from_bullet(pos, orn)

    def held_object(self) -> str | None:
        """The object the gripper holds, if any (scoring only)."""
        held = self.gripper.held_bodies()
        for name, body in self.bodies.items():
            if body in held:
                return name
        return None

    def save_state(self) -> int:
        """Remember the whole world — physics, and the arm's and gripper's commands — so that an
        experiment can run several methods from one moment of one trial (benchmarks only)."""
        with self.lock:
            handle = self.bc.saveState()
            g, a = self.gripper, self.arm
            self._saved[handle] = (self.steps, g._command, g._grasped, g._force, a._hold.copy())
            return handle

    def restore_state(self, handle: int) -> None:
        """Return to a :meth:`save_state` (the arm holding still where it was, the gripper
        driving its fingers as it did)."""
        with self.lock:
            self.bc.restoreState(handle)
            steps, command, grasped, force, hold = self._saved[handle]
            self.steps = steps
            g, a = self.gripper, self.arm
            g._command, g._grasped = command, grasped
            g._drive(command.target if command is not None else g.open_position, force)
            a._active = None
            a._hold = hold.copy()
            a._command(a._hold, np.zeros(len(a._hold)))

    def move_object(self, name: str, pose: Pose) -> None:
        """Put an object somewhere (test set-up only; a robot cannot do this)."""
        spec = self.objects[name].spec
        from devices.sim.sandbox import set_origin_pose

        set_origin_pose(self.bc, self.bodies[name], spec, pose)

    def close(self) -> None:
        if self.bc._client >= 0:
            self.bc.disconnect()
            self.bc._client = -1


@dataclass(frozen=True)
class TabletopInfo:
    """What a run states about its world: seed, robot and the objects' names."""

    seed: int
    robot: str
    objects: tuple[str, ...]


class TabletopSimulation:
    """The tabletop world and the robot's physics sandbox as one :class:`skiros.device.simulation.Simulation`:
    the world's clock drives the ticks; the devices are the robot's and the sandbox."""

    def __init__(self, seed: int = 0, *, robot: str = "ur10") -> None:
        from devices.sim.sandbox import SimPhysicsSandbox

        self.world = TabletopWorld(seed, robot=robot)
        self.sandbox = SimPhysicsSandbox()
        self.devices = DeviceManager([*(self.world.devices.get(n) for n in self.world.devices.names()), self.sandbox])
        self.clock = self.world.clock

    def info(self) -> dict[str, object]:
        return {
            "backend": "tabletop",
            "seed": self.world.seed,
            "robot": self.world.robot.spec.name,
            "objects": sorted(self.world.objects),
        }

    def close(self) -> None:
        self.sandbox.release()
        self.world.close()


def build_tabletop(seed: int = 0, *, robot: str = "ur10", noise: DepthNoise | None = None) -> TabletopWorld:
    """The tabletop world of trial ``seed``: objects at random, the robot at home."""
    return TabletopWorld(seed, robot=robot, noise=noise)


def presentation_camera_pose() -> Pose:
    """The base camera's optical frame (fixed)."""
    return look_at(BASE_CAMERA_EYE, PRESENTATION_POINT)


def angle_between(a: np.ndarray, b: np.ndarray) -> float:
    return float(math.acos(float(np.clip(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))))


__all__ = ["OBJECT_REGION", "TABLE_TOP", "TabletopInfo", "TabletopSimulation", "TabletopWorld", "build_tabletop"]
