"""Point clouds from depth images: organized clouds, frames, downsampling and normals.

numpy does the per-pixel work: the unit-depth ray of every pixel, ``((u − cx)/fx, (v − cy)/fy, 1)``,
is computed once per :class:`~skiros.device.interfaces.CameraIntrinsics` and cached, so a cloud
is one multiplication by the depth image (≈ 10 ms at 640×480 instead of rebuilding the pixel
grid each frame). open3d does the neighbourhood work: voxel downsampling and normal estimation
(KD-tree search, PCA of the neighbourhood, orientation towards the camera).

Clouds are ``(H, W, 3)`` float32 ("organized", pixel-aligned, NaN where the depth is missing) or
``(N, 3)`` float64 arrays of valid points; frames follow the interface: the optical frame is x
right, y down, z forward. To express a cloud in another frame pass the camera's pose in it,
e.g. ``transform_cloud(cloud, wm.pose_of(camera, "skiros:World"))`` or the frame's
``camera_pose`` (its pose in the world).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import open3d as o3d

from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose


@lru_cache(maxsize=32)
def pixel_rays(intrinsics: CameraIntrinsics) -> np.ndarray:
    """The (H, W, 3) float32 rays at unit depth of every pixel (read-only, cached per intrinsics:
    a pure function of immutable intrinsics, so sharing it is safe)."""
    k = intrinsics
    rays = np.empty((k.height, k.width, 3), dtype=np.float32)
    rays[..., 0] = ((np.arange(k.width, dtype=np.float64) - k.cx) / k.fx)[None, :]
    rays[..., 1] = ((np.arange(k.height, dtype=np.float64) - k.cy) / k.fy)[:, None]
    rays[..., 2] = 1.0
    rays.setflags(write=False)
    return rays


@lru_cache(maxsize=32)
def subsampled_rays(intrinsics: CameraIntrinsics, step: int) -> np.ndarray:
    """The rays of every ``step``-th row and column, contiguous (read-only, cached): a strided
    view of :func:`pixel_rays` costs 2–3× more per multiplication by a subsampled depth image."""
    rays = np.ascontiguousarray(pixel_rays(intrinsics)[::step, ::step])
    rays.setflags(write=False)
    return rays


def depth_to_cloud(depth: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """The organized cloud (H, W, 3) float32 in the optical frame of a metric depth image;
    pixels without depth (NaN, ≤ 0 or infinite) are NaN."""
    d = np.asarray(depth, dtype=np.float32)
    if d.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(f"depth of shape {d.shape} does not match intrinsics {intrinsics.width}×{intrinsics.height}")
    d = np.where(np.isfinite(d) & (d > 0), d, np.float32(np.nan))
    return pixel_rays(intrinsics) * d[..., None]


def valid_points(cloud: np.ndarray) -> np.ndarray:
    """The (N, 3) float64 finite points of an organized or unorganized cloud."""
    pts = np.asarray(cloud).reshape(-1, 3)
    return pts[np.isfinite(pts).all(axis=1)].astype(np.float64)


def valid_mask(cloud: np.ndarray) -> np.ndarray:
    """Boolean mask (H, W) — or (N,) — of the finite points of a cloud."""
    return np.isfinite(np.asarray(cloud)).all(axis=-1)


def transform_cloud(cloud: np.ndarray, pose: Pose) -> np.ndarray:
    """``cloud`` (..., 3) expressed in the frame where the cloud's frame has pose ``pose``
    (p' = R p + t); NaN points stay NaN, the shape and dtype are kept."""
    pts = np.asarray(cloud)
    m = pose.as_matrix()
    rot = m[:3, :3].astype(pts.dtype if pts.dtype.kind == "f" else np.float64)
    return pts @ rot.T + m[:3, 3].astype(rot.dtype)


def to_open3d(points: np.ndarray, normals: np.ndarray | None = None) -> o3d.geometry.PointCloud:
    """An open3d point cloud of the valid points (and their normals, if given)."""
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(valid_points(points)))
    if normals is not None:
        pcd.normals = o3d.utility.Vector3dVector(np.asarray(normals, dtype=np.float64).reshape(-1, 3))
    return pcd


def voxel_downsample(points: np.ndarray, voxel: float) -> np.ndarray:
    """Valid points averaged per ``voxel``-sized cube (open3d ``voxel_down_sample``), (M, 3)."""
    if voxel <= 0:
        raise ValueError(f"voxel size must be positive, got {voxel}")
    return np.asarray(to_open3d(points).voxel_down_sample(voxel).points)


def estimate_normals(
    points: np.ndarray,
    *,
    radius: float = 0.02,
    max_nn: int = 30,
    camera_location: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals of the valid points from a hybrid radius / k-NN neighbourhood (open3d
    ``estimate_normals``), oriented towards ``camera_location`` (the origin for a cloud in the
    optical frame; the camera's position for a transformed cloud). Returns (points, normals)."""
    pcd = to_open3d(points)
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    pcd.orient_normals_towards_camera_location(np.asarray(camera_location, dtype=np.float64))
    return np.asarray(pcd.points), np.asarray(pcd.normals)
