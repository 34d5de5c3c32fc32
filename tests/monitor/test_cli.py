"""``skiros monitor`` and ``skiros bench monitor`` from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from skiros.cli import build_app, main
from tests.monitor.browser import needs_browser


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["monitor", "--connect", "zenoh://robot", "--port", "0"], "no world name after the host"),
        (["monitor", "--trace", "no/such.jsonl"], "no such trace file"),
        (["monitor", "--run"], "--run needs a TASK"),
        (["monitor", "tasks/kitting_lab.yaml", "--trace", "x.jsonl"], "give one of TASK, --trace and --connect"),
        (["monitor", "--pace", "0"], "--pace must be > 0"),
    ],
)
def test_bad_monitor_options_exit_2_with_a_message(
    args: list[str], says: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exited:
        main(args)
    assert exited.value.code == 2
    err = capsys.readouterr().err
    assert says in " ".join(err.split()) and "Traceback" not in err


@needs_browser
@pytest.mark.slow
def test_bench_monitor_writes_its_metrics(tmp_path: Path) -> None:
    out = tmp_path / "m.json"
    result = CliRunner().invoke(build_app(), ["bench", "monitor", "--json", str(out)])
    assert result.exit_code == 0, result.output
    metrics = json.loads(out.read_text())["metrics"]
    assert set(metrics) == {
        "monitor_update_latency_s",
        "monitor_tick_overhead",
        "monitor_render_1000_s",
        "monitor_replay_seek_s",
    }
    assert all(v > 0 for v in metrics.values())
