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


def test_a_seeded_trial_repeats_in_a_fresh_process():
    """Planning is bounded by iterations and seeded, the trial runs in a one-thread process: the
    same seed gives the same outcome, labels and alignments twice (whatever the machine's load)."""
    from benchmarks.twin import TASKS, run_trial_isolated

    first = run_trial_isolated(TASKS["stack"], 3, baselines=False)
    second = run_trial_isolated(TASKS["stack"], 3, baselines=False)
    assert first.stage != "error", first.message
    assert (first.stage, first.success, first.checker) == (second.stage, second.success, second.checker)
    assert [a[:4] for a in first.align] == [a[:4] for a in second.align]
