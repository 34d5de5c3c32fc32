"""Skill managers: loading and its refusals, hasSkill registration, build-time tree errors,
pause / resume / tick-once / preempt, several managers side by side, the blocking contract."""

from __future__ import annotations

import threading
from typing import Any, ClassVar

import pytest

from skills.common.basic import Wait
from skills.common.wm_pick_place import WmPick
from skiros.core import Clock
from skiros.plugins import hookimpl, plugin_manager
from skiros.skill import (
    CompoundSkill,
    SimClock,
    Skill,
    SkillDescriptionError,
    SkillManager,
    SkillNode,
    Status,
    TreeError,
    WallClock,
    parallel,
    repeat_until,
    retry,
    sequence,
    skill,
    timeout,
)
from skiros.skill.behaviour import SkillRunner
from skiros.skill.result import SkillResult
from skiros.skill.tree_spec import CompositeNode, Source
from skiros.world import WorldModel
from skiros.world import namespaces as ns
from tests.conftest import KITTING_LAB
from tests.skill.conftest import COMMON, COMMON_SKILLS
from tests.skill.testskills import Script, T, make_skills

C = "http://skiros.dev/ontology/skills/common.owl#"
LAB = "http://skiros.dev/scenes/kitting_lab#"


# -- loading ------------------------------------------------------------------------------------
def test_load_refuses_a_description_the_ontology_does_not_have(world: WorldModel) -> None:
    class Teleport(Skill):
        description = C + "Teleport"

    with pytest.raises(SkillDescriptionError) as info:
        SkillManager(world).load([Teleport])
    message = str(info.value)
    assert f"{__name__}.test_load_refuses_a_description_the_ontology_does_not_have.<locals>.Teleport" in message
    assert f"names the description {C}Teleport, which no loaded ontology declares" in message


def test_load_suggests_a_close_name(world: WorldModel) -> None:
    class Typo(Skill):
        description = "common:WmPik"

    with pytest.raises(SkillDescriptionError, match=r"\(did you mean common:WmPick\?\)"):
        SkillManager(world).load([Typo])


@pytest.mark.parametrize(
    ("attrs", "base", "message"),
    [
        ({"description": "skiros:Part"}, Skill, "which is not a subclass of skiros:Skill"),
        ({}, Skill, "does not name its description"),
        ({"description": "nope:Wait"}, Skill, "nope"),
        ({"description": T + "Fetch"}, CompoundSkill, "is a CompoundSkill but does not implement expand()"),
    ],
    ids=["not-a-skill", "no-description", "unbound-prefix", "no-expand"],
)
def test_load_refuses_broken_implementations(
    world: WorldModel, attrs: dict[str, Any], base: type, message: str
) -> None:
    impl = type("Broken", (base,), attrs)
    with pytest.raises(SkillDescriptionError, match=message.replace("(", r"\(").replace(")", r"\)")):
        SkillManager(world).load([impl])
    with pytest.raises(SkillDescriptionError, match="is not a Skill or CompoundSkill class"):
        SkillManager(world).load([object])  # type: ignore[list-item]


def test_load_refuses_a_description_with_an_unknown_property(tmp_path: Any) -> None:
    owl = tmp_path / "bad.owl"
    owl.write_text(
        """@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix bad: <http://skiros.dev/ontology/tests/bad.owl#> .
<http://skiros.dev/ontology/tests/bad.owl> a owl:Ontology ; owl:imports <http://skiros.dev/ontology/skiros.owl> .
bad:Grab a owl:Class ; rdfs:subClassOf skiros:Skill ;
    skiros:hasParameter bad:Grab_x ; skiros:hasHoldCondition bad:Grab_c .
bad:Grab_x a owl:NamedIndividual, skiros:Parameter ; skiros:parameterName "x" ; skiros:parameterType skiros:Part .
bad:Grab_c a owl:NamedIndividual, skiros:HasPropertyCondition ;
    skiros:conditionSubject bad:Grab_x ; skiros:conditionProperty skiros:weight .
"""
    )
    world = WorldModel.from_scene(str(KITTING_LAB), ontologies=[str(owl)])

    class Grab(Skill):
        description = "bad:Grab"

    with pytest.raises(SkillDescriptionError) as info:
        SkillManager(world).load([Grab])
    assert str(info.value).startswith(f"{owl}:9: skill bad:Grab: condition bad:Grab_c names skiros:weight")


def test_loaded_skills_are_registered_for_the_robot(world: WorldModel, script: Script) -> None:
    arm = SkillManager(world, "arm", robot=":robot")
    base = SkillManager(world, "base", robot=":robot")
    arm.load([Wait, WmPick])
    base.load([Wait])
    arm.load([Wait])  # loading again registers nothing new
    skills = world.related(":robot", "skiros:hasSkill")
    assert [world.ns.compact(s) for s in skills] == [":robot-arm-Wait", ":robot-arm-WmPick", ":robot-base-Wait"]
    element = world.element(":robot-arm-WmPick")
    assert element.type == C + "WmPick" and element.label == "pick (world model only)"
    assert arm.names() == ["common:Wait", "common:WmPick"]
    assert [e.description.iri for e in arm.skills()] == [C + "Wait", C + "WmPick"]
    entry = arm.lookup("common:WmPick")
    assert entry is not None and entry.impl is WmPick and entry.manager == "arm"
    assert arm.lookup("common:Nothing") is None and arm.lookup("nope:x") is None


def test_no_robot_no_registration(world: WorldModel) -> None:
    SkillManager(world, "arm").load([Wait])
    assert world.instances_of(C + "Wait") == []


def test_load_plugins_takes_the_skills_of_its_subsystem(world: WorldModel) -> None:
    class ArmOnly(Skill):
        description = "common:Log"
        subsystem = "arm"

    class Plugin:
        @hookimpl
        def skiros_skills(self) -> list[type]:
            return [Wait, ArmOnly]

    pm = plugin_manager(entry_points=False, plugins=[Plugin()])
    assert [e.impl for e in SkillManager(world, "arm").load_plugins(pm)] == [Wait, ArmOnly]
    assert [e.impl for e in SkillManager(world, "base").load_plugins(pm)] == [Wait]


# -- build-time errors --------------------------------------------------------------------------
def build_error(manager: SkillManager, tree: Any, params: dict[str, Any] | None = None) -> TreeError:
    with pytest.raises(TreeError) as info:
        manager.start_tree(tree, params)
    return info.value


@pytest.mark.parametrize(
    ("tree", "params", "key", "message"),
    [
        (
            skill("common:WmPick", gripper=":gripper", remap={"object": "prat"}),
            {"part": None},
            "object",
            "remap object -> 'prat': no key 'prat' in the enclosing task (known: part)",
        ),
        (
            skill("common:WmPick", gripper=":gripper", remap={"thing": "part"}),
            {"part": None},
            "thing",
            "remap of unknown parameter 'thing' of skill common:WmPick (it has: gripper, object, location)",
        ),
        (
            skill("common:WmPick", gripper=":gripper", force=3.0),
            None,
            "force",
            "skill common:WmPick has no parameter 'force' (it has: gripper, object, location)",
        ),
        (
            skill("common:WmPick"),
            None,
            "gripper",
            "skill common:WmPick needs its required parameter 'gripper' (skiros:Gripper)",
        ),
        (
            skill("common:WmPick", gripper=":pallet"),
            None,
            "gripper",
            "parameter 'gripper' of common:WmPick must be a skiros:Gripper, but :pallet is a kit:Pallet",
        ),
        (
            skill("common:WmPick", gripper=":grabber"),
            None,
            "gripper",
            "parameter 'gripper' of common:WmPick: no element ':grabber' in the world",
        ),
        (
            skill("common:Wait", duration="long"),
            None,
            "duration",
            "parameter 'duration' of common:Wait: 'long' is not a number (type xsd:double)",
        ),
        (
            skill("common:WmPick", gripper=":gripper", remap={"object": "part"}),
            {"part": ":table"},
            "object",
            "remap object -> 'part': parameter 'object' of common:WmPick must be a skiros:Part, "
            "but :table is a skiros:Table",
        ),
        (
            sequence(
                skill("common:WmPick", gripper=":gripper", remap={"object": "x"}),
                skill("common:Wait", remap={"duration": "x"}),
            ),
            {"x": None},
            "duration",
            "remap duration -> 'x': 'x' holds a skiros:Part, but parameter 'duration' of common:Wait is a xsd:double",
        ),
        (
            sequence(
                skill("common:WmPick", gripper=":gripper", remap={"location": "x"}),
                skill("common:WmPlace", gripper=":gripper", target=":compartment_a", remap={"object": "x"}),
            ),
            {"x": None},
            "object",
            "remap object -> 'x': 'x' holds a skiros:Container, but parameter 'object' of common:WmPlace "
            "is a skiros:Part",
        ),
        (skill("common:WmPik", gripper=":gripper"), None, "skill", "unknown skill 'common:WmPik' (did you mean"),
        (skill("t:Loop"), None, "skill", "compound skill t:Loop expands into itself (t:Loop -> t:Loop)"),
        (retry(skill("common:Wait"), attempts=0), None, "attempts", "retry needs 'attempts' as a whole number"),
        (timeout(skill("common:Wait"), seconds=-1), None, "seconds", "timeout needs 'seconds' > 0, got -1"),
        (parallel(skill("common:Wait"), policy="most"), None, "policy", "parallel policy must be 'all' or 'one'"),
        (repeat_until(skill("common:Wait"), until="never"), None, "until", "'until' must be success or failure"),
        (
            CompositeNode("loop", [skill("common:Wait")]),
            None,
            None,
            "unknown composite 'loop' (use one of sequence, selector",
        ),
        (CompositeNode("sequence", []), None, None, "sequence needs at least one child"),
    ],
    ids=[
        "remap-unknown-key",
        "remap-unknown-parameter",
        "unknown-parameter",
        "missing-required",
        "wrong-element-type",
        "no-such-element",
        "wrong-value-type",
        "scope-value-wrong-type",
        "remap-element-and-number",
        "remap-unrelated-classes",
        "unknown-skill",
        "compound-cycle",
        "retry-attempts",
        "timeout-seconds",
        "parallel-policy",
        "repeat-until",
        "unknown-composite",
        "empty-composite",
    ],
)
def test_tree_errors_at_build_time(
    manager: SkillManager, script: Script, tree: Any, params: dict[str, Any] | None, key: str | None, message: str
) -> None:
    error = build_error(manager, tree, params)
    assert message in str(error)
    assert error.key == key
    assert manager._runs == [] and script.events == []  # nothing scheduled, nothing ran


def test_tree_errors_say_where_the_node_was_written(manager: SkillManager) -> None:
    node = SkillNode("common:Wait", {"duration": "long"}, source=Source("tasks/demo.yaml", 12))
    error = build_error(manager, sequence(node))
    assert str(error).startswith("tasks/demo.yaml:12: parameter 'duration'")
    assert error.source is not None and error.source.line == 12


def test_a_compound_expand_that_raises_is_a_tree_error(world: WorldModel) -> None:
    class Broken(CompoundSkill):
        description = T + "Loop"

        def expand(self) -> Any:
            raise KeyError("tag")

    manager = SkillManager(world, clock=SimClock())
    manager.load([Broken])
    error = build_error(manager, skill("t:Loop"))
    assert "expand() of t:Loop" in str(error) and "raised KeyError" in str(error)


def test_compatible_remaps_are_accepted(manager: SkillManager) -> None:
    # owl:Thing (SetRelation's subject) and skiros:Part share a key; numbers share one too
    tree = sequence(
        skill("common:WmPick", gripper=":gripper", location=":pallet", remap={"object": "x"}),
        skill("common:SetRelation", relation="skiros:near", object=":table", remap={"subject": "x"}),
        skill("common:Wait", remap={"duration": "d"}),
    )
    run = manager.run(tree, {"x": None, "d": 0.2})
    assert run.status is Status.SUCCESS
    assert manager.wm.holds(LAB + "alternator_1", ns.SKIROS + "near", LAB + "table")


# -- ticking ------------------------------------------------------------------------------------
def test_tick_once_pause_and_resume(manager: SkillManager, script: Script) -> None:
    script.plan("a", "RRRS")
    run = manager.start_tree(skill("t:Scripted", tag="a"))
    assert script.events == []  # scheduled, not ticked
    manager.tick_once()
    assert script.ticks["a"] == 1 and manager.clock.now() == pytest.approx(0.1)
    manager.pause(run)
    for _ in range(3):
        manager.tick_once()
    assert script.ticks["a"] == 1 and run.ticks == 1 and run.status is Status.RUNNING
    manager.resume(run)
    while run.status is Status.RUNNING:
        manager.tick_once()
    assert script.ticks["a"] == 4 and run.ticks == 4 and run.status is Status.SUCCESS
    assert run.wait(0) is Status.SUCCESS


def test_any_simulated_clock_of_the_protocol_is_advanced_by_the_ticks(world: WorldModel, script: Script) -> None:
    class StepClock:
        """A simulated clock that is no SimClock: counts in whole milliseconds."""

        simulated = True

        def __init__(self) -> None:
            self.ms = 0

        def now(self) -> float:
            return self.ms / 1000

        def wait(self, seconds: float, stop: threading.Event | None = None) -> None:
            self.ms += round(seconds * 1000)

    clock = StepClock()
    assert isinstance(clock, Clock)
    manager = SkillManager(world, clock=clock, rate_hz=20.0)
    manager.load(make_skills(script))
    script.plan("a", "RRS")
    run = manager.run(skill("t:Scripted", tag="a"))
    assert run.status is Status.SUCCESS and clock.ms == 150  # three ticks of 50 ms


def test_preempt_a_paused_tree(manager: SkillManager, script: Script) -> None:
    script.plan("a", "R")
    run = manager.start_tree(skill("t:Scripted", tag="a"))
    manager.tick_once()
    manager.pause(run)
    manager.preempt(run)
    manager.tick_once()
    assert run.status is Status.FAILURE and script.of("a")[-1] == "preempt"


def test_run_with_a_timeout_preempts(manager: SkillManager, script: Script) -> None:
    script.plan("a", "R")
    run = manager.run(skill("t:Scripted", tag="a"), timeout=1.0)
    assert run.status is Status.FAILURE and run.preempted
    assert script.of("a")[-1] == "preempt"


def test_trees_of_one_manager_tick_together(manager: SkillManager, script: Script) -> None:
    script.plan("a", "RRS")
    script.plan("b", "RRRRS")
    first = manager.start_tree(skill("t:Scripted", tag="a"), name="first")
    second = manager.start_tree(skill("t:Scripted", tag="b"), name="second")
    manager.run_until_done(second)
    assert (first.status, first.ticks, second.status, second.ticks) == (Status.SUCCESS, 3, Status.SUCCESS, 5)
    assert [t for t, e in script.events if e == "tick"] == ["a", "b", "a", "b", "a", "b", "b", "b"]


def test_a_tree_that_raises_fails_alone(manager: SkillManager, script: Script) -> None:
    class Exploding:
        def skill_started(self, node: SkillRunner, params: dict[str, Any]) -> None:
            raise RuntimeError("recorder bug")

        def skill_finished(self, node: SkillRunner, result: SkillResult) -> None:
            pass

    script.plan("ok", "RRS")
    bad = manager.start_tree(skill("t:Scripted", tag="bad"))
    bad.root.recorder = Exploding()  # type: ignore[attr-defined]
    good = manager.start_tree(skill("t:Scripted", tag="ok"))
    manager.run_until_done(good)
    assert bad.status is Status.FAILURE and isinstance(bad.error, RuntimeError)
    failure = bad.failure()
    assert failure is not None and failure.message == "ticking the tree raised RuntimeError: recorder bug"
    assert good.status is Status.SUCCESS


def test_two_worlds_and_managers_side_by_side() -> None:
    worlds = [WorldModel.from_scene(str(KITTING_LAB), ontologies=[str(COMMON)]) for _ in range(2)]
    managers = [SkillManager(w, "arm", robot=":robot", clock=SimClock()) for w in worlds]
    for m in managers:
        m.load(COMMON_SKILLS)
    pick = skill("common:WmPick", gripper=":gripper", location=":pallet")
    runs = [managers[0].start_tree(pick), managers[1].start_tree(sequence(skill("common:Wait", duration=0.5), pick))]
    managers[0].tick_once()
    assert worlds[0].parent_of(":alternator_1") == LAB + "gripper"
    assert worlds[1].parent_of(":alternator_1") == LAB + "pallet"  # the other world is untouched
    assert managers[1].clock.now() == 0.0
    managers[1].run_until_done(runs[1])
    assert worlds[1].parent_of(":alternator_1") == LAB + "gripper"
    assert managers[0].clock.now() == pytest.approx(1 / 50)


# -- the blocking contract ---------------------------------------------------------------------
class Gated(Skill):
    """A blocking skill whose ``tick`` waits until the test opens its gate (``blocking = True``:
    the tick runs in a worker thread). ``entered`` is set once a worker is inside ``tick``,
    ``workers`` lists the threads that ran it."""

    description = T + "Sleepy"
    blocking = True
    gate: ClassVar[threading.Event]
    entered: ClassVar[threading.Event]
    workers: ClassVar[list[threading.Thread]]

    def tick(self) -> Any:
        type(self).workers.append(threading.current_thread())
        type(self).entered.set()
        if not type(self).gate.wait(timeout=30):
            return self.failure("the test never opened the gate")
        return self.success("through the gate")


@pytest.fixture
def gated() -> type[Gated]:
    """A fresh :class:`Gated` (its events and threads belong to one test)."""
    return type("Gated", (Gated,), {"gate": threading.Event(), "entered": threading.Event(), "workers": []})


def test_a_blocking_skill_does_not_stall_other_trees(world: WorldModel, script: Script, gated: type[Gated]) -> None:
    """While the gated skill's worker is blocked in ``tick``, every manager tick still ticks
    both trees: the other tree runs on, the blocked one reads RUNNING and waits for its worker."""
    manager = SkillManager(world, "arm", clock=SimClock(), rate_hz=10.0)
    manager.load([*make_skills(script), gated])  # the gated skill replaces t:Sleepy
    script.plan("fast", "R")
    slow = manager.start_tree(skill("t:Sleepy", tag="slow"), name="slow")
    fast = manager.start_tree(skill("t:Scripted", tag="fast"), name="fast")
    manager.tick_once()  # starts the worker
    assert gated.entered.wait(timeout=30)
    for _ in range(5):
        manager.tick_once()
    assert script.ticks["fast"] == 6 and fast.ticks == 6  # not stalled by the blocked worker
    assert slow.ticks == 6 and slow.status is Status.RUNNING and len(gated.workers) == 1  # one tick, still inside
    gated.gate.set()
    gated.workers[0].join(timeout=30)
    assert not gated.workers[0].is_alive()
    manager.tick_once()  # collects the worker's outcome
    assert slow.status is Status.SUCCESS and len(gated.workers) == 1
    assert fast.status is Status.RUNNING and script.ticks["fast"] == 7
    manager.preempt(fast)
    manager.tick_once()
    assert fast.status is Status.FAILURE


def test_a_blocking_skill_under_the_manager_loop(world: WorldModel, script: Script, gated: type[Gated]) -> None:
    """The same with the manager's own loop (wall clock, background thread): the other tree is
    ticked while the worker is blocked; the blocked tree ends once its gate opens."""
    manager = SkillManager(world, "arm", clock=WallClock(), rate_hz=100.0)
    manager.load([*make_skills(script), gated])
    script.plan("fast", "R")
    ticked_while_blocked = threading.Event()
    script.on_tick = lambda tag, i: ticked_while_blocked.set() if gated.entered.is_set() and i >= 1 else None
    slow = manager.start_tree(skill("t:Sleepy", tag="slow"), name="slow")
    fast = manager.start_tree(skill("t:Scripted", tag="fast"), name="fast")
    manager.start()
    try:
        assert gated.entered.wait(timeout=30)
        fast_ticks = script.ticks["fast"]
        ticked_while_blocked.clear()
        assert ticked_while_blocked.wait(timeout=30)  # the fast tree went on while the worker was blocked
        assert script.ticks["fast"] > fast_ticks and slow.status is Status.RUNNING
        gated.gate.set()
        assert slow.wait(timeout=30) is Status.SUCCESS
    finally:
        manager.stop()
    assert fast.status is Status.RUNNING and len(gated.workers) == 1


def test_preempting_a_blocking_skill_asks_its_worker_to_stop(world: WorldModel) -> None:
    started, stopped = threading.Event(), threading.Event()

    class Slow(Skill):
        description = T + "Sleepy"
        blocking = True

        def tick(self) -> Any:
            started.set()
            deadline = threading.Event()
            for _ in range(3000):  # polls the flag, as a blocking skill must; 30 s at most
                if self.preempt_requested:
                    stopped.set()
                    break
                deadline.wait(0.01)
            return self.running()

    manager = SkillManager(world, clock=SimClock())
    manager.load([Slow])
    run = manager.start_tree(skill("t:Sleepy", tag="s"))
    manager.tick_once()
    assert started.wait(30)
    assert not stopped.is_set()
    manager.preempt(run)
    manager.tick_once()
    assert stopped.wait(30)  # the worker saw preempt_requested
    failure = run.failure()
    assert failure is not None and failure.kind.value == "preempted"
