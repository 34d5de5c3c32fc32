"""Everything a page shows, as one state that events move forward: the run's header and
progress, the tree, the world model, the timeline, the latest camera images and the operator's
open prompts. A live run and a replayed trace feed it the same events (see
:mod:`skiros.monitor.hub` and :mod:`skiros.monitor.replay`).

Events are the trace's (``task_start``, ``tree``, ``status``, ``skill_start``, ``skill_end``,
``wm_change``, ``operator``, ``task_end``) and a few of the monitor's own: ``world`` (a new
:class:`~skiros.monitor.world_view.WorldView`), ``wm_commit`` (a committed change, compacted),
``image`` (a camera image's metadata), ``prompt`` (an operator prompt posted or answered) and
``run`` (paused, resumed, idle). :meth:`RunState.apply` returns the update items a page
receives; :meth:`RunState.snapshot` is the whole state for a page that (re)connects.
"""

from __future__ import annotations

from typing import Any

from skiros.monitor.timeline import Timeline
from skiros.monitor.tree_state import TreeState
from skiros.monitor.world_view import WorldView


class RunState:
    """The state of one monitored run (live or replayed).

    ``world_from_trace``: apply the world-model changes the trace's skill events carry (a
    replay); a live run takes them from the world model's own change stream instead."""

    def __init__(self, *, world_from_trace: bool) -> None:
        self.world_from_trace = world_from_trace
        self.header: dict[str, Any] = {}
        self.run: dict[str, Any] = {"status": "idle", "sim_time": 0.0, "ticks": 0, "paused": False, "message": ""}
        self.tree = TreeState()
        self.world: WorldView | None = None
        self.timeline = Timeline()
        self.images: dict[str, dict[str, Any]] = {}
        self.prompts: dict[int, dict[str, Any]] = {}
        self.hypotheses_dirty = False

    def copy(self) -> RunState:
        other = RunState(world_from_trace=self.world_from_trace)
        other.header, other.run = dict(self.header), dict(self.run)
        other.tree, other.timeline = self.tree.copy(), self.timeline.copy()
        other.world = self.world.copy() if self.world is not None else None
        other.images, other.prompts = dict(self.images), dict(self.prompts)
        return other

    def snapshot(self) -> dict[str, Any]:
        world = self.world
        return {
            "header": self.header,
            "run": self.run,
            "tree": self.tree.snapshot(),
            "world": {
                "elements": world.summaries() if world else [],
                "hypotheses": world.hypotheses() if world else [],
                "revision": world.revision if world else 0,
            },
            "timeline": self.timeline.snapshot(),
            "images": list(self.images.values()),
            "prompts": list(self.prompts.values()),
        }

    # -- events -------------------------------------------------------------------------
    def apply(self, event: dict[str, Any]) -> list[dict[str, Any]]:
        kind = event.get("event")
        items: list[dict[str, Any]] = []
        if kind == "world":
            self.world = event["view"]
            return [{"type": "world_reset", "elements": self.world.summaries(), "hypotheses": self.world.hypotheses()}]
        if kind == "wm_commit":
            return self._world_change(event.get("added") or [], event.get("removed") or [])
        if kind == "image":
            meta = {k: v for k, v in event.items() if k != "event"}
            self.images[f"{meta['camera']}/{meta['channel']}"] = meta
            return [{"type": "image", **meta}]
        if kind == "prompt":
            prompt = {k: v for k, v in event.items() if k != "event"}
            if prompt.get("answer") is None:
                self.prompts[int(prompt["id"])] = prompt
            else:
                self.prompts.pop(int(prompt["id"]), None)
            return [{"type": "prompt", "prompt": prompt}]
        if kind == "run":
            self.run.update({k: v for k, v in event.items() if k != "event"})
            return [{"type": "run", "run": self.run}]
        items.extend(self.tree.apply(event))
        items.extend(self.timeline.apply(event))
        if kind == "task_start":
            self.header = {k: v for k, v in event.items() if k not in ("event",)}
            self.run.update({"status": "running", "task": event.get("task"), "message": "", "sim_time": 0.0})
            items.append({"type": "header", "header": self.header})
            items.append({"type": "run", "run": self.run})
        elif kind == "task_end":
            failure = event.get("failure") or {}
            self.run.update(
                {
                    "status": event.get("status"),
                    "ticks": event.get("ticks"),
                    "sim_time": event.get("sim_time"),
                    "message": failure.get("message", "") if failure else "",
                    "counts": (event.get("summary") or {}).get("skills", {}),
                }
            )
            items.append({"type": "run", "run": self.run})
        elif kind == "status":
            self.run.update({"sim_time": event.get("sim_time"), "ticks": event.get("tick")})
            items.append({"type": "progress", "sim_time": event.get("sim_time"), "ticks": event.get("tick")})
        if self.world_from_trace and kind in ("skill_end", "wm_change"):
            changes = event.get("changes") or {}
            items.extend(self._world_change(changes.get("added") or [], changes.get("removed") or []))
        return items

    def _world_change(self, added: list[Any], removed: list[Any]) -> list[dict[str, Any]]:
        world = self.world
        if world is None or not (added or removed):
            return []
        touched = world.apply(added, removed)
        changed = [s for s in (world.summary(e) for e in sorted(touched)) if s is not None]
        gone = [e for e in sorted(touched) if not world.exists(e)]
        items: list[dict[str, Any]] = [{"type": "world", "changed": changed, "removed": gone}]
        if any(
            p.startswith("skiros:") and ("ypothesis" in p or p in _HYPOTHESIS_PREDICATES)
            for _, p, _ in (tuple(t) for t in [*added, *removed])
        ):
            items.append({"type": "hypotheses", "hypotheses": world.hypotheses()})
        return items


_HYPOTHESIS_PREDICATES = {
    "skiros:underHypothesis",
    "skiros:associatedMeasurement",
    "skiros:associatedObject",
    "skiros:alternativeOf",
    "skiros:confidence",
}
