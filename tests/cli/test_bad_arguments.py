"""The command line never throws at its user: every command, given bad arguments (numbers out of
range, output paths that exist or are folders, files that are not there or are folders) or a
pathological file (YAML nested thousands of levels deep, alias bombs, empty scenes, scenes without
their skiros:World, goals that contradict themselves, numbers that are .nan or .inf), answers
with exit code 2 and one ``error:`` sentence that names what is wrong — never a Python
traceback, never an internal error.

The table lists the cases; :func:`test_every_number_and_output_option_is_checked` makes sure a
command added later cannot leave a number option without a range or an output path unchecked.
"""

from __future__ import annotations

import shlex
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from skiros.cli import build_app, common
from tests.cli.test_cli import SCENE
from tests.task.test_yaml_document import bomb

ROOT = Path(__file__).parents[2]
TASKS = ROOT / "tasks"
PICK_PLACE = TASKS / "wm_pick_place.yaml"
GOAL = TASKS / "wm_goal.yaml"

#: files the cases name, made in tmp_path: name -> text (None: a folder)
FILES: dict[str, str | None] = {
    "exists.json": "{}",
    "exists.ttl": "keep me",
    "folder": None,
    "deep.yaml": "scene: kitting_lab.ttl\nsequence: " + "[" * 5000 + "]" * 5000 + "\n",
    "bomb.yaml": bomb(30),
    "selfref.yaml": "scene: kitting_lab.ttl\nsequence: &x [*x]\n",
    "empty.yaml": "",
    "empty.ttl": "",
    "no_world.ttl": (
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .\n"
        "@prefix : <http://example.org/s#> .\n:table a owl:NamedIndividual, skiros:Table .\n"
    ),
    "contradiction.yaml": (
        "scene: kitting_lab.ttl\nrobot: ':robot'\ngoal:\n"
        "  - {relation: skiros:contain, subject: ':compartment_a', object: ':alternator_1'}\n"
        "  - not: {relation: skiros:contain, subject: ':compartment_a', object: ':alternator_1'}\n"
    ),
    "not_a_trace.jsonl": '{"event": "skill_end"}\n',
    "nan.yaml": "scene: kitting_lab.ttl\nrobot: ':robot'\nrate: .nan\nsequence:\n  - skill: common:Wait\n",
    "inf.yaml": "scene: kitting_lab.ttl\nsequence:\n  - skill: common:Wait\n    params: {duration: .inf}\n",
}

#: (arguments, words the error must hold); ``{name}`` is the path of FILES[name], ``{missing}`` a path that is not there
CASES: list[tuple[str, str]] = [
    # validate
    ("validate {missing}/x.ttl", "x.ttl"),
    ("validate {folder}", "folder"),
    ("validate {empty.ttl}", "the scene is empty"),
    ("validate {no_world.ttl}", "has no skiros:World"),
    ("validate {deep.yaml}", "deep.yaml:2: refused: the document nests deeper than 100 levels"),
    ("validate {bomb.yaml}", "bomb.yaml:6: refused: the document holds more than 100000 values"),
    ("validate {selfref.yaml}", "selfref.yaml:2: refused: the alias *x refers to the value it is written in"),
    ("validate {empty.yaml}", "empty.yaml:1: the task file is empty"),
    ("validate {contradiction.yaml}", "contradiction.yaml:5: goal[1].not: the goal contradicts itself"),
    # run
    ("run {missing}/t.yaml", "no such task file"),
    ("run {folder}", "is a folder, not a task file"),
    ("run {bomb.yaml}", "bomb.yaml:6: refused"),
    ("run {contradiction.yaml}", "the goal contradicts itself"),
    ("run {nan.yaml}", "nan.yaml:3: rate: must be a finite number, got nan"),
    ("validate {inf.yaml}", "inf.yaml:4: sequence[0].params.duration: must be a finite number, got inf"),
    (f"run {PICK_PLACE} --seed -1", "--seed"),
    (f"run {PICK_PLACE} --trace {{exists.json}}", "exists; give a new file"),
    (f"run {PICK_PLACE} --trace {{folder}}", "is a directory"),
    (f"run {PICK_PLACE} --save {{exists.ttl}}", "exists; give a new file"),
    (f"run {PICK_PLACE} --save {{exists.ttl}}/w.ttl", "is a file, not a folder"),
    (f"run {PICK_PLACE} --monitor --monitor-port -1", "--monitor-port"),
    (f"run {PICK_PLACE} --monitor --monitor-port 70000", "--monitor-port"),
    (f"run {PICK_PLACE} --monitor --pace 0", "--pace: must be greater than 0"),
    (f"run {PICK_PLACE} --monitor --pace -2", "--pace: must be greater than 0"),
    (f"run {PICK_PLACE} --monitor --pace nan", "--pace: must be greater than 0"),
    (f"run {PICK_PLACE} --nope", "no such option: --nope"),
    (f"run {PICK_PLACE} --wm nope", "a world address starts with zenoh://"),
    (f"run {PICK_PLACE} --sim http://x", "a world address starts with zenoh://"),
    # skills, tree
    ("skills --scene {missing}/s.ttl", "s.ttl"),
    ("skills --scene {folder}", "folder"),
    ("tree {deep.yaml}", "refused: the document nests deeper"),
    ("tree {folder}", "is a folder, not a task file"),
    # demo
    ("demo --out {exists.ttl}", "exists; give a new file"),
    ("demo --out {folder}", "is a directory"),
    # plan, pddl
    (f"plan {GOAL} --timeout 0", "--timeout: must be greater than 0"),
    (f"plan {GOAL} --timeout -1", "--timeout: must be greater than 0"),
    (f"plan {GOAL} --planner nope", "planner"),
    ("plan {contradiction.yaml}", "the goal contradicts itself"),
    (f"plan {PICK_PLACE}", "the task has no goal"),
    (f"pddl {GOAL} --out {{exists.ttl}}", "is a file"),
    # monitor
    (f"monitor {PICK_PLACE} --port -1", "--port"),
    (f"monitor {PICK_PLACE} --port 70000", "--port"),
    (f"monitor {PICK_PLACE} --pace 0", "--pace must be > 0"),
    # precompute, train-part
    ("precompute {missing}/s.ttl", "s.ttl"),
    ("precompute kitting_lab.ttl --robot nope", "nope"),
    ("precompute kitting_lab.ttl --out {exists.ttl}", "is a file"),
    ("train-part alternator --views 0", "--views"),
    ("train-part nosuchpart", "nosuchpart"),
    ("train-part alternator --out {exists.ttl}", "is a file"),
    # wm
    (f"wm show {SCENE} --depth 0", "--depth"),
    (f"wm show {SCENE} --depth -3", "--depth"),
    (f"wm show {SCENE} --root :nothere", "no element :nothere in the scene"),
    ("wm show {missing}/s.ttl", "s.ttl"),
    ("wm show {folder}", "folder"),
    ("wm show {empty.ttl}", "the scene is empty"),
    ("wm show {no_world.ttl}", "has no skiros:World"),
    (f"wm query {SCENE} 'SELECT nonsense'", "SPARQL"),
    ("wm serve {empty.ttl}", "the scene is empty"),
    (f"wm serve {SCENE} --history -1", "--history"),
    (f"wm serve {SCENE} --max-request-bytes 0", "--max-request-bytes"),
    (f"wm serve {SCENE} --auth {{missing}}/users.txt", "cannot read the user/password file"),
    (f"wm serve {SCENE} --zenoh-config {{folder}}", "not a Zenoh configuration file"),
    (f"wm serve {SCENE} --path {{exists.ttl}}", "is a file; give a folder"),
    (f"wm serve {SCENE} --store nope", "--store must be one of memory, oxigraph"),
    # sim
    ("sim serve {empty.ttl}", "the scene is empty"),
    (f"sim serve {PICK_PLACE} --seed -1", "--seed"),
    (f"sim serve {PICK_PLACE} --max-request-bytes 0", "--max-request-bytes"),
    (f"sim serve {PICK_PLACE} --auth {{folder}}", "cannot read the user/password file"),
    # trace
    ("trace show {missing}/t.jsonl", "no such trace file"),
    ("trace show {folder}", "folder"),
    ("trace show {not_a_trace.jsonl}", "not a skiros trace"),
    ("trace show {not_a_trace.jsonl} --changes -1", "--changes"),
    # bench
    ("bench wm --repeats 0", "--repeats"),
    ("bench wm --sizes 0", "world size 0 is too small"),
    ("bench wm --sizes abc", "--sizes: 'abc' is not a whole number"),
    ("bench wm --json {exists.json}", "exists; give a new file"),
    ("bench wm --json {folder}", "is a directory"),
    ("bench bt --repeats -1", "--repeats"),
    ("bench bt --conditions 0", "condition counts must be between 1 and 20"),
    ("bench bt --sizes ,", "--sizes names no leaf count"),
    ("bench motion --moves 0", "--moves"),
    ("bench motion --seed -1", "--seed"),
    ("bench motion --robot nope", "nope"),
    ("bench motion --scene {missing}/s.ttl", "s.ttl"),
    ("bench motion --library-dir {exists.ttl}", "is a file"),
    ("bench truss --tests 0", "--tests"),
    ("bench truss --situations 9.9", "9.9"),
    ("bench truss --seed -1", "--seed"),
    ("bench truss --plot {folder}", "is a directory"),
    ("bench planning --repeats 0", "--repeats"),
    ("bench planning --sizes -5", "--sizes"),
    ("bench kitting --runs 0", "--runs"),
    ("bench kitting --right -1", "--right"),
    ("bench kitting --seed -1", "--seed"),
    ("bench kitting --plot {exists.ttl}", "exists; give a new file"),
    ("bench kitting --scene {missing}/s.ttl", "s.ttl"),
    ("bench kitting --load kit:alternator_model=0", "--load 'kit:alternator_model=0': the count must be at least 1"),
    ("bench kitting --wrong =2", "--wrong '=2': give TEMPLATE=COUNT"),
    (f"bench kitting --task {PICK_PLACE}", "has no simulation: pallet_load:"),
    ("bench kitting --task {bomb.yaml}", "bomb.yaml:6: refused"),
    ("bench detection --frames 0", "--frames"),
    ("bench detection --repeats 0", "--repeats"),
    ("bench detection --right -1", "--right"),
    ("bench detection --camera nope", "nope"),
    ("bench localization --runs 0", "--runs"),
    ("bench localization --repeats 0", "--repeats"),
    ("bench localization --cases {missing}/c.npz", "no such cases file"),
    ("bench localization --cases {exists.json}", "not a cases file of skiros bench localization"),
    ("bench localization --save-cases {exists.json}", "exists; give a new file"),
    ("bench monitor --json {folder}", "is a directory"),
    ("bench fleet --samples 0", "--samples"),
    ("bench navigation --only 47", "--only: '47' is outside the scenarios 1..46"),
    ("bench navigation --only 3-x", "--only: '3-x' is not a scenario number or range"),
    ("bench fleet --kills -1", "--kills"),
    ("skills serve --lease 0", "--lease"),
    ("skills serve --timeout 0", "--timeout: must be greater than 0"),
    ("skills serve --rate -1", "--rate: must be greater than 0"),
    ("skills serve --seed -1", "--seed"),
    ("skills --skill nope:X", "no skill nope:X is loaded"),
    (f"run {PICK_PLACE} --remote-skills --discover-timeout 0", "--discover-timeout: must be greater than 0"),
    ("bench remote --size 0", "--size"),
    ("bench remote --samples 0", "--samples"),
    ("bench remote --commits -1", "--commits"),
    ("bench remote --tells 0", "--tells"),
    ("bench remote --json {exists.json}", "exists; give a new file"),
    # new
    ("new plugin Bad-Name", "is not a valid plugin name"),
    ("new plugin my_cell --dir {exists.ttl}", "is a file"),
    ("new plugin folder --dir {tmp}", "exists; choose another name or folder"),
    ("new skill lower --plugin {folder}", "'lower' is not a valid skill name"),
    ("new skill Fine --plugin {folder}", "has no pyproject.toml"),
]


@pytest.fixture
def files(tmp_path: Path) -> Callable[[str], list[str]]:
    """``args`` with ``{name}`` replaced by the paths of :data:`FILES` (made here) and ``{missing}``."""
    for name, text in FILES.items():
        path = tmp_path / name
        if text is None:
            path.mkdir()
        else:
            path.write_text(text, encoding="utf-8")

    def expand(args: str) -> list[str]:
        values = {name: str(tmp_path / name) for name in FILES}
        values["missing"] = str(tmp_path / "missing")
        values["tmp"] = str(tmp_path)
        for name, value in values.items():
            args = args.replace("{" + name + "}", shlex.quote(value))
        return shlex.split(args)

    return expand


@pytest.mark.parametrize(("args", "words"), CASES, ids=[args for args, _ in CASES])
def test_bad_input_is_one_error_line_and_exit_2(
    run, files: Callable[[str], list[str]], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, args: str, words: str
) -> None:
    monkeypatch.chdir(tmp_path)  # whatever a command would write by default goes here
    code, out, err = run(*files(args))
    assert code == 2, f"exit {code}\nstdout: {out}\nstderr: {err}"
    assert "Traceback" not in out + err and "internal error" not in err, err
    assert err.startswith("error: ") or "\nerror: " in err, err
    assert words in err, err
    assert (tmp_path / "exists.ttl").read_text() == "keep me"  # nothing half-written


def _options() -> list[tuple[str, Any]]:
    """Every option and argument of every command: (``skiros wm show --depth``, its parameter)."""
    from typer.main import get_command

    found: list[tuple[str, Any]] = []

    def walk(command: Any, path: str) -> None:
        for name, sub in (getattr(command, "commands", None) or {}).items():
            walk(sub, f"{path} {name}")
        for param in getattr(command, "params", ()):
            found.append((f"{path} {param.opts[0] if param.opts else param.name}", param))

    walk(get_command(build_app()), "skiros")
    return found


#: number options the command checks itself (in its body, with its own message); each has a case above
CHECKED_IN_BODY = {
    "skiros monitor --pace",
    "skiros bench wm --repeats",
    "skiros bench bt --repeats",
    "skiros bench motion --moves",
    "skiros bench truss --tests",
    "skiros bench planning --repeats",
    "skiros bench detection --frames",
    "skiros bench detection --right",
    "skiros bench detection --repeats",
}
#: Path options that name something to read, not to write
READ_PATHS = {
    "skiros monitor --trace",
    "skiros new skill --plugin",
    "skiros bench kitting --task",
    "skiros bench localization --cases",
    "skiros bench localization --models",
    "skiros wm serve --auth",
    "skiros wm serve --zenoh-config",
    "skiros sim serve --auth",
    "skiros sim serve --zenoh-config",
}


def _annotation(param: Any) -> Any:
    import types
    import typing

    annotation = param.type_descriptor.annotation
    if isinstance(annotation, types.UnionType) or typing.get_origin(annotation) is typing.Union:
        annotation = next(a for a in typing.get_args(annotation) if a is not type(None))
    return annotation


def test_every_number_and_output_option_is_checked() -> None:
    """A number option has a range (``min=``) or the ``positive`` callback; an option naming a
    path to write has the ``new_output_file`` or ``output_folder`` callback."""
    options = _options()
    assert len(options) > 60  # the walk sees every command, the plugins' included
    unchecked = []
    for name, param in options:
        annotation = _annotation(param)
        callback = param.type_descriptor.parameter_info.callback  # the function given (typer wraps it)
        number = annotation in (int, float) and name not in CHECKED_IN_BODY
        if number and param.min is None and callback is not common.positive:
            unchecked.append(f"{name}: a number without a range")
        output = annotation is Path and param.param_type_name == "option" and name not in READ_PATHS
        if output and callback not in (common.new_output_file, common.output_folder):
            unchecked.append(f"{name}: an output path not checked")
    assert unchecked == []
    for name in CHECKED_IN_BODY:  # a case of the table gives each a bad value
        command, option = name.removeprefix("skiros ").rsplit(" ", 1)
        assert any(args.startswith(command) and f" {option} " in f"{args} " for args, _ in CASES), name
