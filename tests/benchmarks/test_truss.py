"""``skiros bench truss`` on one test of one situation: the metric names and what skill B adds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from rich.console import Console

from benchmarks.common import BenchError
from benchmarks.truss import run_truss_bench


def test_one_occluded_plant_with_both_associations_on_both_plants(tmp_path: Path) -> None:
    out = tmp_path / "truss.json"
    metrics = run_truss_bench(tests=1, situations=["2.1"], seed=0, json_out=out, console=Console(file=None, quiet=True))
    written = json.loads(out.read_text())["metrics"]
    for x in ("", "_realistic"):  # the clean plant's names as before, the realistic plant's with a suffix
        for name in (
            "recall_AB_2.1",
            "precision_AB_2.1",
            "recall_A_2.1",
            "precision_A_2.1",
            "viewpoints_mean_2.1",
            "true_2.1",
            "undetermined_2.1",
            "false_2.1",
            "gnn_recall_2.1",
            "gnn_true_2.1",
            "robot_s_median_2.1",
            "compute_s_median_2.1",
        ):
            assert name + x in written, name + x
        assert metrics[f"recall_A_2.1{x}"] < 100.0  # the hidden truss is not seen by skill A…
        assert metrics[f"recall_AB_2.1{x}"] == 100.0  # …skill B finds it
        assert metrics[f"precision_AB_2.1{x}"] == 100.0
        shares = sum(metrics[f"{c}_2.1{x}"] for c in ("true", "undetermined", "false"))
        assert shares == pytest.approx(100.0)
        assert metrics[f"viewpoints_mean_2.1{x}"] > 4  # more than skill A's 4 views


def test_bad_options_are_refused() -> None:
    with pytest.raises(BenchError, match="unknown situations 9"):
        run_truss_bench(tests=1, situations=["9"])
    with pytest.raises(BenchError, match="--tests must be"):
        run_truss_bench(tests=0, situations=["1"])
    with pytest.raises(BenchError, match="--realism: dusk"):
        run_truss_bench(tests=1, situations=["1"], realism=["dusk"])
    with pytest.raises(BenchError, match="use --situations and --realism"):
        run_truss_bench(tests=1, situations=["1"], plant={"realism": "clean"})
    with pytest.raises(BenchError, match=r"--scene greenhouse_3truss\.ttl: plant\.trusses"):
        run_truss_bench(tests=1, situations=["1"], plant={"trusses": 4}, console=Console(file=None, quiet=True))


def test_another_plant_type_is_its_scene() -> None:
    """The 4-truss scene draws 4-truss plants (no longer always the 3-truss one)."""
    metrics = run_truss_bench(
        tests=1,
        situations=["1"],
        gnn=False,
        realism=["clean"],
        scene="greenhouse_4truss.ttl",
        console=Console(file=None, quiet=True),
    )
    assert metrics["recall_AB_1"] == metrics["precision_AB_1"] == 100.0 and metrics["true_1"] == 100.0
