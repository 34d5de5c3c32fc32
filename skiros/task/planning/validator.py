"""Checking a plan: its steps simulated over the problem's state, in time linear in the steps.

Each step's action must exist, take objects of its parameters' types and have its
precondition true in the state the steps before it left; its effects then apply (what it
makes false first, then what it makes true, as in PDDL), and after the last step the goal
must hold. Preconditions and the goal are evaluated on an indexed state
(:class:`~skiros.task.planning.state.Evaluator`): "the gripper holds no part" looks up the
gripper's facts instead of trying every part, so a step costs what its own condition
costs, not what the world's size costs. unified-planning's validator, which evaluates
quantifiers by expanding them over every object, stays the cross-check in the tests.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from skiros.task.planning.model import Model, conjuncts
from skiros.task.planning.state import Evaluator, State

#: a plan step: the action's name and its arguments' object names
Step = tuple[str, tuple[str, ...]]


@dataclass(frozen=True)
class Verdict:
    """Whether the plan is valid; if not, ``reason`` says why and ``step`` where (1-based;
    None when the plan runs but leaves the goal false)."""

    valid: bool
    reason: str = ""
    step: int | None = None


def validate(model: Model, steps: Sequence[Step], deadline: float | None = None) -> Verdict:
    """Simulate ``steps`` from ``model``'s initial state (see the module doc). ``deadline``
    (a ``time.perf_counter`` value) bounds the work: past it,
    :class:`~skiros.task.planning.state.DeadlineExceeded` is raised."""
    state = State(model.init)
    evaluator = Evaluator(model, state, deadline)
    for i, (name, args) in enumerate(steps, start=1):
        schema = model.schemas.get(name)
        text = f"{name}({', '.join(args)})"
        if schema is None:
            return Verdict(False, f"step {i} {text}: no action {name}", i)
        if len(args) != len(schema.parameters):
            return Verdict(False, f"step {i} {text}: {name} takes {len(schema.parameters)} arguments", i)
        for param, arg in zip(schema.parameters, args, strict=True):
            if arg not in model.objects:
                return Verdict(False, f"step {i} {text}: no object {arg}", i)
            if not model.is_a(arg, param.type):
                return Verdict(False, f"step {i} {text}: {arg} is not a {param.type} (parameter {param.name})", i)
        env = dict(zip(schema.parameters, args, strict=True))
        if not evaluator.holds(schema.precondition, env):
            failed = next((c for c in conjuncts(schema.precondition) if not evaluator.holds(c, env)), None)
            return Verdict(False, f"step {i} {text}: its precondition is false: {failed}", i)
        deletes = [e.atom.ground(env) for e in schema.effects if not e.value]
        adds = [e.atom.ground(env) for e in schema.effects if e.value]
        for fact in deletes:
            state.remove(fact)
        for fact in adds:
            state.add(fact)
    if not evaluator.holds(model.goal):
        failed = next((c for c in conjuncts(model.goal) if not evaluator.holds(c)), model.goal)
        return Verdict(False, f"the goal does not hold after the plan: {failed}")
    return Verdict(True)
