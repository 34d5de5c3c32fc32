"""Parameter scopes: the shared values of one compound skill (or task) and its children.

A child reads a parameter through its remap (``child_param -> scope key``) and writes the
values it inferred back the same way, which is how siblings share results. Values a
skill inferred itself are marked, so the next time it starts it infers them afresh
instead of reusing a stale answer.
"""

from __future__ import annotations

import builtins
from typing import Any


class Scope:
    """Named values with the set of keys declared for it (remaps to other keys are errors).

    ``types`` holds the parameter type (OWL class or XSD datatype) each key is known to
    carry, from the compound skill that owns the scope or from the first remap to it; the
    builder refuses a remap that would put a value of an unrelated type under the key.
    """

    def __init__(
        self, declared: dict[str, Any] | None = None, name: str = "task", types: dict[str, str] | None = None
    ) -> None:
        self.name = name
        self.values: dict[str, Any] = {k: v for k, v in (declared or {}).items() if v is not None}
        self.declared: builtins.set[str] = set(declared or {})  # `set` alone would name the method below
        self.types: dict[str, str] = dict(types or {})
        self._inferred_by: dict[str, int] = {}

    def declare(self, key: str, type: str | None = None) -> None:
        """Add ``key`` to the keys remaps may name (optionally with the type of its values)."""
        self.declared.add(key)
        if type is not None:
            self.types.setdefault(key, type)

    def get(self, key: str, asker: int | None = None) -> Any:
        """The value of ``key``; None if unset or if ``asker`` inferred it itself last time."""
        if asker is not None and self._inferred_by.get(key) == asker:
            return None
        return self.values.get(key)

    def set(self, key: str, value: Any, inferred_by: int | None = None) -> None:
        """Store ``value``; ``inferred_by`` marks a value a skill inferred (it re-infers it next time)."""
        self.values[key] = value
        if inferred_by is None:
            self._inferred_by.pop(key, None)
        else:
            self._inferred_by[key] = inferred_by

    def reset(self, values: dict[str, Any]) -> None:
        """Start afresh with ``values`` (a compound skill does this each time it starts)."""
        self.values = {k: v for k, v in values.items() if v is not None}
        self._inferred_by.clear()

    def snapshot(self) -> dict[str, Any]:
        """A copy of the current values."""
        return dict(self.values)
