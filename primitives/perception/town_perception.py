"""Semantic perception from a LADAR and a camera (seed 001 §5), as the ``town_perception`` primitive.

One :meth:`TownPerception.perceive` call sweeps the 3D LADAR and the 2D laser, captures the camera,
classifies its superpixels (:mod:`~primitives.perception.scene_classifier`), projects the labels onto
the LADAR returns above the ground, clusters the returns (:mod:`~primitives.perception.label_fusion`)
and sorts the clusters: one whose fused label is *wall*, or that is too long to be an object, is
structure, and its points go to the wall finder (:mod:`~primitives.perception.walls`); the others
with enough labelled points within ``object_range`` (seed 001: 25 m, for precision) are object
observations with their label counts and naive-Bayes posterior. It returns data; the skill writes
the world model. The camera's depth and segmentation images are never read here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from primitives.control import DevicePrimitive
from primitives.perception.label_fusion import PointCluster, cluster_points, naive_bayes, project_labels
from primitives.perception.scene_classifier import LABELS, SceneClassifier
from primitives.perception.walls import Wall, fit_walls
from skiros.device.interfaces import CameraIntrinsics, RangeScan, RangeScanner, RGBDCamera
from skiros.device.manager import DeviceManager
from skiros.primitive.errors import PrimitiveError

#: the classes a cluster can be (the object classes of the labels; ground and sky are not objects)
OBJECT_CLASSES = ("wall", "traffic_barrel", "car", "gas_pump", "fire_hydrant")
DEFAULT_MODEL = Path("out/navigation/scene_classifier.npz")


@dataclass(frozen=True)
class PerceptionParams:
    ground_height: float = 0.3
    cluster_radius: float = 0.7
    min_points: int = 3
    min_labelled: int = 3
    object_range: float = 25.0
    structure_extent: float = 6.5
    evidence_weight: float = 0.3


@dataclass(frozen=True)
class ObjectObservation:
    """A cluster that may be an object: centre (m, world), horizontal extent, top height, labelled
    points per label (:data:`~primitives.perception.scene_classifier.LABELS`) and the naive-Bayes posterior over :data:`OBJECT_CLASSES`."""

    centre: tuple[float, float]
    extent: float
    height: float
    points: int
    label_counts: tuple[float, ...]
    posterior: tuple[float, ...]


@dataclass
class Observation:
    """What one perception step found, and the scans it came from."""

    stamp: float
    ladar: RangeScan
    laser: RangeScan | None
    objects: list[ObjectObservation]
    walls: list[Wall]
    camera_pose: object
    intrinsics: CameraIntrinsics
    seconds: dict[str, float] = field(default_factory=dict)


class TownPerception(DevicePrimitive):
    """The ``town_perception`` primitive: LADAR + laser + camera → objects and walls."""

    name = "town_perception"
    kind = "range_scanner"
    interface = RangeScanner

    def __init__(self, devices: DeviceManager) -> None:
        super().__init__(devices)
        self.model_path: Path = DEFAULT_MODEL
        self.params = PerceptionParams()
        self._classifier: SceneClassifier | None = None
        self._frames = 0

    @property
    def classifier(self) -> SceneClassifier:
        if self._classifier is None:
            try:
                self._classifier = SceneClassifier.load(self.model_path)
            except (FileNotFoundError, ValueError) as exc:
                raise PrimitiveError(f"town_perception: {exc}") from None
        return self._classifier

    def use_classifier(self, classifier: SceneClassifier) -> None:
        self._classifier = classifier

    def _scanners(self, ladar: str | None, laser: str | None) -> tuple[RangeScanner, RangeScanner | None]:
        found = [d for d in self.devices.of_kind("range_scanner") if isinstance(d, RangeScanner)]
        if not found:
            raise PrimitiveError("town_perception: the robot has no range scanner")
        by_range = sorted(found, key=lambda d: -d.max_range)
        main = next((d for d in found if d.name == ladar), by_range[0])
        low = next((d for d in found if d.name == laser), None)
        if low is None and len(by_range) > 1:
            low = next(d for d in by_range if d is not main)
        return main, low

    def _camera(self, name: str | None) -> RGBDCamera:
        cams = [d for d in self.devices.of_kind("camera") if isinstance(d, RGBDCamera)]
        if not cams:
            raise PrimitiveError("town_perception: the robot has no camera")
        return next((c for c in cams if c.name == name), cams[0])

    def perceive(self, ladar: str | None = None, laser: str | None = None, camera: str | None = None) -> Observation:
        t0 = time.perf_counter()
        main, low = self._scanners(ladar, laser)
        scan = main.scan()
        low_scan = low.scan() if low is not None else None
        cam = self._camera(camera)
        frame = cam.capture()
        t1 = time.perf_counter()
        classification = self.classifier.classify(frame.rgb)
        t2 = time.perf_counter()
        p = self.params
        pts = scan.points()
        pts = pts[pts[:, 2] > p.ground_height]
        labels = project_labels(pts, classification.label_image, cam.intrinsics, frame.camera_pose)
        clusters = cluster_points(pts, labels, len(LABELS), radius=p.cluster_radius, min_points=p.min_points)
        likelihood = self.classifier.confusion[[LABELS.index(c) for c in OBJECT_CLASSES]]
        origin = np.asarray(scan.sensor_pose.position[:2])
        objects: list[ObjectObservation] = []
        structure: list[np.ndarray] = []
        for c in clusters:
            post = naive_bayes(c.label_counts, likelihood, evidence_weight=p.evidence_weight)
            labelled = float(c.label_counts[: len(LABELS)].sum())
            if c.extent > p.structure_extent or (labelled >= p.min_labelled and post.argmax() == 0):
                structure.append(c.points[:, :2])
            elif labelled >= p.min_labelled and float(np.linalg.norm(np.asarray(c.centre) - origin)) <= p.object_range:
                objects.append(_observation(c, post))
        t3 = time.perf_counter()
        self._frames += 1
        walls = [w for k, xy in enumerate(structure) for w in fit_walls(xy, max_walls=4, seed=self._frames * 100 + k)]
        t4 = time.perf_counter()
        seconds = {"sense": t1 - t0, "classify": t2 - t1, "clusters": t3 - t2, "walls": t4 - t3, "total": t4 - t0}
        return Observation(frame.stamp, scan, low_scan, objects, walls, frame.camera_pose, cam.intrinsics, seconds)


def _observation(c: PointCluster, posterior: np.ndarray) -> ObjectObservation:
    return ObjectObservation(
        c.centre,
        c.extent,
        c.height,
        len(c.points),
        tuple(float(v) for v in c.label_counts),
        tuple(map(float, posterior)),
    )


PERCEPTION_PRIMITIVES = (TownPerception,)

__all__ = ["DEFAULT_MODEL", "OBJECT_CLASSES", "ObjectObservation", "Observation", "PerceptionParams", "TownPerception"]
