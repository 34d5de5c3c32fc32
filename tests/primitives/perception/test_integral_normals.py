"""Integral-image normals: exact on analytic planes, true on rendered table and box faces (with and
without the Kinect noise model), NaN at holes and depth edges, oriented towards the camera."""

from __future__ import annotations

import math

import numpy as np
import pytest

from devices.sim.noise import DepthNoise
from primitives.perception import depth_to_cloud, pixel_rays
from primitives.perception.integral_normals import integral_image_normals
from tests.primitives.perception.scene import INTRINSICS, TableScene


def plane_cloud(normal: np.ndarray, distance: float) -> np.ndarray:
    """The organized cloud of the plane ``normal · p = distance`` seen through INTRINSICS."""
    rays = pixel_rays(INTRINSICS).astype(np.float64)
    depth = distance / (rays @ normal)
    return (rays * depth[..., None]).astype(np.float32)


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.einsum("...i,...i->...", a, b), -1.0, 1.0)))


def test_normals_of_a_tilted_plane_are_exact() -> None:
    normal = np.array([0.3, -0.4, -1.0])
    normal /= np.linalg.norm(normal)  # facing the camera (n · p < 0 for points in front)
    cloud = plane_cloud(-normal, 1.2)
    n = integral_image_normals(cloud, window=7)
    assert n.shape == cloud.shape and n.dtype == np.float32
    r = 3
    inner = n[r:-r, r:-r]
    assert np.isfinite(inner).all(), "every interior pixel of a full plane has a normal"
    assert np.isnan(n[0]).all() and np.isnan(n[:, -1]).all(), "half-windows outside the image → undefined"
    assert float(angle_deg(inner, normal.astype(np.float32)).max()) < 0.15  # float32 sums


def test_holes_and_depth_edges_are_nan_and_normals_face_the_camera() -> None:
    cloud = plane_cloud(np.array([0.0, 0.0, 1.0]), 1.0)
    cloud[100:110, 200:210] = np.nan  # a hole
    cloud[:, 400:] *= 1.3  # a 30 cm step at column 400
    n = integral_image_normals(cloud, window=7, max_depth_change=0.02)
    assert np.isnan(n[100:110, 200:210]).all()
    assert np.isnan(n[240, 397:403]).all(), "windows across the depth step have no normal"
    assert np.isfinite(n[240, 380]).all() and np.isfinite(n[240, 420]).all()
    assert np.isfinite(n[240, 190]).all(), "a window half covered by the hole still has a normal"
    finite = np.isfinite(n).all(axis=2)
    assert (np.einsum("...i,...i->...", n[finite], cloud[finite]) < 0).all()
    np.testing.assert_allclose(n[finite], np.broadcast_to([0.0, 0.0, -1.0], n[finite].shape), atol=1e-3)


def test_bad_input_is_refused_with_a_clear_error() -> None:
    with pytest.raises(ValueError, match="organized"):
        integral_image_normals(np.zeros((10, 3)))
    with pytest.raises(ValueError, match="odd"):
        integral_image_normals(np.zeros((20, 20, 3), np.float32), window=6)
    with pytest.raises(ValueError, match="smaller than the window"):
        integral_image_normals(np.zeros((4, 20, 3), np.float32), window=7)


def world_normals(scene: TableScene, noise: DepthNoise | None, step: int) -> tuple[np.ndarray, np.ndarray]:
    frame = scene.capture(noise, seed=5)
    cloud = depth_to_cloud(frame.depth, INTRINSICS)[::step, ::step]
    n = integral_image_normals(np.ascontiguousarray(cloud), window=7)
    rot = frame.camera_pose.as_matrix()[:3, :3]
    assert frame.segmentation is not None
    return n @ rot.T.astype(np.float32), frame.segmentation[::step, ::step]


@pytest.mark.parametrize(("noise", "step", "median_deg", "p90_deg"), [(None, 1, 0.2, 0.5), ("kinect", 3, 3.0, 7.0)])
def test_rendered_table_and_box_faces(
    table_scene: TableScene, noise: str | None, step: int, median_deg: float, p90_deg: float
) -> None:
    """Table top and box tops point up; the box faces the camera sees (it is at −y, above, between
    the boxes) point −y, or ±x towards the gap between the boxes."""
    n, seg = world_normals(table_scene, DepthNoise.kinect_v1() if noise else None, step)
    up = np.array([0.0, 0.0, 1.0], np.float32)
    table = seg == table_scene.table
    table_n = n[table & np.isfinite(n).all(axis=2)]
    assert len(table_n) > 0.7 * np.count_nonzero(table), "most table pixels have a normal"
    err = angle_deg(table_n, up)
    assert np.median(err) < median_deg and np.percentile(err, 90) < p90_deg
    front = np.array([0.0, -1.0, 0.0], np.float32)
    for body, inward in zip(table_scene.boxes, (1.0, -1.0), strict=True):
        bn = n[(seg == body) & np.isfinite(n).all(axis=2)]
        side = np.array([inward, 0.0, 0.0], np.float32)
        faces = [angle_deg(bn, face) < 30 for face in (up, front, side)]
        for face, on in zip((up, front), faces, strict=False):
            assert on.sum() > 10
            assert np.median(angle_deg(bn[on], face)) < median_deg * 1.5
        assert (faces[0] | faces[1] | faces[2]).mean() > 0.9, "box normals are those of its visible faces"


def test_larger_windows_average_more_noise_away() -> None:
    """Larger windows average more: on a noisy plane the normal error shrinks with the window."""
    rng = np.random.default_rng(0)
    cloud = plane_cloud(np.array([0.0, 0.2, 1.0]) / math.hypot(0.2, 1.0), 1.5)
    cloud *= (1.0 + rng.normal(0.0, 0.002, cloud.shape[:2]))[..., None].astype(np.float32)
    truth = -np.array([0.0, 0.2, 1.0], np.float32) / np.float32(math.hypot(0.2, 1.0))
    errs = [np.nanmedian(angle_deg(integral_image_normals(cloud, window=w), truth)) for w in (3, 7, 15)]
    assert errs[0] > errs[1] > errs[2]
