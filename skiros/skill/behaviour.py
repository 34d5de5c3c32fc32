"""py_trees behaviours that run skills under the framework's contract.

:class:`LeafSkillBehaviour` and :class:`CompoundSkillBehaviour` ground parameters and
check pre-conditions when they start, hold-conditions on every tick (before the work),
and post-conditions after success; every outcome is a typed
:class:`~skiros.skill.result.SkillResult` handed to a recorder. The generic decorators of a
task tree (timeouts on the manager's clock, repeats) are in :mod:`skiros.skill.decorators`.

Every finished run of a skill gets a sequence number, so "why did this subtree fail" is
answered by the latest failure in it (:func:`latest_failure`), not by tree order: a
skill preempted because its parallel sibling failed is a consequence, the sibling is
the cause.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Iterator
from typing import Any, Protocol

import py_trees
from py_trees.common import Status as PtStatus

from skiros.skill.conditions import Condition, first_failure
from skiros.skill.description import ParameterUsage, SkillDescription
from skiros.skill.grounding import Grounding, ground
from skiros.skill.reservations import Reservation, release
from skiros.skill.result import FailureKind, Outcome, SkillResult, Status
from skiros.skill.scope import Scope
from skiros.skill.skill import CompoundSkill, Skill, SkillContext
from skiros.world.errors import WorldModelError

_RUNNING, _SUCCESS, _FAILURE, _INVALID = PtStatus.RUNNING, PtStatus.SUCCESS, PtStatus.FAILURE, PtStatus.INVALID
_INFERRED = ParameterUsage.INFERRED
_REQUIRED = ParameterUsage.REQUIRED
_UNSET = object()

#: order of skill starts and ends across all trees (only compared, never reset)
_sequence = itertools.count(1)


def next_seq() -> int:
    """A number larger than every start or end stamped so far."""
    return next(_sequence)


class Recorder(Protocol):
    """Receives skill starts and results (the task layer writes them to the trace)."""

    def skill_started(self, node: SkillRunner, params: dict[str, Any]) -> None: ...

    def skill_finished(self, node: SkillRunner, result: SkillResult) -> None: ...


class NullRecorder:
    """A recorder that records nothing."""

    def skill_started(self, node: SkillRunner, params: dict[str, Any]) -> None:
        pass

    def skill_finished(self, node: SkillRunner, result: SkillResult) -> None:
        pass


class SkillRunner:
    """The parameter and condition handling shared by leaf and compound behaviours.

    Public attributes for monitors: ``skill_name``, ``description``, ``params`` (the
    grounded values of the current or last run), ``progress`` and ``last_result``.
    """

    description: SkillDescription
    ctx: SkillContext
    given: dict[str, Any]
    remap: dict[str, str]
    scope: Scope
    recorder: Recorder
    result: SkillResult | None
    params: dict[str, Any]
    progress: float | None
    # from the py_trees behaviour class that each skill behaviour also derives from
    name: str
    parent: py_trees.behaviour.Behaviour | None

    def _setup(
        self,
        description: SkillDescription,
        ctx: SkillContext,
        given: dict[str, Any],
        remap: dict[str, str],
        scope: Scope,
        recorder: Recorder,
    ) -> None:
        self.description, self.ctx, self.given, self.remap = description, ctx, given, remap
        self.scope, self.recorder = scope, recorder
        self.result, self.params, self.progress = None, {}, None
        self.last_result: SkillResult | None = None
        #: sequence numbers of the current run's start and of the last end (0: never)
        self.started_seq = 0
        self.finished_seq = 0
        #: for a compound skill that failed because of a child: the child's (deepest) result
        self.cause: SkillResult | None = None
        self._skill_name = ctx.wm.ns.compact(description.iri)
        self._started_with: dict[str, Any] = {}
        self._active = False  # started, and neither finished nor stopped yet
        self._stop_reason: tuple[FailureKind, str] | None = None
        self._has_pre = bool(description.preconditions)
        self._has_hold = bool(description.holdconditions)
        self._has_post = bool(description.postconditions)
        self._simple = not description.parameters and not remap and not given
        self._inferred = any(p.usage is _INFERRED for p in description.parameters.values())
        #: what a run reserves for the manager's robot (None: nothing), and the elements the current run took
        self._reservation = Reservation.of(description, ctx.robot)
        self._reserved: tuple[str, ...] = ()
        #: per parameter: name, spec, is an element, usage, given value (or _UNSET), scope key
        self._plan = tuple(
            (name, spec, spec.is_element, spec.usage, given.get(name, _UNSET), remap.get(name))
            for name, spec in description.parameters.items()
        )

    @property
    def skill_name(self) -> str:
        """The skill's class as a prefixed name (``common:WmPick``)."""
        return self._skill_name

    def _inputs(self) -> tuple[dict[str, Any], tuple[str, tuple[str, ...]] | None]:
        """The values this run starts with: given, read through the remaps, or defaults; and
        the reason they cannot be used (a required one missing, an element gone or of the
        wrong type), if any."""
        wm = self.ctx.wm
        values: dict[str, Any] = {}
        for name, spec, element, usage, given, key in self._plan:
            if given is not _UNSET:  # checked (and expanded) when the tree was built
                if element and not wm.exists(given):
                    return values, (f"parameter '{name}': no element {wm.ns.compact(given)} in the world", (given,))
                values[name] = given
                continue
            value = None if key is None else self.scope.get(key, id(self) if usage is _INFERRED else None)
            if value is None and usage is not _INFERRED:
                value = spec.default
            if value is None:
                if usage is _REQUIRED:
                    where = f" (scope key '{key}' has no value)" if key is not None else ""
                    return values, (f"required parameter '{name}' has no value{where}", ())
                continue
            if element:
                bad = self._check_element(name, spec.type, value)
                if isinstance(bad, tuple):
                    return values, bad
                value = bad
            values[name] = value
        return values, None

    def _check_element(self, name: str, cls: str, value: Any) -> str | tuple[str, tuple[str, ...]]:
        """The IRI of an element value read at run time, or why it is not one of ``cls``."""
        wm = self.ctx.wm
        if not isinstance(value, str):
            return f"parameter '{name}' must be an element id, got {value!r}", ()
        try:
            iri = wm.iri(value)
        except KeyError as exc:
            return f"parameter '{name}': {exc.args[0]}", ()
        if not wm.exists(iri):
            return f"parameter '{name}': no element {wm.ns.compact(iri)} in the world", (iri,)
        if not wm.is_a(iri, cls):
            return (
                f"parameter '{name}' must be a {wm.ns.compact(cls)}, "
                f"but {wm.ns.compact(iri)} is a {wm.ns.compact(wm.type_of(iri))}",
                (iri,),
            )
        return iri

    def _start(self) -> bool:
        """Ground and check pre-conditions; False (with ``self.result`` set) on failure."""
        self.result, self.cause, self._stop_reason = None, None, None
        self.started_seq = next(_sequence)
        if self._reservation is not None:
            return self._start_reserving(self._reservation)
        if self._simple and not self._has_pre:  # nothing to read, ground or check
            self._started_with, self.params = {}, {}
        else:
            inputs, bad = self._inputs()
            if bad is not None:
                self._finish(FailureKind.PRECONDITION, bad[0], None, bad[1], inputs)
                return False
            self._started_with = dict(inputs)
            if not self._inferred and not self._has_pre:  # nothing to search or check
                self.params = inputs
                self._active = True
                self.recorder.skill_started(self, dict(self.params))
                return True
            with self.ctx.wm.reading():  # a worker's transaction must not be seen half-done
                grounding = ground(self.description, self.ctx.wm, inputs)
            if grounding.params is None:
                self._not_grounded(grounding, inputs)
                return False
            self.params = grounding.params
        self._active = True
        self.recorder.skill_started(self, dict(self.params))
        return True

    def _not_grounded(self, grounding: Grounding, inputs: dict[str, Any]) -> None:
        check = grounding.failure
        self._finish(
            FailureKind.PRECONDITION,
            grounding.message,
            check.condition if check else None,
            check.elements if check else (),
            inputs,
        )

    def _start_reserving(self, reservation: Reservation) -> bool:
        """``_start`` for a skill that reserves elements: ground and reserve in one transaction
        (on a served world, one tell that the server refuses if another robot reserved first)."""
        inputs, bad = self._inputs()
        if bad is not None:
            self._finish(FailureKind.PRECONDITION, bad[0], None, bad[1], inputs)
            return False
        self._started_with = dict(inputs)
        wm = self.ctx.wm
        try:
            with wm.transaction() as tx:
                grounding = ground(self.description, wm, inputs, extra=reservation.conditions)
                if grounding.params is not None:
                    self.params = grounding.params
                    self._reserved = reservation.take(wm, tx, grounding.params)
                    self._active = True
                    # recorded before the commit: the reservation is the skill's own change
                    self.recorder.skill_started(self, dict(self.params))
        except WorldModelError as exc:  # refused: another robot reserved first (a conflict), or the world is gone
            self._reserved = ()  # nothing was applied
            what = ", ".join(reservation.parameters)
            self._finish(
                FailureKind.PRECONDITION, f"could not reserve {what} for {wm.ns.compact(reservation.robot)}: {exc}"
            )
            return False
        if grounding.params is None:
            self._not_grounded(grounding, inputs)
            return False
        return True

    def _release(self) -> None:
        """End the reservations the current run took (it ended, whichever way)."""
        reserved, self._reserved = self._reserved, ()
        if self._reservation is not None:
            release(self.ctx.wm, self._reservation.robot, reserved)

    def _hold_violated(self) -> bool:
        if not self.description.holdconditions:
            return False
        with self.ctx.wm.reading():
            check = first_failure(self.description.holdconditions, self.ctx.wm, self.params)
        if check is None:
            return False
        self._finish(FailureKind.HOLD, f"hold-condition failed: {check.message}", check.condition, check.elements)
        return True

    def _succeed(self, message: str = "") -> bool:
        """Check post-conditions; write parameters back through the remaps. False on failure."""
        if self._has_post:
            with self.ctx.wm.reading():
                check = first_failure(self.description.postconditions, self.ctx.wm, self.params)
            if check is not None:
                self._finish(
                    FailureKind.POSTCONDITION,
                    f"post-condition failed: {check.message}",
                    check.condition,
                    check.elements,
                )
                return False
        if self._reserved:
            self._release()
        self._complete(message)
        return True

    def _complete(self, message: str) -> None:
        """The run succeeded: write its parameters back through the remaps and report the result."""
        for name, key in self.remap.items():
            if name not in self.params:
                continue
            value = self.params[name]
            if name in self._started_with and self._started_with[name] == value:
                continue  # read from the scope and unchanged: leave its provenance alone
            spec = self.description.parameters.get(name)
            inferred = spec is not None and spec.usage is _INFERRED and name not in self._started_with
            self.scope.set(key, value, inferred_by=id(self) if inferred else None)
        self._active = False
        self.finished_seq = next(_sequence)
        self.result = self.last_result = SkillResult(
            self._skill_name, Status.SUCCESS, None, message, params=dict(self.params), progress=1.0
        )
        self.progress = 1.0
        self.recorder.skill_finished(self, self.result)

    def _finish(
        self,
        kind: FailureKind,
        message: str,
        condition: Condition | None = None,
        elements: tuple[str, ...] = (),
        params: dict[str, Any] | None = None,
    ) -> None:
        if self._reserved:
            self._release()
        self._active = False
        self.finished_seq = next(_sequence)
        self.result = self.last_result = SkillResult(
            self._skill_name,
            Status.FAILURE,
            kind,
            message,
            condition,
            tuple(elements),
            dict(params if params is not None else self.params),
            self.progress,
        )
        self.recorder.skill_finished(self, self.result)

    def _stopped(self) -> None:
        """Stopped from outside while running: a PREEMPTED (or TIMEOUT) result."""
        if self._active:
            kind, message = self._stop_reason or (FailureKind.PREEMPTED, "preempted")
            self._finish(kind, message)
        self._stop_reason = None


def mark_stop(root: py_trees.behaviour.Behaviour, kind: FailureKind, message: str) -> None:
    """Say why the running skills below ``root`` are about to be stopped (a timeout, not a preempt)."""
    for node in root.iterate():
        if isinstance(node, SkillRunner) and node._active:
            node._stop_reason = (kind, message)


def latest_failure(
    root: py_trees.behaviour.Behaviour, since: int = 0, *, prefer_preempted: bool = False
) -> SkillResult | None:
    """The failure that explains why ``root`` failed: the latest failed skill run below it
    (``root`` included) that ended after ``since``.

    PREEMPTED results are consequences (a parallel stopped the siblings of a failed
    child, a selector switched branches) and count only when nothing else failed, or
    first with ``prefer_preempted`` (the whole tree was preempted). A compound skill that
    failed because of a child is explained by that child's result.
    """
    best: SkillRunner | None = None
    preempted: SkillRunner | None = None
    for node in root.iterate():
        if not isinstance(node, SkillRunner):
            continue
        result = node.last_result
        if result is None or result.status is not Status.FAILURE or node.finished_seq <= since:
            continue
        if result.kind is FailureKind.PREEMPTED:
            if preempted is None or node.finished_seq > preempted.finished_seq:
                preempted = node
        elif best is None or node.finished_seq > best.finished_seq:
            best = node
    chosen = (preempted or best) if prefer_preempted else (best or preempted)
    if chosen is None:
        return None
    return chosen.cause or chosen.last_result


class _Job:
    """One ``tick`` of a blocking skill, running in a worker thread."""

    __slots__ = ("outcome", "thread")

    def __init__(self, instance: Skill, name: str) -> None:
        self.outcome: Outcome | BaseException | None = None
        self.thread = threading.Thread(target=self._work, args=(instance,), name=name, daemon=True)

    def _work(self, instance: Skill) -> None:
        try:
            self.outcome = instance.tick()
        except BaseException as exc:  # handed back to the ticking thread
            self.outcome = exc


class LeanBehaviour(py_trees.behaviour.Behaviour):
    """A py_trees behaviour whose ``tick`` and ``stop`` are py_trees' own, minus their debug
    logging and status validation: the hot path of every tree (each skill is one)."""

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.status is not _RUNNING:
            self.initialise()
        new_status = self.update()
        if new_status is not _RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def stop(self, new_status: PtStatus) -> None:
        self.terminate(new_status)
        self.status = new_status


class LeafSkillBehaviour(SkillRunner, LeanBehaviour):
    """Runs one leaf :class:`~skiros.skill.skill.Skill`."""

    def __init__(
        self,
        name: str,
        impl: type[Skill],
        description: SkillDescription,
        ctx: SkillContext,
        given: dict[str, Any],
        remap: dict[str, str],
        scope: Scope,
        recorder: Recorder,
    ) -> None:
        py_trees.behaviour.Behaviour.__init__(self, name)
        self._setup(description, ctx, given, remap, scope, recorder)
        self.impl = impl
        self.instance: Skill | None = None
        self._blocking = bool(impl.blocking)
        self._job: _Job | None = None
        self._early: Outcome | None = None

    def initialise(self) -> None:
        self.instance, self.progress, self._job, self._early = None, None, None, None
        if not self._start():
            return
        try:
            self.instance = instance = self.impl(self.ctx, self.params)
        except Exception as exc:
            self._finish(FailureKind.EXECUTION, f"creating {self.impl.__qualname__} raised {type(exc).__name__}: {exc}")
            return
        try:
            outcome = instance.on_start()
        except Exception as exc:  # a crashing skill is a typed failure, not a crashed tree
            self._finish(FailureKind.EXECUTION, f"on_start raised {type(exc).__name__}: {exc}")
            return
        if outcome is None:
            return
        if not isinstance(outcome, Outcome):
            self._finish(FailureKind.EXECUTION, f"on_start returned {outcome!r}, not an Outcome or None")
        elif outcome.status is Status.FAILURE:
            self._finish(FailureKind.EXECUTION, outcome.message or "on_start failed")
        else:
            self.progress = outcome.progress
            if outcome.status is Status.SUCCESS:
                self._early = outcome  # done at start: the first tick only checks and succeeds

    def update(self) -> PtStatus:
        result = self.result
        if result is not None:
            return _FAILURE if result.status is Status.FAILURE else _SUCCESS
        if self._has_hold and self._hold_violated():
            return _FAILURE
        if self._early is not None:
            outcome: Outcome | BaseException | None = self._early
        elif self._blocking:
            outcome = self._tick_in_worker()
            if outcome is None:
                return _RUNNING
        else:
            try:
                outcome = self.instance.tick()  # type: ignore[union-attr]  # set by initialise, before any update
            except Exception as exc:
                outcome = exc
        if not isinstance(outcome, Outcome):
            if isinstance(outcome, BaseException):
                message = f"tick raised {type(outcome).__name__}: {outcome}"
            else:
                message = f"tick returned {outcome!r}, not an Outcome"
            self._finish(FailureKind.EXECUTION, message)
            return _FAILURE
        status = outcome.status
        if outcome.progress is not None:
            self.progress = outcome.progress
        self.feedback_message = outcome.message
        if status is Status.RUNNING:
            return _RUNNING
        if status is Status.FAILURE:
            self._finish(FailureKind.EXECUTION, outcome.message or "failed")
            return _FAILURE
        return _SUCCESS if self._succeed(outcome.message) else _FAILURE

    def _tick_in_worker(self) -> Outcome | BaseException | None:
        """Start the worker, or collect its outcome; None while it runs."""
        job = self._job
        if job is None:
            assert self.instance is not None
            self._job = job = _Job(self.instance, f"skill-{self.name}")
            job.thread.start()
            return None
        if job.thread.is_alive():
            return None
        self._job = None  # a RUNNING outcome: the next tick starts the worker again
        return job.outcome

    def terminate(self, new_status: PtStatus) -> None:
        instance = self.instance
        if instance is None:
            return
        self.instance = None
        job, self._job = self._job, None
        if new_status is _INVALID:
            instance.preempt_requested = True
            self._stopped()
            try:
                instance.on_preempt()
            except Exception as exc:
                self.ctx.log.exception("on_preempt of %s raised: %s", self._skill_name, exc)
            return
        if job is not None and job.thread.is_alive():
            instance.preempt_requested = True  # it failed (a hold-condition) while its tick still runs
        try:
            instance.on_end(self.result or SkillResult(self._skill_name, Status.SUCCESS))
        except Exception as exc:
            self.ctx.log.exception("on_end of %s raised: %s", self._skill_name, exc)


class CompoundSkillBehaviour(SkillRunner, py_trees.decorators.Decorator):
    """Runs a :class:`~skiros.skill.skill.CompoundSkill`: its own conditions around its subtree.

    Each start resets the inner scope to the compound's grounded parameters; on success
    the values the children wrote there become the compound's parameters (and go out
    through its remaps).
    """

    def __init__(
        self,
        name: str,
        child: py_trees.behaviour.Behaviour,
        impl: type[CompoundSkill],
        description: SkillDescription,
        ctx: SkillContext,
        given: dict[str, Any],
        remap: dict[str, str],
        scope: Scope,
        inner: Scope,
        recorder: Recorder,
    ) -> None:
        py_trees.decorators.Decorator.__init__(self, name=name, child=child)
        self._setup(description, ctx, given, remap, scope, recorder)
        self.impl, self.inner = impl, inner

    def initialise(self) -> None:
        self.progress = None
        if self._start():
            self.inner.reset(self.params)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.status is not _RUNNING:
            self.initialise()
        if self.result is None and self._has_hold and self._hold_violated():
            mark_stop(self.decorated, FailureKind.PREEMPTED, f"stopped: a hold-condition of {self._skill_name} failed")
        if self.result is not None:
            self.stop(_FAILURE)
            yield self
            return
        yield from self.decorated.tick()
        new_status = self.update()
        if new_status is not _RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def update(self) -> PtStatus:
        status = self.decorated.status
        if status is _FAILURE:
            child = latest_failure(self.decorated, self.started_seq)
            self.cause = child
            kind = child.kind if child and child.kind else FailureKind.EXECUTION
            self._finish(
                kind,
                f"child failed: {child}" if child else "child failed",
                child.condition if child else None,
                child.elements if child else (),
            )
            return _FAILURE
        if status is _SUCCESS:
            for key in self.description.parameters:
                value = self.inner.get(key)
                if value is not None:
                    self.params[key] = value
            return _SUCCESS if self._succeed() else _FAILURE
        return _RUNNING

    def terminate(self, new_status: PtStatus) -> None:
        if new_status is _INVALID:
            self._stopped()
