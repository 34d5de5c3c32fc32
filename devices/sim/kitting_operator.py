"""The simulated kitting operator: what the person at the lab pallet does when the robot reports.

Seed 002's robot stops and waits whenever it finds a wrong part or an empty pallet; "the
operator removes the wrong part and says continue". :class:`SimKittingOperator` is that
person in the simulation, for unattended runs and benchmarks: on ``wrong_part`` it lifts the
loaded part nearest the reported position off the pallet; on ``kit_full`` it takes the kitted
parts out of the simulation (the kit leaves on its trolley); then it says ``continue``. It never
writes the world model: the robot's report skill drops what the operator took away. It acts on ground truth, as a person looking at the
pallet would; skills never see it, only its answers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from devices.operators import ScriptedOperator
from devices.sim.pallet_load import TruthPart, nearest_part, part_inside, remove_part
from devices.sim.world import SimWorld
from skiros.device.interfaces import OperatorReport

KIT = "http://skiros.dev/ontology/kitting.owl#"
COMPARTMENT = KIT + "KitCompartment"


class SimKittingOperator(ScriptedOperator):
    """Removes reported wrong parts and full kits in the simulation, then answers from
    ``answers`` (default: always ``continue``). ``removed`` lists what it took away, with why."""

    def __init__(
        self,
        world: SimWorld,
        parts: Sequence[TruthPart],
        *,
        name: str = "operator",
        answers: Sequence[str] = (),
        on_report: Callable[[OperatorReport], None] | None = None,
    ) -> None:
        super().__init__(name, answers, on_report=self.act)
        self.world = world
        self.parts = list(parts)
        self.removed: list[tuple[str, TruthPart]] = []
        self._extra = on_report

    def act(self, report: OperatorReport) -> None:
        """What the person does about ``report``: take a wrong part off the pallet, empty a full kit."""
        if report.kind == "wrong_part" and report.position is not None:
            part = nearest_part(self.world, self.parts, report.position)
            if part is not None:
                remove_part(self.world, part)
                self.removed.append(("wrong_part", part))
        elif report.kind == "kit_full":
            self.empty_kit()
        if self._extra is not None:
            self._extra(report)

    def empty_kit(self) -> int:
        """Take every kitted part away: loaded parts inside a compartment leave the simulation.
        Returns how many. (The world model learns it from the robot's report: the simulation never
        writes it — ``ks:ReportToOperator`` drops the kitted parts when the operator says continue.)"""
        compartments = sorted(self.world.wm.instances_of(COMPARTMENT))
        taken = 0
        for part in self.parts:
            if not part.removed and any(part_inside(self.world, part, c) for c in compartments):
                remove_part(self.world, part)
                self.removed.append(("kit_full", part))
                taken += 1
        return taken


__all__ = ["SimKittingOperator"]
