"""The clocks live in :mod:`skiros.core.clock` (devices need them too); re-exported here."""

from skiros.core.clock import Clock, SimClock, WallClock

__all__ = ["Clock", "SimClock", "WallClock"]
