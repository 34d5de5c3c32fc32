"""Multi-resolution surfel maps: statistics against analytic shapes, view directions, files."""

from __future__ import annotations

import numpy as np
import pytest

from primitives.perception.surfel_map import FORMAT_VERSION, SurfelMap, build_surfel_map, view_bins

RES = (0.02, 0.01, 0.005)


def plane_points(step: float = 0.0005, size: float = 0.1) -> np.ndarray:
    g = np.arange(0.0, size, step) + step / 2
    x, y = np.meshgrid(g, g)
    return np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1)


def test_plane_surfels_have_the_plane_statistics() -> None:
    pts = plane_points()
    m = build_surfel_map(pts, (0.05, 0.05, 0.5), resolutions=RES)
    assert m.resolutions == RES
    for lvl in m.levels:
        assert lvl.count.sum() == len(pts)  # every point in exactly one surfel
        assert len(lvl) == round(0.1 / lvl.resolution) ** 2
        np.testing.assert_allclose(lvl.mean[:, 2], 0.0, atol=1e-12)
        np.testing.assert_allclose(lvl.normal, np.tile([0.0, 0.0, 1.0], (len(lvl), 1)), atol=1e-9)
        # a uniformly covered square of side r: variance r²/12 along x and y, 0 along z
        np.testing.assert_allclose(lvl.cov[:, 0, 0], lvl.resolution**2 / 12, rtol=0.02)
        np.testing.assert_allclose(lvl.cov[:, 1, 1], lvl.resolution**2 / 12, rtol=0.02)
        np.testing.assert_allclose(lvl.cov[:, 2, 2], 0.0, atol=1e-15)
        # voxel means at the voxel centres
        np.testing.assert_allclose(lvl.mean[:, :2], (lvl.keys[:, :2] + 0.5) * lvl.resolution, atol=1e-9)
        assert (lvl.bins == 4).all()  # seen from +z


def test_sphere_surfels_point_outwards_and_lie_on_the_surface() -> None:
    rng = np.random.default_rng(0)
    d = rng.normal(size=(200_000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    r = 0.05
    pts = r * d
    m = build_surfel_map(pts, 3.0 * pts, resolutions=RES)  # each point seen from outside, radially
    fine = m.levels[-1]
    radial = fine.mean / np.linalg.norm(fine.mean, axis=1, keepdims=True)
    assert np.median(np.einsum("ij,ij->i", radial, fine.normal)) > 0.99
    # means of a curved patch lie slightly inside the sphere (the sagitta, ≤ res²/(8 r) ≈ 0.1 mm here)
    dist = np.linalg.norm(fine.mean, axis=1)
    assert np.all(dist <= r + 1e-9) and np.median(r - dist) < 0.0005


def test_opposite_views_keep_two_surfels_per_voxel() -> None:
    pts = plane_points(step=0.001, size=0.02)
    both = np.concatenate([pts, pts + np.array([0.0, 0.0, 0.002])])
    viewpoints = np.concatenate([np.tile([0.01, 0.01, 1.0], (len(pts), 1)), np.tile([0.01, 0.01, -1.0], (len(pts), 1))])
    m = build_surfel_map(both, viewpoints, resolutions=(0.02,))
    lvl = m.levels[0]
    assert len(lvl) == 2 and sorted(lvl.bins.tolist()) == [4, 5]
    assert sorted(np.round(lvl.mean[:, 2], 6).tolist()) == [0.0, 0.002]
    assert np.round(lvl.normal[lvl.bins == 5, 2], 6).tolist() == [-1.0]


def test_view_bins() -> None:
    assert view_bins(
        np.array([[1, 0.2, 0], [-1, 0, 0.5], [0, 0.9, 0.1], [0, -1, 0], [0.1, 0, 1], [0, 0, -1]])
    ).tolist() == [
        0,
        1,
        2,
        3,
        4,
        5,
    ]


def test_save_and_load_round_trip(tmp_path) -> None:
    rng = np.random.default_rng(1)
    pts = rng.uniform(-0.05, 0.05, (5000, 3))
    colors = rng.integers(0, 255, (5000, 3), dtype=np.uint8)
    m = build_surfel_map(pts, (0.0, 0.0, 1.0), colors=colors, resolutions=RES, min_count=2, meta={"part": "x"})
    path = m.save(tmp_path / "m.npz")
    back = SurfelMap.load(path)
    assert back.meta == {"part": "x"} and back.resolutions == m.resolutions
    for a, b in zip(m.levels, back.levels, strict=True):
        for name in ("keys", "bins", "count", "mean", "cov", "normal", "color"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert (back.levels[0].color >= 0).all() and (back.levels[0].color <= 1).all()


def test_other_format_versions_are_refused(tmp_path) -> None:
    path = tmp_path / "old.npz"
    np.savez(path, format_version=np.array(FORMAT_VERSION + 1), resolutions=np.array([0.01]), meta=np.array("{}"))
    with pytest.raises(ValueError, match="format version"):
        SurfelMap.load(path)


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match="viewpoints"):
        build_surfel_map(np.zeros((10, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="no finite points"):
        build_surfel_map(np.full((4, 3), np.nan), (0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="resolutions"):
        build_surfel_map(np.zeros((10, 3)), (0.0, 0.0, 1.0), resolutions=(0.0,))
