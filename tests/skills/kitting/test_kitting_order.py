"""A kitting order as a goal over two pallets: the plan, and running it in the simulation with
injected failures (a wrong part at the first candidate, a grasp that slips once)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from devices.sim.faults import inject
from devices.sim.pallet_load import part_inside
from skiros.task.planning.executor import GoalStatus
from skiros.task.planning.planner import PlanStatus
from skiros.task.task_manager import TaskManager
from tests.conftest import REPO

TASK = REPO / "tasks" / "kitting_order.yaml"
SCENE = REPO / "ontology" / "scenes" / "kitting_two_pallets.ttl"
KS = "http://skiros.dev/ontology/skills/kitting.owl#"
#: a seed whose pallet 1 has the wrong part (a compressor) nearest its centre: candidate 0
WRONG_FIRST_SEED = 3


def _task_file(tmp_path: Path, *, simulation: bool = True, load: list | None = None, **changes: Any) -> Path:
    task = yaml.safe_load(TASK.read_text())
    task["scene"] = str(SCENE)
    if not simulation:
        task.pop("simulation")
    else:
        task["simulation"].pop("faults", None)  # the tests inject their own
        if load is not None:
            task["simulation"]["pallet_load"] = load
    task.update(changes)
    path = tmp_path / "kitting_order.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    return path


def _steps(result: Any, wm: Any) -> list[tuple[str, dict[str, str]]]:
    return [(wm.ns.compact(s.skill.iri), {k: wm.ns.compact(v) for k, v in s.params.items()}) for s in result.steps]


# -- planning only (no simulation) --------------------------------------------------------------
def test_the_order_plans_fetch_place_drive_fetch_place_over_the_announced_parts(tmp_path: Path) -> None:
    tm, task = TaskManager.from_task_file(_task_file(tmp_path, simulation=False))
    try:
        _, result = tm.plan(task)
        assert result.status is PlanStatus.SOLVED and result.validated
        steps = _steps(result, tm.wm)
        skills = [s for s, _ in steps]
        assert sorted(skills) == ["ks:DriveTo", "ks:FetchPart", "ks:FetchPart", "ks:PlacePart", "ks:PlacePart"]
        fetches = [p for s, p in steps if s == "ks:FetchPart"]
        # the alternator from pallet 1 where the robot is, the compressor from pallet 2 after the drive
        assert [(f["pallet"], f["location"], f["workspace_camera"]) for f in fetches] == [
            (":pallet_1", ":nav_pallet_1", ":camera_left"),
            (":pallet_2", ":nav_pallet_2", ":camera_left"),
        ]
        assert tm.wm.is_a(fetches[0]["part"], "kit:Alternator") and tm.wm.is_a(fetches[1]["part"], "kit:Compressor")
        drive = skills.index("ks:DriveTo")
        assert skills.index("ks:FetchPart") < drive < len(skills) - 1 - skills[::-1].index("ks:FetchPart")
        assert steps[drive][1]["start"] == ":nav_pallet_1" and steps[drive][1]["location"] == ":nav_pallet_2"
        places = {p["part"]: p["compartment"] for s, p in steps if s == "ks:PlacePart"}
        assert places == {fetches[0]["part"]: ":compartment_a", fetches[1]["part"]: ":compartment_b"}
    finally:
        tm.close()


def test_rejected_parts_are_avoided_and_none_left_is_unreachable(tmp_path: Path) -> None:
    tm, task = TaskManager.from_task_file(_task_file(tmp_path, simulation=False))
    try:
        wm = tm.wm
        with wm.transaction() as tx:
            tx.set_property(":alternator_1a", KS + "rejected", True)
        _, result = tm.plan(task)
        assert result.status is PlanStatus.SOLVED
        assert ":alternator_1b" in [p["part"] for s, p in _steps(result, wm) if s == "ks:FetchPart"]
        with wm.transaction() as tx:
            tx.set_property(":alternator_1b", KS + "rejected", True)
        _, result = tm.plan(task)
        assert result.status is PlanStatus.UNSOLVABLE and not result.steps
    finally:
        tm.close()


# -- in the simulation --------------------------------------------------------------------------
def _run(tmp_path: Path, seed: int, *, slip: bool, load: list | None = None) -> tuple[TaskManager, Any, list[dict]]:
    path = _task_file(tmp_path, load=load)
    tm, task = TaskManager.from_task_file(path, seed=seed, trace=tmp_path / "trace.jsonl")
    slipper = inject(tm.simulation, ["slip_once"])[0] if slip else None
    report = tm.run(task)
    traces = [tmp_path / "trace.jsonl", *(tmp_path / f"trace-{n}.jsonl" for n in range(2, 12))]  # attempt order
    events = [json.loads(line) for f in traces if f.exists() for line in f.read_text().splitlines()]
    if slipper is not None:
        assert slipper.fired
    return tm, report, events


def _assert_kitted(tm: TaskManager, report: Any, events: list[dict]) -> Any:
    ends = [e for e in events if e["event"] == "skill_end"]
    assert report.ok, [(e["skill"], e["message"]) for e in ends if e["status"] != "success"][-6:]
    handle = report.goal
    assert handle.status is GoalStatus.REACHED
    wm, sim = tm.wm, tm.simulation
    a = [p for p in wm.children_of(":compartment_a") if wm.is_a(p, "skiros:Part")]
    b = [p for p in wm.children_of(":compartment_b") if wm.is_a(p, "skiros:Part")]
    assert len(a) == 1 and wm.is_a(a[0], "kit:Alternator") and wm.property(a[0], KS + "unlocalized") is False
    assert len(b) == 1 and wm.is_a(b[0], "kit:Compressor")
    # the real parts lie in the compartments: a right alternator in A, a compressor from pallet 2 in B
    right = [p for p in sim.pallet_parts if p.right and not p.removed]
    assert any(p.part_class.endswith("#Alternator") and part_inside(sim.world, p, ":compartment_a") for p in right)
    assert any(p.part_class.endswith("#Compressor") and part_inside(sim.world, p, ":compartment_b") for p in right)
    assert wm.holds(":robot", "skiros:at", ":nav_pallet_2") and not wm.holds(":robot", "skiros:at", ":nav_pallet_1")
    return handle


def test_the_order_is_kitted_after_a_wrong_part_at_the_first_candidate(tmp_path: Path) -> None:
    tm, report, events = _run(tmp_path, WRONG_FIRST_SEED, slip=False)
    try:
        handle = _assert_kitted(tm, report, events)
        wm, sim = tm.wm, tm.simulation
        # the first fetch found the wrong part: reported, taken away, the announced part rejected
        assert handle.result.replans == 1
        first = handle.attempts[0].failure
        assert first.skill == "ks:FetchPart" and first.kind.value == "postcondition"
        assert any(
            e["event"] == "skill_end" and e["skill"] == "ks:LocalizePart" and "wrong part" in e["message"]
            for e in events
        )
        assert [(kind, p.right) for kind, p in sim.operator.removed] == [("wrong_part", False)]
        assert wm.property(":alternator_1a", KS + "rejected") is True
        assert handle.attempts[1].plan.steps[0].params["part"] == wm.iri(":alternator_1b")
    finally:
        tm.close()


@pytest.mark.slow
def test_the_order_is_kitted_after_a_wrong_part_and_a_slipped_grasp(tmp_path: Path) -> None:
    tm, report, events = _run(tmp_path, WRONG_FIRST_SEED, slip=True)
    try:
        handle = _assert_kitted(tm, report, events)
        assert handle.result.replans == 2
        messages = [(e["skill"], e["message"]) for e in events if e["event"] == "skill_end"]
        assert any(s == "ks:PickPart" and "slipped" in m for s, m in messages)
        assert any(s == "ks:RecordLostPart" and "lost :alternator_1b" in m for s, m in messages)
        # the lost part was localized again where it fell, and picked
        localized = [m for s, m in messages if s == "ks:LocalizePart" and m.startswith(":alternator_1b")]
        assert len(localized) == 2
    finally:
        tm.close()


@pytest.mark.slow
def test_the_order_is_kitted_after_a_slipped_grasp_without_wrong_parts(tmp_path: Path) -> None:
    load = [
        {"pallet": ":pallet_1", "template": "kit:alternator_model", "count": 2},
        {"pallet": ":pallet_2", "template": "kit:compressor_model", "count": 2},
    ]
    tm, report, events = _run(tmp_path, WRONG_FIRST_SEED, slip=True, load=load)
    try:
        handle = _assert_kitted(tm, report, events)
        assert handle.result.replans == 1 and not tm.simulation.operator.removed
    finally:
        tm.close()


TWO_ALTERNATORS = [
    {
        "some": {"a1": "kit:Alternator"},
        "all": [{"relation": "skiros:contain", "subject": ":compartment_a", "object": "$a1"}],
    },
    {
        "some": {"a2": "kit:Alternator"},
        "all": [{"relation": "skiros:contain", "subject": ":compartment_b", "object": "$a2"}],
    },
]


def test_an_announced_part_that_is_not_there_is_marked_missing_and_the_goal_reported_unreachable(
    tmp_path: Path,
) -> None:
    # two alternators announced on pallet 1, one really there: the second fetch finds the pallet empty
    path = _task_file(
        tmp_path, load=[{"pallet": ":pallet_1", "template": "kit:alternator_model", "count": 1}], goal=TWO_ALTERNATORS
    )
    tm, task = TaskManager.from_task_file(path, seed=WRONG_FIRST_SEED, trace=tmp_path / "trace.jsonl")
    try:
        report = tm.run(task)
        handle = report.goal
        # not "gave up" after every re-plan: the planner stops counting on the missing part
        assert handle.status is GoalStatus.UNREACHABLE, handle.result.message
        assert handle.result.replans == 1
        wm = tm.wm
        kitted = [
            p for c in (":compartment_a", ":compartment_b") for p in wm.children_of(c) if wm.is_a(p, "skiros:Part")
        ]
        missing = [p for p in (":alternator_1a", ":alternator_1b") if wm.property(p, KS + "missing") is True]
        assert len(kitted) == 1 and len(missing) == 1 and wm.iri(missing[0]) not in kitted
        assert wm.parent_of(missing[0]) == wm.iri(":pallet_1")  # still where the logistics system said
        events = [
            json.loads(line) for f in sorted(tmp_path.glob("trace*.jsonl")) for line in f.read_text().splitlines()
        ]
        assert any(
            e["event"] == "skill_end" and e["skill"] == "ks:RecordLostPart" and "marked missing" in e["message"]
            for e in events
        )
    finally:
        tm.close()
