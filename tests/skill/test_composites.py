"""Semantics of every composite, with scripted skills (plans of S/F/R per run; see testskills)."""

from __future__ import annotations

from skiros.skill import (
    FailureKind,
    SkillManager,
    Status,
    no_fail,
    parallel,
    repeat_until,
    retry,
    selector,
    sequence,
    skill,
    timeout,
)
from skiros.skill.behaviour import LeafSkillBehaviour
from tests.skill.testskills import Script


def s(tag: str) -> object:
    return skill("t:Scripted", tag=tag)


# -- sequence -----------------------------------------------------------------------------------
def test_sequence_with_memory_resumes_the_running_child(manager: SkillManager, script: Script) -> None:
    script.plan("b", "RRS")
    run = manager.run(sequence(s("a"), s("b"), s("c"), memory=True))
    assert run.status is Status.SUCCESS and run.ticks == 3
    assert script.runs == {"a": 1, "b": 1, "c": 1}
    assert script.ticks == {"a": 1, "b": 3, "c": 1}  # a is not ticked again while b runs
    assert script.of("b") == ["start", "tick", "tick", "tick", "end:success"]


def test_sequence_without_memory_starts_over_every_tick(manager: SkillManager, script: Script) -> None:
    script.plan("b", "RRS")
    run = manager.run(sequence(s("a"), s("b"), s("c"), memory=False))
    assert run.status is Status.SUCCESS and run.ticks == 3
    assert script.runs["a"] == 3  # a runs again on every tick, before b is ticked
    assert script.runs["b"] == 1 and script.ticks["b"] == 3  # b keeps running
    assert [t for t, e in script.events if e == "tick"] == ["a", "b", "a", "b", "a", "b", "c"]


def test_sequence_without_memory_preempts_later_children_when_an_earlier_one_runs(
    manager: SkillManager, script: Script
) -> None:
    script.plan("a", "S", "R")  # succeeds the first time, runs the second time
    script.plan("b", "R")
    run = manager.start_tree(sequence(s("a"), s("b"), memory=False))
    manager.tick_once()
    manager.tick_once()
    assert script.of("b") == ["start", "tick", "preempt"]
    assert script.of("a")[-1] == "tick" and run.status is Status.RUNNING


def test_sequence_fails_with_its_failing_child(manager: SkillManager, script: Script) -> None:
    script.plan("b", "RF")
    run = manager.run(sequence(s("a"), s("b"), s("c")))
    assert run.status is Status.FAILURE
    assert "c" not in script.runs
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.EXECUTION and failure.message == "b could not"
    assert script.of("b")[-1] == "end:execution"


# -- selector -----------------------------------------------------------------------------------
def test_selector_takes_the_first_child_that_does_not_fail(manager: SkillManager, script: Script) -> None:
    script.plan("a", "F")
    script.plan("b", "RS")
    run = manager.run(selector(s("a"), s("b"), s("c")))
    assert run.status is Status.SUCCESS and run.ticks == 2
    assert script.runs == {"a": 2, "b": 1}  # without memory the failed first choice is tried again
    assert "c" not in script.runs


def test_selector_with_memory_does_not_retry_earlier_children(manager: SkillManager, script: Script) -> None:
    script.plan("a", "F")
    script.plan("b", "RRS")
    run = manager.run(selector(s("a"), s("b"), memory=True))
    assert run.status is Status.SUCCESS
    assert script.runs == {"a": 1, "b": 1}


def test_selector_fails_when_every_child_fails(manager: SkillManager, script: Script) -> None:
    for tag in "abc":
        script.plan(tag, "F")
    run = manager.run(selector(s("a"), s("b"), s("c")))
    assert run.status is Status.FAILURE and run.ticks == 1
    failure = run.failure()
    assert failure is not None and failure.message == "c could not"


def test_selector_switches_back_to_a_higher_priority_child(manager: SkillManager, script: Script) -> None:
    script.plan("a", "F", "R")  # fails, then (second tick) runs: b is preempted
    script.plan("b", "R")
    run = manager.start_tree(selector(s("a"), s("b")))
    manager.tick_once()
    manager.tick_once()
    assert script.of("b") == ["start", "tick", "preempt"]
    assert run.status is Status.RUNNING


# -- parallel -----------------------------------------------------------------------------------
def test_parallel_all_waits_for_every_child(manager: SkillManager, script: Script) -> None:
    script.plan("a", "RRS")
    run = manager.run(parallel(s("a"), s("b"), policy="all"))
    assert run.status is Status.SUCCESS and run.ticks == 3
    assert script.runs == {"a": 1, "b": 1}  # b succeeded at once and is not run again
    assert script.ticks == {"a": 3, "b": 1}


def test_parallel_all_does_not_repeat_a_finished_pick(manager: SkillManager) -> None:
    tree = parallel(skill("common:WmPick", gripper=":gripper", location=":pallet"), skill("common:Wait", duration=0.3))
    run = manager.run(tree)
    assert run.status is Status.SUCCESS
    assert len(manager.wm.children_of(":pallet")) == 3


def test_parallel_one_succeeds_with_the_first_success(manager: SkillManager, script: Script) -> None:
    script.plan("a", "R")
    script.plan("b", "RS")
    run = manager.run(parallel(s("a"), s("b"), policy="one"))
    assert run.status is Status.SUCCESS and run.ticks == 2
    assert script.of("a") == ["start", "tick", "tick", "preempt"]
    assert script.results.get("a") is None  # preempted: on_preempt, not on_end


def test_parallel_fails_when_one_child_fails(manager: SkillManager, script: Script) -> None:
    script.plan("a", "R")
    script.plan("b", "RF")
    run = manager.run(parallel(s("a"), s("b"), policy="all"))
    assert run.status is Status.FAILURE and run.ticks == 2
    assert script.of("a")[-1] == "preempt"
    failure = run.failure()  # the cause, not the sibling preempted because of it
    assert failure is not None and failure.kind is FailureKind.EXECUTION and failure.message == "b could not"
    leaf_a = next(n for n in run.root.iterate() if isinstance(n, LeafSkillBehaviour) and n.params["tag"] == "a")
    assert leaf_a.last_result is not None and leaf_a.last_result.kind is FailureKind.PREEMPTED


# -- decorators ---------------------------------------------------------------------------------
def test_retry_succeeds_after_failures(manager: SkillManager, script: Script) -> None:
    script.plan("a", "F", "F", "S")
    run = manager.run(retry(s("a"), attempts=3))
    assert run.status is Status.SUCCESS
    assert script.runs["a"] == 3
    assert script.of("a").count("end:execution") == 2 and script.of("a")[-1] == "end:success"


def test_retry_gives_up_after_its_attempts(manager: SkillManager, script: Script) -> None:
    script.plan("a", "F")
    run = manager.run(retry(s("a"), attempts=3))
    assert run.status is Status.FAILURE
    assert script.runs["a"] == 3
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.EXECUTION


def test_timeout_stops_the_child(manager: SkillManager, script: Script) -> None:
    script.plan("a", "R")
    run = manager.run(timeout(s("a"), seconds=0.5))  # 10 Hz on a simulated clock
    assert run.status is Status.FAILURE
    assert script.ticks["a"] == 5  # ticked at t = 0, 0.1 ... 0.4; stopped at t = 0.5
    assert script.of("a")[-1] == "preempt"  # on_preempt, not on_end
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.TIMEOUT
    assert failure.message == "timed out after 0.5 s" and failure.skill == "t:Scripted"


def test_timeout_lets_a_quick_child_finish(manager: SkillManager, script: Script) -> None:
    script.plan("a", "RRS")
    run = manager.run(timeout(s("a"), seconds=0.5))
    assert run.status is Status.SUCCESS
    assert script.of("a")[-1] == "end:success"


def test_timeout_of_a_sequence_counts_from_its_start(manager: SkillManager, script: Script) -> None:
    script.plan("a", "RRS")  # 0.2 s, then b runs until the timeout
    script.plan("b", "R")
    run = manager.run(timeout(sequence(s("a"), s("b")), seconds=0.5))
    assert run.status is Status.FAILURE
    assert (script.ticks["a"], script.ticks["b"]) == (3, 3)
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.TIMEOUT


def test_no_fail_turns_failure_into_success(manager: SkillManager, script: Script) -> None:
    script.plan("a", "RF")
    run = manager.run(sequence(no_fail(s("a")), s("b")))
    assert run.status is Status.SUCCESS
    assert script.runs == {"a": 1, "b": 1}
    assert run.failure() is None  # the tree succeeded
    assert script.results["a"][0].kind is FailureKind.EXECUTION  # the skill still reports what happened


def test_repeat_until_success(manager: SkillManager, script: Script) -> None:
    script.plan("a", "F", "RF", "S")
    run = manager.run(repeat_until(s("a"), until="success"))
    assert run.status is Status.SUCCESS
    assert script.runs["a"] == 3


def test_repeat_until_failure(manager: SkillManager, script: Script) -> None:
    script.plan("a", "S", "S", "RF")
    run = manager.run(repeat_until(s("a"), until="failure"))
    assert run.status is Status.SUCCESS
    assert script.runs["a"] == 3


def test_repeat_until_gives_up_after_max_repeats(manager: SkillManager, script: Script) -> None:
    script.plan("a", "F")
    run = manager.run(repeat_until(s("a"), until="success", max_repeats=4))
    assert run.status is Status.FAILURE
    assert script.runs["a"] == 4
    assert run.root.feedback_message == "gave up after 4 repeats"


# -- preempt ------------------------------------------------------------------------------------
def test_preempt_mid_run(manager: SkillManager, script: Script) -> None:
    script.plan("a", "R")
    run = manager.start_tree(sequence(s("x"), s("a"), s("b")))
    for _ in range(3):
        manager.tick_once()
    assert [n.skill_name for n in run.current()] == ["t:Scripted"]
    manager.preempt(run)
    manager.tick_once()
    assert run.status is Status.FAILURE and run.done.is_set() and run.preempted
    assert script.of("a") == ["start", "tick", "tick", "tick", "preempt"]
    assert "b" not in script.runs
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.PREEMPTED and failure.message == "preempted"
    manager.tick_once()  # a finished run is not ticked again
    assert script.ticks["a"] == 3


def test_preempt_reaches_every_running_branch(manager: SkillManager, script: Script) -> None:
    script.plan("a", "R")
    script.plan("b", "R")
    run = manager.start_tree(parallel(s("a"), sequence(s("x"), s("b"))))
    manager.tick_once()
    manager.preempt(run)
    manager.tick_once()
    assert script.of("a")[-1] == "preempt" and script.of("b")[-1] == "preempt"
    assert script.of("x")[-1] == "end:success"
    assert run.status is Status.FAILURE
