"""Common motion skills: arm to a named pose or a pose, Cartesian moves, gripper, base navigation.

Every skill here works through primitives (``self.ctx.primitives``), never through devices,
and writes to the world model what it did and what the robot sensed:

- arm moves set the pose of the gripper element (a child of the arm) from FK of the joint
  positions the arm reports after the move, so a held part and a wrist camera follow;
- :class:`CloseGripper` writes the gripper's sensing (``common:graspDetected``,
  ``common:fingerWidth``) and, on a sensed grasp, moves the part into the gripper; its
  post-conditions check exactly that, so closing on nothing is a POSTCONDITION failure;
- :class:`NavigateBase` sets the robot's pose from the base's measured pose and
  ``robot skiros:at location``.

Leaf skills that plan do so in ``on_start`` (tens of milliseconds) and then poll the motion
once per tick. Named poses are joint configurations per arm model (:data:`NAMED_POSES`);
a ``skiros:Arm`` element may not (yet) override them.

The gripper and the base are driven through the ``gripper_control`` and ``base_control``
primitives (:mod:`primitives.control`). Skills may not import the primitive manager (it imports
the device layer), so a missing primitive is caught as the ``LookupError`` it is; a missing
primitive manager raises the framework's :class:`~skiros.primitive.errors.PrimitiveError`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from skiros.primitive.errors import PrimitiveError
from skiros.skill import Outcome, Skill
from skiros.world import WorldModel
from skiros.world import namespaces as ns
from skiros.world.pose import Pose

ONTOLOGY = Path(__file__).with_name("motion.owl")
COMMON = "http://skiros.dev/ontology/skills/common.owl#"
GRASP_DETECTED = COMMON + "graspDetected"
FINGER_WIDTH = COMMON + "fingerWidth"
NAMED_JOINT_POSE = COMMON + "namedJointPose"
PART = ns.SKIROS + "Part"

#: named joint configurations, by the arm's degrees of freedom (6: UR10, 7: Panda)
NAMED_POSES: dict[int, dict[str, tuple[float, ...]]] = {
    6: {
        "home": (0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0),
        "ready": (0.0, -1.9, 1.9, -1.5708, -1.5708, 0.0),
        "carry": (0.0, -2.2, 2.2, -1.5708, -1.5708, 0.0),
        "look_at_pallet": (1.5708, -1.7, 1.7, -1.5708, -1.5708, 0.0),
    },
    7: {
        "home": (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785),
        "ready": (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
        "carry": (0.0, -0.785, 0.0, -2.6, 0.0, 1.9, 0.785),
        "look_at_pallet": (1.5708, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    },
}
#: a part whose centre is this close (m) to the tool centre point is the one a close grasps
GRASP_RADIUS = 0.12
#: frames that mark the tool centre point in the arm's model, in order of preference
TCP_FRAMES = ("tcp", "panda_grasptarget")


# -- helpers ------------------------------------------------------------------------------
def _local(wm: WorldModel, iri: str) -> str:
    return wm.ns.compact(iri).split(":", 1)[-1]


def tcp_offset(robot: Any) -> Pose:
    """The tool centre point in the planning tool frame, from the arm model's frames (identity
    when the model has no TCP frame)."""
    model = getattr(robot, "model", None)
    if model is None:
        return Pose((0.0, 0.0, 0.0))
    for name in TCP_FRAMES:
        if model.existFrame(name):
            tool = model.frames[robot.tool_id]
            tcp = model.frames[model.getFrameId(name)]
            if tool.parentJoint != tcp.parentJoint:
                continue
            m = tool.placement.inverse() * tcp.placement
            from pinocchio import Quaternion  # the model is pinocchio's: so is the package

            q = Quaternion(m.rotation)
            x, y, z = (float(v) for v in m.translation)
            return Pose((x, y, z), (float(q.x), float(q.y), float(q.z), float(q.w)))
    return Pose((0.0, 0.0, 0.0))


def _status(motion: Any) -> str:
    return str(getattr(motion, "status", "failed"))


class _MotionSkill(Skill):
    """Plan in ``on_start`` with the primitive :attr:`primitive`, execute, poll each tick."""

    primitive = ""

    def prim(self, name: str) -> Any:
        if self.ctx.primitives is None:
            raise PrimitiveError(
                f"no primitives: {type(self).__name__} needs a robot (run the task with a simulation: section)"
            )
        return self.ctx.primitives.get(name)

    def on_start(self) -> Outcome | None:
        self.motion: Any = None
        try:
            self.arm_prim = self.prim(self.primitive)
            self.arm_prim.set_scene(self.wm, self.params["arm"], ignore=self.ignored())
            plan = self.plan(self.arm_prim)
        except LookupError as exc:
            return self.failure(str(exc))
        if not plan.ok:
            return self.failure(f"planning failed ({plan.failure}): {plan.message}")
        self.duration = plan.trajectory.duration if plan.trajectory is not None else 0.0
        if plan.trajectory is None or len(plan.trajectory.times) < 2 or self.duration <= 0.0:
            return None  # already there: nothing to execute
        try:
            self.motion = self.arm_prim.execute(plan)
        except ValueError as exc:  # the arm refused the trajectory
            return self.failure(f"the arm refused the trajectory: {exc}")
        return None

    def plan(self, prim: Any) -> Any:
        raise NotImplementedError

    def ignored(self) -> list[str]:
        """Elements left out of the collision check."""
        return []

    def tick(self) -> Outcome:
        if self.motion is None:
            self.update_gripper_pose()
            return self.success("already there")
        status = _status(self.motion)
        if status == "running":
            return self.running(self.motion.message, progress=float(self.motion.progress))
        self.update_gripper_pose()
        if status == "succeeded":
            return self.success(f"moved in {self.duration:.2f} s")
        return self.failure(f"motion {status}: {self.motion.message}")

    def on_preempt(self) -> None:
        if self.motion is not None and _status(self.motion) == "running":
            arm = self.arm_prim.arm
            if arm is not None:
                arm.stop()
            self.update_gripper_pose()

    def update_gripper_pose(self) -> None:
        """The gripper element's pose (in the arm's frame) from FK of the measured joints."""
        arm, gripper = self.params["arm"], self.params.get("gripper")
        if not gripper:
            return
        pose = self.arm_prim.robot.fk(self.arm_prim.current(None))
        with self.wm.transaction() as tx:
            tx.set_pose(gripper, pose, frame=arm)

    def tcp_target(self, prim: Any, tcp_world: Pose) -> Pose:
        """The planning tool frame's target (arm base frame) that puts the TCP at ``tcp_world``."""
        arm_pose = self.wm.pose_of(self.params["arm"])
        return arm_pose.inverse() * tcp_world * tcp_offset(prim.robot).inverse()


class MoveArmToNamedPose(_MotionSkill):
    description = COMMON + "MoveArmToNamedPose"
    primitive = "plan_joint_motion"

    def plan(self, prim: Any) -> Any:
        poses = {**NAMED_POSES.get(prim.robot.dof, {}), **self.arm_poses(prim.robot.dof)}
        name = str(self.params["pose"])
        if name not in poses:
            raise PrimitiveError(
                f"no named pose '{name}' for a {prim.robot.dof}-joint arm (named poses: {', '.join(poses) or 'none'})"
            )
        return prim.plan(np.array(poses[name]))

    def arm_poses(self, dof: int) -> dict[str, tuple[float, ...]]:
        """The arm element's own ``common:namedJointPose`` values (name, then one angle per joint)."""
        out: dict[str, tuple[float, ...]] = {}
        for value in self.wm.property_values(self.params["arm"], NAMED_JOINT_POSE):
            name, *numbers = str(value).split()
            try:
                q = tuple(float(v) for v in numbers)
            except ValueError:
                q = ()
            if len(q) != dof:
                raise PrimitiveError(
                    f"{self.wm.ns.compact(self.params['arm'])}: common:namedJointPose {str(value)!r} "
                    f"needs a name and {dof} joint angles"
                )
            out[name] = q
        return out


class MoveArmToPose(_MotionSkill):
    description = COMMON + "MoveArmToPose"
    primitive = "plan_to_pose"

    def plan(self, prim: Any) -> Any:
        target = self.wm.pose_of(self.params["target"])
        height = float(self.params.get("height") or 0.0)
        orientation = target
        if self.params.get("top_down", True) not in (False, "false"):
            orientation = target * Pose.from_xyz_rpy(0.0, 0.0, 0.0, roll=math.pi)
        x, y, z = target.position
        tcp = Pose((x, y, z + height), tuple(orientation.orientation))  # type: ignore[arg-type]
        return prim.plan(self.tcp_target(prim, tcp))


class CartesianMove(_MotionSkill):
    description = COMMON + "CartesianMove"
    primitive = "cartesian_move"

    def plan(self, prim: Any) -> Any:
        return prim.plan(float(self.params["distance"]))

    def ignored(self) -> list[str]:
        touching = self.params.get("touching")
        return [touching] if touching else []


class _GripperSkill(Skill):
    def on_start(self) -> Outcome | None:
        self.motion: Any = None
        try:
            if self.ctx.primitives is None:
                raise PrimitiveError(f"no primitives: {type(self).__name__} needs a robot with a gripper")
            self.control = self.ctx.primitives.get("gripper_control")
            self.device = _local(self.wm, self.params["gripper"])
            self.motion = self.command()
        except LookupError as exc:
            return self.failure(str(exc))
        return None

    def command(self) -> Any:
        raise NotImplementedError

    def tick(self) -> Outcome:
        status = _status(self.motion)
        if status == "running":
            return self.running(self.motion.message, progress=float(self.motion.progress))
        detected, width = self.control.sensing(self.device)
        with self.wm.transaction() as tx:
            tx.set_property(self.params["gripper"], GRASP_DETECTED, detected)
            tx.set_property(self.params["gripper"], FINGER_WIDTH, round(width, 6))
        if status != "succeeded":
            return self.failure(f"gripper {status}: {self.motion.message}")
        return self.finish(detected, width)

    def finish(self, detected: bool, width: float) -> Outcome:
        raise NotImplementedError

    def held(self) -> list[str]:
        return [c for c in self.wm.children_of(self.params["gripper"]) if self.wm.is_a(c, PART)]


class OpenGripper(_GripperSkill):
    description = COMMON + "OpenGripper"

    def command(self) -> Any:
        return self.control.open(self.device)

    def finish(self, detected: bool, width: float) -> Outcome:
        held = self.held()
        if held:
            target = self.params.get("target") or self._default_target()
            with self.wm.transaction() as tx:
                for part in held:
                    tx.reparent(part, target, relation="skiros:contain")
            names = ", ".join(self.wm.ns.compact(p) for p in held)
            return self.success(f"released {names} into {self.wm.ns.compact(target)}")
        return self.success(f"opened to {width * 1000:.0f} mm")

    def _default_target(self) -> str:
        robot = self.ctx.robot or next(
            (a for a in self.wm.ancestors(self.params["gripper"]) if self.wm.is_a(a, ns.SKIROS + "Robot")), None
        )
        parent = self.wm.parent_of(robot) if robot else None
        return parent or self.wm.root  # type: ignore[return-value]


class CloseGripper(_GripperSkill):
    description = COMMON + "CloseGripper"

    def command(self) -> Any:
        return self.control.close(self.device, float(self.params.get("force") or 40.0))

    def finish(self, detected: bool, width: float) -> Outcome:
        if not detected:
            # the post-conditions (grasp sensed, a part held) report this as POSTCONDITION
            return self.success(f"closed on nothing (width {width * 1000:.0f} mm)")
        part = self.params.get("object") or self._nearest_part()
        if part is None:
            return self.failure(
                f"the gripper senses a grasp (width {width * 1000:.0f} mm) but no part of the world model is "
                f"within {GRASP_RADIUS:g} m of its tool centre point"
            )
        with self.wm.transaction() as tx:
            tx.reparent(part, self.params["gripper"], relation="skiros:contain")
        return self.success(f"grasped {self.wm.ns.compact(part)} (width {width * 1000:.0f} mm)")

    def _nearest_part(self) -> str | None:
        tcp = self.wm.pose_of(self.params["gripper"])
        try:
            if self.ctx.primitives is not None:
                tcp = tcp * tcp_offset(self.ctx.primitives.get("plan_to_pose").robot)
        except LookupError:
            pass
        best, best_d = None, GRASP_RADIUS
        for part in self.wm.instances_of(PART):
            d, _ = tcp.distance_to(self.wm.pose_of(part))
            if d <= best_d:
                best, best_d = part, d
        return best


class NavigateBase(Skill):
    description = COMMON + "NavigateBase"

    def on_start(self) -> Outcome | None:
        self.motion: Any = None
        try:
            if self.ctx.primitives is None:
                raise PrimitiveError("no primitives: NavigateBase needs a robot with a mobile base")
            self.control = self.ctx.primitives.get("base_control")
            self.device = _local(self.wm, self.params["base"])
            self.motion = self.control.go_to(self.wm.pose_of(self.params["location"]), self.device)
        except LookupError as exc:
            return self.failure(str(exc))
        return None

    def tick(self) -> Outcome:
        status = _status(self.motion)
        if status == "running":
            return self.running(self.motion.message, progress=float(self.motion.progress))
        self._update_robot(arrived=status == "succeeded")
        if status != "succeeded":
            return self.failure(f"base {status}: {self.motion.message}")
        return self.success(f"at {self.wm.ns.compact(self.params['location'])}")

    def on_preempt(self) -> None:
        if self.motion is not None and _status(self.motion) == "running":
            self.control.stop(self.device)
            self._update_robot(arrived=False)

    def _update_robot(self, *, arrived: bool) -> None:
        robot, location = self.params["robot"], self.params["location"]
        measured = self.control.pose(self.device)
        old = self.wm.pose_of(robot)
        x, y, _ = measured.position
        pose = Pose((x, y, old.position[2]), tuple(measured.orientation))
        with self.wm.transaction() as tx:
            tx.set_pose(robot, pose, frame=self.wm.root)
            tx.unrelate(robot, ns.SKIROS + "at")
            if arrived:
                tx.relate(robot, ns.SKIROS + "at", location)


SKILLS = (MoveArmToNamedPose, MoveArmToPose, CartesianMove, OpenGripper, CloseGripper, NavigateBase)
