"""Replicas against a server in another process: conflicts, retries, gaps, re-syncs, killed processes."""

from __future__ import annotations

import json
import signal
import subprocess
from collections.abc import Callable

import pytest

from skiros.remote import ConflictError, RemoteWorldModel
from skiros.remote.asks import pose_from_json
from skiros.remote.replica import fingerprint
from skiros.world import SanityCheckError
from tests.remote.conftest import ServerProcess, wait_until
from tests.remote.worker import shift_x

pytestmark = pytest.mark.timeout(120)  # every wait on a worker process is bounded

PARTS = [":alternator_1", ":alternator_2", ":compressor_1"]


def read_event(worker: subprocess.Popen[str], event: str, timeout: float = 60.0) -> dict:
    """The next JSON line of ``worker`` with this ``event`` (bounded in lines and, by the test timeout, in time)."""
    assert worker.stdout is not None
    for _ in range(100_000):
        line = worker.stdout.readline()
        if not line:
            err = worker.stderr.read() if worker.stderr else ""
            pytest.fail(f"worker ended before '{event}':\n{err}")
        record = json.loads(line)
        if record["event"] == event:
            return record
    pytest.fail(f"no '{event}' from the worker")


def x_of(wm: RemoteWorldModel, element: str) -> float:
    return wm.local_pose(element).position[0]


def server_x(wm: RemoteWorldModel, element: str) -> float:
    """The x of an element's local pose, as the server holds it (a server-side ask)."""
    return wm.client.ask("element", id=element)["element"]["pose"][0]


def test_a_replica_reads_locally_what_the_server_holds(server: ServerProcess, client_factory: Callable) -> None:
    wm = client_factory(server.url)
    assert wm.epoch is not None and wm.revision >= 1
    assert set(wm.instances_of("kit:Alternator")) == {wm.iri(p) for p in PARTS[:2]} | {wm.iri(":alternator_3")}
    assert wm.pose_of(":alternator_1") == pose_from_json(wm.client.ask("pose_of", id=":alternator_1")["pose"])
    assert wm.client.ask("children", id=":pallet")["children"] == wm.children_of(":pallet")
    rows = wm.sparql("SELECT ?p WHERE { ?p a kit:Alternator }")
    assert len(rows) == len(wm.client.ask("sparql", query="SELECT ?p WHERE { ?p a kit:Alternator }")["rows"])


def test_writes_reach_every_replica_and_subscribers_see_each_commit_once(
    server: ServerProcess, client_factory: Callable
) -> None:
    writer, reader = client_factory(server.url), client_factory(server.url)
    seen: list[int] = []
    reader.subscribe(lambda change: seen.append(change.revision))
    start = writer.revision
    for _ in range(20):
        with writer.transaction() as tx:
            shift_x(tx, writer, ":alternator_1", 0.5)
    wait_until(lambda: reader.revision == writer.revision, what="the reader to follow")
    assert seen == list(range(start + 1, start + 21))
    assert x_of(reader, ":alternator_1") == x_of(writer, ":alternator_1")
    assert fingerprint(reader) == fingerprint(writer)


def test_a_tell_refused_by_the_servers_checks_changes_nothing(server: ServerProcess, client_factory: Callable) -> None:
    wm = client_factory(server.url)
    before = wm.revision
    with pytest.raises(SanityCheckError, match=r"\[cycle\]"):
        with wm.transaction() as tx:
            tx.reparent(":pallet", ":alternator_1")
    with pytest.raises(SanityCheckError, match="already exists"):
        with wm.transaction() as tx:
            tx.add_element("kit:Alternator", id=":alternator_1", parent=":pallet")
    assert wm.revision == before and wm.client.ask("version")["version"] == before
    assert wm.parent_of(":pallet") != wm.iri(":alternator_1")


def test_a_conflicting_tell_is_refused_and_a_retry_runs_on_a_fresh_replica(
    server: ServerProcess, client_factory: Callable
) -> None:
    a, b = client_factory(server.url), client_factory(server.url)
    b.pause()  # b misses a's change, so its next tell is computed on an older version
    with a.transaction() as tx:
        shift_x(tx, a, ":alternator_1", 1.0)
    stale = x_of(b, ":alternator_1")
    with pytest.raises(ConflictError, match="changed since version") as conflict:
        with b.transaction() as tx:
            shift_x(tx, b, ":alternator_1", 10.0)
    assert b.iri(":alternator_1") in conflict.value.elements
    assert server_x(a, ":alternator_1") == stale + 1.0  # nothing of b's applied
    runs = 0
    for attempt in b.transaction(retries=3):
        with attempt as tx:
            runs += 1
            shift_x(tx, b, ":alternator_1", 10.0)
    assert runs == 1  # the refusal above already brought b up to date
    b.resume()
    wait_until(lambda: a.revision == b.revision, what="a to see b's change")
    assert x_of(a, ":alternator_1") == x_of(b, ":alternator_1") == stale + 11.0


def test_retries_re_run_the_block_after_a_conflict(server: ServerProcess, client_factory: Callable) -> None:
    a, b = client_factory(server.url), client_factory(server.url)
    b.pause()
    with a.transaction() as tx:
        shift_x(tx, a, ":compressor_1", 1.0)
    start = x_of(a, ":compressor_1")
    runs = 0
    for attempt in b.transaction(retries=2):
        with attempt as tx:
            runs += 1
            shift_x(tx, b, ":compressor_1", 2.0)
    assert runs == 2 and attempt.committed
    assert server_x(b, ":compressor_1") == start + 2.0
    with pytest.raises(TypeError, match="cannot run twice"):
        with b.transaction(retries=2):
            pass


def test_new_ids_of_two_clients_never_collide(server: ServerProcess, client_factory: Callable) -> None:
    a, b = client_factory(server.url), client_factory(server.url)
    ids_a = [_add_part(a) for _ in range(3)]
    ids_b = [_add_part(b) for _ in range(3)]
    assert not set(ids_a) & set(ids_b)
    wait_until(lambda: all(b.exists(e) for e in ids_a), what="b to see a's parts")
    b.pause()  # b does not see a's next part, then tries to create one with the same id
    _add_part(a, id=":twin")
    with pytest.raises(ConflictError, match="already exists"):
        _add_part(b, id=":twin", retries=0)


def _add_part(wm: RemoteWorldModel, id: str | None = None, retries: int = 5) -> str:
    """A new part on the pallet (the pallet changes too: a retry if another client just added one)."""
    for attempt in wm.transaction(retries=retries):
        with attempt as tx:
            part = tx.add_element("kit:Alternator", parent=":pallet", id=id)
    return part


def test_a_replica_that_missed_commits_catches_up_from_the_log(server: ServerProcess, client_factory: Callable) -> None:
    a, b = client_factory(server.url), client_factory(server.url)
    seen: list[int] = []
    b.subscribe(lambda change: seen.append(change.revision))
    b.pause()
    start = b.revision
    for _ in range(5):
        with a.transaction() as tx:
            shift_x(tx, a, ":alternator_2", 1.0)
    assert b.revision == start  # paused: nothing arrived
    b.resume()
    assert b.revision == a.revision and fingerprint(b) == fingerprint(a)
    assert seen == list(range(start + 1, start + 6)) and b.resyncs == 1  # the one at connect


def test_a_gap_in_the_stream_is_noticed_at_the_next_commit(server: ServerProcess, client_factory: Callable) -> None:
    a, b = client_factory(server.url), client_factory(server.url)
    b.pause()
    for _ in range(3):
        with a.transaction() as tx:
            shift_x(tx, a, ":alternator_2", 1.0)
    missed = b.revision
    b._following, b._subscriber = True, b.client.subscribe_changes(b._on_sample)  # listening, not caught up
    for _ in range(20):  # commit until the new subscription delivers one (it takes a moment to reach the server)
        with a.transaction() as tx:
            shift_x(tx, a, ":alternator_2", 1.0)
        try:
            wait_until(lambda: b.revision > missed, timeout=0.2)
            break
        except pytest.fail.Exception:
            continue
    wait_until(lambda: b.revision == a.revision, what="b to fill the gap")
    assert fingerprint(b) == fingerprint(a) and b.resyncs == 1  # filled from the log, not a snapshot


def test_a_replica_behind_the_kept_history_resyncs_from_a_snapshot(
    server_factory: Callable, client_factory: Callable
) -> None:
    server = server_factory(args=("--history", "3"))
    a, b = client_factory(server.url), client_factory(server.url)
    seen: list[int] = []
    b.subscribe(lambda change: seen.append(change.revision))
    b.pause()
    for _ in range(10):
        with a.transaction() as tx:
            shift_x(tx, a, ":alternator_3", 1.0)
    b.resume()
    assert b.resyncs == 2 and b.revision == a.revision and fingerprint(b) == fingerprint(a)
    assert seen == [a.revision]  # one change holding the difference


def test_two_clients_writing_the_same_elements_never_leave_replicas_different(
    server: ServerProcess, client_factory: Callable, start_worker: Callable
) -> None:
    observer = client_factory(server.url)
    start = {p: x_of(observer, p) for p in PARTS}
    workers = [start_worker("increment", server.url, "150", str(seed), *PARTS) for seed in (1, 2)]
    try:
        done = [read_event(w, "done") for w in workers]
        for w in workers:  # both have finished writing: let them report their replicas
            assert w.stdin is not None
            w.stdin.write("report\n")
            w.stdin.flush()
        finals = [read_event(w, "final") for w in workers]
    finally:
        for w in workers:
            w.kill()
            w.wait(10)
    assert [d["done"] for d in done] == [150, 150]
    observer.sync()
    assert finals[0]["version"] == finals[1]["version"] == observer.revision
    assert finals[0]["digest"] == finals[1]["digest"] == fingerprint(observer)
    assert sum(x_of(observer, p) - start[p] for p in PARTS) == pytest.approx(300.0)  # no increment lost


def test_a_killed_client_leaves_no_half_applied_transaction(
    server: ServerProcess, client_factory: Callable, start_worker: Callable
) -> None:
    observer = client_factory(server.url)
    before = fingerprint(observer)
    holder = start_worker("hold", server.url)
    read_event(holder, "in-block")
    holder.send_signal(signal.SIGKILL)
    holder.wait(10)
    observer.sync()
    assert not observer.exists(":half_written") and fingerprint(observer) == before

    x1, x2 = x_of(observer, ":alternator_1"), x_of(observer, ":alternator_2")
    writer = start_worker("pairs", server.url)
    for _ in range(20):
        committed = read_event(writer, "committed")
    writer.send_signal(signal.SIGKILL)  # in the middle of its stream of tells
    writer.wait(10)
    observer.sync()
    moved1, moved2 = x_of(observer, ":alternator_1") - x1, x_of(observer, ":alternator_2") - x2
    assert moved1 == moved2 >= 20  # both of every pair, or neither
    assert observer.revision >= committed["version"]


def test_a_tell_inside_a_reading_block_shows_once_the_block_ends(
    server: ServerProcess, client_factory: Callable
) -> None:
    wm = client_factory(server.url)
    start = x_of(wm, ":alternator_1")
    with wm.reading():  # holds the replica's lock: the commit cannot be applied inside
        with wm.transaction() as tx:
            shift_x(tx, wm, ":alternator_1", 1.0)
    wait_until(lambda: x_of(wm, ":alternator_1") == start + 1.0, what="the commit to be applied")


def test_sparql_on_a_replica_follows_the_commits(server: ServerProcess, client_factory: Callable) -> None:
    a, b = client_factory(server.url), client_factory(server.url)
    query = "SELECT ?p WHERE { :gripper skiros:contain ?p }"
    assert b.sparql(query) == []  # fills b's store
    with a.transaction() as tx:
        tx.reparent(":alternator_1", ":gripper")
    wait_until(lambda: b.revision == a.revision, what="b to follow")
    assert b.sparql(query) == [{"p": b.iri(":alternator_1")}]
    assert b.sparql(query) == a.sparql(query) == a.client.ask("sparql", query=query)["rows"]
