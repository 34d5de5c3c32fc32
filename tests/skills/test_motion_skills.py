"""The common motion skills in the simulated cell: each one's success, and typed failures.

Ground truth (``devices.sim.scoring``, the sim's link poses) is read only to score.
"""

from __future__ import annotations

import math

import pytest

from devices.sim import scoring
from skiros.plugins import plugin_manager
from skiros.skill import FailureKind, SkillManager, sequence, skill
from skiros.task import Task, TaskManager
from skiros.world import namespaces as ns
from skiros.world.pose import Pose
from tests.skills.conftest import run

COMMON = "http://skiros.dev/ontology/skills/common.owl#"
AT = ns.SKIROS + "at"


def _close_to(a: Pose, b: Pose, metres: float = 0.002) -> bool:
    d, _ = a.distance_to(b)
    return d < metres


def test_named_pose_moves_the_arm_and_the_gripper_frame_follows(cell: TaskManager) -> None:
    sim, wm = cell.simulation, cell.wm
    before = sim.gripper_pose()
    report = run(cell, ("common:MoveArmToNamedPose", {"pose": "ready"}))
    assert report.ok, report.failure
    after = sim.gripper_pose()
    assert before.distance_to(after)[0] > 0.05  # the arm moved…
    assert _close_to(wm.pose_of(":gripper"), after)  # …and the world model knows where the gripper is
    assert report.sim_seconds > 0.5


def test_unknown_named_pose_is_an_execution_failure(cell: TaskManager) -> None:
    report = run(cell, ("common:MoveArmToNamedPose", {"pose": "nowhere"}))
    assert not report.ok and report.failure.kind is FailureKind.EXECUTION
    assert "no named pose 'nowhere'" in report.failure.message and "home" in report.failure.message


def test_named_poses_of_the_arm_element(cell: TaskManager) -> None:
    with cell.wm.transaction() as tx:
        tx.add_property(":ur10", COMMON + "namedJointPose", "over_table -0.35 -1.9 1.9 -1.5708 -1.5708 0")
        tx.add_property(":ur10", COMMON + "namedJointPose", "broken 1 2")
    report = run(cell, ("common:MoveArmToNamedPose", {"pose": "over_table"}))
    assert not report.ok and "needs a name and 6 joint angles" in report.failure.message
    with cell.wm.transaction() as tx:
        tx.set_property(":ur10", COMMON + "namedJointPose", "over_table -0.35 -1.9 1.9 -1.5708 -1.5708 0")
    report = run(cell, ("common:MoveArmToNamedPose", {"pose": "over_table"}))
    assert report.ok, report.failure
    assert cell.simulation.arm.joint_positions()[0] == pytest.approx(-0.35, abs=0.01)


def test_move_to_pose_puts_the_tcp_above_the_box(cell: TaskManager) -> None:
    sim, wm = cell.simulation, cell.wm
    report = run(cell, ("common:MoveArmToPose", {"target": ":box", "height": 0.1}))
    assert report.ok, report.failure
    box = wm.pose_of(":box").position
    tcp = sim.tcp_pose()
    assert math.dist(tcp.position, (box[0], box[1], box[2] + 0.1)) < 0.01
    tip = (tcp * Pose((0.0, 0.0, 1.0))).position
    assert tip[2] - tcp.position[2] < -0.99  # the tool's z points down


def test_unreachable_pose_is_an_execution_failure_not_a_crash(cell: TaskManager) -> None:
    report = run(cell, ("common:MoveArmToPose", {"target": ":nav_dock"}))
    assert not report.ok and report.failure.kind is FailureKind.EXECUTION
    assert "unreachable" in report.failure.message


def test_cartesian_approach_and_retreat(cell: TaskManager) -> None:
    sim = cell.simulation
    report = run(cell, ("common:MoveArmToPose", {"target": ":box", "height": 0.12}))
    assert report.ok, report.failure
    start = sim.tcp_pose().position
    report = run(cell, ("common:CartesianMove", {"distance": 0.1, "touching": ":box"}))
    assert report.ok, report.failure
    down = sim.tcp_pose().position
    assert down[2] == pytest.approx(start[2] - 0.1, abs=0.005) and math.dist(start[:2], down[:2]) < 0.005
    report = run(cell, ("common:CartesianMove", {"distance": -0.1, "touching": ":box"}))
    assert report.ok, report.failure
    assert sim.tcp_pose().position[2] == pytest.approx(start[2], abs=0.005)


def test_cartesian_move_into_the_box_is_refused(cell: TaskManager) -> None:
    report = run(
        cell,
        ("common:MoveArmToPose", {"target": ":box", "height": 0.12}),
        ("common:CartesianMove", {"distance": 0.12}),  # the box is not declared as touched
    )
    assert not report.ok and report.failure.kind is FailureKind.EXECUTION
    assert "collision" in report.failure.message and ":box" in report.failure.message


def test_grasp_senses_the_box_and_moves_it_into_the_gripper(cell: TaskManager) -> None:
    sim, wm = cell.simulation, cell.wm
    report = run(
        cell,
        ("common:MoveArmToPose", {"target": ":box", "height": 0.12}),
        ("common:CartesianMove", {"distance": 0.12, "touching": ":box"}),
        ("common:CloseGripper", {"gripper": ":gripper"}),  # the part nearest the TCP
        ("common:CartesianMove", {"distance": -0.2}),
    )
    assert report.ok, report.failure
    assert wm.parent_of(":box") == wm.iri(":gripper")
    assert wm.property(":gripper", COMMON + "graspDetected") is True
    assert wm.property(":gripper", COMMON + "fingerWidth") == pytest.approx(0.06, abs=0.003)
    true_box = scoring.true_pose(sim.world, ":box")
    assert true_box.position[2] > 0.83 + 0.15  # lifted in the simulation…
    assert _close_to(wm.pose_of(":box"), true_box, 0.01)  # …and in the world model alike


def test_closing_on_nothing_fails_the_postcondition(cell: TaskManager) -> None:
    report = run(cell, ("common:CloseGripper", {"gripper": ":gripper"}))
    assert not report.ok and report.failure.kind is FailureKind.POSTCONDITION
    assert "grasp" in str(report.failure.condition) or "grasp" in report.failure.message
    assert cell.wm.property(":gripper", COMMON + "graspDetected") is False


def test_close_while_holding_fails_the_precondition(cell: TaskManager) -> None:
    with cell.wm.transaction() as tx:
        tx.reparent(":box", ":gripper", relation="skiros:contain")
    report = run(cell, ("common:CloseGripper", {"gripper": ":gripper"}))
    assert not report.ok and report.failure.kind is FailureKind.PRECONDITION


def test_open_gripper_releases_into_the_target(cell: TaskManager) -> None:
    wm = cell.wm
    with wm.transaction() as tx:
        tx.reparent(":box", ":gripper", relation="skiros:contain")
    report = run(cell, ("common:OpenGripper", {"gripper": ":gripper", "target": ":table"}))
    assert report.ok, report.failure
    assert wm.parent_of(":box") == wm.iri(":table")
    assert wm.property(":gripper", COMMON + "graspDetected") is False


def test_navigate_base_updates_location_and_pose(cell: TaskManager) -> None:
    sim, wm = cell.simulation, cell.wm
    report = run(cell, ("common:NavigateBase", {"location": ":nav_dock"}))
    assert report.ok, report.failure
    assert wm.related(":robot", AT) == [wm.iri(":nav_dock")]
    target = wm.pose_of(":nav_dock")
    assert math.dist(wm.pose_of(":robot").position[:2], target.position[:2]) < 1e-3
    assert math.dist(sim.base.pose().position[:2], target.position[:2]) < 1e-3
    # the arm went along, in the sim and in the world model
    assert _close_to(wm.pose_of(":gripper"), sim.gripper_pose(), 0.005)


def test_navigating_into_the_table_is_an_execution_failure(cell: TaskManager) -> None:
    wm = cell.wm
    with wm.transaction() as tx:
        tx.add_element(
            "skiros:NavigationLocation",
            id=":in_the_table",
            parent=":cell",
            relation="skiros:contain",
            pose=Pose((0.75, -0.25, 0.0)),
        )
    report = run(cell, ("common:NavigateBase", {"location": ":in_the_table"}))
    assert not report.ok and report.failure.kind is FailureKind.EXECUTION
    assert "collided" in report.failure.message
    assert wm.related(":robot", AT) == []  # it is nowhere named: between locations


def test_without_primitives_the_skills_fail_with_a_message(cell: TaskManager) -> None:
    """A skill manager without a robot (world model only): a typed failure, not a crash."""
    wm = cell.wm
    manager = SkillManager(wm, "bare", robot=":robot")
    manager.load_plugins(plugin_manager())
    tm = TaskManager(wm, [manager], trace=False)
    for name, params in (
        ("common:MoveArmToNamedPose", {"pose": "home"}),
        ("common:CloseGripper", {"gripper": ":gripper"}),
        ("common:NavigateBase", {"location": ":nav_dock"}),
    ):
        report = tm.run(Task("bare", tree=sequence(skill(name, **params))))
        assert not report.ok and report.failure.kind is FailureKind.EXECUTION
        assert "no primitives" in report.failure.message
