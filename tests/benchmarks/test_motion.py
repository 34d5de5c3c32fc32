"""``skiros bench motion``: a tiny benchmark run (metric keys, no timings asserted), library reuse
on the second run, bad input; the full lab library is slow (marked)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from benchmarks.motion import run_motion_bench
from skiros.cli import app
from skiros.cli.common import load_world

KEYS = {
    "plan_scratch_median_s",
    "plan_library_median_s",
    "library_success_rate",
    "scratch_success_rate",
    "collisions",
    "duration_scratch_median_s",
    "duration_library_median_s",
    "planning_time_reduction",
}
#: a small library: one pallet pose at one height, the kit poses, the named poses
SMALL = {"grid": 1, "heights": (0.35,)}


def test_bench_motion_smoke(tmp_path: Path) -> None:
    out = tmp_path / "motion.json"
    wm = load_world("kitting_lab.ttl")
    metrics = run_motion_bench(wm, moves=4, json_out=out, library_dir=tmp_path / "lib", camera_frames=2, **SMALL)
    written = json.loads(out.read_text())["metrics"]
    assert set(written) >= KEYS | {"camera_capture_median_s", "point_cloud_median_s"}
    assert written["camera_capture_median_s"] > 0 and written["point_cloud_median_s"] > 0
    assert written == pytest.approx(metrics, nan_ok=True)
    assert written["moves"] == 4
    assert written["library_reused"] == 0.0
    assert 0.0 <= written["library_success_rate"] <= 1.0 and 0.0 <= written["scratch_success_rate"] <= 1.0
    assert written["collisions"] == 0
    assert math.isfinite(written["plan_library_median_s"]) and written["plan_library_median_s"] > 0
    assert 0 < written["exec_moves_compared"] <= 4  # robot time compared on the moves both planned
    assert written["exec_library_over_scratch"] > 0 and written["exec_library_stopped_over_scratch"] > 0
    assert 0.0 <= written["scratch_direct_fraction"] <= 1.0
    again = run_motion_bench(
        load_world("kitting_lab.ttl"), moves=2, library_dir=tmp_path / "lib", camera_frames=0, **SMALL
    )
    assert again["library_reused"] == 1.0


def test_bad_input_exits_2_saying_what(run, tmp_path: Path) -> None:
    lib = tmp_path / "lib"
    code, _, err = run("bench", "motion", "--robot", "nope", "--moves", "1", "--library-dir", lib)
    assert code == 2 and "error: unknown robot 'nope' (known: ur10, panda)" in err
    code, _, err = run("bench", "motion", "--scene", tmp_path / "nowhere.ttl", "--library-dir", lib)
    assert code == 2 and "nowhere.ttl: cannot read file" in err
    code, _, err = run("bench", "motion", "--moves", "0", "--library-dir", lib, "--json", tmp_path / "m.json")
    assert code == 2 and "error: --moves must be at least 1, got 0" in err
    assert not lib.exists() and not (tmp_path / "m.json").exists()
    assert "Traceback" not in err


@pytest.mark.slow
def test_bench_motion_cli_meets_goal(tmp_path: Path) -> None:
    out = tmp_path / "motion.json"
    result = CliRunner().invoke(
        app, ["bench", "motion", "--moves", "30", "--json", str(out), "--library-dir", str(tmp_path / "lib")]
    )
    assert result.exit_code == 0, result.output
    metrics = json.loads(out.read_text())["metrics"]
    assert set(metrics) >= KEYS
    assert metrics["collisions"] == 0 and metrics["library_success_rate"] >= 0.9
