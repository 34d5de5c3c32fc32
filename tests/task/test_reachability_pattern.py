"""The pattern ``docs/planning.md`` gives for recursive notions such as "reachable": describe one
step (a move through a door that joins two rooms) and let the planner chain the steps — the goal
names where the robot must be, never a path. Closed doors are opened on the way; a door whose
``open`` the scene does not state is closed, to the planner and to the skill's pre-condition alike."""

from __future__ import annotations

from pathlib import Path

import pytest

from skiros.plugins import hookimpl, plugin_manager
from skiros.skill import Skill
from skiros.task import TaskManager
from skiros.task.planning.executor import GoalStatus

NS = "http://example.org/tests/rooms.owl#"

ONTOLOGY = """\
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix rooms: <http://example.org/tests/rooms.owl#> .

<http://example.org/tests/rooms.owl> a owl:Ontology ; owl:imports <http://skiros.dev/ontology/skiros.owl> .

rooms:Room a owl:Class ; rdfs:subClassOf skiros:Location .
rooms:Door a owl:Class ; rdfs:subClassOf skiros:SpatialThing .
rooms:joins a owl:ObjectProperty ; rdfs:domain rooms:Door ; rdfs:range rooms:Room .
rooms:open a owl:DatatypeProperty , owl:FunctionalProperty ; rdfs:domain rooms:Door ; rdfs:range xsd:boolean .

rooms:OpenDoor a owl:Class ; rdfs:subClassOf skiros:Skill ; rdfs:label "open a door" ;
    skiros:hasParameter rooms:OpenDoor_door ;
    skiros:hasPreCondition rooms:OpenDoor_closed ;
    skiros:hasPostCondition rooms:OpenDoor_opened .
rooms:OpenDoor_door a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "door" ; skiros:parameterType rooms:Door ; skiros:parameterUsage "required" .
rooms:OpenDoor_closed a owl:NamedIndividual , skiros:PropertyCondition ; rdfs:label "the door is closed" ;
    skiros:conditionSubject rooms:OpenDoor_door ; skiros:conditionProperty rooms:open ;
    skiros:conditionOperator "=" ; skiros:conditionValue false .
rooms:OpenDoor_opened a owl:NamedIndividual , skiros:PropertyCondition ; rdfs:label "the door is open" ;
    skiros:conditionSubject rooms:OpenDoor_door ; skiros:conditionProperty rooms:open ;
    skiros:conditionOperator "=" ; skiros:conditionValue true .

rooms:Move a owl:Class ; rdfs:subClassOf skiros:Skill ; rdfs:label "move through a door" ;
    skiros:hasParameter rooms:Move_robot , rooms:Move_from , rooms:Move_to , rooms:Move_door ;
    skiros:hasPreCondition rooms:Move_at_from , rooms:Move_door_from , rooms:Move_door_to , rooms:Move_door_open ;
    skiros:hasPostCondition rooms:Move_at_to , rooms:Move_left_from .
rooms:Move_robot a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "robot" ; skiros:parameterType skiros:Robot ; skiros:parameterUsage "required" .
rooms:Move_from a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "from" ; skiros:parameterType rooms:Room ; skiros:parameterUsage "inferred" .
rooms:Move_to a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "to" ; skiros:parameterType rooms:Room ; skiros:parameterUsage "required" .
rooms:Move_door a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "door" ; skiros:parameterType rooms:Door ; skiros:parameterUsage "inferred" .
rooms:Move_at_from a owl:NamedIndividual , skiros:RelationCondition ; rdfs:label "the robot is in the room" ;
    skiros:conditionSubject rooms:Move_robot ; skiros:conditionRelation skiros:at ; skiros:conditionObject rooms:Move_from .
rooms:Move_door_from a owl:NamedIndividual , skiros:RelationCondition ; rdfs:label "the door leaves the room" ;
    skiros:conditionSubject rooms:Move_door ; skiros:conditionRelation rooms:joins ; skiros:conditionObject rooms:Move_from .
rooms:Move_door_to a owl:NamedIndividual , skiros:RelationCondition ; rdfs:label "the door leads to the target" ;
    skiros:conditionSubject rooms:Move_door ; skiros:conditionRelation rooms:joins ; skiros:conditionObject rooms:Move_to .
rooms:Move_door_open a owl:NamedIndividual , skiros:PropertyCondition ; rdfs:label "the door is open" ;
    skiros:conditionSubject rooms:Move_door ; skiros:conditionProperty rooms:open ;
    skiros:conditionOperator "=" ; skiros:conditionValue true .
rooms:Move_at_to a owl:NamedIndividual , skiros:RelationCondition ;
    skiros:conditionSubject rooms:Move_robot ; skiros:conditionRelation skiros:at ; skiros:conditionObject rooms:Move_to .
rooms:Move_left_from a owl:NamedIndividual , skiros:RelationCondition ;
    skiros:conditionSubject rooms:Move_robot ; skiros:conditionRelation skiros:at ; skiros:conditionObject rooms:Move_from ;
    skiros:conditionHolds false .
"""

# four rooms in a row, a - b - c - d: the door a-b is closed (stated), b-c closed (not stated), c-d open
SCENE = """\
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix rooms: <http://example.org/tests/rooms.owl#> .
@prefix : <http://example.org/tests/scenes/flat#> .
<http://example.org/tests/scenes/flat> a owl:Ontology ; owl:imports <http://example.org/tests/rooms.owl> .
:world a owl:NamedIndividual , skiros:World .
:world skiros:contain :robot , :a , :b , :c , :d , :door_ab , :door_bc , :door_cd .
:a a owl:NamedIndividual , rooms:Room .
:b a owl:NamedIndividual , rooms:Room .
:c a owl:NamedIndividual , rooms:Room .
:d a owl:NamedIndividual , rooms:Room .
:robot a owl:NamedIndividual , skiros:Robot ; skiros:at :a .
:door_ab a owl:NamedIndividual , rooms:Door ; rooms:joins :a , :b ; rooms:open false .
:door_bc a owl:NamedIndividual , rooms:Door ; rooms:joins :b , :c .
:door_cd a owl:NamedIndividual , rooms:Door ; rooms:joins :c , :d ; rooms:open true .
"""


class OpenDoor(Skill):
    description = NS + "OpenDoor"

    def tick(self):
        with self.wm.transaction() as tx:
            tx.set_property(self.params["door"], NS + "open", True)
        return self.success()


class Move(Skill):
    description = NS + "Move"

    def tick(self):
        with self.wm.transaction() as tx:
            tx.unrelate(self.params["robot"], "skiros:at", self.params["from"])
            tx.relate(self.params["robot"], "skiros:at", self.params["to"])
        return self.success()


class Rooms:
    def __init__(self, folder: Path) -> None:
        self.folder = folder

    @hookimpl
    def skiros_ontology_files(self):
        return [self.folder / "rooms.owl"]

    @hookimpl
    def skiros_skills(self):
        return [OpenDoor, Move]


@pytest.fixture
def flat(tmp_path: Path) -> Path:
    (tmp_path / "rooms.owl").write_text(ONTOLOGY)
    (tmp_path / "flat.ttl").write_text(SCENE)
    task = tmp_path / "to_d.yaml"
    task.write_text(
        "name: to room d\nscene: flat.ttl\nrobot: ':robot'\n"
        "goal:\n  - {relation: skiros:at, subject: ':robot', object: ':d'}\n"
    )
    return task


def test_the_planner_chains_the_steps_and_opens_closed_doors_on_the_way(flat: Path) -> None:
    pm = plugin_manager(entry_points=False, plugins=[Rooms(flat.parent)])
    tm, task = TaskManager.from_task_file(flat, trace=False, pm=pm)
    report = tm.run(task)
    assert report.ok and report.goal is not None and report.goal.status is GoalStatus.REACHED
    assert report.goal.result is not None and report.goal.result.replans == 0  # no closed-world surprise
    steps = [step.text for step in report.goal.plan]
    assert sorted(s for s in steps if s.startswith("opendoor")) == ["opendoor(door_ab)", "opendoor(door_bc)"]
    moves = [s for s in steps if s.startswith("move")]
    assert moves == ["move(robot, a, b, door_ab)", "move(robot, b, c, door_bc)", "move(robot, c, d, door_cd)"]
    for door, move in (("door_ab", moves[0]), ("door_bc", moves[1])):  # each door opened before it is used
        assert steps.index(f"opendoor({door})") < steps.index(move)
    assert tm.wm.related(":robot", "skiros:at") == [tm.wm.iri(":d")]
    assert tm.wm.property(":door_bc", NS + "open") is True  # opened, though the scene never said it was closed


def test_a_room_no_door_reaches_is_unreachable_in_the_goal_s_terms(flat: Path) -> None:
    scene = flat.parent / "flat.ttl"
    scene.write_text(SCENE.replace("rooms:joins :c , :d ; rooms:open true", "rooms:joins :c ; rooms:open true"))
    pm = plugin_manager(entry_points=False, plugins=[Rooms(flat.parent)])
    tm, task = TaskManager.from_task_file(flat, trace=False, pm=pm)
    report = tm.run(task)
    assert report.goal is not None and report.goal.status is GoalStatus.UNREACHABLE
    assert report.goal.result is not None
    assert "goal[0] (line 5): no sequence of the plannable skills makes :robot skiros:at :d hold" in (
        report.goal.result.message
    )
