"""YAML task files: what a task is (:class:`Task`) and the conversion of a checked file into one.

A task file names a scene, a robot, task variables and either a ``sequence:`` of skill
steps or one nested ``tree:`` node (see ``docs/tasks.md``). Everything that can be checked
without the world model is checked here, and every error names the file, the line and the
key: YAML syntax, the schema (unknown keys, wrong types, missing keys), ``$variable``
references and aliases (unknown names, cycles), and the shape of a ``goal:`` (see
``docs/planning.md``). What needs the world model and the loaded skills (unknown skills,
parameters, types; a goal's relations, elements and classes) is checked when the task
manager builds the tree or plans, with the same precision (:class:`TaskSource` keeps the
line of every key of a step; goal nodes keep theirs).

The pieces: :mod:`skiros.task.yaml_document` reads the YAML keeping every line,
:mod:`skiros.task.task_schema` checks the shape, and this module turns the checked data into a
:class:`Task` (variables, aliases, ``$`` references, tree nodes).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from skiros.skill.tree_spec import COMPOSITES, CompositeNode, Node, SkillNode, Source
from skiros.task.planning.goal import Goal, GoalError, parse_goal
from skiros.task.task_schema import LIST_COMPOSITES, TASK_SCHEMA, check_schema
from skiros.task.yaml_document import TaskFileError, YamlDocument, YamlPath, hint, key_path, what
from skiros.world.ontology import core_ontology_dir

#: the largest task file read (a task file is a few kilobytes of text)
MAX_TASK_BYTES = 10_000_000

__all__ = ["TASK_SCHEMA", "Task", "TaskFileError", "TaskSource", "load_task", "parse_task", "resolve_scene"]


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
    #: the ``simulation:`` section (``backend``, ``seed`` and the backend's options), or None: no simulator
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
    #: the plan this task runs when a goal's planner made it (``goal``, ``attempt``, ``steps``, ``planner``,
    #: ``seconds``, ``replanned_after``: the failure it answers), written to the trace; None for a written task
    plan: dict[str, Any] | None = None
    #: the parsed file, for errors found later at a line of it (a simulator's options); None if built in Python
    document: YamlDocument | None = field(default=None, repr=False, compare=False)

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


def load_task(path: str | Path) -> Task:
    """Parse and check a task file; raises :class:`TaskFileError` naming file, line and key."""
    file = Path(path)
    if file.is_dir():
        raise TaskFileError("is a folder, not a task file", str(file))
    try:
        if file.stat().st_size > MAX_TASK_BYTES:
            raise TaskFileError(
                f"refused: larger than {MAX_TASK_BYTES // 1_000_000} MB; a task file is text", str(file)
            )
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TaskFileError("no such task file", str(file)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskFileError(f"cannot read the task file: {exc}", str(file)) from None
    return parse_task(text, file)


def parse_task(text: str, path: str | Path = "<task>") -> Task:
    """Parse and check task-file text (``path`` is used for messages and relative scenes)."""
    file = Path(path)
    doc = YamlDocument(text, str(file))
    data = doc.data
    if not isinstance(data, dict):
        raise TaskFileError(f"a task file is a mapping of keys (name, scene, ...), got {what(data)}", str(file), 1)
    check_schema(doc)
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

    def __init__(self, doc: YamlDocument, file: Path) -> None:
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
            document=self.doc,
        )

    def _lines(self) -> dict[str, int]:
        lines = {key: self.doc.line((key,), key=True) for key in self.data}
        for section in ("params", "managers", "planning", "simulation"):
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
                    f"{hint(reference, list(params))} (task variables: {', '.join(params)})",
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
            f"{what} names the unknown task variable '{name}'{hint(name, known)} "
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
        defaults: dict[str, dict[str, Any]] = {
            "sequence": {"memory": True},
            "selector": {"memory": False},
            "parallel": {"policy": "all"},
        }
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
