"""The ``skiros`` command line, run in-process through ``skiros.cli.main`` (plus a console-script smoke test).

Broken inputs are written to ``tmp_path`` by copying the shipped kitting lab scene and
editing one line, so its imports still resolve; the expected line numbers are computed
from the edited text.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from skiros.world import WorldModel

ROOT = Path(__file__).parents[2]
SCENE = ROOT / "ontology" / "scenes" / "kitting_lab.ttl"
SKIROS_OWL = ROOT / "ontology" / "skiros.owl"
KITTING_OWL = ROOT / "ontology" / "kitting.owl"
SCENE_NS = "http://skiros.dev/scenes/kitting_lab#"

HAS_JAVA = shutil.which("java") is not None
needs_java = pytest.mark.skipif(not HAS_JAVA, reason="the HermiT reasoner needs Java")

ALTERNATOR_QUERY = "SELECT ?p WHERE { ?p a kit:Alternator }"
SCENE_ALTERNATOR_QUERY = "SELECT ?p WHERE { ?p a kit:Alternator . FILTER(STRSTARTS(STR(?p), STR(:))) }"


def scene_text() -> str:
    return SCENE.read_text(encoding="utf-8")


def line_number(text: str, needle: str) -> int:
    """1-based number of the first line of ``text`` containing ``needle``."""
    for number, line in enumerate(text.splitlines(), start=1):
        if needle in line:
            return number
    raise AssertionError(f"{needle!r} not in the text")


def edited_scene(tmp_path: Path, old: str, new: str, name: str = "broken.ttl") -> tuple[Path, str]:
    """The kitting lab scene with the first ``old`` replaced by ``new``, written to ``tmp_path``."""
    text = scene_text()
    assert old in text, f"{old!r} not in the scene"
    text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path, text


def pallet_line(text: str, prop: str) -> int:
    """The line of ``prop`` in the :pallet block."""
    lines = text.splitlines()
    start = line_number(text, ":pallet a owl:NamedIndividual")
    for number in range(start, len(lines) + 1):
        if prop in lines[number - 1]:
            return number
    raise AssertionError(prop)


# -- wm show --------------------------------------------------------------------------------
@pytest.mark.parametrize("scene", [str(SCENE.relative_to(ROOT)), str(SCENE), "kitting_lab.ttl"])
def test_wm_show_prints_the_tree(run, monkeypatch: pytest.MonkeyPatch, scene: str) -> None:
    monkeypatch.chdir(ROOT)
    code, out, err = run("wm", "show", scene)
    assert code == 0, err
    for text in ("lab cell", "kit:Alternator", ":gripper", "world", "skiros:World", ":alternator_3", "kitting box"):
        assert text in out
    assert "xyz (" not in out
    # the tree is drawn: the gripper sits below the arm, which sits below the robot
    lines = out.splitlines()
    robot = next(i for i, line in enumerate(lines) if ":robot" in line)
    arm = next(i for i, line in enumerate(lines) if ":ur10" in line)
    gripper = next(i for i, line in enumerate(lines) if ":gripper" in line)
    assert robot < arm < gripper
    assert "└──" in out or "├──" in out


def test_wm_show_bare_name_works_from_any_directory(run, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = run("wm", "show", "kitting_lab.ttl")
    assert code == 0, err
    assert "lab cell" in out and "kit:Alternator" in out and ":gripper" in out


def test_wm_show_poses(run) -> None:
    code, out, err = run("wm", "show", SCENE, "--poses")
    assert code == 0, err
    assert "lab cell" in out and "kit:Alternator" in out and ":gripper" in out
    gripper = next(line for line in out.splitlines() if ":gripper" in line)
    assert "xyz (0.000, 0.000, 1.200)" in gripper
    assert "rpy (180.0°, 0.0°, 0.0°)" in gripper
    pallet = next(line for line in out.splitlines() if ":pallet " in line or line.endswith(":pallet"))
    assert "xyz (0.300, 0.900, 0.075)" in pallet


def test_wm_show_subtree_and_depth(run) -> None:
    code, out, err = run("wm", "show", SCENE, "--root", ":robot", "--depth", "1")
    assert code == 0, err
    assert ":robot" in out and ":ur10" in out and ":kitting_box" in out
    assert ":gripper" not in out  # two levels down
    assert ":compartment_a" not in out
    assert "lab cell" not in out


@pytest.mark.parametrize(("root", "message"), [(":nothere", "nothere"), ("foo:bar", "foo")])
def test_wm_show_unknown_root(run, root: str, message: str) -> None:
    code, _, err = run("wm", "show", SCENE, "--root", root)
    assert code == 2
    assert "error" in err and message in err


def test_wm_show_missing_file(run, tmp_path: Path) -> None:
    missing = tmp_path / "nothere.ttl"
    code, _, err = run("wm", "show", missing)
    assert code == 2
    assert str(missing) in err and "cannot read" in err


# -- wm query -------------------------------------------------------------------------------
def test_wm_query_table(run) -> None:
    code, out, err = run("wm", "query", SCENE, SCENE_ALTERNATOR_QUERY)
    assert code == 0, err
    for i in (1, 2, 3):
        assert f":alternator_{i}" in out
    assert "3 rows" in out


def test_wm_query_json(run) -> None:
    code, out, err = run("wm", "query", SCENE, SCENE_ALTERNATOR_QUERY, "--json")
    assert code == 0, err
    rows = json.loads(out)
    assert len(rows) == 3
    assert sorted(row["p"] for row in rows) == [f"{SCENE_NS}alternator_{i}" for i in (1, 2, 3)]


def test_wm_query_also_sees_ontology_individuals(run) -> None:
    """The query runs over the world *and* its ontologies (store.query: union of all graphs), so an
    unrestricted ``?p a kit:Alternator`` also returns the template individual kit:alternator_model."""
    code, out, err = run("wm", "query", SCENE, ALTERNATOR_QUERY, "--json")
    assert code == 0, err
    found = sorted(row["p"] for row in json.loads(out))
    world = [f"{SCENE_NS}alternator_{i}" for i in (1, 2, 3)]
    assert set(world) <= set(found)
    assert set(found) - set(world) == {"http://skiros.dev/ontology/kitting.owl#alternator_model"}
    code, out, _ = run("wm", "query", SCENE, ALTERNATOR_QUERY)
    assert code == 0
    assert f"{len(found)} rows" in out


def test_wm_query_ask_and_empty(run) -> None:
    code, out, _ = run("wm", "query", SCENE, "ASK { :alternator_1 a kit:Alternator }")
    assert code == 0 and out.strip() == "yes"
    code, out, _ = run("wm", "query", SCENE, "SELECT ?p WHERE { ?p a kit:NoSuchClass }")
    assert code == 0 and "no results" in out


@pytest.mark.parametrize("bad", ["SELECT ?p WHERE { ?p a kit:Alternator ", "SELEKT ?p WHERE { ?p ?q ?r }"])
def test_wm_query_invalid_sparql(run, bad: str) -> None:
    code, out, err = run("wm", "query", SCENE, bad)
    assert code == 2
    assert "SPARQL" in err
    assert "Traceback" not in err + out


# -- validate -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("path", "kind"),
    [(SKIROS_OWL, "ontology"), (KITTING_OWL, "ontology"), (SCENE, "scene")],
    ids=["skiros", "kit", "lab"],
)
def test_validate_without_reasoner(run, path: Path, kind: str) -> None:
    code, out, err = run("validate", path, "--no-reasoner")
    assert code == 0, err
    assert str(path) in out and f"{kind}:" in out
    assert "HermiT" not in out + err


def test_validate_scene_summary(run) -> None:
    code, out, _ = run("validate", SCENE, "--no-reasoner")
    assert code == 0
    assert "22 elements" in out and "1 scenes" in out


SKILL_FILE = """@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix my: <http://example.org/my.owl#> .
<http://example.org/my.owl> a owl:Ontology ; owl:imports <http://skiros.dev/ontology/skiros.owl> .
my:Check a owl:Class ; rdfs:subClassOf skiros:Skill ;
    skiros:hasParameter my:Check_box ; skiros:hasPreCondition my:Check_free .
my:Check_box a owl:NamedIndividual, skiros:Parameter ;
    skiros:parameterName "box" ; skiros:parameterType skiros:Storage .
my:Check_free a owl:NamedIndividual, skiros:PropertyCondition ;
    skiros:conditionSubject my:Check_box ; skiros:conditionProperty skiros:occupied ;
    skiros:conditionOperator "=" ; skiros:conditionValue false .
"""


@pytest.mark.parametrize(
    ("old", "new", "needle", "words"),
    [
        ('skiros:conditionOperator "="', 'skiros:conditionOperator "=="', "my:Check_free a", "has operator '=='"),
        (
            "skiros:conditionSubject my:Check_box",
            "skiros:conditionSubject my:Other_box",
            "my:Check_free a",
            "names my:Other_box, which is not a parameter of this skill",
        ),
        (
            "skiros:parameterType skiros:Storage",
            "skiros:parameterType skiros:Storag",
            "my:Check_box a",
            "has the unknown type skiros:Storag (did you mean skiros:Storage?)",
        ),
        (
            "skiros:conditionValue false",
            'skiros:conditionValue "maybe"',
            "my:Check_free a",
            "compares skiros:occupied (xsd:boolean) with a value of another type",
        ),
    ],
)
def test_validate_checks_skill_descriptions_as_loading_does(
    run, tmp_path: Path, old: str, new: str, needle: str, words: str
) -> None:
    """``skiros validate`` used to say ✓ on descriptions the skill manager then refused."""
    good = tmp_path / "my.owl"
    good.write_text(SKILL_FILE)
    code, out, err = run("validate", good, "--no-reasoner")
    assert code == 0, err
    assert "1 skill description(s) (my:Check) load, 0 implemented by installed plugins (not implemented by any" in out
    text = SKILL_FILE.replace(old, new)
    bad = tmp_path / "bad.owl"
    bad.write_text(text)
    code, out, err = run("validate", bad, "--no-reasoner")
    assert code == 2 and words in err and "Traceback" not in err, err
    line = line_number(text, needle)
    assert f"{bad}:{line}: skill my:Check:" in err


def test_validate_checks_the_installed_implementations_of_a_skill_file(run) -> None:
    code, out, err = run("validate", ROOT / "skills" / "common" / "common.owl", "--no-reasoner")
    assert code == 0, err
    assert "6 skill description(s) (common:ClearRelation, common:Log, common:SetRelation, common:Wait, " in out
    assert "load, 6 implemented by installed plugins" in out


def test_validate_rejects_unknown_suffix(run, tmp_path: Path) -> None:
    path = tmp_path / "notes.md"
    path.write_text("# not RDF\n")
    code, _, err = run("validate", path, "--no-reasoner")
    assert code == 2
    assert "cannot validate" in err and ".md" in err


@needs_java
@pytest.mark.parametrize("path", [SKIROS_OWL, KITTING_OWL, SCENE], ids=["skiros", "kit", "lab"])
def test_validate_with_reasoner_consistent(run, path: Path) -> None:
    code, out, err = run("validate", path)
    assert code == 0, err
    assert "consistent" in out


@needs_java
def test_validate_with_reasoner_finds_disjoint_types(run, tmp_path: Path) -> None:
    """skiros:Part (a PhysicalObject) and skiros:Grasp (a Frame) are disjoint in skiros.owl."""
    bad, _ = edited_scene(
        tmp_path,
        ":table a owl:NamedIndividual, skiros:Table ;",
        ":table a owl:NamedIndividual, skiros:Table, skiros:Part, skiros:Grasp ;",
    )
    code, _, _ = run("validate", bad, "--no-reasoner")
    assert code == 0, "the structural checks alone do not see disjointness"
    code, _, err = run("validate", bad)
    assert code == 2
    assert "inconsistent" in err
    assert str(bad) in err


# -- bad input ------------------------------------------------------------------------------
COMMANDS = [("validate", "--no-reasoner"), ("wm", "show")]
COMMAND_IDS = ["validate", "wm-show"]


def _invoke(run, command: tuple[str, str], path: Path) -> tuple[int, str, str]:
    if command[0] == "validate":
        return run("validate", path, "--no-reasoner")
    return run("wm", "show", path)


@pytest.mark.parametrize("command", COMMANDS, ids=COMMAND_IDS)
def test_syntax_error_in_prefix_line(run, tmp_path: Path, command) -> None:
    text = scene_text()
    line = line_number(text, "@prefix skiros:")
    assert line == 5
    bad, _ = edited_scene(tmp_path, "@prefix skiros:", "@prefix skiros")
    code, out, err = _invoke(run, command, bad)
    assert code == 2
    assert f"{bad}:{line}" in err
    assert "Traceback" not in err + out


@pytest.mark.parametrize("command", COMMANDS, ids=COMMAND_IDS)
def test_syntax_error_in_body(run, tmp_path: Path, command) -> None:
    bad, text = edited_scene(tmp_path, '    rdfs:label "pallet" ;', '    rdfs:label "pallet ;')
    line = line_number(text, '"pallet ;')
    code, _, err = _invoke(run, command, bad)
    assert code == 2
    assert f"{bad}:{line}:" in err


@pytest.mark.parametrize("command", COMMANDS, ids=COMMAND_IDS)
def test_unknown_class(run, tmp_path: Path, command) -> None:
    bad, text = edited_scene(tmp_path, "kit:Alternator ;", "kit:Alternatr ;")
    line = line_number(text, "kit:Alternatr")
    assert line == line_number(scene_text(), ":alternator_1 a owl:NamedIndividual")
    code, _, err = _invoke(run, command, bad)
    assert code == 2
    assert f"{bad}:{line}:" in err
    assert "kit:Alternatr" in err and "unknown class" in err
    assert "did you mean" in err
    assert "kit:Alternator" in err or "kitting.owl#Alternator" in err


def test_unknown_class_suggestion_is_a_prefixed_name(run, tmp_path: Path) -> None:
    bad, _ = edited_scene(tmp_path, "kit:Alternator ;", "kit:Alternatr ;")
    code, _, err = run("validate", bad, "--no-reasoner")
    assert code == 2
    assert "did you mean kit:Alternator?" in err


@pytest.mark.parametrize("command", COMMANDS, ids=COMMAND_IDS)
def test_cycle_in_contain_edges(run, tmp_path: Path, command) -> None:
    # lab_cell -> table -> lab_cell, detached from the world root
    bad, _ = edited_scene(tmp_path, ":world skiros:contain :lab_cell .", ":table skiros:contain :lab_cell .")
    code, out, err = _invoke(run, command, bad)
    assert code == 2
    assert "cycle" in err or "tree" in err
    assert str(bad) in err
    assert "Traceback" not in err + out


@pytest.mark.parametrize("command", COMMANDS, ids=COMMAND_IDS)
def test_element_with_two_parents(run, tmp_path: Path, command) -> None:
    bad, text = edited_scene(
        tmp_path,
        ":pallet skiros:contain :alternator_1 .",
        ":pallet skiros:contain :alternator_1 .\n:table skiros:contain :pallet .",
    )
    code, _, err = _invoke(run, command, bad)
    assert code == 2
    assert "one parent" in err and ":pallet" in err
    assert f"{bad}:{line_number(text, ':pallet a ')}:" in err  # where :pallet is declared


@pytest.mark.parametrize("command", COMMANDS, ids=COMMAND_IDS)
def test_nan_in_pose(run, tmp_path: Path, command) -> None:
    old = '    rdfs:label "pallet" ;\n    skiros:positionX "0.3"^^xsd:double ;'
    bad, text = edited_scene(tmp_path, old, old.replace('"0.3"', '"NaN"'))
    assert 'skiros:positionX "NaN"^^xsd:double' in text.splitlines()[pallet_line(text, "skiros:positionX") - 1]
    code, _, err = _invoke(run, command, bad)
    assert code == 2
    assert "pose" in err and ":pallet" in err
    assert str(bad) in err


@pytest.mark.parametrize("command", COMMANDS, ids=COMMAND_IDS)
def test_non_unit_quaternion(run, tmp_path: Path, command) -> None:
    text = scene_text()
    line = pallet_line(text, "skiros:orientationW")
    lines = text.splitlines(keepends=True)
    lines[line - 1] = lines[line - 1].replace('"1.0"', '"2.0"')
    bad = tmp_path / "quaternion.ttl"
    bad.write_text("".join(lines), encoding="utf-8")
    code, _, err = _invoke(run, command, bad)
    assert code == 2
    assert "unit quaternion" in err and ":pallet" in err


@pytest.mark.parametrize("command", COMMANDS, ids=COMMAND_IDS)
def test_unknown_property(run, tmp_path: Path, command) -> None:
    old = '    rdfs:label "pallet" ;\n'
    bad, text = edited_scene(tmp_path, old, old + '    skiros:sizeQ "1.0"^^xsd:double ;\n')
    line = line_number(text, "skiros:sizeQ")
    code, _, err = _invoke(run, command, bad)
    assert code == 2
    assert f"{bad}:{line}:" in err
    assert "unknown property" in err and "sizeQ" in err
    assert "sizeZ" in err  # the suggestion


@pytest.mark.parametrize("command", COMMANDS, ids=COMMAND_IDS)
def test_missing_import(run, tmp_path: Path, command) -> None:
    missing = "http://skiros.dev/ontology/nothere.owl"
    bad, text = edited_scene(tmp_path, "<http://skiros.dev/ontology/kitting.owl>", f"<{missing}>")
    line = line_number(text, missing)
    code, _, err = _invoke(run, command, bad)
    assert code == 2
    assert missing in err
    assert f"{bad}:{line}:" in err


def test_error_keeps_the_check_name(run, tmp_path: Path) -> None:
    old = '    rdfs:label "pallet" ;\n    skiros:positionX "0.3"^^xsd:double ;'
    bad, _ = edited_scene(tmp_path, old, old.replace('"0.3"', '"NaN"'))
    code, _, err = run("validate", bad, "--no-reasoner")
    assert code == 2
    assert "[pose]" in err


def test_error_message_with_brackets_does_not_crash(run, tmp_path: Path) -> None:
    missing = tmp_path / "[" / "x]" / "scene.ttl"  # the path contains '[/x]'
    code, _, err = run("wm", "show", missing)
    assert code == 2
    assert "cannot read" in err


def test_tree_error_hint_only_without_root(run, tmp_path: Path) -> None:
    bad, _ = edited_scene(
        tmp_path,
        ":pallet skiros:contain :alternator_1 .",
        ":pallet skiros:contain :alternator_1 .\n:table skiros:contain :pallet .",
    )
    code, _, err = run("validate", bad, "--no-reasoner")
    assert code == 2
    assert "one parent" in err
    assert "skiros:World individual as the root" not in err


def test_scene_without_world_gets_the_root_hint(run, tmp_path: Path) -> None:
    bad, _ = edited_scene(
        tmp_path, ":world a owl:NamedIndividual, skiros:World ;", ":world a owl:NamedIndividual, skiros:Scene ;"
    )
    code, _, err = run("validate", bad, "--no-reasoner")
    assert code == 2
    assert "skiros:World" in err


# -- demo -----------------------------------------------------------------------------------
def test_demo_writes_a_scene_that_reloads(run, tmp_path: Path) -> None:
    out_file = tmp_path / "x.ttl"
    code, out, err = run("demo", "--out", out_file)
    assert code == 0, err
    assert out_file.exists()
    assert "reloaded graph identical: True" in out
    assert "nothing half-written" in out
    wm = WorldModel.from_scene(str(out_file))
    assert len(wm) == 25
    assert wm.parent_of(":alternator_1") == wm.iri(":gripper")
    assert len(wm.instances_of("kit:Alternator")) == 3
    again = WorldModel.from_scene(str(out_file))
    assert set(map(str, again.world_triples())) == set(map(str, wm.world_triples()))


# -- bad input vs bugs ---------------------------------------------------------------------------
BUG_LINE = "internal error (this is a bug): KeyError: 'tag'; run with --debug for the traceback"


@pytest.fixture
def buggy_show(monkeypatch: pytest.MonkeyPatch) -> None:
    """``skiros wm show`` with a bug injected: loading the scene raises a bare KeyError."""
    import skiros.cli.wm

    def broken(scene: str) -> WorldModel:
        return {}["tag"]

    monkeypatch.setattr(skiros.cli.wm, "load_world", broken)


def test_bad_input_exits_2_with_a_sentence_and_no_traceback(run) -> None:
    code, _, err = run("wm", "show", SCENE, "--root", "nope:x")
    assert code == 2
    assert err.startswith("error: unknown prefix 'nope:' in 'nope:x' (known: ")
    assert "Traceback" not in err and "this is a bug" not in err


def test_a_bug_exits_1_with_one_line_and_no_traceback(run, buggy_show: None) -> None:
    code, out, err = run("wm", "show", SCENE)
    assert code == 1
    assert err.strip() == BUG_LINE and out == ""


def test_debug_prints_the_traceback_of_a_bug(run, buggy_show: None) -> None:
    code, _, err = run("--debug", "wm", "show", SCENE)
    assert code == 1
    assert err.startswith("Traceback (most recent call last):") and 'return {}["tag"]' in err
    assert err.strip().endswith("internal error (this is a bug): KeyError: 'tag'")


def test_skiros_debug_env_prints_the_traceback(run, buggy_show: None, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SKIROS_DEBUG", "1")
    code, _, err = run("wm", "show", SCENE)
    assert code == 1 and "Traceback (most recent call last):" in err
    monkeypatch.setenv("SKIROS_DEBUG", "0")
    code, _, err = run("wm", "show", SCENE)
    assert code == 1 and err.strip() == BUG_LINE


def test_debug_shows_where_bad_input_was_raised(run) -> None:
    code, _, err = run("--debug", "wm", "show", SCENE, "--root", "nope:x")
    assert code == 2
    assert "Traceback (most recent call last):" in err and "UnknownNameError" in err
    assert err.strip().splitlines()[-1].startswith("error: unknown prefix 'nope:'")


def test_unwritable_output_is_bad_input(run, tmp_path: Path) -> None:
    blocked = tmp_path / "file"
    blocked.write_text("")
    code, _, err = run("demo", "--out", blocked / "scene.ttl")
    assert code == 2 and f"cannot write {blocked / 'scene.ttl'}: {blocked} is a file, not a folder" in err
    assert "Traceback" not in err


# -- the console script -------------------------------------------------------------------------
SCRIPT = Path(sys.executable).parent / "skiros"
needs_script = pytest.mark.skipif(not SCRIPT.exists(), reason="the skiros console script is not installed")


@needs_script
def test_console_script_show(tmp_path: Path) -> None:
    result = subprocess.run(
        [str(SCRIPT), "wm", "show", "kitting_lab.ttl"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "COLUMNS": "4000", "NO_COLOR": "1"},
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "lab cell" in result.stdout and "kit:Alternator" in result.stdout and ":gripper" in result.stdout


@needs_script
def test_console_script_bad_input_exit_code(tmp_path: Path) -> None:
    bad, _ = edited_scene(tmp_path, "kit:Alternator ;", "kit:Alternatr ;")
    result = subprocess.run(
        [str(SCRIPT), "validate", "--no-reasoner", str(bad)],
        capture_output=True,
        text=True,
        env={**os.environ, "COLUMNS": "4000", "NO_COLOR": "1"},
        timeout=120,
        check=False,
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "unknown class kit:Alternatr" in result.stderr
