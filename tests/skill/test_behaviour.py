"""The framework's checks around a skill: hold-conditions on every tick (leaf skills too),
post-conditions after success, crashes as typed results, compound skills with their own
conditions around their children."""

from __future__ import annotations

from typing import Any

from skiros.skill import (
    FailureKind,
    Outcome,
    SimClock,
    Skill,
    SkillManager,
    SkillResult,
    Status,
    parallel,
    sequence,
    skill,
)
from skiros.skill.behaviour import SkillRunner
from skiros.world import WorldModel
from tests.skill.conftest import COMMON_SKILLS
from tests.skill.testskills import Script, T, make_skills

LAB = "http://skiros.dev/scenes/kitting_lab#"
PALLET, GRIPPER, ALT1, COMP_C, TABLE = (
    LAB + n for n in ("pallet", "gripper", "alternator_1", "compartment_c", "table")
)


class Log:
    """A recorder that keeps (event, skill, detail) and can run a hook when a skill finishes."""

    def __init__(self) -> None:
        self.events: list[tuple[str, str, Any]] = []
        self.on_finished: Any = None

    def skill_started(self, node: SkillRunner, params: dict[str, Any]) -> None:
        self.events.append(("start", node.skill_name, params))

    def skill_finished(self, node: SkillRunner, result: SkillResult) -> None:
        self.events.append(("end", node.skill_name, result))
        if self.on_finished is not None:
            self.on_finished(node, result)

    def names(self) -> list[tuple[str, str]]:
        return [(event, name) for event, name, _ in self.events]


def guarded(tag: str = "g", **params: Any) -> Any:
    return skill("t:Guarded", tag=tag, object=":alternator_1", location=":pallet", **params)


# -- hold-conditions ------------------------------------------------------------------------
def test_hold_fails_when_the_world_changes_between_ticks(manager: SkillManager, script: Script) -> None:
    script.plan("g", "R")
    run = manager.start_tree(guarded())
    manager.tick_once()
    manager.tick_once()
    with manager.wm.transaction() as tx:
        tx.reparent(ALT1, TABLE)
    manager.tick_once()
    assert run.status is Status.FAILURE
    assert script.ticks["g"] == 2  # checked before the work: the third tick did not reach tick()
    assert script.of("g")[-1] == "end:hold"  # on_end with the HOLD result
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.HOLD
    assert failure.condition is not None and failure.condition.iri == T + "Guarded_in_place"
    assert failure.message == "hold-condition failed: expected :pallet skiros:contain :alternator_1"
    assert failure.elements == (PALLET, ALT1)
    assert script.results["g"][0] == failure


def test_hold_fails_when_a_parallel_sibling_takes_the_object(manager: SkillManager, script: Script) -> None:
    script.plan("g", "R")
    tree = parallel(
        guarded(),
        sequence(
            skill("common:Wait", duration=0.2), skill("common:WmPick", gripper=":gripper", object=":alternator_1")
        ),
    )
    run = manager.run(tree)
    assert run.status is Status.FAILURE
    assert manager.wm.parent_of(ALT1) == GRIPPER  # the pick happened
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.HOLD and failure.skill == "t:Guarded"
    assert failure.elements == (PALLET, ALT1)
    assert script.of("g")[-1] == "end:hold"


def test_hold_is_checked_while_a_blocking_tick_runs(world: WorldModel, script: Script) -> None:
    manager = SkillManager(world, "arm", clock=SimClock(), rate_hz=100.0)
    manager.load([*COMMON_SKILLS, *make_skills(script)])
    script.plan("z", "R")
    run = manager.start_tree(skill("t:SleepyGuarded", tag="z", object=":alternator_1", location=":pallet"))
    manager.tick_once()  # starts the worker: its tick sleeps 0.1 s
    with world.transaction() as tx:
        tx.reparent(ALT1, TABLE)
    manager.tick_once()  # the worker is still asleep, but the hold-condition is checked
    assert run.status is Status.FAILURE
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.HOLD


# -- post-conditions and crashes ---------------------------------------------------------------
def test_success_without_the_promised_effect_is_a_postcondition_failure(manager: SkillManager) -> None:
    run = manager.run(skill("t:Lazy", gripper=":gripper", object=":alternator_1"))
    assert run.status is Status.FAILURE
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.POSTCONDITION
    assert failure.condition is not None and failure.condition.iri == T + "Lazy_holding"
    assert failure.message == "post-condition failed: expected :gripper skiros:contain :alternator_1"
    assert failure.elements == (GRIPPER, ALT1)


def test_an_exception_in_tick_is_an_execution_failure(manager: SkillManager, script: Script) -> None:
    script.plan("x", "RX")
    run = manager.run(skill("t:Scripted", tag="x"))
    assert run.status is Status.FAILURE and run.error is None  # a typed result, not a crashed tree
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.EXECUTION
    assert failure.message == "tick raised RuntimeError: x exploded"
    assert script.of("x")[-1] == "end:execution"


def test_crashes_and_bad_returns_outside_tick(world: WorldModel) -> None:
    calls: list[str] = []

    class BadStart(Skill):
        description = T + "Scripted"

        def on_start(self) -> None:
            raise ValueError("no tag today")

        def on_end(self, result: SkillResult) -> None:
            calls.append(f"end:{result.kind}")

    class BadTick(Skill):
        description = T + "NeedsNote"

        def tick(self) -> Outcome:
            return None  # type: ignore[return-value]

    class DoneAtStart(Skill):
        description = T + "Lazy"

        def on_start(self) -> Outcome:
            with self.wm.transaction() as tx:
                tx.reparent(self.params["object"], self.params["gripper"])
            return self.success("done at once")

        def tick(self) -> Outcome:
            raise AssertionError("not ticked: on_start already succeeded")

    manager = SkillManager(world, "arm", clock=SimClock())
    manager.load([BadStart, BadTick, DoneAtStart])
    failure = manager.run(skill("t:Scripted", tag="a")).failure()
    assert failure is not None and failure.kind is FailureKind.EXECUTION
    assert failure.message == "on_start raised ValueError: no tag today"
    assert calls == ["end:execution"]
    failure = manager.run(skill("t:NeedsNote", note="x")).failure()
    assert failure is not None and failure.message == "tick returned None, not an Outcome"
    run = manager.run(skill("t:Lazy", gripper=":gripper", object=":alternator_1"))
    assert run.status is Status.SUCCESS and run.ticks == 1


def test_progress_and_feedback(manager: SkillManager, script: Script) -> None:
    script.plan("p", "RRS")
    run = manager.start_tree(skill("t:Scripted", tag="p"))
    manager.tick_once()
    manager.tick_once()
    (leaf,) = run.current()
    assert leaf.progress == 0.2 and leaf.feedback_message == "p working"
    assert leaf.params == {"tag": "p"} and leaf.description.iri == T + "Scripted"
    manager.tick_once()
    assert run.status is Status.SUCCESS and leaf.progress == 1.0


# -- compound skills ---------------------------------------------------------------------------
def fetch_manager(world: WorldModel, script: Script, log: Log) -> SkillManager:
    manager = SkillManager(world, "arm", clock=SimClock(), rate_hz=10.0, recorder=log)
    manager.load([*COMMON_SKILLS, *make_skills(script)])
    return manager


def fetch(**params: Any) -> Any:
    return skill("t:Fetch", gripper=":gripper", location=":pallet", target=":compartment_c", **params)


def test_compound_runs_its_children_through_remaps(world: WorldModel, script: Script) -> None:
    log = Log()
    manager = fetch_manager(world, script, log)
    run = manager.run(sequence(fetch(remap={"object": "part"})), {"part": None})
    assert run.status is Status.SUCCESS
    assert world.parent_of(ALT1) == COMP_C
    assert log.names() == [
        ("start", "t:Fetch"),
        ("start", "common:WmPick"),
        ("end", "common:WmPick"),
        ("start", "common:WmPlace"),
        ("end", "common:WmPlace"),
        ("end", "t:Fetch"),
    ]
    fetch_params = log.events[0][2]
    assert fetch_params["object"] == ALT1  # the compound grounded it from its own pre-condition
    assert log.events[1][2]["object"] == ALT1  # and the children got it through their remaps
    assert log.events[3][2] == {"gripper": GRIPPER, "object": ALT1, "target": COMP_C}
    assert run.scope.values["part"] == ALT1  # and out through the compound's own remap


def test_compound_precondition(world: WorldModel, script: Script) -> None:
    log = Log()
    manager = fetch_manager(world, script, log)
    run = manager.run(skill("t:Fetch", gripper=":gripper", location=":compartment_a", target=":compartment_c"))
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.PRECONDITION and failure.skill == "t:Fetch"
    assert failure.condition is not None and failure.condition.iri == T + "Fetch_at_location"
    assert log.names() == [("end", "t:Fetch")]  # no child started


def test_compound_hold_condition_stops_the_children(world: WorldModel, script: Script) -> None:
    log = Log()
    manager = fetch_manager(world, script, log)
    run = manager.start_tree(fetch(pause=1.0))
    for _ in range(3):
        manager.tick_once()
    with world.transaction() as tx:  # the target is no container any more
        tx.remove_element(COMP_C)
    manager.tick_once()
    assert run.status is Status.FAILURE
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.HOLD and failure.skill == "t:Fetch"
    assert failure.elements == (COMP_C,)
    wait_result = next(r for e, n, r in log.events if e == "end" and n == "common:Wait")
    assert wait_result.kind is FailureKind.PREEMPTED
    assert wait_result.message == "stopped: a hold-condition of t:Fetch failed"
    assert ("start", "common:WmPlace") not in log.names()


def test_compound_postcondition(world: WorldModel, script: Script) -> None:
    log = Log()

    def undo_the_place(node: SkillRunner, result: SkillResult) -> None:
        if node.skill_name == "common:WmPlace" and result.ok:
            with world.transaction() as tx:
                tx.reparent(ALT1, TABLE)

    log.on_finished = undo_the_place
    manager = fetch_manager(world, script, log)
    run = manager.run(fetch())
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.POSTCONDITION and failure.skill == "t:Fetch"
    assert failure.message == "post-condition failed: expected :compartment_c skiros:contain :alternator_1"


def test_compound_failing_child_explains_the_failure(world: WorldModel, script: Script) -> None:
    log = Log()
    manager = fetch_manager(world, script, log)
    with world.transaction() as tx:
        tx.reparent(LAB + "compressor_1", GRIPPER)  # the gripper is full: the child pick is refused
    run = manager.run(fetch())
    failure = run.failure()
    assert failure is not None and failure.skill == "common:WmPick"  # the deepest cause
    assert failure.kind is FailureKind.PRECONDITION
    fetch_result = log.events[-1][2]
    assert fetch_result.skill == "t:Fetch" and fetch_result.kind is FailureKind.PRECONDITION
    assert fetch_result.message.startswith("child failed: common:WmPick: failure [precondition]")


# -- parameters checked at start ------------------------------------------------------------------
def test_a_required_parameter_whose_scope_key_is_unset(manager: SkillManager) -> None:
    run = manager.run(skill("t:Lazy", gripper=":gripper", remap={"object": "part"}), {"part": None})
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.PRECONDITION
    assert failure.message == "required parameter 'object' has no value (scope key 'part' has no value)"


def test_an_element_removed_before_the_skill_starts(manager: SkillManager, script: Script) -> None:
    script.plan("w", "RS")
    tree = sequence(skill("t:Scripted", tag="w"), skill("t:Lazy", gripper=":gripper", object=":alternator_1"))
    run = manager.start_tree(tree)
    manager.tick_once()
    with manager.wm.transaction() as tx:
        tx.remove_element(ALT1)
    manager.run_until_done(run)
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.PRECONDITION and failure.skill == "t:Lazy"
    assert failure.message == "parameter 'object': no element :alternator_1 in the world"
    assert failure.elements == (ALT1,)


def test_prefixed_names_in_the_scope_become_iris(manager: SkillManager, script: Script) -> None:
    tree = skill("t:Lazy", gripper=":gripper", remap={"object": "part"})
    run = manager.start_tree(tree, {"part": ":alternator_2"})
    assert run.scope.values["part"] == LAB + "alternator_2"  # checked and expanded when built
