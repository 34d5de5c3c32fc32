"""Rendering runs in the terminal: the one skill-event line (live and timeline), answered checks,
handled failures, a goal's plans and re-plans, the counts, and ``skiros trace show``'s timeline."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import pytest
from rich.console import Console
from rich.text import Text

from skiros.cli.trace_view import counts_text, failed_text, plan_lines, render_trace, skill_line
from skiros.task import TaskManager, read_trace

TASKS = Path(__file__).resolve().parents[2] / "tasks"


def render(events: list[dict], **options: Any) -> str:
    out = io.StringIO()
    Console(file=out, width=300, color_system=None).print(render_trace(events, **options))
    return out.getvalue()


def styles(line: Text, needle: str) -> set[str]:
    """The styles of the spans of ``line`` that cover the first character of ``needle``."""
    at = line.plain.index(needle)
    return {str(span.style) for span in line.spans if span.start <= at < span.end}


END = {"event": "skill_end", "id": 4, "depth": 1, "sim_duration": 2.25, "started": True, "params": {}}


# -- one line per skill event ---------------------------------------------------------------------
def test_a_success_live_and_on_a_timeline() -> None:
    event = {**END, "skill": "ks:PickPart", "node": "pick", "status": "success", "message": "grasped :a"}
    live, timeline = skill_line(event), skill_line(event, started_at=3.5)
    assert live.plain == "    ✓ ks:PickPart (pick)  grasped :a  2.250 s"
    assert timeline.plain == "     3.500s    2.250s    ✓ ks:PickPart (pick)  grasped :a"
    assert "green" in styles(live, "✓")


def test_an_answered_check_is_dimmed_and_says_no() -> None:
    event = {
        **END,
        "skill": "ks:PalletEmpty",
        "node": "ks:PalletEmpty",
        "status": "failure",
        "failure": "precondition",
        "message": ":pallet ks:candidateCount is 4, expected = 0",
        "handled_by": {"kind": "selector", "node": "outcome"},
        "answered": True,
    }
    line = skill_line(event)
    assert line.plain == "    ○ ks:PalletEmpty — no: :pallet ks:candidateCount is 4, expected = 0  2.250 s"
    assert all("red" not in str(span.style) for span in line.spans)
    assert "dim" in styles(line, "○") and "dim" in styles(line, "no:")


def test_a_real_failure_stays_red_and_says_who_handled_it() -> None:
    event = {
        **END,
        "skill": "ks:LocalizePart",
        "node": "localize and verify",
        "status": "failure",
        "failure": "execution",
        "message": "wrong part",
        "handled_by": {"kind": "selector", "node": "outcome"},
        "answered": False,
    }
    line = skill_line(event)
    assert line.plain == (
        "    ✗ ks:LocalizePart (localize and verify) [execution]  wrong part"
        "  (handled by the selector 'outcome')  2.250 s"
    )
    assert "red" in styles(line, "✗") and "red" in styles(line, "wrong part")


def test_counts_keep_answered_checks_apart_from_failures() -> None:
    assert counts_text({"succeeded": 3, "answered": 0, "failed": 0}) == "3 skill runs succeeded"
    assert counts_text({"succeeded": 39, "answered": 15, "failed": 1, "preempted": 2}) == (
        "39 skill runs succeeded, 15 checks answered no, 1 failed, 2 preempted"
    )
    assert counts_text({"succeeded": 8, "answered": 1}) == "8 skill runs succeeded, 1 check answered no"


# -- a goal's plans ---------------------------------------------------------------------------------
PLAN = {
    "goal": "some $alt: kit:Alternator: :compartment_a skiros:contain $alt",
    "attempt": 1,
    "steps": ["fetchpart(robot, alternator_1a)", "placepart(alternator_1a, compartment_a)"],
    "planner": "fast-downward",
    "seconds": 0.012,
    "replanned_after": None,
}


def test_the_first_plan_and_a_re_plan_with_the_failure_it_answers() -> None:
    first = [line.plain for line in plan_lines(PLAN)]
    assert first == [
        "  plan 1 to reach some $alt: kit:Alternator: :compartment_a skiros:contain $alt"
        " — 2 steps (fast-downward, 12 ms):",
        "    1. fetchpart(robot, alternator_1a)",
        "    2. placepart(alternator_1a, compartment_a)",
    ]
    failure = {
        "skill": "ks:FetchPart",
        "kind": "postcondition",
        "message": "post-condition failed: expected :gripper skiros:contain :alternator_1a",
    }
    again = [line.plain for line in plan_lines({**PLAN, "attempt": 2, "replanned_after": failure, "steps": ["x"]})]
    assert again == [
        "  re-plan 2 after ks:FetchPart failed its post-condition: expected :gripper skiros:contain :alternator_1a"
        " — 1 step (fast-downward, 12 ms):",
        "    1. x",
    ]


@pytest.mark.parametrize(
    ("failure", "text"),
    [
        (
            {"skill": "common:WmPick", "kind": "precondition", "message": "no part"},
            "common:WmPick failed its pre-condition: no part",
        ),
        (
            {"skill": "ks:Move", "kind": "hold", "message": "hold-condition failed: lost it"},
            "ks:Move failed a hold-condition: lost it",
        ),
        ({"skill": "ks:Move", "kind": "execution", "message": "blocked"}, "ks:Move failed: blocked"),
        (
            {"skill": "ks:Move", "kind": "timeout", "message": "timed out after 2 s"},
            "ks:Move timed out: timed out after 2 s",
        ),
        (
            {
                "skill": "task t",
                "kind": "postcondition",
                "message": "the plan ran to its end but the goal does not hold",
            },
            "the plan ran to its end but the goal does not hold",
        ),
    ],
)
def test_what_a_re_plan_answers(failure: dict, text: str) -> None:
    assert failed_text(failure) == text


# -- skiros trace show --------------------------------------------------------------------------------
def test_rendering_a_run(pick_place_trace: list[dict]) -> None:
    text = render(pick_place_trace)
    assert "task 'pick and place one part'" in text and "seed 3" in text
    lines = text.splitlines()
    pick = next(i for i, line in enumerate(lines) if "✓ common:WmPick" in line)
    wait = next(i for i, line in enumerate(lines) if "✓ common:Wait" in line)
    assert pick < wait and "0.500s" in lines[wait]
    assert "wm :alternator_1: :pallet → :gripper" in text
    assert "gripper=:gripper" in text
    assert "✓ task success" in text and "26 ticks" in text and "3 skill runs succeeded" in text
    assert "location=:pallet" in text and "location=:pallet" not in render(pick_place_trace, params=False)


def test_rendering_a_failure_and_a_cut_trace(tmp_path: Path) -> None:
    path = tmp_path / "task.yaml"
    path.write_text((TASKS / "wm_pick_place.yaml").read_text().replace("location: $pallet", "location: $kit"))
    tm, task = TaskManager.from_task_file(path, trace=tmp_path / "t.jsonl")
    assert not tm.run(task).ok
    events = read_trace(tmp_path / "t.jsonl")
    shown = render(events)
    assert "✗ common:WmPick [precondition]  did not start" in shown
    assert "condition: the part is in the location (common:WmPick_object_at_location)" in shown
    assert "elements: :compartment_a" in shown
    assert "✗ task failure" in shown
    # a run killed half-way: no task_end, a skill that never ended
    cut = [e for e in json.loads(json.dumps(events)) if e["event"] in ("task_start",)]
    cut.append({"event": "skill_start", "id": 9, "depth": 0, "skill": "common:Wait", "sim_time": 0.0, "params": {}})
    shown = render(cut)
    assert "never ended" in shown and "no task_end" in shown


def test_a_trace_of_a_re_plan_shows_its_plan(pick_place_trace: list[dict]) -> None:
    events = json.loads(json.dumps(pick_place_trace))
    failure = {"skill": "common:WmPick", "kind": "execution", "message": "the grasp slipped"}
    events[0]["plan"] = {**PLAN, "attempt": 2, "replanned_after": failure}
    lines = render(events).splitlines()
    assert lines[1] == "  re-plan 2 after common:WmPick failed: the grasp slipped — 2 steps (fast-downward, 12 ms):"
    assert lines[2] == "    1. fetchpart(robot, alternator_1a)"


def test_a_goal_run_of_several_attempts_renders_each_with_its_own_skill_runs(tmp_path: Path) -> None:
    from skills.common.wm_pick_place import WmPick, WmPlace
    from tests.task.test_plan_execution import SOME_ALTERNATOR_IN_A, flaky, make_tm

    tm = make_tm([flaky(WmPick, "drop"), WmPlace])  # the first pick drops the part: one re-plan
    handle = tm.achieve(SOME_ALTERNATOR_IN_A, trace=tmp_path / "goal.jsonl")
    assert handle.ok and handle.trace is not None
    lines = render(read_trace(handle.trace)).splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("  plan 1 to reach "))
    replan = next(i for i, line in enumerate(lines) if line.startswith("  re-plan 2 after common:WmPick failed its"))
    picks = [i for i, line in enumerate(lines) if "common:WmPick" in line and ("✓" in line or "✗" in line)]
    assert first < picks[0] < replan < picks[1]  # skill ids restart per attempt: each run is shown once
    assert any(line.startswith("✗ task failure") for line in lines[picks[0] : replan])  # attempt 1 ended
    assert lines[-1].startswith("✓ task success")
    dropped = tm.wm.ns.compact(handle.attempts[0].plan.steps[0].params["object"])
    assert f"object={dropped}" in "\n".join(lines[first:replan])


def test_a_plan_that_could_not_be_made_or_was_not_needed() -> None:
    unsolved = plan_lines({**PLAN, "steps": [], "status": "unsolvable", "message": "fast-downward proved no plan"})
    assert [t.plain for t in unsolved] == [
        "  plan 1 to reach some $alt: kit:Alternator: :compartment_a skiros:contain $alt — no plan (unsolvable: "
        "fast-downward proved no plan)"
    ]
    holds = plan_lines({**PLAN, "steps": [], "status": "holds"})
    assert holds[0].plain.endswith("— the goal already holds: nothing to do")
