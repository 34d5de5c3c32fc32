"""Fuzz target: traces (a JSON Lines file through :func:`~skiros.task.trace.read_trace`)."""

from __future__ import annotations

import tempfile
from pathlib import Path

from fuzz.harness import Check, Target, fuzz, refused

NAME = "fuzz_trace.jsonl"


def setup() -> Check:
    from skiros.task.trace import read_trace

    path = Path(tempfile.mkdtemp(prefix="skiros-fuzz-")) / NAME

    def check(data: bytes) -> None:
        path.write_bytes(data)
        try:
            read_trace(path)
        except Exception as exc:
            refused(exc, NAME)

    return check


TARGET = Target("trace", setup)

if __name__ == "__main__":
    fuzz(TARGET)
