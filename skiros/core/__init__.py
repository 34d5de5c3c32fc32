"""Core types every layer may use (clocks); the world model is the other shared base."""

from skiros.core.clock import Clock, SimClock, WallClock

__all__ = ["Clock", "SimClock", "WallClock"]
