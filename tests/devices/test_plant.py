"""The mock tomato plant: situations drawn from the distribution, bodies the camera sees, truth for scoring."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from devices.plugin import PLANT_OPTIONS as PLANT_SCHEMA
from devices.sim import SimModelError, build_sim
from devices.sim.camera import look_at
from devices.sim.plant import (
    FOUR_TRUSS,
    PLANT_OPTIONS,
    SITUATIONS,
    THREE_TRUSS,
    PlantType,
    plant_type_for,
    sample_plant,
)
from skiros.world import WorldModel
from tests.conftest import SCENES


@pytest.mark.parametrize("situation", SITUATIONS)
def test_situations_have_their_occlusions_and_extra_trusses(situation: str) -> None:
    for seed in range(20):
        spec = sample_plant(situation, seed)
        n = 4 if situation == "4" else 3
        assert len(spec.trusses) == n
        heights = [t.centre[2] for t in spec.trusses]
        gaps = np.diff(heights)
        t = FOUR_TRUSS if situation == "4" else THREE_TRUSS
        assert np.all(gaps > t.gap_range[0] - 0.01) and np.all(gaps < t.gap_range[1] + 0.01)
        assert spec.level_height > heights[-1]
        expected = {"1": 0, "2.1": 1, "2.2": 1, "2.3": 2, "3.1": 0, "3.2": 0, "3.3": 1, "4": 1}[situation]
        assert len(spec.occluded) == expected
        assert [leaf.occludes for leaf in spec.leaves if leaf.occludes] == list(spec.occluded)
        assert (spec.extra is not None) == situation.startswith("3.")
        if situation == "2.1":
            assert spec.occluded == (1,)
        if situation == "3.1":
            assert min(abs(spec.extra.centre[2] - h) for h in heights) <= 0.06
        if situation == "3.2":
            assert any(a < spec.extra.centre[2] < b for a, b in itertools.pairwise(heights))


def test_the_draw_is_fixed_by_the_seed() -> None:
    assert sample_plant("2.3", 7) == sample_plant("2.3", 7)
    assert sample_plant("2.3", 7) != sample_plant("2.3", 8)


def test_bad_input_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown situation '5'"):
        sample_plant("5", 0)
    with pytest.raises(ValueError, match="n_trusses"):
        PlantType(n_trusses=0)


def test_the_leaf_hides_the_truss_from_the_front_not_from_the_side() -> None:
    wm = WorldModel.from_scene(str(SCENES / "greenhouse_3truss.ttl"))
    sim = build_sim(wm, "ur10", seed=3, plant={"situation": "2.1"}, camera_noise=None)
    try:
        truth = sim.plant.truth()
        hidden = next(t for t in truth if t.occluded)
        assert not wm.instances_of("skiros:Measurement")  # the world model learns nothing
        cam = sim.cameras["wrist_camera"]
        tomato_bodies = set(sim.plant.bodies[1 : 1 + sum(len(t.tomatoes) for t in sim.plant.spec.trusses)])
        first = 1 + sum(len(t.tomatoes) for t in sim.plant.spec.trusses[: hidden.index - 1])
        hidden_bodies = set(sim.plant.bodies[first : first + len(sim.plant.spec.trusses[hidden.index - 1].tomatoes)])
        assert hidden_bodies <= tomato_bodies
        z = hidden.centre[2]

        def seen(eye: tuple[float, float, float]) -> int:
            _, _, seg = cam.render(look_at(eye, (1.0, 0.0, z)))
            return int(np.isin(seg, list(hidden_bodies)).sum())

        front = seen((0.35, 0.0, z))
        side = max(seen((1.0 - 0.6 * np.cos(a), 0.6 * np.sin(a), z)) for a in (np.pi / 3, -np.pi / 3))
        assert front < 50 < side
    finally:
        sim.close()


def test_the_realistic_level_keeps_the_clean_draw_and_adds_a_greenhouse() -> None:
    for seed in range(10):
        clean, real = sample_plant("3.3", seed), sample_plant("3.3", seed, realism="realistic")
        assert [t.tomatoes for t in real.trusses] == [t.tomatoes for t in clean.trusses]  # the same plant…
        assert real.occluded == clean.occluded and real.extra.tomatoes == clean.extra.tomatoes
        assert real.lighting is not None and clean.lighting is None and clean.realism == "clean"
        # …ripening from the bottom up: the lowest truss ripest
        mean = [float(np.mean(t.ripeness)) for t in real.trusses]
        assert all(0.0 <= r <= 1.0 for t in real.trusses for r in t.ripeness) and mean[0] > mean[-1]
        kinds = [d.kind for d in real.distractors]
        assert kinds.count("clip") == 4 and kinds.count("label") == 1 and kinds.count("stem") == 1  # + 3.x's own
        partial = [leaf for leaf in real.leaves if leaf.covers is not None]
        assert len(partial) == 2 and not {leaf.covers for leaf in partial} & set(real.occluded)
        assert len(real.backdrop) > 5
    with pytest.raises(ValueError, match="unknown realism 'dusk'"):
        sample_plant("1", 0, realism="dusk")


def test_a_realistic_plant_is_lit_and_its_camera_believes_a_slightly_wrong_pose() -> None:
    wm = WorldModel.from_scene(str(SCENES / "greenhouse_3truss.ttl"))
    sim = build_sim(wm, "ur10", seed=2, plant={"situation": "1", "realism": "realistic"})
    try:
        cam = sim.cameras["wrist_camera"]
        assert sim.world.lighting is not None and cam.pose_noise is not None
        frame = cam.capture()
        d, a = frame.camera_pose.distance_to(cam.extrinsics())
        assert 0 < d < 0.012 and 0 < a < math.radians(2.0)
        # green and half-red tomatoes: the rendered fruit is not all red (scored on the segmentation)
        ids = [b for bodies in sim.plant.tomato_bodies for b in bodies]
        pose = look_at((0.35, 0.0, 0.7), (1.0, 0.0, 0.7))
        rgb, _, seg = cam.render(pose)
        fruit = rgb[np.isin(seg, ids)].astype(float)
        assert len(fruit) > 500 and (fruit[:, 1] > fruit[:, 0]).mean() > 0.05
    finally:
        sim.close()
    clean = build_sim(WorldModel.from_scene(str(SCENES / "greenhouse_3truss.ttl")), "ur10", plant={"situation": "1"})
    try:
        cam = clean.cameras["wrist_camera"]
        assert clean.world.lighting is None and cam.capture().camera_pose == cam.extrinsics()
    finally:
        clean.close()


def test_plant_options_change_the_layout_and_a_plant_the_scene_contradicts_is_refused() -> None:
    wm = WorldModel.from_scene(str(SCENES / "greenhouse_3truss.ttl"))
    assert plant_type_for(3, "1") == THREE_TRUSS and plant_type_for(4, "2.1") == FOUR_TRUSS
    wide = plant_type_for(3, "1", spacing=0.24, tomatoes=[7, 9], peduncle=0.06, neighbour_distance=0.45, leaves=4)
    assert wide.gap_mean == 0.24 and wide.gap_range == pytest.approx((0.18, 0.31)) and wide.tomatoes == (7, 9)
    spec = sample_plant("3.1", 5, wide)
    assert all(len(t.tomatoes) >= 7 for t in spec.trusses) and math.hypot(*spec.neighbour_stem) > 0.44
    for bad, message in (
        ({"trusses": 4}, "the simulated plant has 4 trusses but the scene's plant expects 3"),
        ({"situation": "4"}, "situation 4 is the 4-truss plant type"),
        ({"colour": "red"}, "unknown option colour"),
        ({"spacing": -0.1}, "spacing"),
        ({"tomatoes": "many"}, "tomatoes"),
    ):
        with pytest.raises(SimModelError, match=message):
            build_sim(wm, "ur10", plant={"situation": "1", **bad})
    four = build_sim(WorldModel.from_scene(str(SCENES / "greenhouse_4truss.ttl")), "ur10", plant={"situation": "2.2"})
    try:
        assert len(four.plant.truth()) == 4  # the scene's plant type, not always the 3-truss one
    finally:
        four.close()


def test_the_task_files_plant_schema_names_the_plants_options() -> None:
    assert set(PLANT_SCHEMA["properties"]) == set(PLANT_OPTIONS)
