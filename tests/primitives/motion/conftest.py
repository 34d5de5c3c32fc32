"""Shared robot models (loaded once per session: a load costs tens of milliseconds) and a wall scene."""

from __future__ import annotations

import numpy as np
import pytest

from primitives.motion import CollisionChecker, Obstacle, RobotModel, panda_model, ur10_model
from skiros.world.pose import Pose

UR10_HOME = np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0])
PANDA_HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
#: A wall in front of the UR10, between two tool poses at y = ±0.4 (base frame).
UR10_WALL = Obstacle("wall", (0.8, 0.05, 1.0), Pose((0.7, 0.0, 0.3)))


@pytest.fixture(scope="session")
def ur10() -> RobotModel:
    return ur10_model()


@pytest.fixture(scope="session")
def panda() -> RobotModel:
    return panda_model()


@pytest.fixture(params=["ur10", "panda"])
def robot_and_home(request, ur10: RobotModel, panda: RobotModel) -> tuple[RobotModel, np.ndarray]:
    return (ur10, UR10_HOME) if request.param == "ur10" else (panda, PANDA_HOME)


@pytest.fixture
def wall_problem(ur10: RobotModel) -> tuple[CollisionChecker, np.ndarray, np.ndarray]:
    """A checker with the wall and two IK solutions on either side of it."""
    checker = CollisionChecker(ur10, [UR10_WALL])
    a = ur10.ik(Pose.from_xyz_rpy(0.7, 0.4, 0.3, roll=np.pi), UR10_HOME)
    b = ur10.ik(Pose.from_xyz_rpy(0.7, -0.4, 0.3, roll=np.pi), UR10_HOME)
    assert a.ok and b.ok
    return checker, a.q, b.q
