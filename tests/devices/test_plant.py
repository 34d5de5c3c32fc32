"""The mock tomato plant: situations drawn from the distribution, bodies the camera sees, truth for scoring."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from devices.sim import build_sim
from devices.sim.camera import look_at
from devices.sim.plant import FOUR_TRUSS, SITUATIONS, THREE_TRUSS, PlantType, sample_plant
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
