"""Change events: what a committed transaction did, for monitors and reasoners."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from skiros.world import namespaces as ns

Triple = tuple[str, str, object]


@dataclass(frozen=True)
class ChangeSet:
    """The net effect of one committed transaction on the world graph."""

    added: tuple[Triple, ...]
    removed: tuple[Triple, ...]
    revision: int

    @property
    def elements_added(self) -> set[str]:
        """Elements that got their first type in this change."""
        return {s for s, p, _ in self.added if p == ns.RDF_TYPE} - self._typed_before

    @property
    def elements_removed(self) -> set[str]:
        """Elements that lost their last type in this change."""
        return {s for s, p, _ in self.removed if p == ns.RDF_TYPE} - {s for s, p, _ in self.added if p == ns.RDF_TYPE}

    @property
    def elements_changed(self) -> set[str]:
        """Every subject whose statements changed."""
        return {s for s, _, _ in self.added} | {s for s, _, _ in self.removed}

    @property
    def _typed_before(self) -> set[str]:
        return {s for s, p, _ in self.removed if p == ns.RDF_TYPE}

    def __bool__(self) -> bool:
        return bool(self.added or self.removed)


Subscriber = Callable[[ChangeSet], None]


class Subscription:
    """Handle returned by ``WorldModel.subscribe``; ``cancel()`` stops the events."""

    def __init__(self, subscribers: list[Subscriber], callback: Subscriber) -> None:
        self._subscribers = subscribers
        self.callback = callback

    def cancel(self) -> None:
        if self.callback in self._subscribers:
            self._subscribers.remove(self.callback)

    def __enter__(self) -> Subscription:
        return self

    def __exit__(self, *exc: object) -> None:
        self.cancel()
