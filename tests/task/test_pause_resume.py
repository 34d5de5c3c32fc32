"""Pausing and resuming a task run (issue 16 item 3, at the task level): a pause keeps every condition
check — the run after it checks and ends exactly as one never paused, and a condition the world
broke while it was paused fails the skill it guards, typed."""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from skiros.skill import FailureKind, Status
from skiros.task import TaskManager
from skiros.task.run_control import RunControl
from tests.task.conftest import TASKS


def _events(tm: TaskManager, task: Any, on_tick: Callable[[Any], None] | None = None) -> tuple[Any, list[tuple]]:
    events: list[tuple] = []

    def record(e: dict[str, Any]) -> None:
        if e["event"] in ("skill_start", "skill_end"):
            events.append(
                (e["event"], e["skill"], e.get("status"), e.get("failure"), e.get("message"), e.get("started"))
            )

    report = tm.run(task, on_tick=on_tick, on_event=record)
    return report, events


def _pause_during_the_wait(tm: TaskManager, while_paused: Callable[[], None]) -> tuple[Callable[[Any], None], list]:
    """An ``on_tick`` that pauses the run once, while ``common:Wait`` runs; a helper thread calls
    ``while_paused`` once the tick loop waits, then resumes."""
    control = tm.control = RunControl()
    done: list[float] = []

    def resume_later() -> None:
        while_paused()
        done.append(tm.simulation.clock.now() if tm.simulation is not None else 0.0)
        control.resume()

    def on_tick(progress: Any) -> None:
        if not done and not control.paused and any(s.skill == "common:Wait" for s in progress.running()):
            control.pause()
            threading.Thread(target=resume_later, daemon=True).start()

    return on_tick, done


def test_a_paused_and_resumed_run_checks_and_ends_exactly_as_one_never_paused(tmp_path: Path) -> None:
    tm, task = TaskManager.from_task_file(TASKS / "wm_pick_place.yaml", trace=False)
    plain, plain_events = _events(tm, task)
    tm2, task2 = TaskManager.from_task_file(TASKS / "wm_pick_place.yaml", trace=False)
    on_tick, done = _pause_during_the_wait(tm2, lambda: threading.Event().wait(0.2))
    paused, paused_events = _events(tm2, task2, on_tick)
    assert done, "the run was never paused"
    assert plain.ok and paused.ok
    assert paused_events == plain_events  # every start, check and end, in the same order
    assert paused.ticks == plain.ticks and paused.sim_seconds == plain.sim_seconds  # the clock stood still


def test_a_precondition_the_world_broke_during_a_pause_fails_the_next_skill(tmp_path: Path) -> None:
    tm, task = TaskManager.from_task_file(TASKS / "wm_pick_place.yaml", trace=False)

    def take_the_part_out_of_the_gripper() -> None:
        wm = tm.wm
        (part,) = [c for c in wm.children_of(":gripper") if wm.is_a(c, "skiros:Part")]
        with wm.transaction() as tx:
            tx.reparent(part, ":pallet")

    on_tick, done = _pause_during_the_wait(tm, take_the_part_out_of_the_gripper)
    report, events = _events(tm, task, on_tick)
    assert done and report.status is Status.FAILURE
    failure = report.failure
    assert failure is not None and failure.kind is FailureKind.PRECONDITION and failure.skill == "common:WmPlace"
    assert [e[1] for e in events if e[0] == "skill_start"] == ["common:WmPick", "common:Wait"]
    assert events[-1][:4] == ("skill_end", "common:WmPlace", "failure", "precondition") and events[-1][5] is False
