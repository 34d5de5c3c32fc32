"""Relevance analysis and symmetry: the sub-problems Fast Downward plans for first are small,
their plans are plans of the whole problem (checked with unified-planning's validator), a
sub-problem without a plan sends the planner on to a larger one, and the plans reach their
goals when they run."""

from __future__ import annotations

import itertools
import random
from typing import Any

import pytest

from benchmarks.planning import generate_world
from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.task.planning.domain import planning_skills
from skiros.task.planning.executor import GoalStatus
from skiros.task.planning.goal import goal_holds, parse_goal, resolve_goal
from skiros.task.planning.pddl import PlanningDomain, PlanningProblem, build_problem
from skiros.task.planning.planner import Planner, PlanStatus
from skiros.task.planning.relevance import Restriction, full, restrictions
from skiros.world import WorldModel
from tests.task.test_plan_execution import make_tm, make_world
from tests.task.test_plan_validator import up_says_valid


def problem(wm: WorldModel, goal: Any) -> PlanningProblem:
    tm = make_tm([WmPick, WmPlace], wm)
    return build_problem(wm, planning_skills(tm.skills(), wm.ontology), resolve_goal(parse_goal(goal), wm))


def in_compartment(compartment: str, part: str) -> dict[str, str]:
    return {"relation": "skiros:contain", "subject": compartment, "object": part}


def test_the_first_sub_problem_holds_the_instances_the_goal_needs() -> None:
    world = generate_world(12)
    pp = build_problem(world.wm, world.skills, world.goal)
    first = next(restrictions(pp.model))
    # a pick from its pallet and a place into its compartment per part, of the 12 × 7 × 2 there are
    assert first.instances == 24
    assert {args[2] for args in first.allowed["wmpick"]} == {"pallet"}
    goal_places = {(f"part_{i}", f"compartment_{'abcd'[i % 4]}") for i in range(12)}
    assert {(args[1], args[2]) for args in first.allowed["wmplace"]} == goal_places
    # the kitting box's compartments are in the box: a fact no condition reads
    assert not any(f[1] == "kitting_box" for f in first.facts)
    assert any(f == ("contain", "kitting_box", "compartment_a") for f in pp.model.init)
    result = Planner("fast-downward", timeout=30).solve(pp)
    assert result.ok and result.instances == 24 and result.notes == []
    assert up_says_valid(pp, result.actions)  # valid in the whole problem


def test_the_sub_problems_grow_to_the_whole_problem() -> None:
    world = generate_world(6)
    pp = build_problem(world.wm, world.skills, world.goal)
    levels = list(restrictions(pp.model))
    assert [r.level for r in levels][-1] == "full" and levels[-1].allowed is None
    for smaller, larger in itertools.pairwise(levels):
        assert smaller.objects <= larger.objects and smaller.facts <= larger.facts
        if larger.allowed is not None:
            assert all(smaller.allowed[a] <= larger.allowed[a] for a in smaller.allowed)
    assert full(pp.model).facts <= pp.model.init


def test_interchangeable_parts_are_represented_by_a_few() -> None:
    wm = make_world()
    with wm.transaction() as tx:
        for i in range(100):  # announced by logistics: all alike, on the pallet
            tx.add_element("kit:Alternator", id=f":announced_{i}", parent=":pallet")
    goal = [
        {"some": {"a": "kit:Alternator"}, "all": [in_compartment(":compartment_a", "$a")]},
        {"some": {"b": "kit:Alternator"}, "all": [in_compartment(":compartment_b", "$b")]},
    ]
    pp = problem(wm, goal)
    first = next(restrictions(pp.model))
    alternators = {o for o in first.objects if o.startswith(("announced", "alternator"))}
    assert len(alternators) == 2 and first.level == "relevant, with symmetry"
    assert len(pp.model.objects_of("alternator")) == 103  # the whole problem has them all
    result = Planner("fast-downward", timeout=30).solve(pp)
    assert result.ok and len(result.steps) == 4 and up_says_valid(pp, result.actions)
    handle = make_tm([WmPick, WmPlace], wm).achieve(goal)
    assert handle.ok and goal_holds(resolve_goal(parse_goal(goal), wm), wm)


def test_a_forall_goal_keeps_every_object_it_ranges_over() -> None:
    wm = make_world()
    with wm.transaction() as tx:
        for i in range(5):
            tx.add_element("kit:Compressor", id=f":compressor_x{i}", parent=":pallet")
    goal = {"forall": {"c": "kit:Compressor"}, "all": [in_compartment(":compartment_b", "$c")]}
    pp = problem(wm, goal)
    first = next(restrictions(pp.model))
    assert {o for o in first.objects if o.startswith("compressor")} == {
        "compressor_1",
        *(f"compressor_x{i}" for i in range(5)),
    }
    result = Planner("fast-downward", timeout=30).solve(pp)
    assert result.ok and len(result.steps) == 12 and result.notes == [] and up_says_valid(pp, result.actions)


def test_a_part_already_in_the_gripper_is_put_down_first() -> None:
    wm = make_world()
    with wm.transaction() as tx:
        tx.reparent(":compressor_1", ":gripper")
    goal = in_compartment(":compartment_a", ":alternator_1")
    pp = problem(wm, goal)
    result = Planner("fast-downward", timeout=30).solve(pp)
    assert result.ok and result.notes == [] and result.instances is not None, result
    assert [a for a, _ in result.actions] == ["wmplace", "wmpick", "wmplace"]
    assert up_says_valid(pp, result.actions)


def test_a_sub_problem_without_a_plan_sends_the_planner_on(monkeypatch: pytest.MonkeyPatch) -> None:
    from skiros.task.planning import planner as planner_module

    def starved(model: Any, deadline: float | None = None) -> Any:
        yield Restriction(
            "starved", {name: frozenset() for name in model.schemas}, frozenset(model.objects), model.init
        )
        yield from restrictions(model, deadline)

    monkeypatch.setattr(planner_module, "restrictions", starved)
    world = generate_world(4)
    pp = build_problem(world.wm, world.skills, world.goal)
    result = Planner("fast-downward", timeout=30).solve(pp)
    assert result.ok and result.notes and result.notes[0].startswith("starved: no plan")
    assert result.restriction.startswith("relevant") and up_says_valid(pp, result.actions)


def test_an_unreachable_goal_is_proved_on_the_whole_problem() -> None:
    pp = problem(make_world(), in_compartment(":compartment_a", ":kitting_box"))
    result = Planner("fast-downward", timeout=30).solve(pp)
    assert result.status is PlanStatus.UNSOLVABLE and "no plan" in result.message
    assert result.notes  # the smaller sub-problems were tried first


@pytest.mark.parametrize("seed", range(6))
def test_random_worlds_and_goals_plan_as_the_whole_problem_does(seed: int) -> None:
    """Parts scattered over the containers (one maybe in the gripper), goals mixing facts,
    negations and some: — a plan from the sub-problems exists exactly when one exists for the
    whole problem, and it is valid there."""
    rng = random.Random(seed)
    wm = make_world()
    containers = [":pallet", ":compartment_a", ":compartment_b", ":compartment_c", ":compartment_d"]
    parts = [wm.ns.compact(p) for p in sorted(wm.instances_of("skiros:Part"))]
    with wm.transaction() as tx:
        for i in range(rng.randint(0, 4)):
            tx.add_element(rng.choice(["kit:Alternator", "kit:Compressor"]), id=f":extra_{i}", parent=":pallet")
        parts = [wm.ns.compact(p) for p in sorted(wm.instances_of("skiros:Part"))]
        for p in parts:
            tx.reparent(p, rng.choice(containers))
        if rng.random() < 0.5:
            tx.reparent(rng.choice(parts), ":gripper")
    goal: list[Any] = []
    for p in rng.sample(parts, 2):
        goal.append(in_compartment(rng.choice(containers[1:]), p))
    goal.append({"not": in_compartment(rng.choice(containers), rng.choice(parts))})
    goal.append(
        {
            "some": {"x": rng.choice(["kit:Alternator", "kit:Compressor"])},
            "all": [in_compartment(":compartment_d", "$x")],
        }
    )
    pp = problem(wm, goal)
    ours = Planner("fast-downward", timeout=30).solve(pp)
    whole = Planner("fast-downward", timeout=30, search="astar(blind())").solve(pp)  # no sub-problems
    assert ours.status is whole.status, (ours, whole)
    if ours.ok:
        assert up_says_valid(pp, ours.actions)
        handle = make_tm([WmPick, WmPlace], wm).achieve(goal)
        assert handle.status is GoalStatus.REACHED, handle.result


def test_the_domain_is_kept_between_re_plans() -> None:
    wm = make_world()
    tm = make_tm([WmPick, WmPlace], wm)
    goal = resolve_goal(parse_goal(in_compartment(":compartment_a", ":alternator_1")), wm)
    domain = PlanningDomain(planning_skills(tm.skills(), wm.ontology), goal)
    first = domain.problem(wm)
    with wm.transaction() as tx:
        tx.add_element("kit:Alternator", id=":part", parent=":pallet")  # its name is a type's name
        tx.reparent(":alternator_2", ":compartment_b")
    again = domain.problem(wm)
    assert again.model.schemas["wmpick"] is first.model.schemas["wmpick"]  # read once
    assert again.objects["alternator_1"] == first.objects["alternator_1"]
    assert "part" in again.model.types and again.objects["part_2"] == wm.iri(":part")
    assert ("contain", "compartment_b", "alternator_2") in again.model.init
    assert ("contain", "compartment_b", "alternator_2") not in first.model.init
    result = Planner("fast-downward", timeout=30).solve(again)
    assert result.ok and up_says_valid(again, result.actions)
