"""Cost maps as weighted layers (seed 001 §8: PMAP combines layers by a weighted sum).

Every layer is a (rows, cols) array over one :class:`~primitives.navigation.occupancy.GridFrame`:

* ``obstacles`` — lethal (infinite) within ``robot_radius`` of an occupied cell or inside/near a
  predicted building's outline, then a cost falling off linearly to 0 at ``soft_margin``;
* ``unknown`` — a small cost on cells never seen (optimistic: unseen space is assumed passable);
* ``preference`` — what an action constraint asks (0 = preferred, 1 = to avoid), from the skill;
* ``cover`` — for "covertly": the distance to the nearest structure, normalized (0 next to a wall).

``cost = 1 + Σ weight·layer`` per metre travelled; lethal cells are ``inf`` (impassable).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path as PolygonPath
from scipy.ndimage import distance_transform_edt

from primitives.navigation.occupancy import GridFrame


@dataclass(frozen=True)
class CostWeights:
    obstacles: float = 4.0
    unknown: float = 0.3
    preference: float = 3.0
    cover: float = 0.0


def polygon_mask(frame: GridFrame, polygon: np.ndarray) -> np.ndarray:
    """Cells whose centre lies inside a polygon (K, 2) (its bounding box only is tested)."""
    mask = np.zeros((frame.rows, frame.cols), dtype=bool)
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    rows_lo, cols_lo = frame.cells(lo[None])
    rows_hi, cols_hi = frame.cells(hi[None])
    r0, c0 = max(int(rows_lo[0]), 0), max(int(cols_lo[0]), 0)
    r1, c1 = min(int(rows_hi[0]) + 1, frame.rows - 1), min(int(cols_hi[0]) + 1, frame.cols - 1)
    if r1 < r0 or c1 < c0:
        return mask
    rr, cc = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
    centres = frame.centres(rr.ravel(), cc.ravel())
    inside = PolygonPath(polygon).contains_points(centres) | (
        np.min(_edge_distance(centres, polygon), axis=1) < frame.resolution * 0.75
    )
    mask[rr.ravel()[inside], cc.ravel()[inside]] = True
    return mask


def _edge_distance(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    a, b = poly, np.roll(poly, -1, axis=0)
    d = b - a
    rel = points[:, None, :] - a[None]
    t = np.clip((rel * d[None]).sum(-1) / np.maximum((d * d).sum(-1), 1e-12)[None], 0, 1)
    return np.linalg.norm(rel - t[..., None] * d[None], axis=-1)


def obstacle_layer(
    frame: GridFrame, occupied: np.ndarray, robot_radius: float = 0.55, soft_margin: float = 1.5
) -> tuple[np.ndarray, np.ndarray]:
    """(lethal mask, soft cost in [0, 1]) from an occupancy mask, by the distance transform."""
    if not occupied.any():
        return np.zeros_like(occupied), np.zeros(occupied.shape)
    dist = distance_transform_edt(~occupied) * frame.resolution
    lethal = dist < robot_radius
    soft = np.clip(1.0 - (dist - robot_radius) / max(soft_margin - robot_radius, 1e-6), 0.0, 1.0)
    return lethal, np.where(lethal, 1.0, soft)


def cover_layer(frame: GridFrame, structure: np.ndarray, scale: float = 8.0) -> np.ndarray:
    """0 next to structure (walls), growing to 1 at ``scale`` metres from any."""
    if not structure.any():
        return np.ones(structure.shape)
    return np.clip(distance_transform_edt(~structure) * frame.resolution / scale, 0.0, 1.0)


def combine(
    frame: GridFrame,
    occupied: np.ndarray,
    seen: np.ndarray,
    *,
    predicted_outlines: Sequence[np.ndarray] = (),
    preference: np.ndarray | None = None,
    structure: np.ndarray | None = None,
    weights: CostWeights = CostWeights(),
    robot_radius: float = 0.55,
    keep_free: Sequence[tuple[float, float]] = (),
) -> np.ndarray:
    """The weighted cost map (per metre; ``inf`` = impassable). ``keep_free`` cells (the robot's
    own position) are never lethal, so a plan can always start."""
    blocked = occupied.copy()
    for outline in predicted_outlines:
        blocked |= polygon_mask(frame, np.asarray(outline))
    lethal, soft = obstacle_layer(frame, blocked, robot_radius)
    cost = 1.0 + weights.obstacles * soft + weights.unknown * (~seen)
    if preference is not None:
        cost = cost + weights.preference * preference
    if weights.cover > 0:
        cost = cost + weights.cover * cover_layer(frame, occupied if structure is None else structure)
    cost = np.where(lethal, np.inf, cost)
    for x, y in keep_free:
        r, c = frame.cells(np.array([[x, y]]))
        r0, c0 = int(r[0]), int(c[0])
        k = int(np.ceil(robot_radius / frame.resolution))
        window = cost[max(r0 - k, 0) : r0 + k + 1, max(c0 - k, 0) : c0 + k + 1]
        window[np.isinf(window)] = 1.0 + weights.obstacles
    return cost


__all__ = ["CostWeights", "combine", "cover_layer", "obstacle_layer", "polygon_mask"]
