"""PDDL from the ontology: the domain from skill descriptions, the problem from the world
model; the export parses back with unified-planning's reader and plans the same."""

from __future__ import annotations

from pathlib import Path

import pytest
from unified_planning.io import PDDLReader

from skills.common.basic import Wait
from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.task import TaskManager
from skiros.task.planning.domain import planning_skills
from skiros.task.planning.goal import parse_goal, resolve_goal
from skiros.task.planning.pddl import build_problem
from skiros.task.planning.planner import Planner, PlanStatus
from tests.task.conftest import TASKS
from tests.task.test_plan_execution import ALL_PARTS, make_tm


def wm_goal_problem():
    tm, task = TaskManager.from_task_file(TASKS / "wm_goal.yaml", trace=False)
    problem, _result = tm.plan(task)
    return tm, problem


def test_the_domain_comes_from_the_skill_descriptions() -> None:
    tm = make_tm([WmPick, WmPlace, Wait])
    skills = planning_skills(tm.skills(), tm.wm.ontology)
    assert sorted(skills.skills) == ["wmpick", "wmplace"]
    assert skills.excluded == {tm.wm.iri("common:Wait"): "marked skiros:availableForPlanning false"}
    pp = build_problem(tm.wm, skills, resolve_goal(parse_goal(ALL_PARTS), tm.wm))
    pick = pp.problem.action("wmpick")
    assert [(p.name, p.type.name) for p in pick.parameters] == [
        ("gripper", "gripper_type"),
        ("object", "part"),
        ("location", "container"),
    ]
    pre = [str(c) for c in pick.preconditions]
    assert pre == [
        "(not Exists (part - physicalobject v1) contain(gripper, v1))",
        "contain(location, object)",
        "(not reserved_by_another_robot(object))",  # the pick reserves its part (skiros:parameterReserved)
    ]
    effects = sorted(str(e) for e in pick.effects)
    assert effects == ["contain(gripper, object) := true", "contain(location, object) := false"]
    # the OWL class hierarchy is the type tree
    part = next(t for t in pp.problem.user_types if t.name == "alternator")
    assert part.father.name == "part" and part.father.father.name == "physicalobject"
    # the hold-condition is kept for monitoring, not modelled
    assert [c.describe() for c in pp.holdconditions["wmpick"]] == ["the part is still a part"]


def test_the_problem_comes_from_the_world_model() -> None:
    tm = make_tm([WmPick, WmPlace])
    wm = tm.wm
    skills = planning_skills(tm.skills(), wm.ontology)
    with wm.transaction() as tx:
        tx.reparent(":compressor_1", ":compartment_c")
    pp = build_problem(wm, skills, resolve_goal(parse_goal(ALL_PARTS), wm))
    true = {str(f) for f, v in pp.problem.explicit_initial_values.items() if v.is_true()}
    assert "contain(pallet, alternator_1)" in true and "contain(compartment_c, compressor_1)" in true
    assert "contain(pallet, compressor_1)" not in true
    assert pp.facts == len(true)
    assert pp.objects["alternator_1"] == wm.iri(":alternator_1")
    assert {str(g) for g in pp.problem.goals} == {
        "(contain(compartment_a, alternator_1) and contain(compartment_a, alternator_2) and "
        "contain(compartment_b, alternator_3) and contain(compartment_b, compressor_1))"
    }


def test_the_pddl_export_parses_back_and_plans_the_same(tmp_path: Path) -> None:
    _tm, pp = wm_goal_problem()
    domain, problem = pp.write_pddl(tmp_path / "pddl")
    text = domain.read_text()
    assert "(:action wmpick" in text and "(exists (?v1 - part)" in text
    parsed = PDDLReader().parse_problem(str(domain), str(problem))
    assert sorted(a.name for a in parsed.actions) == ["wmpick", "wmplace"]
    assert sorted(o.name for o in parsed.all_objects) == sorted(o.name for o in pp.problem.all_objects)
    assert len(parsed.explicit_initial_values) == pp.facts
    with parsed.environment.factory.OneshotPlanner(
        name="fast-downward", params={"fast_downward_translate_options": ["--invariant-generation-max-candidates", "0"]}
    ) as planner:
        result = planner.solve(parsed, timeout=20)
    assert result.plan is not None and len(result.plan.actions) == 4
    with parsed.environment.factory.PlanValidator(name="sequential_plan_validator") as validator:
        assert validator.validate(parsed, result.plan).status.name == "VALID"


def skiros(*args: str) -> int:
    """Run ``skiros ARGS`` in-process; the exit code."""
    from skiros.cli import main

    try:
        main(list(args))
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def test_skiros_pddl_and_plan_commands(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "exported"
    assert skiros("pddl", str(TASKS / "wm_goal.yaml"), "--out", str(out)) == 0
    assert (out / "domain.pddl").exists() and (out / "problem.pddl").exists()
    PDDLReader().parse_problem(str(out / "domain.pddl"), str(out / "problem.pddl"))
    capsys.readouterr()
    assert skiros("plan", str(TASKS / "wm_goal.yaml"), "--planner", "pyperplan") == 0
    printed = capsys.readouterr().out
    assert "common:WmPick" in printed and "common:WmPlace" in printed and "4 step(s)" in printed
    assert "pyperplan" in printed


def test_plan_exits_1_without_a_plan(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = (
        (TASKS / "wm_goal.yaml")
        .read_text()
        .replace(
            '{relation: skiros:contain, subject: ":compartment_b", object: ":compressor_1"}',
            '{relation: skiros:contain, subject: ":compartment_b", object: ":kitting_box"}',
        )
    )
    bad = tmp_path / "unreachable.yaml"
    bad.write_text(text)
    assert skiros("plan", str(bad)) == 1
    printed = capsys.readouterr().out
    assert "no plan (unsolvable)" in printed and "fast-downward" in printed


def test_a_missing_or_crashing_planner_is_a_typed_failure_naming_it() -> None:
    from skiros.task.planning.planner import PlannerCrashed, PlannerMissing

    _tm, pp = wm_goal_problem()
    with pytest.raises(PlannerMissing, match="planner enhsp: not installed"):
        Planner("enhsp").solve(pp)
    with pytest.raises(PlannerCrashed, match="planner fast-downward"):
        Planner("fast-downward", params={"fast_downward_search_config": "no_such_search()"}).solve(pp)
    with pytest.raises(ValueError, match="timeout"):
        Planner("auto", timeout=0)


def test_an_unsolvable_problem_is_reported_within_the_timeout() -> None:
    tm = make_tm([WmPick, WmPlace])
    goal = [{"relation": "skiros:contain", "subject": ":compartment_a", "object": ":kitting_box"}]
    pp = build_problem(tm.wm, planning_skills(tm.skills(), tm.wm.ontology), resolve_goal(parse_goal(goal), tm.wm))
    for name in ("fast-downward", "pyperplan"):
        result = Planner(name, timeout=20).solve(pp)
        assert result.status is PlanStatus.UNSOLVABLE and result.steps == [] and name in result.message


def test_quantified_and_disjunctive_goals_export_parse_back_and_plan_with_both_planners(tmp_path: Path) -> None:
    tm = make_tm([WmPick, WmPlace])
    goal = [
        {
            "forall": {"c": "kit:Compressor"},
            "all": [{"relation": "skiros:contain", "subject": ":compartment_b", "object": "$c"}],
        },
        {
            "any": [
                {"relation": "skiros:contain", "subject": ":compartment_c", "object": ":alternator_2"},
                {"relation": "skiros:contain", "subject": ":compartment_d", "object": ":alternator_2"},
            ]
        },
        {"not": {"relation": "skiros:contain", "subject": ":pallet", "object": ":alternator_3"}},
    ]
    pp = build_problem(tm.wm, planning_skills(tm.skills(), tm.wm.ontology), resolve_goal(parse_goal(goal), tm.wm))
    domain, problem = pp.write_pddl(tmp_path)
    text = problem.read_text()
    assert "(forall (?c_0 - compressor)" in text and "(or " in text
    parsed = PDDLReader().parse_problem(str(domain), str(problem))
    assert len(parsed.goals) == 1
    for name in ("fast-downward", "pyperplan"):
        result = Planner(name, timeout=30).solve(pp)
        # alternator_3 only has to leave the pallet: held in the gripper is enough (5 steps), placed is 6
        assert result.ok and result.validated and len(result.steps) in (5, 6), (name, result.message)


def test_a_planner_without_its_own_timeout_is_stopped_when_the_time_is_up() -> None:
    import multiprocessing

    from benchmarks.planning import generate_world

    world = generate_world(32)  # minutes for pyperplan's blind search
    pp = build_problem(world.wm, world.skills, world.goal)
    result = Planner("pyperplan", timeout=1.0).solve(pp)
    assert result.status is PlanStatus.TIMEOUT and "pyperplan found no plan in 1 s" in result.message
    assert multiprocessing.active_children() == []  # its process was killed, not left running
