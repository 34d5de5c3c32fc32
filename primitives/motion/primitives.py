"""Motion primitives for skills: plan a joint move, plan to a tool pose, move the tool on a line.

Thin glue over :mod:`.kinematics`, :mod:`.collision`, :mod:`.planner`, :mod:`.timing` and
:mod:`.cartesian`. The robot model comes from the Arm device's ``model_path`` (or is given);
the scene comes from the world model a skill passes in. Each call returns a
:class:`MotionPlan` with a typed failure; :meth:`MotionPrimitive.execute` hands a plan's
trajectory to the arm. Primitives never write the world model.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from primitives.motion.cartesian import cartesian_path
from primitives.motion.collision import CollisionChecker, Obstacle, inflated, obstacles_from_world
from primitives.motion.kinematics import RobotModel, model_from_path
from primitives.motion.planner import SEEDED_ITERATIONS, JointPlanner, PlanFailure
from primitives.motion.timing import Limits, TimingError, point_to_point, time_parametrize
from skiros.device.interfaces import Arm, JointTrajectory, Motion, MotionStatus
from skiros.device.manager import DeviceManager
from skiros.primitive.manager import Primitive, PrimitiveError
from skiros.world import namespaces as ns
from skiros.world.pose import Pose
from skiros.world.world_model import WorldModel

PART = ns.SKIROS + "Part"


@dataclass(frozen=True)
class MotionPlan:
    """A planned motion: ``ok``, the joint path, the trajectory, and a typed failure with a message."""

    ok: bool
    failure: str
    message: str
    path: np.ndarray
    trajectory: JointTrajectory | None = None
    times: dict[str, float] = field(default_factory=dict)


class MotionPrimitive(Primitive):
    """Shared state of the motion primitives: the arm, its model, its limits and the scene."""

    def __init__(self, devices: DeviceManager, robot: RobotModel | None = None, *, arm: str | None = None) -> None:
        super().__init__(devices)
        self._arm_name = arm
        self._robot = robot
        self._checker: CollisionChecker | None = None
        self.limits: Limits | None = None
        self.acceleration = 3.0
        self.velocity_scale = 1.0
        #: clearance (m) added around every obstacle of the scene (0: touching is allowed)
        self.padding = 0.0

    # -- resources -----------------------------------------------------------------------
    @property
    def arm(self) -> Arm | None:
        """The Arm device (by name, or the only one), or None when the robot has no arm device."""
        if self._arm_name is not None:
            device = self.devices.get(self._arm_name)
            return device if isinstance(device, Arm) else None
        arms = [d for d in self.devices.of_kind("arm") if isinstance(d, Arm)]
        return arms[0] if arms else None

    @property
    def robot(self) -> RobotModel:
        """The kinematic model: given, or loaded from the arm's ``model_path``."""
        if self._robot is None:
            arm = self.arm
            if arm is None:
                raise PrimitiveError(f"primitive '{self.name}' has no robot model and the robot has no Arm device")
            self._robot = model_from_path(arm.model_path)
        return self._robot

    @property
    def checker(self) -> CollisionChecker:
        if self._checker is None:
            self._checker = CollisionChecker(self.robot)
        return self._checker

    def joint_limits(self) -> Limits:
        return self.limits or Limits.from_velocity(
            self.robot.velocity_limits, acceleration=self.acceleration, scale=self.velocity_scale
        )

    def set_scene(self, wm: WorldModel, base_element: str, *, ignore: Iterable[str] = ()) -> int:
        """Take the obstacles from ``wm`` (boxes in the frame of ``base_element``) and carry the
        parts the arm holds (elements with a size inside ``base_element``'s subtree, e.g. in
        its gripper) as boxes on the tool; returns the number of obstacles."""
        obstacles = inflated(obstacles_from_world(wm, base_element, ignore=ignore), self.padding)
        self.checker.set_obstacles(obstacles)
        self.checker.attach(inflated(self._held_boxes(wm, base_element), self.padding))
        return len(obstacles)

    def _held_boxes(self, wm: WorldModel, base_element: str) -> list[Obstacle]:
        """Boxes (tool frame) of the parts below ``base_element`` in the world model's tree."""
        base = wm.iri(base_element)
        held = [e for e in wm.descendants(base) if wm.is_a(e, PART)]
        if not held:
            return []
        arm = self.arm
        if arm is None:
            return []
        tool = self.robot.fk(np.asarray(arm.joint_positions(), dtype=float))
        boxes = []
        for part in held:
            size = [wm.property(part, p) for p in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)]
            positive = [v for v in size if isinstance(v, int | float) and v > 0]
            if len(positive) != 3:
                continue
            local = tool.inverse() * wm.pose_of(part, base)
            boxes.append(
                Obstacle(wm.ns.compact(part), (float(positive[0]), float(positive[1]), float(positive[2])), local)
            )
        return boxes

    def current(self, q: np.ndarray | None) -> np.ndarray:
        """``q`` or the arm's joint positions now."""
        if q is not None:
            return np.asarray(q, dtype=float)
        arm = self.arm
        if arm is None:
            raise PrimitiveError(f"primitive '{self.name}' needs a start configuration: the robot has no Arm device")
        return np.asarray(arm.joint_positions(), dtype=float)

    def execute(self, plan: MotionPlan, *, tracking_tolerance: float = 0.05) -> Motion:
        """Start the plan's trajectory on the arm (a failed plan gives a failed motion)."""
        arm = self.arm
        if not plan.ok or plan.trajectory is None:
            return Motion(MotionStatus.FAILED, f"not executed: {plan.message}")
        if arm is None:
            return Motion(MotionStatus.FAILED, "not executed: the robot has no Arm device")
        return arm.execute(plan.trajectory, tracking_tolerance=tracking_tolerance)

    # -- shared steps ------------------------------------------------------------------------
    def joint_planner(self) -> JointPlanner:
        """A joint planner over the scene: bounded by iterations in a seeded run (its sampling
        seeded), by the caller's timeout otherwise (see :mod:`primitives.motion.planner`)."""
        if self.seed is None:
            return JointPlanner(self.checker)
        return JointPlanner(self.checker, iterations=SEEDED_ITERATIONS, seed=self.seed)

    def _plan_joints(self, start: np.ndarray, goal: np.ndarray, timeout: float) -> MotionPlan:
        result = self.joint_planner().plan(start, goal, timeout=timeout)
        times = {"planning": result.planning_time}
        if not result.ok:
            return MotionPlan(False, str(result.failure), result.message, result.path, None, times)
        limits = self.joint_limits()
        try:
            if len(result.path) == 2:  # a free straight move: jerk-limited with ruckig
                trajectory = point_to_point(result.path[0], result.path[1], limits, self.robot.joint_names)
            else:
                trajectory = time_parametrize(result.path, limits, self.robot.joint_names)
        except TimingError as exc:
            return MotionPlan(False, "timing", str(exc), result.path, None, times)
        check = self.checker.check_path(trajectory.positions)
        if not check.ok and len(result.path) == 2:  # ruckig left the segment: toppra stays on it
            trajectory = time_parametrize(result.path, limits, self.robot.joint_names)
            check = self.checker.check_path(trajectory.positions)
        if not check.ok:
            return MotionPlan(
                False, str(PlanFailure.PATH_INVALID), f"trajectory re-check: {check.message}", result.path, None, times
            )
        return MotionPlan(True, str(PlanFailure.NONE), result.message, result.path, trajectory, times)


class PlanJointMotion(MotionPrimitive):
    """Plan a collision-free, time-parametrized move to a joint configuration."""

    name = "plan_joint_motion"

    def plan(self, goal: np.ndarray, *, start: np.ndarray | None = None, timeout: float = 2.0) -> MotionPlan:
        return self._plan_joints(self.current(start), np.asarray(goal, dtype=float), timeout)


class PlanToPose(MotionPrimitive):
    """Plan a move that puts the tool at a pose (arm base frame): verified IK, then a joint plan."""

    name = "plan_to_pose"

    def plan(
        self, target: Pose, *, start: np.ndarray | None = None, timeout: float = 2.0, seeds: int = 8
    ) -> MotionPlan:
        q0 = self.current(start)
        rng = np.random.default_rng(0)
        ik = self.robot.ik(target, q0, seeds=seeds, rng=rng)
        if ik.ok and not self.checker.is_valid(ik.q):  # a solution in collision: look for another
            for _ in range(3):
                ik = self.robot.ik(target, self.robot.random_configuration(rng), seeds=seeds, rng=rng)
                if ik.ok and self.checker.is_valid(ik.q):
                    break
        if not ik.ok:
            return MotionPlan(
                False, str(PlanFailure.UNREACHABLE), ik.message, np.zeros((0, self.robot.dof)), None, {"ik": ik.time}
            )
        plan = self._plan_joints(q0, ik.q, timeout)
        return MotionPlan(
            plan.ok, plan.failure, plan.message, plan.path, plan.trajectory, {"ik": ik.time, **plan.times}
        )


class CartesianMove(MotionPrimitive):
    """Move the tool along a straight line (default: its own z axis) by a distance."""

    name = "cartesian_move"

    def plan(
        self,
        distance: float,
        *,
        direction: tuple[float, float, float] | None = None,
        in_tool_frame: bool = True,
        start: np.ndarray | None = None,
        check_collisions: bool = True,
    ) -> MotionPlan:
        result = cartesian_path(
            self.robot,
            self.current(start),
            distance,
            direction=direction,
            in_tool_frame=in_tool_frame,
            checker=self.checker if check_collisions else None,
            limits=self.joint_limits(),
        )
        return MotionPlan(
            result.ok, str(result.failure), result.message, result.path, result.trajectory, dict(result.info)
        )


#: The classes the primitives plugin offers (``skiros_primitives`` hook).
MOTION_PRIMITIVES: tuple[type[Primitive], ...] = (PlanJointMotion, PlanToPose, CartesianMove)
