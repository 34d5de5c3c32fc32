"""Device interfaces: what primitives may ask of an arm, a gripper, an RGB-D camera, a range
scanner, a base.

A simulated device (``devices/sim``) and a real driver implement the same interface, so
nothing above the device layer changes between them. Commands do not block: they start
a motion and return a :class:`Motion` handle that the caller polls (a skill does so once
per tick); time passes through the clock (a simulator steps its physics when a
simulated clock advances).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from skiros.device.manager import Device
from skiros.world.pose import Pose


class MotionStatus(StrEnum):
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"  # e.g. a collision or a tracking error beyond the tolerance
    STOPPED = "stopped"


@dataclass
class Motion:
    """A motion in progress; devices update it as time passes."""

    status: MotionStatus = MotionStatus.RUNNING
    message: str = ""
    progress: float = 0.0
    max_tracking_error: float = 0.0

    @property
    def done(self) -> bool:
        return self.status is not MotionStatus.RUNNING


@dataclass(frozen=True)
class JointTrajectory:
    """Time-parametrized joint positions: ``times`` (N,) from 0, ``positions`` (N, dof);
    velocities and accelerations (N, dof) where the parametrization provides them."""

    joint_names: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray | None = None
    accelerations: np.ndarray | None = None

    @property
    def duration(self) -> float:
        return float(self.times[-1]) if len(self.times) else 0.0

    def sample(self, t: float) -> np.ndarray:
        """Joint positions at time ``t`` (linear between samples, clamped at the ends)."""
        t = min(max(t, 0.0), self.duration)
        return np.array([np.interp(t, self.times, self.positions[:, j]) for j in range(self.positions.shape[1])])


class Arm(Device, ABC):
    """A manipulator: joint state, trajectory execution with tracking monitoring, stop."""

    kind = "arm"

    @property
    @abstractmethod
    def joint_names(self) -> tuple[str, ...]: ...

    @property
    @abstractmethod
    def model_path(self) -> str:
        """The URDF the arm's kinematics come from (for the motion primitives)."""

    @abstractmethod
    def joint_positions(self) -> np.ndarray: ...

    @abstractmethod
    def execute(self, trajectory: JointTrajectory, *, tracking_tolerance: float = 0.05) -> Motion:
        """Start following ``trajectory``; the motion fails if the tracking error exceeds the
        tolerance (radians) or the arm collides."""

    @abstractmethod
    def stop(self) -> None: ...


class Gripper(Device, ABC):
    kind = "gripper"

    @abstractmethod
    def open(self, width: float | None = None) -> Motion: ...

    @abstractmethod
    def close(self, force: float = 40.0) -> Motion: ...

    @abstractmethod
    def width(self) -> float: ...

    @abstractmethod
    def force(self) -> float: ...

    @abstractmethod
    def grasp_detected(self) -> bool:
        """True when the fingers stopped on an object (sensed, as a real gripper reports it)."""


@dataclass(frozen=True)
class CameraIntrinsics:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    near: float
    far: float

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass
class RGBDFrame:
    """One capture: ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) float32 metres with NaN where the
    sensor returned nothing, ``segmentation`` (H, W) int32 ids — for scoring only, never for
    perception — and the camera pose in the world when it was taken."""

    rgb: np.ndarray
    depth: np.ndarray
    segmentation: np.ndarray | None
    camera_pose: Pose
    stamp: float
    info: dict[str, object] = field(default_factory=dict)


class RGBDCamera(Device, ABC):
    kind = "camera"

    @property
    @abstractmethod
    def intrinsics(self) -> CameraIntrinsics: ...

    @abstractmethod
    def extrinsics(self) -> Pose:
        """The optical frame's pose in the world now (x right, y down, z forward)."""

    @abstractmethod
    def capture(self) -> RGBDFrame: ...


@dataclass
class RangeScan:
    """One sweep of a range sensor (a 3D LADAR, a 2D laser): ``ranges`` (N,) metres along each
    ray with NaN where nothing returned within ``max_range`` (or the return dropped out),
    ``directions`` (N, 3) unit vectors in the sensor frame (x forward, z up), the sensor's pose in
    the world when it swept, and the time stamp."""

    ranges: np.ndarray
    directions: np.ndarray
    sensor_pose: Pose
    stamp: float
    max_range: float
    info: dict[str, object] = field(default_factory=dict)

    def points(self) -> np.ndarray:
        """The returns as world points (M, 3) (NaN rays left out)."""
        ok = np.isfinite(self.ranges)
        local = self.directions[ok] * self.ranges[ok, None]
        m = self.sensor_pose.as_matrix()
        return local @ m[:3, :3].T + m[:3, 3]

    def ray_ends(self) -> np.ndarray:
        """Where every ray ended in the world (N, 3): its return, or ``max_range`` out for no return
        (what the sensor saw to be free)."""
        r = np.where(np.isfinite(self.ranges), self.ranges, self.max_range)
        m = self.sensor_pose.as_matrix()
        return (self.directions * r[:, None]) @ m[:3, :3].T + m[:3, 3]


class RangeScanner(Device, ABC):
    """A range sensor that sweeps rays (a scanning LADAR, a planar laser) and measures where they hit."""

    kind = "range_scanner"

    @property
    @abstractmethod
    def max_range(self) -> float: ...

    @abstractmethod
    def scan(self) -> RangeScan: ...


class MobileBase(Device, ABC):
    kind = "base"

    @abstractmethod
    def pose(self) -> Pose: ...

    @abstractmethod
    def go_to(self, pose: Pose) -> Motion: ...

    @abstractmethod
    def follow_path(self, poses: list[Pose]) -> Motion: ...


@dataclass(frozen=True)
class OperatorReport:
    """What the robot tells its operator when it stops: ``kind`` (``wrong_part``,
    ``empty_pallet``, ``failure`` …), a message for humans, the element concerned and its
    world position (so an operator knows where to look)."""

    kind: str
    message: str
    element: str | None = None
    position: tuple[float, float, float] | None = None


class Operator(Device, ABC):
    """A human (or a script standing in for one) the robot reports to and waits for.

    ``ask`` blocks until the operator answers: ``"continue"`` or ``"abort"``. The robot is
    stopped meanwhile, as seed 002's end user requires."""

    kind = "operator"
    ANSWERS = ("continue", "abort")

    @abstractmethod
    def ask(self, report: OperatorReport) -> str: ...
