"""Walls as vertical planes in LADAR points, joined into building outlines (seed 001 §5.2).

The town stands on flat ground and its walls are vertical, so a wall's plane is a line on the
ground: returns of a structure (its points' ground projections) are searched for lines by
sequential RANSAC (``skimage.measure.ransac`` with ``LineModelND``, seeded), each line's inliers
are split where they leave a gap, and every piece long enough is a :class:`Wall` segment.
:func:`merge_walls` folds new segments into the known ones (collinear and overlapping or close
ones become one, extents joined); :func:`outlines` groups walls whose ends meet at a corner (or
that continue each other) into the rudimentary structure of a building that §6.1 completes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from skimage.measure import LineModelND, ransac


@dataclass(frozen=True)
class Wall:
    """A wall segment on the ground plane: its two ends (m, world) and the support (points)."""

    a: tuple[float, float]
    b: tuple[float, float]
    support: int = 0

    @property
    def length(self) -> float:
        return math.dist(self.a, self.b)

    @property
    def direction(self) -> np.ndarray:
        d = np.subtract(self.b, self.a)
        return d / max(float(np.linalg.norm(d)), 1e-9)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) of points (N, 2) to the segment."""
        a, d = np.asarray(self.a), np.subtract(self.b, self.a)
        t = np.clip(((np.atleast_2d(points) - a) @ d) / max(float(d @ d), 1e-12), 0.0, 1.0)
        return np.linalg.norm(np.atleast_2d(points) - (a + t[:, None] * d), axis=1)

    def sample(self, step: float = 0.25) -> np.ndarray:
        n = max(2, int(self.length / step) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        return np.asarray(self.a) + t * np.subtract(self.b, self.a)


def fit_walls(
    xy: np.ndarray,
    *,
    threshold: float = 0.15,
    min_length: float = 1.2,
    min_points: int = 8,
    gap: float = 1.2,
    max_walls: int = 8,
    seed: int = 0,
) -> list[Wall]:
    """Wall segments in ground-projected points (N, 2) by sequential RANSAC."""
    rng = np.random.default_rng(seed)
    rest = np.asarray(xy, dtype=float)
    walls: list[Wall] = []
    for _ in range(max_walls):
        if len(rest) < min_points:
            break
        model, inliers = ransac(rest, LineModelND, min_samples=2, residual_threshold=threshold, max_trials=60, rng=rng)
        if model is None or inliers is None or inliers.sum() < min_points:
            break
        origin, direction = model.origin, model.direction
        pts = rest[inliers]
        t = (pts - origin) @ direction
        order = np.argsort(t)
        t, pts = t[order], pts[order]
        breaks = np.flatnonzero(np.diff(t) > gap) + 1
        found = False
        for piece_t in np.split(t, breaks):
            if len(piece_t) >= min_points and piece_t[-1] - piece_t[0] >= min_length:
                a = origin + piece_t[0] * direction
                b = origin + piece_t[-1] * direction
                walls.append(Wall((float(a[0]), float(a[1])), (float(b[0]), float(b[1])), len(piece_t)))
                found = True
        rest = rest[~inliers]
        if not found and inliers.sum() < 2 * min_points:
            break
    return walls


def _collinear(w: Wall, v: Wall, angle: float, offset: float) -> bool:
    cos = abs(float(w.direction @ v.direction))
    if cos < math.cos(angle):
        return False
    normal = np.array([-w.direction[1], w.direction[0]])
    off = np.abs((np.array([v.a, v.b]) - np.asarray(w.a)) @ normal)  # distance to w's line, not its segment
    return float(off.max()) <= offset


def _join(w: Wall, v: Wall) -> Wall:
    """One segment covering both (along the longer one's direction)."""
    base = w if w.length >= v.length else v
    d = base.direction
    pts = np.array([w.a, w.b, v.a, v.b])
    origin = np.asarray(base.a)
    normal = np.array([-d[1], d[0]])
    weights = np.array([w.support, w.support, v.support, v.support], dtype=float) + 1.0
    shift = float(((pts - origin) @ normal * weights).sum() / weights.sum())
    t = (pts - origin) @ d
    a = origin + t.min() * d + shift * normal
    b = origin + t.max() * d + shift * normal
    return Wall((float(a[0]), float(a[1])), (float(b[0]), float(b[1])), w.support + v.support)


def _overlap_or_near(w: Wall, v: Wall, gap: float) -> bool:
    d = w.direction
    t_w = sorted((np.asarray(w.a) @ d, np.asarray(w.b) @ d))
    t_v = sorted((np.asarray(v.a) @ d, np.asarray(v.b) @ d))
    return t_v[0] <= t_w[1] + gap and t_w[0] <= t_v[1] + gap


def merge_walls(
    known: Sequence[Wall],
    new: Sequence[Wall],
    *,
    angle: float = math.radians(12),
    offset: float = 0.5,
    gap: float = 1.5,
) -> list[Wall]:
    """``known`` with ``new`` folded in: collinear walls that overlap or nearly meet become one."""
    walls = list(known)
    for w in new:
        merged = True
        while merged:
            merged = False
            for i, v in enumerate(walls):
                if _collinear(w, v, angle, offset) and _overlap_or_near(w, v, gap):
                    w = _join(v, w)
                    del walls[i]
                    merged = True
                    break
        walls.append(w)
    return walls


def outlines(walls: Sequence[Wall], corner: float = 2.0) -> list[list[int]]:
    """Indices of the walls of each building outline: walls whose ends meet within ``corner``."""
    n = len(walls)
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            ends_i = np.array([walls[i].a, walls[i].b])
            ends_j = np.array([walls[j].a, walls[j].b])
            close = min(float(walls[i].distance(ends_j).min()), float(walls[j].distance(ends_i).min()))
            if close <= corner:
                parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return sorted(groups.values(), key=lambda g: -sum(walls[i].length for i in g))


def corners(walls: Sequence[Wall], group: Sequence[int], corner: float = 2.0) -> int:
    """How many pairs of walls of a group meet at a corner (not collinear)."""
    count = 0
    for k, i in enumerate(group):
        for j in group[k + 1 :]:
            if abs(float(walls[i].direction @ walls[j].direction)) < math.cos(math.radians(45)):
                ends = np.array([walls[j].a, walls[j].b])
                if float(walls[i].distance(ends).min()) <= corner:
                    count += 1
    return count


__all__ = ["Wall", "corners", "fit_walls", "merge_walls", "outlines"]
