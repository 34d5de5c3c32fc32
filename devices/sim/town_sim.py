"""The town simulation: a generated town and a Husky-class robot with a LADAR, a laser and a camera.

``build_town_sim(wm, split="test", town=0, seed=0)`` draws the town (:mod:`devices.sim.town`),
builds its PyBullet bodies (:mod:`devices.sim.town_bodies`) and puts the world model's robot in it:
its ``skiros:MobileBase`` becomes a :class:`~devices.sim.town_base.SimDiffDriveBase` at the robot's
pose (or ``start = [x, y, yaw]``), and each sensor element below the robot a device mounted at its
pose in the robot frame — a ``nav:Ladar`` a 3D LADAR, a ``nav:Laser2D`` a planar laser (both
:class:`~devices.sim.range_scanner.SimRangeScanner`), a ``nav:RGBCamera`` a camera
(:class:`~devices.sim.camera.SimRGBDCamera`, whose depth and segmentation the robot does not use).
The town is the simulator's secret, as a pallet load is: the world model knows only the robot.

Time: :class:`TownClock` integrates the base in fixed steps of ``time_step`` when a skill manager
advances it; the town is static, so no physics is stepped. Scale 1:1 (metres).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from devices.sim.camera import SimRGBDCamera, intrinsics_from_fov
from devices.sim.range_scanner import ScanPattern, SimRangeScanner
from devices.sim.robot import SimModelError
from devices.sim.town import Town, generate_town
from devices.sim.town_base import SimDiffDriveBase
from devices.sim.town_bodies import TownWorld
from skiros.core.clock import SimClock
from skiros.device.manager import Device, DeviceManager
from skiros.world import WorldModel
from skiros.world import namespaces as ns
from skiros.world.pose import Pose

NAV = "http://skiros.dev/ontology/navigation.owl#"
LADAR, LASER_2D, RGB_CAMERA = NAV + "Ladar", NAV + "Laser2D", NAV + "RGBCamera"
ROBOT, MOBILE_BASE = ns.SKIROS + "Robot", ns.SKIROS + "MobileBase"


class TownClock(SimClock):
    """Simulated time that drives the base: each advance integrates it in ``time_step`` steps."""

    def __init__(self, base: SimDiffDriveBase, time_step: float = 0.05) -> None:
        super().__init__(0.0)
        self.base = base
        self.time_step = time_step
        self._pending = 0.0

    def advance(self, seconds: float) -> None:
        if seconds < 0 or not np.isfinite(seconds):
            raise ValueError(f"a clock advances by a finite, non-negative time, not {seconds}")
        self._pending += seconds
        while self._pending >= self.time_step - 1e-9:
            self._pending -= self.time_step
            self.base.step(self.time_step)
        super().advance(seconds)


@dataclass
class TownSim:
    """A simulated robot in a town (the :class:`skiros.device.simulation.Simulation` protocol)."""

    world: TownWorld
    town: Town
    clock: TownClock
    devices: DeviceManager
    base: SimDiffDriveBase
    seed: int

    def info(self) -> dict[str, Any]:
        return {"town": f"{self.town.split}/{self.town.index}", "town_seed": self.town.seed, "seed": self.seed}

    def close(self) -> None:
        self.world.close()


def _local(wm: WorldModel, iri: str) -> str:
    return wm.ns.compact(iri).split(":", 1)[-1]


def build_town_sim(
    wm: WorldModel,
    *,
    seed: int = 0,
    split: str = "test",
    town: int = 0,
    start: list[float] | tuple[float, float, float] | None = None,
    ladar_channels: int = 16,
    ladar_azimuths: int = 360,
    laser_azimuths: int = 271,
    camera_width: int = 200,
    camera_height: int = 150,
    camera_hfov: float = 90.0,
    base_speed: float = 1.0,
    time_step: float = 0.05,
) -> TownSim:
    """The simulation of ``wm``'s robot in town ``town`` of ``split`` (sensor noise seeded by ``seed``)."""
    robots = wm.instances_of(ROBOT)
    bases = wm.instances_of(MOBILE_BASE)
    if not robots or not bases:
        raise SimModelError("the town simulation needs a skiros:Robot with a skiros:MobileBase in the world model")
    robot = robots[0]
    drawn = generate_town(split, int(town))
    world = TownWorld(drawn)
    if start is None:
        pose = wm.pose_of(robot)
        start_xyz = (pose.position[0], pose.position[1], pose.rpy()[2])
    else:
        if len(start) != 3:
            raise SimModelError(f"start must be [x, y, yaw], got {list(start)}")
        start_xyz = (float(start[0]), float(start[1]), float(start[2]))

    def collision(x: float, y: float, radius: float) -> str:
        point = np.array([[x, y]])
        for b in drawn.buildings:
            if b.distance(point)[0] < radius:
                return b.id
        for o in drawn.objects:
            if o.footprint.distance(point)[0] < radius:
                return o.id
        return ""

    base = SimDiffDriveBase(_local(wm, bases[0]), start_xyz, collision, max_speed=base_speed)
    clock = TownClock(base, time_step)
    devices: list[Device] = [base]

    def mount(sensor: str) -> Any:
        offset = wm.pose_of(sensor, robot)
        return lambda: base.pose() * offset

    for i, sensor in enumerate(wm.instances_of(LADAR)):
        pattern = ScanPattern.ladar_3d(ladar_channels, ladar_azimuths)
        devices.append(
            SimRangeScanner(_local(wm, sensor), world, mount(sensor), pattern, seed=seed * 100 + i, clock=clock.now)
        )
    for i, sensor in enumerate(wm.instances_of(LASER_2D)):
        pattern = ScanPattern.laser_2d(laser_azimuths)
        devices.append(
            SimRangeScanner(
                _local(wm, sensor), world, mount(sensor), pattern, seed=seed * 100 + 50 + i, clock=clock.now
            )
        )
    intrinsics = intrinsics_from_fov(camera_width, camera_height, camera_hfov, near=0.1, far=150.0)
    for i, cam in enumerate(wm.instances_of(RGB_CAMERA)):
        devices.append(
            SimRGBDCamera(world, _local(wm, cam), mount(cam), intrinsics, None, seed * 100 + 80 + i, clock=clock.now)
        )
    return TownSim(world, drawn, clock, DeviceManager(devices), base, seed)


def robot_pose(pose: Pose) -> tuple[float, float, float]:
    """(x, y, yaw) of a planar pose."""
    return pose.position[0], pose.position[1], pose.rpy()[2]


__all__ = ["TownClock", "TownSim", "build_town_sim"]
