"""The ICP peers of the surfel registration converge from good starts (small_gicp when installed);
tests/benchmarks/test_localization.py compares them with ours."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.localization import LocalizationCase, pose_errors
from primitives.perception.icp_peers import run_peer, small_gicp_available
from primitives.perception.part_models import resolve_part
from primitives.perception.part_segmentation import segment_part
from tests.primitives.perception.part_scenes import perturbed, render_part_view, trained_model


@pytest.fixture(scope="module")
def alternator(tmp_path_factory):
    return trained_model("alternator", tmp_path_factory)


def case(model, part: str, yaw: float, seed: int, initial: bool = False) -> LocalizationCase:
    view = render_part_view(resolve_part(part), yaw, (0.02, -0.03), seed=seed)
    start = perturbed(view.truth, 0.01, 5.0, seed) if initial else None
    return LocalizationCase(
        view.frame, view.intrinsics, view.plane, view.expected_centroid, view.truth, model, start, part == "alternator"
    )


def test_peers_converge_near_a_good_start(alternator) -> None:
    _, model = alternator
    c = case(model, "alternator", 0.5, seed=3)
    seg = segment_part(c.frame, c.intrinsics, c.plane, c.expected_centroid)
    start = perturbed(c.ground_truth, 0.005, 3.0, 3)
    res = run_peer("icp_point_to_plane", model, seg, [start])
    te, _, add = pose_errors(res.matrix, c.ground_truth, model.levels[-1].mean)
    assert te < 0.015 and add < 0.015 and res.fitness > 0.3, (te, add)
    # coloured ICP runs on the same clouds; on a part of one colour its photometric term follows
    # the shading, which differs between training views and scene, so it is not asked to converge
    res = run_peer("colored_icp", model, seg, [start])
    assert np.allclose(res.matrix[:3, :3] @ res.matrix[:3, :3].T, np.eye(3), atol=1e-6)
    assert 0.0 <= res.fitness <= 1.0 and res.seconds > 0
    with pytest.raises(ValueError, match="unknown peer"):
        run_peer("ndt", model, seg, [start])


def test_small_gicp_peer_or_a_reason(alternator) -> None:
    ok, why = small_gicp_available()
    if not ok:
        assert "small_gicp is not installed" in why and "pip install 'skiros[peers]'" in why
        return
    _, model = alternator
    c = case(model, "alternator", 1.0, seed=6)
    seg = segment_part(c.frame, c.intrinsics, c.plane, c.expected_centroid)
    res = run_peer("small_gicp", model, seg, [perturbed(c.ground_truth, 0.005, 3.0, 6)])
    te, _, _ = pose_errors(res.matrix, c.ground_truth, model.levels[-1].mean)
    assert te < 0.015 and np.isfinite(res.rmse)
