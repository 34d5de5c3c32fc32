"""Wrist-camera views of one kitting part on a table, rendered by devices/sim, for the part
localization and verification tests (ground truth only for the assertions)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from devices.sim.noise import DepthNoise
from devices.sim.part_views import PartOnTable
from primitives.perception.clouds import depth_to_cloud, transform_cloud
from primitives.perception.part_models import PartSpec, load_part_model, resolve_part
from primitives.perception.planes import Plane, fit_plane
from primitives.perception.surfel_map import SurfelMap
from skiros.device.interfaces import CameraIntrinsics, RGBDFrame
from skiros.world.pose import Pose

TABLE_TOP = 0.75
KINECT_V1 = DepthNoise.kinect_v1()


@dataclass
class PartView:
    """One rendered view: the frame, the support plane fitted to it, the detection's expected
    centroid (the true centre moved by up to ``centroid_error``) and the true pose."""

    frame: RGBDFrame
    intrinsics: CameraIntrinsics
    plane: Plane
    expected_centroid: np.ndarray
    truth: np.ndarray


def render_part_view(
    spec: PartSpec,
    yaw: float,
    xy: tuple[float, float] = (0.0, 0.0),
    *,
    seed: int = 0,
    noise: DepthNoise | None = KINECT_V1,
    centroid_error: float = 0.02,
) -> PartView:
    """The part resting on the table at ``xy`` with ``yaw``, seen from a wrist camera 0.5 m
    above it (Kinect v1 noise by default)."""
    assert spec.size is not None
    pose = Pose((xy[0], xy[1], TABLE_TOP + spec.size[2] / 2), tuple(Rotation.from_euler("z", yaw).as_quat()))
    scene = PartOnTable.create(spec.mesh, pose, table_top=TABLE_TOP, noise=noise)
    try:
        frame = scene.capture(scene.camera_above(), seed=seed)
    finally:
        scene.close()
    cloud = transform_cloud(depth_to_cloud(frame.depth, scene.intrinsics), frame.camera_pose)
    plane = fit_plane(cloud, distance=0.005, seed=seed).facing((0.0, 0.0, 1.0))
    rng = np.random.default_rng(seed + 1000)
    offset = rng.normal(size=3)
    offset *= centroid_error * rng.uniform() / max(np.linalg.norm(offset), 1e-9)
    expected = np.asarray(pose.position) + offset
    return PartView(frame, scene.intrinsics, plane, expected, pose.as_matrix())


def perturbed(truth: np.ndarray, translation: float, angle_deg: float, seed: int) -> np.ndarray:
    """``truth`` moved by ``translation`` (m) and turned by ``angle_deg`` about a random axis
    through the part's origin."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=3)
    axis = rng.normal(size=3)
    out = truth.copy()
    out[:3, :3] = (
        Rotation.from_rotvec(math.radians(angle_deg) * axis / np.linalg.norm(axis)).as_matrix() @ truth[:3, :3]
    )
    out[:3, 3] += translation * d / np.linalg.norm(d)
    return out


def trained_model(part: str, tmp_path_factory) -> tuple[PartSpec, SurfelMap]:
    """The part's spec and its surfel model, trained once per test session (stored under the
    session's base temporary folder, reused by every module that asks)."""
    spec = resolve_part(part)
    folder = tmp_path_factory.getbasetemp() / "part_models"
    return spec, load_part_model(spec, folder, progress=None)
