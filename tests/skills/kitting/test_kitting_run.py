"""System test: a short kitting run in the simulated lab (seed 002's experiment, small), through
the CLI's live output: the checks the cycle branches on print dimmed, not as red failures."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from devices.sim.faults import inject
from devices.sim.pallet_load import on_pallet, part_inside
from skiros.cli.task_commands import run_task
from skiros.task.task_manager import TaskManager
from tests.cli.output import capture_run_output
from tests.skills.kitting.lab_task import write_lab_task

COMPARTMENTS = [":compartment_a", ":compartment_b", ":compartment_c", ":compartment_d"]


def test_a_pallet_of_three_parts_one_wrong_is_cleared_into_the_kit_and_reported(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = write_lab_task(
        tmp_path,
        [
            {"template": "kit:alternator_model", "count": 2},
            {"template": "kit:compressor_model", "count": 1, "right": False},
        ],
    )
    output = capture_run_output(monkeypatch)
    tm, parsed = TaskManager.from_task_file(path, seed=1, trace=tmp_path / "trace.jsonl")
    try:
        report = run_task(tm, parsed)
        events = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text().splitlines()]
        ends = [e for e in events if e["event"] == "skill_end"]
        assert report.ok, [(e["skill"], e["message"]) for e in ends if e["status"] != "success"][-5:]
        sim, wm = tm.simulation, tm.wm
        right = [p for p in sim.pallet_parts if p.right]
        wrong = [p for p in sim.pallet_parts if not p.right]
        # every right part really lies in a compartment, and the world model says which
        for part in right:
            assert any(part_inside(sim.world, part, c) for c in COMPARTMENTS), part.name
        kitted = [p for c in COMPARTMENTS for p in wm.children_of(c) if wm.is_a(p, "skiros:Part")]
        assert len(kitted) == 2 and all(wm.is_a(p, "kit:Alternator") for p in kitted)
        # the wrong part was reported and the operator took it away; the pallet was reported empty
        reports = [
            e["params"]["kind"] for e in ends if e["skill"] == "ks:ReportToOperator" and e["status"] == "success"
        ]
        assert "wrong_part" in reports and reports[-1] == "empty_pallet"
        assert all(p.removed for p in wrong) and not on_pallet(sim.world, sim.pallet_parts, ":pallet")
        assert [kind for kind, _ in sim.operator.removed] == ["wrong_part"]
        assert wm.property(":pallet", "ks:reportedEmpty") is True
        png = (tmp_path / "out" / "kitting_box.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and int.from_bytes(png[16:20], "big") == 640  # the kit camera's image
        # the output: the checks of every cycle answered, dimmed; the wrong part a real (handled) failure
        checks = {"ks:KitFull", "ks:HoldingPart", "ks:PalletEmpty", "ks:PalletNotCleared"}
        assert checks <= {line.split()[1] for line in output.answered()}
        red = output.red_failures()
        assert red and all(line.lstrip().startswith("✗ ks:LocalizePart") for line in red), red
        assert "handled by the selector 'outcome'" in red[0]
        answered = sum(1 for e in ends if e["answered"])
        assert report.skills["answered"] == answered == len(output.answered()) and report.skills["failed"] == len(red)
        assert f"{answered} checks answered no, {len(red)} failed;" in output.text
    finally:
        tm.close()


def _held_while_looking(events: list[dict]) -> list[str]:
    """The detections and localizations that started while the world model had a part in the
    gripper (followed through the trace's world-model changes)."""
    held: set[str] = set()
    looked = []
    for e in events:
        if e["event"] == "skill_start" and e["skill"] in ("ks:DetectParts", "ks:LocalizePart") and held:
            looked.append(f"{e['skill']} holding {sorted(held)}")
        for s, p, o in (e.get("changes") or {}).get("added", []):
            if s == ":gripper" and p == "skiros:contain":
                held.add(o)
        for s, p, o in (e.get("changes") or {}).get("removed", []):
            if s == ":gripper" and p == "skiros:contain":
                held.discard(o)
    return looked


def _clear_two_parts_with(tmp_path: Path, fault: str) -> tuple[TaskManager, list]:
    """Clear a pallet of two alternators with ``fault`` injected; checks the fault fired, the run
    succeeded, both parts really are in compartments and the world model says so. Returns the
    task manager (to close) and the trace's events."""
    path = write_lab_task(tmp_path, [{"template": "kit:alternator_model", "count": 2}], max_cycles=8, snapshot=False)
    tm, parsed = TaskManager.from_task_file(path, seed=4, trace=tmp_path / "trace.jsonl")
    try:
        injected = inject(tm.simulation, [fault])[0]
        report = tm.run(parsed)
        events = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text().splitlines()]
        ends = [e for e in events if e["event"] == "skill_end"]
        assert injected.fired
        assert report.ok, [(e["skill"], e["message"]) for e in ends if e["status"] != "success"][-5:]
        sim, wm = tm.simulation, tm.wm
        assert all(any(part_inside(sim.world, p, c) for c in COMPARTMENTS) for p in sim.pallet_parts)
        kitted = [p for c in COMPARTMENTS for p in wm.children_of(c) if wm.is_a(p, "skiros:Part")]
        assert len(kitted) == 2 and wm.property(":pallet", "ks:reportedEmpty") is True
    except BaseException:
        tm.close()
        raise
    return tm, events


@pytest.mark.parametrize(
    ("fault", "recovery"),
    [
        ("slip_once", "had slipped out of the fingers"),  # the grasp slips during the lift
        ("stop_carry_once", "put :Alternator-1 back on :pallet"),  # the carry to the kit stops halfway
    ],
)
def test_a_part_held_after_a_failed_step_is_put_back_and_kitted_without_looking_at_the_pallet(
    tmp_path: Path, fault: str, recovery: str
) -> None:
    tm, events = _clear_two_parts_with(tmp_path, fault)
    try:
        ends = [e for e in events if e["event"] == "skill_end"]
        # the part the failed step left in the fingers (by the world model) went back on the
        # pallet, once, and was picked afresh; no placement of it was tried from where it was held
        failed = [e for e in ends if e["status"] != "success" and e["skill"] in ("ks:PickPart", "ks:PlacePart")]
        assert len(failed) == 1
        assert [recovery in e["message"] for e in ends if e["skill"] == "ks:PutBackPart"] == [True]
        places = [e["status"] for e in ends if e["skill"] == "ks:PlacePart"]
        assert places.count("success") == 2 and len(places) == 2 + (fault == "stop_carry_once")
        # and nothing looked at the pallet while the gripper held a part (it is in the wrist camera's view)
        assert not _held_while_looking(events)
    finally:
        tm.close()


def test_a_part_caught_in_the_opening_fingers_is_gripped_again_and_let_go_once_more(tmp_path: Path) -> None:
    # before, a blocked opening failed the placement with the part hanging on the fingers, and
    # the way home dragged it along until the arm stopped (the run too: seed 126 of the bench)
    tm, events = _clear_two_parts_with(tmp_path, "jam_release_once")
    try:
        places = [e for e in events if e["event"] == "skill_end" and e["skill"] == "ks:PlacePart"]
        assert [e["status"] for e in places] == ["success", "success"]
        caught = [e["message"] for e in places if "gripped again and opened again" in e["message"]]
        assert len(caught) == 1 and "fingers blocked" in caught[0], [e["message"] for e in places]
    finally:
        tm.close()
