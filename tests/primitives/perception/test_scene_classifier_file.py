"""A saved scene classifier: read back without pickle, its forest refit to the same answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from primitives.perception.scene_classifier import LABELS, SceneClassifier, train_scene_classifier


def striped_scene(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Grass below, asphalt in the middle, sky on top, with noise: an image and its label image."""
    rng = np.random.default_rng(seed)
    rgb = np.zeros((48, 64, 3), np.uint8)
    labels = np.zeros((48, 64), np.int64)
    for rows, label, colour in (
        (slice(0, 16), "sky", (150, 190, 240)),
        (slice(16, 32), "asphalt", (70, 70, 75)),
        (slice(32, 48), "grass", (60, 140, 50)),
    ):
        rgb[rows] = colour
        labels[rows] = LABELS.index(label)
    noisy = rgb.astype(int) + rng.integers(-12, 13, rgb.shape)
    return np.clip(noisy, 0, 255).astype(np.uint8), labels


def test_a_saved_classifier_loads_without_pickle_and_answers_the_same(tmp_path: Path) -> None:
    model = train_scene_classifier([striped_scene(s) for s in range(4)], trees=8, seed=3)
    path = model.save(tmp_path / "scene_classifier.npz")
    with np.load(path, allow_pickle=False) as data:  # nothing in it needs pickle
        assert set(data.files) == {"x", "y", "w", "confusion", "settings"}
    loaded = SceneClassifier.load(path)
    probe, truth = striped_scene(99)
    assert np.array_equal(loaded.classify(probe).label_image, model.classify(probe).label_image)
    assert (loaded.classify(probe).label_image == truth).mean() > 0.9
    assert np.allclose(loaded.confusion, model.confusion) and loaded.accuracy == model.accuracy


def test_a_file_that_is_no_classifier_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="does not hold a scene classifier"):
        SceneClassifier.load(bad)
    with pytest.raises(FileNotFoundError, match="train one"):
        SceneClassifier.load(tmp_path / "missing.npz")
