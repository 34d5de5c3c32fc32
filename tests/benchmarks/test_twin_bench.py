"""``skiros bench twin`` through the command line: its metric names (slow: a trial takes tens of
seconds), and its bad options (exit 2, no traceback)."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from skiros.cli import app, main

TWIN_ONE_TASK = {"twin_success_banana", "twin_success_banana_nosim", "twin_success_banana_random"}
TWIN_COMMON = {"twin_checker_f1_banana", "twin_align_success", "twin_trial_s"}


def test_bad_options_exit_2_without_a_traceback(capsys: pytest.CaptureFixture[str]) -> None:
    for args in (["--tasks", "juggle"], ["--trials", "0"]):  # through the command's front door, as a user types it
        with pytest.raises(SystemExit) as exited:
            main(["bench", "twin", *args])
        out, err = capsys.readouterr()
        assert exited.value.code == 2, out + err
        assert "Traceback" not in out + err
        assert "error:" in err


@pytest.mark.slow
def test_metric_names(tmp_path):
    out = tmp_path / "twin.json"
    result = CliRunner().invoke(app, ["bench", "twin", "--trials", "1", "--tasks", "banana", "--json", str(out)])
    assert result.exit_code == 0, result.output
    metrics = json.loads(out.read_text())["metrics"]
    assert set(metrics) == TWIN_ONE_TASK | TWIN_COMMON
    assert 0.0 <= metrics["twin_success_banana"] <= 1.0
