"""Clocks for ticking: the :class:`Clock` protocol, wall time, and simulated time that
advances by exactly one period a tick.

Everything that ticks (skill managers, the task manager, traces, skills) takes a
:class:`Clock`; a simulator plugs in its own (a physics-stepping clock) by implementing the
protocol, usually by subclassing :class:`SimClock`.
"""

from __future__ import annotations

import threading
import time
from typing import Protocol, runtime_checkable


@runtime_checkable
class Clock(Protocol):
    """What the framework asks of a clock: the time, and letting time pass.

    ``simulated`` says whether time moves only when the ticker lets it (a simulated clock:
    ``wait`` advances it at once, runs are reproducible and as fast as the computer allows)
    or on its own (wall time: ``wait`` sleeps, until ``stop`` is set).
    """

    @property
    def simulated(self) -> bool:
        """True when time moves only through :meth:`wait` (and a simulator's own advance)."""
        ...

    def now(self) -> float:
        """The current time (s)."""
        ...

    def wait(self, seconds: float, stop: threading.Event | None = None) -> None:
        """Let ``seconds`` pass; a wall clock returns early when ``stop`` is set."""
        ...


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
        """Move the time forward by ``seconds``."""
        with self._lock:
            self._now += seconds

    def wait(self, seconds: float, stop: threading.Event | None = None) -> None:
        self.advance(seconds)
