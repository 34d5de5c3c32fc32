"""A simulated range scanner: a 3D scanning LADAR or a 2D laser, by ``rayTestBatch``.

:class:`SimRangeScanner` casts one ray per (elevation, azimuth) pair of its pattern from the
sensor's mount pose and returns a :class:`skiros.device.interfaces.RangeScan`: range noise (a
Gaussian of ``range_sigma`` plus ``range_sigma_rel`` × range), random dropouts (``dropout``
probability per ray), and nothing beyond ``max_range``. The two presets follow seed 001 §8: the
General Dynamics XR 3D LADAR (0.7 m mount, ±10° vertical, 50 m) and the Hokuyo UTM-30LX (0.25 m,
270°, 30 m). Randomness comes from the seeded generator only.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from skiros.device.interfaces import RangeScan, RangeScanner
from skiros.world.pose import Pose


class RayCaster(Protocol):
    def ray_test(self, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class ScanPattern:
    """Elevation angles (rad) × azimuths (rad) of a sweep, range limits and noise."""

    elevations: tuple[float, ...]
    azimuth_min: float
    azimuth_max: float
    azimuth_count: int
    max_range: float
    min_range: float = 0.3
    range_sigma: float = 0.02
    range_sigma_rel: float = 0.001
    dropout: float = 0.02

    def directions(self) -> np.ndarray:
        """(N, 3) unit ray directions in the sensor frame, elevation-major."""
        el = np.asarray(self.elevations)[:, None]
        az = np.linspace(self.azimuth_min, self.azimuth_max, self.azimuth_count, endpoint=False)[None, :]
        d = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el) * np.ones_like(az)], axis=-1)
        return d.reshape(-1, 3)

    @classmethod
    def ladar_3d(cls, channels: int = 16, azimuth_count: int = 360, max_range: float = 50.0) -> ScanPattern:
        """A scanning 3D LADAR of seed 001: ±10° vertical in ``channels`` rings, 360°, 50 m."""
        elevations = tuple(float(v) for v in np.radians(np.linspace(-10.0, 10.0, channels)))
        return cls(elevations, -math.pi, math.pi, azimuth_count, max_range, min_range=0.5)

    @classmethod
    def laser_2d(cls, azimuth_count: int = 271, max_range: float = 30.0) -> ScanPattern:
        """A planar laser (Hokuyo UTM-30LX): 270° in one plane, 30 m."""
        half = math.radians(135.0)
        return cls((0.0,), -half, half + (2 * half) / (azimuth_count - 1), azimuth_count, max_range, min_range=0.1)


class SimRangeScanner(RangeScanner):
    """A range scanner in a simulated world: ``mount()`` is the sensor's world pose now."""

    def __init__(
        self,
        name: str,
        caster: RayCaster,
        mount: Callable[[], Pose],
        pattern: ScanPattern,
        *,
        seed: int = 0,
        clock: Callable[[], float] | None = None,
    ) -> None:
        super().__init__(name)
        self.caster = caster
        self.mount = mount
        self.pattern = pattern
        self._directions = pattern.directions()
        self._rng = np.random.default_rng(seed)
        self._clock = clock

    @property
    def max_range(self) -> float:
        return self.pattern.max_range

    def scan(self) -> RangeScan:
        t0 = time.perf_counter()
        pose = self.mount()
        m = pose.as_matrix()
        world_dirs = self._directions @ m[:3, :3].T
        start = np.broadcast_to(m[:3, 3], world_dirs.shape)
        fractions, _ = self.caster.ray_test(np.ascontiguousarray(start), start + world_dirs * self.pattern.max_range)
        pat = self.pattern
        ranges = fractions * pat.max_range
        noise = self._rng.normal(0.0, 1.0, len(ranges)) * (pat.range_sigma + pat.range_sigma_rel * ranges)
        ranges = ranges + noise
        lost = (fractions >= 1.0) | (self._rng.random(len(ranges)) < pat.dropout) | (ranges < pat.min_range)
        ranges[lost] = np.nan
        ranges[ranges > pat.max_range] = np.nan
        stamp = float(self._clock()) if self._clock is not None else 0.0
        return RangeScan(
            ranges, self._directions.copy(), pose, stamp, pat.max_range, {"scan_s": time.perf_counter() - t0}
        )


__all__ = ["ScanPattern", "SimRangeScanner"]
