"""Fuzz target: task files (YAML text through :func:`skiros.task.task_file.parse_task`)."""

from __future__ import annotations

from fuzz.harness import Check, Target, fuzz, refused, text_of

PATH = "fuzz_task.yaml"


def setup() -> Check:
    from skiros.task.task_file import parse_task

    def check(data: bytes) -> None:
        text = text_of(data)
        if text is None:
            return
        try:
            parse_task(text, PATH)
        except Exception as exc:
            refused(exc, PATH)

    return check


TARGET = Target("task_file", setup)

if __name__ == "__main__":
    fuzz(TARGET)
