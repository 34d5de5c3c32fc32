"""How ``skiros bench kitting`` counts a run's trace: grasp attempts, kitted parts, cycles."""

from __future__ import annotations

from typing import Any

from benchmarks.kitting import RunRecord, count_skill_ends


def _end(id_: int, skill: str, status: str, *, parent: int | None = None, started: bool = True, **extra: Any) -> dict:
    return {
        "event": "skill_end",
        "id": id_,
        "parent": parent,
        "skill": skill,
        "status": status,
        "started": started,
        "message": extra.pop("message", ""),
        "sim_duration": extra.pop("sim_duration", 1.0),
        **extra,
    }


def test_a_pick_whose_pre_condition_failed_is_no_grasp_attempt() -> None:
    events = [
        # cycle 1: picked and placed
        _end(2, "ks:PickPart", "success", parent=1, sim_duration=7.0),
        _end(3, "ks:PlacePart", "success", parent=1),
        _end(1, "ks:KittingCycle", "success", sim_duration=30.0),
        # cycle 2: the grasp missed (an attempt that failed)
        _end(5, "ks:PickPart", "failure", parent=4, message="the gripper closed on nothing"),
        _end(4, "ks:KittingCycle", "success"),
        # cycle 3: the gripper still held a part: the pick's pre-condition failed, it never started
        _end(7, "ks:PickPart", "failure", parent=6, started=False, message="the gripper holds no part: false"),
        _end(6, "ks:KittingCycle", "success"),
        _end(9, "ks:ReportToOperator", "success", parent=8, params={"kind": "empty_pallet"}),
        _end(8, "ks:KittingCycle", "success"),
    ]
    rec = RunRecord()
    count_skill_ends(events, rec)
    assert rec.grasp_ok == [True, False]  # two attempts, one succeeded
    assert rec.grasp_s == [7.0]
    assert rec.kitted == 1 and rec.empty_reported
    assert rec.cycle_ok == [True, False] and rec.cycle_s == [30.0]  # cycle 3 tried no grasp
    assert [skill for skill, _ in rec.failures] == ["ks:PickPart", "ks:PickPart"]
