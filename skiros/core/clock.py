"""Clocks for ticking: wall time, or simulated time that advances by exactly one period a tick."""

from __future__ import annotations

import threading
import time


class WallClock:
    """Real time (``time.monotonic``)."""

    simulated = False

    def now(self) -> float:
        return time.monotonic()

    def wait(self, seconds: float, stop: threading.Event | None = None) -> None:
        if seconds > 0:
            (stop or threading.Event()).wait(seconds)


class SimClock:
    """Simulated time: starts at ``start`` and moves only when the ticker advances it.

    Runs are reproducible and as fast as the computer allows; benchmarks report this robot
    time apart from compute time.
    """

    simulated = True

    def __init__(self, start: float = 0.0) -> None:
        self._now = start
        self._lock = threading.Lock()

    def now(self) -> float:
        return self._now

    def advance(self, seconds: float) -> None:
        with self._lock:
            self._now += seconds

    def wait(self, seconds: float, stop: threading.Event | None = None) -> None:
        self.advance(seconds)


Clock = WallClock | SimClock  # either kind, wherever a clock is taken
