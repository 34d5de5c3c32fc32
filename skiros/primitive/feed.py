"""What primitives saw and asked, for whoever watches a run (a monitor, the trace).

Each :class:`~skiros.primitive.manager.PrimitiveManager` owns one :class:`PrimitiveFeed`
and hands it to every primitive it makes (``primitive.feed``). A camera primitive publishes
the images it captured (:class:`CameraImage`, with the overlays its perception drew), the
operator dialog publishes each question and its answer (:class:`OperatorExchange`).
Publishing costs nothing when nobody subscribed (:attr:`PrimitiveFeed.watched`): primitives
check it before drawing overlays. Subscribers are called in the publishing thread and must
be quick (copy a reference, queue it); an exception of one is logged, never raised into
the primitive.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CameraImage:
    """One image of a camera as a primitive used it: ``channel`` is ``rgb`` or ``depth``;
    ``image`` an (H, W, 3) uint8 picture (depth already rendered as colours), overlays drawn;
    ``stamp`` the capture time on the robot's clock; ``caption`` what the overlays show;
    ``intrinsics`` (fx, fy, cx, cy, width, height) and ``pose`` (x, y, z, qx, qy, qz, qw, the
    optical frame in the world) when known, for drawing the camera's frustum."""

    camera: str
    channel: str
    image: np.ndarray
    stamp: float
    caption: str = ""
    intrinsics: tuple[float, float, float, float, int, int] | None = None
    pose: tuple[float, ...] | None = None


@dataclass(frozen=True)
class OperatorExchange:
    """A question to the operator (``answer`` None) or its answer (``continue``, ``abort``)."""

    kind: str
    message: str
    element: str | None = None
    position: tuple[float, float, float] | None = None
    answer: str | None = None
    info: dict[str, Any] = field(default_factory=dict)


Record = CameraImage | OperatorExchange
FeedSubscriber = Callable[[Record], None]


class FeedSubscription:
    """Handle of a subscription; ``cancel()`` stops the records."""

    def __init__(self, feed: PrimitiveFeed, callback: FeedSubscriber) -> None:
        self._feed, self.callback = feed, callback

    def cancel(self) -> None:
        self._feed._remove(self.callback)


class PrimitiveFeed:
    """Publish/subscribe of :data:`Record` objects for one robot's primitives."""

    def __init__(self) -> None:
        self._subscribers: tuple[FeedSubscriber, ...] = ()
        self._lock = threading.Lock()

    @property
    def watched(self) -> bool:
        """True when someone subscribed: only then is an overlay worth drawing."""
        return bool(self._subscribers)

    def subscribe(self, callback: FeedSubscriber) -> FeedSubscription:
        with self._lock:
            self._subscribers = (*self._subscribers, callback)
        return FeedSubscription(self, callback)

    def _remove(self, callback: FeedSubscriber) -> None:
        with self._lock:
            self._subscribers = tuple(s for s in self._subscribers if s is not callback)

    def publish(self, record: Record) -> None:
        for subscriber in self._subscribers:
            try:
                subscriber(record)
            except Exception:  # a watcher's bug must not fail the robot's primitive
                log.exception("a primitive feed subscriber raised on %s", type(record).__name__)
