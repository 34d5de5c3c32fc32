"""Semantic association of truss detections to a plant model (seed 000, §IV-F).

The model is what the world model says about one plant: its trusses and the intervals that
their heights (plant frame) and their height differences lie in (geometric connections with a
tolerance). Detections are heights in the same frame. A hypothesis maps some detections to
distinct model trusses:

* with two or more detections, a mapping is feasible when every pair's height difference lies in
  the interval of the two trusses' relative connection (chained through the model's connections
  when the two are not directly connected) — the association uses the relations between objects;
* and, with any number of detections, when each height lies in its truss's absolute interval (the
  chain of connections from the plant frame): seed 000 uses the absolute heights only for a single
  detection, but they hold for every truss, and a mapping that contradicts them is not feasible;
* a detection can only be a truss it lies within reach of: a truss hangs off its own stem, so its
  horizontal distance from the stem's axis lies in an interval too (:class:`Reach`) — a truss of
  the neighbour plant hangs off another stem, and a feasible mapping never takes it;
* with more detections than a feasible mapping can explain, detections are dropped as outliers
  (one, then two, …) until some feasible mapping is found.

:func:`enumerate_hypotheses` returns **every** feasible mapping of the smallest number of dropped
detections (no pruning by probability, as in the paper): a depth-first search over detections
with pairwise checks — written by hand, no library enumerates constrained injective maps.
:func:`gnn_hypothesis` is the global-nearest-neighbour baseline: one assignment minimizing the
absolute height error (``scipy.optimize.linear_sum_assignment``), gated by the absolute intervals.
The module knows nothing of tomatoes or plants beyond this model: a 4-truss plant is only a
bigger model.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
from scipy.optimize import linear_sum_assignment

#: detection index → model truss id
Hypothesis = dict[int, str]


@dataclass(frozen=True)
class Interval:
    """A value known to lie in ``mean ± tol``."""

    mean: float
    tol: float

    def __post_init__(self) -> None:
        if not np.isfinite(self.mean) or not np.isfinite(self.tol) or self.tol < 0:
            raise ValueError(f"Interval needs a finite mean and a finite tolerance ≥ 0, got {self.mean} ± {self.tol}")

    @property
    def low(self) -> float:
        return self.mean - self.tol

    @property
    def high(self) -> float:
        return self.mean + self.tol

    def contains(self, value: float, margin: float = 0.0) -> bool:
        return abs(value - self.mean) <= self.tol + margin

    def __add__(self, other: Interval) -> Interval:
        return Interval(self.mean + other.mean, self.tol + other.tol)

    def __neg__(self) -> Interval:
        return Interval(-self.mean, self.tol)


@dataclass(frozen=True)
class Reach:
    """How far from a vertical axis (at ``axis``, plant frame) something hangs: a truss from its stem."""

    axis: tuple[float, float]
    distance: Interval

    def contains(self, xy: Sequence[float], margin: float = 0.0) -> bool:
        return self.distance.contains(float(np.hypot(xy[0] - self.axis[0], xy[1] - self.axis[1])), margin)


@dataclass(frozen=True)
class PlantModel:
    """Model trusses with their absolute height intervals and the relative connections between them.

    ``relative[(a, b)]`` is the interval of ``z(b) − z(a)`` for directly connected ``a``, ``b``;
    ``reach[t]``, where the model has one, is how far truss ``t`` hangs from its stem;
    ``max_tomatoes``, where it has one, the most tomatoes a truss carries.
    """

    trusses: tuple[str, ...]
    absolute: Mapping[str, Interval]
    relative: Mapping[tuple[str, str], Interval] = field(default_factory=dict)
    reach: Mapping[str, Reach] = field(default_factory=dict)
    max_tomatoes: int | None = None

    def __post_init__(self) -> None:
        missing = [t for t in self.trusses if t not in self.absolute]
        if missing:
            raise ValueError(f"PlantModel: no absolute interval for {', '.join(missing)}")
        if len(set(self.trusses)) != len(self.trusses):
            raise ValueError(f"PlantModel: duplicate trusses in {self.trusses}")

    def relation(self, a: str, b: str) -> Interval | None:
        """The interval of ``z(b) − z(a)``, chained along connections (breadth first), or None."""
        if a == b:
            return Interval(0.0, 0.0)
        edges: dict[str, list[tuple[str, Interval]]] = {}
        for (x, y), iv in self.relative.items():
            edges.setdefault(x, []).append((y, iv))
            edges.setdefault(y, []).append((x, -iv))
        seen = {a: Interval(0.0, 0.0)}
        queue = deque([a])
        while queue:
            x = queue.popleft()
            for y, iv in edges.get(x, ()):
                if y not in seen:
                    seen[y] = seen[x] + iv
                    if y == b:
                        return seen[y]
                    queue.append(y)
        return None


#: horizontal positions (plant frame) of the detections, or None: no lateral gating
Positions = Sequence[Sequence[float]] | None


def _pair_ok(model: PlantModel, za: float, ta: str, zb: float, tb: str, margin: float) -> bool:
    rel = model.relation(ta, tb)
    if rel is None:  # not connected: fall back to each one's absolute interval
        return model.absolute[ta].contains(za, margin) and model.absolute[tb].contains(zb, margin)
    return rel.contains(zb - za, margin)


def reachable(model: PlantModel, xy: Positions, i: int, truss: str, margin: float = 0.01) -> bool:
    """Whether detection ``i`` lies within reach of ``truss``'s stem (True without positions or reach)."""
    reach = model.reach.get(truss)
    return xy is None or reach is None or reach.contains(xy[i], margin)


def can_be(model: PlantModel, heights: Sequence[float], xy: Positions, i: int, truss: str, margin: float) -> bool:
    """Whether detection ``i`` alone can be ``truss``: in its absolute height interval and within reach."""
    return model.absolute[truss].contains(heights[i], margin) and reachable(model, xy, i, truss, margin)


def within_reach(model: PlantModel, xy: Positions, n: int, margin: float = 0.01) -> list[bool]:
    """Per detection, whether some model truss could hang there (the others are another plant's)."""
    return [any(reachable(model, xy, i, t, margin) for t in model.trusses) for i in range(n)]


def feasible(
    heights: Sequence[float],
    hypothesis: Mapping[int, str],
    model: PlantModel,
    margin: float = 0.01,
    xy: Positions = None,
) -> bool:
    """Whether a mapping is consistent with the model (each detection in its truss's absolute interval
    and within reach, every pair in the interval of their relative connection)."""
    items = sorted(hypothesis.items())
    if len({t for _, t in items}) != len(items):
        return False
    if not all(can_be(model, heights, xy, i, t, margin) for i, t in items):
        return False
    return all(_pair_ok(model, heights[i], ti, heights[j], tj, margin) for (i, ti), (j, tj) in combinations(items, 2))


def _assignments(
    heights: Sequence[float], kept: Sequence[int], model: PlantModel, margin: float, xy: Positions
) -> list[Hypothesis]:
    """Every feasible injective mapping of the ``kept`` detections (depth first, pairwise pruning)."""
    out: list[Hypothesis] = []

    def extend(k: int, current: Hypothesis) -> None:
        if k == len(kept):
            out.append(dict(current))
            return
        i = kept[k]
        used = set(current.values())
        for t in model.trusses:
            if t in used or not can_be(model, heights, xy, i, t, margin):
                continue
            if all(_pair_ok(model, heights[j], tj, heights[i], t, margin) for j, tj in current.items()):
                current[i] = t
                extend(k + 1, current)
                del current[i]

    extend(0, {})
    return out


def enumerate_hypotheses(
    heights: Sequence[float], model: PlantModel, margin: float = 0.01, xy: Positions = None
) -> list[Hypothesis]:
    """Every feasible hypothesis over ``heights`` (plant frame), dropping the fewest outliers.

    ``xy``: the detections' horizontal positions (plant frame), to gate them by the trusses'
    reach; a detection within reach of no truss is never part of a hypothesis. No detections → one
    empty hypothesis (everything is missing). If no subset of the detections fits at all, one empty
    hypothesis too: every detection is an outlier.
    """
    candidates = [
        i for i in range(len(heights)) if any(can_be(model, heights, xy, i, t, margin) for t in model.trusses)
    ]
    n = len(candidates)
    if n == 0:
        return [{}]
    for kept_n in range(min(n, len(model.trusses)), 0, -1):
        found: list[Hypothesis] = []
        for kept in combinations(candidates, kept_n):
            found.extend(_assignments(heights, kept, model, margin, xy))
        if found:
            return found
    return [{}]


def gnn_hypothesis(
    heights: Sequence[float], model: PlantModel, margin: float = 0.01, xy: Positions = None
) -> Hypothesis:
    """The global-nearest-neighbour assignment: minimal total |height − predicted height|, pairs
    outside the truss's absolute interval or reach forbidden (``linear_sum_assignment``)."""
    if not heights or not model.trusses:
        return {}
    big = 1e6
    cost = np.array(
        [
            [
                abs(z - model.absolute[t].mean) if can_be(model, heights, xy, i, t, margin) else big
                for t in model.trusses
            ]
            for i, z in enumerate(heights)
        ]
    )
    rows, cols = linear_sum_assignment(cost)
    return {int(r): model.trusses[c] for r, c in zip(rows, cols, strict=True) if cost[r, c] < big}


def predict_height(heights: Sequence[float], hypothesis: Mapping[int, str], model: PlantModel, truss: str) -> Interval:
    """Where ``truss`` is under ``hypothesis``: from each associated detection through the relative
    connection (the tightest one wins), else the truss's absolute interval."""
    best: Interval | None = None
    for i, t in hypothesis.items():
        rel = model.relation(t, truss)
        if rel is None:
            continue
        guess = Interval(heights[i] + rel.mean, rel.tol)
        if best is None or guess.tol < best.tol:
            best = guess
    return best if best is not None else model.absolute[truss]
