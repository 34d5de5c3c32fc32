"""Skill managers in their own processes, over a world-model server in another: a task's steps run on
them, pause and preempt reach them, a killed or frozen one fails its running step as "skill manager
lost" and is used again when it is back, a goal plans again with the managers that remain, and two
robots racing for the last part never both get it. Every wait is bounded."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from skiros.remote import RemoteWorldModel
from skiros.remote.skill_discovery import SkillManagerDiscovery
from skiros.remote.skill_proxy import LOST, RemoteSkillCall, RemoteSkillManager
from skiros.skill import FailureKind, Status, WallClock, sequence, skill
from skiros.skill.reservations import RESERVED_BY
from skiros.task import RunControl, Task, TaskManager, load_task, read_trace
from skiros.task.planning.executor import GoalHandle, GoalStatus, PlanningOptions, achieve
from tests.remote.conftest import ServerProcess, SkillWorker, wait_until

pytestmark = pytest.mark.timeout(240)

REPO = Path(__file__).resolve().parents[2]
WAIT = "http://skiros.dev/ontology/skills/common.owl#Wait"


@pytest.fixture
def discover() -> Iterator[Callable[..., SkillManagerDiscovery]]:
    """``discover(wm, robot, at_least=1)``: a discovery that found that many managers; closed at teardown."""
    opened: list[SkillManagerDiscovery] = []

    def start(wm: RemoteWorldModel, robot: str, at_least: int = 1) -> SkillManagerDiscovery:
        discovery = SkillManagerDiscovery(wm, robot)
        opened.append(discovery)
        found = discovery.wait(30, at_least=at_least)
        assert len(found) >= at_least, f"found {found}"
        return discovery

    yield start
    for discovery in opened:
        discovery.close()


def by_subsystem(discovery: SkillManagerDiscovery) -> dict[str, RemoteSkillManager]:
    return {m.subsystem: m for m in discovery.managers()}


def test_a_tree_runs_each_step_on_the_skill_manager_of_another_process(
    server: ServerProcess, skill_worker, client_factory, discover, tmp_path: Path
) -> None:
    skill_worker(server.url, ":robot", "arm")
    wm = client_factory(server.url)
    discovery = discover(wm, ":robot")
    arm = by_subsystem(discovery)["arm"]
    assert arm.available and wm.iri("common:WmPick") in {e.description.iri for e in arm.skills()}
    tm = TaskManager(wm, discovery.managers(), clock=WallClock())
    tree = sequence(
        skill("common:WmPick", gripper=":gripper", location=":pallet", remap={"object": "part"}),
        skill("common:WmPlace", gripper=":gripper", target=":compartment_a", remap={"object": "part"}),
    )
    report = tm.run(Task("kit one part", tree=tree, params={"part": None}, robot=":robot"), trace=tmp_path / "t.jsonl")
    assert report.ok, report.failure
    part = wm.iri(":alternator_1")
    assert report.params["part"] == part  # inferred over there, written back through the remap here
    fresh = client_factory(server.url)  # the server holds it, not only this replica
    assert fresh.holds(":compartment_a", "skiros:contain", ":alternator_1")
    assert fresh.related_to(RESERVED_BY, ":robot") == []  # taken and given back over there
    events = read_trace(report.trace)
    ends = [e for e in events if e["event"] == "skill_end"]
    assert [(e["skill"], e["status"]) for e in ends] == [("common:WmPick", "success"), ("common:WmPlace", "success")]
    assert ends[0]["params"]["object"] == ":alternator_1"  # the grounded values
    assert ends[0]["summary"] == [":alternator_1: :pallet → :gripper"]  # its changes are the step's
    # a failure over there is the same typed failure here, its condition the same object
    report = tm.run(
        Task("pick from nowhere", tree=skill("common:WmPick", gripper=":gripper", location=":compartment_c"))
    )
    failure = report.failure
    assert failure is not None and failure.kind is FailureKind.PRECONDITION
    assert failure.condition is not None and failure.condition.iri == wm.iri("common:WmPick_object_at_location")
    assert "no candidate for 'object'" in failure.message


def test_pause_resume_and_preempt_reach_the_skill_over_there(
    server: ServerProcess, skill_worker, client_factory, discover
) -> None:
    skill_worker(server.url, ":robot", "arm")
    wm = client_factory(server.url)
    arm = by_subsystem(discover(wm, ":robot"))["arm"]
    call = arm.dispatch(WAIT, {"duration": 1.0})
    wait_until(lambda: call.update().started, 10, "the wait to start over there")
    call.pause()
    time.sleep(2.0)  # twice its duration: not ticked over there, it cannot end
    assert call.update().status is Status.RUNNING
    call.resume()
    wait_until(lambda: call.done, 10, "the wait to end after its resume")
    assert call.update().status is Status.SUCCESS

    tm = TaskManager(wm, [arm], clock=WallClock())
    tm.control = control = RunControl()
    runs: list = []

    def run(seconds: float) -> tuple[threading.Thread, RemoteSkillCall]:
        runs.clear()
        thread = threading.Thread(
            target=lambda: runs.append(tm.run(Task("wait", tree=skill("common:Wait", duration=seconds))))
        )
        thread.start()
        wait_until(lambda: bool(arm._calls), 10, "the step to be dispatched")
        remote = next(iter(arm._calls.values()))
        wait_until(lambda: remote.update().started, 10, "the step to start over there")
        return thread, remote

    thread, remote = run(0.5)  # a paused run pauses its steps over there
    control.pause()
    time.sleep(1.5)  # three times its duration
    assert remote.update().status is Status.RUNNING  # the manager over there does not tick it either
    control.resume()
    thread.join(20)
    assert runs and runs[0].ok, runs[0].failure if runs else "no run"

    thread, remote = run(30.0)  # a preempted run preempts them
    control.preempt("stop it")
    thread.join(20)
    assert runs and runs[0].failure is not None and runs[0].failure.kind is FailureKind.PREEMPTED
    wait_until(lambda: remote.done, 10, "the skill over there to end")
    ended = remote.update().result
    assert ended is not None and ended.kind is FailureKind.PREEMPTED  # stopped over there, not just forgotten here


def test_a_killed_manager_fails_its_running_step_and_is_used_again_when_back(
    server: ServerProcess, skill_worker, client_factory, discover
) -> None:
    worker: SkillWorker = skill_worker(server.url, ":robot", "arm")
    wm = client_factory(server.url)
    discovery = discover(wm, ":robot")
    tm = TaskManager(wm, [], clock=WallClock())
    discovery.attach(tm)
    arm = by_subsystem(discovery)["arm"]
    with wm.transaction() as tx:  # as if a skill of this robot's had reserved it over there before the kill
        tx.relate(":alternator_1", RESERVED_BY, ":robot")
    runs: list = []
    thread = threading.Thread(
        target=lambda: runs.append(tm.run(Task("wait", tree=skill("common:Wait", duration=60.0))))
    )
    thread.start()
    wait_until(lambda: bool(arm._calls) and next(iter(arm._calls.values())).update().started, 10, "the step to start")
    worker.kill()
    thread.join(20)
    failure = runs[0].failure if runs else None
    assert failure is not None and failure.kind is FailureKind.EXECUTION and failure.message.startswith(LOST)
    assert not arm.available and arm.skills() == []
    wait_until(lambda: wm.related_to(RESERVED_BY, ":robot") == [], 10, "the lost manager's reservations to be released")
    fresh = client_factory(server.url)  # the world stayed consistent: whole tells only
    assert fresh.holds(":pallet", "skiros:contain", ":alternator_1") and fresh.related_to(RESERVED_BY, ":robot") == []

    skill_worker(server.url, ":robot", "arm")  # it comes back
    wait_until(lambda: arm.available, 30, "the manager to be described again")
    assert tm.run(Task("wait", tree=skill("common:Wait", duration=0.1))).ok


@pytest.mark.slow
def test_a_goal_plans_again_with_the_managers_that_remain(
    server: ServerProcess, skill_worker, client_factory, discover
) -> None:
    left: SkillWorker = skill_worker(server.url, ":robot", "left")
    skill_worker(server.url, ":robot", "right")
    wm = client_factory(server.url)
    managers = by_subsystem(discover(wm, ":robot", at_least=2))
    tm = TaskManager(wm, [managers["left"], managers["right"]], clock=WallClock())  # plans pick `left` first
    task = load_task(REPO / "tasks" / "wm_goal.yaml")
    left.freeze()  # it stops answering: its lease runs out while the first step waits for it
    handle = achieve(tm, task.goal, task=task, trace=False)
    assert handle.status is GoalStatus.REACHED, handle.result
    first, second = handle.attempts[0], handle.attempts[-1]
    assert first.failure is not None and first.failure.kind is FailureKind.EXECUTION
    assert first.failure.message.startswith(LOST)
    assert {step.manager for step in second.plan.steps} == {"right"}
    fresh = client_factory(server.url)
    assert fresh.holds(":compartment_b", "skiros:contain", ":compressor_1")
    left.thaw()  # back: described again, and its skills are planned with and run again
    wait_until(lambda: managers["left"].available, 30, "the frozen manager to come back")
    again = Task("wait on left", tree=skill("common:Wait", duration=0.1), managers={"common:Wait": "left"})
    assert tm.run(again).ok


@pytest.mark.slow
def test_a_goal_that_needs_a_lost_manager_says_so(
    server: ServerProcess, skill_worker, client_factory, discover
) -> None:
    arm: SkillWorker = skill_worker(server.url, ":robot", "arm")
    wm = client_factory(server.url)
    tm = TaskManager(wm, discover(wm, ":robot").managers(), clock=WallClock())
    task = load_task(REPO / "tasks" / "wm_goal.yaml")
    arm.freeze()
    handle = achieve(tm, task.goal, task=task, trace=False)
    assert handle.status is GoalStatus.UNREACHABLE
    assert handle.result is not None and LOST in handle.result.message
    assert "no skill manager offers any more: common:WmPick (of the skill manager arm)" in handle.result.message


@pytest.mark.slow
def test_a_goal_with_manager_wait_plans_again_when_the_lost_manager_is_back(
    server: ServerProcess, skill_worker, client_factory, discover
) -> None:
    arm: SkillWorker = skill_worker(server.url, ":robot", "arm")
    wm = client_factory(server.url)
    discovery = discover(wm, ":robot")
    tm = TaskManager(wm, discovery.managers(), clock=WallClock())
    discovery.attach(tm)
    task = load_task(REPO / "tasks" / "wm_goal.yaml")
    options = PlanningOptions.of(task, manager_wait=60.0)
    arm.freeze()  # gone (its lease runs out) while the goal starts; back 3 s later
    threading.Timer(3.0, arm.thaw).start()
    handle = achieve(tm, task.goal, task=task, options=options, trace=False)
    assert handle.status is GoalStatus.REACHED, handle.result
    assert any(a.failure is not None and a.failure.message.startswith(LOST) for a in handle.attempts)
    assert any(a.plan.status.value == "unsolvable" for a in handle.attempts)  # no plan while it was gone: waited


def test_two_robots_racing_for_the_last_part_never_both_get_it(
    server_factory, skill_worker, client_factory, discover
) -> None:
    hall: ServerProcess = server_factory("shared_pallet.ttl", world="hall")
    for robot in (":robot_a", ":robot_b"):
        skill_worker(hall.url, robot, "arm")
    setup = client_factory(hall.url)
    with setup.transaction() as tx:
        tx.remove_element(":alternator_2")  # the last part on the pallet is alternator_1
    runners = []
    for robot in ("a", "b"):
        wm = client_factory(hall.url)  # each task manager its own replica, as in its own process
        tm = TaskManager(wm, discover(wm, f":robot_{robot}").managers(), clock=WallClock())
        runners.append((tm, load_task(REPO / "tasks" / f"shared_pallet_{robot}.yaml")))
    both_planned = threading.Barrier(2, timeout=60)
    handles: dict[int, GoalHandle] = {}

    def order(i: int) -> None:
        tm, task = runners[i]
        first: list[object] = []

        def on_plan(plan: object) -> None:  # both plan the last part before either acts
            if not first:
                first.append(plan)
                both_planned.wait()

        handles[i] = achieve(tm, task.goal, task=task, trace=False, on_plan=on_plan)

    threads = [threading.Thread(target=order, args=(i,)) for i in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(120)
    assert len(handles) == 2
    part = setup.iri(":alternator_1")
    for handle in handles.values():
        assert handle.attempts[0].plan.steps[0].params["object"] == part  # the same part, both planned
    statuses = sorted(h.status.value for h in handles.values())
    assert statuses == ["reached", "unreachable"]
    loser = next(h for h in handles.values() if h.status is GoalStatus.UNREACHABLE)
    assert len(loser.attempts) == 2  # it planned again after its pick was refused
    refused = loser.attempts[0].failure
    # refused at its start: the part reserved by the other robot, or (when the other one's pick
    # committed first, as a loaded machine may order them) no longer on the pallet
    assert refused is not None and refused.kind is FailureKind.PRECONDITION
    assert "reserv" in refused.message or "expected :pallet skiros:contain :alternator_1" in refused.message
    setup.sync()
    holders = [c for c in (":compartment_a", ":compartment_b") if setup.holds(c, "skiros:contain", ":alternator_1")]
    assert len(holders) == 1
    assert setup.related_to(RESERVED_BY, ":robot_a") == [] and setup.related_to(RESERVED_BY, ":robot_b") == []


def test_a_served_manager_writes_a_trace_of_the_skills_it_runs(
    server: ServerProcess, skill_worker, client_factory, discover, tmp_path: Path
) -> None:
    trace = tmp_path / "arm.jsonl"
    worker = skill_worker(server.url, ":robot", "arm", "--trace", str(trace))
    wm = client_factory(server.url)
    tm = TaskManager(wm, discover(wm, ":robot").managers(), clock=WallClock())
    tree = skill("common:WmPick", gripper=":gripper", location=":pallet", object=":alternator_1")
    report = tm.run(Task("pick", tree=tree, robot=":robot"))
    assert report.ok, report.failure
    assert worker.stop() == 0  # the trace ends when the manager stops
    events = read_trace(trace)
    assert events[0]["event"] == "task_start" and events[0]["task"] == "skill manager :robot/arm"
    (end,) = [e for e in events if e["event"] == "skill_end"]
    assert end["skill"] == "common:WmPick" and end["status"] == "success"
    assert end["summary"] == [":alternator_1: :pallet → :gripper"]  # what it changed, recorded where it ran
    assert events[-1]["event"] == "task_end"


def test_a_robots_managers_started_at_once_all_register_their_skills(server: ServerProcess, client_factory) -> None:
    """Arm and base managers of one robot register their skills under it at the same time: the server
    refuses the second registration (a conflict on the robot), which is made again, not an error."""
    from skills import plugin as skills_plugin
    from skiros.plugins import plugin_manager
    from skiros.remote.skills_serve import open_served_manager

    pm = plugin_manager(entry_points=False, plugins=[skills_plugin])
    opened: dict[str, object] = {}

    def start(subsystem: str) -> None:
        try:
            opened[subsystem] = open_served_manager(":robot", subsystem, wm_url=server.url, pm=pm, timeout=10.0)
        except Exception as exc:  # the test says which
            opened[subsystem] = exc

    threads = [threading.Thread(target=start, args=(s,)) for s in ("arm", "base", "head")]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(60)
    try:
        assert all(not isinstance(o, Exception) for o in opened.values()), opened
        fresh = client_factory(server.url)
        skills = {fresh.ns.compact(r.object) for r in fresh.relations_of(":robot", "skiros:hasSkill")}
        assert {":robot-arm-Wait", ":robot-base-Wait", ":robot-head-Wait"} <= skills
    finally:
        for served in opened.values():
            if not isinstance(served, Exception):
                served.close()  # type: ignore[attr-defined]
