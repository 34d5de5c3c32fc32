"""The log of every tell and ask made through the interfaces, with its caller (seed 003 §VI).

Each call is one :class:`~skiros.world.interfaces.calls.Call`: who made it (a component's name), through which interface,
which operation, whether it told or asked, the elements it named or changed, and a few facts
an analysis needs (how many nodes a query saw, say). A mission's log, together with its
initial state, replays the mission: the benchmarks reconstruct the world at every step from it.
"""

from __future__ import annotations

import json
import os
import threading
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from skiros.world.errors import ParseError

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel

CallKind = Literal["tell", "ask"]

#: the five interfaces of seed 003 §IV
INTERFACES = ("generic", "file", "physical", "perception", "decision")


@dataclass(frozen=True)
class Call:
    """One tell or ask: ``caller`` through ``interface`` ran ``operation``.

    ``args`` are the request's arguments as JSON values (enough to replay a tell); ``elements``
    the IRIs it named; ``facts`` numbers the call measured (``scene_nodes``, ``state_nodes``…).
    """

    seq: int
    caller: str
    interface: str
    operation: str
    kind: CallKind
    args: Mapping[str, Any] = field(default_factory=dict)
    elements: tuple[str, ...] = ()
    facts: Mapping[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        data = asdict(self)
        data["elements"] = list(self.elements)
        return data

    @classmethod
    def from_json(cls, data: Mapping[str, Any], where: str) -> Call:
        try:
            kind = data["kind"]
            if kind not in ("tell", "ask"):
                raise ValueError(f"kind must be tell or ask, not {kind!r}")
            return cls(
                seq=int(data["seq"]),
                caller=str(data["caller"]),
                interface=str(data["interface"]),
                operation=str(data["operation"]),
                kind=kind,
                args=dict(data.get("args", {})),
                elements=tuple(str(e) for e in data.get("elements", ())),
                facts={str(k): float(v) for k, v in dict(data.get("facts", {})).items()},
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ParseError(f"not a call record: {exc}", where) from None


class CallLog:
    """The calls of one mission, in the order they were made (thread-safe: components in
    threads, or the servers of several interfaces, share one log)."""

    def __init__(self, calls: Iterable[Call] = ()) -> None:
        self._calls: list[Call] = list(calls)
        self._lock = threading.Lock()

    def record(
        self,
        caller: str,
        interface: str,
        operation: str,
        kind: CallKind,
        *,
        args: Mapping[str, Any] | None = None,
        elements: Iterable[str] = (),
        facts: Mapping[str, float] | None = None,
    ) -> Call:
        with self._lock:
            call = Call(
                len(self._calls) + 1,
                caller,
                interface,
                operation,
                kind,
                dict(args or {}),
                tuple(elements),
                dict(facts or {}),
            )
            self._calls.append(call)
        return call

    def __iter__(self) -> Iterator[Call]:
        return iter(list(self._calls))

    def __len__(self) -> int:
        return len(self._calls)

    def tells(self) -> list[Call]:
        return [c for c in self._calls if c.kind == "tell"]

    def asks(self) -> list[Call]:
        return [c for c in self._calls if c.kind == "ask"]

    def save(self, path: str | os.PathLike[str]) -> None:
        """One JSON object per line (atomically: a temp file, then a rename)."""
        target = Path(path)
        tmp = target.with_name(target.name + ".tmp")
        with tmp.open("w", encoding="utf-8") as out:
            for call in self._calls:
                out.write(json.dumps(call.to_json(), separators=(",", ":")) + "\n")
        tmp.replace(target)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> CallLog:
        calls = []
        with Path(path).open(encoding="utf-8") as lines:
            for number, line in enumerate(lines, 1):
                if line.strip():
                    try:
                        data = json.loads(line)
                    except json.JSONDecodeError as exc:
                        raise ParseError(f"not JSON: {exc.msg}", str(path), number) from None
                    calls.append(Call.from_json(data, f"{path}:{number}"))
        return cls(calls)


class Interface:
    """What the five interfaces share: the world model, the caller's name and the log."""

    #: the interface's name in logs and key expressions
    name = ""

    def __init__(self, wm: WorldModel, *, caller: str = "anonymous", log: CallLog | None = None) -> None:
        self.wm = wm
        self.caller = caller
        self.log = log

    def _record(
        self,
        operation: str,
        kind: CallKind,
        args: Mapping[str, Any] | None = None,
        elements: Iterable[str] = (),
        facts: Mapping[str, float] | None = None,
    ) -> None:
        if self.log is not None:
            self.log.record(self.caller, self.name, operation, kind, args=args, elements=elements, facts=facts)
