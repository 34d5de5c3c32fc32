"""Complete buildings from seen walls by matching building templates (seed 001 §6.1).

Seed 001's cognitive model keeps geometric patterns of buildings in declarative memory, picks the
most informative cluster of walls (size, corners, distance), and registers each pattern to the
wall points with a variant of ICP, keeping the alignment of least mean squared distance. Here the
patterns are :data:`TEMPLATES` (box footprints 4–12 m a side, L-shapes 8–12 m with a notch at a corner),
each tried in four turns about the dominant wall direction and with its bounding box anchored to
each end of the seen walls on the side away from the robot (the robot sees the outside); each
start is refined by 2D point-to-line ICP (closest points on the template's edges, Kabsch).
The score is the mean squared distance of the wall points to the template, plus a penalty for
template edges that lie where the robot has seen free space (rays passed through): a prediction
may claim what is unseen, not what was seen empty. Written by hand: no library registers a
polygon to points this way; the linear algebra is numpy's.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from primitives.perception.walls import Wall, corners, merge_walls, outlines
from skiros.primitive.manager import Primitive


def _box(w: float, d: float) -> np.ndarray:
    return np.array([[w / 2, d / 2], [-w / 2, d / 2], [-w / 2, -d / 2], [w / 2, -d / 2]])


def _ell(w: float, d: float, cut: float) -> np.ndarray:
    cx, cy = cut * w, cut * d
    hx, hy = w / 2, d / 2
    return np.array([[hx, hy - cy], [hx - cx, hy - cy], [hx - cx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])


def _templates() -> dict[str, np.ndarray]:
    out = {}
    sides = (4.0, 6.0, 8.0, 10.0, 12.0)
    for i, w in enumerate(sides):
        for d in sides[i:]:
            out[f"box {w:g}x{d:g}"] = _box(w, d)
    for w in (8.0, 10.0, 12.0):
        for d in (8.0, 10.0, 12.0):
            out[f"L {w:g}x{d:g}"] = _ell(w, d, 0.45)
            mirrored = _ell(w, d, 0.45) * (-1.0, 1.0)
            out[f"L {w:g}x{d:g} mirrored"] = mirrored[::-1]
    return out


#: the patterns of declarative memory: name → outline (K, 2), centred, counter-clockwise
TEMPLATES: dict[str, np.ndarray] = _templates()


def _edges(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return poly, np.roll(poly, -1, axis=0)


def closest_on_outline(points: np.ndarray, poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each point (N, 2): the closest point on the closed outline and the distance."""
    a, b = _edges(poly)
    d = b - a
    rel = points[:, None, :] - a[None, :, :]
    t = np.clip((rel * d[None]).sum(-1) / np.maximum((d * d).sum(-1), 1e-12)[None], 0.0, 1.0)
    proj = a[None] + t[..., None] * d[None]
    dist = np.linalg.norm(points[:, None, :] - proj, axis=-1)
    k = dist.argmin(axis=1)
    rows = np.arange(len(points))
    return proj[rows, k], dist[rows, k]


def _kabsch(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R and translation t minimizing |R src + t − dst|²."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    h = (src - cs).T @ (dst - cd)
    u, _, vt = np.linalg.svd(h)
    r = vt.T @ u.T
    if np.linalg.det(r) < 0:
        vt[1] *= -1
        r = vt.T @ u.T
    return r, cd - r @ cs


def sample_outline(poly: np.ndarray, step: float = 0.5) -> np.ndarray:
    a, b = _edges(poly)
    out = []
    for p, q in zip(a, b, strict=True):
        n = max(1, int(math.dist(p, q) / step))
        t = np.arange(n)[:, None] / n
        out.append(p + t * (q - p))
    return np.concatenate(out)


@dataclass(frozen=True)
class TemplateFit:
    """A template placed in the world: its outline (K, 2), the fit error (m², mean squared distance of
    the wall points to it), the share of its outline the robot saw free, and the score (lower is better)."""

    template: str
    outline: np.ndarray
    error: float
    free_share: float
    score: float

    @property
    def centre(self) -> tuple[float, float]:
        return float(self.outline[:, 0].mean()), float(self.outline[:, 1].mean())


def register(data: np.ndarray, poly: np.ndarray, iterations: int = 8) -> tuple[np.ndarray, float]:
    """Refine a placed outline against data points by point-to-outline ICP: (outline, mean squared error)."""
    for _ in range(iterations):
        closest, _ = closest_on_outline(data, poly)
        # move the outline so that its closest points go onto the data (inverse of data → outline)
        r, t = _kabsch(closest, data)
        poly = poly @ r.T + t
        if float(np.linalg.norm(t)) < 1e-3 and abs(math.atan2(r[1, 0], r[0, 0])) < 1e-4:
            break
    _, dist = closest_on_outline(data, poly)
    return poly, float(np.mean(dist**2))


def fit_error(walls: Sequence[Wall], outline: np.ndarray) -> float:
    """Mean squared distance (m²) of the walls' points to an outline."""
    data = np.concatenate([w.sample(0.25) for w in walls])
    _, dist = closest_on_outline(data, outline)
    return float(np.mean(dist**2))


def coverage(walls: Sequence[Wall], outline: np.ndarray, tolerance: float = 0.6, step: float = 0.5) -> float:
    """The share of an outline's length that some wall lies along (within ``tolerance``)."""
    samples = sample_outline(outline, step)
    if not walls:
        return 0.0
    near = np.min([w.distance(samples) for w in walls], axis=0) <= tolerance
    return float(near.mean())


def match_building(
    walls: Sequence[Wall],
    robot_xy: tuple[float, float],
    free_share: Callable[[np.ndarray], float] | None = None,
    *,
    templates: dict[str, np.ndarray] | None = None,
    free_weight: float = 2.0,
    refine: int = 10,
) -> TemplateFit | None:
    """The best template fit to a cluster of walls (None without walls)."""
    if not walls:
        return None
    templates = TEMPLATES if templates is None else templates
    data = np.concatenate([w.sample(0.25) for w in walls])
    longest = max(walls, key=lambda w: w.length)
    theta = math.atan2(longest.direction[1], longest.direction[0])
    c, s = math.cos(theta), math.sin(theta)
    to_local = np.array([[c, s], [-s, c]])
    local = (data - data.mean(axis=0)) @ to_local.T
    robot_local = (np.asarray(robot_xy) - data.mean(axis=0)) @ to_local.T
    away = -1.0 if robot_local[1] > 0 else 1.0  # the building extends away from the robot
    lo, hi = local.min(axis=0), local.max(axis=0)
    back = to_local.T
    centre = data.mean(axis=0)

    def free(poly_local: np.ndarray) -> float:
        return free_share(sample_outline(poly_local @ back.T + centre)) if free_share is not None else 0.0

    starts: list[tuple[float, str, np.ndarray]] = []
    for name, poly in templates.items():
        area = _area(poly)
        for k in range(4):
            ang = k * math.pi / 2
            rot = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
            p = poly @ rot.T
            plo, phi = p.min(axis=0), p.max(axis=0)
            y_shift = (lo[1] - plo[1]) if away > 0 else (hi[1] - phi[1])
            for x_shift in (lo[0] - plo[0], hi[0] - phi[0]):
                placed = p + np.array((x_shift, y_shift))
                _, dist = closest_on_outline(local, placed)
                starts.append((float(np.mean(dist**2)) + free_weight * free(placed) + AREA_WEIGHT * area, name, placed))
    starts.sort(key=lambda item: item[0])
    best: TemplateFit | None = None
    for _, name, placed in starts[:refine]:
        poly, err = register(local, placed)
        share = free(poly)
        score = err + free_weight * share + AREA_WEIGHT * _area(poly)
        if best is None or score < best.score:
            best = TemplateFit(name, poly @ back.T + centre, err, share, score)
    return best


#: a tie-breaker between templates that fit equally: the smaller building (the least assumption)
AREA_WEIGHT = 1e-4


def _area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2)


class BuildingTemplates(Primitive):
    """The ``building_templates`` primitive: :func:`match_building`, :func:`fit_error` and
    :func:`coverage` for skills (which may not import this layer)."""

    name = "building_templates"

    def __init__(self, devices: object) -> None:
        super().__init__(devices)  # type: ignore[arg-type]
        self._fits: dict[tuple[object, ...], TemplateFit | None] = {}

    def match(
        self,
        walls: Sequence[tuple[tuple[float, float], tuple[float, float]]],
        robot_xy: tuple[float, float],
        free_share: Callable[[np.ndarray], float] | None = None,
        *,
        revision: int | None = None,
    ) -> TemplateFit | None:
        """The best fit; the same walls seen from about the same place with the same map
        ``revision`` (None: the free space does not change) are matched once."""
        key = (
            tuple(round(v, 1) for a, b in walls for v in (*a, *b)),
            round(robot_xy[0] / 3),
            round(robot_xy[1] / 3),
            revision,
        )
        if key not in self._fits:
            if len(self._fits) > 256:
                self._fits.clear()
            self._fits[key] = match_building([Wall(a, b) for a, b in walls], robot_xy, free_share)
        return self._fits[key]

    def error(self, walls: Sequence[tuple[tuple[float, float], tuple[float, float]]], outline: np.ndarray) -> float:
        return fit_error([Wall(a, b) for a, b in walls], np.asarray(outline))

    def coverage(self, walls: Sequence[tuple[tuple[float, float], tuple[float, float]]], outline: np.ndarray) -> float:
        return coverage([Wall(a, b) for a, b in walls], np.asarray(outline))

    def merge(self, known: Sequence[Wall], new: Sequence[Wall]) -> list[Wall]:
        """Fold new wall segments into the known ones (:func:`~primitives.perception.walls.merge_walls`)."""
        return merge_walls(known, new)

    def wall(self, a: tuple[float, float], b: tuple[float, float], support: int = 0) -> Wall:
        return Wall(a, b, support)

    def groups(self, walls: Sequence[Wall]) -> list[tuple[list[int], int]]:
        """The walls of each building outline and its number of corners."""
        return [(g, corners(walls, g)) for g in outlines(walls)]


BUILDING_PRIMITIVES = (BuildingTemplates,)

__all__ = [
    "BUILDING_PRIMITIVES",
    "TEMPLATES",
    "BuildingTemplates",
    "TemplateFit",
    "closest_on_outline",
    "coverage",
    "fit_error",
    "match_building",
    "register",
]
