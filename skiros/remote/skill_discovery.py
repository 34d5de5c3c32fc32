"""Finding the skill managers of a robot on a served world, and noticing when one goes or comes back.

:class:`SkillManagerDiscovery` watches the liveliness tokens
``skiros/<world>/alive/skills/<robot>/*`` (one subscriber, with the tokens already there) and keeps
one :class:`~skiros.remote.skill_proxy.RemoteSkillManager` per subsystem:

* a token that appears is described (its skills checked against this process's ontology) and its
  proxy handed to the listeners — a task manager adds it (:meth:`SkillManagerDiscovery.attach`);
* a token that goes — the process was killed or stopped, or the network to it is cut (Zenoh's
  lease: a link silent for the lease, 0.8 s for skill managers, is closed) — makes the proxy lost at
  once, in the callback: its running calls end as "skill manager lost" and it offers no skills,
  so a goal task plans again with the managers that remain. The reservations the robot held
  through that manager are released afterwards, in the discovery's worker thread;
* a token that comes back revives the proxy (described again): it is planned with again.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import zenoh

from skiros.core.clock import WallClock
from skiros.remote.errors import SkillManagerError
from skiros.remote.keys import SkillManagerKeys, WorldKeys, robot_key
from skiros.remote.replica import RemoteWorldModel
from skiros.remote.skill_proxy import DEFAULT_TIMEOUT, RemoteSkillCall, RemoteSkillManager
from skiros.skill.reservations import RESERVED_BY, release
from skiros.task.yaml_document import TaskFileError
from skiros.world import WorldModel

if TYPE_CHECKING:
    from skiros.task import Task, TaskManager

log = logging.getLogger(__name__)

Listener = Callable[[RemoteSkillManager], None]


class SkillManagerDiscovery:
    """The skill managers of ``robot`` on the world of ``wm`` (see the module docstring)."""

    def __init__(self, wm: RemoteWorldModel, robot: str, *, timeout: float = DEFAULT_TIMEOUT) -> None:
        self.wm = wm
        self.robot = wm.iri(robot)
        self.timeout = timeout
        self.world = WorldKeys(wm.client.address.world)
        self._key = robot_key(self.robot)
        self._proxies: dict[str, RemoteSkillManager] = {}
        self._listeners: list[Listener] = []
        #: what went wrong with a manager that appeared (not usable: another robot, another ontology…)
        self.errors: dict[str, SkillManagerError] = {}
        self._lock = threading.Lock()
        self._changed = threading.Condition(self._lock)
        self._last_event = time.monotonic()
        self._pending = 0
        self._work: queue.Queue[tuple[str, Any] | None] = queue.Queue()
        self._worker = threading.Thread(target=self._run, name=f"skill-discovery-{self._key}", daemon=True)
        self._worker.start()
        self._subscriber = wm.client.session.liveliness().declare_subscriber(
            self.world.skill_managers(self._key), self._on_token, history=True
        )

    def managers(self) -> list[RemoteSkillManager]:
        """The proxies of the managers described so far (lost ones included: they may come back)."""
        with self._lock:
            return list(self._proxies.values())

    def wait(self, timeout: float = 10.0, settle: float = 0.3, *, at_least: int = 1) -> list[RemoteSkillManager]:
        """The available managers once ``at_least`` of them are described and no token came for ``settle``
        seconds (or after ``timeout``). A manager that appeared but cannot be used raises its error."""
        deadline = time.monotonic() + timeout
        with self._changed:
            while True:
                available = [p for p in self._proxies.values() if p.available]
                quiet = time.monotonic() - self._last_event >= settle and self._pending == 0
                if self.errors:
                    raise next(iter(self.errors.values()))
                if len(available) >= at_least and quiet:
                    return available
                left = deadline - time.monotonic()
                if left <= 0:
                    return available
                self._changed.wait(min(left, settle))

    def attach(self, tm: TaskManager) -> None:
        """Add every manager found now and later to ``tm`` (the ones it has already are left alone)."""

        def add(proxy: RemoteSkillManager) -> None:
            if proxy not in tm.managers:
                tm.add_manager(proxy)

        with self._lock:
            self._listeners.append(add)
            found = list(self._proxies.values())
        for proxy in found:
            add(proxy)

    def close(self) -> None:
        try:
            self._subscriber.undeclare()
        except zenoh.ZError:
            pass
        self._work.put(None)
        self._worker.join(timeout=5)
        for proxy in self.managers():
            proxy.close()

    # -- tokens -------------------------------------------------------------------------
    def _on_token(self, sample: zenoh.Sample) -> None:
        keys = SkillManagerKeys.from_token(str(sample.key_expr))
        if keys is None:
            return
        with self._lock:
            self._last_event = time.monotonic()
            proxy = self._proxies.get(keys.subsystem)
            if sample.kind == zenoh.SampleKind.PUT:
                self._pending += 1
        if sample.kind == zenoh.SampleKind.PUT:
            self._work.put(("appeared", keys))
        elif proxy is not None:  # at once, here: its running steps fail now
            ended = proxy.lost("went away (its liveliness token was withdrawn)")
            self._work.put(("lost", (proxy, ended)))
            with self._changed:
                self._changed.notify_all()

    def _run(self) -> None:
        while True:
            item = self._work.get()
            if item is None:
                return
            what, data = item
            try:
                if what == "appeared":
                    self._appeared(data)
                else:
                    self._release_after_loss(*data)
            except Exception:  # the worker must go on
                log.exception("skill manager discovery: handling %s failed", what)

    def _appeared(self, keys: SkillManagerKeys) -> None:
        try:
            with self._lock:
                proxy = self._proxies.get(keys.subsystem)
            new = proxy is None
            if proxy is None:
                proxy = RemoteSkillManager(self.wm, keys, self.robot, timeout=self.timeout)
            try:
                proxy.describe()
            except SkillManagerError as exc:
                log.error("%s", exc)
                with self._lock:
                    self.errors[keys.subsystem] = exc
                if new:
                    proxy.close()
                return
            with self._lock:
                self.errors.pop(keys.subsystem, None)
                self._proxies[keys.subsystem] = proxy
                listeners = list(self._listeners) if new else []
            for listener in listeners:
                listener(proxy)
        finally:
            with self._changed:
                self._pending -= 1
                self._last_event = time.monotonic()
                self._changed.notify_all()

    def _release_after_loss(self, proxy: RemoteSkillManager, ended: list[RemoteSkillCall]) -> None:
        """Release the robot's reservations that no call of its other managers still holds."""
        held: set[str] = set()
        for other in self.managers():
            if other is not proxy and other.available:
                held.update(other.reserved_by_running_calls())
        wm = self.wm
        reserved = [e for e in wm.related_to(RESERVED_BY, self.robot) if e not in held]
        if reserved:
            release(wm, self.robot, reserved)
            log.info("released the reservations of %s after losing %s: %s", self.robot, proxy, reserved)


def remote_task_manager(
    path: str | Path, wm: RemoteWorldModel, *, timeout: float = 10.0, **options: Any
) -> tuple[TaskManager, Task, SkillManagerDiscovery]:
    """A task manager for a task file whose skills run on the skill managers of its robot served on
    ``wm``'s world (``skiros run TASK --wm URL --remote-skills``): it waits up to ``timeout`` seconds
    for them, ticks on the wall clock (its skills run on their managers' clocks) and keeps using the
    managers that appear, go and come back. ``options`` go to ``TaskManager.from_task_file``."""
    from skiros.task import TaskManager

    found: list[SkillManagerDiscovery] = []

    def managers(world: WorldModel, robot: str | None) -> list[RemoteSkillManager]:
        if robot is None:
            raise TaskFileError("robot: a task whose skills run on skill managers elsewhere must name its robot")
        discovery = SkillManagerDiscovery(wm, robot)
        found.append(discovery)
        available = discovery.wait(timeout)
        if not available:
            discovery.close()
            raise SkillManagerError(
                f"no skill manager of {wm.ns.compact(robot)} announced itself on the world '{wm.client.address.world}' "
                f"within {timeout:g} s (start one: skiros skills serve --robot {wm.ns.compact(robot)} --subsystem … --wm …)"
            )
        return available

    try:
        tm, task = TaskManager.from_task_file(path, wm=wm, managers=managers, clock=WallClock(), **options)
    except BaseException:
        for discovery in found:
            discovery.close()
        raise
    discovery = found[0]
    discovery.attach(tm)
    return tm, task, discovery


__all__ = ["SkillManagerDiscovery", "remote_task_manager"]
