"""The independent judge of a navigation run (seed 001 §8), on ground truth, by the reference semantics.

It knows nothing of the learned models or of what the robot believed: given the command, the
start pose, the true objects of the town (footprints and labels) and the driven path, it resolves
which objects the command can mean (:func:`resolve`: every object of the label that satisfies the
constraints by :mod:`skills.navigation.semantics`, landmarks resolved first) and decides:

* **goal**: the final position is within :data:`~skills.navigation.semantics.AT_OBJECT` of a valid
  goal object, or — for a region goal ("the back of the building …") — in that region of a valid
  landmark (its relation holds and it is at most :data:`~skills.navigation.semantics.REGION_DEPTH`
  from the footprint);
``meant`` fixes what a landmark label refers to when the commander means one object ("the car" in
view when the command was given); without it any object of the label will do.

* **action constraint**: for the landmark the commander means (else the valid one nearest the start),
  no point of the path within :data:`BESIDE` of it lies on the forbidden side ("stay to the left of
  the car": nowhere right of the car), and "around" passes within
  :data:`~skills.navigation.semantics.AROUND`.

Benchmarks call it; no skill imports it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from skills.navigation.grammar import Command, ObjectRef
from skills.navigation.semantics import (
    AROUND,
    AT_OBJECT,
    REGION_DEPTH,
    REGION_RELATION,
    Footprint,
    holds,
    landmark_frame,
    relation_point,
)

#: path points this close (m) to an action constraint's landmark must respect its side
BESIDE = 10.0


@dataclass(frozen=True)
class TruthObject:
    id: str
    label: str
    footprint: Footprint


@dataclass(frozen=True)
class Judgement:
    success: bool
    kind: str  # success, wrong goal, constraint violated, goal on the forbidden side, not at goal
    message: str
    goals: tuple[str, ...] = field(default=())


def _robot(start: tuple[float, float, float]) -> TruthObject:
    return TruthObject("robot", "robot", Footprint.square(start[0], start[1], 0.8))


def resolve(
    ref: ObjectRef,
    truth: Sequence[TruthObject],
    start: tuple[float, float, float],
    meant: dict[str, str] | None = None,
    *,
    landmark: bool = False,
) -> list[TruthObject]:
    """The true objects ``ref`` can mean (label and constraints). ``meant`` names the object the
    commander means by a landmark label ("the car": the one in view), when known."""
    pool = [_robot(start)] if ref.label == "robot" else [o for o in truth if o.label == ref.label]
    if landmark and meant and ref.label in meant and not ref.constraints:
        pool = [o for o in pool if o.id == meant[ref.label]]
    if not ref.constraints:
        return pool
    out = []
    for o in pool:
        results = []
        for rel in ref.constraints:
            landmarks = [lm for lm in resolve(rel.landmark, truth, start, meant, landmark=True) if lm.id != o.id]
            results.append(
                any(
                    _holds(rel.relation, relation_point(rel.relation, o.footprint, lm.footprint), lm, start)
                    for lm in landmarks
                )
            )
        if (all(results) if ref.op == "and" else any(results)) and results:
            out.append(o)
    return out


def _holds(relation: str, point: np.ndarray, landmark: TruthObject, start: tuple[float, float, float]) -> bool:
    heading = start[2] if landmark.label == "robot" else None
    frame = landmark_frame(landmark.footprint, (start[0], start[1]), heading)
    return bool(holds(relation, np.atleast_2d(point), landmark.footprint, frame)[0])


def goal_reached(
    command: Command,
    truth: Sequence[TruthObject],
    start: tuple[float, float, float],
    final: tuple[float, float],
    meant: dict[str, str] | None = None,
) -> tuple[bool, tuple[str, ...]]:
    """Whether ``final`` is in the commanded goal, and the ids of the objects that make it so."""
    valid = resolve(command.goal.target, truth, start, meant)
    point = np.array([final])
    hits = []
    for o in valid:
        if command.goal.region is None:
            if o.footprint.distance(point)[0] <= AT_OBJECT:
                hits.append(o.id)
        else:
            relation = REGION_RELATION[command.goal.region]
            if o.footprint.distance(point)[0] <= REGION_DEPTH and _holds(relation, point[0], o, start):
                hits.append(o.id)
    return bool(hits), tuple(hits)


def constraint_respected(
    command: Command,
    truth: Sequence[TruthObject],
    start: tuple[float, float, float],
    path: np.ndarray,
    meant: dict[str, str] | None = None,
) -> tuple[bool, str]:
    """Whether the path keeps every action constraint (see the module's docstring)."""
    for rel in command.action_constraints:
        landmarks = resolve(rel.landmark, truth, start, meant, landmark=True)
        if not landmarks:
            return False, f"no {rel.landmark.label} for '{rel.relation}' in the town"
        lm = min(landmarks, key=lambda o: float(o.footprint.distance(np.array([start[:2]]))[0]))
        gap = lm.footprint.distance(path)
        if rel.relation == "around":
            if float(gap.min()) > AROUND:
                return False, f"the path keeps {gap.min():.1f} m from {lm.id} (around: {AROUND:g} m)"
            continue
        other = {"left_of": "right_of", "right_of": "left_of"}[rel.relation]
        close = path[gap <= BESIDE]
        if len(close) == 0:
            continue
        heading = start[2] if lm.label == "robot" else None
        frame = landmark_frame(lm.footprint, (start[0], start[1]), heading)
        wrong = holds(other, close, lm.footprint, frame) & (lm.footprint.distance(close) > 0.5)
        if wrong.any():
            return False, f"the path goes {other.replace('_', ' ')} {lm.id} ({int(wrong.sum())} points)"
    return True, "constraints kept"


def judge(
    command: Command,
    truth: Sequence[TruthObject],
    start: tuple[float, float, float],
    path: Sequence[tuple[float, float]],
    meant: dict[str, str] | None = None,
) -> Judgement:
    """Success, or the kind of failure, of a run that drove ``path`` from ``start``."""
    pts = np.asarray(path, dtype=float).reshape(-1, 2)
    if len(pts) == 0:
        pts = np.array([start[:2]])
    final = (float(pts[-1, 0]), float(pts[-1, 1]))
    reached, goals = goal_reached(command, truth, start, final, meant)
    kept, why = constraint_respected(command, truth, start, pts, meant)
    if reached and kept:
        return Judgement(True, "success", f"at {', '.join(goals)}; {why}", goals)
    if not reached:
        near = [
            o
            for o in truth
            if o.label == command.goal.target.label
            and o.footprint.distance(np.array([final]))[0] <= AT_OBJECT + (REGION_DEPTH if command.goal.region else 0.0)
        ]
        kind = "wrong goal" if near else "not at goal"
        where = f"ended at ({final[0]:.1f}, {final[1]:.1f})"
        return Judgement(False, kind, f"{where}{', by ' + near[0].id + ' (not the one meant)' if near else ''}")
    if command.goal.region is None and _goal_on_forbidden_side(command, truth, start, goals, meant):
        # "stay to the left of the building; navigate to a barrel to the right of it", the barrel within the
        # band the constraint guards: no path reaches it without crossing the forbidden side
        return Judgement(False, "goal on the forbidden side", f"{why}; the goal stands there too", goals)
    return Judgement(False, "constraint violated", why, goals)


def _goal_on_forbidden_side(
    command: Command,
    truth: Sequence[TruthObject],
    start: tuple[float, float, float],
    goals: Sequence[str],
    meant: dict[str, str] | None,
) -> bool:
    """Whether every reached goal object stands on a side-constraint's forbidden side, within :data:`BESIDE`."""
    objects = [o for o in truth if o.id in goals]
    for rel in command.action_constraints:
        if rel.relation not in ("left_of", "right_of"):
            continue
        landmarks = resolve(rel.landmark, truth, start, meant, landmark=True)
        if not landmarks:
            continue
        lm = min(landmarks, key=lambda o: float(o.footprint.distance(np.array([start[:2]]))[0]))
        heading = start[2] if lm.label == "robot" else None
        frame = landmark_frame(lm.footprint, (start[0], start[1]), heading)
        other = {"left_of": "right_of", "right_of": "left_of"}[rel.relation]
        if objects and all(
            holds(other, o.footprint.centre[None], lm.footprint, frame)[0]
            and float(lm.footprint.distance(o.footprint.centre[None])[0]) <= BESIDE
            for o in objects
        ):
            return True
    return False


def path_length(path: Sequence[tuple[float, float]]) -> float:
    return float(sum(math.dist(a, b) for a, b in itertools.pairwise(path)))


__all__ = [
    "BESIDE",
    "Judgement",
    "TruthObject",
    "constraint_respected",
    "goal_reached",
    "judge",
    "path_length",
    "resolve",
]
