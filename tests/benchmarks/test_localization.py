"""The localization bench: ours (segmentation, surfel EM, verification) and the ICP peers on the
same segments and starts, scored against the rendered views' true poses."""

from __future__ import annotations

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
