"""The cell skills: each class names its description in ``cell.owl`` by IRI.

The framework grounds the parameters and checks the conditions of the description; a skill's
class only does the work.
"""

from skiros.skill import CompoundSkill, Skill, repeat_until, skill

from . import NS


class Inspect(Skill):
    """Look at a part in a container for ``duration`` seconds of the task's clock (a skill that
    runs over several ticks), then mark it inspected."""

    description = NS + "Inspect"

    def on_start(self):
        self.until = self.clock.now() + self.params["duration"]

    def tick(self):
        part = self.params["part"]  # inferred by the framework from the pre-conditions
        left = self.until - self.clock.now()
        if left > 0:
            return self.running(f"looking at {self.wm.ns.compact(part)}", progress=1 - left / self.params["duration"])
        with self.wm.transaction() as tx:
            tx.set_property(part, NS + "inspected", True)
        return self.success(f"inspected {self.wm.ns.compact(part)}")


class InspectAll(CompoundSkill):
    """Inspect the parts of a container until none is left to inspect."""

    description = NS + "InspectAll"

    def expand(self):
        inspect = skill(NS + "Inspect", remap={"container": "container"}, label="inspect the next part")
        # Inspect's pre-condition fails when no part is left: that failure ends the loop
        return repeat_until(inspect, until="failure", max_repeats=1000)
