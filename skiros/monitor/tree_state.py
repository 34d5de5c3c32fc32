"""The tree as the monitor shows it: the structure once, then statuses and per-node results,
kept from trace events (``tree``, ``status``, ``skill_start``, ``skill_end``) so a live run and
a replayed trace build the same state.

Per skill node the state keeps the last run: its grounded parameters, status, message,
failure kind, whether it was a check answered no, who handled a failure, and the outcome of
each pre-, hold- and post-condition (``passed``, ``failed`` or ``unchecked``), inferred from
where the run stopped: a pre-condition failure means the ones before it held, a success
means all held.
"""

from __future__ import annotations

import copy
from typing import Any


def check_outcomes(conditions: dict[str, list[str]], end: dict[str, Any]) -> dict[str, list[str]]:
    """The outcome of each condition of a skill node after a ``skill_end`` event."""
    failed_kind = end.get("failure") if end.get("status") == "failure" else None
    failed_text = (end.get("condition") or {}).get("description")
    reached = {"pre": "passed", "hold": "passed", "post": "passed"}
    if failed_kind == "precondition":
        reached = {"pre": "failed", "hold": "unchecked", "post": "unchecked"}
    elif failed_kind == "hold":
        reached = {"pre": "passed", "hold": "failed", "post": "unchecked"}
    elif failed_kind == "postcondition":
        reached = {"pre": "passed", "hold": "passed", "post": "failed"}
    elif failed_kind is not None:  # execution, preempted, timeout: it ran, the post-conditions were not checked
        reached = {"pre": "passed", "hold": "passed", "post": "unchecked"}
    out: dict[str, list[str]] = {}
    for when, texts in conditions.items():
        outcome = reached.get(when, "unchecked")
        if outcome != "failed":
            out[when] = [outcome] * len(texts)
            continue
        index = texts.index(failed_text) if failed_text in texts else None
        if index is None:  # grounding found no values: which one said no is not known
            out[when] = ["failed"] * len(texts) if len(texts) == 1 else ["unchecked"] * len(texts)
        else:
            out[when] = ["passed"] * index + ["failed"] + ["unchecked"] * (len(texts) - index - 1)
    return out


class TreeState:
    """Nodes, statuses and the last result of every skill node."""

    def __init__(self) -> None:
        self.nodes: list[dict[str, Any]] = []
        self.status: dict[int, str] = {}
        self.results: dict[int, dict[str, Any]] = {}
        self.generation = 0

    def copy(self) -> TreeState:
        other = TreeState()
        other.nodes = self.nodes  # the structure never changes once set: shared
        other.status = dict(self.status)
        other.results = copy.deepcopy(self.results)
        other.generation = self.generation
        return other

    def snapshot(self) -> dict[str, Any]:
        return {
            "generation": self.generation,
            "nodes": self.nodes,
            "status": {str(k): v for k, v in self.status.items()},
            "results": {str(k): v for k, v in self.results.items()},
        }

    def apply(self, event: dict[str, Any]) -> list[dict[str, Any]]:
        """Apply one trace event; the update items for pages (``tree``, ``status``, ``result``)."""
        kind = event.get("event")
        if kind == "tree":
            self.nodes = list(event.get("nodes") or [])
            self.status, self.results = {}, {}
            self.generation += 1
            return [{"type": "tree", "tree": self.snapshot()}]
        if kind == "status":
            changed = {int(k): str(v) for k, v in (event.get("nodes") or {}).items()}
            self.status.update(changed)
            return [{"type": "status", "nodes": {str(k): v for k, v in changed.items()}}]
        node = event.get("tree_node")
        if not isinstance(node, int) or not 0 <= node < len(self.nodes):
            return []
        if kind == "skill_start":
            self.results[node] = {
                "run": event.get("id"),
                "status": "running",
                "params": event.get("params") or {},
                "started_at": event.get("sim_time"),
                "message": "",
            }
        elif kind == "skill_end":
            conditions = self.nodes[node].get("conditions") or {}
            self.results[node] = {
                "run": event.get("id"),
                "status": event.get("status"),
                "answered": bool(event.get("answered")),
                "failure": event.get("failure"),
                "message": event.get("message") or "",
                "params": event.get("params") or {},
                "condition": event.get("condition"),
                "elements": event.get("elements") or [],
                "handled_by": event.get("handled_by"),
                "started": event.get("started", True),
                "started_at": (event.get("sim_time") or 0.0) - (event.get("sim_duration") or 0.0),
                "ended_at": event.get("sim_time"),
                "checks": check_outcomes(conditions, event),
                "changes": event.get("summary") or [],
            }
        else:
            return []
        return [{"type": "result", "node": node, "result": self.results[node]}]
