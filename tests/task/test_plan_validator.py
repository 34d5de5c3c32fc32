"""The plan validator: it agrees with unified-planning's on valid and broken plans, evaluates
quantifiers as queries (a goal of seven ``some:`` variables is checked, not enumerated), and
counts inside the planning timeout."""

from __future__ import annotations

import time
from typing import Any

import pytest

from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.task.planning.domain import planning_skills
from skiros.task.planning.goal import goal_holds, parse_goal, resolve_goal
from skiros.task.planning.model import read_problem
from skiros.task.planning.pddl import PlanningProblem, build_problem
from skiros.task.planning.planner import Planner, PlanStatus
from skiros.task.planning.state import DeadlineExceeded, Evaluator, State
from skiros.task.planning.validator import Step, validate
from tests.task.test_plan_execution import ALL_PARTS, make_tm

#: the kit's four compartments each hold some part, and some part is still on the pallet: seven
#: variables joined through their facts (unified-planning's validator expands every combination)
SEVEN_VARIABLES = {
    "some": {
        "c1": "kit:KitCompartment",
        "c2": "kit:KitCompartment",
        "p1": "skiros:Part",
        "p2": "skiros:Part",
        "p3": "skiros:Part",
        "p4": "skiros:Part",
        "p5": "skiros:Part",
    },
    "all": [
        {"relation": "skiros:contain", "subject": ":kitting_box", "object": "$c1"},
        {"relation": "skiros:contain", "subject": ":kitting_box", "object": "$c2"},
        {"relation": "skiros:contain", "subject": "$c1", "object": "$p1"},
        {"relation": "skiros:contain", "subject": "$c2", "object": "$p2"},
        {"relation": "skiros:contain", "subject": ":compartment_c", "object": "$p3"},
        {"relation": "skiros:contain", "subject": ":compartment_d", "object": "$p4"},
        {"relation": "skiros:contain", "subject": ":pallet", "object": "$p5"},
        {"not": {"relation": "skiros:contain", "subject": ":compartment_c", "object": "$p1"}},
    ],
}


def problem_of(goal: Any) -> tuple[Any, PlanningProblem]:
    tm = make_tm([WmPick, WmPlace])
    skills = planning_skills(tm.skills(), tm.wm.ontology)
    return tm, build_problem(tm.wm, skills, resolve_goal(parse_goal(goal), tm.wm))


def up_says_valid(pp: PlanningProblem, steps: list[Step]) -> bool:
    from unified_planning.plans import ActionInstance, SequentialPlan

    problem = pp.problem
    actions = []
    for name, args in steps:
        objects = tuple(problem.object(a) for a in args)
        actions.append(ActionInstance(problem.action(name), objects))
    with problem.environment.factory.PlanValidator(name="sequential_plan_validator") as validator:
        return validator.validate(problem, SequentialPlan(actions, environment=problem.environment)).status.name == (
            "VALID"
        )


def test_the_model_is_the_unified_planning_problem_read_back() -> None:
    _tm, pp = problem_of([*ALL_PARTS, {"not": SEVEN_VARIABLES}])
    read = read_problem(pp.problem)
    mine = pp.model
    assert read.objects == mine.objects and read.types == mine.types and read.fluents == mine.fluents
    assert read.init == mine.init and len(mine.init) == pp.facts
    assert str(read.goal) == str(mine.goal)
    assert {n: str(s.precondition) for n, s in read.schemas.items()} == {
        n: str(s.precondition) for n, s in mine.schemas.items()
    }
    assert {n: s.effects for n, s in read.schemas.items()}.keys() == mine.schemas.keys()


def test_the_validator_agrees_with_unified_planning_on_valid_and_broken_plans() -> None:
    _tm, pp = problem_of(ALL_PARTS)
    result = Planner("fast-downward", timeout=30).solve(pp)
    assert result.ok and result.validated
    plan = result.actions
    broken = {
        "valid": plan,
        "a step missing": plan[:2] + plan[3:],
        "two steps swapped": [plan[1], plan[0], *plan[2:]],
        "the goal not reached": plan[:-1],
        "a wrong object type": [(plan[0][0], (plan[0][1][0], "compartment_a", plan[0][1][2])), *plan[1:]],
        "an unknown action": [("fly", ("gripper",)), *plan],
        "a pick with the gripper full": [plan[0], plan[0], *plan[1:]],
    }
    for what, steps in broken.items():
        verdict = validate(pp.model, steps)
        assert verdict.valid == (what == "valid"), (what, verdict)
        if what not in ("an unknown action", "a wrong object type"):  # unified-planning refuses to build those
            assert up_says_valid(pp, steps) == verdict.valid, what
        if not verdict.valid:
            assert verdict.reason, what
    assert "precondition is false" in validate(pp.model, broken["two steps swapped"]).reason
    assert "goal does not hold" in validate(pp.model, broken["the goal not reached"]).reason


def test_a_goal_of_seven_variables_is_planned_validated_and_reached() -> None:
    tm, pp = problem_of(SEVEN_VARIABLES)
    result = Planner("fast-downward", timeout=20).solve(pp)
    assert result.status is PlanStatus.SOLVED and result.validated, result.message
    # the goal is a join over the facts, not the 10^7 combinations of its variables' classes
    state = State(pp.model.init)
    evaluator = Evaluator(pp.model, state)
    for name, args in result.actions:
        schema = pp.model.schemas[name]
        env = dict(zip(schema.parameters, args, strict=True))
        for e in schema.effects:
            (state.add if e.value else state.remove)(e.atom.ground(env))
    assert evaluator.holds(pp.model.goal) and evaluator._nodes < 1000
    handle = tm.achieve(SEVEN_VARIABLES)
    assert handle.ok, handle.result
    assert goal_holds(resolve_goal(parse_goal(SEVEN_VARIABLES), tm.wm), tm.wm)


def test_validation_past_its_deadline_is_a_timeout(monkeypatch: pytest.MonkeyPatch) -> None:
    from skiros.task.planning import planner as planner_module

    _tm, pp = problem_of(SEVEN_VARIABLES)
    with pytest.raises(DeadlineExceeded):  # evaluating a quantifier looks at the clock first
        Evaluator(pp.model, State(pp.model.init), deadline=time.perf_counter() - 1).holds(pp.model.goal)

    def too_slow(*_args: Any, **_kwargs: Any) -> Any:
        raise DeadlineExceeded()

    monkeypatch.setattr(planner_module, "validate", too_slow)
    _tm, pp = problem_of(ALL_PARTS)
    result = Planner("fast-downward", timeout=30).solve(pp)
    assert result.status is PlanStatus.TIMEOUT and not result.steps
    assert "validating its plan did not end in time" in result.message


def test_miniscoping_splits_an_existential_into_its_independent_parts() -> None:
    import random

    from skiros.task.planning.model import And, Not, Quantified, miniscoped
    from skiros.task.planning.pddl_text import pddl_text

    _tm, pp = problem_of(SEVEN_VARIABLES)
    goal = pp.model.goal
    split = miniscoped(goal)
    assert isinstance(split, And) and len(split.operands) == 5
    assert sorted(len(q.variables) for q in split.operands if isinstance(q, Quantified)) == [1, 1, 1, 2, 2]
    rng = random.Random(0)
    facts = sorted(pp.model.init)
    parts = [o for o in pp.model.objects_of("part")]
    places = [o for o in pp.model.objects_of("container")]
    for _ in range(30):  # the same truth value in random states
        state = {f for f in facts if rng.random() < 0.7}
        state |= {("contain", rng.choice(places), rng.choice(parts)) for _ in range(rng.randint(0, 6))}
        evaluator = Evaluator(pp.model, State(state))
        assert evaluator.holds(goal) == evaluator.holds(split) == evaluator.holds(Not(Not(split)))
    # Fast Downward gets each part as a derived predicate; the export keeps the goal as written
    assert pddl_text(pp.model, split_goal=True).domain.count("(:derived") == 5
    assert "(:derived" not in pddl_text(pp.model).domain
