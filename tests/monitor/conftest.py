"""Fixtures of the monitor's tests: a live run of tasks/wm_pick_place.yaml seen through a hub."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from skiros.monitor.control import load_replay
from skiros.monitor.hub import MonitorHub
from skiros.monitor.images import ImageStore
from skiros.monitor.live_run import LiveRun
from skiros.task import TaskManager

ROOT = Path(__file__).resolve().parents[2]
PICK_PLACE = ROOT / "tasks" / "wm_pick_place.yaml"


@pytest.fixture
def live_pick_place(tmp_path: Path) -> tuple[MonitorHub, Path, Any]:
    """The wm_pick_place task run live into a hub (flushed after every event), and its trace."""
    trace = tmp_path / "run.jsonl"
    tm, task = TaskManager.from_task_file(PICK_PLACE, seed=3, trace=trace)
    hub = MonitorHub()
    live = LiveRun(hub, tm, ImageStore())

    def on_event(event: dict[str, Any]) -> None:
        live.on_event(event)
        hub.flush()

    report = tm.run(task, on_event=on_event)
    hub.flush()
    live.close()
    return hub, trace, report


@pytest.fixture
def replayed(live_pick_place: tuple[MonitorHub, Path, Any]) -> Any:
    return load_replay(live_pick_place[1])
