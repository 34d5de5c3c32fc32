"""The ``library_motion`` primitive: moves through the scene's trajectory library (seed 002 §IV-E).

A skill calls :meth:`LibraryMotion.prepare` once with the world model and its arm element: the
library of that scene (named poses, the pallet grids, a pose above every kit compartment) is
loaded from ``directory`` when stored under the same robot / poses / static-scene key, else
precomputed and saved — with the arm device's own model (its gripper included). Then
:meth:`LibraryMotion.plan` gives a move to a tool pose: residual to the nearest library
configuration, the stored trajectory (re-validated against the current scene), residual to the
target. :meth:`LibraryMotion.set_scene` keeps the checker on the current world model (perceived parts
included, minus the ones a skill is about to touch) and carries what the gripper holds.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from primitives.motion.lab_library import DEFAULT_DIR, lab_scene, open_library
from primitives.motion.library import TrajectoryLibrary
from primitives.motion.planner import SEEDED_ITERATIONS, PlanFailure
from primitives.motion.primitives import MotionPlan, MotionPrimitive
from primitives.motion.timing import slowed
from skiros.primitive.manager import PrimitiveError
from skiros.world.pose import Pose
from skiros.world.world_model import WorldModel

#: clearance (m) of library moves from every obstacle
CLEARANCE = 0.02


class LibraryMotion(MotionPrimitive):
    """Plan a move to a tool pose (arm base frame) through the precomputed trajectory library."""

    name = "library_motion"

    def __init__(self, devices: Any, robot: Any = None, *, arm: str | None = None) -> None:
        super().__init__(devices, robot, arm=arm)
        #: library moves keep this clearance from every obstacle (the simulated links touch
        #: what the planner's convex hulls only graze)
        self.padding = CLEARANCE
        self.library: TrajectoryLibrary | None = None
        self.stats: dict[str, float] = {}
        self._prepared_for: tuple[int, str, str] | None = None
        #: called with (start, target, plan) of every plan (a benchmark compares; skills never set it)
        self.observer: Callable[[np.ndarray, Pose, MotionPlan], None] | None = None
        self._scene_args: tuple[WorldModel, str, tuple[str, ...]] | None = None

    def prepare(
        self, wm: WorldModel, arm_element: str, *, directory: str | Path = DEFAULT_DIR, progress: Any = None
    ) -> dict[str, float]:
        """Load or precompute the library of ``wm``'s static scene for this arm (once per world
        model and arm; later calls return the first call's stats)."""
        key = (id(wm), wm.iri(arm_element), str(directory))
        if self.library is not None and self._prepared_for == key:
            return self.stats
        scene = lab_scene(wm, self.robot, arm_element, padding=self.padding)
        self._checker = scene.checker
        self.library, self.stats = open_library(scene, directory=directory, progress=progress)
        if self.seed is not None:  # a seeded run: residual moves and re-plans searched reproducibly
            self.library.iterations, self.library.seed = SEEDED_ITERATIONS, self.seed
        self._prepared_for = key
        return self.stats

    def set_scene(self, wm: WorldModel, base_element: str, *, ignore: Iterable[str] = ()) -> int:
        self._scene_args = (wm, base_element, tuple(ignore))
        n = super().set_scene(wm, base_element, ignore=ignore)
        if self.library is not None:
            self.library.checker = self.checker
        return n

    def plan(
        self, target: Pose, *, start: np.ndarray | None = None, timeout: float = 2.0, slowdown: float = 1.0
    ) -> MotionPlan:
        """A move that puts the tool at ``target`` (arm base frame), through the library;
        ``slowdown`` > 1 stretches its timing (carrying a heavy part)."""
        if self.library is None:
            raise PrimitiveError("library_motion: call prepare(wm, arm) before planning")
        q0 = self.current(start)
        plan = self.library.plan_to(q0, target, timeout=timeout)
        if not plan.ok and self.padding > 0 and self._scene_args is not None and not self.checker.is_valid(q0):
            # the arm starts within the clearance of something (just after a lift from a crowded
            # pallet): plan this move without the clearance, then restore it
            wm, base, ignore = self._scene_args
            padding, self.padding = self.padding, 0.0
            try:
                super().set_scene(wm, base, ignore=ignore)
                plan = self.library.plan_to(q0, target, timeout=timeout)
            finally:
                self.padding = padding
                super().set_scene(wm, base, ignore=ignore)
        times = {"planning": plan.planning_time}
        if not plan.ok or plan.trajectory is None:
            message = plan.message
            if not self.checker.is_valid(q0):
                message += f" (the start is {self.checker.explain(q0)})"
            result = MotionPlan(False, str(PlanFailure.UNREACHABLE), message, plan.path, None, times)
        else:
            trajectory = slowed(plan.trajectory, slowdown) if slowdown != 1.0 else plan.trajectory
            result = MotionPlan(True, str(PlanFailure.NONE), plan.message, plan.path, trajectory, times)
        if self.observer is not None:
            self.observer(q0, target, result)
        return result
