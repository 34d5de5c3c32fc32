"""The perception primitives skills call: initial part detection and part localization.

Skills may not import the primitive layer, so the perception functions reach them as two
primitives (``ctx.primitives.get(name)``) that take plain values (poses, sizes, names) and
return the functions' own result objects:

* ``part_detection`` — one frame of a workspace camera → :func:`~primitives.perception.
  part_detection.detect_parts` (seed 002 §IV-B); with ``peer=True`` also the Open3D baseline on
  the same frame;
* ``part_localization`` — one frame of the wrist camera → segmentation, dense surfel
  registration and verification against the part's trained model (§IV-C, §IV-D). Models are
  loaded (or trained once) per part from ``model_folder``.

Neither writes the world model: the skill does, from what they return.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from primitives.control import DevicePrimitive
from primitives.perception.box_occupancy import BoxOccupancyService
from primitives.perception.frame_feed import publish_frame
from primitives.perception.part_detection import DetectionParams, PalletRegion, PartDetection, detect_parts
from primitives.perception.part_models import DEFAULT_FOLDER, load_part_model
from primitives.perception.part_segmentation import PartNotFoundError
from primitives.perception.part_verification import DEFAULT_THRESHOLD, Verification, verify_part
from primitives.perception.planes import Plane
from primitives.perception.surfel_map import SurfelMap
from primitives.perception.surfel_registration import Localization, localize_part
from skiros.device.interfaces import RGBDCamera, RGBDFrame
from skiros.device.manager import DeviceManager
from skiros.primitive.manager import Primitive
from skiros.world.pose import Pose


def horizontal_plane(height: float) -> Plane:
    """The plane ``z = height`` with its normal up (a support surface the world model knows)."""
    return Plane(np.array([0.0, 0.0, 1.0]), -float(height), np.zeros(0, dtype=np.int64), 0.0)


@dataclass(frozen=True)
class DetectionRun:
    """A detection and the frame it ran on (``peer``: the Open3D baseline's result on it)."""

    frame: RGBDFrame
    detection: PartDetection
    seconds: float
    peer: PartDetection | None = None
    peer_seconds: float = 0.0


class PartDetectionService(DevicePrimitive):
    """Initial part detection on a workspace camera's frame."""

    name = "part_detection"
    kind = "camera"
    interface = RGBDCamera

    def __init__(self, devices: DeviceManager) -> None:
        super().__init__(devices)
        self.params = DetectionParams()
        #: run the Open3D baseline on every frame too (benchmarks compare on the same frames)
        self.peer = False
        #: called with every :class:`DetectionRun` (a benchmark scores it; skills never set it)
        self.observer: Callable[[DetectionRun], None] | None = None

    def detect(
        self,
        camera: str | None,
        pallet_pose: Pose,
        pallet_size: tuple[float, float],
        *,
        peer: bool = False,
    ) -> DetectionRun:
        """Capture a frame of ``camera`` and find the pallet (expected at ``pallet_pose``, the
        centre of its top, with ``pallet_size``) and the candidates on it."""
        device = self.device(camera)
        frame = device.capture()
        region = PalletRegion(pallet_pose, (float(pallet_size[0]), float(pallet_size[1])))
        t0 = time.perf_counter()
        detection = detect_parts(frame.depth, device.intrinsics, frame.camera_pose, region, self.params)
        seconds = time.perf_counter() - t0
        run = DetectionRun(frame, detection, seconds)
        if peer or self.peer:
            from primitives.perception.open3d_detection import detect_parts_open3d

            t1 = time.perf_counter()
            baseline = detect_parts_open3d(frame.depth, device.intrinsics, frame.camera_pose, region, self.params)
            run = DetectionRun(frame, detection, seconds, baseline, time.perf_counter() - t1)
        if self.observer is not None:
            self.observer(run)
        if self.feed is not None and self.feed.watched:
            boxes = [(f"#{i}", c.points) for i, c in enumerate(detection.candidates)]
            publish_frame(self.feed, device.name, frame, device.intrinsics, boxes, f"detect: {detection.message}")
        return run


@dataclass
class LocalizationRun:
    """A localization: the frame, the pose (part frame in the world), the verification, or
    ``found`` False with a message when no part was segmented."""

    frame: RGBDFrame
    found: bool
    message: str = ""
    localization: Localization | None = None
    verification: Verification | None = None
    seconds: float = 0.0
    times: dict[str, float] = field(default_factory=dict)
    #: the part model it was localized with (template or class name)
    part: str = ""
    #: what the localization was asked: the support plane's height and the expected centroid
    #: (world frame), so that a benchmark can run it again on the same frame
    support_height: float = float("nan")
    expected_centroid: np.ndarray | None = None

    @property
    def pose(self) -> Pose | None:
        return self.localization.pose if self.localization is not None else None

    @property
    def confidence(self) -> float:
        return self.verification.confidence if self.verification is not None else 0.0

    @property
    def accepted(self) -> bool:
        return self.verification is not None and self.verification.accepted


class PartLocalizationService(DevicePrimitive):
    """Part localization and verification on the wrist camera's frame."""

    name = "part_localization"
    kind = "camera"
    interface = RGBDCamera

    def __init__(self, devices: DeviceManager) -> None:
        super().__init__(devices)
        self.model_folder: Path = DEFAULT_FOLDER
        self.threshold = DEFAULT_THRESHOLD
        self._models: dict[str, SurfelMap] = {}
        #: called with every :class:`LocalizationRun` (a benchmark scores it; skills never set it)
        self.observer: Callable[[LocalizationRun], None] | None = None

    def model(self, part: str, ontology: Any = None) -> SurfelMap:
        """The trained surfel model of ``part`` (a template or class name), cached."""
        if part not in self._models:
            self._models[part] = load_part_model(part, self.model_folder, ontology=ontology, progress=None)
        return self._models[part]

    def localize(
        self,
        camera: str | None,
        part: str,
        support_height: float,
        expected_centroid: tuple[float, float, float] | np.ndarray,
        *,
        ontology: Any = None,
    ) -> LocalizationRun:
        """Capture ``camera``, segment the part nearest ``expected_centroid`` above the support
        plane at ``support_height``, register ``part``'s model to it and verify the result."""
        device = self.device(camera)
        model = self.model(part, ontology)
        frame = device.capture()
        height, expected = float(support_height), np.asarray(expected_centroid, dtype=np.float64)
        t0 = time.perf_counter()
        try:
            loc = localize_part(frame, device.intrinsics, horizontal_plane(support_height), expected_centroid, model)
        except PartNotFoundError as exc:
            missed = LocalizationRun(
                frame,
                False,
                str(exc),
                seconds=time.perf_counter() - t0,
                part=part,
                support_height=height,
                expected_centroid=expected,
            )
            if self.observer is not None:
                self.observer(missed)
            publish_frame(self.feed, device.name, frame, device.intrinsics, (), f"localize: {exc}")
            return missed
        verification = verify_part(
            model, loc.scene, loc.matrix, frame.depth, device.intrinsics, frame.camera_pose, threshold=self.threshold
        )
        seconds = time.perf_counter() - t0
        times = {**loc.times, "verify_s": verification.seconds, "total_s": seconds}
        run = LocalizationRun(frame, True, "", loc, verification, seconds, times, part, height, expected)
        if self.observer is not None:
            self.observer(run)
        if self.feed is not None and self.feed.watched:
            label = f"{part.rsplit(':', 1)[-1].rsplit('#', 1)[-1]} {verification.confidence:.2f}"
            verdict = "accepted" if verification.accepted else "rejected"
            publish_frame(
                self.feed, device.name, frame, device.intrinsics, [(label, loc.segment.points)], f"localize: {verdict}"
            )
        return run


PERCEPTION_PRIMITIVES: tuple[type[Primitive], ...] = (
    PartDetectionService,
    PartLocalizationService,
    BoxOccupancyService,
)

__all__ = [
    "PERCEPTION_PRIMITIVES",
    "DetectionRun",
    "LocalizationRun",
    "PartDetectionService",
    "PartLocalizationService",
    "horizontal_plane",
]
