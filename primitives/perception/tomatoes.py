"""Tomato perception from RGB-D images: red blobs → 3D tomato centres → tracks over views → trusses.

Seed 000 localizes tomatoes with a neural network and clusters them into trusses (its ref. [14]);
the mock plant's tomatoes are red spheres, so a colour rule finds them here:

1. **Segmentation** (numpy): a pixel is tomato-red when red dominates green and blue by a ratio
   and is bright enough; a binary opening (``scipy.ndimage``) drops speckle.
2. **Tomatoes in one image**: touching tomatoes make one blob, so each tomato is a peak of the
   blob's Euclidean distance transform (``scipy.ndimage.distance_transform_edt`` +
   ``maximum_filter``), peaks closer than a radius suppressed (greedy, largest first). The peak's
   disc gives the depth (median of the noisy depth inside it), the radius in metres
   (``ρ_px · z / f``) and the centre: the visible surface point pushed one radius further along the
   view ray. Pixels without depth are skipped, so the camera's noise model acts on the result.
3. **Filtering over viewpoints** (:func:`fuse_tomatoes`): a detection within ``merge_radius`` of a
   track (``scipy.spatial.cKDTree``, one-to-one) updates the track's running mean; others start
   tracks.
4. **Trusses** (:func:`cluster_trusses`): DBSCAN (open3d, via :func:`~primitives.perception.clusters.euclidean_clusters`) over the
   track centres; a cluster of at least ``min_tomatoes`` tracks is a truss.

Written by hand: the peak suppression and the track update (a few lines each; no library does this
for a colour-blob detector). The segmentation image of the simulator is never read. The
:class:`TomatoPerception` primitive captures from a camera device and runs the steps; it returns
data and never writes the world model.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from primitives.perception.clusters import euclidean_clusters
from skiros.device.interfaces import CameraIntrinsics, RGBDCamera
from skiros.device.manager import DeviceManager
from skiros.primitive.manager import Primitive, PrimitiveError
from skiros.world.pose import Pose


@dataclass(frozen=True)
class TomatoParams:
    """Thresholds of the tomato detector (defaults: the mock plant's red spheres, Kinect-v1 images)."""

    #: red must exceed green and blue by this factor, and be at least ``min_red`` (0-255)
    red_ratio: float = 1.8
    min_red: int = 60
    #: smallest tomato disc radius in the image (px) and the metric radius range (m)
    min_radius_px: float = 4.0
    radius_range: tuple[float, float] = (0.008, 0.05)
    #: detections farther than this from the camera are ignored (m)
    max_range: float = 2.0
    #: a detection this close to a track is the same tomato (m)
    merge_radius: float = 0.03
    #: DBSCAN neighbourhood for trusses (m) and the smallest truss
    truss_eps: float = 0.06
    min_tomatoes: int = 2

    def __post_init__(self) -> None:
        if self.red_ratio <= 1.0 or self.min_radius_px <= 0 or self.merge_radius <= 0 or self.truss_eps <= 0:
            raise ValueError(f"TomatoParams: ratios, radii and distances must be positive (ratio > 1): {self}")
        if self.min_tomatoes < 1:
            raise ValueError(f"TomatoParams.min_tomatoes must be ≥ 1, got {self.min_tomatoes}")


@dataclass(frozen=True)
class Tomato:
    """One tomato seen in one image: centre (world frame), radius (m), pixel (u, v), disc radius (px)."""

    centre: tuple[float, float, float]
    radius: float
    pixel: tuple[int, int]
    radius_px: float


@dataclass(frozen=True)
class TomatoTrack:
    """A tomato filtered over views: mean centre, mean radius, and how many views saw it."""

    centre: tuple[float, float, float]
    radius: float
    views: int


@dataclass(frozen=True)
class TrussCluster:
    """A truss: the centre of its tomatoes and the indices of the tracks it is made of."""

    centre: tuple[float, float, float]
    members: tuple[int, ...]


@dataclass(frozen=True)
class TomatoView:
    """What one capture gave: the tomatoes, where the camera was, and when (the frame's stamp)."""

    tomatoes: tuple[Tomato, ...]
    camera_pose: Pose
    stamp: float


def red_mask(rgb: np.ndarray, params: TomatoParams = TomatoParams()) -> np.ndarray:
    """(H, W) bool: the tomato-red pixels of an RGB image (after a 3×3 opening)."""
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] < 3:
        raise ValueError(f"red_mask: expected an (H, W, 3) RGB image, got shape {img.shape}")
    r, g, b = (img[..., i].astype(np.float32) for i in range(3))
    mask = (r >= params.min_red) & (r > params.red_ratio * g) & (r > params.red_ratio * b)
    return ndimage.binary_opening(mask, structure=np.ones((3, 3), bool))


def _peaks(mask: np.ndarray, min_radius: float) -> list[tuple[int, int, float]]:
    """Distance-transform peaks (v, u, radius px), largest first, none inside a larger one's radius."""
    dist = ndimage.distance_transform_edt(mask)
    local = (dist == ndimage.maximum_filter(dist, size=5)) & (dist >= min_radius)
    vs, us = np.nonzero(local)
    order = np.argsort(-dist[vs, us], kind="stable")
    kept: list[tuple[int, int, float]] = []
    for i in order:
        v, u, rad = int(vs[i]), int(us[i]), float(dist[vs[i], us[i]])
        if all((v - kv) ** 2 + (u - ku) ** 2 > (0.9 * max(rad, kr)) ** 2 for kv, ku, kr in kept):
            kept.append((v, u, rad))
    return kept


def detect_tomatoes(
    rgb: np.ndarray,
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    params: TomatoParams = TomatoParams(),
) -> list[Tomato]:
    """The tomatoes of one RGB-D image, centres in the frame ``camera_pose`` is expressed in.

    ``camera_pose``: the optical frame (x right, y down, z forward), as ``RGBDFrame.camera_pose``.
    """
    d = np.asarray(depth, dtype=np.float64)
    k = intrinsics
    if d.shape != (k.height, k.width) or np.asarray(rgb).shape[:2] != d.shape:
        raise ValueError(
            f"detect_tomatoes: rgb {np.asarray(rgb).shape[:2]} and depth {d.shape} must match the intrinsics "
            f"{k.height}×{k.width}"
        )
    mask = red_mask(rgb, params)
    if not mask.any():
        return []
    valid = np.isfinite(d) & (d > 0)
    out: list[Tomato] = []
    h, w = d.shape
    for v, u, rad in _peaks(mask, params.min_radius_px):
        r_in = max(1, int(0.6 * rad))
        v0, v1, u0, u1 = max(0, v - r_in), min(h, v + r_in + 1), max(0, u - r_in), min(w, u + r_in + 1)
        yy, xx = np.mgrid[v0:v1, u0:u1]
        disc = ((yy - v) ** 2 + (xx - u) ** 2 <= r_in**2) & mask[v0:v1, u0:u1] & valid[v0:v1, u0:u1]
        if disc.sum() < 3:
            continue
        z = float(np.median(d[v0:v1, u0:u1][disc]))
        if z > params.max_range:
            continue
        radius = rad * z / k.fx
        if not params.radius_range[0] <= radius <= params.radius_range[1]:
            continue
        ray = np.array([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0])
        surface = ray * z
        centre_cam = surface + ray / np.linalg.norm(ray) * radius
        centre = camera_pose.transform_point(tuple(float(c) for c in centre_cam))  # type: ignore[arg-type]
        out.append(Tomato(tuple(float(c) for c in centre), float(radius), (u, v), rad))  # type: ignore[arg-type]
    return out


def fuse_tomatoes(
    tracks: Sequence[TomatoTrack], detections: Sequence[Tomato], merge_radius: float = 0.03
) -> list[TomatoTrack]:
    """Tracks updated with one view's detections: each detection joins the nearest unused track
    within ``merge_radius`` (running mean of centre and radius) or starts a new track."""
    out = list(tracks)
    if not detections:
        return out
    used: set[int] = set()
    tree = cKDTree(np.array([t.centre for t in tracks])) if tracks else None
    for det in sorted(detections, key=lambda t: -t.radius_px):
        match = None
        if tree is not None:
            dists, idx = tree.query(det.centre, k=min(4, len(tracks)), distance_upper_bound=merge_radius)
            for dd, i in zip(np.atleast_1d(dists), np.atleast_1d(idx), strict=True):
                if np.isfinite(dd) and int(i) not in used:
                    match = int(i)
                    break
        if match is None:
            out.append(TomatoTrack(det.centre, det.radius, 1))
            continue
        used.add(match)
        t = out[match]
        n = t.views + 1
        centre = tuple((a * t.views + b) / n for a, b in zip(t.centre, det.centre, strict=True))
        out[match] = TomatoTrack(centre, (t.radius * t.views + det.radius) / n, n)  # type: ignore[arg-type]
    return out


def cluster_trusses(
    centres: Sequence[Sequence[float]], *, eps: float = 0.06, min_tomatoes: int = 2
) -> list[TrussCluster]:
    """Trusses from tomato centres: DBSCAN clusters of at least ``min_tomatoes`` (lowest first)."""
    pts = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    if len(pts) == 0:
        return []
    clusters = euclidean_clusters(pts, tolerance=eps, min_points=min_tomatoes)
    out = [TrussCluster(tuple(float(c) for c in cl.centroid), tuple(int(i) for i in cl.indices)) for cl in clusters]  # type: ignore[arg-type]
    return sorted(out, key=lambda c: c.centre[2])


class TomatoPerception(Primitive):
    """Capture an RGB-D frame from a camera device and find its tomatoes; fuse and cluster."""

    name = "tomato_perception"
    #: the track type :meth:`fuse` takes and returns (skills rebuild tracks from the world model with it)
    track_type = TomatoTrack

    def __init__(self, devices: DeviceManager, params: TomatoParams | None = None) -> None:
        super().__init__(devices)
        self.params = params or TomatoParams()

    def camera(self, name: str | None = None) -> RGBDCamera:
        cams = [d for d in self.devices.of_kind("camera") if isinstance(d, RGBDCamera)]
        for cam in cams:
            if name is None or cam.name == name:
                return cam
        raise PrimitiveError(
            f"primitive '{self.name}': no RGB-D camera named {name!r} (cameras: {', '.join(c.name for c in cams) or 'none'})"
        )

    def capture(self, camera: str | None = None) -> TomatoView:
        """One frame from ``camera`` (its device name) and the tomatoes in it (world frame)."""
        cam = self.camera(camera)
        frame = cam.capture()
        tomatoes = detect_tomatoes(frame.rgb, frame.depth, cam.intrinsics, frame.camera_pose, self.params)
        return TomatoView(tuple(tomatoes), frame.camera_pose, frame.stamp)

    def fuse(self, tracks: Sequence[TomatoTrack], view: TomatoView) -> list[TomatoTrack]:
        return fuse_tomatoes(tracks, view.tomatoes, self.params.merge_radius)

    def cluster(self, centres: Sequence[Sequence[float]]) -> list[TrussCluster]:
        return cluster_trusses(centres, eps=self.params.truss_eps, min_tomatoes=self.params.min_tomatoes)


PERCEPTION_PRIMITIVES: tuple[type[Primitive], ...] = (TomatoPerception,)

__all__ = [
    "PERCEPTION_PRIMITIVES",
    "Tomato",
    "TomatoParams",
    "TomatoPerception",
    "TomatoTrack",
    "TomatoView",
    "TrussCluster",
    "cluster_trusses",
    "detect_tomatoes",
    "fuse_tomatoes",
    "red_mask",
]
