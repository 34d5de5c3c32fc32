"""Joint-space motion planning: OMPL RRTConnect with the coal checker, simplified, with a timeout.

Failures are typed (:class:`PlanFailure`) and returned, never raised: a start or goal in
collision, joint values outside the limits, or no path within the time budget.

A search bounded by wall-clock time depends on how fast the machine is at that moment: a plan
found in 1.9 s on an idle machine runs out of time on a loaded one, the run takes another
branch, and two runs with the same seed differ. A planner made with ``iterations`` bounds its
search by that many iterations instead, so that a seeded run repeats on any machine at any
load; the motion primitives do so when the run has a seed
(:attr:`skiros.primitive.manager.Primitive.seed`). A wall-clock bound stays on such a search
only as a safety net (:data:`SAFETY_NET_S`, far above what its iterations take).

OMPL's random numbers come from one process-wide seed generator that every new random stream
(a sampler, a path simplifier) draws its seed from. A planner made with ``seed`` re-seeds that
generator when it is made and before every plan, so its streams start afresh: the plan is a
function of the seed, the start, the goal and the scene only — not of how many plans (or runs,
in a benchmark that runs many seeds in one process) came before it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from primitives.motion.collision import DENSE_STEP, CollisionChecker

ou.setLogLevel(ou.LOG_WARN)

#: the search bound of a seeded run's plans: about the 2 s default timeout's worth of RRTConnect
#: iterations on this machine (noisy), far more than a plan in the lab scenes needs
SEEDED_ITERATIONS = 20_000
#: seconds of wall time after which a search bounded by iterations stops anyway: a safety net for
#: a machine that hangs, about 60× what its iterations take on an idle machine (it never decides
#: an outcome at any ordinary load)
SAFETY_NET_S = 120.0


def seed_ompl(seed: int) -> None:
    """Re-seed OMPL's seed generator: the random streams made from now on repeat for one seed.

    OMPL takes seeds from 1 up (0 would be ignored): ``seed`` ≥ 0 is mapped one-to-one onto them.
    Re-seeding after sampling started is what makes plans independent of earlier ones; OMPL
    logs an error that it is "not deterministic" then (true only of streams made before), so
    its log is silenced for the call.
    """
    if seed < 0:
        raise ValueError(f"an OMPL seed is a whole number from 0, got {seed}")
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed) % 0xFFFF_FFFE + 1)
    finally:
        ou.setLogLevel(level)


class PlanFailure(StrEnum):
    """Why a plan failed (``NONE`` when it did not)."""

    NONE = "none"
    INVALID_INPUT = "invalid_input"
    START_INVALID = "start_in_collision"
    GOAL_INVALID = "goal_in_collision"
    UNREACHABLE = "unreachable"  # no IK solution for a Cartesian goal
    TIMEOUT = "no_path_in_time"
    PATH_INVALID = "path_in_collision"  # the dense re-check failed


@dataclass(frozen=True)
class PlanResult:
    """A planned joint path (K, dof), the planning time and a typed reason when not ``ok``."""

    ok: bool
    path: np.ndarray
    planning_time: float
    message: str = ""
    failure: PlanFailure = PlanFailure.NONE
    info: dict[str, float] = field(default_factory=dict)


class JointPlanner:
    """RRTConnect in the arm's joint space, checked by a :class:`~primitives.motion.collision.CollisionChecker`.

    ``resolution`` is OMPL's motion-check step as a fraction of the space's extent; the
    result is always re-checked densely (≤ 1° per joint) before it is returned.
    """

    def __init__(
        self,
        checker: CollisionChecker,
        *,
        range_: float | None = None,
        resolution: float | None = None,
        iterations: int | None = None,
        seed: int | None = None,
        wall_limit: float | None = None,
    ) -> None:
        """``iterations``: bound each search by this many planner iterations instead of the
        ``timeout`` of :meth:`plan`; ``seed``: OMPL's random streams start afresh from it when
        the planner is made and at every plan (a reproducible search; see the module doc).
        ``wall_limit`` (s, with ``iterations`` only): the far-off safety net that also ends a
        search (default :data:`SAFETY_NET_S`) — set it well above what the iterations take on a
        loaded machine, or runs stop repeating."""
        if iterations is not None and iterations < 1:
            raise ValueError(f"the iteration bound must be at least 1, got {iterations}")
        self.iterations, self.seed = iterations, seed
        self.wall_limit = SAFETY_NET_S if wall_limit is None else wall_limit
        if seed is not None:  # before the OMPL objects below make their random streams
            seed_ompl(seed)
        self.checker = checker
        robot = checker.robot
        self.dof = robot.dof
        self.space = ob.RealVectorStateSpace(self.dof)
        bounds = ob.RealVectorBounds(self.dof)
        for i, (lo, hi) in enumerate(zip(robot.lower, robot.upper, strict=True)):
            bounds.setLow(i, float(lo))
            bounds.setHigh(i, float(hi))
        self.space.setBounds(bounds)
        self.setup = og.SimpleSetup(self.space)
        self.setup.setStateValidityChecker(self._valid)
        si = self.setup.getSpaceInformation()
        extent = float(np.linalg.norm(robot.upper - robot.lower))
        # OMPL's step is a fraction of the extent: half a dense re-check step, so that the re-check
        # (at other points of the same segments) rarely finds what OMPL's check stepped over
        si.setStateValidityCheckingResolution(resolution or min(0.01, 0.5 * DENSE_STEP / extent))
        self.planner = og.RRTConnect(si)
        if range_ is not None:
            self.planner.setRange(range_)
        self.setup.setPlanner(self.planner)

    def _valid(self, state: ob.State) -> bool:
        return self.checker.collision_free(np.fromiter((state[i] for i in range(self.dof)), float, self.dof))

    def _state(self, q: np.ndarray) -> ob.State:
        s = self.space.allocState()
        for i, v in enumerate(q):
            s[i] = float(v)
        return s

    def plan(
        self, start: np.ndarray, goal: np.ndarray, *, timeout: float = 2.0, simplify: bool = True, attempts: int = 3
    ) -> PlanResult:
        """A collision-free path from ``start`` to ``goal`` (both joint vectors), within ``timeout`` s
        (or, for a planner made with ``iterations``, within that many iterations per search)."""
        t0 = time.perf_counter()
        start = np.asarray(start, dtype=float).reshape(-1)
        goal = np.asarray(goal, dtype=float).reshape(-1)
        empty = np.zeros((0, self.dof))
        if (
            start.shape != (self.dof,)
            or goal.shape != (self.dof,)
            or not (np.all(np.isfinite(start)) and np.all(np.isfinite(goal)))
        ):
            return PlanResult(
                False, empty, 0.0, f"start and goal need {self.dof} finite joint values", PlanFailure.INVALID_INPUT
            )
        if not self.checker.is_valid(start):
            msg = f"start configuration is invalid: {self.checker.explain(start)}"
            return PlanResult(False, empty, time.perf_counter() - t0, msg, PlanFailure.START_INVALID)
        if not self.checker.is_valid(goal):
            msg = f"goal configuration is invalid: {self.checker.explain(goal)}"
            return PlanResult(False, empty, time.perf_counter() - t0, msg, PlanFailure.GOAL_INVALID)
        if self.seed is not None:
            seed_ompl(self.seed)
        direct = self.checker.check_path(np.vstack([start, goal]))
        if direct.ok:  # the straight joint move is free: no sampling needed
            path = np.vstack([start, goal])
            return PlanResult(True, path, time.perf_counter() - t0, "direct move", info={"waypoints": 2.0})
        result = PlanResult(
            False,
            empty,
            time.perf_counter() - t0,
            f"no collision-free path within {timeout:.2g} s (the budget ran out before the search)",
            PlanFailure.TIMEOUT,
        )
        for _ in range(max(1, attempts)):  # a re-check failure is rare; a fresh search fixes it
            remaining = timeout - (time.perf_counter() - t0)
            if remaining <= 0 and self.iterations is None:
                break
            result = self._search(start, goal, remaining, simplify, t0)
            if result.failure is not PlanFailure.PATH_INVALID:
                break
        return result

    def _search(self, start: np.ndarray, goal: np.ndarray, timeout: float, simplify: bool, t0: float) -> PlanResult:
        empty = np.zeros((0, self.dof))
        self.setup.clear()
        self.setup.setStartAndGoalStates(self._state(start), self._state(goal))
        counted = [0]
        if self.iterations is None:
            status = self.setup.solve(float(timeout))
            budget = f"{timeout:.2f} s"
        else:
            bound, net_s = self.iterations, self.wall_limit
            net = time.perf_counter() + net_s

            def enough() -> bool:  # asked once per iteration of the search
                counted[0] += 1
                return counted[0] > bound or time.perf_counter() > net

            status = self.setup.solve(ob.PlannerTerminationCondition(enough))
            budget = (
                f"{bound} iterations"
                if counted[0] > bound
                else f"the {net_s:.0f} s safety net ({counted[0]} of {bound} iterations)"
            )
        solved = status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION
        if not solved:
            msg = f"no collision-free path within {budget} ({status.asString()})"
            return PlanResult(False, empty, time.perf_counter() - t0, msg, PlanFailure.TIMEOUT)
        search_time = time.perf_counter() - t0
        p = self.setup.getSolutionPath()
        if simplify:
            # shortcuts between vertices; OMPL's full simplify() costs 2–10× the search here
            self.setup.getPathSimplifier().reduceVertices(p)
        path = np.array([[p.getState(k)[i] for i in range(self.dof)] for k in range(p.getStateCount())])
        path[0], path[-1] = start, goal
        check = self.checker.check_path(path)
        elapsed = time.perf_counter() - t0
        info = {
            "search_time": search_time,
            "waypoints": float(len(path)),
            "dense_samples": float(check.checked),
            "iterations": float(counted[0]),
        }
        if not check.ok:
            msg = f"planned path fails the dense re-check: {check.message}"
            return PlanResult(False, path, elapsed, msg, PlanFailure.PATH_INVALID, info)
        return PlanResult(True, path, elapsed, "planned", info=info)
