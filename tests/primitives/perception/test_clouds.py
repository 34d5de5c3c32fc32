"""Depth → organized cloud, frames, downsampling, normals."""

from __future__ import annotations

import numpy as np
import pytest

from primitives.perception import (
    depth_to_cloud,
    estimate_normals,
    fit_plane,
    pixel_rays,
    transform_cloud,
    valid_mask,
    valid_points,
    voxel_downsample,
)
from skiros.device.interfaces import CameraIntrinsics
from skiros.world import WorldModel
from skiros.world.pose import Pose
from tests.primitives.perception.scene import BOXES, INTRINSICS, TABLE_TOP, TableScene

K = CameraIntrinsics(64, 48, 50.0, 52.0, 31.5, 23.5, 0.05, 10.0)


def test_pixel_rays_are_cached_and_read_only() -> None:
    rays = pixel_rays(K)
    assert rays is pixel_rays(CameraIntrinsics(*[getattr(K, f) for f in K.__dataclass_fields__]))
    assert rays.shape == (48, 64, 3) and not rays.flags.writeable
    np.testing.assert_allclose(rays[23, 40], ((40 - 31.5) / 50.0, (23 - 23.5) / 52.0, 1.0), rtol=1e-6)


def test_organized_cloud_keeps_nan_and_reprojects() -> None:
    depth = np.full((48, 64), 2.0, np.float32)
    depth[5, 7] = np.nan
    depth[6, 7] = 0.0
    cloud = depth_to_cloud(depth, K)
    assert cloud.shape == (48, 64, 3) and cloud.dtype == np.float32
    assert np.isnan(cloud[5, 7]).all() and np.isnan(cloud[6, 7]).all()
    assert valid_mask(cloud).sum() == 48 * 64 - 2 and len(valid_points(cloud)) == 48 * 64 - 2
    x, y, z = cloud[10, 20]
    assert (K.fx * x / z + K.cx, K.fy * y / z + K.cy, z) == pytest.approx((20, 10, 2.0), abs=1e-4)
    with pytest.raises(ValueError, match="does not match"):
        depth_to_cloud(np.zeros((10, 10), np.float32), K)


def test_transform_cloud() -> None:
    pose = Pose.from_xyz_rpy(1.0, 2.0, 3.0, 0.3, -0.2, 1.1)
    cloud = np.random.default_rng(0).normal(size=(5, 7, 3)).astype(np.float32)
    cloud[0, 0] = np.nan
    out = transform_cloud(cloud, pose)
    assert out.shape == cloud.shape and out.dtype == np.float32 and np.isnan(out[0, 0]).all()
    np.testing.assert_allclose(out[2, 3], pose.transform_point(tuple(cloud[2, 3].astype(float))), atol=1e-5)
    np.testing.assert_allclose(transform_cloud(out, pose.inverse())[1:], cloud[1:], atol=1e-5)


def test_cloud_of_rendered_depth_lies_on_the_rendered_plane(table_scene: TableScene) -> None:
    """Zero-noise depth → cloud → world: the table-top pixels lie on z = 0.7 (plane fit
    residual < 2 mm) and the box points inside the boxes."""
    frame = table_scene.capture()
    assert frame.segmentation is not None
    world = transform_cloud(depth_to_cloud(frame.depth, INTRINSICS), frame.camera_pose)
    table = valid_points(world[frame.segmentation == table_scene.table])
    # the top, away from its edges (the sides are the table too)
    top = table[(np.abs(table[:, 0]) < 0.48) & (np.abs(table[:, 1]) < 0.38) & (table[:, 2] > TABLE_TOP - 0.05)]
    assert len(top) > 20000
    plane = fit_plane(top, distance=0.002)
    assert plane.rmse < 0.002 and len(plane.inliers) > 0.99 * len(top)
    assert abs(plane.normal[2]) > 0.9999
    np.testing.assert_allclose(top[:, 2], TABLE_TOP, atol=2e-3)
    for body, (half, centre) in zip(table_scene.boxes, BOXES, strict=True):
        pts = valid_points(world[frame.segmentation == body])
        assert len(pts) > 500
        assert (np.abs(pts - centre) <= np.array(half) + 2e-3).all()


def test_voxel_downsampling_and_normals(table_scene: TableScene) -> None:
    frame = table_scene.capture()
    k = INTRINSICS
    cloud = depth_to_cloud(frame.depth, k)
    pts = valid_points(cloud)
    down = voxel_downsample(cloud, 0.01)
    assert 0 < len(down) < len(pts) / 5
    # one point per 1 cm voxel (open3d's grid starts half a voxel below the minimum bound)
    keys = np.floor((down - pts.min(axis=0) + 0.005) / 0.01).astype(int)
    assert len(np.unique(keys, axis=0)) == len(down)
    with pytest.raises(ValueError):
        voxel_downsample(cloud, 0.0)
    # normals in the optical frame face the camera (origin)
    p_cam, n_cam = estimate_normals(down, radius=0.03)
    assert np.allclose(np.linalg.norm(n_cam, axis=1), 1.0)
    assert (np.sum(n_cam * -p_cam, axis=1) > 0).mean() > 0.99
    # table-top normals in the world point up, when oriented towards the camera's position
    world = transform_cloud(down, frame.camera_pose)
    p_w, n_w = estimate_normals(world, radius=0.03, camera_location=frame.camera_pose.position)
    on_top = np.abs(p_w[:, 2] - TABLE_TOP) < 0.003
    assert on_top.sum() > 100 and (n_w[on_top, 2] > 0.99).mean() > 0.9


def test_transform_through_the_world_model(lab: WorldModel) -> None:
    """A cloud in a camera element's frame, expressed in the world and in the robot's frame
    through ``wm.pose_of``: the two agree through the robot's pose."""
    cloud = depth_to_cloud(np.full((48, 64), 1.5, np.float32), K)
    in_world = transform_cloud(cloud, lab.pose_of(":camera_left"))
    in_robot = transform_cloud(cloud, lab.pose_of(":camera_left", ":robot"))
    np.testing.assert_allclose(transform_cloud(in_robot, lab.pose_of(":robot")), in_world, atol=1e-5)
    eye = np.array(lab.pose_of(":camera_left").position)
    np.testing.assert_allclose(np.linalg.norm(in_world[23, 31] - eye), np.linalg.norm(cloud[23, 31]), rtol=1e-6)
