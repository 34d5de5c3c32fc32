"""YAML documents that remember lines, and the bounds that refuse hostile ones (deep nesting,
alias bombs, self-referencing aliases) before anything walks them."""

from __future__ import annotations

import pytest

from skiros.task import TaskFileError
from skiros.task.task_file import parse_task
from skiros.task.yaml_document import MAX_DEPTH, YamlDocument


def bomb(levels: int, fan_out: int = 10) -> str:
    """A billion-laughs document: each anchor a list of ``fan_out`` aliases of the previous one
    (``fan_out ** levels`` values once expanded)."""
    lines = ['a0: &a0 ["lol"]']
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * fan_out) + "]")
    lines.append(f"scene: kitting_lab.ttl\nsequence: *a{levels}")
    return "\n".join(lines) + "\n"


def test_aliases_within_the_bounds_work_and_keep_their_lines() -> None:
    doc = YamlDocument("common: &p {gripper: ':gripper'}\nfirst: *p\nsecond:\n  - *p\n", "t.yaml")
    assert doc.data["first"] == {"gripper": ":gripper"} and doc.data["second"] == [{"gripper": ":gripper"}]
    assert doc.line(("second",), key=True) == 3  # an alias is its anchor's node: the line of the anchor


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 5000])
def test_nesting_deeper_than_the_bound_is_refused_at_its_line(depth: int) -> None:
    text = "scene: kitting_lab.ttl\nsequence: " + "[" * depth + "]" * depth + "\n"
    with pytest.raises(TaskFileError, match=f"t.yaml:2: refused: the document nests deeper than {MAX_DEPTH} levels"):
        YamlDocument(text, "t.yaml")


def test_nesting_at_the_bound_is_fine() -> None:
    depth = MAX_DEPTH - 1  # the top-level mapping is one level
    doc = YamlDocument("sequence: " + "[" * depth + "]" * depth + "\n", "t.yaml")
    assert isinstance(doc.data["sequence"], list)


@pytest.mark.parametrize("levels", [6, 30])  # a million values; 10**30, which no machine could expand
def test_an_alias_bomb_is_counted_not_expanded_and_refused(levels: int) -> None:
    with pytest.raises(TaskFileError, match="refused: the document holds more than 100000 values with its aliases"):
        YamlDocument(bomb(levels), "bomb.yaml")


@pytest.mark.parametrize(
    "text",
    [
        "scene: kitting_lab.ttl\nsequence: &x [*x]\n",
        "scene: kitting_lab.ttl\ntree: &t {sequence: [{retry: {attempts: 2, child: *t}}]}\n",
    ],
)
def test_an_alias_to_the_value_it_is_written_in_is_refused(text: str) -> None:
    with pytest.raises(TaskFileError, match=r"t.yaml:2: refused: the alias \*\w refers to the value it is written in"):
        YamlDocument(text, "t.yaml")


def test_a_task_file_that_is_a_folder_or_too_large(tmp_path) -> None:
    from skiros.task import load_task, task_file

    with pytest.raises(TaskFileError, match="is a folder, not a task file"):
        load_task(tmp_path)
    big = tmp_path / "big.yaml"
    big.write_text("#" * (task_file.MAX_TASK_BYTES + 1))
    with pytest.raises(TaskFileError, match="refused: larger than 10 MB"):
        load_task(big)


def test_parse_task_refuses_a_bomb_with_the_file_name() -> None:
    with pytest.raises(TaskFileError) as caught:
        parse_task(bomb(8), "my_task.yaml")
    assert caught.value.path == "my_task.yaml" and caught.value.line == 6  # a5: the first over the bound


def test_brackets_in_quoted_text_and_comments_do_not_nest() -> None:
    brackets = "[{" * 150
    doc = YamlDocument(f"a: '{brackets}'\nb: \"it's {brackets}\"  # {brackets}\nc: [x, {{y: 'a''[b'}}]\n", "t.yaml")
    assert doc.data == {"a": brackets, "b": f"it's {brackets}", "c": ["x", {"y": "a'[b"}]}


def test_block_nesting_deeper_than_the_bound_is_refused_at_its_line() -> None:
    text = "scene: kitting_lab.ttl\nsequence:\n" + "".join(" " * i + "- \n" for i in range(1, 1000))
    with pytest.raises(TaskFileError, match=f"t.yaml:102: refused: the document nests deeper than {MAX_DEPTH} levels"):
        YamlDocument(text, "t.yaml")


def test_a_document_of_too_many_values_is_refused_before_its_end() -> None:
    """Counted as they are composed: the refusal comes at the value past the bound, not after all."""
    lines = [f"k{i}: {i}" for i in range(60_000)]  # 120 000 keys and values
    with pytest.raises(TaskFileError, match=r"t.yaml:50001: refused: the document holds more than 100000 values \("):
        YamlDocument("\n".join(lines) + "\n", "t.yaml")


def test_escaped_quotes_do_not_end_quoted_text() -> None:
    brackets = "[" * 150
    doc = YamlDocument(f'a: "x\\" {brackets}"\nb: "y\\\\"\nc: [1]\n', "t.yaml")
    assert doc.data == {"a": f'x" {brackets}', "b": "y\\", "c": [1]}
