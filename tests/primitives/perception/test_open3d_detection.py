"""The Open3D peer (RANSAC plane + DBSCAN) agrees with the integral-image pipeline on the lab scene
and reports an empty pallet and a missing one the same way (tests/benchmarks/test_detection.py
times and scores both)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from primitives.perception.open3d_detection import detect_parts_open3d
from primitives.perception.part_detection import PalletRegion, PartDetection
from skiros.world.pose import Pose
from tests.primitives.perception.test_part_detection import (
    CENTROID_XY_BOUND,
    Rendered,
    assert_pallet,
    lab,
    match,
    render,
    without_parts,
)


def peer(scene: Rendered, region: PalletRegion | None = None) -> PartDetection:
    return detect_parts_open3d(
        scene.frame.depth, scene.camera.intrinsics, scene.frame.camera_pose, region or scene.region
    )


@pytest.fixture(scope="module")
def lab_scene() -> Rendered:
    return render(lab())[0]


def test_the_peer_agrees_on_the_lab_scene(lab_scene: Rendered) -> None:
    ours, theirs = lab_scene.detect(), peer(lab_scene)
    assert theirs.status == ours.status == "parts", theirs.message
    assert len(theirs.candidates) == len(ours.candidates) == 4
    assert max(match(theirs, lab_scene).values()) < CENTROID_XY_BOUND
    assert_pallet(theirs, lab_scene)
    for a, b in zip(ours.candidates, theirs.candidates, strict=True):  # same order, nearly the same points
        assert np.hypot(*(a.centroid[:2] - b.centroid[:2])) < 0.01
        assert abs(a.distance_to_centre - b.distance_to_centre) < 0.01
    assert ours.pallet_pose is not None and theirs.pallet_pose is not None
    assert math.dist(ours.pallet_pose.position, theirs.pallet_pose.position) < 0.01
    assert {"plane", "clusters", "total"} <= set(theirs.timings)


def test_the_peer_reports_empty_and_missing_pallets() -> None:
    empty = render(without_parts(lab()))[0]
    assert peer(empty).status == "empty"
    det = peer(empty, PalletRegion(Pose((2.5, 2.5, 0.15)), (1.2, 0.8)))
    assert det.status == "no_pallet" and "no points in the expected pallet region" in det.message
