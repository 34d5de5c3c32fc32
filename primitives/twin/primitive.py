"""The ``twin_placement`` primitive: seed 004's pipeline for a skill.

A skill asks it for a :class:`~primitives.twin.tabletop.TwinPipeline` over the robot's devices
(arm, gripper, wrist and base cameras, physics sandbox). The pipeline's motions block until
they end; a skill runs it from a blocking tick (a worker thread) while its manager's ticks
advance the simulated clock — :meth:`TwinPlacement.waiters` gives the two callables that wait on
that clock, so the robot moves exactly as far as its time passes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from primitives.motion.kinematics import model_from_path, ur10_model
from primitives.twin.arm_motion import TCP_OFFSET
from primitives.twin.reachability import ReachabilityMap
from primitives.twin.tabletop import PlacementGoal, TwinPipeline
from skiros.device.interfaces import Motion
from skiros.primitive.manager import Primitive, PrimitiveError

#: real seconds between two looks at a motion or the clock while the manager ticks
POLL = 0.002


class TwinPlacement(Primitive):
    """Builds the twin pipeline for the robot's devices (the reachability map cached per robot)."""

    name = "twin_placement"

    def pipeline(self, clock: Any, *, seed: int = 0, timeout: float = 60.0) -> TwinPipeline:
        """A pipeline whose waits follow ``clock`` (the skill manager's); a motion or a wait that
        the clock does not finish within ``timeout`` simulated seconds stops waiting."""
        arms = self.devices.of_kind("arm")
        if not arms or not self.devices.of_kind("physics_sandbox"):
            raise PrimitiveError("twin_placement needs an arm and a physics sandbox (the tabletop simulation has both)")
        arm = arms[0]
        path = str(getattr(arm, "model_path", ""))
        robot = ur10_model("tool0") if "ur10" in path.lower() else model_from_path(path)
        name = "ur10" if "ur10" in path.lower() else robot.urdf_path.stem
        run, wait = self.waiters(clock, timeout)
        reach = ReachabilityMap.cached(robot, name, tcp=TCP_OFFSET)
        return TwinPipeline(self.devices, robot, run, wait, robot_name=name, seed=seed, reachability=reach)

    @staticmethod
    def goal(
        moved: tuple[str, str], target: tuple[str, str], relation: str, upside_down: bool = False
    ) -> PlacementGoal:
        """The pipeline's goal: move ``moved`` (noun, colour) ``relation`` (in, on) ``target``."""
        if relation not in ("in", "on"):
            raise PrimitiveError(f"twin_placement: relation '{relation}' is not 'in' or 'on'")
        return PlacementGoal(moved, target, relation, upside_down)

    @staticmethod
    def waiters(clock: Any, timeout: float) -> tuple[Callable[[Motion], Motion], Callable[[float], None]]:
        """``run(motion)`` and ``wait(seconds)`` that poll while someone else advances ``clock``."""

        def run(motion: Motion) -> Motion:
            end = clock.now() + timeout
            while not motion.done and clock.now() < end:
                time.sleep(POLL)
            return motion

        def wait(seconds: float) -> None:
            end = clock.now() + seconds
            while clock.now() < end:
                time.sleep(POLL)

        return run, wait


__all__ = ["TwinPlacement"]
