"""A scene classifier over superpixels (seed 001 §5.1): Felzenszwalb segments, colour and texture
features, a random forest.

Seed 001 labels superpixels with SIFT, LBP and texton features in a coarse-to-fine hierarchy with a
decision forest at each level (Munoz 2013). Here, one level: superpixels by Felzenszwalb &
Huttenlocher's graph segmentation (``skimage.segmentation.felzenszwalb``, as the paper's finest
regions), per superpixel the mean and spread of RGB and HSV, a uniform-LBP histogram
(``skimage.feature.local_binary_pattern``), its centroid row and extent in the image, and a
scikit-learn ``RandomForestClassifier`` over them. Pixels get their superpixel's most probable
label. The labels are :data:`LABELS` (the town's classes and ``sky``).

Training (:func:`train_scene_classifier`) takes RGB images with a label image each (from a
simulator's segmentation of *training* scenes — the classifier itself never sees a segmentation
at run time); a part of the images is held out to measure the confusion matrix ``p(label |
class)`` (pixel-weighted, Laplace-smoothed) that the naive-Bayes label fusion uses (§5.2).

A saved classifier (:meth:`SceneClassifier.save`) is an ``.npz`` of its training set (superpixel
features, labels, weights), its confusion matrix and settings, read back without pickle (a
scikit-learn model serializes only with pickle, which runs code when it loads); loading refits the
forest from that training set with the same seed, the same forest (a few thousand superpixels:
well under a second).
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.ndimage import find_objects
from skimage.color import rgb2gray, rgb2hsv
from skimage.feature import local_binary_pattern
from skimage.segmentation import felzenszwalb

#: the classifier's labels: seed 001's eight and the sky (no surface)
LABELS = ("wall", "grass", "asphalt", "concrete", "traffic_barrel", "car", "gas_pump", "fire_hydrant", "sky")
SKY = LABELS.index("sky")
LBP_POINTS = 8
LBP_BINS = LBP_POINTS + 2


@dataclass(frozen=True)
class SegmentationParams:
    """Felzenszwalb's parameters (scale, Gaussian sigma, smallest region in pixels)."""

    scale: float = 60.0
    sigma: float = 0.5
    min_size: int = 8


def superpixels(rgb: np.ndarray, params: SegmentationParams = SegmentationParams()) -> np.ndarray:
    """Superpixel ids (H, W), 0..n-1."""
    return felzenszwalb(rgb, scale=params.scale, sigma=params.sigma, min_size=params.min_size)


def superpixel_features(rgb: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """(n, F) features of each superpixel: mean and std of RGB and HSV, the LBP histogram, the
    centroid row and column, height and width (fractions of the image), area fraction."""
    h, w = segments.shape
    n = int(segments.max()) + 1
    flat = segments.ravel()
    count = np.bincount(flat, minlength=n).astype(float)
    safe = np.maximum(count, 1.0)
    rgbf = rgb.reshape(-1, 3).astype(float) / 255.0
    hsv = rgb2hsv(rgb).reshape(-1, 3)
    chans = np.concatenate([rgbf, hsv], axis=1)
    means = np.stack([np.bincount(flat, chans[:, k], n) for k in range(6)], axis=1) / safe[:, None]
    sq = np.stack([np.bincount(flat, chans[:, k] ** 2, n) for k in range(6)], axis=1) / safe[:, None]
    stds = np.sqrt(np.maximum(sq - means**2, 0.0))
    lbp = local_binary_pattern((rgb2gray(rgb) * 255).astype(np.uint8), LBP_POINTS, 1, "uniform").astype(int).ravel()
    hist = np.bincount(flat * LBP_BINS + lbp, minlength=n * LBP_BINS).reshape(n, LBP_BINS) / safe[:, None]
    rows, cols = np.divmod(np.arange(h * w), w)
    r_mean = np.bincount(flat, rows, n) / safe / h
    c_mean = np.bincount(flat, cols, n) / safe / w
    boxes = find_objects(segments + 1, max_label=n)
    r_min = np.array([b[0].start if b else 0 for b in boxes], dtype=float)
    r_max = np.array([b[0].stop - 1 if b else 0 for b in boxes], dtype=float)
    c_min = np.array([b[1].start if b else 0 for b in boxes], dtype=float)
    c_max = np.array([b[1].stop - 1 if b else 0 for b in boxes], dtype=float)
    shape = np.stack([r_mean, c_mean, (r_max - r_min + 1) / h, (c_max - c_min + 1) / w, count / (h * w)], axis=1)
    return np.concatenate([means, stds, hist, shape], axis=1)


def majority_labels(segments: np.ndarray, label_image: np.ndarray, n_labels: int = len(LABELS)) -> np.ndarray:
    """The most frequent label of each superpixel in a label image (training targets)."""
    n = int(segments.max()) + 1
    votes = np.zeros((n, n_labels))
    np.add.at(votes, (segments.ravel(), label_image.ravel()), 1.0)
    return votes.argmax(axis=1)


@dataclass
class Classification:
    """One classified image: superpixels, their label probabilities and the label image."""

    segments: np.ndarray
    probabilities: np.ndarray  # (n, len(LABELS))
    label_image: np.ndarray  # (H, W) label indices
    seconds: float = 0.0


@dataclass
class SceneClassifier:
    """A trained classifier and its held-out confusion ``p(label | class)`` (rows: true class).

    ``training`` is what the forest was fit on (features, labels, weights): what a saved
    classifier keeps, and refits from (``trees``, ``seed``)."""

    forest: object
    confusion: np.ndarray
    labels: tuple[str, ...] = LABELS
    params: SegmentationParams = field(default_factory=SegmentationParams)
    accuracy: float = float("nan")
    info: dict[str, float] = field(default_factory=dict)
    training: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    trees: int = 60
    seed: int = 0

    def classify(self, rgb: np.ndarray) -> Classification:
        t0 = time.perf_counter()
        segments = superpixels(rgb, self.params)
        features = superpixel_features(rgb, segments)
        proba = np.zeros((len(features), len(self.labels)))
        proba[:, list(self.forest.classes_)] = self.forest.predict_proba(features)  # type: ignore[attr-defined]
        label_image = proba.argmax(axis=1)[segments]
        return Classification(segments, proba, label_image, time.perf_counter() - t0)

    def save(self, path: str | Path) -> Path:
        """Write the classifier as an ``.npz`` (see the module docstring); the path written."""
        if self.training is None:
            raise ValueError("this classifier keeps no training set to save (train it with train_scene_classifier)")
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        x, y, w = self.training
        settings = {
            "labels": list(self.labels),
            "params": [self.params.scale, self.params.sigma, self.params.min_size],
            "accuracy": self.accuracy,
            "info": self.info,
            "trees": self.trees,
            "seed": self.seed,
        }
        tmp = path.with_name(path.name + ".tmp")
        with tmp.open("wb") as f:
            np.savez_compressed(f, x=x, y=y, w=w, confusion=self.confusion, settings=np.array(json.dumps(settings)))
        tmp.replace(path)
        return path

    @staticmethod
    def load(path: str | Path) -> SceneClassifier:
        """A saved classifier, its forest refit from the training set it keeps."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no scene classifier at {path} (train one: skiros train-nav)")
        try:
            with np.load(path, allow_pickle=False) as data:
                x, y, w, confusion = data["x"], data["y"], data["w"], data["confusion"]
                settings = json.loads(str(data["settings"]))
            scale, sigma, min_size = settings["params"]
            params = SegmentationParams(float(scale), float(sigma), int(min_size))
            trees, seed = int(settings["trees"]), int(settings["seed"])
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{path} does not hold a scene classifier ({exc})") from None
        return SceneClassifier(
            _fit_forest(x, y, w, trees, seed),
            confusion,
            tuple(settings["labels"]),
            params,
            float(settings["accuracy"]),
            {k: float(v) for k, v in settings["info"].items()},
            (x, y, w),
            trees,
            seed,
        )


def _fit_forest(x: np.ndarray, y: np.ndarray, w: np.ndarray, trees: int, seed: int) -> object:
    from sklearn.ensemble import RandomForestClassifier

    forest = RandomForestClassifier(
        n_estimators=trees, min_samples_leaf=2, class_weight="balanced_subsample", random_state=seed, n_jobs=1
    )
    forest.fit(x, y, sample_weight=w)
    return forest


def train_scene_classifier(
    images: Sequence[tuple[np.ndarray, np.ndarray]],
    *,
    held_out: float = 0.25,
    trees: int = 60,
    seed: int = 0,
    params: SegmentationParams = SegmentationParams(),
) -> SceneClassifier:
    """Train on (RGB, label image) pairs; the last ``held_out`` share of the images measures the
    confusion matrix and the pixel accuracy."""
    if len(images) < 2:
        raise ValueError("training the scene classifier needs at least two images")
    n_test = max(1, round(len(images) * held_out))
    train, test = images[:-n_test], images[-n_test:]
    xs, ys, ws = [], [], []
    for rgb, labels in train:
        seg = superpixels(rgb, params)
        xs.append(superpixel_features(rgb, seg))
        ys.append(majority_labels(seg, labels))
        ws.append(np.bincount(seg.ravel()))
    x, y, w = np.concatenate(xs), np.concatenate(ys), np.sqrt(np.concatenate(ws))
    model = SceneClassifier(
        _fit_forest(x, y, w, trees, seed),
        np.eye(len(LABELS)),
        LABELS,
        params,
        training=(x, y, w),
        trees=trees,
        seed=seed,
    )
    counts = np.ones((len(LABELS), len(LABELS)))  # Laplace smoothing
    correct = total = 0
    for rgb, labels in test:
        predicted = model.classify(rgb).label_image
        np.add.at(counts, (labels.ravel(), predicted.ravel()), 1.0)
        correct += int((predicted == labels).sum())
        total += labels.size
    model.confusion = counts / counts.sum(axis=1, keepdims=True)
    model.accuracy = correct / max(total, 1)
    model.info = {"train_images": float(len(train)), "test_images": float(len(test)), "superpixels": float(len(y))}
    return model


__all__ = [
    "LABELS",
    "SKY",
    "Classification",
    "SceneClassifier",
    "SegmentationParams",
    "majority_labels",
    "superpixel_features",
    "superpixels",
    "train_scene_classifier",
]
