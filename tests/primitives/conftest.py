"""Fixtures of the primitives tests: the in-process ``skiros`` runner of the CLI tests (for the
commands the primitives plugin adds) and its wide consoles."""

from tests.cli.conftest import run, wide_consoles  # noqa: F401 (fixtures)
