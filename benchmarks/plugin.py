"""Entry point of the ``benchmarks`` plugin library: the ``skiros bench …`` commands, and
``skiros train-nav`` (the navigation skills' learned models, from training towns)."""

from __future__ import annotations

from skiros.plugins import CliCommand, hookimpl


@hookimpl
def skiros_cli_commands() -> list[CliCommand]:
    from benchmarks.cli import app, train_nav

    return [CliCommand("bench", app), CliCommand("train-nav", train_nav)]
