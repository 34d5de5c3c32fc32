"""Exposure and access: user/password authentication, read-only users enforced by the server, timeouts."""

from __future__ import annotations

import json
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from skiros.remote import AccessDeniedError, RemoteWorldModel, ServerUnavailableError
from skiros.remote.payloads import Commit, dumps, encode_commit, pack_triples
from skiros.remote.replica import fingerprint
from skiros.remote.session import PASSWORD_ENV
from skiros.world import namespaces as ns
from tests.remote.conftest import ServerProcess, free_port, wait_until
from tests.remote.worker import shift_x


@pytest.fixture
def users(tmp_path: Path) -> Path:
    path = tmp_path / "users.txt"
    path.write_text("writer:w-secret\nreader:r-secret\n")
    return path


def test_a_server_with_auth_refuses_clients_without_the_password(
    server_factory: Callable[..., ServerProcess], users: Path, client_factory: Callable
) -> None:
    server = server_factory(args=("--auth", str(users)))
    for url in (server.url, f"zenoh://writer:wrong@127.0.0.1:{server.port}/lab"):
        with pytest.raises(ServerUnavailableError, match="credentials"):
            RemoteWorldModel.connect(url, timeout=2.0)
    writer = client_factory(f"zenoh://writer:w-secret@127.0.0.1:{server.port}/lab")
    with writer.transaction() as tx:
        shift_x(tx, writer, ":alternator_1", 1.0)
    assert writer.client.ask("version")["version"] == writer.revision


def test_read_only_users_ask_and_follow_but_cannot_tell(
    server_factory: Callable[..., ServerProcess],
    users: Path,
    client_factory: Callable,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    server = server_factory(args=("--auth", str(users), "--read-only", "reader"))
    writer = client_factory(f"zenoh://writer:w-secret@127.0.0.1:{server.port}/lab")
    monkeypatch.setenv(PASSWORD_ENV, "r-secret")  # the password may come from the environment
    reader = client_factory(f"zenoh://reader@127.0.0.1:{server.port}/lab")
    with writer.transaction() as tx:
        shift_x(tx, writer, ":alternator_1", 1.0)
    wait_until(lambda: reader.revision == writer.revision, what="the reader to follow")
    assert (
        reader.client.ask("element", id=":alternator_1")["element"]["pose"][0]
        == writer.local_pose(":alternator_1").position[0]
    )

    version = writer.revision
    with pytest.raises(AccessDeniedError, match=r"user 'reader' has read-only access.*nothing was changed"):
        with reader.transaction() as tx:
            shift_x(tx, reader, ":alternator_1", 100.0)
    assert writer.client.ask("version")["version"] == version
    assert fingerprint(reader) == fingerprint(writer)

    # a wildcard key gets past the access rule's key, but not the server: it serves exact keys only
    tell = {
        "epoch": reader.epoch,
        "base": reader.revision,
        "added": pack_triples([], frozenset()),
        "removed": pack_triples([], frozenset()),
    }
    replies = list(reader.client.session.get("skiros/lab/wm/*", payload=dumps(tell), timeout=2))
    assert replies and all(r.err is not None for r in replies)
    assert writer.client.ask("version")["version"] == version


def test_nobody_but_the_server_publishes_changes_or_answers_tells(
    server_factory: Callable[..., ServerProcess], users: Path, client_factory: Callable
) -> None:
    server = server_factory(args=("--auth", str(users), "--read-only", "reader"))
    writer = client_factory(f"zenoh://writer:w-secret@127.0.0.1:{server.port}/lab")
    reader = client_factory(f"zenoh://reader:r-secret@127.0.0.1:{server.port}/lab")
    keys, iri = reader.client.keys, writer._iri_predicates
    alternator = writer.iri(":alternator_1")
    forged = Commit(writer.epoch, writer.revision + 1, ((alternator, ns.SKIROS + "positionX", 999.0),), (), time.time())
    reader.client.session.put(keys.changes, encode_commit(forged, iri))
    fake = reader.client.session.declare_queryable(
        keys.tell, lambda q: q.reply(keys.tell, json.dumps({"format": 1, "epoch": "fake", "version": 0}))
    )
    try:
        for _ in range(3):
            with writer.transaction() as tx:
                shift_x(tx, writer, ":alternator_2", 1.0)
    finally:
        fake.undeclare()
    assert writer.local_pose(":alternator_1").position[0] != 999.0
    wait_until(lambda: reader.revision == writer.revision, what="the reader to follow")
    fresh = client_factory(f"zenoh://writer:w-secret@127.0.0.1:{server.port}/lab")
    assert fingerprint(writer) == fingerprint(reader) == fingerprint(fresh)


def test_no_server_is_a_clear_error_not_a_hang() -> None:
    with pytest.raises(ServerUnavailableError, match=r"cannot connect to the world 'lab' at tcp/127\.0\.0\.1"):
        RemoteWorldModel.connect(f"zenoh://127.0.0.1:{free_port()}/lab", timeout=1.0)


@pytest.mark.timeout(60)
def test_a_client_whose_server_is_gone_gets_a_clear_error(server: ServerProcess, client_factory: Callable) -> None:
    wm = client_factory(server.url, timeout=1.0)
    server.kill()
    with pytest.raises(ServerUnavailableError, match=r"no world-model server answers|within 1 s"):
        with wm.transaction() as tx:
            shift_x(tx, wm, ":alternator_1", 1.0)
    with pytest.raises(ServerUnavailableError):
        wm.client.ask("version")
    assert wm.exists(":alternator_1")  # the replica still answers locally, at its last version


@pytest.mark.timeout(60)
def test_a_hanging_server_times_out(server: ServerProcess, client_factory: Callable) -> None:
    wm = client_factory(server.url, timeout=0.5)
    assert server.process is not None
    os.kill(server.process.pid, signal.SIGSTOP)
    try:
        with pytest.raises(ServerUnavailableError, match=r"no answer .* within 0.5 s"):
            wm.client.ask("version")
    finally:
        os.kill(server.process.pid, signal.SIGCONT)
    again = wm.client.request(wm.client.keys.ask("version"), what="ask version", timeout=10.0)
    assert again["version"] == wm.revision  # and it serves again


def test_read_only_users_cannot_tell_through_the_interfaces(
    server_factory: Callable[..., ServerProcess], users: Path
) -> None:
    from skiros.remote.interface_services import GenericClient
    from skiros.world import Pose

    server = server_factory(args=("--auth", str(users), "--read-only", "reader", "--interfaces"))
    reader = GenericClient(f"zenoh://reader:r-secret@127.0.0.1:{server.port}/lab", "reader", timeout=2.0)
    writer = GenericClient(f"zenoh://writer:w-secret@127.0.0.1:{server.port}/lab", "writer", timeout=2.0)
    try:
        before = reader.pose(":alternator_1")  # asks are allowed
        with pytest.raises(AccessDeniedError, match="read-only access"):
            reader.set_pose(":alternator_1", Pose((9.0, 9.0, 9.0)))
        assert writer.pose(":alternator_1") == before
        writer.set_pose(":alternator_1", Pose((0.1, 0.2, 0.3)))
        assert reader.pose(":alternator_1") != before
    finally:
        reader.close()
        writer.close()


def test_read_only_users_cannot_start_skills_and_are_told_so_not_that_the_manager_is_lost(
    server_factory: Callable[..., ServerProcess],
    users: Path,
    client_factory: Callable,
    skill_worker: Callable,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from skiros.remote.skill_discovery import SkillManagerDiscovery
    from skiros.remote.skill_proxy import LOST
    from skiros.skill import Status

    server = server_factory(args=("--auth", str(users), "--read-only", "reader"))
    skill_worker(f"zenoh://writer:w-secret@127.0.0.1:{server.port}/lab", ":robot", "arm")
    monkeypatch.setenv(PASSWORD_ENV, "r-secret")
    reader = client_factory(f"zenoh://reader@127.0.0.1:{server.port}/lab")
    discovery = SkillManagerDiscovery(reader, ":robot")
    try:
        (arm,) = discovery.wait(30)  # describing is reading: allowed
        call = arm.dispatch("http://skiros.dev/ontology/skills/common.owl#Wait", {"duration": 0.1})
        wait_until(lambda: call.done, 10, "the refused start to end")
        failure = call.update().result
        assert call.update().status is Status.FAILURE and failure is not None
        assert "user 'reader' has read-only access" in failure.message and "nothing was started" in failure.message
        assert LOST not in failure.message and arm.available  # refused, not lost: the manager is still there
    finally:
        discovery.close()
