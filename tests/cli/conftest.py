"""Fixtures of the CLI tests: wide consoles and an in-process ``skiros`` runner."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from skiros.cli import common, main

_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


@pytest.fixture(autouse=True)
def wide_consoles(monkeypatch: pytest.MonkeyPatch) -> None:
    """Keep rich from wrapping long paths and messages across lines."""
    monkeypatch.setenv("COLUMNS", "4000")
    for console in (common.console, common.err_console):
        monkeypatch.setattr(console, "width", 4000)


@pytest.fixture
def run(capsys: pytest.CaptureFixture[str]):
    """Run ``skiros ARGS`` in-process; return (exit code, stdout, stderr) without colour codes."""

    def _run(*args: str | Path) -> tuple[int, str, str]:
        capsys.readouterr()
        try:
            main([str(a) for a in args])
        except SystemExit as exc:
            code = exc.code
        else:
            code = 0
        out, err = capsys.readouterr()
        if code is None:
            code = 0
        assert isinstance(code, int), f"exit code {code!r}"
        return code, _ANSI.sub("", out), _ANSI.sub("", err)

    return _run
