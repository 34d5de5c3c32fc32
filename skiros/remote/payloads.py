"""Payloads of the world-model key space: JSON objects with a ``format`` version.

Every request, reply, error and publication is one UTF-8 JSON object carrying
``"format": FORMAT``. Triples travel *packed*: the IRIs of a payload once in ``terms``, each
triple as ``[s, p, o]`` indices into it; the object is an index when the predicate relates
elements (``rdf:type`` or an object property, which both sides know from the shared ontology)
and the literal value itself (string, number, boolean) otherwise. That keeps a change of one
pose (14 triples) near 600 bytes and a 10k-element snapshot a quarter of its plain size.

Reading a payload checks its shape and names what is wrong; the server answers a payload it
cannot read with an error reply and keeps serving.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from skiros.remote.errors import (
    AccessDeniedError,
    ConflictError,
    HistoryGoneError,
    RemoteError,
    RequestError,
)
from skiros.world.errors import CycleError, SanityCheckError, UnknownElementError, WorldModelError
from skiros.world.store import QueryError

#: the payload format version; a payload of another version is refused with a RequestError
FORMAT = 1
ENCODING = "application/json"

Triple = tuple[str, str, object]
_LITERAL_TYPES = (str, int, float, bool)


def dumps(payload: Mapping[str, Any]) -> bytes:
    """The bytes of a payload (``format`` added)."""
    return json.dumps({"format": FORMAT, **payload}, separators=(",", ":"), ensure_ascii=False).encode()


def loads(data: bytes, what: str) -> dict[str, Any]:
    """A payload read back; a RequestError names ``what`` it was and why it cannot be read."""
    try:
        payload = json.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise RequestError(f"{what}: the payload is not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise RequestError(f"{what}: the payload is not JSON ({exc.msg} at character {exc.pos})") from None
    if not isinstance(payload, dict):
        raise RequestError(f"{what}: the payload must be a JSON object, not {type(payload).__name__}")
    version = payload.get("format")
    if version != FORMAT:
        raise RequestError(f"{what}: payload format {version!r} is not the supported format {FORMAT}")
    return payload


def fields(
    payload: Mapping[str, Any],
    what: str,
    required: Mapping[str, type | tuple[type, ...]] | None = None,
    optional: Mapping[str, type | tuple[type, ...]] | None = None,
) -> dict[str, Any]:
    """The fields of a payload, checked: every required one present, none unknown, each of its type."""
    required, optional = required or {}, optional or {}
    known = {"format", *required, *optional}
    unknown = sorted(set(payload) - known)
    if unknown:
        expected = ", ".join(sorted(known - {"format"})) or "none"
        raise RequestError(f"{what}: unknown field(s) {', '.join(unknown)} (expected: {expected})")
    result: dict[str, Any] = {}
    for name, kind in {**required, **optional}.items():
        if name not in payload or (name in optional and payload[name] is None):
            if name in required:
                raise RequestError(f"{what}: missing field '{name}'")
            continue
        value = payload[name]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        # bool is an int in Python, but not in these payloads
        if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
            names = " or ".join(k.__name__ for k in kinds)
            raise RequestError(f"{what}: field '{name}' must be {names}, not {type(value).__name__} {value!r:.60}")
        result[name] = value
    return result


# -- triples --------------------------------------------------------------------------------
def pack_triples(triples: Iterable[Triple], iri_predicates: frozenset[str]) -> dict[str, list[Any]]:
    """Triples as ``{"terms": [...], "triples": [[s, p, o], ...]}`` (see the module docstring)."""
    index: dict[str, int] = {}
    terms: list[str] = []

    def term(iri: str) -> int:
        i = index.get(iri)
        if i is None:
            i = index[iri] = len(terms)
            terms.append(iri)
        return i

    rows = [[term(s), term(p), term(o) if p in iri_predicates else o] for s, p, o in triples]  # type: ignore[arg-type]
    return {"terms": terms, "triples": rows}


def unpack_triples(packed: Any, iri_predicates: frozenset[str], what: str) -> list[Triple]:
    """The triples of a packed list, checked; a RequestError says which row is wrong."""
    if not isinstance(packed, dict) or set(packed) != {"terms", "triples"}:
        raise RequestError(f"{what}: packed triples are an object with exactly 'terms' and 'triples'")
    terms, rows = packed["terms"], packed["triples"]
    if not isinstance(terms, list) or not all(isinstance(t, str) and t for t in terms):
        raise RequestError(f"{what}: 'terms' must be a list of IRIs (non-empty strings)")
    if not isinstance(rows, list):
        raise RequestError(f"{what}: 'triples' must be a list of [s, p, o] rows")
    count = len(terms)
    result: list[Triple] = []
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != 3:
            raise RequestError(f"{what}: triple {i} is not an [s, p, o] row")
        s, p, o = row
        if not _is_index(s, count) or not _is_index(p, count):
            raise RequestError(f"{what}: triple {i}: subject and predicate must be indices into 'terms'")
        predicate = terms[p]
        if predicate in iri_predicates:
            if not _is_index(o, count):
                raise RequestError(f"{what}: triple {i}: the object of {predicate} must be an index into 'terms'")
            value: object = terms[o]
        elif isinstance(o, _LITERAL_TYPES):
            value = o
        else:
            raise RequestError(f"{what}: triple {i}: a literal must be a string, number or boolean, not {o!r:.40}")
        result.append((terms[s], predicate, value))
    return result


def _is_index(value: Any, count: int) -> bool:
    return type(value) is int and 0 <= value < count


# -- committed changes ----------------------------------------------------------------------
@dataclass(frozen=True)
class Commit:
    """One committed transaction as the server publishes it: ``seq`` within the server's ``epoch``."""

    epoch: str
    seq: int
    added: tuple[Triple, ...]
    removed: tuple[Triple, ...]
    time: float


def encode_commit(commit: Commit, iri_predicates: frozenset[str]) -> bytes:
    return dumps(
        {
            "epoch": commit.epoch,
            "seq": commit.seq,
            "time": commit.time,
            "added": pack_triples(commit.added, iri_predicates),
            "removed": pack_triples(commit.removed, iri_predicates),
        }
    )


def decode_commit(payload: Mapping[str, Any], iri_predicates: frozenset[str]) -> Commit:
    what = "change"
    f = fields(payload, what, {"epoch": str, "seq": int, "time": (int, float), "added": dict, "removed": dict})
    return Commit(
        f["epoch"],
        f["seq"],
        tuple(unpack_triples(f["added"], iri_predicates, what)),
        tuple(unpack_triples(f["removed"], iri_predicates, what)),
        float(f["time"]),
    )


# -- errors ---------------------------------------------------------------------------------
def error_payload(exc: BaseException) -> bytes:
    """The error reply for an exception raised while serving a request."""
    error: dict[str, Any] = {"message": str(exc)}
    if isinstance(exc, SanityCheckError):
        error.update(type="sanity", check=exc.check, element=exc.element, message=exc.reason)
    elif isinstance(exc, UnknownElementError):
        error.update(type="unknown_element", element=exc.element)
    elif isinstance(exc, ConflictError):
        error.update(type="conflict", elements=list(exc.elements), version=exc.version)
    elif isinstance(exc, AccessDeniedError):
        error.update(type="access")
    elif isinstance(exc, HistoryGoneError):
        error.update(type="gone")
    elif isinstance(exc, QueryError):
        error.update(type="query")
    elif isinstance(exc, RequestError):
        error.update(type="request")
    elif isinstance(exc, KeyError):  # an unknown prefix or a name that is no IRI
        error.update(type="request", message=str(exc.args[0] if exc.args else exc))
    elif isinstance(exc, WorldModelError):
        error.update(type="world")
    else:
        error.update(type="internal", message=f"{type(exc).__name__}: {exc}")
    return dumps({"error": error})


def raise_error(data: bytes, what: str) -> None:
    """Raise the exception an error reply stands for (the same class the server raised)."""
    try:
        payload = loads(data, what)
        error = payload["error"]
        kind, message = error["type"], str(error["message"])
    except (RequestError, KeyError, TypeError):
        raise RemoteError(f"{what}: unreadable error reply {data[:200]!r}") from None
    if kind == "sanity":
        check, element = str(error.get("check")), str(error.get("element"))
        if check == "cycle":
            raise CycleError(element, message)
        raise SanityCheckError(check, element, message)
    if kind == "unknown_element":
        raise UnknownElementError(str(error.get("element")))
    if kind == "conflict":
        version = error.get("version")
        raise ConflictError(message, tuple(error.get("elements") or ()), version if isinstance(version, int) else None)
    classes: dict[str, type[Exception]] = {
        "access": AccessDeniedError,
        "gone": HistoryGoneError,
        "query": QueryError,
        "request": RequestError,
        "world": WorldModelError,
    }
    raise classes.get(kind, RemoteError)(f"{what}: {message}" if kind == "internal" else message)
