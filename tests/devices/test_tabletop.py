"""The tabletop world of seed 004: deterministic scenes, objects resting, saved moments, scoring."""

import numpy as np
import pytest

from devices.sim.tabletop import TABLE_TOP, TabletopWorld
from devices.sim.tabletop_objects import OBJECTS
from devices.sim.tabletop_scoring import inside, resting_on, task_success, upside_down
from skiros.world.pose import Pose


@pytest.fixture(scope="module")
def world():
    w = TabletopWorld(4)
    yield w
    w.close()


def test_a_seed_draws_one_scene_and_every_object_rests_on_the_table(world):
    again = TabletopWorld(4)
    try:
        for name in OBJECTS:
            a, b = world.true_pose(name).position, again.true_pose(name).position
            assert np.allclose(a, b, atol=1e-6)
            assert TABLE_TOP < a[2] < TABLE_TOP + 0.06  # on the table, not sunk, not flying
    finally:
        again.close()
    other = TabletopWorld(5)
    try:
        assert not np.allclose(other.true_pose("banana").position, world.true_pose("banana").position)
    finally:
        other.close()


def test_the_cup_lies_on_its_side_and_the_cameras_see(world):
    axis = world.true_pose("blue_cup").as_matrix()[:3, 2]
    assert abs(axis[2]) < 0.2
    frame = world.base_camera.capture()
    assert frame.rgb.shape == (240, 424, 3) and np.isfinite(frame.depth).any()


def test_a_saved_moment_comes_back(world):
    before = world.true_pose("green_cube")
    handle = world.save_state()
    world.move_object("green_cube", Pose((0.7, 0.0, 0.3)))
    world.wait(0.5)
    world.restore_state(handle)
    assert np.allclose(world.true_pose("green_cube").position, before.position, atol=1e-6)


def test_outcome_predicates():
    basket = Pose((0.6, 0.0, 0.05))
    assert inside(Pose((0.62, 0.01, 0.02)), basket, (0.26, 0.2, 0.1))
    assert not inside(Pose((0.8, 0.0, 0.02)), basket, (0.26, 0.2, 0.1))
    yellow = Pose((0.5, 0.0, 0.025))
    assert resting_on(Pose((0.505, 0.0, 0.075)), 0.025, yellow, (0.05, 0.05, 0.05))
    assert not resting_on(Pose((0.56, 0.0, 0.025)), 0.025, yellow, (0.05, 0.05, 0.05))
    flipped = Pose((0.5, 0.0, 0.1), (1.0, 0.0, 0.0, 0.0))
    assert upside_down(flipped) and not upside_down(Pose((0.5, 0.0, 0.1)))
    assert task_success(
        "cup",
        Pose((0.5, 0.0, 0.115), (1.0, 0.0, 0.0, 0.0)),
        Pose((0.5, 0.0, 0.035)),
        (0.074, 0.074, 0.09),
        (0.14, 0.14, 0.07),
    )
    with pytest.raises(KeyError):
        task_success("juggle", flipped, yellow, (1, 1, 1), (1, 1, 1))


def test_the_objects_vary_per_seed_within_their_ranges_and_as_made_without():
    from devices.sim.tabletop_objects import VARIATION

    sizes = []
    for seed in (0, 1):
        w = TabletopWorld(seed)
        try:
            sizes.append({n: w.objects[n].size for n in OBJECTS})
            lo, hi = VARIATION["green_cube"]["edge"]
            assert lo <= w.objects["green_cube"].size[0] <= hi
            for name in OBJECTS:  # resting on the table whatever its size
                z = w.true_pose(name).position[2]
                assert TABLE_TOP < z < TABLE_TOP + 0.07
        finally:
            w.close()
    assert sizes[0]["banana"] != sizes[1]["banana"] and sizes[0]["green_cube"] != sizes[0]["yellow_cube"]
    plain = TabletopWorld(0, varied=False)
    try:
        assert plain.objects["green_cube"].size == (0.05, 0.05, 0.05)
        # the layout is the seed's with and without the variation
        varied = TabletopWorld(0)
        try:
            assert np.allclose(plain.true_pose("basket").position[:2], varied.true_pose("basket").position[:2])
        finally:
            varied.close()
    finally:
        plain.close()
