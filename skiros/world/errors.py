"""Errors of the world model. Each says what is wrong and where (file and line, or element)."""

from __future__ import annotations

from skiros.core.errors import SkirosError


class WorldModelError(SkirosError):
    """Base class of every world-model error."""


class ParseError(WorldModelError):
    """A file that does not parse, or names something that does not exist.

    ``path``, ``line`` and ``column`` are set where they are known.
    """

    def __init__(self, message: str, path: str | None = None, line: int | None = None, column: int | None = None):
        self.path, self.line, self.column, self.reason = path, line, column, message
        where = path or ""
        if line is not None:
            where += f":{line}" + (f":{column}" if column is not None else "")
        super().__init__(f"{where}: {message}" if where else message)


class UnknownNameError(WorldModelError, KeyError):
    """A name that does not resolve: an unknown prefix, a string that is neither an IRI nor a
    prefixed name, an unregistered reasoner. Also a ``KeyError``, for callers that look names
    up like dictionary keys."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class UnknownElementError(UnknownNameError):
    """An element id that is not in the world model."""

    def __init__(self, element: str, hint: str = ""):
        self.element = element
        super().__init__(f"no element '{element}' in the world model{hint}")


class SanityCheckError(WorldModelError):
    """A change that would break an invariant; the whole change was rolled back.

    ``check`` names the invariant (``tree``, ``cycle``, ``type``, ``domain``, ``range``,
    ``pose``, ``cardinality``, ``reference``), ``element`` the element that breaks it.
    """

    def __init__(self, check: str, element: str, message: str):
        self.check, self.element, self.reason = check, element, message
        super().__init__(f"[{check}] {element}: {message} (the change was rolled back)")


class CycleError(SanityCheckError):
    """A spatial-tree edge that would make an element its own ancestor."""

    def __init__(self, element: str, message: str):
        super().__init__("cycle", element, message)
