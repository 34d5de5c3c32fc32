"""Plane fitting and Euclidean clustering: a table top and the two boxes on it, from a noisy
Kinect-like capture, in the world frame."""

from __future__ import annotations

import math

import numpy as np
import pytest

from devices.sim.noise import DepthNoise
from primitives.perception import (
    PlaneFitError,
    depth_to_cloud,
    euclidean_clusters,
    fit_plane,
    fit_plane_ransac,
    horizontal_planes,
    plane_height,
    points_above,
    refine_plane,
    transform_cloud,
    voxel_downsample,
)
from tests.primitives.perception.scene import BOXES, INTRINSICS, TABLE_TOP, TableScene


def noisy_world_points(scene: TableScene, voxel: float = 0.005) -> np.ndarray:
    frame = scene.capture(DepthNoise.kinect_v1(), seed=3)
    return voxel_downsample(transform_cloud(depth_to_cloud(frame.depth, INTRINSICS), frame.camera_pose), voxel)


def test_ransac_and_refinement_on_a_synthetic_plane() -> None:
    rng = np.random.default_rng(0)
    n = np.array([0.1, -0.2, 1.0]) / np.linalg.norm([0.1, -0.2, 1.0])
    a = np.cross(n, [1.0, 0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    uv = rng.uniform(-0.5, 0.5, (3000, 2))
    pts = 0.3 * n + uv[:, :1] * a + uv[:, 1:] * b + rng.normal(0, 0.002, (3000, 1)) * n
    outliers = rng.uniform(-0.5, 0.5, (600, 3))
    cloud = np.vstack([pts, outliers, [[np.nan] * 3]])
    ransac = fit_plane_ransac(cloud, distance=0.006, seed=1)
    again = fit_plane_ransac(cloud, distance=0.006, seed=1)  # reproducible under a seed
    np.testing.assert_array_equal(again.normal, ransac.normal)
    np.testing.assert_array_equal(again.inliers, ransac.inliers)
    refined = refine_plane(cloud, ransac)
    for plane in (ransac, refined):
        assert abs(float(plane.normal @ n)) > 0.999
        assert len(plane.inliers) >= 2900
    assert refined.rmse <= ransac.rmse + 1e-9
    assert abs(abs(refined.offset) - 0.3) < 0.001
    assert refined.rmse == pytest.approx(0.002, rel=0.2)
    # open3d's RANSAC finds the same plane (not bit-identically: it is multi-threaded)
    o3d_plane = fit_plane(cloud, distance=0.006, seed=1, method="open3d")
    assert abs(float(o3d_plane.normal @ refined.normal)) > 0.9999
    with pytest.raises(PlaneFitError):
        fit_plane(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="unknown RANSAC method"):
        fit_plane(cloud, method="magic")


def test_horizontal_planes_skip_walls() -> None:
    rng = np.random.default_rng(1)
    floor = np.c_[rng.uniform(-1, 1, (4000, 2)), np.zeros(4000)]
    wall = np.c_[np.full(3000, 1.0), rng.uniform(-1, 1, 3000), rng.uniform(0, 2, 3000)]
    shelf = np.c_[rng.uniform(-0.3, 0.3, (2000, 2)), np.full(2000, 0.8)]
    planes = horizontal_planes(np.vstack([wall, floor, shelf]), min_inliers=1000)
    assert [round(plane_height(pl), 3) for pl in planes] == [0.8, 0.0]
    assert all(pl.normal[2] > 0.999 and pl.tilt() < math.radians(1) for pl in planes)
    assert len(planes[0].inliers) == 2000 and 4000 <= len(planes[1].inliers) < 4030  # + wall points at z ≈ 0


def test_plane_fit_finds_the_table_top(table_scene: TableScene) -> None:
    pts = noisy_world_points(table_scene)
    planes = horizontal_planes(pts, distance=0.008, min_inliers=500)
    assert planes, "no horizontal plane"
    top = planes[0]
    assert plane_height(top) == pytest.approx(TABLE_TOP, abs=0.004)
    assert top.normal[2] > math.cos(math.radians(1.0))
    inl = pts[top.inliers]
    assert (np.abs(inl[:, 0]) < 0.52).all() and (np.abs(inl[:, 1]) < 0.42).all()


def test_same_seed_same_planes(table_scene: TableScene) -> None:
    """A fresh capture (same noise seed) and the same RANSAC seed give bit-identical planes:
    normal, offset, fit error and inlier indices."""
    a = horizontal_planes(noisy_world_points(table_scene), distance=0.008, min_inliers=500, seed=4)
    b = horizontal_planes(noisy_world_points(table_scene), distance=0.008, min_inliers=500, seed=4)
    assert len(a) == len(b) > 0
    assert plane_height(a[0]) == pytest.approx(TABLE_TOP, abs=0.004)  # the table top, not some plane
    for pa, pb in zip(a, b, strict=True):
        assert len(pa.inliers) >= 500
        np.testing.assert_array_equal(pa.normal, pb.normal)
        assert (pa.offset, pa.rmse) == (pb.offset, pb.rmse)
        np.testing.assert_array_equal(pa.inliers, pb.inliers)


def test_clustering_separates_two_boxes_and_puts_them_where_they_are(table_scene: TableScene) -> None:
    pts = noisy_world_points(table_scene)
    top = horizontal_planes(pts, distance=0.008, min_inliers=500)[0]
    objects = points_above(pts, top, min_height=0.01, max_height=0.5)
    clusters = euclidean_clusters(objects, tolerance=0.02, min_points=30)
    assert len(clusters) == 2
    found = sorted(clusters, key=lambda c: c.centroid[0])
    for cluster, (half, centre) in zip(found, BOXES, strict=True):
        # points of the box's visible faces, in the world frame, inside the box (noise: 1 cm)
        assert (np.abs(cluster.points - centre) <= np.array(half) + 0.01).mean() > 0.99
        np.testing.assert_allclose(cluster.centroid[:2], centre[:2], atol=max(half[:2]))
        assert cluster.max_bound[2] == pytest.approx(centre[2] + half[2], abs=0.008)


def test_clustering_synthetic() -> None:
    rng = np.random.default_rng(2)
    a = rng.uniform(0, 0.1, (500, 3))
    b = rng.uniform(0, 0.1, (400, 3)) + np.array([0.2, 0.0, 0.0])
    speck = np.array([[1.0, 1.0, 1.0]])
    clusters = euclidean_clusters(np.vstack([a, b, speck]), tolerance=0.03, min_points=10)
    assert [c.size for c in clusters] == [500, 400]
    np.testing.assert_array_equal(np.sort(clusters[1].indices), np.arange(500, 900))
    assert euclidean_clusters(np.vstack([a, b]), tolerance=0.03, max_points=450)[0].size == 400
    assert euclidean_clusters(np.full((3, 3), np.nan)) == []
    with pytest.raises(ValueError):
        euclidean_clusters(a, tolerance=0.0)
