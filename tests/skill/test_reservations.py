"""Reservations in one process: a pick takes its part for its robot while it runs and gives it back,
another robot's pick and plans leave a reserved part alone, and a description can only reserve elements."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from skills.common import ONTOLOGY as COMMON
from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.skill import FailureKind, SimClock, SkillManager, Status, skill
from skiros.skill.description import SkillDescriptionError, load_description
from skiros.skill.reservations import RESERVED_BY, reserver
from skiros.task import TaskManager, load_task
from skiros.task.planning.executor import PlanningOptions
from skiros.world import WorldModel
from skiros.world.changes import ChangeSet
from skiros.world.errors import SanityCheckError
from tests.conftest import REPO

SHARED_PALLET = REPO / "ontology" / "scenes" / "shared_pallet.ttl"


@pytest.fixture
def hall() -> WorldModel:
    """Two robots, one pallet with two alternators (ontology/scenes/shared_pallet.ttl)."""
    return WorldModel.from_scene(str(SHARED_PALLET), ontologies=[str(COMMON)])


def arm(wm: WorldModel, robot: str | None) -> SkillManager:
    manager = SkillManager(wm, "arm", robot=robot, clock=SimClock())
    manager.load([WmPick, WmPlace])
    return manager


def pick(gripper: str, **params: str):
    return skill("common:WmPick", gripper=gripper, location=":pallet", **params)


def test_a_pick_reserves_its_part_while_it_runs_and_releases_it(hall: WorldModel) -> None:
    changes: list[ChangeSet] = []
    hall.subscribe(changes.append)
    run = arm(hall, ":robot_a").run(pick(":gripper_a"))
    assert run.status is Status.SUCCESS
    alternator = hall.iri(":alternator_1")
    robot = hall.iri(":robot_a")
    added = [t for c in changes for t in c.added if t[1] == RESERVED_BY]
    removed = [t for c in changes for t in c.removed if t[1] == RESERVED_BY]
    assert added == [(alternator, RESERVED_BY, robot)]  # taken when it started…
    assert removed == [(alternator, RESERVED_BY, robot)]  # …and given back when it ended
    assert reserver(hall, alternator) is None
    assert hall.holds(":gripper_a", "skiros:contain", ":alternator_1")


def test_a_failed_skill_releases_its_reservation_too(hall: WorldModel) -> None:
    with hall.transaction() as tx:  # the gripper hangs below the part: picking the part would make a cycle
        tx.reparent(":gripper_a", ":alternator_1")
    changes: list[ChangeSet] = []
    hall.subscribe(changes.append)
    run = arm(hall, ":robot_a").run(pick(":gripper_a", object=":alternator_1"))
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.EXECUTION and "cycle" in failure.message.lower()
    assert [t[0] for c in changes for t in c.added if t[1] == RESERVED_BY] == [hall.iri(":alternator_1")]
    assert hall.related_to(RESERVED_BY, ":robot_a") == []  # released after the failure


def test_a_part_reserved_by_another_robot_is_no_candidate(hall: WorldModel) -> None:
    with hall.transaction() as tx:
        tx.relate(":alternator_1", RESERVED_BY, ":robot_b")
    run = arm(hall, ":robot_a").run(pick(":gripper_a"))
    assert run.status is Status.SUCCESS
    assert hall.holds(":gripper_a", "skiros:contain", ":alternator_2")  # the free one
    assert reserver(hall, hall.iri(":alternator_1")) == hall.iri(":robot_b")  # left alone


def test_a_pick_of_a_part_reserved_by_another_robot_fails_its_precondition(hall: WorldModel) -> None:
    with hall.transaction() as tx:
        tx.relate(":alternator_1", RESERVED_BY, ":robot_b")
    run = arm(hall, ":robot_a").run(pick(":gripper_a", object=":alternator_1"))
    failure = run.failure()
    assert failure is not None and failure.kind is FailureKind.PRECONDITION
    assert "reserved by :robot_b" in failure.message and hall.iri(":alternator_1") in failure.elements
    assert hall.holds(":pallet", "skiros:contain", ":alternator_1")


def test_its_own_reservation_does_not_stop_a_robot(hall: WorldModel) -> None:
    with hall.transaction() as tx:
        tx.relate(":alternator_1", RESERVED_BY, ":robot_a")
    run = arm(hall, ":robot_a").run(pick(":gripper_a", object=":alternator_1"))
    assert run.status is Status.SUCCESS
    assert reserver(hall, hall.iri(":alternator_1")) == hall.iri(":robot_a")  # not taken by the pick: still held


def test_a_manager_without_a_robot_reserves_nothing(hall: WorldModel) -> None:
    changes: list[ChangeSet] = []
    hall.subscribe(changes.append)
    assert arm(hall, None).run(pick(":gripper_a")).status is Status.SUCCESS
    assert not [t for c in changes for t in (*c.added, *c.removed) if t[1] == RESERVED_BY]


def test_two_robots_cannot_reserve_one_element(hall: WorldModel) -> None:
    with hall.transaction() as tx:
        tx.relate(":alternator_1", RESERVED_BY, ":robot_a")
    with pytest.raises(SanityCheckError):  # skiros:reservedBy is functional
        with hall.transaction() as tx:
            tx.relate(":alternator_1", RESERVED_BY, ":robot_b")


def test_plans_leave_other_robots_reservations_and_things_alone(hall: WorldModel) -> None:
    task = load_task(REPO / "tasks" / "shared_pallet_a.yaml")
    tm = TaskManager(hall, [arm(hall, ":robot_a")], trace=False)
    _problem, plan = tm.plan(task, PlanningOptions.of(task))
    params = [step.params for step in plan.steps]
    assert params[0]["gripper"] == hall.iri(":gripper_a")  # never robot B's gripper
    assert params[0]["object"] == hall.iri(":alternator_1")
    with hall.transaction() as tx:
        tx.relate(":alternator_1", RESERVED_BY, ":robot_b")
    _problem, plan = tm.plan(task, PlanningOptions.of(task))
    assert plan.steps[0].params["object"] == hall.iri(":alternator_2")
    with hall.transaction() as tx:
        tx.relate(":alternator_2", RESERVED_BY, ":robot_b")
    _problem, plan = tm.plan(task, PlanningOptions.of(task))
    assert not plan.steps and plan.status.value == "unsolvable"
    with hall.transaction() as tx:  # its own reservation is no obstacle to its own plans
        tx.unrelate(":alternator_2", RESERVED_BY, ":robot_b")
        tx.relate(":alternator_2", RESERVED_BY, ":robot_a")
    _problem, plan = tm.plan(task, PlanningOptions.of(task))
    assert plan.steps[0].params["object"] == hall.iri(":alternator_2")


RESERVED_DATA = """
b:Bad a owl:Class ; rdfs:subClassOf skiros:Skill ; skiros:hasParameter b:Bad_speed .
b:Bad_speed a owl:NamedIndividual, skiros:Parameter ;
    skiros:parameterName "speed" ; skiros:parameterType xsd:double ; skiros:parameterReserved true .
"""


def test_only_elements_can_be_reserved(turtle: Callable[[str], Path]) -> None:
    wm = WorldModel.from_scene(str(SHARED_PALLET), ontologies=[str(turtle(RESERVED_DATA))])
    with pytest.raises(SkillDescriptionError, match=r"'speed' is reserved .* only elements can be reserved"):
        load_description(wm.ontology, "http://skiros.dev/ontology/tests/broken.owl#Bad")
