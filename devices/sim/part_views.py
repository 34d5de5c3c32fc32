"""Rendered views of a single part: training views on a sphere cap and a part-on-a-table scene.

:func:`render_training_views` builds a small PyBullet (DIRECT) world that holds only the part's
mesh at the origin (its part frame), and captures RGB-D frames with :class:`~devices.sim.camera.SimRGBDCamera` from
viewpoints on a sphere cap around it, looking at the origin. The frames' camera poses are in the
part frame, so the clouds fuse into a model without any registration (the paper's training
phase, where view poses are known or optimized).

:class:`PartOnTable` is the scene of the localization tests and benches: a table, one part mesh
at a given pose on it, and a camera (the wrist camera's view) that captures with the depth-noise
model. Ground truth (the part's pose) is what the caller put there; perception never reads it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pybullet as p

from devices.sim.camera import SimRGBDCamera, look_at
from devices.sim.noise import DepthNoise
from devices.sim.quiet import quiet_output
from devices.sim.robot import MODELS_DIR
from skiros.device.interfaces import CameraIntrinsics, RGBDFrame
from skiros.world.model_files import ModelFileError, resolve_model_uri
from skiros.world.pose import Pose

#: the simulator's part colour (devices.sim.world)
PART_RGBA = (0.85, 0.45, 0.15, 1.0)
TABLE_RGBA = (0.55, 0.55, 0.52, 1.0)
#: the default depth noise of the scenes (frozen, shared safely)
KINECT_V1 = DepthNoise.kinect_v1()
#: a Kinect v1-like camera (as devices.sim.DEFAULT_INTRINSICS)
WRIST_INTRINSICS = CameraIntrinsics(width=640, height=480, fx=525.0, fy=525.0, cx=319.5, cy=239.5, near=0.05, far=6.0)


def resolve_mesh_uri(uri: str, mesh_dirs: tuple[str | Path, ...] = (), base: Path | None = None) -> Path:
    """The file of a ``skiros:meshUri`` as the simulator finds it (``package://``, absolute,
    ``file://``, or relative to ``base`` — the folder of the file that names it —, the current
    folder, one of ``mesh_dirs``, or ``devices/sim/models``); FileNotFoundError naming the places."""
    try:
        return resolve_model_uri(uri, base=base, dirs=[*mesh_dirs, MODELS_DIR])
    except ModelFileError as exc:
        raise FileNotFoundError(f"mesh not found: {exc}") from None


def sphere_cap_viewpoints(
    n: int, *, radius: float = 0.5, min_elevation_deg: float = 25.0, max_elevation_deg: float = 90.0
) -> list[Pose]:
    """``n`` optical-frame poses on a sphere cap of ``radius`` around the origin, looking at it:
    a Fibonacci spiral in the elevation band (deterministic, evenly spread)."""
    if n <= 0:
        raise ValueError(f"the number of views must be positive, got {n}")
    if not 0.0 <= min_elevation_deg < max_elevation_deg <= 90.0:
        raise ValueError(f"elevations must satisfy 0 <= min < max <= 90, got {min_elevation_deg}, {max_elevation_deg}")
    z_lo, z_hi = math.sin(math.radians(min_elevation_deg)), math.sin(math.radians(max_elevation_deg))
    golden = math.pi * (3.0 - math.sqrt(5.0))
    poses = []
    for i in range(n):
        z = z_hi - (z_hi - z_lo) * (i + 0.5) / n
        r = math.sqrt(max(0.0, 1.0 - z * z))
        az = golden * i
        eye = (radius * r * math.cos(az), radius * r * math.sin(az), radius * z)
        up = (0.0, 0.0, 1.0) if r > 1e-3 else (1.0, 0.0, 0.0)
        poses.append(look_at(eye, (0.0, 0.0, 0.0), up))
    return poses


class _Client:
    """A DIRECT pybullet client (the ``world`` a SimRGBDCamera needs)."""

    def __init__(self) -> None:
        with quiet_output():
            self.client = p.connect(p.DIRECT)

    def close(self) -> None:
        if self.client >= 0:
            p.disconnect(self.client)
            self.client = -1


def _mesh_body(client: int, mesh: Path, pose: Pose, rgba: tuple[float, float, float, float]) -> int:
    if not Path(mesh).is_file():
        raise FileNotFoundError(f"part mesh not found: {mesh}")
    vis = p.createVisualShape(p.GEOM_MESH, fileName=str(mesh), rgbaColor=rgba, physicsClientId=client)
    return p.createMultiBody(0, -1, vis, tuple(pose.position), tuple(pose.orientation), physicsClientId=client)


def render_training_views(
    mesh: str | Path,
    *,
    views: int = 30,
    radius: float = 0.5,
    intrinsics: CameraIntrinsics = WRIST_INTRINSICS,
    noise: DepthNoise | None = None,
    seed: int = 0,
    min_elevation_deg: float = 25.0,
) -> list[RGBDFrame]:
    """RGB-D frames of the part ``mesh`` alone (at the origin of its part frame) from ``views``
    viewpoints on a sphere cap; ``frame.camera_pose`` is the camera's pose in the part frame.
    ``noise=None`` renders exact depth."""
    world = _Client()
    try:
        _mesh_body(world.client, Path(mesh), Pose(), PART_RGBA)
        frames = []
        for i, pose in enumerate(sphere_cap_viewpoints(views, radius=radius, min_elevation_deg=min_elevation_deg)):
            camera = SimRGBDCamera(world, f"train_{i}", _fixed(pose), intrinsics, noise, seed + i)
            frames.append(camera.capture())
        return frames
    finally:
        world.close()


@dataclass
class PartOnTable:
    """A table with one part on it and a camera; build with :meth:`create`, free with
    :meth:`close`. ``part_pose`` is the part frame's world pose (ground truth, for scoring)."""

    world: _Client
    part_body: int
    part_pose: Pose
    table_top: float
    intrinsics: CameraIntrinsics
    noise: DepthNoise | None

    @classmethod
    def create(
        cls,
        mesh: str | Path,
        part_pose: Pose,
        *,
        table_top: float = 0.75,
        intrinsics: CameraIntrinsics = WRIST_INTRINSICS,
        noise: DepthNoise | None = KINECT_V1,
    ) -> PartOnTable:
        world = _Client()
        c = world.client
        half = (0.6, 0.6, table_top / 2.0)
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=TABLE_RGBA, physicsClientId=c)
        p.createMultiBody(0, col, vis, (0.0, 0.0, table_top / 2.0), physicsClientId=c)
        body = _mesh_body(c, Path(mesh), part_pose, PART_RGBA)
        return cls(world, body, part_pose, table_top, intrinsics, noise)

    def camera_above(self, height: float = 0.5, offset: tuple[float, float] = (0.08, 0.0)) -> Pose:
        """A wrist-camera pose ``height`` above the part's origin, moved by ``offset`` (x, y)
        in the world, looking at the part (x of the image along world −y)."""
        x, y, z = self.part_pose.position
        return look_at((x + offset[0], y + offset[1], z + height), (x, y, z), up=(1.0, 0.0, 0.0))

    def capture(self, camera_pose: Pose, seed: int = 0) -> RGBDFrame:
        camera = SimRGBDCamera(self.world, "wrist", lambda: camera_pose, self.intrinsics, self.noise, seed)
        return camera.capture()

    def close(self) -> None:
        self.world.close()


__all__ = [
    "PART_RGBA",
    "WRIST_INTRINSICS",
    "PartOnTable",
    "render_training_views",
    "resolve_mesh_uri",
    "sphere_cap_viewpoints",
]


def _fixed(pose: Pose) -> Callable[[], Pose]:
    """A camera mount that stays at ``pose``."""
    return lambda: pose
