"""Halt semantics (issue 16 item 3, the questions BehaviorTree.CPP's issues ask of a halt):
preempting a skill in a blocking tick ends it — ``on_preempt`` exactly once, after its worker
returned, no node left RUNNING —; a timeout between two attempts of a retry records its
TIMEOUT; a pause keeps every condition check; a tree preempted at any tick runs again from
scratch exactly as a fresh one."""

from __future__ import annotations

import threading
import time
from typing import Any

import py_trees
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from py_trees.common import Status as PtStatus

from skiros.skill import (
    FailureKind,
    Outcome,
    SimClock,
    Skill,
    SkillManager,
    SkillResult,
    Status,
    parallel,
    retry,
    selector,
    sequence,
    skill,
    timeout,
)
from skiros.skill.behaviour import LeafSkillBehaviour
from skiros.skill.scope import Scope
from skiros.skill.tree_spec import Node
from skiros.world import WorldModel
from tests.skill.conftest import COMMON_SKILLS
from tests.skill.test_behaviour import ALT1, TABLE, Log
from tests.skill.testskills import Script, T, make_skills


def s(tag: str) -> Node:
    return skill("t:Scripted", tag=tag)


def running_nodes(root: py_trees.behaviour.Behaviour) -> list[str]:
    return [node.name for node in root.iterate() if node.status is PtStatus.RUNNING]


def leaves(root: py_trees.behaviour.Behaviour) -> list[LeafSkillBehaviour]:
    return [node for node in root.iterate() if isinstance(node, LeafSkillBehaviour)]


def fast_manager(world: WorldModel, script: Script, *extra: type[Skill], recorder: Any = None) -> SkillManager:
    manager = SkillManager(world, "arm", clock=SimClock(), rate_hz=100.0, recorder=recorder)
    manager.load([*COMMON_SKILLS, *make_skills(script), *extra])
    return manager


# -- preempting a blocking tick ---------------------------------------------------------------
def test_preempting_a_blocking_tick_waits_for_its_worker_and_ends_it_once(world: WorldModel, script: Script) -> None:
    script.plan("z", "R")  # each tick sleeps 0.1 s in the worker and says running
    manager = fast_manager(world, script)
    run = manager.start_tree(skill("t:Sleepy", tag="z"))
    manager.tick_once()  # starts the worker
    job = leaves(run.root)[0]._job
    assert job is not None and job.thread.is_alive()
    manager.preempt(run)
    manager.tick_once()
    assert not job.thread.is_alive()  # the worker returned before on_preempt ran
    assert script.of("z") == ["start", "tick", "preempt"]  # its tick ended first; on_preempt once, no on_end
    assert run.status is Status.FAILURE
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.PREEMPTED
    assert running_nodes(run.root) == []
    manager.tick_once()  # a stopped tree is not stopped again
    assert script.of("z").count("preempt") == 1


def test_a_blocking_tick_that_watches_for_the_preempt_returns_at_once(world: WorldModel, script: Script) -> None:
    seen: list[str] = []
    started = threading.Event()

    class Watcher(Skill):
        """Blocks in its tick until it is asked to stop (at most 10 s)."""

        description = T + "Scripted"
        blocking = True

        def tick(self) -> Outcome:
            started.set()
            give_up = time.monotonic() + 10.0
            while not self.preempt_requested and time.monotonic() < give_up:
                time.sleep(0.001)
            seen.append(f"tick returned, preempt_requested={self.preempt_requested}")
            return self.failure("stopped")

        def on_preempt(self) -> None:
            seen.append("preempt")

        def on_end(self, result: SkillResult) -> None:
            seen.append("end")

    manager = SkillManager(world, "arm", clock=SimClock())
    manager.load([Watcher])
    run = manager.start_tree(skill("t:Scripted", tag="w"))
    manager.tick_once()
    assert started.wait(5.0)
    manager.preempt(run)
    manager.tick_once()
    assert seen == ["tick returned, preempt_requested=True", "preempt"]
    assert run.status is Status.FAILURE and running_nodes(run.root) == []


def test_a_hold_failure_during_a_blocking_tick_waits_for_it_before_on_end(world: WorldModel, script: Script) -> None:
    script.plan("z", "R")
    manager = fast_manager(world, script)
    run = manager.start_tree(skill("t:SleepyGuarded", tag="z", object=":alternator_1", location=":pallet"))
    manager.tick_once()
    job = leaves(run.root)[0]._job
    assert job is not None
    with world.transaction() as tx:
        tx.reparent(ALT1, TABLE)
    manager.tick_once()
    assert not job.thread.is_alive()
    assert script.of("z") == ["start", "tick", "end:hold"]  # on_end after the tick, not beside it
    assert run.status is Status.FAILURE and running_nodes(run.root) == []


def test_preempting_a_parallel_ends_every_running_skill_once(world: WorldModel, script: Script) -> None:
    script.plan("z", "R")
    script.plan("a", "R")
    log = Log()
    manager = fast_manager(world, script, recorder=log)
    tree = parallel(skill("t:Sleepy", tag="z"), sequence(s("b"), s("a")), retry(s("a"), attempts=3))
    run = manager.start_tree(tree)
    for _ in range(3):
        manager.tick_once()
    manager.preempt(run)
    manager.tick_once()
    assert script.of("z").count("preempt") == 1 and script.of("a").count("preempt") == 2
    assert not any(event.startswith("end") for event in script.of("z") + script.of("a"))
    assert script.of("b") == ["start", "tick", "end:success"]
    starts = [name for event, name in log.names() if event == "start"]
    ends = [name for event, name in log.names() if event == "end"]
    assert sorted(starts) == sorted(ends)  # every run that started ended once
    kinds = [result.kind for event, _, result in log.events if event == "end" and result.status is Status.FAILURE]
    assert kinds == [FailureKind.PREEMPTED] * 3
    assert running_nodes(run.root) == []
    assert all(leaf._job is None for leaf in leaves(run.root))


# -- timeouts between attempts ---------------------------------------------------------------
def test_a_timeout_between_two_retry_attempts_records_a_timeout(manager: SkillManager, script: Script) -> None:
    script.plan("a", "RF")  # each attempt: running at its first tick, failed at its second
    # 10 Hz: attempts at t = 0-0.1 and 0.2-0.3; at t = 0.4 the deadline (0.35) has passed with no skill running
    run = manager.run(timeout(retry(s("a"), attempts=5), seconds=0.35))
    assert run.status is Status.FAILURE
    assert script.ticks["a"] == 4 and script.runs["a"] == 2
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.TIMEOUT
    assert failure.message == "timed out after 0.35 s"
    assert running_nodes(run.root) == []


def test_a_timeout_during_an_attempt_is_the_attempts_timeout(manager: SkillManager, script: Script) -> None:
    script.plan("a", "RF")
    run = manager.run(timeout(retry(s("a"), attempts=5), seconds=0.25))  # expires while the 2nd attempt runs
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.TIMEOUT and failure.skill == "t:Scripted"
    assert script.of("a")[-1] == "preempt"


# -- pause and resume ------------------------------------------------------------------------
def test_a_hold_condition_broken_during_a_pause_is_seen_at_the_first_tick_after(
    manager: SkillManager, script: Script
) -> None:
    script.plan("g", "R")
    run = manager.start_tree(skill("t:Guarded", tag="g", object=":alternator_1", location=":pallet"))
    manager.tick_once()
    manager.pause(run)
    with manager.wm.transaction() as tx:
        tx.reparent(ALT1, TABLE)
    for _ in range(5):
        manager.tick_once()
    assert run.status is Status.RUNNING and script.ticks["g"] == 1  # paused: not ticked
    manager.resume(run)
    manager.tick_once()
    assert script.ticks["g"] == 1  # checked before the work
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.HOLD


def test_a_blocking_tick_that_succeeds_during_a_pause_still_has_its_conditions_checked(
    world: WorldModel, script: Script
) -> None:
    script.plan("z", "S")
    manager = fast_manager(world, script)
    run = manager.start_tree(skill("t:SleepyGuarded", tag="z", object=":alternator_1", location=":pallet"))
    manager.tick_once()
    manager.pause(run)
    job = leaves(run.root)[0]._job
    assert job is not None
    job.thread.join(5.0)  # its tick said success while the tree was paused
    with world.transaction() as tx:
        tx.reparent(ALT1, TABLE)
    manager.resume(run)
    manager.tick_once()
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.HOLD  # not a success on a broken hold


def test_a_precondition_broken_during_a_pause_fails_the_next_skill(manager: SkillManager, script: Script) -> None:
    script.plan("a", "RS")
    run = manager.start_tree(sequence(s("a"), skill("common:WmPick", gripper=":gripper", object=":alternator_1")))
    manager.tick_once()
    manager.pause(run)
    with manager.wm.transaction() as tx:
        tx.remove_element(ALT1)
    manager.resume(run)
    while run.status is Status.RUNNING:
        manager.tick_once()
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.PRECONDITION and failure.skill == "common:WmPick"


# -- a preempted tree runs again from scratch ------------------------------------------------
PLANS = ("S", "F", "RS", "RF", "RRS", "RRRF")


def trees(tags: st.SearchStrategy[str]) -> st.SearchStrategy[Node]:
    leaf = tags.map(s)

    def composite(children: st.SearchStrategy[Node]) -> st.SearchStrategy[Node]:
        many = st.lists(children, min_size=1, max_size=3)
        return st.one_of(
            many.map(lambda c: sequence(*c)),
            many.map(lambda c: selector(*c)),
            many.map(lambda c: parallel(*c)),
            st.builds(lambda c, n: retry(c, attempts=n), children, st.integers(1, 3)),
            st.builds(lambda c, t: timeout(c, seconds=t), children, st.sampled_from([0.05, 0.25, 1.0])),
        )

    return st.recursive(leaf, composite, max_leaves=6)


def tick_to_end(root: py_trees.behaviour.Behaviour, clock: SimClock, limit: int = 100) -> int | None:
    """The number of ticks the tree ran to its end; None if it did not end in ``limit``."""
    for n in range(1, limit + 1):
        root.tick_once()
        clock.wait(0.1)
        if root.status is not PtStatus.RUNNING:
            return n
    return None


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    tree=trees(st.sampled_from("abcd")),
    plans=st.fixed_dictionaries({tag: st.sampled_from(PLANS) for tag in "abcd"}),
    stop_at=st.integers(0, 8),
)
def test_a_tree_preempted_at_any_tick_runs_again_like_a_fresh_one(
    world: WorldModel, tree: Node, plans: dict[str, str], stop_at: int
) -> None:
    def fresh() -> tuple[Script, py_trees.behaviour.Behaviour, SimClock]:
        script = Script()
        for tag, plan in plans.items():
            script.plan(tag, plan)  # one plan for every run: a run again is the same run
        manager = SkillManager(world, "arm", clock=SimClock())
        manager.load(make_skills(script))
        return script, manager.builder().build(tree, Scope({}, name="task")), manager.clock  # type: ignore[return-value]

    script, root, clock = fresh()
    ticks = tick_to_end(root, clock)
    assume(ticks is not None)  # a selector without memory over a failing child may run forever
    expected = (ticks, root.status, list(script.events))

    script, root, clock = fresh()
    for _ in range(stop_at):
        if root.status not in (PtStatus.RUNNING, PtStatus.INVALID):
            break
        root.tick_once()
        clock.wait(0.1)
    root.stop(PtStatus.INVALID)
    assert running_nodes(root) == []
    for tag in "abcd":  # every run that started ended once, by on_end or on_preempt
        events = script.of(tag)
        ended = sum(1 for e in events if e == "preempt" or e.startswith("end"))
        assert ended == events.count("start"), (tag, events)
    before = len(script.events)
    ticks = tick_to_end(root, clock)
    assert (ticks, root.status, script.events[before:]) == expected
