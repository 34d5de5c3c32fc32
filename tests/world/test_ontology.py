from __future__ import annotations

import pytest

from skiros.world import Ontology, OntologyCatalog, ParseError
from skiros.world import namespaces as ns
from tests.conftest import REPO

KIT = "http://skiros.dev/ontology/kitting.owl#"


@pytest.fixture(scope="module")
def onto() -> Ontology:
    return Ontology.load([REPO / "ontology" / "kitting.owl"])


def test_class_hierarchy_is_closed_transitively(onto: Ontology) -> None:
    assert onto.is_subclass(KIT + "Alternator", ns.SKIROS + "Part")
    assert onto.is_subclass(KIT + "Alternator", ns.SPATIAL_THING)
    assert onto.is_subclass(ns.SKIROS + "RGBDCamera", ns.SKIROS + "Device")
    assert not onto.is_subclass(ns.SKIROS + "Part", KIT + "Alternator")
    assert KIT + "Compressor" in onto.subclasses(ns.SKIROS + "PhysicalObject")


def test_property_characteristics(onto: Ontology) -> None:
    alt = onto.property(ns.ALTERNATIVE_OF)
    assert alt is not None and alt.kind == "object" and alt.symmetric
    px = onto.property(ns.SKIROS + "positionX")
    assert px is not None and px.kind == "data" and px.functional and px.datatype == ns.XSD_DOUBLE
    assert onto.property(ns.SKIROS + "rightOf").inverse == ns.SKIROS + "leftOf"
    assert onto.tree_predicates == {ns.FRAME_PARENT_OF, ns.CONTAIN, ns.HAS_A}
    assert ns.CONTAIN in onto.subproperties(ns.FRAME_PARENT_OF)


def test_template_individuals_and_their_subtrees(onto: Ontology) -> None:
    model = KIT + "alternator_model"
    assert onto.is_individual(model)
    assert onto.individual_types[model] == (KIT + "Alternator",)
    children = {child for _, child in onto.template_children(model)}
    assert children == {KIT + "alternator_grasp_top", KIT + "alternator_grasp_side"}


def test_import_of_the_core_is_resolved_once(onto: Ontology) -> None:
    assert set(onto.sources) == {ns.SKIROS_ONTOLOGY, "http://skiros.dev/ontology/kitting.owl"}


def test_missing_import_names_the_line(tmp_path) -> None:
    bad = tmp_path / "domain.owl"
    bad.write_text(
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
        "<http://example.org/d> a owl:Ontology ;\n"
        "    owl:imports <http://example.org/nowhere.owl> .\n"
    )
    with pytest.raises(ParseError) as info:
        Ontology.load([bad])
    assert info.value.line == 3 and "nowhere.owl" in str(info.value)


def test_catalog_finds_ontologies_in_plugin_folders(tmp_path) -> None:
    (tmp_path / "extra.owl").write_text(
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
        "@prefix x: <http://example.org/extra.owl#> .\n"
        "<http://example.org/extra.owl> a owl:Ontology .\n"
        "x:Widget a owl:Class .\n"
    )
    catalog = OntologyCatalog([tmp_path])
    assert catalog.resolve("http://example.org/extra.owl") == tmp_path / "extra.owl"
    assert catalog.resolve("http://example.org/other.owl") is None


def test_suggestions_for_typos(onto: Ontology) -> None:
    assert "kit:Alternator" in onto.suggest(KIT + "Alternatr").replace(KIT, "kit:")
    assert onto.suggest(KIT + "Zzzzzz") == ""
