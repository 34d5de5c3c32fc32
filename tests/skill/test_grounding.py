"""Grounding inferred parameters: found from the conditions, backtracking, failures that name the
condition, re-evaluated at every start, shared between siblings through remaps."""

from __future__ import annotations

from typing import Any

import pytest

from skiros.skill import FailureKind, SimClock, SkillManager, Status, repeat_until, sequence, skill
from skiros.skill.behaviour import SkillRunner
from skiros.skill.description import load_description
from skiros.skill.grounding import ground
from skiros.skill.result import SkillResult
from skiros.world import WorldModel
from tests.skill.conftest import COMMON_SKILLS
from tests.skill.testskills import Script, T, make_skills

C = "http://skiros.dev/ontology/skills/common.owl#"
LAB = "http://skiros.dev/scenes/kitting_lab#"
PALLET, GRIPPER, COMP_A, COMP_B = (LAB + n for n in ("pallet", "gripper", "compartment_a", "compartment_b"))
PARTS = [LAB + n for n in ("alternator_1", "alternator_2", "alternator_3", "compressor_1")]


class Log:
    """A recorder that keeps what it is told."""

    def __init__(self) -> None:
        self.started: list[tuple[str, dict[str, Any]]] = []
        self.finished: list[SkillResult] = []

    def skill_started(self, node: SkillRunner, params: dict[str, Any]) -> None:
        self.started.append((node.skill_name, params))

    def skill_finished(self, node: SkillRunner, result: SkillResult) -> None:
        self.finished.append(result)

    def objects(self, skill_name: str) -> list[str]:
        return [p["object"] for name, p in self.started if name == skill_name]


@pytest.fixture
def log() -> Log:
    return Log()


@pytest.fixture
def arm(world: WorldModel, script: Script, log: Log) -> SkillManager:
    m = SkillManager(world, "arm", robot=":robot", clock=SimClock(), recorder=log)
    m.load([*COMMON_SKILLS, *make_skills(script)])
    return m


def paint(world: WorldModel, **colours: str) -> None:
    with world.transaction() as tx:
        for part, colour in colours.items():
            tx.set_property(LAB + part, T + "paint", colour)


def test_inferred_parameters_are_found(world: WorldModel) -> None:
    pick = load_description(world.ontology, C + "WmPick")
    g = ground(pick, world, {"gripper": GRIPPER})
    assert g.params == {"gripper": GRIPPER, "object": PARTS[0], "location": PALLET}
    assert g.failure is None and g.tried == 2
    # a given value is kept, and the rest follows from it
    g = ground(pick, world, {"gripper": GRIPPER, "object": PARTS[2]})
    assert g.params == {"gripper": GRIPPER, "object": PARTS[2], "location": PALLET}
    # the location given: the object comes from it
    g = ground(pick, world, {"gripper": GRIPPER, "location": PALLET})
    assert g.params is not None and g.params["object"] == PARTS[0]


def test_grounding_backtracks_to_the_second_candidate(world: WorldModel) -> None:
    paint(world, alternator_1="blue", alternator_2="red")
    red = load_description(world.ontology, T + "PickRed")
    g = ground(red, world, {"location": PALLET})
    assert g.params == {"location": PALLET, "object": PARTS[1]}
    assert g.tried == 2  # alternator_1 is in the location but blue: rejected by the second condition


def test_backtracking_in_a_run(arm: SkillManager, world: WorldModel, script: Script) -> None:
    paint(world, alternator_1="blue", alternator_2="green", alternator_3="red")
    run = arm.run(skill("t:PickRed", location=":pallet"))
    assert run.status is Status.SUCCESS
    assert script.events == [("pick_red", PARTS[2])]


def test_no_candidate_in_the_location_names_that_condition(arm: SkillManager, world: WorldModel) -> None:
    red = load_description(world.ontology, T + "PickRed")
    g = ground(red, world, {"location": COMP_A})
    assert g.params is None
    assert g.failure is not None and g.failure.condition is red.preconditions[0]
    assert g.message == (
        "no values for object satisfy the pre-conditions: "
        "no candidate for 'object' such that the part is in the location (location = :compartment_a)"
    )
    assert g.failure.elements == (COMP_A,)

    run = arm.run(skill("t:PickRed", location=":compartment_a"))
    assert run.status is Status.FAILURE
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.PRECONDITION
    assert failure.condition is not None and failure.condition.iri == T + "PickRed_in_location"
    assert failure.elements == (COMP_A,)
    assert failure.params == {"location": COMP_A}


def test_no_candidate_of_the_right_colour_names_the_colour(world: WorldModel) -> None:
    paint(world, alternator_1="blue", alternator_2="blue", alternator_3="blue", compressor_1="blue")
    red = load_description(world.ontology, T + "PickRed")
    g = ground(red, world, {"location": PALLET})
    assert g.params is None and g.tried == 4
    assert g.failure is not None and g.failure.condition is red.preconditions[1]
    assert g.failure.elements == tuple(PARTS)  # every candidate it rejected, not only the last one tried
    colour = red.preconditions[1].describe()
    assert g.message == (
        f"no values for object satisfy the pre-conditions: no candidate for 'object' such that {colour}: tried "
        ":alternator_1, :alternator_2, :alternator_3, :compressor_1 (the last: :compressor_1 t:paint is 'blue', "
        "expected = 'red')"
    )


def test_given_values_that_break_a_precondition(arm: SkillManager, world: WorldModel) -> None:
    with world.transaction() as tx:
        tx.reparent(PARTS[3], GRIPPER)
    run = arm.run(skill("common:WmPick", gripper=":gripper", location=":pallet"))
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.PRECONDITION
    assert failure.condition is not None and failure.condition.label == "the gripper holds no part"
    assert failure.elements == (GRIPPER, PARTS[3])
    assert "expected none, found :compressor_1" in failure.message


def test_precondition_on_an_optional_parameter_left_unset(arm: SkillManager) -> None:
    run = arm.run(skill("t:NeedsNote"))
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.PRECONDITION
    assert failure.message == "parameter 'note' is not specified"
    assert arm.run(skill("t:NeedsNote", note="hi")).status is Status.SUCCESS


def test_inferred_parameters_are_inferred_again_at_every_start(arm: SkillManager, log: Log) -> None:
    tree = repeat_until(
        sequence(
            skill("common:WmPick", gripper=":gripper", location=":pallet", remap={"object": "part"}),
            skill("common:WmPlace", gripper=":gripper", target=":compartment_b", remap={"object": "part"}),
        ),
        until="failure",
    )
    run = arm.run(tree, {"part": None})
    assert run.status is Status.SUCCESS
    assert log.objects("common:WmPick") == PARTS  # a different part each time, in world order
    assert log.objects("common:WmPlace") == PARTS
    assert arm.wm.children_of(COMP_B) == PARTS
    last = log.finished[-1]
    assert last.skill == "common:WmPick" and last.kind is FailureKind.PRECONDITION


def test_the_same_tree_run_twice_infers_afresh(arm: SkillManager, log: Log) -> None:
    tree = sequence(
        skill("common:WmPick", gripper=":gripper", location=":pallet", remap={"object": "part"}),
        skill("common:WmPlace", gripper=":gripper", target=":compartment_a", remap={"object": "part"}),
    )
    first = arm.run(tree, {"part": None})
    second = arm.run(tree, {"part": None})
    assert (first.status, second.status) == (Status.SUCCESS, Status.SUCCESS)
    assert first.scope.values["part"] == PARTS[0] and second.scope.values["part"] == PARTS[1]
    assert log.objects("common:WmPick") == PARTS[:2]


def test_siblings_share_values_through_remaps(arm: SkillManager, log: Log) -> None:
    # Lazy needs its object; it gets the one the pick inferred, through the scope key "part"
    tree = sequence(
        skill("common:WmPick", gripper=":gripper", location=":pallet", remap={"object": "part"}),
        skill("t:Lazy", gripper=":gripper", remap={"object": "part"}),
    )
    run = arm.run(tree, {"part": None})
    assert run.status is Status.SUCCESS
    assert log.started[1] == ("t:Lazy", {"gripper": GRIPPER, "object": PARTS[0]})
    assert run.scope.values == {"part": PARTS[0]}


def test_a_value_given_to_the_scope_is_used_not_inferred(arm: SkillManager, log: Log) -> None:
    tree = repeat_until(
        skill("common:WmPick", gripper=":gripper", remap={"object": "part"}),
        until="failure",
        max_repeats=3,
    )
    run = arm.run(tree, {"part": ":alternator_3"})
    # the first run picks the given part; the second is refused: the gripper is full
    assert log.objects("common:WmPick") == [PARTS[2]]
    assert run.status is Status.SUCCESS
    assert arm.wm.parent_of(PARTS[2]) == GRIPPER


def _description(*conditions: Any) -> Any:
    from skiros.skill.description import ParameterSpec, ParameterUsage, SkillDescription

    specs = {
        "a": ParameterSpec("a", "http://skiros.dev/ontology/skiros.owl#SpatialThing", ParameterUsage.REQUIRED),
        "b": ParameterSpec("b", "http://skiros.dev/ontology/skiros.owl#SpatialThing", ParameterUsage.REQUIRED),
        "x": ParameterSpec("x", "http://skiros.dev/ontology/skiros.owl#SpatialThing", ParameterUsage.INFERRED),
    }
    return SkillDescription("urn:test#Joined", "joined", parameters=specs, preconditions=conditions)


def test_proposals_with_nothing_in_common_name_both_conditions(world: WorldModel) -> None:
    """The "no door joins the two rooms" case: each condition proposes candidates, none is in both."""
    from skiros.skill.conditions import RelationCondition

    contain = "http://skiros.dev/ontology/skiros.owl#contain"
    in_a = RelationCondition("a", contain, "x", label="x is in a")
    in_b = RelationCondition("b", contain, "x", label="x is in b")
    g = ground(_description(in_a, in_b), world, {"a": PALLET, "b": LAB + "kitting_box"})
    assert g.params is None and g.failure is not None and g.failure.condition is in_b
    assert g.message == (
        "no values for x satisfy the pre-conditions: no candidate for 'x' meets all of: x is in a (:alternator_1, "
        ":alternator_2, :alternator_3, :compressor_1); x is in b (:compartment_a, :compartment_b, :compartment_c, "
        ":compartment_d) — no element is in every list (a = :pallet, b = :kitting_box)"
    )
    assert g.failure.elements == (PALLET, LAB + "kitting_box")


def test_candidates_rejected_by_a_later_condition_name_it_and_every_candidate(world: WorldModel) -> None:
    from skiros.skill.conditions import RelationCondition

    contain = "http://skiros.dev/ontology/skiros.owl#contain"
    in_a = RelationCondition("a", contain, "x", label="x is in a")
    in_b = RelationCondition("b", contain, "x", label="x is in b")
    g = ground(_description(in_a, in_b), world, {"a": PALLET, "b": GRIPPER})  # the gripper holds nothing
    assert g.failure is not None and g.failure.condition is in_b
    assert g.message.endswith("no candidate for 'x' such that x is in b (b = :gripper)")
    not_in_a = RelationCondition("a", contain, "x", holds=False, label="x is not in a")  # proposes nothing: tried
    g = ground(_description(in_a, not_in_a), world, {"a": PALLET, "b": GRIPPER})
    assert g.failure is not None and g.failure.condition is not_in_a and g.tried == 4
    assert "no candidate for 'x' such that x is not in a (a = :pallet): tried :alternator_1, :alternator_2, " in (
        g.message
    )
