"""PlaceBySimulation: do what an instruction says by simulating candidates in a twin first.

The skill parses its ``instruction`` with the grammar of :mod:`skills.tabletop.instruction`,
asks the ``twin_placement`` primitive for the pipeline over the robot's devices and runs it:
perceive, build the twin, grasp, re-estimate the object in the hand, sample ``samples``
placements, simulate and check each in the twin, rank them (Gaussian process), execute the
best. It blocks (a worker thread) while its manager's ticks advance the simulated clock. A
failure names its stage (Table 4.4): perception, grasp, sampling, execution.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from skills.tabletop.instruction import Goal, InstructionError, ObjectRef, parse_instruction
from skiros.skill import Outcome, Skill

if TYPE_CHECKING:
    from primitives.twin.tabletop import PlacementGoal

#: the colour a noun's object has when the instruction names none
USUAL_COLOUR = {"banana": "yellow", "basket": "red", "box": "brown", "cube": "green", "cup": "blue"}


def placement_goal(goal: Goal) -> PlacementGoal:
    """The pipeline's goal of a parsed instruction (colours filled in from the nouns)."""
    from primitives.twin.tabletop import PlacementGoal

    def ref(r: ObjectRef) -> tuple[str, str]:
        return (r.noun, r.colour or USUAL_COLOUR[r.noun])

    return PlacementGoal(ref(goal.moved), ref(goal.target), goal.relation, goal.upside_down)


class PlaceBySimulation(Skill):
    description = "http://skiros.dev/ontology/skills/tabletop.owl#PlaceBySimulation"
    blocking = True

    def on_start(self) -> Outcome | None:
        try:
            self.goal = parse_instruction(str(self.params["instruction"]))
        except InstructionError as exc:
            return self.failure(str(exc))
        if self.ctx.primitives is None:
            return self.failure("PlaceBySimulation needs a robot: run it with the tabletop simulation")
        return None

    def tick(self) -> Outcome:
        pipeline = self.ctx.primitives.get("twin_placement").pipeline(self.clock)  # type: ignore[union-attr]
        trial = pipeline.prepare(placement_goal(self.goal))
        if not trial.failed:
            trial = pipeline.place(trial, n=int(self.params.get("samples", 9)))
        if trial.failed:
            return self.failure(f"{trial.failed}: {trial.message}")
        accepted = sum(r.label for r in trial.ranked)
        best = trial.ranked[0]
        return self.success(
            f"executed candidate {best.index} of {len(trial.ranked)} (checker: {accepted} accepted in the twin, "
            f"success probability {best.probability:.2f})"
        )
