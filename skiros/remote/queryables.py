"""Request handlers of a process that is not the world-model server, served on its client session.

A component in a process of its own (a perception module, a planner) can offer actions to other
processes beside talking to the world model: :class:`~skiros.remote.queryables.HandlerServer`
declares one Zenoh queryable per key on the session of a :class:`~skiros.remote.client.WorldClient`
(the world-model server routes the requests to it, as it does for skill managers) and answers each
request as the server does — the handler's reply, or an error reply naming what went wrong, which
:meth:`WorldClient.request <skiros.remote.client.WorldClient.request>` raises on the caller's side.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from typing import Any

import zenoh

from skiros.remote.client import WorldClient
from skiros.remote.errors import RequestError
from skiros.remote.payloads import ENCODING, error_payload, loads
from skiros.remote.session import undeclare

log = logging.getLogger(__name__)

#: ``handler(key, request) -> reply payload``: one served key's work
Handler = Callable[[str, Mapping[str, Any]], bytes]


class HandlerServer:
    """Serves ``handlers`` (key → handler) on ``client``'s session until :meth:`close`."""

    def __init__(self, client: WorldClient, handlers: Mapping[str, Handler]) -> None:
        self.client = client
        self._entities: list[Any] = [
            client.session.declare_queryable(key, self._serving(handler)) for key, handler in handlers.items()
        ]

    @staticmethod
    def _serving(handler: Handler) -> Callable[[zenoh.Query], None]:
        def serve(query: zenoh.Query) -> None:
            key = str(query.key_expr)
            with query:
                try:
                    if "*" in key or "$" in key:
                        raise RequestError(f"{key}: wildcard queries are not served")
                    payload = query.payload
                    request = loads(payload.to_bytes(), key) if payload is not None and len(payload) else {}
                    reply = handler(key, request)
                except Exception as exc:  # every request gets an answer; the process keeps serving
                    log.debug("error serving %s", key, exc_info=True)
                    _answer(query, None, error_payload(exc))
                    return
                _answer(query, reply, None)

        return serve

    def close(self) -> None:
        undeclare(self._entities)


def _answer(query: zenoh.Query, reply: bytes | None, error: bytes | None) -> None:
    try:
        if reply is not None:
            query.reply(query.key_expr, reply, encoding=ENCODING)
        else:
            query.reply_err(error, encoding=ENCODING)
    except zenoh.ZError as exc:  # the querier went away
        log.debug("cannot answer %s: %s", query.key_expr, exc)


__all__ = ["Handler", "HandlerServer"]
