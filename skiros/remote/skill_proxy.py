"""A proxy of a skill manager that runs in another process, for a task manager of this one.

:class:`RemoteSkillManager` implements the task layer's
:class:`~skiros.task.skill_managers.DispatchingSkillManager`: the task manager holds it exactly as
it holds a local :class:`~skiros.skill.SkillManager` (its skills are planned with and built into
trees alike), and each of its skills in a tree is a step that :meth:`~RemoteSkillManager.dispatch`
starts over there (``…/start``), follows (the ``…/status`` stream, routed to its
:class:`RemoteSkillCall` by call id) and controls (``…/control``).

The proxy's skills are the task manager's own descriptions of the skills the manager announces
(``…/describe``), checked by digest: a manager whose description of a skill differs is refused
(:class:`~skiros.remote.errors.SkillManagerError` naming the skill). A call's end is handed to the
task's tree only once this process's replica holds the world version the manager reported it at,
so the next step, a goal check or a re-plan sees what the skill did.

When the manager's liveliness token goes (:meth:`RemoteSkillManager.lost`, called by
:mod:`skiros.remote.skill_discovery`), every call still running ends with a typed EXECUTION
failure "skill manager lost" (the discovery then releases the reservations it held for the robot),
and the proxy offers no skills until the manager is back (:meth:`RemoteSkillManager.revive`).
"""

from __future__ import annotations

import itertools
import logging
import threading
import time
from collections.abc import Mapping
from typing import Any

import zenoh
from zenoh.handlers import Callback

from skiros.core.clock import WallClock
from skiros.remote.errors import RemoteError, RequestError, SkillManagerError
from skiros.remote.keys import SkillManagerKeys
from skiros.remote.payloads import ENCODING, dumps, fields, loads, raise_error
from skiros.remote.replica import RemoteWorldModel
from skiros.remote.skill_payloads import Report, decode_report, description_digest, jsonable_params
from skiros.skill.builder import SkillEntry
from skiros.skill.description import SkillDescription, SkillDescriptionError, load_description
from skiros.skill.result import FailureKind, SkillResult, Status
from skiros.skill.skill import SkillContext
from skiros.task.skill_managers import SkillUpdate

log = logging.getLogger(__name__)

#: how long a request to a skill manager may take (seconds)
DEFAULT_TIMEOUT = 2.0
LOST = "skill manager lost"


class RemoteSkillCall:
    """One skill started on a remote skill manager (see the module docstring)."""

    def __init__(self, manager: RemoteSkillManager, call_id: str, skill: str, description: SkillDescription | None):
        self.manager, self.id, self.skill, self.description = manager, call_id, skill, description
        self._lock = threading.Lock()
        self._update = SkillUpdate()
        self._seq = 0
        self._ending: Report | None = None  # the last report, until the replica holds its version
        self._answered = False
        #: monotonic time of the first report (benchmarks: dispatch latency)
        self.first_report_at: float | None = None
        self.dispatched_at = time.monotonic()

    @property
    def done(self) -> bool:
        """It ended (as far as this process's tree is concerned: its end's world version is here)."""
        return self.update().status is not Status.RUNNING

    def update(self) -> SkillUpdate:
        with self._lock:
            ending = self._ending
        if ending is not None and self.manager.holds_version(ending):
            with self._lock:
                if self._ending is ending:
                    self._update, self._ending = ending.update, None
        with self._lock:
            return self._update

    def pause(self) -> None:
        self.manager.control(self, "pause")

    def resume(self) -> None:
        self.manager.control(self, "resume")

    def preempt(self) -> None:
        self.manager.control(self, "preempt")

    # -- from the network ---------------------------------------------------------------
    def receive(self, report: Report) -> None:
        with self._lock:
            self._answered = True
            if report.seq <= self._seq or self._update.status is not Status.RUNNING:
                return  # a report seen before (the start's reply is also published), or already ended here
            self._seq = report.seq
            if self.first_report_at is None:
                self.first_report_at = time.monotonic()
            if report.update.status is Status.RUNNING:
                self._update = report.update
            else:
                self._ending = report
                self._update = _still_running(self._update, report.update)

    def fail(self, message: str) -> bool:
        """End it here with an EXECUTION failure (the manager is gone or refused it); False if it had ended."""
        with self._lock:
            if self._update.status is not Status.RUNNING or self._ending is not None:
                return False
            params = dict(self._update.params)
            result = SkillResult(self._short(), Status.FAILURE, FailureKind.EXECUTION, message, params=params)
            self._update = SkillUpdate(
                Status.FAILURE, self._update.started, params, self._update.progress, message, result
            )
            return True

    def answered(self) -> bool:
        with self._lock:
            return self._answered

    def _short(self) -> str:
        return self.manager.wm.ns.compact(self.skill)


def _still_running(previous: SkillUpdate, ending: SkillUpdate) -> SkillUpdate:
    """What the tree sees while the end waits for its world version: running, started if it did."""
    return SkillUpdate(Status.RUNNING, ending.started or previous.started, dict(ending.params), ending.progress)


class RemoteSkillManager:
    """A skill manager of another process, as a task manager uses it (see the module docstring)."""

    def __init__(
        self, wm: RemoteWorldModel, keys: SkillManagerKeys, robot: str, *, timeout: float = DEFAULT_TIMEOUT
    ) -> None:
        self.wm = wm
        self.keys = keys
        self.subsystem = keys.subsystem
        self.robot: str | None = wm.iri(robot)
        self.timeout = timeout
        self.ctx = SkillContext(wm, WallClock(), None, self.robot)
        self.session: zenoh.Session = wm.client.session
        self.instance: str | None = None
        self._entries: list[SkillEntry] = []
        self._available = False
        self._lock = threading.Lock()
        self._calls: dict[str, RemoteSkillCall] = {}
        self._numbers = itertools.count(1)
        self._tag = f"{wm.client.tag}-{keys.subsystem}"
        self._subscriber = self.session.declare_subscriber(keys.status, self._on_report)

    def __repr__(self) -> str:
        return f"RemoteSkillManager({self.keys.robot}/{self.subsystem})"

    @property
    def available(self) -> bool:
        return self._available

    def skills(self) -> list[SkillEntry]:
        with self._lock:
            return list(self._entries) if self._available else []

    # -- what it offers -----------------------------------------------------------------
    def describe(self) -> None:
        """Ask the manager what it offers and check it against this process's ontology; then it is available.

        Raises :class:`~skiros.remote.errors.SkillManagerError` naming what does not fit."""
        where = f"the skill manager {self.keys.robot}/{self.subsystem}"
        try:
            reply = self._request(self.keys.describe, {}, "describe")
        except RemoteError as exc:
            raise SkillManagerError(f"{where} does not answer: {exc}") from None
        f = fields(
            reply,
            "describe",
            {"robot": str, "subsystem": str, "instance": str, "rate": (int, float), "skills": list},
        )
        if f["robot"] != self.robot or f["subsystem"] != self.subsystem:
            raise SkillManagerError(
                f"{where} says it is the manager {f['subsystem']} of {f['robot']}, not of {self.robot}"
            )
        entries = []
        for item in f["skills"]:
            skill = fields(item, "describe skill", {"iri": str, "compound": bool, "digest": str})
            entries.append(SkillEntry(None, self._description(skill["iri"], skill["digest"], where), self.subsystem))
        with self._lock:
            self._entries, self.instance, self._available = entries, f["instance"], True

    def _description(self, iri: str, digest: str, where: str) -> SkillDescription:
        short = self.wm.ns.compact(iri)
        try:
            description = load_description(self.wm.ontology, iri)
        except SkillDescriptionError as exc:
            raise SkillManagerError(
                f"{where} offers {short}, which this process's ontology does not describe: {exc}"
            ) from None
        if description_digest(description) != digest:
            raise SkillManagerError(
                f"{where} offers {short} with a description that differs from this process's ontology "
                f"(its parameters or conditions are not the same: digest {digest}, here {description_digest(description)}); "
                "load the same skill ontologies on both sides"
            )
        return description

    def lost(self, why: str) -> list[RemoteSkillCall]:
        """The manager went away: offer nothing, end every running call with "skill manager lost"; the calls ended."""
        with self._lock:
            self._available = False
            calls = list(self._calls.values())
            self._calls.clear()
        message = f"{LOST}: {self.keys.robot}/{self.subsystem} {why}"
        return [call for call in calls if call.fail(f"{message} while running {call._short()}")]

    def reserved_by_running_calls(self) -> set[str]:
        """The elements that the calls running here reserved (those that reported their parameters)."""
        with self._lock:
            calls = list(self._calls.values())
        held = set()
        for call in calls:
            if call.description is None:
                continue
            params = call.update().params
            for name, spec in call.description.parameters.items():
                value = params.get(name)
                if spec.reserved and isinstance(value, str):
                    held.add(value)
        return held

    def revive(self) -> None:
        """The manager is back (the same process after a network cut, or a new one): describe it again."""
        self.describe()

    def close(self) -> None:
        self.lost("was closed by this process")
        try:
            self._subscriber.undeclare()
        except zenoh.ZError:
            pass

    # -- running ------------------------------------------------------------------------
    def dispatch(self, skill: str, params: Mapping[str, Any]) -> RemoteSkillCall:
        """Start ``skill`` over there (see :class:`~skiros.task.skill_managers.DispatchingSkillManager`)."""
        entry = next((e for e in self.skills() if e.description.iri == skill), None)
        call = RemoteSkillCall(self, f"{self._tag}-{next(self._numbers)}", skill, entry.description if entry else None)
        if not self._available:
            call.fail(f"{LOST}: {self.keys.robot}/{self.subsystem} is not there")
            return call
        with self._lock:
            self._calls[call.id] = call
        wm = self.wm
        request = {
            "call": call.id,
            "skill": skill,
            "params": jsonable_params(params),
            "epoch": wm.epoch,
            "after": wm.revision,
            "client": wm.client.tag,
            "sent": time.time(),  # a start that arrives after its timeout is refused (same clock on both sides)
            "timeout": self.timeout,
        }

        def on_reply(reply: zenoh.Reply) -> None:
            try:
                if reply.ok is not None:
                    payload = loads(reply.ok.payload.to_bytes(), "start reply")
                    call.receive(decode_report(payload, call.description, "start reply"))
                    return
                error = reply.err.payload.to_bytes() if reply.err is not None else b""
                if error == b"Timeout":
                    return
                raise_error(error, f"start {call._short()}")
            except RemoteError as exc:
                self._end(call, f"{self.keys.robot}/{self.subsystem} refused to start it: {exc}")
            except Exception:  # never kill Zenoh's thread
                log.exception("cannot read the reply to starting %s", call.id)

        def on_done() -> None:
            if call.answered():
                return
            early = time.monotonic() - call.dispatched_at < self.timeout * 0.9
            if early and self._available:  # dropped unanswered: by the router's access control, or the manager went
                threading.Thread(target=self._unanswered, args=(call,), name="skill-start-check", daemon=True).start()
                return
            where = f"{self.keys.robot}/{self.subsystem}"
            self._end(
                call,
                f"{LOST}: {where} went away before it answered"
                if early
                else f"no answer from {where} within {self.timeout:g} s",
            )

        try:
            self.session.get(
                self.keys.start,
                payload=dumps(request),
                encoding=ENCODING,
                handler=Callback(on_reply, on_done),
                timeout=self.timeout,
            )
        except zenoh.ZError as exc:
            self._end(call, f"cannot send to {self.keys.robot}/{self.subsystem}: {exc}")
        return call

    def _unanswered(self, call: RemoteSkillCall) -> None:
        """A start that ended at once without an answer: if the manager still answers ``describe`` (which
        read-only users may ask), the world-model server's access control dropped it — refused, not lost."""
        where = f"{self.keys.robot}/{self.subsystem}"
        try:
            self._request(self.keys.describe, {}, "describe")
        except (RemoteError, zenoh.ZError):
            self._end(call, f"{LOST}: {where} went away before it answered")
            return
        user = f"user '{self.wm.client.address.user}'" if self.wm.client.address.user else "this client"
        self._end(
            call,
            f"{where} refused to start it: the server's access control dropped the request: {user} has read-only "
            f"access to the world '{self.keys.world}' (nothing was started)",
        )

    def _end(self, call: RemoteSkillCall, message: str) -> None:
        with self._lock:
            self._calls.pop(call.id, None)
        call.fail(message)

    def control(self, call: RemoteSkillCall, action: str) -> None:
        """Pause, resume or preempt a call over there (does not wait for the answer)."""
        with self._lock:
            if call.id not in self._calls:
                return
        try:
            self.session.get(
                self.keys.control,
                payload=dumps({"call": call.id, "action": action}),
                encoding=ENCODING,
                handler=Callback(_ignore),
                timeout=self.timeout,
            )
        except zenoh.ZError as exc:
            log.warning("cannot %s call %s: %s", action, call.id, exc)

    def holds_version(self, report: Report) -> bool:
        """True once this process's replica holds the world version of ``report`` (catching up if needed)."""
        wm = self.wm
        if report.version is None or report.epoch != wm.epoch or wm.revision >= report.version:
            return True
        try:
            wm.sync()
        except RemoteError as exc:  # the server is gone: act on the report anyway
            log.warning("cannot catch up with the world after %s: %s", report.call, exc)
            return True
        return wm.revision >= report.version or wm.epoch != report.epoch

    def _on_report(self, sample: zenoh.Sample) -> None:
        try:
            payload = loads(sample.payload.to_bytes(), "skill report")
            call_id = payload.get("call")
            with self._lock:
                call = self._calls.get(call_id) if isinstance(call_id, str) else None
            if call is None:
                return  # another task manager's call (one stream per skill manager)
            report = decode_report(payload, call.description, "skill report")
            call.receive(report)
            if report.update.status is not Status.RUNNING:
                with self._lock:
                    self._calls.pop(call.id, None)
        except RequestError as exc:
            log.warning("unreadable skill report from %s: %s", self.keys.status, exc)
        except Exception:  # never kill Zenoh's thread
            log.exception("cannot handle a skill report of %s", self.keys.status)

    def _request(self, key: str, payload: dict[str, Any], what: str) -> dict[str, Any]:
        replies = self.session.get(key, payload=dumps(payload), encoding=ENCODING, timeout=self.timeout)
        for reply in replies:
            if reply.ok is not None:
                return loads(reply.ok.payload.to_bytes(), f"reply to {what}")
            error = reply.err.payload.to_bytes() if reply.err is not None else b""
            if error == b"Timeout":
                break
            raise_error(error, what)
        raise SkillManagerError(f"{what}: no answer from {key} within {self.timeout:g} s")


def _ignore(reply: zenoh.Reply) -> None:
    """A control request's answer: the call's reports say what happened."""


__all__ = ["LOST", "RemoteSkillCall", "RemoteSkillManager"]
