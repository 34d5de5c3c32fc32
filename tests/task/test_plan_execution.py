"""Goal requests end to end: plans reach their goals (validated), failures of every typed kind
make the task manager plan again from the world as it is, unreachable goals are reported,
and several skill managers each run their own steps."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.skill import FailureKind, Outcome, SimClock, Skill, SkillManager
from skiros.task import TaskManager
from skiros.task.planning.executor import GoalStatus, PlanningOptions
from skiros.task.planning.goal import goal_holds, parse_goal, resolve_goal
from skiros.task.planning.planner import PlanStatus
from skiros.world import OntologyCatalog, WorldModel
from skiros.world.scene_io import scene_path
from tests.task.conftest import TASKS

SCENE = "http://skiros.dev/scenes/kitting_lab#"

SOME_ALTERNATOR_IN_A = {
    "some": {"alt": "kit:Alternator"},
    "all": [{"relation": "skiros:contain", "subject": ":compartment_a", "object": "$alt"}],
}
#: every part to a given compartment: four picks and four places
ALL_PARTS = [
    {"relation": "skiros:contain", "subject": ":compartment_a", "object": ":alternator_1"},
    {"relation": "skiros:contain", "subject": ":compartment_a", "object": ":alternator_2"},
    {"relation": "skiros:contain", "subject": ":compartment_b", "object": ":alternator_3"},
    {"relation": "skiros:contain", "subject": ":compartment_b", "object": ":compressor_1"},
]


def make_world(extra_ontologies: list[str] = ()) -> WorldModel:
    pm = plugin_manager()
    return WorldModel.from_scene(
        str(scene_path("kitting_lab.ttl")),
        ontologies=[*ontology_files(pm), *extra_ontologies],
        catalog=OntologyCatalog(ontology_dirs(pm)),
    )


def make_tm(skills: list[type], wm: WorldModel | None = None) -> TaskManager:
    wm = wm or make_world()
    manager = SkillManager(wm, "robot", robot=":robot", clock=SimClock())
    manager.load(skills)
    return TaskManager(wm, [manager], trace=False)


def children(wm: WorldModel, element: str) -> list[str]:
    return sorted(wm.ns.compact(c) for c in wm.children_of(element))


# -- plans reach their goals -----------------------------------------------------------------
@pytest.mark.parametrize("planner", ["fast-downward", "pyperplan"])
def test_the_plan_reaches_the_goal_and_was_validated(planner: str) -> None:
    tm = make_tm([WmPick, WmPlace])
    handle = tm.achieve(ALL_PARTS, options=PlanningOptions(planner=planner))
    assert handle.ok and handle.status is GoalStatus.REACHED, handle.result
    attempt = handle.attempts[0]
    assert attempt.plan.planner == planner and attempt.plan.validated and attempt.plan.status is PlanStatus.SOLVED
    assert [s.skill.entry.description.name for s in handle.plan] == ["WmPick", "WmPlace"] * 4
    assert children(tm.wm, ":compartment_a") == [":alternator_1", ":alternator_2"]
    assert children(tm.wm, ":compartment_b") == [":alternator_3", ":compressor_1"]
    assert not [c for c in tm.wm.children_of(":gripper") if tm.wm.is_a(c, "skiros:Part")]
    assert handle.result is not None and handle.result.replans == 0


def test_an_existential_goal_moves_one_part_and_a_goal_that_holds_runs_nothing() -> None:
    tm = make_tm([WmPick, WmPlace])
    handle = tm.achieve(SOME_ALTERNATOR_IN_A)
    assert handle.ok and len(handle.plan) == 2
    moved = [c for c in tm.wm.children_of(":compartment_a")]
    assert len(moved) == 1 and tm.wm.is_a(moved[0], "kit:Alternator")
    again = tm.achieve(SOME_ALTERNATOR_IN_A)
    assert again.ok and again.attempts == [] and "already holds" in again.result.message


def test_negation_and_forall_goals() -> None:
    tm = make_tm([WmPick, WmPlace])
    goal = [
        {
            "forall": {"c": "kit:Compressor"},
            "all": [{"relation": "skiros:contain", "subject": ":compartment_b", "object": "$c"}],
        },
        {"not": {"relation": "skiros:contain", "subject": ":pallet", "object": ":alternator_3"}},
    ]
    handle = tm.achieve(goal)
    assert handle.ok, handle.result
    assert ":compressor_1" in children(tm.wm, ":compartment_b")
    assert ":alternator_3" not in children(tm.wm, ":pallet")


def test_a_goal_task_file_runs_through_task_manager_run(tmp_path: Path) -> None:
    tm, task = TaskManager.from_task_file(TASKS / "wm_goal.yaml", trace=tmp_path / "goal.jsonl")
    assert task.is_goal and task.tree is None
    report = tm.run(task)
    assert report.ok and report.failure is None and report.goal is not None and report.goal.ok
    assert report.skills["succeeded"] == len(report.goal.plan) == 4
    assert ":compressor_1" in children(tm.wm, ":compartment_b")
    assert any(tm.wm.is_a(c, "kit:Alternator") for c in tm.wm.children_of(":compartment_a"))
    assert report.trace == tmp_path / "goal.jsonl" and report.trace.exists()


# -- re-planning after failures -----------------------------------------------------------------
def flaky(base: type[Skill], mode: str, times: int = 1) -> type[Skill]:
    """``base`` that misbehaves its first ``times`` runs: ``fail`` (execution failure, nothing
    changed), ``drop`` (says success but the part lands on the table: post-condition not met),
    ``knock`` (picks, and knocks the next part on the pallet into the kitting box: a later
    pick's pre-condition becomes false), ``vanish`` (the part disappears while the skill runs:
    its hold-condition is violated)."""
    state = {"runs": 0}

    class Flaky(base):  # type: ignore[misc, valid-type]
        runs = state

        def on_start(self) -> Outcome | None:
            state["runs"] += 1
            return super().on_start()

        def tick(self) -> Outcome:
            if state["runs"] > times:
                return super().tick()
            if mode == "vanish":
                if self.wm.exists(self.params["object"]):
                    with self.wm.transaction() as tx:
                        tx.remove_element(self.params["object"])
                return self.running("reaching for it")
            if mode == "fail":
                return self.failure("the grasp slipped")
            if mode == "drop":
                with self.wm.transaction() as tx:
                    tx.reparent(self.params["object"], ":table")
                return self.success("dropped it, but says success")
            outcome = super().tick()
            others = sorted(c for c in self.wm.children_of(":pallet") if self.wm.is_a(c, "skiros:Part"))
            with self.wm.transaction() as tx:
                tx.reparent(others[0], ":kitting_box")
            return outcome

    return Flaky


@pytest.mark.parametrize(
    ("mode", "kind"),
    [
        ("fail", FailureKind.EXECUTION),
        ("drop", FailureKind.POSTCONDITION),
        ("knock", FailureKind.PRECONDITION),
        ("vanish", FailureKind.HOLD),
    ],
)
def test_a_failure_makes_it_plan_again_from_the_current_world(mode: str, kind: FailureKind) -> None:
    pick = flaky(WmPick, mode)
    tm = make_tm([pick, WmPlace])
    goal = SOME_ALTERNATOR_IN_A if mode in ("drop", "vanish") else ALL_PARTS
    handle = tm.achieve(goal)
    assert handle.ok, handle.result
    assert len(handle.attempts) == 2 and handle.result.replans == 1
    failure = handle.result.failures[0]
    assert failure.kind is kind, failure
    assert goal_holds(resolve_goal(parse_goal(goal), tm.wm), tm.wm)
    second = handle.attempts[1].plan.steps
    if mode == "drop":  # the dropped alternator lies on the table (not a container): another one is taken
        dropped = handle.attempts[0].plan.steps[0].params["object"]
        assert tm.wm.parent_of(dropped) == SCENE + "table"
        assert second[0].params["object"] != dropped
    if mode == "vanish":  # the part that vanished is no longer in the world: another one is taken
        gone = handle.attempts[0].plan.steps[0].params["object"]
        assert not tm.wm.exists(gone) and second[0].params["object"] != gone
    if mode == "knock":  # the knocked part is picked from where it is now
        assert any(s.params.get("location") == SCENE + "kitting_box" for s in second)


def test_a_skill_that_always_fails_ends_after_the_bound_with_the_reason() -> None:
    pick = flaky(WmPick, "fail", times=100)
    tm = make_tm([pick, WmPlace])
    handle = tm.achieve(SOME_ALTERNATOR_IN_A, options=PlanningOptions(max_replans=2))
    assert handle.status is GoalStatus.GAVE_UP and not handle.ok
    assert len(handle.attempts) == 3 and pick.runs["runs"] == 3
    assert "gave up after 2 re-plan(s)" in handle.result.message and "the grasp slipped" in handle.result.message
    assert all(f.kind is FailureKind.EXECUTION for f in handle.result.failures)


def test_an_unreachable_goal_is_reported_without_running_anything() -> None:
    wm = make_world()
    with wm.transaction() as tx:
        for alternator in wm.instances_of("kit:Alternator"):
            tx.remove_element(alternator)
    tm = make_tm([WmPick, WmPlace], wm)
    handle = tm.achieve(SOME_ALTERNATOR_IN_A, options=PlanningOptions(timeout=20))
    assert handle.status is GoalStatus.UNREACHABLE and handle.reports == []
    assert "cannot be reached from the current world" in handle.result.message
    assert "some $alt: kit:Alternator" in handle.result.message


def test_parts_running_out_after_failures_is_reported_with_the_failures() -> None:
    pick = flaky(WmPick, "drop", times=3)  # every alternator ends on the table
    tm = make_tm([pick, WmPlace])
    handle = tm.achieve(SOME_ALTERNATOR_IN_A, options=PlanningOptions(max_replans=5))
    assert handle.status is GoalStatus.UNREACHABLE, handle.result
    assert len(handle.result.failures) == 3
    assert all(f.kind is FailureKind.POSTCONDITION for f in handle.result.failures)
    assert "after the failure(s)" in handle.result.message and "postcondition" in handle.result.message


# -- several skill managers ------------------------------------------------------------------------
GOTO_OWL = """\
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix tp: <http://example.org/tests/plan_managers.owl#> .

<http://example.org/tests/plan_managers.owl> a owl:Ontology ;
    owl:imports <http://skiros.dev/ontology/skiros.owl> .

tp:GoTo a owl:Class ; rdfs:subClassOf skiros:Skill ;
    rdfs:label "go to (world model only)" ;
    skiros:hasParameter tp:GoTo_robot , tp:GoTo_from , tp:GoTo_to ;
    skiros:hasPreCondition tp:GoTo_at_from ;
    skiros:hasPostCondition tp:GoTo_at_to , tp:GoTo_left_from .
tp:GoTo_robot a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "robot" ; skiros:parameterType skiros:Robot ; skiros:parameterUsage "inferred" .
tp:GoTo_from a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "from" ; skiros:parameterType skiros:NavigationLocation ; skiros:parameterUsage "inferred" .
tp:GoTo_to a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "to" ; skiros:parameterType skiros:NavigationLocation ; skiros:parameterUsage "required" .
tp:GoTo_at_from a owl:NamedIndividual , skiros:RelationCondition ;
    skiros:conditionSubject tp:GoTo_robot ; skiros:conditionRelation skiros:at ; skiros:conditionObject tp:GoTo_from .
tp:GoTo_at_to a owl:NamedIndividual , skiros:RelationCondition ;
    skiros:conditionSubject tp:GoTo_robot ; skiros:conditionRelation skiros:at ; skiros:conditionObject tp:GoTo_to .
tp:GoTo_left_from a owl:NamedIndividual , skiros:RelationCondition ;
    skiros:conditionSubject tp:GoTo_robot ; skiros:conditionRelation skiros:at ;
    skiros:conditionObject tp:GoTo_from ; skiros:conditionHolds false .
"""


def recording(base: type[Skill], log: list[tuple[str, Any]]) -> type[Skill]:
    class Recording(base):  # type: ignore[misc, valid-type]
        def tick(self) -> Outcome:
            log.append((type(self).__mro__[1].__name__, self.ctx.primitives))
            return super().tick()

    return Recording


class GoTo(Skill):
    description = "http://example.org/tests/plan_managers.owl#GoTo"

    def tick(self) -> Outcome:
        with self.wm.transaction() as tx:
            tx.unrelate(self.params["robot"], "skiros:at", self.params["from"])
            tx.relate(self.params["robot"], "skiros:at", self.params["to"])
        return self.success()


def test_several_skill_managers_each_run_the_steps_of_their_skills(tmp_path: Path) -> None:
    owl = tmp_path / "plan_managers.owl"
    owl.write_text(GOTO_OWL, encoding="utf-8")
    wm = make_world([str(owl)])
    with wm.transaction() as tx:
        tx.add_element("skiros:NavigationLocation", id=":nav_kit", parent=wm.parent_of(":nav_pallet"))
    log: list[tuple[str, Any]] = []
    arm_primitives, base_primitives = object(), object()  # tell the managers' contexts apart
    clock = SimClock()
    arm = SkillManager(wm, "arm", robot=":robot", clock=clock, primitives=arm_primitives)
    arm.load([recording(WmPick, log), recording(WmPlace, log)])
    base = SkillManager(wm, "base", robot=":robot", clock=clock, primitives=base_primitives)
    base.load([recording(GoTo, log)])
    tm = TaskManager(wm, [arm, base], trace=False)
    goal = [
        {"relation": "skiros:at", "subject": ":robot", "object": ":nav_kit"},
        {"relation": "skiros:contain", "subject": ":compartment_a", "object": ":alternator_1"},
    ]
    handle = tm.achieve(goal)
    assert handle.ok, handle.result
    by_skill = {s.skill.entry.description.name: s.manager for s in handle.plan}
    assert by_skill == {"GoTo": "base", "WmPick": "arm", "WmPlace": "arm"}
    ran = {name: ctx for name, ctx in log}
    assert ran == {"GoTo": base_primitives, "WmPick": arm_primitives, "WmPlace": arm_primitives}
    assert wm.related(":robot", "skiros:at") == [wm.iri(":nav_kit")]


# -- one trace per run ----------------------------------------------------------------------------
def _segments(path: Path) -> list[list[dict[str, Any]]]:
    """The events of a trace file, split at each task_start (one segment per attempt)."""
    from skiros.task import read_trace

    segments: list[list[dict[str, Any]]] = []
    for event in read_trace(path):
        if event["event"] == "task_start":
            segments.append([])
        segments[-1].append(event)
    return segments


def test_a_re_planned_run_writes_one_trace_holding_every_attempt(tmp_path: Path) -> None:
    tm = make_tm([flaky(WmPick, "drop"), WmPlace])
    trace = tmp_path / "goal.jsonl"
    handle = tm.achieve(SOME_ALTERNATOR_IN_A, trace=trace)
    assert handle.ok and len(handle.attempts) == 2 and handle.trace == trace
    assert sorted(p.name for p in tmp_path.iterdir()) == ["goal.jsonl"]  # no goal-2.jsonl
    first, second = _segments(trace)
    assert [s[0]["plan"]["attempt"] for s in (first, second)] == [1, 2]
    assert first[0]["plan"]["status"] == "solved" and first[0]["plan"]["replanned_after"] is None
    assert second[0]["plan"]["replanned_after"]["kind"] == "postcondition"
    assert first[-1]["event"] == "task_end" and first[-1]["status"] == "failure"
    assert second[-1]["event"] == "task_end" and second[-1]["status"] == "success"
    assert [e["skill"] for e in second if e["event"] == "skill_end"] == ["common:WmPick", "common:WmPlace"]


def test_an_unreachable_goal_still_writes_its_trace(tmp_path: Path) -> None:
    tm = make_tm([WmPick, WmPlace])
    unreachable = {"relation": "skiros:contain", "subject": ":compartment_a", "object": ":kitting_box"}
    handle = tm.achieve(unreachable, trace=tmp_path / "t.jsonl")
    assert handle.status is GoalStatus.UNREACHABLE and handle.trace == tmp_path / "t.jsonl"
    (only,) = _segments(handle.trace)
    start, end = only
    assert start["plan"]["status"] == "unsolvable" and start["plan"]["steps"] == []
    assert "proved no plan" in start["plan"]["message"]
    assert end["status"] == "failure" and "cannot be reached" in end["failure"]["message"]


def test_a_goal_that_already_holds_writes_a_trace_saying_so(tmp_path: Path) -> None:
    tm = make_tm([WmPick, WmPlace])
    holds = {"relation": "skiros:contain", "subject": ":pallet", "object": ":alternator_1"}
    handle = tm.achieve(holds, trace=tmp_path / "t.jsonl")
    assert handle.ok and handle.attempts == []
    ((start, end),) = _segments(tmp_path / "t.jsonl")
    assert start["plan"]["status"] == "holds" and end["status"] == "success"


def test_the_default_trace_of_a_goal_task_is_one_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    tm, task = TaskManager.from_task_file(TASKS / "wm_goal.yaml")
    report = tm.run(task)
    assert report.ok and report.trace is not None and report.trace.exists()
    assert [p.name for p in (tmp_path / "out" / "traces").iterdir()] == [report.trace.name]
