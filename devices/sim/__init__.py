"""Simulated devices in PyBullet: the digital twin of a world model and the robot in it.

``build_sim(wm)`` is the front door: it builds the :class:`SimWorld` from the world model,
loads the robot (UR10 with a parallel gripper, or the Franka Panda) at the arm element's
pose, and returns a :class:`SimRobot` with the :class:`PhysicsClock` (tick a skill manager
with it and the physics runs) and a skiros ``DeviceManager`` holding the arm, the gripper,
the mobile base and one RGB-D camera per ``skiros:RGBDCamera`` element (when
:mod:`devices.sim.camera` is available). Devices are named after their world-model elements
(``ur10``, ``gripper``, ``mobile_base``, ``wrist_camera``…).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from devices.sim.quiet import quiet_output

with quiet_output():  # PyBullet prints its build time on import
    import pybullet  # noqa: F401

from devices.sim.arm import SimArm
from devices.sim.base import SimMobileBase
from devices.sim.camera import SimRGBDCamera
from devices.sim.gripper import SimGripper
from devices.sim.noise import DepthNoise
from devices.sim.robot import (
    MissingModelFileError,
    RobotBody,
    RobotSpec,
    SimModelError,
    build_urdf,
    robot_spec,
)
from devices.sim.world import PhysicsClock, SimWorld, from_bullet, to_bullet
from skiros.device.interfaces import CameraIntrinsics, Motion
from skiros.device.manager import Device, DeviceManager
from skiros.world import WorldModel
from skiros.world import namespaces as ns
from skiros.world.pose import Pose

log = logging.getLogger(__name__)

ARM = ns.SKIROS + "Arm"
GRIPPER = ns.SKIROS + "Gripper"
MOBILE_BASE = ns.SKIROS + "MobileBase"
RGBD_CAMERA = ns.SKIROS + "RGBDCamera"
ROBOT = ns.SKIROS + "Robot"
KIT_PALLET = "http://skiros.dev/ontology/kitting.owl#Pallet"

#: a Kinect v1-like camera (the default depth-noise model is the Kinect v1's)
DEFAULT_INTRINSICS = CameraIntrinsics(width=640, height=480, fx=525.0, fy=525.0, cx=319.5, cy=239.5, near=0.05, far=6.0)


@dataclass
class SimRobot:
    """A simulated robot: its world, its clock and its devices."""

    world: SimWorld
    clock: PhysicsClock
    devices: DeviceManager
    arm: SimArm
    gripper: SimGripper
    base: SimMobileBase | None
    cameras: dict[str, SimRGBDCamera] = field(default_factory=dict)
    spec: RobotSpec | None = None
    #: the mock tomato plant (:mod:`devices.sim.plant`) when ``build_sim(plant=...)`` asked for one
    plant: Any = None
    #: the loaded pallet's ground truth (:mod:`devices.sim.pallet_load`), for scoring only
    pallet_parts: list[Any] = field(default_factory=list)
    #: the operator device, when ``build_sim(operator=...)`` asked for one
    operator: Any = None
    #: the injected faults' listeners (:mod:`devices.sim.faults`)
    faults: list[Any] = field(default_factory=list)

    def run_until(self, motion: Motion, timeout: float = 10.0, dt: float = 1.0 / 60.0) -> Motion:
        """Advance the clock until ``motion`` is done or ``timeout`` simulated seconds passed."""
        t_end = self.clock.now() + timeout
        while not motion.done and self.clock.now() < t_end:
            self.clock.advance(dt)
        return motion

    def gripper_pose(self) -> Pose:
        """World pose of the gripper frame (ground truth)."""
        return from_bullet(*self.arm.robot.link_pose(self.arm.robot.spec.gripper_link))

    def tcp_pose(self) -> Pose:
        """World pose of the tool centre point between the fingers (ground truth)."""
        return from_bullet(*self.arm.robot.link_pose(self.arm.robot.spec.tcp_link))

    def info(self) -> dict[str, Any]:
        """What is simulated, for the trace: the robot model, the seed and the grasp mode."""
        return {
            "robot": self.spec.name if self.spec is not None else None,
            "seed": self.world.seed,
            "grasp_mode": self.gripper.grasp_mode,
        }

    def close(self) -> None:
        self.world.close()


def _first(wm: WorldModel, cls: str, inside: str | None = None) -> str | None:
    found = wm.instances_of(cls)
    if inside is not None:
        nested = [e for e in found if wm.is_inside(e, inside)]
        found = nested or found
    return found[0] if found else None


def _local(wm: WorldModel, iri: str) -> str:
    return wm.ns.compact(iri).split(":", 1)[-1]


KINECT_V1 = DepthNoise.kinect_v1()


def build_sim(
    wm: WorldModel,
    robot: str | None = "ur10",
    *,
    seed: int = 0,
    grasp_mode: str = "friction",
    time_step: float = 1.0 / 240.0,
    cameras: bool = True,
    camera_intrinsics: CameraIntrinsics = DEFAULT_INTRINSICS,
    camera_noise: DepthNoise | None = KINECT_V1,
    cache_dir: str | Path | None = None,
    mesh_dirs: tuple[str | Path, ...] = (),
    base_speed: float = 0.5,
    base_turn_rate: float = 1.0,
    plant: dict[str, Any] | None = None,
    pallet_load: list[dict[str, Any]] | None = None,
    operator: str | None = None,
    faults: list[str] | None = None,
) -> SimRobot:
    """Build the simulation of ``wm``'s robot and scene.

    ``robot``: ``"ur10"``, ``"panda"``, a URDF path, or None for the arm element's
    ``skiros:modelUri``. ``grasp_mode``: ``"friction"`` (default) or ``"weld"`` (see
    :mod:`devices.sim.gripper`). ``camera_noise`` is handed to every camera: a
    ``devices.sim.noise.DepthNoise`` (default: the Kinect v1 model, as a real sensor would see),
    or None / ``DepthNoise.none()`` for exact depth in tests. A missing URDF or mesh raises
    :class:`MissingModelFileError` naming it. ``plant`` (e.g. ``{"situation": "2.1", "realism":
    "realistic", "spacing": 0.2}``) adds the mock tomato plant of
    :func:`devices.sim.plant.add_mock_plant` (seeded by ``seed``; a bad option or a plant the scene
    contradicts is a :class:`SimModelError`).
    ``pallet_load`` (``[{"template": "kit:alternator_model", "count": 3, "right": True,
    "pallet": ":pallet"}, ...]``) puts parts the world model does not know on a pallet
    (:func:`devices.sim.pallet_load.load_pallet`, seeded by ``seed``); ``operator`` adds the
    operator device: ``"auto"`` (:class:`~devices.sim.kitting_operator.SimKittingOperator`,
    removes reported wrong parts and full kits, says continue) or ``"console"`` (asks on the
    terminal) or ``"web"`` (a :class:`~skiros.device.prompt_operator.PromptOperator`: the monitor's page
    answers; on ``continue`` the simulated person acts as with ``auto``). ``faults`` (e.g. ``["slip_once"]``) injects :mod:`devices.sim.faults`.
    """
    arm_el = _first(wm, ARM)
    if arm_el is None:
        raise SimModelError("the world model has no skiros:Arm element to simulate")
    if robot is None:
        uri = wm.property(arm_el, ns.SKIROS + "modelUri")
        if not uri:
            raise SimModelError(f"{wm.ns.compact(arm_el)} has no skiros:modelUri and no robot was given")
        robot = str(uri)
    spec = robot_spec(robot)
    urdf = build_urdf(spec, cache_dir)
    gripper_el = _first(wm, GRIPPER, inside=arm_el)
    base_el = _first(wm, MOBILE_BASE)
    world = SimWorld(wm, seed=seed, time_step=time_step, mesh_dirs=mesh_dirs, auto_sync=False)
    body, arm, gripper = arm_devices(wm, world, spec, urdf, arm_el, gripper_el, grasp_mode)
    devices: list[Device] = [arm, gripper]

    carrier: str | None = None
    base: SimMobileBase | None = None
    if base_el is not None:
        carrier = next((a for a in wm.ancestors(base_el) if wm.is_a(a, ROBOT)), base_el)
        base = base_device(wm, world, base_el, carrier, base_speed, base_turn_rate)
        devices.append(base)

    camera_devices: dict[str, SimRGBDCamera] = {}
    if cameras:
        every = wm.instances_of(RGBD_CAMERA)  # each its own noise stream, fixed by the world's seed
        camera_devices = camera_devices_of(
            wm, world, body, every, gripper_el, carrier, base, camera_intrinsics, camera_noise, world.seed * 1000
        )
        devices.extend(camera_devices.values())
    world._subscription = wm.subscribe(world._on_change) if hasattr(wm, "subscribe") else None
    sim = SimRobot(world, PhysicsClock(world), DeviceManager(devices), arm, gripper, base, camera_devices, spec)
    if pallet_load:
        sim.pallet_parts = _load_pallets(wm, world, pallet_load)
    if operator is not None:
        sim.operator = _operator(operator, world, sim.pallet_parts)
        sim.devices.add(sim.operator)
    if faults:
        from devices.sim.faults import inject

        sim.faults = inject(sim, list(faults))
    if plant is not None:
        sim.plant = _plant(world, seed, plant, camera_devices)
    return sim


def _plant(world: SimWorld, seed: int, options: dict[str, Any], cameras: Mapping[str, Device]) -> Any:
    """The mock tomato plant of ``options`` (a ``plant:`` mapping); at the realistic level the
    cameras also report believed poses (:class:`~devices.sim.pose_noise.PoseNoise`)."""
    from devices.sim.plant import add_mock_plant
    from devices.sim.pose_noise import PoseNoise

    if not isinstance(options, dict):
        raise SimModelError(f"plant: a mapping of options (e.g. {{situation: '2.1'}}), got {options!r}")
    try:
        plant = add_mock_plant(world, seed=seed, **options)
    except (TypeError, ValueError) as exc:
        raise SimModelError(str(exc)) from None
    if plant.spec.realism == "realistic":
        for cam in cameras.values():
            if isinstance(cam, SimRGBDCamera):
                cam.set_pose_noise(PoseNoise())
    return plant


def _load_pallets(wm: WorldModel, world: SimWorld, spec: list[dict[str, Any]]) -> list[Any]:
    """Load each ``pallet_load`` entry's parts onto its pallet (default: the scene's only one)."""
    from devices.sim.pallet_load import LoadItem, load_pallet

    by_pallet: dict[str, list[LoadItem]] = {}
    for k, entry in enumerate(spec):
        if "template" not in entry:
            raise SimModelError(f"pallet_load[{k}]: needs a template (e.g. kit:alternator_model)")
        pallet = entry.get("pallet") or _first(wm, KIT_PALLET)
        if pallet is None:
            raise SimModelError("pallet_load: the scene has no kit:Pallet to load")
        item = LoadItem(str(entry["template"]), int(entry.get("count", 1)), bool(entry.get("right", True)))
        by_pallet.setdefault(wm.iri(pallet), []).append(item)
    parts: list[Any] = []
    for pallet, items in by_pallet.items():
        parts.extend(load_pallet(world, pallet, items))
    return parts


def _operator(mode: str, world: SimWorld, parts: list[Any]) -> Device:
    from devices.operators import ConsoleOperator
    from devices.sim.kitting_operator import SimKittingOperator
    from skiros.device.prompt_operator import PromptOperator

    if mode == "auto":
        return SimKittingOperator(world, parts)
    if mode == "console":
        return ConsoleOperator()
    if mode == "web":  # you answer on the monitor's page; the simulated person acts on a continue
        person = SimKittingOperator(world, parts)
        return PromptOperator(on_answer=lambda report, answer: person.act(report) if answer == "continue" else None)
    raise SimModelError(f"unknown operator '{mode}' (use auto, console or web)")


def arm_devices(
    wm: WorldModel,
    world: SimWorld,
    spec: Any,
    urdf: Path,
    arm_el: str,
    gripper_el: str | None,
    grasp_mode: str,
) -> tuple[RobotBody, SimArm, SimGripper]:
    """The arm element's robot body in ``world`` (at its pose), with its arm and gripper devices."""
    world.skip.add(arm_el)
    body = RobotBody(world.bc, spec, urdf, to_bullet(wm.pose_of(arm_el)))
    world.register(arm_el, body.id)
    gripper = SimGripper(_local(wm, gripper_el) if gripper_el else "gripper", world, body, grasp_mode=grasp_mode)
    return body, SimArm(_local(wm, arm_el), world, body, held_bodies=gripper.held_bodies), gripper


def base_device(
    wm: WorldModel, world: SimWorld, base_el: str, carrier: str, max_speed: float, max_turn_rate: float
) -> SimMobileBase:
    """The mobile base ``base_el``, carrying every simulated body inside ``carrier`` (its robot)."""
    carried = {e for e in world.bodies() if wm.is_inside(e, carrier)}
    world.carried |= carried
    return SimMobileBase(
        _local(wm, base_el),
        world,
        wm.pose_of(carrier),
        {world.body_of(e) for e in carried},
        max_speed=max_speed,
        max_turn_rate=max_turn_rate,
    )


def camera_devices_of(
    wm: WorldModel,
    world: SimWorld,
    body: RobotBody,
    cameras: Iterable[str],
    gripper_el: str | None,
    carrier: str | None,
    base: SimMobileBase | None,
    intrinsics: CameraIntrinsics,
    noise: DepthNoise | None,
    first_seed: int,
) -> dict[str, SimRGBDCamera]:
    """One SimRGBDCamera per element of ``cameras``, the i-th with the noise stream ``first_seed + i + 1``."""
    out: dict[str, SimRGBDCamera] = {}
    for i, cam in enumerate(cameras):
        mount = _mount(wm, world, body, cam, gripper_el, carrier, base)
        name = _local(wm, cam)
        out[name] = SimRGBDCamera(world, name, mount, intrinsics, noise, first_seed + i + 1, clock=lambda: world.time)
    return out


def _mount(
    wm: WorldModel,
    world: SimWorld,
    body: RobotBody,
    cam: str,
    gripper_el: str | None,
    carrier: str | None,
    base: SimMobileBase | None,
) -> Callable[[], Pose]:
    """Where a camera's optical frame is: on the gripper link, on the base, or fixed."""
    if gripper_el is not None and wm.is_inside(cam, gripper_el):
        offset = wm.pose_of(cam, gripper_el)
        link = body.spec.gripper_link

        def on_gripper() -> Pose:
            return from_bullet(*body.link_pose(link)) * offset

        return on_gripper
    if base is not None and carrier is not None and wm.is_inside(cam, carrier):
        offset = wm.pose_of(cam, carrier)
        return lambda: base.pose() * offset
    fixed = wm.pose_of(cam)
    return lambda: fixed


__all__ = [
    "DEFAULT_INTRINSICS",
    "MissingModelFileError",
    "PhysicsClock",
    "SimArm",
    "SimGripper",
    "SimMobileBase",
    "SimModelError",
    "SimRobot",
    "SimWorld",
    "build_sim",
]
