"""Who handles a failure: the selector that moves on, the ``repeat_until {until: failure}`` whose
loop ends, the ``no_fail``; through sequences, parallels, timeouts and compound skills; not a
selector's last child, a retry, a ``repeat_until {until: success}`` or the root."""

from __future__ import annotations

import py_trees
from py_trees.behaviours import Failure, Success
from py_trees.common import ParallelPolicy

from skiros.skill.decorators import RepeatUntil
from skiros.skill.failure_handling import Handler, HandlerKind, failure_handler


def leaf(name: str = "check") -> py_trees.behaviour.Behaviour:
    return Failure(name)


def test_a_selector_handles_every_child_but_its_last() -> None:
    first, last = leaf("first"), leaf("last")
    py_trees.composites.Selector("outcome", memory=True, children=[first, last])
    assert failure_handler(first) == Handler(HandlerKind.SELECTOR, "outcome")
    assert failure_handler(last) is None  # the selector fails with it: up to the root


def test_the_failure_of_a_last_child_goes_on_to_the_next_handler() -> None:
    check = leaf()
    inner = py_trees.composites.Selector("inner", memory=True, children=[Success("x"), check])
    py_trees.composites.Selector("outer", memory=True, children=[inner, Success("fallback")])
    assert failure_handler(check) == Handler(HandlerKind.SELECTOR, "outer")


def test_sequences_parallels_and_other_decorators_pass_a_failure_on() -> None:
    check = leaf()
    branch = py_trees.composites.Sequence("empty pallet", memory=True, children=[Success("detect"), check])
    both = py_trees.composites.Parallel("both", policy=ParallelPolicy.SuccessOnAll(), children=[branch])
    timed = py_trees.decorators.Timeout("timed", both, duration=5.0)
    py_trees.composites.Selector("outcome", memory=True, children=[timed, Success("other")])
    assert failure_handler(check) == Handler(HandlerKind.SELECTOR, "outcome")
    assert failure_handler(branch).describe() == "the selector 'outcome'"


def test_no_fail_and_repeat_until_failure_handle_it() -> None:
    check = leaf()
    py_trees.decorators.FailureIsSuccess("kit full?", py_trees.composites.Sequence("s", True, children=[check]))
    assert failure_handler(check) == Handler(HandlerKind.NO_FAIL, "kit full?")
    until_empty = leaf()
    RepeatUntil("cycles", until_empty, "failure", None)
    assert failure_handler(until_empty) == Handler(HandlerKind.REPEAT_UNTIL, "cycles")


def test_retries_and_repeat_until_success_run_a_real_failure_again() -> None:
    retried, repeated = leaf(), leaf()
    retry = py_trees.decorators.Retry("retry", retried, num_failures=2)
    repeat = RepeatUntil("again", repeated, "success", 3)
    py_trees.composites.Selector("outer", memory=True, children=[retry, repeat, Success("x")])
    assert failure_handler(retried) is None
    assert failure_handler(repeated) is None


def test_a_lone_root_handles_nothing() -> None:
    assert failure_handler(leaf()) is None
