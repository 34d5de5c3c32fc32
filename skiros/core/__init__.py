"""Core types every layer may use: the clocks and the root error; the world model is the other
shared base."""

from skiros.core.clock import Clock, SimClock, WallClock
from skiros.core.errors import SkirosError

__all__ = ["Clock", "SimClock", "SkirosError", "WallClock"]
