"""Symbol grounding with spatial constraints, and prediction from linguistic context (seed 001 §7.2, §6.2).

A symbol's candidates start from their label probability ``p_o(L)`` (perception's distribution);
each goal-constraint multiplies in how well its best landmark satisfies it,
``max_o' p(ψ_γ = o') p(r_γ | φ(x, y, o, o'))`` (the paper sums over landmarks; the maximum keeps a
score a probability), with the landmark's own distribution grounded first (innermost constraints first: constraints propagate from the
landmarks that only their labels constrain) and the learned relation
(:mod:`skills.navigation.relations`); ``and`` multiplies, ``or`` takes ``1 − Π(1 − p)``. The best
score is the confidence: how well the answer satisfies label and constraints. When it is low the
world model is inconsistent with the command, and :func:`predict_location` proposes where an
object of the goal's label would best satisfy the constraints (§6.2), for the skill to hypothesize.
The joint grounding of goal and action-constraint landmark re-weights pairs by the cost of their
paths (:func:`joint`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from skills.navigation.grammar import ObjectRef
from skills.navigation.relations import RelationModels
from skills.navigation.semantics import GAP_RELATIONS, relation_point
from skills.navigation.town_model import Candidate


@dataclass(frozen=True)
class Viewpoint:
    """The robot's pose when the command was given (relations are seen from there)."""

    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> tuple[float, float]:
        return self.x, self.y


def relation_probability(
    models: RelationModels, relation: str, points: np.ndarray, landmark: Candidate, view: Viewpoint
) -> np.ndarray:
    heading = view.yaw if landmark.kind == "robot" else None
    return models.probability(relation, points, landmark.footprint, view.xy, heading)


def ground(
    ref: ObjectRef, pool: Sequence[Candidate], models: RelationModels, view: Viewpoint, *, floor: float = 0.05
) -> dict[str, float]:
    """Score (label probability × constraint satisfaction) of each candidate for ``ref``.

    A constraint is satisfied as well as by its best landmark: ``max_o' p(ψ_γ = o') p(r_γ | φ)``,
    where a definite landmark without constraints of its own ("the car") is weighed by its
    salience, ``exp(−d / SALIENCE)`` of its distance from where the command was given (normalized
    to the most salient): the commander means the one in view.
    """
    scores = {c.id: c.p(ref.label) for c in pool if c.p(ref.label) >= floor}
    if not ref.constraints or not scores:
        return scores
    by_id = {c.id: c for c in pool}
    parts: list[dict[str, float]] = []
    for rel in ref.constraints:
        land = ground(rel.landmark, pool, models, view, floor=floor)
        if rel.landmark.definite and not rel.landmark.constraints:
            land = salient(land, by_id, view)
        top = sorted(land.items(), key=lambda kv: -kv[1])[:5]
        part: dict[str, float] = {}
        for cid in scores:
            c = by_id[cid]
            part[cid] = max(
                (
                    s
                    * float(
                        relation_probability(
                            models,
                            rel.relation,
                            relation_point(rel.relation, c.footprint, by_id[lid].footprint)[None],
                            by_id[lid],
                            view,
                        )[0]
                    )
                    for lid, s in top
                    if lid != cid
                ),
                default=0.0,
            )
        parts.append(part)
    out = {}
    for cid, prior in scores.items():
        values = [p[cid] for p in parts]
        sat = float(np.prod(values)) if ref.op == "and" else 1.0 - float(np.prod([1.0 - v for v in values]))
        out[cid] = prior * sat
    return out


#: metres over which a definite landmark's salience falls by e (the nearer to the start, the likelier meant)
SALIENCE = 25.0
#: the half field of view (rad) of the robot's camera when the command was given, and the weight of a
#: landmark outside it: "the car" is the one the commander and the robot look at, not one behind the robot
IN_VIEW = math.radians(45.0)
OUT_OF_VIEW = 0.3


def salient(scores: dict[str, float], by_id: dict[str, Candidate], view: Viewpoint) -> dict[str, float]:
    """Scores weighed by salience (distance from the viewpoint, and whether the landmark was in view
    there), the most salient kept at its score."""
    if not scores:
        return scores
    here = np.array([view.xy])

    def salience(c: Candidate) -> float:
        # in view if its centre or a corner is (a building seen at the edge of the view, its outline partly a guess)
        d = np.vstack([c.centre, c.footprint.outline]) - here[0]
        bearing = np.arctan2(d[:, 1], d[:, 0]) - view.yaw
        ahead = bool((np.abs((bearing + math.pi) % (2 * math.pi) - math.pi) <= IN_VIEW).any())
        return math.exp(-float(c.footprint.distance(here)[0]) / SALIENCE) * (1.0 if ahead else OUT_OF_VIEW)

    weighted = {k: v * salience(by_id[k]) if by_id[k].kind != "robot" else v for k, v in scores.items()}
    top = max(weighted.values())
    return {k: v * max(scores.values()) / top for k, v in weighted.items()} if top > 0 else weighted


def best(scores: dict[str, float]) -> tuple[str | None, float]:
    if not scores:
        return None, 0.0
    cid = max(scores, key=lambda k: scores[k])
    return cid, scores[cid]


def predict_location(
    ref: ObjectRef,
    pool: Sequence[Candidate],
    models: RelationModels,
    view: Viewpoint,
    cells: np.ndarray,
    allowed: np.ndarray,
    *,
    closeness: float = 0.04,
    reach: float = 22.0,
    extent: float = 0.0,
) -> tuple[np.ndarray | None, float]:
    """Where an object for ``ref`` best satisfies its constraints: the allowed cell (rows of
    ``cells`` (N, 2)) maximizing the constraints' probability minus ``closeness`` × the distance
    to the landmarks (the nearest place that fits, as a person would point), within ``reach`` of
    them. ``extent`` is the object's half size: a gap relation is judged that much nearer the
    landmark than the cell (the object's own near side). (None, 0) when ``ref`` has no constraint
    or no landmark."""
    if not ref.constraints or not allowed.any():
        return None, 0.0
    by_id = {c.id: c for c in pool}
    landmarks = []
    for rel in ref.constraints:
        land = ground(rel.landmark, pool, models, view)
        if rel.landmark.definite and not rel.landmark.constraints:
            land = salient(land, by_id, view)
        lid, score = best(land)
        if lid is None:
            return None, 0.0
        landmarks.append((rel, by_id[lid], score))
    centres = np.array([c.centre for _, c, _ in landmarks])
    close = np.linalg.norm(cells[:, None, :] - centres[None], axis=-1).min(axis=1) <= reach
    pts = cells[allowed & close]
    if len(pts) == 0:
        return None, 0.0
    total = np.ones(len(pts)) if ref.op == "and" else np.zeros(len(pts))
    near = np.zeros(len(pts))
    for rel, landmark, score in landmarks:
        lid = landmark.id
        at = _toward(pts, landmark.centre, extent) if rel.relation in GAP_RELATIONS else pts
        p = relation_probability(models, rel.relation, at, by_id[lid], view) * min(1.0, score)
        total = total * p if ref.op == "and" else 1.0 - (1.0 - total) * (1.0 - p)
        near += by_id[lid].footprint.distance(pts)
    value = total - closeness * near
    k = int(np.argmax(value))
    return pts[k], float(total[k])


def _toward(points: np.ndarray, target: np.ndarray, step: float) -> np.ndarray:
    """Points moved ``step`` m toward ``target`` (not past it)."""
    d = target[None] - points
    n = np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
    return points + d / n * np.minimum(n, step)


@dataclass(frozen=True)
class JointGrounding:
    goal: str | None
    landmark: str | None
    confidence: float
    path_cost: float


def joint(
    goal_scores: dict[str, float],
    landmark_scores: dict[str, float] | None,
    path_cost: Callable[[str, str | None], float],
    *,
    temperature: float = 25.0,
    goals: int = 4,
    landmarks: int = 3,
) -> JointGrounding:
    """P(ψ_g, ψ_a) ∝ p(ψ_g) p(ψ_a) exp(−cost(ψ_g, ψ_a) / T) over the top candidates; the best pair,
    with the goal's own score as the confidence."""
    top_g = sorted(goal_scores.items(), key=lambda kv: -kv[1])[:goals]
    top_a: list[tuple[str | None, float]] = (
        [(k, v) for k, v in sorted(landmark_scores.items(), key=lambda kv: -kv[1])[:landmarks]]
        if landmark_scores
        else [(None, 1.0)]
    )
    best_pair = JointGrounding(None, None, 0.0, math.inf)
    best_value = -math.inf
    for g, sg in top_g:
        for a, sa in top_a:
            cost = path_cost(g, a)
            if not math.isfinite(cost):
                continue
            value = math.log(max(sg, 1e-9)) + math.log(max(sa, 1e-9)) - cost / temperature
            if value > best_value:
                best_value = value
                best_pair = JointGrounding(g, a, sg, cost)
    return best_pair


__all__ = [
    "SALIENCE",
    "JointGrounding",
    "Viewpoint",
    "best",
    "ground",
    "joint",
    "predict_location",
    "relation_probability",
    "salient",
]
