"""A first skiros skill plugin: mark a part in a container as inspected."""

from pathlib import Path

from skiros.plugins import hookimpl
from skiros.skill import Skill


class Inspect(Skill):
    description = "http://example.org/skiros/tutorial.owl#Inspect"

    def tick(self):
        part = self.params["part"]  # inferred by the framework from the pre-condition
        with self.wm.transaction() as tx:
            tx.set_property(part, "skiros:description", "inspected")
        return self.success(f"inspected {self.wm.ns.compact(part)}")


@hookimpl
def skiros_ontology_files():
    return [Path(__file__).with_name("tutorial.owl")]


@hookimpl
def skiros_skills():
    return [Inspect]
