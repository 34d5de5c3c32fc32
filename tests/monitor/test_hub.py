"""The hub: events in, coalesced batches out, a slow page dropped and resynced."""

from __future__ import annotations

import asyncio
import json

from skiros.monitor.hub import MonitorHub, coalesce


def _tree(n: int) -> dict:
    nodes = [
        {"id": i, "parent": None if i == 0 else 0, "name": f"n{i}", "kind": "skill" if i else "sequence"}
        for i in range(n)
    ]
    return {"event": "tree", "nodes": nodes}


def test_status_items_fold_into_the_latest_status_per_node() -> None:
    items = [
        {"type": "status", "nodes": {"1": "running"}},
        {"type": "status", "nodes": {"1": "success", "2": "running"}},
        {"type": "progress", "sim_time": 0.1, "ticks": 1},
        {"type": "progress", "sim_time": 0.2, "ticks": 2},
    ]
    assert coalesce(items) == [
        {"type": "status", "nodes": {"1": "success", "2": "running"}},
        {"type": "progress", "sim_time": 0.2, "ticks": 2},
    ]


def test_a_new_tree_ends_the_statuses_that_came_before() -> None:
    items = [
        {"type": "status", "nodes": {"1": "running"}},
        {"type": "tree", "tree": {}},
        {"type": "status", "nodes": {"1": "idle"}},
    ]
    assert [i["type"] for i in coalesce(items)] == ["status", "tree", "status"]


def test_world_items_keep_the_last_word_per_element() -> None:
    items = [
        {"type": "world", "changed": [{"id": ":a", "v": 1}], "removed": []},
        {"type": "world", "changed": [], "removed": [":a"]},
        {"type": "world", "changed": [{"id": ":b", "v": 2}], "removed": []},
    ]
    assert coalesce(items) == [{"type": "world", "changed": [{"id": ":b", "v": 2}], "removed": [":a"]}]


def test_a_page_gets_a_snapshot_then_one_batch_per_flush() -> None:
    async def scenario() -> list[dict]:
        hub = MonitorHub()
        page = hub.connect()
        hub.post(_tree(3))
        for status in ("running", "success"):
            hub.post({"event": "status", "nodes": {"1": status}, "tick": 1, "sim_time": 0.1})
        hub.flush()
        return [json.loads(page.queue.get_nowait()) for _ in range(page.queue.qsize())]

    messages = asyncio.run(scenario())
    assert [m["type"] for m in messages] == ["snapshot", "batch"]
    items = messages[1]["items"]
    assert [i["type"] for i in items] == ["tree", "status", "progress"]
    assert items[1]["nodes"] == {"1": "success"}


def test_a_slow_page_is_dropped_and_resynced_with_the_current_state() -> None:
    async def scenario() -> tuple[list[dict], int]:
        hub = MonitorHub()
        page = hub.connect(size=4)
        hub.post(_tree(3))
        hub.flush()
        for tick in range(10):  # the page reads nothing meanwhile
            hub.post(
                {
                    "event": "status",
                    "nodes": {"2": "running" if tick % 2 else "success"},
                    "tick": tick,
                    "sim_time": tick,
                }
            )
            hub.flush()
        return [json.loads(page.queue.get_nowait()) for _ in range(page.queue.qsize())], page.resyncs

    messages, resyncs = asyncio.run(scenario())
    assert resyncs >= 1
    snapshots = [m for m in messages if m["type"] == "snapshot"]
    assert snapshots, "the page starts afresh from a snapshot"
    last = messages[-1]
    status = last["state"]["tree"]["status"] if last["type"] == "snapshot" else last["items"][0]["nodes"]
    assert status["2"] == "running"  # tick 9: the latest status, not a stale one


def test_a_function_posted_is_made_into_its_event_in_the_flush() -> None:
    hub = MonitorHub()
    hub.post(_tree(2))
    hub.post(lambda: {"event": "status", "nodes": {"1": "running"}, "tick": 0, "sim_time": 0.0})
    hub.post(lambda: None)
    hub.flush()
    assert hub.state.tree.status == {1: "running"}
