"""Deployment files: the processes of a distributed skiros system, in one YAML file.

A deployment names the world every process works on and its components, each a process of a
*kind* (:data:`COMPONENT_KINDS`: the world-model server, a simulation, skill managers, tasks, a
monitor). ``skiros launch FILE`` starts them (:mod:`skiros.remote.launch`)::

    name: stock the kit, distributed
    world: zenoh://127.0.0.1:7447/kitting_lab    # the world's address (the wm component listens there)
    components:
      wm:    {kind: wm, scene: kitting_lab.ttl}
      arm:   {kind: skills, robot: ":robot", subsystem: arm}
      order: {kind: task, task: ../tasks/wm_goal.yaml}

The file is read with its lines (the task layer's :class:`~skiros.task.yaml_document.YamlDocument`)
and checked against :func:`deployment_schema` before anything starts; so are its files (scenes,
task files) and the ports a component will listen on. Every error names the file, the line and
the key (``components.arm.kind: must be one of …``), and nothing is started.

Component kinds are a table: a kind says which keys it takes, how its command line is made, the
output line that says it is ready, the ports it listens on, and whether it is a task (the
deployment ends when its tasks end). A new kind is one more entry.
"""

from __future__ import annotations

import socket
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jsonschema

from skiros.remote.errors import RequestError
from skiros.remote.keys import WorldAddress
from skiros.task.task_file import load_task
from skiros.task.task_schema import schema_error
from skiros.task.yaml_document import TaskFileError, YamlDocument
from skiros.world.scene_io import scene_path

_STRING = {"type": "string", "minLength": 1}
_NAME = r"^[A-Za-z0-9_][A-Za-z0-9_.-]{0,31}$"
DEFAULT_START_TIMEOUT = 60.0
DEFAULT_STOP_TIMEOUT = 10.0


@dataclass(frozen=True)
class Component:
    """One process of a deployment: its ``name`` (the key), ``kind`` and the keys it was given."""

    name: str
    kind: str
    options: dict[str, Any]
    line: int
    start_timeout: float = DEFAULT_START_TIMEOUT

    def get(self, key: str, default: Any = None) -> Any:
        return self.options.get(key, default)


@dataclass(frozen=True)
class Deployment:
    """A deployment file, read and checked: its world address and components in file order."""

    name: str
    world: WorldAddress
    components: tuple[Component, ...]
    path: Path
    stop_timeout: float = DEFAULT_STOP_TIMEOUT

    @property
    def folder(self) -> Path:
        return self.path.parent

    def file(self, value: str) -> Path:
        """A path written in the file: relative to the file's folder."""
        path = Path(value)
        return (path if path.is_absolute() else self.folder / path).resolve()

    def scene(self, value: str) -> Path:
        """A scene: a path relative to the file's folder, or a scene shipped with skiros by name."""
        local = self.file(value)
        return local if local.exists() else scene_path(value)


@dataclass(frozen=True)
class ComponentKind:
    """What a component of this kind is (see the module docstring)."""

    #: its own keys (JSON schema properties), and the ones it needs
    options: dict[str, Any]
    #: the ``skiros`` arguments that start it
    command: Callable[[Component, Deployment], list[str]]
    #: start order: lower ranks first, one rank at a time
    rank: int
    required: tuple[str, ...] = ()
    #: a regular expression of the output line that says it is ready (None: running is ready)
    ready: str | None = None
    #: a task: the deployment ends when every task has ended
    task: bool = False
    #: the (host, port) pairs it will listen on, checked free before anything starts
    ports: Callable[[Component, Deployment], list[tuple[str, int]]] = field(default=lambda c, d: [])
    #: keys naming a scene, and keys naming a task file (checked before anything starts)
    scenes: tuple[str, ...] = ()
    tasks: tuple[str, ...] = ()
    description: str = ""


def _wm_command(c: Component, d: Deployment) -> list[str]:
    command = ["wm", "serve", str(d.scene(c.get("scene"))), "--world", d.world.world, "--listen", d.world.endpoint]
    if c.get("store") is not None:
        command += ["--store", c.get("store")]
    if c.get("path") is not None:
        command += ["--path", str(d.file(c.get("path")))]
    if c.get("history") is not None:
        command += ["--history", str(c.get("history"))]
    return command


#: the port a simulation listens on unless its component says
DEFAULT_SIM_PORT = 7448


def sim_address(c: Component, d: Deployment) -> WorldAddress:
    """Where a ``sim`` component serves the devices: its ``port`` on the world's host, the world's name."""
    return WorldAddress(d.world.host, int(c.get("port", DEFAULT_SIM_PORT)), d.world.world)


def _sim_command(c: Component, d: Deployment) -> list[str]:
    listen = f"tcp/{d.world.host}:{sim_address(c, d).port}"
    command = ["sim", "serve", str(d.file(c.get("task"))), "--wm", str(d.world), "--listen", listen]
    if c.get("seed") is not None:
        command += ["--seed", str(c.get("seed"))]
    return command


def _devices_of(c: Component, d: Deployment) -> str:
    """A skill manager's ``sim:``: the name of a ``sim`` component of the deployment, or a zenoh:// address."""
    value = str(c.get("sim"))
    found = next((s for s in d.components if s.name == value and s.kind == "sim"), None)
    return str(sim_address(found, d)) if found is not None else value


def _skills_command(c: Component, d: Deployment) -> list[str]:
    command = ["skills", "serve", "--robot", c.get("robot"), "--subsystem", c.get("subsystem"), "--wm", str(d.world)]
    if c.get("task") is not None:
        command += ["--task-or-scene", str(d.file(c.get("task")))]
    if c.get("sim") is not None:
        command += ["--sim", _devices_of(c, d)]
    for key in ("rate", "lease", "seed"):
        if c.get(key) is not None:
            command += [f"--{key}", str(c.get(key))]
    if c.get("offer") is not None:
        command += ["--offer", ",".join(c.get("offer"))]
    if c.get("trace") is not None:
        command += ["--trace", str(d.file(c.get("trace")))]
    return command


def _task_command(c: Component, d: Deployment) -> list[str]:
    command = ["run", str(d.file(c.get("task"))), "--wm", str(d.world), "--remote-skills"]
    if c.get("seed") is not None:
        command += ["--seed", str(c.get("seed"))]
    if c.get("trace") is not None:
        command += ["--trace", str(d.file(c.get("trace")))]
    if c.get("monitor") is not None:
        command += ["--monitor", "--monitor-port", str(c.get("monitor"))]
    return command


def _monitor_command(c: Component, d: Deployment) -> list[str]:
    command = ["monitor", "--port", str(c.get("port", 8765))]
    if c.get("trace") is not None:
        command += ["--trace", str(d.file(c.get("trace")))]
    return command


_PORT = {"type": "integer", "minimum": 1, "maximum": 65535}

#: the kinds of component a deployment can have
COMPONENT_KINDS: dict[str, ComponentKind] = {
    "wm": ComponentKind(
        {
            "scene": _STRING,
            "store": {"enum": ["memory", "oxigraph"]},
            "path": _STRING,
            "history": {"type": "integer", "minimum": 1},
        },
        _wm_command,
        rank=0,
        required=("scene",),
        ready=r"^serving world ",
        ports=lambda c, d: [(d.world.host, d.world.port)],
        scenes=("scene",),
        description="the world-model server (skiros wm serve), listening at the deployment's world address",
    ),
    "sim": ComponentKind(
        {"task": _STRING, "port": _PORT, "seed": {"type": "integer", "minimum": 0}},
        _sim_command,
        rank=1,
        required=("task",),
        ready=r"^serving ",
        ports=lambda c, d: [(d.world.host, sim_address(c, d).port)],
        tasks=("task",),
        description="the simulation of a task file's simulation: section, its devices served (skiros sim serve)",
    ),
    "skills": ComponentKind(
        {
            "robot": _STRING,
            "subsystem": {"type": "string", "pattern": _NAME},
            "task": _STRING,
            "sim": _STRING,
            "rate": {"type": "number", "exclusiveMinimum": 0},
            "lease": {"type": "integer", "minimum": 100},
            "seed": {"type": "integer", "minimum": 0},
            "restarts": {"type": "integer", "minimum": 0, "maximum": 100},
            "offer": {"type": "array", "minItems": 1, "items": _STRING},
            "trace": _STRING,
        },
        _skills_command,
        rank=2,
        required=("robot", "subsystem"),
        ready=r"^serving skills ",
        tasks=("task",),
        description="a skill manager of one robot's subsystem (skiros skills serve)",
    ),
    "monitor": ComponentKind(
        {"port": _PORT, "trace": _STRING},
        _monitor_command,
        rank=3,
        ready=r"^monitor ",
        ports=lambda c, d: [("127.0.0.1", int(c.get("port", 8765)))],
        description="the web monitor (skiros monitor)",
    ),
    "task": ComponentKind(
        {"task": _STRING, "seed": {"type": "integer", "minimum": 0}, "trace": _STRING, "monitor": _PORT},
        _task_command,
        rank=4,
        required=("task",),
        task=True,
        ports=lambda c, d: [("127.0.0.1", int(c.get("monitor")))] if c.get("monitor") is not None else [],
        tasks=("task",),
        description="a task run on the robot's skill managers (skiros run TASK --wm … --remote-skills)",
    ),
}

_COMMON = {
    "kind": {"enum": list(COMPONENT_KINDS)},
    "start_timeout": {"type": "number", "exclusiveMinimum": 0},
    "description": {"type": "string"},
}


def deployment_schema() -> dict[str, Any]:
    """The JSON schema of a deployment file (JSON Schema 2020-12), made from :data:`COMPONENT_KINDS`."""
    kinds = {
        f"{name}_component": {
            "title": f"{name} component",
            "type": "object",
            "properties": {**_COMMON, **kind.options},
            "required": ["kind", *kind.required],
            "additionalProperties": False,
        }
        for name, kind in COMPONENT_KINDS.items()
    }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "urn:skiros:schema:deployment-file:1",
        "title": "deployment file",
        "type": "object",
        "properties": {
            "name": _STRING,
            "description": {"type": "string"},
            "world": _STRING,
            "stop_timeout": {"type": "number", "exclusiveMinimum": 0},
            "components": {
                "title": "components section",
                "type": "object",
                "minProperties": 1,
                "propertyNames": {"pattern": _NAME},
                "additionalProperties": {"$ref": "#/$defs/component"},
            },
        },
        "required": ["world", "components"],
        "additionalProperties": False,
        "$defs": {
            "component": {
                "title": "component",
                "type": "object",
                "properties": {"kind": _COMMON["kind"]},
                "required": ["kind"],
                "allOf": [
                    {"if": {"properties": {"kind": {"const": name}}}, "then": {"$ref": f"#/$defs/{name}_component"}}
                    for name in COMPONENT_KINDS
                ],
            },
            **kinds,
        },
    }


_VALIDATOR = jsonschema.Draft202012Validator(deployment_schema())


def load_deployment(path: str | Path, *, check_ports: bool = True) -> Deployment:
    """Read and check a deployment file, its files and (``check_ports``) its ports; raises
    :class:`~skiros.task.yaml_document.TaskFileError` naming the file, line and key."""
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TaskFileError("no such deployment file", str(file)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskFileError(f"cannot read the deployment file: {exc}", str(file)) from None
    doc = YamlDocument(text, str(file))
    errors = [schema_error(doc, e) for e in _VALIDATOR.iter_errors(doc.data)]
    if errors:
        raise min(errors, key=lambda e: (e.line or 0, -len(e.key or "")))
    data: Mapping[str, Any] = doc.data
    try:
        world = WorldAddress.parse(data["world"])
    except RequestError as exc:
        raise TaskFileError(f"world: {exc}", str(file), doc.line(("world",)), "world") from None
    components = tuple(
        Component(
            name,
            options["kind"],
            {k: v for k, v in options.items() if k not in ("kind", "start_timeout", "description")},
            doc.line(("components", name), key=True),
            float(options.get("start_timeout", DEFAULT_START_TIMEOUT)),
        )
        for name, options in data["components"].items()
    )
    deployment = Deployment(
        str(data.get("name") or file.stem),
        world,
        components,
        file,
        float(data.get("stop_timeout", DEFAULT_STOP_TIMEOUT)),
    )
    _check_files(deployment, doc)
    if check_ports:
        _check_ports(deployment, doc)
    return deployment


def _check_files(d: Deployment, doc: YamlDocument) -> None:
    def error(c: Component, key: str, message: str) -> TaskFileError:
        where = f"components.{c.name}.{key}"
        return TaskFileError(f"{where}: {message}", str(d.path), doc.line(("components", c.name, key)), where)

    for c in d.components:
        kind = COMPONENT_KINDS[c.kind]
        for key in kind.scenes:
            value = c.get(key)
            if value is not None and not d.scene(value).is_file():
                raise error(c, key, f"no scene '{value}' (neither a file next to {d.path.name} nor a shipped scene)")
        for key in kind.tasks:
            value = c.get(key)
            if value is None:
                continue
            task_file = d.file(value)
            if not task_file.is_file():
                raise error(c, key, f"no task file {task_file}")
            load_task(task_file)  # its own errors name its own lines
        if c.kind == "skills" and c.get("sim") is not None:
            value = str(c.get("sim"))
            sims = [s.name for s in d.components if s.kind == "sim"]
            if value.startswith("zenoh://"):
                try:
                    WorldAddress.parse(value)
                except RequestError as exc:
                    raise error(c, "sim", str(exc)) from None
            elif value not in sims:
                known = f"its sim components: {', '.join(sims)}" if sims else "it has no component of kind sim"
                raise error(
                    c, "sim", f"'{value}' is neither a zenoh:// address nor a sim component of the deployment ({known})"
                )
    if not any(COMPONENT_KINDS[c.kind].task for c in d.components):
        return
    if not any(c.kind == "skills" for c in d.components):
        raise TaskFileError(
            "components: a task runs on skill managers, and this deployment has none (add a component of kind skills)",
            str(d.path),
            doc.line(("components",), key=True),
            "components",
        )


def port_in_use(host: str, port: int) -> bool:
    """True if nothing can listen on ``host:port`` now."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as servers do: a closed port in TIME_WAIT is free
        try:
            s.bind((host, port))
        except OSError:
            return True
    return False


def _check_ports(d: Deployment, doc: YamlDocument) -> None:
    seen: dict[tuple[str, int], str] = {}
    for c in d.components:
        for host, port in COMPONENT_KINDS[c.kind].ports(c, d):
            where = f"components.{c.name}"
            line = doc.line(("world",)) if c.kind == "wm" else c.line
            if (host, port) in seen:
                raise TaskFileError(
                    f"{where}: port {port} on {host} is also the port of the component '{seen[host, port]}'",
                    str(d.path),
                    line,
                    where,
                )
            seen[host, port] = c.name
            if port_in_use(host, port):
                raise TaskFileError(
                    f"{where}: port {port} on {host} is in use: the component '{c.name}' ({c.kind}) could not listen there "
                    "(another deployment or server still running?)",
                    str(d.path),
                    line,
                    where,
                )


__all__ = [
    "COMPONENT_KINDS",
    "Component",
    "ComponentKind",
    "Deployment",
    "deployment_schema",
    "load_deployment",
    "port_in_use",
    "sim_address",
]
