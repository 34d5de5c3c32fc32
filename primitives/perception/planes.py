"""Plane fitting: RANSAC (seeded numpy by default, open3d ``segment_plane`` on request),
least-squares refinement (numpy SVD) and horizontal-plane extraction (a table top, a pallet,
the floor).

RANSAC finds the dominant plane robustly among clutter; the refinement then fits the plane
to all its inliers in the total-least-squares sense (the smallest singular vector of the
centred inliers), which removes most of the error of RANSAC's three-point hypothesis. A plane
is ``normal · p + offset = 0`` with a unit normal. For a horizontal-plane test the points must
be in a gravity-aligned frame (the world), e.g. through ``transform_cloud``.

Why numpy RANSAC by default: open3d's ``segment_plane`` draws its hypotheses from one generator
shared by its threads and exits early, so under CPU load the same seed gave a different plane
in this suite; the numpy version (float32 scoring in batches, adaptive stopping) is as fast to
within a factor of two and the same seed always gives the same plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import open3d as o3d

from primitives.perception.clouds import to_open3d, valid_points

GRAVITY = (0.0, 0.0, -1.0)


class PlaneFitError(RuntimeError):
    """Too few points for a plane, or no plane with enough inliers."""


@dataclass(frozen=True)
class Plane:
    """``normal · p + offset = 0``; ``inliers`` index the points it was fitted to, ``rmse`` is
    the RMS point-to-plane distance of the inliers (m)."""

    normal: np.ndarray
    offset: float
    inliers: np.ndarray
    rmse: float

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distances (m) of points (..., 3) to the plane (positive on the normal's side)."""
        return np.asarray(points) @ self.normal + self.offset

    def tilt(self, gravity: tuple[float, float, float] = GRAVITY) -> float:
        """Angle (rad) between the plane's normal and the vertical (either direction)."""
        g = np.asarray(gravity, dtype=np.float64)
        g /= np.linalg.norm(g)
        return float(math.acos(min(1.0, abs(float(self.normal @ g)))))

    def facing(self, direction: np.ndarray | tuple[float, float, float]) -> Plane:
        """The same plane with its normal flipped if needed to point along ``direction``."""
        if float(self.normal @ np.asarray(direction, dtype=np.float64)) >= 0:
            return self
        return Plane(-self.normal, -self.offset, self.inliers, self.rmse)


def _plane(normal: np.ndarray, offset: float, points: np.ndarray, inliers: np.ndarray) -> Plane:
    n = np.asarray(normal, dtype=np.float64)
    scale = float(np.linalg.norm(n))
    n, offset = n / scale, offset / scale
    d = points[inliers] @ n + offset
    return Plane(
        n, float(offset), np.asarray(inliers, dtype=np.intp), float(np.sqrt(np.mean(d * d))) if len(d) else 0.0
    )


def _ransac_numpy(
    pts: np.ndarray, distance: float, iterations: int, rng: np.random.Generator, confidence: float = 0.999999
) -> tuple[np.ndarray, float]:
    """Seeded, vectorized RANSAC: hypotheses from 3 random points, scored in batches by their
    inlier count, stopping once ``confidence`` that an all-inlier sample was drawn is reached."""
    n = len(pts)
    pts32 = pts.astype(np.float32)
    best_count, best = -1, (np.array([0.0, 0.0, 1.0]), 0.0)
    batch = max(8, min(iterations, 4_000_000 // n))
    needed, done = iterations, 0
    while done < min(iterations, needed):
        k = min(batch, iterations - done)
        idx = rng.integers(0, n, (k, 3))
        a, b, c = pts[idx[:, 0]], pts[idx[:, 1]], pts[idx[:, 2]]
        normals = np.cross(b - a, c - a)
        norms = np.linalg.norm(normals, axis=1)
        ok = norms > 1e-12
        done += k
        if not ok.any():
            continue
        normals = normals[ok] / norms[ok, None]
        offsets = -np.einsum("ij,ij->i", normals, a[ok])
        # score in float32 (2.5× faster; a hypothesis' count may change by a borderline point)
        d = pts32 @ normals.T.astype(np.float32)
        d += offsets.astype(np.float32)
        np.abs(d, out=d)
        counts = np.count_nonzero(d <= distance, axis=0)
        i = int(np.argmax(counts))
        if counts[i] > best_count:
            best_count, best = int(counts[i]), (normals[i], float(offsets[i]))
            w3 = (best_count / n) ** 3
            if w3 >= 1.0:
                needed = 0
            elif w3 > 1e-9:
                needed = math.ceil(math.log(1 - confidence) / math.log(1 - w3))
    return best


def fit_plane_ransac(
    points: np.ndarray,
    *,
    distance: float = 0.005,
    iterations: int = 1000,
    seed: int = 0,
    max_samples: int | None = 20000,
    method: str = "numpy",
) -> Plane:
    """The plane with most inliers within ``distance`` (m) among the valid points. Inlier
    indices refer to ``valid_points(points)``.

    ``method="numpy"`` (default) is a seeded, vectorized RANSAC: the same seed gives the same
    plane, always. ``method="open3d"`` uses open3d's ``segment_plane``, which is multi-threaded
    with a shared generator and an early exit, so under CPU load the same seed may give a
    (slightly) different plane — observed in this suite; use it when reproducibility does not
    matter. Hypotheses are scored on at most ``max_samples`` points drawn at random (a dominant
    plane's inlier ratio is estimated as well from 20 000 points as from 300 000, at a fraction of
    the cost); the inliers are then those of all points within ``distance``.
    """
    pts = valid_points(points)
    if len(pts) < 3:
        raise PlaneFitError(f"a plane needs at least 3 points, got {len(pts)}")
    rng = np.random.default_rng(seed)
    sample = pts
    if max_samples is not None and len(pts) > max_samples:
        sample = pts[rng.choice(len(pts), max_samples, replace=False)]
    if method == "numpy":
        normal, offset = _ransac_numpy(sample, distance, iterations, rng)
    elif method == "open3d":
        o3d.utility.random.seed(seed)
        model, _ = to_open3d(sample).segment_plane(distance_threshold=distance, ransac_n=3, num_iterations=iterations)
        normal, offset = np.asarray(model[:3], dtype=np.float64), float(model[3])
        scale = float(np.linalg.norm(normal))
        normal, offset = normal / scale, offset / scale
    else:
        raise ValueError(f"unknown RANSAC method '{method}' (numpy, open3d)")
    inliers = np.flatnonzero(np.abs(pts @ normal + offset) <= distance)
    return _plane(normal, offset, pts, inliers)


def refine_plane(points: np.ndarray, plane: Plane, *, distance: float | None = None) -> Plane:
    """Total-least-squares refit of ``plane`` to the valid points within ``distance`` of it
    (default: its inliers), keeping the normal's orientation."""
    pts = valid_points(points)
    inliers = plane.inliers if distance is None else np.flatnonzero(np.abs(plane.distance(pts)) <= distance)
    if len(inliers) < 3:
        raise PlaneFitError(f"refinement needs at least 3 inliers, got {len(inliers)}")
    sel = pts[inliers]
    centroid = sel.mean(axis=0)
    _, _, vt = np.linalg.svd(sel - centroid, full_matrices=False)
    normal = vt[2]
    if float(normal @ plane.normal) < 0:
        normal = -normal
    return _plane(normal, -float(normal @ centroid), pts, inliers)


def fit_plane(
    points: np.ndarray, *, distance: float = 0.005, iterations: int = 1000, seed: int = 0, method: str = "numpy"
) -> Plane:
    """RANSAC then least-squares refinement on the RANSAC inliers."""
    ransac = fit_plane_ransac(points, distance=distance, iterations=iterations, seed=seed, method=method)
    return refine_plane(points, ransac)


def horizontal_planes(
    points: np.ndarray,
    *,
    distance: float = 0.005,
    max_tilt: float = math.radians(10.0),
    min_inliers: int = 500,
    max_planes: int = 4,
    iterations: int = 1000,
    seed: int = 0,
    gravity: tuple[float, float, float] = GRAVITY,
    method: str = "numpy",
) -> list[Plane]:
    """Horizontal planes among points in a gravity-aligned frame, found by repeated RANSAC
    (removing each plane's inliers) and refined; normals point up (against ``gravity``);
    sorted by height, highest first. Inlier indices refer to ``valid_points(points)``.

    Up to ``max_planes`` planes of at least ``min_inliers`` points are extracted; the ones
    tilted more than ``max_tilt`` from horizontal (walls, box sides) are dropped.
    """
    pts = valid_points(points)
    up = -np.asarray(gravity, dtype=np.float64)
    remaining = np.arange(len(pts))
    found: list[Plane] = []
    for i in range(max_planes):
        if len(remaining) < max(min_inliers, 3):
            break
        plane = fit_plane(pts[remaining], distance=distance, iterations=iterations, seed=seed + i, method=method)
        if len(plane.inliers) < min_inliers:
            break
        global_inliers = remaining[plane.inliers]
        if plane.tilt(gravity) <= max_tilt:
            found.append(Plane(plane.normal, plane.offset, global_inliers, plane.rmse).facing(up))
        remaining = np.delete(remaining, plane.inliers)
    return sorted(found, key=lambda pl: plane_height(pl, gravity), reverse=True)


def plane_height(plane: Plane, gravity: tuple[float, float, float] = GRAVITY) -> float:
    """Height (m) of a horizontal plane above the frame's origin along the vertical."""
    up = -np.asarray(gravity, dtype=np.float64)
    up /= np.linalg.norm(up)
    return -plane.offset / float(plane.normal @ up)


def points_above(points: np.ndarray, plane: Plane, *, min_height: float = 0.005, max_height: float = 1.0) -> np.ndarray:
    """The valid points between ``min_height`` and ``max_height`` (m) above ``plane`` (on its
    normal's side): the objects on a table top, for clustering."""
    pts = valid_points(points)
    h = plane.distance(pts)
    return pts[(h >= min_height) & (h <= max_height)]
