"""The rover's planar pose from every landmark marker it saw, by weighted least squares with outliers rejected.

A marker found in an image gives its position in the camera's frame far better than its
orientation (a small square far away: a degree of tilt is hardly visible, a decimetre of offset
is). With the camera's pose on the base, each sighting is a point in the base frame that must
coincide with the marker's known position in the world. The base stands upright on the ground
(x, y, yaw), so the fit is a 2-D rigid registration — the weighted Procrustes solution in closed
form — of those points onto the known ones. Every pair of sightings proposes a pose; the one
most sightings agree with (within ``inlier_radius``) wins, and the pose is refitted on those:
a marker mistaken for another, or a bad corner, is left out instead of pulling the rover.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

#: a sighting that lands farther than this from its marker after the fit is an outlier (m)
INLIER_RADIUS = 0.25


@dataclass(frozen=True)
class PlanarFit:
    """The base's pose (x, y, yaw) in the world, which sightings it kept, and their residuals (m)."""

    x: float
    y: float
    yaw: float
    inliers: tuple[bool, ...]
    residuals: tuple[float, ...]

    @property
    def rms(self) -> float:
        kept = [r for r, ok in zip(self.residuals, self.inliers, strict=True) if ok]
        return math.sqrt(sum(r * r for r in kept) / len(kept))


def _procrustes(observed: np.ndarray, known: np.ndarray, weights: np.ndarray) -> tuple[float, np.ndarray]:
    """yaw and translation minimising Σ w |R(yaw)·observed + t − known|²."""
    w = weights / weights.sum()
    o_mean, k_mean = w @ observed, w @ known
    a, b = observed - o_mean, known - k_mean
    yaw = math.atan2(
        float(w @ (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])), float(w @ (a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))
    )
    c, s = math.cos(yaw), math.sin(yaw)
    rotation = np.array([[c, -s], [s, c]])
    return yaw, k_mean - rotation @ o_mean


def _residuals(observed: np.ndarray, known: np.ndarray, yaw: float, t: np.ndarray) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    moved = observed @ np.array([[c, s], [-s, c]]) + t
    return np.asarray(np.linalg.norm(moved - known, axis=1))


def fit_planar_pose(
    observed: np.ndarray, known: np.ndarray, weights: np.ndarray | None = None, *, inlier_radius: float = INLIER_RADIUS
) -> PlanarFit | None:
    """The base pose that maps ``observed`` (N×2, the markers in the base frame) onto ``known``
    (N×2, the same markers in the world); None for fewer than two sightings, or when no two agree."""
    observed, known = np.asarray(observed, dtype=float), np.asarray(known, dtype=float)
    n = len(observed)
    if observed.shape != (n, 2) or known.shape != (n, 2):
        raise ValueError(f"observed and known must both be N×2, not {observed.shape} and {known.shape}")
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    if n < 2:
        return None
    best: tuple[int, float, np.ndarray] | None = None
    for i, j in itertools.combinations(range(n), 2):
        if np.linalg.norm(observed[i] - observed[j]) < 1e-3:  # the same spot twice: no heading from it
            continue
        pair = np.array([i, j])
        yaw, t = _procrustes(observed[pair], known[pair], w[pair])
        residuals = _residuals(observed, known, yaw, t)
        inliers = residuals < inlier_radius
        score = (int(inliers.sum()), -float((w * np.minimum(residuals, inlier_radius) ** 2).sum()))
        if best is None or score > (best[0], best[1]):
            best = (score[0], score[1], inliers)
    if best is None or best[0] < 2:
        return None
    inliers = best[2]
    for _ in range(3):  # refit on the inliers until they stay the same
        yaw, t = _procrustes(observed[inliers], known[inliers], w[inliers])
        residuals = _residuals(observed, known, yaw, t)
        again = residuals < inlier_radius
        if again.sum() < 2 or np.array_equal(again, inliers):
            break
        inliers = again
    return PlanarFit(float(t[0]), float(t[1]), yaw, tuple(bool(v) for v in inliers), tuple(float(r) for r in residuals))


__all__ = ["INLIER_RADIUS", "PlanarFit", "fit_planar_pose"]
