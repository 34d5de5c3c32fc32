"""The simulated two-finger gripper: holds parts by friction, or by a weld as a fallback.

Both fingers are position-controlled prismatic joints whose motor force is the commanded grip
force: closing squeezes an object with that force, and the pads' friction carries it
(``grasp_mode="friction"``, the default). ``grasp_mode="weld"`` additionally fixes the object to
the gripper with a constraint once the fingers stop on it — a documented fallback for scenes
where friction grasping is not the point (it cannot slip, so it proves less).

A grasp is *sensed* as a real gripper senses it: the fingers stopped before closing fully,
with contact on both pads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from devices.sim.robot import RobotBody
from devices.sim.world import SimWorld
from skiros.device.interfaces import Gripper, Motion, MotionStatus

#: a finger slower than this (m/s) has stopped
STALL_SPEED = 0.002
#: how long (s) the fingers must be still before a close or open motion ends
STALL_TIME = 0.1
#: a grasp needs the fingers at least this far (m) from fully closed
MIN_GRASP_WIDTH = 0.002

GRASP_MODES = ("friction", "weld")


@dataclass
class _Command:
    motion: Motion
    target: float  # per-finger position
    start: float
    closing: bool
    still_since: float | None = None


class SimGripper(Gripper):
    """The fingers of a simulated robot (the parallel gripper of the UR10, the Panda's hand)."""

    def __init__(
        self,
        name: str,
        world: SimWorld,
        robot: RobotBody,
        *,
        grasp_mode: str = "friction",
        open_force: float = 40.0,
        timeout: float = 3.0,
        coupling_force: float = 1000.0,
    ) -> None:
        super().__init__(name)
        if grasp_mode not in GRASP_MODES:
            raise ValueError(f"grasp_mode must be one of {GRASP_MODES}, not {grasp_mode!r}")
        self.world = world
        self.robot = robot
        self.grasp_mode = grasp_mode
        self.open_force = open_force
        self.timeout = timeout
        lows, highs = zip(*(robot.joint_limits(i) for i in robot.finger_indices), strict=True)
        self.closed_position = max(lows)
        self.open_position = min(highs)
        self.max_width = 2 * self.open_position
        self._force = open_force
        self._command: _Command | None = None
        self._weld: int | None = None
        self._weld_body: int | None = None
        #: the body the fingers last closed on (latched until the gripper opens)
        self._grasped: int | None = None
        # the fingers are coupled like a real parallel gripper's rack and pinion: without the
        # gear, two independently force-limited fingers could not push a held part sideways
        bc = world.bc
        left, right = robot.finger_indices
        self._gear = bc.createConstraint(robot.id, left, robot.id, right, p.JOINT_GEAR, (0, 0, 1), (0, 0, 0), (0, 0, 0))
        bc.changeConstraint(self._gear, gearRatio=-1, erp=0.2, maxForce=coupling_force)
        self._drive(self.open_position, open_force)
        world.add_listener(self)

    # -- Gripper interface ------------------------------------------------------------
    def open(self, width: float | None = None) -> Motion:
        """Open to ``width`` (m, default fully); releases a welded object."""
        target = self.max_width if width is None else float(width)
        if not 0.0 <= target <= self.max_width + 1e-9:
            motion = Motion(MotionStatus.FAILED, f"width {target} m is outside [0, {self.max_width}] m")
            return motion
        with self.world.lock:
            self._release_weld()
            self._grasped = None
            return self._start(target / 2, self.open_force, closing=False)

    def close(self, force: float = 40.0) -> Motion:
        """Close with ``force`` (N per finger) until the fingers stop on something or meet."""
        if not force > 0:
            return Motion(MotionStatus.FAILED, f"grip force must be positive, not {force}")
        with self.world.lock:
            return self._start(self.closed_position, float(force), closing=True)

    def width(self) -> float:
        states = self.world.bc.getJointStates(self.robot.id, self.robot.finger_indices)
        return float(sum(s[0] for s in states))

    def force(self) -> float:
        """The force the finger motors apply now (N, mean of both fingers)."""
        states = self.world.bc.getJointStates(self.robot.id, self.robot.finger_indices)
        return float(np.mean([abs(s[3]) for s in states]))

    def grasp_detected(self) -> bool:
        if self._command is None or not self._command.closing:
            return False
        if self.width() < 2 * self.closed_position + MIN_GRASP_WIDTH:
            return False
        if self._pinched() is not None:
            return True
        # the fingers stopped on a body they pinched earlier in this close and still touch
        # (a part rocking between the pads): a real gripper senses the stall the same way
        return self._grasped is not None and self._grasped in self._touching()

    # -- for the arm and scoring ------------------------------------------------------
    def held_bodies(self) -> set[int]:
        """Bodies touching both fingers, the body they closed on (until the gripper opens: a
        held part that rocks in the fingers is still held), or the welded one."""
        pinched = self._pinched()
        held = {pinched} if pinched is not None else set()
        grasped = self._grasped
        if grasped is not None and self._command is not None and self._command.closing:
            held.add(grasped)
        if self._weld_body is not None:
            held.add(self._weld_body)
        return held

    def _touching(self) -> set[int]:
        """Bodies (not the robot) touching any finger."""
        bc, robot = self.world.bc, self.robot
        return {
            c[2]
            for link in robot.finger_link_indices
            for c in bc.getContactPoints(bodyA=robot.id, linkIndexA=link)
            if c[2] != robot.id
        }

    def _pinched(self) -> int | None:
        bc, robot = self.world.bc, self.robot
        touching = []
        for link in robot.finger_link_indices:
            touching.append({c[2] for c in bc.getContactPoints(bodyA=robot.id, linkIndexA=link) if c[2] != robot.id})
        both = touching[0] & touching[1]
        return min(both) if both else None

    # -- for fault injection (devices.sim.faults) ----------------------------------------
    def opening(self) -> bool:
        """Whether an opening is under way."""
        cmd = self._command
        return cmd is not None and not cmd.closing and not cmd.motion.done

    def hold_fingers(self) -> None:
        """Drive the fingers to where they are now (as fingers a part has caught on stay)."""
        states = self.world.bc.getJointStates(self.robot.id, self.robot.finger_indices)
        self.world.bc.setJointMotorControlArray(
            self.robot.id,
            self.robot.finger_indices,
            p.POSITION_CONTROL,
            targetPositions=[s[0] for s in states],
            targetVelocities=[0.0] * len(states),
            forces=[self._force] * len(states),
        )

    # -- physics ----------------------------------------------------------------------
    def before_step(self, t: float) -> None:
        pass

    def after_step(self, t: float) -> None:
        cmd = self._command
        if cmd is not None and cmd.closing:
            pinched = self._pinched()
            if pinched is not None:
                self._grasped = pinched
        if cmd is None or cmd.motion.done:
            return
        states = self.world.bc.getJointStates(self.robot.id, self.robot.finger_indices)
        speed = max(abs(s[1]) for s in states)
        positions = [s[0] for s in states]
        cmd.motion.progress = min(1.0, (t - cmd.start) / 0.5)
        if speed < STALL_SPEED and t - cmd.start > 2 * STALL_TIME:
            cmd.still_since = cmd.still_since if cmd.still_since is not None else t
        else:
            cmd.still_since = None
        reached = all(abs(q - cmd.target) < 5e-4 for q in positions)
        settled = cmd.still_since is not None and t - cmd.still_since >= STALL_TIME
        if cmd.closing and (reached or settled):
            cmd.motion.progress = 1.0
            if self.grasp_detected():
                cmd.motion.message = f"grasped at width {self.width():.4f} m"
                if self.grasp_mode == "weld":
                    self._make_weld()
            else:
                cmd.motion.message = "closed on nothing"
            cmd.motion.status = MotionStatus.SUCCEEDED
        elif not cmd.closing and reached:
            cmd.motion.progress = 1.0
            cmd.motion.status = MotionStatus.SUCCEEDED
            cmd.motion.message = f"open at width {self.width():.4f} m"
        elif not cmd.closing and settled:
            cmd.motion.status = MotionStatus.FAILED
            cmd.motion.message = f"fingers blocked at width {self.width():.4f} m (asked {2 * cmd.target:.4f} m)"
        elif t - cmd.start > self.timeout:
            cmd.motion.status = MotionStatus.FAILED
            cmd.motion.message = f"gripper did not finish in {self.timeout} s (width {self.width():.4f} m)"

    # -- internals --------------------------------------------------------------------
    def _start(self, target: float, force: float, *, closing: bool) -> Motion:
        if self._command is not None and not self._command.motion.done:
            self._command.motion.status = MotionStatus.STOPPED
            self._command.motion.message = "preempted by a new gripper command"
        motion = Motion()
        self._command = _Command(motion, target, self.world.time, closing)
        self._drive(target, force)
        return motion

    def _drive(self, target: float, force: float) -> None:
        self._force = force
        n = len(self.robot.finger_indices)
        self.world.bc.setJointMotorControlArray(
            self.robot.id,
            self.robot.finger_indices,
            p.POSITION_CONTROL,
            targetPositions=[target] * n,
            targetVelocities=[0.0] * n,
            forces=[force] * n,
            positionGains=[0.05] * n,
            velocityGains=[1.0] * n,
        )

    def _make_weld(self) -> None:
        body = self._pinched()
        if body is None or self._weld is not None:
            return
        bc = self.world.bc
        link = self.robot.links[self.robot.spec.gripper_link]
        state = bc.getLinkState(self.robot.id, link, computeForwardKinematics=True)
        g_pos, g_orn = state[0], state[1]  # constraint frames are relative to the link's inertial frame
        o_pos, o_orn = bc.getBasePositionAndOrientation(body)
        inv_pos, inv_orn = bc.invertTransform(g_pos, g_orn)
        rel_pos, rel_orn = bc.multiplyTransforms(inv_pos, inv_orn, o_pos, o_orn)
        self._weld = bc.createConstraint(
            self.robot.id, link, body, -1, p.JOINT_FIXED, (0, 0, 0), rel_pos, (0, 0, 0), rel_orn, (0, 0, 0, 1)
        )
        bc.changeConstraint(self._weld, maxForce=500.0)
        self._weld_body = body

    def _release_weld(self) -> None:
        if self._weld is not None:
            self.world.bc.removeConstraint(self._weld)
        self._weld = None
        self._weld_body = None
