"""The world-model server: one :class:`~skiros.world.WorldModel` served under ``skiros/<world>/wm/…``.

The server is the one truth. Clients keep replicas that follow the change stream and send
each transaction as one *tell*: its net added and removed triples, the elements it touched,
the ids it created, and the version of the replica it ran on. The server refuses a tell that
touches an element changed after that version (:class:`~skiros.remote.errors.ConflictError`),
else applies it in one transaction of its world model — the usual sanity checks, full
rollback on a failure — and publishes the commit once on ``…/wm/changes`` with the next
sequence number, before it replies with the same payload.

Versions count commits within an *epoch*, a random id each server process draws at start: a
restarted server (from its Oxigraph store, without a lost commit) is a new epoch, and a client
of the old one re-syncs from a snapshot. A bad request — not JSON, wrong fields, too big, a
wildcard key, an unknown element, a tell that breaks the tree — gets an error reply naming
what is wrong, and the server keeps serving.
"""

from __future__ import annotations

import logging
import threading
import time
import uuid
from collections import deque
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import pyoxigraph as ox
import zenoh

from skiros.remote.asks import ASKS
from skiros.remote.errors import ConflictError, HistoryGoneError, RequestError
from skiros.remote.keys import ASK_KINDS, WorldKeys
from skiros.remote.payloads import (
    ENCODING,
    Commit,
    dumps,
    encode_commit,
    error_payload,
    fields,
    loads,
    pack_triples,
    unpack_triples,
)
from skiros.remote.session import undeclare
from skiros.world import namespaces as ns
from skiros.world.changes import ChangeSet
from skiros.world.errors import WorldModelError
from skiros.world.graph_index import GraphIndex
from skiros.world.transaction import Transaction
from skiros.world.world_model import WorldModel

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ServerLimits:
    """What one request may ask of the server."""

    #: a request payload larger than this gets an error reply without being read
    max_request_bytes: int = 16 * 2**20
    #: statements one tell may add and remove together
    max_tell_triples: int = 500_000
    #: commits kept for ``…/wm/log`` (a client further behind re-syncs from a snapshot)
    history: int = 2000
    #: commits in one ``…/wm/log`` reply (the client asks again for the rest)
    log_batch: int = 500


class WorldServer:
    """Serves ``wm`` on ``session`` as the world ``world`` (see the module docstring).

    Write to a served world only through tells or :meth:`transaction`, which keep commits and
    their publication in one order.
    """

    def __init__(
        self, wm: WorldModel, session: zenoh.Session, world: str, *, limits: ServerLimits | None = None
    ) -> None:
        self.wm = wm
        self.session = session
        self.keys = WorldKeys(world)
        self.limits = limits or ServerLimits()
        #: changes with sequence numbers within this epoch; a new server process is a new epoch
        self.epoch = uuid.uuid4().hex[:16]
        self._iri_predicates = frozenset(wm._object_predicates | {ns.RDF_TYPE})
        self._commit_lock = threading.RLock()
        self._history: deque[tuple[int, bytes]] = deque(maxlen=self.limits.history)
        #: element -> the version that last changed it (elements not in it: unchanged since ``_floor``)
        self._changed_at: dict[str, int] = {}
        self._floor = wm.revision
        self._last_commit = threading.local()
        self._entities: list[Any] = []
        self._subscription: Any = None
        self._publisher: zenoh.Publisher | None = None
        self._ontology_reply = self._ontology_payload()
        self._snapshot_cache: tuple[int, bytes] | None = None

    # -- lifecycle ----------------------------------------------------------------------
    def start(self) -> None:
        """Declare the key space and the liveliness token (the token last: it means ready)."""
        keys, session = self.keys, self.session
        self._publisher = session.declare_publisher(
            keys.changes, encoding=ENCODING, congestion_control=zenoh.CongestionControl.DROP
        )
        self._subscription = self.wm.subscribe(self._committed)
        handlers: dict[str, Callable[[str, Mapping[str, Any]], bytes]] = {
            keys.asks: self._ask,
            keys.tell: self._tell,
            keys.log: self._log,
            keys.snapshot: self._snapshot,
            keys.ontology: lambda _key, request: self._ontology(request),
        }
        for key, handler in handlers.items():
            self._entities.append(session.declare_queryable(key, self._serving(handler)))
        self._entities.append(session.liveliness().declare_token(keys.alive))

    def close(self) -> None:
        """Withdraw the token first (clients see the server go), then everything else."""
        undeclare(self._entities)
        if self._publisher is not None:
            self._publisher.undeclare()
            self._publisher = None
        if self._subscription is not None:
            self._subscription.cancel()
            self._subscription = None

    @contextmanager
    def transaction(self) -> Iterator[Transaction]:
        """A transaction of the server's own process, ordered with the tells."""
        with self._commit_lock, self.wm.transaction() as tx:
            yield tx

    # -- serving ------------------------------------------------------------------------
    def _serving(self, handler: Callable[[str, Mapping[str, Any]], bytes]) -> Callable[[zenoh.Query], None]:
        """The Zenoh callback of a queryable: read the request, answer it, or answer why not."""
        limit = self.limits.max_request_bytes

        def serve(query: zenoh.Query) -> None:
            key = str(query.key_expr)
            with query:
                try:
                    if "*" in key or "$" in key:
                        raise RequestError(f"{key}: wildcard queries are not served; ask one key of {self.keys.wm}/…")
                    payload = query.payload
                    size = len(payload) if payload is not None else 0
                    if size > limit:
                        raise RequestError(f"{key}: a request of {size} bytes is more than the limit of {limit}")
                    request = loads(payload.to_bytes(), key) if payload is not None and size else {"format": 1}
                    reply = handler(key, request)
                except Exception as exc:  # every request gets an answer; the server keeps serving
                    if isinstance(exc, (WorldModelError, KeyError)):
                        log.debug("refused %s: %s", key, exc)
                    else:
                        log.exception("error serving %s", key)
                    self._answer(query, None, error_payload(exc))
                    return
                self._answer(query, reply, None)

        return serve

    @staticmethod
    def _answer(query: zenoh.Query, reply: bytes | None, error: bytes | None) -> None:
        try:
            if reply is not None:
                query.reply(query.key_expr, reply, encoding=ENCODING)
            else:
                query.reply_err(error, encoding=ENCODING)
        except zenoh.ZError as exc:  # the querier went away; nothing to tell it
            log.debug("cannot answer %s: %s", query.key_expr, exc)

    def _versioned(self, result: Mapping[str, Any], version: int) -> bytes:
        return dumps({"epoch": self.epoch, "version": version, **result})

    # -- ask ----------------------------------------------------------------------------
    def _ask(self, key: str, request: Mapping[str, Any]) -> bytes:
        kind = key.rsplit("/", 1)[-1]
        wm = self.wm
        if kind == "version":
            fields(request, "ask version")
            return self._versioned({}, wm.revision)
        ask = ASKS.get(kind)
        if ask is None:
            raise RequestError(f"{key}: unknown ask '{kind}' (known: {', '.join(ASK_KINDS)})")
        if kind == "sparql":  # the store answers from its own snapshot; the version is a lower bound
            version = wm.revision
            return self._versioned(ask(wm, request), version)
        with wm.reading():
            return self._versioned(ask(wm, request), wm.revision)

    # -- tell ---------------------------------------------------------------------------
    def _tell(self, key: str, request: Mapping[str, Any]) -> bytes:
        f = fields(
            request,
            "tell",
            {"epoch": str, "base": int, "added": dict, "removed": dict},
            {"touched": list, "created": list, "client": str},
        )
        added = unpack_triples(f["added"], self._iri_predicates, "tell 'added'")
        removed = unpack_triples(f["removed"], self._iri_predicates, "tell 'removed'")
        if len(added) + len(removed) > self.limits.max_tell_triples:
            raise RequestError(
                f"tell: {len(added) + len(removed)} statements is more than the {self.limits.max_tell_triples} one tell may change"
            )
        touched = _strings(f.get("touched", []), "tell 'touched'")
        created = _strings(f.get("created", []), "tell 'created'")
        wm = self.wm
        with self._commit_lock:
            self._check_fresh(f["epoch"], f["base"], added, removed, touched, created)
            self._last_commit.data = None
            try:
                with wm.transaction() as tx:
                    index = wm._index
                    for s, p, o in removed:
                        if not _holds(index, s, p, o):
                            raise RequestError(
                                f"tell: removes '{wm.ns.compact(s)} {wm.ns.compact(p)} {o!r:.80}', which the world does not hold"
                            )
                        tx.remove_triple(s, p, o)
                    for s, p, o in added:
                        tx.add_triple(s, p, o)
            except (ValueError, TypeError) as exc:  # a term the store cannot hold (an IRI with spaces, …)
                raise RequestError(f"tell: {exc}") from None
            data = self._last_commit.data
            if data is None:  # nothing changed: the reply names the version the world is at
                return self._versioned({}, wm.revision)
            return data

    def _check_fresh(
        self,
        epoch: str,
        base: int,
        added: list[tuple[str, str, object]],
        removed: list[tuple[str, str, object]],
        touched: list[str],
        created: list[str],
    ) -> None:
        """Refuse a tell computed on a replica older than a change to what it touches."""
        wm, short = self.wm, self.wm.ns.compact
        version = wm.revision
        if epoch != self.epoch:
            raise ConflictError(
                f"the tell was computed on another server epoch ({epoch}; this server is {self.epoch}): "
                "the server restarted, re-sync and retry",
                version=version,
            )
        if base > version:
            raise RequestError(f"tell: base version {base} is ahead of the server's version {version}")
        duplicates = [e for e in created if wm.exists(e)]
        if duplicates:
            raise ConflictError(
                f"an element with the id {short(duplicates[0])} already exists; nothing was applied",
                tuple(duplicates),
                version,
            )
        elements = set(touched)
        for s, p, o in (*added, *removed):
            elements.add(s)
            if p in wm._object_predicates:
                elements.add(o)  # type: ignore[arg-type]
        changed_at, floor = self._changed_at, self._floor
        stale = sorted(e for e in elements if changed_at.get(e, floor) > base)
        if stale:
            names = ", ".join(short(e) for e in stale[:3]) + (" …" if len(stale) > 3 else "")
            raise ConflictError(
                f"{len(stale)} element(s) changed since version {base} (now {version}): {names}; nothing was applied",
                tuple(stale),
                version,
            )

    def _committed(self, change: ChangeSet) -> None:
        """Every commit of the served world: remember it, publish it once, keep it for the log."""
        commit = Commit(self.epoch, change.revision, change.added, change.removed, time.time())
        data = encode_commit(commit, self._iri_predicates)
        changed_at, objects = self._changed_at, self.wm._object_predicates
        for s, p, o in (*change.added, *change.removed):
            changed_at[s] = change.revision
            if p in objects:
                changed_at[o] = change.revision  # type: ignore[index]
        self._history.append((change.revision, data))
        self._last_commit.data = data
        if self._publisher is not None:
            self._publisher.put(data)

    # -- catching up --------------------------------------------------------------------
    def _log(self, key: str, request: Mapping[str, Any]) -> bytes:
        """The commits from ``from`` on (at most ``log_batch``), or HistoryGone if some are no longer kept."""
        f = fields(request, "log", {"epoch": str, "from": int})
        with self._commit_lock:
            version = self.wm.revision
            start = f["from"]
            if f["epoch"] != self.epoch:
                raise HistoryGoneError(f"log: the server restarted (epoch {self.epoch}); take a snapshot")
            if start > version + 1 or start < 1:
                raise RequestError(f"log: 'from' must be in 1..{version + 1}, not {start}")
            oldest = self._history[0][0] if self._history else version + 1
            if start < oldest or start <= self._floor:
                raise HistoryGoneError(
                    f"log: commits from {start} are no longer kept (the oldest kept is {oldest}); take a snapshot"
                )
            batch = [data for seq, data in self._history if seq >= start][: self.limits.log_batch]
        head = dumps({"epoch": self.epoch, "version": version, "changes": []})
        return head[:-2] + b",".join(batch) + b"]}"

    def _snapshot(self, key: str, request: Mapping[str, Any]) -> bytes:
        """The whole world graph; clients joining at one version share one encoding of it."""
        fields(request, "snapshot")
        with self.wm.reading():
            version = self.wm.revision
            cached = self._snapshot_cache
            if cached is not None and cached[0] == version:
                return cached[1]
            triples = list(self.wm._index.triples())
        data = self._versioned({"triples": pack_triples(triples, self._iri_predicates)}, version)
        self._snapshot_cache = (version, data)
        return data

    def _ontology(self, request: Mapping[str, Any]) -> bytes:
        fields(request, "ontology")
        return self._ontology_reply

    def _ontology_payload(self) -> bytes:
        wm = self.wm

        def ntriples(triples: list[ox.Triple]) -> str:
            return (ox.serialize(triples, format=ox.RdfFormat.N_TRIPLES) or b"").decode() if triples else ""

        return dumps(
            {
                "epoch": self.epoch,
                "namespace": wm.namespace,
                "prefixes": wm.ns.prefixes,
                "ontology": ntriples(wm.ontology.triples),
                "header": ntriples(list(wm.header)),
            }
        )


def _strings(values: list[Any], what: str) -> list[str]:
    if not all(isinstance(v, str) for v in values):
        raise RequestError(f"{what}: must be a list of element IRIs")
    return values


def _holds(index: GraphIndex, s: str, p: str, o: object) -> bool:
    """True if the world holds exactly ``s p o`` (1, 1.0 and True are different values)."""
    values = index.types.get(s, ()) if p == ns.RDF_TYPE else index.values(s, p)
    return any(v == o and type(v) is type(o) for v in values)
