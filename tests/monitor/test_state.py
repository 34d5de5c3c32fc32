"""The tree, world and timeline state a page shows, and a replay's seeks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from skiros.cli.common import load_world
from skiros.monitor.hub import MonitorHub
from skiros.monitor.replay import TraceReplay
from skiros.monitor.tree_state import check_outcomes
from skiros.monitor.world_view import WorldView
from skiros.task import read_trace
from skiros.world import namespaces as ns


def test_condition_outcomes_follow_where_a_run_stopped() -> None:
    conditions = {"pre": ["a", "b", "c"], "hold": ["h"], "post": ["p"]}
    ok = check_outcomes(conditions, {"status": "success"})
    assert ok == {"pre": ["passed"] * 3, "hold": ["passed"], "post": ["passed"]}
    pre = check_outcomes(
        conditions, {"status": "failure", "failure": "precondition", "condition": {"description": "b"}}
    )
    assert pre == {"pre": ["passed", "failed", "unchecked"], "hold": ["unchecked"], "post": ["unchecked"]}
    post = check_outcomes(
        conditions, {"status": "failure", "failure": "postcondition", "condition": {"description": "p"}}
    )
    assert post == {"pre": ["passed"] * 3, "hold": ["passed"], "post": ["failed"]}
    execution = check_outcomes(conditions, {"status": "failure", "failure": "execution"})
    assert execution["post"] == ["unchecked"] and execution["pre"] == ["passed"] * 3


def test_the_world_view_follows_changes_and_lists_hypotheses() -> None:
    wm = load_world("kitting_lab.ttl")
    view = WorldView.of_world(wm)
    pallet = view.summary(":pallet")
    assert pallet is not None and pallet["type"] == "kit:Pallet" and pallet["parent"] is not None and pallet["size"]
    parts = [e for e in view.summaries() if e["kind"] == "part"]
    assert parts and all(e.get("mesh") for e in parts)  # from their templates
    part = parts[0]["id"]
    touched = view.apply([[":gripper", "skiros:contain", part]], [[parts[0]["parent"], "skiros:contain", part]])
    assert part in touched and view.summary(part)["parent"] == ":gripper"
    # a skill run's lists: a pose set twice is the last one, not both
    x = view.summary(part)["pose"][0]
    view.apply(
        [[part, "skiros:positionX", 1.0], [part, "skiros:positionX", 2.0]],
        [[part, "skiros:positionX", x], [part, "skiros:positionX", 1.0]],
    )
    assert view.statements[part]["skiros:positionX"] == [2.0]
    with wm.transaction() as tx:
        measurement = wm.ns.compact(tx.add_element(ns.MEASUREMENT, label="seen"))
    h = wm.hypotheses.create({measurement: part}, about=[part], confidence=0.7)
    view2 = WorldView.of_world(wm)
    (found,) = view2.hypotheses()
    assert found["id"] == wm.ns.compact(h) and found["confidence"] == 0.7
    assert found["associations"][0][1:] == [measurement, part] and found["about"] == [part]
    detail = view2.detail(part)
    assert any(p == "skiros:associatedObject" for _, p in detail["incoming"])


def test_a_replay_ends_in_the_state_the_live_run_ended_in(
    live_pick_place: tuple[MonitorHub, Path, Any], replayed: TraceReplay
) -> None:
    hub, _, report = live_pick_place
    assert report.ok
    live, replay = hub.state, replayed.state_after(len(replayed.events))
    assert replay.tree.nodes == live.tree.nodes
    assert replay.tree.status == live.tree.status and set(live.tree.status.values()) == {"success"}
    assert replay.tree.results == live.tree.results
    assert {e["id"]: e for e in replay.world.summaries()} == {e["id"]: e for e in live.world.summaries()}
    assert replay.timeline.snapshot()["bars"] == live.timeline.snapshot()["bars"]
    assert replay.run["status"] == live.run["status"] == "success"


def test_seeking_backwards_and_forwards_gives_the_state_of_that_instant(
    tmp_path: Path, live_pick_place: tuple[MonitorHub, Path, Any]
) -> None:
    events = read_trace(live_pick_place[1])
    world = WorldView.of_world(load_world("kitting_lab.ttl"))
    replay = TraceReplay(events, world, keyframe_every=3)
    plain = TraceReplay(events, world, keyframe_every=10_000)  # no keyframe but the first: replays from the start
    for count in (len(events), 2, len(events) - 3, 0, 5):
        a, b = replay.state_after(count), plain.state_after(count)
        assert a.tree.status == b.tree.status and a.tree.results == b.tree.results
        assert a.world.statements == b.world.statements
    mid = replay.state_at(replay.duration / 2)
    assert mid.run["replay"]["t"] <= replay.duration / 2
    picked = next(e for e in events if e["event"] == "skill_end")
    before, after = replay.state_at(picked["sim_time"] - 1e-6), replay.state_at(picked["sim_time"])
    part = picked["params"]["object"]
    assert before.world.summary(part)["parent"] == ":pallet" and after.world.summary(part)["parent"] == ":gripper"
