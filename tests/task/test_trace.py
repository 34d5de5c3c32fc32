"""Traces: the JSON Lines events of a run, world-model changes attributed to the innermost
running skill, change summaries, reading (with bad lines). Rendering: tests/cli/test_trace_view.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.skill import CompoundSkill, SimClock, SkillManager, Status, sequence, skill
from skiros.skill.tree_spec import Node
from skiros.task import Task, TaskManager, TraceError, TraceRecorder, read_trace, summarize_changes
from skiros.world import Pose, WorldModel
from tests.task.conftest import REPO

COMMON_OWL = REPO / "skills" / "common" / "common.owl"
SCENE = REPO / "ontology" / "scenes" / "kitting_lab.ttl"

COMPOUND_OWL = """\
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix ct: <http://example.org/tests/compound_trace.owl#> .

<http://example.org/tests/compound_trace.owl> a owl:Ontology ;
    owl:imports <http://skiros.dev/ontology/skiros.owl> .

ct:Kit a owl:Class ; rdfs:subClassOf skiros:Skill ;
    rdfs:label "kit one part" ;
    skiros:hasParameter ct:Kit_gripper , ct:Kit_target , ct:Kit_part .
ct:Kit_gripper a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "gripper" ; skiros:parameterType skiros:Gripper ; skiros:parameterUsage "required" .
ct:Kit_target a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "target" ; skiros:parameterType skiros:Container ; skiros:parameterUsage "required" .
ct:Kit_part a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "part" ; skiros:parameterType skiros:Part ; skiros:parameterUsage "optional" .
"""


class Kit(CompoundSkill):
    description = "http://example.org/tests/compound_trace.owl#Kit"

    def expand(self) -> Node:
        return sequence(
            skill("common:WmPick", remap={"gripper": "gripper", "object": "part"}),
            skill("common:WmPlace", remap={"gripper": "gripper", "target": "target", "object": "part"}),
        )


def test_events_of_a_run(pick_place_trace: list[dict]) -> None:
    events = [e for e in pick_place_trace if e["event"] not in ("tree", "status")]
    kinds = [e["event"] for e in events]
    assert kinds == ["task_start"] + ["skill_start", "skill_end"] * 3 + ["task_end"]
    start = events[0]
    assert start["format"] == "skiros-trace" and start["version"] == 2
    assert start["task"] == "pick and place one part" and start["file"].endswith("wm_pick_place.yaml")
    assert start["scene"].endswith("kitting_lab.ttl") and start["robot"] == ":robot" and start["seed"] == 3
    assert start["clock"] == "simulated" and start["rate"] == 50.0 and start["started_at"]
    assert start["params"] == {"part": None, "gripper": ":gripper", "pallet": ":pallet", "kit": ":compartment_a"}
    pick_start, pick_end = events[1], events[2]
    assert pick_start["skill"] == "common:WmPick" and pick_start["node"] == "common:WmPick"
    assert pick_start["params"] == {"gripper": ":gripper", "location": ":pallet", "object": ":alternator_1"}
    assert pick_start["parent"] is None and pick_start["depth"] == 0
    assert pick_end["id"] == pick_start["id"] and pick_end["status"] == "success" and pick_end["failure"] is None
    assert pick_end["message"] == "picked :alternator_1" and pick_end["progress"] == 1.0
    assert pick_end["handled_by"] is None and pick_end["answered"] is False
    # the world-model change the pick committed, compacted, and in words
    added, removed = pick_end["changes"]["added"], pick_end["changes"]["removed"]
    assert [":gripper", "skiros:contain", ":alternator_1"] in added
    assert [":pallet", "skiros:contain", ":alternator_1"] in removed
    assert pick_end["summary"] == [":alternator_1: :pallet → :gripper"]
    wait_start, wait_end = events[3], events[4]
    assert wait_end["changes"] == {"added": [], "removed": []}
    assert wait_end["sim_time"] - wait_start["sim_time"] == pytest.approx(0.5)
    assert wait_end["sim_duration"] == pytest.approx(0.5) and wait_end["wall_duration"] >= 0
    assert events[6]["summary"] == [":alternator_1: :gripper → :compartment_a"]
    end = events[-1]
    assert end["status"] == "success" and end["failure"] is None and end["ticks"] == 26
    assert end["sim_seconds"] == pytest.approx(0.5)
    assert end["summary"]["skills"] == {"started": 3, "succeeded": 3, "answered": 0, "failed": 0, "preempted": 0}
    assert end["summary"]["params"]["part"] == ":alternator_1"
    times = [e["sim_time"] for e in events]
    assert times == sorted(times)


def test_changes_go_to_the_innermost_skill_and_compound_skills_nest(tmp_path: Path) -> None:
    owl = tmp_path / "compound_trace.owl"
    owl.write_text(COMPOUND_OWL, encoding="utf-8")
    wm = WorldModel.from_scene(str(SCENE), ontologies=[str(COMMON_OWL), str(owl)])
    manager = SkillManager(wm, "arm", robot=":robot")
    manager.load([WmPick, WmPlace, Kit])
    tm = TaskManager(wm, [manager])
    task = Task("kit", tree=skill("ct:Kit", gripper=":gripper", target=":compartment_d"))
    report = tm.run(task, trace=tmp_path / "t.jsonl")
    assert report.ok, report.failure
    events = read_trace(report.trace)
    starts = {e["skill"]: e for e in events if e["event"] == "skill_start"}
    ends = {e["skill"]: e for e in events if e["event"] == "skill_end"}
    kit = starts["ct:Kit"]
    assert kit["parent"] is None and kit["depth"] == 0
    for child in ("common:WmPick", "common:WmPlace"):
        assert starts[child]["parent"] == kit["id"] and starts[child]["depth"] == 1
    assert ends["common:WmPick"]["summary"] == [":alternator_1: :pallet → :gripper"]
    assert ends["common:WmPlace"]["summary"] == [":alternator_1: :gripper → :compartment_d"]
    assert ends["ct:Kit"]["changes"] == {"added": [], "removed": []}  # the children made them


def test_a_commit_outside_any_skill_is_its_own_event(lab: WorldModel, tmp_path: Path) -> None:
    recorder = TraceRecorder(lab, SimClock())
    recorder.open(tmp_path / "t.jsonl", {"task": "by hand"})
    with lab.transaction() as tx:
        tx.set_pose(":robot", Pose.from_xyz_rpy(1.0, 0.0, 0.0))
    recorder.close(Status.SUCCESS, None, 0)
    with lab.transaction() as tx:  # after close: not recorded
        tx.set_pose(":robot", Pose.from_xyz_rpy(2.0, 0.0, 0.0))
    events = read_trace(tmp_path / "t.jsonl")
    assert [e["event"] for e in events] == ["task_start", "wm_change", "task_end"]
    assert events[1]["summary"] == [":robot: pose changed"]


def test_nothing_is_written_before_open(lab: WorldModel, tmp_path: Path) -> None:
    recorder = TraceRecorder(lab, SimClock())
    with lab.transaction() as tx:
        tx.set_pose(":robot", Pose.from_xyz_rpy(1.0, 0.0, 0.0))
    recorder.close(Status.SUCCESS, None, 0)
    assert list(tmp_path.iterdir()) == []


def test_summaries_of_changes(lab: WorldModel) -> None:
    changes: list = []
    lab.subscribe(changes.append)
    with lab.transaction() as tx:
        part = tx.instantiate("kit:alternator_model", parent=":pallet", pose=Pose((0.0, 0.2, 0.135)))
    with lab.transaction() as tx:
        tx.relate(":alternator_1", "skiros:near", ":alternator_2")
        tx.set_property(":pallet", "rdfs:label", "the pallet")
    with lab.transaction() as tx:
        tx.unrelate(":alternator_1", "skiros:near", ":alternator_2")
        tx.remove_element(part, recursive=True)

    def summary(change) -> list[str]:
        recorder = TraceRecorder(lab, SimClock())
        return summarize_changes(
            lab, [recorder._triple(t) for t in change.added], [recorder._triple(t) for t in change.removed]
        )

    new = summary(changes[0])
    short = lab.ns.compact(part)
    assert any(line.startswith(f"+ {short} (") for line in new)
    near = summary(changes[1])
    assert "+ :alternator_1 skiros:near :alternator_2" in near
    assert ":pallet rdfs:label: 'pallet' → 'the pallet'" in near
    gone = summary(changes[2])
    assert "- :alternator_1 skiros:near :alternator_2" in gone and f"- {short}" in gone


HEAD = '{"event": "task_start", "format": "skiros-trace"}\n'


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ('{"event": "task_start", "format": "skiros-trace"}\n{"event": \n', 2, "not a JSON object"),
        ('{"event": "task_start", "format": "skiros-trace"}\n[1, 2]\n', 2, 'with an "event" key'),
        ('{"event": "skill_end"}\n', 1, "not a skiros trace"),
        (
            HEAD + '{"event": "skill_end", "id": 1, "skill": "common:Wait", "status": "success"}\n',
            2,
            'has no "sim_time" field',
        ),
        (
            HEAD + '{"event": "skill_start", "id": 1, "skill": "common:Wait", "params": {}, "sim_time": "soon"}\n',
            2,
            "\"sim_time\" of a skill_start event must be a number, not 'soon'",
        ),
        (HEAD + '{"event": "task_end", "status": "success", "failure": "x"}\n', 2, '"failure" of a task_end event'),
        ("\n\n", None, "the trace is empty"),
    ],
)
def test_bad_trace_files(tmp_path: Path, text: str, line: int | None, words: str) -> None:
    path = tmp_path / "t.jsonl"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(TraceError) as info:
        read_trace(path)
    assert info.value.line == line and words in str(info.value)
    with pytest.raises(TraceError, match="no such trace file"):
        read_trace(tmp_path / "nothere.jsonl")


def test_tree_and_statuses_of_a_run(pick_place_trace: list[dict]) -> None:
    """The tree once before the first tick, node ids in the skill events, status changes per tick."""
    tree = next(e for e in pick_place_trace if e["event"] == "tree")
    assert pick_place_trace.index(tree) == 1
    nodes = tree["nodes"]
    assert [n["id"] for n in nodes] == list(range(len(nodes))) and nodes[0]["parent"] is None
    assert nodes[0]["kind"] == "sequence" and nodes[0]["options"] == {"memory": True}
    skills = [n for n in nodes if n["kind"] == "skill"]
    assert [n["skill"] for n in skills] == ["common:WmPick", "common:Wait", "common:WmPlace"]
    assert all(n["parent"] == 0 for n in skills)
    pick = skills[0]
    assert pick["remap"]["gripper"] == "gripper" and any(p["name"] == "object" for p in pick["parameters"])
    assert pick["conditions"]["pre"] and pick["conditions"]["post"]
    ends = [e for e in pick_place_trace if e["event"] == "skill_end"]
    assert [e["tree_node"] for e in ends] == [n["id"] for n in skills]
    statuses: dict[str, str] = {}
    for event in pick_place_trace:
        if event["event"] == "status":
            assert event["nodes"], "a status event says what changed"
            statuses.update(event["nodes"])
    assert statuses == {str(n["id"]): "success" for n in nodes}
