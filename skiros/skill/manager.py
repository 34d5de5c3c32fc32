"""Skill managers: one per subsystem (arm, base, camera…) of a robot.

A manager loads skill implementations from plugins (the ``skiros_skills`` hook), checks
each against its OWL description, registers the robot's ``skiros:hasSkill`` elements in
the world model, and ticks skill trees.

The tick contract: one loop ticks every active tree of the manager once per period,
then waits (wall clock) or advances the clock by the period (simulated clock). A tick
must return quickly; a leaf skill whose work blocks sets ``blocking = True`` and its
``tick`` runs in a worker thread, so it stalls neither its own tree nor the others.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import py_trees
from py_trees.common import Status as PtStatus

from skiros.core.clock import Clock, WallClock
from skiros.skill.behaviour import NullRecorder, Recorder, SkillRunner, latest_failure, next_seq
from skiros.skill.builder import Lookup, SkillEntry, TreeBuilder
from skiros.skill.description import SkillDescriptionError, load_description
from skiros.skill.result import FailureKind, SkillResult, Status
from skiros.skill.scope import Scope
from skiros.skill.skill import CompoundSkill, Primitives, Skill, SkillContext
from skiros.skill.tree_spec import Node
from skiros.world import UnknownNameError, WorldModel
from skiros.world import namespaces as ns

if TYPE_CHECKING:
    import pluggy

log = logging.getLogger(__name__)


@dataclass
class TreeRun:
    """A tree being ticked by a manager; ``status`` is running, success or failure.

    ``error`` is set when ticking the tree raised (a bug outside the skills, e.g. in a
    recorder): the tree is stopped and fails, the other trees go on.
    """

    name: str
    root: py_trees.behaviour.Behaviour
    scope: Scope
    paused: bool = False
    ticks: int = 0
    status: Status = Status.RUNNING
    done: threading.Event = field(default_factory=threading.Event)
    error: BaseException | None = None
    since: int = field(default_factory=next_seq)
    _preempt: bool = False

    @property
    def preempted(self) -> bool:
        """True once :meth:`SkillManager.preempt` was asked for this run."""
        return self._preempt

    def failure(self) -> SkillResult | None:
        """Why the tree failed (None unless it failed or is failing): the latest failed skill
        run in it, at the deepest level; PREEMPTED results of skills stopped as a
        consequence of another failure do not count, unless the tree itself was preempted."""
        if self.status is Status.SUCCESS:
            return None
        if self.error is not None:
            message = f"ticking the tree raised {type(self.error).__name__}: {self.error}"
            return SkillResult(f"tree {self.name}", Status.FAILURE, FailureKind.EXECUTION, message)
        return latest_failure(self.root, self.since, prefer_preempted=self._preempt)

    def current(self) -> list[SkillRunner]:
        """The skills running now, outermost first."""
        return [n for n in self.root.iterate() if isinstance(n, SkillRunner) and n.status == PtStatus.RUNNING]

    def wait(self, timeout: float | None = None) -> Status:
        self.done.wait(timeout)
        return self.status


class SkillManager:
    """Loads and runs the skills of one subsystem."""

    def __init__(
        self,
        wm: WorldModel,
        subsystem: str = "robot",
        *,
        robot: str | None = None,
        clock: Clock | None = None,
        rate_hz: float = 50.0,
        primitives: Primitives | None = None,
        recorder: Recorder | None = None,
    ) -> None:
        self.wm, self.subsystem = wm, subsystem
        self.robot = wm.iri(robot) if robot else None
        self.clock = clock or WallClock()
        self.period = 1.0 / rate_hz
        self.ctx = SkillContext(wm, self.clock, primitives, self.robot)
        self.recorder = recorder or NullRecorder()
        self._skills: dict[str, SkillEntry] = {}
        #: plugin name -> why its skills were left out (see :meth:`load_plugins`)
        self.left_out: dict[str, str] = {}
        self._runs: list[TreeRun] = []
        self._lock = threading.RLock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    # -- loading ----------------------------------------------------------------------
    def load(self, implementations: Iterable[type[Skill] | type[CompoundSkill]]) -> list[SkillEntry]:
        """Check and add skill implementations; raises :class:`~skiros.skill.description.SkillDescriptionError` saying where."""
        added = [self._entry(impl) for impl in implementations]
        for entry in added:
            self._skills[entry.description.iri] = entry
        self._register(added)
        return added

    def _entry(self, impl: Any) -> SkillEntry:
        """The checked entry of one implementation; raises
        :class:`~skiros.skill.description.SkillDescriptionError` saying where."""
        if not (isinstance(impl, type) and issubclass(impl, (Skill, CompoundSkill))):
            raise SkillDescriptionError(f"{impl!r} is not a Skill or CompoundSkill class")
        if not impl.description:
            raise SkillDescriptionError(
                f"{impl.__module__}.{impl.__qualname__} does not name its description (description = ...)"
            )
        try:
            iri = self.wm.iri(impl.description)
        except UnknownNameError as exc:
            raise SkillDescriptionError(f"{impl.__qualname__}: {exc.args[0]}") from None
        where = f"{impl.__module__}.{impl.__qualname__}"
        if not self.wm.ontology.is_class(iri):
            raise SkillDescriptionError(
                f"{where} names the description {impl.description}, which no loaded "
                f"ontology declares{self.wm.ontology.suggest(iri)}"
            )
        if not self.wm.ontology.is_subclass(iri, ns.SKIROS + "Skill"):
            raise SkillDescriptionError(
                f"{where} names the description {impl.description}, which is not a subclass of skiros:Skill"
            )
        if issubclass(impl, CompoundSkill) and impl.expand is CompoundSkill.expand:
            raise SkillDescriptionError(f"{where} is a CompoundSkill but does not implement expand()")
        return SkillEntry(impl, load_description(self.wm.ontology, iri), self.subsystem)

    def load_plugins(
        self, pm: pluggy.PluginManager, on_error: Callable[[str, Exception], None] | None = None
    ) -> list[SkillEntry]:
        """Load the skills every plugin offers for this subsystem (``skiros_skills`` hook).

        A skill that is refused (its description names unknown things, its class does not match)
        raises :class:`~skiros.skill.description.SkillDescriptionError`, unless ``on_error`` is
        given: then each plugin loads on its own, a plugin with a refused skill is told to
        ``on_error`` and left out (none of its skills load; :attr:`left_out` keeps why, for
        messages), and the others load."""
        loaded: list[SkillEntry] = []
        for impl in pm.hook.skiros_skills.get_hookimpls():
            plugin = impl.plugin_name
            try:
                found = cast("Iterable[Any]", impl.function() or ())
            except Exception as exc:  # the plugin's own bug: with on_error, it costs only its skills
                if on_error is None:
                    raise
                self.left_out[plugin] = f"its skiros_skills hook raised {type(exc).__name__}: {exc}"
                on_error(plugin, exc)
                continue
            mine = [cls for cls in found if getattr(cls, "subsystem", None) in (None, self.subsystem)]
            if on_error is None:
                loaded.extend(self.load(mine))
                continue
            try:
                self._check_all(mine)
            except SkillDescriptionError as exc:
                self.left_out[plugin] = str(exc)
                on_error(plugin, exc)
                continue
            loaded.extend(self.load(mine))
        return loaded

    def _check_all(self, implementations: Iterable[type[Skill] | type[CompoundSkill]]) -> None:
        """Check implementations as :meth:`load` does, loading none (a refused one raises)."""
        for impl in implementations:
            self._entry(impl)

    def _register(self, entries: list[SkillEntry]) -> None:
        if self.robot is None or not entries:
            return
        with self.wm.transaction() as tx:
            for entry in entries:
                local = entry.description.name
                element = f"{self.robot}-{self.subsystem}-{local}"
                if not self.wm.exists(element):
                    tx.add_element(entry.description.iri, id=element, label=entry.description.label)
                    tx.relate(self.robot, ns.SKIROS + "hasSkill", element)

    def skills(self) -> list[SkillEntry]:
        return list(self._skills.values())

    def lookup(self, name: str) -> SkillEntry | None:
        try:
            return self._skills.get(self.wm.iri(name))
        except UnknownNameError:
            return None

    def names(self) -> list[str]:
        return [self.wm.ns.compact(i) for i in self._skills]

    # -- running ----------------------------------------------------------------------
    def builder(self, lookup: Lookup | None = None, known: Callable[[], list[str]] | None = None) -> TreeBuilder:
        return TreeBuilder(lookup or self.lookup, self.ctx, self.recorder, known or self.names)

    def start_tree(
        self,
        node: Node,
        params: dict[str, Any] | None = None,
        *,
        name: str = "tree",
        builder: TreeBuilder | None = None,
    ) -> TreeRun:
        """Build (checking everything first) and schedule a tree; the loop or ``tick_once`` runs it."""
        scope = Scope(dict(params or {}), name="task")
        root = (builder or self.builder()).build(node, scope)
        run = TreeRun(name, root, scope)
        with self._lock:
            self._runs.append(run)
        return run

    def tick_once(self) -> None:
        """Tick every active, unpaused tree once; then advance a simulated clock by one period."""
        with self._lock:
            runs = [r for r in self._runs if r.status is Status.RUNNING]
        for run in runs:
            self._tick(run)
        if self.clock.simulated:
            self.clock.wait(self.period)  # a simulated clock's wait advances it

    def _tick(self, run: TreeRun) -> None:
        if run._preempt:
            run.root.stop(PtStatus.INVALID)
            self._end(run, Status.FAILURE)
            return
        if run.paused:
            return
        try:
            run.root.tick_once()
        except Exception as exc:  # not a skill's failure (those are typed results): a bug around them
            log.exception("tree %s raised while ticking", run.name)
            run.error = exc
            try:
                run.root.stop(PtStatus.INVALID)
            except Exception:
                log.exception("stopping tree %s after its error raised too", run.name)
            self._end(run, Status.FAILURE)
            return
        run.ticks += 1
        if run.root.status == PtStatus.SUCCESS:
            self._end(run, Status.SUCCESS)
        elif run.root.status == PtStatus.FAILURE:
            self._end(run, Status.FAILURE)

    def _end(self, run: TreeRun, status: Status) -> None:
        run.status = status
        with self._lock:
            if run in self._runs:
                self._runs.remove(run)
        run.done.set()

    def run(
        self, node: Node, params: dict[str, Any] | None = None, *, timeout: float | None = None, name: str = "tree"
    ) -> TreeRun:
        """Build and tick a tree to its end in this thread (with a simulated clock: as fast as possible)."""
        run = self.start_tree(node, params, name=name)
        return self.run_until_done(run, timeout=timeout)

    def run_until_done(self, run: TreeRun, *, timeout: float | None = None) -> TreeRun:
        start = self.clock.now()
        while run.status is Status.RUNNING:
            self.tick_once()
            if timeout is not None and self.clock.now() - start > timeout:
                self.preempt(run)
                self.tick_once()
                break
            if not self.clock.simulated:
                self.clock.wait(self.period)
        return run

    def pause(self, run: TreeRun) -> None:
        run.paused = True

    def resume(self, run: TreeRun) -> None:
        run.paused = False

    def preempt(self, run: TreeRun) -> None:
        """Stop a tree at its next tick; running skills get ``on_preempt`` and a PREEMPTED result."""
        run._preempt = True
        if run.paused:
            run.paused = False

    def start(self) -> None:
        """Tick in a background thread at the manager's rate until :meth:`stop`."""
        if self._thread is not None:
            return
        self._stop.clear()

        def loop() -> None:
            while not self._stop.is_set():
                began = self.clock.now() if not self.clock.simulated else 0.0
                self.tick_once()
                if not self.clock.simulated:
                    self.clock.wait(self.period - (self.clock.now() - began), self._stop)
                else:
                    self._stop.wait(0.0)

        self._thread = threading.Thread(target=loop, name=f"skill-manager-{self.subsystem}", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None


__all__ = ["FailureKind", "SkillManager", "TreeRun"]
