"""``skiros run``, ``validate`` (task files), ``tree``, ``skills`` and ``trace show``, in-process.

Bad input must print ``error: FILE:LINE: KEY: ...`` on stderr, exit with 2, run nothing
and write no trace.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from skiros.cli.task_commands import simple_dot
from skiros.plugins import plugin_manager
from skiros.task import TaskManager
from tests.task.conftest import BASE_TASK, edit, line_of, make_broken_plugin

ROOT = Path(__file__).parents[2]
TASKS = ROOT / "tasks"


@pytest.fixture
def task_file(tmp_path: Path):
    def _write(text: str) -> Path:
        path = tmp_path / "task.yaml"
        path.write_text(text, encoding="utf-8")
        return path

    return _write


# -- skiros run ---------------------------------------------------------------------------------
def test_run_the_pick_and_place_task(run, tmp_path: Path) -> None:
    trace = tmp_path / "t.jsonl"
    code, out, err = run("run", TASKS / "wm_pick_place.yaml", "--seed", "5", "--trace", trace)
    assert code == 0, err
    assert "task 'pick and place one part'" in out and "seed 5" in out
    for line in (
        "✓ common:WmPick  picked :alternator_1",
        "✓ common:Wait  waited 0.5 s",
        "✓ common:WmPlace  placed :alternator_1 in :compartment_a",
    ):
        assert line in out
    assert "✓ success: 3 skill runs succeeded; 26 ticks, 0.500 s on the task clock" in out
    assert "part=:alternator_1" in out
    assert f"trace: {trace}" in out
    events = [json.loads(line) for line in trace.read_text().splitlines()]
    assert events[0]["seed"] == 5 and events[-1]["status"] == "success"
    assert [e["skill"] for e in events if e["event"] == "skill_end"] == [
        "common:WmPick",
        "common:Wait",
        "common:WmPlace",
    ]


def test_run_saves_the_world_it_produced_without_skill_registrations(run, tmp_path: Path) -> None:
    world = tmp_path / "after.ttl"
    code, out, err = run("run", TASKS / "wm_pick_place.yaml", "--trace", tmp_path / "t.jsonl", "--save", world)
    assert code == 0, err
    assert out.rstrip().endswith(f"world: {world}")
    text = world.read_text(encoding="utf-8")
    assert "hasSkill" not in text and "WmPick" not in text  # the skill manager's registrations stay out
    code, out, err = run("wm", "query", world, "SELECT ?p WHERE { :compartment_a skiros:contain ?p }", "--json")
    assert code == 0, err
    assert json.loads(out) == [{"p": "http://skiros.dev/scenes/kitting_lab#alternator_1"}]
    code, out, err = run("wm", "show", world)
    assert code == 0 and "skill registrations" not in out


def test_wm_show_lists_skill_registrations_only_with_all(run, tmp_path: Path) -> None:
    tm, _task = TaskManager.from_task_file(TASKS / "wm_pick_place.yaml", trace=False)
    registered = tmp_path / "registered.ttl"
    tm.wm.save(registered, skills=True)
    assert "hasSkill" in registered.read_text(encoding="utf-8")
    code, out, _ = run("wm", "show", registered)
    assert code == 0 and ":robot-robot-WmPick" not in out
    count = len(tm.wm.instances_of("skiros:Skill"))
    assert f"{count} skill registrations left out (--all lists them)" in out
    code, out, _ = run("wm", "show", registered, "--all")
    assert code == 0 and ":robot-robot-WmPick" in out and "left out" not in out


def test_run_refuses_an_existing_save_or_trace_file_and_a_folder_before_running(run, tmp_path: Path) -> None:
    existing = tmp_path / "exists.ttl"
    existing.write_text("keep me")
    for option, value, words in (
        ("--save", existing, "exists; give a new file (or remove it first)"),
        ("--trace", existing, "exists; give a new file"),
        ("--save", tmp_path, "is a directory"),
        ("--save", existing / "x.ttl", "is a file, not a folder"),
    ):
        code, out, err = run("run", TASKS / "wm_pick_place.yaml", option, value)
        assert code == 2 and words in err and "Traceback" not in err + out, (option, value, err)
        assert "task 'pick" not in out  # nothing ran
    assert existing.read_text() == "keep me"


def test_run_writes_the_default_trace_and_shows_it(run, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = run("run", TASKS / "clear_pallet.yaml")
    assert code == 0, err
    assert out.count("✓ common:WmPlace (place into the bin)") == 4
    # the expected end: a check answered no, not a failure
    assert "○ common:WmPick (pick from the pallet) — no: no values for object satisfy the pre-conditions" in out
    assert "✗" not in out and "8 skill runs succeeded, 1 check answered no;" in out
    match = re.search(r"trace: (out/traces/clear-the-pallet-\d{8}-\d{6}(-\d+)?\.jsonl)", out)
    assert match, out
    trace = tmp_path / match.group(1)
    assert trace.exists()
    code, shown, err = run("trace", "show", trace)
    assert code == 0, err
    assert "task 'clear the pallet'" in shown
    assert "wm :compressor_1: :gripper → :compartment_b" in shown
    assert "condition: the part is in the location (common:WmPick_object_at_location)" in shown
    assert "✓ task success" in shown


def test_trace_show_of_an_edited_trace_says_which_line_is_broken(run, tmp_path: Path) -> None:
    trace = tmp_path / "t.jsonl"
    code, _, err = run("run", TASKS / "wm_pick_place.yaml", "--trace", trace)
    assert code == 0, err
    lines = trace.read_text().splitlines()
    number, start = next((i, json.loads(line)) for i, line in enumerate(lines, 1) if '"skill_start"' in line)
    del start["id"]
    lines[number - 1] = json.dumps(start)
    trace.write_text("\n".join(lines) + "\n")
    code, _, err = run("trace", "show", trace)
    assert code == 2
    assert err.strip() == f'error: {trace}:{number}: a skill_start event has no "id" field'


def test_run_a_failing_task_exits_1_with_the_typed_failure(run, task_file, tmp_path: Path) -> None:
    path = task_file(
        edit(BASE_TASK, "params: {gripper: $gripper}", "params: {gripper: $gripper, location: ':compartment_c'}")
    )
    code, out, err = run("run", path, "--trace", tmp_path / "t.jsonl")
    assert code == 1, err
    assert "✗ failure" in out
    assert "common:WmPick [precondition]" in out
    assert "condition: the part is in the location (common:WmPick_object_at_location)" in out
    assert "elements: :compartment_c" in out
    assert (tmp_path / "t.jsonl").exists()


# -- bad input -------------------------------------------------------------------------------------
BAD = [
    # (case, old, new, needle of the expected line, key, words)
    (
        "unknown skill",
        "skill: common:WmPlace",
        "skill: common:WmPlase",
        "common:WmPlase",
        "sequence[2].skill",
        "unknown skill 'common:WmPlase'",
    ),
    (
        "missing required parameter",
        '      target: ":compartment_a"\n',
        "",
        "skill: common:WmPlace",
        "sequence[2]",
        "needs its required parameter 'target' (skiros:Container)",
    ),
    (
        "parameter of the wrong type",
        'target: ":compartment_a"',
        'target: ":table"',
        'target: ":table"',
        "sequence[2].params.target",
        "must be a skiros:Container, but :table is a skiros:Table",
    ),
    (
        "no such parameter",
        'target: ":compartment_a"',
        'destination: ":compartment_a"',
        "destination",
        "sequence[2].params.destination",
        "has no parameter 'destination'",
    ),
    (
        "yaml syntax",
        "params: {duration: 0.1}",
        "params: {duration: 0.1",
        "skill: common:WmPlace",
        "",
        "YAML syntax error",
    ),
    (
        "cycle of aliases",
        "  part: null",
        "  part: $spare\n  spare: $part",
        "part: $spare",
        "params.part",
        "cycle of aliases: $part -> $spare -> $part",
    ),
    (
        "unknown key",
        "    remap: {object: part}",
        "    remaps: {object: part}",
        "remaps",
        "sequence[0].remaps",
        "unknown key 'remaps'",
    ),
    (
        "goal",
        "sequence:",
        "goal: {contain: [':compartment_a', ':alternator_1']}\nsequence:",
        "goal:",
        "goal.contain",
        "unknown key 'contain' in the goal item",
    ),
    (
        "unknown variable",
        "remap: {object: part}",
        "remap: {object: parts}",
        "parts",
        "sequence[0].remap.object",
        "unknown task variable 'parts'",
    ),
]


@pytest.mark.parametrize("command", ["run", "validate", "tree"])
@pytest.mark.parametrize(("case", "old", "new", "needle", "key", "words"), BAD, ids=[b[0] for b in BAD])
def test_bad_input_exits_2_naming_file_line_and_key(
    run, task_file, tmp_path: Path, command: str, case: str, old: str, new: str, needle: str, key: str, words: str
) -> None:
    text = edit(BASE_TASK, old, new)
    path = task_file(text)
    trace = tmp_path / "t.jsonl"
    args = ["run", path, "--trace", trace] if command == "run" else [command, path]
    code, out, err = run(*args)
    assert code == 2, (out, err)
    line = line_of(text, needle)
    prefix = f"error: {path}:{line}: " + (f"{key}: " if key else "")
    assert err.startswith(prefix), err
    assert words in err
    assert "✓" not in out and "task '" not in out  # nothing ran
    assert not trace.exists()


def test_a_broken_plugin_the_task_does_not_use_is_a_warning(
    run, task_file, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """A plugin whose skill description names an unknown property is left out with a warning that
    says where; a task that uses none of its skills runs."""
    plugin, owl, line = make_broken_plugin(tmp_path)
    monkeypatch.setattr(
        "skiros.cli.common.plugin_manager", lambda **kw: plugin_manager(plugins=[plugin], **kw), raising=True
    )
    trace = tmp_path / "t.jsonl"
    code, out, err = run("run", task_file(BASE_TASK), "--trace", trace)
    assert code == 0, err
    assert "warning: plugin " in err and " is left out (SkillDescriptionError: " in err
    assert f"{owl}:{line}: skill bk:Weigh: condition bk:Weigh_has_weight names skiros:noSuchWeight" in err
    assert trace.exists() and "✓ success" in out


def test_a_task_that_uses_a_skill_of_a_broken_plugin_says_why_it_is_unknown(
    run, task_file, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    plugin, owl, line = make_broken_plugin(tmp_path)
    monkeypatch.setattr("skiros.cli.common.plugin_manager", lambda **kw: plugin_manager(plugins=[plugin], **kw))
    weigh = BASE_TASK.replace("  - skill: common:Wait\n    params: {duration: 0.1}\n", "  - skill: bk:Weigh\n")
    trace = tmp_path / "t.jsonl"
    code, out, err = run("run", task_file(weigh), "--trace", trace)
    assert code == 2
    assert "unknown skill 'bk:Weigh' (plugins left out because they failed to load: plugin " in err
    assert f"{owl}:{line}: skill bk:Weigh: condition bk:Weigh_has_weight names skiros:noSuchWeight" in err
    assert not trace.exists() and "task '" not in out


def test_run_a_missing_file(run, tmp_path: Path) -> None:
    code, _, err = run("run", tmp_path / "nothere.yaml")
    assert code == 2 and "no such task file" in err


# -- skiros validate / tree / skills / trace ----------------------------------------------------------------
@pytest.mark.parametrize("name", ["wm_pick_place.yaml", "clear_pallet.yaml"])
def test_validate_a_task_file(run, name: str) -> None:
    code, out, err = run("validate", TASKS / name)
    assert code == 0, err
    assert out.startswith(f"✓ {TASKS / name}: task '") and "skill steps" in out and "common:WmPick" in out


def test_validate_other_suffixes_are_refused(run, tmp_path: Path) -> None:
    path = tmp_path / "task.json"
    path.write_text("{}")
    code, _, err = run("validate", path)
    assert code == 2 and ".yaml" in err


def test_tree_prints_the_expanded_tree(run) -> None:
    code, out, err = run("tree", TASKS / "clear_pallet.yaml")
    assert code == 0, err
    lines = out.splitlines()
    assert "repeat_until" in lines[0]
    order = ["repeat_until", "sequence", "pick from the pallet", "retry", "place into the bin"]
    positions = [next(i for i, line in enumerate(lines) if word in line) for word in order]
    assert positions == sorted(positions)
    indent = {word: len(lines[i]) - len(lines[i].lstrip()) for word, i in zip(order, positions, strict=True)}
    assert indent["repeat_until"] < indent["sequence"] < indent["pick from the pallet"] < indent["place into the bin"]


def test_tree_dot(run) -> None:
    code, out, err = run("tree", TASKS / "wm_pick_place.yaml", "--dot")
    assert code == 0, err
    assert out.startswith('digraph "pick and place one part" {')
    for label in ("common:WmPick", "common:Wait", "common:WmPlace"):
        assert f'label="{label}"' in out
    assert out.count("->") == 3 and out.rstrip().endswith("}")


def test_simple_dot_escapes_quotes() -> None:
    tm, task = TaskManager.from_task_file(TASKS / "wm_pick_place.yaml", trace=False)
    task.tree.label = 'say "hi"'
    text = simple_dot(tm.build(task).root)
    assert 'digraph "say \\"hi\\"" {' in text and "n0 -> n1;" in text


def test_skills_lists_parameters_and_conditions(run) -> None:
    code, out, err = run("skills")
    assert code == 0, err
    assert "common:WmPick  pick (world model only)" in out
    block = out[out.index("common:WmPick  pick") : out.index("common:WmPlace  place")]
    assert re.search(r"gripper\s+skiros:Gripper\s+required", block)
    assert re.search(r"object\s+skiros:Part\s+inferred", block)
    assert "pre:  the gripper holds no part" in block
    assert "hold: the part is still a part" in block
    assert "post: the gripper holds the part" in block
    assert re.search(r"duration\s+xsd:double\s+optional\s+1\.0", out)
    assert "6 skills" in out or re.search(r"\d+ skills", out)


def test_skills_with_a_scene(run) -> None:
    code, out, err = run("skills", "--scene", "kitting_lab.ttl")
    assert code == 0, err
    assert "common:WmPlace" in out


def test_trace_show_a_bad_file(run, tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    path.write_text('{"event": "task_start", "format": "skiros-trace"}\nnot json\n')
    code, _, err = run("trace", "show", path)
    assert code == 2 and err.startswith(f"error: {path}:2: not a JSON object")


# -- skiros plan: concise by default, each skill with --why ---------------------------------------
def test_plan_prints_one_line_per_reason_a_skill_was_left_out_and_each_skill_under_why(
    run, task_file, monkeypatch: pytest.MonkeyPatch
) -> None:
    from skiros.task.planning.domain import DATA_PARAMETER, NOT_FOR_PLANNING

    text = (TASKS / "wm_goal.yaml").read_text().replace("  skills: [common:WmPick, common:WmPlace]\n", "")
    path = task_file(text)
    tm, task = TaskManager.from_task_file(path, trace=False)
    groups = tm.plan(task)[0].skills.left_out_by_group()
    assert NOT_FOR_PLANNING in groups and tm.wm.iri("common:Wait") in groups[NOT_FOR_PLANNING]
    code, out, err = run("plan", path)
    assert code == 0, err
    lines = out.splitlines()
    start = lines.index("left out of planning (--why: each skill and why):")
    assert lines[start + 1 : start + 1 + len(groups)] == [
        line for line in lines[start + 1 :] if re.match(r"^  \d+ skills? ", line)
    ]
    assert re.search(
        rf"^  {len(groups[NOT_FOR_PLANNING])} skills marked skiros:availableForPlanning false: ", out, re.M
    )
    assert "common:Wait:" not in out and "4 step(s)" in out
    code, out, err = run("plan", path, "--why")
    assert code == 0, err
    assert "left out, marked skiros:availableForPlanning false:\n" in out and "\n  common:Wait\n" in out
    assert f"left out, {DATA_PARAMETER}:\n" in out
    assert "  common:MoveArmToNamedPose: its required parameter 'pose' is data (string), not an element" in out
