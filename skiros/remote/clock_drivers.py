"""The processes that drive one served simulated clock together, in lockstep.

Several skill managers may drive the clock of one served simulation (the four managers of two robots
in one hall). Each names itself (a *driver*) and asks for the clock to stand at a time (its
``target``: the time it last read plus its period). The clock moves to the earliest target of the
drivers that are *active* — those that asked since they were last idle — once every one of them has
asked: a driver still computing its tick holds the others' time back, so no robot's computation costs
simulated time, as when it runs alone. A driver that is done (its manager runs no skill) says so
(:meth:`ClockDrivers.idle`) and holds nobody back; one that has not asked for longer than ``silence``
wall seconds while active (killed, frozen, or waiting for a person) is treated as idle until it asks
again.

This class only keeps the books; :class:`~skiros.remote.device_server.DeviceServer` steps the physics
and answers the waiting requests.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

#: simulated times closer than this are the same time (s)
EPSILON = 1e-9


@dataclass
class _Driver:
    target: float
    seen: float
    active: bool = True


@dataclass
class Waiting:
    """An advance request held until the clock reaches its target."""

    driver: str
    target: float
    request: Any


@dataclass
class ClockDrivers:
    """The books of a lockstep clock (see the module docstring)."""

    #: wall seconds an active driver may stay silent before it holds nobody back
    silence: float = 5.0
    drivers: dict[str, _Driver] = field(default_factory=dict)
    waiting: list[Waiting] = field(default_factory=list)
    #: drivers that were dropped for their silence, in order (for the log)
    dropped: list[str] = field(default_factory=list)

    def ask(self, driver: str, target: float, request: Any) -> None:
        """``driver`` asks for the clock to stand at ``target``; ``request`` waits until it does."""
        self.drivers[driver] = _Driver(target, time.monotonic())
        self.waiting.append(Waiting(driver, target, request))

    def idle(self, driver: str) -> None:
        """``driver`` runs nothing now: it holds nobody back until it asks again."""
        found = self.drivers.get(driver)
        if found is not None:
            found.active = False

    def goal(self) -> float | None:
        """Where the clock may move now: the earliest target of the active drivers (None: nobody waits)."""
        if not self.waiting:
            return None
        now = time.monotonic()
        asking = {w.driver for w in self.waiting}
        for name, driver in self.drivers.items():  # a driver that asked is waiting, not silent
            if driver.active and name not in asking and now - driver.seen > self.silence:
                driver.active = False
                self.dropped.append(name)
        targets = [d.target for d in self.drivers.values() if d.active]
        return min(targets) if targets else None

    def reached(self, now: float) -> list[Waiting]:
        """The waiting requests whose target the clock has reached at ``now`` (taken off the list)."""
        done = [w for w in self.waiting if w.target <= now + EPSILON]
        self.waiting = [w for w in self.waiting if w.target > now + EPSILON]
        return done

    def all_waiting(self) -> list[Waiting]:
        """Every waiting request (taken off the list), e.g. to tell them the server stops."""
        done, self.waiting = self.waiting, []
        return done


__all__ = ["ClockDrivers", "Waiting"]
