"""The simulated arm: executes joint trajectories with position-controlled motors.

On every physics step the arm's motors get the trajectory's position (and velocity) for the
end of that step, with the URDF's effort limits as motor forces. After the step the tracking
error (largest joint deviation from the target) is measured and contacts are checked: the
motion fails, and the arm holds where it is, when the error exceeds the tolerance or a robot
link touches anything but the object held between the fingers. A contact the motion started in
(a part that came to lean on a finger when it was released, an obstacle the arm was stopped at)
stops it only when it presses deeper — by the collision depth more than at the start — or moves
to another link: a move away from it, or sliding off it, is what a protective stop allows too
(it reacts to rising force, not to a touch that is already there and easing).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as p

from devices.sim.robot import RobotBody
from devices.sim.world import SimWorld
from skiros.device.interfaces import Arm, JointTrajectory, Motion, MotionStatus

#: after the last sample, the arm settles until it is this close (rad) and this slow (rad/s)
SETTLE_ERROR = 0.01
SETTLE_SPEED = 0.05
#: the longest wait for settling before the motion is judged by its final error
SETTLE_TIME = 1.0


@dataclass
class _Execution:
    trajectory: JointTrajectory
    order: np.ndarray  # trajectory column of each arm joint
    start: float
    tolerance: float
    motion: Motion
    target: np.ndarray
    settle_since: float | None = None
    #: penetration (m) of every contact the motion started in, by (body, robot link)
    initial_contacts: dict[tuple[int, int], float] | None = None


class SimArm(Arm):
    """The arm of a simulated robot (UR10 or Panda) in a :class:`~devices.sim.world.SimWorld`.

    ``held_bodies`` tells which bodies the gripper holds (their contacts are no collisions);
    ``collision_depth`` is the penetration (m) from which a contact counts as a collision.
    """

    def __init__(
        self,
        name: str,
        world: SimWorld,
        robot: RobotBody,
        *,
        held_bodies: Callable[[], set[int]] = set,
        collision_depth: float = 0.001,
        position_gain: float = 0.3,
        velocity_gain: float = 1.0,
    ) -> None:
        super().__init__(name)
        self.world = world
        self.robot = robot
        self.held_bodies = held_bodies
        self.collision_depth = collision_depth
        self.position_gain = position_gain
        self.velocity_gain = velocity_gain
        spec = robot.spec
        self._names = tuple(spec.arm_joints)
        infos = [robot.joints[n] for n in self._names]
        self.lower = np.array([j.lower for j in infos])
        self.upper = np.array([j.upper for j in infos])
        self.effort = np.array([j.effort if j.effort > 0 else 100.0 for j in infos])
        self.velocity_limits = np.array([j.velocity for j in infos])
        #: the frame the motion primitives plan for, and the tool centre point between the fingers
        self.tool_frame = spec.tool_frame
        self.tcp_frame = spec.tcp_link
        self._active: _Execution | None = None
        self._hold = self.joint_positions()
        self._command(self._hold, np.zeros(len(self._names)))
        world.add_listener(self)

    # -- Arm interface ----------------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._names

    @property
    def model_path(self) -> str:
        return str(self.robot.urdf)

    def joint_positions(self) -> np.ndarray:
        states = self.world.bc.getJointStates(self.robot.id, self.robot.arm_indices)
        return np.array([s[0] for s in states])

    def joint_velocities(self) -> np.ndarray:
        states = self.world.bc.getJointStates(self.robot.id, self.robot.arm_indices)
        return np.array([s[1] for s in states])

    def execute(self, trajectory: JointTrajectory, *, tracking_tolerance: float = 0.05) -> Motion:
        """Start following ``trajectory`` (its joints in any order, all arm joints present).

        A trajectory outside the joint limits, or not starting near the current positions, gives
        a FAILED motion at once; a malformed one (names, shapes, times) raises ``ValueError``.
        """
        order = self._check_shape(trajectory)
        motion = Motion()
        with self.world.lock:
            if self._active is not None and not self._active.motion.done:
                self._finish(MotionStatus.STOPPED, "preempted by a new trajectory")
            positions = trajectory.positions[:, order]
            low = positions < self.lower - 1e-9
            high = positions > self.upper + 1e-9
            if low.any() or high.any():
                row, j = np.argwhere(low | high)[0]
                motion.status = MotionStatus.FAILED
                motion.message = (
                    f"trajectory point {row} puts {self._names[j]} at {positions[row, j]:.4f} rad, "
                    f"outside its limits [{self.lower[j]:.4f}, {self.upper[j]:.4f}]"
                )
                return motion
            start_error = np.abs(positions[0] - self.joint_positions())
            if start_error.max() > tracking_tolerance:
                j = int(start_error.argmax())
                motion.status = MotionStatus.FAILED
                motion.message = (
                    f"trajectory starts {start_error[j]:.4f} rad away from the current position of "
                    f"{self._names[j]} (tolerance {tracking_tolerance})"
                )
                return motion
            self._active = _Execution(
                trajectory, order, self.world.time, tracking_tolerance, motion, positions[0].copy()
            )
            self._active.initial_contacts = self._contacts()
        return motion

    def stop(self) -> None:
        """Stop now and hold the current position."""
        with self.world.lock:
            if self._active is not None and not self._active.motion.done:
                self._finish(MotionStatus.STOPPED, "stopped")
            else:
                self._hold_here()

    # -- physics ----------------------------------------------------------------------
    def before_step(self, t: float) -> None:
        ex = self._active
        if ex is None or ex.motion.done:
            return
        tau = t + self.world.time_step - ex.start
        traj = ex.trajectory
        target = traj.sample(tau)[ex.order]
        if traj.velocities is not None and tau < traj.duration:
            velocity = np.array([np.interp(tau, traj.times, traj.velocities[:, k]) for k in ex.order])
        elif tau < traj.duration:
            h = 1e-3
            velocity = (traj.sample(tau + h)[ex.order] - traj.sample(tau - h)[ex.order]) / (2 * h)
        else:
            velocity = np.zeros(len(target))
        ex.target = target
        self._command(target, velocity)

    def after_step(self, t: float) -> None:
        ex = self._active
        if ex is None or ex.motion.done:
            return
        q = self.joint_positions()
        error = np.abs(q - ex.target)
        worst = float(error.max())
        motion = ex.motion
        motion.max_tracking_error = max(motion.max_tracking_error, worst)
        tau = t - ex.start
        duration = ex.trajectory.duration
        motion.progress = min(1.0, tau / duration) if duration > 0 else 1.0
        collision = self._collision()
        if collision:
            self._finish(MotionStatus.FAILED, f"collision at t={tau:.3f} s: {collision}")
            return
        if worst > ex.tolerance:
            j = int(error.argmax())
            self._finish(
                MotionStatus.FAILED,
                f"tracking error {worst:.4f} rad on {self._names[j]} at t={tau:.3f} s exceeds {ex.tolerance}",
            )
            return
        if tau + 1e-9 >= duration:
            speed = float(np.abs(self.joint_velocities()).max())
            if worst <= SETTLE_ERROR and speed <= SETTLE_SPEED:
                self._finish(
                    MotionStatus.SUCCEEDED, f"reached the goal (max tracking error {motion.max_tracking_error:.4f} rad)"
                )
            elif ex.settle_since is None:
                ex.settle_since = t
            elif t - ex.settle_since > SETTLE_TIME:
                self._finish(MotionStatus.SUCCEEDED, f"settled {worst:.4f} rad from the goal")

    # -- internals --------------------------------------------------------------------
    def _check_shape(self, trajectory: JointTrajectory) -> np.ndarray:
        names = list(trajectory.joint_names)
        missing = [n for n in self._names if n not in names]
        if missing:
            raise ValueError(f"trajectory for {self.name} lacks joints {missing} (has {names})")
        positions = np.asarray(trajectory.positions, dtype=float)
        times = np.asarray(trajectory.times, dtype=float)
        if positions.ndim != 2 or positions.shape != (len(times), len(names)) or len(times) == 0:
            raise ValueError(
                f"trajectory positions of shape {positions.shape} do not match {len(times)} times × {len(names)} joints"
            )
        if not (np.isfinite(positions).all() and np.isfinite(times).all()):
            raise ValueError("trajectory has non-finite times or positions")
        if abs(times[0]) > 1e-9 or (len(times) > 1 and np.any(np.diff(times) <= 0)):
            raise ValueError("trajectory times must start at 0 and increase strictly")
        return np.array([names.index(n) for n in self._names])

    def _command(self, target: np.ndarray, velocity: np.ndarray) -> None:
        n = len(self._names)
        self.world.bc.setJointMotorControlArray(
            self.robot.id,
            self.robot.arm_indices,
            p.POSITION_CONTROL,
            targetPositions=[float(v) for v in target],
            targetVelocities=[float(v) for v in velocity],
            forces=[float(v) for v in self.effort],
            positionGains=[self.position_gain] * n,
            velocityGains=[self.velocity_gain] * n,
        )

    def _hold_here(self) -> None:
        self._hold = self.joint_positions()
        self._command(self._hold, np.zeros(len(self._names)))

    def _finish(self, status: MotionStatus, message: str) -> None:
        ex = self._active
        assert ex is not None
        ex.motion.status = status
        ex.motion.message = message
        if status is MotionStatus.SUCCEEDED:
            final = ex.trajectory.positions[-1][ex.order]
            self._command(final, np.zeros(len(final)))
        else:
            self._hold_here()

    def _contacts(self) -> dict[tuple[int, int], float]:
        """The deepest penetration (m) of each (body, robot link) in contact now (the held parts,
        the robot itself and its base left out)."""
        held = self.held_bodies()
        deepest: dict[tuple[int, int], float] = {}
        for c in self.world.bc.getContactPoints(bodyA=self.robot.id):
            other, link, depth = c[2], c[3], -c[8]
            if other == self.robot.id or link == -1 or other in held or depth <= 0.0:
                continue
            deepest[(other, link)] = max(depth, deepest.get((other, link), 0.0))
        return deepest

    def _collision(self) -> str:
        """A description of the first robot contact that is a collision, or ''."""
        bc, robot = self.world.bc, self.robot
        held: set[int] | None = None
        initial = (self._active.initial_contacts if self._active is not None else None) or {}
        for c in bc.getContactPoints(bodyA=robot.id):
            other, link, depth = c[2], c[3], c[8]
            if other == robot.id or link == -1 or depth > -self.collision_depth:
                continue
            if held is None:
                held = self.held_bodies()
            if other in held:
                continue
            if (other, link) in initial and -depth <= initial[(other, link)] + self.collision_depth:
                continue  # a contact the motion started in, not pressed deeper
            element = self.world.element_of(other)
            what = self.world.wm.ns.compact(element) if element else f"body {other}"
            link_name = next((n for n, i in robot.links.items() if i == link), str(link))
            return f"link {link_name} hit {what} ({-depth * 1000:.1f} mm deep)"
        return ""
