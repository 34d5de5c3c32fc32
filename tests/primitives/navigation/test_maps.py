"""The grid map and paths: a scan makes a wall occupied and the space before it free; the planned
path goes around the wall; predicted outlines are impassable."""

from __future__ import annotations

import math

import numpy as np

from primitives.navigation.costmap import combine
from primitives.navigation.occupancy import GridFrame, OccupancyGrid
from primitives.navigation.paths import cost_field, path_length, smooth


def _wall_scan(grid: OccupancyGrid) -> None:
    """A sensor at the origin, 0.7 m up, sees a wall along x = 6, |y| ≤ 4 (rays over ±60°)."""
    origin = np.array([0.0, 0.0, 0.7])
    ends, returned = [], []
    for a in np.radians(np.linspace(-60, 60, 241)):
        d = np.array([math.cos(a), math.sin(a)])
        t = 6.0 / d[0]
        hit = abs(t * d[1]) <= 4.0
        length = t if hit else 20.0
        ends.append([*(d * length), 0.7])
        returned.append(hit)
    grid.integrate(origin, np.array(ends), np.array(returned), free_range=20.0)


def test_scan_marks_the_wall_and_the_free_space() -> None:
    grid = OccupancyGrid(GridFrame.around(0.0, 0.0, 20.0, 0.5))
    _wall_scan(grid)
    occupied = grid.occupied()
    r, c = grid.frame.cells(np.array([[6.1, 0.0], [3.0, 0.0], [9.0, 0.0]]))
    assert occupied[r[0], c[0]]
    assert grid.free()[r[1], c[1]] and not grid.seen()[r[2], c[2]]  # behind the wall: unseen
    assert grid.free_share(np.array([[3.0, 0.0], [3.0, 1.0]])) == 1.0


def test_paths_go_around_walls_and_predicted_buildings() -> None:
    frame = GridFrame.around(0.0, 0.0, 20.0, 0.5)
    grid = OccupancyGrid(frame)
    _wall_scan(grid)
    cost = combine(frame, grid.occupied(), grid.seen(), keep_free=[(0.0, 0.0)])
    field = cost_field(frame, cost, (0.0, 0.0))
    path = smooth(field.path_to((10.0, 0.0)), frame, cost)
    assert path and math.dist(path[-1], (10.0, 0.0)) < 0.5
    assert path_length(path) > 11.0  # around the wall, not through it
    assert all(max(abs(y) for _, y in path) > 3.5 for _ in [0])
    building = np.array([[8.0, -3.0], [14.0, -3.0], [14.0, 3.0], [8.0, 3.0]])
    blocked = combine(frame, grid.occupied(), grid.seen(), predicted_outlines=[building], keep_free=[(0.0, 0.0)])
    field = cost_field(frame, blocked, (0.0, 0.0))
    assert not np.isfinite(field.cost_at(np.array([[11.0, 0.0]]))[0])


def test_a_dropped_return_does_not_carve_free_space_through_the_wall() -> None:
    """A wall along x = 6 (|y| ≤ 4) seen by one LADAR ring; every tenth return dropped out. The
    dropouts end where their neighbours returned, so nothing behind the wall is seen free; the
    rays past the wall's ends, whose neighbours met nothing either, still run free to full range."""
    from primitives.navigation.occupancy import dropout_reach
    from primitives.navigation.service import NavigationMap
    from skiros.device.interfaces import RangeScan
    from skiros.world.pose import Pose

    az = np.radians(np.linspace(-60, 60, 241))
    directions = np.stack([np.cos(az), np.sin(az), np.zeros_like(az)], axis=1)
    t = 6.0 / directions[:, 0]
    ranges = np.where(np.abs(t * directions[:, 1]) <= 4.0, t, np.nan)
    wall = np.isfinite(ranges)
    dropped = ranges.copy()
    dropped[np.flatnonzero(wall)[::10]] = np.nan
    reach = dropout_reach(dropped, directions)
    assert np.allclose(reach[wall], ranges[wall], atol=0.1)  # a dropout ends about where its neighbours did
    edge = np.convolve(wall, np.ones(5), mode="same") > 0  # within two rays of the wall
    assert np.isnan(reach[~edge]).all()  # open space stays open
    nav = NavigationMap.__new__(NavigationMap)
    nav.grid, nav.half_size, nav.resolution = None, 20.0, 0.5
    for _ in range(5):
        nav.integrate(RangeScan(dropped, directions, Pose((0.0, 0.0, 0.7)), 0.0, 20.0))
    assert nav.free_share(np.array([[8.0, y] for y in np.linspace(-3.0, 3.0, 13)])) == 0.0  # behind the wall
    assert nav.free_share(np.array([[8.0, 9.0], [3.0, 0.0]])) == 1.0  # past its end, and before it
