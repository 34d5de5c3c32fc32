"""Spatial relations as log-linear models over geometric features (seed 001 §7.2).

For a candidate point ``p`` (an object's centre, a grid cell) and a landmark seen from the robot's
position, :func:`features` are the distances past each face of the landmark in the viewpoint frame
(along the robot→landmark axis and across it) and their positive parts, the gap between ``p`` and
the landmark's footprint and its square root, the cosine and sine of the angle between the
robot→landmark axis and the landmark→``p`` axis, and how far ``p`` is off each face's extent per
metre past that face, and hinges of the distance past each face (0 up to 5, 10, 15 or 20 m, then
growing: a piecewise-linear basis, so that a relation's reach is one weight). ``p(relation | φ) = σ(wᵀφ + b)`` with ``w`` learned
by L1-regularized maximum likelihood (scikit-learn's ``LogisticRegression(l1_ratio=1)``: sparse
weights, as the paper's) from labelled examples (:func:`train_relations`, labels from
:mod:`skills.navigation.semantics` on random layouts). At run time only the weights are used.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from skills.navigation.semantics import EGOCENTRIC, Footprint, Frame, landmark_frame

#: distances (m) past a face where a hinge feature starts: a piecewise-linear basis of how far out a point is
HINGES = (5.0, 10.0, 15.0, 20.0)
LEARNED = ("left_of", "right_of", "behind", "in_front_of", "near", "around")
FEATURES = (
    "past_back",
    "past_front",
    "past_left",
    "past_right",
    "past_back+",
    "past_front+",
    "past_left+",
    "past_right+",
    "gap",
    "sqrt_gap",
    "cos",
    "sin",
    "across_back",
    "across_front",
    "across_left",
    "across_right",
    *(f"past_{face}>{d:g}" for face in ("back", "front", "left", "right") for d in HINGES),
)


def features(points: np.ndarray, landmark: Footprint, frame: Frame) -> np.ndarray:
    """(N, len(FEATURES)) features of points (N, 2) about a landmark in its viewpoint frame."""
    along, side = frame.coords(points)
    pb, pf = along - frame.a_max, frame.a_min - along
    pl, pr = side - frame.s_max, frame.s_min - side
    gap = landmark.distance(points)
    d = np.atleast_2d(points) - frame.centre
    norm = np.maximum(np.linalg.norm(d, axis=1), 1e-6)
    cos = (d @ frame.u) / norm
    sin = (d @ frame.v) / norm
    relu = np.maximum
    # how far off the middle of a face, per metre past it: a cone's edge is a threshold of these
    off_side = np.maximum(np.maximum(frame.s_min - side, side - frame.s_max), 0.0)
    off_along = np.maximum(np.maximum(frame.a_min - along, along - frame.a_max), 0.0)
    return np.stack(
        [
            pb,
            pf,
            pl,
            pr,
            relu(pb, 0),
            relu(pf, 0),
            relu(pl, 0),
            relu(pr, 0),
            gap,
            np.sqrt(gap),
            cos,
            sin,
            off_side / (1.0 + relu(pb, 0)),
            off_side / (1.0 + relu(pf, 0)),
            off_along / (1.0 + relu(pl, 0)),
            off_along / (1.0 + relu(pr, 0)),
            *(relu(past - d, 0) for past in (pb, pf, pl, pr) for d in HINGES),
        ],
        axis=1,
    )


@dataclass
class RelationModel:
    """One relation's standardization and weights."""

    mean: np.ndarray
    scale: np.ndarray
    weights: np.ndarray
    bias: float

    def probability(self, phi: np.ndarray) -> np.ndarray:
        z = ((phi - self.mean) / self.scale) @ self.weights + self.bias
        return 1.0 / (1.0 + np.exp(-np.clip(z, -40, 40)))


@dataclass
class RelationModels:
    """The learned relations, by name."""

    models: dict[str, RelationModel]
    accuracy: dict[str, float] = field(default_factory=dict)

    def probability(
        self,
        relation: str,
        points: np.ndarray,
        landmark: Footprint,
        viewpoint: tuple[float, float],
        heading: float | None = None,
    ) -> np.ndarray:
        """p(relation holds) for each point (N, 2)."""
        if relation not in self.models:
            raise KeyError(f"no learned model for the relation {relation!r} (models: {', '.join(self.models)})")
        frame = landmark_frame(landmark, viewpoint, heading)
        if frame.egocentric:  # the models learned the relations seen from outside; the robot's front is ahead
            relation = EGOCENTRIC.get(relation, relation)
        return self.models[relation].probability(features(np.atleast_2d(points), landmark, frame))

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        data = {
            "features": list(FEATURES),
            "accuracy": self.accuracy,
            "models": {
                k: {"mean": m.mean.tolist(), "scale": m.scale.tolist(), "weights": m.weights.tolist(), "bias": m.bias}
                for k, m in self.models.items()
            },
        }
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(data, indent=1))
        tmp.replace(path)
        return path

    @staticmethod
    def load(path: str | Path) -> RelationModels:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no relation models at {path} (train them: skiros train-nav)")
        try:
            data = json.loads(path.read_text())
            if data["features"] != list(FEATURES):
                raise ValueError(f"{path}: trained with other features; train again (skiros train-nav)")
            models = {
                k: RelationModel(np.array(m["mean"]), np.array(m["scale"]), np.array(m["weights"]), float(m["bias"]))
                for k, m in data["models"].items()
            }
        except (KeyError, TypeError, json.JSONDecodeError) as exc:
            raise ValueError(f"{path}: not a relation-model file ({exc})") from None
        return RelationModels(models, dict(data.get("accuracy", {})))


def random_layout(rng: np.random.Generator) -> tuple[Footprint, tuple[float, float], float | None]:
    """A landmark (a building-sized box or a small object, turned at random) seen from a viewpoint."""
    dist = rng.uniform(4.0, 35.0)
    ang = rng.uniform(-math.pi, math.pi)
    cx, cy = dist * math.cos(ang), dist * math.sin(ang)
    if rng.random() < 0.5:
        w, d = rng.uniform(5.0, 13.0, 2)
    else:
        w, d = rng.uniform(0.3, 4.5), rng.uniform(0.3, 2.0)
    yaw = rng.uniform(-math.pi, math.pi)
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[w / 2, d / 2], [-w / 2, d / 2], [-w / 2, -d / 2], [w / 2, -d / 2]])
    outline = local @ np.array([[c, s], [-s, c]]) + (cx, cy)
    if rng.random() < 0.1:  # the robot as the landmark: its heading is the axis
        return Footprint.square(0.0, 0.0, 0.8), (0.0, 0.0), float(rng.uniform(-math.pi, math.pi))
    return Footprint(outline), (0.0, 0.0), None


def labelled_examples(relation: str, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``count`` (features, label) examples of a relation on random layouts, labelled by the
    reference semantics (half of the points drawn near the landmark's faces, where it is hard)."""
    from skills.navigation.semantics import holds

    rng = np.random.default_rng(seed)
    xs, ys = [], []
    for _ in range(count):
        landmark, viewpoint, heading = random_layout(rng)
        frame = replace(landmark_frame(landmark, viewpoint, heading), egocentric=False)  # learned as seen from outside
        p = frame.centre + rng.normal(0.0, 9.0, 2)
        xs.append(features(p[None], landmark, frame)[0])
        ys.append(bool(holds(relation, p[None], landmark, frame)[0]))
    return np.array(xs), np.array(ys, dtype=int)


def train_relations(count: int = 3000, seed: int = 0, c: float = 10.0) -> RelationModels:
    """Fit every relation of :data:`LEARNED` by L1-regularized logistic regression; the accuracy is
    measured on a fifth of the examples held out."""
    from sklearn.linear_model import LogisticRegression

    models, accuracy = {}, {}
    for k, relation in enumerate(LEARNED):
        x, y = labelled_examples(relation, count, seed * 100 + k)
        n_test = count // 5
        mean, scale = x[n_test:].mean(axis=0), x[n_test:].std(axis=0) + 1e-9
        clf = LogisticRegression(l1_ratio=1.0, solver="liblinear", C=c, max_iter=500)
        clf.fit((x[n_test:] - mean) / scale, y[n_test:])
        model = RelationModel(mean, scale, clf.coef_[0].copy(), float(clf.intercept_[0]))
        accuracy[relation] = float(((model.probability(x[:n_test]) > 0.5) == y[:n_test]).mean())
        models[relation] = model
    return RelationModels(models, accuracy)


__all__ = ["FEATURES", "LEARNED", "RelationModel", "RelationModels", "features", "labelled_examples", "train_relations"]
