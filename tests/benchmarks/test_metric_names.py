"""Every ``skiros bench …`` command, run through the command line at tiny sizes, writes exactly the
``--json`` metric names it wrote before the benchmarks moved to ``benchmarks/`` (other tools read
them; ``docs/benchmarks.md`` lists them). The names below were taken from runs of the code as it
was in ``skiros/bench``; the runs that take long are marked slow. No timing is asserted."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from primitives.perception.icp_peers import small_gicp_available


def spread(names: list[str], *suffixes: str) -> set[str]:
    """Each name, and each name with each suffix."""
    return {f"{n}{s}" for n in names for s in ("", *suffixes)}


WM_OPS = [
    "instances_of",
    "relations_of",
    "pose_of",
    "reparent_10_desc",
    "reparent_20_desc",
    "small_tx",
    "add_1000_tx",
    "save",
    "load",
]
#: ``skiros bench wm --sizes 100`` (``--no-baseline``: the first set only)
WM_OURS = spread([f"{op}_100" for op in WM_OPS], "_p10", "_p90")
WM_BASELINE = spread([f"baseline_{op}_100" for op in WM_OPS], "_p10", "_p90")

#: ``skiros bench bt --sizes 10`` (conditions 5,20; parallel and params shapes of 100; hz of 200 nodes)
BT = (
    spread([f"tick_{s}_us" for s in ("10", "params_100", "parallel_100", "skill5", "skill20")], "_p90")
    | spread([f"raw_pytrees_{s}_us" for s in ("tick_10", "params_100", "parallel_100", "skill5", "skill20")], "_p90")
    | {f"overhead_{s}" for s in ("10", "params_100", "parallel_100", "skill5", "skill20")}
    | {"hz_200"}
)

#: ``skiros bench planning --sizes 10``
_PLANNING_TIMES = ("gen", "replan_gen", "plan_fd", "total", "plan_pyperplan", "baseline_gen")
PLANNING = (
    spread([f"{m}_10" for m in _PLANNING_TIMES], "_s", "_min_s", "_max_s") - {f"{m}_10" for m in _PLANNING_TIMES}
) | {"validate_10_s", "plan_len_10", "plan_len_pyperplan_10", "baseline_queries_10", "actions_10"}

#: ``skiros bench motion --moves 3``
MOTION = {
    "moves",
    "plan_scratch_median_s",
    "plan_scratch_p90_s",
    "plan_scratch_mean_s",
    "plan_library_median_s",
    "plan_library_p90_s",
    "plan_library_mean_s",
    "scratch_success_rate",
    "library_success_rate",
    "collisions",
    "collisions_scratch",
    "duration_scratch_median_s",
    "duration_library_median_s",
    "planning_time_reduction",
    "planning_time_reduction_median",
    "exec_library_over_scratch",
    "exec_library_stopped_over_scratch",
    "exec_moves_compared",
    "scratch_direct_fraction",
    "library_trajectories",
    "library_reused",
    "precompute_s",
    "library_replanned",
    "camera_capture_median_s",
    "camera_capture_p90_s",
    "point_cloud_median_s",
    "point_cloud_p90_s",
}

#: the names of each situation of ``skiros bench truss`` (with the GNN baseline)
TRUSS_PER_SITUATION = [
    *(f"{k}_{ab}" for k in ("precision", "recall") for ab in ("A", "AB")),
    "viewpoints_mean",
    "viewpoints_std",
    "true",
    "undetermined",
    "false",
    "robot_s_median",
    "compute_s_median",
    "tests",
]
#: ``skiros bench truss --tests 1 --situations 2.1`` (both levels: the realistic plant's names end in ``_realistic``)
TRUSS = (
    {f"{pre}{m}_2.1{x}" for pre in ("", "gnn_") for m in TRUSS_PER_SITUATION for x in ("", "_realistic")}
    | {f"gnn_{m}_2.1{x}" for m in ("precision", "recall") for x in ("", "_realistic")}
    | {"compute_s_total"}
)

#: ``skiros bench kitting --runs 1 --right 2`` (with the peers; small_gicp's when it is installed)
KITTING_ROWS = ("detect", "localize", "grasp", "cycle")
KITTING = (
    {
        f"{row}_{m}"
        for row in KITTING_ROWS
        for m in ("mean_s", "std_s", "min_s", "max_s", "median_s", "success", "total")
    }
    | {
        "runs",
        "localize_verify_median_s",
        "localize_trans_err_median_m",
        "localize_rot_err_median_deg",
        "grasp_attempts",
        "wrong_detected",
        "wrong_total",
        "false_rejects",
        "empty_reported",
        "pallets_cleared",
        "parts_kitted",
        "robot_time_total_s",
        "wall_time_total_s",
        "peer_detect_median_s",
        "peer_detect_success",
        "detect_speedup",
        "plan_library_median_s",
        "plan_library_mean_s",
        "plan_library_moves",
        "plan_scratch_median_s",
        "plan_scratch_mean_s",
    }
    | {
        f"peer_{peer}_{m}"
        for peer in ("icp_point_to_plane", "colored_icp", *(("small_gicp",) if small_gicp_available()[0] else ()))
        for m in ("success_rate", "success", "trans_err_median_m", "rot_err_median_deg", "time_median_s", "time_max_s")
    }
)


#: ``skiros bench detection`` (new with the move; per-status and per-stage names come on top)
DETECTION_EACH = [
    *(f"detect_{m}_s" for m in ("median", "mean", "std", "p10", "p90", "min", "max", "cpu_median", "cpu_p90")),
    *(f"detect_{m}" for m in ("found", "matched", "spurious", "missed", "exact_frames", "frames")),
    *(f"detect_{m}_err_{s}_m" for m in ("centroid", "centre") for s in ("median", "max")),
    "detect_pallet_xy_err_median_m",
    "detect_pallet_height_err_median_m",
]
DETECTION = {*DETECTION_EACH, *(f"peer_{m}" for m in DETECTION_EACH)} | {
    "detect_parts_true",
    "detect_speedup",
    "detect_cpu_speedup",
    "single_core",
}


#: ``skiros bench localization`` (new with issue 20)
LOCALIZATION = {
    "single_core",
    "localize_cases",
    "localize_wrong_cases",
    "localize_repeats",
    *(f"localize_time_{m}_s" for m in ("median", "mean", "p10", "p90", "min", "max")),
    "localize_verify_median_s",
    "localize_cpu_median_s",
    *(f"localize_stage_{s}_median_s" for s in ("segment", "scene_map", "hypotheses", "refine", "verify")),
    "localize_success_rate",
    "localize_success",
    *(f"localize_{m}" for m in ("trans_err_median_m", "rot_err_median_deg", "trans_err_max_m", "rot_err_max_deg")),
    *(f"verify_{m}" for m in ("threshold", "false_rejects", "right_total", "wrong_detected", "wrong_total")),
    "verify_right_confidence_min",
    "verify_wrong_confidence_max",
}


def bench(run, out: Path, *args: str | Path) -> dict[str, float]:
    """Run ``skiros bench ARGS --json OUT``; the metrics it wrote (all numbers)."""
    code, stdout, err = run("bench", *args, "--json", out)
    assert code == 0, stdout + err
    assert f"metrics written to {out}" in stdout
    document = json.loads(out.read_text())
    assert set(document) == {"metrics"}
    metrics = document["metrics"]
    assert all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in metrics.values())
    return metrics


def test_bench_wm(run, tmp_path: Path) -> None:
    metrics = bench(run, tmp_path / "wm.json", "wm", "--sizes", "100", "--repeats", "2", "--no-baseline")
    assert set(metrics) == WM_OURS
    assert all(v > 0 and math.isfinite(v) for v in metrics.values())


@pytest.mark.slow
def test_bench_wm_with_its_baseline(run, tmp_path: Path) -> None:
    metrics = bench(run, tmp_path / "wm.json", "wm", "--sizes", "100", "--repeats", "2")
    assert set(metrics) == WM_OURS | WM_BASELINE


def test_bench_bt(run, tmp_path: Path) -> None:
    metrics = bench(run, tmp_path / "bt.json", "bt", "--sizes", "10", "--repeats", "2")
    assert set(metrics) == BT
    assert all(v > 0 and math.isfinite(v) for v in metrics.values())


def test_bench_planning(run, tmp_path: Path) -> None:
    metrics = bench(run, tmp_path / "planning.json", "planning", "--sizes", "10", "--repeats", "1")
    assert set(metrics) == PLANNING
    assert metrics["plan_len_10"] == metrics["plan_len_pyperplan_10"] == 20  # a pick and a place per part


def test_bench_motion(run, tmp_path: Path) -> None:
    lib = tmp_path / "lib"
    metrics = bench(run, tmp_path / "motion.json", "motion", "--moves", "3", "--library-dir", lib)
    assert set(metrics) == MOTION
    assert metrics["moves"] == 3 and metrics["library_reused"] == 0.0 and list(lib.glob("library-*.npz"))


def test_bench_truss(run, tmp_path: Path) -> None:
    metrics = bench(run, tmp_path / "truss.json", "truss", "--tests", "1", "--situations", "2.1")
    assert set(metrics) == TRUSS
    assert metrics["tests_2.1"] == metrics["gnn_tests_2.1_realistic"] == 1


@pytest.mark.slow
def test_bench_kitting(run, tmp_path: Path) -> None:
    metrics = bench(run, tmp_path / "kitting.json", "kitting", "--runs", "1", "--right", "2")
    # the kitting bench may grow metrics; the ones other tools read stay
    assert set(metrics) >= KITTING, sorted(KITTING - set(metrics))
    assert metrics["runs"] == 1 and metrics["wrong_total"] == 2


def test_bench_detection(run, tmp_path: Path) -> None:
    metrics = bench(run, tmp_path / "detection.json", "detection", "--frames", "1", "--repeats", "1", "--right", "3")
    extra = set(metrics) - DETECTION
    assert set(metrics) >= DETECTION and extra, sorted(DETECTION - set(metrics))
    for name in extra:  # a count per status the frames ended with, a median per stage of each detector
        assert name.removeprefix("peer_").startswith(("detect_status_", "detect_stage_")), name
    assert metrics["detect_parts_true"] == 5 and metrics["detect_frames"] == metrics["peer_detect_frames"] == 1
    assert metrics["detect_matched"] + metrics["detect_missed"] == 5


def test_bench_localization(run, tmp_path: Path, tmp_path_factory) -> None:
    from benchmarks.localization import save_cases
    from tests.primitives.perception.part_scenes import trained_model
    from tests.primitives.perception.test_icp_peers import case

    _, model = trained_model("alternator", tmp_path_factory)
    cases = [case(model, "alternator", 0.3, seed=2), case(model, "compressor", -1.0, seed=3)]
    for c in cases:
        c.part = "kit:alternator_model"
    path = save_cases(cases, tmp_path / "cases.npz")
    models = tmp_path_factory.getbasetemp() / "part_models"
    metrics = bench(run, tmp_path / "loc.json", "localization", "--cases", path, "--models", models, "--repeats", "1")
    assert set(metrics) == LOCALIZATION, sorted(set(metrics) ^ LOCALIZATION)
    assert metrics["localize_cases"] == 1 and metrics["localize_wrong_cases"] == 1 and metrics["single_core"] == 1
    assert metrics["verify_wrong_detected"] == 1 and metrics["verify_false_rejects"] == 0


def test_bench_help_lists_every_bench(run) -> None:
    code, out, _ = run("bench", "--help")
    assert code == 0
    listed = {line.split()[1] for line in out.splitlines() if line.startswith("│ ") and len(line.split()) > 2}
    assert {"wm", "bt", "motion", "truss", "planning", "kitting", "detection", "localization"} <= listed
