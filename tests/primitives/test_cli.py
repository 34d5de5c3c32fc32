"""The commands of the primitives plugin: ``skiros train-part`` trains and stores a part model,
reuses it, refuses unknown parts; ``skiros precompute`` builds and reuses a scene's library."""

from __future__ import annotations

from pathlib import Path

import pytest

from primitives.cli import LIBRARY_DIR
from primitives.motion.lab_library import DEFAULT_DIR
from primitives.perception.surfel_map import SurfelMap


def test_train_part_writes_then_reuses_the_model(run, tmp_path) -> None:
    code, out, err = run("train-part", "kit:Compressor", "--out", tmp_path, "--views", "6")
    assert code == 0, err
    assert "training the surfel model of compressor" in out and "trained compressor" in out
    files = list(tmp_path.glob("compressor_*.npz"))
    assert len(files) == 1
    model = SurfelMap.load(files[0])
    assert model.meta["part"] == "compressor" and model.meta["training"]["views"] == 6
    assert all(len(level) > 0 for level in model.levels)
    mtime = files[0].stat().st_mtime_ns
    code, out, _ = run("train-part", "compressor_model", "--out", tmp_path, "--views", "6")
    assert code == 0 and "reused compressor" in out and "training" not in out
    assert files[0].stat().st_mtime_ns == mtime
    # other settings are another model
    code, out, _ = run("train-part", "compressor", "--out", tmp_path, "--views", "5")
    assert code == 0 and "trained compressor" in out and len(list(tmp_path.glob("compressor_*.npz"))) == 2


WIDGET_OWL = """\
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix w: <http://example.org/tests/widget.owl#> .
<http://example.org/tests/widget.owl> a owl:Ontology ; owl:imports <http://skiros.dev/ontology/skiros.owl> .
w:Widget a owl:Class ; rdfs:subClassOf skiros:Part .
w:widget_model a owl:NamedIndividual , w:Widget ; skiros:meshUri "meshes/widget.obj" ;
    skiros:sizeX "0.16"^^xsd:double ; skiros:sizeY "0.10"^^xsd:double ; skiros:sizeZ "0.10"^^xsd:double .
"""

SCENE = """\
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix : <http://example.org/tests/scenes/widget_cell#> .
<http://example.org/tests/scenes/widget_cell> a owl:Ontology ; owl:imports <http://example.org/tests/widget.owl> .
:world a owl:NamedIndividual , skiros:World .
"""


def test_train_part_finds_a_user_s_part_by_ontology_or_scene(run, tmp_path, monkeypatch) -> None:
    """A plugin author's part: its template in their own ontology, its mesh beside it (not in the
    working folder nor the shipped models)."""
    plugin = tmp_path / "my_parts"
    (plugin / "meshes").mkdir(parents=True)
    (plugin / "widget.owl").write_text(WIDGET_OWL)
    mesh = Path(__file__).parents[2] / "devices" / "sim" / "models" / "parts" / "compressor.obj"
    (plugin / "meshes" / "widget.obj").write_bytes(mesh.read_bytes())
    (plugin / "cell.ttl").write_text(SCENE)
    monkeypatch.chdir(tmp_path)
    code, _, err = run("train-part", "widget", "--out", tmp_path / "models")
    assert code == 2 and "unknown part 'widget'" in err  # the shipped ontologies do not know it
    code, out, err = run(
        "train-part", "widget", "--ontology", plugin / "widget.owl", "--out", tmp_path / "models", "--views", "3"
    )
    assert code == 0, err
    assert "trained widget" in out and len(list((tmp_path / "models").glob("widget_*.npz"))) == 1
    code, out, err = run(
        "train-part", "w:Widget", "--scene", plugin / "cell.ttl", "--out", tmp_path / "models", "--views", "3"
    )
    assert code == 0, err
    assert "reused widget" in out  # the same template, the same mesh: the stored model


def test_unknown_part_exits_2_naming_it_and_the_known_parts(run, tmp_path) -> None:
    code, _, err = run("train-part", "kit:Gearbox", "--out", tmp_path)
    assert code == 2
    assert "unknown part 'kit:Gearbox'" in err
    assert "alternator (Alternator)" in err and "alternator_b (AlternatorB)" in err and "compressor" in err
    assert not list(tmp_path.iterdir())


def test_precompute_stores_where_the_motion_primitive_looks() -> None:
    assert Path(LIBRARY_DIR) == Path(DEFAULT_DIR)


def test_precompute_of_a_missing_scene_is_bad_input(run, tmp_path) -> None:
    code, _, err = run("precompute", tmp_path / "nowhere.ttl", "--out", tmp_path / "lib")
    assert code == 2
    assert "nowhere.ttl" in err and "cannot read file" in err
    assert not (tmp_path / "lib").exists()


def test_precompute_of_an_unknown_robot_is_bad_input(run, tmp_path) -> None:
    code, _, err = run("precompute", "kitting_lab.ttl", "--robot", "nope", "--out", tmp_path / "lib")
    assert code == 2
    assert "unknown robot 'nope' (known: ur10, panda)" in err
    assert not (tmp_path / "lib").exists()


@pytest.mark.slow
def test_precompute_reuses_the_library_on_a_second_run(run, tmp_path) -> None:
    code, out, err = run("precompute", "kitting_lab.ttl", "--out", tmp_path)
    assert code == 0, err
    assert "precomputed" in out
    code, out, err = run("precompute", "kitting_lab.ttl", "--out", tmp_path)
    assert code == 0, err
    assert "reused" in out and "trajectories" in out
    assert len(list(tmp_path.glob("library-*.npz"))) == 1
