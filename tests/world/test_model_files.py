"""``skiros:meshUri`` values are found where the world's own files put them: next to the ontology
file of the template (or the scene) that names them, inside an installed package
(``package://``), then in the working folder and the folders given — from any working folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from skiros.world import WorldModel
from skiros.world.model_files import ModelFileError, defining_file, model_path, resolve_model_uri

WIDGET_OWL = """\
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix w: <http://example.org/tests/widget.owl#> .
<http://example.org/tests/widget.owl> a owl:Ontology ; owl:imports <http://skiros.dev/ontology/skiros.owl> .
w:widget_model a owl:NamedIndividual , skiros:Part ;
    skiros:meshUri "meshes/widget.obj" ; skiros:mass "0.2"^^xsd:double .
"""

SCENE = """\
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix : <http://example.org/tests/scenes/widgets#> .
<http://example.org/tests/scenes/widgets> a owl:Ontology ; owl:imports <http://example.org/tests/widget.owl> .
:world a owl:NamedIndividual , skiros:World .
:world skiros:contain :tray .
:tray a owl:NamedIndividual , skiros:Container .
:tray skiros:contain :lid .
:lid a owl:NamedIndividual , skiros:Part ; skiros:meshUri "scene_meshes/lid.obj" .
"""


@pytest.fixture
def widgets(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> WorldModel:
    """An ontology with a template naming a mesh beside it, a scene in another folder naming one
    beside itself, and a working folder that is neither."""
    (tmp_path / "plugin" / "meshes").mkdir(parents=True)
    (tmp_path / "plugin" / "widget.owl").write_text(WIDGET_OWL)
    (tmp_path / "plugin" / "meshes" / "widget.obj").write_text("v 0 0 0\n")
    (tmp_path / "scenes" / "scene_meshes").mkdir(parents=True)
    (tmp_path / "scenes" / "widgets.ttl").write_text(SCENE)
    (tmp_path / "scenes" / "scene_meshes" / "lid.obj").write_text("v 0 0 0\n")
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    from skiros.world import OntologyCatalog

    return WorldModel.from_scene(
        str(tmp_path / "scenes" / "widgets.ttl"), catalog=OntologyCatalog([tmp_path / "plugin"])
    )


def test_a_relative_mesh_is_found_next_to_the_file_that_names_it(widgets: WorldModel, tmp_path: Path) -> None:
    template = "http://example.org/tests/widget.owl#widget_model"
    with widgets.transaction() as tx:
        copy = tx.instantiate(template, parent=":tray")
    assert defining_file(widgets, copy) == tmp_path / "plugin" / "widget.owl"  # through skiros:fromTemplate
    assert model_path(widgets, copy, "meshes/widget.obj") == tmp_path / "plugin" / "meshes" / "widget.obj"
    assert model_path(widgets, template, "meshes/widget.obj") == tmp_path / "plugin" / "meshes" / "widget.obj"
    assert defining_file(widgets, ":lid") == tmp_path / "scenes" / "widgets.ttl"  # a scene's own element
    assert model_path(widgets, ":lid", "scene_meshes/lid.obj") == tmp_path / "scenes" / "scene_meshes" / "lid.obj"


def test_a_mesh_that_is_nowhere_names_itself_its_element_and_the_folders(widgets: WorldModel, tmp_path: Path) -> None:
    with pytest.raises(ModelFileError) as caught:
        model_path(widgets, ":lid", "scene_meshes/missing.obj", dirs=[tmp_path / "extra"])
    message = str(caught.value)
    assert message.startswith("skiros:meshUri of :lid: scene_meshes/missing.obj: not found (looked in ")
    for folder in (tmp_path / "scenes", tmp_path / "elsewhere", tmp_path / "extra"):
        assert str(folder) in message


def test_package_uris_name_a_file_in_an_installed_package(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    package = tmp_path / "site" / "widget_models"
    (package / "meshes").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "meshes" / "gear.obj").write_text("v 0 0 0\n")
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    assert resolve_model_uri("package://widget_models/meshes/gear.obj") == package / "meshes" / "gear.obj"
    with pytest.raises(ModelFileError, match="no installed Python package 'no_such_package'"):
        resolve_model_uri("package://no_such_package/gear.obj")
    with pytest.raises(ModelFileError, match=r"no file meshes/cog\.obj in the package widget_models"):
        resolve_model_uri("package://widget_models/meshes/cog.obj")


def test_absolute_and_file_uris_and_the_given_folders(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    mesh = tmp_path / "m.obj"
    mesh.write_text("v 0 0 0\n")
    monkeypatch.chdir(tmp_path)
    assert resolve_model_uri(str(mesh)) == mesh and resolve_model_uri(f"file://{mesh}") == mesh
    assert resolve_model_uri("m.obj") == tmp_path / "m.obj"  # the working folder
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "n.obj").write_text("v 0 0 0\n")
    assert resolve_model_uri("n.obj", dirs=[tmp_path / "models"]) == tmp_path / "models" / "n.obj"
    with pytest.raises(ModelFileError, match="no such file"):
        resolve_model_uri(str(tmp_path / "gone.obj"))
