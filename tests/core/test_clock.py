"""Clocks: the protocol and its two implementations."""

from __future__ import annotations

import threading

import pytest

from skiros.core import Clock, SimClock, WallClock


def test_both_clocks_implement_the_protocol() -> None:
    wall, sim = WallClock(), SimClock()
    assert isinstance(wall, Clock) and isinstance(sim, Clock)
    assert (wall.simulated, sim.simulated) == (False, True)
    assert not isinstance(object(), Clock)


def test_a_simulated_clock_moves_only_when_told() -> None:
    sim = SimClock(start=2.0)
    assert sim.now() == 2.0
    sim.wait(0.5)  # waiting on a simulated clock advances it at once
    sim.advance(0.25)
    assert sim.now() == pytest.approx(2.75)


def test_a_wall_clock_wait_returns_when_stopped() -> None:
    stop = threading.Event()
    wall = WallClock()
    waiter = threading.Thread(target=wall.wait, args=(600.0, stop))
    waiter.start()
    stop.set()
    waiter.join(timeout=30)
    assert not waiter.is_alive()  # it did not wait the ten minutes
