"""Payloads of the skill-manager key space: descriptions, starts, reports and typed results.

The same JSON objects with ``"format": 1`` as the world model's (:mod:`skiros.remote.payloads`).
Element values travel as full IRIs, other parameter values as JSON scalars. A result names its
failed condition by IRI; the receiving side finds the same condition object in its own copy of
the skill's description (both sides read the descriptions from the one world's ontology), so a
task manager acts on a remote failure exactly as on a local one.

A skill's *digest* is a hash of everything the contract around it depends on — parameters (name,
type, usage, default, reserved), conditions (IRI and meaning), planning availability — so a task
manager can refuse a skill manager whose description of a skill differs from its own.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from skiros.remote.errors import RequestError
from skiros.remote.payloads import fields
from skiros.skill.conditions import AllOf, AnyOf, Condition, Not
from skiros.skill.description import SkillDescription
from skiros.skill.result import FailureKind, SkillResult, Status
from skiros.task.skill_managers import SkillUpdate

#: what a control request may ask
ACTIONS = ("pause", "resume", "preempt")


def jsonable_params(params: Mapping[str, Any]) -> dict[str, Any]:
    """Parameter values as JSON values (scalars stay, anything else becomes its text)."""
    return {k: v if v is None or isinstance(v, (str, int, float, bool)) else str(v) for k, v in params.items()}


def description_digest(description: SkillDescription) -> str:
    """A hash of the contract a skill description sets (see the module docstring)."""
    contract = {
        "iri": description.iri,
        "parameters": [
            [p.name, p.type, p.usage.value, repr(p.default), p.reserved] for p in description.parameters.values()
        ],
        "pre": [[c.iri, c.describe()] for c in description.preconditions],
        "hold": [[c.iri, c.describe()] for c in description.holdconditions],
        "post": [[c.iri, c.describe()] for c in description.postconditions],
        "planning": description.available_for_planning,
    }
    return hashlib.sha256(json.dumps(contract, sort_keys=True).encode()).hexdigest()[:16]


def _conditions(conditions: tuple[Condition, ...]) -> Iterator[Condition]:
    for condition in conditions:
        yield condition
        if isinstance(condition, (AllOf, AnyOf)):
            yield from _conditions(condition.operands)
        elif isinstance(condition, Not):
            yield from _conditions((condition.operand,))


def find_condition(description: SkillDescription | None, iri: str | None) -> Condition | None:
    """The condition of ``description`` (or of its operands) with that IRI."""
    if description is None or not iri:
        return None
    return next((c for c in _conditions(description.conditions()) if c.iri == iri), None)


# -- results and reports ---------------------------------------------------------------------------
def encode_result(result: SkillResult | None) -> dict[str, Any] | None:
    if result is None:
        return None
    return {
        "skill": result.skill,
        "status": result.status.value,
        "kind": result.kind.value if result.kind is not None else None,
        "message": result.message,
        "condition": result.condition.iri if result.condition is not None else None,
        "condition_text": result.condition.describe() if result.condition is not None else None,
        "elements": list(result.elements),
        "params": jsonable_params(result.params),
        "progress": result.progress,
    }


def decode_result(data: Any, description: SkillDescription | None, what: str) -> SkillResult | None:
    """A result read back; its condition is the one of ``description`` with the IRI sent."""
    if data is None:
        return None
    if not isinstance(data, dict):
        raise RequestError(f"{what}: a result must be an object")
    f = fields(
        data,
        what,
        {"skill": str, "status": str, "message": str, "elements": list, "params": dict},
        {"kind": str, "condition": str, "condition_text": str, "progress": (int, float)},
    )
    try:
        status = Status(f["status"])
        kind = FailureKind(f["kind"]) if f.get("kind") else None
    except ValueError as exc:
        raise RequestError(f"{what}: {exc}") from None
    progress = f.get("progress")
    return SkillResult(
        f["skill"],
        status,
        kind,
        f["message"],
        find_condition(description, f.get("condition")),
        tuple(str(e) for e in f["elements"]),
        dict(f["params"]),
        float(progress) if progress is not None else None,
    )


@dataclass(frozen=True)
class Report:
    """One report of a call: its ``seq`` (1, 2, … per call) and the skill manager's world version
    (``epoch``, ``version``) when it was made — a task manager waits for its own replica to hold
    that version before it acts on the end of a call."""

    call: str
    seq: int
    update: SkillUpdate
    epoch: str | None = None
    version: int | None = None


def encode_report(report: Report) -> dict[str, Any]:
    u = report.update
    return {
        "call": report.call,
        "seq": report.seq,
        "status": u.status.value,
        "started": u.started,
        "params": jsonable_params(u.params),
        "progress": u.progress,
        "message": u.message,
        "result": encode_result(u.result),
        "cause": encode_result(u.cause),
        "epoch": report.epoch,
        "version": report.version,
    }


def decode_report(payload: Mapping[str, Any], description: SkillDescription | None, what: str) -> Report:
    f = fields(
        payload,
        what,
        {"call": str, "seq": int, "status": str, "started": bool, "params": dict, "message": str},
        {"progress": (int, float), "result": dict, "cause": dict, "epoch": str, "version": int},
    )
    try:
        status = Status(f["status"])
    except ValueError as exc:
        raise RequestError(f"{what}: {exc}") from None
    progress = f.get("progress")
    update = SkillUpdate(
        status,
        f["started"],
        dict(f["params"]),
        float(progress) if progress is not None else None,
        f["message"],
        decode_result(f.get("result"), description, f"{what} result"),
        decode_result(f.get("cause"), description, f"{what} cause"),
    )
    return Report(f["call"], f["seq"], update, f.get("epoch"), f.get("version"))


__all__ = [
    "ACTIONS",
    "Report",
    "decode_report",
    "decode_result",
    "description_digest",
    "encode_report",
    "encode_result",
    "find_condition",
    "jsonable_params",
]
