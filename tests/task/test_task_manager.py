"""The task manager: runs of the example tasks (checked in the world model), typed failures,
clocks, seeds, several skill managers, and bad tasks that run nothing and write nothing."""

from __future__ import annotations

import random
import re
from collections.abc import Callable
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from skills.common.basic import Log, Wait
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.skill import FailureKind, Outcome, SkillDescriptionError, SkillManager, Status, TreeError, sequence, skill
from skiros.task import Task, TaskFileError, TaskManager, load_task, read_trace
from skiros.task.task_manager import default_trace_path
from skiros.world import OntologyCatalog, WorldModel
from tests.task.conftest import BASE_TASK, TASKS, edit, line_of

SCENE_NS = "http://skiros.dev/scenes/kitting_lab#"
PARTS = [SCENE_NS + p for p in ("alternator_1", "alternator_2", "alternator_3", "compressor_1")]


def short_children(wm: WorldModel, element: str) -> list[str]:
    return [wm.ns.compact(c) for c in wm.children_of(element)]


# -- the example tasks -------------------------------------------------------------------------
def test_wm_pick_place_puts_one_part_into_compartment_a(tmp_path: Path) -> None:
    tm, task = TaskManager.from_task_file(TASKS / "wm_pick_place.yaml", trace=tmp_path / "t.jsonl")
    wm = tm.wm
    assert short_children(wm, ":compartment_a") == []
    report = tm.run(task)
    assert report.ok and report.status is Status.SUCCESS and report.failure is None
    assert short_children(wm, ":compartment_a") == [":alternator_1"]
    assert ":alternator_1" not in short_children(wm, ":pallet")
    assert report.params["part"] == SCENE_NS + "alternator_1"
    # the 0.5 s wait on a 50 Hz simulated clock: 25 periods, as fast as the computer goes
    assert report.sim_seconds == pytest.approx(0.5)
    assert report.ticks == 26
    assert report.skills == {"started": 3, "succeeded": 3, "answered": 0, "failed": 0, "preempted": 0}
    assert report.trace == tmp_path / "t.jsonl" and report.trace.exists()
    # the robot got its skills
    assert SCENE_NS + "robot-robot-WmPick" in wm.related(":robot", "skiros:hasSkill")


def test_clear_pallet_ends_with_success_when_the_pallet_is_empty(tmp_path: Path) -> None:
    tm, task = TaskManager.from_task_file(TASKS / "clear_pallet.yaml", trace=tmp_path / "t.jsonl")
    report = tm.run(task)
    assert report.ok, report.failure
    wm = tm.wm
    assert sorted(wm.children_of(":compartment_b")) == sorted(PARTS)
    assert [c for c in wm.children_of(":pallet") if wm.is_a(c, "skiros:Part")] == []
    # four picks and places, then the pick that finds nothing: a check answered no, not a failure
    assert report.skills["succeeded"] == 8 and report.skills["answered"] == 1 and report.skills["failed"] == 0
    events = read_trace(report.trace)
    failed = [e for e in events if e["event"] == "skill_end" and e["status"] == "failure"]
    assert len(failed) == 1 and failed[0]["failure"] == "precondition" and failed[0]["started"] is False
    assert failed[0]["condition"]["iri"] == "common:WmPick_object_at_location"
    assert failed[0]["answered"] is True
    assert failed[0]["handled_by"] == {"kind": "repeat_until", "node": "repeat_until"}
    assert events[-1]["event"] == "task_end" and events[-1]["status"] == "success"


def test_a_second_run_sees_the_world_the_first_left(tmp_path: Path) -> None:
    tm, task = TaskManager.from_task_file(TASKS / "wm_pick_place.yaml", trace=False)
    assert tm.run(task).params["part"] == SCENE_NS + "alternator_1"
    second = tm.run(task)
    assert second.ok and second.params["part"] == SCENE_NS + "alternator_2"
    assert short_children(tm.wm, ":compartment_a") == [":alternator_1", ":alternator_2"]


# -- failures ------------------------------------------------------------------------------------
def test_a_failing_task_reports_the_typed_failure(write_task: Callable[..., Path]) -> None:
    text = edit(BASE_TASK, "params: {gripper: $gripper}", "params: {gripper: $gripper, location: ':compartment_c'}")
    tm, task = TaskManager.from_task_file(write_task(text), trace=False)
    report = tm.run(task)
    assert report.status is Status.FAILURE and not report.ok
    failure = report.failure
    assert failure is not None and failure.skill == "common:WmPick" and failure.kind is FailureKind.PRECONDITION
    assert failure.condition is not None and failure.condition.iri.endswith("WmPick_object_at_location")
    assert SCENE_NS + "compartment_c" in failure.elements
    assert short_children(tm.wm, ":compartment_a") == []
    assert report.skills["started"] == 0


def test_a_timeout_is_a_timeout(write_task: Callable[..., Path]) -> None:
    text = edit(
        BASE_TASK,
        "  - skill: common:Wait\n    params: {duration: 0.1}\n",
        "  - timeout:\n      seconds: 0.2\n      child: {skill: common:Wait, params: {duration: 5}}\n",
    )
    tm, task = TaskManager.from_task_file(write_task(text), trace=False)
    report = tm.run(task)
    assert report.failure is not None and report.failure.kind is FailureKind.TIMEOUT
    assert report.failure.skill == "common:Wait"
    assert report.sim_seconds == pytest.approx(0.2, abs=0.021)
    assert short_children(tm.wm, ":gripper") == [":wrist_camera", ":alternator_1"]  # picked, never placed


def test_max_ticks_stops_the_run(write_task: Callable[..., Path], tmp_path: Path) -> None:
    text = edit(BASE_TASK, "params: {duration: 0.1}", "params: {duration: 100}")
    tm, task = TaskManager.from_task_file(write_task(text), trace=tmp_path / "t.jsonl")
    report = tm.run(task, max_ticks=10)
    assert report.ticks == 10 and report.failure is not None and report.failure.kind is FailureKind.PREEMPTED
    events = read_trace(report.trace)
    wait_end = next(e for e in events if e["event"] == "skill_end" and e["skill"] == "common:Wait")
    assert wait_end["failure"] == "preempted"
    assert events[-1]["status"] == "failure" and events[-1]["failure"]["kind"] == "preempted"


def test_repeat_until_that_gives_up(write_task: Callable[..., Path]) -> None:
    text = """\
scene: kitting_lab.ttl
tree:
  repeat_until: {until: failure, max_repeats: 3, child: {skill: common:Log, params: {message: again}}}
"""
    tm, task = TaskManager.from_task_file(write_task(text), trace=False)
    report = tm.run(task)
    assert report.failure is not None and "gave up after 3 repeats" in report.failure.message
    assert report.skills["succeeded"] == 3


def test_wall_clock_runs_in_real_time(write_task: Callable[..., Path]) -> None:
    text = edit(BASE_TASK, "name: base task", "name: base task\nclock: wall\nrate: 100")
    tm, task = TaskManager.from_task_file(write_task(text), trace=False)
    report = tm.run(task)
    assert report.ok
    assert report.wall_seconds >= 0.09 and report.sim_seconds >= 0.09


def test_on_tick_sees_the_running_skill(write_task: Callable[..., Path]) -> None:
    tm, task = TaskManager.from_task_file(write_task(BASE_TASK), trace=False)
    seen: list[tuple[str, float | None]] = []
    events: list[str] = []
    tm.run(
        task,
        on_tick=lambda p: seen.extend((s.skill, s.progress) for s in p.running()),
        on_event=lambda e: events.append(e["event"]),
    )
    assert ("common:Wait", pytest.approx(0.2)) in seen
    assert events[0] == "task_start" and events[-1] == "task_end" and events.count("skill_start") == 3


def test_seed_seeds_random_and_numpy(write_task: Callable[..., Path], tmp_path: Path) -> None:
    tm, task = TaskManager.from_task_file(write_task(BASE_TASK), seed=7, trace=tmp_path / "t.jsonl")
    report = tm.run(task)
    after = (random.random(), float(np.random.random()))
    random.seed(7)
    np.random.seed(7)
    assert after == (random.random(), float(np.random.random()))
    assert report.seed == 7 and read_trace(report.trace)[0]["seed"] == 7


def test_default_trace_path_is_new_each_time(tmp_path: Path) -> None:
    task = Task("Pick & Place!", tree=skill("common:Wait"))
    first = default_trace_path(task, tmp_path)
    assert first.parent == tmp_path and first.name.startswith("pick-place-") and first.suffix == ".jsonl"
    first.write_text("")
    assert default_trace_path(task, tmp_path) != first


def test_trace_true_writes_under_out_traces(
    write_task: Callable[..., Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    tm, task = TaskManager.from_task_file(write_task(BASE_TASK))
    report = tm.run(task)
    assert report.trace is not None and report.trace.parent == Path("out/traces")
    assert (tmp_path / report.trace).exists() and report.trace.name.startswith("base-task-")


# -- bad tasks run nothing ------------------------------------------------------------------------
BAD_TREES = [
    (
        "unknown skill",
        "skill: common:WmPlace",
        "skill: common:WmPlase",
        "common:WmPlase",
        "sequence[2].skill",
        "unknown skill 'common:WmPlase' (did you mean common:WmPlace?)",
    ),
    (
        "missing required",
        '      target: ":compartment_a"\n',
        "",
        "skill: common:WmPlace",
        "sequence[2]",
        "needs its required parameter 'target'",
    ),
    (
        "wrong type",
        'target: ":compartment_a"',
        'target: ":table"',
        'target: ":table"',
        "sequence[2].params.target",
        "must be a skiros:Container, but :table is a skiros:Table",
    ),
    (
        "no such parameter",
        'target: ":compartment_a"',
        'targt: ":compartment_a"',
        "targt",
        "sequence[2].params.targt",
        "has no parameter 'targt'",
    ),
    (
        "no such element",
        'target: ":compartment_a"',
        'target: ":nowhere"',
        ":nowhere",
        "sequence[2].params.target",
        "no element ':nowhere'",
    ),
    (
        "bad literal",
        "params: {duration: 0.1}",
        "params: {duration: soon}",
        "duration: soon",
        "sequence[1].params.duration",
        "duration",
    ),
    (
        "variable of the wrong class",
        '  gripper: ":gripper"',
        '  gripper: ":pallet"',
        "params: {gripper: $gripper}",
        "sequence[0].params.gripper",
        "must be a skiros:Gripper, but :pallet is a kit:Pallet (task variable 'gripper' = ':pallet' is set under params:, line 6)",
    ),
    (
        "remaps of unrelated types",
        '      target: ":compartment_a"\n    remap: {object: part}',
        "    remap: {object: part, target: part}",
        "remap: {object: part, target: part}",
        "sequence[2].remap.target",
        "'part' holds a skiros:Part, but parameter 'target' of common:WmPlace is a skiros:Container",
    ),
]


@pytest.mark.parametrize(("what", "old", "new", "needle", "key", "words"), BAD_TREES, ids=[b[0] for b in BAD_TREES])
def test_bad_trees_fail_before_anything_runs(
    write_task: Callable[..., Path], tmp_path: Path, what: str, old: str, new: str, needle: str, key: str, words: str
) -> None:
    text = edit(BASE_TASK, old, new)
    path = write_task(text)
    tm, task = TaskManager.from_task_file(path, trace=tmp_path / "trace.jsonl")
    revision = tm.wm.revision
    with pytest.raises(TreeError) as info:
        tm.run(task)
    error = info.value
    assert str(error).startswith(f"{path}:{line_of(text, needle)}: {key}: "), str(error)
    assert words in str(error)
    assert tm.wm.revision == revision  # nothing ran
    assert not (tmp_path / "trace.jsonl").exists()  # and nothing was written
    with pytest.raises(TreeError):
        tm.validate(task)


def test_an_unknown_robot(write_task: Callable[..., Path]) -> None:
    text = edit(BASE_TASK, 'robot: ":robot"', 'robot: ":robbie"')
    with pytest.raises(TaskFileError, match=r"task.yaml:3: robot: no element ':robbie'"):
        TaskManager.from_task_file(write_task(text))
    text = edit(BASE_TASK, 'robot: ":robot"', 'robot: ":pallet"')
    with pytest.raises(TaskFileError, match=r"task.yaml:3: robot: :pallet is a kit:Pallet, not a skiros:Robot"):
        TaskManager.from_task_file(write_task(text))


def test_a_condition_naming_an_unknown_property_is_refused_at_load(
    write_task: Callable[..., Path], broken_plugin
) -> None:
    plugin, owl, line = broken_plugin
    pm = plugin_manager(plugins=[plugin])
    with pytest.raises(SkillDescriptionError) as info:
        TaskManager.from_task_file(write_task(BASE_TASK), pm=pm)
    assert str(info.value).startswith(f"{owl}:{line}: ")
    assert "bk:Weigh_has_weight" in str(info.value) and "skiros:noSuchWeight" in str(info.value)


# -- several skill managers -------------------------------------------------------------------------
class Tell(Log):
    """common:Log that remembers which context (primitives) it ran with."""

    seen: ClassVar[list[object]] = []

    def tick(self) -> Outcome:
        Tell.seen.append(self.ctx.primitives)
        return self.success()


@pytest.fixture
def two_managers() -> TaskManager:
    pm = plugin_manager()
    wm = WorldModel.from_scene(
        str(TASKS.parent / "ontology" / "scenes" / "kitting_lab.ttl"),
        ontologies=ontology_files(pm),
        catalog=OntologyCatalog(ontology_dirs(pm)),
    )
    arm = SkillManager(wm, "arm", robot=":robot", primitives="arm primitives")
    base = SkillManager(wm, "base", robot=":robot", primitives="base primitives")
    arm.load([Tell, Wait])
    base.load([Tell])
    Tell.seen = []
    return TaskManager(wm, [arm, base], trace=False)


def test_a_skill_two_managers_offer_needs_the_task_to_choose(two_managers: TaskManager) -> None:
    task = Task("t", tree=sequence(skill("common:Log", message="hi"), skill("common:Wait", duration=0.04)))
    with pytest.raises(TreeError, match=r"common:Log is offered by the skill managers arm and base"):
        two_managers.run(task)
    task.managers = {"common:Log": "base"}
    assert two_managers.run(task).ok
    assert Tell.seen == ["base primitives"]  # it ran with the context of the manager that offers it
    task.managers = {"common:Log": "arm"}
    assert two_managers.run(task).ok and Tell.seen[-1] == "arm primitives"
    assert two_managers.names() == ["common:Log", "common:Wait"]
    assert {e.manager for e in two_managers.entries("common:Log")} == {"arm", "base"}


def test_the_managers_key_is_checked(two_managers: TaskManager, write_task: Callable[..., Path]) -> None:
    for choice, words in [
        ("{common:Log: legs}", "no skill manager 'legs' (managers: arm, base)"),
        ("{common:Nothing: arm}", "no skill 'common:Nothing' is loaded"),
        ("{common:Wait: base}", "the skill manager 'base' does not offer common:Wait"),
    ]:
        text = f"scene: kitting_lab.ttl\nmanagers: {choice}\nsequence: [{{skill: common:Wait}}]\n"
        with pytest.raises(TaskFileError, match=re.escape(words)):
            two_managers.run(load_task(write_task(text)))


def test_two_managers_for_one_subsystem_are_refused(lab: WorldModel) -> None:
    with pytest.raises(ValueError, match="two skill managers for the subsystem 'arm'"):
        TaskManager(lab, [SkillManager(lab, "arm"), SkillManager(lab, "arm")])


def test_a_nested_tree_from_yaml_runs(write_task: Callable[..., Path]) -> None:
    text = """\
scene: kitting_lab.ttl
robot: ":robot"
params: {part: null, gripper: ":gripper"}
tree:
  sequence:
    - selector:                           # the first branch fails: nothing to pick in compartment C
        - skill: common:WmPick
          params: {gripper: $gripper, location: ":compartment_c"}
          remap: {object: part}
        - skill: common:WmPick
          params: {gripper: $gripper, location: ":pallet"}
          remap: {object: part}
    - parallel:
        policy: all
        children:
          - {skill: common:Wait, params: {duration: 0.1}}
          - {skill: common:Log, params: {message: waiting}}
    - no_fail: {child: {skill: common:WmPick, params: {gripper: $gripper}}}   # the gripper is full: fails
    - skill: common:WmPlace
      params: {gripper: $gripper, target: ":compartment_d"}
      remap: {object: part}
"""
    tm, task = TaskManager.from_task_file(write_task(text), trace=False)
    report = tm.run(task)
    assert report.ok, report.failure
    assert short_children(tm.wm, ":compartment_d") == [":alternator_1"]
    # the empty compartment C (the selector moves on) and the full gripper (no_fail): checks answered no
    assert report.skills["answered"] == 2 and report.skills["failed"] == 0 and report.skills["succeeded"] == 4


def test_ctrl_c_stops_the_run_and_closes_the_trace(write_task: Callable[..., Path], tmp_path: Path) -> None:
    text = edit(BASE_TASK, "params: {duration: 0.1}", "params: {duration: 100}")
    tm, task = TaskManager.from_task_file(write_task(text), trace=tmp_path / "t.jsonl")

    def interrupt(progress) -> None:
        if progress.ticks == 3:
            raise KeyboardInterrupt

    report = tm.run(task, on_tick=interrupt)
    assert report.failure is not None and report.failure.kind is FailureKind.PREEMPTED
    assert "interrupted" in report.failure.message
    assert read_trace(report.trace)[-1]["event"] == "task_end"


def test_a_task_with_neither_tree_nor_goal_says_so(two_managers: TaskManager) -> None:
    with pytest.raises(TaskFileError, match="neither a tree nor a goal"):
        two_managers.run(Task("empty"))
