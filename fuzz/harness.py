"""The harness shared by the fuzz targets: the contract and the ways to run a target.

The contract (issue 16): bad input gives the project's own error (a
:class:`~skiros.core.errors.SkirosError`) that says where, never an uncaught exception or a hang.
A target is a :class:`Target`: ``setup`` imports what is fuzzed (inside atheris's instrumentation)
and returns ``check(data)``, which feeds one input through the real code and raises
:class:`ContractBroken` when the code under test did something other than succeed or refuse
properly. Anything ``check`` lets escape is a failure too.

``python -m fuzz.<target> [libFuzzer options] [corpus dirs]`` fuzzes one target with atheris;
``replay(target)`` runs the kept corpus through it in plain Python (the regression test).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

FUZZ = Path(__file__).resolve().parent
REPO = FUZZ.parent
CORPUS = FUZZ / "corpus"

Check = Callable[[bytes], None]


class ContractBroken(AssertionError):
    """The code under test broke the contract on one input (an error that is not the project's, or says
    nowhere where)."""


@dataclass(frozen=True)
class Target:
    """One fuzz target: its ``name`` (its corpus is ``corpus/<name>``) and what builds its check."""

    name: str
    setup: Callable[[], Check]

    @property
    def corpus(self) -> Path:
        return CORPUS / self.name


def refused(exc: BaseException, *where: str) -> None:
    """Check that ``exc`` is a proper refusal: a SkirosError whose message names one of ``where``
    (a file, a key, a field) when given. Raises :class:`ContractBroken` otherwise."""
    from skiros.core.errors import SkirosError

    if not isinstance(exc, SkirosError):
        raise ContractBroken(f"{type(exc).__module__}.{type(exc).__qualname__} is not a SkirosError: {exc}") from exc
    text = str(exc)
    if where and not any(w in text for w in where):
        raise ContractBroken(f"the error says nowhere where ({' or '.join(where)}): {text}") from exc


def text_of(data: bytes) -> str | None:
    """``data`` as UTF-8 text, None when it is not (the readers of files refuse that themselves)."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def corpus_inputs(target: Target) -> Iterator[tuple[Path, bytes]]:
    if target.corpus.is_dir():
        for path in sorted(target.corpus.iterdir()):
            if path.is_file():
                yield path, path.read_bytes()


def replay(target: Target) -> list[str]:
    """Run every kept input of ``target`` through its check; ``file: what broke`` for each failure."""
    check = target.setup()
    failures = []
    for path, data in corpus_inputs(target):
        try:
            check(data)
        except Exception as exc:  # any escape is a failure of the contract
            failures.append(f"{path.relative_to(REPO)}: {type(exc).__name__}: {exc}")
    return failures


def fuzz(target: Target, argv: list[str] | None = None) -> None:
    """Fuzz ``target`` with atheris (libFuzzer's options and corpus directories in ``argv``)."""
    import logging

    import atheris

    logging.disable(logging.CRITICAL)  # servers log every refusal; a fuzzing process checks answers, not logs
    args = list(sys.argv if argv is None else argv)
    if not any(not a.startswith("-") for a in args[1:]):
        target.corpus.mkdir(parents=True, exist_ok=True)
        args.append(str(target.corpus))
    with atheris.instrument_imports(include=["skiros"]):
        check = target.setup()
    atheris.Setup(args, check)
    atheris.Fuzz()


class _Payload(bytes):
    def to_bytes(self) -> bytes:
        return bytes(self)


class FakeQuery:
    """What a served queryable reads of a Zenoh query (its key and payload) and where its answer goes,
    so the server's own callback serves fuzzed requests without a network."""

    def __init__(self, key: str, payload: bytes | None) -> None:
        self.key_expr = key
        self.payload = None if payload is None else _Payload(payload)
        self.replies: list[bytes] = []
        self.errors: list[bytes] = []

    def __enter__(self) -> FakeQuery:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def reply(self, key: str, payload: bytes, **_options: object) -> None:
        self.replies.append(bytes(payload))

    def reply_err(self, payload: bytes, **_options: object) -> None:
        self.errors.append(bytes(payload))

    def check_answer(self) -> None:
        """One answer; an error answer must be a refusal the project names, not an ``internal`` one."""
        import json

        if len(self.replies) + len(self.errors) != 1:
            raise ContractBroken(f"{len(self.replies)} replies and {len(self.errors)} errors to one query")
        if self.errors:
            error = json.loads(self.errors[0])["error"]
            if error.get("type") == "internal":
                raise ContractBroken(f"an internal error answered the query: {error.get('message')}")
