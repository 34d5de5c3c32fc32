"""The call log: every call with its caller, saved as JSON lines and read back the same; a broken
line is an error naming the file and the line."""

from __future__ import annotations

import pytest

from skiros.world.errors import ParseError
from skiros.world.interfaces import CallLog


def test_a_log_round_trips_through_its_file(tmp_path) -> None:
    log = CallLog()
    log.record(
        "navigation", "generic", "set_pose", "tell", args={"node": "x", "pose": {"position": [1, 2, 3]}}, elements=["x"]
    )
    log.record("planner", "physical", "collision_world", "ask", facts={"searched_nodes": 12})
    path = tmp_path / "calls.jsonl"
    log.save(path)
    again = CallLog.load(path)
    assert list(again) == list(log)
    assert [c.seq for c in again] == [1, 2]


def test_a_broken_line_names_where(tmp_path) -> None:
    path = tmp_path / "calls.jsonl"
    path.write_text('{"seq": 1, "caller": "a", "interface": "generic", "operation": "pose", "kind": "ask"}\n{oops\n')
    with pytest.raises(ParseError, match="not JSON") as caught:
        CallLog.load(path)
    assert caught.value.line == 2
    path.write_text('{"seq": 1, "caller": "a", "interface": "generic", "operation": "pose", "kind": "maybe"}\n')
    with pytest.raises(ParseError, match="kind must be tell or ask"):
        CallLog.load(path)
