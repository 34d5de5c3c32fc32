"""Grounding with learned relations: the right object wins, low confidence asks for a prediction,
and the prediction lands where the constraint holds."""

from __future__ import annotations

import numpy as np
import pytest

from skills.navigation.grammar import parse_command
from skills.navigation.grounding import Viewpoint, best, ground, joint, predict_location
from skills.navigation.relations import train_relations
from skills.navigation.semantics import Footprint, holds, landmark_frame
from skills.navigation.town_model import Candidate

VIEW = Viewpoint(0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def models():
    return train_relations(1000, seed=3)


def _car(x: float, y: float, cid: str = "car") -> Candidate:
    return Candidate(cid, {"car": 0.9, "traffic_barrel": 0.05}, Footprint.square(x, y, 2.0), "detection")


def _barrel(x: float, y: float, cid: str) -> Candidate:
    return Candidate(cid, {"traffic_barrel": 0.8, "car": 0.1}, Footprint.square(x, y, 0.6), "detection")


def test_the_barrel_behind_the_car_wins(models) -> None:
    pool = [_car(10.0, 0.0), _barrel(16.0, 0.5, "behind"), _barrel(4.0, 3.0, "before"), _barrel(10.0, 8.0, "beside")]
    target = parse_command("Navigate to a traffic barrel that is behind the car.").goal.target
    scores = ground(target, pool, models, VIEW)
    goal, confidence = best(scores)
    assert goal == "behind" and confidence > 0.5
    assert scores["before"] < 0.2


def test_no_barrel_behind_means_low_confidence_and_a_prediction(models) -> None:
    car = _car(10.0, 0.0)
    pool = [car, _barrel(4.0, 3.0, "before")]
    target = parse_command("Navigate to a traffic barrel that is behind the car.").goal.target
    _, confidence = best(ground(target, pool, models, VIEW))
    assert confidence < 0.5
    xs, ys = np.meshgrid(np.arange(-5.0, 30.0, 0.5), np.arange(-15.0, 15.0, 0.5))
    cells = np.stack([xs.ravel(), ys.ravel()], axis=1)
    spot, p = predict_location(target, pool, models, VIEW, cells, np.ones(len(cells), dtype=bool))
    assert spot is not None and p > 0.8
    frame = landmark_frame(car.footprint, VIEW.xy)
    assert holds("behind", spot[None], car.footprint, frame)[0]  # the reference semantics agrees
    assert np.linalg.norm(spot - car.centre) < 6.0  # the nearest place that fits


def test_joint_grounding_prefers_the_cheaper_landmark() -> None:
    goals = {"barrel": 0.9}
    landmarks = {"car_far": 0.9, "car_near": 0.85}
    costs = {("barrel", "car_far"): 80.0, ("barrel", "car_near"): 20.0}
    pair = joint(goals, landmarks, lambda g, a: costs[(g, a)])
    assert pair.landmark == "car_near" and pair.goal == "barrel"


def test_the_building_near_the_car_by_its_wall(models) -> None:
    near = Candidate("near", {"building": 1.0}, Footprint.square(17.5, 0.0, 10.0), "building")
    far = Candidate("far", {"building": 1.0}, Footprint.square(10.0, -25.0, 10.0), "building")
    target = parse_command("Navigate to the building that is near the car.").goal.target
    scores = ground(target, [_car(10.0, 0.0), near, far], models, VIEW)
    assert best(scores)[0] == "near" and scores["near"] > 0.5 > scores["far"]


def test_the_car_meant_is_the_one_in_view(models) -> None:
    """Two cars: one 12 m ahead (in the camera's view), one 8 m behind the robot. "The car" is the
    one the robot looks at, although the other is nearer."""
    from skills.navigation.grounding import salient

    pool = [_car(12.0, 0.0, "ahead"), _car(-8.0, 0.0, "behind_me")]
    landmark = parse_command("Navigate to the left of the car.").goal.target
    scores = salient(ground(landmark, pool, models, VIEW), {c.id: c for c in pool}, VIEW)
    assert best(scores)[0] == "ahead"
    turned = Viewpoint(0.0, 0.0, np.pi)  # looking the other way, the other car is meant
    assert best(salient(ground(landmark, pool, models, turned), {c.id: c for c in pool}, turned))[0] == "behind_me"
