"""A whole trial of seed 004's experiment in simulation (slow: about half a minute)."""

import pytest

pytestmark = pytest.mark.slow


def test_one_banana_trial_runs_every_stage():
    from benchmarks.twin import TASKS, run_trial
    from primitives.motion.kinematics import ur10_model
    from primitives.twin.arm_motion import TCP_OFFSET
    from primitives.twin.reachability import ReachabilityMap

    reach = ReachabilityMap.cached(ur10_model("tool0"), "ur10", tcp=TCP_OFFSET)
    result = run_trial(TASKS["banana"], 0, reach, baselines=False)
    assert result.stage in ("success", "alignment", "sampling", "checker", "execution")
    assert len(result.checker) == 9  # N = 9 candidates simulated and labelled
    assert result.align and all(noun in ("banana", "basket") for noun, *_ in result.align)
