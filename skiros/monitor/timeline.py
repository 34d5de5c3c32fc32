"""The timeline of a run: one bar per skill run over robot time, and marks for plans, re-plans,
operator questions and the task's start and end.

Times are the trace's ``sim_time`` (seconds on the task's clock since its start); the runs of
a goal's re-plans each restart at 0, so each new ``task_start`` continues where the previous
run ended (``offset``). A bar keeps what the page shows when it is clicked: parameters,
result, message and the world-model changes of the run.
"""

from __future__ import annotations

import copy
from typing import Any


class Timeline:
    """Bars and marks, built from trace events."""

    def __init__(self) -> None:
        self.bars: dict[int, dict[str, Any]] = {}
        self.marks: list[dict[str, Any]] = []
        self.offset = 0.0
        self.end = 0.0
        self.attempt = 0

    def copy(self) -> Timeline:
        other = Timeline()
        other.bars = copy.deepcopy(self.bars)
        other.marks = list(self.marks)
        other.offset, other.end, other.attempt = self.offset, self.end, self.attempt
        return other

    def snapshot(self) -> dict[str, Any]:
        return {"bars": list(self.bars.values()), "marks": self.marks, "end": self.end}

    def _key(self, run: Any) -> int:
        return self.attempt * 1_000_000 + int(run)

    def apply(self, event: dict[str, Any]) -> list[dict[str, Any]]:
        kind = event.get("event")
        t = self.offset + float(event.get("sim_time") or 0.0)
        self.end = max(self.end, t)
        if kind == "task_start":
            if self.attempt:
                self.offset = self.end
                t = self.offset
            self.attempt += 1
            plan = event.get("plan") or {}
            text = f"task {event.get('task', '')}"
            mark_kind = "start"
            if plan:
                attempt = int(plan.get("attempt", 1))
                mark_kind = "replan" if attempt > 1 else "plan"
                text = f"{'re-plan' if attempt > 1 else 'plan'} {attempt}: {len(plan.get('steps') or [])} steps"
            return [self._mark({"kind": mark_kind, "t": t, "text": text, "steps": plan.get("steps")})]
        if kind == "task_end":
            return [
                self._mark(
                    {"kind": "end", "t": t, "text": f"task {event.get('status')}", "status": event.get("status")}
                )
            ]
        if kind == "operator":
            answered = event.get("answer")
            text = f"operator {'answered ' + answered if answered else 'asked'}: {event.get('message', '')}"
            return [
                self._mark({"kind": "operator", "t": t, "text": text, "answer": answered, "report": event.get("kind")})
            ]
        if kind == "skill_start":
            key = self._key(event.get("id", 0))
            self.bars[key] = {
                "key": key,
                "skill": event.get("skill"),
                "name": event.get("node"),
                "node": event.get("tree_node"),
                "depth": event.get("depth", 0),
                "start": t,
                "end": None,
                "status": "running",
                "params": event.get("params") or {},
            }
            return [{"type": "bar", "bar": self.bars[key]}]
        if kind == "skill_end":
            key = self._key(event.get("id", 0))
            start = t - float(event.get("sim_duration") or 0.0)
            bar = self.bars.setdefault(
                key,
                {"key": key, "skill": event.get("skill"), "name": event.get("node"), "node": event.get("tree_node"),
                 "depth": event.get("depth", 0), "start": start},
            )  # fmt: skip
            bar.update(
                {
                    "end": t,
                    "status": event.get("status"),
                    "answered": bool(event.get("answered")),
                    "failure": event.get("failure"),
                    "message": event.get("message") or "",
                    "params": event.get("params") or bar.get("params") or {},
                    "changes": event.get("summary") or [],
                    "handled_by": event.get("handled_by"),
                }
            )
            return [{"type": "bar", "bar": bar}]
        if kind == "wm_change":
            return [self._mark({"kind": "world", "t": t, "text": "; ".join(event.get("summary") or [])})]
        return []

    def _mark(self, mark: dict[str, Any]) -> dict[str, Any]:
        self.marks.append(mark)
        return {"type": "mark", "mark": mark}
