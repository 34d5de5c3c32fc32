"""A task manager's runs, live on a hub: its trace events, its world model's commits, what its
primitives saw and the operator's prompts.

:class:`LiveRun` subscribes once to the world model (each commit, compacted in the server's
thread), to every skill manager's primitive feed (camera images into the
:class:`~skiros.monitor.images.ImageStore`) and to every
:class:`~skiros.device.prompt_operator.PromptOperator` among the robot's devices
(``operator: web``); :meth:`LiveRun.on_event` is the trace listener to hand to
:meth:`TaskManager.run <skiros.task.TaskManager.run>`. With ``pace`` the simulated clock is held
to the wall clock (``pace`` = robot seconds per wall second), so a person can watch a run that
would otherwise end in a blink.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any

from skiros.device.prompt_operator import OperatorPrompt, PromptOperator
from skiros.monitor.hub import MonitorHub
from skiros.monitor.images import ImageStore
from skiros.monitor.world_view import WorldView
from skiros.primitive.feed import CameraImage, PrimitiveFeed, Record
from skiros.task import TaskManager, TaskProgress
from skiros.task.trace import compact_triple
from skiros.world import ChangeSet, WorldModel


def prompt_event(prompt: OperatorPrompt, operator: str) -> dict[str, Any]:
    report = prompt.report
    return {
        "event": "prompt",
        "id": prompt.id,
        "operator": operator,
        "kind": report.kind,
        "message": report.message,
        "element": report.element,
        "position": list(report.position) if report.position else None,
        "answer": prompt.answer,
    }


def prompt_operators(tm: TaskManager) -> list[PromptOperator]:
    """The robot's operators that a page answers (``operator: web``)."""
    found: dict[int, PromptOperator] = {}
    for manager in tm.managers:
        devices = getattr(manager.ctx.primitives, "devices", None)
        for device in devices.of_kind("operator") if devices is not None else ():
            if isinstance(device, PromptOperator):
                found.setdefault(id(device), device)
    return list(found.values())


def primitive_feeds(tm: TaskManager) -> list[PrimitiveFeed]:
    found: dict[int, PrimitiveFeed] = {}
    for manager in tm.managers:
        feed = getattr(manager.ctx.primitives, "feed", None)
        if isinstance(feed, PrimitiveFeed):
            found.setdefault(id(feed), feed)
    return list(found.values())


def follow_world(hub: MonitorHub, wm: WorldModel) -> Callable[[], None]:
    """Show ``wm`` on ``hub`` (its view now, then each commit, compacted in the server's thread);
    returns the function that stops following it."""

    def compacted(change: ChangeSet) -> dict[str, Any]:
        return {
            "event": "wm_commit",
            "revision": change.revision,
            "added": [compact_triple(wm, t) for t in change.added],
            "removed": [compact_triple(wm, t) for t in change.removed],
        }

    hub.post({"event": "world", "view": WorldView.of_world(wm)})
    return wm.subscribe(lambda change: hub.post(functools.partial(compacted, change))).cancel


def answer_prompt(operators: list[PromptOperator], prompt_id: int, answer: str) -> None:
    """Answer the prompt ``prompt_id`` of whichever of ``operators`` asked it; ``ValueError`` if none waits."""
    for operator in operators:
        if any(p.id == prompt_id for p in operator.pending()):
            operator.answer(prompt_id, answer)
            return
    raise ValueError(f"no operator prompt {prompt_id} is waiting")


class LiveRun:
    """Feeds ``hub`` from ``tm`` (see the module docstring); :meth:`close` unsubscribes."""

    def __init__(self, hub: MonitorHub, tm: TaskManager, images: ImageStore, *, pace: float | None = None) -> None:
        self.hub, self.tm, self.images, self.pace = hub, tm, images, pace
        self.operators = prompt_operators(tm)
        self._cancel: list[Callable[[], None]] = [follow_world(hub, tm.wm)]
        for feed in primitive_feeds(tm):
            self._cancel.append(feed.subscribe(self._observed).cancel)
        for operator in self.operators:
            self._cancel.append(operator.listen(functools.partial(self._prompted, operator.name)))
        self._paced_from: tuple[float, float] | None = None

    def on_event(self, event: dict[str, Any]) -> None:
        """The trace listener: every event of every run goes to the pages."""
        if event.get("event") == "task_start":
            self._paced_from = None
        self.hub.post(event)

    def on_tick(self, progress: TaskProgress) -> None:
        """Hold a simulated run to ``pace`` robot seconds per wall second (no pace: nothing)."""
        if self.pace is None:
            return
        now_wall, now_sim = time.perf_counter(), progress.sim_time
        if self._paced_from is None:
            self._paced_from = (now_wall, now_sim)
            return
        wall0, sim0 = self._paced_from
        ahead = (now_sim - sim0) / self.pace - (now_wall - wall0)
        if ahead > 0:
            time.sleep(ahead)

    def _observed(self, record: Record) -> None:
        if isinstance(record, CameraImage):
            self.hub.post({"event": "image", **self.images.put(record)})

    def _prompted(self, operator: str, prompt: OperatorPrompt) -> None:
        self.hub.post(prompt_event(prompt, operator))

    def answer(self, prompt_id: int, answer: str) -> None:
        """Answer a prompt of one of the robot's prompt operators; ``ValueError`` if none waits."""
        answer_prompt(self.operators, prompt_id, answer)

    def close(self) -> None:
        for operator in self.operators:
            operator.cancel_all()
        for cancel in self._cancel:
            cancel()
        self._cancel = []
