"""Tomato perception on rendered, noisy RGB-D images, scored against what was rendered.

A small scene of known objects (tomatoes of every ripeness beside red things that are not tomatoes)
checks each cue of the detector; the mock plant, clean and realistic, checks the whole scan.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pybullet as p
import pytest

from devices.sim import DEFAULT_INTRINSICS, build_sim
from devices.sim.camera import SimRGBDCamera, look_at
from devices.sim.noise import DepthNoise
from devices.sim.pose_noise import PoseNoise
from primitives.perception.tomatoes import (
    Tomato,
    TomatoParams,
    TomatoTrack,
    circle_fit,
    cluster_trusses,
    detect_tomatoes,
    fruit_mask,
    fuse_tomatoes,
    hue_saturation_value,
    sphere_bulge,
    tomato_candidates,
)
from skiros.world import WorldModel
from skiros.world.pose import Pose
from tests.conftest import SCENES

RED, TURNING, GREEN = (0.80, 0.10, 0.06, 1.0), (0.86, 0.50, 0.14, 1.0), (0.47, 0.62, 0.22, 1.0)
LEAF = (0.18, 0.50, 0.14, 1.0)


class Bench:
    """A DIRECT pybullet world of visual bodies and a Kinect-like camera looking along +x at z = 0.5 m."""

    def __init__(self) -> None:
        self.client = p.connect(p.DIRECT)
        self.pose = look_at((0.35, 0.0, 0.5), (1.0, 0.0, 0.5))

    def body(self, shape: int, position: tuple[float, float, float], rgba: tuple, **kw: object) -> int:
        vis = p.createVisualShape(shape, rgbaColor=list(rgba), physicsClientId=self.client, **kw)
        return p.createMultiBody(0, -1, vis, basePosition=position, physicsClientId=self.client)

    def capture(self, noise: DepthNoise | None = None, seed: int = 0):  # type: ignore[no-untyped-def]
        cam = SimRGBDCamera(self, "cam", lambda: self.pose, DEFAULT_INTRINSICS, noise or DepthNoise.kinect_v1(), seed)
        return cam.capture()

    def close(self) -> None:
        p.disconnect(self.client)


@pytest.fixture
def bench() -> Iterator[Bench]:
    b = Bench()
    yield b
    b.close()


def test_fruit_colours_pass_and_foliage_and_background_do_not() -> None:
    colours = {
        "red": (204, 26, 15),
        "turning": (219, 128, 36),
        "mature green": (120, 158, 56),
        "leaf": (46, 128, 36),
        "white": (240, 240, 235),
        "grey": (120, 120, 118),
        "black": (6, 4, 3),
    }
    img = np.zeros((10, 10 * len(colours), 3), np.uint8)
    for i, c in enumerate(colours.values()):
        img[:, 10 * i : 10 * i + 10] = c
    mask = fruit_mask(img)
    passed = {name for i, name in enumerate(colours) if mask[5, 10 * i + 5]}
    assert passed == {"red", "turning", "mature green"}
    hue = hue_saturation_value(img[:1, ::10])[0]
    assert abs(hue[0, 0]) < 5 and 25 < hue[0, 1] < 45 and 70 < hue[0, 2] < 95 and hue[0, 3] > 100
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        fruit_mask(np.zeros((4, 4)))


def test_a_circle_and_a_bulge_are_measured() -> None:
    angles = np.linspace(0.0, math.pi, 40)  # half a circle
    cu, cv, r, rms, arc = circle_fit(10.0 + 7.0 * np.cos(angles), 20.0 + 7.0 * np.sin(angles))
    assert (cu, cv, r) == pytest.approx((10.0, 20.0, 7.0), abs=1e-6) and rms < 1e-6 and 170 <= arc <= 190
    x, y = np.meshgrid(np.linspace(-0.015, 0.015, 20), np.linspace(-0.015, 0.015, 20))
    x, y = x.ravel(), y.ravel()
    rise = np.sqrt(np.clip(0.02**2 - x * x - y * y, 0.0, None))
    sphere, _ = sphere_bulge(x, y, 0.6 - rise + 0.1 * x, rise)
    plane, _ = sphere_bulge(x, y, 0.6 + 0.1 * x, rise)
    assert sphere == pytest.approx(1.0, abs=1e-6) and plane == pytest.approx(0.0, abs=1e-6)


def test_tomatoes_of_every_ripeness_are_found_and_red_things_that_are_not_are_not(bench: Bench) -> None:
    tomatoes = {(1.0, 0.12, 0.55): RED, (1.0, 0.0, 0.55): TURNING, (1.0, -0.12, 0.55): GREEN}
    for centre, rgba in tomatoes.items():
        bench.body(p.GEOM_SPHERE, centre, rgba, radius=0.021)
    bench.body(p.GEOM_BOX, (1.0, 0.12, 0.42), RED, halfExtents=[0.001, 0.03, 0.0175])  # a label
    bench.body(p.GEOM_BOX, (1.0, 0.0, 0.42), RED, halfExtents=[0.008, 0.013, 0.015])  # a clip
    bench.body(p.GEOM_CYLINDER, (1.0, -0.2, 0.5), (0.46, 0.22, 0.21, 1.0), radius=0.013, length=0.6)  # a stem
    bench.body(p.GEOM_BOX, (1.15, 0.0, 0.5), LEAF, halfExtents=[0.002, 0.4, 0.3])  # foliage behind
    for seed in range(3):
        frame = bench.capture(seed=seed)
        found = detect_tomatoes(frame.rgb, frame.depth, DEFAULT_INTRINSICS, frame.camera_pose)
        assert len(found) == 3, [t.centre for t in found]
        for t in found:
            true = min(tomatoes, key=lambda c: math.dist(c, t.centre))
            assert math.dist(true, t.centre) < 0.006 and abs(t.radius - 0.021) < 0.004
        hues = sorted(t.hue for t in found)
        assert hues[0] < 10 and 20 < hues[1] < 50 and hues[2] > 60  # red, turning, green
    rejected = {c.rejected for c in tomato_candidates(frame.rgb, frame.depth, DEFAULT_INTRINSICS, frame.camera_pose)}
    assert rejected - {None}  # the label, the clip and the stem were candidates, and refused


def test_a_tomato_half_behind_a_leaf_is_placed_by_its_visible_outline(bench: Bench) -> None:
    bench.body(p.GEOM_SPHERE, (1.0, 0.0, 0.5), RED, radius=0.021)
    bench.body(p.GEOM_BOX, (0.95, -0.02, 0.5), LEAF, halfExtents=[0.002, 0.02, 0.05])  # hides the tomato's left half
    frame = bench.capture()
    found = detect_tomatoes(frame.rgb, frame.depth, DEFAULT_INTRINSICS, frame.camera_pose)
    assert len(found) == 1
    # the sensor's dropout at the rim shaves the outline a little: the radius is a few millimetres short
    assert math.dist(found[0].centre, (1.0, 0.0, 0.5)) < 0.008 and abs(found[0].radius - 0.021) < 0.005


@pytest.mark.parametrize("realism", ["clean", "realistic"])
def test_scanning_the_stem_finds_every_truss_within_6_cm(realism: str) -> None:
    wm = WorldModel.from_scene(str(SCENES / "greenhouse_3truss.ttl"))
    sim = build_sim(wm, "ur10", seed=1, plant={"situation": "1", "realism": realism})
    try:
        held = [Pose()]
        # a Kinect v1 held where the test wants it, in the plant's light; at the realistic level the
        # pose it reports is off by a calibration error and a jitter, as the wrist camera's
        noise = PoseNoise() if realism == "realistic" else None
        cam = SimRGBDCamera(sim.world, "probe", lambda: held[0], DEFAULT_INTRINSICS, DepthNoise(), 1, pose_noise=noise)
        params = TomatoParams()
        tracks: list[TomatoTrack] = []
        for z in (0.45, 0.65, 0.85, 1.05):
            for side in (-0.3, 0.0, 0.3):
                held[0] = look_at((1.0 - 0.65 * math.cos(side), 0.65 * math.sin(side), z), (1.0, 0.0, z))
                frame = cam.capture()
                tomatoes = detect_tomatoes(frame.rgb, frame.depth, cam.intrinsics, frame.camera_pose, params)
                for t in tomatoes:
                    assert params.radius_range[0] <= t.radius <= params.radius_range[1]
                tracks = fuse_tomatoes(tracks, tomatoes, params.merge_radius)
        assert any(t.views > 1 for t in tracks)  # the same tomato seen from several views is one track
        trusses = cluster_trusses([t.centre for t in tracks])
        truth = [t.centre for t in sim.plant.truth()]
        assert len(trusses) == len(truth)
        for true in truth:
            assert min(math.dist(true, c.centre) for c in trusses) < 0.06
    finally:
        sim.close()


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


def test_a_cluster_of_more_tomatoes_than_a_truss_has_is_two_trusses_that_touch() -> None:
    # two rows of six tomatoes each, the rows' ends 5 cm apart: one DBSCAN cluster of 12
    left = [(-0.05 - 0.042 * i, 0.0, 0.5) for i in range(6)]
    right = [(0.0 + 0.042 * i, 0.02, 0.52) for i in range(6)]
    assert [len(t.members) for t in cluster_trusses(left + right)] == [12]
    split = cluster_trusses(left + right, max_tomatoes=9)
    assert sorted(sorted(t.members) for t in split) == [list(range(6)), list(range(6, 12))]


def test_mismatched_images_and_bad_parameters_are_refused() -> None:
    with pytest.raises(ValueError, match="must match the intrinsics"):
        detect_tomatoes(
            np.zeros((10, 10, 3), np.uint8), np.zeros((10, 10)), DEFAULT_INTRINSICS, look_at((0, 0, 0), (1, 0, 0))
        )
    with pytest.raises(ValueError, match="hue_range"):
        TomatoParams(hue_range=(50.0, 10.0))
    with pytest.raises(ValueError, match="min_tomatoes"):
        TomatoParams(min_tomatoes=0)
