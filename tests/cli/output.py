"""The live output of ``skiros run`` as a terminal shows it (colours kept), for tests that check
what is red and what is dimmed."""

from __future__ import annotations

import io
import re

import pytest
from rich.console import Console

from skiros.cli import task_commands

#: a ✗ printed in red (rich's standard colour 31, possibly with other attributes)
_RED_CROSS = re.compile(r"\x1b\[(?:[0-9]+;)*31m✗")
_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


class RunOutput:
    """What ``run_task`` printed: ``text`` without colours, ``coloured`` with them."""

    def __init__(self, buffer: io.StringIO) -> None:
        self.buffer = buffer

    @property
    def coloured(self) -> str:
        return self.buffer.getvalue()

    @property
    def text(self) -> str:
        """The printed lines without colours (and without the live status line drawn over them)."""
        return "\n".join(_plain(line) for line in self.coloured.splitlines())

    def red_failures(self) -> list[str]:
        """The lines with a red ✗ (colours removed)."""
        return [_plain(line) for line in self.coloured.splitlines() if _RED_CROSS.search(line)]

    def answered(self) -> list[str]:
        """The lines of checks answered no (○)."""
        return [line for line in self.text.splitlines() if line.lstrip().startswith("○ ")]


def _plain(line: str) -> str:
    return _ANSI.sub("", line).split("\r")[-1]


def capture_run_output(monkeypatch: pytest.MonkeyPatch) -> RunOutput:
    """Make ``skiros run``'s console write to a buffer, in colour, without wrapping."""
    buffer = io.StringIO()
    console = Console(
        file=buffer, force_terminal=True, force_interactive=False, color_system="standard", width=4000, highlight=False
    )  # not interactive: no live status line drawn between the printed ones
    monkeypatch.setattr(task_commands, "console", console)
    return RunOutput(buffer)
