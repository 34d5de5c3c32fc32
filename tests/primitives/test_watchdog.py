"""The motion watchdog: a running motion whose progress stands still for its silence is lost; one that moves is not."""

from __future__ import annotations

from primitives.motion.watchdog import MotionWatchdog
from skiros.device.interfaces import Motion


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        return self.t


def test_a_motion_without_progress_for_the_silence_is_lost_and_one_that_moves_is_not() -> None:
    clock = Clock()
    dog = MotionWatchdog(clock.now, silence=10.0)
    moving, stuck = Motion(), Motion()
    for k in range(30):  # 15 s of a motion that progresses
        clock.t = 0.5 * k
        moving.progress = k / 30
        assert dog.silent(moving) is None
    start = clock.t
    for k in range(20):  # 9.5 s without progress: not yet
        clock.t = start + 0.5 * k
        assert dog.silent(stuck) is None
    clock.t = start + 10.0
    message = dog.silent(stuck)
    assert message is not None and "did not answer" in message and "10.0 s" in message


def test_a_new_motion_starts_its_own_silence() -> None:
    clock = Clock()
    dog = MotionWatchdog(clock.now, silence=2.0)
    first = Motion()
    dog.silent(first)
    clock.t = 1.5
    assert dog.silent(Motion()) is None  # another handle: watched from now
    clock.t = 3.0
    assert dog.silent(first) is None  # and back to the first: from now again
    clock.t = 5.5
    assert dog.silent(first) is not None
