"""The localization bench: ours (segmentation, surfel EM, verification) and the ICP peers on the
same segments and starts, scored against the rendered views' true poses."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.localization import run_localization_bench
from primitives.perception.icp_peers import small_gicp_available
from tests.primitives.perception.part_scenes import trained_model
from tests.primitives.perception.test_icp_peers import case


@pytest.fixture(scope="module")
def alternator(tmp_path_factory):
    return trained_model("alternator", tmp_path_factory)


def test_bench_reports_ours_peers_and_verification(alternator) -> None:
    _, model = alternator
    cases = [case(model, "alternator", 0.5, seed=3, initial=True), case(model, "alternator_b", -2.0, seed=4)]
    details: list[dict] = []
    lines: list[str] = []
    metrics = run_localization_bench(cases, peers=("icp_point_to_plane",), log=lines.append, details=details)
    assert metrics["localize_cases"] == 1 and metrics["localize_success_rate"] == 1.0
    assert metrics["localize_trans_err_median_m"] < 0.005 and metrics["localize_rot_err_median_deg"] < 3.0
    assert metrics["localize_verify_median_s"] > 0
    assert metrics["peer_icp_point_to_plane_time_median_s"] > 0
    assert 0.0 <= metrics["peer_icp_point_to_plane_success_rate"] <= 1.0
    assert metrics["verify_false_rejects"] == 0 and metrics["verify_wrong_detected"] == 1
    assert len(details) == 2 and "icp_point_to_plane" in details[0] and "icp_point_to_plane" not in details[1]
    assert len(lines) == 2 and lines[0].startswith("case 0: ours")


def test_without_small_gicp_the_bench_says_it_skips_that_peer() -> None:
    lines: list[str] = []
    metrics = run_localization_bench([], peers=("small_gicp",), log=lines.append)
    if small_gicp_available()[0]:
        assert not any("skipping" in line for line in lines)
    else:
        assert lines == [f"skipping peer small_gicp: {small_gicp_available()[1]}"]
    assert metrics == {"localize_cases": 0.0}


def test_saved_cases_time_as_the_bench_and_keep_the_verdicts(alternator, tmp_path) -> None:
    from benchmarks.common import BenchError
    from benchmarks.localization import load_cases, save_cases, time_localization

    _, model = alternator
    cases = [case(model, "alternator", 0.9, seed=5), case(model, "compressor", 1.0, seed=6)]
    for c in cases:
        c.part = "kit:alternator_model"
    path = save_cases(cases, tmp_path / "cases.npz")
    loaded = load_cases(path, model_folder=tmp_path / "models")  # the model is trained there on demand
    assert len(loaded) == 2 and [c.is_right_part for c in loaded] == [True, False]
    for a, b in zip(cases, loaded, strict=True):
        np.testing.assert_array_equal(a.frame.depth, b.frame.depth)
        np.testing.assert_allclose(a.frame.camera_pose.as_matrix(), b.frame.camera_pose.as_matrix(), atol=1e-12)
        np.testing.assert_allclose(a.plane.normal, b.plane.normal)
        assert a.plane.offset == b.plane.offset and np.array_equal(a.expected_centroid, b.expected_centroid)
    for c in loaded:
        c.model = model  # the fixture's model: time what the other tests trained
    metrics, rows = time_localization(loaded, repeats=2, isolate=False)
    assert metrics["localize_cases"] == 1 and metrics["localize_wrong_cases"] == 1 and metrics["localize_repeats"] == 2
    assert metrics["localize_success"] == 1 and metrics["localize_trans_err_median_m"] < 0.005
    assert metrics["verify_false_rejects"] == 0 and metrics["verify_wrong_detected"] == 1
    assert all(metrics[f"localize_stage_{s}_median_s"] > 0 for s in ("segment", "scene_map", "hypotheses", "refine"))
    assert metrics["localize_time_p10_s"] <= metrics["localize_time_median_s"] <= metrics["localize_time_p90_s"]
    assert [r["right"] for r in rows] == [True, False] and rows[1]["confidence"] < metrics["verify_threshold"]
    with pytest.raises(BenchError, match="give the cases file's path"):
        time_localization(loaded, repeats=1)
    with pytest.raises(BenchError, match="no such cases file"):
        load_cases(tmp_path / "missing.npz")
