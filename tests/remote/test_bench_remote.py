"""``skiros bench remote`` end to end on a small world (slow: a dozen processes)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from rich.console import Console

from benchmarks.remote import GOALS, run_remote_bench


@pytest.mark.slow
@pytest.mark.timeout(1200)
def test_the_remote_bench_writes_every_metric(tmp_path: Path) -> None:
    out = tmp_path / "remote.json"
    with open(tmp_path / "table.txt", "w") as table:
        metrics = run_remote_bench(
            size=300, samples=50, commits=20, tells=30, kitting_runs=1, json_out=out, console=Console(file=table)
        )
    assert "remote_tell_s" in (tmp_path / "table.txt").read_text()
    assert json.loads(out.read_text())["metrics"] == metrics
    assert set(GOALS) <= set(metrics)
    assert metrics["remote_lost"] == 0 and metrics["remote_divergent"] == 0
    assert all(metrics[name] > 0 for name in ("remote_ask_local_s", "remote_tell_s", "remote_tells_per_s"))
    # the kitting lab in three processes: a wall-time ratio, and the same robot time and outcome as in one
    assert metrics["remote_kitting_wall_ratio"] > 0 and metrics["remote_kitting_same_outcome"] == 1.0
    assert "where the time goes" in (tmp_path / "table.txt").read_text()
