"""Minimum-cost paths on a cost map: ``skimage.graph.MCP_Geometric`` (Dijkstra on the 8-connected
grid, edge costs the mean of the two cells' costs times the step length) — a well-kept library
instead of a hand-written A*; its cost-to-go field from the robot also prices every candidate goal
at once (the grounding re-weights candidates by path cost, §7.2). Paths are shortened by
line-of-sight smoothing over cells whose cost does not rise (a Theta*-like post-pass).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from skimage.graph import MCP_Geometric

from primitives.navigation.occupancy import GridFrame


@dataclass
class CostField:
    """Accumulated cost from the robot to every cell, and the traceback to get paths."""

    frame: GridFrame
    cumulative: np.ndarray
    mcp: MCP_Geometric
    start: tuple[int, int]

    def cost_at(self, xy: np.ndarray) -> np.ndarray:
        rows, cols = self.frame.cells(np.atleast_2d(xy))
        ok = self.frame.inside(rows, cols)
        out = np.full(len(rows), np.inf)
        out[ok] = self.cumulative[rows[ok], cols[ok]]
        return out

    def path_to(self, xy: tuple[float, float]) -> list[tuple[float, float]]:
        rows, cols = self.frame.cells(np.array([xy]))
        cell = (int(rows[0]), int(cols[0]))
        if not self.frame.inside(rows, cols)[0] or not np.isfinite(self.cumulative[cell]):
            return []
        cells = self.mcp.traceback(cell)
        return [(float(c[0]), float(c[1])) for c in self.frame.centres(*np.array(cells).T)]


def cost_field(frame: GridFrame, cost: np.ndarray, start_xy: tuple[float, float]) -> CostField:
    """The cost-to-go field from ``start_xy`` over ``cost`` (per metre, inf impassable)."""
    rows, cols = frame.cells(np.array([start_xy]))
    start = (int(np.clip(rows[0], 0, frame.rows - 1)), int(np.clip(cols[0], 0, frame.cols - 1)))
    scaled = cost * frame.resolution
    mcp = MCP_Geometric(scaled, fully_connected=True)
    cumulative, _ = mcp.find_costs([start])
    return CostField(frame, cumulative, mcp, start)


def smooth(
    path: list[tuple[float, float]], frame: GridFrame, cost: np.ndarray, slack: float = 1.15
) -> list[tuple[float, float]]:
    """Drop waypoints a straight line can skip: the line must cross no cell costlier than
    ``slack`` × the costliest cell of the skipped stretch."""
    if len(path) < 3:
        return path
    pts = np.asarray(path)
    out = [path[0]]
    i = 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1:
            seg = np.linspace(pts[i], pts[j], max(2, int(np.linalg.norm(pts[j] - pts[i]) / (frame.resolution / 2))))
            r, c = frame.cells(seg)
            ok = frame.inside(r, c)
            if ok.all():
                along = cost[r, c]
                rs, cs = frame.cells(pts[i : j + 1])
                if np.isfinite(along).all() and along.max() <= slack * cost[rs, cs].max():
                    break
            j -= 1
        out.append(path[j])
        i = j
    return out


def path_length(path: list[tuple[float, float]]) -> float:
    return float(sum(np.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(path)))


__all__ = ["CostField", "cost_field", "path_length", "smooth"]
