"""The shared pieces of the benchmarks: statistics that agree with numpy, batch timing that reports
what it averaged, the metrics JSON, and the small formatters (no timings asserted)."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rich.console import Console

from benchmarks.common import (
    BenchError,
    Stat,
    batch_size,
    format_seconds,
    median,
    quantile,
    table,
    time_batched,
    time_each,
    verdict,
    write_metrics,
)

samples = st.lists(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False), min_size=1, max_size=60)


@given(samples, st.floats(min_value=0.0, max_value=1.0))
def test_quantile_is_numpys_linear_quantile(values: list[float], q: float) -> None:
    assert quantile(values, q) == pytest.approx(float(np.quantile(values, q)), rel=1e-9, abs=1e-6)


@given(samples)
def test_stat_agrees_with_numpy(values: list[float]) -> None:
    s = Stat.of(values)
    assert s.n == len(values) and s.batch == 1
    assert s.min == min(values) and s.max == max(values)
    assert s.median == pytest.approx(float(np.median(values)), abs=1e-6)
    assert s.mean == pytest.approx(float(np.mean(values)), rel=1e-9, abs=1e-6)
    assert s.std == pytest.approx(float(np.std(values)), rel=1e-6, abs=1e-6)  # population std, as numpy
    assert s.p10 == pytest.approx(float(np.percentile(values, 10)), abs=1e-6)
    assert s.p90 == pytest.approx(float(np.percentile(values, 90)), abs=1e-6)
    assert s.min <= s.p10 <= s.median <= s.p90 <= s.max


def test_no_samples_are_nan_not_an_error() -> None:
    s = Stat.of([])
    assert s.n == 0 and all(math.isnan(v) for v in (s.mean, s.std, s.min, s.p10, s.median, s.p90, s.max))
    assert math.isnan(median([])) and math.isnan(quantile([], 0.9))
    assert Stat.of([2.0, 1.0, 3.0]).median == median([3.0, 1.0, 2.0]) == 2.0


def test_batched_timing_calls_the_operation_as_often_as_it_reports() -> None:
    calls = []
    stat = time_batched(lambda: calls.append(1), 4, target=1e-4)
    assert stat.n == 4 and stat.batch >= 1
    # one warm-up call, the doubling search for the batch (1 + 2 + … + batch), then 4 batches
    assert len(calls) == 1 + (2 * stat.batch - 1) + 4 * stat.batch
    assert stat.median > 0 and math.isfinite(stat.median)
    assert batch_size(lambda: None, target=1.0, limit=8) == 8  # the limit bounds the search


def test_time_each_returns_the_times_and_the_last_result() -> None:
    results = iter(range(5))
    times, last = time_each(lambda: next(results), 3)
    assert len(times) == 3 and all(t >= 0 for t in times) and last == 2
    with pytest.raises(BenchError, match="at least 1"):
        time_each(lambda: None, 0)


def test_metrics_json(tmp_path: Path) -> None:
    out = tmp_path / "deep" / "m.json"
    console = Console(file=io.StringIO(), width=200)
    write_metrics({"a_s": 0.5, "b": 2.0}, out, console)
    assert json.loads(out.read_text()) == {"metrics": {"a_s": 0.5, "b": 2.0}}
    assert f"metrics written to {out}" in console.file.getvalue()  # type: ignore[attr-defined]


def test_formatters() -> None:
    assert [format_seconds(s) for s in (2e-9, 3.5e-6, 0.0123, 4.0)] == ["2 ns", "3.5 µs", "12.3 ms", "4.00 s"]
    assert format_seconds(None) == format_seconds(math.nan) == "—"
    assert verdict(True) == "[green]PASS[/green]" and verdict(False, "met", "missed") == "[red]missed[/red]"
    t = table("t", ["name", "value", ("note", "left")])
    assert [c.header for c in t.columns] == ["name", "value", "note"]
    assert [c.justify for c in t.columns] == ["left", "right", "left"]


def test_bench_error_is_a_value_error() -> None:
    assert issubclass(BenchError, ValueError)
