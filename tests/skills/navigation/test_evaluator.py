"""The independent judge: right object, right region, action constraint kept — on hand-made truth."""

from __future__ import annotations

import math

import pytest

from skills.navigation.evaluator import TruthObject, judge, resolve
from skills.navigation.grammar import parse_command
from skills.navigation.semantics import Footprint

START = (0.0, 0.0, 0.0)  # the robot at the origin, looking along +x
CAR = TruthObject("car_1", "car", Footprint.square(10.0, 0.0, 2.0))
BARREL_BEHIND = TruthObject("barrel_1", "traffic_barrel", Footprint.square(16.0, 0.0, 0.6))
BARREL_BEFORE = TruthObject("barrel_2", "traffic_barrel", Footprint.square(4.0, 3.0, 0.6))
TRUTH = [CAR, BARREL_BEHIND, BARREL_BEFORE]


def test_resolve_finds_the_barrel_behind_the_car() -> None:
    command = parse_command("Navigate to a traffic barrel that is behind the car.")
    assert [o.id for o in resolve(command.goal.target, TRUTH, START)] == ["barrel_1"]


def test_success_and_wrong_goal() -> None:
    command = parse_command("Navigate to a traffic barrel that is behind the car.")
    around_left = [(0.0, 0.0), (8.0, 4.0), (13.0, 3.0), (15.0, 1.5)]
    assert judge(command, TRUTH, START, around_left).success
    wrong = judge(command, TRUTH, START, [(0.0, 0.0), (3.0, 1.5)])
    assert not wrong.success and wrong.kind == "wrong goal"
    nowhere = judge(command, TRUTH, START, [(0.0, 0.0), (0.0, -10.0)])
    assert nowhere.kind == "not at goal"


def test_the_action_constraint_along_the_path() -> None:
    right = parse_command("Stay to the right of the car; navigate to a traffic barrel that is behind the car.")
    by_the_left = [(0.0, 0.0), (8.0, 4.0), (13.0, 3.0), (15.0, 1.5)]
    by_the_right = [(x, -y) for x, y in by_the_left]
    assert judge(right, TRUTH, START, by_the_right).success
    verdict = judge(right, TRUTH, START, by_the_left)
    assert not verdict.success and verdict.kind == "constraint violated" and "car_1" in verdict.message


def test_a_goal_on_the_forbidden_side_is_its_own_kind_of_failure() -> None:
    """Stay to the left of the car, a barrel to the right of it within the guarded band: any way there
    crosses the forbidden side, and the judge says so apart from an ordinary violation."""
    right_barrel = TruthObject("barrel_3", "traffic_barrel", Footprint.square(10.0, -5.0, 0.6))
    command = parse_command(
        "Stay to the left of the car; navigate to a traffic barrel that is to the right of the car."
    )
    verdict = judge(command, [CAR, right_barrel], START, [(0.0, 0.0), (5.0, -3.0), (9.0, -4.0)])
    assert not verdict.success and verdict.kind == "goal on the forbidden side"
    behind = parse_command("Stay to the left of the car; navigate to a traffic barrel that is behind the car.")
    by_the_right = [(0.0, 0.0), (8.0, -4.0), (13.0, -3.0), (15.0, -1.5)]
    assert judge(behind, TRUTH, START, by_the_right).kind == "constraint violated"


def test_regions_and_the_robot_as_landmark() -> None:
    back = parse_command("Navigate to the back of the car.")
    assert judge(back, TRUTH, START, [(0.0, 0.0), (14.0, 0.5)]).success
    assert not judge(back, TRUTH, START, [(0.0, 0.0), (7.0, 0.0)]).success
    behind_robot = parse_command("Navigate to a traffic barrel that is behind the robot.")
    in_front = parse_command("Navigate to a traffic barrel that is in front of the robot.")
    turned = (20.0, 0.0, math.pi)  # at x = 20 facing -x: barrel_1 (x = 16) is in front, none behind
    assert [o.id for o in resolve(in_front.goal.target, TRUTH, turned)] == ["barrel_1"]
    assert resolve(behind_robot.goal.target, TRUTH, turned) == []
    away = (12.0, 0.0, 0.0)  # at x = 12 facing +x: barrel_1 is ahead, barrel_2 (x = 4) behind
    assert [o.id for o in resolve(behind_robot.goal.target, TRUTH, away)] == ["barrel_2"]


def test_the_meant_landmark() -> None:
    other_car = TruthObject("car_2", "car", Footprint.square(4.0, -12.0, 2.0))
    truth = [*TRUTH, other_car]
    command = parse_command("Navigate to a traffic barrel that is behind the car.")
    assert [o.id for o in resolve(command.goal.target, truth, START, {"car": "car_2"})] == []
    assert [o.id for o in resolve(command.goal.target, truth, START, {"car": "car_1"})] == ["barrel_1"]


def test_near_is_the_gap_between_footprints() -> None:
    # a 10 m square building whose west wall stands 1.5 m east of the car: its middle is 7.5 m away
    building = TruthObject("building_1", "building", Footprint.square(17.5, 0.0, 10.0))
    far = TruthObject("building_2", "building", Footprint.square(10.0, 30.0, 10.0))
    command = parse_command("Navigate to the building that is near the car.")
    assert [o.id for o in resolve(command.goal.target, [CAR, building, far], START)] == ["building_1"]
    point = building.footprint.nearest_to(CAR.footprint)  # on the west wall, 1.5 m from the car
    assert point[0] == pytest.approx(12.5) and CAR.footprint.distance(point[None])[0] == pytest.approx(1.5)
