"""A task's steps on a skill manager that dispatches (the task layer's protocol, no network): the step
sends its inputs, follows the reports, writes inferred values back through the remaps, turns a
failure into the same typed failure, and preempts and pauses the call with the run."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import pytest

from skills.common import ONTOLOGY as COMMON
from skiros.skill import FailureKind, SkillContext, SkillEntry, SkillResult, Status, WallClock, sequence, skill
from skiros.skill.description import load_description
from skiros.task import Task, TaskManager
from skiros.task.dispatched_step import DispatchedSkillBehaviour
from skiros.task.skill_managers import DispatchingSkillManager, SkillManagerHandle, SkillUpdate
from skiros.world import WorldModel
from tests.conftest import KITTING_LAB


@dataclass
class ScriptedCall:
    """A call whose reports the test writes; it remembers what was asked of it."""

    skill: str
    params: dict[str, Any]
    reports: list[SkillUpdate]
    asked: list[str] = field(default_factory=list)

    def update(self) -> SkillUpdate:
        return self.reports[0] if len(self.reports) == 1 else self.reports.pop(0)

    def pause(self) -> None:
        self.asked.append("pause")

    def resume(self) -> None:
        self.asked.append("resume")

    def preempt(self) -> None:
        self.asked.append("preempt")


class ScriptedManager:
    """A skill manager of another process, as far as the task layer can tell."""

    def __init__(self, wm: WorldModel, skills: list[str], script: dict[str, list[SkillUpdate]]) -> None:
        self.wm, self.subsystem, self.robot = wm, "arm", wm.iri(":robot")
        self.ctx = SkillContext(wm, WallClock(), None, self.robot)
        self._entries = [SkillEntry(None, load_description(wm.ontology, wm.iri(s)), "arm") for s in skills]
        self.script = script
        self.calls: list[ScriptedCall] = []

    def skills(self) -> list[SkillEntry]:
        return list(self._entries)

    def dispatch(self, skill: str, params: Mapping[str, Any]) -> ScriptedCall:
        call = ScriptedCall(skill, dict(params), list(self.script[self.wm.ns.compact(skill)]))
        self.calls.append(call)
        return call


@pytest.fixture
def lab() -> WorldModel:
    return WorldModel.from_scene(str(KITTING_LAB), ontologies=[str(COMMON)])


def test_the_protocols_tell_a_local_manager_from_a_dispatching_one(lab: WorldModel) -> None:
    from skiros.skill import SkillManager

    local: SkillManagerHandle = SkillManager(lab, "arm", robot=":robot")
    remote = ScriptedManager(lab, ["common:Wait"], {})
    assert not isinstance(local, DispatchingSkillManager) and isinstance(remote, DispatchingSkillManager)


def test_a_step_sends_its_inputs_and_writes_back_what_was_grounded_over_there(lab: WorldModel) -> None:
    part, gripper, pallet = lab.iri(":alternator_2"), lab.iri(":gripper"), lab.iri(":pallet")
    grounded = {"gripper": gripper, "location": pallet, "object": part}
    picked = SkillResult("common:WmPick", Status.SUCCESS, None, "picked", params=grounded, progress=1.0)
    manager = ScriptedManager(
        lab,
        ["common:WmPick", "common:WmPlace"],
        {
            "common:WmPick": [
                SkillUpdate(),
                SkillUpdate(Status.RUNNING, True, grounded),
                SkillUpdate(Status.SUCCESS, True, grounded, 1.0, "picked", picked),
            ],
            "common:WmPlace": [
                SkillUpdate(
                    Status.FAILURE,
                    False,
                    {},
                    None,
                    "",
                    SkillResult(
                        "common:WmPlace",
                        Status.FAILURE,
                        FailureKind.PRECONDITION,
                        "the gripper holds nothing",
                        params={},
                    ),
                )
            ],
        },
    )
    tm = TaskManager(lab, [manager], clock=WallClock(), trace=False)
    tree = sequence(
        skill("common:WmPick", gripper=":gripper", location=":pallet", remap={"object": "part"}),
        skill("common:WmPlace", gripper=":gripper", target=":compartment_a", remap={"object": "part"}),
    )
    report = tm.run(Task("kit", tree=tree, params={"part": None}, clock="wall"))
    pick, place = manager.calls
    assert pick.params == {"gripper": gripper, "location": pallet}  # inferred ones are grounded over there
    assert place.params["object"] == part  # …and came back through the remap
    assert report.failure is not None and report.failure.kind is FailureKind.PRECONDITION
    assert report.failure.message == "the gripper holds nothing" and report.params["part"] == part


def test_a_stopped_run_preempts_and_a_paused_one_pauses_the_call_over_there(lab: WorldModel) -> None:
    manager = ScriptedManager(
        lab, ["common:Wait"], {"common:Wait": [SkillUpdate(Status.RUNNING, True, {"duration": 9.0})]}
    )
    tm = TaskManager(lab, [manager], clock=WallClock(), trace=False)
    report = tm.run(Task("wait", tree=skill("common:Wait", duration=9.0), clock="wall"), max_ticks=3)
    assert report.failure is not None and report.failure.kind is FailureKind.PREEMPTED
    assert manager.calls[0].asked == ["preempt"]
    built = tm.build(Task("wait", tree=skill("common:Wait", duration=9.0), clock="wall"))
    built.root.tick_once()
    step = built.root
    assert isinstance(step, DispatchedSkillBehaviour)
    step.pause()
    step.resume()
    assert manager.calls[1].asked == ["pause", "resume"]


def test_a_required_input_without_a_value_fails_here_before_anything_is_sent(lab: WorldModel) -> None:
    manager = ScriptedManager(lab, ["common:WmPlace"], {})
    tm = TaskManager(lab, [manager], clock=WallClock(), trace=False)
    tree = skill("common:WmPlace", gripper=":gripper", remap={"target": "where"})
    report = tm.run(Task("place", tree=tree, params={"where": None}, clock="wall"))
    assert report.failure is not None and report.failure.kind is FailureKind.PRECONDITION
    assert "required parameter 'target' has no value" in report.failure.message
    assert manager.calls == []
