"""A server killed and restarted from its Oxigraph store: no committed change lost, replicas follow."""

from __future__ import annotations

import signal
from collections.abc import Callable
from pathlib import Path

import pytest

from skiros.remote import ServerUnavailableError
from skiros.remote.replica import fingerprint
from tests.remote.conftest import ServerProcess, wait_until
from tests.remote.test_consistency import read_event, x_of
from tests.remote.worker import shift_x


@pytest.mark.timeout(120)
def test_a_killed_server_restarts_from_its_store_with_every_committed_change(
    server_factory: Callable[..., ServerProcess], client_factory: Callable, tmp_path: Path
) -> None:
    server = server_factory(args=("--store", "oxigraph", "--path", str(tmp_path / "store")))
    wm = client_factory(server.url, timeout=1.0)
    for _ in range(10):
        with wm.transaction() as tx:
            shift_x(tx, wm, ":alternator_1", 1.0)
    with wm.transaction() as tx:
        tx.add_element("kit:Alternator", id=":kept", parent=":pallet")
    acknowledged, before, epoch = x_of(wm, ":alternator_1"), fingerprint(wm), wm.epoch

    server.kill()  # SIGKILL: no flush, no goodbye
    with pytest.raises(ServerUnavailableError):
        with wm.transaction() as tx:
            shift_x(tx, wm, ":alternator_1", 1.0)
    server.start()  # same port, same store
    assert any("kept in" in line and "as last committed" in line for line in server.output)

    fresh = client_factory(server.url)
    assert fresh.exists(":kept") and x_of(fresh, ":alternator_1") == acknowledged
    assert fingerprint(fresh) == before
    wait_until(lambda: wm.epoch != epoch, timeout=10, what="the old replica to follow the restarted server")
    assert fingerprint(wm) == before
    with wm.transaction() as tx:  # and it writes again
        shift_x(tx, wm, ":alternator_1", 1.0)
    wait_until(lambda: fresh.revision == wm.revision, what="the fresh replica to follow")
    assert x_of(fresh, ":alternator_1") == acknowledged + 1.0


@pytest.mark.timeout(120)
def test_a_server_killed_under_a_writer_keeps_every_acknowledged_tell(
    server_factory: Callable[..., ServerProcess], client_factory: Callable, tmp_path: Path, start_worker: Callable
) -> None:
    server = server_factory(args=("--store", "oxigraph", "--path", str(tmp_path / "store")))
    observer = client_factory(server.url)
    x1, x2 = x_of(observer, ":alternator_1"), x_of(observer, ":alternator_2")
    observer.close()
    writer = start_worker("pairs", server.url)
    acknowledged = 0
    try:
        for _ in range(30):
            read_event(writer, "committed")
            acknowledged += 1
        server.process.send_signal(signal.SIGKILL)  # type: ignore[union-attr]
        server.process.wait(10)  # type: ignore[union-attr]
        assert writer.stdout is not None
        acknowledged += sum('"committed"' in line for line in writer.stdout)  # it fails once the server is gone
    finally:
        writer.kill()
        writer.wait(10)
    server.start()
    fresh = client_factory(server.url)
    moved1, moved2 = x_of(fresh, ":alternator_1") - x1, x_of(fresh, ":alternator_2") - x2
    assert moved1 == moved2  # every pair whole
    assert acknowledged <= moved1 <= acknowledged + 1  # the last may have committed unacknowledged
