"""A task's run on the network: its events published, its history and its control served, so
that a monitor in another process shows and steers it (``skiros monitor --connect``).

The task's process announces each run under the world's key space::

    skiros/<world>/alive/runs/<run>        liveliness token: the run is there
    skiros/<world>/runs/<run>/events       publications: the run's events, in batches, numbered
    skiros/<world>/runs/<run>/history      queryable: every event since the run's task_start
    skiros/<world>/runs/<run>/control      queryable: pause, resume, preempt, answer

:class:`RunPublisher` is that side: :meth:`~RunPublisher.post` only appends to a queue (the
tick loop never waits on the network); a thread of its own publishes what is queued every
``interval`` seconds as one batch ``{"run", "events": [[seq, event], …]}`` and keeps the
history, where consecutive node-status events fold into one (the latest status per node), so
a late page replays a long run quickly. :class:`RunFollower` is the other side: it watches the
tokens, follows one run (subscribes first, then reads the history, and hands every event on
exactly once, in order) and sends control requests.
"""

from __future__ import annotations

import collections
import json
import logging
import re
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import zenoh

from skiros.core.errors import SkirosError
from skiros.remote.client import WorldClient
from skiros.remote.errors import RemoteError, RequestError, ServerUnavailableError
from skiros.remote.keys import check_name, check_world_name
from skiros.remote.payloads import ENCODING, dumps, error_payload, fields, loads

log = logging.getLogger(__name__)

#: seconds between two batches of a run's events
DEFAULT_INTERVAL = 0.02
#: events the history keeps (after folding statuses); older ones are dropped and the history says so
DEFAULT_HISTORY_LIMIT = 200_000

Event = dict[str, Any]
ControlHandler = Callable[[Mapping[str, Any]], Mapping[str, Any]]


@dataclass(frozen=True)
class RunKeys:
    """The key expressions of one announced run (``run`` is a key chunk)."""

    world: str
    run: str

    def __post_init__(self) -> None:
        check_world_name(self.world)
        check_name(self.run, "run")

    @property
    def alive(self) -> str:
        return f"skiros/{self.world}/alive/runs/{self.run}"

    @property
    def root(self) -> str:
        return f"skiros/{self.world}/runs/{self.run}"

    @property
    def events(self) -> str:
        return f"{self.root}/events"

    @property
    def history(self) -> str:
        return f"{self.root}/history"

    @property
    def control(self) -> str:
        return f"{self.root}/control"

    @staticmethod
    def tokens(world: str) -> str:
        """The liveliness tokens of every run of ``world``."""
        return f"skiros/{check_world_name(world)}/alive/runs/*"

    @classmethod
    def from_token(cls, key: str) -> RunKeys | None:
        """The keys of the run whose token is ``key`` (None if it is no run's token)."""
        parts = key.split("/")
        if len(parts) != 5 or parts[0] != "skiros" or parts[2:4] != ["alive", "runs"]:
            return None
        try:
            return cls(parts[1], parts[4])
        except ValueError:
            return None


def run_name(task: str, tag: str) -> str:
    """A run's key chunk: the task's name as letters, digits and ``-``, then the session's tag."""
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "-", task).strip("-.")[:40] or "run"
    return f"{slug}-{tag}"


def _fold_status(last: Event, event: Event) -> Event:
    return {**event, "nodes": {**last.get("nodes", {}), **event.get("nodes", {})}}


class RunHistory:
    """The events of a run since its last ``task_start``, node statuses folded (see the module docstring)."""

    def __init__(self, limit: int = DEFAULT_HISTORY_LIMIT) -> None:
        self.limit = limit
        self.items: list[list[Any]] = []  # [seq, event]
        self.dropped = 0

    def add(self, seq: int, event: Event) -> None:
        kind = event.get("event")
        if kind == "task_start":
            self.items, self.dropped = [], 0
        elif kind == "status" and self.items and self.items[-1][1].get("event") == "status":
            self.items[-1] = [seq, _fold_status(self.items[-1][1], event)]
            return
        self.items.append([seq, event])
        if len(self.items) > self.limit:  # keep the run's header, drop the oldest after it
            cut = len(self.items) - self.limit
            head = self.items[:1] if self.items[0][1].get("event") == "task_start" else []
            self.items = head + self.items[len(head) + cut :]
            self.dropped += cut


class RunPublisher:
    """Announces one run of this process (see the module docstring).

    ``control`` answers the run's control requests (``{"type": "pause"}``, …) with a reply
    mapping, or raises an error that the requester receives. :meth:`start` declares the keys,
    the token last; :meth:`close` publishes what is still queued, then withdraws the token.
    """

    def __init__(
        self,
        session: zenoh.Session,
        keys: RunKeys,
        *,
        control: ControlHandler,
        interval: float = DEFAULT_INTERVAL,
        history_limit: int = DEFAULT_HISTORY_LIMIT,
    ) -> None:
        self.session, self.keys, self.control_handler, self.interval = session, keys, control, interval
        self.history = RunHistory(history_limit)
        self._queue: collections.deque[Event] = collections.deque()
        self._seq = 0
        self._lock = threading.Lock()  # the history, between the sender and the history queryable
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._sender: threading.Thread | None = None
        self._publisher: zenoh.Publisher | None = None
        self._entities: list[Any] = []

    # -- from any thread --------------------------------------------------------------
    def post(self, event: Event) -> None:
        """Queue one event (an append: nothing else)."""
        self._queue.append(event)

    # -- lifecycle ----------------------------------------------------------------------
    def start(self) -> RunPublisher:
        keys, session = self.keys, self.session
        self._publisher = session.declare_publisher(keys.events, encoding=ENCODING)
        self._entities.append(session.declare_queryable(keys.history, self._serve_history))
        self._entities.append(session.declare_queryable(keys.control, self._serve_control))
        self._sender = threading.Thread(target=self._send_loop, name=f"run-publisher-{keys.run}", daemon=True)
        self._sender.start()
        self._entities.append(session.liveliness().declare_token(keys.alive))
        return self

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._sender is not None:
            self._sender.join(5.0)
            self._sender = None
        for entity in reversed(self._entities):  # the token first: followers see the run go
            try:
                entity.undeclare()
            except zenoh.ZError:
                pass
        self._entities.clear()
        if self._publisher is not None:
            try:
                self._publisher.undeclare()
            except zenoh.ZError:
                pass
            self._publisher = None

    def flush(self) -> int:
        """Publish what is queued now (the sender thread does it every ``interval``); the count sent."""
        batch: list[list[Any]] = []
        with self._lock:
            while self._queue:
                event = self._queue.popleft()
                self._seq += 1
                batch.append([self._seq, event])
                self.history.add(self._seq, event)
        if batch and self._publisher is not None:
            try:
                self._publisher.put(_encode({"run": self.keys.run, "events": batch}))
            except zenoh.ZError as exc:  # the session closed under us: the history still has them
                log.debug("cannot publish %s: %s", self.keys.events, exc)
        return len(batch)

    def _send_loop(self) -> None:
        while not self._stop.is_set():
            self._wake.wait(self.interval)
            self._wake.clear()
            try:
                self.flush()
            except Exception:  # an event that cannot be encoded must not stop the run's announcements
                log.exception("cannot publish the events of run %s", self.keys.run)
        self.flush()

    # -- queryables ---------------------------------------------------------------------
    def _serve_history(self, query: zenoh.Query) -> None:
        with query:
            with self._lock:
                reply = _encode({"run": self.keys.run, "dropped": self.history.dropped, "events": self.history.items})
            _answer(query, reply, None)

    def _serve_control(self, query: zenoh.Query) -> None:
        with query:
            try:
                if str(query.key_expr) != self.keys.control:  # a wildcard got here: exact keys only (access rules)
                    raise RequestError(f"{query.key_expr}: wildcard queries are not served; use {self.keys.control}")
                payload = query.payload
                request = loads(payload.to_bytes(), "run control") if payload is not None else {}
                checked = fields(request, "run control", {"type": str}, {"prompt": int, "answer": str, "reason": str})
                reply = dumps(dict(self.control_handler(checked)))
            except Exception as exc:  # every request gets an answer; a refusal reads as itself
                if isinstance(exc, (ValueError, SkirosError)) and not isinstance(exc, RemoteError):
                    exc = RequestError(str(exc))
                _answer(query, None, error_payload(exc))
                return
            _answer(query, reply, None)


def _encode(payload: Mapping[str, Any]) -> bytes:
    # events carry what the trace carries; anything else (an IRI object, a path) goes as its text
    return json.dumps({"format": 1, **payload}, separators=(",", ":"), ensure_ascii=False, default=str).encode()


def _answer(query: zenoh.Query, reply: bytes | None, error: bytes | None) -> None:
    try:
        if reply is not None:
            query.reply(query.key_expr, reply, encoding=ENCODING)
        else:
            query.reply_err(error, encoding=ENCODING)
    except zenoh.ZError as exc:  # the requester went away
        log.debug("cannot answer %s: %s", query.key_expr, exc)


class Following:
    """One followed run: every event handed to ``on_events`` once, in order (see :meth:`RunFollower.follow`)."""

    def __init__(self, client: WorldClient, keys: RunKeys, on_events: Callable[[list[Event]], None]) -> None:
        self.keys, self.on_events = keys, on_events
        self.dropped = 0
        self._lock = threading.Lock()
        self._last = 0
        self._early: list[list[Any]] | None = []  # what arrives before the history is read
        self._subscriber = client.session.declare_subscriber(keys.events, self._on_sample)
        try:
            history = client.request(keys.history, what=f"history of run {keys.run}", timeout=client.snapshot_timeout)
        except BaseException:
            self._subscriber.undeclare()
            raise
        with self._lock:
            self.dropped = int(history.get("dropped", 0))
            early, self._early = self._early or [], None
            self._deliver(list(history.get("events", [])) + early)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            batch = loads(sample.payload.to_bytes(), f"events of run {self.keys.run}")["events"]
        except Exception:  # a bad publication is dropped; the next ones still count
            log.warning("unreadable events of run %s", self.keys.run)
            return
        with self._lock:
            if self._early is not None:
                self._early.extend(batch)
            else:
                self._deliver(batch)

    def _deliver(self, numbered: list[list[Any]]) -> None:
        events = []
        for seq, event in numbered:
            if seq > self._last:
                self._last = seq
                events.append(event)
        if events:
            try:
                self.on_events(events)
            except Exception:  # a follower's callback must not kill Zenoh's thread
                log.exception("cannot hand on the events of run %s", self.keys.run)

    def close(self) -> None:
        try:
            self._subscriber.undeclare()
        except zenoh.ZError:
            pass


class RunFollower:
    """The runs of one world, seen from another process (a monitor)."""

    def __init__(self, client: WorldClient) -> None:
        self.client = client
        self.world = client.address.world

    def watch(self, on_run: Callable[[str, bool], None]) -> zenoh.Subscriber:
        """Call ``on_run(run, True)`` for every run announced now or later, ``on_run(run, False)`` when one goes."""

        def on_token(sample: zenoh.Sample) -> None:
            keys = RunKeys.from_token(str(sample.key_expr))
            if keys is None:
                return
            try:
                on_run(keys.run, sample.kind == zenoh.SampleKind.PUT)
            except Exception:  # a callback must not kill Zenoh's thread
                log.exception("run watcher failed")

        return self.client.session.liveliness().declare_subscriber(RunKeys.tokens(self.world), on_token, history=True)

    def follow(self, run: str, on_events: Callable[[list[Event]], None]) -> Following:
        """Follow ``run`` from its task_start on (its history first, then what it publishes)."""
        return Following(self.client, RunKeys(self.world, run), on_events)

    def control(self, run: str, request: Mapping[str, Any]) -> dict[str, Any]:
        """Send a control request (``{"type": "pause"}``, …) to ``run``; its reply, or the error it answered."""
        keys = RunKeys(self.world, run)
        what = f"{request.get('type')} run {run}"
        try:
            return self.client.request(keys.control, dict(request), what=what)
        except ServerUnavailableError:
            user = f"user '{self.client.address.user}'" if self.client.address.user else "this client"
            raise ServerUnavailableError(
                f"{what}: no answer: the run's process is gone, or the world's access control refused {user} "
                "(read-only users may not control runs)"
            ) from None
