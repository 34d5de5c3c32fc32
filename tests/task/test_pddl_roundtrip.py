"""Property (issue 16 item 1): for any kitting goal, the PDDL export parses back (unified-planning's
reader) to a problem our plan solves — valid there, step for step — and that a planner solves with a
plan of the same length."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from unified_planning.io import PDDLReader
from unified_planning.plans import ActionInstance, SequentialPlan

from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.task.planning.domain import planning_skills
from skiros.task.planning.goal import parse_goal, resolve_goal
from skiros.task.planning.pddl import build_problem
from skiros.task.planning.planner import Planner
from tests.task.test_plan_execution import make_tm

PARTS = [":alternator_1", ":alternator_2", ":alternator_3", ":compressor_1"]
COMPARTMENTS = [":compartment_a", ":compartment_b", ":compartment_c", ":compartment_d"]
TM = make_tm([WmPick, WmPlace])
SKILLS = planning_skills(TM.skills(), TM.wm.ontology)

goals = st.dictionaries(st.sampled_from(PARTS), st.sampled_from(COMPARTMENTS), min_size=1, max_size=3)


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(goal=goals)
def test_the_pddl_export_parses_back_to_a_problem_our_plan_solves(goal: dict[str, str]) -> None:
    facts = [{"relation": "skiros:contain", "subject": c, "object": p} for p, c in goal.items()]
    pp = build_problem(TM.wm, SKILLS, resolve_goal(parse_goal(facts), TM.wm))
    ours = Planner("fast-downward", timeout=30).solve(pp)
    assert ours.ok and len(ours.actions) == 2 * len(goal), ours.message
    with tempfile.TemporaryDirectory() as tmp:
        domain, problem = pp.write_pddl(Path(tmp))
        parsed = PDDLReader().parse_problem(str(domain), str(problem))
    plan = SequentialPlan(
        [ActionInstance(parsed.action(a), tuple(parsed.object(o) for o in args)) for a, args in ours.actions],
        environment=parsed.environment,
    )
    with parsed.environment.factory.PlanValidator(name="sequential_plan_validator") as validator:
        assert validator.validate(parsed, plan).status.name == "VALID"
    with parsed.environment.factory.OneshotPlanner(
        name="fast-downward", params={"fast_downward_translate_options": ["--invariant-generation-max-candidates", "0"]}
    ) as planner:
        theirs = planner.solve(parsed, timeout=30)
    assert theirs.plan is not None and len(theirs.plan.actions) == len(ours.actions)
