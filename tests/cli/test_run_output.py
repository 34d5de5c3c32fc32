"""Honest run output: checks that a selector, ``repeat_until`` or ``no_fail`` used to choose a
branch print dimmed as answered (``○ … — no: …``) and are counted apart; a real failure stays
red; a goal task prints its plan before it runs it and each re-plan with the failure it answers."""

from __future__ import annotations

from pathlib import Path

import pytest

from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.cli.task_commands import run_task
from skiros.task import Task, TaskManager
from skiros.task.planning.goal import parse_goal
from tests.cli.output import RunOutput, capture_run_output
from tests.task.test_plan_execution import SOME_ALTERNATOR_IN_A, flaky, make_tm

TASKS = Path(__file__).resolve().parents[2] / "tasks"

#: a selector whose first branch really fails (a wait stopped by its timeout) and whose second
#: branch is a check answered no (nothing to pick in compartment C); the third branch succeeds
SELECTOR_TASK = """\
scene: kitting_lab.ttl
robot: ":robot"
params: {gripper: ":gripper"}
tree:
  label: outcome
  selector:
    memory: true
    children:
      - timeout: {seconds: 0.1, child: {skill: common:Wait, params: {duration: 1.0}}}
      - skill: common:WmPick
        params: {gripper: $gripper, location: ":compartment_c"}
      - {skill: common:Wait, params: {duration: 0.1}}
"""


def test_a_check_answered_no_is_dimmed_and_a_real_failure_stays_red(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "selector.yaml"
    path.write_text(SELECTOR_TASK)
    output = capture_run_output(monkeypatch)
    tm, task = TaskManager.from_task_file(path, trace=tmp_path / "t.jsonl")
    report = run_task(tm, task)
    assert report.ok, report.failure
    assert report.skills == {"started": 2, "succeeded": 1, "answered": 1, "failed": 1, "preempted": 0}
    (red,) = output.red_failures()
    assert red.startswith("  ✗ common:Wait [timeout]  timed out after 0.1 s  (handled by the selector 'outcome')")
    (answered,) = output.answered()
    assert answered.startswith("  ○ common:WmPick — no: no values for object satisfy the pre-conditions")
    assert "✓ success: 1 skill runs succeeded, 1 check answered no, 1 failed;" in output.text


def test_clear_pallet_ends_without_a_red_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    output = capture_run_output(monkeypatch)
    tm, task = TaskManager.from_task_file(TASKS / "clear_pallet.yaml", trace=tmp_path / "t.jsonl")
    assert run_task(tm, task).ok
    assert output.red_failures() == []
    assert [line.split(" — ")[0] for line in output.answered()] == ["  ○ common:WmPick (pick from the pallet)"]
    assert "✓ success: 8 skill runs succeeded, 1 check answered no;" in output.text


def test_a_goal_prints_its_plan_then_each_re_plan_with_the_failure_it_answers(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    tm = make_tm([flaky(WmPick, "drop"), WmPlace])  # the first pick drops the part on the table
    output = capture_run_output(monkeypatch)
    report = run_task(tm, Task("stock", goal=parse_goal(SOME_ALTERNATOR_IN_A)))
    assert report.ok and report.goal is not None and report.goal.result.replans == 1
    lines = output.text.splitlines()
    assert sum(line.startswith("task 'stock'") for line in lines) == 1  # the header once, not per plan
    first = next(i for i, line in enumerate(lines) if line.startswith("  plan 1 to reach "))
    dropped = report.goal.attempts[0].plan.steps[0].params["object"]
    planner = report.goal.attempts[0].plan.planner
    assert f" — 2 steps ({planner}, " in lines[first] and lines[first].endswith(" ms):")
    assert lines[first + 1].startswith("    1. wmpick(gripper, ") and lines[first + 2].startswith("    2. wmplace(")
    replan = next(i for i, line in enumerate(lines) if line.startswith("  re-plan 2 after "))
    assert first < replan
    assert lines[replan].startswith(
        f"  re-plan 2 after common:WmPick failed its post-condition: expected :gripper skiros:contain "
        f"{tm.wm.ns.compact(dropped)}"
    )
    # the first plan's pick ran (and failed) before the re-plan; the second plan's steps follow it
    failed_pick = next(i for i, line in enumerate(lines) if line.startswith("  ✗ common:WmPick"))
    assert first < failed_pick < replan and lines[replan + 1].startswith("    1. wmpick(")
    assert "goal: reached after 1 re-plan(s)" in output.text


def run_shipped(name: str, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> RunOutput:
    """Run a shipped task file as ``skiros run`` does (in ``tmp_path``: the trajectory library,
    the snapshot and the trace go to ./out); it must succeed."""
    monkeypatch.chdir(tmp_path)
    output = capture_run_output(monkeypatch)
    tm, task = TaskManager.from_task_file(TASKS / name)
    try:
        assert run_task(tm, task).ok
    finally:
        tm.close()
    return output


@pytest.mark.slow
def test_the_kitting_lab_run_prints_no_red_line_for_a_branch_check(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """``skiros run tasks/kitting_lab.yaml`` as shipped (three alternators, a wrong part)."""
    output = run_shipped("kitting_lab.yaml", monkeypatch, tmp_path)
    checks = {"ks:KitFull", "ks:HoldingPart", "ks:PalletEmpty", "ks:PalletNotCleared"}
    red = output.red_failures()
    assert not [line for line in red if any(f"✗ {check}" in line for check in checks)], red
    answered = {line.split()[1] for line in output.answered()}
    assert checks <= answered
    # the wrong part is a real failure of the localization, handled by the cycle's selector
    assert all("ks:LocalizePart" in line and "handled by the selector" in line for line in red), red
    assert f"checks answered no, {len(red)} failed;" in output.text


@pytest.mark.slow
def test_the_kitting_order_prints_its_plan_and_re_plans(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """``skiros run tasks/kitting_order.yaml`` as shipped: a wrong part, then a slipped grasp."""
    output = run_shipped("kitting_order.yaml", monkeypatch, tmp_path)
    lines = output.text.splitlines()
    assert sum(line.startswith("task 'kitting order'") for line in lines) == 1
    heads = [line for line in lines if line.startswith(("  plan ", "  re-plan "))]
    assert heads[0].startswith("  plan 1 to reach some $alt: kit:Alternator") and "5 steps" in heads[0]
    assert heads[1].startswith(
        "  re-plan 2 after ks:FetchPart failed its post-condition: expected :gripper skiros:contain :alternator_1a"
    )
    assert heads[2].startswith("  re-plan 3 after ks:FetchPart failed its post-condition")
    assert "goal: reached after 2 re-plan(s)" in output.text
