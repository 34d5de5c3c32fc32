"""A simulated RGB-D camera: PyBullet's TinyRenderer plus the depth-noise model.

:class:`SimRGBDCamera` implements :class:`skiros.device.interfaces.RGBDCamera`. Each capture
renders RGB, the z-buffer and a body-id segmentation with ``pybullet.getCameraImage`` and the
CPU renderer (``ER_TINY_RENDERER``; deterministic and headless, ≈ 90 ms at 640×480), from a view
matrix built from the mount pose and an OpenGL projection matrix built from the pinhole
intrinsics. The z-buffer becomes metric depth along the optical axis with
``far·near / (far − (far − near)·d)``; pixels that hit nothing (``d = 1``) are NaN, and
:class:`~devices.sim.noise.DepthNoise` then adds the noise of a real sensor. A world with a
:class:`~devices.sim.lighting.SceneLighting` is rendered in its light (a sun with shadows, patches,
exposure, sensor noise), and a camera with a :class:`~devices.sim.pose_noise.PoseNoise` reports the
pose the robot believes it captured from, not the truth.

Pixel convention (OpenCV): pixel ``(u, v)`` has its centre at integer coordinates, u right and
v down, so a point ``(x, y, z)`` of the optical frame projects to ``u = fx·x/z + cx``,
``v = fy·y/z + cy``; a centred camera has ``cx = (W − 1)/2``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pybullet as p

from devices.sim.noise import DepthNoise
from devices.sim.pose_noise import PoseNoise
from skiros.device.interfaces import CameraIntrinsics, RGBDCamera, RGBDFrame
from skiros.world.pose import Pose

#: Optical frame (x right, y down, z forward) → OpenGL camera frame (x right, y up, z backward).
_OPTICAL_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])


def intrinsics_from_fov(
    width: int, height: int, hfov_deg: float, *, vfov_deg: float | None = None, near: float = 0.05, far: float = 10.0
) -> CameraIntrinsics:
    """Pinhole intrinsics of a centred camera with horizontal field of view ``hfov_deg``
    (square pixels unless ``vfov_deg`` is given)."""
    if width <= 0 or height <= 0:
        raise ValueError(f"image size must be positive, got {width}×{height}")
    if not 0.0 < hfov_deg < 180.0 or (vfov_deg is not None and not 0.0 < vfov_deg < 180.0):
        raise ValueError(f"field of view must be in (0°, 180°), got {hfov_deg}° / {vfov_deg}°")
    if not 0.0 < near < far:
        raise ValueError(f"clipping planes must satisfy 0 < near < far, got {near}, {far}")
    fx = width / 2.0 / math.tan(math.radians(hfov_deg) / 2.0)
    fy = fx if vfov_deg is None else height / 2.0 / math.tan(math.radians(vfov_deg) / 2.0)
    return CameraIntrinsics(width, height, fx, fy, (width - 1) / 2.0, (height - 1) / 2.0, near, far)


def kinect_v1_intrinsics(near: float = 0.05, far: float = 10.0) -> CameraIntrinsics:
    """The Kinect v1 depth camera: 640×480, f ≈ 580 px (≈ 57° × 45°)."""
    return CameraIntrinsics(640, 480, 580.0, 580.0, 319.5, 239.5, near, far)


def realsense_d435_intrinsics(near: float = 0.05, far: float = 12.0) -> CameraIntrinsics:
    """A RealSense D435 depth stream at 640×480 (87° × 58°, the depth imager's field of view)."""
    return intrinsics_from_fov(640, 480, 87.0, vfov_deg=58.0, near=near, far=far)


#: TinyRenderer samples a pixel at its corner, not its centre, and pybullet flips the rows: a
#: projection for pixel centres would show the image shifted by (+½, −½) px. Rendering with the
#: principal point moved by this offset puts pixel centres where the intrinsics say (measured:
#: the covered pixels of boxes are exactly those whose centres fall inside the projected face).
TINY_RENDERER_PIXEL_OFFSET = (-0.5, 0.5)


def look_at(
    eye: tuple[float, float, float],
    target: tuple[float, float, float],
    up: tuple[float, float, float] = (0.0, 0.0, 1.0),
) -> Pose:
    """The optical-frame pose (x right, y down, z forward) of a camera at ``eye`` looking at
    ``target`` with ``up`` pointing up in the image."""
    z = np.asarray(target, dtype=np.float64) - np.asarray(eye, dtype=np.float64)
    if np.linalg.norm(z) < 1e-9:
        raise ValueError("look_at: eye and target coincide")
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError(f"look_at: the view direction {tuple(z)} is parallel to up {up}")
    x /= np.linalg.norm(x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, eye
    return Pose.from_matrix(m)


def projection_matrix(k: CameraIntrinsics, pixel_offset: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """The 4×4 OpenGL projection matrix of pinhole intrinsics (OpenCV pixel convention: pixel
    centres at integer coordinates), with the principal point moved by ``pixel_offset`` px."""
    w, h, n, f = k.width, k.height, k.near, k.far
    cx, cy = k.cx + pixel_offset[0], k.cy + pixel_offset[1]
    return np.array(
        [
            [2.0 * k.fx / w, 0.0, 1.0 - 2.0 * (cx + 0.5) / w, 0.0],
            [0.0, 2.0 * k.fy / h, 2.0 * (cy + 0.5) / h - 1.0, 0.0],
            [0.0, 0.0, -(f + n) / (f - n), -2.0 * f * n / (f - n)],
            [0.0, 0.0, -1.0, 0.0],
        ]
    )


def view_matrix(optical_pose: Pose) -> np.ndarray:
    """The 4×4 OpenGL view matrix (world → GL camera) of an optical frame's world pose."""
    return np.linalg.inv(optical_pose.as_matrix() @ _OPTICAL_TO_GL)


def zbuffer_to_depth(zbuffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """Metric depth along the optical axis (float32 m) from an OpenGL z-buffer in [0, 1];
    pixels at the far plane (nothing hit) are NaN."""
    d = np.asarray(zbuffer, dtype=np.float64)
    depth = far * near / (far - (far - near) * d)
    depth[d >= 1.0 - 1e-7] = np.nan
    return depth.astype(np.float32)


def _gl(matrix: np.ndarray) -> list[float]:
    """Column-major flattening, as pybullet takes its matrices."""
    return [float(v) for v in matrix.flatten(order="F")]


class SimRGBDCamera(RGBDCamera):
    """An RGB-D camera in a PyBullet world.

    ``world`` is any object with a ``client`` attribute (the pybullet physics client id);
    ``mount()`` returns the optical frame's world pose (x right, y down, z forward) at the time
    of the call, so a camera on a moving link follows it. ``noise=None`` renders exact depth.
    ``seed`` seeds the noise generator: the n-th capture of two cameras with one seed in one
    scene is identical. ``clock()`` gives the frame stamp (simulated seconds); without it the
    stamp is ``world.time`` if the world has one (attribute or method), else 0.

    A world with a ``lighting`` attribute (a :class:`~devices.sim.lighting.SceneLighting`) is
    rendered under that light, its patches, exposure and sensor noise. ``pose_noise`` (a
    :class:`~devices.sim.pose_noise.PoseNoise`, or :meth:`set_pose_noise` later) makes each frame's
    ``camera_pose`` the robot's belief instead of the truth. Both draw from their own generator
    (seeded by ``seed``), so the depth noise of a capture does not depend on them.
    """

    def __init__(
        self,
        world: Any,
        name: str,
        mount: Callable[[], Pose],
        intrinsics: CameraIntrinsics,
        noise: DepthNoise | None = None,
        seed: int = 0,
        *,
        clock: Callable[[], float] | None = None,
        pose_noise: PoseNoise | None = None,
    ) -> None:
        super().__init__(name)
        if not hasattr(world, "client"):
            raise TypeError(f"camera '{name}': the world must have a pybullet 'client' id, got {world!r}")
        self._world = world
        self._mount = mount
        self._intrinsics = intrinsics
        self.noise = noise if noise is not None else DepthNoise.none()
        self._rng = np.random.default_rng(seed)
        self._scene_rng = np.random.default_rng([seed, 1])
        self._clock = clock
        self._projection = _gl(projection_matrix(intrinsics, TINY_RENDERER_PIXEL_OFFSET))
        self.pose_noise: PoseNoise | None = None
        self._calibration = Pose()
        if pose_noise is not None:
            self.set_pose_noise(pose_noise)

    def set_pose_noise(self, noise: PoseNoise | None) -> None:
        """Report believed poses with ``noise`` (a fresh calibration error is drawn), or the truth (None)."""
        self.pose_noise = noise
        self._calibration = noise.calibration_error(self._scene_rng) if noise is not None else Pose()

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intrinsics

    def extrinsics(self) -> Pose:
        return self._mount()

    def _stamp(self) -> float:
        if self._clock is not None:
            return float(self._clock())
        t = getattr(self._world, "time", None)
        if callable(t):
            t = t()
        return float(t) if isinstance(t, int | float) else 0.0

    def render(self, pose: Pose | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact RGB (H, W, 3) uint8, depth (H, W) float32 with NaN for no hit, and the body-id
        segmentation (H, W) int32 (-1 = background), from ``pose`` (default: the mount)."""
        k = self._intrinsics
        pose = self._mount() if pose is None else pose
        lighting = getattr(self._world, "lighting", None)
        _, _, rgba, zbuf, seg = p.getCameraImage(
            k.width,
            k.height,
            viewMatrix=_gl(view_matrix(pose)),
            projectionMatrix=self._projection,
            renderer=p.ER_TINY_RENDERER,
            physicsClientId=self._world.client,
            **(lighting.render_options() if lighting is not None else {}),
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)[..., :3].copy()
        depth = zbuffer_to_depth(np.asarray(zbuf, dtype=np.float32).reshape(k.height, k.width), k.near, k.far)
        segmentation = np.asarray(seg, dtype=np.int32).reshape(k.height, k.width)
        return rgb, depth, segmentation

    def capture(self) -> RGBDFrame:
        t0 = time.perf_counter()
        pose = self._mount()
        rgb, depth, segmentation = self.render(pose)
        lighting = getattr(self._world, "lighting", None)
        if lighting is not None:
            rgb = lighting.apply(rgb, depth, pose, self._intrinsics, self._scene_rng)
        t1 = time.perf_counter()
        noisy = self.noise.apply(depth, self._intrinsics, self._rng)
        t2 = time.perf_counter()
        believed = pose if self.pose_noise is None else self.pose_noise.belief(pose, self._calibration, self._scene_rng)
        return RGBDFrame(
            rgb=rgb,
            depth=noisy,
            segmentation=segmentation,
            camera_pose=believed,
            stamp=self._stamp(),
            info={"camera": self.name, "render_s": t1 - t0, "noise_s": t2 - t1, "renderer": "tiny"},
        )
