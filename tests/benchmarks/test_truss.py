"""``skiros bench truss`` on one test of one situation: the metric names and what skill B adds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from rich.console import Console

from benchmarks.common import BenchError
from benchmarks.truss import run_truss_bench


def test_one_occluded_plant_with_both_associations(tmp_path: Path) -> None:
    out = tmp_path / "truss.json"
    metrics = run_truss_bench(tests=1, situations=["2.1"], seed=0, json_out=out, console=Console(file=None, quiet=True))
    written = json.loads(out.read_text())["metrics"]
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
        assert name in written, name
    assert metrics["recall_A_2.1"] < 100.0  # the hidden truss is not seen by skill A…
    assert metrics["recall_AB_2.1"] == 100.0  # …skill B finds it
    assert metrics["true_2.1"] + metrics["undetermined_2.1"] + metrics["false_2.1"] == pytest.approx(100.0)
    assert metrics["viewpoints_mean_2.1"] > 5


def test_bad_options_are_refused() -> None:
    with pytest.raises(BenchError, match="unknown situations 9"):
        run_truss_bench(tests=1, situations=["9"])
    with pytest.raises(BenchError, match="--tests must be"):
        run_truss_bench(tests=0, situations=["1"])
