"""Replay of a trace: the state of the run at any instant, forwards and backwards.

:class:`TraceReplay` indexes a trace once: the robot time of every event and, every
``keyframe_every`` events, a copy of the whole :class:`~skiros.monitor.run_state.RunState`
(tree, world model, timeline). :meth:`TraceReplay.state_at` finds the last event at or before
the instant by bisection, starts from the keyframe before it and applies at most
``keyframe_every`` events: a seek costs O(log n) plus a bounded replay, wherever it jumps.

The world model starts as the trace's scene (loaded by the caller, see
:func:`skiros.monitor.control.scene_view`) and follows the changes of the skill runs (at
their ends, where the trace records them) and of ``wm_change`` events.
"""

from __future__ import annotations

import bisect
from typing import Any

from skiros.monitor.run_state import RunState
from skiros.monitor.world_view import WorldView

DEFAULT_KEYFRAME_EVERY = 200


class TraceReplay:
    """An indexed trace (see the module docstring)."""

    def __init__(
        self,
        events: list[dict[str, Any]],
        world: WorldView | None = None,
        *,
        keyframe_every: int = DEFAULT_KEYFRAME_EVERY,
        name: str = "",
    ) -> None:
        if not events:
            raise ValueError("a replay needs at least the trace's task_start")
        self.events = events
        self.name = name
        self.keyframe_every = max(1, keyframe_every)
        state = RunState(world_from_trace=True)
        if world is not None:
            state.apply({"event": "world", "view": world.copy()})
        self.times: list[float] = []
        last = 0.0
        for event in events:
            t = event.get("sim_time")
            last = max(last, float(t)) if isinstance(t, (int, float)) else last
            self.times.append(last)
        self.duration = self.times[-1]
        #: (number of events applied, the state after them)
        self.keyframes: list[tuple[int, RunState]] = [(0, state.copy())]
        for i, event in enumerate(events, start=1):
            state.apply(event)
            if i % self.keyframe_every == 0:
                self.keyframes.append((i, state.copy()))
        self._keyframe_index = [k for k, _ in self.keyframes]

    def count_at(self, t: float) -> int:
        """How many events happened at or before robot time ``t``."""
        return bisect.bisect_right(self.times, t)

    def state_at(self, t: float) -> RunState:
        """The run's state at robot time ``t`` (clamped to the trace)."""
        return self.state_after(self.count_at(t))

    def state_after(self, count: int) -> RunState:
        """The state after the first ``count`` events."""
        count = max(0, min(count, len(self.events)))
        k = bisect.bisect_right(self._keyframe_index, count) - 1
        start, keyframe = self.keyframes[k]
        state = keyframe.copy()
        for event in self.events[start:count]:
            state.apply(event)
        state.run["replay"] = {"t": self.times[count - 1] if count else 0.0, "duration": self.duration, "events": count,
                               "total": len(self.events), "name": self.name}  # fmt: skip
        return state
