"""What a page may send over the websocket, checked before anything acts on it.

Every message is a JSON object with a ``type`` and, optionally, a ``request`` id the reply
carries back. :func:`parse_request` returns a :class:`Request` or raises
:class:`MessageError` saying what is wrong (unknown type, missing or mistyped field, too
large); the server answers that with an ``error`` message and goes on. The format is
documented in ``docs/monitor.md``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from skiros.core.errors import SkirosError

#: the largest message a page may send (a trace opened from the page goes over HTTP instead)
MAX_MESSAGE_BYTES = 1_000_000

#: type → {field: (python types, required)}
REQUESTS: dict[str, dict[str, tuple[tuple[type, ...], bool]]] = {
    "resync": {},
    "element": {"id": ((str,), True)},
    "skills": {},
    "start": {},
    "start_task": {"file": ((str,), True)},
    "start_skill": {"skill": ((str,), True), "params": ((dict,), False)},
    "pause": {},
    "resume": {},
    "preempt": {},
    "answer": {"prompt": ((int,), True), "answer": ((str,), True)},
    "seek": {"t": ((int, float), False), "events": ((int,), False)},
}
#: the requests that change something: only a page with the token may send them
CONTROL = frozenset({"start", "start_task", "start_skill", "pause", "resume", "preempt", "answer"})


class MessageError(SkirosError, ValueError):
    """A page's message that cannot be acted on; ``request`` is its id, if it had one."""

    def __init__(self, message: str, request: Any = None) -> None:
        super().__init__(message)
        self.request = request


@dataclass(frozen=True)
class Request:
    type: str
    fields: dict[str, Any] = field(default_factory=dict)
    request: Any = None


def parse_request(text: str | bytes) -> Request:
    """The request in a websocket text frame (see the module docstring)."""
    if len(text) > MAX_MESSAGE_BYTES:
        raise MessageError(f"message too large ({len(text)} bytes, at most {MAX_MESSAGE_BYTES})")
    try:
        data = json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise MessageError(f"not JSON: {exc}") from None
    if not isinstance(data, dict):
        raise MessageError("a message must be a JSON object with a 'type'")
    request = data.get("request")
    if request is not None and not isinstance(request, (str, int)):
        raise MessageError("'request' must be a string or a number", None)
    kind = data.get("type")
    if not isinstance(kind, str) or kind not in REQUESTS:
        known = ", ".join(sorted(REQUESTS))
        raise MessageError(f"unknown message type {kind!r} (known: {known})", request)
    spec = REQUESTS[kind]
    fields: dict[str, Any] = {}
    for name, (types, required) in spec.items():
        if name not in data:
            if required:
                raise MessageError(f"{kind}: missing field '{name}'", request)
            continue
        value = data[name]
        if isinstance(value, bool) or not isinstance(value, types):
            wanted = " or ".join(t.__name__ for t in types)
            raise MessageError(f"{kind}: field '{name}' must be {wanted}, got {type(value).__name__}", request)
        fields[name] = value
    unknown = sorted(set(data) - set(spec) - {"type", "request"})
    if unknown:
        raise MessageError(f"{kind}: unknown field(s) {', '.join(unknown)}", request)
    return Request(kind, fields, request)
