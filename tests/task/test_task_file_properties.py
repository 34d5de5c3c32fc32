"""Properties of the task-file reader (issue 16 item 1): any text, and any YAML document of the
shapes a task file has, gives a task or a :class:`~skiros.task.yaml_document.TaskFileError` that
names the file and a line — never another exception."""

from __future__ import annotations

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from skiros.task.task_file import parse_task
from skiros.task.yaml_document import TaskFileError

PATH = "prop_task.yaml"
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

scalars = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False), st.text(max_size=20))
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=12), inner, max_size=4)),
    max_leaves=12,
)
KEYS = ["task", "scene", "sequence", "selector", "goal", "params", "skill", "robot", "retry", "timeout", "plan"]
documents = st.dictionaries(st.sampled_from(KEYS), values, max_size=5)


def parses_or_says_where(text: str) -> None:
    try:
        parse_task(text, PATH)
    except TaskFileError as exc:
        assert exc.path == PATH and exc.line is not None and exc.line >= 1, str(exc)
        assert str(exc).startswith(f"{PATH}:")


@SETTINGS
@given(text=st.text(max_size=200))
def test_any_text_is_a_task_or_an_error_at_a_line(text: str) -> None:
    parses_or_says_where(text)


@SETTINGS
@given(document=documents)
def test_any_document_of_task_keys_is_a_task_or_an_error_at_a_line(document: dict[str, object]) -> None:
    parses_or_says_where(yaml.safe_dump(document, allow_unicode=True))


@pytest.mark.parametrize(("text", "line"), [("task: t\x0e\n", 1), ("task: t\nscene: s\n\x00", 3), ("\ufffe", 1)])
def test_a_character_yaml_does_not_take_is_an_error_at_its_line(text: str, line: int) -> None:
    # found by fuzz/task_file (fuzz/corpus/task_file/reader-error-control-character): PyYAML's
    # reader raised its own error before the document was parsed
    with pytest.raises(TaskFileError) as caught:
        parse_task(text, PATH)
    assert caught.value.line == line
    assert "unacceptable character" in str(caught.value)
