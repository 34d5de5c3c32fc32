"""Fixtures of the benchmark tests: the in-process ``skiros`` runner and wide consoles of the CLI tests."""

from tests.cli.conftest import run, wide_consoles  # noqa: F401 (fixtures)
