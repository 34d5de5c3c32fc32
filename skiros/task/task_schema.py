"""The JSON schema of a task file, and its errors as sentences that name the line and key.

Everything about a task file's shape is checked here before anything is loaded: unknown
keys (with a hint), wrong types, missing keys, the shape of tree nodes and of a ``goal:``
(:data:`~skiros.task.planning.goal.GOAL_SCHEMA`). A ``simulation:`` section's ``backend`` and
``seed`` are checked here; its other options belong to the simulator backend, whose own schema
checks them when the simulation is built (:mod:`skiros.task.simulators`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import jsonschema

from skiros.skill.tree_spec import COMPOSITES
from skiros.task.planning.goal import GOAL_NODE_SCHEMA, GOAL_SCHEMA
from skiros.task.yaml_document import TaskFileError, YamlDocument, YamlPath, hint, key_path, what

#: composites that take a list of children, and decorators that take one ``child``
LIST_COMPOSITES = ("sequence", "selector", "parallel")
DECORATORS = ("retry", "timeout", "no_fail", "repeat_until")
NODE_KINDS = ("skill", *COMPOSITES)
#: planners a task's ``planning: planner:`` may name
PLANNER_NAMES = ("auto", "fast-downward", "pyperplan")
#: the keys of a ``simulation:`` section that the framework reads itself (the rest are the backend's)
SIMULATION_KEYS: dict[str, Any] = {
    "backend": {"type": "string", "minLength": 1},
    "seed": {"type": "integer", "minimum": 0},
}

_SCALAR = {"type": ["string", "number", "boolean"]}
_CHILDREN = {"type": "array", "minItems": 1, "items": {"$ref": "#/$defs/node"}}
_CHILD = {"$ref": "#/$defs/node"}


def _list_composite(kind: str, options: dict[str, Any]) -> dict[str, Any]:
    body = {
        "title": kind,
        "type": "object",
        "properties": {**options, "children": _CHILDREN},
        "required": ["children"],
        "additionalProperties": False,
    }
    return {
        "title": f"{kind} node",
        "type": "object",
        "properties": {
            kind: {"type": ["array", "object"], "if": {"type": "array"}, "then": _CHILDREN, "else": body},
            "label": {"type": "string"},
        },
        "additionalProperties": False,
    }


def _decorator(kind: str, options: dict[str, Any], required: Sequence[str] = ()) -> dict[str, Any]:
    return {
        "title": f"{kind} node",
        "type": "object",
        "properties": {
            kind: {
                "title": kind,
                "type": "object",
                "properties": {**options, "child": _CHILD},
                "required": ["child", *required],
                "additionalProperties": False,
            },
            "label": {"type": "string"},
        },
        "additionalProperties": False,
    }


_NODE_SCHEMAS: dict[str, dict[str, Any]] = {
    "skill": {
        "title": "skill step",
        "type": "object",
        "properties": {
            "skill": {"type": "string", "minLength": 1},
            "params": {"type": "object", "additionalProperties": _SCALAR},
            "remap": {"type": "object", "additionalProperties": {"type": "string", "minLength": 1}},
            "label": {"type": "string"},
        },
        "additionalProperties": False,
    },
    "sequence": _list_composite("sequence", {"memory": {"type": "boolean"}}),
    "selector": _list_composite("selector", {"memory": {"type": "boolean"}}),
    "parallel": _list_composite("parallel", {"policy": {"enum": ["all", "one"]}}),
    "retry": _decorator("retry", {"attempts": {"type": "integer", "minimum": 1}}),
    "timeout": _decorator("timeout", {"seconds": {"type": "number", "exclusiveMinimum": 0}}, ["seconds"]),
    "no_fail": _decorator("no_fail", {}),
    "repeat_until": _decorator(
        "repeat_until",
        {"until": {"enum": ["failure", "success"]}, "max_repeats": {"type": ["integer", "null"], "minimum": 1}},
    ),
}

#: The JSON schema of a task file (JSON Schema 2020-12).
TASK_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "urn:skiros:schema:task-file:1",
    "title": "task file",
    "type": "object",
    "properties": {
        "name": {"type": "string", "minLength": 1},
        "description": {"type": "string"},
        "scene": {"type": "string", "minLength": 1},
        "robot": {"type": "string", "minLength": 1},
        "subsystem": {"type": "string", "minLength": 1},
        "clock": {"enum": ["simulated", "wall"]},
        "rate": {"type": "number", "exclusiveMinimum": 0},
        "params": {"type": "object", "additionalProperties": {"type": ["string", "number", "boolean", "null"]}},
        "managers": {"type": "object", "additionalProperties": {"type": "string", "minLength": 1}},
        "simulation": {
            "title": "simulation section",
            "type": "object",
            # the backend's own options are checked against its schema when it is built
            "properties": SIMULATION_KEYS,
        },
        "sequence": _CHILDREN,
        "tree": _CHILD,
        "goal": {"$ref": "#/$defs/goal"},
        "planning": {
            "title": "planning section",
            "type": "object",
            "properties": {
                "planner": {"enum": list(PLANNER_NAMES)},
                "timeout": {"type": "number", "exclusiveMinimum": 0},
                "max_replans": {"type": "integer", "minimum": 0},
                "skills": {"type": "array", "minItems": 1, "items": {"type": "string", "minLength": 1}},
                "search": {"type": "string", "minLength": 1},
                "optimal": {"type": "boolean"},
                "manager_wait": {"type": "number", "minimum": 0, "maximum": 3600},
            },
            "additionalProperties": False,
        },
    },
    "required": ["scene"],
    "additionalProperties": False,
    "$defs": {
        "node": {
            "title": "tree node",
            "type": "object",
            "anyOf": [{"required": [kind]} for kind in NODE_KINDS],
            "allOf": [{"if": {"required": [kind]}, "then": {"$ref": f"#/$defs/{kind}_node"}} for kind in NODE_KINDS],
        },
        **{f"{kind}_node": schema for kind, schema in _NODE_SCHEMAS.items()},
        "goal": GOAL_SCHEMA,
        "goal_node": GOAL_NODE_SCHEMA,
    },
}

TASK_VALIDATOR = jsonschema.Draft202012Validator(TASK_SCHEMA)


_TYPE_WORDS = {
    "object": "a mapping",
    "array": "a list",
    "string": "text",
    "number": "a number",
    "integer": "a whole number",
    "boolean": "true or false",
    "null": "null",
}


def schema_error(doc: YamlDocument, error: jsonschema.ValidationError, prefix: YamlPath = ()) -> TaskFileError:
    """A schema error as a sentence at its line: unknown keys with the allowed ones, missing keys,
    wrong types and values. ``prefix``: where in the document the validated data sits
    (``("simulation",)`` for a simulator's options)."""
    path: YamlPath = (*prefix, *error.absolute_path)
    where = key_path(path)
    schema = error.schema if isinstance(error.schema, Mapping) else {}
    instance, kind = error.instance, error.validator
    value: Any = error.validator_value  # the failed keyword's value in the schema: any JSON
    title = schema.get("title", "value")
    line = doc.line(path)
    if kind == "additionalProperties" and isinstance(instance, dict):
        allowed = list(schema.get("properties", {}))
        extras = [k for k in instance if k not in allowed]
        extra = min(extras, key=lambda k: doc.line((*path, k), key=True))
        kinds = sorted((k for k in instance if k in NODE_KINDS), key=lambda k: doc.line((*path, k), key=True))
        if title.endswith((" node", " step")) and extra in NODE_KINDS and len(kinds) > 1:
            extra = kinds[1]  # the second kind written is the one too many
            message = (
                f"a tree node is one skill step or one composite, but this one has both '{kinds[0]}' and '{extra}'"
            )
        else:
            message = f"unknown key '{extra}' in the {title}{hint(extra, allowed)} (allowed: {', '.join(allowed)})"
        key = (*path, extra)
        return TaskFileError(f"{key_path(key)}: {message}", doc.path, doc.line(key, key=True), key_path(key))
    if kind == "required" and isinstance(instance, dict):
        missing = next(k for k in value if k not in instance)
        return TaskFileError(f"{where}: the {title} needs the key '{missing}'", doc.path, line, where)
    if kind == "anyOf" and title == "tree node" and isinstance(instance, dict):
        unknown = [k for k in instance if k not in NODE_KINDS]
        close = hint(unknown[0], NODE_KINDS) if unknown else ""
        found = f" (found: {', '.join(map(str, instance))}{close})" if instance else " (found an empty mapping)"
        return TaskFileError(
            f"{where}: a tree node needs one of the keys {', '.join(NODE_KINDS)}{found}", doc.path, line, where
        )
    if kind == "type":
        expected = value if isinstance(value, list) else [value]
        words = " or ".join(_TYPE_WORDS.get(t, str(t)) for t in expected)
        if title == "tree node":
            message = f"a tree node must be a mapping such as {{skill: common:Wait}}, got {what(instance)}"
        else:
            message = f"must be {words}, got {what(instance)}"
        return TaskFileError(f"{where}: {message}", doc.path, line, where)
    if kind == "enum":
        choices = [str(c) for c in value]
        close = hint(str(instance), choices)
        return TaskFileError(
            f"{where}: must be one of {', '.join(choices)}, got {what(instance)}{close}", doc.path, line, where
        )
    if kind in ("minimum", "exclusiveMinimum"):
        op = "≥" if kind == "minimum" else ">"
        return TaskFileError(f"{where}: must be {op} {value}, got {what(instance)}", doc.path, line, where)
    if kind == "minItems":
        return TaskFileError(f"{where}: needs at least one child", doc.path, line, where)
    if kind == "minLength":
        return TaskFileError(f"{where}: must not be empty", doc.path, line, where)
    return TaskFileError(f"{where}: {error.message}", doc.path, line, where)


def non_finite(data: Any, path: YamlPath = ()) -> Iterator[tuple[YamlPath, float]]:
    """Where ``data`` holds ``.nan`` or ``.inf`` (YAML's spellings), and which: no key of a task file means
    them, and they pass every range check (``nan > 0`` is false, and so is ``nan <= 0``)."""
    if isinstance(data, float) and not math.isfinite(data):
        yield path, data
    elif isinstance(data, Mapping):
        for key, value in data.items():
            yield from non_finite(value, (*path, key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from non_finite(value, (*path, i))


def check_schema(doc: YamlDocument) -> None:
    """Raise the first schema error of a task file (of two on one line, the more specific)."""
    for path, value in non_finite(doc.data):
        where = key_path(path)
        raise TaskFileError(f"{where}: must be a finite number, got {value}", doc.path, doc.line(path), where)
    errors = [schema_error(doc, e) for e in TASK_VALIDATOR.iter_errors(doc.data)]
    if errors:
        raise min(errors, key=lambda e: (e.line or 0, -len(e.key or "")))
