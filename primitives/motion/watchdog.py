"""A watchdog for motions whose device stopped answering (a device timeout).

A device updates the motion handle it returned as time passes (``progress``, then a final
status). A driver whose command was lost, or that hung, leaves the handle ``running`` for ever,
and a skill that only polls the status would wait for ever with it. :class:`MotionWatchdog` is
what a skill polls beside the status: a running motion whose progress has not changed for
``silence`` seconds of the skill's clock is silent, and the skill fails (or skips) the step with
that message instead of hanging. (Every device motion moves its progress while it runs: the arm
along its trajectory, then settles within a second; the gripper within half a second, then times
out on its own after 3 s.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: seconds without progress after which a running motion counts as silent
SILENCE = 10.0


class MotionWatchdog:
    """Tells a motion whose handle has not moved for ``silence`` seconds of ``now()``."""

    def __init__(self, now: Callable[[], float], silence: float = SILENCE) -> None:
        self.now, self.silence = now, silence
        self._motion: Any = None
        self._progress: float | None = None
        self._since = 0.0

    def silent(self, motion: Any) -> str | None:
        """None while ``motion`` answers; else why it counts as lost (call it on every poll)."""
        progress = float(getattr(motion, "progress", 0.0) or 0.0)
        t = self.now()
        if motion is not self._motion or progress != self._progress:
            self._motion, self._progress, self._since = motion, progress, t
            return None
        if t - self._since < self.silence:
            return None
        return f"the device did not answer: motion still running, no progress for {t - self._since:.1f} s (at {progress:.0%})"


__all__ = ["SILENCE", "MotionWatchdog"]
