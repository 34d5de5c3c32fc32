"""A YAML document that remembers where each value was written, and the errors that say so.

Why not ``yaml.safe_load`` alone: it forgets where values were written. The document is
composed into PyYAML nodes first (``start_mark.line``), constructed from those nodes, and any
key path (``("sequence", 1, "params", "target")``) is walked back through the nodes to find
its line. :class:`TaskFileError` is the error of a place in a task file: file, line and key
path. Keys must be text and unique (PyYAML would silently keep the last duplicate).
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from typing import Any

import yaml

from skiros.task.errors import TaskError

YamlPath = tuple[str | int, ...]


class TaskFileError(TaskError):
    """A task file that cannot run: ``path``, ``line`` (1-based) and ``key`` say where."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None, key: str | None = None):
        self.path, self.line, self.key, self.reason = path, line, key, message
        where = f"{path}:{line}" if path and line else (path or "")
        super().__init__(f"{where}: {message}" if where else message)


class YamlDocument:
    """A YAML document: its data (``data``) and its node tree (``root``), to find the line of any key path."""

    def __init__(self, text: str, path: str) -> None:
        self.path = path
        loader = yaml.SafeLoader(text)
        try:
            root = loader.get_single_node()
            if root is None:
                raise TaskFileError("the task file is empty", path, 1)
            self.root: yaml.Node = root
            self._check_keys(self.root)
            self.data = loader.construct_document(self.root)
        except yaml.MarkedYAMLError as exc:
            raise syntax_error(exc, path) from None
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


def syntax_error(exc: yaml.MarkedYAMLError, path: str) -> TaskFileError:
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


def what(value: Any) -> str:
    """How a value is named in a message: ``a mapping``, ``a list``, ``null`` or its repr."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "null"
    return repr(value)


def hint(word: str, choices: Sequence[str]) -> str:
    """`` (did you mean 'x'?)`` for a close choice, else nothing."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""
