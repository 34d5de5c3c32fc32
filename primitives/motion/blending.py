"""Blending a joint path through its corners: one toppra pass over the joined path, no stops.

A piecewise-linear joint path timed segment by segment (:func:`~primitives.motion.timing.time_parametrize`)
stops at every corner — at the library's grid poses, between a residual move and a stored
trajectory, at a planner's waypoints. Here every interior corner becomes a *parabolic blend*:
``r`` (path length, rad) before the corner the path's direction starts turning linearly into the
next segment's and ``r`` after it the path runs on the next segment, so the path is C¹ and toppra
times it in one pass within the velocity and acceleration limits without stopping.

The straight parts lie on the given segments (which the caller has checked); the blends leave
them (by at most ``r/2`` at a corner), so each blend is checked densely (≤ 1° per joint) and
within the joint limits. A blend that collides is tried with half its radius, then a quarter;
one that still collides becomes a stop at its corner (the path is timed in pieces rest to rest
there). The path is evaluated exactly (every piece is a quadratic in the path parameter), and
the samples handed to the arm lie on it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import toppra.algorithm as ta
import toppra.constraint as tc
from toppra.interpolator import AbstractGeometricPath

from primitives.motion.collision import DENSE_STEP
from primitives.motion.timing import DEFAULT_RATE, Limits, TimingError, concatenate, drop_repeats, limit_violation
from skiros.device.interfaces import JointTrajectory

#: largest blend radius (rad of joint-space path length before and after a corner)
MAX_RADIUS = 0.3
#: radii tried at a corner before it becomes a stop (fractions of the largest that fits)
SHRINK = (1.0, 0.5, 0.25)
#: toppra's gridpoints: one every this much path length on a straight part (at least 2 intervals)
STRAIGHT_STEP = 0.5
#: toppra's intervals in a blend
BLEND_INTERVALS = 4
#: half the length of the interval around a breakpoint, as a fraction of the path's length
BREAKPOINT_GAP = 1e-4


class BlendedPath(AbstractGeometricPath):
    """A joint path through ``waypoints`` (K, dof) with a parabolic blend of half-length
    ``radii[k]`` at interior corner ``k + 1`` (0: a sharp corner — time it in pieces).

    The path parameter is the polyline's Euclidean arc length; every piece (straight part or
    blend) is ``q(σ) = p + σ d + σ² c / 2`` from its start, so the path is exact and cheap to
    evaluate (toppra's abstract geometric path).
    """

    def __init__(self, waypoints: np.ndarray, radii: np.ndarray) -> None:
        w = np.asarray(waypoints, dtype=float)
        lengths = np.linalg.norm(np.diff(w, axis=0), axis=1)
        if len(w) < 2 or np.any(lengths <= 0):
            raise TimingError("a blended path needs at least two waypoints, no two alike in a row")
        radii = np.asarray(radii, dtype=float)
        if radii.shape != (len(w) - 2,):
            raise TimingError(f"{len(w) - 2} blend radii needed, got {radii.shape}")
        units = np.diff(w, axis=0) / lengths[:, None]
        corner_s = np.concatenate([[0.0], np.cumsum(lengths)])
        before = np.concatenate([[0.0], radii, [0.0]])  # blend half-length at every waypoint
        if np.any(before[:-1] + before[1:] > lengths + 1e-12):
            raise TimingError("blends overlap: a radius is longer than half a segment")
        starts, points, dirs, curves = [], [], [], []
        for k, u in enumerate(units):
            a, b = corner_s[k] + before[k], corner_s[k + 1] - before[k + 1]
            if b > a:  # the straight part of segment k
                starts.append(a)
                points.append(w[k] + before[k] * u)
                dirs.append(u)
                curves.append(np.zeros_like(u))
            if k + 1 < len(units) and before[k + 1] > 0:  # the blend at corner k + 1
                r, nxt = before[k + 1], units[k + 1]
                starts.append(corner_s[k + 1] - r)
                points.append(w[k + 1] - r * u)
                dirs.append(u)
                curves.append((nxt - u) / (2 * r))
        self._starts = np.asarray(starts)
        self._points, self._dirs, self._curves = np.asarray(points), np.asarray(dirs), np.asarray(curves)
        self._length = float(corner_s[-1])
        self._end = w[-1].copy()
        self.breakpoints = np.concatenate([self._starts, [self._length]])
        self.blends = np.flatnonzero(np.any(self._curves != 0.0, axis=1))

    @property
    def dof(self) -> int:
        return int(self._points.shape[1])

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, self._length])

    def __call__(self, path_positions: float | np.ndarray, order: int = 0) -> np.ndarray:
        s = np.atleast_1d(np.asarray(path_positions, dtype=float))
        piece = np.clip(np.searchsorted(self._starts, s, side="right") - 1, 0, len(self._starts) - 1)
        sigma = (s - self._starts[piece])[:, None]
        d, c = self._dirs[piece], self._curves[piece]
        if order == 0:
            out = self._points[piece] + sigma * d + 0.5 * sigma**2 * c
            out[s >= self._length] = self._end
        elif order == 1:
            out = d + sigma * c
        elif order == 2:
            out = c.copy()
        else:
            raise ValueError(f"order {order} is not supported (0, 1 or 2)")
        return out[0] if np.ndim(path_positions) == 0 else out

    def blend_samples(self, index: int, max_step: float = DENSE_STEP) -> np.ndarray:
        """Configurations along blend ``index`` (of :attr:`blends`) ≤ ``max_step`` apart per joint."""
        piece = int(self.blends[index])
        a, b = self.breakpoints[piece], self.breakpoints[piece + 1]
        n = max(2, int(np.ceil((b - a) / max_step)) + 1)  # |q'| ≤ 1: a step in s bounds every joint's
        return self(np.linspace(a, b, n))

    def gridpoints(self, straight_step: float = STRAIGHT_STEP, blend_intervals: int = BLEND_INTERVALS) -> np.ndarray:
        """toppra's gridpoints: a few along each straight part and each blend, and a short
        interval around every breakpoint (where the curvature jumps), so that toppra's check of
        every interval at both of its ends sees each piece's own curvature: the acceleration is
        then linear in the path parameter inside every interval, and within the limits."""
        grid = []
        blends = set(self.blends.tolist())
        eps = BREAKPOINT_GAP * self._length
        for k, (a, b) in enumerate(zip(self.breakpoints[:-1], self.breakpoints[1:], strict=True)):
            n = blend_intervals if k in blends else max(2, int(np.ceil((b - a) / straight_step)))
            inner = np.linspace(a, b, n + 1)[1:-1]
            grid.append([a + eps if k > 0 else a, *inner, b - eps if k + 2 < len(self.breakpoints) else b])
        return np.unique(np.concatenate(grid))


@dataclass(frozen=True)
class BlendResult:
    """A blended trajectory and what was done: corners blended, shrunk, or kept as stops."""

    trajectory: JointTrajectory
    stops: int
    blended: int
    shrunk: int
    info: dict[str, float] = field(default_factory=dict)


class Blender:
    """Blends joint paths within one arm's limits (toppra's constraints built once per margin)."""

    def __init__(
        self,
        limits: Limits,
        joint_names: tuple[str, ...],
        *,
        max_radius: float = MAX_RADIUS,
        rate: float = DEFAULT_RATE,
    ) -> None:
        self.limits = limits
        self.joint_names = tuple(joint_names)
        self.max_radius = max_radius
        self.rate = rate
        self._constraints: dict[tuple[float, ...], list[tc.LinearConstraint]] = {}

    def blend(self, waypoints: np.ndarray, valid: Callable[[np.ndarray], bool]) -> BlendResult:
        """The fastest trajectory along ``waypoints`` (K, dof) through blended corners, rest to
        rest at its ends, within the limits. The segments must be collision-free already;
        ``valid(configurations)`` (joint limits and collisions of an (N, dof) batch, e.g.
        :meth:`~primitives.motion.collision.CollisionChecker.all_valid`) checks the blends,
        and a corner whose blend stays invalid at a quarter of its radius is a stop. Raises
        :class:`~primitives.motion.timing.TimingError` when toppra fails."""
        limits = self.limits
        w = drop_repeats(np.atleast_2d(np.asarray(waypoints, dtype=float)))
        if w.ndim != 2 or w.shape[1] != len(limits.velocity) or not np.all(np.isfinite(w)):
            raise TimingError(f"waypoints must be finite with {len(limits.velocity)} columns, got shape {w.shape}")
        if len(w) < 2:
            zero = np.zeros_like(w[:1])
            still = JointTrajectory(self.joint_names, np.zeros(1), w[:1].copy(), zero, zero.copy())
            return BlendResult(still, 0, 0, 0)
        lengths = np.linalg.norm(np.diff(w, axis=0), axis=1)
        fits = np.minimum(np.minimum(lengths[:-1], lengths[1:]) / 2, self.max_radius)
        radii = np.zeros(len(w) - 2)
        stops: list[int] = []
        shrunk = 0
        for k, r in enumerate(fits):
            for attempt, fraction in enumerate(SHRINK):
                radii[k] = r * fraction
                if _blend_valid(w[k : k + 3], radii[k], valid):
                    shrunk += attempt > 0
                    break
            else:
                radii[k] = 0.0
                stops.append(k + 1)
        pieces, start = [], 0
        for corner in [*stops, len(w) - 1]:
            pieces.append(self._time_piece(w[start : corner + 1], radii[start : corner - 1]))
            start = corner
        trajectory = concatenate(pieces)
        return BlendResult(trajectory, len(stops), len(radii) - len(stops), shrunk, {"pieces": float(len(pieces))})

    def _time_piece(self, waypoints: np.ndarray, radii: np.ndarray) -> JointTrajectory:
        """toppra over one blended piece, rest to rest, sampled at the rate; the limits are
        tightened until the samples between toppra's gridpoints respect them too."""
        path = BlendedPath(waypoints, radii)
        grid = (
            self._straight_grid(waypoints) if len(waypoints) == 2 else path.gridpoints(STRAIGHT_STEP, BLEND_INTERVALS)
        )
        margins: tuple[float, ...] = (1.0, 1.0)
        worst = 1.0
        for _ in range(4):
            instance = ta.TOPPRA(self._constraints_at(margins), path, gridpoints=grid, solver_wrapper="seidel")
            _, sd, _ = instance.compute_parameterization(0.0, 0.0)
            if sd is None or not np.all(np.isfinite(sd)):
                raise TimingError("toppra found no feasible parametrization of the blended path")
            trajectory = _sample(path, grid, np.asarray(sd, dtype=float), self.joint_names, self.rate)
            trajectory.positions[0], trajectory.positions[-1] = waypoints[0], waypoints[-1]
            excess = limit_violation(trajectory, self.limits)
            worst = max(excess)
            if worst <= 1.0 + 1e-3:
                return trajectory
            # tighten only the limit that is exceeded (velocity or acceleration), by as much
            margins = tuple(round(m * min(1.0, 0.99 / e), 4) for m, e in zip(margins, excess, strict=True))
        raise TimingError(f"the blended trajectory exceeds the limits by {100 * (worst - 1):.1f} % between gridpoints")

    def _straight_grid(self, segment: np.ndarray) -> np.ndarray:
        """toppra's gridpoints on one straight segment: its ends and where the fastest rest-to-rest
        profile (the path's speed and acceleration bounds are constant along it) stops
        accelerating and starts braking — toppra is exact there with three intervals."""
        d = segment[1] - segment[0]
        length = float(np.linalg.norm(d))
        u = np.abs(d) / length
        moving = u > 1e-12
        speed = float(np.min(self.limits.velocity[moving] / u[moving]))
        accel = float(np.min(self.limits.acceleration[moving] / u[moving]))
        ramp = speed**2 / (2 * accel)
        if 2 * ramp >= length:
            return np.array([0.0, length / 2, length])
        return np.array([0.0, ramp, length - ramp, length])

    def _constraints_at(self, margins: tuple[float, ...]) -> list[tc.LinearConstraint]:
        """toppra's constraints at ``margins`` (velocity, acceleration) times the limits."""
        if margins not in self._constraints:
            v, a = margins[0] * self.limits.velocity, margins[1] * self.limits.acceleration
            self._constraints[margins] = [
                tc.JointVelocityConstraint(np.column_stack([-v, v])),
                tc.JointAccelerationConstraint(np.column_stack([-a, a])),  # at both ends of every interval
            ]
        return self._constraints[margins]


def _blend_valid(corner: np.ndarray, radius: float, valid: Callable[[np.ndarray], bool]) -> bool:
    """The blend of radius ``radius`` at the middle of three waypoints: valid everywhere."""
    return valid(BlendedPath(corner, np.array([radius])).blend_samples(0))


def _sample(
    path: BlendedPath, grid: np.ndarray, sd: np.ndarray, joint_names: tuple[str, ...], rate: float
) -> JointTrajectory:
    """The constant-acceleration-per-interval time law through toppra's path velocities ``sd``
    at ``grid``, sampled at ``rate`` Hz (positions, velocities, accelerations)."""
    ds = np.diff(grid)
    mean_speed = sd[:-1] + sd[1:]
    if np.any(mean_speed <= 0):
        raise TimingError("toppra's profile stops inside the path")
    dt = 2 * ds / mean_speed
    t_grid = np.concatenate([[0.0], np.cumsum(dt)])
    accel = (sd[1:] ** 2 - sd[:-1] ** 2) / (2 * ds)
    duration = float(t_grid[-1])
    times = np.linspace(0.0, duration, max(2, int(np.ceil(duration * rate)) + 1))
    k = np.clip(np.searchsorted(t_grid, times, side="right") - 1, 0, len(ds) - 1)
    tau = times - t_grid[k]
    speed = np.maximum(sd[k] + tau * accel[k], 0.0)
    s = np.minimum(grid[k] + tau * sd[k] + 0.5 * tau**2 * accel[k], grid[-1])
    first, second = path(s, 1), path(s, 2)
    positions = path(s)
    velocities = first * speed[:, None]
    accelerations = second * speed[:, None] ** 2 + first * accel[k][:, None]
    velocities[-1] = 0.0
    return JointTrajectory(joint_names, times, positions, velocities, accelerations)
