"""The ``navigation_map`` primitive: the robot's grid map, cost maps, paths, and driving the base.

The grid (an :class:`~primitives.navigation.occupancy.OccupancyGrid` centred where the robot first
integrates a scan) is robot state, as a scrolling map of seed 001's attention level is: the
primitive keeps it and a skill feeds it with every observation; the world model holds the semantic
objects, walls and predictions (grids do not belong in a graph). Cost maps are computed on demand
from the grid, predicted building outlines and a preference layer the skill gives, and planned on
with :mod:`~primitives.navigation.paths`. "In view" answers whether a place is within range,
inside the camera's field of view and not hidden behind anything the grid knows.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
from scipy.ndimage import binary_dilation

from primitives.control import DevicePrimitive
from primitives.navigation.costmap import CostWeights, combine, polygon_mask
from primitives.navigation.occupancy import GridFrame, OccupancyGrid, dropout_reach
from primitives.navigation.paths import CostField, cost_field, smooth
from skiros.device.interfaces import MobileBase, Motion, RangeScan
from skiros.device.manager import DeviceManager
from skiros.primitive.errors import PrimitiveError
from skiros.world.pose import Pose


class NavigationMap(DevicePrimitive):
    """Grid map, cost maps and paths; drives the base along a path."""

    name = "navigation_map"
    kind = "base"
    interface = MobileBase

    def __init__(self, devices: DeviceManager) -> None:
        super().__init__(devices)
        self.grid: OccupancyGrid | None = None
        self.half_size = 80.0
        self.resolution = 0.5
        self.robot_radius = 0.55

    # -- the map ------------------------------------------------------------------------
    def reset(self) -> None:
        self.grid = None

    def _grid(self, x: float, y: float) -> OccupancyGrid:
        if self.grid is None:
            self.grid = OccupancyGrid(GridFrame.around(x, y, self.half_size, self.resolution))
        return self.grid

    def integrate(self, *scans: RangeScan | None) -> None:
        """Add range scans to the grid (rays pass through free space, returns above ground occupy)."""
        for scan in scans:
            if scan is None:
                continue
            origin = np.asarray(scan.sensor_pose.position)
            grid = self._grid(float(origin[0]), float(origin[1]))
            grid.add_hits(scan.points())
            # a dropped return is free only as far as its neighbours saw (not through the wall it hit)
            reach = dropout_reach(scan.ranges, scan.directions)
            ends = RangeScan(reach, scan.directions, scan.sensor_pose, scan.stamp, scan.max_range).ray_ends()
            # free space from every second ray that does not climb (a rising ray soon passes over what it could hit)
            low = np.flatnonzero(scan.directions[:, 2] <= 0.06)[::2] if len(ends) > 1000 else np.arange(len(ends))
            ended = np.isfinite(reach)  # a return, or a dropout's neighbours' (stop a cell short of it)
            grid.integrate(origin, ends[low], ended[low], free_range=min(30.0, scan.max_range), hits=False)

    @property
    def frame(self) -> GridFrame:
        if self.grid is None:
            raise PrimitiveError("navigation_map: no scan integrated yet")
        return self.grid.frame

    def occupied_near(self, xy: tuple[float, float], radius: float) -> bool:
        """Is any cell within ``radius`` of ``xy`` occupied (something returned there)?"""
        if self.grid is None:
            return False
        f = self.grid.frame
        rows, cols = f.window(np.asarray(xy) - radius, np.asarray(xy) + radius)
        cells = f.mesh()[rows, cols]
        near = np.linalg.norm(cells - np.asarray(xy), axis=-1) <= radius
        return bool((self.grid.occupied()[rows, cols] & near).any())

    def open_cells(self, margin: float = 1.0) -> np.ndarray:
        """Cells at least ``margin`` from every occupied cell (rows, cols mask)."""
        if self.grid is None:
            raise PrimitiveError("navigation_map: no scan integrated yet")
        k = max(1, round(margin / self.grid.frame.resolution))
        return ~binary_dilation(self.grid.occupied(), iterations=k)

    def inside(self, outlines: Sequence[np.ndarray]) -> np.ndarray:
        """Cells inside any of the outlines (rows, cols mask)."""
        mask = np.zeros((self.frame.rows, self.frame.cols), dtype=bool)
        for outline in outlines:
            mask |= polygon_mask(self.frame, np.asarray(outline))
        return mask

    def free_share(self, xy: np.ndarray) -> float:
        return self.grid.free_share(np.asarray(xy)) if self.grid is not None else 0.0

    def in_view(
        self,
        xy: tuple[float, float],
        sensor_pose: Pose,
        *,
        max_range: float,
        half_fov: float,
        clearance: float = 1.0,
    ) -> bool:
        """Is ``xy`` within ``max_range`` of the sensor, within ±``half_fov`` of its heading (the
        optical axis projected on the ground), and not behind an occupied cell of the grid (the last
        ``clearance`` metres before it excepted: the object itself occupies them)?"""
        if self.grid is None:
            return False
        m = sensor_pose.as_matrix()
        origin = m[:2, 3]
        axis = m[:2, 2] if abs(m[2, 2]) < 0.9 else m[:2, 0]  # an optical frame looks along z
        d = np.asarray(xy, dtype=float) - origin
        dist = float(np.linalg.norm(d))
        if dist > max_range or dist < 0.5:
            return False
        heading = math.atan2(axis[1], axis[0])
        bearing = math.atan2(d[1], d[0])
        if abs((bearing - heading + math.pi) % (2 * math.pi) - math.pi) > half_fov:
            return False
        n = max(2, int((dist - clearance) / (self.resolution / 2)))
        t = np.linspace(0.0, max(dist - clearance, 0.0) / dist, n)[1:]
        line = origin[None, :] + t[:, None] * d[None, :]
        rows, cols = self.grid.frame.cells(line)
        ok = self.grid.frame.inside(rows, cols)
        return not bool(self.grid.occupied()[rows[ok], cols[ok]].any())

    # -- cost maps and paths --------------------------------------------------------------
    def cost_map(
        self,
        *,
        predicted_outlines: Sequence[np.ndarray] = (),
        preference: np.ndarray | None = None,
        weights: CostWeights | None = None,
        keep_free: Sequence[tuple[float, float]] = (),
    ) -> np.ndarray:
        if self.grid is None:
            raise PrimitiveError("navigation_map: no scan integrated yet")
        g = self.grid
        return combine(
            g.frame,
            g.occupied(),
            g.seen(),
            predicted_outlines=predicted_outlines,
            preference=preference,
            weights=weights or CostWeights(),
            robot_radius=self.robot_radius,
            keep_free=keep_free,
        )

    def weights(self, **changes: float) -> CostWeights:
        """The layers' weights, some changed (``cover=1.5`` for "covertly")."""
        return CostWeights(**{**CostWeights().__dict__, **changes})

    def cost_field(self, cost: np.ndarray, start: tuple[float, float]) -> CostField:
        return cost_field(self.frame, cost, start)

    def path(self, field: CostField, cost: np.ndarray, goal: tuple[float, float]) -> list[tuple[float, float]]:
        """The smoothed minimum-cost path from the field's start to ``goal`` ([] when unreachable)."""
        raw = field.path_to(goal)
        return smooth(raw, self.frame, cost) if raw else []

    # -- the base ---------------------------------------------------------------------------
    def pose(self, base: str | None = None) -> Pose:
        return self.device(base).pose()

    def follow(
        self, path: Sequence[tuple[float, float]], base: str | None = None, *, face: tuple[float, float] | None = None
    ) -> Motion:
        """Drive the base through the path's points, each pose heading along the path; at the end
        it turns to ``face`` (a point to look at) when given."""
        here = self.pose(base).position
        points = [(float(here[0]), float(here[1])), *((float(x), float(y)) for x, y in path)]
        poses = []
        for (x0, y0), (x1, y1) in itertools.pairwise(points):
            yaw = math.atan2(y1 - y0, x1 - x0) if math.hypot(x1 - x0, y1 - y0) > 1e-6 else 0.0
            poses.append(Pose.from_xyz_rpy(x1, y1, 0.0, 0.0, 0.0, yaw))
        if face is not None:
            x, y = points[-1]
            poses.append(Pose.from_xyz_rpy(x, y, 0.0, 0.0, 0.0, math.atan2(face[1] - y, face[0] - x)))
        return self.device(base).follow_path(poses)

    def stop(self, base: str | None = None) -> None:
        self.device(base).stop()


NAVIGATION_PRIMITIVES = (NavigationMap,)

__all__ = ["NAVIGATION_PRIMITIVES", "NavigationMap"]
