from __future__ import annotations

import sys

from skiros.plugins import hookimpl, ontology_dirs, plugin_manager, reasoners
from skiros.world import WorldModel
from skiros.world.reasoner import Reasoner


def test_the_plugin_libraries_register_through_entry_points() -> None:
    pm = plugin_manager()
    names = {pm.get_name(p) for p in pm.get_plugins()}
    assert {"skills", "primitives", "devices"} <= names
    assert {"skills.plugin", "primitives.plugin", "devices.plugin"} <= set(sys.modules)


class NearlyReasoner(Reasoner):
    name = "nearly"
    predicates = ("http://skiros.dev/ontology/skiros.owl#near",)

    def relations(self, wm: WorldModel, subject: str, obj: str) -> list[str]:
        return list(self.predicates)


class ExamplePlugin:
    @hookimpl
    def skiros_ontology_dirs(self):
        return ["/opt/example/ontologies"]

    @hookimpl
    def skiros_reasoners(self):
        return [NearlyReasoner()]


def test_plugins_contribute_ontology_folders_and_reasoners(lab: WorldModel) -> None:
    pm = plugin_manager(entry_points=False, plugins=[ExamplePlugin()])
    assert ontology_dirs(pm) == ["/opt/example/ontologies"]
    (reasoner,) = reasoners(pm)
    lab.add_reasoner(reasoner)
    assert lab.reasoner("nearly").infer(lab, [":table", ":pallet"])[0].predicate.endswith("#near")
    # a second manager in the same process starts empty: no global plugin state
    assert reasoners(plugin_manager(entry_points=False)) == []
