"""``skiros bench bt`` at tiny sizes: the shapes, the metric names and the JSON (no timings asserted)."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import pytest
from py_trees.common import Status as PtStatus
from rich.console import Console

from benchmarks import bt
from benchmarks.common import BenchError
from skiros.cli import main

#: the shapes of the tiny run below and the names of their raw py_trees twins
SHAPES = (
    ("tick_3", "raw_pytrees_tick_3"),
    ("tick_5", "raw_pytrees_tick_5"),
    ("tick_parallel_4", "raw_pytrees_parallel_4"),
    ("tick_params_3", "raw_pytrees_params_3"),
    ("tick_skill2", "raw_pytrees_skill2"),
    ("tick_skill20", "raw_pytrees_skill20"),
)


def quiet() -> Console:
    return Console(file=io.StringIO(), width=200, highlight=False)


def test_metrics_and_json(tmp_path: Path) -> None:
    out = tmp_path / "bt.json"
    console = quiet()
    metrics = bt.run_bt_bench(
        (3, 5), (2, 20), repeats=2, hz_nodes=6, parallel_size=4, params_size=3, json_out=out, console=console
    )
    expected = {"hz_6"}
    for shape, raw in SHAPES:
        expected |= {f"{shape}_us", f"{shape}_us_p90", f"{raw}_us", f"{raw}_us_p90"}
        expected.add("overhead_" + shape.removeprefix("tick_"))
    assert set(metrics) == expected
    for name, value in metrics.items():
        assert isinstance(value, float) and value > 0 and math.isfinite(value), name
    assert metrics["overhead_3"] == pytest.approx(metrics["tick_3_us"] / metrics["raw_pytrees_tick_3_us"])
    assert json.loads(out.read_text()) == {"metrics": metrics}
    text = console.file.getvalue()  # type: ignore[attr-defined]
    assert "skiros bench bt" in text
    rows = {line.split("│")[1].strip(): line for line in text.splitlines() if line.count("│") >= 8}
    for shape, raw in SHAPES:
        cells = [cell.strip() for cell in rows[f"{shape}_us"].split("│")[1:-1]]  # a row per shape …
        ratio = metrics["overhead_" + shape.removeprefix("tick_")]
        assert cells[1] == f"{metrics[f'{shape}_us']:,.1f}" and cells[4] == f"{metrics[f'{raw}_us']:,.1f}"
        assert cells[6] == f"×{ratio:.2f}"  # … with its ratio and the goal's verdict on that ratio
        assert cells[7] == "≤ ×2 " + ("PASS" if ratio <= bt.GOAL_OVERHEAD else "MISS")
    hz = metrics["hz_6"]
    assert f"{hz:,.0f} Hz" in rows["hz_6"] and ("PASS" if hz >= bt.GOAL_HZ else "MISS") in rows["hz_6"]
    worst = max(metrics[n] for n in metrics if n.startswith("overhead_"))
    verdict = "PASS" if worst <= bt.GOAL_OVERHEAD else "MISS"
    assert f"goal overhead ≤ ×2 raw py_trees: {verdict} (worst ×{worst:.2f}" in text
    assert f"goal 6-node tree ≥ 100 Hz: {'PASS' if hz >= bt.GOAL_HZ else 'MISS'} ({hz:,.0f} Hz)" in text


def test_default_names_through_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "bt.json"
    try:
        main(["bench", "bt", "--sizes", "100", "--conditions", "5", "--repeats", "1", "--json", str(out)])
    except SystemExit as exc:  # typer exits when done
        assert exc.code in (0, None)
    metrics = json.loads(out.read_text())["metrics"]
    for name in ("tick_100_us", "raw_pytrees_tick_100_us", "tick_skill5_us", "raw_pytrees_skill5_us"):
        assert name in metrics and f"{name}_p90" in metrics
    assert {"hz_200", "overhead_100", "overhead_skill5", "tick_parallel_100_us"} <= set(metrics)
    assert "metrics written to" in capsys.readouterr().out


def test_the_bench_conditions_hold_and_match_their_hand_written_twins() -> None:
    bench = bt.Bench()
    assert len(bench.pairs) == 20
    kinds = {type(c).__name__ for c, _ in bench.pairs}
    assert kinds == {
        "RelationCondition",
        "TypeCondition",
        "PropertyCondition",
        "HasPropertyCondition",
        "ParameterSpecifiedCondition",
        "Not",
        "AnyOf",
        "AllOf",
    }
    assert len(bench.pairs) == bt.CONDITIONS
    for condition, by_hand in bench.pairs:
        assert condition.evaluate(bench.wm, bt.PARAMS).holds, condition
        assert by_hand(), condition
    # each shape keeps running, so every tick does the same work
    for ours, raw in (bench.flat(4), bench.flat(4, params=True), bench.parallel(3), bench.skill_with(20)):
        for root in (ours, raw):
            for _ in range(3):
                root.tick_once()
            assert root.status == PtStatus.RUNNING


def test_bad_arguments() -> None:
    with pytest.raises(BenchError, match="between 1 and 20, got 21"):
        bt.run_bt_bench((3,), (21,), repeats=1, console=quiet())
    with pytest.raises(BenchError, match="--repeats must be at least 1"):
        bt.run_bt_bench((3,), (2,), repeats=0, console=quiet())
    with pytest.raises(BenchError, match="at least 2 leaves"):
        bt.run_bt_bench((1,), (2,), repeats=1, console=quiet())


def test_bad_options_exit_2_saying_what(run, tmp_path: Path) -> None:
    out = tmp_path / "bt.json"
    for args, message in (
        (("--conditions", "21"), "error: condition counts must be between 1 and 20, got 21"),
        (("--repeats", "0"), "error: --repeats must be at least 1, got 0"),
        (("--sizes", "10,ten"), "error: --sizes: 'ten' is not a whole number"),
    ):
        code, _, err = run("bench", "bt", *args, "--json", out)
        assert code == 2 and message in err and "Traceback" not in err, err
    assert not out.exists()
