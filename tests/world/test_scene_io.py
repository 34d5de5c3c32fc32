from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from skiros.world import ParseError, Pose, WorldModel
from tests.conftest import KITTING_LAB
from tests.world.test_transactions import snapshot


def test_save_load_round_trip_gives_an_identical_graph(lab: WorldModel, tmp_path) -> None:
    with lab.transaction() as tx:
        tx.reparent(":alternator_1", ":gripper")
        tx.add_element(
            "skiros:Measurement", parent=":camera_left", pose=Pose.from_xyz_rpy(0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
        )
        tx.set_property(":pallet", "skiros:description", ["wooden", "euro pallet"])
    first = tmp_path / "a.ttl"
    lab.save(str(first))
    again = WorldModel.from_scene(str(first))
    assert snapshot(again) == snapshot(lab)
    second = tmp_path / "b.ttl"
    again.save(str(second))
    assert second.read_bytes() == first.read_bytes()
    assert "owl:imports" in first.read_text() and "kit:Alternator" in first.read_text()


def test_a_world_built_in_python_saves_with_imports(empty: WorldModel, tmp_path) -> None:
    with empty.transaction() as tx:
        tx.instantiate("kit:kitting_box_model", pose=Pose((1.0, 0.0, 0.5)))
    path = tmp_path / "built.ttl"
    empty.save(str(path))
    again = WorldModel.from_scene(str(path))
    assert snapshot(again) == snapshot(empty)


def test_save_is_atomic(lab: WorldModel, tmp_path, monkeypatch) -> None:
    path = tmp_path / "scene.ttl"
    lab.save(str(path))
    original = path.read_bytes()

    def crash(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", crash)
    with lab.transaction() as tx:
        tx.remove_element(":table")
    with pytest.raises(OSError):
        lab.save(str(path))
    assert path.read_bytes() == original
    assert [p.name for p in tmp_path.iterdir()] == ["scene.ttl"]


def test_save_to_a_special_file_writes_into_it(lab: WorldModel, tmp_path) -> None:
    """``--save /dev/null`` and pipes: written to, not renamed over (which would leave a regular file)."""
    import stat
    import threading

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    lab.save(str(fifo))
    reader.join(timeout=30)
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    assert got and b"skiros:World" in got[0]
    assert [p.name for p in tmp_path.iterdir()] == ["pipe"]


def _broken(tmp_path, old: str, new: str) -> tuple[str, int]:
    text = KITTING_LAB.read_text()
    assert old in text
    line = text[: text.index(old)].count("\n") + 1
    path = tmp_path / "broken.ttl"
    path.write_text(text.replace(old, new, 1))
    return str(path), line


def test_bad_scenes_name_file_and_line(tmp_path) -> None:
    path, line = _broken(tmp_path, "kit:Alternator ;", "kit:Alternatr ;")
    with pytest.raises(ParseError) as info:
        WorldModel.from_scene(path)
    assert info.value.line == line and "did you mean" in str(info.value) and path in str(info.value)

    path, line = _broken(tmp_path, 'rdfs:label "pallet"', 'rdfs:label "pallet" "oops"')
    with pytest.raises(ParseError) as info:
        WorldModel.from_scene(path)
    assert info.value.line == line


def test_unknown_property_and_wrong_literal_are_parse_errors(tmp_path) -> None:
    path, line = _broken(tmp_path, 'rdfs:label "pallet"', 'skiros:weight 3.0 ; rdfs:label "pallet"')
    with pytest.raises(ParseError, match="unknown property") as info:
        WorldModel.from_scene(path)
    assert info.value.line == line
    path, _ = _broken(tmp_path, 'rdfs:label "pallet"', 'skiros:mass "heavy" ; rdfs:label "pallet"')
    with pytest.raises(ParseError, match="not a number"):
        WorldModel.from_scene(path)


HEADER = """@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix : <http://example.org/scenes/s#> .
<http://example.org/scenes/s> a owl:Ontology .
"""


@pytest.mark.parametrize(
    ("body", "line", "words"),
    [
        ("", 1, "the scene is empty: it has no elements"),
        ("<http://example.org/scenes/s> owl:versionInfo '1' .\n", 1, "the scene is empty"),
        (":table a owl:NamedIndividual, skiros:Table .\n", 1, "the scene has no skiros:World individual"),
        (":order a owl:NamedIndividual, skiros:Order .\n", 1, "the scene has no skiros:World individual"),
        (
            ":w1 a owl:NamedIndividual, skiros:World .\n:w2 a owl:NamedIndividual, skiros:World .\n",
            6,
            "the scene has 2 skiros:World individuals (:w1, :w2)",
        ),
    ],
)
def test_an_empty_scene_or_one_without_its_single_world_is_an_error(tmp_path, body: str, line: int, words: str) -> None:
    path = tmp_path / "scene.ttl"
    path.write_text(HEADER + body)
    with pytest.raises(ParseError) as info:
        WorldModel.from_scene(path)
    assert words in str(info.value) and info.value.line == line and str(path) in str(info.value)


def test_an_rdf_triple_term_is_a_parse_error_at_its_line(tmp_path) -> None:
    """RDF 1.2 triple terms parse, but no world holds them: refused where they are, not a crash."""
    path, line = _broken(tmp_path, 'rdfs:label "pallet"', "rdfs:label <<( :pallet a kit:Pallet )>>")
    with pytest.raises(ParseError, match="triple terms") as info:
        WorldModel.from_scene(path)
    assert info.value.line == line and info.value.path == path


def test_persistent_world_survives_a_killed_process(tmp_path) -> None:
    store = tmp_path / "world.db"
    script = textwrap.dedent(
        f"""
        import os
        from skiros.world import WorldModel, Pose
        wm = WorldModel.open({str(store)!r}, scene={str(KITTING_LAB)!r})
        with wm.transaction() as tx:
            tx.reparent(":alternator_1", ":gripper")
        try:
            with wm.transaction() as tx:  # never committed: the process dies inside it
                tx.remove_element(":table")
                os._exit(9)
        finally:
            pass
        """
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert result.returncode == 9, result.stderr
    wm = WorldModel.open(str(store))
    assert wm.parent_of(":alternator_1") == wm.iri(":gripper")
    assert wm.exists(":table")
    assert len(wm) == 22
    assert wm.ns.compact(wm.type_of(":pallet")) == "kit:Pallet"
    reference = WorldModel.from_scene(str(KITTING_LAB))
    with reference.transaction() as tx:
        tx.reparent(":alternator_1", ":gripper")
    assert snapshot(wm) == snapshot(reference)
