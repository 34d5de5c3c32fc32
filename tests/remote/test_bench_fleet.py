"""``skiros bench fleet`` end to end at tiny sizes (slow: a dozen processes). No timing is asserted."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from rich.console import Console

from benchmarks.common import BenchError
from benchmarks.fleet import GOALS, run_fleet_bench

METRICS = {
    "fleet_dispatch_s",
    "fleet_tick_overhead",
    "fleet_tick_remote_s",
    "fleet_tick_inprocess_s",
    "fleet_lost_detect_s",
    "fleet_lost_frozen_s",
    "fleet_double_claims",
    "fleet_race_winners",
}


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_the_fleet_bench_writes_every_metric(tmp_path: Path) -> None:
    out = tmp_path / "fleet.json"
    with open(tmp_path / "table.txt", "w") as table:
        metrics = run_fleet_bench(samples=5, ticks=5, kills=1, races=2, json_out=out, console=Console(file=table))
    assert "fleet_dispatch_s" in (tmp_path / "table.txt").read_text()
    assert json.loads(out.read_text())["metrics"] == metrics
    assert set(metrics) == METRICS and set(GOALS) <= METRICS
    assert metrics["fleet_double_claims"] == 0 and metrics["fleet_race_winners"] == 2
    assert all(metrics[name] > 0 for name in ("fleet_dispatch_s", "fleet_tick_overhead", "fleet_lost_detect_s"))


def test_bad_options_are_refused_before_anything_starts() -> None:
    with pytest.raises(BenchError, match="--kills must be at least 1"):
        run_fleet_bench(kills=0)
