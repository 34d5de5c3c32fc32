"""Moving the arm for the tabletop skills: verified IK, RRTConnect (best of several), toppra.

:class:`ArmMotion` plans for one arm (its pinocchio model and a coal checker of the obstacles
the robot perceived) and executes on the arm device. Poses are of the tool centre point (TCP,
between the fingers), in the robot's base frame. Every failure is a typed :class:`MoveResult`,
never an exception, so the skills can say which stage failed.

Searches are bounded by RRTConnect iterations, not by wall-clock time, and OMPL is seeded with
the run's seed: a trial then takes the same path on an idle and on a loaded machine (a time
budget made the outcome depend on the load). A wall-clock limit stays only as a far-off net.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from primitives.motion.cartesian import cartesian_path
from primitives.motion.collision import CollisionChecker, Obstacle
from primitives.motion.kinematics import RobotModel
from primitives.motion.planner import JointPlanner, seed_ompl
from primitives.motion.timing import Limits, TimingError, time_parametrize
from skiros.device.interfaces import Arm, JointTrajectory, Motion, MotionStatus
from skiros.world.pose import Pose

#: the TCP sits this far along the flange's z (the parallel gripper's fingers)
TCP_OFFSET = Pose((0.0, 0.0, 0.11))
#: the gripper body (base and open fingers) as a box on the flange, for the collision checks
GRIPPER_BOX = Obstacle("gripper", (0.07, 0.21, 0.13), Pose((0.0, 0.0, 0.065)))
#: the parallel gripper's palm (6 × 20 × 5 cm on the flange) and fingers (8 cm long, 1.2 cm thick)
PALM_HEIGHT, FINGER_LENGTH, FINGER_THICKNESS = 0.05, 0.08, 0.012
#: RRTConnect iterations per search, and the wall-clock safety net (s) no search should reach
PLAN_ITERATIONS = 4000
PLAN_WALL_LIMIT = 60.0


def gripper_boxes(opening: float) -> list[Obstacle]:
    """The gripper as two boxes on the flange, padded 5 mm: the palm, and the fingers as far apart
    as ``opening`` (m) — narrower than the palm when they hold something."""
    fingers = (0.04, opening + 2 * FINGER_THICKNESS + 0.01, FINGER_LENGTH)
    return [
        Obstacle("gripper_palm", (0.07, 0.21, PALM_HEIGHT + 0.01), Pose((0.0, 0.0, PALM_HEIGHT / 2))),
        Obstacle("gripper_fingers", fingers, Pose((0.0, 0.0, PALM_HEIGHT + FINGER_LENGTH / 2))),
    ]


@dataclass(frozen=True)
class MoveResult:
    """A plan or a move: ``ok``, the stage that failed (``ik``, ``plan``, ``timing``, ``execute``)."""

    ok: bool
    stage: str = ""
    message: str = ""
    q: np.ndarray | None = None
    path_length: float = 0.0


class ArmMotion:
    """Plans and moves one arm; ``run(motion)`` advances the robot's clock until a motion ends."""

    def __init__(
        self,
        robot: RobotModel,
        arm: Arm,
        run: Callable[[Motion], Motion],
        *,
        rng: np.random.Generator | None = None,
        speed: float = 0.5,
        seed: int | None = None,
        iterations: int = PLAN_ITERATIONS,
    ) -> None:
        """``seed`` seeds OMPL's sampling once, here: the trial's later plans (several runs per
        move, the shortest kept) continue that stream, so a seeded trial repeats (OMPL's stream is
        process-wide: a benchmark runs each trial in a fresh process)."""
        self.robot = robot
        if seed is not None:
            seed_ompl(seed)  # OMPL's seed seed + 1 (it takes no seed 0)
        self.seeded = seed is not None
        self.arm = arm
        self.run = run
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.checker = CollisionChecker(robot)
        self.checker.attach([GRIPPER_BOX])
        self.limits = Limits.from_velocity(robot.velocity_limits, scale=speed, acceleration=2.0)
        self.planner = JointPlanner(self.checker, iterations=iterations, wall_limit=PLAN_WALL_LIMIT)

    def set_obstacles(
        self, obstacles: Iterable[Obstacle], held: Iterable[Obstacle] = (), *, opening: float | None = None
    ) -> None:
        """The scene's boxes (base frame) and what the gripper holds (flange frame); with
        ``opening`` the gripper is its palm and fingers that far apart, else one box that holds
        the open fingers."""
        self.checker.set_obstacles(obstacles)
        self.checker.attach([*(gripper_boxes(opening) if opening is not None else [GRIPPER_BOX]), *held])

    def q(self) -> np.ndarray:
        return np.asarray(self.arm.joint_positions(), dtype=float)

    def tcp(self, q: np.ndarray | None = None) -> Pose:
        return self.robot.fk(self.q() if q is None else q) * TCP_OFFSET

    def ik(
        self,
        tcp_pose: Pose,
        *,
        seed: np.ndarray | None = None,
        position_tolerance: float = 1e-3,
        rotation_tolerance: float = math.radians(0.5),
        collision_free: bool = True,
        seeds: int = 10,
    ) -> MoveResult:
        """A joint configuration for a TCP pose within the tolerances (and collision-free)."""
        flange = tcp_pose * TCP_OFFSET.inverse()
        seed = self.q() if seed is None else seed
        for attempt in range(3):
            start = seed if attempt == 0 else self.robot.random_configuration(self.rng)
            ik = self.robot.ik(
                flange,
                start,
                seeds=seeds,
                rng=self.rng,
                position_tolerance=position_tolerance,
                rotation_tolerance=rotation_tolerance,
            )
            if not ik.ok:
                continue
            q = nearest_turn(ik.q, seed, self.robot.lower, self.robot.upper)
            if not collision_free or self.checker.is_valid(q):
                return MoveResult(True, q=q)
        reason = "in collision" if ik.ok else ik.message
        return MoveResult(False, "ik", f"no IK solution for the TCP at {_fmt(tcp_pose.position)}: {reason}")

    def plan(self, goal: np.ndarray, *, runs: int = 1) -> tuple[MoveResult, np.ndarray | None]:
        """RRTConnect from the current configuration, ``runs`` times, keeping the shortest path
        in joint space (the thesis runs it ten times)."""
        start = self.q()
        planner = self.planner
        best: np.ndarray | None = None
        best_len = math.inf
        message = ""
        for _ in range(max(1, runs)):
            result = planner.plan(start, goal)
            if not result.ok:
                message = result.message
                continue
            length = float(np.linalg.norm(np.diff(result.path, axis=0), axis=1).sum())
            if length < best_len:
                best, best_len = result.path, length
            if len(result.path) == 2:
                break  # a direct move is the shortest there is
        if best is None:
            return MoveResult(False, "plan", message), None
        return MoveResult(True, q=goal, path_length=best_len), best

    def execute_path(self, path: np.ndarray) -> MoveResult:
        try:
            trajectory = time_parametrize(path, self.limits, self.robot.joint_names)
        except TimingError as exc:
            return MoveResult(False, "timing", str(exc))
        return self.execute(trajectory)

    def execute(self, trajectory: JointTrajectory) -> MoveResult:
        motion = self.run(self.arm.execute(trajectory, tracking_tolerance=0.2))
        if motion.status is not MotionStatus.SUCCEEDED:
            return MoveResult(False, "execute", motion.message or str(motion.status))
        return MoveResult(True, q=self.q())

    def move_to(self, goal: np.ndarray, *, runs: int = 1) -> MoveResult:
        """Plan to a joint configuration and go there."""
        planned, path = self.plan(goal, runs=runs)
        if path is None:
            return planned
        return self.execute_path(path)

    def move_to_pose(self, tcp_pose: Pose, *, runs: int = 1) -> MoveResult:
        """IK, plan and move to a TCP pose."""
        ik = self.ik(tcp_pose)
        if not ik.ok or ik.q is None:
            return ik
        return self.move_to(ik.q, runs=runs)

    def move_line(self, offset: tuple[float, float, float], *, check: bool = False) -> MoveResult:
        """Move the TCP along a straight line by ``offset`` (base frame), without re-orienting."""
        distance = float(np.linalg.norm(offset))
        if distance < 1e-6:
            return MoveResult(True, q=self.q())
        direction = np.asarray(offset, dtype=float) / distance
        result = cartesian_path(
            self.robot,
            self.q(),
            distance,
            direction=direction,
            in_tool_frame=False,
            checker=self.checker if check else None,
            limits=self.limits,
        )
        if not result.ok or result.trajectory is None:
            return MoveResult(False, "plan", result.message)
        return self.execute(result.trajectory)


def nearest_turn(q: np.ndarray, seed: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """``q`` with each joint turned by whole turns (2π) to lie nearest ``seed`` within the
    limits: the same tool pose, without a needless swing of a joint that may turn ±2π (an IK
    solution from a random restart lands in any turn)."""
    turns = np.round((np.asarray(seed, dtype=float) - q) / (2 * math.pi))
    out = q + 2 * math.pi * turns
    return np.where((out >= lower) & (out <= upper), out, q)


def _fmt(v: Iterable[float]) -> str:
    return "(" + ", ".join(f"{x:.3f}" for x in v) + ")"


def down_pose(x: float, y: float, z: float, yaw: float = 0.0) -> Pose:
    """A TCP pose pointing straight down (tool z = −world z), turned ``yaw`` about the vertical."""
    flip = Pose((0, 0, 0), (1.0, 0.0, 0.0, 0.0))  # 180° about x: z down
    return Pose((x, y, z), (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))) * flip


__all__ = [
    "GRIPPER_BOX",
    "TCP_OFFSET",
    "ArmMotion",
    "MoveResult",
    "down_pose",
    "gripper_boxes",
    "nearest_turn",
    "pointing_pose",
]


def pointing_pose(position: tuple[float, float, float], target: tuple[float, float, float]) -> Pose:
    """A TCP pose at ``position`` whose tool z points at ``target`` (tool x kept horizontal)."""
    z = np.asarray(target, dtype=float) - np.asarray(position, dtype=float)
    z /= np.linalg.norm(z)
    x = np.cross((0.0, 0.0, 1.0), z)
    x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-6 else np.array([1.0, 0.0, 0.0])
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, position
    return Pose.from_matrix(m)
