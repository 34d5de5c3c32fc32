"""The file interface: the state as YAML, loss-free (load → dump → load gives the same
statements), subtrees as prior knowledge, bad files refused with where and nothing told."""

from __future__ import annotations

import pytest

from skiros.world import Ontology, WorldModel
from skiros.world.errors import ParseError
from skiros.world.interfaces import CallLog, FileInterface, dump_yaml, load_yaml
from tests.world.conftest import NS


def statements(wm: WorldModel) -> list[tuple[str, str, str, object]]:
    return sorted((s, p, type(o).__name__, o) for s, p, o in wm._index.triples())


def test_the_state_round_trips_through_yaml_without_loss(site: WorldModel, aimm_ontology: Ontology, tmp_path) -> None:
    text = dump_yaml(site)
    copy = WorldModel(aimm_ontology, namespace=NS, create_root=False)
    load_yaml(copy, text)
    assert statements(copy) == statements(site)
    assert dump_yaml(copy) == text
    f = FileInterface(copy, caller="file_system", log=CallLog())
    f.dump(tmp_path / "state.yaml")
    again = WorldModel(aimm_ontology, namespace=NS, create_root=False)
    FileInterface(again).load(tmp_path / "state.yaml")
    assert statements(again) == statements(site)
    assert "skiros:occupied: true" in text and "aimm:markerId: 7" in text  # typed values, readable names


def test_a_subtree_goes_under_a_parent_as_prior_knowledge(site: WorldModel, aimm_ontology: Ontology) -> None:
    text = dump_yaml(site, ":box")
    copy = WorldModel(aimm_ontology, namespace=NS, create_root=False)
    load_yaml(copy, dump_yaml(site))
    with copy.transaction() as tx:
        tx.remove_element(":box", recursive=True)
    added = load_yaml(copy, text)
    assert copy.parent_of(":box") == copy.iri(":slot_0")
    assert set(added) == {copy.iri(e) for e in (":box", ":box_tag", ":box_grasp", ":box_grasp_approach")}
    assert statements(copy) == statements(site)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("format: other\n", "not a skiros state"),
        ("format: skiros-state/1\ntree: [1]\n", "'tree' must be a mapping"),
        ("format: skiros-state/1\ntree: {id: ':x', type: 'skiros:Shape'}\nparent: ':lander'\n: - :\n", "not YAML"),
        (
            "format: skiros-state/1\nparent: ':lander'\ntree: {id: ':g', type: 'skiros:Grasp', colour: red}\n",
            "unknown key 'colour'",
        ),
        ("format: skiros-state/1\nparent: ':lander'\ntree: {id: ':g', type: 'nope:Grasp'}\n", "nope"),
    ],
)
def test_bad_files_are_refused_saying_where_and_nothing_is_told(site: WorldModel, text: str, message: str) -> None:
    before = statements(site)
    with pytest.raises(ParseError, match=message):
        load_yaml(site, text, where="prior.yaml")
    assert statements(site) == before


def test_a_subtree_that_breaks_a_rule_is_rolled_back_whole(site: WorldModel) -> None:
    before = statements(site)
    text = "format: skiros-state/1\nparent: ':slot_1'\ntree:\n  id: ':crate'\n  type: aimm:PhysicalBody\n  children:\n  - {id: ':crate_grasp', type: skiros:Grasp}\n  - {id: ':bad', type: skiros:Grasp, children: [{id: ':bad2', type: skiros:Grasp}]}\n"
    from skiros.world import SanityCheckError

    with pytest.raises(SanityCheckError, match="parent rule of skiros:Grasp"):
        load_yaml(site, text)
    assert statements(site) == before
