"""The client end of the world-model key space: one Zenoh session, requests with timeouts.

:class:`WorldClient` sends requests (asks, tells, snapshots, log reads) and returns the reply
payload, or raises the error the server answered with. It never waits longer than its
timeout: a server that is not there, has gone or hangs is a
:class:`~skiros.remote.errors.ServerUnavailableError` naming the world and the endpoint.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from typing import Any

import zenoh

from skiros.remote.errors import AccessDeniedError, RemoteError, RequestError, ServerUnavailableError
from skiros.remote.keys import WorldAddress
from skiros.remote.payloads import ENCODING, dumps, loads, raise_error
from skiros.remote.session import client_config, open_session

log = logging.getLogger(__name__)

DEFAULT_TIMEOUT = 2.0
DEFAULT_SNAPSHOT_TIMEOUT = 30.0
#: a request larger than this is refused before it is sent (the server has its own limit)
DEFAULT_MAX_REQUEST_BYTES = 16 * 2**20


class WorldClient:
    """A connection to the world-model server of one world.

    ``address`` is a :class:`~skiros.remote.keys.WorldAddress` or its ``zenoh://HOST:PORT/WORLD`` text; ``timeout``
    bounds every request (seconds), ``snapshot_timeout`` the large ones (ontology, snapshot);
    ``zenoh_config`` is a Zenoh JSON5 file merged under skiros's settings (TLS, for one).
    """

    def __init__(
        self,
        address: WorldAddress | str,
        *,
        timeout: float = DEFAULT_TIMEOUT,
        snapshot_timeout: float = DEFAULT_SNAPSHOT_TIMEOUT,
        zenoh_config: str | os.PathLike[str] | None = None,
        max_request_bytes: int = DEFAULT_MAX_REQUEST_BYTES,
    ) -> None:
        self.address = address if isinstance(address, WorldAddress) else WorldAddress.parse(address)
        self.keys = self.address.keys
        self.timeout = timeout
        self.snapshot_timeout = max(snapshot_timeout, timeout)
        self.max_request_bytes = max_request_bytes
        self.session = open_session(client_config(self.address, extra=zenoh_config), self._where)
        #: a short tag unique to this session (from its Zenoh id), used in the ids this client creates
        self.tag = str(self.session.zid())[:8]

    @property
    def _where(self) -> str:
        return f"the world '{self.address.world}' at {self.address.endpoint}"

    # -- requests -----------------------------------------------------------------------
    def request(
        self, key: str, payload: dict[str, Any] | None = None, *, what: str, timeout: float | None = None
    ) -> dict[str, Any]:
        """Send one request to ``key``; the reply payload, or the server's error raised."""
        data = dumps(payload or {})
        if len(data) > self.max_request_bytes:
            raise RequestError(
                f"{what}: {len(data)} bytes is more than the {self.max_request_bytes} a request may have"
            )
        return self.request_bytes(key, data, what=what, timeout=timeout)

    def request_bytes(self, key: str, data: bytes, *, what: str, timeout: float | None = None) -> dict[str, Any]:
        """:meth:`request` with the payload already encoded (or not a payload at all: tests send garbage)."""
        timeout = self.timeout if timeout is None else timeout
        start = time.monotonic()
        try:
            replies = self.session.get(key, payload=data, encoding=ENCODING, timeout=timeout)
        except zenoh.ZError as exc:
            raise ServerUnavailableError(f"{what}: cannot send to {self._where}: {exc}") from None
        for reply in replies:
            if reply.ok is not None:
                return loads(reply.ok.payload.to_bytes(), f"reply to {what}")
            error = reply.err.payload.to_bytes()  # type: ignore[union-attr]
            if error == b"Timeout":  # Zenoh's own reply when the timeout expires
                break
            raise_error(error, what)
        self._no_answer(key, what, time.monotonic() - start, timeout)
        raise AssertionError("unreachable")

    def _no_answer(self, key: str, what: str, elapsed: float, timeout: float) -> None:
        if elapsed >= timeout * 0.9:
            maybe = (
                " It may or may not have been applied: the replica shows it if it was." if key == self.keys.tell else ""
            )
            raise ServerUnavailableError(
                f"{what}: no answer from {self._where} within {timeout:g} s (the server is gone, hangs or is overloaded).{maybe}"
            )
        if key == self.keys.tell and self._answers_asks():
            user = f"user '{self.address.user}'" if self.address.user else "this client"
            raise AccessDeniedError(
                f"{what}: the server's access control refused it: {user} has read-only access to "
                f"world '{self.address.world}' (nothing was changed)"
            )
        raise ServerUnavailableError(f"{what}: no world-model server answers for {self._where} (not running, or gone)")

    def _answers_asks(self) -> bool:
        """True if the server answers an ask: then a tell without an answer was dropped by its access control.

        (A liveliness query would do, but in Zenoh 1.10 it misses tokens for a while after the
        session declared a liveliness subscriber, as every replica does.)"""
        try:
            self.request(self.keys.ask("version"), what="ask version", timeout=min(self.timeout, 1.0))
        except RemoteError:
            return False
        return True

    def ask(self, kind: str, **fields: Any) -> dict[str, Any]:
        """A server-side ask (``element``, ``instances_of``, … see :mod:`skiros.remote.asks`)."""
        return self.request(self.keys.ask(kind), fields, what=f"ask {kind}")

    # -- streams ------------------------------------------------------------------------
    def subscribe_changes(self, callback: Callable[[zenoh.Sample], Any]) -> zenoh.Subscriber:
        """Receive every commit the server publishes (in a thread of Zenoh's callbacks).

        Only from the network: what this session itself puts on the key is not a commit."""
        return self.session.declare_subscriber(self.keys.changes, callback, allowed_origin=zenoh.Locality.REMOTE)

    def watch_server(self, callback: Callable[[bool], Any]) -> zenoh.Subscriber:
        """Call ``callback(True)`` when the server's token appears (now, if it is there) and ``False`` when it goes."""

        def on_token(sample: zenoh.Sample) -> None:
            try:
                callback(sample.kind == zenoh.SampleKind.PUT)
            except Exception:  # a callback must not kill Zenoh's thread
                log.exception("world-model server watcher failed")

        return self.session.liveliness().declare_subscriber(self.keys.alive, on_token, history=True)

    def close(self) -> None:
        if not self.session.is_closed():
            self.session.close()
