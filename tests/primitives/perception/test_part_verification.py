"""Verification separates the right part from a very similar and a very different wrong part."""

from __future__ import annotations

import math

import numpy as np
import pytest

from primitives.perception.part_models import resolve_part
from primitives.perception.part_verification import DEFAULT_THRESHOLD, occluding_surfels, verify_part
from primitives.perception.surfel_registration import localize_part
from tests.primitives.perception.part_scenes import render_part_view, trained_model


@pytest.fixture(scope="module")
def alternator(tmp_path_factory):
    return trained_model("alternator", tmp_path_factory)


def confidence(model, part: str, yaw: float, xy=(0.0, 0.0), seed: int = 0):
    view = render_part_view(resolve_part(part), yaw, xy, seed=seed)
    loc = localize_part(view.frame, view.intrinsics, view.plane, view.expected_centroid, model)
    ver = verify_part(model, loc.scene, loc.matrix, view.frame.depth, view.intrinsics, view.frame.camera_pose)
    return ver, loc, view


def test_right_part_is_accepted_and_wrong_parts_rejected(alternator) -> None:
    _, model = alternator
    right, _, _ = confidence(model, "alternator", 0.7, seed=1)
    similar, _, _ = confidence(model, "alternator_b", 0.7, seed=1)
    different, _, _ = confidence(model, "compressor", 0.7, seed=1)
    assert right.accepted and right.confidence > 0.88, right
    assert not similar.accepted and similar.confidence < 0.8, similar
    assert not different.accepted and different.confidence < 0.3, different
    assert right.threshold == DEFAULT_THRESHOLD
    assert right.self_log_likelihood > right.log_likelihood > right.outlier_log_likelihood
    # the very different part leaves model surfels where the camera saw the table behind them
    assert different.occluding > 10 * max(1, right.occluding)


def test_occlusions_are_the_model_in_front_of_observed_depth(alternator) -> None:
    _, model = alternator
    _, loc, view = confidence(model, "alternator", -1.2, seed=4)
    fine = model.levels[-1]
    occluding, visible = occluding_surfels(
        fine, loc.matrix, view.frame.depth, view.intrinsics, view.frame.camera_pose, 0.008
    )
    assert visible > 1000 and occluding.sum() <= 5
    # lifted 3 cm, the model floats in front of what the camera saw: many of its surfels occlude
    lifted = loc.matrix.copy()
    lifted[2, 3] += 0.03
    occluding, _ = occluding_surfels(fine, lifted, view.frame.depth, view.intrinsics, view.frame.camera_pose, 0.008)
    assert occluding.sum() > 300
    ver = verify_part(model, loc.scene, lifted, view.frame.depth, view.intrinsics, view.frame.camera_pose)
    assert ver.confidence < 0.1


@pytest.mark.slow
def test_verification_separates_the_parts_over_poses(alternator) -> None:
    """0 false rejects and every wrong part detected over random poses and yaws, with margin."""
    _, model = alternator
    rng = np.random.default_rng(11)
    scores: dict[str, list[float]] = {"alternator": [], "alternator_b": [], "compressor": []}
    for seed in range(5):
        yaw, xy = rng.uniform(-math.pi, math.pi), tuple(rng.uniform(-0.08, 0.08, 2))
        for part in scores:
            scores[part].append(confidence(model, part, yaw, xy, seed=seed)[0].confidence)
    assert min(scores["alternator"]) >= DEFAULT_THRESHOLD + 0.04, scores
    assert max(scores["alternator_b"]) <= DEFAULT_THRESHOLD - 0.04, scores
    assert max(scores["compressor"]) <= 0.3, scores
