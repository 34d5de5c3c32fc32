"""Faults of the scene around the robot: things that move or appear without the robot doing it.

- :class:`MissedGraspOnce`: the first time the gripper closes on a loaded part, the part has slid
  out from between the fingers (as a part does that perception placed a few centimetres off, or
  that the approaching finger nudged): it lies beside where it was, on the pallet, and the fingers
  close on nothing.
- :class:`PartKnockedOffOnce`: the first time the open gripper comes within ``reach`` of a loaded
  part on a pallet, the part is knocked off the pallet onto the floor beside it (out of the
  robot's workspace).
- :class:`ObstacleOnPathOnce`: during the first long arm motion (a library route), a box drops
  onto the path just ahead of the wrist and stays there until the robot reports a failure to the
  operator, who takes it away (without an operator it stays).

None of them writes the world model: the robot learns of them from its sensing only.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pybullet as p

from devices.sim.pallet_load import TruthPart, on_pallet, true_part_pose
from skiros.world import namespaces as ns
from skiros.world.pose import Pose


def _radius(part: TruthPart) -> float:
    return 0.5 * math.hypot(part.size[0], part.size[1])


def _pallets(sim: Any) -> list[str]:
    wm = sim.world.wm
    return [p for p in wm.instances_of("http://skiros.dev/ontology/kitting.owl#Pallet")]


def _tcp(sim: Any) -> np.ndarray:
    return np.asarray(sim.arm.robot.link_pose(sim.arm.robot.spec.tcp_link)[0], dtype=float)


def _loaded_on_pallets(sim: Any) -> list[TruthPart]:
    held = sim.gripper.held_bodies()
    return [
        part
        for pallet in _pallets(sim)
        for part in on_pallet(sim.world, sim.pallet_parts, pallet)
        if part.body not in held
    ]


def _move_body(sim: Any, body: int, position: Any, orientation: Any) -> None:
    bc = sim.world.bc
    bc.resetBasePositionAndOrientation(body, [float(v) for v in position], orientation)
    bc.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])


class _SceneFault:
    def __init__(self, sim: Any) -> None:
        self.sim, self.fired = sim, False

    def before_step(self, t: float) -> None:
        pass

    def after_step(self, t: float) -> None:
        pass


class MissedGraspOnce(_SceneFault):
    """At the first closing of the fingers within ``reach`` of a loaded part, the part lies
    ``gap`` beyond its own radius from where it was (on the pallet, clear of the other parts)."""

    def __init__(self, sim: Any, reach: float = 0.06, gap: float = 0.03) -> None:
        super().__init__(sim)
        self.reach, self.gap = reach, gap
        self.part: TruthPart | None = None
        self._close = sim.gripper.close
        sim.gripper.close = self._faulty_close

    def _faulty_close(self, force: float = 40.0) -> Any:
        if not self.fired:
            self._slide()
        return self._close(force)

    def _slide(self) -> None:
        tcp = _tcp(self.sim)
        parts = _loaded_on_pallets(self.sim)
        near = [
            p
            for p in parts
            if np.linalg.norm(np.asarray(true_part_pose(self.sim.world, p).position)[:2] - tcp[:2]) < self.reach
        ]
        if not near:
            return
        part = near[0]
        pose = true_part_pose(self.sim.world, part)
        centre = np.asarray(pose.position, dtype=float)
        fingers = [np.asarray(self.sim.arm.robot.link_pose(f)[0]) for f in self.sim.arm.robot.spec.finger_links]
        axis = fingers[1][:2] - fingers[0][:2]
        axis = axis / (np.linalg.norm(axis) or 1.0)
        across = np.array([-axis[1], axis[0]])
        directions = [
            across,
            -across,
            *(np.array([math.cos(a), math.sin(a)]) for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)),
        ]
        distance = _radius(part) + self.gap
        for direction in directions:
            target = centre.copy()
            target[:2] += distance * direction
            if self._free(part, target, parts):
                _move_body(self.sim, part.body, target, pose.orientation)
                self.fired, self.part = True, part
                return

    def _free(self, part: TruthPart, target: np.ndarray, parts: list[TruthPart]) -> bool:
        world = self.sim.world
        for other in parts:
            if other is not part:
                d = np.linalg.norm(np.asarray(true_part_pose(world, other).position)[:2] - target[:2])
                if d < _radius(part) + _radius(other) + 0.01:
                    return False
        wm = world.wm
        for pallet in _pallets(self.sim):
            sx, sy = (float(wm.property(pallet, k)) for k in (ns.SIZE_X, ns.SIZE_Y))
            x, y, _ = wm.pose_of(pallet).inverse().transform_point(tuple(float(v) for v in target))
            r = _radius(part)
            if abs(x) + r <= sx / 2 and abs(y) + r <= sy / 2:
                return True
        return False


class PartKnockedOffOnce(_SceneFault):
    """The first loaded part the open gripper's tool point comes within ``reach`` of falls onto
    the floor ``away`` beyond the pallet's edge (the side farthest from the robot)."""

    def __init__(self, sim: Any, reach: float = 0.15, away: float = 0.3) -> None:
        super().__init__(sim)
        self.reach, self.away = reach, away
        self.part: TruthPart | None = None
        self.floor: int | None = None

    def after_step(self, t: float) -> None:
        if self.fired or self.sim.gripper.held_bodies():
            return
        tcp = _tcp(self.sim)
        for part in _loaded_on_pallets(self.sim):
            if np.linalg.norm(np.asarray(true_part_pose(self.sim.world, part).position) - tcp) < self.reach:
                self._knock_off(part)
                return

    def _knock_off(self, part: TruthPart) -> None:
        world, wm = self.sim.world, self.sim.world.wm
        pallet = min(
            _pallets(self.sim), key=lambda p: np.linalg.norm(np.asarray(wm.pose_of(p).position) - _tcp(self.sim))
        )
        sx, sy, sz = (float(wm.property(pallet, k)) for k in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z))
        frame = wm.pose_of(pallet)
        robot = np.asarray(world.bc.getBasePositionAndOrientation(self.sim.arm.robot.id)[0])
        beside = [
            (sx / 2 + self.away, 0.0),
            (-sx / 2 - self.away, 0.0),
            (0.0, sy / 2 + self.away),
            (0.0, -sy / 2 - self.away),
        ]
        spots = [np.asarray(frame.transform_point((x, y, 0.0)), dtype=float) for x, y in beside]
        spot = max(spots, key=lambda s: float(np.linalg.norm(s[:2] - robot[:2])))
        floor_z = float(frame.position[2]) - sz / 2
        col = world.bc.createCollisionShape(p.GEOM_BOX, halfExtents=[0.3, 0.3, 0.01])
        self.floor = world.bc.createMultiBody(0, col, -1, [float(spot[0]), float(spot[1]), floor_z - 0.01])
        world.unmodeled[f"floor_beside_{part.name}"] = self.floor
        pose = Pose.from_xyz_rpy(float(spot[0]), float(spot[1]), floor_z + part.size[2] / 2 + 0.005)
        _move_body(self.sim, part.body, pose.position, true_part_pose(world, part).orientation)
        self.fired, self.part = True, part


class ObstacleOnPathOnce(_SceneFault):
    """During the first arm motion planned to last at least ``long`` seconds, once it is
    ``progress`` done and the wrist moves faster than ``speed``, a ``size`` box appears ``ahead``
    seconds ahead of the wrist on its path. A ``failure`` reported to the operator removes it."""

    def __init__(
        self,
        sim: Any,
        long: float = 1.5,
        progress: float = 0.3,
        speed: float = 0.15,
        ahead: float = 0.25,
        size: float = 0.1,
    ) -> None:
        super().__init__(sim)
        self.long, self.progress, self.speed, self.ahead, self.size = long, progress, speed, ahead, size
        self.motion: Any = None
        self.body: int | None = None
        self.removed = False
        self._execute = sim.arm.execute
        sim.arm.execute = self._watched_execute
        if sim.operator is not None:
            self._ask = sim.operator.ask
            sim.operator.ask = self._ask_operator

    def _watched_execute(self, trajectory: Any, **options: Any) -> Any:
        motion = self._execute(trajectory, **options)
        if not self.fired and trajectory.duration >= self.long:
            self.motion = motion
        return motion

    def _ask_operator(self, report: Any) -> str:
        if report.kind == "failure" and self.body is not None and not self.removed:
            self.sim.world.bc.removeBody(self.body)
            self.sim.world.unmodeled.pop("dropped_obstacle", None)
            self.removed = True
        return self._ask(report)

    def after_step(self, t: float) -> None:
        motion = self.motion
        if self.fired or motion is None or motion.done or motion.progress < self.progress:
            return
        robot = self.sim.arm.robot
        # ahead of the wrist, not of the tool point: a box between the fingers would count as held
        wrist = robot.arm_indices[min(3, len(robot.arm_indices) - 1)]
        state = self.sim.world.bc.getLinkState(robot.id, wrist, computeLinkVelocity=1, computeForwardKinematics=True)
        velocity = np.asarray(state[6], dtype=float)
        if np.linalg.norm(velocity) < self.speed:
            return
        centre = np.asarray(state[4], dtype=float) + self.ahead * velocity
        bc = self.sim.world.bc
        half = [self.size / 2] * 3
        col = bc.createCollisionShape(p.GEOM_BOX, halfExtents=half)
        vis = bc.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=(0.9, 0.4, 0.1, 1.0))
        self.body = bc.createMultiBody(0, col, vis, [float(v) for v in centre])
        self.sim.world.unmodeled["dropped_obstacle"] = self.body
        self.fired = True


__all__ = ["MissedGraspOnce", "ObstacleOnPathOnce", "PartKnockedOffOnce"]
