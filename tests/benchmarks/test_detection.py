"""The detection bench times our detector and its Open3D peer in a one-core process on the same
frames and scores both against the frames' ground truth."""

from __future__ import annotations

import pytest

from benchmarks.common import BenchError
from benchmarks.detection import BenchFrame, run_detection_bench
from tests.primitives.perception.test_part_detection import CENTROID_XY_BOUND, Rendered, lab, render


@pytest.fixture(scope="module")
def lab_scene() -> Rendered:
    return render(lab())[0]


def test_the_bench_times_both_in_a_one_core_process_and_scores_them(lab_scene: Rendered) -> None:
    truth = tuple(tuple(float(v) for v in p) for p in lab_scene.parts.values())
    frame = BenchFrame(
        lab_scene.frame.depth,
        lab_scene.camera.intrinsics,
        lab_scene.frame.camera_pose,
        lab_scene.region,
        truth,
        lab_scene.pallet,
    )
    missing_one = BenchFrame(frame.depth, frame.intrinsics, frame.camera_pose, frame.region, (*truth, (0.8, 1.2, 0.2)))
    m = run_detection_bench([frame, missing_one], repeats=2)
    assert m["single_core"] == 1.0
    assert m["detect_parts_true"] == 9
    for prefix in ("", "peer_"):
        assert m[f"{prefix}detect_found"] == 8 and m[f"{prefix}detect_matched"] == 8
        assert m[f"{prefix}detect_missed"] == 1 and m[f"{prefix}detect_spurious"] == 0
        assert m[f"{prefix}detect_exact_frames"] == 1 and m[f"{prefix}detect_status_parts"] == 2
        assert m[f"{prefix}detect_centroid_err_max_m"] < CENTROID_XY_BOUND
        assert m[f"{prefix}detect_pallet_height_err_median_m"] < 0.005
        assert 0 < m[f"{prefix}detect_min_s"] <= m[f"{prefix}detect_median_s"] <= m[f"{prefix}detect_max_s"]
    assert m["detect_speedup"] > 0 and m["detect_stage_normals_median_s"] > 0
    with pytest.raises(BenchError, match="no frames"):
        run_detection_bench([])
    with pytest.raises(BenchError, match="repeats must be"):
        run_detection_bench([frame], repeats=0)
