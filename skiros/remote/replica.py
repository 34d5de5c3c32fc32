"""``RemoteWorldModel``: a world model whose truth is a server in another process.

It *is* a :class:`~skiros.world.WorldModel` — the replica — so every read (``element``,
``instances_of``, ``pose_of``, SPARQL, …) is answered locally at in-process speed, and the
skills, the planner and the task manager use it unchanged. (Its RDF store, which only SPARQL
needs, is filled on the first query and kept up to date from then on.) What differs is how it changes:

* it follows the server's change stream and applies each commit once, in the server's
  sequence order, so the replica is always exactly some server version (``revision``, within
  the server's ``epoch``). A commit missing from the stream is fetched from the server's log;
  a replica too far behind, or of a restarted server, re-syncs from a snapshot;
* a transaction block runs on the replica (its reads see its writes, the sanity checks run
  here first), then is rolled back locally and sent to the server as one tell. The commit comes
  back in the reply (or the stream, whichever is first) and is applied in order; the block
  returns once the replica has it. A tell touching elements that another client changed since
  the replica's version is refused with :class:`~skiros.remote.errors.ConflictError` (after
  which the replica is at least as fresh as the server was when it refused);
  ``for attempt in wm.transaction(retries=N): with attempt as tx: …`` re-runs the block on a
  fresher replica instead.

Subscribers (``wm.subscribe``) see every server commit once, whoever made it; after a re-sync
from a snapshot they see one change holding the difference. New element ids carry this
client's tag (``Part-1a2b3c4d-1``), so two clients never mint the same one.
"""

from __future__ import annotations

import hashlib
import logging
import os
import threading
import time
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager
from typing import Any

import pyoxigraph as ox
import zenoh

from skiros.remote.client import DEFAULT_SNAPSHOT_TIMEOUT, DEFAULT_TIMEOUT, WorldClient
from skiros.remote.errors import ConflictError, HistoryGoneError, RemoteError
from skiros.remote.keys import WorldAddress
from skiros.remote.payloads import Commit, Triple, decode_commit, fields, loads, pack_triples, unpack_triples
from skiros.world import namespaces as ns
from skiros.world.changes import ChangeSet
from skiros.world.ontology import Ontology
from skiros.world.sanity import check_elements
from skiros.world.store import WORLD_GRAPH
from skiros.world.transaction import Transaction
from skiros.world.world_model import WorldModel

log = logging.getLogger(__name__)

#: how long a writer waits for the stream to bring the commits before its own, then reads the log
DEFAULT_REPLY_WAIT = 0.5
_MAX_LOG_READS = 1000


class RemoteWorldModel(WorldModel):
    """A replica of the world served at ``client``'s address (see the module docstring).

    Build one with :meth:`connect`; :meth:`close` it when done.
    """

    def __init__(self, client: WorldClient, *, reply_wait: float = DEFAULT_REPLY_WAIT) -> None:
        info = client.request(client.keys.ontology, what="ontology", timeout=client.snapshot_timeout)
        f = fields(
            info,
            "ontology",
            {"epoch": str, "namespace": str, "prefixes": dict, "ontology": str, "header": str},
            {"version": int},
        )
        ontology = Ontology.from_triples(_parse_ntriples(f["ontology"]), f["prefixes"])
        super().__init__(ontology, namespace=f["namespace"], create_root=False)
        for prefix, iri in f["prefixes"].items():
            self.ns.bind(prefix, iri)
        self.header = _parse_ntriples(f["header"])
        self.client = client
        self.reply_wait = reply_wait
        #: the server epoch this replica follows (a restarted server has a new one)
        self.epoch: str | None = None
        self._iri_predicates = frozenset(self._object_predicates | {ns.RDF_TYPE})
        self._apply_lock = threading.RLock()  # one applier at a time; notifications in order
        self._pending: dict[int, Commit] = {}
        self._applied = threading.Condition()
        self._subscriber: zenoh.Subscriber | None = None
        self._following = False
        self._server_gone = False
        self._store_filled = False  # the local RDF store is filled on the first SPARQL query
        self._closed = False
        #: re-syncs from a snapshot so far (the first one is the connection)
        self.resyncs = 0
        #: the server's wall-clock time (``time.time()``) of the last commit applied here, None after a snapshot
        self.commit_time: float | None = None
        self.resume()
        self._presence = client.watch_server(self._on_presence)

    @classmethod
    def connect(
        cls,
        address: WorldAddress | str,
        *,
        timeout: float = DEFAULT_TIMEOUT,
        snapshot_timeout: float = DEFAULT_SNAPSHOT_TIMEOUT,
        zenoh_config: str | os.PathLike[str] | None = None,
    ) -> RemoteWorldModel:
        """A replica of the world at ``zenoh://HOST:PORT/WORLD``; every request bounded by ``timeout`` seconds."""
        client = WorldClient(address, timeout=timeout, snapshot_timeout=snapshot_timeout, zenoh_config=zenoh_config)
        try:
            return cls(client)
        except BaseException:
            client.close()
            raise

    @property
    def version(self) -> tuple[str | None, int]:
        """(server epoch, server version) of the replica."""
        return self.epoch, self.revision

    def close(self) -> None:
        """Stop following the server and close the session (again: nothing)."""
        with self._apply_lock:
            if self._closed:
                return
            self._closed = True
            self._pending.clear()
        self.client.close()
        super().close()

    # -- following the server -----------------------------------------------------------
    def pause(self) -> None:
        """Stop receiving the change stream (tools and tests: a replica that misses commits)."""
        with self._apply_lock:
            self._following = False  # samples already on their way are dropped too
            if self._subscriber is not None:
                self._subscriber.undeclare()
                self._subscriber = None

    def resume(self) -> None:
        """Follow the change stream again and catch up on what was missed (log, else snapshot)."""
        with self._apply_lock:
            self._following = True
            if self._subscriber is None:
                self._subscriber = self.client.subscribe_changes(self._on_sample)
            if self.epoch is None:
                self._resync()
            else:
                self._catch_up()

    def sync(self) -> None:
        """Catch up with the server now (the replica is at its current version when this returns)."""
        with self._apply_lock:
            self._catch_up()

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            commit = decode_commit(loads(sample.payload.to_bytes(), "change"), self._iri_predicates)
            self._receive(commit, from_stream=True)
        except Exception:  # never kill Zenoh's thread; the next commit or tell catches up
            log.exception("cannot apply a change of %s", self.client.address)

    def _on_presence(self, alive: bool) -> None:
        """The server's token came or went: a server that comes back is caught up with (a restart: re-synced)."""
        was_gone, self._server_gone = self._server_gone, not alive
        if alive and was_gone and self._following and not self._closed:
            try:
                self.sync()  # a restarted server is a new epoch: this re-syncs from its snapshot
            except RemoteError as exc:
                log.warning("cannot catch up with %s: %s", self.client.address, exc)

    def _receive(self, commit: Commit, *, from_stream: bool) -> None:
        with self._apply_lock:
            if self._closed or (from_stream and not self._following):
                return
            if commit.epoch != self.epoch:
                if from_stream:
                    self._resync()
                return
            if commit.seq > self.revision:
                self._pending[commit.seq] = commit
            self._drain()
            if from_stream and self._pending:  # the stream is ordered: a hole in it is a lost commit
                self._catch_up()

    def _drain(self) -> None:
        """Apply the pending commits that follow the replica's version, in order (apply lock held)."""
        pending = self._pending
        while True:
            commit = pending.pop(self.revision + 1, None)
            if commit is None:
                break
            self.commit_time = commit.time
            self._apply(commit.added, commit.removed, commit.seq)
        for seq in [s for s in pending if s <= self.revision]:
            del pending[seq]

    def _apply(
        self, added: tuple[Triple, ...] | list[Triple], removed: tuple[Triple, ...] | list[Triple], seq: int
    ) -> None:
        with self._lock:
            index = self._index
            for t in removed:
                index.remove(*t)
            for t in added:
                index.add(*t)
            if self._store_filled:
                self._store.apply(WORLD_GRAPH, [self._to_ox(t) for t in added], [self._to_ox(t) for t in removed])
            self.revision = seq
        with self._applied:
            self._applied.notify_all()
        if added or removed:
            self._notify(ChangeSet(tuple(added), tuple(removed), seq))

    def _catch_up(self) -> None:
        """Read the commits after the replica's version from the server's log (apply lock held)."""
        if self.epoch is None:
            self._resync()
            return
        keys = self.client.keys
        for _ in range(_MAX_LOG_READS):
            try:
                reply = self.client.request(keys.log, {"epoch": self.epoch, "from": self.revision + 1}, what="log")
            except HistoryGoneError:
                self._resync()
                return
            f = fields(reply, "log", {"epoch": str, "version": int, "changes": list})
            commits = [decode_commit(c, self._iri_predicates) for c in f["changes"] if isinstance(c, dict)]
            for commit in commits:
                if commit.seq > self.revision:
                    self._pending[commit.seq] = commit
            self._drain()
            if self.revision >= f["version"] or not commits:
                return

    def _resync(self) -> None:
        """Replace the replica by the server's snapshot, as one change (apply lock held)."""
        reply = self.client.request(self.client.keys.snapshot, what="snapshot", timeout=self.client.snapshot_timeout)
        f = fields(reply, "snapshot", {"epoch": str, "version": int, "triples": dict})
        target = {_key(t): t for t in unpack_triples(f["triples"], self._iri_predicates, "snapshot")}
        with self._lock:  # only appliers change the replica, and this one holds the apply lock
            current = {_key(t): t for t in self._index.triples()}
        removed = [t for k, t in current.items() if k not in target]
        added = [t for k, t in target.items() if k not in current]
        self.epoch, self.commit_time = f["epoch"], None
        self._apply(added, removed, f["version"])
        self._pending = {s: c for s, c in self._pending.items() if c.epoch == self.epoch and s > self.revision}
        self.resyncs += 1
        self._drain()

    def _wait_for(self, epoch: str, seq: int) -> None:
        """Return once the replica holds commit ``seq`` (the stream first, then the log)."""
        deadline = time.monotonic() + self.reply_wait
        with self._applied:
            while self.revision < seq and self.epoch == epoch:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                self._applied.wait(remaining)
        if self.revision < seq and self.epoch == epoch:
            try:
                self.sync()
            except RemoteError as exc:  # the commit is the server's; the replica catches up later
                log.warning("commit %d is applied on the server but not yet here: %s", seq, exc)

    def sparql(self, query: str) -> Any:
        """SPARQL over the replica (see :meth:`skiros.world.world_model.WorldModel.sparql`); its store is filled on first use."""
        with self._lock:
            if not self._store_filled:
                self._store.replace_graph(WORLD_GRAPH, self.world_triples())
                self._store_filled = True
            return super().sparql(query)

    # -- tell ---------------------------------------------------------------------------
    def transaction(self, retries: int = 0) -> TransactionBlock:
        """A block of changes sent to the server as one tell (see the module docstring).

        ``with wm.transaction() as tx:`` tries once; a conflict raises ConflictError.
        ``for attempt in wm.transaction(retries=N): with attempt as tx: …`` runs the block
        again (up to N more times) on a fresher replica after a conflict.
        """
        return TransactionBlock(self, retries)

    @contextmanager
    def _attempt(self) -> Iterator[Transaction]:
        me = threading.get_ident()
        if self._tx is not None and self._tx_owner == me:  # nested blocks join the outer one
            yield self._tx
            return
        with self._lock:
            tx = Transaction(self)
            self._tx, self._tx_owner = tx, me
            epoch, base = self.epoch, self.revision
            try:
                yield tx
                added, removed = tx.net_changes()
                check_elements(self, tx.touched, added, removed)
            finally:
                tx.rollback()
                self._tx, self._tx_owner = None, None
            created = sorted({s for s, p, _ in added if p == ns.RDF_TYPE and s not in self._index.types})
            touched = sorted(tx.touched)
        if not added and not removed:
            return
        request = {
            "epoch": epoch,
            "base": base,
            "added": pack_triples(added, self._iri_predicates),
            "removed": pack_triples(removed, self._iri_predicates),
            "touched": touched,
            "created": created,
            "client": self.client.tag,
        }
        try:
            reply = self.client.request(self.client.keys.tell, request, what="tell")
        except ConflictError as conflict:  # the replica is stale: bring it up to date for the next try
            self._refresh_after(conflict)
            raise
        if "seq" in reply:
            if self._lock._is_owned():  # type: ignore[attr-defined]
                # nested in reading(): the applier needs the lock this thread holds, so the
                # commit shows when that block ends (the stream brings it), not here
                return
            commit = decode_commit(reply, self._iri_predicates)
            self._receive(commit, from_stream=False)
            self._wait_for(commit.epoch, commit.seq)

    def _refresh_after(self, conflict: ConflictError) -> None:
        """Bring the replica to at least the version a conflict was refused at."""
        if conflict.version is not None and self.epoch is not None:
            self._wait_for(self.epoch, conflict.version)
        else:
            self.sync()

    def _new_id(self, cls: str) -> str:
        """``<Class>-<client tag>-<n>``: the in-process scheme, on a local name that carries this client's tag."""
        return super()._new_id(f"{cls}-{self.client.tag}")


class TransactionBlock:
    """What :meth:`RemoteWorldModel.transaction` returns: a ``with`` block, or attempts to iterate."""

    def __init__(self, wm: RemoteWorldModel, retries: int) -> None:
        if retries < 0:
            raise ValueError(f"retries must be 0 or more, not {retries}")
        self._wm, self._retries = wm, retries
        self._context: AbstractContextManager[Transaction] | None = None

    def __enter__(self) -> Transaction:
        if self._retries:
            raise TypeError(
                "a with-block cannot run twice: to retry after conflicts write "
                "`for attempt in wm.transaction(retries=N): with attempt as tx: ...`"
            )
        self._context = self._wm._attempt()
        return self._context.__enter__()

    def __exit__(self, *exc: Any) -> bool | None:
        assert self._context is not None
        return self._context.__exit__(*exc)

    def __iter__(self) -> Iterator[Attempt]:
        for number in range(self._retries + 1):
            attempt = Attempt(self._wm, last=number == self._retries)
            yield attempt
            if not attempt.entered:
                raise TypeError("each attempt of wm.transaction(retries=N) must be entered: `with attempt as tx:`")
            if attempt.committed:
                return


class Attempt:
    """One run of a retried transaction block; a conflict on any but the last run is swallowed."""

    def __init__(self, wm: RemoteWorldModel, *, last: bool) -> None:
        self._wm, self._last = wm, last
        self._context: AbstractContextManager[Transaction] | None = None
        self.entered = self.committed = False
        self.conflict: ConflictError | None = None

    def __enter__(self) -> Transaction:
        self.entered = True
        self._context = self._wm._attempt()
        return self._context.__enter__()

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> bool:
        assert self._context is not None
        try:
            self._context.__exit__(exc_type, exc, tb)
        except ConflictError as conflict:  # refused by the server (the replica is fresh again)
            if self._last:
                raise
            self.conflict = conflict
            return True
        if exc_type is None:
            self.committed = True
            return False
        if issubclass(exc_type, ConflictError) and not self._last:  # raised inside the block
            self.conflict = exc
            self._wm.sync()
            return True
        return False


def fingerprint(wm: WorldModel) -> str:
    """A hash of every triple of a world (order-free, 1, 1.0 and True apart): equal worlds, equal prints."""
    lines = sorted(f"{s} {p} {type(o).__name__} {o!r}" for s, p, o in wm._index.triples())
    return hashlib.sha256("\n".join(lines).encode()).hexdigest()


def _key(t: Triple) -> tuple[str, str, type, object]:
    """A triple as a set key that keeps 1, 1.0 and True apart."""
    s, p, o = t
    return s, p, type(o), o


def _parse_ntriples(text: str) -> list[ox.Triple]:
    if not text:
        return []
    return [ox.Triple(q.subject, q.predicate, q.object) for q in ox.parse(text.encode(), format=ox.RdfFormat.N_TRIPLES)]
