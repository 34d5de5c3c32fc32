"""The event hub between a run and its pages: events in from any thread, batched updates out.

The tick loop (and the world model, the primitives, the operator) only :meth:`~MonitorHub.post`
events — an append to a deque, nothing else — so a page never slows a tick. The server's
event loop :meth:`~MonitorHub.flush`\\es every ``interval`` seconds: it applies the events to the
:class:`~skiros.monitor.run_state.RunState`, coalesces the update items (one ``status`` item
with the latest status of every node that changed, one item per world element, per bar…), and
offers the batch to every page. Each page has a bounded queue; a page that falls behind (its
queue full) loses what is queued and gets one fresh snapshot instead (drop and resync).
"""

from __future__ import annotations

import asyncio
import collections
import json
import time
from collections.abc import Callable
from typing import Any

from skiros.monitor.run_state import RunState

#: seconds between two flushes: the page lags at most this (plus its rendering)
DEFAULT_INTERVAL = 0.02
#: batches a page may have queued before it is resynced
DEFAULT_QUEUE = 64

Event = dict[str, Any] | Callable[[], dict[str, Any] | None]


def encode(message: dict[str, Any]) -> str:
    return json.dumps(message, ensure_ascii=False, separators=(",", ":"), default=str)


class PageQueue:
    """The outgoing messages of one page (a bounded queue in the server's event loop)."""

    def __init__(self, size: int = DEFAULT_QUEUE) -> None:
        self.queue: asyncio.Queue[str] = asyncio.Queue(maxsize=size)
        self.resyncs = 0

    def offer(self, text: str, snapshot: Callable[[], str]) -> None:
        try:
            self.queue.put_nowait(text)
        except asyncio.QueueFull:  # too slow: drop what it did not read, start it afresh
            while not self.queue.empty():
                self.queue.get_nowait()
            self.resyncs += 1
            self.queue.put_nowait(snapshot())


def coalesce(items: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Fold update items: the latest status per node, per node result, per bar, per element;
    a ``tree`` or ``world_reset`` item ends a run of foldable items (later ones apply to it)."""
    out: list[dict[str, Any]] = []
    keyed: dict[Any, dict[str, Any]] = {}
    for item in items:
        kind = item["type"]
        if kind in ("tree", "world_reset", "snapshot"):
            keyed = {}
            out.append(item)
            continue
        if kind == "status":
            merged = keyed.get("status")
            if merged is None:
                merged = keyed["status"] = {"type": "status", "nodes": {}}
                out.append(merged)
            merged["nodes"].update(item["nodes"])
            continue
        if kind == "world":
            merged = keyed.get("world")
            if merged is None:
                merged = keyed["world"] = {"type": "world", "changed": {}, "removed": set()}
                out.append(merged)
            for element in item["changed"]:
                merged["changed"][element["id"]] = element
                merged["removed"].discard(element["id"])
            for gone in item["removed"]:
                merged["changed"].pop(gone, None)
                merged["removed"].add(gone)
            continue
        key = {
            "result": lambda i: ("result", i["node"]),
            "bar": lambda i: ("bar", i["bar"]["key"]),
            "progress": lambda i: "progress",
            "hypotheses": lambda i: "hypotheses",
            "image": lambda i: ("image", i["camera"], i["channel"]),
            "run": lambda i: "run",
        }.get(kind)
        if key is None:
            out.append(item)
            continue
        k = key(item)
        if k in keyed:
            keyed[k].clear()
            keyed[k].update(item)
        else:
            keyed[k] = dict(item)
            out.append(keyed[k])
    for item in out:
        if item["type"] == "world":
            item["changed"] = list(item["changed"].values())
            item["removed"] = sorted(item["removed"])
    return out


class MonitorHub:
    """Collects events, keeps the :class:`~skiros.monitor.run_state.RunState`, and feeds every connected page."""

    def __init__(self, state: RunState | None = None, *, interval: float = DEFAULT_INTERVAL) -> None:
        self.state = state or RunState(world_from_trace=False)
        self.interval = interval
        self.pages: set[PageQueue] = set()
        self.seq = 0
        self._inbox: collections.deque[Event] = collections.deque()
        self._snapshot_text: str | None = None
        #: called after each flush with the batch's items (tests, the bench)
        self.on_flush: Callable[[list[dict[str, Any]]], None] | None = None

    # -- from any thread --------------------------------------------------------------
    def post(self, event: Event) -> None:
        """Queue an event (a dict, or a function that makes it in the server's thread).
        ``{"event": "replace", "state": RunState}`` shows another state (a replay's seek, a new
        run): every page gets its snapshot."""
        self._inbox.append(event)

    # -- in the server's event loop ---------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        return {"type": "snapshot", "seq": self.seq, "server_time": time.time(), "state": self.state.snapshot()}

    def snapshot_text(self) -> str:
        if self._snapshot_text is None:
            self._snapshot_text = encode(self.snapshot())
        return self._snapshot_text

    def connect(self, size: int = 64) -> PageQueue:
        page = PageQueue(size)
        self.pages.add(page)
        page.offer(self.snapshot_text(), self.snapshot_text)
        return page

    def disconnect(self, page: PageQueue) -> None:
        self.pages.discard(page)

    def flush(self) -> list[dict[str, Any]]:
        """Apply the queued events and send one batch to every page; returns its items."""
        if not self._inbox:
            return []
        items: list[dict[str, Any]] = []
        replaced = False
        while self._inbox:
            queued = self._inbox.popleft()
            event = queued() if callable(queued) else queued
            if event is None:
                continue
            if event.get("event") == "replace":  # another state: what came before is moot
                self.state, items, replaced = event["state"], [], True
                continue
            if event.get("event") == "status" and self._inbox:  # fold the statuses of many ticks into one
                event = _fold_statuses(event, self._inbox)
            items.extend(self.state.apply(event))
        if replaced:
            self.seq += 1
            self._snapshot_text = None
            text = self.snapshot_text()
            for page in list(self.pages):
                page.offer(text, self.snapshot_text)
            return [{"type": "snapshot"}]
        if not items:
            return []
        items = coalesce(items)
        self.seq += 1
        self._snapshot_text = None
        text = encode({"type": "batch", "seq": self.seq, "server_time": time.time(), "items": items})
        for page in list(self.pages):
            page.offer(text, self.snapshot_text)
        if self.on_flush is not None:
            self.on_flush(items)
        return items

    async def run(self) -> None:
        """Flush forever (the server's background task)."""
        while True:
            await asyncio.sleep(self.interval)
            self.flush()


def _fold_statuses(event: dict[str, Any], inbox: collections.deque[Event]) -> dict[str, Any]:
    """``event`` with the status events queued right after it merged in (the latest per node)."""
    nodes = dict(event["nodes"])
    last = event
    while inbox and isinstance(inbox[0], dict) and inbox[0].get("event") == "status":
        last = inbox.popleft()  # type: ignore[assignment]
        nodes.update(last["nodes"])
    return {**last, "nodes": nodes}
