"""A 2D occupancy grid from range scans: hits where rays returned from above the ground, passes where
they went through (seen free), for cost maps and for "is that place in view".

The town's ground is flat, so a return lower than ``ground_height`` is ground (the ray's end is
free, traversable) and a higher one an obstacle. Rays are rasterized by sampling every half cell
along them (numpy, vectorized); each sample counts half a pass.

A ray without a return says the space along it is free only if it really met nothing: a return can
also drop out (the sensor's dropouts), and a dropped ray that is taken to run to the maximum range
carves free space through the wall it hit. :func:`dropout_reach` tells the two apart from the scan
alone: a no-return ray whose neighbours in its ring returned is a dropout, free only as far as they
reached.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import binary_dilation


@dataclass(frozen=True)
class GridFrame:
    """A square grid: the world position of cell (0, 0)'s corner, the cell size (m), rows × cols.
    Row index grows with y, column index with x."""

    x0: float
    y0: float
    resolution: float
    rows: int
    cols: int

    @classmethod
    def around(cls, x: float, y: float, half_size: float = 80.0, resolution: float = 0.5) -> GridFrame:
        n = math.ceil(2 * half_size / resolution)
        return cls(x - half_size, y - half_size, resolution, n, n)

    def cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of world points (N, 2) (not clipped)."""
        xy = np.atleast_2d(xy)
        return (
            np.floor((xy[:, 1] - self.y0) / self.resolution).astype(int),
            np.floor((xy[:, 0] - self.x0) / self.resolution).astype(int),
        )

    def inside(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return (rows >= 0) & (rows < self.rows) & (cols >= 0) & (cols < self.cols)

    def centres(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return np.stack(
            [
                self.x0 + (np.asarray(cols) + 0.5) * self.resolution,
                self.y0 + (np.asarray(rows) + 0.5) * self.resolution,
            ],
            axis=-1,
        )

    def window(self, lo: np.ndarray, hi: np.ndarray) -> tuple[slice, slice]:
        """The rows and columns of the cells between two world corners (clipped to the grid)."""
        r0, c0 = self.cells(np.asarray(lo, dtype=float)[None])
        r1, c1 = self.cells(np.asarray(hi, dtype=float)[None])
        rows = slice(int(np.clip(r0[0], 0, self.rows)), int(np.clip(r1[0] + 1, 0, self.rows)))
        cols = slice(int(np.clip(c0[0], 0, self.cols)), int(np.clip(c1[0] + 1, 0, self.cols)))
        return rows, cols

    def mesh(self) -> np.ndarray:
        """(rows, cols, 2) world centres of every cell."""
        r, c = np.mgrid[0 : self.rows, 0 : self.cols]
        return self.centres(r, c)


def dropout_reach(ranges: np.ndarray, directions: np.ndarray, neighbours: int = 2) -> np.ndarray:
    """How far each ray of a scan saw free space (N,): its range where it returned; for a ray without
    a return, the nearest return of the ``neighbours`` rays either side of it in its ring (the same
    elevation, next azimuths) when any returned — a dropout, its return lost, not open space — else
    NaN (the ray met nothing: free to the sensor's range)."""
    ranges = np.asarray(ranges, dtype=float)
    out = ranges.copy()
    lost = ~np.isfinite(ranges)
    if not lost.any():
        return out
    elevation = np.round(np.arcsin(np.clip(directions[:, 2], -1.0, 1.0)), 4)
    azimuth = np.arctan2(directions[:, 1], directions[:, 0])
    for ring in np.unique(elevation[lost]):
        idx = np.flatnonzero(elevation == ring)
        idx = idx[np.argsort(azimuth[idx])]
        if len(idx) < 2:
            continue
        az = azimuth[idx]
        step = float(np.median(np.diff(az)))
        r = ranges[idx]
        near = np.full(len(idx), np.inf)
        for k in range(1, neighbours + 1):
            for shift in (k, -k):
                other = np.roll(r, shift)
                gap = np.abs((az - np.roll(az, shift) + np.pi) % (2 * np.pi) - np.pi)
                ok = np.isfinite(other) & (gap <= (k + 0.5) * step)  # no wrap across a scan's open back
                near = np.where(ok, np.minimum(near, np.where(ok, other, np.inf)), near)
        fill = ~np.isfinite(r) & np.isfinite(near)
        out[idx[fill]] = near[fill]
    return out


@dataclass
class OccupancyGrid:
    """Evidence per cell: ``hits`` (obstacle returns) and ``passes`` (rays through it)."""

    frame: GridFrame
    ground_height: float = 0.2
    #: rays count as passing through a cell only where they are lower than this (m)
    free_height: float = 1.8
    hits: np.ndarray = field(init=False)
    passes: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.hits = np.zeros((self.frame.rows, self.frame.cols), dtype=np.float32)
        self.passes = np.zeros((self.frame.rows, self.frame.cols), dtype=np.float32)
        #: incremented by every scan (caches of derived masks compare it)
        self.revision = 0
        self._clear: tuple[int, np.ndarray] | None = None

    def add_hits(self, points: np.ndarray) -> None:
        """Obstacle returns (N, 3) (those above the ground) into the grid."""
        pts = np.asarray(points, dtype=float)
        pts = pts[pts[:, 2] > self.ground_height]
        rows, cols = self.frame.cells(pts[:, :2])
        ok = self.frame.inside(rows, cols)
        np.add.at(self.hits, (rows[ok], cols[ok]), 1.0)
        self.revision += 1

    def integrate(
        self, origin: np.ndarray, ends: np.ndarray, returned: np.ndarray, free_range: float = 30.0, *, hits: bool = True
    ) -> None:
        """One scan: rays from ``origin`` (3,) to ``ends`` (N, 3); ``returned`` marks real returns
        (else the ray reached its maximum range). Free space is counted up to ``free_range``; the
        returns above the ground are hits unless ``hits`` is False (:meth:`add_hits` took them)."""
        f = self.frame
        self.revision += 1
        origin = np.asarray(origin, dtype=float)
        ends = np.asarray(ends, dtype=float)
        obstacle = returned & (ends[:, 2] > self.ground_height)
        rays = ends[:, :2] - origin[:2]
        length = np.linalg.norm(rays, axis=1)
        reach = np.minimum(length, free_range)
        step = f.resolution / 2
        n = math.ceil(free_range / step)
        t = (np.arange(n) + 0.5) * step
        frac = t[None, :] / np.maximum(length[:, None], 1e-9)
        keep = t[None, :] < (reach[:, None] - np.where(obstacle, f.resolution, 0.0)[:, None])
        # a ray that rises above ``free_height`` says nothing of what stands below it (it may pass over a roof)
        z = origin[2] + frac * (ends[:, 2:3] - origin[2])
        keep &= z <= self.free_height
        pts = origin[None, None, :2] + frac[..., None] * rays[:, None, :]
        rows, cols = f.cells(pts[keep])
        ok = f.inside(rows, cols)
        self.passes += (
            np.bincount(rows[ok] * f.cols + cols[ok], minlength=f.rows * f.cols).reshape(f.rows, f.cols) * 0.5
        )
        if hits:
            hr, hc = f.cells(ends[obstacle, :2])
            ok = f.inside(hr, hc)
            np.add.at(self.hits, (hr[ok], hc[ok]), 1.0)

    def occupied(self) -> np.ndarray:
        """Cells with obstacle returns that most rays do not pass through."""
        return (self.hits >= 1) & (self.hits * 2.0 >= self.passes * 0.3)

    def free(self) -> np.ndarray:
        return (self.passes >= 2) & ~self.occupied()

    def seen(self) -> np.ndarray:
        return (self.passes + self.hits) > 0

    def free_share(self, xy: np.ndarray) -> float:
        """The share of points (N, 2) that lie in cells seen free, away (one cell) from any return."""
        if len(xy) == 0:
            return 0.0
        rows, cols = self.frame.cells(xy)
        ok = self.frame.inside(rows, cols)
        if self._clear is None or self._clear[0] != self.revision:
            self._clear = (self.revision, (self.passes >= 2) & ~binary_dilation(self.occupied(), iterations=2))
        free = self._clear[1]
        return float(
            np.mean(
                np.where(ok, free[np.clip(rows, 0, self.frame.rows - 1), np.clip(cols, 0, self.frame.cols - 1)], False)
            )
        )


__all__ = ["GridFrame", "OccupancyGrid", "dropout_reach"]
