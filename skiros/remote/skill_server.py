"""A skill manager served to other processes: ``skiros/<world>/skills/<robot>/<subsystem>/…``.

:class:`SkillServer` takes a :class:`~skiros.skill.SkillManager` (its skills loaded, its world a
replica of the served world, its primitives and devices local) and lets task managers elsewhere
run its skills:

* ``…/describe`` answers what the manager is (robot, subsystem, rate) and the skills it offers,
  each with the digest of its description;
* ``…/start`` starts one skill as a *call* (a one-skill tree of the manager, named by the caller's
  call id), waits for the manager's loop to tick it once and answers with the first report: the
  grounded parameters and ``started``, or the typed failure (a pre-condition, a reservation
  taken by another robot);
* every later report of every call is published once on ``…/status`` (in order, per call a
  growing ``seq``), the last one with the typed result;
* ``…/control`` pauses, resumes or preempts a call;
* the liveliness token ``skiros/<world>/alive/skills/<robot>/<subsystem>`` is declared last (it
  means ready) and withdrawn first.

The server runs the manager's tick loop itself: it ticks only while a call runs, right away when
a call starts (so the first report comes back in milliseconds, not a period later), then once
per period of the manager's clock (a simulated clock: as fast as the computer allows, as
``SkillManager.start`` does). Conditions are evaluated here, on the manager's replica, by the
skill layer as in any tree. A start that says which world version the caller had (``epoch``,
``after``) waits for the replica to hold it first, so the skill sees what the caller saw.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from typing import Any

import zenoh

from skiros.remote.errors import RemoteError, RequestError
from skiros.remote.keys import SkillManagerKeys, robot_key
from skiros.remote.payloads import ENCODING, dumps, error_payload, fields, loads
from skiros.remote.replica import RemoteWorldModel
from skiros.remote.session import undeclare
from skiros.remote.skill_payloads import ACTIONS, Report, description_digest, encode_report
from skiros.skill.behaviour import Recorder, SkillRunner
from skiros.skill.builder import TreeError
from skiros.skill.manager import SkillManager, TreeRun
from skiros.skill.result import SkillResult, Status
from skiros.skill.skill import CompoundSkill
from skiros.skill.tree_spec import SkillNode
from skiros.task.skill_managers import SkillUpdate
from skiros.world.errors import WorldModelError

log = logging.getLogger(__name__)

#: how long a start waits for the first tick of its call before answering anyway (less when its
#: caller's timeout is near, :func:`_first_tick_wait`)
FIRST_TICK_TIMEOUT = 2.0
#: ended calls kept to answer late control requests
ENDED_KEPT = 200


def _first_tick_wait(sent: float | None, timeout: float | None) -> float:
    """How long a start waits for its call's first tick: :data:`FIRST_TICK_TIMEOUT`, but at most until
    half its caller's timeout has passed since it was sent (a first tick that takes longer — a camera
    capture on served devices — is reported on ``…/status``; the reply must reach the caller in time)."""
    if sent is None or timeout is None:
        return FIRST_TICK_TIMEOUT
    return max(0.0, min(FIRST_TICK_TIMEOUT, sent + timeout / 2 - time.time()))


@dataclass
class _Call:
    """One skill started for a caller: its tree run, its reports."""

    id: str
    run: TreeRun
    root: SkillRunner
    seq: int = 0
    started: bool = False
    last: tuple[Any, ...] | None = None
    report: Report | None = None
    published: float = 0.0
    first_tick: threading.Event = field(default_factory=threading.Event)
    ended: bool = False


class _CallRecorder:
    """The manager's recorder while served: notes when a call's skill started; passes everything on."""

    def __init__(self, server: SkillServer, inner: Recorder) -> None:
        self.server, self.inner = server, inner

    def skill_started(self, node: SkillRunner, params: dict[str, Any]) -> None:
        call = self.server._by_root.get(id(node))
        if call is not None:
            call.started = True
        self.inner.skill_started(node, params)

    def skill_finished(self, node: SkillRunner, result: SkillResult) -> None:
        self.inner.skill_finished(node, result)


class SkillServer:
    """Serves ``manager`` (which has a robot) on ``session`` in ``world`` (see the module docstring)."""

    def __init__(
        self, manager: SkillManager, session: zenoh.Session, world: str, *, offer: Collection[str] | None = None
    ) -> None:
        if manager.robot is None:
            raise RequestError(f"the skill manager '{manager.subsystem}' has no robot: a served manager needs --robot")
        self.manager = manager
        #: the IRIs of the skills it offers (None: every skill of the manager); the manager keeps the
        #: others for the compound skills it runs
        self.offer = frozenset(offer) if offer is not None else None
        self.session = session
        self.keys = SkillManagerKeys(world, robot_key(manager.robot), manager.subsystem)
        #: this server process's id: a manager that restarted is another instance
        self.instance = f"{time.time_ns():x}"
        self._calls: dict[str, _Call] = {}
        self._by_root: dict[int, _Call] = {}
        self._ended: OrderedDict[str, Report] = OrderedDict()
        self._lock = threading.RLock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._entities: list[Any] = []
        self._publisher: zenoh.Publisher | None = None
        manager.recorder = _CallRecorder(self, manager.recorder)  # trees built from now on report to it
        self._describe_reply = self._describe_payload()

    # -- lifecycle ----------------------------------------------------------------------
    def start(self) -> None:
        """Declare the key space, start the tick loop, then the token (it means ready)."""
        keys, session = self.keys, self.session
        self._publisher = session.declare_publisher(
            keys.status, encoding=ENCODING, congestion_control=zenoh.CongestionControl.BLOCK
        )
        handlers: dict[str, Callable[[Mapping[str, Any]], bytes]] = {
            keys.describe: lambda request: self._describe(request),
            keys.start: self._start,
            keys.control: self._control,
        }
        for key, handler in handlers.items():
            self._entities.append(session.declare_queryable(key, self._serving(key, handler)))
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name=f"skill-server-{self.keys.subsystem}", daemon=True)
        self._thread.start()
        self._entities.append(session.liveliness().declare_token(keys.alive))

    def close(self) -> None:
        """Withdraw the token first, preempt what still runs (its reservations released), then stop."""
        if self._entities:
            try:
                self._entities[-1].undeclare()  # the token
            except zenoh.ZError:
                pass
            self._entities.pop()
        with self._lock:
            for call in self._calls.values():
                self.manager.preempt(call.run)
        if self._thread is not None:
            self._wake.set()
            deadline = time.monotonic() + 5.0
            while self._running_calls() and time.monotonic() < deadline:
                time.sleep(0.01)
            self._stop.set()
            self._wake.set()
            self._thread.join(timeout=5)
            self._thread = None
        undeclare(self._entities)
        if self._publisher is not None:
            self._publisher.undeclare()
            self._publisher = None

    # -- serving ------------------------------------------------------------------------
    def _serving(self, key: str, handler: Callable[[Mapping[str, Any]], bytes]) -> Callable[[zenoh.Query], None]:
        def serve(query: zenoh.Query) -> None:
            with query:
                try:
                    if str(query.key_expr) != key:
                        raise RequestError(f"{query.key_expr}: wildcard queries are not served; ask {key}")
                    payload = query.payload
                    request = loads(payload.to_bytes(), key) if payload is not None and len(payload) else {"format": 1}
                    reply, error = handler(request), None
                except Exception as exc:  # every request gets an answer; the server keeps serving
                    if not isinstance(exc, (WorldModelError, KeyError)):
                        log.exception("error serving %s", key)
                    reply, error = None, error_payload(exc)
                try:
                    if reply is not None:
                        query.reply(key, reply, encoding=ENCODING)
                    else:
                        query.reply_err(error, encoding=ENCODING)
                except zenoh.ZError as exc:  # the caller went away
                    log.debug("cannot answer %s: %s", key, exc)

        return serve

    def _describe_payload(self) -> bytes:
        manager = self.manager
        skills = [
            {
                "iri": entry.description.iri,
                "compound": entry.impl is not None and issubclass(entry.impl, CompoundSkill),
                "digest": description_digest(entry.description),
            }
            for entry in self._offered()
        ]
        return dumps(
            {
                "robot": manager.robot,
                "subsystem": manager.subsystem,
                "instance": self.instance,
                "rate": 1.0 / manager.period,
                "skills": skills,
            }
        )

    def _offered(self) -> list[Any]:
        """The manager's skill entries this server offers."""
        return [e for e in self.manager.skills() if self.offer is None or e.description.iri in self.offer]

    def offered_names(self) -> list[str]:
        """The prefixed names of the skills it offers, as the manager names them."""
        return [self.manager.wm.ns.compact(e.description.iri) for e in self._offered()]

    def _describe(self, request: Mapping[str, Any]) -> bytes:
        fields(request, "describe")
        return self._describe_reply

    def _start(self, request: Mapping[str, Any]) -> bytes:
        f = fields(
            request,
            "start",
            {"call": str, "skill": str, "params": dict},
            {"epoch": str, "after": int, "client": str, "label": str, "sent": (int, float), "timeout": (int, float)},
        )
        manager, call_id = self.manager, f["call"]
        if not call_id:
            raise RequestError("start: the call id must not be empty")
        sent, timeout = f.get("sent"), f.get("timeout")
        if sent is not None and timeout is not None and time.time() - sent > timeout:
            # a request that waited out its caller (this process was frozen, the network cut): the
            # caller has given the step up, and running it now would act behind its back
            raise RequestError(
                f"start: the request is {time.time() - sent:.1f} s old and its caller gave up after {timeout:g} s; not started"
            )
        entry = manager.lookup(f["skill"])
        if entry is None or (self.offer is not None and entry.description.iri not in self.offer):
            raise RequestError(
                f"start: the skill manager '{manager.subsystem}' of {manager.wm.ns.compact(manager.robot or '')} "
                f"offers no skill {f['skill']} (it offers: {', '.join(self.offered_names()) or 'none'})"
            )
        with self._lock:
            if call_id in self._calls or call_id in self._ended:
                raise RequestError(f"start: a call '{call_id}' was started already")
        self._catch_up(f.get("epoch"), f.get("after"))
        node = SkillNode(entry.description.iri, dict(f["params"]), label=f.get("label"))
        try:
            with manager.wm.reading():  # the tree's checks read one state of the replica
                run = manager.start_tree(node, name=call_id)
        except TreeError as exc:
            raise RequestError(f"start: {exc}") from None
        call = _Call(call_id, run, run.root)  # type: ignore[arg-type]  # a one-skill tree: its root runs the skill
        with self._lock:
            self._calls[call_id] = call
            self._by_root[id(run.root)] = call
        self._wake.set()
        call.first_tick.wait(_first_tick_wait(sent, timeout))
        with self._lock:
            report = call.report or self._report(call)
        return dumps(encode_report(report))

    def _catch_up(self, epoch: str | None, after: int | None) -> None:
        """Let the replica reach the caller's world version before the skill reads it."""
        wm = self.manager.wm
        if after is None or not isinstance(wm, RemoteWorldModel) or wm.epoch != epoch or wm.revision >= after:
            return
        try:
            wm.sync()
        except RemoteError as exc:
            log.warning("cannot catch up with version %d of the world: %s", after, exc)

    def _control(self, request: Mapping[str, Any]) -> bytes:
        f = fields(request, "control", {"call": str, "action": str})
        action, call_id = f["action"], f["call"]
        if action not in ACTIONS:
            raise RequestError(f"control: unknown action '{action}' (use one of {', '.join(ACTIONS)})")
        with self._lock:
            call = self._calls.get(call_id)
            if call is None:
                ended = self._ended.get(call_id)
                if ended is None:
                    raise RequestError(f"control: no call '{call_id}' on this skill manager")
                return dumps(encode_report(ended))
            getattr(self.manager, action)(call.run)
            report = self._report(call)
        self._wake.set()
        return dumps(encode_report(report))

    # -- the tick loop ------------------------------------------------------------------
    def _running_calls(self) -> bool:
        with self._lock:
            return any(not c.ended for c in self._calls.values())

    def _loop(self) -> None:
        manager, clock = self.manager, self.manager.clock
        # a served simulation's clock, shared with other managers: say when this manager drives it, and when no more
        join, idle = getattr(clock, "join", None), getattr(clock, "idle", None)
        next_tick = time.monotonic()
        ran = False
        while not self._stop.is_set():
            if not self._running_calls():
                if ran and callable(idle):
                    idle()
                ran = False
                self._wake.wait(0.5)
                self._wake.clear()
                next_tick = time.monotonic()
                continue
            if not clock.simulated:
                remaining = next_tick - time.monotonic()
                if remaining > 0 and not self._wake.is_set():
                    self._wake.wait(remaining)
            self._wake.clear()
            try:
                if not ran and callable(join):
                    join()
                ran = True
                manager.tick_once()
            except Exception:  # a bug around the trees; the trees' own errors end their runs
                log.exception("ticking the skill manager's trees raised")
            next_tick = time.monotonic() + manager.period
            self._publish_reports()

    def _publish_reports(self) -> None:
        with self._lock:
            calls = list(self._calls.values())
        now = time.monotonic()
        for call in calls:
            with self._lock:
                before = call.report
                news = before is None or before.update.started != call.started or call.run.done.is_set()
                if not news and now - call.published < self.manager.period / 2:  # progress at most once a period
                    continue
                report = self._report(call)
                ended = report.update.status is not Status.RUNNING
                if ended:
                    call.ended = True
                    del self._calls[call.id]
                    self._by_root.pop(id(call.root), None)
                    self._ended[call.id] = report
                    while len(self._ended) > ENDED_KEPT:
                        self._ended.popitem(last=False)
            call.first_tick.set()
            if report is not before and self._publisher is not None:
                call.published = now
                try:
                    self._publisher.put(dumps(encode_report(report)))
                except zenoh.ZError as exc:
                    log.warning("cannot publish the report of call %s: %s", call.id, exc)

    def _report(self, call: _Call) -> Report:
        """The call's current report: the last one if nothing changed, else the next one (lock held)."""
        run, root = call.run, call.root
        status = run.status
        result = cause = None
        if status is not Status.RUNNING:
            result = root.last_result if run.error is None else run.failure()
            if status is Status.FAILURE:
                deepest = run.failure()
                cause = deepest if deepest is not None and deepest is not result else None
            if result is None:  # ended without a result of its own (a tree error)
                result = run.failure()
        message = str(getattr(root, "feedback_message", "") or "")
        params = dict(root.params) if call.started else {}
        key = (status, call.started, root.progress, message, tuple(sorted(map(str, params.items()))))
        if call.report is not None and key == call.last:
            return call.report
        call.seq += 1
        call.last = key
        wm = self.manager.wm
        epoch = wm.epoch if isinstance(wm, RemoteWorldModel) else None
        update = SkillUpdate(status, call.started, params, root.progress, message, result, cause)
        call.report = Report(call.id, call.seq, update, epoch, wm.revision)
        return call.report


__all__ = ["SkillServer"]
