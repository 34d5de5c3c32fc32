"""A fleet hall: several mobile manipulators in one PyBullet world (issue 13, "two robots, one world").

:func:`build_hall_sim` simulates every ``skiros:Robot`` of a world model in one
:class:`~devices.sim.world.SimWorld`:
each robot's arm (a UR10 with the parallel gripper by default) at its arm element's pose, its
gripper, its mobile base carrying what is mounted on it, and its cameras — as
:func:`devices.sim.build_sim` does for one robot — plus the pallet load every robot draws from.
Devices are named after their elements, so the robots' elements must have names of their own
(``:ur10_a``, ``:ur10_b``…); :meth:`SimHall.robot_devices` splits them per robot (the robot's
local name → its devices), which is how ``skiros sim serve`` serves each robot under its own key.

One physics, one clock (:class:`~devices.sim.world.PhysicsClock`): the robots meet as bodies — an arm stops on
contact with the other robot's arm, a base stops when it touches the other robot's chassis (a
static obstacle to it) — and every camera renders whatever is in view, the other robot too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from devices.sim import (
    ARM,
    GRIPPER,
    KINECT_V1,
    MOBILE_BASE,
    RGBD_CAMERA,
    ROBOT,
    SimRobot,
    _load_pallets,
    _local,
    arm_devices,
    base_device,
    camera_devices_of,
)
from devices.sim.base import SimMobileBase
from devices.sim.camera import SimRGBDCamera
from devices.sim.noise import DepthNoise
from devices.sim.robot import SimModelError, build_urdf, robot_spec
from devices.sim.world import PhysicsClock, SimWorld
from skiros.device.interfaces import CameraIntrinsics
from skiros.device.manager import Device, DeviceManager
from skiros.world import WorldModel

__all__ = ["SimHall", "build_hall_sim"]


@dataclass
class SimHall:
    """Several simulated robots in one world: the world, its one clock, every robot's devices."""

    world: SimWorld
    clock: PhysicsClock
    #: robot element IRI → its simulated robot (world and clock shared)
    robots: dict[str, SimRobot]
    devices: DeviceManager
    #: the loaded pallets' ground truth (:mod:`devices.sim.pallet_load`), for scoring only
    pallet_parts: list[Any] = field(default_factory=list)

    def robot_devices(self) -> dict[str, DeviceManager]:
        """Robot local name → its devices (``skiros sim serve`` serves each robot under its name)."""
        return {_local(self.world.wm, iri): robot.devices for iri, robot in self.robots.items()}

    def info(self) -> dict[str, Any]:
        """What is simulated, for the trace: the robots, their model, the seed."""
        models = {r.spec.name for r in self.robots.values() if r.spec is not None}
        return {
            "hall": ", ".join(sorted(self.robot_devices())),
            "robot": ", ".join(sorted(models)),
            "seed": self.world.seed,
        }

    def close(self) -> None:
        self.world.close()


def build_hall_sim(
    wm: WorldModel,
    robot: str | None = "ur10",
    *,
    seed: int = 0,
    grasp_mode: str = "friction",
    time_step: float = 1.0 / 240.0,
    cameras: bool = True,
    camera_intrinsics: CameraIntrinsics | None = None,
    camera_noise: DepthNoise | None = KINECT_V1,
    cache_dir: str | Path | None = None,
    base_speed: float = 0.5,
    base_turn_rate: float = 1.0,
    pallet_load: list[dict[str, Any]] | None = None,
) -> SimHall:
    """Simulate every robot of ``wm`` in one world (see the module docstring).

    ``robot``: the arm model of every robot (``"ur10"``, ``"panda"``, a URDF path; None: each arm
    element's ``skiros:modelUri``). A robot without an arm, or two robots without names of their
    own for their devices, is a :class:`~devices.sim.robot.SimModelError` naming them.
    """
    from devices.sim import DEFAULT_INTRINSICS

    robots = sorted(wm.instances_of(ROBOT))
    if not robots:
        raise SimModelError("the world model has no skiros:Robot to simulate in the hall")
    world = SimWorld(wm, seed=seed, time_step=time_step, auto_sync=False)
    clock = PhysicsClock(world)
    simulated: dict[str, SimRobot] = {}
    try:
        for k, element in enumerate(robots):
            simulated[element] = _robot(
                wm,
                world,
                clock,
                element,
                robot,
                grasp_mode=grasp_mode,
                cameras=cameras,
                intrinsics=camera_intrinsics or DEFAULT_INTRINSICS,
                noise=camera_noise,
                noise_seed=world.seed * 1000 + 100 * k,
                cache_dir=cache_dir,
                base_speed=base_speed,
                base_turn_rate=base_turn_rate,
            )
        everything = DeviceManager()
        for sim in simulated.values():
            for name in sim.devices.names():
                everything.add(sim.devices.get(name))  # two devices of one name: a SimModelError below
    except Exception as exc:
        world.close()
        if isinstance(exc, SimModelError):
            raise
        raise SimModelError(f"the hall's robots cannot share one world: {exc}") from None
    world._subscription = wm.subscribe(world._on_change) if hasattr(wm, "subscribe") else None
    hall = SimHall(world, clock, simulated, everything)
    if pallet_load:
        hall.pallet_parts = _load_pallets(wm, world, pallet_load)
    return hall


def _robot(
    wm: WorldModel,
    world: SimWorld,
    clock: PhysicsClock,
    element: str,
    model: str | None,
    *,
    grasp_mode: str,
    cameras: bool,
    intrinsics: CameraIntrinsics,
    noise: DepthNoise | None,
    noise_seed: int,
    cache_dir: str | Path | None,
    base_speed: float,
    base_turn_rate: float,
) -> SimRobot:
    """One robot of the hall: its arm, gripper, base and cameras (the elements below ``element``)."""
    name = wm.ns.compact(element)
    arm_el = _inside(wm, ARM, element)
    if arm_el is None:
        raise SimModelError(f"the robot {name} has no skiros:Arm to simulate")
    if model is None:
        uri = wm.property(arm_el, "http://skiros.dev/ontology/skiros.owl#modelUri")
        if not uri:
            raise SimModelError(f"{wm.ns.compact(arm_el)} has no skiros:modelUri and no robot model was given")
        model = str(uri)
    spec = robot_spec(model)
    gripper_el = _inside(wm, GRIPPER, arm_el)
    body, arm, gripper = arm_devices(wm, world, spec, build_urdf(spec, cache_dir), arm_el, gripper_el, grasp_mode)
    devices: list[Device] = [arm, gripper]
    base: SimMobileBase | None = None
    base_el = _inside(wm, MOBILE_BASE, element)
    if base_el is not None:
        base = base_device(wm, world, base_el, element, base_speed, base_turn_rate)
        devices.append(base)
    found: dict[str, SimRGBDCamera] = {}
    if cameras:
        own = sorted(c for c in wm.instances_of(RGBD_CAMERA) if wm.is_inside(c, element))
        found = camera_devices_of(wm, world, body, own, gripper_el, element, base, intrinsics, noise, noise_seed)
        devices.extend(found.values())
    return SimRobot(world, clock, DeviceManager(devices), arm, gripper, base, found, spec)


def _inside(wm: WorldModel, cls: str, ancestor: str) -> str | None:
    """The first element of ``cls`` below ``ancestor`` in the spatial tree (sorted: reproducible)."""
    found = sorted(e for e in wm.instances_of(cls) if wm.is_inside(e, ancestor))
    return found[0] if found else None
