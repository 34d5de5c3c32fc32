"""The rover's planar pose from landmark sightings: exact without noise, close with it, a wrong
sighting left out, too few or disagreeing sightings refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from missions.aimm.landmark_fit import fit_planar_pose


def _scene(x: float, y: float, yaw: float, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``n`` markers around the rover (in the world) and where the rover at (x, y, yaw) sees them (in its frame)."""
    known = rng.uniform(-8.0, 8.0, (n, 2)) + np.array([x, y])
    c, s = math.cos(yaw), math.sin(yaw)
    observed = (known - np.array([x, y])) @ np.array([[c, -s], [s, c]])  # R(yaw)^T (known - t), as rows
    return observed, known


def test_exact_sightings_give_the_pose() -> None:
    observed, known = _scene(3.0, -2.0, 2.5, 3, np.random.default_rng(0))
    fit = fit_planar_pose(observed, known)
    assert fit is not None
    assert (fit.x, fit.y, fit.yaw) == pytest.approx((3.0, -2.0, 2.5), abs=1e-9)
    assert all(fit.inliers) and fit.rms < 1e-9


def test_noisy_sightings_and_one_wrong_one() -> None:
    rng = np.random.default_rng(1)
    observed, known = _scene(-4.0, 7.0, -1.0, 6, rng)
    observed = observed + rng.normal(0.0, 0.02, observed.shape)
    observed[2] += (1.5, -0.8)  # a marker taken for another: 1.7 m off
    fit = fit_planar_pose(observed, known)
    assert fit is not None
    assert fit.inliers == (True, True, False, True, True, True)
    assert math.hypot(fit.x + 4.0, fit.y - 7.0) < 0.05 and abs(fit.yaw + 1.0) < 0.02
    assert fit.residuals[2] > 1.0 and fit.rms < 0.05


def test_weights_favour_the_near_markers() -> None:
    rng = np.random.default_rng(2)
    observed, known = _scene(0.0, 0.0, 0.3, 4, rng)
    far = observed.copy()
    far[3] += (0.2, 0.0)  # the far one's depth is the worst measured
    light = fit_planar_pose(far, known, np.array([1.0, 1.0, 1.0, 0.01]), inlier_radius=1.0)
    even = fit_planar_pose(far, known, inlier_radius=1.0)
    assert light is not None and even is not None
    assert math.hypot(light.x, light.y) < math.hypot(even.x, even.y)


def test_too_few_or_disagreeing_sightings_give_nothing() -> None:
    assert fit_planar_pose(np.zeros((1, 2)), np.zeros((1, 2))) is None
    assert fit_planar_pose(np.zeros((2, 2)), np.ones((2, 2))) is None  # the same spot twice: no heading
    with pytest.raises(ValueError, match="N×2"):
        fit_planar_pose(np.zeros((3, 3)), np.zeros((3, 3)))
