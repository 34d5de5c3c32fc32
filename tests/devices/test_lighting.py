"""Uneven light and the camera-pose belief: what the realistic greenhouse adds to a camera's frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from devices.sim import DEFAULT_INTRINSICS
from devices.sim.lighting import LightPatch, SceneLighting
from devices.sim.pose_noise import PoseNoise
from skiros.world.pose import Pose

K = DEFAULT_INTRINSICS


def flat_wall(distance: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A grey wall ``distance`` in front of an identity camera, and its depth."""
    return np.full((K.height, K.width, 3), 100, np.uint8), np.full((K.height, K.width), distance, np.float32)


def test_a_patch_brightens_or_shades_the_surface_around_its_centre_in_the_world() -> None:
    rgb, depth = flat_wall()
    sun = SceneLighting(patches=(LightPatch((0.0, 0.0, 1.0), 0.1, 0.5),))
    shade = SceneLighting(patches=(LightPatch((0.0, 0.0, 1.0), 0.1, -0.5),))
    rng = np.random.default_rng(0)
    centre, corner = (K.height // 2, K.width // 2), (0, 0)
    lit, dark = sun.apply(rgb, depth, Pose(), K, rng), shade.apply(rgb, depth, Pose(), K, rng)
    assert lit[centre][0] == 150 and dark[centre][0] == 50 and lit[corner][0] == dark[corner][0] == 100
    # the patch stays on the world point: a camera moved 0.3 m to the right sees it 0.3 m to its left
    moved = sun.apply(rgb, depth, Pose((0.3, 0.0, 0.0)), K, rng)
    u = round(K.cx - 0.3 * K.fx)
    assert moved[K.height // 2, u][0] == 150 and moved[centre][0] < 110
    # in a plant frame: the patch's centre and the sun's direction move with it
    framed = sun.in_frame(Pose((1.0, 0.0, 0.0), (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))))
    assert framed.patches[0].centre == pytest.approx((1.0, 0.0, 1.0))
    assert framed.direction == pytest.approx((-0.3, -0.5, 1.0))


def test_auto_exposure_noise_and_the_renderers_light() -> None:
    rgb, depth = flat_wall()
    light = SceneLighting.greenhouse(np.random.default_rng(4), (1.0, 0.0, 0.6))
    assert light.shadows and 4 <= len(light.patches) <= 7 and light.exposure_target > 0
    out = light.apply(rgb, depth, Pose((5.0, 5.0, 5.0)), K, np.random.default_rng(1))  # no patch reaches the wall
    assert out.dtype == np.uint8 and out.std() > 1.0  # the sensor's noise
    assert abs(np.median(out) - light.exposure_target) < 0.6 * light.exposure_target  # exposed to its target ±15 %
    again = light.apply(rgb, depth, Pose((5.0, 5.0, 5.0)), K, np.random.default_rng(1))
    assert np.array_equal(out, again)  # seeded: the same image
    opts = light.render_options()
    assert opts["shadow"] == 1 and opts["lightDirection"] == list(light.direction)
    with pytest.raises(ValueError, match="gain"):
        LightPatch((0, 0, 0), 0.1, -1.5)
    with pytest.raises(ValueError, match="direction"):
        SceneLighting(direction=(0.0, 0.0, 0.0))


def test_the_believed_camera_pose_is_off_by_a_calibration_error_and_a_jitter() -> None:
    noise = PoseNoise()
    rng = np.random.default_rng(0)
    errors = [noise.calibration_error(rng) for _ in range(400)]
    shifts = np.array([math.dist(e.position, (0, 0, 0)) for e in errors])
    turns = np.degrees([Pose().distance_to(e)[1] for e in errors])
    # σ 2 mm and 0.3° per axis: about 3 mm and 0.5° altogether, never centimetres or degrees
    assert 2.0e-3 < np.median(shifts) < 4.0e-3 and shifts.max() < 0.012
    assert 0.3 < np.median(turns) < 0.7 and turns.max() < 2.0
    truth = Pose((1.0, 0.2, 0.8))
    beliefs = [noise.belief(truth, errors[0], rng) for _ in range(50)]
    spread = np.std([b.position for b in beliefs], axis=0)
    assert np.all(spread < 1.5e-3)  # the jitter (σ 0.5 mm) about one fixed calibration error
    assert PoseNoise(0, 0, 0, 0).belief(truth, Pose(), rng).distance_to(truth)[0] < 1e-12
    with pytest.raises(ValueError, match="calibration_m"):
        PoseNoise(calibration_m=-1.0)
