"""``skiros train-nav``: the learned models of the navigation skills, from training towns only.

* The **scene classifier** (:mod:`primitives.perception.scene_classifier`) is trained on camera
  images rendered in *training* towns (``devices.sim.town``, split ``train``) from robot poses on
  the streets, each labelled by the simulator's segmentation (body → class; nothing → sky). The
  segmentation labels the training data only: at run time the robot sees RGB.
* The **spatial relations** (:mod:`skills.navigation.relations`) are L1-regularized logistic
  regressions on examples labelled by the reference semantics (:mod:`skills.navigation.semantics`).

Both are written under ``out/navigation/`` (never committed); the benchmark and the task load them
from there and train on first use when they are missing.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from devices.sim.town import Town
from devices.sim.town_sim import build_town_sim
from primitives.perception.scene_classifier import LABELS, SKY, SceneClassifier, train_scene_classifier
from skills.navigation.relations import RelationModels, train_relations
from skiros.world.world_model import WorldModel

MODEL_DIR = Path("out/navigation")
SCENE = Path(__file__).resolve().parents[1] / "ontology" / "scenes" / "town_husky.ttl"


def classifier_path(folder: Path = MODEL_DIR) -> Path:
    return Path(folder) / "scene_classifier.npz"


def relations_path(folder: Path = MODEL_DIR) -> Path:
    return Path(folder) / "relations.json"


def street_poses(town: Town, count: int, rng: np.random.Generator) -> list[tuple[float, float, float]]:
    """Robot poses (x, y, yaw) at least 1.5 m from any obstacle, headings random."""
    out: list[tuple[float, float, float]] = []
    h = town.half_size
    while len(out) < count:
        x, y = rng.uniform(-h, h, 2)
        if town.obstacle_distance(np.array([[x, y]]))[0] > 1.5:
            out.append((float(x), float(y), float(rng.uniform(-math.pi, math.pi))))
    return out


def render_training_images(
    towns: int = 6, per_town: int = 10, seed: int = 0, progress: Callable[[str], None] | None = None
) -> list[tuple[np.ndarray, np.ndarray]]:
    """(RGB, label image) pairs from training towns 0..towns-1."""
    rng = np.random.default_rng(seed)
    images = []
    for index in range(towns):
        wm = WorldModel.from_scene(str(SCENE))
        sim = build_town_sim(wm, split="train", town=index, seed=seed)
        try:
            cam = sim.devices.get("camera")
            lut = {body: LABELS.index(label) for body, label in sim.world.labels.items()}
            for x, y, yaw in street_poses(sim.town, per_town, rng):
                sim.base.state.x, sim.base.state.y, sim.base.state.yaw = x, y, yaw
                frame = cam.capture()  # type: ignore[attr-defined]
                seg = frame.segmentation
                labels = np.full(seg.shape, SKY, dtype=int)
                for body, k in lut.items():
                    labels[seg == body] = k
                images.append((frame.rgb, labels))
        finally:
            sim.close()
        if progress is not None:
            progress(f"training town {index}: {per_town} images")
    return images


def train_models(
    folder: Path = MODEL_DIR,
    *,
    towns: int = 6,
    per_town: int = 10,
    relation_examples: int = 3000,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> tuple[SceneClassifier, RelationModels]:
    """Train both models and save them in ``folder``."""
    t0 = time.perf_counter()
    images = render_training_images(towns, per_town, seed, progress)
    classifier = train_scene_classifier(images, seed=seed)
    classifier.save(classifier_path(folder))
    if progress is not None:
        progress(
            f"scene classifier: pixel accuracy {classifier.accuracy:.2f} on held-out images ({time.perf_counter() - t0:.0f} s)"
        )
    relations = train_relations(relation_examples, seed=seed)
    relations.save(relations_path(folder))
    if progress is not None:
        progress("spatial relations: " + ", ".join(f"{k} {v:.2f}" for k, v in relations.accuracy.items()))
    return classifier, relations


def load_or_train(
    folder: Path = MODEL_DIR, progress: Callable[[str], None] | None = None
) -> tuple[SceneClassifier, RelationModels]:
    """The saved models, trained first when one is missing."""
    try:
        return SceneClassifier.load(classifier_path(folder)), RelationModels.load(relations_path(folder))
    except (FileNotFoundError, ValueError):
        return train_models(folder, progress=progress)


__all__ = ["MODEL_DIR", "load_or_train", "render_training_images", "train_models"]
