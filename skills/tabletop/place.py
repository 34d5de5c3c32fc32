"""PlaceBySimulation: do what an instruction says by simulating candidates in a twin first.

The skill parses its ``instruction`` with the grammar of :mod:`skills.tabletop.instruction`,
asks the ``twin_placement`` primitive for the pipeline over the robot's devices and runs it:
perceive, build the twin, grasp, re-estimate the object in the hand, sample ``samples``
placements, simulate and check each in the twin, rank them (Gaussian process), execute the
best. It blocks (a worker thread) while its manager's ticks advance the simulated clock. A
failure names its stage (Table 4.4): perception, grasp, sampling, execution.
"""

from __future__ import annotations

from skills.tabletop.instruction import Goal, InstructionError, ObjectRef, parse_instruction
from skiros.skill import Outcome, Skill

#: the colour a noun's object has when the instruction names none
USUAL_COLOUR = {"banana": "yellow", "basket": "red", "box": "brown", "cube": "green", "cup": "blue"}


def goal_objects(goal: Goal) -> tuple[tuple[str, str], tuple[str, str]]:
    """The (noun, colour) of the moved and the target object, colours filled in from the nouns."""

    def ref(r: ObjectRef) -> tuple[str, str]:
        return (r.noun, r.colour or USUAL_COLOUR[r.noun])

    return ref(goal.moved), ref(goal.target)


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
        primitive = self.ctx.primitives.get("twin_placement")  # type: ignore[union-attr]
        pipeline = primitive.pipeline(self.clock)
        moved, target = goal_objects(self.goal)
        trial = pipeline.prepare(primitive.goal(moved, target, self.goal.relation, self.goal.upside_down))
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
