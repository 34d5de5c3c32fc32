"""Pause, resume and preempt a task run from another thread (a monitor's page, a test).

A :class:`RunControl` set on a :class:`~skiros.task.TaskManager` (``tm.control``) is read by
its tick loop between two ticks: while paused, the loop waits (the task's clock does not run
on a simulated clock); a preempt stops the tree (its running skills end PREEMPTED) and the run
fails as PREEMPTED with the reason given. A goal-state task does not re-plan after a preempt.
"""

from __future__ import annotations

import threading


class RunControl:
    """Thread-safe requests to the tick loop of the runs it is set on."""

    def __init__(self) -> None:
        self._running = threading.Event()
        self._running.set()
        self._lock = threading.Lock()
        self._preempt: str | None = None

    @property
    def paused(self) -> bool:
        return not self._running.is_set()

    def pause(self) -> None:
        self._running.clear()

    def resume(self) -> None:
        self._running.set()

    def preempt(self, reason: str = "preempted") -> None:
        """Stop the current run at its next tick (a paused run is resumed to stop)."""
        with self._lock:
            self._preempt = reason
        self._running.set()

    def take_preempt(self) -> str | None:
        """The reason of a pending preempt, once (the next run starts without it)."""
        with self._lock:
            reason, self._preempt = self._preempt, None
        return reason

    def wait_while_paused(self) -> None:
        """Block while paused (returns at once when running)."""
        while not self._running.wait(0.1):
            pass
