"""Part segmentation, initial poses and surfel EM registration on rendered noisy wrist views."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.localization import pose_errors
from primitives.perception.part_segmentation import PartNotFoundError, segment_part
from primitives.perception.surfel_registration import (
    initial_poses,
    localize_part,
    localize_segment,
    register,
    scene_map,
)
from tests.primitives.perception.part_scenes import perturbed, render_part_view, trained_model


@pytest.fixture(scope="module")
def alternator(tmp_path_factory):
    return trained_model("alternator", tmp_path_factory)


def test_trained_model_covers_the_part(alternator) -> None:
    spec, model = alternator
    assert model.resolutions == (0.05, 0.025, 0.0125, 0.00625)
    fine = model.levels[-1]
    lo, hi = fine.mean.min(axis=0), fine.mean.max(axis=0)
    # the training views see the part from above and the sides (not its bottom): x and y span
    # the mesh, z from just above the feet to the top
    np.testing.assert_allclose(hi[:2] - lo[:2], spec.size[:2], atol=0.01)
    assert hi[2] == pytest.approx(spec.size[2] / 2, abs=0.006)
    assert model.meta["part"] == "alternator" and model.meta["diameter"] == pytest.approx(spec.diameter)


def test_segment_is_the_part_above_the_plane(alternator) -> None:
    spec, _ = alternator
    view = render_part_view(spec, 0.4, seed=3)
    seg = segment_part(view.frame, view.intrinsics, view.plane, view.expected_centroid)
    assert len(seg) > 5000
    heights = view.plane.distance(seg.points)
    assert heights.min() > 0.005 and heights.max() < spec.size[2] + 0.01
    # the true part frame holds every segment point inside its (slightly grown) bounding box
    local = (seg.points - view.truth[:3, 3]) @ view.truth[:3, :3]
    assert np.all(np.abs(local) <= np.asarray(spec.size) / 2 + 0.006)
    with pytest.raises(PartNotFoundError, match="points above the support plane"):
        segment_part(view.frame, view.intrinsics, view.plane, view.expected_centroid + np.array([0.6, 0.0, 0.0]))


def test_registration_converges_from_a_3cm_15deg_perturbation(alternator) -> None:
    spec, model = alternator
    view = render_part_view(spec, 1.1, (0.03, -0.02), seed=5)
    seg = segment_part(view.frame, view.intrinsics, view.plane, view.expected_centroid)
    start = perturbed(view.truth, 0.03, 15.0, seed=5)
    t0, r0, _ = pose_errors(start, view.truth, model.levels[-1].mean)
    assert t0 == pytest.approx(0.03) and r0 == pytest.approx(15.0)
    result = register(model, scene_map(seg, model.resolutions), start, seg.camera_position)
    te, re, _ = pose_errors(result.matrix, view.truth, model.levels[-1].mean)
    assert te < 0.005 and re < 3.0, (te, re)
    assert [lvl.resolution for lvl in result.levels][:4] == [0.05, 0.025, 0.0125, 0.00625]
    assert result.iterations == sum(lvl.iterations for lvl in result.levels) > 3
    assert result.levels[-1].matched > 0.9 * result.levels[-1].scene_surfels


def test_localize_from_the_principal_axes(alternator) -> None:
    spec, model = alternator
    view = render_part_view(spec, -2.3, (-0.05, 0.04), seed=8)
    loc = localize_part(view.frame, view.intrinsics, view.plane, view.expected_centroid, model)
    te, re, _ = pose_errors(loc.matrix, view.truth, model.levels[-1].mean)
    assert te < 0.005 and re < 3.0, (te, re)
    assert len(loc.hypotheses) == 4
    assert set(loc.times) >= {"segment_s", "scene_map_s", "hypotheses_s", "refine_s", "total_s"}


def test_initial_poses_rest_on_the_plane_with_four_yaws(alternator) -> None:
    spec, model = alternator
    view = render_part_view(spec, 0.0, seed=2)
    seg = segment_part(view.frame, view.intrinsics, view.plane, view.expected_centroid)
    poses = initial_poses(seg, model)
    assert len(poses) == 4
    for p in poses:
        assert p[:3, 2] @ view.plane.normal == pytest.approx(1.0, abs=1e-9)  # z up
        assert view.plane.distance(p[:3, 3]) == pytest.approx(spec.size[2] / 2, abs=1e-6)
        assert np.linalg.norm(p[:2, 3] - view.truth[:2, 3]) < 0.03
    yaws = sorted(math.atan2(p[1, 0], p[0, 0]) % (2 * math.pi) for p in poses)
    assert np.allclose(np.diff(yaws), math.pi / 2)


@pytest.mark.slow
def test_registration_converges_over_poses(alternator) -> None:
    """3 cm / 15° perturbations about random axes at random yaws: every run ends within 5 mm;
    the rotation within 2.5° in the median. The roll about the body axis is the weak direction
    (a ribbed cylinder; only the terminal box, the plug and the ears fix it): single runs may
    stop a few degrees off, never beyond 8°."""
    spec, model = alternator
    errors = []
    for seed in range(8):
        rng = np.random.default_rng(100 + seed)
        view = render_part_view(spec, rng.uniform(-math.pi, math.pi), tuple(rng.uniform(-0.08, 0.08, 2)), seed=seed)
        seg = segment_part(view.frame, view.intrinsics, view.plane, view.expected_centroid)
        start = perturbed(view.truth, 0.03, 15.0, seed=seed)
        loc = localize_segment(seg, model, initial=start)
        te, re, _ = pose_errors(loc.matrix, view.truth, model.levels[-1].mean)
        errors.append((te, re))
    te, re = np.array(errors).T
    assert te.max() < 0.005 and re.max() < 8.0 and np.median(re) < 2.5, errors


@pytest.mark.slow
def test_localization_from_principal_axes_over_poses(alternator) -> None:
    """The pipeline's own start (PCA yaw hypotheses on the support plane) at random yaws: the
    issue's accuracy goal (median ≤ 5 mm and ≤ 2°)."""
    spec, model = alternator
    errors = []
    for seed in range(8):
        rng = np.random.default_rng(200 + seed)
        view = render_part_view(spec, rng.uniform(-math.pi, math.pi), tuple(rng.uniform(-0.08, 0.08, 2)), seed=seed)
        loc = localize_part(view.frame, view.intrinsics, view.plane, view.expected_centroid, model)
        te, re, _ = pose_errors(loc.matrix, view.truth, model.levels[-1].mean)
        errors.append((te, re))
    te, re = np.array(errors).T
    assert te.max() < 0.01 and re.max() < 8.0, errors
    assert np.median(te) <= 0.005 and np.median(re) <= 2.0, errors
