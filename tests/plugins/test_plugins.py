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


class RaisingPlugin:
    @hookimpl
    def skiros_ontology_dirs(self):
        raise RuntimeError("the plugin's own bug")

    @hookimpl
    def skiros_skills(self):
        raise RuntimeError("the plugin's own bug")


class UnparsablePlugin:
    def __init__(self, owl: str) -> None:
        self.owl = owl

    @hookimpl
    def skiros_ontology_files(self):
        return [self.owl]


def test_drop_broken_leaves_out_a_plugin_whose_hook_raises_or_whose_ontology_does_not_parse(tmp_path) -> None:
    from skiros.plugins import drop_broken, ontology_files

    owl = tmp_path / "broken.owl"
    owl.write_text("@prefix : <http://example.org/b#> .\n:a :b \n")
    good, raising, unparsable = ExamplePlugin(), RaisingPlugin(), UnparsablePlugin(str(owl))
    pm = plugin_manager(entry_points=False)
    for name, plugin in (("good", good), ("raising", raising), ("unparsable", unparsable)):
        pm.register(plugin, name=name)
    told: list[tuple[str, str]] = []
    drop_broken(pm, lambda name, exc: told.append((name, f"{type(exc).__name__}: {exc}")))
    assert [name for name, _ in told] == ["raising", "unparsable"]
    assert "RuntimeError: the plugin's own bug" in told[0][1]
    assert told[1][1].startswith(f"ParseError: {owl}:3")  # the statement never ends
    assert [pm.get_name(p) for p in pm.get_plugins()] == ["good"]
    assert ontology_files(pm) == [] and ontology_dirs(pm) == ["/opt/example/ontologies"]


def test_a_skills_hook_that_raises_costs_only_its_plugin() -> None:
    from skills.common import ONTOLOGY
    from skiros.skill import SkillManager
    from tests.conftest import KITTING_LAB
    from tests.skill.conftest import COMMON_SKILLS

    lab = WorldModel.from_scene(str(KITTING_LAB), ontologies=[str(ONTOLOGY)])

    class Good:
        @hookimpl
        def skiros_skills(self):
            return COMMON_SKILLS

    pm = plugin_manager(entry_points=False)
    pm.register(Good(), name="good")
    pm.register(RaisingPlugin(), name="raising")
    manager = SkillManager(lab, "arm")
    told: list[str] = []
    loaded = manager.load_plugins(pm, on_error=lambda name, exc: told.append(name))
    assert told == ["raising"] and len(loaded) == len(COMMON_SKILLS)
    assert manager.left_out["raising"] == "its skiros_skills hook raised RuntimeError: the plugin's own bug"
