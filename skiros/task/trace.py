"""Structured traces of task runs: one JSON object per line (JSON Lines).

:class:`TraceRecorder` is the skill layer's recorder (``skill_started`` / ``skill_finished``)
and a world-model subscriber at once. It writes::

    {"event": "task_start", "format": "skiros-trace", "version": 1, "task": ..., "file": ...,
     "scene": ..., "robot": ..., "seed": ..., "clock": "simulated", "rate": 50.0,
     "params": {...}, "started_at": "2026-01-01T12:00:00+00:00", "sim_time": 0.0, "wall_time": 0.0}
    {"event": "skill_start", "id": 1, "parent": null, "depth": 0, "skill": "common:WmPick",
     "node": "common:WmPick", "params": {...}, "tick": 0, "sim_time": 0.0, "wall_time": 0.0001}
    {"event": "skill_end", "id": 1, ..., "started": true, "status": "success", "failure": null,
     "message": "...", "condition": null, "elements": [], "handled_by": null, "answered": false,
     "progress": 1.0, "changes": {"added": [[s, p, o], ...], "removed": [...]}, "summary": ["..."], ...}
    {"event": "wm_change", ...}          # a commit while no skill was running
    {"event": "tree", "nodes": [{"id": 0, "parent": null, "name": ..., "kind": "sequence", ...}, ...]}
    {"event": "status", "nodes": {"0": "running", "3": "success"}, "tick": 4, ...}
    {"event": "operator", "kind": "wrong_part", "message": ..., "answer": null, ...}
    {"event": "task_end", "status": "success", "failure": null, "ticks": 27,
     "sim_seconds": 0.54, "wall_seconds": 0.01, "summary": {"skills": {...}, ...}}

A failed skill's ``handled_by`` names the selector, ``repeat_until`` or ``no_fail`` that
decides on the failure (:func:`~skiros.skill.failure_handling.failure_handler`), and
``answered`` is true for a *check answered no*: a handled failure of a skill that did nothing
(it did not start, or it ended in the tick it started without changing the world model), such
as a selector's guard. ``summary.skills`` counts answered checks apart from failures. A run of
a goal's plan has ``plan`` in its ``task_start`` (the goal, the attempt, the steps, the failure
it re-plans after). A goal's run is one file: each attempt is a ``task_start`` … ``task_end``
segment, written one after the other, an attempt whose planning failed (or found the goal
already holding) included — its ``plan`` has a ``status`` other than ``solved`` and no skill
ran. Rendering is the CLI's (:mod:`skiros.cli.trace_view`).

Version 2 added what a monitor needs to show (and replay) the tree: the ``tree`` event (the
expanded tree once, before the first tick: :func:`~skiros.task.tree_structure.describe_tree`),
``status`` events (after a tick, the nodes whose status changed: ``idle``, ``running``,
``success``, ``failure``), ``tree_node`` (the node's id) in skill events, and ``operator``
events (a question to the operator, ``answer`` null, and its answer).

Times are seconds since the task started: ``sim_time`` on the task's clock (simulated, or
the wall clock for ``clock: wall``), ``wall_time`` on the computer's monotonic clock. IRIs
are compacted (``:alternator_1``, ``skiros:contain``). World-model changes are attributed
to the innermost skill running when they were committed (the deepest in the tree; among
equally deep ones, as with two leaves of a parallel, the one that started last).
"""

from __future__ import annotations

import datetime as dt
import json
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import py_trees

from skiros.core.clock import Clock
from skiros.primitive.feed import OperatorExchange, Record
from skiros.skill.behaviour import SkillRunner
from skiros.skill.failure_handling import failure_handler
from skiros.skill.result import FailureKind, SkillResult, Status
from skiros.task.errors import TaskError
from skiros.task.tree_structure import StatusTracker, describe_tree
from skiros.world import ChangeSet, WorldModel
from skiros.world import namespaces as ns

TRACE_FORMAT = "skiros-trace"
TRACE_VERSION = 2
Listener = Callable[[dict[str, Any]], None]


class TraceError(TaskError):
    """A trace file that cannot be read: ``path`` and ``line`` say where."""

    def __init__(self, message: str, path: str, line: int | None = None):
        self.path, self.line, self.reason = path, line, message
        super().__init__(f"{path}:{line}: {message}" if line else f"{path}: {message}")


def jsonable(value: Any, compact: Callable[[str], str]) -> Any:
    if isinstance(value, str):
        return compact(value) if "://" in value or value.startswith("urn:") else value
    if value is None or isinstance(value, (bool, int, float)):
        return value
    if isinstance(value, dict):
        return {str(k): jsonable(v, compact) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [jsonable(v, compact) for v in value]
    return str(value)


def failure_record(result: SkillResult | None, compact: Callable[[str], str]) -> dict[str, Any] | None:
    """A failed result as JSON: skill, kind, message, condition (description and IRI), elements."""
    if result is None or result.status is not Status.FAILURE:
        return None
    condition = result.condition
    return {
        "skill": result.skill,
        "kind": result.kind.value if result.kind else None,
        "message": result.message,
        "condition": None
        if condition is None
        else {"description": condition.describe(), "iri": compact(condition.iri) if condition.iri else None},
        "elements": [compact(e) for e in result.elements],
    }


@dataclass
class _Run:
    """One run of a skill node, between its start and its end."""

    id: int
    node: SkillRunner
    parent: int | None
    depth: int
    order: int
    sim_start: float
    wall_start: float
    tick: int
    added: list[Any] = field(default_factory=list)
    removed: list[Any] = field(default_factory=list)


class TraceRecorder:
    """Records skill starts and ends and world-model changes of one task run.

    Events go to a JSON Lines file (after :meth:`open`) and to ``listener`` (for live
    displays); before :meth:`open` nothing is written, so a tree can be built (and rejected)
    with this recorder without leaving a trace.
    """

    def __init__(self, wm: WorldModel, clock: Clock, listener: Listener | None = None) -> None:
        self.wm, self.clock, self.listener = wm, clock, listener
        self.compact = wm.ns.compact
        self.path: Path | None = None
        self.tick = 0
        #: skill runs: started, succeeded, answered (checks answered no), failed (the others), preempted
        self.counts = {"started": 0, "succeeded": 0, "answered": 0, "failed": 0, "preempted": 0}
        self.last_failure: SkillResult | None = None
        self._file: IO[str] | None = None
        self._runs: dict[int, _Run] = {}
        self._next_id = 0
        self._order = 0
        self._lock = threading.RLock()
        self._subscription: Any = None
        self._sim0 = clock.now()
        self._wall0 = time.perf_counter()
        self._active = False
        self._tracker: StatusTracker | None = None
        self._node_ids: dict[int, int] = {}

    # -- times ------------------------------------------------------------------------
    def sim_time(self) -> float:
        return round(self.clock.now() - self._sim0, 9)

    def wall_time(self) -> float:
        return round(time.perf_counter() - self._wall0, 6)

    # -- lifecycle ----------------------------------------------------------------------
    def open(self, path: str | Path | None, header: dict[str, Any], *, append: bool = False) -> None:
        """Start recording: open ``path`` (None: events go only to the listener), subscribe to
        the world model, and write the ``task_start`` event (``header`` adds task, file, seed...).
        ``append`` adds this run to the end of ``path`` (a goal's next attempt) instead of
        starting the file afresh."""
        self._sim0, self._wall0 = self.clock.now(), time.perf_counter()
        if path is not None:
            self.path = Path(path)
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = self.path.open("a" if append else "w", encoding="utf-8")
        self._subscription = self.wm.subscribe(self._changed)
        self._active = True
        started = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
        self._emit(
            {
                "event": "task_start",
                "format": TRACE_FORMAT,
                "version": TRACE_VERSION,
                **jsonable(header, self.compact),
                "started_at": started,
                "sim_time": 0.0,
                "wall_time": 0.0,
            }
        )

    def close(
        self, status: Status, failure: SkillResult | None, ticks: int, extra: dict[str, Any] | None = None
    ) -> None:
        """Write ``task_end`` and stop recording (idempotent)."""
        if not self._active:
            return
        self._emit(
            {
                "event": "task_end",
                "status": status.value,
                "failure": failure_record(failure, self.compact),
                "ticks": ticks,
                "sim_seconds": self.sim_time(),
                "wall_seconds": self.wall_time(),
                "summary": {"skills": dict(self.counts), **(jsonable(extra or {}, self.compact))},
                "sim_time": self.sim_time(),
                "wall_time": self.wall_time(),
            }
        )
        self._active = False
        if self._subscription is not None:
            self._subscription.cancel()
            self._subscription = None
        if self._file is not None:
            self._file.close()
            self._file = None

    def record_tree(self, root: py_trees.behaviour.Behaviour) -> None:
        """Write the ``tree`` event (the tree's nodes) and follow their statuses from now on."""
        if not self._active:
            return
        records, nodes = describe_tree(root, self.compact, lambda v: jsonable(v, self.compact))
        self._tracker = StatusTracker(nodes)
        self._node_ids = {id(n): i for i, n in enumerate(nodes)}
        self._emit(
            {
                "event": "tree",
                "nodes": records,
                "tick": self.tick,
                "sim_time": self.sim_time(),
                "wall_time": self.wall_time(),
            }
        )

    def record_statuses(self) -> None:
        """Write a ``status`` event with the nodes whose status changed since the last one (none: nothing)."""
        if not self._active or self._tracker is None:
            return
        changed = self._tracker.changes()
        if changed:
            self._emit(
                {
                    "event": "status",
                    "nodes": {str(k): v for k, v in changed.items()},
                    "tick": self.tick,
                    "sim_time": self.sim_time(),
                    "wall_time": self.wall_time(),
                }
            )

    def observed(self, record: Record) -> None:
        """A primitive feed's record: operator questions and answers become ``operator`` events."""
        if not self._active or not isinstance(record, OperatorExchange):
            return
        self._emit(
            {
                "event": "operator",
                "kind": record.kind,
                "message": record.message,
                "element": self.compact(record.element) if record.element else None,
                "position": list(record.position) if record.position else None,
                "answer": record.answer,
                "tick": self.tick,
                "sim_time": self.sim_time(),
                "wall_time": self.wall_time(),
            }
        )

    def _emit(self, event: dict[str, Any]) -> None:
        if self._file is not None:
            self._file.write(json.dumps(event, ensure_ascii=False, default=str) + "\n")
            self._file.flush()
        if self.listener is not None:
            self.listener(event)

    # -- the Recorder protocol ------------------------------------------------------------
    def skill_started(self, node: SkillRunner, params: dict[str, Any]) -> None:
        if not self._active:
            return
        with self._lock:
            parent = self._enclosing(node)
            self._next_id += 1
            self._order += 1
            run = _Run(
                self._next_id,
                node,
                parent.id if parent else None,
                parent.depth + 1 if parent else 0,
                self._order,
                self.sim_time(),
                self.wall_time(),
                self.tick,
            )
            self._runs[id(node)] = run
            self.counts["started"] += 1
            self._emit(
                {
                    "event": "skill_start",
                    "id": run.id,
                    "tree_node": self._node_ids.get(id(node)),
                    "parent": run.parent,
                    "depth": run.depth,
                    "skill": node.skill_name,
                    "node": node.name,
                    "params": jsonable(params, self.compact),
                    "tick": self.tick,
                    "sim_time": run.sim_start,
                    "wall_time": run.wall_start,
                }
            )

    def skill_finished(self, node: SkillRunner, result: SkillResult) -> None:
        if not self._active:
            return
        with self._lock:
            run = self._runs.pop(id(node), None)
            started = run is not None
            if run is None:  # failed before it started (grounding or a pre-condition)
                parent = self._enclosing(node)
                self._next_id += 1
                run = _Run(
                    self._next_id,
                    node,
                    parent.id if parent else None,
                    parent.depth + 1 if parent else 0,
                    0,
                    self.sim_time(),
                    self.wall_time(),
                    self.tick,
                )
            handler = None
            if result.status is Status.FAILURE and result.kind is not FailureKind.PREEMPTED:
                handler = failure_handler(node)
            # a check answered no: a handled failure that did nothing (did not start, or ended in
            # the tick it started without changing the world model)
            answered = handler is not None and (
                not started or (run.tick == self.tick and not run.added and not run.removed)
            )
            if result.status is Status.SUCCESS:
                self.counts["succeeded"] += 1
            elif result.kind is FailureKind.PREEMPTED:
                self.counts["preempted"] += 1
            elif answered:
                self.counts["answered"] += 1
            else:
                self.counts["failed"] += 1
                self.last_failure = result
            failure = failure_record(result, self.compact)
            sim_end, wall_end = self.sim_time(), self.wall_time()
            self._emit(
                {
                    "event": "skill_end",
                    "id": run.id,
                    "tree_node": self._node_ids.get(id(node)),
                    "parent": run.parent,
                    "depth": run.depth,
                    "skill": node.skill_name,
                    "node": node.name,
                    "started": started,
                    "status": result.status.value,
                    "failure": failure["kind"] if failure else None,
                    "message": result.message,
                    "condition": failure["condition"] if failure else None,
                    "elements": failure["elements"] if failure else [],
                    "handled_by": {"kind": handler.kind.value, "node": handler.node} if handler else None,
                    "answered": answered,
                    "progress": result.progress,
                    "params": jsonable(result.params, self.compact),
                    "changes": {"added": run.added, "removed": run.removed},
                    "summary": summarize_changes(self.wm, run.added, run.removed),
                    "tick": self.tick,
                    "sim_time": sim_end,
                    "wall_time": wall_end,
                    "sim_duration": round(sim_end - run.sim_start, 9),
                    "wall_duration": round(wall_end - run.wall_start, 6),
                }
            )

    def _enclosing(self, node: py_trees.behaviour.Behaviour | SkillRunner) -> _Run | None:
        """The running skill whose subtree holds ``node`` (its nearest skill ancestor)."""
        parent = node.parent
        while parent is not None:
            run = self._runs.get(id(parent))
            if run is not None:
                return run
            parent = parent.parent
        return None

    # -- world-model changes ----------------------------------------------------------------
    def _changed(self, change: ChangeSet) -> None:
        if not self._active:
            return
        added = [self._triple(t) for t in change.added]
        removed = [self._triple(t) for t in change.removed]
        with self._lock:
            if self._runs:
                run = max(self._runs.values(), key=lambda r: (r.depth, r.order))
                _net(run.added, run.removed, added, removed)
                return
            self._emit(
                {
                    "event": "wm_change",
                    "revision": change.revision,
                    "changes": {"added": added, "removed": removed},
                    "summary": summarize_changes(self.wm, added, removed),
                    "tick": self.tick,
                    "sim_time": self.sim_time(),
                    "wall_time": self.wall_time(),
                }
            )

    def _triple(self, triple: tuple[str, str, object]) -> list[Any]:
        return compact_triple(self.wm, triple)


def _net(
    run_added: list[list[Any]], run_removed: list[list[Any]], added: list[list[Any]], removed: list[list[Any]]
) -> None:
    """Add a commit to a skill run's changes, netted: a statement the run added and then removed
    (a reservation taken and released) is no change of the run."""
    for triple in removed:
        if triple in run_added:
            run_added.remove(triple)
        else:
            run_removed.append(triple)
    for triple in added:
        if triple in run_removed:
            run_removed.remove(triple)
        else:
            run_added.append(triple)


def compact_triple(wm: WorldModel, triple: tuple[str, str, object]) -> list[Any]:
    """A world-model triple as the trace writes it: IRIs compacted (objects of object properties
    and types too), literal values as JSON values."""
    s, p, o = triple
    compact = wm.ns.compact
    info = wm.ontology.property(p) if isinstance(o, str) and p != ns.RDF_TYPE else None
    is_iri = isinstance(o, str) and (p == ns.RDF_TYPE or (info is not None and info.kind == "object"))
    return [compact(s), compact(p), compact(str(o)) if is_iri else jsonable(o, str)]


# -- summaries ---------------------------------------------------------------------------------
def summarize_changes(wm: WorldModel, added: Iterable[Sequence[Any]], removed: Iterable[Sequence[Any]]) -> list[str]:
    """Readable lines for compacted change triples: moves in the spatial tree, new and removed
    elements, property changes, relations set and cleared; pose updates folded into one line."""
    compact = wm.ns.compact
    tree = {compact(p) for p in wm.ontology.tree_predicates} | {compact(ns.CONTAIN), compact(ns.HAS_A)}
    pose = {compact(p) for p in ns.POSE_PROPERTIES}
    rdf_type = compact(ns.RDF_TYPE)
    added, removed = [tuple(t) for t in added], [tuple(t) for t in removed]
    lines: list[str] = []
    new = [s for s, p, _ in added if p == rdf_type and not any(r[0] == s and r[1] == rdf_type for r in removed)]
    gone = [s for s, p, _ in removed if p == rdf_type and not any(a[0] == s and a[1] == rdf_type for a in added)]
    for s in dict.fromkeys(new):
        types = ", ".join(str(o) for s2, p, o in added if s2 == s and p == rdf_type)
        lines.append(f"+ {s} ({types})")
    for s in dict.fromkeys(gone):
        lines.append(f"- {s}")
    skip = set(new) | set(gone)
    old_parent = {o: s for s, p, o in removed if p in tree}
    new_parent = {o: s for s, p, o in added if p in tree}
    moved = set()
    for child in dict.fromkeys([*new_parent, *old_parent]):
        if child in skip:
            continue
        moved.add(child)
        if child in old_parent and child in new_parent:
            lines.append(f"{child}: {old_parent[child]} → {new_parent[child]}")
        elif child in new_parent:
            lines.append(f"{child}: now under {new_parent[child]}")
        else:
            lines.append(f"{child}: taken from {old_parent[child]}")
    posed = [s for s, p, _ in added if p in pose and s not in moved and s not in skip]
    for s in dict.fromkeys(posed):
        lines.append(f"{s}: pose changed")
    before = {(s, p): o for s, p, o in removed if p not in tree and p not in pose and p != rdf_type}
    after = {(s, p): o for s, p, o in added if p not in tree and p not in pose and p != rdf_type}
    for s, p in dict.fromkeys([*after, *before]):
        if s in skip:
            continue
        if (s, p) in before and (s, p) in after:
            lines.append(f"{s} {p}: {before[s, p]!r} → {after[s, p]!r}")
        elif (s, p) in after:
            lines.append(f"+ {s} {p} {show_value(after[s, p])}")
        else:
            lines.append(f"- {s} {p} {show_value(before[s, p])}")
    return lines


def show_value(value: Any) -> str:
    """A compacted IRI as it is (``:pallet``), anything else as its repr."""
    return value if isinstance(value, str) and ":" in value and " " not in value else repr(value)


# -- reading ---------------------------------------------------------------------
def read_trace(path: str | Path) -> list[dict[str, Any]]:
    """The events of a trace file; raises :class:`TraceError` naming the line of a bad one."""
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TraceError("no such trace file", str(file)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TraceError(f"cannot read the trace: {exc}", str(file)) from None
    events: list[dict[str, Any]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            event = json.loads(line)
        except json.JSONDecodeError as exc:
            raise TraceError(f"not a JSON object: {exc.msg} (column {exc.colno})", str(file), number) from None
        if not isinstance(event, dict) or not isinstance(event.get("event"), str):
            raise TraceError('each line must be a JSON object with an "event" key', str(file), number)
        if not events and (event["event"] != "task_start" or event.get("format") != TRACE_FORMAT):
            raise TraceError(
                f"not a skiros trace: the first event must be a {TRACE_FORMAT} task_start", str(file), number
            )
        _check_fields(event, str(file), number)
        events.append(event)
    if not events:
        raise TraceError("the trace is empty", str(file))
    return events


#: JSON types of the event fields that readers rely on (bool is not a number here)
_JSON_TYPES: dict[str, tuple[type, ...]] = {
    "number": (int, float),
    "string": (str,),
    "id": (int, str),
    "object": (dict,),
    "list": (list,),
    "whole number": (int,),
}
#: per event kind: field -> (JSON type, required)
_FIELDS: dict[str, dict[str, tuple[str, bool]]] = {
    "task_start": {"rate": ("number", False), "params": ("object", False)},
    "skill_start": {
        "id": ("id", True),
        "skill": ("string", True),
        "sim_time": ("number", True),
        "params": ("object", True),
        "depth": ("whole number", False),
    },
    "skill_end": {
        "id": ("id", True),
        "skill": ("string", True),
        "status": ("string", True),
        "sim_time": ("number", True),
        "sim_duration": ("number", False),
        "depth": ("whole number", False),
        "condition": ("object", False),
        "elements": ("list", False),
        "summary": ("list", False),
    },
    "wm_change": {"sim_time": ("number", True), "summary": ("list", False)},
    "task_end": {
        "status": ("string", True),
        "failure": ("object", False),
        "summary": ("object", False),
        "sim_seconds": ("number", False),
        "wall_seconds": ("number", False),
    },
}


def _check_fields(event: dict[str, Any], path: str, line: int) -> None:
    """Raise :class:`TraceError` for a missing field, or one of the wrong JSON type."""
    kind = event["event"]
    for name, (json_type, required) in _FIELDS.get(kind, {}).items():
        value = event.get(name)
        if value is None:
            if required:
                raise TraceError(f'a {kind} event has no "{name}" field', path, line)
        elif isinstance(value, bool) or not isinstance(value, _JSON_TYPES[json_type]):
            article = "an" if json_type[0] in "aeiou" else "a"
            raise TraceError(f'"{name}" of a {kind} event must be {article} {json_type}, not {value!r}', path, line)
