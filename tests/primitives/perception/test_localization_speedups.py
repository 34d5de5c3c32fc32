"""The faster paths of localization give what the plain ones give: a batch of E-steps what each
pose's E-step gives alone, several starts what each start's registration gives, segmentation's
image-form prefilter the points of lifting every pixel, the dense voxel grouping ``np.unique``'s
groups (performance issue 20; the timing itself is ``skiros bench localization``)."""

from __future__ import annotations

import numpy as np
import pytest

from primitives.perception.clouds import pixel_rays
from primitives.perception.part_segmentation import _near_pixels, segment_part
from primitives.perception.surfel_math import inverse_and_logdet, log_determinants, rotated_covariances
from primitives.perception.surfel_registration import (
    _scene_view,
    associate,
    associate_poses,
    initial_poses,
    register,
    register_starts,
    scene_map,
)
from primitives.perception.voxel_groups import DENSE_LIMIT, unique_codes, voxel_codes
from tests.primitives.perception.part_scenes import render_part_view, trained_model


@pytest.fixture(scope="module")
def alternator(tmp_path_factory):
    return trained_model("alternator", tmp_path_factory)


@pytest.fixture(scope="module")
def view(alternator):
    spec, _ = alternator
    return render_part_view(spec, 0.7, (0.01, 0.02), seed=11)


def _same_associations(a, b) -> None:
    np.testing.assert_array_equal(a.scene, b.scene)
    np.testing.assert_array_equal(a.model, b.model)
    for name in ("weight", "residual", "info", "predicted"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-12, atol=1e-15)
    assert a.log_likelihood == pytest.approx(b.log_likelihood, rel=1e-12)
    assert a.matched == b.matched


def test_a_batch_of_e_steps_is_each_pose_alone(alternator, view) -> None:
    _, model = alternator
    seg = segment_part(view.frame, view.intrinsics, view.plane, view.expected_centroid)
    scene = scene_map(seg, model.resolutions)
    poses = [*initial_poses(seg, model), view.truth]
    far = view.truth.copy()
    far[:3, 3] += 1.0  # no model surfel near any scene surfel: an empty association in the batch
    poses.append(far)
    for m_lvl, s_lvl in zip(model.levels, scene.levels, strict=True):
        v = _scene_view(s_lvl, seg.camera_position)
        batch = associate_poses(s_lvl, m_lvl, poses, v)
        assert len(batch) == len(poses)
        for pose, got in zip(poses, batch, strict=True):
            _same_associations(got, associate(s_lvl, m_lvl, pose, v))
        assert batch[-1].log_likelihood == -np.inf and len(batch[-1].scene) == 0
        assert len(batch[-2].scene) > 0 and batch[-2].matched > 0


def test_several_starts_register_as_each_alone(alternator, view) -> None:
    _, model = alternator
    seg = segment_part(view.frame, view.intrinsics, view.plane, view.expected_centroid)
    scene = scene_map(seg, model.resolutions)
    starts = initial_poses(seg, model)
    together = register_starts(model, scene, starts, seg.camera_position, stop_level=2)
    for start, got in zip(starts, together, strict=True):
        alone = register(model, scene, start, seg.camera_position, stop_level=2)
        np.testing.assert_allclose(got.matrix, alone.matrix, atol=1e-12)
        assert [s.iterations for s in got.levels] == [s.iterations for s in alone.levels]


def test_segmentation_keeps_the_points_of_lifting_every_pixel(alternator, view) -> None:
    seg = segment_part(view.frame, view.intrinsics, view.plane, view.expected_centroid)
    # the plain way: every valid pixel lifted to the world, then the search cylinder
    depth = np.asarray(view.frame.depth, dtype=np.float32)
    pose = view.frame.camera_pose.as_matrix()
    ok = np.isfinite(depth) & (depth > 0)
    pts = (pixel_rays(view.intrinsics)[ok] * depth[ok][:, None]) @ pose[:3, :3].T.astype(np.float32)
    pts = pts + pose[:3, 3].astype(np.float32)
    up = view.plane.facing((0.0, 0.0, 1.0))
    height = pts @ up.normal.astype(np.float32) + np.float32(up.offset)
    horizontal = np.hypot(pts[:, 0] - view.expected_centroid[0], pts[:, 1] - view.expected_centroid[1])
    inside = (height >= 0.006) & (height <= 0.25) & (horizontal <= 0.15)
    rows, cols = np.nonzero(ok)
    cylinder = {(int(r), int(c)) for r, c in zip(rows[inside], cols[inside], strict=True)}
    segment = {(int(r), int(c)) for r, c in seg.pixels}
    assert segment <= cylinder and len(segment) > 0.8 * len(cylinder)  # the part: most of the cylinder
    # the image-form prefilter keeps every pixel of the cylinder (and a margin more)
    near_r, near_c = _near_pixels(
        depth, pixel_rays(view.intrinsics), pose, view.expected_centroid, up, (0.006, 0.25), 0.15
    )
    near = {(int(r), int(c)) for r, c in zip(near_r, near_c, strict=True)}
    assert cylinder <= near and len(near) < 1.2 * len(cylinder)


def test_dense_voxel_groups_are_unique_groups() -> None:
    rng = np.random.default_rng(4)
    keys = rng.integers(-40, 40, size=(5000, 3))
    code, lo, span, cells = voxel_codes(keys)
    assert np.array_equal(lo, keys.min(axis=0)) and cells == int(np.prod(span)) <= DENSE_LIMIT
    want = np.unique(code, return_inverse=True, return_counts=True)
    for got, expected in zip(unique_codes(code, cells), want, strict=True):
        np.testing.assert_array_equal(got, expected.reshape(-1))
    huge = np.array([0, 5, DENSE_LIMIT * 4, 5])  # beyond the dense limit: np.unique
    uniq, inverse, counts = unique_codes(huge, DENSE_LIMIT * 4 + 1)
    assert (
        uniq.tolist() == [0, 5, DENSE_LIMIT * 4] and inverse.tolist() == [0, 1, 2, 1] and counts.tolist() == [1, 2, 1]
    )


def test_closed_form_covariance_algebra() -> None:
    rng = np.random.default_rng(9)
    a = rng.normal(size=(50, 3, 3))
    cov = a @ a.transpose(0, 2, 1) + 0.1 * np.eye(3)
    inv, logdet = inverse_and_logdet(cov)
    np.testing.assert_allclose(inv, np.linalg.inv(cov), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(logdet, np.linalg.slogdet(cov)[1], rtol=1e-12)
    np.testing.assert_allclose(log_determinants(cov), logdet, rtol=1e-12)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    rows = rng.integers(0, 50, size=80)  # more rows than matrices, and fewer
    for pick in (rows, rows[:20]):
        np.testing.assert_allclose(rotated_covariances(cov, q, pick), q @ cov[pick] @ q.T, atol=1e-12)
