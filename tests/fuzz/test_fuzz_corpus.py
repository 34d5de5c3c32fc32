"""Every input the fuzzers kept (``fuzz/corpus``: seeds, inputs that reached new code, and the inputs that
once broke the contract) still gives success or the project's own error saying where — in plain
Python, no atheris needed."""

from __future__ import annotations

import importlib

import pytest

from fuzz.__main__ import TARGETS
from fuzz.harness import Target, corpus_inputs, replay


def target(name: str) -> Target:
    return importlib.import_module(f"fuzz.{name}").TARGET  # type: ignore[no-any-return]


@pytest.mark.parametrize("name", TARGETS)
def test_the_kept_inputs_of_each_target_keep_the_contract(name: str) -> None:
    fuzzed = target(name)
    assert any(True for _ in corpus_inputs(fuzzed)), f"fuzz/corpus/{name} is empty"
    assert replay(fuzzed) == []


def test_the_harness_catches_an_error_that_is_not_the_projects() -> None:
    def setup():  # type: ignore[no-untyped-def]
        from fuzz.harness import refused

        def check(data: bytes) -> None:
            try:
                int(data)
            except ValueError as exc:
                refused(exc)

        return check

    broken = Target("task_file", setup)  # any kept corpus: most task files are no integers
    failures = replay(broken)
    assert failures and all("ContractBroken: builtins.ValueError is not a SkirosError" in f for f in failures)
