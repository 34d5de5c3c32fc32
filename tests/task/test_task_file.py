"""Task files: the schema, ``$`` references and aliases, the tree they become, and every
error naming file, line and key. Nothing here needs a world model."""

from __future__ import annotations

from pathlib import Path

import pytest

from skiros.skill import CompositeNode, SkillNode
from skiros.task import TASK_SCHEMA, TaskFileError, TaskSource, load_task, parse_task
from skiros.task.yaml_document import key_path
from tests.task.conftest import BASE_TASK, REPO, TASKS, edit, line_of


def parse(text: str) -> object:
    return parse_task(text, REPO / "tasks" / "test.yaml")


def error_of(text: str) -> TaskFileError:
    with pytest.raises(TaskFileError) as info:
        parse(text)
    return info.value


# -- good files -------------------------------------------------------------------------------
def test_the_base_task_becomes_a_sequence_of_skill_nodes_with_sources() -> None:
    task = parse(BASE_TASK)
    assert task.name == "base task" and task.robot == ":robot" and task.clock == "simulated" and task.rate == 50.0
    assert task.scene == REPO / "ontology" / "scenes" / "kitting_lab.ttl"
    assert task.params == {"part": None, "gripper": ":gripper"}
    root = task.tree
    assert isinstance(root, CompositeNode) and root.kind == "sequence" and root.options == {"memory": True}
    pick, wait, place = root.children
    assert isinstance(pick, SkillNode) and pick.skill == "common:WmPick"
    # `$gripper` is a remap; literals stay parameters
    assert pick.params == {} and pick.remap == {"object": "part", "gripper": "gripper"}
    assert wait.params == {"duration": 0.1} and wait.remap == {}
    assert place.params == {"target": ":compartment_a"} and place.remap == {"object": "part", "gripper": "gripper"}
    # every node knows its line, and the line and key path of each of its keys
    assert isinstance(place.source, TaskSource)
    assert place.source.line == line_of(BASE_TASK, "skill: common:WmPlace")
    assert place.source.where == "sequence[2]"
    assert place.source.locate("target") == (line_of(BASE_TASK, "target:"), "sequence[2].params.target")
    assert place.source.locate("object") == (line_of(BASE_TASK, "remap", 2), "sequence[2].remap.object")
    assert str(place.source) == f"{REPO / 'tasks' / 'test.yaml'}:{place.source.line}"
    assert [s.skill for s in task.steps()] == ["common:WmPick", "common:Wait", "common:WmPlace"]


def test_nested_tree_with_every_composite() -> None:
    text = """\
scene: kitting_lab.ttl
params: {x: null}
tree:
  sequence:
    memory: false
    children:
      - selector: [{skill: common:Wait}, {skill: common:Log, params: {message: hi}}]
      - parallel: {policy: one, children: [{skill: common:Wait}]}
      - retry: {attempts: 2, child: {skill: common:Wait}}
      - timeout: {seconds: 1.5, child: {skill: common:Wait}}
      - no_fail: {child: {skill: common:Wait}}
      - repeat_until: {until: success, max_repeats: 4, child: {skill: common:Wait}}
      - label: plain list
        parallel: [{skill: common:Wait}]
"""
    task = parse(text)
    assert task.name == "test"  # from the file name
    root = task.tree
    assert root.kind == "sequence" and root.options == {"memory": False}
    kinds = [(c.kind, c.options, c.label) for c in root.children]
    assert kinds == [
        ("selector", {"memory": False}, None),
        ("parallel", {"policy": "one"}, None),
        ("retry", {"attempts": 2}, None),
        ("timeout", {"seconds": 1.5}, None),
        ("no_fail", {}, None),
        ("repeat_until", {"until": "success", "max_repeats": 4}, None),
        ("parallel", {"policy": "all"}, "plain list"),
    ]
    assert root.children[0].children[1].params == {"message": "hi"}
    timeout = root.children[3]
    assert timeout.source.locate("seconds")[0] == line_of(text, "timeout:")


def test_aliases_resolve_to_the_variable_they_name() -> None:
    text = edit(BASE_TASK, '  gripper: ":gripper"\n', '  gripper: ":gripper"\n  hand: $grip2\n  grip2: $gripper\n')
    text = edit(text, "params: {gripper: $gripper}", "params: {gripper: $hand}")
    task = parse(text)
    assert task.aliases == {"hand": "gripper", "grip2": "gripper"}
    assert task.params == {"part": None, "gripper": ":gripper"}
    assert task.tree.children[0].remap["gripper"] == "gripper"


def test_double_dollar_is_a_literal() -> None:
    text = edit(
        BASE_TASK,
        "params: {duration: 0.1}",
        "params: {duration: 0.1}\n  - skill: common:Log\n    params: {message: $$5}",
    )
    task = parse(text)
    assert task.tree.children[2].params == {"message": "$5"}


@pytest.mark.parametrize("name", ["wm_pick_place.yaml", "clear_pallet.yaml"])
def test_the_shipped_task_files_parse(name: str) -> None:
    task = load_task(TASKS / name)
    assert task.steps() and task.robot == ":robot"


def test_the_schema_is_a_json_schema() -> None:
    import jsonschema

    jsonschema.Draft202012Validator.check_schema(TASK_SCHEMA)


def test_key_path() -> None:
    assert key_path(("sequence", 1, "params", "target")) == "sequence[1].params.target"
    assert key_path(()) == "(top level)"


# -- bad files: file, line and key ------------------------------------------------------------------
BAD = [
    # (what, old, new, needle of the expected line, key, words of the message)
    (
        "unknown key",
        "    remap: {object: part}",
        "    remapp: {object: part}",
        "remapp",
        "sequence[0].remapp",
        "did you mean 'remap'",
    ),
    ("unknown top key", 'robot: ":robot"', 'robots: ":robot"', "robots", "robots", "unknown key 'robots'"),
    (
        "wrong type",
        "params: {duration: 0.1}",
        "params: {duration: [1]}",
        "duration: [1]",
        "sequence[1].params.duration",
        "must be text or a number or true or false",
    ),
    (
        "bad enum",
        "name: base task",
        "name: base task\nclock: sim",
        "clock: sim",
        "clock",
        "must be one of simulated, wall",
    ),
    ("bad rate", "name: base task", "name: base task\nrate: 0", "rate: 0", "rate", "must be > 0"),
    (
        "node is text",
        "  - skill: common:Wait\n",
        "  - common:Wait\n  - skill: common:Wait\n",
        "- common:Wait",
        "sequence[1]",
        "must be a mapping",
    ),
    (
        "two kinds",
        "  - skill: common:Wait\n",
        "  - skill: common:Wait\n    sequence: [{skill: common:Wait}]\n",
        "sequence: [{",
        "sequence[1].sequence",
        "has both 'skill' and 'sequence'",
    ),
    (
        "no kind",
        "  - skill: common:Wait\n    params: {duration: 0.1}\n",
        "  - sequense: [{skill: common:Wait}]\n",
        "sequense",
        "sequence[1]",
        "did you mean 'sequence'",
    ),
    (
        "empty list",
        "  - skill: common:Wait\n",
        "  - selector: []\n  - skill: common:Wait\n",
        "selector: []",
        "sequence[1].selector",
        "at least one child",
    ),
    (
        "unknown variable",
        "remap: {object: part}",
        "remap: {object: prt}",
        "prt",
        "sequence[0].remap.object",
        "unknown task variable 'prt' (did you mean 'part'?)",
    ),
    (
        "unknown $variable",
        "params: {gripper: $gripper}",
        "params: {gripper: $griper}",
        "$griper",
        "sequence[0].params.gripper",
        "unknown task variable 'griper'",
    ),
    (
        "both params and remap",
        "    remap: {object: part}",
        "    remap: {object: part, gripper: gripper}",
        "{gripper: $gripper}",
        "sequence[0].params.gripper",
        "given both here and under remap",
    ),
    (
        "alias of nothing",
        "  part: null",
        "  part: $nothing",
        "part: $nothing",
        "params.part",
        "aliases an unknown task variable 'nothing'",
    ),
    (
        "cycle of aliases",
        "  part: null",
        "  part: $other\n  other: $third\n  third: $part",
        "part: $other",
        "params.part",
        "cycle of aliases: $part -> $other -> $third -> $part",
    ),
    ("self alias", "  part: null", "  part: $part", "part: $part", "params.part", "cycle of aliases: $part -> $part"),
    (
        "duplicate key",
        'robot: ":robot"',
        'robot: ":robot"\nrobot: ":other"',
        'robot: ":other"',
        "robot",
        "duplicate key 'robot' (first on line 3)",
    ),
    ("missing scene", "scene: kitting_lab.ttl\n", "", "name:", "(top level)", "needs the key 'scene'"),
    ("unknown scene", "scene: kitting_lab.ttl", "scene: nowhere.ttl", "scene:", "scene", "no scene 'nowhere.ttl'"),
    (
        "retry attempts",
        "  - skill: common:Wait\n    params: {duration: 0.1}\n",
        "  - retry: {attempts: 0, child: {skill: common:Wait}}\n",
        "retry:",
        "sequence[1].retry.attempts",
        "must be ≥ 1",
    ),
    (
        "timeout without seconds",
        "  - skill: common:Wait\n    params: {duration: 0.1}\n",
        "  - timeout: {child: {skill: common:Wait}}\n",
        "timeout:",
        "sequence[1].timeout",
        "needs the key 'seconds'",
    ),
    (
        "decorator option",
        "  - skill: common:Wait\n    params: {duration: 0.1}\n",
        "  - no_fail: {child: {skill: common:Wait}, attempts: 2}\n",
        "no_fail:",
        "sequence[1].no_fail.attempts",
        "unknown key 'attempts' in the no_fail",
    ),
]


@pytest.mark.parametrize(("what", "old", "new", "needle", "key", "words"), BAD, ids=[b[0] for b in BAD])
def test_bad_input_names_file_line_and_key(what: str, old: str, new: str, needle: str, key: str, words: str) -> None:
    text = edit(BASE_TASK, old, new)
    error = error_of(text)
    assert error.path == str(REPO / "tasks" / "test.yaml")
    assert error.line == line_of(text, needle), str(error)
    assert error.key == key, str(error)
    assert words in str(error)
    assert str(error).startswith(f"{error.path}:{error.line}: ")


def test_a_goal_must_be_a_mapping_and_the_error_names_its_line() -> None:
    text = BASE_TASK.split("sequence:")[0] + "goal:\n  - [contain, ':compartment_a', ':alternator_1']\n"
    error = error_of(text)
    assert error.line == line_of(text, "- [contain") and error.key == "goal[0]"
    assert "must be a mapping, got a list" in str(error)


def test_sequence_and_tree_together_or_neither() -> None:
    text = BASE_TASK + "tree: {skill: common:Wait}\n"
    error = error_of(text)
    assert error.line == line_of(text, "tree:") and "either sequence: or tree:" in str(error)
    text = "scene: kitting_lab.ttl\n"
    assert "needs a sequence: of steps or a tree:" in str(error_of(text))


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        (
            "scene: kitting_lab.ttl\nsequence:\n  - skill: common:Wait\n    params: {duration: 1\n  - skill: x\n",
            5,
            "while parsing a flow mapping started on line 4",
        ),
        ("scene: kitting_lab.ttl\n  robot: x\n", 2, "mapping values are not allowed here"),
        ("scene: 'kitting_lab.ttl\n", 2, "found unexpected end of stream"),
        ("scene: kitting_lab.ttl\nsequence:\n\t- skill: x\n", 3, "YAML syntax error"),
    ],
)
def test_yaml_syntax_errors_have_the_line(text: str, line: int, words: str) -> None:
    error = error_of(text)
    assert error.line == line and "YAML syntax error" in str(error) and words in str(error)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("", "the task file is empty"),
        ("- a\n- b\n", "a task file is a mapping"),
        ("just text\n", "a task file is a mapping"),
    ],
)
def test_not_a_task_at_all(text: str, words: str) -> None:
    error = error_of(text)
    assert error.line == 1 and words in str(error)


def test_a_missing_file(tmp_path: Path) -> None:
    with pytest.raises(TaskFileError, match="no such task file"):
        load_task(tmp_path / "nothere.yaml")


def test_a_scene_next_to_the_task_file_wins(tmp_path: Path) -> None:
    scene = tmp_path / "my_scene.ttl"
    scene.write_text((REPO / "ontology" / "scenes" / "kitting_lab.ttl").read_text(encoding="utf-8"))
    path = tmp_path / "t.yaml"
    path.write_text(edit(BASE_TASK, "kitting_lab.ttl", "my_scene.ttl"))
    assert load_task(path).scene == scene
