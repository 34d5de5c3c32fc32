"""Tomato perception on rendered, noisy RGB-D images of the mock plant, scored against its truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from devices.sim import build_sim
from devices.sim.camera import look_at
from primitives.perception.tomatoes import (
    Tomato,
    TomatoParams,
    TomatoTrack,
    cluster_trusses,
    detect_tomatoes,
    fuse_tomatoes,
    red_mask,
)
from skiros.world import WorldModel
from tests.conftest import SCENES


@pytest.fixture(scope="module")
def plant_sim():
    wm = WorldModel.from_scene(str(SCENES / "greenhouse_3truss.ttl"))
    sim = build_sim(wm, "ur10", seed=1, plant={"situation": "1"})  # Kinect v1 depth noise on
    yield sim
    sim.close()


def test_red_mask_keeps_red_only() -> None:
    img = np.zeros((20, 20, 3), np.uint8)
    img[2:10, 2:10] = (200, 20, 20)  # red
    img[12:18, 12:18] = (200, 150, 20)  # orange-yellow: not a tomato
    mask = red_mask(img)
    assert mask[5, 5] and not mask[15, 15] and mask.sum() == 64
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        red_mask(np.zeros((4, 4)))


def test_scanning_the_stem_finds_every_truss_within_6_cm(plant_sim) -> None:
    cam = plant_sim.cameras["wrist_camera"]
    params = TomatoParams()
    tracks: list[TomatoTrack] = []
    for z in (0.45, 0.65, 0.85, 1.05):
        pose = look_at((0.35, 0.0, z), (1.0, 0.0, z))
        rgb, depth, _ = cam.render(pose)
        noisy = cam.noise.apply(depth, cam.intrinsics, np.random.default_rng(int(z * 100)))
        tomatoes = detect_tomatoes(rgb, noisy, cam.intrinsics, pose, params)
        for t in tomatoes:
            assert params.radius_range[0] <= t.radius <= params.radius_range[1]
        tracks = fuse_tomatoes(tracks, tomatoes, params.merge_radius)
    assert any(t.views > 1 for t in tracks)  # the same tomato seen from several views is one track
    trusses = cluster_trusses([t.centre for t in tracks])
    truth = [t.centre for t in plant_sim.plant.truth()]
    assert len(trusses) == len(truth)
    for true in truth:
        assert min(math.dist(true, c.centre) for c in trusses) < 0.06


def test_fusion_merges_close_detections_and_keeps_far_ones() -> None:
    a = Tomato((0.0, 0.0, 0.5), 0.02, (0, 0), 10.0)
    b = Tomato((0.01, 0.0, 0.5), 0.02, (0, 0), 10.0)
    c = Tomato((0.2, 0.0, 0.5), 0.02, (0, 0), 10.0)
    tracks = fuse_tomatoes([], [a])
    tracks = fuse_tomatoes(tracks, [b, c])
    assert len(tracks) == 2
    assert tracks[0].views == 2 and tracks[0].centre[0] == pytest.approx(0.005)
    assert tracks[1].views == 1


def test_clusters_are_trusses_lowest_first() -> None:
    pts = [(0, 0, 0.5), (0.04, 0, 0.5), (0.0, 0.04, 0.51), (0, 0, 0.8), (0.04, 0, 0.8), (0.5, 0.5, 2.0)]
    trusses = cluster_trusses(pts, eps=0.06, min_tomatoes=2)
    assert [len(t.members) for t in trusses] == [3, 2]
    assert trusses[0].centre[2] < trusses[1].centre[2]
    assert cluster_trusses([]) == []


def test_mismatched_images_are_refused(plant_sim) -> None:
    cam = plant_sim.cameras["wrist_camera"]
    with pytest.raises(ValueError, match="must match the intrinsics"):
        detect_tomatoes(
            np.zeros((10, 10, 3), np.uint8), np.zeros((10, 10)), cam.intrinsics, look_at((0, 0, 0), (1, 0, 0))
        )
