"""The town simulation: sensors see the town, the base drives and stops at obstacles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from devices.sim.town_sim import build_town_sim
from skiros.device.interfaces import MotionStatus
from skiros.world import WorldModel
from skiros.world.pose import Pose

SCENE = "ontology/scenes/town_husky.ttl"


@pytest.fixture
def sim():
    wm = WorldModel.from_scene(SCENE)
    # a free spot on the western street of test town 0, facing east
    s = build_town_sim(wm, split="test", town=0, start=[-46.0, -10.0, 0.0], ladar_channels=8, ladar_azimuths=180)
    yield s
    s.close()


def test_sensors_see_the_town(sim) -> None:
    scan = sim.devices.get("ladar").scan()
    points = scan.points()
    assert len(points) > 200 and points[:, 2].max() > 1.5  # walls rise above the ground returns
    laser = sim.devices.get("laser").scan()
    assert laser.directions.shape == (271, 3) and np.isfinite(laser.ranges).any()
    frame = sim.devices.get("camera").capture()
    assert frame.rgb.shape == (150, 200, 3)
    labels = {sim.world.labels.get(int(b)) for b in np.unique(frame.segmentation)} - {None}
    assert "asphalt" in labels and "wall" in labels


def test_the_base_drives_and_collides(sim) -> None:
    base = sim.base
    motion = base.follow_path([Pose((-42.0, -10.0, 0.0))])
    for _ in range(200):
        sim.clock.advance(0.1)
        if motion.done:
            break
    assert motion.status is MotionStatus.SUCCEEDED
    assert math.dist((base.state.x, base.state.y), (-42.0, -10.0)) < 0.2
    assert base.state.odometer == pytest.approx(4.0, abs=0.3)
    nearest = min(sim.town.buildings, key=lambda b: b.distance(np.array([[-42.0, -10.0]]))[0])
    cx, cy = nearest.centre
    motion = base.follow_path([Pose((cx, cy, 0.0))])
    for _ in range(600):
        sim.clock.advance(0.1)
        if motion.done:
            break
    assert motion.status is MotionStatus.FAILED and "base collided with" in motion.message
