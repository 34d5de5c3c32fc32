"""Entry point of the ``benchmarks`` plugin library: the ``skiros bench …`` commands."""

from __future__ import annotations

from skiros.plugins import CliCommand, hookimpl


@hookimpl
def skiros_cli_commands() -> list[CliCommand]:
    from benchmarks.cli import app

    return [CliCommand("bench", app)]
