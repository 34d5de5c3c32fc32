from __future__ import annotations

import math
import statistics

import numpy as np
import pytest

from primitives.motion import CollisionChecker, JointPlanner, PlanFailure, RobotModel
from primitives.motion.planner import SEEDED_ITERATIONS
from tests.primitives.motion.conftest import UR10_HOME, UR10_WALL


def test_path_around_a_wall_is_collision_free_on_dense_recheck(ur10: RobotModel, wall_problem, capsys) -> None:
    checker, a, b = wall_problem
    assert not checker.check_path(np.vstack([a, b])).ok  # the straight move hits the wall
    planner = JointPlanner(checker)
    fresh = CollisionChecker(ur10, [UR10_WALL])  # re-check with a checker the planner never saw
    times = []
    for _ in range(5):
        result = planner.plan(a, b, timeout=5.0)
        assert result.ok, result.message
        assert result.failure is PlanFailure.NONE and result.path.shape[1] == ur10.dof and len(result.path) >= 3
        assert np.allclose(result.path[0], a) and np.allclose(result.path[-1], b)
        check = fresh.check_path(result.path, max_step=math.radians(0.5))
        assert check.ok, check.message
        times.append(result.planning_time)
    with capsys.disabled():
        print(
            f"\n[motion] plan around a wall (UR10, RRTConnect + simplify + re-check): median {statistics.median(times) * 1000:.1f} ms"
        )


def test_free_straight_move_needs_no_search(ur10: RobotModel) -> None:
    result = JointPlanner(CollisionChecker(ur10)).plan(UR10_HOME, UR10_HOME + 0.2)
    assert result.ok and len(result.path) == 2 and result.message == "direct move"


def test_start_or_goal_in_collision_is_a_typed_failure(ur10: RobotModel, wall_problem) -> None:
    checker, a, _ = wall_problem
    inside = ur10.ik(ur10.fk(a).__class__((0.7, 0.0, 0.3), ur10.fk(a).orientation), a)  # tool in the wall
    assert inside.ok and not checker.is_valid(inside.q)
    planner = JointPlanner(checker)
    start = planner.plan(inside.q, a)
    goal = planner.plan(a, inside.q)
    assert not start.ok and start.failure is PlanFailure.START_INVALID and "obstacle:wall" in start.message
    assert not goal.ok and goal.failure is PlanFailure.GOAL_INVALID
    bad = planner.plan(a, np.zeros(3))
    assert not bad.ok and bad.failure is PlanFailure.INVALID_INPUT


def test_no_path_in_time_is_a_typed_failure(wall_problem) -> None:
    checker, a, b = wall_problem
    result = JointPlanner(checker).plan(a, b, timeout=1e-5)
    assert not result.ok and result.failure is PlanFailure.TIMEOUT and "no collision-free path" in result.message


def test_panda_plans_around_a_wall(panda: RobotModel) -> None:
    from primitives.motion import Obstacle
    from skiros.world.pose import Pose
    from tests.primitives.motion.conftest import PANDA_HOME

    wall = Obstacle("wall", (0.3, 0.02, 0.5), Pose((0.5, 0.0, 0.25)))
    checker = CollisionChecker(panda, [wall])
    a = panda.ik(Pose.from_xyz_rpy(0.5, 0.3, 0.2, roll=math.pi), PANDA_HOME)
    b = panda.ik(Pose.from_xyz_rpy(0.5, -0.3, 0.2, roll=math.pi), PANDA_HOME)
    assert a.ok and b.ok and checker.is_valid(a.q) and checker.is_valid(b.q)
    assert not checker.check_path(np.vstack([a.q, b.q])).ok
    result = JointPlanner(checker).plan(a.q, b.q, timeout=5.0)
    assert result.ok, result.message
    assert CollisionChecker(panda, [wall]).check_path(result.path, max_step=math.radians(0.5)).ok


@pytest.mark.slow
def test_many_random_moves_around_the_wall_never_collide(ur10: RobotModel) -> None:
    """50 random valid start/goal pairs: success rate and 0 collisions on a dense re-check."""
    checker = CollisionChecker(ur10, [UR10_WALL])
    fresh = CollisionChecker(ur10, [UR10_WALL])
    planner = JointPlanner(checker)
    rng = np.random.default_rng(11)
    solved = collisions = 0
    times = []
    for _ in range(50):
        ends = []
        while len(ends) < 2:
            q = ur10.random_configuration(rng)
            if checker.is_valid(q):
                ends.append(q)
        result = planner.plan(ends[0], ends[1], timeout=5.0)
        if result.ok:
            solved += 1
            times.append(result.planning_time)
            collisions += not fresh.check_path(result.path, max_step=math.radians(0.5)).ok
    assert collisions == 0 and solved >= 45


def test_a_planner_bounded_by_iterations_ignores_the_wall_clock(wall_problem) -> None:
    """A seeded run's planner: however little time is left (a loaded machine), it searches its
    iterations; too few iterations are a typed failure that says so."""

    checker, a, b = wall_problem
    result = JointPlanner(checker, iterations=SEEDED_ITERATIONS).plan(a, b, timeout=1e-5)
    assert result.ok, result.message

    class Ends(CollisionChecker):  # only the two ends are free: no path exists, the search runs to its bound
        def collision_free(self, q: np.ndarray) -> bool:
            return bool(np.allclose(q, a) or np.allclose(q, b))

        def is_valid(self, q: np.ndarray) -> bool:
            return self.collision_free(np.asarray(q, dtype=float))

    ends = Ends(checker.robot, [UR10_WALL])
    stuck = JointPlanner(ends, iterations=200).plan(a, b, timeout=60.0, attempts=1)
    assert not stuck.ok and stuck.failure is PlanFailure.TIMEOUT and "within 200 iterations" in stuck.message
    with pytest.raises(ValueError, match="at least 1"):
        JointPlanner(checker, iterations=0)


SEEDED_PLAN = """
import hashlib
import numpy as np
from primitives.motion import CollisionChecker, JointPlanner
from primitives.motion.kinematics import ur10_model
from primitives.motion.planner import SEEDED_ITERATIONS
from skiros.world.pose import Pose
from tests.primitives.motion.conftest import UR10_HOME, UR10_WALL

robot = ur10_model()
checker = CollisionChecker(robot, [UR10_WALL])
a = robot.ik(Pose.from_xyz_rpy(0.7, 0.4, 0.3, roll=np.pi), UR10_HOME).q
b = robot.ik(Pose.from_xyz_rpy(0.7, -0.4, 0.3, roll=np.pi), UR10_HOME).q
paths = [JointPlanner(checker, iterations=SEEDED_ITERATIONS, seed=11).plan(a, b).path for _ in range(2)]
print(hashlib.sha256(np.round(np.concatenate(paths), 9).tobytes()).hexdigest())
"""


def test_a_seeded_plan_does_not_depend_on_the_plans_made_before_it(wall_problem) -> None:
    """OMPL's seed generator is process-wide: a benchmark running seed after seed in one process
    (or a test running one pallet twice) gave each run the streams the runs before it left. A
    seeded planner starts its streams afresh, so its plan is the same after any other plans —
    and seed 0 (which OMPL itself would ignore) is a seed like the others."""
    checker, a, b = wall_problem
    for seed in (0, 7):
        first = JointPlanner(checker, iterations=SEEDED_ITERATIONS, seed=seed).plan(a, b)
        JointPlanner(checker).plan(a, b)  # unseeded sampling in between
        JointPlanner(checker, iterations=SEEDED_ITERATIONS, seed=seed + 1).plan(a, b)
        again = JointPlanner(checker, iterations=SEEDED_ITERATIONS, seed=seed).plan(a, b)
        assert first.ok and again.ok and len(first.path) > 2  # a search, not the direct move
        assert np.array_equal(first.path, again.path)


def test_seeded_plans_repeat_from_process_to_process() -> None:
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).parents[3]
    env = dict(os.environ, PYTHONPATH=str(root))
    runs = [
        subprocess.run(
            [sys.executable, "-c", SEEDED_PLAN], capture_output=True, text=True, env=env, timeout=300, cwd=root
        )
        for _ in range(2)
    ]
    for run in runs:
        assert run.returncode == 0, run.stderr
    first, second = (run.stdout.strip().splitlines()[-1] for run in runs)
    assert first == second and len(first) == 64
