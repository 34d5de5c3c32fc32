"""The depth-noise model: statistics, determinism, quantization, dropout and range."""

from __future__ import annotations

import math

import numpy as np
import pytest

from devices.sim.noise import DepthNoise
from skiros.device.interfaces import CameraIntrinsics

K = CameraIntrinsics(640, 480, 580.0, 580.0, 319.5, 239.5, 0.05, 10.0)


def flat(z: float, k: CameraIntrinsics = K) -> np.ndarray:
    return np.full((k.height, k.width), z, dtype=np.float32)


def tilted_plane(angle_deg: float, z0: float = 1.5, k: CameraIntrinsics = K) -> tuple[np.ndarray, np.ndarray]:
    """Depth of a plane through (0, 0, z0) whose normal is tilted ``angle_deg`` about the camera's
    y axis, and the true incidence angle per pixel."""
    t = math.tan(math.radians(angle_deg))
    u = ((np.arange(k.width) - k.cx) / k.fx)[None, :].repeat(k.height, 0)
    v = ((np.arange(k.height) - k.cy) / k.fy)[:, None].repeat(k.width, 1)
    with np.errstate(divide="ignore"):
        z = z0 / (1.0 - t * u)  # plane z = z0 + t·x
    z[(z <= 0) | (z > 50)] = np.nan
    n = np.array([-t, 0.0, 1.0]) / math.hypot(t, 1.0)
    rays = np.stack([u, v, np.ones_like(u)], -1)
    theta = np.arccos(np.abs(rays @ n) / np.linalg.norm(rays, axis=-1))
    return z.astype(np.float32), theta


def test_zero_noise_returns_the_depth_unchanged() -> None:
    depth, _ = tilted_plane(40.0)
    depth[10:20, 10:20] = np.nan
    out = DepthNoise.none().apply(depth, K, rng=3)
    np.testing.assert_array_equal(out, depth)
    assert out is not depth and out.dtype == np.float32
    assert DepthNoise.none().is_zero and not DepthNoise.kinect_v1().is_zero


def test_same_seed_same_result_and_generators_are_accepted() -> None:
    depth, _ = tilted_plane(30.0)
    noise = DepthNoise.kinect_v1()
    a = noise.apply(depth, K, rng=7)
    b = noise.apply(depth, K, rng=np.random.default_rng(7))
    c = noise.apply(depth, K, rng=8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c, equal_nan=True)


@pytest.mark.parametrize("preset", [DepthNoise.kinect_v1(), DepthNoise.realsense_d435()])
def test_axial_sigma_grows_with_z_squared(preset: DepthNoise) -> None:
    """Without quantization and lateral noise, the measured σ on a frontal plane matches
    a + b (z − z0)² (the angular term is small near the image centre) within 5 %."""
    noise = preset.with_(disparity_step=0.0, depth_unit=0.0, lateral_px=0.0, edge_dropout=0.0)
    k = CameraIntrinsics(400, 300, 580.0, 580.0, 199.5, 149.5, 0.05, 10.0)  # ±19° × ±14°: θ small
    measured, expected = [], []
    for z in (0.8, 1.5, 2.5, 3.5):
        out = noise.apply(flat(z, k), k, rng=int(z * 10))
        assert np.isfinite(out).all()
        err = out.astype(np.float64) - z
        assert abs(err.mean()) < 5 * err.std() / math.sqrt(err.size) + 1e-6  # unbiased
        measured.append(err.std())
        expected.append(float(noise.axial_sigma(np.array(z))))
    np.testing.assert_allclose(measured, expected, rtol=0.05)
    # and it is quadratic: σ − a against (z − z0)² is a line through the origin with slope b
    zz = np.array([0.8, 1.5, 2.5, 3.5])
    slope = np.polyfit((zz - noise.axial_z0) ** 2, np.array(measured) - noise.axial_a, 1)[0]
    assert slope == pytest.approx(noise.axial_b, rel=0.1)


def test_sigma_grows_towards_grazing_incidence() -> None:
    noise = DepthNoise.kinect_v1()
    s0, s60, s80 = noise.axial_sigma(np.array([1.0, 1.0, 1.0]), np.radians([0.0, 60.0, 80.0]))
    assert s0 < s60 < s80
    assert s0 == pytest.approx(0.0012 + 0.0019 * 0.36)


def test_disparity_quantization_levels() -> None:
    """Depths come in levels Δz = z² / (f b) · step apart (≈ 11.5 mm at 2 m for a Kinect)."""
    noise = DepthNoise.kinect_v1().with_(depth_unit=0.0, lateral_px=0.0, edge_dropout=0.0)
    out = noise.apply(flat(2.0), K, rng=1)
    levels = np.unique(out[np.isfinite(out)])
    spacing = np.diff(levels)
    expected = float(noise.quantization_step(2.0, K.fx))
    assert expected == pytest.approx(4.0 / (580 * 0.075) / 8)
    central = spacing[np.abs(levels[:-1] - 2.0) < 0.02]
    np.testing.assert_allclose(central, expected, rtol=0.03)
    # quantization adds variance (≈ Δz²/12) on top of the Gaussian σ
    sigma = float(noise.axial_sigma(np.array(2.0)))
    assert np.nanstd(out) > sigma


def test_dropout_at_grazing_angles() -> None:
    noise = DepthNoise.kinect_v1().with_(edge_dropout=0.0, max_range=100.0, min_range=0.0)
    depth, theta = tilted_plane(0.0)
    out = noise.apply(depth, K, rng=2)
    assert np.isnan(out).mean() == 0.0
    depth, theta = tilted_plane(60.0)
    out = noise.apply(depth, K, rng=2)
    lost = np.isnan(out)
    graze = theta > noise.max_incidence + math.radians(2)  # margin: lateral noise moves pixels
    frontal = theta < noise.max_incidence - math.radians(2)
    assert graze.sum() > 1000 and frontal.sum() > 1000
    assert lost[graze].mean() > 0.99
    assert lost[frontal].mean() < 0.01


def test_dropout_at_depth_edges_is_random_with_the_given_rate() -> None:
    noise = DepthNoise.kinect_v1().with_(lateral_px=0.0, edge_dropout=0.5)
    depth = flat(1.0)
    depth[:, 320:] = 2.0  # a step: columns 319 and 320 are beside the discontinuity
    out = noise.apply(depth, K, rng=4)
    edge = np.isnan(out[:, 319:321])
    assert 0.4 < edge.mean() < 0.6
    assert not np.isnan(out[:, :318]).any() and not np.isnan(out[:, 322:]).any()
    # a missing pixel's neighbours are edge pixels too
    depth = flat(1.0)
    depth[100, 100] = np.nan
    outs = [noise.with_(edge_dropout=1.0).apply(depth, K, rng=s) for s in range(2)]
    for o in outs:
        assert np.isnan(o[99:102, 100]).all() and np.isnan(o[100, 99:102]).all()
        assert np.isnan(o).sum() == 5


def test_range_limits_give_nan() -> None:
    noise = DepthNoise.kinect_v1()
    depth = flat(2.0)
    depth[:, :100] = 6.0  # beyond 4.5 m
    depth[:, 540:] = 0.3  # closer than 0.4 m
    out = noise.apply(depth, K, rng=5)
    assert np.isnan(out[:, :95]).all() and np.isnan(out[:, 545:]).all()  # lateral noise: ±5 px margin
    assert np.isfinite(out[:, 110:530]).mean() > 0.999
    assert np.isnan(DepthNoise.realsense_d435().apply(flat(14.0), K)).all()  # σ(14 m) ≈ 0.5 m: 8σ beyond
    assert np.isfinite(DepthNoise.realsense_d435().apply(flat(8.0), K)).mean() > 0.999


def test_lateral_noise_frays_edges_but_keeps_surfaces() -> None:
    noise = DepthNoise.kinect_v1().with_(edge_dropout=0.0, axial_a=0.0, axial_b=0.0, axial_c=0.0, depth_unit=0.0)
    noise = noise.with_(disparity_step=0.0)
    depth = flat(1.0)
    depth[:, 320:] = 1.5
    out = noise.apply(depth, K, rng=6)
    assert set(np.unique(out).tolist()) == {1.0, 1.5}
    # near the edge some pixels read the other side, far from it none do
    assert (out[:, 318:322] != depth[:, 318:322]).mean() > 0.05
    np.testing.assert_array_equal(out[:, :310], depth[:, :310])


def test_bad_input() -> None:
    with pytest.raises(ValueError, match=r"\(H, W\)"):
        DepthNoise.kinect_v1().apply(np.zeros((4, 4, 1), np.float32), K)
