"""A YAML document that remembers where each value was written, and the errors that say so.

Why not ``yaml.safe_load`` alone: it forgets where values were written. The document is
composed into PyYAML nodes first (``start_mark.line``), constructed from those nodes, and any
key path (``("sequence", 1, "params", "target")``) is walked back through the nodes to find
its line. :class:`TaskFileError` is the error of a place in a task file: file, line and key
path. Keys must be text and unique (PyYAML would silently keep the last duplicate).

A document is composed by :class:`LimitedLoader`, PyYAML's safe loader with two bounds, so a
hostile or broken file is refused at once instead of exhausting the stack or the memory:
nesting deeper than :data:`MAX_DEPTH` levels, and aliases that expand the document beyond
:data:`MAX_VALUES` values (an "alias bomb") or that refer to a value containing them.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Sequence
from typing import Any

import yaml

from skiros.task.errors import TaskError

YamlPath = tuple[str | int, ...]

#: how deep mappings and lists may nest in a YAML document
MAX_DEPTH = 100
#: how many values (scalars, lists, mappings) a document may hold with its aliases expanded
MAX_VALUES = 100_000


class TaskFileError(TaskError):
    """A task file that cannot run: ``path``, ``line`` (1-based) and ``key`` say where."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None, key: str | None = None):
        self.path, self.line, self.key, self.reason = path, line, key, message
        where = f"{path}:{line}" if path and line else (path or "")
        super().__init__(f"{where}: {message}" if where else message)


class YamlLimitError(TaskError):
    """A document beyond :class:`LimitedLoader`'s bounds: ``problem`` says which, ``problem_mark``
    where (a PyYAML mark); :class:`YamlDocument` turns it into a :class:`TaskFileError`."""

    def __init__(self, *, problem: str, problem_mark: Any) -> None:
        self.problem, self.problem_mark = problem, problem_mark
        super().__init__(problem)


class LimitedLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses documents nested deeper than ``max_depth`` levels or
    holding more than ``max_values`` values once aliases are expanded, and aliases that point
    into the value they are written in (which would make the data contain itself).

    The bounds are checked while the document is composed, before anything walks it: an
    expanded size is counted, never built, so a billion-laughs file is refused in
    milliseconds."""

    def __init__(self, stream: str, *, max_depth: int = MAX_DEPTH, max_values: int = MAX_VALUES) -> None:
        super().__init__(stream)
        self.max_depth, self.max_values = max_depth, max_values
        self._depth = 0
        self._sizes: dict[int, int] = {}  # id(node) -> values below it, aliases expanded
        self._composed = 0  # nodes composed so far: a document too large is refused on the way, not at its end
        self._open: set[str] = set()  # anchors of the collections being composed

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node | None:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in self._open:
                raise YamlLimitError(
                    problem=f"the alias *{event.anchor} refers to the value it is written in (a value cannot "
                    "contain itself)",
                    problem_mark=event.start_mark,
                )
            return super().compose_node(parent, index)  # an undefined alias is PyYAML's error
        collection = isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent))
        if collection:
            self._depth += 1
            if self._depth > self.max_depth:
                raise YamlLimitError(
                    problem=f"the document nests deeper than {self.max_depth} levels", problem_mark=event.start_mark
                )
            if event.anchor is not None:
                self._open.add(event.anchor)
        try:
            node = super().compose_node(parent, index)
        finally:
            if collection:
                self._depth -= 1
                self._open.discard(event.anchor)
        if node is None:  # PyYAML's own end of a document
            return node
        self._composed += 1
        size = 1
        if isinstance(node, yaml.SequenceNode):
            size += sum(self._sizes.get(id(item), 1) for item in node.value)
        elif isinstance(node, yaml.MappingNode):
            size += sum(self._sizes.get(id(k), 1) + self._sizes.get(id(v), 1) for k, v in node.value)
        if self._composed > self.max_values:
            raise YamlLimitError(
                problem=f"the document holds more than {self.max_values} values (a task file is far smaller)",
                problem_mark=node.start_mark,
            )
        if size > self.max_values:
            raise YamlLimitError(
                problem=f"the document holds more than {self.max_values} values with its aliases expanded "
                "(aliases that repeat aliases multiply)",
                problem_mark=node.start_mark,
            )
        self._sizes[id(node)] = size
        return node


def check_flow_depth(text: str, path: str, max_depth: int = MAX_DEPTH) -> None:
    """Refuse flow collections (``[`` / ``{``) nested deeper than ``max_depth``, by one pass over
    the text (quoted scalars and comments skipped), before PyYAML reads it: its scanner looks up
    to 1024 characters ahead at every opening bracket, so ``[[[[…`` thousands deep takes it
    seconds before the composer's bound is reached. A text with no more opening brackets than
    the bound is not read at all; otherwise the pass jumps from one special character to the next."""
    if text.count("[") + text.count("{") <= max_depth:
        return  # the depth never exceeds the number of openers
    depth, line, pos, n = 0, 1, 0, len(text)
    while (found := _FLOW_SPECIAL.search(text, pos)) is not None:
        i = found.start()
        c, pos = text[i], i + 1
        if c == "\n":
            line += 1
        elif c in "'\"":
            if i == 0 or text[i - 1] in " \t\n[{,:-":  # a quoted scalar starts here
                pos = _closing_quote(text, i) + 1
                line += text.count("\n", i, pos)
        elif c == "#":
            if i == 0 or text[i - 1] in " \t\n":  # a comment, to the end of its line
                end = text.find("\n", i)
                pos = n if end < 0 else end
        elif c in "[{":
            depth += 1
            if depth > max_depth:
                raise TaskFileError(f"refused: the document nests deeper than {max_depth} levels", path, line)
        elif depth:
            depth -= 1


_FLOW_SPECIAL = re.compile(r"[\n'\"#\[\]{}]")


def _closing_quote(text: str, start: int) -> int:
    """The index of the quote that closes the scalar opened at ``start`` (the text's length if
    none): ``\\"`` escapes inside double quotes, ``''`` stands for a quote inside single ones."""
    quote, k = text[start], start + 1
    while (j := text.find(quote, k)) >= 0:
        if quote == '"':
            between = text[k:j]
            slashes = len(between) - len(between.rstrip("\\"))
            if slashes % 2 == 0:
                return j
        elif j + 1 < len(text) and text[j + 1] == "'":
            k = j + 2
            continue
        else:
            return j
        k = j + 1
    return len(text)


class YamlDocument:
    """A YAML document: its data (``data``) and its node tree (``root``), to find the line of any key path."""

    def __init__(self, text: str, path: str) -> None:
        self.path = path
        check_flow_depth(text, path)
        try:
            loader = LimitedLoader(text)  # checks the characters already
        except yaml.reader.ReaderError as exc:
            line = text.count("\n", 0, exc.position) + 1
            character = f"#x{exc.character:04x}" if isinstance(exc.character, int) else repr(exc.character)
            raise TaskFileError(f"YAML error: unacceptable character {character}: {exc.reason}", path, line) from None
        try:
            root = loader.get_single_node()
            if root is None:
                raise TaskFileError("the task file is empty", path, 1)
            self.root: yaml.Node = root
            self._check_keys(self.root)
            self.data = loader.construct_document(self.root)
        except YamlLimitError as exc:
            line = exc.problem_mark.line + 1 if exc.problem_mark else 1
            raise TaskFileError(f"refused: {exc.problem}", path, line) from None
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
