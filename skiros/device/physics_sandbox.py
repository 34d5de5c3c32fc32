"""The physics sandbox: a simulator a robot owns to try actions before it acts.

A robot that "simulates before it executes" (seed 004) builds a twin of what it perceives and
runs candidate actions in it. The twin's physics engine is a device like a camera: only the
device layer may import an engine, so primitives drive the sandbox through this interface and
never see PyBullet. A sandbox holds bodies built from :class:`BodySpec` (compounds of convex
primitives with the mass, friction and restitution the robot *believes*), steps physics, and
renders RGB-D images from any camera pose. Nothing in it is the world: it is the robot's own
model, and may be as wrong as the robot's perception was.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from skiros.device.interfaces import CameraIntrinsics
from skiros.device.manager import Device
from skiros.world.pose import Pose

#: the primitive shapes a body is made of, and the numbers each takes in ``ShapePart.dims``
SHAPE_KINDS = {"box": 3, "cylinder": 2, "capsule": 2, "sphere": 1}


@dataclass(frozen=True)
class ShapePart:
    """One convex piece of a body: ``kind`` box (``dims`` = half extents x, y, z), cylinder or
    capsule (radius, length along z) or sphere (radius), at ``pose`` in the body frame."""

    kind: str
    dims: tuple[float, ...]
    pose: Pose = field(default_factory=Pose.identity)
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)

    def __post_init__(self) -> None:
        want = SHAPE_KINDS.get(self.kind)
        if want is None:
            raise ValueError(f"shape kind '{self.kind}' is not one of {', '.join(SHAPE_KINDS)}")
        if len(self.dims) != want or not all(np.isfinite(d) and d > 0 for d in self.dims):
            raise ValueError(f"a {self.kind} needs {want} positive dimensions, not {self.dims}")


@dataclass(frozen=True)
class BodySpec:
    """A body to simulate: its parts, world pose and physical properties (``mass`` 0 = static)."""

    name: str
    parts: tuple[ShapePart, ...]
    pose: Pose
    mass: float = 0.0
    friction: float = 0.6
    restitution: float = 0.0
    rolling_friction: float = 0.0005
    spinning_friction: float = 0.001

    def __post_init__(self) -> None:
        if not self.parts:
            raise ValueError(f"body '{self.name}' has no parts")
        if self.mass < 0 or self.friction < 0 or not 0.0 <= self.restitution <= 1.0:
            raise ValueError(
                f"body '{self.name}': mass {self.mass} and friction {self.friction} must be ≥ 0, "
                f"restitution {self.restitution} in [0, 1]"
            )


@dataclass
class SandboxImage:
    """A rendering of the sandbox: RGB (H, W, 3) uint8, metric depth (H, W) float32 (NaN where
    nothing was hit), and the name of the body seen at each pixel (``labels[i]`` for id ``i`` in
    ``body_ids``, -1 background). The sandbox is the robot's own model, so knowing which of its
    bodies a pixel shows is no ground truth of the world."""

    rgb: np.ndarray
    depth: np.ndarray
    body_ids: np.ndarray
    labels: dict[int, str]
    camera_pose: Pose
    intrinsics: CameraIntrinsics

    def mask(self, name: str) -> np.ndarray:
        """The pixels showing body ``name``."""
        ids = [i for i, n in self.labels.items() if n == name]
        return np.isin(self.body_ids, ids)


class PhysicsSandbox(Device, ABC):
    """A private physics world: add bodies, step, read its own predicted state, render."""

    kind = "physics_sandbox"

    @abstractmethod
    def clear(self) -> None:
        """Remove every body."""

    @abstractmethod
    def add_body(self, spec: BodySpec) -> None:
        """Add a body (a name already there is replaced)."""

    @abstractmethod
    def remove_body(self, name: str) -> None:
        """Remove a body; an unknown name raises ``KeyError``."""

    @abstractmethod
    def names(self) -> list[str]:
        """The bodies' names."""

    @abstractmethod
    def set_pose(self, name: str, pose: Pose) -> None:
        """Put a body at a world pose, at rest."""

    @abstractmethod
    def body_pose(self, name: str) -> Pose:
        """Where the sandbox's physics has a body now (the twin's prediction, not the world)."""

    @abstractmethod
    def simulate(self, seconds: float) -> None:
        """Advance the sandbox's physics."""

    @abstractmethod
    def render(self, camera_pose: Pose, intrinsics: CameraIntrinsics) -> SandboxImage:
        """Render RGB-D from an optical frame (x right, y down, z forward) at ``camera_pose``."""

    @abstractmethod
    def save(self) -> int:
        """Remember the current state; returns a handle for :meth:`restore`."""

    @abstractmethod
    def restore(self, handle: int) -> None:
        """Return to a saved state (bodies added since are removed)."""


__all__ = ["SHAPE_KINDS", "BodySpec", "PhysicsSandbox", "SandboxImage", "ShapePart"]
