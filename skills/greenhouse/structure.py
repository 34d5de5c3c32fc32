"""Truss-level structure: a truss is one chain of tomatoes hanging off its own stem.

Clustering tomato tracks by distance (:func:`primitives.perception.tomatoes.cluster_trusses`) knows
nothing of plants: when the middle of a truss hides behind a leaf or its own front tomatoes, its two
ends are two clusters, each too few and too far out to be placed right; when a neighbour plant's
truss hangs into one of ours, the two are one cluster. The plant model knows more: a truss hangs
off its stem along one direction, its tomatoes at about one height, and it carries at most so many
tomatoes (``gh:maxTomatoCount``). :func:`split_chains` cuts a cluster whose tomatoes spread over
more directions about the stem's axis than one chain does (Ward linkage, in two); then
:func:`join_fragments` joins clusters that are pieces of one chain — at the same height, on the
same side of the stem, together no more tomatoes than a truss has. A neighbour plant's truss hangs
off another stem, so seen from ours it lies on another side.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.cluster.hierarchy import fcluster, linkage


@dataclass(frozen=True)
class ChainLimits:
    """How far apart the pieces of one truss can be (plant frame): in height (m), in azimuth about the
    stem's axis (rad), along the truss (m, its radial extent from the stem), and how many tomatoes."""

    height: float = 0.04
    azimuth: float = math.radians(20.0)
    length: float = 0.2
    tomatoes: int = 9


def _azimuths(pts: np.ndarray, axis: tuple[float, float]) -> np.ndarray:
    return np.arctan2(pts[:, 1] - axis[1], pts[:, 0] - axis[0])


def _spread(angles: np.ndarray) -> float:
    """The angular range (rad) of ``angles`` about their circular mean."""
    mean = math.atan2(float(np.sin(angles).mean()), float(np.cos(angles).mean()))
    off = np.remainder(angles - mean + math.pi, 2.0 * math.pi) - math.pi
    return float(off.max() - off.min())


def split_chains(
    points: Sequence[Sequence[float]],
    clusters: Sequence[Sequence[int]],
    axis: tuple[float, float],
    limits: ChainLimits,
) -> list[list[int]]:
    """``clusters`` with each one whose tomatoes spread over more than twice ``limits.azimuth`` about
    the stem at ``axis`` cut in two by Ward linkage (on the plant-frame centres), when both halves are
    chains of at least two tomatoes."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    out: list[list[int]] = []
    for cluster in clusters:
        members = np.asarray(cluster, dtype=int)
        if len(members) < 4 or _spread(_azimuths(pts[members], axis)) <= 2.0 * limits.azimuth:
            out.append(list(cluster))
            continue
        halves = fcluster(linkage(pts[members], method="ward"), t=2, criterion="maxclust")
        parts = [members[halves == k] for k in (1, 2)]
        if all(len(p) >= 2 and _spread(_azimuths(pts[p], axis)) <= 2.0 * limits.azimuth for p in parts):
            out.extend([int(i) for i in p] for p in parts)
        else:
            out.append(list(cluster))
    return out


def join_fragments(
    points: Sequence[Sequence[float]],
    clusters: Sequence[Sequence[int]],
    axis: tuple[float, float],
    limits: ChainLimits,
) -> list[list[int]]:
    """``clusters`` (indices into ``points``, plant-frame tomato centres) with the pieces of one chain
    off the stem at ``axis`` joined, greedily, the pair closest in azimuth first."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    groups = [list(c) for c in clusters]

    def shape(g: list[int]) -> tuple[float, float, float, float]:
        p = pts[g]
        dx, dy = p[:, 0] - axis[0], p[:, 1] - axis[1]
        radial = np.hypot(dx, dy)
        return (
            float(p[:, 2].mean()),
            math.atan2(float(dy.mean()), float(dx.mean())),
            float(radial.min()),
            float(radial.max()),
        )

    while True:
        best: tuple[float, int, int] | None = None
        shapes = [shape(g) for g in groups]
        for i in range(len(groups)):
            for j in range(i + 1, len(groups)):
                (za, aa, lo_a, hi_a), (zb, ab, lo_b, hi_b) = shapes[i], shapes[j]
                turn = abs(math.remainder(aa - ab, 2.0 * math.pi))
                fits = (
                    abs(za - zb) <= limits.height
                    and turn <= limits.azimuth
                    and max(hi_a, hi_b) - min(lo_a, lo_b) <= limits.length
                    and len(groups[i]) + len(groups[j]) <= limits.tomatoes
                )
                if fits and (best is None or turn < best[0]):
                    best = (turn, i, j)
        if best is None:
            return groups
        _, i, j = best
        groups[i] = groups[i] + groups[j]
        del groups[j]


__all__ = ["ChainLimits", "join_fragments", "split_chains"]
