"""YAML task files: parse, validate against a JSON schema, convert to a tree spec.

A task file names a scene, a robot, task variables and either a ``sequence:`` of skill
steps or one nested ``tree:`` node (see ``docs/tasks.md``). Everything that can be checked
without the world model is checked here, and every error names the file, the line and the
key: YAML syntax, the schema (unknown keys, wrong types, missing keys), ``$variable``
references and aliases (unknown names, cycles), and the shape of a ``goal:`` (see
``docs/planning.md``). What needs the world model and the loaded skills (unknown skills,
parameters, types; a goal's relations, elements and classes) is checked when the task
manager builds the tree or plans, with the same precision (:class:`TaskSource` keeps the
line of every key of a step; goal nodes keep theirs).

Why not ``yaml.safe_load`` alone: it forgets where values were written. The document is
composed into PyYAML nodes first (``start_mark.line``), constructed from those nodes, and a
jsonschema error's ``absolute_path`` is walked back through the nodes to find its line.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from skiros.skill.tree_spec import COMPOSITES, CompositeNode, Node, SkillNode, Source
from skiros.task.errors import TaskError
from skiros.task.planning.goal import GOAL_NODE_SCHEMA, GOAL_SCHEMA, Goal, GoalError, parse_goal
from skiros.world.ontology import core_ontology_dir

#: composites that take a list of children, and decorators that take one ``child``
LIST_COMPOSITES = ("sequence", "selector", "parallel")
DECORATORS = ("retry", "timeout", "no_fail", "repeat_until")
NODE_KINDS = ("skill", *COMPOSITES)
#: planners a task's ``planning: planner:`` may name
PLANNER_NAMES = ("auto", "fast-downward", "pyperplan")

YamlPath = tuple[str | int, ...]


class TaskFileError(TaskError):
    """A task file that cannot run: ``path``, ``line`` (1-based) and ``key`` say where."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None, key: str | None = None):
        self.path, self.line, self.key, self.reason = path, line, key, message
        where = f"{path}:{line}" if path and line else (path or "")
        super().__init__(f"{where}: {message}" if where else message)


@dataclass
class TaskSource(Source):
    """Where a tree node was written, with the line and the key path of each of its keys.

    ``where`` is the node's key path (``sequence[1]``); ``keys`` maps a parameter or option
    name to ``(line, key path)``, so an error about one parameter points at its own line.
    """

    where: str = ""
    keys: dict[str, tuple[int, str]] = field(default_factory=dict)

    def locate(self, key: str | None) -> tuple[int | None, str]:
        """The line and key path of ``key`` of this node (the node's own when unknown)."""
        if key is not None and key in self.keys:
            return self.keys[key]
        return self.line, self.where

    def __str__(self) -> str:  # the dataclass would otherwise replace Source.__str__
        return Source.__str__(self)


@dataclass
class Task:
    """A parsed task: what the task manager builds and runs.

    Build one from a file with :func:`load_task`, or directly in Python
    (``Task("demo", tree=sequence(...), params={"part": None})``).
    """

    name: str
    #: the skill tree; None for a goal-state task (the planner makes one)
    tree: Node | None = None
    #: task variables (the root scope): name -> initial value, None = "a skill fills it in"
    params: dict[str, Any] = field(default_factory=dict)
    scene: Path | None = None
    robot: str | None = None
    subsystem: str = "robot"
    clock: str = "simulated"
    rate: float = 50.0
    #: skill name -> skill manager (subsystem), for skills that several managers offer
    managers: dict[str, str] = field(default_factory=dict)
    #: the ``simulation:`` section (``robot``, ``seed``, ``grasp_mode``), or None: no simulator
    simulation: dict[str, Any] | None = None
    description: str = ""
    path: Path | None = None
    #: variable name -> the variable it aliases (resolved: never itself an alias)
    aliases: dict[str, str] = field(default_factory=dict)
    #: key path (``robot``, ``params.part``, ``managers.common:Wait``) -> line, for messages
    lines: dict[str, int] = field(default_factory=dict)
    #: the goal state of a goal-state task (``goal:``), else None
    goal: Goal | None = None
    #: the ``planning:`` options of a goal-state task (``planner``, ``timeout``, ``max_replans``, ``skills``)
    planning: dict[str, Any] = field(default_factory=dict)

    def locate(self, key: str) -> tuple[int | None, str]:
        """The line (None if unknown) and key path of a key of the file."""
        return self.lines.get(key), key

    def steps(self) -> list[SkillNode]:
        """Every skill step of the tree, in document order."""
        found: list[SkillNode] = []
        if self.tree is None:
            return found

        def walk(node: Node) -> None:
            if isinstance(node, SkillNode):
                found.append(node)
            else:
                for child in node.children:
                    walk(child)

        walk(self.tree)
        return found

    @property
    def is_goal(self) -> bool:
        """A goal-state task: the planner finds its skill sequence."""
        return self.goal is not None


# -- the schema -------------------------------------------------------------------------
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
            "type": "object",
            "properties": {
                "robot": {"type": "string", "minLength": 1},
                "seed": {"type": "integer", "minimum": 0},
                "grasp_mode": {"enum": ["friction", "weld"]},
                "cameras": {"type": "boolean"},
                "plant": {"type": "object", "additionalProperties": {"type": ["string", "number"]}},
                "pallet_load": {
                    "type": "array",
                    "minItems": 1,
                    "items": {
                        "type": "object",
                        "properties": {
                            "template": {"type": "string", "minLength": 1},
                            "count": {"type": "integer", "minimum": 1},
                            "right": {"type": "boolean"},
                            "pallet": {"type": "string", "minLength": 1},
                        },
                        "required": ["template"],
                        "additionalProperties": False,
                    },
                },
                "operator": {"enum": ["auto", "console"]},
                "faults": {"type": "array", "items": {"enum": ["slip_once"]}},
            },
            "additionalProperties": False,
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

_VALIDATOR = jsonschema.Draft202012Validator(TASK_SCHEMA)


# -- YAML with line numbers ---------------------------------------------------------------
class _Document:
    """A YAML document: its data and its node tree (for line numbers)."""

    def __init__(self, text: str, path: str) -> None:
        self.path = path
        loader = yaml.SafeLoader(text)
        try:
            self.root = loader.get_single_node()
            if self.root is None:
                raise TaskFileError("the task file is empty", path, 1)
            self._check_keys(self.root)
            self.data = loader.construct_document(self.root)
        except yaml.MarkedYAMLError as exc:
            raise _syntax_error(exc, path) from None
        except yaml.YAMLError as exc:
            raise TaskFileError(f"YAML error: {exc}", path, 1) from None
        finally:
            loader.dispose()

    def _check_keys(self, node: yaml.Node) -> None:
        """Keys must be text and unique (PyYAML would silently keep the last duplicate)."""
        if isinstance(node, yaml.MappingNode):
            seen: dict[str, int] = {}
            for key, value in node.value:
                if not isinstance(key, yaml.ScalarNode) or key.tag != "tag:yaml.org,2002:str":
                    raise TaskFileError(
                        f"keys must be text, got {key.value!r}", self.path, key.start_mark.line + 1, str(key.value)
                    )
                if key.value in seen:
                    raise TaskFileError(
                        f"duplicate key '{key.value}' (first on line {seen[key.value]})",
                        self.path,
                        key.start_mark.line + 1,
                        key.value,
                    )
                seen[key.value] = key.start_mark.line + 1
                self._check_keys(value)
        elif isinstance(node, yaml.SequenceNode):
            for item in node.value:
                self._check_keys(item)

    def node(self, path: YamlPath) -> tuple[yaml.Node, yaml.Node | None]:
        """The value node at ``path`` and its key node (None for the root and list items).

        Stops at the deepest node that exists, so a path into a missing key still finds
        the line of its parent."""
        node, key_node = self.root, None
        for step in path:
            if isinstance(node, yaml.MappingNode) and isinstance(step, str):
                for k, v in node.value:
                    if k.value == step:
                        node, key_node = v, k
                        break
                else:
                    return node, key_node
            elif isinstance(node, yaml.SequenceNode) and isinstance(step, int) and step < len(node.value):
                node, key_node = node.value[step], None
            else:
                return node, key_node
        return node, key_node

    def line(self, path: YamlPath, *, key: bool = False) -> int:
        """1-based line of the value at ``path`` (with ``key``: of its key, where it has one)."""
        node, key_node = self.node(path)
        chosen = key_node if key and key_node is not None else node
        return chosen.start_mark.line + 1


def _syntax_error(exc: yaml.MarkedYAMLError, path: str) -> TaskFileError:
    mark = exc.problem_mark or exc.context_mark
    line = mark.line + 1 if mark else 1
    message = f"YAML syntax error: {exc.problem or exc.context or 'cannot parse'}"
    if exc.context and exc.problem:
        context_line = exc.context_mark.line + 1 if exc.context_mark else None
        started = f" started on line {context_line}" if context_line and context_line != line else ""
        message += f" ({exc.context}{started})"
    return TaskFileError(message, path, line)


def key_path(path: YamlPath) -> str:
    """``("sequence", 1, "params", "target")`` -> ``sequence[1].params.target``."""
    text = ""
    for step in path:
        text += f"[{step}]" if isinstance(step, int) else (f".{step}" if text else str(step))
    return text or "(top level)"


# -- schema errors -> messages ---------------------------------------------------------------
_TYPE_WORDS = {
    "object": "a mapping",
    "array": "a list",
    "string": "text",
    "number": "a number",
    "integer": "a whole number",
    "boolean": "true or false",
    "null": "null",
}


def _what(value: Any) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "null"
    return repr(value)


def _hint(word: str, choices: Sequence[str]) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _schema_error(doc: _Document, error: jsonschema.ValidationError) -> TaskFileError:
    path: YamlPath = tuple(error.absolute_path)
    where = key_path(path)
    schema, instance, kind = error.schema, error.instance, error.validator
    title = schema.get("title", "value") if isinstance(schema, dict) else "value"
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
            message = f"unknown key '{extra}' in the {title}{_hint(extra, allowed)} (allowed: {', '.join(allowed)})"
        key = (*path, extra)
        return TaskFileError(f"{key_path(key)}: {message}", doc.path, doc.line(key, key=True), key_path(key))
    if kind == "required" and isinstance(instance, dict):
        missing = next(k for k in error.validator_value if k not in instance)
        return TaskFileError(f"{where}: the {title} needs the key '{missing}'", doc.path, line, where)
    if kind == "anyOf" and title == "tree node" and isinstance(instance, dict):
        unknown = [k for k in instance if k not in NODE_KINDS]
        hint = _hint(unknown[0], NODE_KINDS) if unknown else ""
        found = f" (found: {', '.join(map(str, instance))}{hint})" if instance else " (found an empty mapping)"
        return TaskFileError(
            f"{where}: a tree node needs one of the keys {', '.join(NODE_KINDS)}{found}", doc.path, line, where
        )
    if kind == "type":
        expected = error.validator_value if isinstance(error.validator_value, list) else [error.validator_value]
        words = " or ".join(_TYPE_WORDS.get(t, t) for t in expected)
        if title == "tree node":
            message = f"a tree node must be a mapping such as {{skill: common:Wait}}, got {_what(instance)}"
        else:
            message = f"must be {words}, got {_what(instance)}"
        return TaskFileError(f"{where}: {message}", doc.path, line, where)
    if kind == "enum":
        choices = [str(c) for c in error.validator_value]
        hint = _hint(str(instance), choices)
        return TaskFileError(
            f"{where}: must be one of {', '.join(choices)}, got {_what(instance)}{hint}", doc.path, line, where
        )
    if kind in ("minimum", "exclusiveMinimum"):
        op = "≥" if kind == "minimum" else ">"
        return TaskFileError(
            f"{where}: must be {op} {error.validator_value}, got {_what(instance)}", doc.path, line, where
        )
    if kind == "minItems":
        return TaskFileError(f"{where}: needs at least one child", doc.path, line, where)
    if kind == "minLength":
        return TaskFileError(f"{where}: must not be empty", doc.path, line, where)
    return TaskFileError(f"{where}: {error.message}", doc.path, line, where)


# -- loading -------------------------------------------------------------------------------
def load_task(path: str | Path) -> Task:
    """Parse and check a task file; raises :class:`TaskFileError` naming file, line and key."""
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TaskFileError("no such task file", str(file)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskFileError(f"cannot read the task file: {exc}", str(file)) from None
    return parse_task(text, file)


def parse_task(text: str, path: str | Path = "<task>") -> Task:
    """Parse and check task-file text (``path`` is used for messages and relative scenes)."""
    file = Path(path)
    doc = _Document(text, str(file))
    data = doc.data
    if not isinstance(data, dict):
        raise TaskFileError(f"a task file is a mapping of keys (name, scene, ...), got {_what(data)}", str(file), 1)
    errors = [_schema_error(doc, e) for e in _VALIDATOR.iter_errors(data)]
    if errors:  # the first in the file (of two on one line, the more specific)
        raise min(errors, key=lambda e: (e.line or 0, -len(e.key or "")))
    return _Converter(doc, file).task()


def resolve_scene(scene: str, task_file: Path | None) -> Path | None:
    """A scene path relative to the task file, else a scene shipped in ``ontology/scenes``."""
    candidate = (task_file.parent if task_file is not None else Path.cwd()) / scene  # absolute paths stay
    if candidate.is_file():
        return candidate
    shipped = core_ontology_dir() / "scenes" / scene
    return shipped if shipped.is_file() else None


_VARIABLE = re.compile(r"^[A-Za-z_][A-Za-z0-9_.-]*$")


class _Converter:
    """Checked data -> :class:`Task` (variables, aliases, ``$`` references, tree nodes)."""

    def __init__(self, doc: _Document, file: Path) -> None:
        self.doc, self.file, self.path = doc, file, str(file)
        self.data: dict[str, Any] = doc.data

    def fail(self, message: str, path: YamlPath, *, key: bool = False) -> TaskFileError:
        where = key_path(path)
        return TaskFileError(f"{where}: {message}", self.path, self.doc.line(path, key=key), where)

    def task(self) -> Task:
        data = self.data
        bodies = sorted(
            (k for k in ("sequence", "tree", "goal") if k in data), key=lambda k: self.doc.line((k,), key=True)
        )
        if len(bodies) > 1:
            raise self.fail(f"give either {' or '.join(k + ':' for k in bodies)}, not both", (bodies[1],), key=True)
        if not bodies:
            raise TaskFileError(
                "a task needs a sequence: of steps or a tree: (see docs/tasks.md), or a goal: for the planner "
                "(see docs/planning.md)",
                self.path,
                1,
            )
        if "planning" in data and "goal" not in data:
            raise self.fail("planning: options belong to a goal: task", ("planning",), key=True)
        name = data.get("name") or self.file.stem
        scene = resolve_scene(data["scene"], self.file)
        if scene is None:
            raise self.fail(
                f"no scene '{data['scene']}' next to the task file ({self.file.parent}) nor among the shipped scenes",
                ("scene",),
            )
        self.variables, self.aliases = self._variables(data.get("params") or {})
        goal = None
        tree: Node | None = None
        if "goal" in data:
            try:
                goal = parse_goal(data["goal"], path=self.path, line_of=lambda at: self.doc.line(("goal", *at)))
            except GoalError as exc:
                raise TaskFileError(exc.reason, exc.path, exc.line, exc.key) from None
        elif "sequence" in data:
            children = [self.node(item, ("sequence", i)) for i, item in enumerate(data["sequence"])]
            tree = CompositeNode(
                "sequence",
                children,
                {"memory": True},
                name,
                TaskSource(self.path, self.doc.line(("sequence",), key=True), "sequence"),
            )
        else:
            tree = self.node(data["tree"], ("tree",))
        return Task(
            name=name,
            tree=tree,
            params=self.variables,
            scene=scene,
            robot=data.get("robot"),
            subsystem=data.get("subsystem", "robot"),
            clock=data.get("clock", "simulated"),
            rate=float(data.get("rate", 50.0)),
            managers=dict(data.get("managers") or {}),
            simulation=dict(data["simulation"]) if data.get("simulation") is not None else None,
            description=data.get("description", ""),
            path=self.file,
            aliases=self.aliases,
            lines=self._lines(),
            goal=goal,
            planning=dict(data.get("planning") or {}),
        )

    def _lines(self) -> dict[str, int]:
        lines = {key: self.doc.line((key,), key=True) for key in self.data}
        for section in ("params", "managers", "planning"):
            for key in self.data.get(section) or {}:
                lines[f"{section}.{key}"] = self.doc.line((section, key), key=True)
        return lines

    def _variables(self, params: dict[str, Any]) -> tuple[dict[str, Any], dict[str, str]]:
        lines = {name: self.doc.line(("params", name), key=True) for name in params}
        direct: dict[str, str] = {}
        values: dict[str, Any] = {}
        for name, value in params.items():
            if not _VARIABLE.match(name):
                raise self.fail(
                    f"'{name}' is not a valid variable name (letters, digits, _ . -; not starting with a digit)",
                    ("params", name),
                    key=True,
                )
            reference = _reference(value)
            if reference is None:
                values[name] = _literal(value)
                continue
            if not reference:
                raise self.fail("'$' must be followed by a variable name", ("params", name))
            if reference not in params:
                raise self.fail(
                    f"'{name}: ${reference}' aliases an unknown task variable '{reference}'"
                    f"{_hint(reference, list(params))} (task variables: {', '.join(params)})",
                    ("params", name),
                )
            direct[name] = reference
        aliases: dict[str, str] = {}
        for name in params:
            chain, current = [name], name
            while current in direct:
                current = direct[current]
                if current in chain:
                    cycle = [*chain[chain.index(current) :], current]
                    first = min(cycle[:-1], key=lambda v: lines[v])
                    raise self.fail(
                        f"task variable '{first}' is part of a cycle of aliases: {' -> '.join('$' + v for v in cycle)}",
                        ("params", first),
                        key=True,
                    )
                chain.append(current)
            if current != name:
                aliases[name] = current
        return values, aliases

    def variable(self, name: str, path: YamlPath, what: str) -> str:
        """The variable a step refers to (aliases resolved); an error at ``path`` if unknown."""
        if name in self.aliases:
            return self.aliases[name]
        if name in self.variables:
            return name
        known = [*self.variables, *self.aliases]
        raise self.fail(
            f"{what} names the unknown task variable '{name}'{_hint(name, known)} "
            f"(task variables: {', '.join(known) or 'none; declare them under params:'})",
            path,
        )

    def node(self, data: dict[str, Any], path: YamlPath) -> Node:
        if "skill" in data:
            return self.skill(data, path)
        kind = next(k for k in COMPOSITES if k in data)
        body = data[kind]
        kind_path = (*path, kind)
        source = TaskSource(self.path, self.doc.line(kind_path, key=True), key_path(path))
        if kind in LIST_COMPOSITES:
            items = body if isinstance(body, list) else body["children"]
            items_path = kind_path if isinstance(body, list) else (*kind_path, "children")
            options = {} if isinstance(body, list) else {k: v for k, v in body.items() if k != "children"}
            children = [self.node(item, (*items_path, i)) for i, item in enumerate(items)]
        else:
            options = {k: v for k, v in body.items() if k != "child"}
            children = [self.node(body["child"], (*kind_path, "child"))]
            if "attempts" in options:
                options["attempts"] = int(options["attempts"])
            if options.get("max_repeats") is not None:
                options["max_repeats"] = int(options["max_repeats"])
        for option in options:
            option_path = (*kind_path, option)
            source.keys[option] = (self.doc.line(option_path, key=True), key_path(option_path))
        defaults = {"sequence": {"memory": True}, "selector": {"memory": False}, "parallel": {"policy": "all"}}
        return CompositeNode(kind, children, {**defaults.get(kind, {}), **options}, data.get("label"), source)

    def skill(self, data: dict[str, Any], path: YamlPath) -> SkillNode:
        source = TaskSource(self.path, self.doc.line((*path, "skill"), key=True), key_path(path))
        source.keys["skill"] = (self.doc.line((*path, "skill")), key_path((*path, "skill")))
        params: dict[str, Any] = {}
        remap: dict[str, str] = {}
        for name, value in (data.get("remap") or {}).items():
            value_path = (*path, "remap", name)
            source.keys[name] = (self.doc.line(value_path, key=True), key_path(value_path))
            remap[name] = self.variable(value, value_path, f"remap {name} -> {value}")
        for name, value in (data.get("params") or {}).items():
            value_path = (*path, "params", name)
            if name in remap:
                raise self.fail(
                    f"parameter '{name}' is given both here and under remap: (line "
                    f"{self.doc.line((*path, 'remap', name), key=True)}); keep one",
                    value_path,
                    key=True,
                )
            source.keys[name] = (self.doc.line(value_path, key=True), key_path(value_path))
            reference = _reference(value)
            if reference is None:
                params[name] = _literal(value)
            elif not reference:
                raise self.fail("'$' must be followed by a task variable name", value_path)
            else:
                remap[name] = self.variable(reference, value_path, f"{name}: ${reference}")
        return SkillNode(data["skill"], params, remap, data.get("label"), source)


def _reference(value: Any) -> str | None:
    """``"$name"`` -> ``"name"``; None for literals (``"$$x"`` is the literal ``"$x"``)."""
    if isinstance(value, str) and value.startswith("$") and not value.startswith("$$"):
        return value[1:]
    return None


def _literal(value: Any) -> Any:
    return value[1:] if isinstance(value, str) and value.startswith("$$") else value
